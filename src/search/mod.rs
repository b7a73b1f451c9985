//! Goal-directed planning: a collision-free whole-arm motion from q0 to a goal (a tip
//! position, a tip pose or a configuration), found by sampling-based search.
//!
//! Everything is in curvature-vector coordinates q = [κx1, κy1, …] (κ = 0 is no singularity
//! and φ does not wrap), and the rooms are:
//!
//! * [`state`]: the state check (limits and the exact whole-backbone clearance > margin);
//! * [`certify`]: the edge certificate, adaptive bisection on a sound bound of the
//!   backbone's displacement, so every edge is proven collision-free, not sampled, with the
//!   clearance bound it proved;
//! * [`stroke`]: the stroke ranges proven along every edge (a Lipschitz bound on the disk
//!   law's nonlinear remainder);
//! * [`sampler`]: seeded uniform configurations within the curvature disks;
//! * [`goals`]: the goal configurations, from tdcr's IK (several starts, valid ones only);
//! * [`rrt`]: RRT-Connect between the start and the goal configurations;
//! * [`smooth`]: shortcutting, every new edge certified;
//! * [`timing`]: the rest-to-rest quintic time law per edge under `max_curvature_rate` and
//!   `max_tip_speed`, sampled every dt;
//! * [`verdict`]: the record and its verdict.
//!
//! Requests that are wrong (shapes, NaN, ranges) are errors; a query that cannot be solved
//! (start in collision or beyond its limits, goal unreachable or inside an obstacle, no path
//! within `time_limit`) returns a plan with `success = false` and the reason.

pub mod certify;
pub mod goals;
mod rrt;
pub mod sampler;
mod smooth;
pub mod state;
mod stroke;
mod timing;
pub mod verdict;

pub use goals::Goal;
pub use verdict::GoalPlan;

use crate::error::{check_finite, check_len, Error, Result};
use crate::model::Convention;
use crate::obstacles::Obstacle;
use crate::robot::Robot;
use certify::Certifier;
use goals::Goals;
use state::{describe, Checker};
use std::time::{Duration, Instant};
use verdict::Outcome;

/// Default `time_limit` (s).
pub const TIME_LIMIT: f64 = 1.0;
/// Default `goal_tolerance` (m).
pub const GOAL_TOLERANCE: f64 = 1e-3;
/// Default `margin` (m): the clearance every valid state keeps.
pub const GOAL_MARGIN: f64 = 1e-3;
/// Default `max_sample_step` (m): the largest backbone motion between samples.
pub const MAX_SAMPLE_STEP: f64 = 2e-3;
/// Default `ik_attempts` and `goal_configs`.
pub const IK_ATTEMPTS: usize = 24;
pub const GOAL_CONFIGS: usize = 6;

/// The options of [`plan_to`] (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanToOptions {
    /// Wall-time budget of the goal configurations, search and shortcuts (s).
    pub time_limit: f64,
    pub seed: u64,
    /// Largest tip distance from the goal at the end (m).
    pub goal_tolerance: f64,
    /// Largest tip orientation error at the end, for a pose goal (rad).
    pub orientation_tolerance: f64,
    /// Clearance every state of the search keeps (m).
    pub margin: f64,
    /// Largest |κ̇| of any segment (1/(m·s)).
    pub max_curvature_rate: f64,
    /// Largest tip speed (m/s), None for none.
    pub max_tip_speed: Option<f64>,
    /// Sampling interval (s); None: the largest keeping every backbone point's displacement
    /// between samples ≤ `max_sample_step`. A given dt keeps that spacing too (an edge that
    /// would move farther per sample gets more samples).
    pub dt: Option<f64>,
    pub max_sample_step: f64,
    /// Largest extension of the search per step (m of backbone displacement bound).
    pub step: f64,
    /// IK solves tried for a tip goal, and distinct valid goal configurations kept.
    pub ik_attempts: usize,
    pub goal_configs: usize,
}

impl PlanToOptions {
    /// The defaults for `robot`: 1 s, 1 mm, 0.5°, margin 1 mm, 100 1/(m·s), no tip speed
    /// limit, steps of 2 mm, extension L (the robot's length), 24 IK solves, 6 goal configurations.
    pub fn new(robot: &Robot) -> Self {
        Self {
            time_limit: TIME_LIMIT,
            seed: 0,
            goal_tolerance: GOAL_TOLERANCE,
            orientation_tolerance: crate::plan::ORIENTATION_TOLERANCE,
            margin: GOAL_MARGIN,
            max_curvature_rate: crate::plan::MAX_CURVATURE_RATE,
            max_tip_speed: None,
            dt: None,
            max_sample_step: MAX_SAMPLE_STEP,
            step: robot.total_length(),
            ik_attempts: IK_ATTEMPTS,
            goal_configs: GOAL_CONFIGS,
        }
    }

    /// Refuses a value out of range, naming it.
    pub fn validate(&self) -> Result<()> {
        let positive = |arg: &'static str, x: f64, unit: &str| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::Domain {
                    arg,
                    reason: format!("must be a finite number > 0 ({unit}), got {x}"),
                })
            }
        };
        if !(self.time_limit.is_finite() && self.time_limit >= 0.0) {
            return Err(Error::Domain {
                arg: "time_limit",
                reason: format!("must be a finite number ≥ 0 (s), got {}", self.time_limit),
            });
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::Domain {
                arg: "margin",
                reason: format!("must be a finite number ≥ 0 (m), got {}", self.margin),
            });
        }
        positive("goal_tolerance", self.goal_tolerance, "m")?;
        positive("orientation_tolerance", self.orientation_tolerance, "rad")?;
        positive("max_curvature_rate", self.max_curvature_rate, "1/(m·s)")?;
        positive("max_sample_step", self.max_sample_step, "m")?;
        positive("step", self.step, "m")?;
        if let Some(v) = self.max_tip_speed {
            positive("max_tip_speed", v, "m/s")?;
        }
        if let Some(dt) = self.dt {
            positive("dt", dt, "s")?;
        }
        for (arg, k) in [
            ("ik_attempts", self.ik_attempts),
            ("goal_configs", self.goal_configs),
        ] {
            if k == 0 {
                return Err(Error::Domain {
                    arg,
                    reason: "must be at least 1".into(),
                });
            }
        }
        Ok(())
    }
}

/// Checks the request: a torsion-free robot, q0, the goal and the options.
fn check_request(robot: &Robot, q0: &[f64], goal: &Goal, opt: &PlanToOptions) -> Result<()> {
    if robot.convention() != Convention::TorsionFree {
        return Err(Error::Domain {
            arg: "robot",
            reason: "plan_to needs the torsion-free convention (its edge certificate bounds \
                     the motion of the parallel-transported frames)"
                .into(),
        });
    }
    robot.check_q(q0).map_err(|e| e.for_arg("q0"))?;
    match goal {
        Goal::Config(g) => {
            check_len("goal", g, robot.n_config())?;
            robot.check_q(g).map_err(|e| e.for_arg("goal"))?;
        }
        Goal::Position(p) => check_finite("goal", p.as_slice())?,
        Goal::Pose(t) => {
            check_finite("goal", t.p.as_slice())?;
            check_finite("goal", t.r.as_slice())?;
        }
    }
    opt.validate()
}

/// Plans a collision-free motion of `robot` from q0 to `goal` (see the module
/// documentation); q0 and the plan in curvature-vector coordinates.
pub fn plan_to(
    robot: &Robot,
    q0: &[f64],
    goal: &Goal,
    obstacles: &[Obstacle],
    opt: &PlanToOptions,
) -> Result<GoalPlan> {
    let began = Instant::now();
    check_request(robot, q0, goal, opt)?;
    let deadline = began + Duration::from_secs_f64(opt.time_limit);
    let mut checker = Checker::new(robot, obstacles, opt.margin);
    let mut cert = Certifier::new(robot);
    let mut out = Outcome {
        waypoints: Vec::new(),
        path: Vec::new(),
        bounds: Vec::new(),
        goal_configs: 0,
        nodes: 0,
        planning_time: 0.0,
        phase_time: [0.0; 4],
        certify_time: 0.0,
        failure: None,
    };
    let found = search(&mut checker, &mut cert, q0, goal, opt, deadline, &mut out);
    out.planning_time = began.elapsed().as_secs_f64();
    out.certify_time = cert.time.as_secs_f64();
    let clock = Instant::now();
    let timed = match found {
        Some(path) => timing::parametrise(&cert, &path, opt)
            .map_err(|reason| Error::Domain { arg: "dt", reason })?,
        None => timing::Timed {
            t: vec![0.0],
            q: q0.to_vec(),
            dt: opt.dt.unwrap_or(0.0),
            max_step: 0.0,
            edge_start: Vec::new(),
        },
    };
    let motion_checks = cert.motion_checks;
    let mut plan = verdict::record(&mut checker, goal, opt, timed, out, motion_checks);
    plan.phase_time[3] = clock.elapsed().as_secs_f64();
    Ok(plan)
}

/// Plans N queries in parallel on rayon: query i goes from `q0s[i]` to `goals[i]` with the
/// seed `opt.seed + i` (wrapping) and equals that single [`plan_to`] call bit for bit (when
/// both end within `time_limit`, which each query has for itself). On an invalid query the
/// call fails with the error of one of them.
pub fn plan_to_batch(
    robot: &Robot,
    q0s: &[Vec<f64>],
    goals: &[Goal],
    obstacles: &[Obstacle],
    opt: &PlanToOptions,
) -> Result<Vec<GoalPlan>> {
    use rayon::prelude::*;
    if q0s.len() != goals.len() {
        return Err(Error::Shape {
            arg: "goals",
            expected: format!("{} goals, one per start", q0s.len()),
            got: format!("{}", goals.len()),
        });
    }
    (0..q0s.len())
        .into_par_iter()
        .map(|i| {
            let mut o = opt.clone();
            o.seed = opt.seed.wrapping_add(i as u64);
            plan_to(robot, &q0s[i], &goals[i], obstacles, &o)
        })
        .collect()
}

/// The start check, the goal configurations, the search and the shortcuts: the path, or
/// None with `out.failure` saying why.
fn search(
    checker: &mut Checker,
    cert: &mut Certifier,
    q0: &[f64],
    goal: &Goal,
    opt: &PlanToOptions,
    deadline: Instant,
    out: &mut Outcome,
) -> Option<Vec<Vec<f64>>> {
    let m = checker.robot.n_segments();
    let mut c0 = vec![0.0; m];
    if let Some(reason) = start_failure(checker, q0, &mut c0) {
        out.failure = Some(reason);
        return None;
    }
    let clock = Instant::now();
    let configs = goals::goal_configs(checker, cert, goal, q0, opt, deadline);
    out.phase_time[0] = clock.elapsed().as_secs_f64();
    let configs = match configs {
        Goals::Found(g) => g,
        Goals::Infeasible(reason) => {
            out.failure = Some(reason);
            return None;
        }
    };
    out.goal_configs = configs.len();
    let roots: Vec<(Vec<f64>, Vec<f64>)> = configs
        .into_iter()
        .map(|g| {
            let mut c = vec![0.0; m];
            checker.clearances(&g, &mut c);
            (g, c)
        })
        .collect();
    let clock = Instant::now();
    let mut search = rrt::Search::new(checker, cert, opt, deadline);
    let found = search.run(q0, &c0, &roots);
    out.nodes = search.nodes;
    out.phase_time[1] = clock.elapsed().as_secs_f64();
    let Some(mut path) = found else {
        out.failure = Some(format!(
            "no path found within time_limit = {} s ({} tree nodes, {} goal configurations)",
            opt.time_limit,
            out.nodes,
            roots.len()
        ));
        return None;
    };
    out.waypoints = path.q.clone();
    let clock = Instant::now();
    smooth::shortcut(checker, cert, &mut path, opt.seed, deadline);
    out.phase_time[2] = clock.elapsed().as_secs_f64();
    out.path = path.q.clone();
    out.bounds = path.bounds;
    Some(path.q)
}

/// Why q0 cannot start a plan: beyond a limit, in collision, or within the margin.
fn start_failure(checker: &mut Checker, q0: &[f64], c0: &mut [f64]) -> Option<String> {
    if let Some(msg) = checker.limit_violation(q0) {
        return Some(format!("start beyond the limits: {msg}"));
    }
    let c = checker.clearances(q0, c0);
    if c > checker.margin {
        return None;
    }
    let near = checker
        .nearest(q0)
        .map(|(o, cl)| describe(checker.obstacles, o, &cl))
        .unwrap_or_default();
    Some(if c <= 0.0 {
        format!("start in collision: {near}")
    } else {
        format!(
            "start too close to an obstacle: {near}, within margin = {} mm (lower margin)",
            checker.margin * 1e3
        )
    })
}

#[cfg(test)]
mod tests;

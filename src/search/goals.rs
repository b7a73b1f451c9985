//! The goal: a tip position, a tip pose or a configuration, and the collision-free goal
//! configurations the search connects to (from tdcr's IK, several starts, only valid ones).

use super::sampler::{Sampler, GOAL_STREAM};
use super::state::{describe, kind, Checker};
use super::PlanToOptions;
use crate::ik::{IkOptions, Target};
use crate::math::so3_log;
use crate::model::{Coordinates, Task};
use crate::robot::{Pose, Robot};
use nalgebra::Vector3;
use std::time::Instant;

/// A validated goal.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    Position(Vector3<f64>),
    Pose(Pose),
    /// A configuration in curvature-vector coordinates.
    Config(Vec<f64>),
}

/// Distinct goal configurations differ by more than this arm displacement bound (m).
const DISTINCT: f64 = 1e-3;

impl Goal {
    /// The tip errors of q from the goal: (position m, orientation rad, NaN if free). For a
    /// configuration goal, the errors of q's tip from the goal configuration's tip pose.
    pub fn errors(&self, robot: &Robot, q: &[f64]) -> (f64, f64) {
        let tip = tip_pose(robot, q);
        match self {
            Goal::Position(p) => ((p - tip.p).norm(), f64::NAN),
            Goal::Pose(t) => (
                (t.p - tip.p).norm(),
                so3_log(&(t.r * tip.r.transpose())).norm(),
            ),
            Goal::Config(g) => {
                let gt = tip_pose(robot, g);
                (
                    (gt.p - tip.p).norm(),
                    so3_log(&(gt.r * tip.r.transpose())).norm(),
                )
            }
        }
    }

    /// The goal's tip position (m).
    pub fn tip_position(&self, robot: &Robot) -> Vector3<f64> {
        match self {
            Goal::Position(p) => *p,
            Goal::Pose(t) => t.p,
            Goal::Config(g) => tip_pose(robot, g).p,
        }
    }

    /// Whether q reaches the goal within the tolerances (a configuration goal: q equals it
    /// within 1e-12 per coordinate, or its tip pose within the tolerances).
    pub fn reached(&self, robot: &Robot, q: &[f64], opt: &PlanToOptions) -> bool {
        let (e, a) = self.errors(robot, q);
        e <= opt.goal_tolerance && (a.is_nan() || a <= opt.orientation_tolerance)
    }
}

pub(crate) fn tip_pose(robot: &Robot, q: &[f64]) -> Pose {
    robot
        .frames(q, Coordinates::Curvature)
        .map(|f| f[f.len() - 1])
        .unwrap_or_else(|_| Pose::identity())
}

/// The valid goal configurations, or why there is none.
pub(crate) enum Goals {
    Found(Vec<Vec<f64>>),
    Infeasible(String),
}

/// The goal configurations of `goal` (see the module documentation). The IK starts from q0,
/// then from random configurations; it stops after `opt.goal_configs` distinct valid ones,
/// `opt.ik_attempts` solves or the deadline.
pub(crate) fn goal_configs(
    checker: &mut Checker,
    cert: &super::certify::Certifier,
    goal: &Goal,
    q0: &[f64],
    opt: &PlanToOptions,
    deadline: Instant,
) -> Goals {
    let robot = checker.robot;
    let (target, task) = match goal {
        Goal::Config(g) => return config_goal(checker, g),
        Goal::Position(p) => (Target::Position(*p), Task::Position),
        Goal::Pose(t) => (Target::Pose(*t), Task::Pose),
    };
    if let Some(msg) = tip_inside(checker, &target.position()) {
        return Goals::Infeasible(msg);
    }
    let tol = match task {
        Task::Position => opt.goal_tolerance,
        Task::Pose => opt.goal_tolerance.min(opt.orientation_tolerance),
    };
    let mut sampler = Sampler::new(opt.seed, GOAL_STREAM, &checker.limits);
    let mut found: Vec<Vec<f64>> = Vec::new();
    let (mut best, mut reached, mut nearest) = ((f64::INFINITY, f64::NAN), 0, None);
    let mut start = q0.to_vec();
    let mut clear = vec![0.0; robot.n_segments()];
    for attempt in 0..opt.ik_attempts {
        if attempt > 0 {
            if Instant::now() >= deadline {
                break;
            }
            sampler.config(robot, &mut start);
        }
        let ik = IkOptions {
            task,
            tol: 0.25 * tol,
            max_iterations: 100,
            restarts: 2,
            seed: sampler.seed(),
            coordinates: Coordinates::Curvature,
        };
        let Ok(sol) = robot.inverse_kinematics(&target, Some(&start), &ik) else {
            continue;
        };
        let (e, a) = goal.errors(robot, &sol.q);
        if e < best.0 {
            best = (e, a);
        }
        if !goal.reached(robot, &sol.q, opt) {
            continue;
        }
        reached += 1;
        if !checker.valid(&sol.q, &mut clear) {
            nearest = nearest.or_else(|| checker.nearest(&sol.q));
            continue;
        }
        if found.iter().all(|g| cert.distance(g, &sol.q) > DISTINCT) {
            found.push(sol.q);
            if found.len() >= opt.goal_configs {
                break;
            }
        }
    }
    if !found.is_empty() {
        return Goals::Found(found);
    }
    Goals::Infeasible(no_goal_reason(checker, best, reached, nearest, opt))
}

/// The reason when no IK solution is a valid goal configuration.
fn no_goal_reason(
    checker: &Checker,
    best: (f64, f64),
    reached: usize,
    nearest: Option<(usize, crate::obstacles::Closest)>,
    opt: &PlanToOptions,
) -> String {
    if reached == 0 {
        let ori = if best.1.is_nan() {
            String::new()
        } else {
            format!(", orientation {:.3}°", best.1.to_degrees())
        };
        return format!(
            "goal unreachable: the best IK solution came within {:.3} mm of the goal{ori} \
             (goal_tolerance = {} mm)",
            best.0 * 1e3,
            opt.goal_tolerance * 1e3
        );
    }
    let near = nearest
        .map(|(o, c)| format!("; the nearest: {}", describe(checker.obstacles, o, &c)))
        .unwrap_or_default();
    format!(
        "goal blocked: all {reached} IK solutions reaching the goal collide or come within \
         margin = {} mm of an obstacle{near}",
        checker.margin * 1e3
    )
}

/// A goal tip position inside an obstacle (by more than the tip segment's radius) or within
/// the margin: no configuration reaches it without collision.
fn tip_inside(checker: &Checker, p: &Vector3<f64>) -> Option<String> {
    let rad = checker.robot.segments().last()?.radius().unwrap_or(0.0);
    for (o, obs) in checker.obstacles.iter().enumerate() {
        let c = obs.signed_distance(p).0 - rad;
        if c <= checker.margin {
            let depth = if c < 0.0 {
                format!("{:.2} mm inside it", -c * 1e3)
            } else {
                format!(
                    "{:.2} mm from it, within margin = {} mm",
                    c * 1e3,
                    checker.margin * 1e3
                )
            };
            return Some(format!(
                "goal inside an obstacle: the goal tip position is in obstacles[{o}] ({}), \
                 {depth}",
                kind(obs)
            ));
        }
    }
    None
}

/// A configuration goal: used as it is, if valid.
fn config_goal(checker: &mut Checker, g: &[f64]) -> Goals {
    if let Some(msg) = checker.limit_violation(g) {
        return Goals::Infeasible(format!("goal beyond the limits: {msg}"));
    }
    let mut clear = vec![0.0; checker.robot.n_segments()];
    if checker.clearances(g, &mut clear) > checker.margin {
        return Goals::Found(vec![g.to_vec()]);
    }
    let near = checker
        .nearest(g)
        .map(|(o, c)| describe(checker.obstacles, o, &c));
    let what = if clear.iter().any(|&c| c <= 0.0) {
        "goal inside an obstacle: the goal configuration collides with"
    } else {
        "goal too close to an obstacle: the goal configuration is within the margin of"
    };
    Goals::Infeasible(format!("{what} {}", near.unwrap_or_default()))
}

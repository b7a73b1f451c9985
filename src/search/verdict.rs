//! The recorded motion and its verdict. A plan succeeds only if every sample keeps a positive
//! exact clearance and every curvature, bend and stroke limit, every edge between waypoints
//! was certified ([`super::certify`]), and the last sample reaches the goal within the
//! tolerances. Otherwise `reason` names the first failure.

use super::goals::Goal;
use super::state::{describe, Checker};
use super::timing::Timed;
use super::PlanToOptions;
use crate::model::{Coordinates, Reference};

/// A goal-directed plan; every per-sample array has T rows, q in curvature-vector
/// coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalPlan {
    pub n_steps: usize,
    pub n_config: usize,
    pub n_tendons: usize,
    /// Sample times (s), every `dt`.
    pub t: Vec<f64>,
    pub dt: f64,
    /// T × 2m.
    pub q: Vec<f64>,
    /// T × n_tendons base-referenced tendon lengths (m).
    pub tendon_lengths: Vec<f64>,
    /// Distance of the tip from the goal's tip position per sample (m).
    pub tip_position_error: Vec<f64>,
    /// Angle of the tip from the goal's orientation per sample (rad); NaN for a position goal.
    pub tip_orientation_error: Vec<f64>,
    /// Smallest exact clearance over obstacles and the whole backbone per sample (m).
    pub clearance: Vec<f64>,
    /// T × m: sample beyond a curvature, bend or stroke limit of that segment.
    pub beyond_limits: Vec<bool>,
    /// K × 2m: the path the search found, before shortcutting (empty if none).
    pub waypoints: Vec<f64>,
    /// The shortcut path the motion follows (rows of 2m).
    pub path: Vec<f64>,
    /// The goal's tip position (m).
    pub goal_position: [f64; 3],
    /// Goal configurations the search connected to.
    pub goal_configs: usize,
    /// Largest displacement bound of any backbone point between two samples (m).
    pub max_sample_step: f64,
    /// The certified lower bound (m) on the clearance over the whole continuous motion: the
    /// least bound the edge certificates proved (+inf without obstacles; NaN without a
    /// motion), and the time (s) at which the motion starts the edge where it is least.
    pub clearance_bound: f64,
    pub clearance_bound_time: f64,
    /// The least sample clearance (m) and its time (s; NaN when +inf).
    pub worst_clearance: f64,
    pub worst_clearance_time: f64,
    /// The goal errors where the motion ends (m, rad) and that time (s): a goal plan is judged
    /// by where it ends.
    pub worst_tip_position_error: f64,
    pub worst_tip_orientation_error: f64,
    pub worst_tip_error_time: f64,
    /// Exact clearance evaluations and edge certificates of the goal configurations, the
    /// search and the shortcuts (the verdict's own re-evaluation of the samples not counted).
    pub state_checks: usize,
    pub motion_checks: usize,
    /// Tree nodes of the search.
    pub nodes: usize,
    /// Wall time (s) of the goal configurations, the search and the shortcuts.
    pub planning_time: f64,
    /// Wall time (s) of each phase: the goal configurations (IK), the search, the shortcuts,
    /// and the time law with the verdict (not part of `planning_time`).
    pub phase_time: [f64; 4],
    /// Wall time (s) inside the edge certificates (their midpoint state checks included).
    pub certify_time: f64,
    pub seed: u64,
    pub success: bool,
    pub reason: String,
}

/// The search's outcome, for the record.
pub(crate) struct Outcome {
    pub waypoints: Vec<Vec<f64>>,
    pub path: Vec<Vec<f64>>,
    /// Per edge of `path`, the clearance bound its certificate proved (m).
    pub bounds: Vec<f64>,
    pub goal_configs: usize,
    pub nodes: usize,
    pub planning_time: f64,
    pub phase_time: [f64; 4],
    pub certify_time: f64,
    /// Why no motion was found; None when `q` is the planned motion.
    pub failure: Option<String>,
}

/// Records the samples (q flat T × 2m) and judges them.
pub(crate) fn record(
    checker: &mut Checker,
    goal: &Goal,
    opt: &PlanToOptions,
    timed: Timed,
    out: Outcome,
    motion_checks: usize,
) -> GoalPlan {
    let Timed {
        t,
        q,
        dt,
        max_step: max_sample_step,
        edge_start,
    } = timed;
    let robot = checker.robot;
    let (m, n, nt) = (robot.n_segments(), robot.n_config(), robot.n_tendons());
    let t_len = q.len() / n;
    let mut plan = GoalPlan {
        n_steps: t_len,
        n_config: n,
        n_tendons: nt,
        t,
        dt,
        q,
        tendon_lengths: vec![f64::NAN; t_len * nt],
        tip_position_error: vec![0.0; t_len],
        tip_orientation_error: vec![f64::NAN; t_len],
        clearance: vec![f64::INFINITY; t_len],
        beyond_limits: vec![false; t_len * m],
        waypoints: out.waypoints.concat(),
        path: out.path.concat(),
        goal_position: goal.tip_position(robot).into(),
        goal_configs: out.goal_configs,
        max_sample_step,
        clearance_bound: f64::NAN,
        clearance_bound_time: f64::NAN,
        worst_clearance: f64::INFINITY,
        worst_clearance_time: f64::NAN,
        worst_tip_position_error: f64::NAN,
        worst_tip_orientation_error: f64::NAN,
        worst_tip_error_time: f64::NAN,
        state_checks: 0,
        motion_checks,
        nodes: out.nodes,
        planning_time: out.planning_time,
        phase_time: out.phase_time,
        certify_time: out.certify_time,
        seed: opt.seed,
        success: false,
        reason: String::new(),
    };
    // the search's own checks; the verdict's below are not counted
    plan.state_checks = checker.state_checks;
    let mut failure = out.failure.clone();
    let mut clear = vec![0.0; m];
    for i in 0..t_len {
        let qi = plan.q[i * n..(i + 1) * n].to_vec();
        let c = checker.clearances(&qi, &mut clear);
        plan.clearance[i] = c;
        let (e, a) = goal.errors(robot, &qi);
        plan.tip_position_error[i] = e;
        plan.tip_orientation_error[i] = a;
        let lengths = &mut plan.tendon_lengths[i * nt..(i + 1) * nt];
        let _ = robot.tendon_lengths_into(&qi, Coordinates::Curvature, Reference::Base, lengths);
        let limit = checker.limit_violation(&qi);
        if limit.is_some() {
            mark_limits(checker, &qi, &mut plan.beyond_limits[i * m..(i + 1) * m]);
        }
        if failure.is_none() {
            failure = sample_failure(checker, &qi, c, limit, plan.t[i]);
        }
    }
    whole_motion(&mut plan, &out.bounds, &edge_start, out.failure.is_none());
    let bound_positive = plan.clearance_bound > 0.0; // NaN fails too
    if failure.is_none() && !bound_positive {
        failure = Some(format!(
            "the certified clearance bound {:.3e} m is not positive",
            plan.clearance_bound
        ));
    }
    if failure.is_none() && !goal.reached(robot, &plan.q[(t_len - 1) * n..], opt) {
        failure = Some(format!(
            "the last sample misses the goal by {:.3} mm",
            plan.tip_position_error[t_len - 1] * 1e3
        ));
    }
    plan.reason = match failure {
        Some(r) => r,
        None => {
            plan.success = true;
            success_summary(&plan, opt)
        }
    };
    plan
}

/// The whole-motion fields: the worst sample clearance, the goal errors at the end, and the
/// certified bound, the least of the edges' (and of the samples', which only matters for a
/// motion without edges); NaN without a planned motion.
fn whole_motion(plan: &mut GoalPlan, bounds: &[f64], edge_start: &[f64], planned: bool) {
    let last = plan.n_steps - 1;
    plan.worst_tip_position_error = plan.tip_position_error[last];
    plan.worst_tip_orientation_error = plan.tip_orientation_error[last];
    plan.worst_tip_error_time = plan.t[last];
    let (mut k, mut worst) = (None, f64::INFINITY);
    for (i, &c) in plan.clearance.iter().enumerate() {
        if c < worst || (c.is_nan() && !worst.is_nan()) {
            (k, worst) = (Some(i), c);
        }
    }
    plan.worst_clearance = worst;
    if let Some(i) = k {
        plan.worst_clearance_time = plan.t[i];
    }
    if !planned {
        return;
    }
    let (mut bound, mut time) = (worst, k.map_or(f64::NAN, |i| plan.t[i]));
    for (e, &b) in bounds.iter().enumerate() {
        if b < bound || (b.is_nan() && !bound.is_nan()) {
            (bound, time) = (b, edge_start[e]);
        }
    }
    plan.clearance_bound = bound;
    plan.clearance_bound_time = time;
}

fn mark_limits(checker: &Checker, q: &[f64], out: &mut [bool]) {
    for (seg, &lim) in checker.limits.iter().enumerate() {
        let within = q[2 * seg].hypot(q[2 * seg + 1]) <= lim;
        out[seg] = !within;
    }
    if !out.iter().any(|&b| b) {
        // a stroke range: the first segment is flagged when the check does not say which
        out[0] = true;
    }
}

fn sample_failure(
    checker: &Checker,
    q: &[f64],
    c: f64,
    limit: Option<String>,
    t: f64,
) -> Option<String> {
    let clear = c > 0.0; // NaN fails too
    if !clear {
        let near = checker
            .nearest(q)
            .map(|(o, cl)| describe(checker.obstacles, o, &cl))
            .unwrap_or_default();
        return Some(format!("collision at t = {t:.3} s: {near}"));
    }
    limit.map(|msg| format!("limit reached at t = {t:.3} s: {msg}"))
}

fn success_summary(p: &GoalPlan, opt: &PlanToOptions) -> String {
    let last = p.n_steps - 1;
    let ori = p.tip_orientation_error[last];
    let ori = if ori.is_nan() {
        String::new()
    } else {
        format!(" and {:.3}°", ori.to_degrees())
    };
    let clear = if p.worst_clearance.is_finite() {
        format!(
            ", clearance ≥ {:.2} mm at the samples and ≥ {:.2} mm certified between them",
            p.worst_clearance * 1e3,
            p.clearance_bound * 1e3
        )
    } else {
        String::new()
    };
    let edges = (p.path.len() / p.n_config.max(1)).saturating_sub(1);
    let plural = if edges == 1 { "" } else { "s" };
    format!(
        "goal reached within {:.3} mm{ori} (goal_tolerance = {} mm) at t = {:.3} s: {} samples{clear}, \
         no limit reached, {edges} certified edge{plural}",
        p.tip_position_error[last] * 1e3,
        opt.goal_tolerance * 1e3,
        p.t[last],
        p.n_steps,
    )
}

//! Closed-loop motion planning (§IV) with obstacle avoidance, entirely in Rust.
//!
//! The tip path is given as T samples at t_i = i·dt (the time law, e.g. the quintic of
//! ERRATA E20, is the caller's: see [`crate::scenarios`]). The planner integrates
//! q̇ = method(q, t) by classical RK4 (C.6: closed loop on the tip error) and records the
//! motion at the path's samples.
//!
//! The pieces, one module each:
//!
//! * [`validate`]: [`PlanOptions`] (the shared options, and [`MethodOptions`]: the method with
//!   its own options) and the checks of every argument;
//! * `path`: the reference ([`TipPath`] parsed, interpolated between samples, and the
//!   closed-loop tip-task velocity ẋ = [v_i + K·(x_d − p); ω_i + K·log(R_d Rᵀ)]);
//! * `constraints`: the curvature and stroke limits, enforced after every step;
//! * `integrate`: the time loop and RK4;
//! * `record`: the [`Plan`];
//! * `method`: the step interface every method implements (`StepMethod`), and one module
//!   per method: `dcm`, the characteristic points of the paper (eq 56) and of the
//!   task-priority form (E18).
//!
//! Orientation rows enter only for a pose task: poses in the path, or `hold_orientation`, which
//! holds the tip orientation of q0 with ω_i = 0.
//!
//! **Limits.** After each step, a segment whose |κ| exceeds its `max_curvature` (when
//! declared) or the physical range of the tendons through it (`Robot::curvature_limits`,
//! ERRATA S4, S10) is saturated radially (κ scaled, φ kept) and flagged in `clipped`; so is a
//! segment whose tendons leave their declared stroke range (`Robot::saturate_stroke`).
//! Saturation breaks tip tracking while it is active.

mod constraints;
mod dcm;
mod integrate;
mod method;
mod path;
mod qp;
mod reach;
mod record;
pub mod validate;

pub use path::TipPath;
pub use record::Plan;
pub use validate::{
    DcmOptions, MethodOptions, PlanOptions, QpOptions, ALPHA_MAX, DAMPING, GAIN, INFLUENCE, MARGIN,
    MAX_CURVATURE_RATE, ORIENTATION_TOLERANCE, REPULSION_SPEED, TRACKING_TOLERANCE,
};

use crate::dcm::{DcmWorkspace, Method};
use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::robot::Robot;
use constraints::Limits;
use integrate::Problem;
use path::TipReference;

/// The planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlanMethod {
    /// Eq (56): characteristic points repelled by the obstacles, projected onto the tip's
    /// null space.
    Paper,
    /// The task-priority form of E18 (points stacked below the tip).
    TaskPriority,
    /// Whole-arm avoidance with hard clearance constraints: velocity dampers on the continuous
    /// backbone in a QP ([`crate::whole_arm`]); `points` and `alphas` are not used.
    Qp,
}

impl PlanMethod {
    /// "qp", or a point method's name ([`Method::parse`]).
    pub fn parse(s: &str) -> Result<Self> {
        if s == Self::Qp.name() {
            return Ok(Self::Qp);
        }
        Method::parse(s).map(Self::from).map_err(|_| Error::Choice {
            arg: "method",
            got: s.into(),
            expected: "'paper', 'task_priority', 'qp'",
        })
    }

    pub fn name(self) -> &'static str {
        match self.point_method() {
            Some(m) => m.name(),
            None => "qp",
        }
    }

    /// The characteristic-point method of the DCM planner, None for the QP.
    pub fn point_method(self) -> Option<Method> {
        match self {
            Self::Paper => Some(Method::Paper),
            Self::TaskPriority => Some(Method::TaskPriority),
            Self::Qp => None,
        }
    }
}

impl From<Method> for PlanMethod {
    fn from(m: Method) -> Self {
        match m {
            Method::Paper => Self::Paper,
            Method::TaskPriority => Self::TaskPriority,
        }
    }
}

/// Scale factors of the characteristic points.
#[derive(Debug, Clone, Copy)]
pub enum Alphas<'a> {
    /// α_k grows with proximity up to `DcmOptions::alpha_max`.
    Auto,
    /// One α per point, constant.
    Fixed(&'a [f64]),
    /// T × s, flat row-major: α of every point at every sample.
    Schedule(&'a [f64]),
}

/// Plans a motion of the robot from q0 along the tip path; see the module documentation.
///
/// `points` are frame indices k ∈ 1..=m−1 (characteristic points at the origins of Σk).
#[allow(clippy::too_many_arguments)]
pub fn plan_dcm(
    robot: &Robot,
    q0: &[f64],
    tip_path: TipPath,
    dt: f64,
    obstacles: &[Obstacle],
    points: &[usize],
    alphas: Alphas,
    options: &PlanOptions,
) -> Result<Plan> {
    let opt = *options;
    // every refusal of q0 by the configuration checks names q0
    robot.check_q(q0).map_err(|e| e.for_arg("q0"))?;
    opt.validate(dt)?;
    let m = robot.n_segments();
    validate::check_points(points, m)?;
    if let MethodOptions::Qp(_) = opt.method {
        if !points.is_empty() {
            return Err(Error::Domain {
                arg: "points",
                reason: "method 'qp' constrains the whole backbone and takes no characteristic \
                         points; pass method 'paper' or 'task_priority' to use them"
                    .into(),
            });
        }
        if !matches!(alphas, Alphas::Auto) {
            return Err(Error::Domain {
                arg: "alphas",
                reason: "method 'qp' has no characteristic points to scale; leave alphas 'auto'"
                    .into(),
            });
        }
    }
    let mut ws = DcmWorkspace::new(robot);
    ws.reserve_points(robot, points.len());
    ws.load(robot, q0, opt.coords)
        .map_err(|e| e.for_arg("q0"))?;
    let hold = opt.hold_orientation.then_some(ws.tip_pose().r);
    let reference = TipReference::parse(tip_path, hold, dt)?;
    validate::check_alphas(alphas, points.len(), reference.len())?;
    let limits = Limits::new(robot);
    limits.check_start(robot, q0, opt.coords)?;
    check_start_on_path(&reference, &ws, &opt)?;
    let problem = Problem {
        robot,
        reference: &reference,
        obstacles,
        limits: &limits,
        options: &opt,
    };
    let (dcm_method, dcm_options) = match &opt.method {
        MethodOptions::Qp(qp_options) => {
            let mut method = qp::QpMethod::new(robot, qp_options);
            return integrate::run(&problem, q0, &mut method, &mut ws);
        }
        MethodOptions::Paper(o) => (Method::Paper, o),
        MethodOptions::TaskPriority(o) => (Method::TaskPriority, o),
    };
    let mut method = dcm::DcmMethod::new(dcm_method, m, points, alphas, dcm_options);
    integrate::run(&problem, q0, &mut method, &mut ws)
}

/// The path must start at the tip of q0 (within the tracking tolerances).
fn check_start_on_path(
    reference: &TipReference,
    ws: &DcmWorkspace,
    opt: &PlanOptions,
) -> Result<()> {
    let (e, a) = reference.errors(0, &ws.tip_pose());
    if !record::within(e, opt.tracking_tolerance) {
        return Err(Error::Domain {
            arg: "tip_path",
            reason: format!(
                "the first sample is {} from the tip of q0, more than \
                 tracking_tolerance = {} mm; start the path at the tip of q0",
                record::length(e),
                record::short(opt.tracking_tolerance * 1e3)
            ),
        });
    }
    if !a.is_nan() && !record::within(a, opt.orientation_tolerance) {
        return Err(Error::Domain {
            arg: "tip_path",
            reason: format!(
                "the first pose is {:.3}° from the tip orientation of q0, more than \
                 orientation_tolerance = {}°; start the path at the tip pose of q0",
                a.to_degrees(),
                record::short(opt.orientation_tolerance.to_degrees())
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;

//! Inverse kinematics: damped least squares / Levenberg–Marquardt on the analytic hybrid
//! Jacobian, in curvature-vector coordinates, with curvature limits and seeded multi-start.
//!
//! **Coordinates.** The solver works in x = [κx1, κy1, …] (ERRATA D1). In (κ, φ) the
//! position Jacobian loses rank at every straight segment (S1) and the straight arm is a
//! fixed point of a Newton-type iteration; in x every formula is analytic and the straight
//! arm has rank 2 per segment (S6). The step is the damped least-squares form of E15,
//! Δx = Jᵀ(JJᵀ + λI)⁻¹e, solved by Cholesky (never an explicit inverse), with λ adapted by
//! Nielsen's gain-ratio rule. Results are returned in the caller's coordinates
//! (default kappa_phi: κ ≥ 0, φ = atan2(κy, κx), φ = 0 at κ = 0).
//!
//! **Residual.** e = [p* − p] (position task) or [p* − p; w·log(R*Rᵀ)] (pose task), with
//! w = [`ORIENTATION_WEIGHT`]·L and L the robot's total length, so both blocks are in metres; the hybrid Jacobian rows [ṗ; ω] (E12,
//! E16) are the first-order model of both blocks. Convergence: |p* − p| ≤ tol (m) and, for the
//! pose task, |log(R*Rᵀ)| ≤ tol (rad).
//!
//! **Limits.** Every iterate stays in the disks |κ_k| ≤ K_k of
//! [`Robot::curvature_limits`](crate::robot::Robot::curvature_limits): max_curvature, the
//! bend limit max_bend/ℓ_k (|κℓ| ≤ π by default, so no solution loops) and the tendons'
//! κR < 1 (S4). A step leaving a disk is projected radially onto it; a segment on its limit
//! whose descent direction points outward is held on the circle (its radial Jacobian
//! column is removed, so it can still turn its bending plane).
//!
//! **Multi-start.** A start ends when it converges, when it stalls (the damping blows up or
//! the cost stops decreasing) or after `max_iterations` trial steps. Then up to `restarts`
//! further starts are drawn uniformly in the limits, capped at the bend |κℓ| ≤ π (at the
//! first of four scales 1, ½, ¼, ⅛) whatever the curvature limit, so that a robot whose only
//! limit is a loose κR < 1 still gets moderate starts, from a generator seeded by `seed` alone,
//! so a result depends only on (robot, target, q0, options), never on thread scheduling or on
//! the other targets of a batch. The best start (least weighted residual) is returned; an
//! unreachable target is not an error: it comes back with `converged = false` (only a target
//! farther than [`MAX_TIP_DISTANCE`] = 1e150 m from the base is refused: its residual would
//! overflow). The total work is bounded by (1 + restarts)·max_iterations steps, itself at most
//! [`MAX_TOTAL_STEPS`]. The solution's `message` says why it ended, and flags a target
//! farther than twice the robot's length (a target in mm instead of m).

use crate::error::{check_finite, Error, Result};
use crate::math::cholesky_solve;
pub use crate::math::so3_log;
use crate::math::SplitMix64;
use crate::model::{to_curvature, to_kappa_phi, Convention, Coordinates, Reference};
use crate::robot::{Pose, Robot};
use crate::workspace::tip_pose_and_jacobian;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Random configurations drawn (and ranked by residual, FK only) for each restart.
pub const CANDIDATES: usize = 32;

/// Weight of the orientation residual, as a fraction of the robot's total length L: the pose
/// residual is [p* − p; 0.2·L·log(R*Rᵀ)] (m). Tuned on random reachable poses for m = 2…7
/// (a weight of 1·L left 0.5–1.5% of them in local minima, 0.1–0.3·L none in 2,000).
pub const ORIENTATION_WEIGHT: f64 = 0.2;

/// A start is abandoned when its cost falls by less than the factor STALL_RATIO over
/// STALL_WINDOW accepted steps.
const STALL_WINDOW: usize = 10;
const STALL_RATIO: f64 = 0.9;

pub use crate::model::Task;

/// A validated IK target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A tip position (m), base frame.
    Position(Vector3<f64>),
    /// A tip pose (rigid transform in the base frame).
    Pose(Pose),
}

/// Largest deviation of RᵀR from I accepted in a target rotation.
pub const RIGID_TOLERANCE: f64 = 1e-6;

/// Largest distance (m) from the base of a requested tip position: an IK target, or a sample
/// of a planner's tip path. A farther position is refused (`Domain` naming the argument): the
/// tip is never farther from the base than the robot's length, and beyond ~1e154 m the squared
/// residual overflows (its distance beyond ~1.8e308 m is not even representable). At
/// 1e150 m the squares stay below 1e300, with room left for gains and weights.
pub const MAX_TIP_DISTANCE: f64 = 1e150;

/// Refuses a requested tip position farther than [`MAX_TIP_DISTANCE`] from the base (or not
/// finite). `what` says which one it is in the message ("the position", "sample 3"); it is
/// only called to build the error, so a loop over a path formats nothing when all is well.
pub(crate) fn check_tip_distance(
    arg: &'static str,
    what: impl FnOnce() -> String,
    p: &Vector3<f64>,
) -> Result<()> {
    // hypot: the distance of a finite point never overflows before the comparison
    let d = p[0].hypot(p[1]).hypot(p[2]);
    if d <= MAX_TIP_DISTANCE {
        return Ok(());
    }
    let dist = if d.is_finite() {
        format!("{d:e} m")
    } else {
        "beyond the float range".into()
    };
    Err(Error::Domain {
        arg,
        reason: format!(
            "{} is {dist} from the base, farther than {MAX_TIP_DISTANCE:e} m (the tip is \
             never farther than the robot's length, and the residual of so far a position \
             overflows)",
            what()
        ),
    })
}

impl Target {
    /// From 3 values (a position) or 16 (a row-major 4 × 4 homogeneous transform), checked:
    /// finite, within [`MAX_TIP_DISTANCE`] of the base, and for a transform a rotation block
    /// with |RᵀR − I| ≤ 1e-6 and det R > 0, and a last row [0, 0, 0, 1] (to 1e-9). Errors name
    /// `target`.
    pub fn from_slice(data: &[f64]) -> Result<Self> {
        check_finite("target", data)?;
        let t = Self::parse(data)?;
        t.check()?;
        Ok(t)
    }

    /// Refuses a position farther than [`MAX_TIP_DISTANCE`] from the base (or not finite);
    /// errors name `target`.
    pub fn check(&self) -> Result<()> {
        let p = self.position();
        check_finite("target", p.as_slice())?;
        if let Self::Pose(t) = self {
            check_finite("target", t.r.as_slice())?;
        }
        check_tip_distance("target", || "the target position".into(), &p)
    }

    fn parse(data: &[f64]) -> Result<Self> {
        match data.len() {
            3 => Ok(Self::Position(Vector3::new(data[0], data[1], data[2]))),
            16 => {
                let bottom = [data[12], data[13], data[14], data[15] - 1.0];
                if bottom.iter().any(|v| v.abs() > 1e-9) {
                    return Err(Error::Domain {
                        arg: "target",
                        reason: format!(
                            "not a rigid transform: the last row must be [0, 0, 0, 1], got {:?}",
                            &data[12..16]
                        ),
                    });
                }
                let r = Matrix3::new(
                    data[0], data[1], data[2], data[4], data[5], data[6], data[8], data[9],
                    data[10],
                );
                let dev = (r.transpose() * r - Matrix3::identity()).abs().max();
                if dev > RIGID_TOLERANCE || r.determinant() <= 0.0 {
                    return Err(Error::Domain {
                        arg: "target",
                        reason: format!(
                            "not a rigid transform: the rotation block must be orthonormal with \
                             det +1 (|RᵀR − I| = {dev:.2e}, det = {:.6})",
                            r.determinant()
                        ),
                    });
                }
                Ok(Self::Pose(Pose {
                    r,
                    p: Vector3::new(data[3], data[7], data[11]),
                }))
            }
            n => Err(Error::Shape {
                arg: "target",
                expected: "(3,) position or (4, 4) transform".into(),
                got: format!("({n},)"),
            }),
        }
    }

    pub fn position(&self) -> Vector3<f64> {
        match self {
            Self::Position(p) => *p,
            Self::Pose(t) => t.p,
        }
    }
}

/// Solver options (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    pub task: Task,
    /// Position tolerance (m) and, for the pose task, orientation tolerance (rad).
    pub tol: f64,
    /// Trial steps per start.
    pub max_iterations: usize,
    /// Extra random starts after the first one stalls.
    pub restarts: usize,
    pub seed: u64,
    /// Coordinates of q0 and of the returned q.
    pub coordinates: Coordinates,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            task: Task::Position,
            tol: 1e-6,
            max_iterations: 100,
            restarts: 8,
            seed: 0,
            coordinates: Coordinates::KappaPhi,
        }
    }
}

/// Largest total work (1 + restarts)·max_iterations of one solve, in trial steps (10⁹, some
/// minutes): larger counts are refused by [`IkOptions::validate`], naming the argument.
pub const MAX_TOTAL_STEPS: usize = 1_000_000_000;

impl IkOptions {
    pub fn validate(&self) -> Result<()> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(Error::Domain {
                arg: "tol",
                reason: format!("must be a finite positive number, got {}", self.tol),
            });
        }
        if self.max_iterations == 0 {
            return Err(Error::Domain {
                arg: "max_iterations",
                reason: "must be at least 1".into(),
            });
        }
        let total = self
            .restarts
            .checked_add(1)
            .and_then(|s| s.checked_mul(self.max_iterations));
        if total.is_none_or(|t| t > MAX_TOTAL_STEPS) {
            let arg = if self.max_iterations > MAX_TOTAL_STEPS {
                "max_iterations"
            } else {
                "restarts"
            };
            return Err(Error::Domain {
                arg,
                reason: format!(
                    "(1 + restarts)·max_iterations = (1 + {})·{} trial steps exceed the bound \
                     of {MAX_TOTAL_STEPS} steps per solve",
                    self.restarts, self.max_iterations
                ),
            });
        }
        Ok(())
    }
}

/// The outcome of one IK solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Configuration (2m,) in `IkOptions::coordinates`.
    pub q: Vec<f64>,
    /// Base-referenced tendon lengths (m) at q.
    pub tendon_lengths: Vec<f64>,
    pub converged: bool,
    /// Trial steps over all starts.
    pub iterations: usize,
    /// |p* − p(q)| (m).
    pub position_error: f64,
    /// |log(R* R(q)ᵀ)| (rad); NaN when the target is a bare position.
    pub orientation_error: f64,
    /// The per-segment bound |κ_k| ≤ K_k (1/m) every iterate respected:
    /// [`Robot::curvature_limits`] (max_curvature, max_bend/ℓ and the tendons' κR < 1).
    pub curvature_limits: Vec<f64>,
    /// Why the solve ended: converged, or the best residual and what limits it (a target
    /// beyond reach, perhaps in the wrong units; segments held on their limits).
    pub message: String,
}

/// Buffers of one solve, allocated once and reused by every start and iteration.
struct SolverBuffers {
    x: Vec<f64>,
    trial: Vec<f64>,
    best: Vec<f64>,
    step: DVector<f64>,
    jac: Vec<f64>,
    /// Transposed task Jacobian (n × k; column r is row r of J, orientation rows weighted),
    /// with the radial columns of held segments removed.
    jr: DMatrix<f64>,
    /// JJᵀ (k × k) and the buffer of its damped Cholesky factor.
    gram: DMatrix<f64>,
    chol: DMatrix<f64>,
    /// k-vectors: the solution y of (JJᵀ + λI) y = e, and J·Δx.
    y: DVector<f64>,
    jd: DVector<f64>,
}

impl SolverBuffers {
    fn new(n: usize, k: usize) -> Self {
        Self {
            x: vec![0.0; n],
            trial: vec![0.0; n],
            best: vec![0.0; n],
            step: DVector::zeros(n),
            jac: vec![0.0; 6 * n],
            jr: DMatrix::zeros(n, 6),
            gram: DMatrix::zeros(k, k),
            chol: DMatrix::zeros(k, k),
            y: DVector::zeros(k),
            jd: DVector::zeros(k),
        }
    }
}

/// The task residual at one configuration: its components, weighted cost ½|e|² and errors.
#[derive(Clone, Copy)]
struct Residual {
    e: [f64; 6],
    cost: f64,
    perr: f64,
    oerr: f64,
}

/// Why one damped least-squares start ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StartEnd {
    Converged,
    /// No descent left, the damping blew up, or the cost stagnated.
    Stalled,
    /// The step budget ran out.
    Budget,
}

struct Problem<'a> {
    robot: &'a Robot,
    target: Target,
    task: Task,
    limits: Vec<f64>,
    /// Limits of the random restarts: |κℓ| ≤ π at the first scale whatever the curvature
    /// limit, so that a robot with loose limits (only κR < 1) still gets moderate starts.
    draw_limits: Vec<f64>,
    /// Whether tendon stroke ranges are enforced (declared, torsion-free robot).
    stroke: bool,
    /// Weight of the orientation rows (m/rad).
    w_rot: f64,
    tol: f64,
}

impl Problem<'_> {
    fn rows(&self) -> usize {
        self.task.rows()
    }

    fn evaluate(&self, tip: &Pose) -> Residual {
        let dp = self.target.position() - tip.p;
        let mut e = [dp[0], dp[1], dp[2], 0.0, 0.0, 0.0];
        // hypot: no overflow for absurd but finite targets
        let perr = dp[0].hypot(dp[1]).hypot(dp[2]);
        let mut oerr = f64::NAN;
        if let Target::Pose(t) = &self.target {
            let w = so3_log(&(t.r * tip.r.transpose()));
            oerr = w.norm();
            if self.task == Task::Pose {
                for a in 0..3 {
                    e[3 + a] = self.w_rot * w[a];
                }
            }
        }
        let k = self.rows();
        let cost = 0.5 * e[..k].iter().map(|v| v * v).sum::<f64>();
        Residual {
            e,
            cost,
            perr,
            oerr,
        }
    }

    fn converged(&self, ev: &Residual) -> bool {
        ev.perr <= self.tol && (self.task == Task::Position || ev.oerr <= self.tol)
    }

    /// Radial projection of every segment's (κx, κy) onto its limit disk, then onto the
    /// declared tendon stroke ranges (the planner's saturation, `Robot::saturate_stroke`).
    fn project(&self, x: &mut [f64]) {
        for (k, &lim) in self.limits.iter().enumerate() {
            let r = x[2 * k].hypot(x[2 * k + 1]);
            if r > lim {
                let s = lim / r;
                x[2 * k] *= s;
                x[2 * k + 1] *= s;
            }
        }
        // x is the torsion-free chain; the tendon law is the robot's own only in that
        // convention (E17.1), so stroke ranges are enforced for torsion-free robots.
        if self.stroke
            && self
                .robot
                .saturate_stroke(x, Coordinates::Curvature, |_| {})
                .is_err()
        {
            x.fill(f64::NAN); // a non-finite x: the step is rejected by the residual test
        }
    }

    /// Fills `w.jr` with the transposed task Jacobian at `w.x` (orientation rows weighted),
    /// holding on its limit circle every segment whose descent direction points outward: its
    /// radial column is removed, so it can still turn its bending plane.
    fn task_jacobian(&self, w: &mut SolverBuffers, cur: &Residual) {
        let (n, k) = (self.robot.n_config(), self.rows());
        for r in 0..k {
            let wr = if r >= 3 { self.w_rot } else { 1.0 };
            for c in 0..n {
                w.jr[(c, r)] = wr * w.jac[r * n + c];
            }
        }
        for (seg, &lim) in self.limits.iter().enumerate() {
            let (kx, ky) = (w.x[2 * seg], w.x[2 * seg + 1]);
            let rad = kx.hypot(ky);
            if rad < lim * (1.0 - 1e-12) || rad == 0.0 {
                continue;
            }
            let (ux, uy) = (kx / rad, ky / rad);
            let g: f64 = (0..k)
                .map(|r| cur.e[r] * (w.jr[(2 * seg, r)] * ux + w.jr[(2 * seg + 1, r)] * uy))
                .sum();
            if g > 0.0 {
                for r in 0..k {
                    let (a, b) = (w.jr[(2 * seg, r)], w.jr[(2 * seg + 1, r)]);
                    let cr = a * ux + b * uy;
                    w.jr[(2 * seg, r)] = a - cr * ux;
                    w.jr[(2 * seg + 1, r)] = b - cr * uy;
                }
            }
        }
    }

    /// Solves (JJᵀ + λI) y = e into `w.y`, raising λ tenfold while JJᵀ + λI is not
    /// numerically positive definite; each failed factorisation counts as a step. Returns
    /// false when the budget ran out first.
    fn damped_solve(
        &self,
        w: &mut SolverBuffers,
        cur: &Residual,
        lambda: &mut f64,
        steps: &mut usize,
        budget: usize,
    ) -> bool {
        let k = self.rows();
        let jt = w.jr.columns(0, k);
        w.gram.gemm_tr(1.0, &jt, &jt, 0.0);
        let scale = (0..k).map(|a| w.gram[(a, a)]).fold(0.0, f64::max);
        if *lambda < 0.0 {
            // λ in units of JJᵀ (m²): start at 1e-3 of its largest diagonal entry
            *lambda = 1e-3 * scale.max(f64::MIN_POSITIVE);
        }
        while *steps < budget {
            let mut g = std::mem::replace(&mut w.chol, DMatrix::zeros(0, 0));
            g.copy_from(&w.gram);
            for a in 0..k {
                g[(a, a)] += *lambda;
            }
            w.y.copy_from_slice(&cur.e[..k]);
            let (ok, buf) = cholesky_solve(g, &mut w.y, 0.0);
            w.chol = buf;
            if ok {
                return true;
            }
            *lambda = lambda.max(1e-12 * scale.max(1e-300)) * 10.0;
            *steps += 1;
        }
        false
    }

    /// One start of damped least squares from `w.x` (Nielsen's gain-ratio rule for λ).
    /// Returns (best residual, steps used, why it ended); the best point is left in `w.x`.
    fn run(&self, w: &mut SolverBuffers, budget: usize) -> (Residual, usize, StartEnd) {
        let robot = self.robot;
        let k = self.rows();
        self.project(&mut w.x);
        let tip = tip_pose_and_jacobian(robot, &w.x, Some(&mut w.jac));
        let mut cur = self.evaluate(&tip);
        if self.converged(&cur) {
            return (cur, 0, StartEnd::Converged);
        }
        let (mut lambda, mut nu) = (-1.0, 2.0);
        let (mut steps, mut rejections) = (0, 0);
        // cost a few accepted steps ago, to detect stagnation
        let (mut window_cost, mut window_len) = (cur.cost, 0);
        while steps < budget {
            self.task_jacobian(w, &cur);
            if !self.damped_solve(w, &cur, &mut lambda, &mut steps, budget) {
                break;
            }
            steps += 1;
            // Δx = Jᵀ y; predicted decrease ½|e|² − ½|e − JΔ|²
            let jt = w.jr.columns(0, k);
            w.step.gemv(1.0, &jt, &w.y, 0.0);
            w.jd.gemv_tr(1.0, &jt, &w.step, 0.0);
            let pred: f64 = (0..k)
                .map(|r| cur.e[r] * w.jd[r] - 0.5 * w.jd[r] * w.jd[r])
                .sum();
            let x_norm = w.x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if pred.is_nan() || pred <= 0.0 || w.step.norm() <= 1e-15 * (x_norm + 1.0) {
                // zero gradient (e.g. a target on the axis of a straight arm): a stall
                return (cur, steps, StartEnd::Stalled);
            }
            for (t, (x, d)) in w.trial.iter_mut().zip(w.x.iter().zip(w.step.iter())) {
                *t = x + d;
            }
            self.project(&mut w.trial);
            let tev = self.evaluate(&tip_pose_and_jacobian(robot, &w.trial, None));
            let rho = (cur.cost - tev.cost) / pred;
            if tev.cost < cur.cost && rho > 1e-4 {
                std::mem::swap(&mut w.x, &mut w.trial);
                tip_pose_and_jacobian(robot, &w.x, Some(&mut w.jac));
                cur = tev;
                if self.converged(&cur) {
                    return (cur, steps, StartEnd::Converged);
                }
                let t = 2.0 * rho - 1.0;
                lambda *= (1.0f64 / 3.0).max(1.0 - t * t * t);
                nu = 2.0;
                rejections = 0;
                window_len += 1;
                if window_len >= STALL_WINDOW {
                    // less than a 10% decrease over STALL_WINDOW accepted steps: stagnation
                    if cur.cost > STALL_RATIO * window_cost {
                        return (cur, steps, StartEnd::Stalled);
                    }
                    window_cost = cur.cost;
                    window_len = 0;
                }
            } else {
                lambda *= nu;
                nu *= 2.0;
                rejections += 1;
                if rejections > 30 || !lambda.is_finite() {
                    return (cur, steps, StartEnd::Stalled);
                }
            }
        }
        let end = if steps >= budget {
            StartEnd::Budget
        } else {
            StartEnd::Stalled
        };
        (cur, steps, end)
    }

    /// Seeds `w.x` for a restart with the best of [`CANDIDATES`] random configurations
    /// (FK only), drawn at scales 1, ½, ¼, ⅛ of the restart limits.
    fn draw_start(&self, w: &mut SolverBuffers, rng: &mut SplitMix64) {
        let mut best_cost = f64::INFINITY;
        for j in 0..CANDIDATES {
            let scale = 0.5f64.powi((j % 4) as i32);
            self.robot
                .random_curvature_config(&self.draw_limits, scale, rng, &mut w.trial);
            let c = self
                .evaluate(&tip_pose_and_jacobian(self.robot, &w.trial, None))
                .cost;
            if c < best_cost {
                best_cost = c;
                w.x.copy_from_slice(&w.trial);
            }
        }
    }
}

impl Robot {
    /// Refuses a request the solver cannot run: bad options, a bad target, a position target
    /// for the pose task, or the pose task in the paper convention.
    fn check_ik_request(&self, target: &Target, opts: &IkOptions) -> Result<()> {
        opts.validate()?;
        target.check()?;
        if opts.task == Task::Pose && matches!(target, Target::Position(_)) {
            return Err(Error::Shape {
                arg: "target",
                expected: "(4, 4) transform for task='pose'".into(),
                got: "(3,)".into(),
            });
        }
        if self.convention() == Convention::Paper && opts.task == Task::Pose {
            return Err(Error::Domain {
                arg: "task",
                reason: "task='pose' needs convention='torsion_free': the paper frame rolls the \
                         tip by ψ_m (ERRATA E17)"
                    .into(),
            });
        }
        Ok(())
    }

    /// q0 (in `coords`, the robot's convention) → the torsion-free curvature vector `x`.
    fn ik_start(&self, q0: &[f64], coords: Coordinates, x: &mut [f64]) -> Result<()> {
        self.check_q(q0).map_err(|e| e.for_arg("q0"))?;
        if self.convention() == Convention::TorsionFree {
            to_curvature(q0, coords, x);
            return Ok(());
        }
        let mut kp = q0.to_vec();
        if coords == Coordinates::Curvature {
            to_kappa_phi(&mut kp);
        }
        self.convention().to_torsion_free(&mut kp);
        to_curvature(&kp, Coordinates::KappaPhi, x);
        Ok(())
    }

    /// The torsion-free curvature vector `x` → q in the robot's convention and `coords`.
    fn ik_configuration(&self, x: &[f64], coords: Coordinates) -> Vec<f64> {
        if self.convention() == Convention::TorsionFree && coords == Coordinates::Curvature {
            return x.to_vec();
        }
        let mut q = x.to_vec();
        to_kappa_phi(&mut q);
        self.convention().from_torsion_free(&mut q);
        if coords == Coordinates::Curvature {
            let kp = q.clone();
            to_curvature(&kp, Coordinates::KappaPhi, &mut q);
        }
        q
    }

    /// Why a solve ended, for [`IkSolution::message`]: converged, or the best residual and
    /// what limits it (a target beyond twice the robot's length, segments on their limits).
    fn ik_message(
        &self,
        problem: &Problem,
        best: &Residual,
        x: &[f64],
        ends: &[StartEnd],
    ) -> String {
        if problem.converged(best) {
            return "converged".into();
        }
        let mut msg = format!(
            "not converged after {} start(s) (position error {:.3e} m",
            ends.len(),
            best.perr
        );
        if !best.oerr.is_nan() {
            msg += &format!(", orientation error {:.3e} rad", best.oerr);
        }
        msg += ")";
        let d = problem.target.position().norm();
        let length = self.total_length();
        if d > 2.0 * length {
            msg += &format!(
                "; the target is {d:.4e} m from the base, more than twice the robot's length \
                 ({length:.4} m): is it in mm instead of m? tdcr takes SI units (m)"
            );
        }
        let held: Vec<String> = (0..self.n_segments())
            .filter(|&k| x[2 * k].hypot(x[2 * k + 1]) >= problem.limits[k] * (1.0 - 1e-9))
            .map(|k| (k + 1).to_string())
            .collect();
        if !held.is_empty() {
            msg += &format!(
                "; segment(s) {} end on their curvature limit (max_curvature, max_bend/ℓ or \
                 the tendons' κR < 1)",
                held.join(", ")
            );
        }
        msg
    }

    /// The problem of one solve: the target, its limits and weights.
    fn ik_problem(&self, target: &Target, opts: &IkOptions) -> Problem<'_> {
        let limits = self.curvature_limits();
        let draw_limits = limits
            .iter()
            .zip(self.segments())
            .map(|(&k, s)| k.min(std::f64::consts::PI / s.length()))
            .collect();
        Problem {
            robot: self,
            target: *target,
            task: opts.task,
            limits,
            draw_limits,
            stroke: self.has_stroke_limits() && self.convention() == Convention::TorsionFree,
            w_rot: ORIENTATION_WEIGHT * self.total_length(),
            tol: opts.tol,
        }
    }

    /// Solves the inverse kinematics of the tip (see the module docs).
    ///
    /// `q0` (in `opts.coordinates`) is the first start; `None` starts from the straight arm.
    /// Errors only for invalid input (a bad target, q0 or option); an unreachable target
    /// returns `converged = false` with the least residual found.
    ///
    /// In the paper convention only the position task is supported: it is solved on the
    /// equivalent torsion-free chain and mapped back with φ_i = ψ_i − ψ_{i−1} (ERRATA E17).
    pub fn inverse_kinematics(
        &self,
        target: &Target,
        q0: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<IkSolution> {
        self.check_ik_request(target, opts)?;
        let mut w = SolverBuffers::new(self.n_config(), opts.task.rows());
        if let Some(q0) = q0 {
            self.ik_start(q0, opts.coordinates, &mut w.x)?;
        }
        let problem = self.ik_problem(target, opts);
        let mut rng = SplitMix64::new(opts.seed);
        let mut best: Option<Residual> = None;
        let mut iterations = 0;
        let mut ends = Vec::new();
        for start in 0..=opts.restarts {
            if start > 0 {
                problem.draw_start(&mut w, &mut rng);
            }
            let (ev, used, end) = problem.run(&mut w, opts.max_iterations);
            iterations += used;
            ends.push(end);
            if best.is_none_or(|b| ev.cost < b.cost) {
                best = Some(ev);
                w.best.copy_from_slice(&w.x);
            }
            if end == StartEnd::Converged {
                break;
            }
        }
        let ev = best.expect("at least one start");
        let q = self.ik_configuration(&w.best, opts.coordinates);
        let mut tendon_lengths = vec![0.0; self.n_tendons()];
        self.tendon_lengths_into(&q, opts.coordinates, Reference::Base, &mut tendon_lengths)?;
        Ok(IkSolution {
            message: self.ik_message(&problem, &ev, &w.best, &ends),
            q,
            tendon_lengths,
            converged: problem.converged(&ev),
            iterations,
            position_error: ev.perr,
            orientation_error: ev.oerr,
            curvature_limits: problem.limits,
        })
    }

    /// Solves N targets on rayon; item i equals `inverse_kinematics(&targets[i], q0_i, opts)`
    /// bit for bit, with q0_i = `q0` itself when it holds 2m values and its i-th row when it
    /// holds N·2m. On an invalid item the call fails with the error of one of them.
    pub fn inverse_kinematics_batch(
        &self,
        targets: &[Target],
        q0: Option<&[f64]>,
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>> {
        use rayon::prelude::*;
        let nq = self.n_config();
        let per_item = q0.is_some_and(|q| q.len() == targets.len() * nq && q.len() != nq);
        let q0_of = |i: usize| {
            q0.map(|q| {
                if per_item {
                    &q[i * nq..(i + 1) * nq]
                } else {
                    q
                }
            })
        };
        // below this many targets the thread hand-off costs more than it saves
        if targets.len() < 8 {
            return (0..targets.len())
                .map(|i| self.inverse_kinematics(&targets[i], q0_of(i), opts))
                .collect();
        }
        (0..targets.len())
            .into_par_iter()
            .map(|i| self.inverse_kinematics(&targets[i], q0_of(i), opts))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;
    use crate::model::Segment;

    fn robot(m: usize, max_curvature: Option<f64>) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.2, 0.015, None, None, None, max_curvature).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    fn tip(r: &Robot, q: &[f64], c: Coordinates) -> Pose {
        *r.frames(q, c).unwrap().last().unwrap()
    }

    /// FK of a random limited configuration: a reachable target.
    fn reachable(r: &Robot, rng: &mut SplitMix64) -> Pose {
        let mut x = vec![0.0; r.n_config()];
        r.random_curvature_config(&r.curvature_limits(), 1.0, rng, &mut x);
        tip(r, &x, Coordinates::Curvature)
    }

    fn success_rate(m: usize, task: Task, n: usize) -> (f64, f64) {
        let r = robot(m, Some(10.0));
        let mut rng = SplitMix64::new(1234 + m as u64);
        let opts = IkOptions {
            task,
            ..Default::default()
        };
        let (mut ok, mut iters) = (0, 0);
        for _ in 0..n {
            let t = reachable(&r, &mut rng);
            let target = match task {
                Task::Position => Target::Position(t.p),
                Task::Pose => Target::Pose(t),
            };
            let sol = r.inverse_kinematics(&target, None, &opts).unwrap();
            if sol.converged {
                ok += 1;
                let back = tip(&r, &sol.q, Coordinates::KappaPhi);
                assert!((back.p - t.p).norm() <= 1.0001 * opts.tol);
            }
            iters += sol.iterations;
        }
        (ok as f64 / n as f64, iters as f64 / n as f64)
    }

    #[test]
    fn converges_on_reachable_targets() {
        for m in [1usize, 2, 3, 5, 7] {
            let (rate, _) = success_rate(m, Task::Position, 100);
            assert!(rate >= 0.97, "position m={m}: {rate}");
            if m >= 2 {
                let (rate, _) = success_rate(m, Task::Pose, 100);
                assert!(rate >= 0.95, "pose m={m}: {rate}");
            }
        }
    }

    #[test]
    #[ignore]
    fn print_success_rates() {
        for m in 1..=7 {
            for task in [Task::Position, Task::Pose] {
                let (rate, it) = success_rate(m, task, 2000);
                println!("m={m} {task:?}: {rate:.4} mean iters {it:.1}");
            }
        }
    }

    #[test]
    fn respects_curvature_and_tendon_limits() {
        // a tight max_curvature, and a segment with none (only κR < 1 of every tendon that
        // passes through it: its own R = 0.015 and the distal R = 0.03)
        let segs = vec![
            Segment::new(0.2, 0.015, None, None, None, None).unwrap(),
            Segment::new(0.2, 0.03, None, None, None, Some(4.0)).unwrap(),
        ];
        let r = Robot::new(segs, Convention::TorsionFree).unwrap();
        let lim = r.curvature_limits();
        // segment 1: the bend limit π/ℓ binds before the distal tendons' 1/R
        assert!((lim[0] - std::f64::consts::PI / 0.2).abs() < 1e-12);
        assert_eq!(lim[1], 4.0);
        let loose = Robot::new(
            vec![
                Segment::new(0.2, 0.015, None, None, None, None)
                    .unwrap()
                    .with_max_bend(2.0 * std::f64::consts::PI)
                    .unwrap(),
                Segment::new(0.2, 0.06, None, None, None, Some(4.0)).unwrap(),
            ],
            Convention::TorsionFree,
        )
        .unwrap();
        // with a full-turn bend limit, the distal tendons' κR < 1 binds
        let l = loose.curvature_limits();
        assert!((l[0] - (1.0 - crate::robot::PHYSICAL_MARGIN) / 0.06).abs() < 1e-9);
        let mut rng = SplitMix64::new(7);
        for task in [Task::Position, Task::Pose] {
            let opts = IkOptions {
                task,
                ..Default::default()
            };
            for _ in 0..50 {
                // targets from configurations at up to 1.5× the limits: some unreachable
                let mut x = vec![0.0; 4];
                r.random_curvature_config(&lim, 1.5, &mut rng, &mut x);
                let t = Pose {
                    r: Matrix3::identity(),
                    ..tip(&r, &x, Coordinates::Curvature)
                };
                let t = Pose {
                    r: tip(&r, &x, Coordinates::Curvature).r,
                    ..t
                };
                let target = if task == Task::Pose {
                    Target::Pose(t)
                } else {
                    Target::Position(t.p)
                };
                let sol = r.inverse_kinematics(&target, None, &opts).unwrap();
                for i in 0..2 {
                    assert!(
                        sol.q[2 * i] <= lim[i] * (1.0 + 1e-12),
                        "{:?} {:?}",
                        sol.q,
                        lim
                    );
                }
                assert!(sol.tendon_lengths.iter().all(|&l| l > 0.0));
                let back = tip(&r, &sol.q, Coordinates::KappaPhi);
                assert!(((back.p - t.p).norm() - sol.position_error).abs() < 1e-12);
                if sol.converged {
                    assert!(sol.position_error <= opts.tol);
                }
            }
        }
        // a disk robot: its physical limit keeps every chord length positive
        // (short, with a full-turn bend limit, so that the physical limit binds)
        let segs = vec![Segment::new(0.1, 0.015, None, Some(4), None, None)
            .unwrap()
            .with_max_bend(2.0 * std::f64::consts::PI)
            .unwrap()];
        let r = Robot::new(segs, Convention::TorsionFree).unwrap();
        let k = r.curvature_limits()[0];
        let mut lengths = vec![0.0; 3];
        r.tendon_lengths_into(
            &[k, 1.5 * std::f64::consts::PI],
            Coordinates::KappaPhi,
            Reference::Base,
            &mut lengths,
        )
        .unwrap();
        assert!(lengths.iter().all(|&l| l > 0.0));
        assert!(lengths.iter().any(|&l| l < 1e-5));
    }

    #[test]
    fn unreachable_targets_return_best_residual() {
        let r = robot(3, Some(10.0));
        let opts = IkOptions {
            restarts: 3,
            max_iterations: 50,
            ..Default::default()
        };
        for p in [
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.7),
            Vector3::new(0.0, 0.0, -1.0),
        ] {
            let sol = r
                .inverse_kinematics(&Target::Position(p), None, &opts)
                .unwrap();
            assert!(!sol.converged);
            assert!(sol.position_error.is_finite() && sol.position_error > 1e-3);
            assert!(sol.iterations <= (1 + opts.restarts) * opts.max_iterations);
            let back = tip(&r, &sol.q, Coordinates::KappaPhi);
            assert!(((back.p - p).norm() - sol.position_error).abs() < 1e-12);
        }
        // far but within MAX_TIP_DISTANCE: no overflow, no hang, the true distance
        let far = Vector3::new(5e149, -5e149, 7e149);
        let sol = r
            .inverse_kinematics(&Target::Position(far), None, &opts)
            .unwrap();
        assert!(!sol.converged && sol.position_error.is_finite());
        let back = tip(&r, &sol.q, Coordinates::KappaPhi);
        let d = (far - back.p).norm();
        assert!((sol.position_error - d).abs() <= 1e-15 * d);
        // farther: refused, naming the target (the distance of [1.7e308; 3] overflows)
        for far in [
            Vector3::new(1e300, -1e300, 0.0),
            Vector3::repeat(1.7e308),
            Vector3::new(0.0, 0.0, 1.000001e150),
        ] {
            let e = r.inverse_kinematics(&Target::Position(far), None, &opts);
            assert!(
                matches!(e, Err(Error::Domain { arg: "target", .. })),
                "{e:?}"
            );
            let e = Target::from_slice(far.as_slice());
            assert!(matches!(e, Err(Error::Domain { arg: "target", .. })));
        }
        // just beyond full reach straight up: the best is the straight arm
        let sol = r
            .inverse_kinematics(&Target::Position(Vector3::new(0.0, 0.0, 0.61)), None, &opts)
            .unwrap();
        assert!(!sol.converged);
        assert!(
            (sol.position_error - 0.01).abs() < 1e-9,
            "{}",
            sol.position_error
        );
        // a pose with an unreachable orientation (tip pointing down at reach 0.1 m)
        let down = Pose {
            r: Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
            p: Vector3::new(0.0, 0.0, 0.59),
        };
        let sol = r
            .inverse_kinematics(
                &Target::Pose(down),
                None,
                &IkOptions {
                    task: Task::Pose,
                    ..opts
                },
            )
            .unwrap();
        assert!(!sol.converged && sol.orientation_error > 0.1);
    }

    #[test]
    fn straight_start_and_on_axis_targets() {
        let r = robot(2, None);
        let opts = IkOptions::default();
        // the straight tip itself: zero iterations
        let sol = r
            .inverse_kinematics(&Target::Position(Vector3::new(0.0, 0.0, 0.4)), None, &opts)
            .unwrap();
        assert!(sol.converged && sol.iterations == 0);
        // on the axis but shorter: the straight start has zero gradient (S6) and a restart
        // must find an S-bend
        let sol = r
            .inverse_kinematics(&Target::Position(Vector3::new(0.0, 0.0, 0.3)), None, &opts)
            .unwrap();
        assert!(sol.converged, "{sol:?}");
        // a lateral target from the straight pose converges without restarts
        let sol = r
            .inverse_kinematics(
                &Target::Position(Vector3::new(0.05, 0.02, 0.38)),
                None,
                &opts,
            )
            .unwrap();
        assert!(
            sol.converged && sol.iterations < opts.max_iterations,
            "{sol:?}"
        );
    }

    #[test]
    fn deterministic_and_q0_coordinates() {
        let r = robot(4, Some(10.0));
        let mut rng = SplitMix64::new(3);
        let t = reachable(&r, &mut rng);
        for coordinates in [Coordinates::KappaPhi, Coordinates::Curvature] {
            let opts = IkOptions {
                task: Task::Pose,
                coordinates,
                seed: 5,
                ..Default::default()
            };
            let a = r.inverse_kinematics(&Target::Pose(t), None, &opts).unwrap();
            let b = r.inverse_kinematics(&Target::Pose(t), None, &opts).unwrap();
            assert_eq!(a, b);
            assert!(a.converged);
            let back = tip(&r, &a.q, coordinates);
            assert!((back.p - t.p).norm() <= opts.tol);
            assert!(so3_log(&(t.r * back.r.transpose())).norm() <= opts.tol);
            // starting at the answer takes no step
            let c = r
                .inverse_kinematics(&Target::Pose(t), Some(&a.q), &opts)
                .unwrap();
            assert_eq!(c.iterations, 0);
        }
    }

    #[test]
    fn paper_convention_position_task() {
        let segs = (0..3)
            .map(|_| Segment::new(0.2, 0.015, None, None, None, Some(10.0)).unwrap())
            .collect();
        let r = Robot::new(segs, Convention::Paper).unwrap();
        let mut rng = SplitMix64::new(11);
        for _ in 0..20 {
            let mut q = vec![0.0; 6];
            r.random_curvature_config(&r.curvature_limits(), 1.0, &mut rng, &mut q);
            let p = tip(&r, &q, Coordinates::Curvature).p;
            let sol = r
                .inverse_kinematics(&Target::Position(p), None, &IkOptions::default())
                .unwrap();
            assert!(sol.converged);
            assert!((tip(&r, &sol.q, Coordinates::KappaPhi).p - p).norm() <= 1e-6);
        }
        let pose = Pose::identity();
        let opts = IkOptions {
            task: Task::Pose,
            ..Default::default()
        };
        assert!(matches!(
            r.inverse_kinematics(&Target::Pose(pose), None, &opts),
            Err(Error::Domain { arg: "task", .. })
        ));
    }

    #[test]
    fn bad_targets_and_options() {
        let r = robot(2, None);
        let opts = IkOptions::default();
        let e = Target::from_slice(&[0.0, f64::NAN, 0.3]);
        assert!(matches!(e, Err(Error::NonFinite { arg: "target", .. })));
        let e = Target::from_slice(&[0.0, 0.3]);
        assert!(matches!(e, Err(Error::Shape { arg: "target", .. })));
        let mut t = [0.0; 16];
        for i in 0..4 {
            t[5 * i] = 1.0;
        }
        t[0] = 2.0; // scaled, not rigid
        let e = Target::from_slice(&t);
        assert!(matches!(e, Err(Error::Domain { arg: "target", .. })));
        t[0] = -1.0; // a reflection
        let e = Target::from_slice(&t);
        assert!(matches!(e, Err(Error::Domain { arg: "target", .. })));
        t[0] = 1.0;
        t[14] = 0.5; // bad last row
        let e = Target::from_slice(&t);
        assert!(matches!(e, Err(Error::Domain { arg: "target", .. })));
        let e = r.inverse_kinematics(
            &Target::Position(Vector3::zeros()),
            None,
            &IkOptions {
                task: Task::Pose,
                ..opts.clone()
            },
        );
        assert!(matches!(e, Err(Error::Shape { arg: "target", .. })));
        let e = r.inverse_kinematics(
            &Target::Position(Vector3::zeros()),
            None,
            &IkOptions {
                tol: 0.0,
                ..opts.clone()
            },
        );
        assert!(matches!(e, Err(Error::Domain { arg: "tol", .. })));
        let e = r.inverse_kinematics(&Target::Position(Vector3::zeros()), Some(&[0.0; 3]), &opts);
        assert!(matches!(e, Err(Error::Shape { arg: "q0", .. })));
        // the range check of the configuration names q0, not q, in either coordinates
        for coordinates in [Coordinates::KappaPhi, Coordinates::Curvature] {
            let e = r.inverse_kinematics(
                &Target::Position(Vector3::new(0.1, 0.0, 0.3)),
                Some(&[1e150; 4]),
                &IkOptions {
                    coordinates,
                    ..opts.clone()
                },
            );
            assert!(matches!(e, Err(Error::Domain { arg: "q0", .. })), "{e:?}");
        }
    }

    #[test]
    fn restarts_are_drawn_within_half_a_turn() {
        // an outside benchmark's miss: tendon radius 1e-4 m, so κR < 1 allows 1e4 1/m; with
        // a full-turn bend limit the restarts must still start below |κℓ| = π
        let lengths = [0.041381, 0.045324, 0.042612];
        let q_star = [36.98, 1.593, 32.58, 2.149, 15.98, -2.947];
        for max_bend in [std::f64::consts::PI, 2.0 * std::f64::consts::PI] {
            let segs = lengths
                .iter()
                .map(|&l| {
                    Segment::new(l, 1e-4, None, None, None, None)
                        .unwrap()
                        .with_max_bend(max_bend)
                        .unwrap()
                })
                .collect();
            let r = Robot::new(segs, Convention::TorsionFree).unwrap();
            let p = tip(&r, &q_star, Coordinates::KappaPhi).p;
            let sol = r
                .inverse_kinematics(&Target::Position(p), None, &IkOptions::default())
                .unwrap();
            assert!(sol.converged, "max_bend {max_bend}: {}", sol.message);
            for (i, l) in lengths.iter().enumerate() {
                assert!(sol.q[2 * i] * l <= max_bend * (1.0 + 1e-12));
            }
            // the restart draws themselves: every candidate within half a turn, and the
            // first scale fills the disk up to it
            let problem = r.ik_problem(&Target::Position(p), &IkOptions::default());
            let mut w = SolverBuffers::new(6, 3);
            let mut rng = SplitMix64::new(3);
            let mut widest: f64 = 0.0;
            for _ in 0..200 {
                problem.draw_start(&mut w, &mut rng);
                for (k, l) in lengths.iter().enumerate() {
                    let bend = w.x[2 * k].hypot(w.x[2 * k + 1]) * l;
                    assert!(bend <= std::f64::consts::PI * (1.0 + 1e-12), "{bend}");
                    widest = widest.max(bend);
                }
            }
            assert!(widest > 0.8 * std::f64::consts::PI, "{widest}");
        }
    }

    #[test]
    fn so3_log_inverts_rodrigues() {
        for &theta in &[
            0.0,
            1e-9,
            1e-3,
            0.5,
            2.0,
            3.0,
            3.1,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ] {
            let a = Vector3::new(0.3, -0.5, 0.8).normalize();
            let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(a), theta);
            let w = so3_log(r.matrix());
            assert!((w.norm() - theta).abs() < 1e-9, "{theta}");
            let back = nalgebra::Rotation3::new(w);
            assert!((back.matrix() - r.matrix()).abs().max() < 1e-9, "{theta}");
        }
    }
}

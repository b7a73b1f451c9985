//! Reactive whole-arm obstacle avoidance with hard clearance constraints: the velocity law of
//! the planner's `method = "qp"`.
//!
//! The approach is that of Haviland and Corke's NEO controller for rigid arms (velocity
//! dampers in a quadratic program), carried over to the continuous backbone of a continuum
//! robot. At a configuration q (curvature coordinates [κx1, κy1, …]) the joint velocity q̇
//! solves
//!
//!   min ½|J q̇ − ẋ|² + ½λ|q̇|²
//!   subject to, for every (segment, obstacle) pair with clearance d < d_i,
//!     ḋ = nᵀ J_p(s) q̇ ≥ −ξ (d − d_s)/(d_i − d_s),
//!   and, for every curvature or stroke limit whose margin h is inside its band h_i,
//!     ḣ ≥ −γ h,   γ = ξ/(d_i − d_s).
//!
//! * J is the tip's hybrid Jacobian (E16): 3 position rows, or 6 rows [ṗ; ω] for a pose task;
//!   ẋ is the commanded tip velocity (feed-forward plus feedback, supplied by the caller from
//!   the tip pose). λ is a small regulariser (the planner's damping squared), so that the
//!   redundancy is resolved by the minimum-norm velocity wherever no constraint is active: the
//!   law then equals the damped least-squares tip-only plan.
//! * d is the clearance of a segment's backbone **arc** from an obstacle (the exact distance of
//!   [`crate::obstacles`], at any arc length, minus the segment's outer radius); s is the arc
//!   length of the closest point, n the obstacle's outward normal there, J_p(s) the position
//!   Jacobian of that backbone point. By the envelope theorem ḋ = nᵀ J_p(s) q̇ although the
//!   closest point slides along the arc. One row per segment and obstacle (every local minimum
//!   of the distance along the backbone that a segment holds), so no characteristic points are
//!   chosen. ξ (m/s) is the approach speed allowed at d = d_i; it falls linearly to 0 at the
//!   safety distance d_s and turns into a required separation speed below it.
//! * Limits: a segment's curvature limit K (its `max_curvature` and the physical bound of the
//!   tendons through it, [`Robot::curvature_limits`], ERRATA S4, S10) has the margin
//!   h = K − |κ| and ḣ = −κ̂ᵀ(κ̇x, κ̇y); a declared stroke range [lo, hi] of a tendon has the
//!   margins hi − Δ and Δ − lo with Δ its base-referenced length change from the straight arm
//!   (ERRATA E19 for ∂Δ/∂q). The bands are `limit_band` times K and times hi − lo. In
//!   continuous time these dampers keep every margin positive; q̇ = 0 satisfies all of them
//!   inside the limits.
//! * Feasibility: q̇ = 0 satisfies every damper while every clearance exceeds d_s. When the
//!   hard problem has no solution (an obstacle inside d_s that the limits or other obstacles
//!   do not let the arm leave), it is solved again with one slack σ ≥ 0 added to every
//!   obstacle row and a heavy cost ½w σ²; [`LawOutcome::slack`] reports σ (m/s), and the
//!   planner does not call a plan with slack beyond its tolerance a success.
//!
//! The QP (2m or 2m + 1 unknowns, a few rows) is solved by [`crate::qp::DenseQp`].

use crate::clearance::ClearanceTable;
use crate::error::{Error, Result};
use crate::kinematics::Kinematics;
use crate::math::checked_cholesky;
use crate::model::{Coordinates, Reference};
use crate::obstacles::{Closest, Obstacle};
use crate::qp::{DenseQp, QpStatus, FEASIBILITY_RTOL};
use crate::robot::{Pose, Robot};
use nalgebra::{Cholesky, DMatrix, Matrix6, Vector3, Vector6, U6};

/// Tuning of the dampers (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamperOptions {
    /// ξ (m/s): the approach speed allowed at the influence distance.
    pub approach_speed: f64,
    /// d_i (m): clearance below which an obstacle constrains the motion.
    pub influence: f64,
    /// d_s (m): clearance the dampers keep (approach speed 0 there); < d_i.
    pub safety: f64,
    /// Width of the band inside which a curvature or stroke limit is damped, as a fraction of
    /// the limit K (curvature) or of the stroke range hi − lo.
    pub limit_band: f64,
    /// λ, the weight of ½|q̇|² (the regulariser; > 0).
    pub regularization: f64,
    /// w, the weight of ½σ² of the feasibility slack.
    pub slack_weight: f64,
}

/// Default `DamperOptions::approach_speed` ξ (m/s).
pub const APPROACH_SPEED: f64 = 0.1;
/// Default `DamperOptions::influence` d_i (m).
pub const DAMPER_INFLUENCE: f64 = 0.03;
/// Default `DamperOptions::safety` d_s (m).
pub const DAMPER_SAFETY: f64 = 0.002;

impl Default for DamperOptions {
    fn default() -> Self {
        Self {
            approach_speed: APPROACH_SPEED,
            influence: DAMPER_INFLUENCE,
            safety: DAMPER_SAFETY,
            limit_band: 0.1,
            regularization: 1e-8,
            slack_weight: 1e6,
        }
    }
}

impl DamperOptions {
    /// Checks the options, naming the one at fault with the Python names of `plan_dcm`.
    pub fn validate(&self) -> Result<()> {
        let pos = |arg: &'static str, x: f64, unit: &str| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::Domain {
                    arg,
                    reason: format!("must be finite and > 0 ({unit}), got {x}"),
                })
            }
        };
        pos("approach_speed", self.approach_speed, "m/s")?;
        pos("damper_influence", self.influence, "m")?;
        pos("limit_band", self.limit_band, "fraction of the limit")?;
        pos("regularization", self.regularization, "weight")?;
        pos("slack_weight", self.slack_weight, "weight")?;
        if !(self.safety.is_finite() && self.safety >= 0.0 && self.safety < self.influence) {
            return Err(Error::Domain {
                arg: "damper_safety",
                reason: format!(
                    "must be finite, ≥ 0 and < damper_influence = {} m, got {} m",
                    self.influence, self.safety
                ),
            });
        }
        if self.limit_band >= 1.0 {
            return Err(Error::Domain {
                arg: "limit_band",
                reason: format!("must be < 1, got {}", self.limit_band),
            });
        }
        Ok(())
    }

    /// γ = ξ/(d_i − d_s) (1/s), the damper gain.
    pub fn rate(&self) -> f64 {
        self.approach_speed / (self.influence - self.safety)
    }
}

/// What one evaluation of the law found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutcome {
    /// The feasibility slack σ (m/s) used; 0 when the hard problem was solvable.
    pub slack: f64,
    /// Number of obstacle rows and of limit rows in the problem.
    pub obstacle_rows: usize,
    pub limit_rows: usize,
    /// Smallest clearance of the whole backbone from the obstacles, exact (m; +inf without
    /// obstacles).
    pub nearest: f64,
}

/// Buffers of the law for one robot; reuse it across calls.
#[derive(Debug, Clone)]
pub struct WholeArmLaw {
    m: usize,
    kin: Kinematics,
    limits: Vec<f64>,
    qp: DenseQp,
    h: DMatrix<f64>,
    h_slack: DMatrix<f64>,
    g: Vec<f64>,
    /// Rows of C (n values each) and bounds; obstacle rows first.
    c: Vec<f64>,
    b: Vec<f64>,
    /// The same with the slack column.
    cs: Vec<f64>,
    bs: Vec<f64>,
    jt: Vec<[f64; 6]>,
    xs: Vec<f64>,
    /// The held obstacle model: rows ∂d/∂q (n values each), clearances d0 at `held_q`.
    oc: Vec<f64>,
    od: Vec<f64>,
    held_q: Vec<f64>,
    held_nearest: f64,
    /// The clearance table of [`Self::velocity`], every segment's pairs within d_i wanted.
    table: ClearanceTable,
    every_segment: Vec<bool>,
    lengths: Vec<f64>,
    ljac: Vec<f64>,
    /// The factor of JJᵀ + λI of the last damped least squares (6 × 6, identity-padded).
    dls: Option<Cholesky<f64, U6>>,
    /// Rows tried as the active set, and H⁻¹ applied to them (n values each).
    guess: Vec<usize>,
    w_rows: Vec<f64>,
    /// Whether [`Self::violated_rows_active`] is tried before the QP (off in a test that
    /// compares it with the QP).
    shortcut: bool,
}

/// Most rows [`WholeArmLaw::violated_rows_active`] tries as an active set.
const GUESS_ROWS: usize = 6;

impl WholeArmLaw {
    pub fn new(robot: &Robot) -> Self {
        let m = robot.n_segments();
        let n = 2 * m;
        let nt = robot.n_tendons();
        Self {
            m,
            kin: Kinematics::new(m),
            limits: robot.curvature_limits(),
            qp: DenseQp::new(),
            h: DMatrix::zeros(n, n),
            h_slack: DMatrix::zeros(n + 1, n + 1),
            g: vec![0.0; n + 1],
            c: Vec::new(),
            b: Vec::new(),
            cs: Vec::new(),
            bs: Vec::new(),
            jt: vec![[0.0; 6]; n],
            xs: vec![0.0; n + 1],
            oc: Vec::new(),
            od: Vec::new(),
            held_q: vec![0.0; n],
            held_nearest: f64::INFINITY,
            table: ClearanceTable::new(m, 0),
            every_segment: vec![true; m],
            lengths: vec![0.0; nt],
            ljac: vec![0.0; nt * n],
            dls: None,
            guess: Vec::with_capacity(GUESS_ROWS),
            w_rows: Vec::with_capacity(GUESS_ROWS * n),
            shortcut: true,
        }
    }

    /// Rebuilds the law for `robot` unless it was built for a robot of the same segment and
    /// tendon counts and curvature limits: everything else it keeps is scratch space or a
    /// warm start (the planner builds one law per robot and calls [`Self::velocity_held`]).
    fn fit(&mut self, robot: &Robot) {
        let same_sizes = robot.n_segments() == self.m && robot.n_tendons() == self.lengths.len();
        if !(same_sizes && robot.curvature_limits() == self.limits) {
            let shortcut = self.shortcut;
            *self = Self::new(robot);
            self.shortcut = shortcut;
        }
    }

    /// The frames Σ0 … Σm of the last evaluation.
    pub fn frames(&self) -> &[Pose] {
        &self.kin.frames
    }

    /// Evaluates the law at q (curvature coordinates, checked by the caller), with the
    /// obstacle rows computed exactly at q: `task` receives the tip pose and returns the
    /// commanded tip velocity (its first 3 values for a position task, 6 for a pose task
    /// [ṗ; ω], chosen by `pose_task`); q̇ is written to `out`.
    #[allow(clippy::too_many_arguments)]
    pub fn velocity(
        &mut self,
        robot: &Robot,
        q: &[f64],
        obstacles: &[Obstacle],
        options: &DamperOptions,
        pose_task: bool,
        task: impl FnOnce(&Pose) -> [f64; 6],
        out: &mut [f64],
    ) -> Result<LawOutcome> {
        self.fit(robot);
        let mut kin = std::mem::replace(&mut self.kin, Kinematics::new(0));
        let res = kin.update(robot, q, Coordinates::Curvature).and_then(|_| {
            // the planner's path: the clearance table at q, its exact pairs held
            let mut table = std::mem::take(&mut self.table);
            table.update(
                robot,
                q,
                Coordinates::Curvature,
                &kin.frames,
                obstacles,
                options.influence,
                &self.every_segment,
            );
            let held = self.hold_closest(robot, q, table.exact(), options);
            self.table = table;
            held?;
            let xd = task(kin.tip());
            self.velocity_held(robot, &kin, q, options, pose_task, &xd, out)
        });
        self.kin = kin;
        res
    }

    /// Evaluates the law at q with the kinematics `kin` of q (twist columns and frames, e.g.
    /// the planner's workspace) and the held obstacle rows; `xd` is the commanded tip
    /// velocity (3 or 6 values used, by `pose_task`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn velocity_held(
        &mut self,
        robot: &Robot,
        kin: &Kinematics,
        q: &[f64],
        options: &DamperOptions,
        pose_task: bool,
        xd: &[f64; 6],
        out: &mut [f64],
    ) -> Result<LawOutcome> {
        let n = 2 * self.m;
        let task_rows = if pose_task { 6 } else { 3 };
        self.tip_jacobian(kin);
        self.c.clear();
        self.b.clear();
        let span = options.influence - options.safety;
        for (k, &d0) in self.od.iter().enumerate() {
            let row = &self.oc[k * n..(k + 1) * n];
            let d = d0
                + row
                    .iter()
                    .zip(q.iter().zip(&self.held_q))
                    .map(|(r, (a, b))| r * (a - b))
                    .sum::<f64>();
            self.c.extend_from_slice(row);
            self.b
                .push(-options.approach_speed * (d - options.safety) / span);
        }
        let obstacle_rows = self.b.len();
        self.limit_rows(robot, q, options)?;
        let limit_rows = self.b.len() - obstacle_rows;
        let mut outcome = LawOutcome {
            slack: 0.0,
            obstacle_rows,
            limit_rows,
            nearest: self.held_nearest,
        };
        // the unconstrained optimum, when it satisfies every row, is the solution (KKT with
        // all multipliers 0); it needs only the r × r system of the tip task
        let solved = self.damped_least_squares(xd, task_rows, options, &mut out[..n]);
        let feasible = solved
            && (0..self.b.len()).all(|k| {
                let row = &self.c[k * n..(k + 1) * n];
                let s: f64 = row.iter().zip(out.iter()).map(|(a, x)| a * x).sum();
                s >= self.b[k]
            });
        // else the QP's active set is often the rows that velocity violates: try that first
        if feasible
            || (solved
                && self.shortcut
                && self.violated_rows_active(task_rows, options, &mut out[..n]))
        {
            return Ok(outcome);
        }
        self.objective(xd, task_rows, options);
        match self
            .qp
            .solve(&self.h, &self.g[..n], &self.c, &self.b, &mut out[..n])
        {
            QpStatus::Solved => return Ok(outcome),
            QpStatus::Infeasible | QpStatus::IterationLimit => {}
            QpStatus::NotConvex => return Err(not_convex()),
        }
        outcome.slack = self.solve_with_slack(obstacle_rows, options, out)?;
        Ok(outcome)
    }

    /// The tip's hybrid Jacobian columns (E16) [ṗ; ω] from the twist columns.
    fn tip_jacobian(&mut self, kin: &Kinematics) {
        let tip = kin.tip().p;
        for c in 0..2 * self.m {
            let p = kin.hybrid_position_col(c, &tip);
            let w = &kin.cols[c];
            self.jt[c] = [p[0], p[1], p[2], w[3], w[4], w[5]];
        }
    }

    /// q̇ = (JᵀJ + λI)⁻¹Jᵀẋ = Jᵀ(JJᵀ + λI)⁻¹ẋ, by the r × r Cholesky of the latter; false
    /// if that failed (non-finite entries), leaving the work to the QP and its checks.
    fn damped_least_squares(
        &mut self,
        xd: &[f64; 6],
        rows: usize,
        options: &DamperOptions,
        out: &mut [f64],
    ) -> bool {
        if rows == 6 {
            self.damped_least_squares_r::<6>(xd, options, out)
        } else {
            self.damped_least_squares_r::<3>(xd, options, out)
        }
    }

    /// The QP's solution when its active set is the rows the damped least-squares velocity
    /// x0 (in `out`) violates, found without the QP: with A those rows, x = x0 + H⁻¹A ᵀμ and
    /// (A H⁻¹Aᵀ) μ = b_A − A x0, H⁻¹ applied through the r × r factor of the least squares
    /// (Woodbury: H⁻¹ = (I − Jᵀ(JJᵀ + λI)⁻¹J)/λ). If μ ≥ 0 and x satisfies every row, x is
    /// the optimum (the KKT conditions of the strictly convex QP hold, and they determine it);
    /// it is written to `out` and true returned. Otherwise `out` is left as it was.
    fn violated_rows_active(
        &mut self,
        rows: usize,
        options: &DamperOptions,
        out: &mut [f64],
    ) -> bool {
        let n = 2 * self.m;
        let Some(chol) = self.dls.as_ref() else {
            return false;
        };
        let lambda = options.regularization;
        self.guess.clear();
        for k in 0..self.b.len() {
            let row = &self.c[k * n..(k + 1) * n];
            let s: f64 = row.iter().zip(out.iter()).map(|(a, x)| a * x).sum();
            if s < self.b[k] {
                if self.guess.len() == GUESS_ROWS {
                    return false;
                }
                self.guess.push(k);
            }
        }
        let k = self.guess.len();
        // W = H⁻¹Aᵀ, column by column
        self.w_rows.resize(k * n, 0.0);
        for (a, &row) in self.guess.iter().enumerate() {
            let c = &self.c[row * n..(row + 1) * n];
            let mut t = Vector6::zeros();
            for (col, x) in self.jt[..n].iter().zip(c) {
                for r in 0..rows {
                    t[r] += col[r] * x;
                }
            }
            let t = chol.solve(&t);
            for (j, (col, x)) in self.jt[..n].iter().zip(c).enumerate() {
                let mut v = 0.0;
                for r in 0..rows {
                    v += col[r] * t[r];
                }
                self.w_rows[a * n + j] = (x - v) / lambda;
            }
        }
        // M = A W (k × k, padded with the identity), right-hand side b_A − A x0
        let mut m = Matrix6::<f64>::identity();
        let mut rhs = Vector6::zeros();
        for (a, &ra) in self.guess.iter().enumerate() {
            let ca = &self.c[ra * n..(ra + 1) * n];
            for b in 0..k {
                let wb = &self.w_rows[b * n..(b + 1) * n];
                m[(a, b)] = ca.iter().zip(wb).map(|(x, y)| x * y).sum();
            }
            rhs[a] = self.b[ra] - ca.iter().zip(out.iter()).map(|(x, y)| x * y).sum::<f64>();
        }
        let Ok(mc) = checked_cholesky(m, 0.0) else {
            return false;
        };
        let mu = mc.solve(&rhs);
        if !(0..k).all(|a| mu[a] >= 0.0) {
            return false;
        }
        let x = &mut self.xs[..n];
        x.copy_from_slice(out);
        for a in 0..k {
            for (xj, wj) in x.iter_mut().zip(&self.w_rows[a * n..(a + 1) * n]) {
                *xj += mu[a] * wj;
            }
        }
        let feasible = (0..self.b.len()).all(|r| {
            let row = &self.c[r * n..(r + 1) * n];
            let s: f64 = row.iter().zip(x.iter()).map(|(a, v)| a * v).sum();
            let scale = 1f64.max(self.b[r].abs()).max(
                row.iter().map(|a| a * a).sum::<f64>().sqrt()
                    * x.iter().map(|v| v * v).sum::<f64>().sqrt(),
            );
            s - self.b[r] >= -FEASIBILITY_RTOL * scale
        });
        if feasible && x.iter().all(|v| v.is_finite()) {
            out.copy_from_slice(x);
        }
        feasible
    }

    /// [`Self::damped_least_squares`] for R task rows (fixed sizes: the loops unroll).
    fn damped_least_squares_r<const R: usize>(
        &mut self,
        xd: &[f64; 6],
        options: &DamperOptions,
        out: &mut [f64],
    ) -> bool {
        let jt = &self.jt[..2 * self.m];
        // the lower triangle of JJᵀ, summed column by column (in column order, as a dot
        // product per entry would)
        let mut acc = [[0.0f64; R]; R];
        for col in jt {
            for i in 0..R {
                for j in 0..=i {
                    acc[i][j] += col[i] * col[j];
                }
            }
        }
        // unused rows of a position task are an identity block with a zero right-hand side
        let mut g = Matrix6::<f64>::identity();
        for i in 0..R {
            for j in 0..=i {
                g[(i, j)] = acc[i][j];
                g[(j, i)] = acc[i][j];
            }
            g[(i, i)] += options.regularization;
        }
        let mut y = Vector6::zeros();
        y.as_mut_slice()[..R].copy_from_slice(&xd[..R]);
        let Ok(ch) = checked_cholesky(g, 0.0) else {
            return false;
        };
        let y = ch.solve(&y);
        self.dls = Some(ch);
        for (o, col) in out.iter_mut().zip(jt) {
            let mut v = 0.0;
            for r in 0..R {
                v += col[r] * y[r];
            }
            *o = v;
        }
        out.iter().all(|v| v.is_finite())
    }

    /// H = JᵀJ + λI and g = −Jᵀẋ from the tip Jacobian of [`Self::tip_jacobian`].
    fn objective(&mut self, xd: &[f64; 6], rows: usize, options: &DamperOptions) {
        if rows == 6 {
            self.objective_r::<6>(xd, options);
        } else {
            self.objective_r::<3>(xd, options);
        }
    }

    /// [`Self::objective`] for R task rows.
    fn objective_r<const R: usize>(&mut self, xd: &[f64; 6], options: &DamperOptions) {
        let n = 2 * self.m;
        let dot = |a: &[f64; 6], b: &[f64; 6]| {
            let mut v = 0.0;
            for r in 0..R {
                v += a[r] * b[r];
            }
            v
        };
        for i in 0..n {
            let ji = &self.jt[i];
            self.g[i] = -dot(ji, xd);
            for j in 0..=i {
                let v = dot(ji, &self.jt[j]);
                self.h[(i, j)] = v;
                self.h[(j, i)] = v;
            }
            self.h[(i, i)] += options.regularization;
        }
    }

    /// Holds the obstacle rows ∂d/∂q and clearances d of closest approaches computed exactly
    /// at q (a [`ClearanceTable`] that evaluated every pair whose lower bound is below d_i):
    /// until the next call, [`Self::velocity_held`] uses them with the first-order clearance
    /// d(q') = d(q) + (∂d/∂q)(q' − q) (the closest points held, as the planner holds them over
    /// one integration substep). `closest` must hold every (segment, obstacle) pair with
    /// clearance < d_i, segment by segment, obstacle by obstacle ([`ClearanceTable::exact`]).
    /// Returns the smallest clearance among them.
    pub(crate) fn hold_closest<'c>(
        &mut self,
        robot: &Robot,
        q: &[f64],
        closest: impl IntoIterator<Item = &'c Closest>,
        options: &DamperOptions,
    ) -> Result<f64> {
        self.oc.clear();
        self.od.clear();
        self.held_q.copy_from_slice(q);
        let mut nearest = f64::INFINITY;
        for cl in closest {
            nearest = nearest.min(cl.clearance);
            if cl.clearance < options.influence {
                self.push_obstacle_row(robot, q, cl)?;
            }
        }
        self.held_nearest = nearest;
        Ok(nearest)
    }

    /// Appends the row ∂d/∂q and the clearance d of one closest approach to the held model.
    fn push_obstacle_row(&mut self, robot: &Robot, q: &[f64], cl: &Closest) -> Result<()> {
        let n = 2 * self.m;
        // ḋ = nᵀ(v_c + ω_c × p) = nᵀv_c + (p × n)ᵀω_c for the twist columns up to s
        let start = self.oc.len();
        self.oc.resize(start + n, 0.0);
        let row = &mut self.oc[start..start + n];
        let (nrm, p) = (cl.normal, cl.point);
        let pxn: Vector3<f64> = p.cross(&nrm);
        robot.visit_chain::<true>(
            q,
            Coordinates::Curvature,
            robot.convention(),
            cl.segment,
            cl.sigma,
            |c, x| {
                row[c] = nrm[0] * x[0]
                    + nrm[1] * x[1]
                    + nrm[2] * x[2]
                    + pxn[0] * x[3]
                    + pxn[1] * x[4]
                    + pxn[2] * x[5]
            },
            |_, _| {},
        )?;
        self.od.push(cl.clearance);
        Ok(())
    }

    /// Adds the curvature and stroke dampers whose margin is inside its band.
    fn limit_rows(&mut self, robot: &Robot, q: &[f64], options: &DamperOptions) -> Result<()> {
        let n = 2 * self.m;
        let rate = options.rate();
        for (i, &lim) in self.limits.iter().enumerate() {
            let (kx, ky) = (q[2 * i], q[2 * i + 1]);
            // |κ| of a checked q is far inside the float range: no need for hypot's scaling
            let kappa = (kx * kx + ky * ky).sqrt();
            let margin = lim - kappa;
            if !(lim.is_finite() && margin < options.limit_band * lim && kappa > 0.0) {
                continue;
            }
            // ḣ = −κ̂ᵀ(κ̇x, κ̇y) ≥ −γ h
            let start = self.c.len();
            self.c.resize(start + n, 0.0);
            self.c[start + 2 * i] = -kx / kappa;
            self.c[start + 2 * i + 1] = -ky / kappa;
            self.b.push(-rate * margin);
        }
        if !robot.has_stroke_limits() {
            return Ok(());
        }
        robot.tendon_lengths_into(
            q,
            Coordinates::Curvature,
            Reference::Base,
            &mut self.lengths,
        )?;
        robot.tendon_length_jacobian_into(
            q,
            Coordinates::Curvature,
            Reference::Base,
            &mut self.ljac,
        )?;
        for (i, seg) in robot.segments().iter().enumerate() {
            let Some((lo, hi)) = seg.stroke() else {
                continue;
            };
            let band = options.limit_band * (hi - lo);
            let straight = robot.arc_start(i + 1);
            for j in robot.tendon_range(i) {
                let change = self.lengths[j] - straight;
                let grad = &self.ljac[j * n..(j + 1) * n];
                // hi − Δ ≥ 0: −∇Δ q̇ ≥ −γ(hi − Δ); Δ − lo ≥ 0: ∇Δ q̇ ≥ −γ(Δ − lo)
                for (sign, margin) in [(-1.0, hi - change), (1.0, change - lo)] {
                    if margin < band {
                        self.c.extend(grad.iter().map(|g| sign * g));
                        self.b.push(-rate * margin);
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves again with a slack σ ≥ 0 on every obstacle row; returns σ and writes q̇.
    fn solve_with_slack(
        &mut self,
        obstacle_rows: usize,
        options: &DamperOptions,
        out: &mut [f64],
    ) -> Result<f64> {
        let n = 2 * self.m;
        let n1 = n + 1;
        self.h_slack.fill(0.0);
        self.h_slack.view_mut((0, 0), (n, n)).copy_from(&self.h);
        self.h_slack[(n, n)] = options.slack_weight;
        self.g[n] = 0.0;
        let rows = self.b.len();
        self.cs.clear();
        self.bs.clear();
        for r in 0..rows {
            self.cs.extend_from_slice(&self.c[r * n..(r + 1) * n]);
            self.cs.push(if r < obstacle_rows { 1.0 } else { 0.0 });
            self.bs.push(self.b[r]);
        }
        // σ ≥ 0
        self.cs.extend(std::iter::repeat_n(0.0, n));
        self.cs.push(1.0);
        self.bs.push(0.0);
        match self.qp.solve(
            &self.h_slack,
            &self.g[..n1],
            &self.cs,
            &self.bs,
            &mut self.xs,
        ) {
            QpStatus::Solved => {
                out[..n].copy_from_slice(&self.xs[..n]);
                Ok(self.xs[n].max(0.0))
            }
            QpStatus::NotConvex => Err(not_convex()),
            // the limit rows alone are satisfied by q̇ = 0 inside the limits; outside them
            // (after a saturation) no velocity may satisfy them: stand still and report it
            QpStatus::Infeasible | QpStatus::IterationLimit => {
                out[..n].fill(0.0);
                Ok(f64::INFINITY)
            }
        }
    }
}

fn not_convex() -> Error {
    Error::Singular {
        arg: "damping",
        reason: "the velocity QP of method 'qp' is not strictly convex (|J q̇ − ẋ|² + λ|q̇|² \
                 with λ = damping² too small); use damping > 0"
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Convention, JacobianKind, Segment};
    use crate::obstacles::{min_clearance, LocalArc};
    use crate::robot::Point;

    fn robot(m: usize, kmax: Option<f64>) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.1, 0.008, None, None, Some(0.012), kmax).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    /// A law used for a second robot of the same segment count applies the second robot's
    /// curvature limits: near robot b's limit (10 1/m) the curvature damper slows the
    /// outward motion exactly as a fresh law for b does, although robot a (limit 30 1/m)
    /// came first.
    #[test]
    fn a_second_robot_with_the_same_segment_count_gets_its_own_limits() {
        let (a, b) = (robot(2, Some(30.0)), robot(2, Some(10.0)));
        let o = DamperOptions::default();
        let q = [9.9, 0.0, 9.9, 0.0];
        let run = |law: &mut WholeArmLaw, r: &Robot| {
            let mut out = [0.0; 4];
            law.velocity(
                r,
                &q,
                &[],
                &o,
                false,
                |_| [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &mut out,
            )
            .unwrap();
            // a tip velocity that bends the arm further: the damper must hold κ below 10
            let mut out = [0.0; 4];
            law.velocity(
                r,
                &q,
                &[],
                &o,
                false,
                |_| [0.05, 0.0, -0.01, 0.0, 0.0, 0.0],
                &mut out,
            )
            .unwrap();
            out
        };
        let fresh_a = run(&mut WholeArmLaw::new(&a), &a);
        let fresh_b = run(&mut WholeArmLaw::new(&b), &b);
        assert!(
            (0..4).any(|i| (fresh_a[i] - fresh_b[i]).abs() > 1e-6),
            "the limits must matter here: {fresh_a:?} vs {fresh_b:?}"
        );
        let mut law = WholeArmLaw::new(&a);
        run(&mut law, &a);
        let reused = run(&mut law, &b);
        for i in 0..4 {
            assert!(
                (reused[i] - fresh_b[i]).abs() <= 1e-12,
                "{reused:?} vs {fresh_b:?}"
            );
        }
    }

    /// The active-set shortcut gives the QP's solution: on random configurations, tip
    /// velocities and obstacles near the arm (pose and position tasks), every velocity the
    /// shortcut returns equals the full QP's to 1e-9 of its norm, and the shortcut is taken
    /// in a good share of the constrained cases.
    #[test]
    fn violated_rows_shortcut_equals_the_qp() {
        use crate::math::SplitMix64;
        let r = robot(5, Some(20.0));
        let o = DamperOptions::default();
        let mut g = SplitMix64::new(11);
        let (mut constrained, mut taken) = (0, 0);
        for case in 0..400 {
            let q: Vec<f64> = (0..10).map(|_| g.uniform_in(-6.0, 6.0)).collect();
            let pose = case % 2 == 0;
            let xd: [f64; 6] = std::array::from_fn(|_| g.uniform_in(-0.05, 0.05));
            let frames = r.frames(&q, Coordinates::Curvature).unwrap();
            // 1–3 spheres 5–25 mm from backbone points
            let obs: Vec<Obstacle> = (0..1 + case % 3)
                .map(|_| {
                    let k = 1 + (g.next_u64() % 5) as usize;
                    let p = frames[k].p + g.direction() * g.uniform_in(0.02, 0.04);
                    Obstacle::sphere([p[0], p[1], p[2]], 0.01).unwrap()
                })
                .collect();
            let mut out = [[0.0; 10]; 2];
            let mut used = [0usize; 2];
            for (k, shortcut) in [true, false].into_iter().enumerate() {
                let mut law = WholeArmLaw::new(&r);
                law.shortcut = shortcut;
                let res = law.velocity(&r, &q, &obs, &o, pose, |_| xd, &mut out[k]);
                let Ok(res) = res else { continue };
                used[k] = res.obstacle_rows + res.limit_rows;
            }
            let (a, b) = (out[0], out[1]);
            let norm = b.iter().map(|x| x * x).sum::<f64>().sqrt();
            let diff = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt();
            assert!(
                diff <= 1e-9 * norm.max(1e-12),
                "case {case}: {a:?} vs {b:?}"
            );
            // a constrained case: the unconstrained velocity was not the answer
            let mut law = WholeArmLaw::new(&r);
            let mut free = [0.0; 10];
            law.velocity(&r, &q, &[], &o, pose, |_| xd, &mut free).ok();
            if used[1] > 0 && free != b {
                constrained += 1;
                let mut probe = WholeArmLaw::new(&r);
                probe
                    .velocity(&r, &q, &obs, &o, pose, |_| xd, &mut [0.0; 10])
                    .ok();
                if probe.qp.iterations() == 0 {
                    taken += 1;
                }
            }
        }
        assert!(constrained >= 50, "{constrained} constrained cases");
        assert!(
            taken * 4 >= constrained,
            "shortcut taken {taken} of {constrained}"
        );
    }

    #[test]
    fn free_space_is_damped_least_squares() {
        // no obstacle, no limit in reach: q̇ = (JᵀJ + λI)⁻¹Jᵀẋ (an independent formula)
        let r = robot(4, None);
        let q = [3.0, 0.5, 3.0, -1.0, 2.0, 0.3, 2.0, 0.1];
        let mut law = WholeArmLaw::new(&r);
        let o = DamperOptions::default();
        let mut out = [0.0; 8];
        let xd = [0.01, -0.02, 0.005, 0.0, 0.0, 0.0];
        let res = law
            .velocity(&r, &q, &[], &o, false, |_| xd, &mut out)
            .unwrap();
        assert_eq!((res.obstacle_rows, res.limit_rows, res.slack), (0, 0, 0.0));
        let mut j = vec![0.0; 48];
        r.jacobian_into(
            &q,
            Coordinates::Curvature,
            Point::Frame(4),
            JacobianKind::Hybrid,
            &mut j,
        )
        .unwrap();
        let jp = DMatrix::from_row_slice(6, 8, &j).rows(0, 3).into_owned();
        let hm = jp.transpose() * &jp + DMatrix::identity(8, 8) * o.regularization;
        let rhs = jp.transpose() * nalgebra::DVector::from_column_slice(&xd[..3]);
        let want = hm.lu().solve(&rhs).unwrap();
        for k in 0..8 {
            assert!((out[k] - want[k]).abs() < 1e-9 * want.amax(), "{k}");
        }
    }

    #[test]
    fn damper_rows_are_the_clearance_rate() {
        // the row of a sphere near segment 3 predicts the clearance change (finite difference)
        let r = robot(4, None);
        let q = [3.0, 0.5, 3.0, -1.0, 2.0, 0.3, 2.0, 0.1];
        let frames = r.frames(&q, Coordinates::Curvature).unwrap();
        let la = LocalArc::new(q[4], q[5], 0.1);
        let p = frames[2].p + frames[2].r * la.point(0.05).0;
        let centre = p + Vector3::new(0.03, 0.0, 0.0);
        let obs = [Obstacle::sphere(centre.into(), 0.005).unwrap()];
        let mut law = WholeArmLaw::new(&r);
        let o = DamperOptions::default();
        let mut out = [0.0; 8];
        let res = law
            .velocity(&r, &q, &obs, &o, false, |_| [0.0; 6], &mut out)
            .unwrap();
        assert!(res.obstacle_rows >= 1);
        let d0 = min_clearance(&r, &q, Coordinates::Curvature, &obs)
            .unwrap()
            .unwrap()
            .1;
        // the row of the closest segment
        let row_of = |seg: usize| {
            let mut k = 0;
            for i in 0..4 {
                let c = obs[0]
                    .closest_to_segment(&r, &q, Coordinates::Curvature, i)
                    .unwrap();
                if c.clearance < o.influence {
                    if i == seg {
                        return k;
                    }
                    k += 1;
                }
            }
            panic!("no row")
        };
        let k = row_of(d0.segment);
        let row = &law.oc[k * 8..(k + 1) * 8];
        for dir in 0..8 {
            let h = 1e-6;
            let mut qp = q;
            qp[dir] += h;
            let mut qm = q;
            qm[dir] -= h;
            let f = |x: &[f64]| {
                min_clearance(&r, x, Coordinates::Curvature, &obs)
                    .unwrap()
                    .unwrap()
                    .1
                    .clearance
            };
            let fd = (f(&qp) - f(&qm)) / (2.0 * h);
            assert!(
                (fd - row[dir]).abs() < 1e-6,
                "column {dir}: {fd} vs {}",
                row[dir]
            );
        }
        let want = -o.approach_speed * (d0.clearance - o.safety) / (o.influence - o.safety);
        assert!((law.b[k] - want).abs() < 1e-15);
    }

    /// The planner's path through the law: rows held from closest approaches computed
    /// elsewhere (`hold_closest`, here `Obstacle::closest_to_segment` per pair) and evaluated
    /// with given kinematics (`velocity_held`). At the holding q it gives the velocity of
    /// [`WholeArmLaw::velocity`]; that velocity keeps every damper by the exact clearance
    /// (central difference of `closest_to_segment` along q̇); and away from the holding q the
    /// held clearance is the first-order d(q) + (∂d/∂q)(q' − q) of the exact one.
    #[test]
    fn held_rows_path_is_the_law_and_keeps_the_dampers() {
        let r = robot(4, None);
        let q = [3.0, 0.5, 3.0, -1.0, 2.0, 0.3, 2.0, 0.1];
        let frames = r.frames(&q, Coordinates::Curvature).unwrap();
        let la = LocalArc::new(q[4], q[5], 0.1);
        let p3 = frames[2].p + frames[2].r * la.point(0.05).0;
        let la2 = LocalArc::new(q[2], q[3], 0.1);
        let p2 = frames[1].p + frames[1].r * la2.point(0.06).0;
        let obs = [
            Obstacle::sphere((p3 + Vector3::new(0.02, 0.0, 0.0)).into(), 0.004).unwrap(),
            Obstacle::capsule(
                (p2 + Vector3::new(0.0, 0.018, -0.01)).into(),
                (p2 + Vector3::new(0.0, 0.018, 0.01)).into(),
                0.003,
            )
            .unwrap(),
        ];
        let o = DamperOptions::default();
        // the tip pushed toward both obstacles, fast enough for the dampers to bind
        let xd = [0.3, 0.3, 0.0, 0.0, 0.0, 0.0];
        let mut law = WholeArmLaw::new(&r);
        let mut want = [0.0; 8];
        let res = law
            .velocity(&r, &q, &obs, &o, false, |_| xd, &mut want)
            .unwrap();
        assert!(res.obstacle_rows >= 2, "{res:?}");
        let (rr, oo) = (&r, &obs);
        let closest = |x: &[f64]| -> Vec<Closest> {
            let mut v = Vec::new();
            for i in 0..4 {
                for ob in oo {
                    v.push(
                        ob.closest_to_segment(rr, x, Coordinates::Curvature, i)
                            .unwrap(),
                    );
                }
            }
            v
        };
        let pairs = closest(&q);
        let mut held = WholeArmLaw::new(&r);
        held.hold_closest(&r, &q, pairs.iter(), &o).unwrap();
        let mut kin = Kinematics::new(4);
        kin.update(&r, &q, Coordinates::Curvature).unwrap();
        let mut got = [0.0; 8];
        let out = held
            .velocity_held(&r, &kin, &q, &o, false, &xd, &mut got)
            .unwrap();
        assert_eq!(out.obstacle_rows, res.obstacle_rows);
        let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for k in 0..8 {
            assert!(
                (got[k] - want[k]).abs() < 1e-9 * scale,
                "{k}: {got:?} vs {want:?}"
            );
        }
        // the velocity is not the unconstrained one: the dampers bind
        let mut free = [0.0; 8];
        WholeArmLaw::new(&r)
            .velocity(&r, &q, &[], &o, false, |_| xd, &mut free)
            .unwrap();
        assert!((0..8).any(|k| (free[k] - got[k]).abs() > 1e-3 * scale));
        // every damper holds by the exact clearance's rate along q̇
        let span = o.influence - o.safety;
        let h = 1e-7;
        let shifted = |t: f64| -> Vec<f64> { (0..8).map(|k| q[k] + t * got[k]).collect() };
        let (plus, minus) = (closest(&shifted(h)), closest(&shifted(-h)));
        for (k, c) in pairs.iter().enumerate() {
            if c.clearance >= o.influence {
                continue;
            }
            let rate = (plus[k].clearance - minus[k].clearance) / (2.0 * h);
            let bound = -o.approach_speed * (c.clearance - o.safety) / span;
            assert!(rate >= bound - 1e-6, "pair {k}: ḋ = {rate} < {bound}");
        }
        // held away from q: the first-order clearance of the exact one
        let dq = [1e-3, -2e-3, 1e-3, 5e-4, -1e-3, 2e-3, 1e-3, -5e-4];
        let q2: Vec<f64> = (0..8).map(|k| q[k] + dq[k]).collect();
        kin.update(&r, &q2, Coordinates::Curvature).unwrap();
        held.velocity_held(&r, &kin, &q2, &o, false, &xd, &mut got)
            .unwrap();
        let exact = closest(&q2);
        let mut row = 0;
        for (k, c) in pairs.iter().enumerate() {
            if c.clearance >= o.influence {
                continue;
            }
            let d_held = o.safety - held.b[row] * span / o.approach_speed;
            // first order: far closer to the exact clearance at q2 than the value held at q
            let (err1, err0) = (
                (d_held - exact[k].clearance).abs(),
                (c.clearance - exact[k].clearance).abs(),
            );
            assert!(
                err1 < 1e-6 && err1 < 0.1 * err0,
                "pair {k}: held {d_held}, exact {}, at q {}",
                exact[k].clearance,
                c.clearance
            );
            row += 1;
        }
    }

    /// RK4 with the law on a quintic line, `sub` substeps per sample; returns (max tip error,
    /// min clearance, max slack).
    fn integrate(
        r: &Robot,
        q0: &[f64],
        dir: Vector3<f64>,
        (law_obs, obs): (&[Obstacle], &[Obstacle]),
        samples: usize,
        sub: usize,
    ) -> (f64, f64, f64) {
        let o = DamperOptions::default();
        let mut law = WholeArmLaw::new(r);
        let n = q0.len();
        let p0 = r.frames(q0, Coordinates::Curvature).unwrap()[r.n_segments()].p;
        let dur = 10.0;
        let law_at = |u: f64| {
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / dur;
            (p0 + dir * s, dir * ds)
        };
        let mut q = q0.to_vec();
        let (mut err, mut clear, mut slack) = (0.0f64, f64::INFINITY, 0.0f64);
        let h = dur / ((samples - 1) * sub) as f64;
        let f = |t: f64, q: &[f64], out: &mut [f64], law: &mut WholeArmLaw| {
            let (pd, vd) = law_at(t / dur);
            let res = law
                .velocity(
                    r,
                    q,
                    law_obs,
                    &o,
                    false,
                    |tip| {
                        let v = vd + (pd - tip.p) * 5.0;
                        [v[0], v[1], v[2], 0.0, 0.0, 0.0]
                    },
                    out,
                )
                .unwrap();
            res.slack
        };
        let (mut k1, mut k2, mut k3, mut k4, mut qs) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        for step in 0..(samples - 1) * sub {
            let t = step as f64 * h;
            slack = slack.max(f(t, &q, &mut k1, &mut law));
            (0..n).for_each(|c| qs[c] = q[c] + 0.5 * h * k1[c]);
            f(t + 0.5 * h, &qs, &mut k2, &mut law);
            (0..n).for_each(|c| qs[c] = q[c] + 0.5 * h * k2[c]);
            f(t + 0.5 * h, &qs, &mut k3, &mut law);
            (0..n).for_each(|c| qs[c] = q[c] + h * k3[c]);
            f(t + h, &qs, &mut k4, &mut law);
            (0..n).for_each(|c| q[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]));
            let tip = r.frames(&q, Coordinates::Curvature).unwrap()[r.n_segments()].p;
            err = err.max((tip - law_at((t + h) / dur).0).norm());
            if let Some((_, c)) = min_clearance(r, &q, Coordinates::Curvature, obs).unwrap() {
                clear = clear.min(c.clearance);
            }
        }
        (err, clear, slack)
    }

    #[test]
    fn avoids_a_sphere_beside_a_middle_segment_while_tracking() {
        // issue scene: 4 segments, q0 = [3,0, 3,0, 2,0, 2,0], tip 5 cm along +y; a sphere beside
        // segment 2 where the tip-only plan passes
        let r = robot(4, Some(30.0));
        let q0 = [3.0, 0.0, 3.0, 0.0, 2.0, 0.0, 2.0, 0.0];
        let dir = Vector3::new(0.0, 0.05, 0.0);
        let (e_free, _, _) = integrate(&r, &q0, dir, (&[], &[]), 501, 1);
        assert!(e_free < 1e-4, "{e_free}");
        // where does the tip-only motion put the middle of segment 2 at the end?
        let frames0 = r.frames(&q0, Coordinates::Curvature).unwrap();
        let mid = frames0[1].p + frames0[1].r * LocalArc::new(3.0, 0.0, 0.1).point(0.05).0;
        let obs = [Obstacle::sphere((mid + Vector3::new(0.0, 0.03, 0.0)).into(), 0.01).unwrap()];
        // the tip-only plan collides
        let (_, c_free, _) = integrate(&r, &q0, dir, (&[], &obs), 501, 1);
        assert!(c_free < 0.0, "tip-only clearance {c_free}");
        let (e, c, s) = integrate(&r, &q0, dir, (&obs, &obs), 501, 1);
        assert!(c > 0.0, "clearance {c}");
        assert!(e < 1e-3, "tip error {e}");
        assert_eq!(s, 0.0);
    }
}

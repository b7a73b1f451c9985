//! One step of the dynamic coordination method (DCM, §IV, eq 56), corrected per ERRATA E15,
//! E16, E18 and C.6.
//!
//! * The primary task is the tip: a position task ẋ = ṗ_m (3 rows) or a pose task
//!   ẋ = [ṗ_m; ω_m] (6 rows), always with the **hybrid** Jacobian rows (E16): ṗ is the velocity
//!   of the tip point and ω the angular velocity, both in base-frame components.
//! * Characteristic point k (1 ≤ k ≤ m−1) is the origin of frame Σk; J_k is its 3 × 2k hybrid
//!   position Jacobian, zero-padded to 2m columns (C.6).
//! * J⁺ = Jᵀ(JJᵀ + d²I)⁻¹ (E15). It is never formed: JJᵀ + d²I is factored by Cholesky and
//!   solved (nalgebra `Cholesky`, fixed-size on the stack for the R × R tip and 3 × 3 point
//!   Gram matrices). d = 0 is the exact Moore–Penrose inverse and needs full row rank; a
//!   singular (or numerically singular: a pivot L_jj² ≤ 1e-13 · max G_ii) JJᵀ then gives
//!   [`Error::Singular`] naming `damping` (S6, S7).
//! * A point at k = 1 has a tall 3 × 2 J_1, so J_1J_1ᵀ is always singular; its pseudo-inverse
//!   uses the identical column form (J_1ᵀJ_1 + d²I)⁻¹J_1ᵀ, at d = 0 the Moore–Penrose
//!   (J_1ᵀJ_1)⁻¹J_1ᵀ of a full-column-rank J_1.
//! * Task priority: J_s N may be row-rank-deficient (a k = 1 point, or 3s > the rank the tip
//!   leaves). Its solve is the only one that never refuses: when the stack is rank-deficient
//!   by structure (at d = 0) or the Cholesky test fails, a rank-revealing QR of (J_s N)ᵀ gives
//!   the minimum-norm least-squares solution (directions with σ² ≲ 1e-13 σ_max² dropped;
//!   [`crate::math::min_norm_solve`], not nalgebra's SVD, which loses digits on some of these
//!   matrices). The result is projected into N(J), so the tip task stays
//!   exact; only the (infeasible part of the) point task is approximated. The planner damps
//!   that solve more strongly, relative to ‖J_s N‖_F ([`DcmRequest::point_damping`]), so
//!   that nearly infeasible point directions do not make its motion stiff.
//!
//! Two methods:
//!
//! * [`Method::Paper`]: eq (56), θ̇ = J⁺ẋ + (I − J⁺J)·Σ α_k J_k⁺ Ṗ_k. The characteristic points
//!   do **not** follow Ṗ_k in general (E18); only the projection onto the null space is used.
//! * [`Method::TaskPriority`] (E18): θ̇ = J⁺ẋ + (J_s N)⁺(ẋ_s − J_s J⁺ẋ) with N = I − J⁺J.
//!   Several points are **stacked**, not applied sequentially: J_s = [J_k1; J_k2; …] (3s rows)
//!   and ẋ_s = [α_k1 Ṗ_k1; …]. All points then have the same priority (below the tip) and, when
//!   J_s N has full row rank and d = 0, every point realises α_k Ṗ_k exactly. A point with
//!   α_k = 0 is dropped from the stack, so that, as in the paper's feature (4), a zero scale
//!   factor removes its task (rather than pinning the point).
//!
//! Both satisfy J θ̇ = ẋ exactly when d = 0 and J has full row rank, for any α and points,
//! because the secondary term lies in the null space of J: J(I − J⁺J)v = 0.
//!
//! The hot path is [`DcmWorkspace::step`]: it allocates nothing after the workspace exists.
//! [`dcm_step`] uses a thread-local workspace, so repeated calls do not allocate either.

// The small dense kernels index several arrays in lockstep.
#![allow(clippy::needless_range_loop)]

use crate::error::{check_finite, check_len, Error, Result};
use crate::kinematics::Kinematics;
use crate::math::{checked_cholesky, min_norm_solve, SINGULAR_RTOL};
use crate::model::Coordinates;
use crate::robot::{Pose, Robot};
use nalgebra::allocator::Allocator;
use nalgebra::{
    Cholesky, DMatrix, DVector, DVectorViewMut, DefaultAllocator, Dim, Dyn, Matrix2, Matrix3,
    OMatrix, SMatrix, SVector, Vector2, Vector3, U3, U6,
};
use std::cell::RefCell;

pub use crate::model::Task;

/// How the characteristic points enter the solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Eq (56) with E15/E16 corrections: null-space projection of Σ α_k J_k⁺ Ṗ_k.
    Paper,
    /// Task-priority form of E18 (points stacked).
    TaskPriority,
}

impl Method {
    /// Every method, in the order the error messages list them.
    pub const ALL: [Self; 2] = [Self::Paper, Self::TaskPriority];

    /// The method named `s` ("paper", "task_priority"): the one table of these names, also
    /// read by [`crate::plan::PlanMethod::parse`].
    pub fn parse(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| Error::Choice {
                arg: "method",
                got: s.into(),
                expected: "'paper', 'task_priority'",
            })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::TaskPriority => "task_priority",
        }
    }
}

/// Cholesky factorisation with the planner's singularity test ([`SINGULAR_RTOL`]); on
/// refusal the buffer is handed back, so a workspace keeps it.
#[inline]
fn factor<D: Dim>(
    g: OMatrix<f64, D, D>,
) -> std::result::Result<Cholesky<f64, D>, OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D>,
{
    checked_cholesky(g, SINGULAR_RTOL)
}

/// One DCM problem at a configuration: the primary (tip) task and the characteristic points'
/// tasks, and how to solve them. See the module documentation and [`dcm_step`].
#[derive(Debug, Clone, Copy)]
pub struct DcmRequest<'a> {
    /// ẋ: 3 values ([ṗ], m/s) for [`Task::Position`], 6 ([ṗ; ω], m/s and rad/s) for
    /// [`Task::Pose`], base-frame components, matched with the hybrid Jacobian rows (E16).
    pub tip_velocity: &'a [f64],
    pub task: Task,
    /// Frame indices k ∈ 1..=m−1 of the characteristic points (origins of Σk).
    pub points: &'a [usize],
    /// Ṗ_k of every point (m/s).
    pub point_velocities: &'a [[f64; 3]],
    /// α_k of every point; 0 removes the point's task.
    pub alphas: &'a [f64],
    /// d ≥ 0 of J⁺ = Jᵀ(JJᵀ + d²I)⁻¹, used for every pseudo-inverse of the step.
    pub damping: f64,
    /// [`Method::TaskPriority`] only: the stacked point task's (J_s N)⁺ is damped by
    /// d_s = max(d, point_damping · ‖J_s N‖_F) (dimensionless, ≥ 0; 0 is d alone, the exact
    /// E18 at d = 0). See [`DcmWorkspace`]'s task-priority solve for why the planner needs
    /// it.
    pub point_damping: f64,
    pub method: Method,
}

impl<'a> DcmRequest<'a> {
    /// The tip task alone (no characteristic points), undamped, paper method.
    pub fn tip(tip_velocity: &'a [f64], task: Task) -> Self {
        Self {
            tip_velocity,
            task,
            points: &[],
            point_velocities: &[],
            alphas: &[],
            damping: 0.0,
            point_damping: 0.0,
            method: Method::Paper,
        }
    }

    /// Checks the request against an m-segment robot; every error names its argument.
    fn check(&self, m: usize) -> Result<()> {
        let r = self.task.rows();
        check_len("tip_velocity", self.tip_velocity, r)?;
        check_finite("tip_velocity", self.tip_velocity)?;
        if self.point_velocities.len() != self.points.len() {
            return Err(Error::Shape {
                arg: "point_velocities",
                expected: format!("({}, 3)", self.points.len()),
                got: format!("({}, 3)", self.point_velocities.len()),
            });
        }
        check_len("alphas", self.alphas, self.points.len())?;
        check_finite("alphas", self.alphas)?;
        check_finite("point_velocities", self.point_velocities.as_flattened())?;
        if let Some(&k) = self.points.iter().find(|&&k| k == 0 || k >= m) {
            return Err(Error::Domain {
                arg: "points",
                reason: format!(
                    "characteristic points are frame indices 1..={} (origins of Σ1 … Σ(m−1)), \
                     got {k}",
                    m.saturating_sub(1)
                ),
            });
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(Error::Domain {
                arg: "damping",
                reason: format!("must be finite and ≥ 0, got {}", self.damping),
            });
        }
        if !(self.point_damping.is_finite() && self.point_damping >= 0.0) {
            return Err(Error::Domain {
                arg: "point_damping",
                reason: format!("must be finite and ≥ 0, got {}", self.point_damping),
            });
        }
        Ok(())
    }
}

/// Reusable buffers for [`DcmWorkspace::step`]; sized for one robot (m segments) and grown on
/// demand if more characteristic points than m − 1 are passed.
#[derive(Debug, Clone)]
pub struct DcmWorkspace {
    m: usize,
    kin: Kinematics,
    /// Primary Jacobian J (6 × n, the first R rows used), by contiguous columns: the Gram
    /// matrix is a sum of fixed-size outer products and Jᵀy a fixed-size dot per column.
    jc: OMatrix<f64, U6, Dyn>,
    /// Jacobian J_k of one characteristic point (3 × n, the first 2k columns used), paper form.
    jk: OMatrix<f64, U3, Dyn>,
    /// Transposed stacked point Jacobian J_sᵀ (n × 3s), then (J_s N)ᵀ, task priority.
    jst: DMatrix<f64>,
    /// Storage of the 3s × 3s Gram matrix of the stacked system, moved into a `DMatrix` for
    /// the factorisation and back.
    gs: Vec<f64>,
    /// Scratch vectors (n values).
    v: DVector<f64>,
    w: DVector<f64>,
    th0: DVector<f64>,
    /// Right-hand side of the stacked system (3s values).
    ys: Vec<f64>,
    active: Vec<usize>,
}

impl DcmWorkspace {
    pub fn new(robot: &Robot) -> Self {
        let m = robot.n_segments();
        let n = 2 * m;
        let s = m.saturating_sub(1).max(1);
        Self {
            m,
            kin: Kinematics::new(m),
            jc: OMatrix::<f64, U6, Dyn>::zeros(n),
            jk: OMatrix::<f64, U3, Dyn>::zeros(n),
            jst: DMatrix::zeros(n, 3 * s),
            gs: Vec::with_capacity(9 * s * s),
            v: DVector::zeros(n),
            w: DVector::zeros(n),
            th0: DVector::zeros(n),
            ys: vec![0.0; 3 * s],
            active: Vec::with_capacity(s),
        }
    }

    fn ensure(&mut self, robot: &Robot, n_points: usize) {
        if robot.n_segments() != self.m {
            *self = Self::new(robot);
        }
        let n = 2 * self.m;
        let s = n_points.max(1);
        if self.jst.ncols() < 3 * s {
            self.jst = DMatrix::zeros(n, 3 * s);
            self.gs.reserve(9 * s * s);
            self.ys.resize(3 * s, 0.0);
            self.active.reserve(s);
        }
    }

    /// Loads the kinematics at q (not checked) for a following [`Self::solve`].
    pub(crate) fn load(&mut self, robot: &Robot, q: &[f64], coords: Coordinates) -> Result<()> {
        self.kin.update(robot, q, coords)
    }

    /// Makes room for `n_points` characteristic points.
    pub(crate) fn reserve_points(&mut self, robot: &Robot, n_points: usize) {
        self.ensure(robot, n_points);
    }

    /// The tip pose of the last call (frame Σm).
    pub fn tip_pose(&self) -> Pose {
        *self.kin.tip()
    }

    /// Frames Σ0 … Σm of the last call.
    pub fn frames(&self) -> &[Pose] {
        &self.kin.frames
    }

    /// Twist columns and frames of the last call.
    pub(crate) fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// One DCM step at q: writes θ̇ (2m values, in `coords`) to `out`; see [`dcm_step`].
    pub fn step(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        request: &DcmRequest,
        out: &mut [f64],
    ) -> Result<()> {
        robot.check_q(q)?;
        let m = robot.n_segments();
        request.check(m)?;
        check_len("out", out, 2 * m)?;
        self.ensure(robot, request.points.len());
        self.kin.update(robot, q, coords)?;
        self.solve(request, out)?;
        // finite but huge velocities (or α·Ṗ) can overflow: never return a silent NaN
        if let Some(j) = out.iter().position(|v| !v.is_finite()) {
            // the primary part J⁺ẋ finite: the secondary task (α_k·Ṗ_k) overflowed
            let primary_ok = self.th0.iter().all(|v| v.is_finite());
            return Err(Error::Domain {
                arg: if primary_ok { "alphas" } else { "tip_velocity" },
                reason: format!(
                    "the step overflows (q̇[{j}] = {}): tip_velocity, point_velocities or \
                     alphas are too large",
                    out[j]
                ),
            });
        }
        Ok(())
    }

    /// The linear algebra of the step, on the kinematics already loaded; the request is not
    /// checked here.
    pub(crate) fn solve(&mut self, request: &DcmRequest, out: &mut [f64]) -> Result<()> {
        match request.task {
            Task::Position => self.solve_r::<3>(request, out),
            Task::Pose => self.solve_r::<6>(request, out),
        }
    }

    fn solve_r<const R: usize>(&mut self, rq: &DcmRequest, out: &mut [f64]) -> Result<()> {
        let n = 2 * self.m;
        let chol = self.primary::<R>(rq.tip_velocity, rq.damping)?;
        let mut out = DVectorViewMut::from_slice(out, n);
        match rq.method {
            Method::Paper => self.paper::<R>(&chol, rq, &mut out),
            Method::TaskPriority => self.task_priority::<R>(&chol, rq, &mut out),
        }
    }

    /// The primary task: fills J (hybrid rows, R × n) and θ0 = J⁺ẋ = Jᵀ G⁻¹ ẋ, and returns
    /// the Cholesky factor of G = JJᵀ + d²I.
    fn primary<const R: usize>(&mut self, xdot: &[f64], damping: f64) -> Result<Chol<R>> {
        let d2 = damping * damping;
        let kin = &self.kin;
        let tip = kin.tip().p;
        // G = JJᵀ + d²I = Σ_c J_c J_cᵀ + d²I (R × R, on the stack), lower triangle summed
        // while the columns are written
        let mut g = SMatrix::<f64, R, R>::from_diagonal_element(d2);
        for (c, mut col) in self.jc.column_iter_mut().enumerate() {
            let pc = kin.hybrid_position_col(c, &tip);
            let x = &kin.cols[c];
            let jcol = [pc[0], pc[1], pc[2], x[3], x[4], x[5]];
            col.copy_from_slice(&jcol);
            for a in 0..R {
                for b in 0..=a {
                    g[(a, b)] += jcol[a] * jcol[b];
                }
            }
        }
        for a in 0..R {
            for b in 0..a {
                g[(b, a)] = g[(a, b)];
            }
        }
        let chol = factor(g).map_err(|_| singular("the tip Jacobian", damping))?;
        let mut y = SVector::<f64, R>::from_column_slice(xdot);
        chol.solve_mut(&mut y);
        self.th0.gemv_tr(1.0, &self.jc.fixed_rows::<R>(0), &y, 0.0);
        Ok(chol)
    }

    /// Eq (56): out = θ0 + (I − J⁺J)·Σ α_k J_k⁺ Ṗ_k.
    fn paper<const R: usize>(
        &mut self,
        chol: &Chol<R>,
        rq: &DcmRequest,
        out: &mut DVectorViewMut<f64>,
    ) -> Result<()> {
        let d2 = rq.damping * rq.damping;
        // v = Σ α_k J_k⁺ Ṗ_k, each J_k⁺ (3 × 2k) through the smaller Gram matrix:
        // Jᵀ(JJᵀ + d²I)⁻¹ = (JᵀJ + d²I)⁻¹Jᵀ, rows (3 × 3) when 2k ≥ 3, columns (2 × 2, k = 1)
        // otherwise; at d = 0 the latter is (JᵀJ)⁻¹Jᵀ, the Moore–Penrose inverse of a tall J_1
        // of full column rank.
        self.v.fill(0.0);
        for (idx, &k) in rq.points.iter().enumerate() {
            let a = rq.alphas[idx];
            if a == 0.0 {
                continue;
            }
            let nk = 2 * k;
            let pk = self.kin.frames[k].p;
            for c in 0..nk {
                let pc = self.kin.hybrid_position_col(c, &pk);
                self.jk.set_column(c, &Vector3::from(pc));
            }
            let what = "the Jacobian of a characteristic point (ERRATA S7)";
            let p = Vector3::from(rq.point_velocities[idx]);
            if nk >= 3 {
                // rows: J_kᵀ(J_k J_kᵀ + d²I)⁻¹ Ṗ_k
                let jk = self.jk.columns(0, nk);
                let mut g3 = Matrix3::from_diagonal_element(d2);
                for c in 0..nk {
                    let col = jk.fixed_columns::<1>(c);
                    g3 += col * col.transpose();
                }
                let c3 = factor(g3).map_err(|_| singular(what, rq.damping))?;
                let mut yk = p;
                c3.solve_mut(&mut yk);
                self.v.rows_mut(0, nk).gemv_tr(a, &jk, &yk, 1.0);
            } else {
                // k = 1, columns: (J_1ᵀJ_1 + d²I)⁻¹ J_1ᵀ Ṗ_1, J_1 is 3 × 2
                let j1 = self.jk.fixed_columns::<2>(0);
                let mut g2: Matrix2<f64> = j1.tr_mul(&j1);
                for i in 0..2 {
                    g2[(i, i)] += d2;
                }
                let c2 = factor(g2).map_err(|_| singular(what, rq.damping))?;
                let mut u: Vector2<f64> = j1.tr_mul(&p);
                c2.solve_mut(&mut u);
                self.v.fixed_rows_mut::<2>(0).axpy(a, &u, 1.0);
            }
        }
        // θ0 alone when no point contributes (v = 0)
        if rq.alphas.iter().all(|&a| a == 0.0) {
            out.copy_from(&self.th0);
            return Ok(());
        }
        add_projected::<R>(&self.jc, &self.th0, chol, &self.v, out);
        Ok(())
    }

    /// E18: out = θ0 + (J_s N)⁺(ẋ_s − J_s θ0), the active points stacked; (J_s N)⁺ damped by
    /// max(d, point_damping · ‖J_s N‖_F).
    fn task_priority<const R: usize>(
        &mut self,
        chol: &Chol<R>,
        rq: &DcmRequest,
        out: &mut DVectorViewMut<f64>,
    ) -> Result<()> {
        self.active.clear();
        self.active
            .extend((0..rq.points.len()).filter(|&i| rq.alphas[i] != 0.0));
        let s = self.active.len();
        if s == 0 {
            out.copy_from(&self.th0);
            return Ok(());
        }
        let rs = 3 * s;
        let jr = self.jc.fixed_rows::<R>(0);
        // stacked J_sᵀ (n × rs), zero-padded
        let mut at = self.jst.columns_mut(0, rs);
        at.fill(0.0);
        for (row, &idx) in self.active.iter().enumerate() {
            let pk = self.kin.frames[rq.points[idx]].p;
            for c in 0..2 * rq.points[idx] {
                let pc = self.kin.hybrid_position_col(c, &pk);
                for e in 0..3 {
                    at[(c, 3 * row + e)] = pc[e];
                }
            }
        }
        // b = ẋ_s − J_s θ0
        let mut b = DVectorViewMut::from_slice(&mut self.ys[..rs], rs);
        b.gemv_tr(-1.0, &at, &self.th0, 0.0);
        for (row, &idx) in self.active.iter().enumerate() {
            for e in 0..3 {
                b[3 * row + e] += rq.alphas[idx] * rq.point_velocities[idx][e];
            }
        }
        // Aᵀ = (J_s N)ᵀ = N J_sᵀ (N = I − Jᵀ G⁻¹ J is symmetric), column by column
        for mut col in at.column_iter_mut() {
            let mut z: SVector<f64, R> = jr * &col;
            chol.solve_mut(&mut z);
            col.gemv_tr(-1.0, &jr, &z, 1.0);
        }
        let at = self.jst.columns(0, rs);
        let ds = rq.damping.max(rq.point_damping * at.norm());
        // rank J_s N ≤ Σ_k min(3, 2k), ≤ 2·k_max (the columns J_s has) and ≤ n − R (N's rank):
        // below rs the undamped Gram is singular by structure, whatever its rounded pivots say
        let k_max = self.active.iter().map(|&i| rq.points[i]).max().unwrap_or(0);
        let rank_bound = (self
            .active
            .iter()
            .map(|&i| (2 * rq.points[i]).min(3))
            .sum::<usize>())
        .min(2 * k_max)
        .min(at.nrows().saturating_sub(R));
        let deficient = ds == 0.0 && rank_bound < rs;
        let mut gs_buf = std::mem::take(&mut self.gs);
        let res = stacked_solve(&at, &mut b, ds, deficient, &mut gs_buf, &mut self.w);
        self.gs = gs_buf;
        res?;
        // A⁺b lies in the null space of J in exact arithmetic; when A is ill-conditioned it is
        // large, and one more projection w ← w − J⁺(J w) removes the round-off that would leak
        // into the primary task.
        add_projected::<R>(&self.jc, &self.th0, chol, &self.w, out);
        Ok(())
    }
}

/// out = θ0 + v − J⁺(J v): θ0 plus the projection of `v` onto the null space of J (the first
/// R rows of `jc`).
fn add_projected<const R: usize>(
    jc: &OMatrix<f64, U6, Dyn>,
    th0: &DVector<f64>,
    chol: &Chol<R>,
    v: &DVector<f64>,
    out: &mut DVectorViewMut<f64>,
) {
    let jr = jc.fixed_rows::<R>(0);
    let mut z: SVector<f64, R> = jr * v;
    chol.solve_mut(&mut z);
    out.copy_from(th0);
    *out += v;
    out.gemv_tr(-1.0, &jr, &z, 1.0);
}

/// The Cholesky factor of the R × R primary Gram matrix, on the stack.
type Chol<const R: usize> = Cholesky<f64, nalgebra::Const<R>>;

/// w = A⁺b = Aᵀ(AAᵀ + d²I)⁻¹b given Aᵀ (n × rs), by Cholesky when AAᵀ + d²I is numerically
/// regular. A is rank-deficient at d = 0 when a k = 1 point contributes (rank J_1 ≤ 2) or 3s
/// exceeds the rank left by the tip: then the rank-revealing QR of Aᵀ gives the
/// minimum-norm least-squares (damped) solution, directions with σ² ≲ SINGULAR_RTOL·σ_max²
/// treated as zero ([`min_norm_solve`]). `deficient`: A is known to be rank-deficient (by
/// structure, at d = 0), so Cholesky, whose pivot test can pass on a rounded Gram matrix
/// that is singular in exact arithmetic, is not tried. That branch allocates; the regular
/// path does not (`buf` keeps the Gram storage). `b` is overwritten.
fn stacked_solve(
    at: &nalgebra::DMatrixView<f64>,
    b: &mut DVectorViewMut<f64>,
    damping: f64,
    deficient: bool,
    buf: &mut Vec<f64>,
    w: &mut DVector<f64>,
) -> Result<()> {
    let rs = at.ncols();
    let d2 = damping * damping;
    if deficient {
        return deficient_solve(at, b, d2, w);
    }
    let mut storage = std::mem::take(buf);
    storage.clear();
    storage.resize(rs * rs, 0.0);
    let mut gs = DMatrix::from_vec(rs, rs, storage);
    gs.gemm_tr(1.0, at, at, 0.0);
    for i in 0..rs {
        gs[(i, i)] += d2;
    }
    match factor(gs) {
        Ok(cs) => {
            cs.solve_mut(b);
            *buf = cs.unpack_dirty().data.into();
            w.gemv(1.0, at, &*b, 0.0);
        }
        Err(gs) => {
            *buf = gs.data.into();
            return deficient_solve(at, b, d2, w);
        }
    }
    Ok(())
}

/// w = A⁺b (damped by d2) for a rank-deficient or nearly singular A, given Aᵀ (n × rs):
/// [`min_norm_solve`], after refusing a non-finite A.
fn deficient_solve(
    at: &nalgebra::DMatrixView<f64>,
    b: &DVectorViewMut<f64>,
    d2: f64,
    w: &mut DVector<f64>,
) -> Result<()> {
    // finite q and velocities give a finite A here; checked all the same
    if !at.iter().all(|x| x.is_finite()) {
        return Err(Error::Domain {
            arg: "q",
            reason: "the characteristic points' Jacobian is not finite at this configuration"
                .into(),
        });
    }
    w.copy_from(&min_norm_solve(at, &b.as_view(), d2));
    Ok(())
}

fn singular(what: &str, damping: f64) -> Error {
    Error::Singular {
        arg: "damping",
        reason: format!(
            "{what} has (numerically) dependent rows at this configuration and damping = \
             {damping}: its pseudo-inverse does not exist (ERRATA E15, S6, S7); use damping > 0 \
             or a bent configuration"
        ),
    }
}

thread_local! {
    static WORKSPACE: RefCell<Option<DcmWorkspace>> = const { RefCell::new(None) };
}

/// One DCM step: writes θ̇ (2m values, in the coordinates `coords`) to `out`.
///
/// The request holds ẋ, the characteristic points with their Ṗ_k and α_k, the damping d of
/// every pseudo-inverse and the method; see [`DcmRequest`]. A single step is exact by default
/// (d = 0, the Moore–Penrose inverse of eq (56), refused at a singular J); the planner damps
/// by default instead (`DcmOptions::damping` = 1e-4), because its integration passes near
/// singular configurations.
///
/// Uses a thread-local [`DcmWorkspace`]; hold one yourself to control its lifetime.
pub fn dcm_step(
    robot: &Robot,
    q: &[f64],
    coords: Coordinates,
    request: &DcmRequest,
    out: &mut [f64],
) -> Result<()> {
    WORKSPACE.with(|cell| {
        let mut slot = cell.borrow_mut();
        let ws = match slot.as_mut() {
            Some(ws) if ws.m == robot.n_segments() => ws,
            _ => slot.insert(DcmWorkspace::new(robot)),
        };
        ws.step(robot, q, coords, request, out)
    })
}

/// The SO(3) logarithm (kept under its historical name; see [`crate::math::so3_log`]).
pub use crate::math::so3_log as rotation_log;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Convention, JacobianKind, Segment};
    use crate::robot::Point;
    use proptest::prelude::*;

    fn robot(m: usize, conv: Convention) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.2, 0.015, None, None, Some(0.02), None).unwrap())
            .collect();
        Robot::new(segs, conv).unwrap()
    }

    fn hybrid(r: &Robot, q: &[f64], coords: Coordinates, k: usize) -> Vec<f64> {
        let n = r.n_config();
        let mut j = vec![0.0; 6 * n];
        r.jacobian_into(q, coords, Point::Frame(k), JacobianKind::Hybrid, &mut j)
            .unwrap();
        j
    }

    fn matvec(j: &[f64], rows: usize, n: usize, x: &[f64]) -> Vec<f64> {
        (0..rows)
            .map(|i| (0..n).map(|c| j[i * n + c] * x[c]).sum())
            .collect()
    }

    /// Relative error, with an absolute floor of 1e-3 on the reference norm (so that a zero
    /// reference velocity is compared at 1e-12 absolute for a 1e-9 bound).
    fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
        let den: f64 = b.iter().map(|y| y * y).sum::<f64>();
        (num / den.max(1e-6)).sqrt()
    }

    #[test]
    fn kinematics_columns_match_jacobian_into() {
        for conv in [Convention::TorsionFree, Convention::Paper] {
            let r = robot(4, conv);
            let q = [1.2, 0.3, -0.7, 2.0, 2.5, -1.0, 0.4, 0.9];
            let mut kin = Kinematics::new(4);
            kin.update(&r, &q, Coordinates::KappaPhi).unwrap();
            for k in 1..=4 {
                let j = hybrid(&r, &q, Coordinates::KappaPhi, k);
                let p = kin.frames[k].p;
                for c in 0..2 * k {
                    let h = kin.hybrid_position_col(c, &p);
                    for e in 0..3 {
                        assert!((h[e] - j[e * 8 + c]).abs() < 1e-14);
                    }
                }
            }
        }
    }

    /// A bent configuration: every coordinate uniform in [−1.5, 2.5) (seeded).
    fn bent(m: usize, seed: u64) -> Vec<f64> {
        let mut g = crate::math::SplitMix64::new(seed);
        (0..2 * m).map(|_| g.uniform_in(-1.5, 2.5)).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// J θ̇ = ẋ for any α and points (damping 0, full row rank), both methods and tasks.
        #[test]
        fn primary_task_exact(seed in 0u64..10_000, a1 in -5.0f64..5.0, a2 in -5.0f64..5.0,
                              v in prop::array::uniform6(-0.1f64..0.1)) {
            let m = 6;
            let r = robot(m, Convention::TorsionFree);
            let q = bent(m, seed);
            let coords = Coordinates::Curvature;
            let points = [2usize, 5];
            let pv = [[0.03, -0.02, 0.01], [-0.01, 0.05, 0.02]];
            let alphas = [a1, a2];
            for task in [Task::Position, Task::Pose] {
                for method in [Method::Paper, Method::TaskPriority] {
                    let rows = task.rows();
                    let mut out = vec![0.0; 2 * m];
                    let res = dcm_step(&r, &q, coords, &DcmRequest { points: &points, point_velocities: &pv, alphas: &alphas, method, ..DcmRequest::tip(&v[..rows], task) }, &mut out);
                    if let Err(Error::Singular { .. }) = res { continue; }
                    res.unwrap();
                    let j = hybrid(&r, &q, coords, m);
                    let got = matvec(&j, rows, 2 * m, &out);
                    prop_assert!(rel_err(&got, &v[..rows]) < 1e-9,
                        "{task:?} {method:?}: {:?} vs {:?}", got, &v[..rows]);
                }
            }
        }
    }

    /// J (I − J⁺J) v = 0 for random v: use a zero primary velocity and a point velocity.
    #[test]
    fn null_space_property() {
        let m = 5;
        let r = robot(m, Convention::TorsionFree);
        for seed in 0..50 {
            let q = bent(m, seed);
            for task in [Task::Position, Task::Pose] {
                let mut out = vec![0.0; 2 * m];
                let zero = [0.0; 6];
                dcm_step(
                    &r,
                    &q,
                    Coordinates::KappaPhi,
                    &DcmRequest {
                        points: &[3],
                        point_velocities: &[[0.1, 0.2, -0.3]],
                        alphas: &[2.0],
                        ..DcmRequest::tip(&zero[..task.rows()], task)
                    },
                    &mut out,
                )
                .unwrap();
                let j = hybrid(&r, &q, Coordinates::KappaPhi, m);
                let got = matvec(&j, task.rows(), 2 * m, &out);
                let nrm: f64 = out.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!(nrm > 1e-6);
                assert!(
                    got.iter().all(|x| x.abs() < 1e-10 * nrm.max(1.0)),
                    "{got:?}"
                );
            }
        }
    }

    /// Task priority realises α_k Ṗ_k exactly when feasible; the paper form does not (E18).
    #[test]
    fn task_priority_realises_point_velocity() {
        let m = 6;
        let r = robot(m, Convention::TorsionFree);
        let coords = Coordinates::Curvature;
        let q = bent(m, 7);
        let pv = [[0.02, -0.01, 0.005], [0.0, 0.01, -0.01]];
        let alphas = [1.5, 0.5];
        let points = [2, 4];
        let xd = [0.01, 0.02, -0.01];
        let mut out = vec![0.0; 2 * m];
        dcm_step(
            &r,
            &q,
            coords,
            &DcmRequest {
                points: &points,
                point_velocities: &pv,
                alphas: &alphas,
                method: Method::TaskPriority,
                ..DcmRequest::tip(&xd, Task::Position)
            },
            &mut out,
        )
        .unwrap();
        for (i, &k) in points.iter().enumerate() {
            let jk = hybrid(&r, &q, coords, k);
            let got = matvec(&jk, 3, 2 * m, &out);
            let want: Vec<f64> = pv[i].iter().map(|v| v * alphas[i]).collect();
            assert!(rel_err(&got, &want) < 1e-9, "{got:?} {want:?}");
        }
        let mut paper = vec![0.0; 2 * m];
        dcm_step(
            &r,
            &q,
            coords,
            &DcmRequest {
                points: &points[..1],
                point_velocities: &pv[..1],
                alphas: &alphas[..1],
                ..DcmRequest::tip(&xd, Task::Position)
            },
            &mut paper,
        )
        .unwrap();
        let jk = hybrid(&r, &q, coords, 2);
        let got = matvec(&jk, 3, 2 * m, &paper);
        let want: Vec<f64> = pv[0].iter().map(|v| v * alphas[0]).collect();
        assert!(rel_err(&got, &want) > 1e-3);
    }

    /// `point_damping` damps the stacked point task by d_s = max(d, c·‖J_s N‖_F): the step
    /// equals the dense formula θ0 + w − J⁺J w, w = Aᵀ(AAᵀ + d_s²I)⁻¹(ẋ_s − J_s θ0),
    /// A = J_s N, written here with nalgebra's general inverse; the tip task is J θ0; and
    /// c = 0 is the undamped E18 (it differs from the damped one on this over-determined
    /// stack: two points, 6 rows, in the 5-dimensional null space of a 4-segment tip).
    #[test]
    fn task_priority_point_damping_matches_the_dense_formula() {
        let m = 4;
        let n = 2 * m;
        let r = robot(m, Convention::TorsionFree);
        let coords = Coordinates::Curvature;
        let points = [2usize, 3];
        let pv = [[0.02, -0.01, 0.005], [0.0, 0.01, -0.01]];
        let alphas = [1.5, 0.5];
        let xd = [0.01, 0.02, -0.01];
        let d = 1e-4;
        for seed in 0..10 {
            let q = bent(m, seed + 300);
            let step = |c: f64| {
                let mut out = vec![0.0; n];
                dcm_step(
                    &r,
                    &q,
                    coords,
                    &DcmRequest {
                        points: &points,
                        point_velocities: &pv,
                        alphas: &alphas,
                        damping: d,
                        point_damping: c,
                        method: Method::TaskPriority,
                        ..DcmRequest::tip(&xd, Task::Position)
                    },
                    &mut out,
                )
                .unwrap();
                DVector::from_vec(out)
            };
            let j = dmat(&hybrid(&r, &q, coords, m), 3, n);
            let jp = j.transpose()
                * (&j * j.transpose() + DMatrix::identity(3, 3) * (d * d))
                    .try_inverse()
                    .unwrap();
            let th0 = &jp * DVector::from_row_slice(&xd);
            let nul = DMatrix::identity(n, n) - &jp * &j;
            let mut js = DMatrix::zeros(6, n);
            let mut xs = DVector::zeros(6);
            for (i, &k) in points.iter().enumerate() {
                js.rows_mut(3 * i, 3)
                    .copy_from(&dmat(&hybrid(&r, &q, coords, k), 3, n));
                for e in 0..3 {
                    xs[3 * i + e] = alphas[i] * pv[i][e];
                }
            }
            let a = &js * &nul;
            for c in [0.1, 0.5] {
                let ds = d.max(c * a.norm());
                let gram = &a * a.transpose() + DMatrix::identity(6, 6) * (ds * ds);
                let w = a.transpose() * gram.try_inverse().unwrap() * (&xs - &js * &th0);
                let want = &th0 + &w - &jp * (&j * &w);
                let got = step(c);
                assert!(
                    rel_err(got.as_slice(), want.as_slice()) < 1e-8,
                    "seed {seed} c {c}: {got} vs {want}"
                );
                // the point task leaves the (damped) tip task as it is
                let (tip, tip0) = (&j * &got, &j * &th0);
                assert!(
                    rel_err(tip.as_slice(), tip0.as_slice()) < 1e-6,
                    "{tip} vs {tip0}"
                );
            }
            let (damped, exact) = (step(0.1), step(0.0));
            assert!(rel_err(damped.as_slice(), exact.as_slice()) > 1e-3);
        }
    }

    /// n × n matrix of the first `rows` rows of a 6 × n row-major Jacobian.
    fn dmat(j: &[f64], rows: usize, n: usize) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_row_slice(rows, n, &j[..rows * n])
    }

    /// A point at frame k = 1 (J_1 is 3 × 2, tall) at damping 0, paper form: J θ̇ = ẋ, and the
    /// secondary term is N·α·J_1⁺Ṗ with the closed form J_1⁺ = (J_1ᵀJ_1)⁻¹J_1ᵀ.
    #[test]
    fn k1_point_paper_at_zero_damping() {
        for (m, coords) in [
            (2, Coordinates::Curvature),
            (4, Coordinates::Curvature),
            (4, Coordinates::KappaPhi),
        ] {
            let r = robot(m, Convention::TorsionFree);
            let n = 2 * m;
            for seed in 0..20 {
                let q = bent(m, seed);
                let pv = [[0.03, -0.02, 0.01]];
                let alpha = 2.5;
                for task in [Task::Position, Task::Pose] {
                    let rows = task.rows();
                    if rows > n {
                        continue; // a pose task needs m ≥ 3
                    }
                    let xd = &[0.01, -0.02, 0.005, 0.1, -0.05, 0.02][..rows];
                    let mut out = vec![0.0; n];
                    dcm_step(
                        &r,
                        &q,
                        coords,
                        &DcmRequest {
                            points: &[1],
                            point_velocities: &pv,
                            alphas: &[alpha],
                            ..DcmRequest::tip(xd, task)
                        },
                        &mut out,
                    )
                    .unwrap();
                    let jm = hybrid(&r, &q, coords, m);
                    let got = matvec(&jm, rows, n, &out);
                    assert!(
                        rel_err(&got, xd) < 1e-9,
                        "m={m} {task:?}: {got:?} vs {xd:?}"
                    );
                    // closed form
                    let j = dmat(&jm, rows, n);
                    let jp = j.transpose() * (&j * j.transpose()).try_inverse().unwrap();
                    let nsp = nalgebra::DMatrix::identity(n, n) - &jp * &j;
                    let j1 = dmat(&hybrid(&r, &q, coords, 1), 3, n)
                        .columns(0, 2)
                        .into_owned();
                    let j1p = (j1.transpose() * &j1).try_inverse().unwrap() * j1.transpose();
                    let mut v = nalgebra::DVector::zeros(n);
                    v.rows_mut(0, 2)
                        .copy_from(&(&j1p * nalgebra::DVector::from_row_slice(&pv[0]) * alpha));
                    let want = &jp * nalgebra::DVector::from_row_slice(xd) + &nsp * v;
                    assert!(
                        rel_err(&out, want.as_slice()) < 1e-9,
                        "m={m} {task:?}: {out:?} vs {want:?}"
                    );
                }
            }
        }
    }

    /// Points including k = 1 at damping 0, task priority: J_s N is row-rank-deficient (rank
    /// J_1 ≤ 2; and 3s > n − R for three points on m = 4). The primary task stays exact, and a
    /// feasible point task (ẋ = J θ̇*, Ṗ_k = J_k θ̇*) is still realised exactly.
    #[test]
    fn k1_point_task_priority_at_zero_damping() {
        let m = 4;
        let n = 2 * m;
        let r = robot(m, Convention::TorsionFree);
        for coords in [Coordinates::Curvature, Coordinates::KappaPhi] {
            for seed in 0..20 {
                let q = bent(m, seed + 100);
                let qref = bent(m, seed + 1000);
                for task in [Task::Position, Task::Pose] {
                    let rows = task.rows();
                    for points in [&[1usize][..], &[1, 2], &[1, 2, 3]] {
                        let jm = hybrid(&r, &q, coords, m);
                        // arbitrary (infeasible) and feasible point velocities
                        let xd = matvec(&jm, rows, n, &qref);
                        let feasible: Vec<[f64; 3]> = points
                            .iter()
                            .map(|&k| {
                                let v = matvec(&hybrid(&r, &q, coords, k), 3, n, &qref);
                                [v[0], v[1], v[2]]
                            })
                            .collect();
                        let arbitrary: Vec<[f64; 3]> = (0..points.len())
                            .map(|i| [0.02 * i as f64 - 0.01, 0.03, -0.02])
                            .collect();
                        let alphas = vec![1.0; points.len()];
                        for (pv, exact) in [(&arbitrary, false), (&feasible, true)] {
                            let mut out = vec![0.0; n];
                            dcm_step(
                                &r,
                                &q,
                                coords,
                                &DcmRequest {
                                    points,
                                    point_velocities: pv,
                                    alphas: &alphas,
                                    method: Method::TaskPriority,
                                    ..DcmRequest::tip(&xd, task)
                                },
                                &mut out,
                            )
                            .unwrap();
                            assert!(out.iter().all(|x| x.is_finite()));
                            let got = matvec(&jm, rows, n, &out);
                            assert!(
                                rel_err(&got, &xd) < 1e-9,
                                "{task:?} {points:?}: {got:?} vs {xd:?}"
                            );
                            if exact {
                                let tol = 1e-8;
                                for (i, &k) in points.iter().enumerate() {
                                    let gk = matvec(&hybrid(&r, &q, coords, k), 3, n, &out);
                                    assert!(
                                        rel_err(&gk, &pv[i]) < tol,
                                        "{coords:?} seed {seed} {task:?} {points:?} k={k}: \
                                         {gk:?} vs {:?}",
                                        pv[i]
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// A feasible point task at the one point k = 1 of a position task (J_1 N of rank 2, the
    /// rank-deficient branch) is realised as exactly as the other stacks (1e-8). At
    /// q = bent(4, 109), Ṗ_1 = J_1·bent(4, 1009) (curvature coordinates) nalgebra's SVD,
    /// which that branch used, missed it by 1.9e-7 relative (numpy's pinv: 1.6e-15); about 1
    /// in 40 such configurations fell short ([`min_norm_solve`] replaced it).
    #[test]
    fn k1_single_point_position_task_is_exact() {
        let (m, n) = (4, 8);
        let r = robot(m, Convention::TorsionFree);
        let coords = Coordinates::Curvature;
        let (q, qref) = (bent(m, 109), bent(m, 1009));
        let jm = hybrid(&r, &q, coords, m);
        let xd = matvec(&jm, 3, n, &qref);
        let v = matvec(&hybrid(&r, &q, coords, 1), 3, n, &qref);
        let pv = [[v[0], v[1], v[2]]];
        let mut out = vec![0.0; n];
        dcm_step(
            &r,
            &q,
            coords,
            &DcmRequest {
                points: &[1],
                point_velocities: &pv,
                alphas: &[1.0],
                method: Method::TaskPriority,
                ..DcmRequest::tip(&xd, Task::Position)
            },
            &mut out,
        )
        .unwrap();
        let g1 = matvec(&hybrid(&r, &q, coords, 1), 3, n, &out);
        assert!(rel_err(&g1, &pv[0]) < 1e-8, "{g1:?} vs {:?}", pv[0]);
    }

    /// The primary tip system at damping 0 on a straight arm (S6) still refuses, for both
    /// methods and with a k = 1 point.
    #[test]
    fn straight_arm_refuses_both_methods() {
        let m = 3;
        let r = robot(m, Convention::TorsionFree);
        let q = vec![0.0; 2 * m];
        let mut out = vec![0.0; 2 * m];
        for method in [Method::Paper, Method::TaskPriority] {
            let e = dcm_step(
                &r,
                &q,
                Coordinates::Curvature,
                &DcmRequest {
                    points: &[1],
                    point_velocities: &[[0.0, 0.01, 0.0]],
                    alphas: &[1.0],
                    method,
                    ..DcmRequest::tip(&[0.0, 0.0, 0.01], Task::Position)
                },
                &mut out,
            );
            assert!(
                matches!(e, Err(Error::Singular { arg: "damping", .. })),
                "{method:?}: {e:?}"
            );
        }
    }

    /// A straight arm is singular (S6): d = 0 refuses, d > 0 returns a finite answer.
    #[test]
    fn straight_arm_needs_damping() {
        let m = 3;
        let r = robot(m, Convention::TorsionFree);
        let q = vec![0.0; 2 * m];
        let mut out = vec![0.0; 2 * m];
        let e = dcm_step(
            &r,
            &q,
            Coordinates::Curvature,
            &DcmRequest {
                ..DcmRequest::tip(&[0.0, 0.0, 0.01], Task::Position)
            },
            &mut out,
        );
        assert!(matches!(e, Err(Error::Singular { arg: "damping", .. })));
        dcm_step(
            &r,
            &q,
            Coordinates::Curvature,
            &DcmRequest {
                points: &[1],
                point_velocities: &[[0.0, 0.01, 0.0]],
                alphas: &[1.0],
                damping: 1e-3,
                method: Method::TaskPriority,
                ..DcmRequest::tip(&[0.01, 0.0, 0.0], Task::Position)
            },
            &mut out,
        )
        .unwrap();
        assert!(out.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn validation_errors_name_the_argument() {
        let m = 3;
        let r = robot(m, Convention::TorsionFree);
        let q = bent(m, 1);
        let mut out = vec![0.0; 2 * m];
        let c = Coordinates::Curvature;
        let arg = |e: Error| match e {
            Error::Shape { arg, .. } | Error::Domain { arg, .. } | Error::NonFinite { arg, .. } => {
                arg
            }
            other => panic!("{other:?}"),
        };
        let f = |q: &[f64],
                 v: &[f64],
                 pts: &[usize],
                 pv: &[[f64; 3]],
                 al: &[f64],
                 d: f64,
                 out: &mut [f64]| {
            dcm_step(
                &r,
                q,
                c,
                &DcmRequest {
                    points: pts,
                    point_velocities: pv,
                    alphas: al,
                    damping: d,
                    ..DcmRequest::tip(v, Task::Position)
                },
                out,
            )
            .unwrap_err()
        };
        assert_eq!(
            arg(f(&q[..4], &[0.0; 3], &[], &[], &[], 0.0, &mut out)),
            "q"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 6], &[], &[], &[], 0.0, &mut out)),
            "tip_velocity"
        );
        assert_eq!(
            arg(f(&q, &[0.0, f64::NAN, 0.0], &[], &[], &[], 0.0, &mut out)),
            "tip_velocity"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[3], &[[0.0; 3]], &[1.0], 0.0, &mut out)),
            "points"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[0], &[[0.0; 3]], &[1.0], 0.0, &mut out)),
            "points"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[1], &[], &[1.0], 0.0, &mut out)),
            "point_velocities"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[1], &[[0.0; 3]], &[], 0.0, &mut out)),
            "alphas"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[], &[], &[], -1.0, &mut out)),
            "damping"
        );
        assert_eq!(
            arg(f(&q, &[0.0; 3], &[], &[], &[], 0.0, &mut out[..2])),
            "out"
        );
    }

    #[test]
    fn rotation_log_roundtrip() {
        for (axis, ang) in [
            (Vector3::new(1.0, 2.0, -0.5), 1e-9),
            (Vector3::new(0.3, -1.0, 0.2), 0.7),
            (Vector3::new(0.0, 0.0, 1.0), 3.0),
            (Vector3::new(1.0, 1.0, 1.0), std::f64::consts::PI - 1e-7),
        ] {
            let w = axis.normalize() * ang;
            let r = nalgebra::Rotation3::new(w).into_inner();
            let got = rotation_log(&r);
            assert!((got - w).norm() < 1e-8, "{got:?} vs {w:?}");
        }
    }
}

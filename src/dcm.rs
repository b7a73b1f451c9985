//! One step of the dynamic coordination method (DCM, §IV, eq 56), corrected per ERRATA E15,
//! E16, E18 and C.6.
//!
//! * The primary task is the tip: a position task ẋ = ṗ_m (3 rows) or a pose task
//!   ẋ = [ṗ_m; ω_m] (6 rows), always with the **hybrid** Jacobian rows (E16): ṗ is the velocity
//!   of the tip point and ω the angular velocity, both in base-frame components.
//! * Characteristic point k (1 ≤ k ≤ m−1) is the origin of frame Σk; J_k is its 3 × 2k hybrid
//!   position Jacobian, zero-padded to 2m columns (C.6).
//! * J⁺ = Jᵀ(JJᵀ + d²I)⁻¹ (E15). It is never formed: JJᵀ + d²I is factored by Cholesky and
//!   solved. d = 0 is the exact Moore–Penrose inverse and needs full row rank; a singular (or
//!   numerically singular) JJᵀ then gives [`Error::Singular`] naming `damping` (S6, S7).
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
use crate::model::{Arc, Coordinates};
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix3, Vector3};
use std::cell::RefCell;

/// The primary (tip) task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// ẋ = ṗ_m (3 values).
    Position,
    /// ẋ = [ṗ_m; ω_m] (6 values), base-frame components.
    Pose,
}

impl Task {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "position" => Ok(Self::Position),
            "pose" => Ok(Self::Pose),
            _ => Err(Error::Choice {
                arg: "task",
                got: s.into(),
                expected: "'position', 'pose'",
            }),
        }
    }
    /// Number of task rows.
    pub fn rows(self) -> usize {
        match self {
            Self::Position => 3,
            Self::Pose => 6,
        }
    }
}

/// How the characteristic points enter the solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Eq (56) with E15/E16 corrections: null-space projection of Σ α_k J_k⁺ Ṗ_k.
    Paper,
    /// Task-priority form of E18 (points stacked).
    TaskPriority,
}

impl Method {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "paper" => Ok(Self::Paper),
            "task_priority" => Ok(Self::TaskPriority),
            _ => Err(Error::Choice {
                arg: "method",
                got: s.into(),
                expected: "'paper', 'task_priority'",
            }),
        }
    }
}

/// Kinematic quantities at one configuration: spatial twist columns of every segment (in the
/// base frame, rows [v; ω]) and the origins of all frames. Hybrid position rows of the origin
/// of frame k are v_c + ω_c × p_k for the columns c < 2k.
#[derive(Debug, Clone)]
pub(crate) struct Kinematics {
    /// 2m columns of 6 values.
    pub cols: Vec<[f64; 6]>,
    /// Frames Σ0 … Σm.
    pub frames: Vec<Pose>,
}

impl Kinematics {
    pub fn new(m: usize) -> Self {
        Self {
            cols: vec![[0.0; 6]; 2 * m],
            frames: vec![Pose::identity(); m + 1],
        }
    }

    /// Fills the columns and frames at q. q is not checked here.
    pub fn update(&mut self, robot: &Robot, q: &[f64], coords: Coordinates) -> Result<()> {
        let conv = robot.convention();
        let mut t = Pose::identity();
        self.frames[0] = t;
        for (i, seg) in robot.segments().iter().enumerate() {
            let arc = fast_arc(q[2 * i], q[2 * i + 1], coords, seg.length);
            let (a, b) = arc.twist(conv, coords)?;
            let (a, b) = (t.adjoint(&a), t.adjoint(&b));
            self.cols[2 * i] = [a[0], a[1], a[2], a[3], a[4], a[5]];
            self.cols[2 * i + 1] = [b[0], b[1], b[2], b[3], b[4], b[5]];
            t = t.compose(&Pose {
                r: arc.rotation(conv),
                p: arc.position(),
            });
            self.frames[i + 1] = t;
        }
        Ok(())
    }

    /// Hybrid position row entries of the origin of frame k for column c (c < 2k).
    #[inline]
    pub fn hybrid_position_col(&self, c: usize, p: &Vector3<f64>) -> [f64; 3] {
        let x = &self.cols[c];
        // ṗ = v + ω × p
        [
            x[0] + x[4] * p[2] - x[5] * p[1],
            x[1] + x[5] * p[0] - x[3] * p[2],
            x[2] + x[3] * p[1] - x[4] * p[0],
        ]
    }

    pub fn tip(&self) -> &Pose {
        self.frames.last().unwrap()
    }
}

/// [`Arc::from_pair`] without the hypot of the curvature coordinates.
#[inline]
pub(crate) fn fast_arc(a: f64, b: f64, coords: Coordinates, len: f64) -> Arc {
    let (kappa, c, s) = match coords {
        Coordinates::KappaPhi => {
            let (s, c) = b.sin_cos();
            (a, c, s)
        }
        Coordinates::Curvature => {
            let k = (a * a + b * b).sqrt();
            if k > 0.0 {
                (k, a / k, b / k)
            } else {
                (0.0, 1.0, 0.0)
            }
        }
    };
    let mut arc = Arc::new(kappa, c, s, len);
    if coords == Coordinates::Curvature {
        // keep κx, κy exactly as given
        arc.kx = a;
        arc.ky = b;
    }
    arc
}

/// Reusable buffers for [`DcmWorkspace::step`]; sized for one robot (m segments) and grown on
/// demand if more characteristic points than m − 1 are passed.
#[derive(Debug, Clone)]
pub struct DcmWorkspace {
    m: usize,
    kin: Kinematics,
    /// Primary Jacobian, r × n row-major (task priority only) and by columns.
    j: Vec<f64>,
    jc: Vec<[f64; 6]>,
    /// Stacked point Jacobian (3s × n) and derived matrices.
    js: Vec<f64>,
    gs: Vec<f64>,
    /// Scratch (n and 3s sized).
    y: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    ys: Vec<f64>,
    th0: Vec<f64>,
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
            j: vec![0.0; 6 * n],
            jc: vec![[0.0; 6]; n],
            js: vec![0.0; 3 * s * n],
            gs: vec![0.0; 9 * s * s],
            y: vec![0.0; 6.max(3 * s)],
            v: vec![0.0; n],
            w: vec![0.0; n],
            ys: vec![0.0; 3 * s],
            th0: vec![0.0; n],
            active: Vec::with_capacity(s),
        }
    }

    fn ensure(&mut self, robot: &Robot, n_points: usize) {
        if robot.n_segments() != self.m {
            *self = Self::new(robot);
        }
        let n = 2 * self.m;
        let s = n_points.max(1);
        if self.js.len() < 3 * s * n {
            self.js.resize(3 * s * n, 0.0);
            self.gs.resize(9 * s * s, 0.0);
            self.ys.resize(3 * s, 0.0);
            self.y.resize(6.max(3 * s), 0.0);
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

    /// One DCM step; see the module documentation and [`dcm_step`].
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        tip_velocity: &[f64],
        task: Task,
        points: &[usize],
        point_velocities: &[[f64; 3]],
        alphas: &[f64],
        damping: f64,
        method: Method,
        out: &mut [f64],
    ) -> Result<()> {
        robot.check_q(q)?;
        let m = robot.n_segments();
        let n = 2 * m;
        let r = task.rows();
        check_len("tip_velocity", tip_velocity, r)?;
        check_finite("tip_velocity", tip_velocity)?;
        check_len("out", out, n)?;
        if point_velocities.len() != points.len() {
            return Err(Error::Shape {
                arg: "point_velocities",
                expected: format!("({}, 3)", points.len()),
                got: format!("({}, 3)", point_velocities.len()),
            });
        }
        check_len("alphas", alphas, points.len())?;
        check_finite("alphas", alphas)?;
        check_finite("point_velocities", point_velocities.as_flattened())?;
        if let Some(&k) = points.iter().find(|&&k| k == 0 || k >= m) {
            return Err(Error::Domain {
                arg: "points",
                reason: format!(
                    "characteristic points are frame indices 1..={} (origins of Σ1 … Σ(m−1)), \
                     got {k}",
                    m.saturating_sub(1)
                ),
            });
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(Error::Domain {
                arg: "damping",
                reason: format!("must be finite and ≥ 0, got {damping}"),
            });
        }
        self.ensure(robot, points.len());
        self.kin.update(robot, q, coords)?;
        self.solve(
            tip_velocity,
            task,
            points,
            point_velocities,
            alphas,
            damping,
            method,
            out,
        )
    }

    /// The linear algebra of the step, on the kinematics already in `self.kin`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        xdot: &[f64],
        task: Task,
        points: &[usize],
        pvel: &[[f64; 3]],
        alphas: &[f64],
        damping: f64,
        method: Method,
        out: &mut [f64],
    ) -> Result<()> {
        match task {
            Task::Position => self.solve_r::<3>(xdot, points, pvel, alphas, damping, method, out),
            Task::Pose => self.solve_r::<6>(xdot, points, pvel, alphas, damping, method, out),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn solve_r<const R: usize>(
        &mut self,
        xdot: &[f64],
        points: &[usize],
        pvel: &[[f64; 3]],
        alphas: &[f64],
        damping: f64,
        method: Method,
        out: &mut [f64],
    ) -> Result<()> {
        let m = self.m;
        let n = 2 * m;
        let d2 = damping * damping;
        // primary Jacobian (hybrid rows), by columns
        let tip = self.kin.tip().p;
        for c in 0..n {
            let pc = self.kin.hybrid_position_col(c, &tip);
            let x = &self.kin.cols[c];
            self.jc[c] = [pc[0], pc[1], pc[2], x[3], x[4], x[5]];
        }
        if method == Method::TaskPriority {
            for c in 0..n {
                for i in 0..R {
                    self.j[i * n + c] = self.jc[c][i];
                }
            }
        }
        let mut g = [[0.0; R]; R];
        for col in &self.jc[..n] {
            for i in 0..R {
                for k in 0..=i {
                    g[i][k] += col[i] * col[k];
                }
            }
        }
        for i in 0..R {
            g[i][i] += d2;
            for k in 0..i {
                g[k][i] = g[i][k];
            }
        }
        chol_fixed(&mut g).map_err(|_| singular("the tip Jacobian", damping))?;
        // θ0 = J⁺ẋ
        let mut y = [0.0; R];
        y.copy_from_slice(xdot);
        solve_fixed(&g, &mut y);
        for (t, col) in self.th0.iter_mut().zip(&self.jc[..n]) {
            *t = (0..R).map(|i| col[i] * y[i]).sum();
        }

        match method {
            Method::Paper => {
                // v = Σ α_k J_k⁺ Ṗ_k (each J_k⁺ with its own 3 × 3 Gram matrix)
                self.v.fill(0.0);
                for (idx, &k) in points.iter().enumerate() {
                    let a = alphas[idx];
                    if a == 0.0 {
                        continue;
                    }
                    let nk = 2 * k;
                    let pk = self.kin.frames[k].p;
                    for c in 0..nk {
                        let pc = self.kin.hybrid_position_col(c, &pk);
                        self.js[c] = pc[0];
                        self.js[n + c] = pc[1];
                        self.js[2 * n + c] = pc[2];
                    }
                    let mut g3 = gram_fixed::<3>(&self.js[..3 * n], nk, n, d2);
                    chol_fixed(&mut g3).map_err(|_| {
                        singular(
                            "the Jacobian of a characteristic point (ERRATA S7)",
                            damping,
                        )
                    })?;
                    let mut yk = pvel[idx];
                    solve_fixed(&g3, &mut yk);
                    for c in 0..nk {
                        self.v[c] += a
                            * (self.js[c] * yk[0]
                                + self.js[n + c] * yk[1]
                                + self.js[2 * n + c] * yk[2]);
                    }
                }
                // out = θ0 + v − J⁺(J v)
                let mut z = [0.0; R];
                for (col, &vc) in self.jc[..n].iter().zip(&self.v) {
                    for i in 0..R {
                        z[i] += col[i] * vc;
                    }
                }
                solve_fixed(&g, &mut z);
                for c in 0..n {
                    let col = &self.jc[c];
                    let w: f64 = (0..R).map(|i| col[i] * z[i]).sum();
                    out[c] = self.th0[c] + self.v[c] - w;
                }
            }
            Method::TaskPriority => {
                self.active.clear();
                self.active
                    .extend((0..points.len()).filter(|&i| alphas[i] != 0.0));
                let s = self.active.len();
                if s == 0 {
                    out.copy_from_slice(&self.th0);
                    return Ok(());
                }
                let rs = 3 * s;
                // stacked J_s (rs × n), zero-padded
                self.js[..rs * n].fill(0.0);
                for (row, &idx) in self.active.iter().enumerate() {
                    let k = points[idx];
                    let pk = self.kin.frames[k].p;
                    for c in 0..2 * k {
                        let pc = self.kin.hybrid_position_col(c, &pk);
                        for (e, &val) in pc.iter().enumerate() {
                            self.js[(3 * row + e) * n + c] = val;
                        }
                    }
                    // ẋ_s − J_s θ0
                    for e in 0..3 {
                        let rowv = &self.js[(3 * row + e) * n..(3 * row + e + 1) * n];
                        let dot: f64 = rowv.iter().zip(&self.th0).map(|(a, b)| a * b).sum();
                        self.ys[3 * row + e] = alphas[idx] * pvel[idx][e] - dot;
                    }
                }
                // A = J_s N = J_s − (J_s Jᵀ)(JJᵀ + d²)⁻¹ J, row by row, in place
                let j = &self.j[..R * n];
                for row in 0..rs {
                    let a_row = &mut self.js[row * n..(row + 1) * n];
                    let mut z = [0.0; R];
                    mul(j, R, n, a_row, &mut z);
                    solve_fixed(&g, &mut z);
                    for (i, zi) in z.iter().enumerate() {
                        for (a, &jv) in a_row.iter_mut().zip(&j[i * n..(i + 1) * n]) {
                            *a -= zi * jv;
                        }
                    }
                }
                gram(&self.js[..rs * n], rs, n, n, d2, &mut self.gs);
                cholesky(&mut self.gs, rs).map_err(|_| {
                    singular("the projected characteristic-point Jacobian J_s·N", damping)
                })?;
                chol_solve(&self.gs, rs, &mut self.ys[..rs]);
                mul_t(&self.js[..rs * n], rs, n, &self.ys[..rs], &mut self.w);
                // A⁺b lies in the null space of J in exact arithmetic; when A is ill-conditioned
                // it is large, and one more projection w ← w − J⁺(J w) removes the round-off
                // that would leak into the primary task.
                let j = &self.j[..R * n];
                let mut z = [0.0; R];
                mul(j, R, n, &self.w, &mut z);
                solve_fixed(&g, &mut z);
                mul_t(j, R, n, &z, &mut self.v);
                for c in 0..n {
                    out[c] = self.th0[c] + self.w[c] - self.v[c];
                }
            }
        }
        Ok(())
    }
}

/// G = A Aᵀ + d² I (R × R) for the first `cols` columns of the rows of A (stride `stride`).
#[inline]
fn gram_fixed<const R: usize>(a: &[f64], cols: usize, stride: usize, d2: f64) -> [[f64; R]; R] {
    let mut g = [[0.0; R]; R];
    for i in 0..R {
        let ai = &a[i * stride..i * stride + cols];
        for k in 0..=i {
            let ak = &a[k * stride..k * stride + cols];
            let mut s: f64 = ai.iter().zip(ak).map(|(x, y)| x * y).sum();
            if i == k {
                s += d2;
            }
            g[i][k] = s;
            g[k][i] = s;
        }
    }
    g
}

/// Fixed-size version of [`cholesky`].
#[inline]
fn chol_fixed<const R: usize>(g: &mut [[f64; R]; R]) -> std::result::Result<(), ()> {
    let scale = (0..R).map(|i| g[i][i]).fold(0.0, f64::max);
    if scale <= 0.0 || !scale.is_finite() {
        return Err(());
    }
    let tol = 1e-13 * scale;
    for j in 0..R {
        let mut d = g[j][j];
        for k in 0..j {
            d -= g[j][k] * g[j][k];
        }
        if d <= tol {
            return Err(());
        }
        let d = d.sqrt();
        g[j][j] = d;
        for i in j + 1..R {
            let mut s = g[i][j];
            for k in 0..j {
                s -= g[i][k] * g[j][k];
            }
            g[i][j] = s / d;
        }
    }
    Ok(())
}

/// Fixed-size version of [`chol_solve`].
#[inline]
fn solve_fixed<const R: usize>(l: &[[f64; R]; R], b: &mut [f64; R]) {
    for i in 0..R {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s / l[i][i];
    }
    for i in (0..R).rev() {
        let mut s = b[i];
        for k in i + 1..R {
            s -= l[k][i] * b[k];
        }
        b[i] = s / l[i][i];
    }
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

/// G = A Aᵀ + d² I for the first `cols` columns of the rows of A (row stride `stride`).
#[inline]
fn gram(a: &[f64], rows: usize, cols: usize, stride: usize, d2: f64, g: &mut [f64]) {
    for i in 0..rows {
        let ai = &a[i * stride..i * stride + cols];
        for k in 0..=i {
            let ak = &a[k * stride..k * stride + cols];
            let mut s: f64 = ai.iter().zip(ak).map(|(x, y)| x * y).sum();
            if i == k {
                s += d2;
            }
            g[i * rows + k] = s;
            g[k * rows + i] = s;
        }
    }
}

/// In-place lower Cholesky factor of an r × r SPD matrix. Refuses a pivot below
/// 1e-13 × the largest diagonal entry (numerically rank-deficient).
#[inline]
fn cholesky(g: &mut [f64], r: usize) -> std::result::Result<(), ()> {
    let scale = (0..r).map(|i| g[i * r + i]).fold(0.0, f64::max);
    let tol = 1e-13 * scale;
    if scale <= 0.0 || !scale.is_finite() {
        return Err(());
    }
    for j in 0..r {
        let mut d = g[j * r + j];
        for k in 0..j {
            d -= g[j * r + k] * g[j * r + k];
        }
        if d <= tol {
            return Err(());
        }
        let d = d.sqrt();
        g[j * r + j] = d;
        for i in j + 1..r {
            let mut s = g[i * r + j];
            for k in 0..j {
                s -= g[i * r + k] * g[j * r + k];
            }
            g[i * r + j] = s / d;
        }
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place.
#[inline]
fn chol_solve(l: &[f64], r: usize, b: &mut [f64]) {
    for i in 0..r {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * r + k] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
    for i in (0..r).rev() {
        let mut s = b[i];
        for k in i + 1..r {
            s -= l[k * r + i] * b[k];
        }
        b[i] = s / l[i * r + i];
    }
}

/// out = A x (A r × n row-major).
#[inline]
fn mul(a: &[f64], r: usize, n: usize, x: &[f64], out: &mut [f64]) {
    for i in 0..r {
        out[i] = a[i * n..(i + 1) * n]
            .iter()
            .zip(x)
            .map(|(p, q)| p * q)
            .sum();
    }
}

/// out = Aᵀ y (A r × n row-major).
#[inline]
fn mul_t(a: &[f64], r: usize, n: usize, y: &[f64], out: &mut [f64]) {
    out[..n].fill(0.0);
    for i in 0..r {
        let yi = y[i];
        for (o, &v) in out[..n].iter_mut().zip(&a[i * n..(i + 1) * n]) {
            *o += yi * v;
        }
    }
}

thread_local! {
    static WORKSPACE: RefCell<Option<DcmWorkspace>> = const { RefCell::new(None) };
}

/// One DCM step: writes θ̇ (2m values, in the coordinates `coords`) to `out`.
///
/// * `tip_velocity`: ẋ, 3 values ([ṗ]) for [`Task::Position`], 6 ([ṗ; ω]) for [`Task::Pose`],
///   base-frame components; matched with the hybrid Jacobian rows (E16).
/// * `points`: frame indices k ∈ 1..=m−1 of the characteristic points (origins of Σk);
///   `point_velocities[i]` is Ṗ_k and `alphas[i]` its scale factor α_k.
/// * `damping`: d ≥ 0 of J⁺ = Jᵀ(JJᵀ + d²I)⁻¹, used for every pseudo-inverse of the step.
///
/// Uses a thread-local [`DcmWorkspace`]; hold one yourself to control its lifetime.
#[allow(clippy::too_many_arguments)]
pub fn dcm_step(
    robot: &Robot,
    q: &[f64],
    coords: Coordinates,
    tip_velocity: &[f64],
    task: Task,
    points: &[usize],
    point_velocities: &[[f64; 3]],
    alphas: &[f64],
    damping: f64,
    method: Method,
    out: &mut [f64],
) -> Result<()> {
    WORKSPACE.with(|cell| {
        let mut slot = cell.borrow_mut();
        let ws = match slot.as_mut() {
            Some(ws) if ws.m == robot.n_segments() => ws,
            _ => slot.insert(DcmWorkspace::new(robot)),
        };
        ws.step(
            robot,
            q,
            coords,
            tip_velocity,
            task,
            points,
            point_velocities,
            alphas,
            damping,
            method,
            out,
        )
    })
}

/// Rotation vector of R (axis·angle, angle in [0, π]): the SO(3) logarithm, robust near 0
/// and π.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let tr = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let cos = ((tr - 1.0) * 0.5).clamp(-1.0, 1.0);
    let axis2 = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ); // = 2 sin θ · axis
    let sin2 = axis2.norm(); // 2 sin θ
    let angle = (0.5 * sin2).atan2(cos);
    if angle < 1e-6 {
        // θ/(2 sin θ) → 1/2 + θ²/12
        return axis2 * (0.5 + angle * angle / 12.0);
    }
    if cos > -0.99 {
        return axis2 * (angle / sin2);
    }
    // near π: axis from the symmetric part, R + Rᵀ = 2 cos θ I + 2(1 − cos θ) a aᵀ
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let (mut best, mut bi) = (-1.0, 0);
    for i in 0..3 {
        if b[(i, i)] > best {
            best = b[(i, i)];
            bi = i;
        }
    }
    // column bi of b is (1 − cos θ)·a·a_bi
    let mut a = Vector3::new(b[(0, bi)], b[(1, bi)], b[(2, bi)]).normalize();
    if a.dot(&axis2) < 0.0 {
        a = -a;
    }
    a * angle
}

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

    fn bent(m: usize, seed: u64) -> Vec<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..2 * m)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                4.0 * u - 2.0 + 0.5
            })
            .collect()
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
                    let res = dcm_step(&r, &q, coords, &v[..rows], task, &points, &pv, &alphas,
                                       0.0, method, &mut out);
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
                    &zero[..task.rows()],
                    task,
                    &[3],
                    &[[0.1, 0.2, -0.3]],
                    &[2.0],
                    0.0,
                    Method::Paper,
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
            &xd,
            Task::Position,
            &points,
            &pv,
            &alphas,
            0.0,
            Method::TaskPriority,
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
            &xd,
            Task::Position,
            &points[..1],
            &pv[..1],
            &alphas[..1],
            0.0,
            Method::Paper,
            &mut paper,
        )
        .unwrap();
        let jk = hybrid(&r, &q, coords, 2);
        let got = matvec(&jk, 3, 2 * m, &paper);
        let want: Vec<f64> = pv[0].iter().map(|v| v * alphas[0]).collect();
        assert!(rel_err(&got, &want) > 1e-3);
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
            &[0.0, 0.0, 0.01],
            Task::Position,
            &[],
            &[],
            &[],
            0.0,
            Method::Paper,
            &mut out,
        );
        assert!(matches!(e, Err(Error::Singular { arg: "damping", .. })));
        dcm_step(
            &r,
            &q,
            Coordinates::Curvature,
            &[0.01, 0.0, 0.0],
            Task::Position,
            &[1],
            &[[0.0, 0.01, 0.0]],
            &[1.0],
            1e-3,
            Method::TaskPriority,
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
                v,
                Task::Position,
                pts,
                pv,
                al,
                d,
                Method::Paper,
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

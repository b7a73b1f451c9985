//! Closed-loop DCM motion planning (§IV) with obstacle repulsion, entirely in Rust.
//!
//! The tip path is given as T samples at t_i = i·dt (the time law, e.g. the quintic of
//! ERRATA E20, is the caller's: see [`crate::scenarios`]). Between samples the reference is
//! linear in position, x_d(t_i + τ) = x_i + τ·v_i with v_i = (x_{i+1} − x_i)/dt, and geodesic
//! in orientation, R_d = exp(τ·ω_i^)·R_i with ω_i = log(R_{i+1}R_iᵀ)/dt. Each step integrates
//! θ̇ = DCM(ẋ) by classical RK4 (C.6: closed loop), with
//!
//!   ẋ = [v_i + K·(x_d − p);  ω_i + K·log(R_d Rᵀ)]
//!
//! (the orientation rows only for a pose task: poses in the path, or `hold_orientation`, which
//! holds the tip orientation of q0 with ω_i = 0).
//!
//! **Characteristic points and repulsion.** For characteristic point k (origin of Σk) the
//! relevant clearance from obstacle o, c_ko, is the smallest clearance of the two segments that
//! meet at Σk (segments k and k+1, 1-based), with the outward normal n_ko there. With the
//! influence distance ρ and the margin μ, each obstacle contributes a weight
//! w_ko = clamp((ρ − c_ko)/(ρ − μ), 0, 2) (0 beyond ρ, 1 at the margin, growing to 2 at
//! μ − (ρ − μ)), and the point is given the repulsive velocity
//!
//!   Ṗ_k = v_rep · Σ_o w_ko n_ko      (the gradient direction of a potential of the clearance).
//!
//! With [`Alphas::Auto`], α_k = α_max · min(1, max_o w_ko) grows with proximity (the paper's
//! potential-field suggestion for the scale factors); [`Alphas::Fixed`] and
//! [`Alphas::Schedule`] give α directly. A point with no obstacle within ρ is passed with
//! α = 0 (no task; for the task-priority method this frees the point instead of pinning it).
//! Repulsion and α are evaluated at the start of each step and held over its RK4 stages
//! (zero-order hold); the tip task is integrated to RK4 accuracy.
//!
//! **Limits.** After each step, a segment whose |κ| exceeds its `max_curvature` (when
//! declared) or the physical range of the tendons through it (`Robot::curvature_limits`,
//! ERRATA S4, S10) is saturated radially (κ scaled, φ
//! kept) and flagged in `clipped`; so is a segment whose tendons leave their declared stroke
//! range (`Robot::saturate_stroke`). Saturation breaks tip tracking while it is active.

use crate::dcm::{rotation_log, DcmWorkspace, Method, Task};
use crate::error::{check_finite, Error, Result};
use crate::ik::check_tip_distance;
use crate::model::{Coordinates, Reference};
use crate::obstacles::{Closest, LocalArc, Obstacle};
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The tip path, T samples at t_i = i·dt.
#[derive(Debug, Clone, Copy)]
pub enum TipPath<'a> {
    /// T × 3 positions, flat row-major.
    Positions(&'a [f64]),
    /// T × 4 × 4 homogeneous poses, flat row-major.
    Poses(&'a [f64]),
}

/// Scale factors of the characteristic points.
#[derive(Debug, Clone, Copy)]
pub enum Alphas<'a> {
    /// α_k grows with proximity up to `PlanOptions::alpha_max`.
    Auto,
    /// One α per point, constant.
    Fixed(&'a [f64]),
    /// T × s, flat row-major: α of every point at every sample.
    Schedule(&'a [f64]),
}

/// Tuning of [`plan_dcm`]. `Default` is the E20 working set (gain 5) with the settings the
/// scenarios use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Coordinates of q0 and of the returned q (curvature: singularity-free, default).
    pub coords: Coordinates,
    /// Hold the tip orientation of q0 (pose task). Not allowed with a pose path.
    pub hold_orientation: bool,
    /// Closed-loop gain K (1/s).
    pub gain: f64,
    /// Damping d of every pseudo-inverse (E15); > 0 is needed near S6/S7.
    pub damping: f64,
    /// Clearance (m) at which the repulsion has unit weight.
    pub margin: f64,
    /// Clearance (m) beyond which an obstacle does not act; must exceed `margin`.
    pub influence: f64,
    /// Repulsive speed v_rep (m/s) at unit weight.
    pub repulsion_speed: f64,
    /// Largest α of `Alphas::Auto`.
    pub alpha_max: f64,
    /// DCM method.
    pub method: Method,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            coords: Coordinates::Curvature,
            hold_orientation: false,
            gain: 5.0,
            damping: 1e-4,
            margin: 0.01,
            influence: 0.08,
            repulsion_speed: 0.1,
            alpha_max: 5.0,
            method: Method::Paper,
        }
    }
}

/// A planned motion; every per-step array has T rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Number of samples T.
    pub n_steps: usize,
    /// 2m, n_tendons and the number of characteristic points s.
    pub n_config: usize,
    pub n_tendons: usize,
    pub n_points: usize,
    /// t_i = i·dt (s).
    pub t: Vec<f64>,
    /// T × 2m configurations in `PlanOptions::coords`.
    pub q: Vec<f64>,
    /// T × n_tendons base-referenced tendon lengths (m).
    pub tendon_lengths: Vec<f64>,
    /// |x_d − p| per step (m).
    pub tip_position_error: Vec<f64>,
    /// Angle of R_d Rᵀ per step (rad); NaN for a position task (orientation free).
    pub tip_orientation_error: Vec<f64>,
    /// Smallest clearance over obstacles and the whole backbone per step (m; +inf without
    /// obstacles).
    pub clearance: Vec<f64>,
    /// T × s scale factors actually used in the step starting at each sample (0: inactive).
    pub alphas: Vec<f64>,
    /// Whether any clearance was < 0.
    pub collided: bool,
    /// T × m: segment saturated at the end of the step reaching each sample.
    pub clipped: Vec<bool>,
    /// Number of saturations.
    pub clip_count: usize,
}

impl Plan {
    pub fn max_tip_position_error(&self) -> f64 {
        self.tip_position_error.iter().cloned().fold(0.0, f64::max)
    }
    /// Max orientation error (rad), NaN for a position task.
    pub fn max_tip_orientation_error(&self) -> f64 {
        self.tip_orientation_error
            .iter()
            .cloned()
            .fold(f64::NAN, f64::max)
    }
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().cloned().fold(f64::INFINITY, f64::min)
    }
}

/// The reference pose of the path at a sample.
struct Reference_ {
    p: Vec<Vector3<f64>>,
    r: Option<Vec<Matrix3<f64>>>,
}

fn parse_path(path: TipPath, hold: Option<Matrix3<f64>>) -> Result<Reference_> {
    let (flat, stride) = match path {
        TipPath::Positions(x) => (x, 3),
        TipPath::Poses(x) => (x, 16),
    };
    let t = flat.len() / stride;
    if flat.len() % stride != 0 || t < 2 {
        return Err(Error::Shape {
            arg: "tip_path",
            expected: if stride == 3 {
                "(T, 3) with T >= 2".into()
            } else {
                "(T, 4, 4) with T >= 2".into()
            },
            got: format!("{} values", flat.len()),
        });
    }
    check_finite("tip_path", flat)?;
    let reference = match path {
        TipPath::Positions(x) => Reference_ {
            p: x.chunks_exact(3)
                .map(|c| Vector3::new(c[0], c[1], c[2]))
                .collect(),
            r: hold.map(|r| vec![r; t]),
        },
        TipPath::Poses(x) => {
            if hold.is_some() {
                return Err(Error::Domain {
                    arg: "hold_orientation",
                    reason: "the tip path gives poses, whose orientation is the task; pass \
                             positions to hold q0's orientation"
                        .into(),
                });
            }
            let mut p = Vec::with_capacity(t);
            let mut r = Vec::with_capacity(t);
            for (i, c) in x.chunks_exact(16).enumerate() {
                let rot = Matrix3::new(c[0], c[1], c[2], c[4], c[5], c[6], c[8], c[9], c[10]);
                let err = (rot.transpose() * rot - Matrix3::identity()).abs().max();
                let last = [c[12], c[13], c[14], c[15]];
                if err > 1e-9 || rot.determinant() < 0.0 || last != [0.0, 0.0, 0.0, 1.0] {
                    return Err(Error::Domain {
                        arg: "tip_path",
                        reason: format!(
                            "pose {i} is not a rigid transform (|RᵀR − I| = {err:.2e}, last row \
                             {last:?})"
                        ),
                    });
                }
                p.push(Vector3::new(c[3], c[7], c[11]));
                r.push(rot);
            }
            Reference_ { p, r: Some(r) }
        }
    };
    // B15: a sample beyond MAX_TIP_DISTANCE makes |x_d − p| and the feed-forward overflow
    for (i, p) in reference.p.iter().enumerate() {
        check_tip_distance("tip_path", || format!("sample {i}"), p)?;
    }
    Ok(reference)
}

fn positive_finite(arg: &'static str, x: f64, allow_zero: bool) -> Result<()> {
    let ok = x.is_finite() && (x > 0.0 || (allow_zero && x == 0.0));
    if ok {
        Ok(())
    } else {
        Err(Error::Domain {
            arg,
            reason: format!(
                "must be finite and {} 0, got {x}",
                if allow_zero { "≥" } else { ">" }
            ),
        })
    }
}

/// Clearance of every (segment, obstacle) pair that matters: exact where a cheap lower bound
/// is below the influence distance or below the best exact value found.
struct ClearanceTable {
    n_obs: usize,
    /// m × n_obs, None when skipped (then clearance > influence and > the minimum).
    entries: Vec<Option<Closest>>,
    bounds: Vec<(f64, usize)>,
}

impl ClearanceTable {
    fn new(m: usize, n_obs: usize) -> Self {
        Self {
            n_obs,
            entries: vec![None; m * n_obs],
            bounds: Vec::with_capacity(m * n_obs),
        }
    }

    /// Returns the minimum clearance.
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        frames: &[Pose],
        obstacles: &[Obstacle],
        influence: f64,
        wanted: &[bool],
    ) -> f64 {
        if self.n_obs == 0 {
            return f64::INFINITY;
        }
        self.bounds.clear();
        for (i, seg) in robot.segments().iter().enumerate() {
            let la = LocalArc::new(q_kx(q, coords, i), q_ky(q, coords, i), seg.length);
            let mid = frames[i].p + frames[i].r * la.point(0.5 * seg.length).0;
            let rad = seg.radius.unwrap_or(0.0);
            for (o, obs) in obstacles.iter().enumerate() {
                // every point of the arc is within ℓ/2 (arc length) of its midpoint
                let lb = obs.ball_lower_bound(&mid, 0.5 * seg.length) - rad;
                self.bounds.push((lb, i * self.n_obs + o));
                self.entries[i * self.n_obs + o] = None;
            }
        }
        self.bounds
            .sort_unstable_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        let mut best = f64::INFINITY;
        for &(lb, idx) in &self.bounds {
            let (i, o) = (idx / self.n_obs, idx % self.n_obs);
            if lb >= best && !(wanted[i] && lb < influence) {
                continue;
            }
            let seg = &robot.segments()[i];
            let c = obstacles[o].closest_on_arc(
                &frames[i],
                q_kx(q, coords, i),
                q_ky(q, coords, i),
                seg.length,
                seg.radius.unwrap_or(0.0),
                i,
                robot.arc_start(i),
            );
            best = best.min(c.clearance);
            self.entries[idx] = Some(c);
        }
        best
    }
}

#[inline]
fn q_kx(q: &[f64], coords: Coordinates, i: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * i],
        Coordinates::KappaPhi => q[2 * i] * q[2 * i + 1].cos(),
    }
}

#[inline]
fn q_ky(q: &[f64], coords: Coordinates, i: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * i + 1],
        Coordinates::KappaPhi => q[2 * i] * q[2 * i + 1].sin(),
    }
}

/// |κ| of segment `seg` of q.
#[inline]
fn segment_kappa(q: &[f64], coords: Coordinates, seg: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * seg].hypot(q[2 * seg + 1]),
        Coordinates::KappaPhi => q[2 * seg].abs(),
    }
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
    let coords = opt.coords;
    // every refusal of q0 by the configuration checks names q0 (B12, B21)
    robot.check_q(q0).map_err(|e| e.for_arg("q0"))?;
    positive_finite("dt", dt, false)?;
    positive_finite("gain", opt.gain, true)?;
    positive_finite("damping", opt.damping, true)?;
    positive_finite("margin", opt.margin, true)?;
    positive_finite("repulsion_speed", opt.repulsion_speed, true)?;
    positive_finite("alpha_max", opt.alpha_max, true)?;
    if !(opt.influence.is_finite() && opt.influence > opt.margin) {
        return Err(Error::Domain {
            arg: "influence",
            reason: format!(
                "must be finite and > margin = {}, got {}",
                opt.margin, opt.influence
            ),
        });
    }
    let m = robot.n_segments();
    let n = 2 * m;
    for (idx, &k) in points.iter().enumerate() {
        if k == 0 || k >= m {
            return Err(Error::Domain {
                arg: "points",
                reason: format!(
                    "characteristic points are frame indices 1..={} (origins of Σ1 … Σ(m−1)), \
                     got {k}",
                    m.saturating_sub(1)
                ),
            });
        }
        if points[..idx].contains(&k) {
            return Err(Error::Domain {
                arg: "points",
                reason: format!("frame {k} is listed twice"),
            });
        }
    }
    let s = points.len();
    let mut ws = DcmWorkspace::new(robot);
    ws.reserve_points(robot, s);
    ws.load(robot, q0, coords).map_err(|e| e.for_arg("q0"))?;
    let r0 = ws.tip_pose().r;
    let reference = parse_path(tip_path, opt.hold_orientation.then_some(r0))?;
    let t_len = reference.p.len();
    // |Δp| ≤ 2·MAX_TIP_DISTANCE and angles ≤ π: only a tiny dt overflows the feed-forward
    for i in 0..t_len - 1 {
        let v = (reference.p[i + 1] - reference.p[i]) / dt;
        let w = reference.r.as_ref().map_or(0.0, |r| {
            rotation_log(&(r[i + 1] * r[i].transpose())).norm() / dt
        });
        if !(v.iter().all(|x| x.is_finite()) && w.is_finite()) {
            return Err(Error::Domain {
                arg: "tip_path",
                reason: format!(
                    "the velocity from sample {i} to {} overflows at dt = {dt:e} s; resample \
                     the path or use a larger dt",
                    i + 1
                ),
            });
        }
    }
    match alphas {
        Alphas::Auto => {}
        Alphas::Fixed(a) => {
            if a.len() != s {
                return Err(Error::Shape {
                    arg: "alphas",
                    expected: format!("({s},)"),
                    got: format!("({},)", a.len()),
                });
            }
            check_finite("alphas", a)?;
        }
        Alphas::Schedule(a) => {
            if a.len() != s * t_len {
                return Err(Error::Shape {
                    arg: "alphas",
                    expected: format!("({t_len}, {s})"),
                    got: format!("{} values", a.len()),
                });
            }
            check_finite("alphas", a)?;
        }
    }
    let task = if reference.r.is_some() {
        Task::Pose
    } else {
        Task::Position
    };
    let nt = robot.n_tendons();
    let mut plan = Plan {
        n_steps: t_len,
        n_config: n,
        n_tendons: nt,
        n_points: s,
        t: (0..t_len).map(|i| i as f64 * dt).collect(),
        q: vec![0.0; t_len * n],
        tendon_lengths: vec![0.0; t_len * nt],
        tip_position_error: vec![0.0; t_len],
        tip_orientation_error: vec![f64::NAN; t_len],
        clearance: vec![f64::INFINITY; t_len],
        alphas: vec![0.0; t_len * s],
        collided: false,
        clipped: vec![false; t_len * m],
        clip_count: 0,
    };
    let mut table = ClearanceTable::new(m, obstacles.len());
    let mut q = q0.to_vec();
    let mut frames = vec![Pose::identity(); m + 1];
    let mut pvel = vec![[0.0; 3]; s];
    let mut alpha_now = vec![0.0; s];
    let mut k1 = vec![0.0; n];
    let mut k2 = vec![0.0; n];
    let mut k3 = vec![0.0; n];
    let mut k4 = vec![0.0; n];
    let mut qs = vec![0.0; n];
    // max_curvature and the physical range of every tendon through each segment (S4, S10)
    let limits = robot.curvature_limits();

    let has_stroke = robot.has_stroke_limits();
    // the plan starts at q0, so q0 itself must respect the declared limits
    for (seg, &lim) in limits.iter().enumerate() {
        let kappa = segment_kappa(q0, coords, seg);
        if kappa > lim {
            return Err(Error::Domain {
                arg: "q0",
                reason: format!(
                    "segment {} starts at |κ| = {kappa} 1/m, beyond its limit {lim} 1/m \
                     (max_curvature or the tendons' κ < 1/R)",
                    seg + 1
                ),
            });
        }
    }
    if has_stroke {
        let mut probe = q0.to_vec();
        let mut first = None;
        robot.saturate_stroke(&mut probe, coords, |i| {
            first.get_or_insert(i);
        })?;
        if let Some(i) = first {
            return Err(Error::Domain {
                arg: "q0",
                reason: format!(
                    "the tendons of segment {} start outside their stroke range",
                    i + 1
                ),
            });
        }
    }

    // segments whose clearance feeds a characteristic point (they meet at its frame)
    let mut wanted = vec![false; m];
    for &k in points {
        wanted[k - 1] = true;
        wanted[k] = true;
    }
    // Records sample i at the current q; `ws` must hold the kinematics of q.
    let record = |i: usize,
                  q: &[f64],
                  ws: &DcmWorkspace,
                  frames: &mut [Pose],
                  table: &mut ClearanceTable,
                  plan: &mut Plan|
     -> Result<()> {
        frames.copy_from_slice(ws.frames());
        let tip = ws.tip_pose();
        plan.q[i * n..(i + 1) * n].copy_from_slice(q);
        plan.tip_position_error[i] = (reference.p[i] - tip.p).norm();
        if let Some(r) = &reference.r {
            plan.tip_orientation_error[i] = rotation_log(&(r[i] * tip.r.transpose())).norm();
        }
        let c = table.update(robot, q, coords, frames, obstacles, opt.influence, &wanted);
        plan.clearance[i] = c;
        if c < 0.0 {
            plan.collided = true;
        }
        robot.tendon_lengths_into(
            q,
            coords,
            Reference::Base,
            &mut plan.tendon_lengths[i * nt..(i + 1) * nt],
        )
    };
    record(0, &q, &ws, &mut frames, &mut table, &mut plan)?;

    let span = opt.influence - opt.margin;
    for i in 0..t_len - 1 {
        // repulsion and α at the start of the step (zero-order hold)
        for (idx, &k) in points.iter().enumerate() {
            let mut v = Vector3::zeros();
            let mut wmax: f64 = 0.0;
            for o in 0..obstacles.len() {
                let mut best: Option<&Closest> = None;
                for seg in [k - 1, k] {
                    if let Some(c) = table.entries[seg * obstacles.len() + o].as_ref() {
                        if best.is_none_or(|b| c.clearance < b.clearance) {
                            best = Some(c);
                        }
                    }
                }
                if let Some(c) = best {
                    let w = ((opt.influence - c.clearance) / span).clamp(0.0, 2.0);
                    if w > 0.0 {
                        v += c.normal * (w * opt.repulsion_speed);
                        wmax = wmax.max(w);
                    }
                }
            }
            pvel[idx] = [v[0], v[1], v[2]];
            let active = wmax > 0.0;
            alpha_now[idx] = if !active {
                0.0
            } else {
                match alphas {
                    Alphas::Auto => opt.alpha_max * wmax.min(1.0),
                    Alphas::Fixed(a) => a[idx],
                    Alphas::Schedule(a) => a[i * s + idx],
                }
            };
        }
        plan.alphas[i * s..(i + 1) * s].copy_from_slice(&alpha_now);

        let p0 = reference.p[i];
        let v_ff = (reference.p[i + 1] - p0) / dt;
        let (r_i, w_ff) = match &reference.r {
            Some(r) => (
                Some(r[i]),
                rotation_log(&(r[i + 1] * r[i].transpose())) / dt,
            ),
            None => (None, Vector3::zeros()),
        };
        let rhs =
            |tau: f64, qx: Option<&[f64]>, out: &mut [f64], ws: &mut DcmWorkspace| -> Result<()> {
                if let Some(qx) = qx {
                    ws.load(robot, qx, coords)?;
                }
                let tip = ws.tip_pose();
                let e = p0 + v_ff * tau - tip.p;
                let lin = v_ff + e * opt.gain;
                let mut xd = [lin[0], lin[1], lin[2], 0.0, 0.0, 0.0];
                if let Some(ri) = r_i {
                    let rd = if w_ff == Vector3::zeros() {
                        ri
                    } else {
                        Rotation3::new(w_ff * tau).into_inner() * ri
                    };
                    let er = rotation_log(&(rd * tip.r.transpose()));
                    let ang = w_ff + er * opt.gain;
                    xd[3] = ang[0];
                    xd[4] = ang[1];
                    xd[5] = ang[2];
                }
                ws.solve(
                    &xd[..task.rows()],
                    task,
                    points,
                    &pvel,
                    &alpha_now,
                    opt.damping,
                    opt.method,
                    out,
                )
            };
        let h = dt;
        // the workspace holds q already (loaded for the record)
        rhs(0.0, None, &mut k1, &mut ws)?;
        for c in 0..n {
            qs[c] = q[c] + 0.5 * h * k1[c];
        }
        rhs(0.5 * h, Some(&qs), &mut k2, &mut ws)?;
        for c in 0..n {
            qs[c] = q[c] + 0.5 * h * k2[c];
        }
        rhs(0.5 * h, Some(&qs), &mut k3, &mut ws)?;
        for c in 0..n {
            qs[c] = q[c] + h * k3[c];
        }
        rhs(h, Some(&qs), &mut k4, &mut ws)?;
        for c in 0..n {
            q[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
        }
        if let Some(j) = q.iter().position(|x| !x.is_finite()) {
            return Err(Error::Singular {
                arg: "damping",
                reason: format!(
                    "the integration diverged at step {i} (q[{j}] = {}); increase damping",
                    q[j]
                ),
            });
        }
        // saturation of |κ|
        for (seg, &lim) in limits.iter().enumerate() {
            let kappa = segment_kappa(&q, coords, seg);
            if kappa > lim {
                let f = lim / kappa;
                q[2 * seg] *= f;
                if coords == Coordinates::Curvature {
                    q[2 * seg + 1] *= f;
                }
                plan.clipped[(i + 1) * m + seg] = true;
                plan.clip_count += 1;
            }
        }
        // saturation to the tendon stroke ranges, where declared
        if has_stroke {
            let row = &mut plan.clipped[(i + 1) * m..(i + 2) * m];
            let count = &mut plan.clip_count;
            robot.saturate_stroke(&mut q, coords, |seg| {
                if !row[seg] {
                    row[seg] = true;
                    *count += 1;
                }
            })?;
        }
        ws.load(robot, &q, coords)?;
        record(i + 1, &q, &ws, &mut frames, &mut table, &mut plan)?;
    }
    // the last sample starts no step: repeat the final α
    if t_len >= 2 && s > 0 {
        let (a, b) = plan.alphas.split_at_mut((t_len - 1) * s);
        b.copy_from_slice(&a[(t_len - 2) * s..]);
    }
    Ok(plan)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Convention, Segment};

    fn robot(m: usize) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.2, 0.015, None, None, Some(0.02), None).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    fn line(robot: &Robot, q0: &[f64], dir: [f64; 3], t: usize) -> Vec<f64> {
        let p0 = robot.frames(q0, Coordinates::Curvature).unwrap()[robot.n_segments()].p;
        (0..t)
            .flat_map(|i| {
                let u = i as f64 / (t - 1) as f64;
                let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                [p0[0] + s * dir[0], p0[1] + s * dir[1], p0[2] + s * dir[2]]
            })
            .collect()
    }

    #[test]
    fn validation_errors() {
        let r = robot(3);
        let q0 = [2.0, 0.5, 1.0, -1.0, 1.5, 0.2];
        let path = line(&r, &q0, [0.0, 0.0, 0.05], 11);
        let o = PlanOptions::default();
        let arg = |e: Error| match e {
            Error::Shape { arg, .. } | Error::Domain { arg, .. } | Error::NonFinite { arg, .. } => {
                arg
            }
            other => panic!("{other:?}"),
        };
        let p = TipPath::Positions(&path);
        let run =
            |q0: &[f64],
             p: TipPath,
             dt: f64,
             obs: &[Obstacle],
             pts: &[usize],
             a: Alphas,
             o: &PlanOptions| { plan_dcm(&r, q0, p, dt, obs, pts, a, o).unwrap_err() };
        assert_eq!(
            arg(run(&q0[..4], p, 0.01, &[], &[], Alphas::Auto, &o)),
            "q0"
        );
        assert_eq!(arg(run(&q0, p, 0.0, &[], &[], Alphas::Auto, &o)), "dt");
        assert_eq!(arg(run(&q0, p, -1.0, &[], &[], Alphas::Auto, &o)), "dt");
        assert_eq!(
            arg(run(
                &q0,
                TipPath::Positions(&path[..31]),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o
            )),
            "tip_path"
        );
        let mut bad = path.clone();
        bad[7] = f64::NAN;
        assert_eq!(
            arg(run(
                &q0,
                TipPath::Positions(&bad),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o
            )),
            "tip_path"
        );
        assert_eq!(
            arg(run(&q0, p, 0.01, &[], &[3], Alphas::Auto, &o)),
            "points"
        );
        assert_eq!(
            arg(run(&q0, p, 0.01, &[], &[1, 1], Alphas::Auto, &o)),
            "points"
        );
        assert_eq!(
            arg(run(&q0, p, 0.01, &[], &[1], Alphas::Fixed(&[1.0, 2.0]), &o)),
            "alphas"
        );
        assert_eq!(
            arg(run(
                &q0,
                p,
                0.01,
                &[],
                &[1],
                Alphas::Schedule(&[1.0; 10]),
                &o
            )),
            "alphas"
        );
        let o2 = PlanOptions {
            influence: 0.005,
            ..o
        };
        assert_eq!(
            arg(run(&q0, p, 0.01, &[], &[], Alphas::Auto, &o2)),
            "influence"
        );
        let o3 = PlanOptions { damping: -1.0, ..o };
        assert_eq!(
            arg(run(&q0, p, 0.01, &[], &[], Alphas::Auto, &o3)),
            "damping"
        );
        let poses = vec![0.0; 16 * 11];
        let o4 = PlanOptions {
            hold_orientation: true,
            ..o
        };
        assert_eq!(
            arg(run(
                &q0,
                TipPath::Poses(&poses),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o
            )),
            "tip_path"
        );
        let mut id = vec![0.0; 16 * 11];
        for c in id.chunks_exact_mut(16) {
            c[0] = 1.0;
            c[5] = 1.0;
            c[10] = 1.0;
            c[15] = 1.0;
        }
        assert_eq!(
            arg(run(
                &q0,
                TipPath::Poses(&id),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o4
            )),
            "hold_orientation"
        );
        // B21 in the planner: the range check of the configuration names q0
        assert_eq!(
            arg(run(&[1e150; 6], p, 0.01, &[], &[], Alphas::Auto, &o)),
            "q0"
        );
        // B15: samples beyond MAX_TIP_DISTANCE, and a feed-forward velocity that overflows
        for far in [1.000001e150, 1e154, 1e300, 1.7976931348623157e308] {
            let mut bad = path.clone();
            bad[4] = far;
            let e = run(
                &q0,
                TipPath::Positions(&bad),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o,
            );
            assert_eq!(arg(e), "tip_path");
            let mut poses = id.clone();
            poses[16 * 3 + 7] = -far;
            let e = run(
                &q0,
                TipPath::Poses(&poses),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &o,
            );
            assert_eq!(arg(e), "tip_path");
        }
        let mut jump = path.clone();
        jump[3] = 1e10;
        assert_eq!(
            arg(run(
                &q0,
                TipPath::Positions(&jump),
                1e-300,
                &[],
                &[],
                Alphas::Auto,
                &o
            )),
            "tip_path"
        );
    }

    #[test]
    fn far_paths_give_finite_errors() {
        // B15: a path far out of reach (but within MAX_TIP_DISTANCE) is tracked as well as
        // it can be, and every per-step error is the finite distance
        let r = robot(2);
        let q0 = [3.0, 0.5, 2.0, 0.0];
        for far in [1e3, 1e100, 5e149] {
            let path = vec![far; 9];
            for gain in [0.0, 5.0] {
                let plan = plan_dcm(
                    &r,
                    &q0,
                    TipPath::Positions(&path),
                    0.01,
                    &[],
                    &[],
                    Alphas::Auto,
                    &PlanOptions {
                        gain,
                        ..Default::default()
                    },
                )
                .unwrap();
                assert!(plan.q.iter().all(|v| v.is_finite()));
                for e in &plan.tip_position_error {
                    assert!(e.is_finite() && (e / (far * 3f64.sqrt()) - 1.0).abs() < 1e-2);
                }
            }
        }
    }

    #[test]
    fn tracks_a_line_and_saturates_curvature() {
        let q0 = [2.0, 0.5, 1.0, -1.0, 1.5, 0.2];
        let free = robot(3);
        let path = line(&free, &q0, [-0.03, 0.02, -0.02], 201);
        let plan = plan_dcm(
            &free,
            &q0,
            TipPath::Positions(&path),
            0.01,
            &[],
            &[],
            Alphas::Auto,
            &PlanOptions::default(),
        )
        .unwrap();
        assert!(
            plan.max_tip_position_error() < 1e-5,
            "{}",
            plan.max_tip_position_error()
        );
        assert!(plan.max_tip_orientation_error().is_nan());
        assert_eq!(plan.clip_count, 0);
        assert_eq!(plan.q.len(), 201 * 6);
        assert_eq!(plan.tendon_lengths.len(), 201 * 9);
        assert!(plan.clearance.iter().all(|c| c.is_infinite()));
        // the same with |κ| ≤ 3 1/m declared: saturation holds the limit and is recorded
        let segs = (0..3)
            .map(|_| Segment::new(0.2, 0.015, None, None, Some(0.02), Some(3.0)).unwrap())
            .collect();
        let r = Robot::new(segs, Convention::TorsionFree).unwrap();
        let plan = plan_dcm(
            &r,
            &q0,
            TipPath::Positions(&path),
            0.01,
            &[],
            &[],
            Alphas::Auto,
            &PlanOptions::default(),
        )
        .unwrap();
        assert!(plan.clip_count > 0);
        assert_eq!(plan.clip_count, plan.clipped.iter().filter(|&&c| c).count());
        for row in plan.q.chunks_exact(6) {
            for seg in 0..3 {
                assert!(row[2 * seg].hypot(row[2 * seg + 1]) <= 3.0 + 1e-12);
            }
        }
    }
}

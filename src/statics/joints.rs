//! Statics of a disk chain whose joints are sequences of hinges: universal joints (a hinge
//! pair), hinge triples or single hinges, as MuJoCo TDCR models join their links.
//!
//! The geometry and the loads are those of `chain.rs` (disk j at
//! T_{j−1}·Trans(ds/2)·R_j·Trans(ds/2), tendon chords between holes, each disk's weight at its
//! origin, the tip wrench at the end disk's origin); only the joints differ. Joint j holds the
//! hinges i with unit axes a_i, each in the frame left by the hinges before it (MuJoCo's order
//! for several joints of one body), all at the joint's anchor, and R_j = Π exp(θ_i[a_i]) with
//! spring energy ½k_iθ_i². The coordinates are the hinge angles θ (MuJoCo's qpos of the
//! hinges, spring reference 0).
//!
//! Residual g_i = ∂E/∂θ_i = k_iθ_i + w_i·V_j, V_j = τ_j − L_j − M, with w_i the hinge's
//! base-frame axis, τ_j = Σ T (q − a_j) × û the moment of the chords across joint j about its
//! anchor a_j (q the distal hole, û the chord direction), L_j = Σ_{k distal} (x_k − a_j) × F_k
//! the moment of the distal loads and M the space-fixed tip moment. Its Jacobian, hinge i in
//! joint J and hinge l in joint J′:
//!   H_il = k_iδ_il + [l < i] (w_l × w_i)·V_J + w_i·Q w_l − w_i·S_{max(J, J′)} w_l,
//! Q w_l = w_l × τ_J for J′ < J (the chords turn rigidly), Q = T_J for J′ = J, 0 for J′ > J,
//! T_J = Σ T (r ûᵀ − (r·û)I − [r](I − ûûᵀ)[r]/|u|) (r = q − a_J, u the chord) and
//! S_j = Σ_{k distal} ((x_k − a_j)F_kᵀ − ((x_k − a_j)·F_k) I). Symmetric without a tip moment.

use super::chain::{skew, Chain};
use super::continuation::{nonconservative_eigenvalue, rescue, Equilibrium};
use super::solve::{judge, min_or_nan, norm_inf, Outcome};
use super::{StaticsOptions, StaticsResult};
use crate::error::{check_finite, Error, Result};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Unit, Vector3};

/// Largest rotation of one hinge in one Newton step (rad).
const MAX_STEP: f64 = 0.5;

/// One hinge of a joint: its axis (in the frame the hinges before it leave, disk frame for
/// the first) and its stiffness (N·m/rad, ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge {
    pub axis: [f64; 3],
    pub stiffness: f64,
}

/// The chain of `chain.rs` with hinge joints; hinges flat, joint by joint.
#[derive(Debug, Clone)]
struct HingeChain {
    chain: Chain,
    axis: Vec<Vector3<f64>>,
    stiffness: Vec<f64>,
    joint_of: Vec<usize>,
    /// First hinge of each joint, and the total at the end (n + 1 entries).
    start: Vec<usize>,
}

/// Frames, moments and residual of one configuration.
#[derive(Debug, Clone)]
struct HState {
    theta: DVector<f64>,
    /// World rotation and origin of disks 0 … N; anchors of joints 0 … N−1.
    world: Vec<Matrix3<f64>>,
    origin: Vec<Vector3<f64>>,
    anchor: Vec<Vector3<f64>>,
    /// Base-frame axis of each hinge.
    w: Vec<Vector3<f64>>,
    /// τ_j and L_j per joint (base frame).
    tau: Vec<Vector3<f64>>,
    load: Vec<Vector3<f64>>,
    g: DVector<f64>,
    /// Largest single contribution to any residual entry (N·m): the tolerance scale.
    scale: f64,
}

fn rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).into_inner()
}

impl HingeChain {
    fn dofs(&self) -> usize {
        self.axis.len()
    }

    /// Holes of a chord across joint j: on disk j and on disk j + 1 (base frame).
    fn chord(&self, s: &HState, j: usize, h: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (
            s.origin[j] + s.world[j] * h,
            s.origin[j + 1] + s.world[j + 1] * h,
        )
    }

    fn evaluate(&self, theta: DVector<f64>) -> HState {
        let c = &self.chain;
        let n = c.n();
        let mut s = HState {
            theta,
            world: vec![Matrix3::identity()],
            origin: vec![Vector3::zeros()],
            anchor: Vec::with_capacity(n),
            w: Vec::with_capacity(self.dofs()),
            tau: vec![Vector3::zeros(); n],
            load: vec![Vector3::zeros(); n],
            g: DVector::zeros(self.dofs()),
            scale: 0.0,
        };
        for j in 0..n {
            let half = 0.5 * c.ds[j];
            let a = s.origin[j] + s.world[j].column(2) * half;
            let mut u = s.world[j];
            for i in self.start[j]..self.start[j + 1] {
                s.w.push(u * self.axis[i]);
                u *= rotation(&self.axis[i], s.theta[i]);
            }
            s.origin.push(a + u.column(2) * half);
            s.world.push(u);
            s.anchor.push(a);
        }
        for j in 0..n {
            for (h, pull) in &c.pulls[j] {
                let (p, q) = self.chord(&s, j, h);
                let u = q - p;
                s.tau[j] += (q - s.anchor[j]).cross(&u) * (*pull / u.norm());
            }
        }
        // suffix sums of the loads distal to joint j: ΣF and Σ x × F
        let mut fsum = c.tip_force;
        let mut msum = s.origin[n].cross(&c.tip_force);
        for j in (0..n).rev() {
            fsum += c.weight[j];
            msum += s.origin[j + 1].cross(&c.weight[j]);
            s.load[j] = msum - s.anchor[j].cross(&fsum);
        }
        let mut scale = 0.0f64;
        for i in 0..self.dofs() {
            let j = self.joint_of[i];
            let w = &s.w[i];
            let terms = [
                self.stiffness[i] * s.theta[i],
                w.dot(&s.tau[j]),
                -w.dot(&s.load[j]),
                -w.dot(&c.tip_moment),
            ];
            s.g[i] = terms.iter().sum();
            scale = terms.iter().fold(scale, |a, x| a.max(x.abs()));
        }
        s.scale = scale;
        s
    }

    /// ∂g/∂θ (see the module docs).
    fn jacobian(&self, s: &HState) -> DMatrix<f64> {
        let c = &self.chain;
        let n = c.n();
        let mut t_mat = vec![Matrix3::zeros(); n];
        for (j, tj) in t_mat.iter_mut().enumerate() {
            for (h, pull) in &c.pulls[j] {
                let (p, q) = self.chord(s, j, h);
                let u = q - p;
                let len = u.norm();
                let uh = u / len;
                let r = q - s.anchor[j];
                let rx = skew(&r);
                let proj = Matrix3::identity() - uh * uh.transpose();
                *tj +=
                    (r * uh.transpose() - Matrix3::identity() * r.dot(&uh) - rx * proj * rx / len)
                        * *pull;
            }
        }
        let mut s_mat = vec![Matrix3::zeros(); n];
        let mut fsum = c.tip_force;
        let mut psum = s.origin[n] * c.tip_force.transpose();
        let mut dsum = s.origin[n].dot(&c.tip_force);
        for j in (0..n).rev() {
            let f = &c.weight[j];
            fsum += f;
            psum += s.origin[j + 1] * f.transpose();
            dsum += s.origin[j + 1].dot(f);
            let a = &s.anchor[j];
            s_mat[j] = psum - a * fsum.transpose() - Matrix3::identity() * (dsum - a.dot(&fsum));
        }
        let d = self.dofs();
        let mut jac = DMatrix::zeros(d, d);
        for i in 0..d {
            let jj = self.joint_of[i];
            let v = s.tau[jj] - s.load[jj] - c.tip_moment;
            let wi = &s.w[i];
            for l in 0..d {
                let jl = self.joint_of[l];
                let wl = &s.w[l];
                let mut h = if i == l { self.stiffness[i] } else { 0.0 };
                if l < i {
                    h += wl.cross(wi).dot(&v);
                }
                if jl < jj {
                    h += wi.dot(&wl.cross(&s.tau[jj]));
                } else if jl == jj {
                    h += wi.dot(&(t_mat[jj] * wl));
                }
                h -= wi.dot(&(s_mat[jj.max(jl)] * wl));
                jac[(i, l)] = h;
            }
        }
        jac
    }

    /// ∂g_i/∂T_t (dofs × tendons).
    fn tendon_gradients(&self, s: &HState) -> DMatrix<f64> {
        let c = &self.chain;
        let mut out = DMatrix::zeros(self.dofs(), c.span.len());
        for t in 0..c.span.len() {
            for j in 0..c.span[t] {
                let (p, q) = self.chord(s, j, &c.hole[t]);
                let u = q - p;
                let m = (q - s.anchor[j]).cross(&u) / u.norm();
                for i in self.start[j]..self.start[j + 1] {
                    out[(i, t)] = s.w[i].dot(&m);
                }
            }
        }
        out
    }

    fn tendon_lengths(&self, s: &HState) -> Vec<f64> {
        let c = &self.chain;
        (0..c.span.len())
            .map(|t| {
                (0..c.span[t])
                    .map(|j| {
                        let (p, q) = self.chord(s, j, &c.hole[t]);
                        (q - p).norm()
                    })
                    .sum()
            })
            .collect()
    }

    /// Backtracking line search on ‖g‖² along `dir` (capped at MAX_STEP per hinge; Armijo).
    fn line_search(&self, s: &HState, dir: &DVector<f64>) -> Option<HState> {
        let widest = dir.amax();
        let mut alpha: f64 = if widest > MAX_STEP {
            MAX_STEP / widest
        } else {
            1.0
        };
        let phi0 = s.g.norm_squared();
        for _ in 0..30 {
            let trial = self.evaluate(&s.theta + dir * alpha);
            let phi = trial.g.norm_squared();
            if phi.is_finite() && phi <= phi0 * (1.0 - 2e-4 * alpha) {
                return Some(trial);
            }
            alpha *= 0.5;
        }
        None
    }

    /// Newton iterations from θ0, then the stability check and, at a stable equilibrium, the
    /// tip compliance.
    fn newton(&self, theta0: DVector<f64>, tol_rel: f64, max_iter: usize) -> Outcome<HState> {
        let (s, iterations, failure) = self.iterate(theta0, tol_rel, max_iter);
        self.finish(s, iterations, failure, tol_rel)
    }

    /// Newton iterations from θ0; the state, the iterations and why it stopped early (None:
    /// the residual met the tolerance).
    fn iterate(
        &self,
        theta0: DVector<f64>,
        tol_rel: f64,
        max_iter: usize,
    ) -> (HState, usize, Option<String>) {
        let mut s = self.evaluate(theta0);
        let kmax = self
            .stiffness
            .iter()
            .fold(0.0f64, |a, &k| a.max(k))
            .max(s.scale);
        let mut iterations = 0;
        loop {
            let r = norm_inf(&s.g);
            if r.is_nan() {
                return (s, iterations, Some("the residual became NaN".into()));
            }
            if r <= tol_rel * s.scale.max(f64::MIN_POSITIVE) {
                return (s, iterations, None);
            }
            if iterations >= max_iter {
                let why = format!(
                    "no equilibrium within max_iterations = {max_iter} (residual {r:.3e} N·m): \
                     the load may be past a limit or buckling load"
                );
                return (s, iterations, Some(why));
            }
            iterations += 1;
            let jac = self.jacobian(&s);
            let mut next = None;
            for damping in [0.0, 1e-6, 1e-4, 1e-2, 1.0, 1e2].map(|d| d * kmax) {
                let mut a = jac.clone();
                for i in 0..a.nrows() {
                    a[(i, i)] += damping;
                }
                let Some(dir) = a.lu().solve(&(-&s.g)) else {
                    continue;
                };
                if !dir.iter().all(|x| x.is_finite()) {
                    continue;
                }
                if let Some(t) = self.line_search(&s, &dir) {
                    next = Some(t);
                    break;
                }
            }
            match next {
                Some(t) => s = t,
                None => {
                    let why = format!(
                        "the line search found no step that lowers the residual {r:.3e} N·m \
                         (a limit point: the load may exceed what the chain can hold)"
                    );
                    return (s, iterations, Some(why));
                }
            }
        }
    }

    /// d(tip position, tip rotation)/dT (6 × tendons, row-major) by the implicit function
    /// theorem: dθ = −H⁻¹ ∂g/∂T; hinge i moves the tip by w_i × (p_tip − a_i) and turns it by w_i.
    fn tip_jacobian(&self, s: &HState, jac: &DMatrix<f64>) -> Option<Vec<f64>> {
        let nt = self.chain.span.len();
        let dtheta = jac.clone().lu().solve(&(-self.tendon_gradients(s)))?;
        let tip = s.origin[self.chain.n()];
        let mut out = vec![0.0; 6 * nt];
        for t in 0..nt {
            let (mut dp, mut dr) = (Vector3::zeros(), Vector3::zeros());
            for i in 0..self.dofs() {
                let w = s.w[i] * dtheta[(i, t)];
                dp += w.cross(&(tip - s.anchor[self.joint_of[i]]));
                dr += w;
            }
            for r in 0..3 {
                out[r * nt + t] = dp[r];
                out[(3 + r) * nt + t] = dr[r];
            }
        }
        out.iter().all(|x| x.is_finite()).then_some(out)
    }

    /// The potential energy of the conservative loads (J): springs, tendons, weights, tip force.
    #[cfg(test)]
    fn energy(&self, s: &HState) -> f64 {
        let c = &self.chain;
        let n = c.n();
        let mut e: f64 = (0..self.dofs())
            .map(|i| 0.5 * self.stiffness[i] * s.theta[i] * s.theta[i])
            .sum();
        for j in 0..n {
            e -= c.weight[j].dot(&s.origin[j + 1]);
        }
        e -= c.tip_force.dot(&s.origin[n]);
        e + self
            .tendon_lengths(s)
            .iter()
            .zip(&c.tension)
            .map(|(l, t)| l * t)
            .sum::<f64>()
    }
}

impl HingeChain {
    /// The outcome of Newton's iterations: at an equilibrium the stability check (the
    /// symmetrised stiffness; under a tip moment, where that fails, J's own eigenvalues) and,
    /// where stable, the tip compliance.
    fn finish(
        &self,
        s: HState,
        iterations: usize,
        failure: Option<String>,
        tol_rel: f64,
    ) -> Outcome<HState> {
        let nt = self.chain.span.len();
        let residual = norm_inf(&s.g);
        let tolerance = tol_rel * s.scale.max(f64::MIN_POSITIVE);
        let mut out = Outcome {
            converged: false,
            reason: String::new(),
            iterations,
            residual,
            tolerance,
            min_eigenvalue: f64::NAN,
            tip_jacobian: vec![f64::NAN; 6 * nt],
            state: s,
        };
        if let Some(why) = failure {
            out.reason = why;
            return out;
        }
        let jac = self.jacobian(&out.state);
        let mut kmin = if jac.nrows() == 0 {
            f64::INFINITY
        } else {
            let sym = (&jac + jac.transpose()) * 0.5;
            min_or_nan(sym.symmetric_eigenvalues().iter().copied())
        };
        if (kmin.is_nan() || kmin <= 0.0) && self.chain.tip_moment != Vector3::zeros() {
            kmin = nonconservative_eigenvalue(&jac);
        }
        let tip = |s: &HState| self.tip_jacobian(s, &jac);
        judge(
            &mut out,
            kmin,
            tip,
            "buckling, or a hinge without stiffness or load",
            ", hinge joints",
        );
        out
    }
}

/// The hinge chain under a scaled load, for continuation: the coordinates are the hinge
/// angles, a step adds to them.
impl Equilibrium for HingeChain {
    type Config = DVector<f64>;
    type State = HState;
    fn scaled(&self, lambda: f64) -> Self {
        Self {
            chain: self.chain.scaled(lambda),
            ..self.clone()
        }
    }
    fn rest(&self) -> DVector<f64> {
        DVector::zeros(self.dofs())
    }
    fn evaluate(&self, x: DVector<f64>) -> HState {
        HingeChain::evaluate(self, x)
    }
    fn config(s: &HState) -> &DVector<f64> {
        &s.theta
    }
    fn residual(s: &HState) -> &DVector<f64> {
        &s.g
    }
    fn scale(s: &HState) -> f64 {
        s.scale
    }
    fn max_stiffness(&self) -> f64 {
        self.stiffness.iter().fold(0.0f64, |a, &k| a.max(k))
    }
    fn direction(&self, s: &HState, g: &DVector<f64>, mu: f64) -> Option<DVector<f64>> {
        let mut a = self.jacobian(s);
        for i in 0..a.nrows() {
            a[(i, i)] += mu;
        }
        let d = a.lu().solve(&(-g))?;
        d.iter().all(|x| x.is_finite()).then_some(d)
    }
    fn definite(&self, s: &HState, mu: f64) -> bool {
        let jac = self.jacobian(s);
        let mut sym = (&jac + jac.transpose()) * 0.5;
        for i in 0..sym.nrows() {
            sym[(i, i)] += mu;
        }
        sym.cholesky().is_some()
    }
    fn step(x: &DVector<f64>, dir: &DVector<f64>, alpha: f64) -> DVector<f64> {
        x + dir * alpha
    }
    fn widest(dir: &DVector<f64>) -> f64 {
        dir.amax()
    }
    fn distance(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        (a - b).amax()
    }
    fn newton(&self, x0: DVector<f64>, tol_rel: f64, max_iter: usize) -> Outcome<HState> {
        HingeChain::newton(self, x0, tol_rel, max_iter)
    }
}

impl Robot {
    /// [`Robot::statics`] with hinge joints: `joints[j]` are the hinges between moving disk j
    /// and the one before it (Σ disks entries, base side first; an empty joint is rigid). The
    /// hinge stiffnesses replace `opts.bending_stiffness`, which only sets the start (κ = M/EI).
    /// `min_stiffness_eigenvalue` is in the hinge angles' coordinates. Newton from that start,
    /// then from the straight chain; where both fail, continuation in the load as for ball
    /// joints.
    pub fn statics_hinged(
        &self,
        tensions: &[f64],
        opts: &StaticsOptions,
        joints: &[Vec<Hinge>],
    ) -> Result<StaticsResult> {
        self.check_statics(tensions, opts)?;
        let chain = self.statics_chain(tensions, opts);
        let hc = hinge_chain(chain, joints)?;
        let rot0 = self.statics_start(tensions, opts);
        // the start's bend of every joint, to first order in its hinges (least squares)
        let mut theta0 = DVector::zeros(hc.dofs());
        for (j, q) in rot0.iter().enumerate() {
            let (a, b) = (hc.start[j], hc.start[j + 1]);
            if a == b {
                continue;
            }
            let axes = DMatrix::from_fn(3, b - a, |r, c| hc.axis[a + c][r]);
            if let Ok(pinv) = axes.pseudo_inverse(1e-12) {
                let x = pinv * DVector::from_column_slice(super::chain::log(q).as_slice());
                theta0.rows_mut(a, b - a).copy_from(&x);
            }
        }
        let (tol, max_iter) = (opts.tolerance, opts.max_iterations);
        let mut out = hc.newton(theta0, tol, max_iter);
        if !out.converged {
            // from the straight chain instead of the constant-curvature start
            let straight = hc.newton(hc.rest(), tol, max_iter);
            if straight.converged {
                let first = std::mem::replace(&mut out, straight);
                out.iterations += first.iterations;
                out.reason = format!(
                    "{} from the straight chain ({} more from the constant-curvature start, \
                     where: {})",
                    out.reason, first.iterations, first.reason
                );
            } else {
                out.iterations += straight.iterations;
            }
        }
        let (out, path) = rescue(&hc, out, tol, max_iter);
        let lengths = hc.tendon_lengths(&out.state);
        let (world, origin) = (&out.state.world, &out.state.origin);
        Ok(self.statics_result(opts, world, origin, lengths, &out, path))
    }
}

/// The hinge chain of `joints` on `chain`, or an error naming `joints`.
fn hinge_chain(chain: Chain, joints: &[Vec<Hinge>]) -> Result<HingeChain> {
    let n = chain.n();
    if joints.len() != n {
        return Err(Error::Shape {
            arg: "joints",
            expected: format!("{n} joints (one per moving disk)"),
            got: format!("{}", joints.len()),
        });
    }
    let mut hc = HingeChain {
        chain,
        axis: Vec::new(),
        stiffness: Vec::new(),
        joint_of: Vec::new(),
        start: vec![0],
    };
    for (j, hinges) in joints.iter().enumerate() {
        for h in hinges {
            check_finite("joints", &h.axis)?;
            check_finite("joints", &[h.stiffness])?;
            let a = Vector3::from(h.axis);
            if a.norm() < 1e-12 || h.stiffness < 0.0 {
                return Err(Error::Domain {
                    arg: "joints",
                    reason: format!(
                        "joint {j}: a hinge needs a non-zero axis and a stiffness ≥ 0, got \
                         axis {:?}, stiffness {}",
                        h.axis, h.stiffness
                    ),
                });
            }
            hc.axis.push(a.normalize());
            hc.stiffness.push(h.stiffness);
            hc.joint_of.push(j);
        }
        hc.start.push(hc.axis.len());
    }
    Ok(hc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Convention, Segment};

    fn seg(length: f64, radius: f64, angles: &[f64], disks: usize) -> Segment {
        Segment::new(
            length,
            radius,
            Some(angles.to_vec()),
            Some(disks),
            None,
            None,
        )
        .unwrap()
    }

    fn robot() -> Robot {
        let segs = vec![
            seg(0.1, 0.01, &[0.0, 2.0, 4.0], 4),
            seg(0.08, 0.007, &[0.5, 2.5, 4.5, 5.5], 3),
        ];
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    fn universal(robot: &Robot, k: f64, twist: f64) -> Vec<Vec<Hinge>> {
        let n: usize = robot.segments().iter().map(|s| s.disks().unwrap()).sum();
        let mut out = vec![
            vec![
                Hinge {
                    axis: [1.0, 0.0, 0.0],
                    stiffness: k
                },
                Hinge {
                    axis: [0.0, -1.0, 0.0],
                    stiffness: 1.3 * k
                },
            ];
            n
        ];
        if twist > 0.0 {
            for j in &mut out {
                j.push(Hinge {
                    axis: [0.0, 0.0, 1.0],
                    stiffness: twist,
                });
            }
        }
        out
    }

    fn opts(robot: &Robot) -> StaticsOptions {
        let mut o = StaticsOptions::for_robot(robot);
        o.gravity = [0.3, -9.81, 1.0];
        o.disk_mass = vec![0.01, 0.02];
        o.tip_force = [0.1, 0.2, -0.1];
        o
    }

    /// The residual is the gradient of the energy, and the Jacobian the derivative of the
    /// residual (central differences), with and without a tip moment.
    #[test]
    fn residual_and_jacobian_are_the_difference_quotients() {
        let r = robot();
        for moment in [[0.0; 3], [0.01, -0.02, 0.005]] {
            let mut o = opts(&r);
            o.tip_moment = moment;
            let tens = [1.0, 0.0, 0.5, 0.2, 0.0, 0.7, 0.3];
            let chain = r.statics_chain(&tens, &o);
            let joints = universal(&r, 0.2, 0.1);
            let hc = hinge_chain(chain.clone(), &joints).unwrap();
            let d = hc.dofs();
            let theta = DVector::from_fn(d, |i, _| 0.1 * ((i as f64) * 1.7).sin());
            let s = hc.evaluate(theta.clone());
            let jac = hc.jacobian(&s);
            let h = 1e-6;
            for l in 0..d {
                let mut tp = theta.clone();
                let mut tm = theta.clone();
                tp[l] += h;
                tm[l] -= h;
                let (sp, sm) = (hc.evaluate(tp), hc.evaluate(tm));
                let col = (&sp.g - &sm.g) / (2.0 * h);
                for i in 0..d {
                    assert!(
                        (col[i] - jac[(i, l)]).abs() <= 1e-7 * (1.0 + col[i].abs()),
                        "moment {moment:?} H[{i},{l}] = {} vs {}",
                        jac[(i, l)],
                        col[i]
                    );
                }
                if moment == [0.0; 3] {
                    let fd = (hc.energy(&sp) - hc.energy(&sm)) / (2.0 * h);
                    assert!((fd - s.g[l]).abs() <= 1e-8, "g[{l}] = {} vs {fd}", s.g[l]);
                }
            }
            // ∂g/∂T by differences in the tensions
            let grads = hc.tendon_gradients(&s);
            for t in 0..tens.len() {
                let mut tp = tens;
                tp[t] += 1e-3;
                let c2 = r.statics_chain(&tp, &o);
                let h2 = hinge_chain(c2, &joints).unwrap();
                let dg = (h2.evaluate(theta.clone()).g - &s.g) / 1e-3;
                for i in 0..d {
                    assert!((dg[i] - grads[(i, t)]).abs() <= 1e-9, "dg/dT[{i},{t}]");
                }
            }
        }
    }

    /// A pull in the plane of one hinge (tendons at β = 0 bend about y only) with hinges
    /// x then y of the same stiffness bends exactly as the ball chain, which has no torsion
    /// load there either.
    #[test]
    fn in_plane_bending_equals_the_ball_chain() {
        let r = Robot::new(
            vec![seg(0.12, 0.01, &[0.0, 2.0, 4.0], 6)],
            Convention::TorsionFree,
        )
        .unwrap();
        let o = StaticsOptions::for_robot(&r);
        let tens = [1.5, 0.0, 0.0];
        let ball = r.statics(&tens, &o).unwrap();
        let k = o.bending_stiffness[0] / (0.12 / 6.0);
        let joints = vec![
            vec![
                Hinge {
                    axis: [1.0, 0.0, 0.0],
                    stiffness: k
                },
                Hinge {
                    axis: [0.0, 1.0, 0.0],
                    stiffness: k
                },
            ];
            6
        ];
        let hinged = r.statics_hinged(&tens, &o, &joints).unwrap();
        assert!(ball.converged && hinged.converged, "{}", hinged.reason);
        for (a, b) in ball.disk_frames.iter().zip(&hinged.disk_frames) {
            assert!((a.p - b.p).norm() < 1e-12 && (a.r - b.r).norm() < 1e-12);
        }
        // the in-plane tendon's column (the others load torsion, which the joints differ in)
        for k in 0..6 {
            let (a, b) = (ball.tip_jacobian[3 * k], hinged.tip_jacobian[3 * k]);
            assert!(
                (a - b).abs() < 1e-9 * (1.0 + a.abs()),
                "row {k}: {a} vs {b}"
            );
        }
    }

    /// The tip Jacobian equals the difference quotient of solved tip positions.
    #[test]
    fn tip_jacobian_is_the_difference_quotient() {
        let r = robot();
        let o = opts(&r);
        let joints = universal(&r, 0.3, 0.0);
        let tens = [1.0, 0.1, 0.5, 0.2, 0.05, 0.7, 0.3];
        let base = r.statics_hinged(&tens, &o, &joints).unwrap();
        assert!(base.converged, "{}", base.reason);
        let nt = tens.len();
        for t in 0..nt {
            let h = 1e-5;
            let (mut tp, mut tm) = (tens, tens);
            tp[t] += h;
            tm[t] -= h;
            let p = r.statics_hinged(&tp, &o, &joints).unwrap();
            let m = r.statics_hinged(&tm, &o, &joints).unwrap();
            let dp =
                (p.disk_frames.last().unwrap().p - m.disk_frames.last().unwrap().p) / (2.0 * h);
            for k in 0..3 {
                let a = base.tip_jacobian[k * nt + t];
                assert!(
                    (a - dp[k]).abs() <= 1e-6 * (1.0 + dp.norm()),
                    "tendon {t}: {a} vs {}",
                    dp[k]
                );
            }
        }
    }

    /// Three segments of universal joints, 0.5 N on each segment's first tendon and 2 N
    /// sideways at the tip: Newton from κ = M/EI and from the straight chain both fail,
    /// continuation reaches a stable equilibrium, and the overdamped motion from the straight
    /// chain under the full load comes to rest there.
    #[test]
    fn continuation_finds_the_hinged_equilibrium_newton_misses() {
        let segs = (0..3)
            .map(|_| Segment::new(0.1, 0.008, None, Some(10), Some(0.012), None).unwrap())
            .collect();
        let r = Robot::new(segs, Convention::TorsionFree).unwrap();
        let mut o = StaticsOptions::for_robot(&r);
        o.tip_force = [2.0, 0.0, 0.0];
        let t = [0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.0];
        let joints = universal(&r, 0.01 / 0.01, 0.0);
        let hc = hinge_chain(r.statics_chain(&t, &o), &joints).unwrap();
        let plain = hc.newton(hc.rest(), 1e-10, 50);
        assert!(!plain.converged, "{}", plain.reason);
        let res = r.statics_hinged(&t, &o, &joints).unwrap();
        assert!(res.converged, "{}", res.reason);
        assert!(res.path.steps >= 2 && res.path.load_fraction == 1.0);
        assert!(res.reason.contains("continuation"), "{}", res.reason);
        assert!(res.min_stiffness_eigenvalue > 0.0);
        let s0 = hc.evaluate(hc.rest());
        let (rest, _) = super::super::continuation::relax(&hc, s0, 1e-12).expect("at rest");
        for (a, b) in rest.origin.iter().zip(&res.disk_frames) {
            assert!((a - b.p).norm() < 1e-9, "{}", (a - b.p).norm());
        }
    }

    #[test]
    fn bad_joints_are_named() {
        let r = robot();
        let o = StaticsOptions::for_robot(&r);
        let tens = [0.0; 7];
        let e = r.statics_hinged(&tens, &o, &[]).unwrap_err();
        assert!(matches!(e, Error::Shape { arg: "joints", .. }));
        let mut j = universal(&r, 0.1, 0.0);
        j[2][1].axis = [0.0, 0.0, 0.0];
        let e = r.statics_hinged(&tens, &o, &j).unwrap_err();
        assert!(matches!(e, Error::Domain { arg: "joints", .. }), "{e}");
        j[2][1].axis = [f64::NAN, 0.0, 1.0];
        assert!(r.statics_hinged(&tens, &o, &j).is_err());
    }
}

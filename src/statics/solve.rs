//! Newton's method on the joint moments, the stability check and the compliance.
//!
//! The Jacobian J has 3 × 3 blocks: block-diagonal without gravity or tip force, dense with
//! them (every load couples every pair of joints through the lever arms). Steps, the
//! stability check and the compliance use its block-tridiagonal congruent form in absolute
//! disk rotations (`banded.rs`, O(N)); a dense nalgebra LU of J is the fallback when a pivot
//! block of that form is singular. A dense LU and dense symmetric eigenvalues were the first
//! implementation: 4–30× slower at 20–60 joints (docs/statics.md), and kept as the reference
//! the Rust tests compare the banded path with.

use super::banded::{solve_local, Tridiag};
use super::chain::{Chain, State};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

/// Largest rotation of one joint in one Newton step (rad).
pub(super) const MAX_STEP: f64 = 0.5;

/// Most spring-only steps before Newton.
const SPRING_STEPS: usize = 3;

/// A Newton solve's result on a chain whose configurations are `S`.
pub struct Outcome<S = State> {
    pub state: S,
    pub converged: bool,
    pub reason: String,
    pub iterations: usize,
    pub residual: f64,
    pub tolerance: f64,
    pub min_eigenvalue: f64,
    pub tip_jacobian: Vec<f64>,
}

/// ‖g‖∞, NaN if any entry is NaN (a fold of `f64::max` would drop a NaN before a number).
pub(super) fn norm_inf(g: &DVector<f64>) -> f64 {
    if g.iter().any(|x| x.is_nan()) {
        f64::NAN
    } else {
        g.amax()
    }
}

/// A Newton step −J⁻¹g, or −(J + μI)⁻¹g with μ = `damping`, for the residual `g` (`s.g` for
/// Newton, another right-hand side for continuation's predictor): by the block-tridiagonal
/// form `tri` of J at `s`, else by a dense LU of J.
pub(super) fn direction(
    chain: &Chain,
    s: &State,
    g: &DVector<f64>,
    tri: &Tridiag,
    damping: f64,
) -> Option<DVector<f64>> {
    if let Some(f) = tri.factor(damping) {
        let mut x: Vec<Vector3<f64>> = (0..chain.n()).map(|j| -g.fixed_rows::<3>(3 * j)).collect();
        solve_local(s, &f, &mut x);
        let d = DVector::from_iterator(3 * x.len(), x.iter().flat_map(|v| v.iter().copied()));
        if d.iter().all(|x| x.is_finite()) {
            return Some(d);
        }
    }
    dense_direction(&chain.jacobian(s), g, damping)
}

fn dense_direction(jac: &DMatrix<f64>, g: &DVector<f64>, damping: f64) -> Option<DVector<f64>> {
    let mut a = jac.clone();
    if damping > 0.0 {
        for i in 0..a.nrows() {
            a[(i, i)] += damping;
        }
    }
    let d = a.lu().solve(&(-g))?;
    d.iter().all(|x| x.is_finite()).then_some(d)
}

/// Backtracking line search on ‖g‖² along `dir` (capped at MAX_STEP per joint): the accepted
/// state in `trial` and true, or false when no step length reduces the residual enough
/// (Armijo, c = 1e-4).
fn line_search(chain: &Chain, s: &State, dir: &DVector<f64>, trial: &mut State) -> bool {
    let mut cap: f64 = 1.0;
    for j in 0..chain.n() {
        let w = dir.fixed_rows::<3>(3 * j).norm();
        if w > MAX_STEP {
            cap = cap.min(MAX_STEP / w);
        }
    }
    let phi0 = s.g.norm_squared();
    // descent rate of ‖g‖² along the direction, from the model: d/dα ‖g + αJd‖² = 2 g·Jd
    let mut alpha = cap;
    for _ in 0..30 {
        Chain::step_into(&s.rot, dir, alpha, &mut trial.rot);
        chain.evaluate_in_place(trial);
        let phi = trial.g.norm_squared();
        if phi.is_finite() && phi <= phi0 * (1.0 - 2e-4 * alpha) {
            return true;
        }
        alpha *= 0.5;
    }
    false
}

/// Steps against the joints' springs alone, ω_j = −g_j/k_j (capped at MAX_STEP per joint),
/// before Newton: they take up most of the moment of the loads the constant-curvature start
/// ignores (gravity, tip wrench) for one evaluation each. A step is kept if it lowers the
/// residual; the next is tried only if it lowered it tenfold, at most SPRING_STEPS (at 2 × 10
/// with the benchmark's loads three steps leave one Newton iteration instead of three).
fn spring_steps(chain: &Chain, s: &mut State, trial: &mut State) {
    let n = chain.n();
    for _ in 0..SPRING_STEPS {
        let dir =
            DVector::from_iterator(3 * n, (0..3 * n).map(|i| -s.g[i] / chain.stiffness[i / 3]));
        let widest = (0..n).fold(0.0f64, |a, j| a.max(dir.fixed_rows::<3>(3 * j).norm()));
        Chain::step_into(&s.rot, &dir, (MAX_STEP / widest).min(1.0), &mut trial.rot);
        chain.evaluate_in_place(trial);
        let (before, after) = (s.g.norm_squared(), trial.g.norm_squared());
        // (NaN compares false: no step taken, and no further one)
        let tenfold = after < 0.01 * before;
        if after < before {
            std::mem::swap(s, trial);
        }
        if !tenfold {
            break;
        }
    }
}

/// Newton iterations from `rot0` until ‖g‖∞ ≤ tol_rel·scale, then the stability check and,
/// at a stable equilibrium, the tip compliance by the implicit function theorem.
pub fn newton(
    chain: &Chain,
    rot0: Vec<UnitQuaternion<f64>>,
    tol_rel: f64,
    max_iter: usize,
) -> Outcome {
    newton_from(chain, rot0, tol_rel, max_iter, true)
}

/// [`newton`], with the spring-only steps only if `spring` (a warm start near the
/// equilibrium skips them: they may leave its branch).
pub(super) fn newton_from(
    chain: &Chain,
    rot0: Vec<UnitQuaternion<f64>>,
    tol_rel: f64,
    max_iter: usize,
    spring: bool,
) -> Outcome {
    let mut s = chain.evaluate(rot0);
    let mut trial = s.clone();
    if spring {
        spring_steps(chain, &mut s, &mut trial);
    }
    let mut iterations = 0;
    let tol_of = |s: &State| tol_rel * s.scale.max(f64::MIN_POSITIVE);
    let mut failure: Option<String> = None;
    loop {
        let r = norm_inf(&s.g);
        if r.is_nan() {
            failure = Some("the residual became NaN".into());
            break;
        }
        if r <= tol_of(&s) {
            break;
        }
        if iterations >= max_iter {
            failure = Some(format!(
                "no equilibrium within max_iterations = {max_iter} (residual {r:.3e} N·m): \
                 the load may be past a limit or buckling load"
            ));
            break;
        }
        iterations += 1;
        let tri = chain.tridiagonal(&s);
        let kmax = chain.stiffness.iter().fold(0.0f64, |a, &k| a.max(k));
        let mut accepted = false;
        // plain Newton first, then increasingly damped steps
        for damping in [0.0, 1e-6, 1e-4, 1e-2, 1.0, 1e2].map(|d| d * kmax) {
            if let Some(dir) = direction(chain, &s, &s.g, &tri, damping) {
                if line_search(chain, &s, &dir, &mut trial) {
                    accepted = true;
                    break;
                }
            }
        }
        match accepted {
            true => std::mem::swap(&mut s, &mut trial),
            false => {
                failure = Some(format!(
                    "the line search found no step that lowers the residual {r:.3e} N·m \
                     (a limit point: the load may exceed what the chain can hold)"
                ));
                break;
            }
        }
    }
    finish(chain, s, iterations, failure, tol_of)
}

fn finish(
    chain: &Chain,
    s: State,
    iterations: usize,
    failure: Option<String>,
    tol_of: impl Fn(&State) -> f64,
) -> Outcome {
    let residual = norm_inf(&s.g);
    let tolerance = tol_of(&s);
    let nt = chain.span.len();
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
    let (tri, min_diag) = chain.tridiagonal_with_diagonal(&out.state);
    let mut kmin = min_eigenvalue(chain, &tri, min_diag);
    if (kmin.is_nan() || kmin <= 0.0) && chain.tip_moment != Vector3::zeros() {
        // a space-fixed moment: J is not symmetric, and its own eigenvalues decide
        kmin = super::continuation::nonconservative_stability(chain, &out.state);
    }
    let tip = |s: &State| tip_jacobian(chain, s, &tri);
    judge(
        &mut out,
        kmin,
        tip,
        "buckling: a neighbouring shape has lower energy",
        "",
    );
    out
}

/// The verdict of a Newton solve that reached the tolerance, for the ball and the hinge
/// chains alike: stable where the smallest stiffness eigenvalue `kmin` is > 0 (NaN, a
/// non-finite stiffness, counts as unstable; `unstable_cause` says the usual cause), then
/// converged where `tip` gives the tip compliance (J regular). `model` ends the success
/// sentence (", hinge joints").
pub(super) fn judge<S>(
    out: &mut Outcome<S>,
    kmin: f64,
    tip: impl FnOnce(&S) -> Option<Vec<f64>>,
    unstable_cause: &str,
    model: &str,
) {
    out.min_eigenvalue = kmin;
    if kmin.is_nan() || kmin <= 0.0 {
        out.reason = format!(
            "unstable equilibrium: the smallest stiffness eigenvalue is {kmin:.3e} N·m/rad ≤ 0 \
             ({unstable_cause})"
        );
        return;
    }
    match tip(&out.state) {
        Some(tj) => {
            out.tip_jacobian = tj;
            out.converged = true;
            out.reason = format!(
                "converged: residual {:.3e} N·m ≤ {:.3e} after {} Newton iterations; stable \
                 (smallest stiffness eigenvalue {kmin:.3e} N·m/rad{model})",
                out.residual, out.tolerance, out.iterations
            );
        }
        None => out.reason = "singular stiffness at the equilibrium".into(),
    }
}

/// The smallest of `values`, NaN if any is NaN (a fold of `f64::min` would drop a NaN before a
/// number).
pub(super) fn min_or_nan(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(f64::INFINITY, |a, x| {
        if a.is_nan() || x.is_nan() {
            f64::NAN
        } else {
            a.min(x)
        }
    })
}

/// d(tip position, tip rotation)/dT (6 × n_tendons, row-major): dω = −J⁻¹ ∂g/∂T, then each
/// joint's base-frame rotation Ω_j = U_j dω_j moves the tip by Ω_j × (p_tip − a_j) and turns it
/// by Ω_j. Through the block-tridiagonal form (every tendon's column at once) the solution is
/// the disks' base-frame increments X, and Ω_j = X_j − X_{j−1} directly.
fn tip_jacobian(chain: &Chain, s: &State, tri: &Tridiag) -> Option<Vec<f64>> {
    let n = chain.n();
    let nt = chain.span.len();
    let rhs = -chain.tendon_gradients(s);
    let omega: Vec<Vector3<f64>> = match tri.factor(0.0) {
        Some(f) => {
            // Dᵀ·U·(−∂g/∂T), block a's columns contiguous
            let mut x = vec![Vector3::zeros(); n * nt];
            for j in 0..n {
                for t in 0..nt {
                    x[j * nt + t] = s.world[j + 1] * rhs.fixed_view::<3, 1>(3 * j, t);
                }
            }
            for i in 0..(n.saturating_sub(1) * nt) {
                let next = x[i + nt];
                x[i] -= next;
            }
            f.solve_columns_in_place(&mut x, nt);
            for i in (nt..n * nt).rev() {
                let prev = x[i - nt];
                x[i] -= prev;
            }
            x
        }
        None => {
            let dw = chain.jacobian(s).lu().solve(&rhs)?;
            (0..n)
                .flat_map(|j| {
                    let dw = &dw;
                    (0..nt).map(move |t| s.world[j + 1] * dw.fixed_view::<3, 1>(3 * j, t))
                })
                .collect()
        }
    };
    let tip = s.origin[n];
    let mut out = vec![0.0; 6 * nt];
    for t in 0..nt {
        let mut dp = Vector3::zeros();
        let mut dr = Vector3::zeros();
        for j in 0..n {
            let w = omega[j * nt + t];
            dp += w.cross(&(tip - s.anchor[j]));
            dr += w;
        }
        for r in 0..3 {
            out[r * nt + t] = dp[r];
            out[(3 + r) * nt + t] = dr[r];
        }
    }
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// Smallest eigenvalue of the symmetrised stiffness ½(J + Jᵀ) in the joints' own coordinates,
/// by bisection on the inertia of ½(J + Jᵀ) − σI (Sylvester: that of the block-tridiagonal
/// form), to 1e-6 relative (the midpoint of a bracket at most 1.9e-6 wide; each decade more
/// costs 3.3 inertia counts, and a stability margin needs no more). Above: `min_diag`, the
/// smallest diagonal entry (a Rayleigh quotient). Below: a bracket 5 % wide, quadrupled until
/// an inertia count says it holds (each count that fails lowers the upper end instead).
fn min_eigenvalue(chain: &Chain, tri: &Tridiag, min_diag: f64) -> f64 {
    let sym = tri.symmetric();
    let mut hi = min_diag;
    if !hi.is_finite() {
        return f64::NAN;
    }
    let kmax = chain.stiffness.iter().fold(0.0f64, |a, &k| a.max(k));
    let mut width = (0.05 * hi.abs()).max(1e-6 * kmax).max(f64::MIN_POSITIVE);
    let mut lo = hi - width;
    let mut tries = 0;
    while sym.negative_count(lo) != Some(0) {
        tries += 1;
        if tries > 200 {
            return f64::NAN;
        }
        hi = lo;
        width *= 4.0;
        lo = hi - width;
    }
    while hi - lo > 1.9e-6 * lo.abs().max(hi.abs()) {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if sym.negative_count(mid) == Some(0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

//! Continuation in the load, for when Newton from the start fails: every load (tendon pulls,
//! weights, tip force and moment) is scaled by λ from 0 (the straight chain, an exact and
//! stable equilibrium) to 1, each step's equilibrium the start of the next.
//!
//! A step: the tangent predictor (the residual is linear in λ, g = g₀ + λ·(g₁ − g₀), so
//! dω/dλ = −J⁻¹(g₁ − g₀)), then Newton under the new load. It is accepted only where Newton
//! converges to a stable equilibrium near the prediction; the load step doubles after an easy
//! step and halves after a failed one. Where it falls below `MIN_STEP` the stable branch ends
//! at a limit point of the load, and the chain snaps: the overdamped motion ω' = −g (what a
//! heavily damped simulation does) under the load just past that point, by pseudo-transient
//! continuation, from the last equilibrium until it comes to rest at a stable one.

use super::chain::{Chain, State};
use super::solve::{direction, newton_from, norm_inf, Outcome, MAX_STEP};
use nalgebra::{DMatrix, DVector, UnitQuaternion};

/// First load step, largest load step and the step below which the branch is taken to end.
const FIRST_STEP: f64 = 0.125;
const MAX_LOAD_STEP: f64 = 0.5;
const MIN_STEP: f64 = 1.0 / 4096.0;
/// Most accepted load steps, and most pseudo-time steps of one snap.
const MAX_STEPS: usize = 400;
const SNAP_ITERATIONS: usize = 2000;
/// The continuation's Newton iterations over all its steps, per `max_iterations` of the
/// solve from the start.
pub const BUDGET_FACTOR: usize = 4;
/// Most Newton iterations of one load step: from a good prediction Newton converges in a few,
/// and a step that needs more is better halved than followed.
const STEP_ITERATIONS: usize = 8;
/// Largest joint rotation (rad) from the prediction to the corrected equilibrium of a step:
/// a larger one means Newton jumped to another branch.
const MAX_CORRECTION: f64 = 0.2;

/// How the equilibrium was reached.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Accepted load steps (0: Newton from the start converged).
    pub steps: usize,
    /// Largest load fraction with a stable equilibrium on the path (1 on success).
    pub load_fraction: f64,
    /// Limit points crossed (snaps to another stable branch).
    pub limit_points: usize,
}

impl Path {
    /// The path of a plain Newton solve.
    pub fn plain(converged: bool) -> Self {
        Self {
            steps: 0,
            load_fraction: if converged { 1.0 } else { f64::NAN },
            limit_points: 0,
        }
    }
}

/// A chain under a load that scales with a load fraction λ, as continuation sees it: the ball
/// chain of `chain.rs` and the hinge chain of `joints.rs`. Its residual g is affine in λ
/// (springs fixed, every load scaled), and λ = 0 with the joints at rest is an exact, stable
/// equilibrium.
pub(super) trait Equilibrium: Clone {
    /// Joint coordinates, and their frames and residual.
    type Config: Clone;
    type State: Clone;
    /// The same chain with every load (pulls, weights, tip force and moment) scaled by `lambda`.
    fn scaled(&self, lambda: f64) -> Self;
    /// The joints at their springs' rest.
    fn rest(&self) -> Self::Config;
    fn evaluate(&self, x: Self::Config) -> Self::State;
    fn config(s: &Self::State) -> &Self::Config;
    fn residual(s: &Self::State) -> &DVector<f64>;
    /// The tolerance scale of `s` (N·m).
    fn scale(s: &Self::State) -> f64;
    /// Largest joint stiffness (N·m/rad).
    fn max_stiffness(&self) -> f64;
    /// −(J + μI)⁻¹·`g` at `s`; None where singular.
    fn direction(&self, s: &Self::State, g: &DVector<f64>, mu: f64) -> Option<DVector<f64>>;
    /// Whether ½(J + Jᵀ) + μI is positive definite at `s`.
    fn definite(&self, s: &Self::State, mu: f64) -> bool;
    /// `x` moved by `alpha`·`dir`.
    fn step(x: &Self::Config, dir: &DVector<f64>, alpha: f64) -> Self::Config;
    /// The widest joint rotation of a step (rad).
    fn widest(dir: &DVector<f64>) -> f64;
    /// Largest joint rotation between two configurations (rad).
    fn distance(a: &Self::Config, b: &Self::Config) -> f64;
    /// Newton from a warm start `x0`, with the stability check and the tip compliance.
    fn newton(&self, x0: Self::Config, tol_rel: f64, max_iter: usize) -> Outcome<Self::State>;
}

impl Equilibrium for Chain {
    type Config = Vec<UnitQuaternion<f64>>;
    type State = State;
    fn scaled(&self, lambda: f64) -> Self {
        let mut c = self.clone();
        c.tension.iter_mut().for_each(|t| *t *= lambda);
        c.weight.iter_mut().for_each(|w| *w *= lambda);
        c.tip_force *= lambda;
        c.tip_moment *= lambda;
        for p in &mut c.pulls {
            p.iter_mut().for_each(|(_, pull)| *pull *= lambda);
        }
        c
    }
    fn rest(&self) -> Self::Config {
        vec![UnitQuaternion::identity(); self.n()]
    }
    fn evaluate(&self, x: Self::Config) -> State {
        Chain::evaluate(self, x)
    }
    fn config(s: &State) -> &Self::Config {
        &s.rot
    }
    fn residual(s: &State) -> &DVector<f64> {
        &s.g
    }
    fn scale(s: &State) -> f64 {
        s.scale
    }
    fn max_stiffness(&self) -> f64 {
        self.stiffness.iter().fold(0.0f64, |a, &k| a.max(k))
    }
    fn direction(&self, s: &State, g: &DVector<f64>, mu: f64) -> Option<DVector<f64>> {
        direction(self, s, g, &self.tridiagonal(s), mu)
    }
    fn definite(&self, s: &State, mu: f64) -> bool {
        self.tridiagonal(s).symmetric().negative_count(-mu) == Some(0)
    }
    fn step(x: &Self::Config, dir: &DVector<f64>, alpha: f64) -> Self::Config {
        let mut out = Vec::with_capacity(x.len());
        Chain::step_into(x, dir, alpha, &mut out);
        out
    }
    fn widest(dir: &DVector<f64>) -> f64 {
        (0..dir.len() / 3).fold(0.0f64, |a, j| a.max(dir.fixed_rows::<3>(3 * j).norm()))
    }
    fn distance(a: &Self::Config, b: &Self::Config) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |d, (x, y)| d.max(x.angle_to(y)))
    }
    fn newton(&self, x0: Self::Config, tol_rel: f64, max_iter: usize) -> Outcome {
        newton_from(self, x0, tol_rel, max_iter, false)
    }
}

/// The system under load fraction `lambda` (the system itself at 1).
fn at<E: Equilibrium>(sys: &E, lambda: f64) -> E {
    if lambda == 1.0 {
        sys.clone()
    } else {
        sys.scaled(lambda)
    }
}

/// The tangent prediction of the equilibrium under `sys`'s load fraction `lambda + dl` from
/// the equilibrium `s` at `lambda` (`c` = the system at `lambda`, `unloaded` at 0); None
/// where J is singular.
fn predict<E: Equilibrium>(
    sys: &E,
    unloaded: &E,
    c: &E,
    s: &E::State,
    dl: f64,
) -> Option<E::Config> {
    let x = E::config(s);
    let g1 = E::residual(&sys.evaluate(x.clone())).clone();
    let g0 = E::residual(&unloaded.evaluate(x.clone())).clone();
    let dir = c.direction(s, &((g1 - g0) * dl), 0.0)?;
    if E::widest(&dir) > MAX_STEP {
        return None;
    }
    Some(E::step(x, &dir, 1.0))
}

/// The overdamped motion ω' = −g from `s` until rest (‖g‖∞ ≤ tol_rel·scale), by implicit
/// Euler steps (J + μI)·Δω = −g with the pseudo-time step 1/μ grown as the residual falls
/// (switched evolution relaxation). μ stays above the most negative eigenvalue of the
/// symmetrised stiffness, so the steps never head for a saddle. Returns the state at rest
/// and the steps taken, or None.
pub(super) fn relax<E: Equilibrium>(
    sys: &E,
    mut s: E::State,
    tol_rel: f64,
) -> Option<(E::State, usize)> {
    let kmax = sys.max_stiffness();
    let mut mu = kmax;
    for it in 0..SNAP_ITERATIONS {
        let r = norm_inf(E::residual(&s));
        if r.is_nan() {
            return None;
        }
        if r <= tol_rel * E::scale(&s).max(f64::MIN_POSITIVE) {
            return Some((s, it));
        }
        while !sys.definite(&s, mu) {
            mu *= 4.0;
            if mu > 1e12 * kmax {
                return None;
            }
        }
        let Some(dir) = sys.direction(&s, E::residual(&s), mu) else {
            mu *= 4.0;
            continue;
        };
        let cap = (MAX_STEP / E::widest(&dir)).min(1.0);
        let trial = sys.evaluate(E::step(E::config(&s), &dir, cap));
        let (before, after) = (E::residual(&s).norm(), E::residual(&trial).norm());
        if !after.is_finite() {
            mu *= 4.0;
            continue;
        }
        mu = (mu * after / before)
            .clamp(0.25 * mu, 4.0 * mu)
            .max(1e-12 * kmax);
        s = trial;
    }
    None
}

/// The stable equilibrium under `chain` (load fraction 1) by continuation in the load from
/// the straight chain, with `max_iter` Newton iterations over all its steps. Returns the
/// final Newton outcome (its `iterations` the total over the path) or None, the path, why it
/// stopped and the iterations spent before it did.
pub(super) fn continue_in_load<E: Equilibrium>(
    chain: &E,
    tol_rel: f64,
    max_iter: usize,
) -> (Option<Outcome<E::State>>, Path, String, usize) {
    let mut path = Path {
        steps: 0,
        load_fraction: 0.0,
        limit_points: 0,
    };
    let mut iterations = 0;
    // pseudo-time steps of the snaps: a budget of their own (SNAP_ITERATIONS per snap)
    let mut relax_steps = 0;
    let mut lam = 0.0;
    let unloaded = chain.scaled(0.0);
    let mut c = unloaded.clone();
    let mut s = c.evaluate(chain.rest());
    let mut dl = FIRST_STEP;
    loop {
        if path.steps >= MAX_STEPS {
            let why = format!("{MAX_STEPS} load steps did not reach the full load");
            return (None, path, why, iterations + relax_steps);
        }
        if iterations >= max_iter {
            let why = format!(
                "its {max_iter} Newton iterations over all load steps (4 × max_iterations) \
                 ran out; a larger max_iterations may reach the full load"
            );
            return (None, path, why, iterations + relax_steps);
        }
        let target = (lam + dl).min(1.0);
        let next = at(chain, target);
        let left = (max_iter - iterations).min(STEP_ITERATIONS);
        let step = predict(chain, &unloaded, &c, &s, target - lam).map(|pred| {
            let out = next.newton(pred.clone(), tol_rel, left);
            let near = E::distance(&pred, E::config(&out.state)) <= MAX_CORRECTION;
            (out, near)
        });
        let accepted = match step {
            Some((out, near)) => {
                iterations += out.iterations;
                if out.converged && near {
                    Some(out)
                } else {
                    None
                }
            }
            None => None,
        };
        match accepted {
            Some(out) => {
                path.steps += 1;
                lam = target;
                path.load_fraction = lam;
                if out.iterations <= 4 {
                    dl = (2.0 * dl).min(MAX_LOAD_STEP);
                }
                if lam >= 1.0 {
                    let mut out = out;
                    out.iterations = iterations + relax_steps;
                    return (Some(out), path, String::new(), 0);
                }
                c = next;
                s = out.state;
            }
            None if dl > MIN_STEP => dl *= 0.5,
            None => {
                // the stable branch ends here: snap under the load just past this point
                let target = (lam + 2.0 * MIN_STEP).min(1.0);
                let next = at(chain, target);
                let rest = relax(&next, next.evaluate(E::config(&s).clone()), tol_rel);
                let Some((rest, k)) = rest else {
                    let spent = iterations + relax_steps + SNAP_ITERATIONS;
                    return (None, path, snap_failure(lam), spent);
                };
                relax_steps += k;
                let left = max_iter.saturating_sub(iterations).max(1);
                let out = next.newton(E::config(&rest).clone(), tol_rel, left);
                iterations += out.iterations;
                if !out.converged {
                    return (None, path, snap_failure(lam), iterations + relax_steps);
                }
                path.steps += 1;
                path.limit_points += 1;
                lam = target;
                path.load_fraction = lam;
                if lam >= 1.0 {
                    let mut out = out;
                    out.iterations = iterations + relax_steps;
                    return (Some(out), path, String::new(), 0);
                }
                c = next;
                s = out.state;
                dl = FIRST_STEP;
            }
        }
    }
}

/// Stability under a space-fixed tip moment (a load with no potential, so J is not
/// symmetric and the symmetrised test is only sufficient): the smallest real part of J's own
/// eigenvalues (N·m/rad), > 0 where the overdamped motion ω' = −g returns to the equilibrium
/// after any small disturbance. Dense (Schur), so O(N³): run only where the symmetrised test
/// has failed.
pub fn nonconservative_stability(chain: &Chain, s: &State) -> f64 {
    nonconservative_eigenvalue(&chain.jacobian(s))
}

/// The smallest real part of the eigenvalues of the dense Jacobian `jac`; NaN if any is not
/// finite.
pub(super) fn nonconservative_eigenvalue(jac: &DMatrix<f64>) -> f64 {
    let eig = jac.complex_eigenvalues();
    if eig.iter().any(|c| !(c.re.is_finite() && c.im.is_finite())) {
        return f64::NAN;
    }
    eig.iter().fold(f64::INFINITY, |a, c| a.min(c.re))
}

fn snap_failure(lam: f64) -> String {
    format!(
        "the stable branch ends at load fraction {lam:.4} (a limit or bifurcation point) and \
         the overdamped motion under the load just past it came to rest at no stable \
         equilibrium"
    )
}

/// Newton's outcome `plain` (from the start) if it converged, else the continuation's: the
/// outcome, its path and the reason in words.
pub(super) fn rescue<E: Equilibrium>(
    chain: &E,
    plain: Outcome<E::State>,
    tol_rel: f64,
    max_iter: usize,
) -> (Outcome<E::State>, Path) {
    if plain.converged {
        return (plain, Path::plain(true));
    }
    let (out, path, why, spent) = continue_in_load(chain, tol_rel, BUDGET_FACTOR * max_iter);
    match out {
        Some(mut out) => {
            let crossed = match path.limit_points {
                0 => "no limit point".to_string(),
                1 => "1 limit point crossed (a snap)".to_string(),
                k => format!("{k} limit points crossed (snaps)"),
            };
            let steps = out.iterations;
            out.iterations += plain.iterations;
            out.reason = format!(
                "converged by continuation in the load ({} load steps from 0 to the full load, \
                 {steps} iterations over them, {crossed}): residual {:.3e} N·m ≤ {:.3e}; \
                 stable (smallest stiffness eigenvalue {:.3e} N·m/rad). Newton from the start \
                 alone: {}",
                path.steps, out.residual, out.tolerance, out.min_eigenvalue, plain.reason
            );
            (out, path)
        }
        None => {
            let mut out = plain;
            out.iterations += spent;
            out.reason = format!(
                "no stable equilibrium: {}; continuation in the load found stable equilibria \
                 up to load fraction {:.4} and stopped there: {why}",
                out.reason, path.load_fraction
            );
            (out, path)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{solve, StaticsOptions};
    use super::*;
    use crate::model::{Convention, Segment};
    use crate::robot::Robot;
    use nalgebra::Vector3;

    fn robot(m: usize) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.1, 0.008, None, Some(10), Some(0.012), None).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    /// Three segments, 0.5 N on each segment's first tendon and 2 N sideways at the tip:
    /// Newton from κ = M/EI does not converge, continuation reaches a stable equilibrium, and
    /// the overdamped motion from the straight chain under the full load comes to rest there.
    #[test]
    fn continuation_finds_the_stable_equilibrium_newton_misses() {
        let r = robot(3);
        let mut o = StaticsOptions::for_robot(&r);
        o.tip_force = [2.0, 0.0, 0.0];
        let t = [0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.0];
        let chain = r.statics_chain(&t, &o);
        let plain = solve::newton(&chain, r.statics_start(&t, &o), 1e-10, 50);
        assert!(!plain.converged, "{}", plain.reason);
        let res = r.statics(&t, &o).unwrap();
        assert!(res.converged, "{}", res.reason);
        assert!(res.path.steps >= 2 && res.path.load_fraction == 1.0);
        assert!(res.reason.contains("continuation"), "{}", res.reason);
        assert!(res.min_stiffness_eigenvalue > 0.0);
        // a second method: the damped motion from the straight chain
        let s0 = chain.evaluate(vec![UnitQuaternion::identity(); chain.n()]);
        let (rest, _) = relax(&chain, s0, 1e-12).expect("the damped motion comes to rest");
        let d = <Chain as Equilibrium>::distance(&rest.rot, &res_rot(&res));
        assert!(d < 1e-8, "{d}");
    }

    /// Joint rotations of a result, from its disk frames.
    fn res_rot(res: &super::super::StaticsResult) -> Vec<UnitQuaternion<f64>> {
        res.disk_frames
            .windows(2)
            .map(|w| {
                let rel = w[0].r.transpose() * w[1].r;
                UnitQuaternion::from_matrix(&rel)
            })
            .collect()
    }

    /// An upright column under 1.5× its Euler load, no tendon pull: the straight chain is
    /// stable up to 1/1.5 of the load and a bifurcation there has no stable branch that
    /// continuation could pick without breaking the symmetry, so it fails and says where.
    #[test]
    fn buckling_fails_at_the_critical_load_fraction() {
        let r = robot(1);
        let mut o = StaticsOptions::for_robot(&r);
        let pcr = std::f64::consts::PI.powi(2) * 0.01 / (4.0 * 0.01);
        o.tip_force = [0.0, 0.0, -1.5 * pcr];
        let res = r.statics(&[0.0; 3], &o).unwrap();
        assert!(!res.converged);
        assert!(
            res.reason.starts_with("no stable equilibrium"),
            "{}",
            res.reason
        );
        assert!(res.reason.contains("unstable"), "{}", res.reason);
        // the discrete chain buckles a little above the continuum's load
        let f = res.path.load_fraction;
        assert!(f > 0.6 && f < 0.75, "{f}");
        assert!(res.reason.contains(&format!("{f:.4}")), "{}", res.reason);
    }

    /// Without a tip moment J is symmetric at an equilibrium: the smallest real part of its
    /// eigenvalues is the smallest eigenvalue of the symmetrised stiffness (bisection).
    #[test]
    fn nonconservative_stability_is_the_symmetric_one_without_moment() {
        let r = robot(2);
        let mut o = StaticsOptions::for_robot(&r);
        o.gravity = [0.0, -9.81, -3.0];
        o.tip_force = [0.1, 0.05, 0.0];
        let t = [0.3, 0.0, 0.1, 0.0, 0.2, 0.0];
        let chain = r.statics_chain(&t, &o);
        let out = solve::newton(&chain, r.statics_start(&t, &o), 1e-12, 50);
        assert!(out.converged, "{}", out.reason);
        let re = nonconservative_stability(&chain, &out.state);
        assert!(
            (re - out.min_eigenvalue).abs() < 1e-5 * out.min_eigenvalue,
            "{re}"
        );
    }

    /// The overdamped motion from a bent, twisted start comes to rest at Newton's equilibrium.
    #[test]
    fn relax_reaches_newtons_equilibrium() {
        let r = robot(2);
        let mut o = StaticsOptions::for_robot(&r);
        o.gravity = [0.0, -9.81, -3.0];
        o.tip_force = [0.1, 0.05, 0.0];
        o.tip_moment = [0.0, 0.01, 0.002];
        let t = [0.3, 0.0, 0.1, 0.0, 0.2, 0.0];
        let res = r.statics(&t, &o).unwrap();
        assert!(res.converged && res.path.steps == 0, "{}", res.reason);
        let chain = r.statics_chain(&t, &o);
        let start: Vec<UnitQuaternion<f64>> = (0..chain.n())
            .map(|j| UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.05 * j as f64, 0.02)))
            .collect();
        let (rest, k) = relax(&chain, chain.evaluate(start), 1e-12).unwrap();
        assert!(k > 0);
        let d = <Chain as Equilibrium>::distance(&rest.rot, &res_rot(&res));
        assert!(d < 1e-8, "{d}");
    }
}

//! The analytic residual and Jacobian against finite differences, and the unloaded
//! equilibrium against the discrete constant-curvature chain.

use super::chain::Chain;
use super::*;
use crate::model::{Convention, Segment};
use nalgebra::{DVector, UnitQuaternion};

fn robot_with(m: usize, disks: Option<usize>) -> Robot {
    let segs = (0..m)
        .map(|i| {
            let a = 0.3 * i as f64;
            let angles = vec![a, a + 2.0, a + 4.1];
            Segment::new(
                0.1 + 0.02 * i as f64,
                0.01 - 0.001 * i as f64,
                Some(angles),
                disks,
                None,
                None,
            )
            .unwrap()
        })
        .collect();
    Robot::new(segs, Convention::TorsionFree).unwrap()
}

fn robot(m: usize) -> Robot {
    robot_with(m, None)
}

fn loaded(m: usize, n: usize, moment: bool) -> (Robot, StaticsOptions, Vec<f64>) {
    let r = robot(m);
    let mut o = StaticsOptions::for_robot(&r);
    o.disks = vec![n; m];
    o.disk_mass = vec![2e-3; m];
    o.gravity = [1.0, -2.0, -9.81];
    o.tip_force = [0.03, 0.01, -0.02];
    if moment {
        o.tip_moment = [0.01, -0.02, 0.005];
    }
    let t: Vec<f64> = (0..r.n_tendons()).map(|i| 0.2 + 0.15 * i as f64).collect();
    (r, o, t)
}

/// A generic (twisted, bent) configuration to test derivatives away from symmetry.
fn generic_rot(n: usize) -> Vec<UnitQuaternion<f64>> {
    (0..n)
        .map(|j| {
            let a = j as f64;
            UnitQuaternion::from_scaled_axis(Vector3::new(
                0.2 * (a + 1.0).sin(),
                0.15 * a.cos(),
                0.1 - 0.03 * a,
            ))
        })
        .collect()
}

#[test]
fn residual_is_the_energy_gradient() {
    let (r, o, t) = loaded(3, 4, false);
    let chain = r.statics_chain(&t, &o);
    let rot = generic_rot(chain.n());
    let s = chain.evaluate(rot.clone());
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for i in 0..3 * chain.n() {
        let mut e = DVector::zeros(3 * chain.n());
        e[i] = 1.0;
        let ep = chain.energy(&chain.evaluate(Chain::step(&rot, &e, h)));
        let em = chain.energy(&chain.evaluate(Chain::step(&rot, &e, -h)));
        worst = worst.max(((ep - em) / (2.0 * h) - s.g[i]).abs());
    }
    assert!(
        worst < 1e-8 * s.scale,
        "gradient error {worst:e} (scale {:e})",
        s.scale
    );
}

#[test]
fn jacobian_matches_finite_differences() {
    for moment in [false, true] {
        let (r, o, t) = loaded(2, 5, moment);
        let chain = r.statics_chain(&t, &o);
        let rot = generic_rot(chain.n());
        let s = chain.evaluate(rot.clone());
        let jac = chain.jacobian(&s);
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        let mut big: f64 = 0.0;
        for i in 0..3 * chain.n() {
            let mut e = DVector::zeros(3 * chain.n());
            e[i] = 1.0;
            let gp = chain.evaluate(Chain::step(&rot, &e, h)).g;
            let gm = chain.evaluate(Chain::step(&rot, &e, -h)).g;
            let col = (gp - gm) / (2.0 * h);
            worst = worst.max((col - jac.column(i)).amax());
            big = big.max(jac.column(i).amax());
        }
        assert!(
            worst < 1e-7 * big,
            "moment {moment}: Jacobian error {worst:e} of {big:e}"
        );
    }
}

#[test]
fn tendon_gradients_match_finite_differences() {
    let (r, o, t) = loaded(3, 3, false);
    let chain = r.statics_chain(&t, &o);
    let rot = generic_rot(chain.n());
    let s = chain.evaluate(rot.clone());
    let d = chain.tendon_gradients(&s);
    let h = 1e-6;
    for i in 0..3 * chain.n() {
        let mut e = DVector::zeros(3 * chain.n());
        e[i] = 1.0;
        let lp = chain.tendon_lengths(&chain.evaluate(Chain::step(&rot, &e, h)));
        let lm = chain.tendon_lengths(&chain.evaluate(Chain::step(&rot, &e, -h)));
        for k in 0..lp.len() {
            let fd = (lp[k] - lm[k]) / (2.0 * h);
            assert!(
                (fd - d[(i, k)]).abs() < 1e-9,
                "dL{k}/dω{i}: {fd} vs {}",
                d[(i, k)]
            );
        }
    }
}

#[test]
fn unloaded_equilibrium_is_the_discrete_constant_curvature_chain() {
    for m in 1..=3 {
        let r = robot_with(m, Some(7));
        let o = StaticsOptions::for_robot(&r);
        let t: Vec<f64> = (0..r.n_tendons())
            .map(|i| [0.0, 1.5, 0.4][i % 3] + 0.1 * i as f64)
            .collect();
        let res = r.statics(&t, &o).unwrap();
        assert!(res.converged, "{}", res.reason);
        let chain = r
            .disk_frames(&res.q, Coordinates::KappaPhi, Some(7))
            .unwrap();
        for (a, b) in chain.iter().zip(&res.disk_frames) {
            assert!((a.p - b.p).amax() < 1e-12, "{} vs {}", a.p, b.p);
            assert!((a.r - b.r).amax() < 1e-12);
        }
        assert!(
            res.fit_residual.iter().all(|&x| x < 1e-12),
            "{:?}",
            res.fit_residual
        );
        // the tendon lengths obey the disk law of the fitted q
        let mut l = vec![0.0; r.n_tendons()];
        r.tendon_lengths_into(
            &res.q,
            Coordinates::KappaPhi,
            crate::model::Reference::Base,
            &mut l,
        )
        .unwrap();
        for (a, b) in l.iter().zip(&res.tendon_lengths) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }
}

#[test]
fn loaded_solve_converges_and_is_stable() {
    let (r, o, t) = loaded(3, 6, true);
    let res = r.statics(&t, &o).unwrap();
    assert!(res.converged, "{}", res.reason);
    assert!(res.residual <= res.tolerance);
    assert!(res.min_stiffness_eigenvalue > 0.0);
    assert!(res.tip_jacobian.iter().all(|x| x.is_finite()));
}

#[test]
fn axial_compression_past_euler_buckles() {
    // a straight cantilever under a compressive tip load beyond π²EI/(4ℓ²): the straight
    // chain is an equilibrium (zero residual) but unstable
    let r = robot(1);
    let mut o = StaticsOptions::for_robot(&r);
    o.disks = vec![10];
    let pcr = std::f64::consts::PI.powi(2) * 0.01 / (4.0 * 0.1 * 0.1);
    o.tip_force = [0.0, 0.0, -1.5 * pcr];
    let res = r.statics(&[0.0; 3], &o).unwrap();
    assert!(!res.converged);
    assert!(res.reason.contains("unstable"), "{}", res.reason);
    assert!(res.min_stiffness_eigenvalue < 0.0);
    o.tip_force = [0.0, 0.0, -0.5 * pcr];
    let res = r.statics(&[0.0; 3], &o).unwrap();
    assert!(res.converged, "{}", res.reason);
}

#[test]
fn max_iterations_is_reported() {
    let (r, mut o, t) = loaded(2, 10, false);
    o.max_iterations = 1;
    let res = r.statics(&t, &o).unwrap();
    assert!(!res.converged);
    assert!(res.reason.contains("max_iterations"), "{}", res.reason);
}

#[test]
fn bad_input_names_the_argument() {
    let (r, o, t) = loaded(2, 3, false);
    let arg = |e: crate::Error| e.to_string();
    let mut bad = t.clone();
    bad[1] = -1.0;
    assert!(arg(r.statics(&bad, &o).unwrap_err()).starts_with("tensions"));
    bad[1] = f64::NAN;
    assert!(arg(r.statics(&bad, &o).unwrap_err()).starts_with("tensions"));
    let mut o2 = o.clone();
    o2.gravity[2] = f64::INFINITY;
    assert!(arg(r.statics(&t, &o2).unwrap_err()).starts_with("gravity"));
    let mut o2 = o.clone();
    o2.tip_moment[0] = f64::NAN;
    assert!(arg(r.statics(&t, &o2).unwrap_err()).starts_with("tip_moment"));
    let mut o2 = o.clone();
    o2.bending_stiffness[0] = 0.0;
    assert!(arg(r.statics(&t, &o2).unwrap_err()).starts_with("bending_stiffness"));
}

#[test]
fn smallest_eigenvalue_is_the_dense_one() {
    let (r, o, t) = loaded(2, 4, false);
    let res = r.statics(&t, &o).unwrap();
    let chain = r.statics_chain(&t, &o);
    let rot: Vec<UnitQuaternion<f64>> = res
        .disk_frames
        .windows(2)
        .map(|w| UnitQuaternion::from_matrix(&(w[0].r.transpose() * w[1].r)))
        .collect();
    let jac = chain.jacobian(&chain.evaluate(rot));
    // at an equilibrium of conservative loads the stiffness is symmetric
    assert!((&jac - jac.transpose()).amax() < 1e-9 * jac.amax());
    let e = jac.symmetric_eigen().eigenvalues.min();
    assert!((e - res.min_stiffness_eigenvalue).abs() < 1e-6 * e.abs());
}

#[test]
fn banded_solve_equals_dense() {
    for moment in [false, true] {
        let (r, o, t) = loaded(3, 4, moment);
        let chain = r.statics_chain(&t, &o);
        let s = chain.evaluate(generic_rot(chain.n()));
        let jac = chain.jacobian(&s);
        let tri = chain.tridiagonal(&s);
        for shift in [0.0, 0.3] {
            let mut a = jac.clone();
            for i in 0..a.nrows() {
                a[(i, i)] += shift;
            }
            let dense = a.lu().solve(&s.g).unwrap();
            let mut x: Vec<Vector3<f64>> = (0..chain.n())
                .map(|j| s.g.fixed_rows::<3>(3 * j).into_owned())
                .collect();
            super::banded::solve_local(&s, &tri.factor(shift).unwrap(), &mut x);
            for (j, xj) in x.iter().enumerate() {
                let d = dense.fixed_rows::<3>(3 * j).into_owned();
                assert!((xj - d).amax() < 1e-9 * dense.amax(), "{xj} vs {d}");
            }
        }
        // inertia of J_sym − σI: the number of dense eigenvalues below σ
        let sym = (&jac + jac.transpose()) * 0.5;
        let ev = sym.symmetric_eigenvalues();
        let tsym = tri.symmetric();
        for sigma in [ev.min() - 0.1, 0.5 * (ev.min() + ev.max()), ev.max() + 0.1] {
            let want = ev.iter().filter(|&&e| e < sigma).count();
            assert_eq!(tsym.negative_count(sigma), Some(want), "sigma {sigma}");
        }
    }
}

#[test]
fn residual_norm_is_nan_wherever_an_entry_is() {
    use super::solve::norm_inf;
    // a NaN before a number: a fold of f64::max would return 1 and let a NaN residual pass
    for v in [
        [f64::NAN, 1.0, 0.5],
        [1.0, f64::NAN, 0.5],
        [0.5, 1.0, f64::NAN],
    ] {
        assert!(norm_inf(&DVector::from_row_slice(&v)).is_nan(), "{v:?}");
    }
    assert_eq!(norm_inf(&DVector::from_row_slice(&[0.5, -2.0, 1.0])), 2.0);
    assert_eq!(norm_inf(&DVector::zeros(0)), 0.0);
}

#[test]
fn smallest_eigenvalue_is_nan_wherever_one_is() {
    use super::solve::min_or_nan;
    // a NaN eigenvalue before a positive one: a fold of f64::min would call it stable
    for v in [
        [f64::NAN, 1.0, 0.5],
        [1.0, f64::NAN, 0.5],
        [0.5, 1.0, f64::NAN],
    ] {
        assert!(min_or_nan(v).is_nan(), "{v:?}");
    }
    assert_eq!(min_or_nan([0.5, -2.0, 1.0]), -2.0);
    assert_eq!(min_or_nan([]), f64::INFINITY);
}

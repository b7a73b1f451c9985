//! The SIMD batch kernels against a loop of single calls: bit for bit (`to_bits`), on random and
//! edge configurations, every convention, kind and point, batch sizes around the lane width,
//! on the detected instruction set and on pulp's one-lane scalar set.

use super::*;
use crate::model::{Convention, Segment};
use crate::simd::V;
use std::cell::Cell;

thread_local! {
    pub(super) static FORCE_SCALAR: Cell<bool> = const { Cell::new(false) };
}

fn robot(m: usize, conv: Convention) -> Robot {
    let segs = (0..m)
        .map(|i| Segment::new(0.1 + 0.05 * i as f64, 0.01, None, None, None, None).unwrap())
        .collect();
    Robot::new(segs, conv).unwrap()
}

/// A deterministic stream in [0, 1).
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Curvatures of interest for segment length `len`: zero, tiny, both sides of the series
/// cut-off t = 1, half-angles t/2 at and next to multiples of π/2 (the reduction's special
/// cases), beyond the lane sincos's range (scalar fallback), negative.
fn edge_kappas(len: f64) -> Vec<f64> {
    let mut k = vec![0.0, -0.0, 1e-300, 1e-20, 1e-9, 3e-8 / len, 1e-3];
    for t in [1.0f64, 2.0 * std::f64::consts::FRAC_PI_2] {
        let c = t / len;
        k.extend([
            c,
            f64::from_bits(c.to_bits() - 1),
            f64::from_bits(c.to_bits() + 1),
        ]);
    }
    for j in 1..=9 {
        let c = j as f64 * std::f64::consts::PI / len;
        k.extend([c, f64::from_bits(c.to_bits() + 3), 1.0001 * c, -c]);
    }
    k.extend([25.0, -3.0, 1e5, 1e7, 1e12]);
    k
}

fn edge_phis() -> Vec<f64> {
    use std::f64::consts::PI;
    vec![
        0.0,
        -0.0,
        1e-300,
        0.3,
        PI,
        -PI,
        f64::from_bits(PI.to_bits() + 1),
        3.5,
        -7.0,
        100.0,
        1e7,
        1e14,
    ]
}

/// n rows mixing random (κ, φ) with edge values; only with `wild` also angles beyond the lane
/// sincos's range (whose groups take the single-call path).
fn rows(r: &Robot, n: usize, seed: u64, wild: bool) -> Vec<f64> {
    let mut u = lcg(seed);
    let tame = |x: &f64| wild || x.abs() < 1e5;
    let ks: Vec<f64> = edge_kappas(r.segments()[0].length())
        .into_iter()
        .filter(tame)
        .collect();
    let ps: Vec<f64> = edge_phis().into_iter().filter(tame).collect();
    let mut q = Vec::with_capacity(n * r.n_config());
    for _ in 0..n {
        for _ in 0..r.n_segments() {
            let pick = u();
            let k = if pick < 0.3 {
                ks[(u() * ks.len() as f64) as usize]
            } else {
                10.0 * u() - 2.0
            };
            let p = if pick > 0.8 {
                ps[(u() * ps.len() as f64) as usize]
            } else {
                std::f64::consts::PI * (2.0 * u() - 1.0)
            };
            q.extend([k, p]);
        }
    }
    q
}

fn same_bits(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(
            x.to_bits(),
            y.to_bits(),
            "{what}: index {i}: {x:e} vs {y:e}"
        );
    }
}

fn check_all(force_scalar: bool) {
    FORCE_SCALAR.with(|f| f.set(force_scalar));
    let sizes: &[usize] = if force_scalar {
        &[0, 1, 5, 63]
    } else {
        &[0, 1, 3, 4, 5, 7, 8, 9, 63, 64, 65, 300]
    };
    for conv in [Convention::TorsionFree, Convention::Paper] {
        for m in [1, 3, 6] {
            let r = robot(m, conv);
            let (nq, total) = (r.n_config(), r.total_length());
            for (&n, wild) in sizes.iter().flat_map(|n| [(n, false), (n, true)]) {
                let q = rows(&r, n, (n + 7 * m) as u64, wild);
                for coords in [Coordinates::KappaPhi, Coordinates::Curvature] {
                    let mut fwd = vec![f64::NAN; n * 16 * (m + 1)];
                    forward(&r, &q, coords, &mut fwd).unwrap();
                    let mut one = vec![0.0; 16 * (m + 1)];
                    for k in 0..n {
                        r.forward_into(&q[k * nq..(k + 1) * nq], coords, &mut one)
                            .unwrap();
                        same_bits(&fwd[k * one.len()..(k + 1) * one.len()], &one, "forward");
                    }
                }
                let points = (0..=m)
                    .map(Point::Frame)
                    .chain([0.0, 0.3 * total, 0.999 * total, total].map(Point::ArcLength));
                for point in points {
                    for kind in [
                        JacobianKind::Hybrid,
                        JacobianKind::Spatial,
                        JacobianKind::Body,
                    ] {
                        let mut jac = vec![f64::NAN; n * 6 * nq];
                        jacobian(&r, &q, Coordinates::KappaPhi, point, kind, &mut jac).unwrap();
                        let mut one = vec![0.0; 6 * nq];
                        for k in 0..n {
                            let x = &q[k * nq..(k + 1) * nq];
                            r.jacobian_into(x, Coordinates::KappaPhi, point, kind, &mut one)
                                .unwrap();
                            let what = format!("{conv:?} m={m} n={n} {point:?} {kind:?} row {k}");
                            same_bits(&jac[k * one.len()..(k + 1) * one.len()], &one, &what);
                        }
                    }
                }
            }
        }
    }
    FORCE_SCALAR.with(|f| f.set(false));
}

#[test]
fn simd_batch_is_bit_identical_to_single_calls() {
    check_all(false);
}

#[test]
fn scalar_isa_batch_is_bit_identical_to_single_calls() {
    check_all(true);
}

/// An invalid row gives the single call's error for that row, wherever it sits in a group.
#[test]
fn invalid_row_gives_the_loop_error() {
    let r = robot(3, Convention::TorsionFree);
    for bad in [0, 2, 5, 70] {
        let mut q = rows(&r, 100, 3, false);
        q[bad * 6 + 1] = f64::NAN;
        let mut out = vec![0.0; 100 * 36];
        let e = jacobian(
            &r,
            &q,
            Coordinates::KappaPhi,
            Point::Frame(3),
            JacobianKind::Hybrid,
            &mut out,
        )
        .unwrap_err();
        let mut one = vec![0.0; 36];
        let e1 = r
            .jacobian_into(
                &q[bad * 6..bad * 6 + 6],
                Coordinates::KappaPhi,
                Point::Frame(3),
                JacobianKind::Hybrid,
                &mut one,
            )
            .unwrap_err();
        assert_eq!(format!("{e:?}"), format!("{e1:?}"));
        let mut fwd = vec![0.0; 100 * 64];
        assert!(forward(&r, &q, Coordinates::KappaPhi, &mut fwd).is_err());
    }
}

/// The lane sincos (and the single calls' `sincos_f64`) against libm's, bit for bit, near
/// every reduction branch.
#[test]
fn lane_sincos_matches_libm() {
    struct Op<'a>(&'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = Vec<(f64, f64)>;
        fn with_simd<S: Simd>(self, s: S) -> Self::Output {
            let l = simd::lanes::<S>();
            let mut out = Vec::new();
            for x in self.0.chunks(l) {
                let mut b = [x[0]; simd::MAX_LANES];
                b[..x.len()].copy_from_slice(x);
                let (sn, cs) = simd::sincos(V::load(s, &b));
                let (mut bs, mut bc) = ([0.0; simd::MAX_LANES], [0.0; simd::MAX_LANES]);
                sn.store(&mut bs);
                cs.store(&mut bc);
                out.extend((0..x.len()).map(|k| (bs[k], bc[k])));
            }
            out
        }
    }
    let mut xs = vec![
        0.0,
        -0.0,
        1e-300,
        1e-9,
        2e-8,
        0.785,
        std::f64::consts::FRAC_PI_4,
        f64::from_bits(std::f64::consts::FRAC_PI_4.to_bits() + 1),
        f64::from_bits(0x3fe9_21fb_ffff_ffff),
        f64::from_bits(0x3fe9_21fc_0000_0000),
    ];
    for j in 1..=4000 {
        let c = j as f64 * std::f64::consts::FRAC_PI_2;
        for d in -3i64..=3 {
            xs.push(f64::from_bits((c.to_bits() as i64 + d) as u64));
        }
        xs.push(c * 1.0000001);
    }
    let mut u = lcg(11);
    xs.extend((0..20_000).map(|_| 40.0 * (u() - 0.5)));
    xs.extend((0..2_000).map(|_| 1.6e6 * (u() - 0.5)));
    let neg: Vec<f64> = xs.iter().map(|x| -x).collect();
    xs.extend(neg);
    for x in &xs {
        let (s, c) = simd::sincos_f64(*x);
        let (s0, c0) = libm::sincos(*x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (s0.to_bits(), c0.to_bits()),
            "sincos_f64({x:e})"
        );
    }
    for force in [false, true] {
        let got = if force {
            Op(&xs).with_simd(pulp::Scalar::new())
        } else {
            pulp::Arch::new().dispatch(Op(&xs))
        };
        for (x, (s, c)) in xs.iter().zip(got) {
            let (s0, c0) = libm::sincos(*x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (s0.to_bits(), c0.to_bits()),
                "x = {x:e}"
            );
        }
    }
}

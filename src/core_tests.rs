//! Property tests of the core invariants (cargo test): orthonormal rotations, Jacobians
//! against central finite differences, tendon round trips, convention equivalence (E17).

use crate::model::{Arc, Convention, Coordinates, JacobianKind, Reference, Segment};
use crate::robot::{Point, Pose, Robot};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

fn robot(m: usize, conv: Convention, disks: Option<usize>) -> Robot {
    let segs = (0..m)
        .map(|i| Segment::new(0.1 + 0.05 * i as f64, 0.01, None, disks, Some(0.015), None).unwrap())
        .collect();
    Robot::new(segs, conv).unwrap()
}

fn pose_of(r: &Robot, q: &[f64], c: Coordinates, p: Point) -> Pose {
    r.frame_at(q, c, p).unwrap()
}

/// Vee of a 3×3 (approximately) skew matrix.
fn vee(w: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)])
}

/// Central-difference twist column for a parameter step h of q[j].
fn fd_column(
    r: &Robot,
    q: &[f64],
    c: Coordinates,
    p: Point,
    kind: JacobianKind,
    j: usize,
) -> [f64; 6] {
    let h = 1e-6;
    let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
    qp[j] += h;
    qm[j] -= h;
    let (tp, tm, t) = (
        pose_of(r, &qp, c, p),
        pose_of(r, &qm, c, p),
        pose_of(r, q, c, p),
    );
    let dr = (tp.r - tm.r) / (2.0 * h);
    let dp = (tp.p - tm.p) / (2.0 * h);
    let (v, w) = match kind {
        JacobianKind::Hybrid => (dp, vee(&(dr * t.r.transpose()))),
        JacobianKind::Spatial => {
            let w = vee(&(dr * t.r.transpose()));
            (dp - w.cross(&t.p), w)
        }
        JacobianKind::Body => (t.r.transpose() * dp, vee(&(t.r.transpose() * dr))),
    };
    [v[0], v[1], v[2], w[0], w[1], w[2]]
}

fn config(m: usize) -> impl Strategy<Value = Vec<f64>> {
    // κ in [−12, 12] 1/m (θ up to ~2.4 rad on 0.2 m), with exact zeros and tiny values mixed in
    let kappa = prop_oneof![
        3 => -12.0..12.0f64,
        1 => Just(0.0),
        1 => -1e-7..1e-7f64,
    ];
    proptest::collection::vec((kappa, -7.0..7.0f64), m)
        .prop_map(|v| v.into_iter().flat_map(|(a, b)| [a, b]).collect())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn rotations_are_orthonormal(q in config(4), paper in any::<bool>()) {
        let conv = if paper { Convention::Paper } else { Convention::TorsionFree };
        let r = robot(4, conv, None);
        for t in r.frames(&q, Coordinates::KappaPhi).unwrap() {
            let e = (t.r.transpose() * t.r - Matrix3::identity()).abs().max();
            prop_assert!(e < 1e-12);
            prop_assert!((t.r.determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn jacobians_match_finite_differences(
        q in config(3), paper in any::<bool>(), curvature in any::<bool>(), s_frac in 0.0..1.0f64
    ) {
        let conv = if paper { Convention::Paper } else { Convention::TorsionFree };
        let c = if curvature { Coordinates::Curvature } else { Coordinates::KappaPhi };
        // the paper frame is not differentiable in curvature coordinates at κ = 0 (E17.2)
        prop_assume!(!(paper && curvature && q.chunks(2).any(|p| p[0].hypot(p[1]) < 1e-3)));
        let r = robot(3, conv, None);
        let n = r.n_config();
        for p in [Point::Frame(3), Point::Frame(1), Point::ArcLength(s_frac * r.total_length())] {
            for kind in [JacobianKind::Spatial, JacobianKind::Body, JacobianKind::Hybrid] {
                let mut j = vec![0.0; 6 * n];
                r.jacobian_into(&q, c, p, kind, &mut j).unwrap();
                let scale = j.iter().fold(1.0f64, |a, b| a.max(b.abs()));
                for col in 0..n {
                    let fd = fd_column(&r, &q, c, p, kind, col);
                    for row in 0..6 {
                        prop_assert!((j[row * n + col] - fd[row]).abs() < 1e-7 * scale,
                            "{kind:?} {p:?} row {row} col {col}: {} vs {}", j[row * n + col], fd[row]);
                    }
                }
            }
        }
    }

    #[test]
    fn tendon_round_trip(q in config(3), base in any::<bool>(), disks in any::<bool>()) {
        let r = robot(3, Convention::TorsionFree, if disks { Some(7) } else { None });
        let reference = if base { Reference::Base } else { Reference::Segment };
        // curvature coordinates make the comparison independent of φ's branch
        let qc: Vec<f64> = q.chunks(2).flat_map(|p| [p[0] * p[1].cos(), p[0] * p[1].sin()]).collect();
        let mut l = vec![0.0; r.n_tendons()];
        r.tendon_lengths_into(&qc, Coordinates::Curvature, reference, &mut l).unwrap();
        let mut back = vec![0.0; 6];
        r.configuration_into(&l, reference, Coordinates::Curvature, 1e-9, &mut back).unwrap();
        for (a, b) in qc.iter().zip(&back) {
            prop_assert!((a - b).abs() < 1e-9, "{qc:?} -> {back:?}");
        }
    }

    /// E17: ∏T_paper(κ_i, φ_i) = [∏T_tf(κ_i, ψ_i)]·Rz(ψ_m), ψ_i = φ_1 + … + φ_i.
    #[test]
    fn paper_frames_are_rolled_torsion_free_frames(q in config(4)) {
        let (rp, rt) = (robot(4, Convention::Paper, None), robot(4, Convention::TorsionFree, None));
        let mut psi = q.clone();
        for i in 1..4 {
            psi[2 * i + 1] += psi[2 * i - 1];
        }
        let fp = rp.frames(&q, Coordinates::KappaPhi).unwrap();
        let ft = rt.frames(&psi, Coordinates::KappaPhi).unwrap();
        for k in 1..=4 {
            let roll = psi[2 * k - 1];
            let (c, s) = (roll.cos(), roll.sin());
            let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            prop_assert!((fp[k].p - ft[k].p).norm() < 1e-13);
            prop_assert!((fp[k].r - ft[k].r * rz).abs().max() < 1e-12);
        }
    }

    /// The null-space and smoothness of the curvature coordinates at κ = 0.
    #[test]
    fn curvature_coordinates_agree_with_kappa_phi(q in config(2)) {
        let r = robot(2, Convention::TorsionFree, None);
        let qc: Vec<f64> = q.chunks(2).flat_map(|p| [p[0] * p[1].cos(), p[0] * p[1].sin()]).collect();
        let a = r.frames(&q, Coordinates::KappaPhi).unwrap();
        let b = r.frames(&qc, Coordinates::Curvature).unwrap();
        for (x, y) in a.iter().zip(&b) {
            prop_assert!((x.p - y.p).norm() < 1e-14 && (x.r - y.r).abs().max() < 1e-14);
        }
    }
}

/// Forward kinematics against RK4 integration of the constant-curvature backbone ODE
/// ṗ = R e3, Ṙ = R û with body curvature u = (−κ sin φ, κ cos φ, 0) of the torsion-free arc.
#[test]
fn forward_matches_backbone_ode() {
    let r = robot(3, Convention::TorsionFree, None);
    let q = [4.0, 0.4, -2.5, 2.0, 7.0, -1.0];
    let frames = r.frames(&q, Coordinates::KappaPhi).unwrap();
    let mut rot = Matrix3::identity();
    let mut pos = Vector3::zeros();
    for (i, seg) in r.segments().iter().enumerate() {
        let (k, phi) = (q[2 * i], q[2 * i + 1]);
        let u = Vector3::new(-k * phi.sin(), k * phi.cos(), 0.0);
        let uh = u.cross_matrix();
        let steps = 2000;
        let h = seg.length() / steps as f64;
        let f = |rr: &Matrix3<f64>| (rr * Vector3::z(), rr * uh);
        for _ in 0..steps {
            let (p1, r1) = f(&rot);
            let (p2, r2) = f(&(rot + r1 * (h / 2.0)));
            let (p3, r3) = f(&(rot + r2 * (h / 2.0)));
            let (p4, r4) = f(&(rot + r3 * h));
            pos += (p1 + p2 * 2.0 + p3 * 2.0 + p4) * (h / 6.0);
            rot += (r1 + r2 * 2.0 + r3 * 2.0 + r4) * (h / 6.0);
        }
        assert!((frames[i + 1].p - pos).norm() < 1e-10, "segment {i}");
        assert!((frames[i + 1].r - rot).abs().max() < 1e-10);
    }
}

/// E3: the robust forms stay exact through κ = 0 and across the series cut-off.
#[test]
fn segment_closed_form_at_small_and_cutoff_curvature() {
    for &t in &[0.0, 1e-12, 1e-8, 0.2, 0.999_999, 1.0, 1.000_001, 3.0, 6.2] {
        let l = 0.2;
        let k = t / l;
        let arc = Arc::new(k, 1.0, 0.0, l);
        let p = arc.position();
        let (px, pz) = if t == 0.0 {
            (0.0, l)
        } else {
            ((1.0 - t.cos()) / k, t.sin() / k)
        };
        // reference with 1 − cos t = 2 sin²(t/2) to avoid its own cancellation
        let px_ref = if t == 0.0 {
            px
        } else {
            2.0 * (t / 2.0).sin().powi(2) / k
        };
        assert!((p[0] - px_ref).abs() <= 1e-15 * l, "t={t}");
        assert!((p[2] - pz).abs() <= 1e-15 * l);
        let (jx, _) = arc.twist_curvature();
        // v_z of ∂/∂κx at φ = 0 is (κℓ − sin t)/κ² (eq 49)
        let vz = if t < 1e-6 {
            l * l * t / 6.0
        } else {
            (t - t.sin()) / (k * k)
        };
        assert!(
            (jx[2] - vz).abs() <= 1e-13 * l * l,
            "t={t}: {} vs {vz}",
            jx[2]
        );
    }
}

/// E7: the disk chain's end orientation is the arc's; fed to the arc law (31) its tendon
/// lengths return 2 tan(δ/2)/ds, and the chord law inverts that exactly.
#[test]
fn disk_chain_and_chord_law() {
    let n = 5;
    let r = robot(1, Convention::TorsionFree, Some(n));
    let q = [6.0, 0.8];
    let disks = r.disk_frames(&q, Coordinates::KappaPhi, None).unwrap();
    let tip = r.frames(&q, Coordinates::KappaPhi).unwrap()[1];
    assert!((disks[n].r - tip.r).abs().max() < 1e-14);
    assert!((disks[n].p - tip.p).norm() > 1e-6); // positions differ by O(1/n²)
    let mut l = vec![0.0; 3];
    r.tendon_lengths_into(&q, Coordinates::KappaPhi, Reference::Segment, &mut l)
        .unwrap();
    let arcs = robot(1, Convention::TorsionFree, None);
    let mut q_arc = vec![0.0; 2];
    arcs.configuration_into(
        &l,
        Reference::Segment,
        Coordinates::KappaPhi,
        0.05,
        &mut q_arc,
    )
    .unwrap();
    let ds = 0.1 / n as f64;
    let delta = q[0] * ds;
    assert!((q_arc[0] - 2.0 * (delta / 2.0).tan() / ds).abs() < 1e-12);
    // the tendon's chord length equals the distance between its holes in the disk frames
    let (rr, beta) = (0.01f64, 1.5 * std::f64::consts::PI);
    let hole = Vector3::new(rr * beta.cos(), rr * beta.sin(), 0.0);
    let chain: f64 = disks
        .windows(2)
        .map(|w| ((w[1].r * hole + w[1].p) - (w[0].r * hole + w[0].p)).norm())
        .sum();
    assert!((chain - l[0]).abs() < 1e-15 * 10.0, "{chain} vs {}", l[0]);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let r = robot(2, Convention::TorsionFree, None);
    let mut out = vec![0.0; 48];
    assert!(r
        .forward_into(&[0.0; 3], Coordinates::KappaPhi, &mut out)
        .is_err());
    assert!(r
        .forward_into(&[f64::NAN, 0.0, 0.0, 0.0], Coordinates::KappaPhi, &mut out)
        .is_err());
    let mut q = vec![0.0; 4];
    assert!(r
        .configuration_into(
            &[0.1, 0.1, 0.1, 0.2, 0.2, -0.2],
            Reference::Segment,
            Coordinates::KappaPhi,
            1e-6,
            &mut q
        )
        .is_err());
    // all lengths 1 % long: violates inextensibility
    let mut l = vec![0.0; 6];
    r.tendon_lengths_into(
        &[1.0, 0.2, 2.0, 1.0],
        Coordinates::KappaPhi,
        Reference::Segment,
        &mut l,
    )
    .unwrap();
    let l: Vec<f64> = l.iter().map(|x| x * 1.01).collect();
    let e = r.configuration_into(&l, Reference::Segment, Coordinates::KappaPhi, 1e-6, &mut q);
    assert!(
        matches!(e, Err(crate::Error::Infeasible { segment: 1, .. })),
        "{e:?}"
    );
    // B20: (nearly) vanishing lengths pass a loose tolerance; their configuration is finite
    // (it is homogeneous of degree 0 in the lengths), the derivatives overflow and are refused
    // (base reference: segment 2's tendons are shorter than their path through segment 1,
    // but the derivative of segment 1, solved first, overflows first)
    for reference in [Reference::Segment, Reference::Base] {
        let tiny = [1e-310; 6];
        let e = r.configuration_into(&tiny, reference, Coordinates::Curvature, 10.0, &mut q);
        assert_eq!(e.is_ok(), reference == Reference::Segment, "{e:?}");
        assert!(q.iter().all(|v| v.is_finite()));
        let mut ja = vec![0.0; 24];
        let e = r.actuation_jacobian_into(&tiny, reference, Coordinates::Curvature, 10.0, &mut ja);
        assert!(
            matches!(
                e,
                Err(crate::Error::Infeasible {
                    arg: "lengths",
                    segment: 1,
                    ..
                })
            ),
            "{e:?}"
        );
        let mut jt = vec![0.0; 36];
        let e = r.tendon_jacobian_into(
            &tiny,
            Point::Frame(2),
            JacobianKind::Hybrid,
            reference,
            10.0,
            &mut jt,
        );
        assert!(matches!(
            e,
            Err(crate::Error::Infeasible { arg: "lengths", .. })
        ));
    }
    // small but representable derivatives are returned, finite
    let mut ja = vec![0.0; 24];
    let small = [1e-200; 6];
    r.actuation_jacobian_into(
        &small,
        Reference::Segment,
        Coordinates::Curvature,
        10.0,
        &mut ja,
    )
    .unwrap();
    assert!(ja.iter().all(|v| v.is_finite()) && ja.iter().any(|v| v.abs() > 1e190));
    assert!(Segment::new(0.1, 0.01, Some(vec![0.0, 1.0]), None, None, None).is_err());
    assert!(Segment::new(
        0.1,
        0.01,
        Some(vec![0.0, 1.0, 2.0 * std::f64::consts::PI]),
        None,
        None,
        None
    )
    .is_err());
    assert!(Segment::new(-0.1, 0.01, None, None, None, None).is_err());
    let mut j = vec![0.0; 24];
    assert!(r
        .jacobian_into(
            &[0.0; 4],
            Coordinates::KappaPhi,
            Point::Frame(3),
            JacobianKind::Hybrid,
            &mut j
        )
        .is_err());
}

/// Stroke ranges: saturation brings every tendon of a limited segment within its range, keeps
/// the bending direction, and leaves configurations within range untouched.
#[test]
fn stroke_saturation() {
    let segs = vec![
        Segment::new(0.2, 0.015, None, None, None, None)
            .unwrap()
            .with_stroke(-0.004, 0.004)
            .unwrap(),
        Segment::new(0.2, 0.015, None, None, None, None)
            .unwrap()
            .with_stroke(-0.006, 0.006)
            .unwrap(),
    ];
    assert!(Segment::new(0.2, 0.015, None, None, None, None)
        .unwrap()
        .with_stroke(0.001, 0.002)
        .is_err());
    let r = Robot::new(segs, Convention::TorsionFree).unwrap();
    let straight = [0.2, 0.2, 0.2, 0.4, 0.4, 0.4];
    for q0 in [
        [4.0, 0.3, 3.0, -1.0],
        [0.5, 0.3, 0.4, 2.0],
        [6.0, 1.0, -5.0, 1.0],
    ] {
        let mut q = q0;
        let mut flagged = vec![];
        r.saturate_stroke(&mut q, Coordinates::KappaPhi, |i| flagged.push(i))
            .unwrap();
        let mut l = vec![0.0; 6];
        r.tendon_lengths_into(&q, Coordinates::KappaPhi, Reference::Base, &mut l)
            .unwrap();
        for (j, (&len, &l0)) in l.iter().zip(&straight).enumerate() {
            let lim = if j < 3 { 0.004 } else { 0.006 };
            assert!(
                (len - l0).abs() <= lim + 1e-12,
                "{q0:?}: tendon {j} changes {}",
                len - l0
            );
        }
        assert_eq!(q[1], q0[1]);
        assert_eq!(q[3], q0[3]);
        if flagged.is_empty() {
            assert_eq!(q, q0);
        } else {
            // the limiting tendon sits on its bound (the bisection is tight)
            let i = flagged[0];
            let (lim, range) = if i == 0 { (0.004, 0..3) } else { (0.006, 3..6) };
            let worst = range
                .map(|j| (l[j] - straight[j]).abs())
                .fold(0.0, f64::max);
            assert!(q[2 * i] == 0.0 || (worst - lim).abs() < 1e-9, "{worst}");
        }
    }
}

/// sincos_phi (φ/4 and two double-angle steps) against libm's sincos over [−π, π], the
/// boundary and beyond (the direct path): a few ulp, odd/even symmetry exact, exact at 0.
#[test]
fn sincos_phi_matches_libm() {
    use crate::model::sincos_phi;
    let mut worst: f64 = 0.0;
    let n = 200_000;
    for k in 0..=n {
        let phi = std::f64::consts::PI * (2.0 * k as f64 / n as f64 - 1.0);
        let (s, c) = sincos_phi(phi);
        let (s0, c0) = libm::sincos(phi);
        worst = worst.max((s - s0).abs()).max((c - c0).abs());
        // measured: 3.0 ε from libm, |s² + c² − 1| ≤ 6.6 ε (libm's own: about 2 ε)
        assert!(
            (s * s + c * c - 1.0).abs() <= 8.0 * f64::EPSILON,
            "φ = {phi}"
        );
        let (sn, cn) = sincos_phi(-phi);
        assert_eq!((sn, cn), (-s, c), "φ = {phi}");
    }
    assert!(worst <= 4.0 * f64::EPSILON, "max |error| = {worst:e}");
    assert_eq!(sincos_phi(0.0), (0.0, 1.0));
    for &phi in &[std::f64::consts::PI, 3.2, -7.0, 1e6, 1e15] {
        let (s, c) = sincos_phi(phi);
        let (s0, c0) = libm::sincos(phi);
        assert!((s - s0).abs() <= 4.0 * f64::EPSILON && (c - c0).abs() <= 4.0 * f64::EPSILON);
    }
}

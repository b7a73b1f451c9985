//! Unit tests of the planner.
use super::*;
use crate::model::{Convention, Coordinates, Segment};

/// The paper's method (eq 56) with the other defaults.
fn paper_options() -> PlanOptions {
    PlanOptions::with_method(PlanMethod::Paper)
}

/// The paper's method with these DCM options.
fn paper_with(dcm: DcmOptions) -> PlanOptions {
    PlanOptions {
        method: MethodOptions::Paper(dcm),
        ..PlanOptions::default()
    }
}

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

/// One bad input of `plan_dcm` and the argument its error must name.
#[derive(Clone, Copy)]
struct BadInput<'a> {
    what: &'a str,
    q0: &'a [f64],
    path: TipPath<'a>,
    dt: f64,
    points: &'a [usize],
    alphas: Alphas<'a>,
    options: PlanOptions,
    arg: &'static str,
}

/// Plans every case on `robot` and checks that it fails naming its argument.
fn assert_refused(robot: &Robot, cases: &[BadInput]) {
    for c in cases {
        let e = plan_dcm(
            robot,
            c.q0,
            c.path,
            c.dt,
            &[],
            c.points,
            c.alphas,
            &c.options,
        )
        .expect_err(c.what);
        let arg = match e {
            Error::Shape { arg, .. } | Error::Domain { arg, .. } | Error::NonFinite { arg, .. } => {
                arg
            }
            other => panic!("{}: {other:?}", c.what),
        };
        assert_eq!(arg, c.arg, "{}", c.what);
    }
}

/// The identity pose at each of `t` samples (row-major 4 × 4).
fn identity_poses(t: usize) -> Vec<f64> {
    let mut id = vec![0.0; 16 * t];
    for c in id.chunks_exact_mut(16) {
        (c[0], c[5], c[10], c[15]) = (1.0, 1.0, 1.0, 1.0);
    }
    id
}

#[test]
fn validation_errors() {
    let r = robot(3);
    let q0 = [2.0, 0.5, 1.0, -1.0, 1.5, 0.2];
    let path = line(&r, &q0, [0.0, 0.0, 0.05], 11);
    let o = paper_options();
    let ok = BadInput {
        what: "",
        q0: &q0,
        path: TipPath::Positions(&path),
        dt: 0.01,
        points: &[],
        alphas: Alphas::Auto,
        options: o,
        arg: "",
    };
    let mut nan = path.clone();
    nan[7] = f64::NAN;
    let (zeros, id) = (vec![0.0; 16 * 11], identity_poses(11));
    let mut jump = path.clone();
    jump[3] = 1e10;
    #[rustfmt::skip]
    let cases = [
        BadInput { what: "short q0", q0: &q0[..4], arg: "q0", ..ok },
        // B21 in the planner: the range check of the configuration names q0
        BadInput { what: "q0 out of range", q0: &[1e150; 6], arg: "q0", ..ok },
        BadInput { what: "dt = 0", dt: 0.0, arg: "dt", ..ok },
        BadInput { what: "dt < 0", dt: -1.0, arg: "dt", ..ok },
        BadInput { what: "ragged path", path: TipPath::Positions(&path[..31]), arg: "tip_path", ..ok },
        BadInput { what: "NaN in the path", path: TipPath::Positions(&nan), arg: "tip_path", ..ok },
        BadInput { what: "zero poses", path: TipPath::Poses(&zeros), arg: "tip_path", ..ok },
        BadInput { what: "a jump at dt = 1e-300", path: TipPath::Positions(&jump), dt: 1e-300, arg: "tip_path", ..ok },
        BadInput { what: "point at the tip", points: &[3], arg: "points", ..ok },
        BadInput { what: "repeated point", points: &[1, 1], arg: "points", ..ok },
        BadInput { what: "two alphas, one point", points: &[1], alphas: Alphas::Fixed(&[1.0, 2.0]), arg: "alphas", ..ok },
        BadInput { what: "short alpha schedule", points: &[1], alphas: Alphas::Schedule(&[1.0; 10]), arg: "alphas", ..ok },
        BadInput { what: "small influence", options: paper_with(DcmOptions { influence: 0.005, ..DcmOptions::default() }), arg: "influence", ..ok },
        BadInput { what: "negative damping", options: paper_with(DcmOptions { damping: -1.0, ..DcmOptions::default() }), arg: "damping", ..ok },
        BadInput { what: "orientation held on a pose path", path: TipPath::Poses(&id), options: PlanOptions { hold_orientation: true, ..o }, arg: "hold_orientation", ..ok },
    ];
    assert_refused(&r, &cases);
}

/// B15: samples beyond MAX_TIP_DISTANCE, and a feed-forward velocity that overflows, name
/// the tip path (positions and poses).
#[test]
fn far_tip_paths_are_refused() {
    let r = robot(3);
    let q0 = [2.0, 0.5, 1.0, -1.0, 1.5, 0.2];
    let path = line(&r, &q0, [0.0, 0.0, 0.05], 11);
    for far in [1.000001e150, 1e154, 1e300, 1.7976931348623157e308] {
        let mut positions = path.clone();
        positions[4] = far;
        let mut poses = identity_poses(11);
        poses[16 * 3 + 7] = -far;
        let case = |what, path| BadInput {
            what,
            q0: &q0,
            path,
            dt: 0.01,
            points: &[],
            alphas: Alphas::Auto,
            options: paper_options(),
            arg: "tip_path",
        };
        assert_refused(
            &r,
            &[
                case("far position", TipPath::Positions(&positions)),
                case("far pose", TipPath::Poses(&poses)),
            ],
        );
    }
}

#[test]
fn far_paths_give_finite_errors() {
    // B15: a path leaving for far out of reach (but within MAX_TIP_DISTANCE) is tracked as
    // well as it can be, every per-step error is the finite distance, and the plan says it
    // lost the tip
    let r = robot(2);
    let q0 = [3.0, 0.5, 2.0, 0.0];
    let tip = r.frames(&q0, Coordinates::Curvature).unwrap()[2].p;
    for far in [1e3, 1e100, 5e149] {
        let mut path = vec![far; 9];
        path[..3].copy_from_slice(tip.as_slice());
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
                    ..paper_options()
                },
            )
            .unwrap();
            assert!(plan.q.iter().all(|v| v.is_finite()));
            for e in &plan.tip_position_error[1..] {
                assert!(e.is_finite() && (e / (far * 3f64.sqrt()) - 1.0).abs() < 1e-2);
            }
            assert!(!plan.success);
            // lost in the first interval, at a substep end; the target is out of reach
            assert!(
                plan.reason
                    .starts_with("the path leaves the reachable workspace at t = 0.00"),
                "{}",
                plan.reason
            );
            assert!(plan.worst_tip_position_error_time <= 0.01);
            // a path that starts far from the tip is refused, with the distance
            let e = plan_dcm(
                &r,
                &q0,
                TipPath::Positions(&[far; 9]),
                0.01,
                &[],
                &[],
                Alphas::Auto,
                &paper_options(),
            )
            .unwrap_err();
            assert!(
                matches!(&e, Error::Domain { arg: "tip_path", reason } if reason.contains("from the tip of q0")),
                "{e:?}"
            );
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
        &paper_options(),
    )
    .unwrap();
    assert!(
        plan.max_tip_position_error() < 1e-5,
        "{}",
        plan.max_tip_position_error()
    );
    assert!(plan.max_tip_orientation_error().is_nan());
    assert_eq!(plan.clip_count, 0);
    assert!(plan.success, "{}", plan.reason);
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
        &paper_options(),
    )
    .unwrap();
    assert!(plan.clip_count > 0);
    assert_eq!(plan.clip_count, plan.clipped.iter().filter(|&&c| c).count());
    // a saturated sample is not a success, and the reason names the first one
    let first = plan.clipped.iter().position(|&c| c).unwrap();
    assert!(!plan.success);
    assert!(
        plan.reason.starts_with(&format!(
            "curvature limit of segment {} reached",
            first % 3 + 1
        )) && plan
            .reason
            .ends_with(&format!("at t = {:.3} s", plan.t[first / 3])),
        "{}",
        plan.reason
    );
    for row in plan.q.chunks_exact(6) {
        for seg in 0..3 {
            assert!(row[2 * seg].hypot(row[2 * seg + 1]) <= 3.0 + 1e-12);
        }
    }
}

/// The per-segment speed bound of the substep control is ≥ the speed of every backbone point
/// of the segment, measured by central differences of the exact arc geometry along q̇, on fixed
/// and on pseudo-random configurations and rates (both coordinate systems, straight and bent
/// segments, one segment moving alone); and it is not vacuous: within 4× of the fastest
/// point on every segment.
#[test]
fn segment_speed_bounds_cover_finite_differences() {
    use crate::kinematics::Kinematics;
    use crate::math::SplitMix64;
    use crate::obstacles::LocalArc;
    let r = robot(4);
    let mut cases: Vec<(Coordinates, [f64; 8], [f64; 8])> = vec![
        (
            Coordinates::Curvature,
            [3.0, 0.5, -2.0, 1.0, 1.5, -2.5, 0.3, 4.0],
            [1.0, -2.0, 0.5, 3.0, -1.5, 0.2, 2.0, -1.0],
        ),
        (
            Coordinates::Curvature,
            [0.0; 8],
            [0.5, 0.0, -0.5, 0.0, 0.5, 0.0, -0.5, 0.0],
        ),
        (
            Coordinates::KappaPhi,
            [3.0, 0.5, 2.0, 1.0, 1.5, -2.5, 4.0, 0.3],
            [1.0, -2.0, 0.5, 3.0, -1.5, 0.2, 2.0, -1.0],
        ),
        (
            Coordinates::Curvature,
            [2.0, 1.0, -1.0, 2.0, 3.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, 0.0, 0.0, 2.0, -1.0, 0.0, 0.0],
        ),
    ];
    let mut g = SplitMix64::new(7);
    for k in 0..40 {
        let coords = if k % 2 == 0 {
            Coordinates::Curvature
        } else {
            Coordinates::KappaPhi
        };
        let q: [f64; 8] = std::array::from_fn(|_| g.uniform_in(-6.0, 6.0));
        let qd: [f64; 8] = std::array::from_fn(|_| g.uniform_in(-3.0, 3.0));
        cases.push((coords, q, qd));
    }
    for (coords, q, qd) in cases {
        let mut kin = Kinematics::new(4);
        kin.update(&r, &q, coords).unwrap();
        let mut bound = [0.0; 4];
        super::integrate::segment_speed_bounds(&r, &q, &qd, coords, &kin, &mut bound);
        let eps = 1e-6;
        let at = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
        let (qp, qm) = (at(eps), at(-eps));
        let (fp, fm) = (
            r.frames(&qp, coords).unwrap(),
            r.frames(&qm, coords).unwrap(),
        );
        for (i, seg) in r.segments().iter().enumerate() {
            let mut fastest: f64 = 0.0;
            for k in 0..=100 {
                let sigma = seg.length() * k as f64 / 100.0;
                let point = |qx: &[f64], f: &[crate::robot::Pose]| {
                    let arc = r.arc(qx, coords, i, seg.length());
                    let la = LocalArc::new(arc.kx, arc.ky, seg.length());
                    f[i].p + f[i].r * la.point(sigma).0
                };
                let v = (point(&qp, &fp) - point(&qm, &fm)).norm() / (2.0 * eps);
                fastest = fastest.max(v);
            }
            assert!(
                fastest <= bound[i] * (1.0 + 1e-6) + 1e-9,
                "{coords:?} {q:?} {qd:?} segment {i}: speed {fastest} > bound {}",
                bound[i]
            );
            assert!(
                bound[i] <= 4.0 * fastest + 1e-9,
                "{coords:?} {q:?} {qd:?} segment {i}: bound {} vs {fastest}",
                bound[i]
            );
        }
    }
}

/// The certificate is the least clearance of the worst motion allowed by the speed bound: the
/// clearance falling at speed v from both ends, c(τ) = max(a − vτ, b − v(h − τ)).
#[test]
fn certified_clearance_is_the_worst_case_between_the_ends() {
    use super::record::certified_clearance;
    let (v, h) = (0.3, 0.01);
    for (a, b) in [
        (2e-3, 1e-3),
        (1e-3, 2e-3),
        (1e-4, 5e-4),
        (5e-3, 5e-3),
        (1e-3, 1e-3 - 3e-3),
    ] {
        let worst = (0..=10_000)
            .map(|k| {
                let tau = h * k as f64 / 10_000.0;
                (a - v * tau).max(b - v * (h - tau))
            })
            .fold(f64::INFINITY, f64::min);
        let c = certified_clearance(a, b, v * h);
        assert!(
            c <= worst + 1e-12 && c >= worst - v * h / 10_000.0,
            "{a} {b}: {c} vs {worst}"
        );
    }
    // a bound that the ends contradict (|a − b| > travel) gives the smaller end
    assert_eq!(certified_clearance(1e-3, 5e-3, 1e-4), 1e-3);
}

#[test]
fn the_substep_budget_does_not_shrink_with_the_sampling() {
    use super::integrate::{substep_budget, MAX_SUBSTEPS, MIN_SUBSTEP_BUDGET};
    assert_eq!(substep_budget(2), MIN_SUBSTEP_BUDGET);
    assert_eq!(substep_budget(1001), MAX_SUBSTEPS * 1000);
    assert!((2..5000).all(|t| substep_budget(t + 1) >= substep_budget(t)));
}

#[test]
fn default_options_are_the_exported_constants() {
    let o = PlanOptions::default();
    assert_eq!(o.method.method(), PlanMethod::Qp);
    assert_eq!(o.coords, Coordinates::Curvature);
    assert!(!o.hold_orientation);
    let MethodOptions::Qp(qp) = o.method else {
        panic!("{:?}", o.method)
    };
    let MethodOptions::Paper(dcm) = MethodOptions::from(PlanMethod::Paper) else {
        panic!("not the paper's method")
    };
    assert_eq!(
        MethodOptions::from(PlanMethod::TaskPriority),
        MethodOptions::TaskPriority(dcm)
    );
    let got = [
        o.gain,
        dcm.damping,
        dcm.margin,
        dcm.influence,
        dcm.repulsion_speed,
        dcm.alpha_max,
        o.tracking_tolerance,
        o.orientation_tolerance,
        o.max_curvature_rate,
        qp.damping,
        qp.approach_speed,
        qp.damper_influence,
        qp.damper_safety,
    ];
    let want = [
        GAIN,
        DAMPING,
        MARGIN,
        INFLUENCE,
        REPULSION_SPEED,
        ALPHA_MAX,
        TRACKING_TOLERANCE,
        ORIENTATION_TOLERANCE,
        MAX_CURVATURE_RATE,
        DAMPING,
        crate::whole_arm::APPROACH_SPEED,
        crate::whole_arm::DAMPER_INFLUENCE,
        crate::whole_arm::DAMPER_SAFETY,
    ];
    assert_eq!(got, want);
    // the law gets λ = damping² and its own limit band and slack weight
    let d = qp.dampers();
    assert_eq!(d.regularization, DAMPING * DAMPING);
    let law = crate::whole_arm::DamperOptions::default();
    assert_eq!(
        (d.limit_band, d.slack_weight),
        (law.limit_band, law.slack_weight)
    );
}

#[test]
fn method_options_are_validated_per_variant() {
    let arg = |o: MethodOptions| match o.validate() {
        Err(Error::Domain { arg, .. }) => arg,
        other => panic!("{other:?}"),
    };
    let qp = QpOptions::default();
    let dcm = DcmOptions::default();
    assert!(MethodOptions::Qp(qp).validate().is_ok());
    assert!(MethodOptions::Paper(dcm).validate().is_ok());
    // the DCM may be undamped (d = 0), the QP needs λ = damping² > 0
    let undamped = DcmOptions {
        damping: 0.0,
        ..dcm
    };
    assert!(MethodOptions::TaskPriority(undamped).validate().is_ok());
    for damping in [0.0, -1.0, f64::NAN] {
        assert_eq!(
            arg(MethodOptions::Qp(QpOptions { damping, ..qp })),
            "damping"
        );
    }
    assert_eq!(
        arg(MethodOptions::Qp(QpOptions {
            damper_safety: qp.damper_influence,
            ..qp
        })),
        "damper_safety"
    );
    assert_eq!(
        arg(MethodOptions::Qp(QpOptions {
            approach_speed: 0.0,
            ..qp
        })),
        "approach_speed"
    );
    assert_eq!(
        arg(MethodOptions::Qp(QpOptions {
            damper_influence: f64::INFINITY,
            ..qp
        })),
        "damper_influence"
    );
    assert_eq!(
        arg(MethodOptions::Paper(DcmOptions {
            influence: dcm.margin,
            ..dcm
        })),
        "influence"
    );
    for (o, name) in [
        (
            DcmOptions {
                margin: -1e-3,
                ..dcm
            },
            "margin",
        ),
        (
            DcmOptions {
                repulsion_speed: f64::NAN,
                ..dcm
            },
            "repulsion_speed",
        ),
        (
            DcmOptions {
                alpha_max: -1.0,
                ..dcm
            },
            "alpha_max",
        ),
    ] {
        assert_eq!(arg(MethodOptions::TaskPriority(o)), name);
    }
    // plan_dcm refuses a variant's bad option by name, and curvature coordinates for the QP
    let r = robot(2);
    let q0 = [2.0, 0.5, 1.0, -1.0];
    let path = line(&r, &q0, [0.0, 0.0, 0.02], 5);
    let plan = |o: &PlanOptions| {
        plan_dcm(
            &r,
            &q0,
            TipPath::Positions(&path),
            0.01,
            &[],
            &[],
            Alphas::Auto,
            o,
        )
    };
    let bad = PlanOptions {
        method: MethodOptions::Qp(QpOptions { damping: 0.0, ..qp }),
        ..PlanOptions::default()
    };
    assert!(matches!(
        plan(&bad),
        Err(Error::Domain { arg: "damping", .. })
    ));
    let kappa_phi = PlanOptions {
        coords: Coordinates::KappaPhi,
        ..PlanOptions::default()
    };
    assert!(matches!(
        plan(&kappa_phi),
        Err(Error::Domain {
            arg: "coordinates",
            ..
        })
    ));
    // the defaults are accepted (the plan runs)
    plan(&PlanOptions::default()).unwrap();
}

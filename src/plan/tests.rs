//! Unit tests of the planner.
use super::*;
use crate::model::{Convention, Coordinates, Segment};

/// The paper's method (eq 56) with the other defaults.
fn paper_options() -> PlanOptions {
    PlanOptions {
        method: PlanMethod::Paper,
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

#[test]
fn validation_errors() {
    let r = robot(3);
    let q0 = [2.0, 0.5, 1.0, -1.0, 1.5, 0.2];
    let path = line(&r, &q0, [0.0, 0.0, 0.05], 11);
    let o = paper_options();
    let arg = |e: Error| match e {
        Error::Shape { arg, .. } | Error::Domain { arg, .. } | Error::NonFinite { arg, .. } => arg,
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
                let sigma = seg.length * k as f64 / 100.0;
                let point = |qx: &[f64], f: &[crate::robot::Pose]| {
                    let arc = r.arc(qx, coords, i, seg.length);
                    let la = LocalArc::new(arc.kx, arc.ky, seg.length);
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
    assert_eq!(o.method, PlanMethod::Qp);
    assert_eq!(o.coords, Coordinates::Curvature);
    assert!(!o.hold_orientation);
    let got = [
        o.gain,
        o.damping,
        o.margin,
        o.influence,
        o.repulsion_speed,
        o.alpha_max,
        o.tracking_tolerance,
        o.orientation_tolerance,
        o.max_curvature_rate,
        o.dampers.approach_speed,
        o.dampers.influence,
        o.dampers.safety,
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
        crate::whole_arm::APPROACH_SPEED,
        crate::whole_arm::DAMPER_INFLUENCE,
        crate::whole_arm::DAMPER_SAFETY,
    ];
    assert_eq!(got, want);
}

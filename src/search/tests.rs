use super::certify::Certifier;
use super::*;
use crate::math::SplitMix64;
use crate::model::{Coordinates, Reference, Segment};
use nalgebra::Vector3;

fn robot(m: usize, max_bend: f64) -> Robot {
    let segs = (0..m)
        .map(|_| {
            Segment::new(0.1, 0.004, None, None, Some(0.005), None)
                .unwrap()
                .with_max_bend(max_bend)
                .unwrap()
        })
        .collect();
    Robot::new(segs, Convention::TorsionFree).unwrap()
}

/// Backbone points at `k` arc lengths per segment, base frame.
fn points(r: &Robot, q: &[f64], k: usize) -> Vec<(usize, Vector3<f64>)> {
    let frames = r.frames(q, Coordinates::Curvature).unwrap();
    let mut out = Vec::new();
    for (i, seg) in r.segments().iter().enumerate() {
        for s in 0..=k {
            let sigma = seg.length() * s as f64 / k as f64;
            let la = crate::obstacles::LocalArc::new(q[2 * i], q[2 * i + 1], seg.length());
            out.push((i, frames[i].p + frames[i].r * la.point(sigma).0));
        }
    }
    out
}

#[test]
fn displacement_bound_holds_on_random_edges() {
    // every backbone point moves by at most λ·D_i along the edge (the certificate's bound)
    let r = robot(4, 3.0);
    let cert = Certifier::new(&r);
    let lim = r.curvature_limits();
    let mut rng = SplitMix64::new(7);
    let (mut qa, mut qb) = (vec![0.0; 8], vec![0.0; 8]);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qa);
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qb);
        let mut d = vec![0.0; 4];
        cert.bounds(&qa, &qb, &mut d);
        let pa = points(&r, &qa, 8);
        for lam in [0.1, 0.37, 0.5, 0.8, 1.0] {
            let mut q = vec![0.0; 8];
            certify::lerp(&qa, &qb, lam, &mut q);
            for ((i, x), (_, y)) in points(&r, &q, 8).iter().zip(&pa) {
                let ratio = (x - y).norm() / (lam * d[*i]);
                assert!(ratio <= 1.0 + 1e-12, "ratio {ratio}");
                worst = worst.max(ratio);
            }
        }
    }
    // and it is not vacuous
    assert!(worst > 0.3, "worst ratio {worst}");
}

#[test]
fn plans_around_a_sphere_and_is_reproducible() {
    let r = robot(3, 2.0);
    let q0 = vec![10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let goal_q = vec![-10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let obstacles = [Obstacle::sphere([0.0, 0.0, 0.33], 0.02).unwrap()];
    let mut opt = PlanToOptions::new(&r);
    opt.seed = 3;
    opt.time_limit = 2.0;
    let goal = Goal::Config(goal_q.clone());
    let p = plan_to(&r, &q0, &goal, &obstacles, &opt).unwrap();
    assert!(p.success, "{}", p.reason);
    assert_eq!(&p.q[..6], &q0[..]);
    assert_eq!(&p.q[p.q.len() - 6..], &goal_q[..]);
    assert!(p.clearance.iter().all(|&c| c > 0.0));
    assert!(p.max_sample_step <= opt.max_sample_step + 1e-12);
    let again = plan_to(&r, &q0, &goal, &obstacles, &opt).unwrap();
    assert_eq!(p.q, again.q);
    assert_eq!(p.waypoints, again.waypoints);
}

#[test]
fn infeasible_requests_say_why() {
    let r = robot(3, 2.0);
    let q0 = vec![5.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let opt = PlanToOptions::new(&r);
    let far = Goal::Position(Vector3::new(0.0, 0.0, 0.5));
    let p = plan_to(&r, &q0, &far, &[], &opt).unwrap();
    assert!(!p.success);
    assert!(p.reason.starts_with("goal unreachable"), "{}", p.reason);
    let obs = [Obstacle::sphere([-0.08, 0.0, 0.2], 0.02).unwrap()];
    let inside = Goal::Position(Vector3::new(-0.08, 0.0, 0.2));
    let p = plan_to(&r, &q0, &inside, &obs, &opt).unwrap();
    assert!(
        p.reason.starts_with("goal inside an obstacle"),
        "{}",
        p.reason
    );
    let on_arm = [Obstacle::sphere([0.0, 0.0, 0.05], 0.03).unwrap()];
    let p = plan_to(&r, &q0, &far, &on_arm, &opt).unwrap();
    assert!(p.reason.starts_with("start in collision"), "{}", p.reason);
    let bent = vec![50.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let p = plan_to(&r, &bent, &far, &[], &opt).unwrap();
    assert!(
        p.reason.starts_with("start beyond the limits"),
        "{}",
        p.reason
    );
}

#[test]
fn certified_edges_keep_clearance_at_dense_samples() {
    // every edge the certificate accepts keeps a positive exact clearance at 400 points of
    // it; and some edges through the obstacles are rejected
    let r = robot(3, 2.5);
    let obstacles = [
        Obstacle::sphere([0.05, 0.02, 0.22], 0.03).unwrap(),
        Obstacle::capsule([-0.1, -0.05, 0.15], [-0.02, -0.1, 0.2], 0.015).unwrap(),
    ];
    let mut checker = state::Checker::new(&r, &obstacles, 1e-3);
    let mut cert = Certifier::new(&r);
    let lim = r.curvature_limits();
    let mut rng = SplitMix64::new(11);
    let (mut qa, mut qb, mut q) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let mut c = vec![0.0; 3];
    let (mut accepted, mut rejected) = (0, 0);
    for _ in 0..300 {
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qa);
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qb);
        if !checker.valid(&qa, &mut c) || !checker.valid(&qb, &mut c) {
            continue;
        }
        if !cert.certify_ends(&mut checker, &qa, &qb) {
            rejected += 1;
            continue;
        }
        accepted += 1;
        for k in 0..=400 {
            certify::lerp(&qa, &qb, k as f64 / 400.0, &mut q);
            assert!(checker.clearances(&q, &mut c) > 0.0);
        }
    }
    assert!(
        accepted > 20 && rejected > 20,
        "{accepted} accepted, {rejected} rejected"
    );
}

fn disk_robot() -> Robot {
    let segs = (0..2)
        .map(|_| {
            Segment::new(0.1, 0.005, None, Some(3), Some(0.006), None)
                .unwrap()
                .with_stroke(-0.004, 0.004)
                .unwrap()
        })
        .collect();
    Robot::new(segs, Convention::TorsionFree).unwrap()
}

#[test]
fn stroke_parts_are_the_tendon_length_changes() {
    // A + N of the stroke certificate is the base-referenced change of the disk law
    let r = disk_robot();
    let s = super::stroke::StrokeCertifier::new(&r).unwrap();
    let lim = r.curvature_limits();
    let mut rng = SplitMix64::new(11);
    let (mut q, mut len, mut straight) = (vec![0.0; 4], vec![0.0; 6], vec![0.0; 6]);
    r.tendon_lengths_into(
        &[0.0; 4],
        Coordinates::Curvature,
        Reference::Base,
        &mut straight,
    )
    .unwrap();
    for _ in 0..100 {
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut q);
        r.tendon_lengths_into(&q, Coordinates::Curvature, Reference::Base, &mut len)
            .unwrap();
        for (j, (a, n)) in s.parts(&q).into_iter().enumerate() {
            assert!((a + n - (len[j] - straight[j])).abs() < 1e-15, "tendon {j}");
        }
        let inside = (0..6).all(|j| (len[j] - straight[j]).abs() <= 0.004);
        assert_eq!(s.within(&q), inside);
    }
}

#[test]
fn stroke_lipschitz_bound_holds_on_random_edges() {
    // |N(λ1) − N(λ2)| ≤ L |λ1 − λ2| for the disk law's remainder N, and the bound is not vacuous
    let r = disk_robot();
    let s = super::stroke::StrokeCertifier::new(&r).unwrap();
    let lim = r.curvature_limits();
    let mut rng = SplitMix64::new(5);
    let (mut qa, mut qb, mut q) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qa);
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qb);
        let lip = s.lipschitz(&qa, &qb);
        let n: Vec<Vec<f64>> = (0..=64)
            .map(|k| {
                certify::lerp(&qa, &qb, k as f64 / 64.0, &mut q);
                s.parts(&q).into_iter().map(|p| p.1).collect()
            })
            .collect();
        for w in n.windows(2) {
            for j in 0..6 {
                let slope = (w[1][j] - w[0][j]).abs() * 64.0;
                assert!(
                    slope <= lip[j] * (1.0 + 1e-9) + 1e-15,
                    "{slope} > {}",
                    lip[j]
                );
                if lip[j] > 0.0 {
                    worst = worst.max(slope / lip[j]);
                }
            }
        }
    }
    assert!(worst > 0.2, "worst ratio {worst}");
}

#[test]
fn certified_edges_keep_the_stroke_ranges_at_dense_samples() {
    let r = disk_robot();
    let mut checker = Checker::new(&r, &[], 1e-3);
    let mut cert = Certifier::new(&r);
    let lim: Vec<f64> = r.curvature_limits().iter().map(|l| l.min(10.0)).collect();
    let mut rng = SplitMix64::new(9);
    let (mut qa, mut qb, mut q) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
    let stroke = super::stroke::StrokeCertifier::new(&r).unwrap();
    let (mut accepted, mut closest) = (0, f64::INFINITY);
    while accepted < 100 {
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qa);
        r.random_curvature_config(&lim, 1.0, &mut rng, &mut qb);
        if !checker.within_limits(&qa) || !checker.within_limits(&qb) {
            continue;
        }
        if cert.certify_ends(&mut checker, &qa, &qb) {
            accepted += 1;
            for k in 0..=400 {
                certify::lerp(&qa, &qb, k as f64 / 400.0, &mut q);
                assert!(checker.within_limits(&q), "λ = {}", k as f64 / 400.0);
                for (a, n) in stroke.parts(&q) {
                    closest = closest.min(0.004 - (a + n).abs());
                }
            }
        }
    }
    // not vacuous: accepted edges come close to a stroke limit
    assert!(closest < 3e-4, "closest {closest}");
}

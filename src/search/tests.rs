use super::certify::Certifier;
use super::*;
use crate::math::SplitMix64;
use crate::model::{Coordinates, Segment};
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

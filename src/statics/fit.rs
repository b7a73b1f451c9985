//! Per-segment constant-curvature fit of an equilibrium: the (κ, φ) whose discrete chain
//! (`Robot::disk_frames`, ERRATA E7) puts the segment's disks closest to the solved ones.

use super::chain::log;
use crate::model::{Arc, Coordinates};
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// Disk origins of one segment's discrete constant-curvature chain (curvature vector k,
/// pitch ds), in its base disk's frame.
fn chain_points(k: &Vector2<f64>, ds: f64, n: usize) -> Vec<Vector3<f64>> {
    let rot = Arc::from_pair(k.x, k.y, Coordinates::Curvature, ds).rotation_tf();
    let half = Vector3::new(0.0, 0.0, 0.5 * ds);
    let step = Pose {
        r: Matrix3::identity(),
        p: half,
    }
    .compose(&Pose {
        r: rot,
        p: Vector3::zeros(),
    })
    .compose(&Pose {
        r: Matrix3::identity(),
        p: half,
    });
    let mut t = Pose::identity();
    (0..n)
        .map(|_| {
            t = t.compose(&step);
            t.p
        })
        .collect()
}

fn misfit(k: &Vector2<f64>, ds: f64, pts: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    chain_points(k, ds, pts.len())
        .iter()
        .zip(pts)
        .map(|(a, b)| a - b)
        .collect()
}

/// Least-squares fit (Gauss–Newton on the curvature vector, started from the end disk's
/// bend) of every segment; returns physical [κ, φ] per segment and each fit's largest disk
/// distance (m).
pub fn fit_segments(robot: &Robot, disks: &[usize], frames: &[Pose]) -> (Vec<f64>, Vec<f64>) {
    let m = robot.n_segments();
    let mut q = vec![0.0; 2 * m];
    let mut resid = vec![0.0; m];
    let mut start = 0;
    for (i, seg) in robot.segments().iter().enumerate() {
        let n = disks[i];
        let ds = seg.length / n as f64;
        let base = frames[start];
        let pts: Vec<Vector3<f64>> = frames[start + 1..=start + n]
            .iter()
            .map(|f| base.r.transpose() * (f.p - base.p))
            .collect();
        let rel =
            nalgebra::UnitQuaternion::from_matrix(&(base.r.transpose() * frames[start + n].r));
        let th = log(&rel);
        // the bend δ = κℓ about (−sin φ, cos φ, 0): κ cos φ = θy/ℓ, κ sin φ = −θx/ℓ
        let mut k = Vector2::new(th.y, -th.x) / seg.length;
        for _ in 0..10 {
            let e = misfit(&k, ds, &pts);
            let h = 1e-7 / seg.length;
            let mut jtj = Matrix2::zeros();
            let mut jte = Vector2::zeros();
            let cols: Vec<Vec<Vector3<f64>>> = (0..2)
                .map(|c| {
                    let mut kp = k;
                    let mut km = k;
                    kp[c] += h;
                    km[c] -= h;
                    let (ep, em) = (misfit(&kp, ds, &pts), misfit(&km, ds, &pts));
                    ep.iter()
                        .zip(&em)
                        .map(|(a, b)| (a - b) / (2.0 * h))
                        .collect()
                })
                .collect();
            for p in 0..n {
                for a in 0..2 {
                    jte[a] += cols[a][p].dot(&e[p]);
                    for b in 0..2 {
                        jtj[(a, b)] += cols[a][p].dot(&cols[b][p]);
                    }
                }
            }
            let Some(dk) = jtj.lu().solve(&(-jte)) else {
                break;
            };
            k += dk;
            // converged to rounding (zero-residual fits converge quadratically, loaded ones
            // linearly at the rate of their small residual)
            if dk.norm() * seg.length <= 1e-13 * (1.0 + k.norm() * seg.length) {
                break;
            }
        }
        let e = misfit(&k, ds, &pts);
        resid[i] = e.iter().map(|v| v.norm()).fold(0.0, f64::max);
        q[2 * i] = k.norm();
        q[2 * i + 1] = if k.norm() > 0.0 { k.y.atan2(k.x) } else { 0.0 };
        start += n;
    }
    (q, resid)
}

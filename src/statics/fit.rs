//! Per-segment constant-curvature fit of an equilibrium: the (κ, φ) whose discrete chain
//! (`Robot::disk_frames`, ERRATA E7) puts the segment's disks closest to the solved ones.

use super::chain::log;
use crate::model::{Arc, Coordinates};
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix2, Rotation3, UnitQuaternion, Vector2, Vector3};

/// Misfit of one segment's discrete constant-curvature chain (curvature vector k, pitch ds)
/// to the disk origins `pts` (its base disk's frame), written into `out`: out_i = p_i(k) − pts_i.
fn misfit(k: &Vector2<f64>, ds: f64, pts: &[Vector3<f64>], out: &mut Vec<Vector3<f64>>) {
    let rot = Arc::from_pair(k.x, k.y, Coordinates::Curvature, ds).rotation_tf();
    let half = Vector3::new(0.0, 0.0, 0.5 * ds);
    // one disk step: Trans(ds/2)·Rot·Trans(ds/2)
    let step = Pose {
        r: rot,
        p: half + rot * half,
    };
    let mut t = Pose::identity();
    out.clear();
    out.extend(pts.iter().map(|b| {
        t = t.compose(&step);
        t.p - b
    }));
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
        // a product of rotation matrices: orthonormal to rounding, so the direct conversion
        let rel = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            base.r.transpose() * frames[start + n].r,
        ));
        let th = log(&rel);
        // the bend δ = κℓ about (−sin φ, cos φ, 0): κ cos φ = θy/ℓ, κ sin φ = −θx/ℓ
        let mut k = Vector2::new(th.y, -th.x) / seg.length;
        let (mut e, mut ep, mut em) = (Vec::new(), Vec::new(), Vec::new());
        let mut cols = [Vec::new(), Vec::new()];
        let mut last_step = f64::INFINITY;
        for _ in 0..10 {
            misfit(&k, ds, &pts, &mut e);
            let h = 1e-7 / seg.length;
            for (c, col) in cols.iter_mut().enumerate() {
                let mut kp = k;
                let mut km = k;
                kp[c] += h;
                km[c] -= h;
                misfit(&kp, ds, &pts, &mut ep);
                misfit(&km, ds, &pts, &mut em);
                col.clear();
                col.extend(ep.iter().zip(&em).map(|(a, b)| (a - b) / (2.0 * h)));
            }
            let mut jtj = Matrix2::zeros();
            let mut jte = Vector2::zeros();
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
            // linearly at the rate of their small residual), or at the floor the rounding of
            // the difference quotients sets (~1e-11: the step no longer shrinks)
            let step = dk.norm() * seg.length;
            if step <= 1e-13 * (1.0 + k.norm() * seg.length) || step >= last_step {
                break;
            }
            last_step = step;
        }
        misfit(&k, ds, &pts, &mut e);
        resid[i] = e.iter().map(|v| v.norm()).fold(0.0, f64::max);
        q[2 * i] = k.norm();
        q[2 * i + 1] = if k.norm() > 0.0 { k.y.atan2(k.x) } else { 0.0 };
        start += n;
    }
    (q, resid)
}

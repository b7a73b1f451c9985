//! Per-segment constant-curvature fit of an equilibrium: the (κ, φ) whose discrete chain
//! (`Robot::disk_frames`, ERRATA E7) puts the segment's disks closest to the solved ones.

use super::chain::log;
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix2, Rotation3, UnitQuaternion, Vector2, Vector3};

/// Misfit of one segment's discrete constant-curvature chain (curvature vector k, pitch ds)
/// to the disk origins `pts` (its base disk's frame), written into `out`: out_i = p_i(k) − pts_i.
///
/// The chain Trans(ds/2)·Rot(α)·Trans(ds/2) (α = κ·ds, ERRATA E7) is a regular polygon whose
/// disk origins touch its incircle, of radius ρ = (ds/2)/tan(α/2): disk i sits at
/// ρ(1 − cos iα) along the bending direction and ρ·sin iα along z. With β = α/2 and
/// σ_i = sin(iβ)/sin β, c_i = cos(iβ) (advanced by the rotation through β: rounding grows
/// linearly in i, not quadratically as in the three-term recurrence) that is
/// (U_i·k, w_i), U_i = ds·cos β·σ_i²·sin β/κ and w_i = ds·cos β·σ_i·c_i, smooth through κ = 0.
fn misfit(k: &Vector2<f64>, ds: f64, pts: &[Vector3<f64>], out: &mut Vec<Vector3<f64>>) {
    let kappa = k.norm();
    let beta = 0.5 * kappa * ds;
    let (sb, cb) = crate::simd::sincos_f64(beta);
    // sin β / κ = (ds/2)·sinc β; below |β| = 1e-8 sinc β is 1 in f64
    let sb_over_k = 0.5 * ds * if beta < 1e-8 { 1.0 } else { sb / beta };
    let (u_scale, w_scale) = (ds * cb * sb_over_k, ds * cb);
    let sb2 = sb * sb;
    let (mut sig, mut c) = (1.0, cb);
    out.clear();
    out.extend(pts.iter().map(|b| {
        let u = u_scale * sig * sig;
        let p = Vector3::new(u * k.x, u * k.y, w_scale * sig * c);
        (sig, c) = (sig * cb + c, c * cb - sig * sb2);
        p - b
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

#[cfg(test)]
mod tests {
    use super::misfit;
    use crate::model::{Arc, Coordinates};
    use crate::robot::Pose;
    use nalgebra::{Vector2, Vector3};

    /// The closed form equals the composition of the disk steps Trans(ds/2)·Rot·Trans(ds/2).
    #[test]
    fn closed_form_misfit_is_the_composed_chain() {
        let zero = vec![Vector3::zeros(); 40];
        let mut out = Vec::new();
        for (kx, ky) in [(0.0, 0.0), (1e-9, -2e-9), (3.0, 0.0), (-2.0, 5.0), (20.0, -11.0), (0.0, 31.0)] {
            let ds = 0.01;
            let k = Vector2::new(kx, ky);
            misfit(&k, ds, &zero, &mut out);
            let rot = Arc::from_pair(kx, ky, Coordinates::Curvature, ds).rotation_tf();
            let half = Vector3::new(0.0, 0.0, 0.5 * ds);
            let step = Pose { r: rot, p: half + rot * half };
            let mut t = Pose::identity();
            for p in &out {
                t = t.compose(&step);
                assert!((p - t.p).norm() <= 1e-14, "k = {k:?}: {p:?} vs {:?}", t.p);
            }
        }
    }
}

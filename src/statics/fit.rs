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

/// [`misfit`] and its derivatives: `out` as there, `cols[c]` = ∂out/∂k_c (forward-mode through
/// the same recurrences, in κ = |k|; with u = U·κ the derivative terms vanish at κ = 0).
fn misfit_jacobian(
    k: &Vector2<f64>,
    ds: f64,
    pts: &[Vector3<f64>],
    out: &mut Vec<Vector3<f64>>,
    cols: &mut [Vec<Vector3<f64>>; 2],
) {
    let kappa = k.norm();
    let (beta, db) = (0.5 * kappa * ds, 0.5 * ds);
    let (sb, cb) = crate::simd::sincos_f64(beta);
    let (dsb, dcb) = (cb * db, -sb * db);
    // sinc β and its derivative (cos β − sinc β)/β, by series below |β| = 1e-4
    let (sinc, dsinc) = if beta < 1e-4 {
        (1.0 - beta * beta / 6.0, -beta / 3.0)
    } else {
        (sb / beta, (cb - sb / beta) / beta)
    };
    let (sbk, dsbk) = (0.5 * ds * sinc, 0.5 * ds * dsinc * db);
    let (us, dus) = (ds * cb * sbk, ds * (dcb * sbk + cb * dsbk));
    let (ws, dws) = (ds * cb, ds * dcb);
    let (sb2, dsb2) = (sb * sb, 2.0 * sb * dsb);
    let (mut sig, mut dsig) = (1.0, 0.0);
    let (mut c, mut dc) = (cb, dcb);
    let dir = if kappa > 0.0 {
        k / kappa
    } else {
        Vector2::zeros()
    };
    out.clear();
    cols.iter_mut().for_each(Vec::clear);
    for b in pts {
        let u = us * sig * sig;
        let du = dus * sig * sig + 2.0 * us * sig * dsig;
        let dw = dws * sig * c + ws * (dsig * c + sig * dc);
        out.push(Vector3::new(u * k.x, u * k.y, ws * sig * c) - b);
        // ∂/∂k_x and ∂/∂k_y: u·e_c plus the κ-derivatives times ∂κ/∂k_c = k_c/κ
        cols[0].push(Vector3::new(
            u + k.x * du * dir.x,
            k.y * du * dir.x,
            dw * dir.x,
        ));
        cols[1].push(Vector3::new(
            k.x * du * dir.y,
            u + k.y * du * dir.y,
            dw * dir.y,
        ));
        let (s0, ds0, c0, dc0) = (sig, dsig, c, dc);
        sig = s0 * cb + c0;
        dsig = ds0 * cb + s0 * dcb + dc0;
        c = c0 * cb - s0 * sb2;
        dc = dc0 * cb + c0 * dcb - ds0 * sb2 - s0 * dsb2;
    }
}

/// Least-squares fit (Gauss–Newton on the curvature vector with the analytic Jacobian of
/// [`misfit_jacobian`], started from the end disk's bend) of every segment; returns physical [κ, φ] per segment and each fit's largest disk
/// distance (m).
pub fn fit_segments(robot: &Robot, disks: &[usize], frames: &[Pose]) -> (Vec<f64>, Vec<f64>) {
    let m = robot.n_segments();
    let mut q = vec![0.0; 2 * m];
    let mut resid = vec![0.0; m];
    let mut start = 0;
    for (i, seg) in robot.segments().iter().enumerate() {
        let n = disks[i];
        let ds = seg.length() / n as f64;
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
        let mut k = Vector2::new(th.y, -th.x) / seg.length();
        let mut e = Vec::with_capacity(n);
        let mut cols = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut last_step = f64::INFINITY;
        for _ in 0..10 {
            misfit_jacobian(&k, ds, &pts, &mut e, &mut cols);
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
            // linearly at the rate of their small residual), or at the rounding floor (the
            // step no longer shrinks)
            let step = dk.norm() * seg.length();
            if step <= 1e-13 * (1.0 + k.norm() * seg.length()) || step >= last_step {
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
    use super::{misfit, misfit_jacobian};
    use crate::model::{Arc, Coordinates};
    use crate::robot::Pose;
    use nalgebra::{Vector2, Vector3};

    /// The closed form equals the composition of the disk steps Trans(ds/2)·Rot·Trans(ds/2).
    #[test]
    fn closed_form_misfit_is_the_composed_chain() {
        let zero = vec![Vector3::zeros(); 40];
        let mut out = Vec::new();
        for (kx, ky) in [
            (0.0, 0.0),
            (1e-9, -2e-9),
            (3.0, 0.0),
            (-2.0, 5.0),
            (20.0, -11.0),
            (0.0, 31.0),
        ] {
            let ds = 0.01;
            let k = Vector2::new(kx, ky);
            misfit(&k, ds, &zero, &mut out);
            let rot = Arc::from_pair(kx, ky, Coordinates::Curvature, ds).rotation_tf();
            let half = Vector3::new(0.0, 0.0, 0.5 * ds);
            let step = Pose {
                r: rot,
                p: half + rot * half,
            };
            let mut t = Pose::identity();
            for p in &out {
                t = t.compose(&step);
                assert!((p - t.p).norm() <= 1e-14, "k = {k:?}: {p:?} vs {:?}", t.p);
            }
        }
    }

    /// The analytic columns equal central differences of the closed form (and the values agree).
    #[test]
    fn misfit_jacobian_is_the_difference_quotient() {
        let pts: Vec<Vector3<f64>> = (0..25)
            .map(|i| Vector3::new(0.001 * i as f64, -0.0005, 0.004 * i as f64))
            .collect();
        let (mut e, mut ep, mut em) = (Vec::new(), Vec::new(), Vec::new());
        let mut j = [Vec::new(), Vec::new()];
        for (kx, ky) in [
            (0.0, 0.0),
            (1e-6, 2e-6),
            (0.02, -0.01),
            (3.0, 1.0),
            (-12.0, 25.0),
        ] {
            let ds = 0.008;
            let k = Vector2::new(kx, ky);
            misfit_jacobian(&k, ds, &pts, &mut e, &mut j);
            misfit(&k, ds, &pts, &mut ep);
            for (a, b) in e.iter().zip(&ep) {
                assert!((a - b).norm() <= 1e-16, "values at {k:?}");
            }
            let h = 1e-5;
            for c in 0..2 {
                let (mut kp, mut km) = (k, k);
                kp[c] += h;
                km[c] -= h;
                misfit(&kp, ds, &pts, &mut ep);
                misfit(&km, ds, &pts, &mut em);
                for (i, col) in j[c].iter().enumerate() {
                    let fd = (ep[i] - em[i]) / (2.0 * h);
                    let scale = 1e-8 * (1.0 + fd.norm());
                    assert!(
                        (col - fd).norm() <= scale,
                        "k = {k:?}, col {c}, disk {i}: {col} vs {fd}"
                    );
                }
            }
        }
    }
}

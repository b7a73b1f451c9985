//! Obstacles and their clearance from the robot's backbone **arcs** (not sampled points).
//!
//! Each segment's backbone is a circular arc (a straight line at κ = 0). The clearance of a
//! segment from an obstacle is min over the arc of the obstacle's signed distance, minus the
//! segment's outer radius (`Segment::radius`, 0 when `None`). Negative clearance is
//! penetration. The result carries the arc length of the closest point, the point itself and
//! the outward normal (unit, from the obstacle toward the backbone: the gradient of the signed
//! distance there).
//!
//! * Sphere: closed form. The squared distance from a point to the circle carrying the arc is
//!   A − B·cos(ψ − ψ0) in the arc angle ψ, so the minimiser on the arc is ψ0 when it lies on
//!   the arc and the nearer end otherwise. ψ0/κ is evaluated without cancellation (atanc), so
//!   κ = 0 is the straight-line limit.
//! * Capsule and oriented box: exact iterative. The signed distance along the arc is sampled
//!   at a spacing of ≤ 0.3 rad of bend (and ≥ 4 intervals); every discrete local minimum is
//!   refined by a safeguarded root search (Illinois regula falsi, bisection fallback) on the
//!   derivative ∇sd·tangent, to ~1e-12 of the segment length. The signed distance is
//!   1-Lipschitz and C¹ except at kinks (box edges and faces seen from inside), where the
//!   sign-change search converges to the kink, which is then the minimiser.

use crate::error::{check_finite, Error, Result};
use crate::model::Coordinates;
use crate::robot::{Pose, Robot};
use crate::special::atanc;

pub use crate::clearance::{clearances, clearances_batch, min_clearance};
use nalgebra::{Matrix3, Vector3};

/// An obstacle. Build with [`Obstacle::sphere`], [`Obstacle::capsule`] or
/// [`Obstacle::oriented_box`], which validate their arguments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacle {
    Sphere {
        center: Vector3<f64>,
        radius: f64,
    },
    /// All points within `radius` of the segment a–b.
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// The box {center + rotation·x : |x_i| ≤ half_extents_i}.
    Box {
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        rotation: Matrix3<f64>,
    },
}

/// Closest approach of one segment's backbone to one obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Signed distance minus the segment's outer radius (m); < 0 is a collision.
    pub clearance: f64,
    /// Segment index (0-based).
    pub segment: usize,
    /// Arc length of the closest point within the segment (m).
    pub sigma: f64,
    /// Arc length of the closest point from the robot's base (m).
    pub s: f64,
    /// The closest backbone point (base frame, m).
    pub point: Vector3<f64>,
    /// Unit outward normal of the obstacle toward the backbone point.
    pub normal: Vector3<f64>,
}

fn nonneg(arg: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(Error::Domain {
            arg,
            reason: format!("must be finite and ≥ 0 (m), got {x}"),
        })
    }
}

impl Obstacle {
    pub fn sphere(center: [f64; 3], radius: f64) -> Result<Self> {
        check_finite("center", &center)?;
        nonneg("radius", radius)?;
        Ok(Self::Sphere {
            center: center.into(),
            radius,
        })
    }

    pub fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Result<Self> {
        check_finite("a", &a)?;
        check_finite("b", &b)?;
        nonneg("radius", radius)?;
        Ok(Self::Capsule {
            a: a.into(),
            b: b.into(),
            radius,
        })
    }

    /// `rotation` is row-major, box axes to base frame; it must be a rotation (tolerance 1e-9).
    pub fn oriented_box(
        center: [f64; 3],
        half_extents: [f64; 3],
        rotation: [[f64; 3]; 3],
    ) -> Result<Self> {
        check_finite("center", &center)?;
        check_finite("rotation", rotation.as_flattened())?;
        for &h in &half_extents {
            nonneg("half_extents", h)?;
        }
        let r = Matrix3::from_fn(|i, j| rotation[i][j]);
        let err = (r.transpose() * r - Matrix3::identity()).abs().max();
        if err > 1e-9 || r.determinant() < 0.0 {
            return Err(Error::Domain {
                arg: "rotation",
                reason: format!(
                    "must be a rotation matrix (orthonormal, det +1); |RᵀR − I| = {err:.2e}"
                ),
            });
        }
        Ok(Self::Box {
            center: center.into(),
            half_extents: half_extents.into(),
            rotation: r,
        })
    }

    /// Signed distance of a point (m, < 0 inside) and the unit gradient there.
    pub fn signed_distance(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match *self {
            Obstacle::Sphere { center, radius } => {
                let d = x - center;
                let n = d.norm();
                (n - radius, unit_or_x(d, n))
            }
            Obstacle::Capsule { a, b, radius } => {
                let e = b - a;
                let e2 = e.norm_squared();
                let u = if e2 > 0.0 {
                    ((x - a).dot(&e) / e2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = x - (a + e * u);
                let n = d.norm();
                let g = if n > 0.0 {
                    d / n
                } else {
                    any_perpendicular(&e)
                };
                (n - radius, g)
            }
            Obstacle::Box {
                center,
                half_extents,
                rotation,
            } => {
                let xb = rotation.tr_mul(&(x - center));
                let q = xb.abs() - half_extents;
                if q.iter().any(|&v| v > 0.0) {
                    let e = Vector3::from_fn(|i, _| q[i].max(0.0) * xb[i].signum());
                    let n = e.norm();
                    (n, rotation * (e / n))
                } else {
                    let i = q.imax();
                    let mut e = Vector3::zeros();
                    e[i] = if xb[i] >= 0.0 { 1.0 } else { -1.0 };
                    (q[i], rotation * e)
                }
            }
        }
    }

    /// A lower bound of the signed distance over a ball (center, radius).
    #[inline]
    pub(crate) fn ball_lower_bound(&self, center: &Vector3<f64>, radius: f64) -> f64 {
        self.signed_distance(center).0 - radius
    }

    /// Closest approach of one arc: the arc starts at `base` (its frame, z tangent), has
    /// curvature vector (κx, κy) in that frame and length `length`; `outer_radius` is
    /// subtracted. `segment` and `s0` (arc length at the arc's start) are copied to the result.
    #[allow(clippy::too_many_arguments)]
    pub fn closest_on_arc(
        &self,
        base: &Pose,
        kx: f64,
        ky: f64,
        length: f64,
        outer_radius: f64,
        segment: usize,
        s0: f64,
    ) -> Closest {
        let arc = LocalArc::new(kx, ky, length);
        let (sigma, sd, point, normal) = match *self {
            Obstacle::Sphere { center, radius } => {
                let cl = base.r.tr_mul(&(center - base.p));
                let sigma = arc.closest_to_point(&cl);
                let point = base.p + base.r * arc.point(sigma).0;
                let d = point - center;
                let n = d.norm();
                (sigma, n - radius, point, unit_or_x(d, n))
            }
            _ => self.iterative(base, &arc),
        };
        Closest {
            clearance: sd - outer_radius,
            segment,
            sigma,
            s: s0 + sigma,
            point,
            normal,
        }
    }

    fn iterative(&self, base: &Pose, arc: &LocalArc) -> (f64, f64, Vector3<f64>, Vector3<f64>) {
        const MAX_SAMPLES: usize = 64;
        let len = arc.len;
        let bend = arc.k * len;
        let n = ((bend / 0.3).ceil() as usize).clamp(4, MAX_SAMPLES - 1);
        let h = len / n as f64;
        let eval = |sigma: f64| -> (f64, f64, Vector3<f64>, Vector3<f64>) {
            let (p, t) = arc.point(sigma);
            let x = base.p + base.r * p;
            let (sd, g) = self.signed_distance(&x);
            (sd, g.dot(&(base.r * t)), x, g)
        };
        let mut vals = [0.0f64; MAX_SAMPLES];
        for (j, v) in vals.iter_mut().enumerate().take(n + 1) {
            *v = eval(j as f64 * h).0;
        }
        let mut best = (f64::INFINITY, 0.0, Vector3::zeros(), Vector3::zeros());
        for j in 0..=n {
            let left = if j > 0 { vals[j - 1] } else { f64::INFINITY };
            let right = if j < n { vals[j + 1] } else { f64::INFINITY };
            if !(vals[j] <= left && vals[j] <= right) {
                continue;
            }
            let sj = j as f64 * h;
            let (fj, dj, xj, gj) = eval(sj);
            // bracket with a sign change of the derivative, if any
            let (lo, hi) = if dj > 0.0 && j > 0 {
                (sj - h, sj)
            } else if dj < 0.0 && j < n {
                (sj, sj + h)
            } else {
                if fj < best.0 {
                    best = (fj, sj, xj, gj);
                }
                continue;
            };
            let (sigma, f, x, g) = refine(&eval, lo, hi, 1e-12 * len.max(1e-300));
            let cand = if f <= fj {
                (f, sigma, x, g)
            } else {
                (fj, sj, xj, gj)
            };
            if cand.0 < best.0 {
                best = cand;
            }
        }
        (best.1, best.0, best.2, best.3)
    }

    /// Closest approach of segment `i` of the robot at q.
    pub fn closest_to_segment(
        &self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        i: usize,
    ) -> Result<Closest> {
        robot.check_q(q)?;
        if i >= robot.n_segments() {
            return Err(Error::Domain {
                arg: "segment",
                reason: format!("must be in 0..{}, got {i}", robot.n_segments()),
            });
        }
        let frames = robot.frames(q, coords)?;
        let seg = &robot.segments()[i];
        let arc = robot.arc(q, coords, i, seg.length());
        Ok(self.closest_on_arc(
            &frames[i],
            arc.kx,
            arc.ky,
            seg.length(),
            seg.radius().unwrap_or(0.0),
            i,
            robot.arc_start(i),
        ))
    }
}

/// Safeguarded root search of the derivative on [lo, hi] with d(lo) ≤ 0 ≤ d(hi) expected.
fn refine<F>(eval: &F, mut lo: f64, mut hi: f64, tol: f64) -> (f64, f64, Vector3<f64>, Vector3<f64>)
where
    F: Fn(f64) -> (f64, f64, Vector3<f64>, Vector3<f64>),
{
    let (mut flo, mut dlo, xlo, glo) = eval(lo);
    let (mut fhi, mut dhi, xhi, ghi) = eval(hi);
    let mut best = if flo <= fhi {
        (lo, flo, xlo, glo)
    } else {
        (hi, fhi, xhi, ghi)
    };
    if !(dlo <= 0.0 && dhi >= 0.0) {
        return best;
    }
    let mut side = 0i8;
    for it in 0..60 {
        if hi - lo <= tol {
            break;
        }
        // Illinois regula falsi, bisection every 4th step or when the secant misbehaves
        let mut m = if it % 4 == 3 || dhi - dlo <= 0.0 {
            0.5 * (lo + hi)
        } else {
            lo - dlo * (hi - lo) / (dhi - dlo)
        };
        if !(m > lo && m < hi) {
            m = 0.5 * (lo + hi);
        }
        let (fm, dm, xm, gm) = eval(m);
        if fm < best.1 {
            best = (m, fm, xm, gm);
        }
        if dm == 0.0 {
            break;
        }
        if dm < 0.0 {
            lo = m;
            dlo = dm;
            flo = fm;
            if side == -1 {
                dhi *= 0.5;
            }
            side = -1;
        } else {
            hi = m;
            dhi = dm;
            fhi = fm;
            if side == 1 {
                dlo *= 0.5;
            }
            side = 1;
        }
    }
    let _ = (flo, fhi);
    best
}

#[inline]
fn unit_or_x(d: Vector3<f64>, n: f64) -> Vector3<f64> {
    if n > 0.0 {
        d / n
    } else {
        Vector3::x()
    }
}

fn any_perpendicular(e: &Vector3<f64>) -> Vector3<f64> {
    let c = if e.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p = e.cross(&c);
    let n = p.norm();
    if n > 0.0 {
        p / n
    } else {
        Vector3::x()
    }
}

/// A constant-curvature arc in its own base frame: |κ| = k ≥ 0, bending direction
/// d = (c, s, 0).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalArc {
    k: f64,
    c: f64,
    s: f64,
    len: f64,
}

impl LocalArc {
    pub fn new(kx: f64, ky: f64, len: f64) -> Self {
        let k = (kx * kx + ky * ky).sqrt();
        let (c, s) = if k > 0.0 {
            (kx / k, ky / k)
        } else {
            (1.0, 0.0)
        };
        Self { k, c, s, len }
    }

    /// Point and unit tangent at arc length σ, without cancellation at small κσ.
    #[inline]
    pub fn point(&self, sigma: f64) -> (Vector3<f64>, Vector3<f64>) {
        let half = 0.5 * self.k * sigma;
        let (sh, ch) = half.sin_cos();
        let sinc_h = if half == 0.0 { 1.0 } else { sh / half };
        let u = sigma * sh * sinc_h; // (1 − cos t)/κ
        let w = sigma * sinc_h * ch; // sin t/κ
        let (st, ct) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
        (
            Vector3::new(u * self.c, u * self.s, w),
            Vector3::new(st * self.c, st * self.s, ct),
        )
    }

    /// Arc length of the point of the arc closest to x (local frame), closed form.
    pub fn closest_to_point(&self, x: &Vector3<f64>) -> f64 {
        let u = x[0] * self.c + x[1] * self.s;
        let w = x[2];
        let k = self.k;
        let den = 1.0 - k * u;
        // ψ0 = atan2(κw, 1 − κu); σ0 = ψ0/κ
        let sigma0 = if den > 0.0 {
            let z = k * w / den;
            w / den * atanc(z)
        } else {
            // here κ ≥ 1/u > 0
            let mut psi = (k * w).atan2(den);
            if psi < 0.0 && psi + 2.0 * std::f64::consts::PI <= k * self.len {
                psi += 2.0 * std::f64::consts::PI;
            }
            psi / k
        };
        if sigma0 >= 0.0 && sigma0 <= self.len {
            return sigma0;
        }
        let d0 = (self.point(0.0).0 - x).norm_squared();
        let d1 = (self.point(self.len).0 - x).norm_squared();
        if d0 <= d1 {
            0.0
        } else {
            self.len
        }
    }
}

/// Closest approach of a polyline backbone (straight pieces between consecutive `points`, the
/// piece from `points[k]` to `points[k + 1]` with outer radius `radii[k]`) to one obstacle:
/// every piece is a κ = 0 arc of [`Obstacle::closest_on_arc`]. `segment` of the result is the
/// piece index, `s` the arc length along the polyline. None for fewer than two points.
pub fn polyline_closest(
    obstacle: &Obstacle,
    points: &[Vector3<f64>],
    radii: &[f64],
) -> Option<Closest> {
    let mut best: Option<Closest> = None;
    let mut s0 = 0.0;
    for (k, w) in points.windows(2).enumerate() {
        let d = w[1] - w[0];
        let len = d.norm();
        let base = Pose {
            r: frame_with_z(&d, len),
            p: w[0],
        };
        let outer = radii.get(k).copied().unwrap_or(0.0);
        let c = obstacle.closest_on_arc(&base, 0.0, 0.0, len, outer, k, s0);
        if best.as_ref().is_none_or(|b| c.clearance < b.clearance) {
            best = Some(c);
        }
        s0 += len;
    }
    best
}

/// A rotation whose z axis is `d / len` (identity for a zero-length piece).
fn frame_with_z(d: &Vector3<f64>, len: f64) -> Matrix3<f64> {
    if len <= 0.0 {
        return Matrix3::identity();
    }
    let z = d / len;
    let x = any_perpendicular(&z);
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;
    use crate::model::{Convention, Segment};

    #[test]
    fn polyline_closest_matches_the_closed_form_of_a_sphere() {
        // an L-shaped polyline: (0,0,0) → (0,0,1) → (1,0,1); a unit-radius-0.1 sphere at
        // (0.5, 0, 1.3) is closest to the second piece, 0.2 m away minus the outer radius
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 0.0, 1.0),
        ];
        let o = Obstacle::sphere([0.5, 0.0, 1.3], 0.1).unwrap();
        let c = polyline_closest(&o, &pts, &[0.01, 0.02]).unwrap();
        assert!(
            (c.clearance - (0.2 - 0.02)).abs() < 1e-12,
            "{}",
            c.clearance
        );
        assert_eq!(c.segment, 1);
        assert!((c.s - 1.5).abs() < 1e-9);
        let b = Obstacle::oriented_box(
            [0.5, 0.0, 1.5],
            [0.1, 0.1, 0.1],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        )
        .unwrap();
        let c = polyline_closest(&b, &pts, &[0.0, 0.0]).unwrap();
        assert!((c.clearance - 0.4).abs() < 1e-9, "{}", c.clearance);
        assert!(polyline_closest(&o, &pts[..1], &[]).is_none());
    }

    fn robot(m: usize, radius: Option<f64>) -> Robot {
        let segs = (0..m)
            // the outer radius must hold the tendon holes
            .map(|_| {
                let holes = radius.map_or(0.015, |r| r.min(0.015));
                Segment::new(0.2, holes, None, None, radius, None).unwrap()
            })
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    /// Dense sampling of the backbone (5 001 points per segment, spacing ≤ 4e-5 m).
    fn dense(robot: &Robot, q: &[f64], obs: &Obstacle, i: usize) -> (f64, f64) {
        let seg = &robot.segments()[i];
        let frames = robot.frames(q, Coordinates::KappaPhi).unwrap();
        let arc = robot.arc(q, Coordinates::KappaPhi, i, seg.length());
        let la = LocalArc::new(arc.kx, arc.ky, seg.length());
        let n = 5_000;
        let mut best = (f64::INFINITY, 0.0);
        for j in 0..=n {
            let sigma = seg.length() * j as f64 / n as f64;
            let x = frames[i].p + frames[i].r * la.point(sigma).0;
            let d = obs.signed_distance(&x).0 - seg.radius().unwrap_or(0.0);
            if d < best.0 {
                best = (d, sigma);
            }
        }
        best
    }

    fn random_obstacle(g: &mut SplitMix64, near: Vector3<f64>) -> Obstacle {
        let c = near
            + Vector3::new(
                g.uniform_in(-0.15, 0.15),
                g.uniform_in(-0.15, 0.15),
                g.uniform_in(-0.15, 0.15),
            );
        match (g.uniform() * 3.0) as usize {
            0 => Obstacle::sphere(c.into(), g.uniform_in(0.0, 0.08)).unwrap(),
            1 => {
                let d = Vector3::new(
                    g.uniform_in(-0.2, 0.2),
                    g.uniform_in(-0.2, 0.2),
                    g.uniform_in(-0.2, 0.2),
                );
                Obstacle::capsule((c - d).into(), (c + d).into(), g.uniform_in(0.0, 0.05)).unwrap()
            }
            _ => {
                let w = Vector3::new(
                    g.uniform_in(-2.0, 2.0),
                    g.uniform_in(-2.0, 2.0),
                    g.uniform_in(-2.0, 2.0),
                );
                let r = nalgebra::Rotation3::new(w).into_inner();
                let rot = [
                    [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                    [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                    [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
                ];
                Obstacle::oriented_box(
                    c.into(),
                    [
                        g.uniform_in(0.0, 0.08),
                        g.uniform_in(0.0, 0.08),
                        g.uniform_in(0.0, 0.08),
                    ],
                    rot,
                )
                .unwrap()
            }
        }
    }

    #[test]
    fn arc_distance_matches_dense_sampling() {
        let mut g = SplitMix64::new(42);
        let r = robot(3, Some(0.01));
        let mut worst: f64 = 0.0;
        for case in 0..300 {
            let mut q = vec![0.0; 6];
            for i in 0..3 {
                // include straight and nearly straight segments
                q[2 * i] = match case % 5 {
                    0 => 0.0,
                    1 => 1e-9,
                    _ => g.uniform_in(-12.0, 12.0),
                };
                q[2 * i + 1] = g.uniform_in(-3.2, 3.2);
            }
            let frames = r.frames(&q, Coordinates::KappaPhi).unwrap();
            for i in 0..3 {
                let mid = 0.5 * (frames[i].p + frames[i + 1].p);
                let obs = random_obstacle(&mut g, mid);
                let c = obs
                    .closest_to_segment(&r, &q, Coordinates::KappaPhi, i)
                    .unwrap();
                let (d, _) = dense(&r, &q, &obs, i);
                // never worse than sampling by more than round-off, and within the
                // sampling resolution (Lipschitz 1, half-step 2e-5 m) of it from below
                assert!(
                    c.clearance <= d + 1e-12,
                    "case {case}: {} > {d}",
                    c.clearance
                );
                assert!(
                    c.clearance >= d - 2e-5,
                    "case {case}: {} < {d}",
                    c.clearance
                );
                worst = worst.max(d - c.clearance);
                // the reported point and normal are consistent
                let (sd, n) = obs.signed_distance(&c.point);
                assert!((sd - 0.01 - c.clearance).abs() < 1e-12);
                assert!((n - c.normal).norm() < 1e-12);
                assert!((c.normal.norm() - 1.0).abs() < 1e-12);
                let p = r
                    .frame_at(
                        &q,
                        Coordinates::KappaPhi,
                        crate::robot::Point::ArcLength(c.s),
                    )
                    .unwrap()
                    .p;
                assert!((p - c.point).norm() < 1e-12);
            }
        }
        assert!(worst < 2e-5);
    }

    #[test]
    fn sphere_closed_form_cases() {
        // straight segment along z; sphere beside its middle
        let r = robot(1, None);
        let q = [0.0, 0.0];
        let s = Obstacle::sphere([0.1, 0.0, 0.1], 0.03).unwrap();
        let c = s
            .closest_to_segment(&r, &q, Coordinates::KappaPhi, 0)
            .unwrap();
        assert!((c.clearance - 0.07).abs() < 1e-15);
        assert!((c.sigma - 0.1).abs() < 1e-15);
        assert!((c.normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-15);
        // at the circle's centre every point is equidistant: any answer at distance 1/κ
        let q = [5.0, 0.0];
        let s = Obstacle::sphere([0.2, 0.0, 0.0], 0.0).unwrap();
        let c = s
            .closest_to_segment(&r, &q, Coordinates::KappaPhi, 0)
            .unwrap();
        assert!((c.clearance - 0.2).abs() < 1e-14);
        // beyond the tip
        let q = [0.0, 0.0];
        let s = Obstacle::sphere([0.0, 0.0, 0.5], 0.1).unwrap();
        let c = s
            .closest_to_segment(&r, &q, Coordinates::KappaPhi, 0)
            .unwrap();
        assert!((c.clearance - 0.2).abs() < 1e-15 && c.sigma == 0.2);
    }

    #[test]
    fn penetration_is_negative() {
        let r = robot(1, Some(0.02));
        let q = [0.0, 0.0];
        let b = Obstacle::oriented_box(
            [0.0, 0.0, 0.1],
            [0.05, 0.05, 0.01],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        )
        .unwrap();
        let c = b
            .closest_to_segment(&r, &q, Coordinates::KappaPhi, 0)
            .unwrap();
        // deepest inside point: 0.01 from the nearest (z) faces
        assert!(
            (c.clearance - (-0.01 - 0.02)).abs() < 1e-12,
            "{}",
            c.clearance
        );
        let cap = Obstacle::capsule([-0.1, 0.0, 0.1], [0.1, 0.0, 0.1], 0.01).unwrap();
        let c = cap
            .closest_to_segment(&r, &q, Coordinates::KappaPhi, 0)
            .unwrap();
        assert!((c.clearance - (-0.01 - 0.02)).abs() < 1e-12);
    }

    #[test]
    fn validation() {
        assert!(matches!(
            Obstacle::sphere([0.0; 3], -0.1),
            Err(Error::Domain { arg: "radius", .. })
        ));
        assert!(matches!(
            Obstacle::capsule([0.0; 3], [f64::NAN, 0.0, 0.0], 0.1),
            Err(Error::NonFinite { arg: "b", .. })
        ));
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(matches!(
            Obstacle::oriented_box([0.0; 3], [0.1, -0.1, 0.1], id),
            Err(Error::Domain {
                arg: "half_extents",
                ..
            })
        ));
        let bad = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]];
        assert!(matches!(
            Obstacle::oriented_box([0.0; 3], [0.1; 3], bad),
            Err(Error::Domain {
                arg: "rotation",
                ..
            })
        ));
        let refl = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        assert!(Obstacle::oriented_box([0.0; 3], [0.1; 3], refl).is_err());
    }

    #[test]
    fn pruned_clearances_equal_every_segment_evaluated() {
        // the lower-bound pruning returns the same minimum as evaluating every segment
        let r = robot(4, Some(0.01));
        let mut g = SplitMix64::new(7);
        let obs = [
            Obstacle::sphere([0.1, 0.05, 0.3], 0.02).unwrap(),
            Obstacle::capsule([-0.2, 0.0, 0.5], [0.1, 0.1, 0.6], 0.01).unwrap(),
            Obstacle::oriented_box(
                [0.0, -0.1, 0.4],
                [0.03, 0.02, 0.05],
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            )
            .unwrap(),
        ];
        for _ in 0..50 {
            let q: Vec<f64> = (0..8).map(|_| g.uniform_in(-5.0, 5.0)).collect();
            let got = clearances(&r, &q, Coordinates::Curvature, &obs).unwrap();
            for (o, c) in obs.iter().zip(&got) {
                let brute = (0..4)
                    .map(|i| {
                        o.closest_to_segment(&r, &q, Coordinates::Curvature, i)
                            .unwrap()
                            .clearance
                    })
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(c.clearance, brute);
            }
        }
    }
}

//! The multi-segment robot: forward kinematics by product of exponentials (eq 16), the frame
//! and Jacobian at any arc length (eq 37–40, 54, corrected per ERRATA E8, E9, E12, E14).

use crate::error::{check_finite, check_len, Error, Result};
use crate::model::{Arc, Convention, Coordinates, JacobianKind, Segment};
use crate::special::t_minus_sin_over_t3_with_sinc;
use nalgebra::{Matrix3, Vector3, Vector6};

/// A rigid transform as rotation and translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Pose {
    pub fn identity() -> Self {
        Self {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            r: self.r * other.r,
            p: self.p + self.r * other.p,
        }
    }
    /// Row-major 4 × 4 homogeneous matrix.
    #[inline]
    pub fn write_matrix(&self, out: &mut [f64]) {
        for i in 0..3 {
            for j in 0..3 {
                out[4 * i + j] = self.r[(i, j)];
            }
            out[4 * i + 3] = self.p[i];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }
}

/// Largest |κ|·ℓ, |κx|·ℓ, |κy|·ℓ or |φ| (rad) accepted in q.
pub const MAX_ANGLE: f64 = 1e15;

/// Where on the backbone a frame or Jacobian is wanted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Point {
    /// The frame Σk at the end of segment k (0 = base, m = tip).
    Frame(usize),
    /// Arc length s from the base (m), 0 ≤ s ≤ total length.
    ArcLength(f64),
}

/// An m-segment tendon-driven continuum robot. Immutable; every call takes q.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    segments: Vec<Segment>,
    convention: Convention,
    /// Index of each segment's first tendon in the flat tendon vector.
    tendon_offsets: Vec<usize>,
    /// Arc length at the start of each segment, and the total at the end.
    arc_starts: Vec<f64>,
}

impl Robot {
    pub fn new(segments: Vec<Segment>, convention: Convention) -> Result<Self> {
        if segments.is_empty() {
            return Err(Error::Domain {
                arg: "segments",
                reason: "need at least one segment".into(),
            });
        }
        // the tendons of distal segments run through the proximal disks: each disk must hold
        // every hole that passes it (the MJCF export refuses a smaller disk)
        for (k, seg) in segments.iter().enumerate() {
            let Some(r) = seg.radius() else { continue };
            if let Some((i, owner)) = segments
                .iter()
                .enumerate()
                .skip(k + 1)
                .find(|(_, s)| s.tendon_radius() > r)
            {
                return Err(Error::Domain {
                    arg: "segments",
                    reason: format!(
                        "segment {} has outer radius {r} m, smaller than the hole radius {} m \
                         of the tendons of segment {} that run through it",
                        k + 1,
                        owner.tendon_radius(),
                        i + 1
                    ),
                });
            }
        }
        let mut tendon_offsets = Vec::with_capacity(segments.len() + 1);
        let mut arc_starts = Vec::with_capacity(segments.len() + 1);
        let (mut n, mut s) = (0, 0.0);
        for seg in &segments {
            tendon_offsets.push(n);
            arc_starts.push(s);
            n += seg.n_tendons();
            s += seg.length();
        }
        tendon_offsets.push(n);
        arc_starts.push(s);
        Ok(Self {
            segments,
            convention,
            tendon_offsets,
            arc_starts,
        })
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }
    pub fn convention(&self) -> Convention {
        self.convention
    }
    pub fn n_segments(&self) -> usize {
        self.segments.len()
    }
    pub fn n_config(&self) -> usize {
        2 * self.segments.len()
    }
    pub fn n_tendons(&self) -> usize {
        self.tendon_offsets[self.segments.len()]
    }
    pub fn total_length(&self) -> f64 {
        self.arc_starts[self.segments.len()]
    }
    /// Flat index range of segment i's tendons.
    pub fn tendon_range(&self, i: usize) -> std::ops::Range<usize> {
        self.tendon_offsets[i]..self.tendon_offsets[i + 1]
    }
    /// Arc length at the start of segment i (i = m gives the total length).
    pub fn arc_start(&self, i: usize) -> f64 {
        self.arc_starts[i]
    }

    /// Checks q's length and finiteness.
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        check_len("q", q, self.n_config())?;
        // Bend angles t = κℓ (and angles φ) beyond 1e15 rad carry no information: floats there
        // are spaced by more than 2π/8, and products like (κℓ)² overflow near 1e154. One pass
        // for the hot path, where a failed `<=` also catches NaN; the slow path below names
        // the first offending value.
        if self.angles_in_range(q) {
            return Ok(());
        }
        check_finite("q", q)?;
        for (i, seg) in self.segments.iter().enumerate() {
            let big = q[2 * i].abs().max(q[2 * i + 1].abs()) * seg.length().max(1.0);
            if big > MAX_ANGLE {
                return Err(Error::Domain {
                    arg: "q",
                    reason: format!(
                        "segment {}: |q|·max(ℓ, 1) = {big:e} exceeds {MAX_ANGLE:e} (a bend or \
                         direction angle of no meaning in floating point)",
                        i + 1
                    ),
                });
            }
        }
        Ok(())
    }

    /// The hot path of [`Robot::check_q`] for a q of the right length: every |q|·max(ℓ, 1)
    /// at most [`MAX_ANGLE`] (a failed `<=` also catches NaN).
    #[inline]
    pub(crate) fn angles_in_range(&self, q: &[f64]) -> bool {
        self.segments.iter().zip(q.chunks_exact(2)).all(|(seg, x)| {
            let l = seg.length().max(1.0);
            x[0].abs() * l <= MAX_ANGLE && x[1].abs() * l <= MAX_ANGLE
        })
    }

    #[inline(always)]
    pub(crate) fn arc(&self, q: &[f64], coords: Coordinates, i: usize, len: f64) -> Arc {
        Arc::from_pair(q[2 * i], q[2 * i + 1], coords, len)
    }

    /// Frames Σ0 … Σm (eq 16): `out` holds (m+1) row-major 4 × 4 matrices.
    pub fn forward_into(&self, q: &[f64], coords: Coordinates, out: &mut [f64]) -> Result<()> {
        self.check_q(q)?;
        let m = self.n_segments();
        debug_assert_eq!(out.len(), 16 * (m + 1));
        Pose::identity().write_matrix(&mut out[0..16]);
        let last = self.segments[m - 1].length();
        self.visit_chain::<false>(
            q,
            coords,
            self.convention,
            m - 1,
            last,
            |_, _| {},
            |k, t| t.write_matrix(&mut out[16 * k..16 * (k + 1)]),
        )?;
        Ok(())
    }

    /// Frames Σ0 … Σm as poses.
    pub fn frames(&self, q: &[f64], coords: Coordinates) -> Result<Vec<Pose>> {
        self.check_q(q)?;
        let m = self.n_segments();
        let mut out = vec![Pose::identity(); m + 1];
        let last = self.segments[m - 1].length();
        self.visit_chain::<false>(
            q,
            coords,
            self.convention,
            m - 1,
            last,
            |_, _| {},
            |k, t| out[k] = *t,
        )?;
        Ok(out)
    }

    /// Resolves a point into (segment index, arc length within it); `None` for the base.
    pub fn locate(&self, point: Point) -> Result<Option<(usize, f64)>> {
        let m = self.n_segments();
        match point {
            Point::Frame(0) => Ok(None),
            Point::Frame(k) if k <= m => Ok(Some((k - 1, self.segments[k - 1].length()))),
            Point::Frame(k) => Err(Error::Domain {
                arg: "point",
                reason: format!("frame index must be in 0..={m}, got {k}"),
            }),
            Point::ArcLength(s) => {
                let total = self.total_length();
                // a relative slack of a few ulp lets s = total_length pass after round-off
                if !s.is_finite() || s < 0.0 || s > total * (1.0 + 4.0 * f64::EPSILON) {
                    return Err(Error::Domain {
                        arg: "s",
                        reason: format!("arc length must be in [0, {total}] m, got {s}"),
                    });
                }
                if s == 0.0 {
                    return Ok(None);
                }
                let i = (0..m)
                    .find(|&i| s <= self.arc_starts[i + 1])
                    .unwrap_or(m - 1);
                let sigma = (s - self.arc_starts[i]).clamp(0.0, self.segments[i].length());
                Ok(Some((i, sigma)))
            }
        }
    }

    /// The frame at a point (base frame for s = 0 or k = 0).
    pub fn frame_at(&self, q: &[f64], coords: Coordinates, point: Point) -> Result<Pose> {
        self.check_q(q)?;
        let Some((seg, sigma)) = self.locate(point)? else {
            return Ok(Pose::identity());
        };
        self.visit_chain::<false>(q, coords, self.convention, seg, sigma, |_, _| {}, |_, _| {})
    }

    /// Points along the backbone: the base, then `per_segment` evenly spaced points of each
    /// segment ending at its tip. `out` holds (m·per_segment + 1) × 3 values.
    pub fn backbone_into(
        &self,
        q: &[f64],
        coords: Coordinates,
        per_segment: usize,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_q(q)?;
        if per_segment == 0 {
            return Err(Error::Domain {
                arg: "points_per_segment",
                reason: "must be at least 1".into(),
            });
        }
        out[0..3].fill(0.0);
        // segment bases from the one chain walk; points inside a segment from its arc (eq 15)
        let frames = self.frames(q, coords)?;
        let mut k = 1;
        for (i, seg) in self.segments.iter().enumerate() {
            let base = &frames[i];
            for j in 1..=per_segment {
                let sigma = seg.length() * (j as f64) / (per_segment as f64);
                let p = base.r * self.arc(q, coords, i, sigma).position() + base.p;
                out[3 * k..3 * k + 3].copy_from_slice(p.as_slice());
                k += 1;
            }
        }
        Ok(())
    }

    /// Walks the chain in convention `conv` up to arc length `sigma` of segment `last`:
    /// `frame(i + 1, T)` receives each segment-end frame (the last one at `sigma`) and, with
    /// `TWISTS`, `column(c, ξ)` the spatial twist column c = 2i, 2i + 1 of segment i,
    /// Ad_{T_{i−1}}·[J_c]_i (eq 39 as corrected in E9). Returns the final frame. The one chain
    /// walk behind forward kinematics, frames, Jacobians, the DCM step and the IK. q is not
    /// checked here.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn visit_chain<const TWISTS: bool>(
        &self,
        q: &[f64],
        coords: Coordinates,
        conv: Convention,
        last: usize,
        sigma: f64,
        mut column: impl FnMut(usize, &Vector6<f64>),
        mut frame: impl FnMut(usize, &Pose),
    ) -> Result<Pose> {
        let mut t = Pose::identity();
        for i in 0..=last {
            let len = if i == last {
                sigma
            } else {
                self.segments[i].length()
            };
            let arc = self.arc(q, coords, i, len);
            let (r0, r1, z) = (
                t.r.column(0).into_owned(),
                t.r.column(1).into_owned(),
                t.r.column(2).into_owned(),
            );
            if TWISTS {
                // Ad_{T_{i−1}}·[J_c]_i (eq 39, E9): [R v + p × R w; R w].
                let spatial = |rv: Vector3<f64>, rw: Vector3<f64>| {
                    let v = rv + t.p.cross(&rw);
                    Vector6::new(v[0], v[1], v[2], rw[0], rw[1], rw[2])
                };
                if coords == Coordinates::KappaPhi {
                    // (49) rotated into the base frame. In the arc's base frame the κ column is
                    // [c·a, s·a, b, −ℓs, ℓc, 0] with a = (cos t − 1)/κ² = −ℓ²C and
                    // b = (κℓ − sin t)/κ² = ℓ²·t·(t − sin t)/t³; the φ column is
                    // [ℓC·ay, −ℓC·ax, 0, −ax·sinc t, −ay·sinc t, C·t²] (torsion-free,
                    // ax = ℓκx, ay = ℓκy) or e3 (paper). With R_{i−1}·Rz(φ) = [e1, e2, z]
                    // (eq 11), the bending plane in base coordinates, R·v and R·ω below.
                    let e1 = r0 * arc.c + r1 * arc.s;
                    let e2 = r1 * arc.c - r0 * arc.s;
                    let l = len;
                    let (a, b) = (
                        -l * l * arc.cosc2,
                        l * l * arc.t * t_minus_sin_over_t3_with_sinc(arc.t, arc.sinc),
                    );
                    column(2 * i, &spatial(e1 * a + z * b, e2 * l));
                    let col = match conv {
                        Convention::TorsionFree => spatial(
                            e2 * (-l * arc.cosc2 * arc.t),
                            z * (arc.cosc2 * arc.t * arc.t) - e1 * (arc.t * arc.sinc),
                        ),
                        Convention::Paper => spatial(Vector3::zeros(), z),
                    };
                    column(2 * i + 1, &col);
                } else {
                    let (a, b) = arc.twist_curvature_coords(conv)?;
                    let rot = |x: f64, y: f64, w: f64| r0 * x + r1 * y + z * w;
                    column(
                        2 * i,
                        &spatial(rot(a[0], a[1], a[2]), rot(a[3], a[4], a[5])),
                    );
                    column(
                        2 * i + 1,
                        &spatial(rot(b[0], b[1], b[2]), rot(b[3], b[4], b[5])),
                    );
                }
            }
            // T_i = T_{i−1}·T_loc (eq 16), T_loc from Arc::rotation_tf (D1) and eq (15) (E3),
            // written as R_loc = I + D so that κ = 0 gives R exactly: with u = R·[ax, ay, 0]
            // and g = R·p_loc/ℓ = C·u + sinc(t)·z, R·R_loc = [r0 − ax·g, r1 − ay·g,
            // z + sinc(t)·u − (1 − cos t)·z]. The paper frame (eq 14) is R_tf·Rz(φ).
            let (ax, ay) = (len * arc.kx, len * arc.ky);
            let u = r0 * ax + r1 * ay;
            let g = u * arc.cosc2 + z * arc.sinc;
            t.p += g * len;
            let (a0, a1) = (r0 - g * ax, r1 - g * ay);
            let z1 = z + u * arc.sinc - z * (arc.cosc2 * arc.t * arc.t);
            let (c0, c1) = match conv {
                Convention::TorsionFree => (a0, a1),
                Convention::Paper => (a0 * arc.c + a1 * arc.s, a1 * arc.c - a0 * arc.s),
            };
            t.r = Matrix3::from_columns(&[c0, c1, z1]);
            frame(i + 1, &t);
        }
        Ok(t)
    }

    /// The 6 × 2m Jacobian of a point (rows [v; ω], row-major into `out`).
    ///
    /// Column pair i is Ad_{T_{i−1}}·[J_c]_i (eq 39 as corrected in E9, eq 54 as corrected in
    /// E14); columns of segments beyond the point are zero. The hybrid kind applies
    /// [[I, −p̂], [0, I]] (E12), the body kind Ad_{T⁻¹}.
    pub fn jacobian_into(
        &self,
        q: &[f64],
        coords: Coordinates,
        point: Point,
        kind: JacobianKind,
        out: &mut [f64],
    ) -> Result<()> {
        self.jacobian_pose_into(q, coords, self.convention, point, kind, out)
            .map(|_| ())
    }

    /// [`Robot::jacobian_into`] in convention `conv`, also returning the point's frame.
    pub(crate) fn jacobian_pose_into(
        &self,
        q: &[f64],
        coords: Coordinates,
        conv: Convention,
        point: Point,
        kind: JacobianKind,
        out: &mut [f64],
    ) -> Result<Pose> {
        self.check_q(q)?;
        let n = self.n_config();
        debug_assert_eq!(out.len(), 6 * n);
        let Some((last, sigma)) = self.locate(point)? else {
            out.fill(0.0);
            return Ok(Pose::identity());
        };
        let cols = 2 * (last + 1);
        // columns of segments beyond the point are zero; the others are all written below
        for row in out.chunks_exact_mut(n) {
            row[cols..].fill(0.0);
        }
        let (v, w) = out.split_at_mut(3 * n);
        let (v0, v) = v.split_at_mut(n);
        let (v1, v2) = v.split_at_mut(n);
        let (w0, w) = w.split_at_mut(n);
        let (w1, w2) = w.split_at_mut(n);
        let t = self.visit_chain::<true>(
            q,
            coords,
            conv,
            last,
            sigma,
            |c, x| {
                (v0[c], v1[c], v2[c]) = (x[0], x[1], x[2]);
                (w0[c], w1[c], w2[c]) = (x[3], x[4], x[5]);
            },
            |_, _| {},
        )?;
        if kind == JacobianKind::Spatial {
            return Ok(t);
        }
        let (p, rt) = (t.p, t.r.transpose());
        for c in 0..cols {
            let (x, y, z) = (w0[c], w1[c], w2[c]);
            // ṗ = v + ω × p
            let mut pd = Vector3::new(
                v0[c] + y * p[2] - z * p[1],
                v1[c] + z * p[0] - x * p[2],
                v2[c] + x * p[1] - y * p[0],
            );
            if kind == JacobianKind::Body {
                pd = rt * pd;
                let wd = rt * Vector3::new(x, y, z);
                (w0[c], w1[c], w2[c]) = (wd[0], wd[1], wd[2]);
            }
            (v0[c], v1[c], v2[c]) = (pd[0], pd[1], pd[2]);
        }
        Ok(t)
    }
}

/// Relative margin below the physical curvature limit of the tendons (κR < 1, ERRATA S4).
pub const PHYSICAL_MARGIN: f64 = 1e-6;

impl Robot {
    /// Per-segment curvature limits K_k (1/m): min(max_curvature, max_bend/ℓ, physical tendon
    /// limit), see [`Segment::curvature_limit`](crate::model::Segment::curvature_limit).
    ///
    /// Segment k may bend to |κ_k| ≤ K_k, with K_k the smallest of its
    /// `max_curvature`, its bend limit `max_bend`/ℓ_k (|κℓ| ≤ π by default: no segment curls
    /// beyond a half turn) and the physical limit of every tendon that passes through it (its own and,
    /// routed through it, every distal one; ERRATA S4, S10): a tendon at hole radius R keeps a
    /// positive length in segment k only while
    ///
    /// - arcs: κR < 1, i.e. κ < 1/R;
    /// - disks (E7, n disks, ds = ℓ/n): cos(δ/2) > κR·sinc(δ/2), i.e. κ < 2·atan(ds/(2R))/ds,
    ///   which also keeps the bend between two disks δ < π (S5).
    ///
    /// The physical bound is shrunk by the relative margin [`PHYSICAL_MARGIN`] so that every
    /// tendon length stays strictly positive. In curvature coordinates the admissible set of
    /// each segment is the disk κx² + κy² ≤ K².
    pub fn curvature_limits(&self) -> Vec<f64> {
        let segs = self.segments();
        (0..segs.len())
            .map(|k| {
                let seg = &segs[k];
                let phys = segs[k..]
                    .iter()
                    .map(|owner| {
                        let r = owner.tendon_radius();
                        match seg.disks() {
                            None => 1.0 / r,
                            Some(n) => {
                                let ds = seg.length() / n as f64;
                                2.0 * (ds / (2.0 * r)).atan() / ds
                            }
                        }
                    })
                    .fold(f64::INFINITY, f64::min)
                    * (1.0 - PHYSICAL_MARGIN);
                seg.curvature_limit().min(phys)
            })
            .collect()
    }
}

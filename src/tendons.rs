//! The map between tendon lengths and configuration (§II.B), both ways, and its Jacobians
//! (eq 19, 25, 26, 31, 50–51, 53, 55), corrected per ERRATA E4–E7, E13, E17, E19.
//!
//! A tendon of segment i has hole radius R_i and angle β_j, keeps them through every proximal
//! segment, and ends at the end disk of segment i. Inside a segment k it has length
//!
//!   arcs  (eq 19, C.3):  L = ℓ_k·[1 − R(κx cos β + κy sin β)]
//!   disks (E7):          L = ℓ_k·[cos(δ/2) − R·sinc(δ/2)(κx cos β + κy sin β)],  δ = κℓ_k/n
//!
//! In the paper convention (κ_k, φ_k) enter these laws exactly as printed (relative φ), which is
//! physical only for m = 1 (E17.1).

use crate::error::{check_finite, check_len, Error, Result};
use crate::model::{Arc, Convention, Coordinates, JacobianKind, Reference, Segment};
use crate::robot::{Point, Robot};
use crate::special::{atanc, atanc_prime_over_w, sinc, sinc_prime_over_x};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Default relative tolerance of `configuration` on the inextensibility check.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// κ·R at or below which `configuration` in (κ, φ) reports a straight segment: the lengths
/// determine φ only to about log10(1/(κR)) digits (ERRATA C.5).
pub const STRAIGHT_BELOW: f64 = 1e-12;

/// Length of a tendon at hole (radius, angle) inside one segment, and its gradient with respect
/// to (κx, κy) of that segment.
#[inline]
fn passage(seg: &Segment, arc: &Arc, radius: f64, (cb, sb): (f64, f64)) -> (f64, [f64; 2]) {
    let l = seg.length();
    let u = arc.kx * cb + arc.ky * sb;
    match seg.disks() {
        None => (l * (1.0 - radius * u), [-l * radius * cb, -l * radius * sb]),
        Some(n) => {
            let ds = l / n as f64;
            let x = 0.5 * arc.kappa * ds; // δ/2
            let cx = x.cos();
            let h1 = sinc(x);
            let q = 0.25 * ds * ds;
            let dh0 = [-q * arc.kx * h1, -q * arc.ky * h1];
            let g = q * sinc_prime_over_x(x);
            let dh1 = [g * arc.kx, g * arc.ky];
            (
                l * (cx - radius * h1 * u),
                [
                    l * (dh0[0] - radius * (dh1[0] * u + h1 * cb)),
                    l * (dh0[1] - radius * (dh1[1] * u + h1 * sb)),
                ],
            )
        }
    }
}

/// Converts a gradient row with respect to (κx, κy) into (κ, φ) when asked.
#[inline]
fn to_coords(d: [f64; 2], arc: &Arc, coords: Coordinates) -> [f64; 2] {
    match coords {
        Coordinates::Curvature => d,
        Coordinates::KappaPhi => [arc.c * d[0] + arc.s * d[1], -arc.ky * d[0] + arc.kx * d[1]],
    }
}

fn check_passage_domain(seg: &Segment, arc: &Arc, i: usize) -> Result<()> {
    if let Some(n) = seg.disks() {
        let delta = arc.kappa * seg.length() / n as f64;
        if delta.abs() >= PI {
            return Err(Error::Domain {
                arg: "q",
                reason: format!(
                    "segment {}: the bend between two disks is |δ| = {:.4} rad ≥ π, where the \
                     chord law is not monotonic (ERRATA S5)",
                    i + 1,
                    delta.abs()
                ),
            });
        }
    }
    Ok(())
}

/// Tendon j of segment `owner` (0-based) would have length `len` ≤ 0 in segment k.
fn nonpositive_length(len: f64, j: usize, owner: usize, k: usize) -> Error {
    Error::Domain {
        arg: "q",
        reason: format!(
            "tendon {} of segment {} would have length {len:.3e} m ≤ 0 in segment {}: outside \
             the physical range (ERRATA S4)",
            j + 1,
            owner + 1,
            k + 1
        ),
    }
}

/// κ·R < 1 for the tendons of segment `owner` passing through segment `k` (ERRATA S4).
fn check_physical(arc: &Arc, radius: f64, owner: usize, k: usize) -> Result<()> {
    let kr = arc.kappa.abs() * radius;
    if kr >= 1.0 {
        return Err(Error::Domain {
            arg: "q",
            reason: format!(
                "κ·R = {kr:.4} ≥ 1 in segment {} for the tendons of segment {}: outside the \
                 physical range κ < 1/R (ERRATA S4)",
                k + 1,
                owner + 1
            ),
        });
    }
    Ok(())
}

/// The derivative of the configuration with respect to the lengths exceeds the float range:
/// lengths far from any inextensible configuration, admitted by a loose tolerance.
fn derivative_overflow(segment: usize, detail: String) -> Error {
    Error::Infeasible {
        arg: "lengths",
        segment: segment + 1,
        reason: format!(
            "the derivative with respect to the lengths overflows ({detail}): the lengths are \
             far from those of the inextensible robot, accepted only by the loose tolerance"
        ),
    }
}

/// Refuses a non-finite entry (row, col) of a row-major derivative with `cols` columns,
/// reported for segment `segment_of(row, col)`.
fn check_derivative(
    out: &[f64],
    cols: usize,
    segment_of: impl Fn(usize, usize) -> usize,
) -> Result<()> {
    match out.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(idx) => {
            let (r, c) = (idx / cols, idx % cols);
            Err(derivative_overflow(
                segment_of(r, c),
                format!("entry ({r}, {c}) is {}", out[idx]),
            ))
        }
    }
}

impl Robot {
    /// Visits every passage of a tendon through a segment: `f(row, k, arc, length, gradient)`
    /// with the tendon's flat index `row`, the segment `k` it passes, that segment's arc, the
    /// length inside it (m) and its gradient with respect to (κx, κy) of segment k. With
    /// `Reference::Segment` only each tendon's own segment is visited.
    fn for_each_passage(
        &self,
        q: &[f64],
        coords: Coordinates,
        reference: Reference,
        mut f: impl FnMut(usize, usize, &Arc, f64, [f64; 2]),
    ) -> Result<()> {
        self.check_q(q)?;
        let segs = self.segments();
        for (k, seg) in segs.iter().enumerate() {
            let arc = self.arc(q, coords, k, seg.length());
            check_passage_domain(seg, &arc, k)?;
            for i in owners(reference, k, segs.len()) {
                let owner = &segs[i];
                check_physical(&arc, owner.tendon_radius(), i, k)?;
                for (j, &dir) in owner.tendon_directions().iter().enumerate() {
                    let (len, grad) = passage(seg, &arc, owner.tendon_radius(), dir);
                    if len <= 0.0 {
                        return Err(nonpositive_length(len, j, i, k));
                    }
                    f(self.tendon_range(i).start + j, k, &arc, len, grad);
                }
            }
        }
        Ok(())
    }

    /// Tendon lengths (m), segment 1's tendons first, each in `tendon_angles` order.
    ///
    /// The passages of [`passage`] without their gradients, and with the factors of the disk
    /// law (cos(δ/2), sinc(δ/2)) computed once per segment rather than once per tendon through
    /// it: the same values, bit for bit, and the same checks in the same order (the planner
    /// records the lengths at every sample).
    pub fn tendon_lengths_into(
        &self,
        q: &[f64],
        coords: Coordinates,
        reference: Reference,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_q(q)?;
        out.fill(0.0);
        let segs = self.segments();
        for (k, seg) in segs.iter().enumerate() {
            let arc = self.arc(q, coords, k, seg.length());
            check_passage_domain(seg, &arc, k)?;
            let l = seg.length();
            // L = ℓ·(c − R·h·u), u = κx cos β + κy sin β (eq 19; E7 for disks)
            let (c, h) = match seg.disks() {
                None => (1.0, 1.0),
                Some(n) => {
                    let x = 0.5 * arc.kappa * (l / n as f64);
                    (x.cos(), sinc(x))
                }
            };
            for i in owners(reference, k, segs.len()) {
                let owner = &segs[i];
                check_physical(&arc, owner.tendon_radius(), i, k)?;
                let start = self.tendon_range(i).start;
                for (j, &(cb, sb)) in owner.tendon_directions().iter().enumerate() {
                    let u = arc.kx * cb + arc.ky * sb;
                    let len = l * (c - owner.tendon_radius() * h * u);
                    if len <= 0.0 {
                        return Err(nonpositive_length(len, j, i, k));
                    }
                    out[start + j] += len;
                }
            }
        }
        Ok(())
    }

    /// ∂(tendon lengths)/∂q, n_tendons × 2m row-major (ERRATA E19).
    pub fn tendon_length_jacobian_into(
        &self,
        q: &[f64],
        coords: Coordinates,
        reference: Reference,
        out: &mut [f64],
    ) -> Result<()> {
        let ncol = self.n_config();
        out.fill(0.0);
        self.for_each_passage(q, coords, reference, |row, k, arc, _, grad| {
            let d = to_coords(grad, arc, coords);
            out[row * ncol + 2 * k] = d[0];
            out[row * ncol + 2 * k + 1] = d[1];
        })
    }

    /// Whether any segment declares a tendon stroke range.
    pub fn has_stroke_limits(&self) -> bool {
        self.segments().iter().any(|s| s.stroke().is_some())
    }

    /// Largest change (m) beyond the stroke range of segment i's tendons, from the
    /// straight-robot base-referenced lengths; ≤ 0 when all are within range.
    fn stroke_excess(&self, q: &[f64], coords: Coordinates, i: usize) -> Result<f64> {
        let segs = self.segments();
        let Some((lo, hi)) = segs[i].stroke() else {
            return Ok(f64::NEG_INFINITY);
        };
        let owner = &segs[i];
        let mut worst = f64::NEG_INFINITY;
        for &dir in owner.tendon_directions() {
            // base-referenced change: Σ_{k ≤ i} (passage length − ℓ_k), the straight length
            let mut change = 0.0;
            for (k, seg) in segs.iter().enumerate().take(i + 1) {
                let arc = self.arc(q, coords, k, seg.length());
                change += passage(seg, &arc, owner.tendon_radius(), dir).0 - seg.length();
            }
            worst = worst.max(change - hi).max(lo - change);
        }
        Ok(worst)
    }

    /// Enforces the declared tendon stroke ranges on q in place, from the base outwards: a
    /// segment whose own tendons leave their range has its curvature scaled back radially (φ
    /// kept) to the largest factor s ∈ [0, 1] that brings them within range (bisection). If
    /// even the straight segment (s = 0) does not, the proximal segments alone exceed the
    /// range; the segment is then straightened. `flag(i)` is called for every segment changed.
    pub fn saturate_stroke(
        &self,
        q: &mut [f64],
        coords: Coordinates,
        mut flag: impl FnMut(usize),
    ) -> Result<()> {
        self.check_q(q)?;
        for i in 0..self.n_segments() {
            if self.segments()[i].stroke().is_none() || self.stroke_excess(q, coords, i)? <= 0.0 {
                continue;
            }
            let (a, b) = (q[2 * i], q[2 * i + 1]);
            let set = |q: &mut [f64], s: f64| match coords {
                Coordinates::Curvature => {
                    q[2 * i] = a * s;
                    q[2 * i + 1] = b * s;
                }
                Coordinates::KappaPhi => q[2 * i] = a * s,
            };
            let (mut ok, mut bad) = (0.0, 1.0);
            set(q, 0.0);
            if self.stroke_excess(q, coords, i)? <= 0.0 {
                for _ in 0..48 {
                    let mid = 0.5 * (ok + bad);
                    set(q, mid);
                    if self.stroke_excess(q, coords, i)? <= 0.0 {
                        ok = mid;
                    } else {
                        bad = mid;
                    }
                }
            }
            set(q, ok);
            flag(i);
        }
        Ok(())
    }

    fn check_lengths(&self, lengths: &[f64]) -> Result<()> {
        check_len("lengths", lengths, self.n_tendons())?;
        check_finite("lengths", lengths)?;
        if let Some(j) = lengths.iter().position(|&l| l <= 0.0) {
            return Err(Error::Domain {
                arg: "lengths",
                reason: format!(
                    "tendon lengths must be > 0 m, got {} at index {j}",
                    lengths[j]
                ),
            });
        }
        Ok(())
    }

    /// Solves one segment from the lengths of its own tendons inside it. Returns (κx, κy) and,
    /// when `jac` is given, writes d(κx, κy)/dL (2 × n row-major).
    fn solve_segment(
        &self,
        i: usize,
        own: &[f64],
        tolerance: f64,
        jac: Option<&mut [f64]>,
    ) -> Result<(f64, f64)> {
        let seg = &self.segments()[i];
        let (p0, p1, p2) = (seg.fit_row(0), seg.fit_row(1), seg.fit_row(2));
        let dot = |p: &[f64], off: f64| p.iter().zip(own).map(|(a, b)| a * (b - off)).sum::<f64>();
        // The bending rows of the fit annihilate a common offset (M⁺·1 = e1), so they are
        // evaluated on differences: equal lengths give exactly κ = 0.
        let (a, b, c) = (dot(p0, 0.0), dot(p1, own[0]), dot(p2, own[0]));
        let infeasible = |reason: String| Error::Infeasible {
            arg: "lengths",
            segment: i + 1,
            reason,
        };
        if a <= 0.0 {
            return Err(infeasible(format!(
                "the mean tendon length {a:.3e} m is not positive"
            )));
        }
        let r = seg.tendon_radius();
        let l = seg.length();
        // eq (26) with atan2 and eq (31), generalised to n tendons: homogeneous of degree 0.
        let (x, y) = (b / (r * a), c / (r * a));
        let kp = x.hypot(y);
        let (g, big_g, expected_a) = match seg.disks() {
            None => (1.0, 0.0, l),
            Some(n) => {
                // E7: the chord law returns 2 tan(δ/2)/ds; invert with δ = 2 atan(κ′ds/2).
                let h = 0.5 * l / n as f64;
                let w = kp * h;
                let g = atanc(w);
                let delta_half = g * w;
                (g, h * h * atanc_prime_over_w(w), l * delta_half.cos())
            }
        };
        let (kx, ky) = (g * x, g * y);
        let tol = tolerance * l;
        if (a - expected_a).abs() > tol {
            // chords between disks are shorter than the arcs they span (E7): lengths of a disk
            // chain read by the continuous-arc law imply a backbone shorter than ℓ
            let chords = if seg.disks().is_none() && a < expected_a {
                "; if these are chord lengths of a disk chain (e.g. MuJoCo's), build the \
                 segment with Segment(disks=n) for the chord law, or pass a looser tolerance="
            } else {
                ""
            };
            return Err(infeasible(format!(
                "the lengths imply a backbone of {:.9} m, but the segment is inextensible at \
                 ℓ = {l} m (|error| {:.3e} m > tolerance {tol:.1e} m; an inextensible segment \
                 keeps the mean of its tendon lengths){chords}",
                l * a / expected_a,
                (a - expected_a).abs()
            )));
        }
        for (j, &(cb, sb)) in seg.tendon_directions().iter().enumerate() {
            let fit = a - b * cb - c * sb;
            if (own[j] - fit).abs() > tol {
                return Err(infeasible(format!(
                    "tendon {} is {:.3e} m off the constant-curvature fit of the others \
                     (tolerance {tol:.1e} m)",
                    j + 1,
                    own[j] - fit
                )));
            }
        }
        let kappa = kx.hypot(ky);
        if kappa * r >= 1.0 {
            return Err(infeasible(format!(
                "κ·R = {:.4} ≥ 1 is outside the physical range (ERRATA S4)",
                kappa * r
            )));
        }
        if let Some(out) = jac {
            let n = own.len();
            for j in 0..n {
                let dx = p1[j] / (r * a) - x * p0[j] / a;
                let dy = p2[j] / (r * a) - y * p0[j] / a;
                let common = big_g * (x * dx + y * dy);
                out[j] = g * dx + x * common;
                out[n + j] = g * dy + y * common;
            }
            // ∂κ/∂L ~ 1/(R·a): lengths whose mean a nearly vanishes (which only a loose
            // tolerance lets through) have no representable derivative
            if out.iter().any(|v| !v.is_finite()) {
                return Err(derivative_overflow(
                    i,
                    format!("the mean tendon length is {a:.3e} m for ℓ = {l} m"),
                ));
            }
        }
        Ok((kx, ky))
    }

    /// Configuration from tendon lengths (eq 26 with atan2 and eq 31, generalised), written to
    /// `q_out` in the requested coordinates. At κ = 0, φ = 0 (ERRATA E4).
    pub fn configuration_into(
        &self,
        lengths: &[f64],
        reference: Reference,
        coords: Coordinates,
        tolerance: f64,
        q_out: &mut [f64],
    ) -> Result<()> {
        self.configuration_impl(lengths, reference, coords, tolerance, q_out, None)
    }

    /// ∂q/∂(tendon lengths), 2m × n_tendons row-major (eq 50–51 corrected per E13, generalised).
    pub fn actuation_jacobian_into(
        &self,
        lengths: &[f64],
        reference: Reference,
        coords: Coordinates,
        tolerance: f64,
        out: &mut [f64],
    ) -> Result<()> {
        let mut q = vec![0.0; self.n_config()];
        self.configuration_impl(lengths, reference, coords, tolerance, &mut q, Some(out))
    }

    /// The complete Jacobian from tendon velocities to the twist of a point (6 × n_tendons,
    /// row-major): eq (53), (55) corrected per ERRATA E14, i.e. jacobian(q) · ∂q/∂lengths.
    /// Evaluated in curvature coordinates (torsion-free) so it is defined at κ = 0; in the
    /// paper convention the pose is not differentiable in the lengths at κ = 0 (E17.2).
    pub fn tendon_jacobian_into(
        &self,
        lengths: &[f64],
        point: Point,
        kind: JacobianKind,
        reference: Reference,
        tolerance: f64,
        out: &mut [f64],
    ) -> Result<()> {
        let coords = match self.convention() {
            Convention::TorsionFree => Coordinates::Curvature,
            Convention::Paper => Coordinates::KappaPhi,
        };
        let (nq, nt) = (self.n_config(), self.n_tendons());
        let mut q = vec![0.0; nq];
        let mut ja = vec![0.0; nq * nt];
        self.configuration_impl(lengths, reference, coords, tolerance, &mut q, Some(&mut ja))?;
        let mut jc = vec![0.0; 6 * nq];
        self.jacobian_into(&q, coords, point, kind, &mut jc)?;
        let prod = DMatrix::from_row_slice(6, nq, &jc) * DMatrix::from_row_slice(nq, nt, &ja);
        for r in 0..6 {
            for c in 0..nt {
                out[r * nt + c] = prod[(r, c)];
            }
        }
        // a finite ∂q/∂L times the twist Jacobian may still overflow: column c is tendon c
        check_derivative(out, nt, |_, c| {
            (0..self.n_segments())
                .find(|&i| self.tendon_range(i).contains(&c))
                .unwrap_or(0)
        })
    }

    /// The shared body of `configuration_into`, `actuation_jacobian_into` and
    /// `tendon_jacobian_into`: solves the chain, writes q and, when `jac` is given, ∂q/∂L.
    /// A refusal of the lengths carries a hint when another reading of them fits (the other
    /// reference, or displacements instead of lengths).
    fn configuration_impl(
        &self,
        lengths: &[f64],
        reference: Reference,
        coords: Coordinates,
        tolerance: f64,
        q_out: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> Result<()> {
        let hinted = |e: Error| self.with_length_hint(e, lengths, reference, tolerance);
        self.check_lengths(lengths).map_err(hinted)?;
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::Domain {
                arg: "tolerance",
                reason: format!("must be a finite positive number, got {tolerance}"),
            });
        }
        let (m, nt) = (self.n_segments(), self.n_tendons());
        // d(κx, κy)/dL as a dense 2m × nt matrix
        let mut dq = jac.as_ref().map(|_| DMatrix::<f64>::zeros(2 * m, nt));
        let qc = self
            .solve_chain(lengths, reference, tolerance, dq.as_mut())
            .map_err(hinted)?;
        self.write_configuration(&qc, coords, q_out);
        if let (Some(out), Some(dq)) = (jac, dq) {
            self.write_actuation_jacobian(&qc, &dq, coords, out)?;
        }
        Ok(())
    }

    /// Curvature-coordinate solution [κx1, κy1, …] of the whole chain, segment by segment
    /// from the base; fills `dq` (2m × nt) with d(κx, κy)/dL when given.
    fn solve_chain(
        &self,
        lengths: &[f64],
        reference: Reference,
        tolerance: f64,
        mut dq: Option<&mut DMatrix<f64>>,
    ) -> Result<Vec<f64>> {
        let (m, nt) = (self.n_segments(), self.n_tendons());
        let mut qc = vec![0.0; 2 * m];
        for i in 0..m {
            let range = self.tendon_range(i);
            let n = range.len();
            let mut own: Vec<f64> = lengths[range.clone()].to_vec();
            // base reference: remove the passages through the proximal segments (S10)
            let mut d_prox = DMatrix::<f64>::zeros(n, 2 * m);
            if reference == Reference::Base {
                self.remove_proximal(i, &qc, &mut own, &mut d_prox)?;
            }
            let mut local = vec![0.0; 2 * n];
            let want = dq.is_some();
            let (kx, ky) = self.solve_segment(
                i,
                &own,
                tolerance,
                if want { Some(&mut local) } else { None },
            )?;
            qc[2 * i] = kx;
            qc[2 * i + 1] = ky;
            if let Some(dq) = dq.as_deref_mut() {
                let ja = DMatrix::from_row_slice(2, n, &local);
                // d(own)/dL = E_i − D_prox · dq (proximal rows already final)
                let mut d_own = DMatrix::<f64>::zeros(n, nt);
                for j in 0..n {
                    d_own[(j, range.start + j)] = 1.0;
                }
                if reference == Reference::Base && i > 0 {
                    d_own -= &d_prox * &*dq;
                }
                let rows = ja * d_own;
                dq.rows_mut(2 * i, 2).copy_from(&rows);
            }
        }
        Ok(qc)
    }

    /// Subtracts from the base-referenced lengths `own` of segment i's tendons their passages
    /// through the proximal segments (solved already, in `qc`), and writes the gradients of
    /// those passages with respect to the proximal (κx, κy) into `d_prox` (n × 2m).
    fn remove_proximal(
        &self,
        i: usize,
        qc: &[f64],
        own: &mut [f64],
        d_prox: &mut DMatrix<f64>,
    ) -> Result<()> {
        let segs = self.segments();
        let owner = &segs[i];
        for (k, seg) in segs.iter().enumerate().take(i) {
            let arc = Arc::from_pair(
                qc[2 * k],
                qc[2 * k + 1],
                Coordinates::Curvature,
                seg.length(),
            );
            for (j, &dir) in owner.tendon_directions().iter().enumerate() {
                let (len, d) = passage(seg, &arc, owner.tendon_radius(), dir);
                own[j] -= len;
                d_prox[(j, 2 * k)] = d[0];
                d_prox[(j, 2 * k + 1)] = d[1];
            }
        }
        match own.iter().position(|&l| l <= 0.0) {
            None => Ok(()),
            Some(j) => Err(Error::Infeasible {
                arg: "lengths",
                segment: i + 1,
                reason: format!(
                    "tendon {} is shorter than its path through the proximal segments",
                    j + 1
                ),
            }),
        }
    }

    /// Writes the curvature-coordinate solution `qc` to `q_out` in `coords`.
    fn write_configuration(&self, qc: &[f64], coords: Coordinates, q_out: &mut [f64]) {
        for (i, seg) in self.segments().iter().enumerate() {
            let (kx, ky) = (qc[2 * i], qc[2 * i + 1]);
            match coords {
                Coordinates::Curvature => {
                    q_out[2 * i] = kx;
                    q_out[2 * i + 1] = ky;
                }
                Coordinates::KappaPhi => {
                    let kappa = kx.hypot(ky);
                    // Below round-off level (κR ≤ 1e-12) the bending direction is noise:
                    // report a straight segment with φ = 0 (ERRATA E4, C.5).
                    if kappa * seg.tendon_radius() <= STRAIGHT_BELOW {
                        q_out[2 * i] = 0.0;
                        q_out[2 * i + 1] = 0.0;
                    } else {
                        q_out[2 * i] = kappa;
                        q_out[2 * i + 1] = crate::model::phi_of(kx, ky);
                    }
                }
            }
        }
    }

    /// Writes ∂q/∂L (2m × nt, row-major) in `coords` from d(κx, κy)/dL.
    fn write_actuation_jacobian(
        &self,
        qc: &[f64],
        dq: &DMatrix<f64>,
        coords: Coordinates,
        out: &mut [f64],
    ) -> Result<()> {
        let nt = self.n_tendons();
        for (i, seg) in self.segments().iter().enumerate() {
            let (kx, ky) = (qc[2 * i], qc[2 * i + 1]);
            let k2 = kx * kx + ky * ky;
            if coords == Coordinates::KappaPhi && k2.sqrt() * seg.tendon_radius() <= STRAIGHT_BELOW
            {
                return Err(Error::Domain {
                    arg: "lengths",
                    reason: format!(
                        "segment {} is straight, where φ is undefined and ∂φ/∂l is \
                         unbounded (ERRATA S1); use coordinates='curvature'",
                        i + 1
                    ),
                });
            }
            for col in 0..nt {
                let (ax, ay) = (dq[(2 * i, col)], dq[(2 * i + 1, col)]);
                let (r0, r1) = match coords {
                    Coordinates::Curvature => (ax, ay),
                    Coordinates::KappaPhi => {
                        let kappa = k2.sqrt();
                        ((kx * ax + ky * ay) / kappa, (kx * ay - ky * ax) / k2)
                    }
                };
                out[2 * i * nt + col] = r0;
                out[(2 * i + 1) * nt + col] = r1;
            }
        }
        // finite per segment, the chain rule through the proximal segments may overflow
        check_derivative(out, nt, |r, _| r / 2)
    }

    /// Base-referenced tendon lengths of the straight robot (m): Σ_{k ≤ i} ℓ_k for the
    /// tendons of segment i (arcs and chords alike).
    pub fn straight_tendon_lengths(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.n_tendons());
        let mut s = 0.0;
        for seg in self.segments() {
            s += seg.length();
            out.extend(std::iter::repeat_n(s, seg.n_tendons()));
        }
        out
    }

    /// A refusal of `lengths` with a hint appended when another reading fits: the other
    /// reference, or displacements from the straight robot (near zero or negative values).
    fn with_length_hint(
        &self,
        e: Error,
        lengths: &[f64],
        reference: Reference,
        tolerance: f64,
    ) -> Error {
        let hint = match &e {
            Error::Infeasible { .. } | Error::Domain { arg: "lengths", .. } => {
                self.length_hint(lengths, reference, tolerance)
            }
            _ => None,
        };
        match (e, hint) {
            (
                Error::Infeasible {
                    arg,
                    segment,
                    reason,
                },
                Some(h),
            ) => Error::Infeasible {
                arg,
                segment,
                reason: format!("{reason}. Hint: {h}"),
            },
            (Error::Domain { arg, reason }, Some(h)) => Error::Domain {
                arg,
                reason: format!("{reason}. Hint: {h}"),
            },
            (e, _) => e,
        }
    }

    /// Which other reading of refused `lengths` fits, tried by solving it (see
    /// [`Robot::with_length_hint`]).
    fn length_hint(&self, lengths: &[f64], reference: Reference, tolerance: f64) -> Option<String> {
        if !(tolerance.is_finite() && tolerance > 0.0) || lengths.iter().any(|l| !l.is_finite()) {
            return None;
        }
        let fits = |l: &[f64], r: Reference| {
            l.iter().all(|&v| v > 0.0) && self.solve_chain(l, r, tolerance, None).is_ok()
        };
        match reference {
            Reference::Segment if fits(lengths, Reference::Base) => {
                return Some(
                    "these look like base-referenced lengths (from the base disk, as IK, the \
                     planner and MuJoCo report them): pass reference='base'"
                        .into(),
                )
            }
            Reference::Base if fits(lengths, Reference::Segment) => {
                return Some(
                    "these look like segment-referenced lengths (each tendon inside its own \
                     segment): pass reference='segment'"
                        .into(),
                )
            }
            _ => {}
        }
        let straight = self.straight_tendon_lengths();
        let shifted: Vec<f64> = lengths.iter().zip(&straight).map(|(d, s)| d + s).collect();
        // every tendon far shorter than its own segment: no physical length is
        let own_lengths = (0..self.n_segments()).flat_map(|i| {
            std::iter::repeat_n(self.segments()[i].length(), self.tendon_range(i).len())
        });
        let tiny = lengths
            .iter()
            .zip(own_lengths)
            .all(|(l, own)| l.abs() < 0.5 * own);
        let negative = lengths.iter().any(|&l| l <= 0.0);
        if fits(&shifted, Reference::Base) || tiny || negative {
            return Some(
                "these look like tendon displacements from the straight robot (near zero or \
                 negative), not lengths: use Robot.configuration_from_displacements"
                    .into(),
            );
        }
        None
    }
}

/// The segments whose tendons pass through segment k of m: its own, and with the base
/// reference every distal one too.
fn owners(reference: Reference, k: usize, m: usize) -> std::ops::Range<usize> {
    match reference {
        Reference::Segment => k..k + 1,
        Reference::Base => k..m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Convention;

    fn robot(disks: Option<usize>) -> Robot {
        let segs = (0..3)
            .map(|_| Segment::new(0.2, 0.015, None, disks, None, None).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    fn reason(e: Error) -> String {
        e.to_string()
    }

    /// The lengths' own loop (factors per segment, no gradients) gives the sums of the
    /// passages of [`passage`] bit for bit, and refuses what they refuse, with the same error.
    #[test]
    fn lengths_equal_the_summed_passages() {
        let cases: [(&[f64], Coordinates); 4] = [
            (&[4.0, 0.3, 6.0, -1.0, 5.0, 2.5], Coordinates::KappaPhi),
            (&[2.0, -3.0, 0.0, 0.0, -4.5, 1.5], Coordinates::Curvature),
            (&[0.0; 6], Coordinates::KappaPhi),
            (&[1e-9, 2.0, 30.0, 0.5, 7.0, -3.0], Coordinates::KappaPhi),
        ];
        for disks in [None, Some(10), Some(1)] {
            let r = robot(disks);
            for (q, coords) in cases {
                for reference in [Reference::Base, Reference::Segment] {
                    let mut fast = vec![0.0; 9];
                    let got = r.tendon_lengths_into(q, coords, reference, &mut fast);
                    let mut summed = vec![0.0; 9];
                    let want = r.for_each_passage(q, coords, reference, |row, _, _, len, _| {
                        summed[row] += len
                    });
                    match (got, want) {
                        (Ok(()), Ok(())) => {
                            let bits =
                                |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                            assert_eq!(bits(&fast), bits(&summed), "{disks:?} {q:?}");
                        }
                        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                        (a, b) => panic!("{disks:?} {q:?}: {a:?} vs {b:?}"),
                    }
                }
            }
        }
    }

    #[test]
    fn refused_lengths_hint_at_the_reading_that_fits() {
        let r = robot(None);
        let q = [4.0, 0.3, 6.0, -1.0, 5.0, 2.5];
        let (mut base, mut own) = (vec![0.0; 9], vec![0.0; 9]);
        r.tendon_lengths_into(&q, Coordinates::KappaPhi, Reference::Base, &mut base)
            .unwrap();
        r.tendon_lengths_into(&q, Coordinates::KappaPhi, Reference::Segment, &mut own)
            .unwrap();
        let mut out = vec![0.0; 6];
        let c = Coordinates::KappaPhi;
        let e = r.configuration_into(&base, Reference::Segment, c, 1e-6, &mut out);
        assert!(reason(e.unwrap_err()).contains("pass reference='base'"));
        let e = r.configuration_into(&own, Reference::Base, c, 1e-6, &mut out);
        assert!(reason(e.unwrap_err()).contains("pass reference='segment'"));
        let disp: Vec<f64> = base
            .iter()
            .zip(r.straight_tendon_lengths())
            .map(|(l, s)| l - s)
            .collect();
        for reference in [Reference::Base, Reference::Segment] {
            let e = r.configuration_into(&disp, reference, c, 1e-6, &mut out);
            assert!(reason(e.unwrap_err()).contains("configuration_from_displacements"));
        }
        // displacements shifted by the straight lengths are the base lengths again
        let back: Vec<f64> = disp
            .iter()
            .zip(r.straight_tendon_lengths())
            .map(|(d, s)| d + s)
            .collect();
        r.configuration_into(&back, Reference::Base, c, 1e-6, &mut out)
            .unwrap();
        assert!(out.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9));
    }

    #[test]
    fn chord_lengths_on_arcs_suggest_disks() {
        let (arcs, disks) = (robot(None), robot(Some(10)));
        let q = [6.0, 0.4, 4.0, -2.0, 3.0, 1.0];
        let mut chords = vec![0.0; 9];
        disks
            .tendon_lengths_into(&q, Coordinates::KappaPhi, Reference::Base, &mut chords)
            .unwrap();
        let mut out = vec![0.0; 6];
        let e = arcs
            .configuration_into(
                &chords,
                Reference::Base,
                Coordinates::KappaPhi,
                1e-6,
                &mut out,
            )
            .unwrap_err();
        let msg = reason(e);
        assert!(
            msg.contains("Segment(disks=n)") && msg.contains("tolerance="),
            "{msg}"
        );
        assert!(!msg.contains("S8"));
    }
}

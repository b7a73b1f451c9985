//! Lane-wise `libm::sincos` (musl's / FreeBSD's kernels and Cody–Waite reduction), operation
//! for operation, so each lane is bit-identical to the scalar call. Covers |x| < 2²⁰·π/2 (the
//! reduction's medium range); callers send larger arguments to the scalar code.

use super::{any, V};
use pulp::Simd;

/// |x| below this (high word 0x413921fb) is in the medium reduction range.
pub(crate) const MEDIUM_LIMIT: f64 = f64::from_bits(0x4139_21fb_0000_0000);

/// The smallest f64 whose high word exceeds `hi`: |x| < bound(hi) ⇔ high word of |x| ≤ hi.
const fn bound(hi: u64) -> f64 {
    f64::from_bits((hi + 1) << 32)
}

// libm's constants, by bit pattern
const TO_INT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = f64::from_bits(0x3fe45f30_6dc9c883);
const PIO2_1: f64 = f64::from_bits(0x3ff921fb_54400000);
const PIO2_1T: f64 = f64::from_bits(0x3dd0b461_1a626331);
const PIO2_2: f64 = f64::from_bits(0x3dd0b461_1a600000);
const PIO2_2T: f64 = f64::from_bits(0x3ba3198a_2e037073);
const PIO2_3: f64 = f64::from_bits(0x3ba3198a_2e000000);
const PIO2_3T: f64 = f64::from_bits(0x397b839a_252049c1);

const S1: f64 = f64::from_bits(0xbfc55555_55555549);
const S2: f64 = f64::from_bits(0x3f811111_1110f8a6);
const S3: f64 = f64::from_bits(0xbf2a01a0_19c161d5);
const S4: f64 = f64::from_bits(0x3ec71de3_57b1fe7d);
const S5: f64 = f64::from_bits(0xbe5ae5e6_8a2b9ceb);
const S6: f64 = f64::from_bits(0x3de5d93a_5acfd57c);
const C1: f64 = f64::from_bits(0x3fa55555_5555554c);
const C2: f64 = f64::from_bits(0xbf56c16c_16c15177);
const C3: f64 = f64::from_bits(0x3efa01a0_19cb1590);
const C4: f64 = f64::from_bits(0xbe927e4f_809c52ad);
const C5: f64 = f64::from_bits(0x3e21ee9e_bdb4b1c4);
const C6: f64 = f64::from_bits(0xbda8fae9_be8838d4);

/// libm's k_cos(x, y).
#[inline(always)]
fn k_cos<S: Simd>(x: V<S>, y: V<S>) -> V<S> {
    let z = x * x;
    let w = z * z;
    let r = z * ((z * ((z * C3) + C2)) + C1) + w * w * ((z * ((z * C6) + C5)) + C4);
    let hz = z * 0.5;
    let w = V::splat(x.0, 1.0) - hz;
    w + (((V::splat(x.0, 1.0) - w) - hz) + (z * r - x * y))
}

/// libm's k_cos(x, 0) for finite x: there x·0 = ±0 and z·r − (±0) = z·r exactly (z·r = +0
/// when x = ±0), so the term is dropped.
#[inline(always)]
fn k_cos0<S: Simd>(x: V<S>) -> V<S> {
    let z = x * x;
    let w = z * z;
    let r = z * ((z * ((z * C3) + C2)) + C1) + w * w * ((z * ((z * C6) + C5)) + C4);
    let hz = z * 0.5;
    let w = V::splat(x.0, 1.0) - hz;
    w + (((V::splat(x.0, 1.0) - w) - hz) + z * r)
}

/// libm's k_sin(x, y, iy) for both iy: (iy = 0, iy = 1).
#[inline(always)]
fn k_sin_poly<S: Simd>(x: V<S>) -> (V<S>, V<S>, V<S>) {
    let z = x * x;
    let w = z * z;
    let r = ((z * ((z * S4) + S3)) + S2) + z * w * ((z * S6) + S5);
    (z, z * x, r)
}

/// One Cody–Waite round: r = t − f_n·p, w = f_n·pt − ((t − r) − f_n·p), y0 = r − w.
#[inline(always)]
fn round<S: Simd>(t: V<S>, f_n: V<S>, p: f64, pt: f64) -> (V<S>, V<S>, V<S>) {
    let w = f_n * p;
    let r = t - w;
    let w = f_n * pt - ((t - r) - w);
    (r, w, r - w)
}

/// libm's rem_pio2 for π/4 < |x| < 2²⁰·π/2: (f_n, y0, y1) with x ≈ f_n·π/2 + y0 + y1.
#[inline(always)]
fn rem_pio2<S: Simd>(x: V<S>) -> (V<S>, V<S>, V<S>) {
    let s = x.0;
    let ax = x.abs();
    let b = |hi: u64| V::splat(s, bound(hi));
    let eq = |hi: u64| s.and_m64s(V::splat(s, bound(hi - 1)).le(ax), ax.lt(b(hi)));
    // |x| ≤ 9π/4: x − k·π/2 with k from thresholds, one round, except near π/2, π, 3π/2, 2π
    let special = ax.lt(b(0x401c_463b));
    let near = s.or_m64s(
        s.or_m64s(eq(0x3ff9_21fb), eq(0x4009_21fb)),
        s.or_m64s(eq(0x4012_d97c), eq(0x4019_21fb)),
    );
    let medium = s.or_m64s(s.not_m64s(special), near);
    let k = V::select(
        ax.lt(b(0x4002_d97c)),
        V::splat(s, 1.0),
        V::select(
            ax.lt(b(0x400f_6a7a)),
            V::splat(s, 2.0),
            V::select(ax.lt(b(0x4015_fdbc)), V::splat(s, 3.0), V::splat(s, 4.0)),
        ),
    );
    let k = V::select(x.lt(V::splat(s, 0.0)), -k, k);
    let f_n = (x * INV_PIO2 + TO_INT) - TO_INT;
    let f_n = V::select(medium, f_n, k);
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T;
    let mut y0 = r - w;
    // 2nd / 3rd rounds where the exponent of y0 fell by more than 16 / 49 below that of x
    let px = ax.and_bits(0x7ff0_0000_0000_0000);
    let again = s.and_m64s(
        medium,
        y0.abs().lt(px * f64::from_bits(0x3ef0_0000_0000_0000)),
    );
    if any(s, again) {
        let (r2, w2, y2) = round(r, f_n, PIO2_2, PIO2_2T);
        let third = s.and_m64s(
            again,
            y2.abs().lt(px * f64::from_bits(0x3ce0_0000_0000_0000)),
        );
        let (r2, w2, y2) = if any(s, third) {
            let (r3, w3, y3) = round(r2, f_n, PIO2_3, PIO2_3T);
            (
                V::select(third, r3, r2),
                V::select(third, w3, w2),
                V::select(third, y3, y2),
            )
        } else {
            (r2, w2, y2)
        };
        r = V::select(again, r2, r);
        w = V::select(again, w2, w);
        y0 = V::select(again, y2, y0);
    }
    let y1 = (r - y0) - w;
    (f_n, y0, y1)
}

/// libm's k_sin(x, 0, 0) and k_cos(x, 0), for 2⁻²⁷·√2 ≤ |x| ≤ π/4.
#[inline(always)]
fn sincos_small<S: Simd>(x: V<S>) -> (V<S>, V<S>) {
    let (z, v, r) = k_sin_poly(x);
    (x + v * ((z * r) + S1), k_cos0(x))
}

/// `libm::sincos(x)`, bit for bit, with its |x| ≤ π/4 branch inlined (the one-lane instance
/// of the lane kernels; the single calls' angles φ/4 and, for κℓ ≤ π/2, κℓ/2 take it);
/// other x call libm.
#[inline(always)]
pub(crate) fn sincos_f64(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax < bound(0x3fe9_21fb) {
        if ax < f64::from_bits(0x3e46_a09e_0000_0000) {
            return (x, 1.0);
        }
        let (sn, cs) = sincos_small(V::splat(pulp::Scalar::new(), x));
        return (sn.1, cs.1);
    }
    libm::sincos(x)
}

/// Lane-wise `libm::sincos(x)` for |x| < [`MEDIUM_LIMIT`]: (sin x, cos x).
#[inline(always)]
pub(crate) fn sincos<S: Simd>(x: V<S>) -> (V<S>, V<S>) {
    let s = x.0;
    let ax = x.abs();
    let zero = V::splat(s, 0.0);
    let small = ax.lt(V::splat(s, bound(0x3fe9_21fb)));
    let tiny = ax.lt(V::splat(s, f64::from_bits(0x3e46_a09e_0000_0000)));
    if !any(s, s.not_m64s(small)) {
        // |x| ≤ π/4 in every lane: the kernels with y = 0, no reduction
        let (sn, cs) = sincos_small(x);
        return (
            V::select(tiny, x, sn),
            V::select(tiny, V::splat(s, 1.0), cs),
        );
    }
    let (f_n, y0, y1) = rem_pio2(x);
    let (f_n, y0, y1) = (
        V::select(small, zero, f_n),
        V::select(small, x, y0),
        V::select(small, zero, y1),
    );
    let (z, v, r) = k_sin_poly(y0);
    let sin0 = y0 + v * ((z * r) + S1);
    let sin1 = y0 - ((z * (y1 * 0.5 - v * r) - y1) - v * S1);
    let sn = V::select(small, sin0, sin1);
    let cs = k_cos(y0, y1);
    // quadrant n & 3 from the low bits of f_n + 1.5·2⁵²
    let n = f_n + TO_INT;
    let (odd, high) = (n.any_bits(1), n.any_bits(2));
    let (sn, cs) = (V::select(odd, cs, sn), V::select(odd, -sn, cs));
    let (sn, cs) = (V::select(high, -sn, sn), V::select(high, -cs, cs));
    // |x| < 2⁻²⁷·√2: (x, 1)
    (
        V::select(tiny, x, sn),
        V::select(tiny, V::splat(s, 1.0), cs),
    )
}

/// Lane-wise `crate::model::sincos_phi`: for |φ| ≤ π, sincos(φ/4) and two double-angle steps,
/// else sincos(φ). |φ| < [`MEDIUM_LIMIT`].
#[inline(always)]
pub(crate) fn sincos_phi<S: Simd>(phi: V<S>) -> (V<S>, V<S>) {
    let quarter = phi.abs().le(V::splat(phi.0, std::f64::consts::PI));
    let (s, c) = sincos(V::select(quarter, phi * 0.25, phi));
    let (s2, c2) = ((s * 2.0) * c, (c - s) * (c + s));
    let (s2, c2) = ((s2 * 2.0) * c2, (c2 - s2) * (c2 + s2));
    (V::select(quarter, s2, s), V::select(quarter, c2, c))
}

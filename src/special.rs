//! Smooth special functions used by the constant-curvature formulas.
//!
//! The paper's closed forms divide by κ or κ² (eqs 10, 15, 46, 47, 49). ERRATA E3: they give NaN
//! at κ = 0 and lose all accuracy for small κ. Every quotient below is written so that it is
//! evaluated without cancellation: a product of sines, or a Taylor series below a cut-off.

/// sin(x)/x, with sinc(0) = 1. No cancellation: sin is accurate to one ulp everywhere.
#[inline]
pub fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        x.sin() / x
    }
}

/// Taylor cut-off for the cancelling quotients. With the term counts below the truncation
/// error at |x| = 1 is below 1e-17 relative, and the direct form beyond loses at most one digit.
const SERIES_CUTOFF: f64 = 1.0;

/// (t − sin t)/t³ (ERRATA E3: the "(κℓ − sin t)/κ²" term of (49), with ℓ² factored out).
#[inline]
pub fn t_minus_sin_over_t3(t: f64) -> f64 {
    if t.abs() < SERIES_CUTOFF {
        t_minus_sin_over_t3_series(t * t)
    } else {
        (t - t.sin()) / (t * t * t)
    }
}

/// (t − sin t)/t³ from sinc t, computed by the caller anyway: the series below the cut-off,
/// (1 − sinc t)/t² beyond it (sinc ≤ 0.85 there, so no cancellation). No trig call.
#[inline]
pub fn t_minus_sin_over_t3_with_sinc(t: f64, sinc: f64) -> f64 {
    if t.abs() < SERIES_CUTOFF {
        t_minus_sin_over_t3_series(t * t)
    } else {
        (1.0 - sinc) / (t * t)
    }
}

/// Σ_k (−1)^k x^k / (2k+3)!, k = 0..9: the coefficients of (t − sin t)/t³ in x = t².
pub(crate) const T_MINUS_SIN_SERIES: [f64; 10] = [
    1.0 / 6.0,
    -1.0 / 120.0,
    1.0 / 5040.0,
    -1.0 / 362_880.0,
    1.0 / 39_916_800.0,
    -1.0 / 6_227_020_800.0,
    1.0 / 1_307_674_368_000.0,
    -1.0 / 355_687_428_096_000.0,
    1.0 / 121_645_100_408_832_000.0,
    -1.0 / 51_090_942_171_709_440_000.0,
];

/// [`T_MINUS_SIN_SERIES`] at x = t² < 1, in Estrin's form (a short dependency chain instead of
/// Horner's ten serial steps).
#[inline]
fn t_minus_sin_over_t3_series(x: f64) -> f64 {
    const C: [f64; 10] = T_MINUS_SIN_SERIES;
    let (x2, x4) = (x * x, x * x * (x * x));
    let p01 = C[0] + C[1] * x;
    let p23 = C[2] + C[3] * x;
    let p45 = C[4] + C[5] * x;
    let p67 = C[6] + C[7] * x;
    let p89 = C[8] + C[9] * x;
    (p01 + x2 * p23) + x4 * ((p45 + x2 * p67) + x4 * p89)
}

/// (x cos x − sin x)/x³ = sinc′(x)/x, used by the derivative of the disk (chord) law.
#[inline]
pub fn sinc_prime_over_x(x: f64) -> f64 {
    if x.abs() < SERIES_CUTOFF {
        // Σ_{k≥1} (−1)^k 2k/(2k+1)! x^{2k−2}
        const C: [f64; 10] = [
            -2.0 / 6.0,
            4.0 / 120.0,
            -6.0 / 5040.0,
            8.0 / 362_880.0,
            -10.0 / 39_916_800.0,
            12.0 / 6_227_020_800.0,
            -14.0 / 1_307_674_368_000.0,
            16.0 / 355_687_428_096_000.0,
            -18.0 / 121_645_100_408_832_000.0,
            20.0 / 51_090_942_171_709_440_000.0,
        ];
        horner(&C, x * x)
    } else {
        (x * x.cos() - x.sin()) / (x * x * x)
    }
}

/// atan(w)/w, with value 1 at w = 0 (no cancellation).
#[inline]
pub fn atanc(w: f64) -> f64 {
    if w == 0.0 {
        1.0
    } else {
        w.atan() / w
    }
}

/// (w/(1+w²) − atan w)/w³ = (atan(w)/w)′/w, for the inverse of the disk law.
#[inline]
pub fn atanc_prime_over_w(w: f64) -> f64 {
    if w.abs() < 0.5 {
        // Σ_{k≥1} (−1)^k 2k/(2k+1) w^{2k−2}; at |w| = 0.5 the 40th term is < 1e-23.
        let w2 = w * w;
        let mut sum = 0.0;
        let mut pow = 1.0;
        for k in 1..=40 {
            let kf = k as f64;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * 2.0 * kf / (2.0 * kf + 1.0) * pow;
            pow *= w2;
        }
        sum
    } else {
        (w / (1.0 + w * w) - w.atan()) / (w * w * w)
    }
}

#[inline]
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 − cos t and t − sin t by long series in f64 at moderate t are exact enough to compare
    /// against the direct forms where those do not cancel; near the cut-off both sides agree.
    #[test]
    fn series_and_direct_forms_agree_at_cutoff() {
        for &x in &[0.999_999f64, 1.0, 1.000_001] {
            let direct = (x - f64::sin(x)) / (x * x * x);
            assert!((t_minus_sin_over_t3(x) - direct).abs() < 1e-15);
            let direct = (x * x.cos() - x.sin()) / (x * x * x);
            assert!((sinc_prime_over_x(x) - direct).abs() < 1e-15);
        }
        for &w in &[0.499_999f64, 0.5, 0.500_001] {
            let direct = (w / (1.0 + w * w) - w.atan()) / (w * w * w);
            assert!((atanc_prime_over_w(w) - direct).abs() < 1e-14);
        }
    }

    /// The sinc-based form and the Estrin series agree with the direct and Horner forms.
    #[test]
    fn t_minus_sin_forms_agree() {
        for &t in &[
            0.0f64, 1e-5, 0.3, 0.7, 0.999_999, 1.0, 1.3, 3.0, 6.2, 40.0, -0.5, -2.0,
        ] {
            let sinc = sinc(t);
            let a = t_minus_sin_over_t3(t);
            let b = t_minus_sin_over_t3_with_sinc(t, sinc);
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * a.abs(),
                "t = {t}: {a} vs {b}"
            );
            if t.abs() >= 0.3 {
                // the direct form loses about 6ε/t² relative here
                let direct = (t - t.sin()) / (t * t * t);
                assert!((a - direct).abs() < 1e-13 * a.abs(), "t = {t}");
            } else {
                let two_terms = 1.0 / 6.0 - t * t / 120.0;
                assert!((a - two_terms).abs() < 1e-5 * t.powi(4) + 1e-17, "t = {t}");
            }
        }
    }

    #[test]
    fn limits_at_zero() {
        assert_eq!(sinc(0.0), 1.0);
        assert_eq!(t_minus_sin_over_t3(0.0), 1.0 / 6.0);
        assert_eq!(sinc_prime_over_x(0.0), -1.0 / 3.0);
        assert_eq!(atanc(0.0), 1.0);
        assert_eq!(atanc_prime_over_w(0.0), -2.0 / 3.0);
        assert_eq!(sinc(1e-300), 1.0);
    }

    /// Finite-difference check of the derivative identities the tendon maps rely on.
    #[test]
    fn derivative_identities() {
        for &x in &[1e-3f64, 0.3, 0.9, 1.2, 2.5] {
            let h = 1e-6;
            let d_sinc = (sinc(x + h) - sinc(x - h)) / (2.0 * h);
            assert!((d_sinc / x - sinc_prime_over_x(x)).abs() < 1e-7);
            let d_atanc = (atanc(x + h) - atanc(x - h)) / (2.0 * h);
            assert!((d_atanc / x - atanc_prime_over_w(x)).abs() < 1e-7);
        }
    }
}

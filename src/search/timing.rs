//! The time law: every edge of the path is traversed rest to rest by the quintic
//! s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/T_e), whose largest rate is ṡ = 15/(8 T_e), so the
//! geometry stays the certified polyline. T_e is the shortest duration within
//! `max_curvature_rate` (|κ̇_j| = |δ_j| ṡ) and, when given, `max_tip_speed` (the tip moves
//! at most at D·ṡ, D the certificate's displacement bound of the edge). The motion is
//! sampled every dt, each edge's duration rounded up to a whole number of samples so that
//! every waypoint is a sample. No backbone point moves more than `max_sample_step` between
//! two samples (by the certificate's displacement bound D of the edge: a sample interval
//! covers at most ṡ_max·dt = 15/(8k) of an edge sampled k times): the default dt is the
//! largest that keeps it at the fastest edge; with a given dt, an edge whose k = ⌈T_e/dt⌉
//! samples would move farther gets k = ⌈15 D/(8 · max_sample_step)⌉ instead (it is slowed
//! down, which keeps every rate limit).

use super::certify::{lerp, Certifier};
use super::PlanToOptions;

/// Peak rate of the quintic, 15/8 (per unit τ).
const PEAK: f64 = 15.0 / 8.0;

/// Most samples of one plan: a guard on memory (a user dt far below the motion's duration).
pub(crate) const MAX_SAMPLES: usize = 2_000_000;

/// The sampled motion.
pub(crate) struct Timed {
    pub t: Vec<f64>,
    /// T × 2m, curvature-vector coordinates.
    pub q: Vec<f64>,
    pub dt: f64,
    /// Largest displacement bound of any backbone point between two samples (m).
    pub max_step: f64,
    /// The time at which the motion starts each edge of the path (s).
    pub edge_start: Vec<f64>,
}

fn quintic(tau: f64) -> f64 {
    tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
}

/// The shortest duration of edge a → b (s) under the rate and speed limits.
fn duration(cert: &Certifier, a: &[f64], b: &[f64], opt: &PlanToOptions) -> f64 {
    let rate = (0..a.len() / 2)
        .map(|j| (b[2 * j] - a[2 * j]).hypot(b[2 * j + 1] - a[2 * j + 1]))
        .fold(0.0, f64::max);
    let mut t = PEAK * rate / opt.max_curvature_rate;
    if let Some(v) = opt.max_tip_speed {
        t = t.max(PEAK * cert.distance(a, b) / v);
    }
    t
}

/// The samples of the path (see the module documentation); Err names `dt` when the motion
/// would take more than [`MAX_SAMPLES`] samples.
pub(crate) fn parametrise(
    cert: &Certifier,
    path: &[Vec<f64>],
    opt: &PlanToOptions,
) -> Result<Timed, String> {
    let n = path[0].len();
    let edges: Vec<(f64, f64)> = path
        .windows(2)
        .map(|w| {
            (
                duration(cert, &w[0], &w[1], opt),
                cert.distance(&w[0], &w[1]),
            )
        })
        .filter(|e| e.1 > 0.0)
        .collect();
    let speed = edges.iter().map(|&(t, d)| PEAK * d / t).fold(0.0, f64::max);
    let dt = opt.dt.unwrap_or(if speed > 0.0 {
        opt.max_sample_step / speed
    } else {
        1.0
    });
    let count = |te: f64, d: f64| {
        let k = (te / dt)
            .ceil()
            .max((PEAK * d / opt.max_sample_step).ceil());
        k.clamp(1.0, MAX_SAMPLES as f64) as usize
    };
    let samples: usize = 1 + edges.iter().map(|e| count(e.0, e.1)).sum::<usize>();
    if samples > MAX_SAMPLES {
        return Err(format!(
            "the motion would take {samples} samples of dt = {dt:e} s, more than {MAX_SAMPLES} \
             (a larger dt or max_sample_step)"
        ));
    }
    let mut q = Vec::with_capacity(samples * n);
    q.extend_from_slice(&path[0]);
    let mut buf = vec![0.0; n];
    let mut max_step: f64 = 0.0;
    let mut edge_start = Vec::with_capacity(path.len().saturating_sub(1));
    for w in path.windows(2) {
        edge_start.push((q.len() / n - 1) as f64 * dt);
        let (te, d) = (
            duration(cert, &w[0], &w[1], opt),
            cert.distance(&w[0], &w[1]),
        );
        if d <= 0.0 {
            continue;
        }
        let k = count(te, d);
        let mut prev = 0.0;
        for s in 1..=k {
            let lam = if s == k {
                1.0
            } else {
                quintic(s as f64 / k as f64)
            };
            max_step = max_step.max(d * (lam - prev));
            prev = lam;
            if s == k {
                // the waypoint itself, bit for bit (the goal configuration at the end)
                q.extend_from_slice(&w[1]);
            } else {
                lerp(&w[0], &w[1], lam, &mut buf);
                q.extend_from_slice(&buf);
            }
        }
    }
    let t_len = q.len() / n;
    Ok(Timed {
        t: (0..t_len).map(|i| i as f64 * dt).collect(),
        q,
        dt,
        max_step,
        edge_start,
    })
}

//! The robot's limits during a plan: curvature (|κ| ≤ `max_curvature` and the tendons'
//! physical range, ERRATA S4, S10) and the declared tendon stroke ranges.
//!
//! The integration saturates after every step: a segment whose |κ| exceeds its limit is
//! scaled radially (κ scaled, φ kept), and a segment whose tendons leave their stroke range is
//! pulled back (`Robot::saturate_stroke`); both are flagged in `Plan::clipped`. Saturation
//! breaks tip tracking while it is active, and a plan with a saturated sample is not a
//! success.

use crate::error::{Error, Result};
use crate::model::Coordinates;
use crate::robot::Robot;

/// |κ| of segment `seg` of q.
#[inline]
pub(crate) fn segment_kappa(q: &[f64], coords: Coordinates, seg: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * seg].hypot(q[2 * seg + 1]),
        Coordinates::KappaPhi => q[2 * seg].abs(),
    }
}

/// The curvature and stroke limits of one robot.
#[derive(Debug, Clone)]
pub(crate) struct Limits {
    /// Largest |κ| per segment (1/m): max_curvature and the tendons' κ < 1/R.
    pub curvature: Vec<f64>,
    has_stroke: bool,
}

impl Limits {
    pub fn new(robot: &Robot) -> Self {
        Self {
            curvature: robot.curvature_limits(),
            has_stroke: robot.has_stroke_limits(),
        }
    }

    /// The plan starts at q0, so q0 itself must respect the declared limits.
    pub fn check_start(&self, robot: &Robot, q0: &[f64], coords: Coordinates) -> Result<()> {
        for (seg, &lim) in self.curvature.iter().enumerate() {
            let kappa = segment_kappa(q0, coords, seg);
            if kappa > lim {
                return Err(Error::Domain {
                    arg: "q0",
                    reason: format!(
                        "segment {} starts at |κ| = {kappa} 1/m, beyond its limit {lim} 1/m \
                         (max_curvature or the tendons' κ < 1/R)",
                        seg + 1
                    ),
                });
            }
        }
        if self.has_stroke {
            let mut probe = q0.to_vec();
            let mut first = None;
            robot.saturate_stroke(&mut probe, coords, |i| {
                first.get_or_insert(i);
            })?;
            if let Some(i) = first {
                return Err(Error::Domain {
                    arg: "q0",
                    reason: format!(
                        "the tendons of segment {} start outside their stroke range",
                        i + 1
                    ),
                });
            }
        }
        Ok(())
    }

    /// Saturates q to the limits in place; `flag(seg)` is called once per saturated segment
    /// (curvature first, then stroke, a segment possibly twice).
    pub fn saturate(
        &self,
        robot: &Robot,
        q: &mut [f64],
        coords: Coordinates,
        mut flag: impl FnMut(usize, Saturation),
    ) -> Result<()> {
        for (seg, &lim) in self.curvature.iter().enumerate() {
            let kappa = segment_kappa(q, coords, seg);
            if kappa > lim {
                let f = lim / kappa;
                q[2 * seg] *= f;
                if coords == Coordinates::Curvature {
                    q[2 * seg + 1] *= f;
                }
                flag(seg, Saturation::Curvature { kappa, limit: lim });
            }
        }
        if self.has_stroke {
            robot.saturate_stroke(q, coords, |seg| flag(seg, Saturation::Stroke))?;
        }
        Ok(())
    }
}

/// Which limit a saturation enforced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Saturation {
    /// |κ| (1/m) asked for, and the limit it was scaled to.
    Curvature { kappa: f64, limit: f64 },
    /// A tendon left its stroke range.
    Stroke,
}

/// |(a, b)| = √(a² + b²), for rates far inside the float range (|a|, |b| < 1e150; the
/// integrator stops at a non-finite q first): several times cheaper than `hypot`, whose
/// overflow-safe scaling the planner's inner loop does not need; within an ulp of it.
#[inline]
pub(crate) fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// |κ̇| of segment `seg` (1/(m·s)): the rate of the curvature vector, |(κ̇x, κ̇y)|, which is
/// √(κ̇² + κ²φ̇²) in (κ, φ) coordinates.
#[inline]
pub(crate) fn segment_rate(q: &[f64], qdot: &[f64], coords: Coordinates, seg: usize) -> f64 {
    match coords {
        Coordinates::Curvature => norm2(qdot[2 * seg], qdot[2 * seg + 1]),
        Coordinates::KappaPhi => norm2(qdot[2 * seg], q[2 * seg] * qdot[2 * seg + 1]),
    }
}

/// Largest |κ̇| over the segments.
pub(crate) fn max_rate(q: &[f64], qdot: &[f64], coords: Coordinates) -> f64 {
    (0..q.len() / 2)
        .map(|seg| segment_rate(q, qdot, coords, seg))
        .fold(0.0, f64::max)
}

/// Scales q̇ down (direction kept) so that no segment's |κ̇| exceeds `max_rate`; returns
/// whether it did.
pub(crate) fn limit_rate(q: &[f64], qdot: &mut [f64], coords: Coordinates, limit: f64) -> bool {
    let r = max_rate(q, qdot, coords);
    if r > limit {
        let f = limit / r;
        qdot.iter_mut().for_each(|v| *v *= f);
        true
    } else {
        false
    }
}

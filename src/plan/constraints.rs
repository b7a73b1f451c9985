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

//! The state check: a configuration (curvature-vector coordinates) is valid when every segment
//! respects its curvature and bend limit ([`Robot::curvature_limits`]) and its tendons their
//! stroke ranges, and the exact clearance of every segment's arc from every obstacle exceeds
//! the margin ([`segment_minima`]: every pair evaluated, as the edge certificate needs each
//! segment's exact value; [`min_clearance`] names the nearest approach in messages).

use crate::clearance::{min_clearance, segment_minima};
use crate::model::Coordinates;
use crate::obstacles::{Closest, Obstacle};
use crate::robot::Robot;

const CC: Coordinates = Coordinates::Curvature;

/// The state check of one query, with its count.
pub(crate) struct Checker<'a> {
    pub robot: &'a Robot,
    pub obstacles: &'a [Obstacle],
    /// Largest |κ| per segment (1/m).
    pub limits: Vec<f64>,
    /// Clearance (m) a valid state keeps from every obstacle.
    pub margin: f64,
    has_stroke: bool,
    /// Clearance evaluations made (every one is exact on the arcs).
    pub state_checks: usize,
}

impl<'a> Checker<'a> {
    pub fn new(robot: &'a Robot, obstacles: &'a [Obstacle], margin: f64) -> Self {
        Self {
            robot,
            obstacles,
            limits: robot.curvature_limits(),
            margin,
            has_stroke: robot.has_stroke_limits(),
            state_checks: 0,
        }
    }

    /// The first limit q violates, as a sentence; None within every limit.
    pub fn limit_violation(&self, q: &[f64]) -> Option<String> {
        for (seg, &lim) in self.limits.iter().enumerate() {
            let kappa = q[2 * seg].hypot(q[2 * seg + 1]);
            // NaN fails too
            let within = kappa <= lim;
            if !within {
                return Some(format!(
                    "segment {} has |κ| = {kappa:.4} 1/m, beyond its limit {lim:.4} 1/m \
                     (max_curvature, max_bend/ℓ or the tendons' κ < 1/R)",
                    seg + 1
                ));
            }
        }
        if self.has_stroke {
            let mut probe = q.to_vec();
            let mut first = None;
            let checked = self.robot.saturate_stroke(&mut probe, CC, |i| {
                first.get_or_insert(i);
            });
            if checked.is_err() {
                return Some("the configuration is not a valid one".into());
            }
            if let Some(i) = first {
                return Some(format!(
                    "the tendons of segment {} leave their stroke range",
                    i + 1
                ));
            }
        }
        None
    }

    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.limit_violation(q).is_none()
    }

    /// The exact clearance (m) of every segment of q (its minimum over the obstacles, +inf
    /// without any) into `out`; returns the overall minimum. Counts one state check.
    pub fn clearances(&mut self, q: &[f64], out: &mut [f64]) -> f64 {
        self.state_checks += 1;
        out.fill(f64::INFINITY);
        if self.obstacles.is_empty() {
            return f64::INFINITY;
        }
        let Ok(frames) = self.robot.frames(q, CC) else {
            out.fill(f64::NEG_INFINITY);
            return f64::NEG_INFINITY;
        };
        segment_minima(self.robot, q, &frames, self.obstacles, out)
    }

    /// Within the limits and every segment's clearance above the margin; `out` gets the
    /// clearances (left untouched when a limit fails first).
    pub fn valid(&mut self, q: &[f64], out: &mut [f64]) -> bool {
        self.within_limits(q) && self.clearances(q, out) > self.margin
    }

    /// The closest approach of q's backbone over every obstacle: (obstacle index, approach);
    /// None without obstacles.
    pub fn nearest(&self, q: &[f64]) -> Option<(usize, Closest)> {
        // ties to the lower obstacle index
        min_clearance(self.robot, q, CC, self.obstacles)
            .ok()
            .flatten()
    }
}

/// The Python class name of an obstacle, for messages.
pub(crate) fn kind(o: &Obstacle) -> &'static str {
    match o {
        Obstacle::Sphere { .. } => "Sphere",
        Obstacle::Capsule { .. } => "Capsule",
        Obstacle::Box { .. } => "Box",
    }
}

/// "obstacles[o] (Kind) at s = … m (segment k), clearance … mm" for a closest approach.
pub(crate) fn describe(obstacles: &[Obstacle], o: usize, c: &Closest) -> String {
    format!(
        "obstacles[{o}] ({}) at s = {:.3} m (segment {}), clearance {:.2} mm",
        kind(&obstacles[o]),
        c.s,
        c.segment + 1,
        c.clearance * 1e3
    )
}

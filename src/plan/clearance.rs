//! Clearance of the whole backbone (its arcs, not sampled points) from the obstacles, by the
//! exact closest-point code of [`crate::obstacles`].

use crate::model::Coordinates;
use crate::obstacles::{Closest, LocalArc, Obstacle};
use crate::robot::{Pose, Robot};

#[inline]
pub(crate) fn q_kx(q: &[f64], coords: Coordinates, i: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * i],
        Coordinates::KappaPhi => q[2 * i] * q[2 * i + 1].cos(),
    }
}

#[inline]
pub(crate) fn q_ky(q: &[f64], coords: Coordinates, i: usize) -> f64 {
    match coords {
        Coordinates::Curvature => q[2 * i + 1],
        Coordinates::KappaPhi => q[2 * i] * q[2 * i + 1].sin(),
    }
}

/// Clearance of every (segment, obstacle) pair that matters: exact where a cheap lower bound
/// is below the influence distance (for the segments a method asks for) or below the best
/// exact value found, so that the minimum is always exact.
#[derive(Debug, Clone)]
pub(crate) struct ClearanceTable {
    n_obs: usize,
    /// m × n_obs, None when skipped (then clearance > influence and > the minimum).
    entries: Vec<Option<Closest>>,
    bounds: Vec<(f64, usize)>,
    /// The obstacle index and closest approach of the minimum, None without obstacles.
    nearest: Option<(usize, Closest)>,
    /// The smallest lower bound of the pairs not evaluated exactly (+inf if none).
    skipped: f64,
}

impl ClearanceTable {
    pub fn new(m: usize, n_obs: usize) -> Self {
        Self {
            n_obs,
            entries: vec![None; m * n_obs],
            bounds: Vec::with_capacity(m * n_obs),
            nearest: None,
            skipped: f64::INFINITY,
        }
    }

    /// The exact closest approach of segment `seg` to obstacle `o`, if it was evaluated.
    pub fn entry(&self, seg: usize, o: usize) -> Option<&Closest> {
        self.entries[seg * self.n_obs + o].as_ref()
    }

    /// Every closest approach evaluated exactly in the last update.
    pub fn exact(&self) -> impl Iterator<Item = &Closest> {
        self.entries.iter().flatten()
    }

    /// A lower bound of the clearance of every pair not in [`Self::exact`] (+inf if none).
    pub fn skipped_bound(&self) -> f64 {
        self.skipped
    }

    /// The overall minimum of the last update: obstacle index and closest approach.
    pub fn nearest(&self) -> Option<&(usize, Closest)> {
        self.nearest.as_ref()
    }

    /// Re-evaluates at q with `frames` its frames Σ0 … Σm; returns the minimum clearance
    /// (+inf without obstacles). `wanted[i]`: segment i's pairs within `influence` are
    /// evaluated exactly too.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        frames: &[Pose],
        obstacles: &[Obstacle],
        influence: f64,
        wanted: &[bool],
    ) -> f64 {
        self.nearest = None;
        self.skipped = f64::INFINITY;
        if self.n_obs == 0 {
            return f64::INFINITY;
        }
        self.bounds.clear();
        for (i, seg) in robot.segments().iter().enumerate() {
            let la = LocalArc::new(q_kx(q, coords, i), q_ky(q, coords, i), seg.length);
            let mid = frames[i].p + frames[i].r * la.point(0.5 * seg.length).0;
            let rad = seg.radius.unwrap_or(0.0);
            for (o, obs) in obstacles.iter().enumerate() {
                // every point of the arc is within ℓ/2 (arc length) of its midpoint
                let lb = obs.ball_lower_bound(&mid, 0.5 * seg.length) - rad;
                self.bounds.push((lb, i * self.n_obs + o));
                self.entries[i * self.n_obs + o] = None;
            }
        }
        self.bounds
            .sort_unstable_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        let mut best = f64::INFINITY;
        for &(lb, idx) in &self.bounds {
            let (i, o) = (idx / self.n_obs, idx % self.n_obs);
            if lb >= best && !(wanted[i] && lb < influence) {
                self.skipped = self.skipped.min(lb);
                continue;
            }
            let seg = &robot.segments()[i];
            let c = obstacles[o].closest_on_arc(
                &frames[i],
                q_kx(q, coords, i),
                q_ky(q, coords, i),
                seg.length,
                seg.radius.unwrap_or(0.0),
                i,
                robot.arc_start(i),
            );
            if c.clearance < best || self.nearest.is_none() {
                self.nearest = Some((o, c));
            }
            best = best.min(c.clearance);
            self.entries[idx] = Some(c);
        }
        best
    }
}

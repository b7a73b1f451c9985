//! Clearance of the whole backbone (its arcs, not sampled points) from obstacles: the one
//! implementation behind [`clearances`] (`Robot.clearance` in Python), the planners' clearance
//! table, the whole-arm law and the goal planner's state check ([`segment_minima`]).
//!
//! Every (segment, obstacle) pair gets a cheap lower bound: every point of an arc lies within
//! ℓ/2 (arc length) of the arc's midpoint, so sd(midpoint) − ℓ/2 − outer radius bounds the
//! pair's clearance from below (the signed distance is 1-Lipschitz). The pairs are visited in
//! increasing bound and evaluated exactly ([`Obstacle::closest_on_arc`]) unless the bound
//! already exceeds the best exact value, so the minimum stays exact. A caller may ask for
//! more: every pair of chosen segments whose bound is below an influence distance.

use crate::error::Result;
use crate::model::{to_curvature, Coordinates};
use crate::obstacles::{Closest, LocalArc, Obstacle};
use crate::robot::{Pose, Robot};

/// Which minimum an update keeps exact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Minimum {
    /// The smallest clearance over every pair.
    Overall,
    /// The smallest clearance of each obstacle over the segments (ties to the lower segment).
    PerObstacle,
}

/// The exact closest approaches of the (segment, obstacle) pairs that matter at one
/// configuration, with the pruned pairs' lower bound. Reuse it across updates: its buffers
/// follow the robot's segment count and the obstacle count.
#[derive(Debug, Clone)]
pub struct ClearanceTable {
    n_obs: usize,
    /// m × n_obs, None when pruned (then its clearance exceeds the kept minimum).
    entries: Vec<Option<Closest>>,
    /// The curvature vector [κx1, κy1, …] of the last update.
    kxy: Vec<f64>,
    /// (lower bound, pair index) of every pair.
    bounds: Vec<(f64, usize)>,
    /// The obstacle index and closest approach of the overall minimum, None without obstacles.
    nearest: Option<(usize, Closest)>,
    /// Per obstacle, (clearance, segment, pair index) of its smallest clearance among the
    /// evaluated pairs.
    per_obstacle: Vec<Option<(f64, usize, usize)>>,
    /// The smallest lower bound of the pairs not evaluated exactly (+inf if none).
    skipped: f64,
}

impl Default for ClearanceTable {
    fn default() -> Self {
        Self::new(0, 0)
    }
}

impl ClearanceTable {
    /// A table sized for `m` segments and `n_obs` obstacles (it resizes itself when needed).
    pub fn new(m: usize, n_obs: usize) -> Self {
        Self {
            n_obs,
            entries: vec![None; m * n_obs],
            kxy: Vec::with_capacity(2 * m),
            bounds: Vec::with_capacity(m * n_obs),
            nearest: None,
            per_obstacle: vec![None; n_obs],
            skipped: f64::INFINITY,
        }
    }

    /// The exact closest approach of segment `seg` to obstacle `o`, if it was evaluated.
    pub fn entry(&self, seg: usize, o: usize) -> Option<&Closest> {
        self.entries[seg * self.n_obs + o].as_ref()
    }

    /// Every closest approach evaluated exactly in the last update, segment by segment and
    /// obstacle by obstacle.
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

    /// Re-evaluates at q with `frames` its frames Σ0 … Σm, keeping the overall minimum exact;
    /// returns it (+inf without obstacles). `wanted[i]`: segment i's pairs whose lower bound
    /// is below `influence` are evaluated exactly too.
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
        let extra = Some((influence, wanted));
        self.evaluate(robot, q, coords, frames, obstacles, Minimum::Overall, extra)
    }

    /// Re-evaluates at q with `frames` its frames Σ0 … Σm, keeping every obstacle's minimum
    /// over the segments exact ([`Self::obstacle_nearest`]).
    pub fn update_per_obstacle(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        frames: &[Pose],
        obstacles: &[Obstacle],
    ) {
        self.evaluate(
            robot,
            q,
            coords,
            frames,
            obstacles,
            Minimum::PerObstacle,
            None,
        );
    }

    /// The closest approach of obstacle `o` among the evaluated pairs: its exact minimum over
    /// the segments after [`Self::update_per_obstacle`] (ties go to the lower segment index).
    pub fn obstacle_nearest(&self, o: usize) -> Option<&Closest> {
        self.per_obstacle[o].and_then(|(_, _, idx)| self.entries[idx].as_ref())
    }

    fn resize(&mut self, m: usize, n_obs: usize) {
        self.n_obs = n_obs;
        if self.entries.len() == m * n_obs {
            self.entries.fill(None);
        } else {
            self.entries.clear();
            self.entries.resize(m * n_obs, None);
        }
        self.per_obstacle.clear();
        self.per_obstacle.resize(n_obs, None);
    }

    /// Fills the arcs and the sorted lower bounds of every pair.
    fn bound_pairs(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        frames: &[Pose],
        obstacles: &[Obstacle],
    ) {
        self.kxy.clear();
        self.kxy.resize(q.len(), 0.0);
        to_curvature(q, coords, &mut self.kxy);
        self.bounds.clear();
        for (i, seg) in robot.segments().iter().enumerate() {
            let (kx, ky) = (self.kxy[2 * i], self.kxy[2 * i + 1]);
            let la = LocalArc::new(kx, ky, seg.length());
            let mid = frames[i].p + frames[i].r * la.point(0.5 * seg.length()).0;
            let rad = seg.radius().unwrap_or(0.0);
            for (o, obs) in obstacles.iter().enumerate() {
                let lb = obs.ball_lower_bound(&mid, 0.5 * seg.length()) - rad;
                self.bounds.push((lb, i * self.n_obs + o));
            }
        }
        // by bound, then pair (the order among equal bounds changes neither the pairs evaluated
        // nor the minimum: a pair tied with the best is always evaluated, and ties go by
        // segment); a total order (a NaN bound sorts to an end and is still evaluated), so the
        // sort cannot panic
        self.bounds
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }

    /// Evaluates the pairs `minimum` needs and those `extra` (influence, wanted segments)
    /// asks for; returns the smallest exact clearance (+inf without obstacles).
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        robot: &Robot,
        q: &[f64],
        coords: Coordinates,
        frames: &[Pose],
        obstacles: &[Obstacle],
        minimum: Minimum,
        extra: Option<(f64, &[bool])>,
    ) -> f64 {
        let m = robot.n_segments();
        self.resize(m, obstacles.len());
        self.nearest = None;
        self.skipped = f64::INFINITY;
        if self.n_obs == 0 {
            return f64::INFINITY;
        }
        self.bound_pairs(robot, q, coords, frames, obstacles);
        let mut best = f64::INFINITY;
        for k in 0..self.bounds.len() {
            let (lb, idx) = self.bounds[k];
            let (i, o) = (idx / self.n_obs, idx % self.n_obs);
            // (clearance, segment, _) of the obstacle's best so far
            let of_obstacle = self.per_obstacle[o];
            // a NaN bound is evaluated, never pruned
            let needed = match minimum {
                Minimum::Overall => lb < best || lb.is_nan(),
                Minimum::PerObstacle => !of_obstacle.is_some_and(|(d, _, _)| lb > d),
            };
            let asked = extra.is_some_and(|(influence, wanted)| wanted[i] && lb < influence);
            if !(needed || asked) {
                self.skipped = self.skipped.min(lb);
                continue;
            }
            let seg = &robot.segments()[i];
            let (kx, ky) = (self.kxy[2 * i], self.kxy[2 * i + 1]);
            let c = obstacles[o].closest_on_arc(
                &frames[i],
                kx,
                ky,
                seg.length(),
                seg.radius().unwrap_or(0.0),
                i,
                robot.arc_start(i),
            );
            let better = of_obstacle
                .is_none_or(|(d, seg, _)| c.clearance < d || (c.clearance == d && i < seg));
            if better {
                self.per_obstacle[o] = Some((c.clearance, i, idx));
            }
            if c.clearance < best || self.nearest.is_none() {
                self.nearest = Some((o, c));
            }
            best = best.min(c.clearance);
            self.entries[idx] = Some(c);
        }
        best
    }
}

/// Every (segment, obstacle) pair's exact clearance at q (curvature-vector coordinates, its
/// frames Σ0 … Σm in `frames`), without bounds: `out[i]` gets segment i's smallest clearance
/// over the obstacles (+inf without any). Returns the overall minimum. (The state check of
/// the goal planner, which needs every segment's minimum.)
pub fn segment_minima(
    robot: &Robot,
    kxy: &[f64],
    frames: &[Pose],
    obstacles: &[Obstacle],
    out: &mut [f64],
) -> f64 {
    let mut best = f64::INFINITY;
    for (i, (seg, o_i)) in robot.segments().iter().zip(out.iter_mut()).enumerate() {
        let (kx, ky) = (kxy[2 * i], kxy[2 * i + 1]);
        let (len, rad, start) = (
            seg.length(),
            seg.radius().unwrap_or(0.0),
            robot.arc_start(i),
        );
        *o_i = obstacles
            .iter()
            .map(|obs| {
                obs.closest_on_arc(&frames[i], kx, ky, len, rad, i, start)
                    .clearance
            })
            .fold(f64::INFINITY, f64::min);
        best = best.min(*o_i);
    }
    best
}

/// The closest approach of the whole backbone to each obstacle (one entry per obstacle, in
/// order): the exact arc distance minimised over the segments, minus the closest segment's
/// outer radius. Ties go to the lower segment index. A segment is skipped when the lower
/// bound of its arc already exceeds the obstacle's best exact value, so the minimum stays
/// exact.
pub fn clearances(
    robot: &Robot,
    q: &[f64],
    coords: Coordinates,
    obstacles: &[Obstacle],
) -> Result<Vec<Closest>> {
    robot.check_q(q)?;
    let frames = robot.frames(q, coords)?;
    let mut table = ClearanceTable::default();
    table.update_per_obstacle(robot, q, coords, &frames, obstacles);
    Ok((0..obstacles.len())
        .map(|o| {
            *table
                .obstacle_nearest(o)
                .expect("a robot has at least one segment")
        })
        .collect())
}

/// The smallest clearance over all obstacles and segments (None without obstacles).
pub fn min_clearance(
    robot: &Robot,
    q: &[f64],
    coords: Coordinates,
    obstacles: &[Obstacle],
) -> Result<Option<(usize, Closest)>> {
    let mut best: Option<(usize, Closest)> = None;
    for (o, c) in clearances(robot, q, coords, obstacles)?
        .into_iter()
        .enumerate()
    {
        if best.as_ref().is_none_or(|b| c.clearance < b.1.clearance) {
            best = Some((o, c));
        }
    }
    Ok(best)
}

/// Below this many rows [`clearances_batch`] runs on the calling thread: a row costs a few
/// µs, less than handing work to other threads.
const SERIAL_BELOW: usize = 8;

/// [`clearances`] of each row of an (N, 2m) batch `q` (row-major), in parallel.
pub fn clearances_batch(
    robot: &Robot,
    q: &[f64],
    coords: Coordinates,
    obstacles: &[Obstacle],
) -> Result<Vec<Vec<Closest>>> {
    use rayon::prelude::*;
    let stride = robot.n_config().max(1);
    if q.len() < SERIAL_BELOW * stride {
        return q
            .chunks(stride)
            .map(|row| clearances(robot, row, coords, obstacles))
            .collect();
    }
    q.par_chunks(stride)
        .with_min_len(4)
        .map(|row| clearances(robot, row, coords, obstacles))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;
    use crate::model::{Convention, Segment};

    fn robot(m: usize) -> Robot {
        let segs = (0..m)
            .map(|_| Segment::new(0.15, 0.01, None, None, Some(0.012), None).unwrap())
            .collect();
        Robot::new(segs, Convention::TorsionFree).unwrap()
    }

    fn scene() -> Vec<Obstacle> {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        vec![
            Obstacle::sphere([0.08, 0.03, 0.2], 0.02).unwrap(),
            Obstacle::capsule([-0.15, 0.0, 0.35], [0.05, 0.1, 0.45], 0.01).unwrap(),
            Obstacle::oriented_box([0.0, -0.08, 0.3], [0.02, 0.02, 0.04], id).unwrap(),
            Obstacle::sphere([0.0, 0.0, 0.75], 0.05).unwrap(),
        ]
    }

    /// Every pair evaluated: the reference the pruned table must agree with.
    fn brute(r: &Robot, q: &[f64], obs: &[Obstacle]) -> Vec<Vec<Closest>> {
        (0..r.n_segments())
            .map(|i| {
                obs.iter()
                    .map(|o| {
                        o.closest_to_segment(r, q, Coordinates::Curvature, i)
                            .unwrap()
                    })
                    .collect()
            })
            .collect()
    }

    /// The planners' update: the exact overall minimum, every wanted pair within the influence
    /// distance present with the brute-force value, and the pruned pairs' bound below their
    /// exact clearances and above the minimum.
    #[test]
    fn overall_update_keeps_the_minimum_and_the_wanted_pairs_exact() {
        let r = robot(4);
        // many pairs: the standard library's sorts check the order only on longer inputs
        let obs: Vec<Obstacle> = (0..16).flat_map(|_| scene()).collect();
        let mut g = SplitMix64::new(11);
        let mut table = ClearanceTable::default();
        let influence = 0.03;
        let (mut pruned, mut asked) = (0, 0);
        for case in 0..60 {
            let q: Vec<f64> = (0..8).map(|_| -6.0 + 12.0 * g.uniform()).collect();
            let wanted: Vec<bool> = (0..4).map(|i| (case + i) % 3 != 0).collect();
            let frames = r.frames(&q, Coordinates::Curvature).unwrap();
            let min = table.update(
                &r,
                &q,
                Coordinates::Curvature,
                &frames,
                &obs,
                influence,
                &wanted,
            );
            let all = brute(&r, &q, &obs);
            let exact_min = all
                .iter()
                .flatten()
                .map(|c| c.clearance)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(min, exact_min, "case {case}");
            assert_eq!(table.nearest().unwrap().1.clearance, exact_min);
            for (i, row) in all.iter().enumerate() {
                for (o, c) in row.iter().enumerate() {
                    match table.entry(i, o) {
                        Some(e) => assert_eq!(e, c, "case {case} pair ({i}, {o})"),
                        None => {
                            pruned += 1;
                            assert!(!(wanted[i] && c.clearance < influence));
                            assert!(table.skipped_bound() <= c.clearance);
                            assert!(table.skipped_bound() >= exact_min);
                        }
                    }
                    asked += usize::from(wanted[i] && c.clearance < influence);
                }
            }
        }
        // not vacuous: pairs were pruned and pairs were asked for
        assert!(pruned > 100 && asked > 10, "pruned {pruned}, asked {asked}");
    }

    /// Every segment's minimum (the goal planner's state check) equals the brute-force pairs'
    /// (through `closest_to_segment`), and without obstacles it is +inf.
    #[test]
    fn segment_minima_match_every_pair_evaluated() {
        let (r, obs) = (robot(4), scene());
        let mut g = SplitMix64::new(5);
        for case in 0..40 {
            let q: Vec<f64> = (0..8).map(|_| -6.0 + 12.0 * g.uniform()).collect();
            let frames = r.frames(&q, Coordinates::Curvature).unwrap();
            let mut out = [0.0; 4];
            let min = segment_minima(&r, &q, &frames, &obs, &mut out);
            let all = brute(&r, &q, &obs);
            for (i, row) in all.iter().enumerate() {
                let want = row
                    .iter()
                    .map(|c| c.clearance)
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(out[i], want, "case {case} segment {i}");
            }
            assert_eq!(min, out.iter().copied().fold(f64::INFINITY, f64::min));
            assert_eq!(
                segment_minima(&r, &q, &frames, &[], &mut out),
                f64::INFINITY
            );
            assert!(out.iter().all(|d| *d == f64::INFINITY));
        }
    }

    /// NaN bounds among numbers (a NaN curvature in some segments, either sign of NaN): the
    /// sort by bound takes them, and every pair with a NaN bound is evaluated, never pruned.
    #[test]
    fn nan_bounds_sort_and_are_evaluated() {
        let r = robot(4);
        // many pairs: the standard library's sorts check the order only on longer inputs
        let obs: Vec<Obstacle> = (0..16).flat_map(|_| scene()).collect();
        let mut g = SplitMix64::new(11);
        let mut table = ClearanceTable::new(4, obs.len());
        for case in 0..200 {
            let mut q: Vec<f64> = (0..8).map(|_| -6.0 + 12.0 * g.uniform()).collect();
            let frames = r.frames(&q, Coordinates::Curvature).unwrap();
            let bad = [case % 4, (case / 4 + 1 + case) % 4];
            for i in bad {
                q[2 * i] = if case % 2 == 0 { f64::NAN } else { -f64::NAN };
            }
            let wanted = [false; 4];
            table.update(&r, &q, Coordinates::Curvature, &frames, &obs, 0.0, &wanted);
            for i in bad {
                for o in 0..obs.len() {
                    assert!(table.entry(i, o).is_some(), "case {case}: pair ({i}, {o})");
                }
            }
        }
    }

    /// The per-obstacle update (behind [`clearances`]): each obstacle's brute-force minimum,
    /// ties to the lower segment; the table resizes between robots and obstacle counts.
    #[test]
    fn per_obstacle_update_matches_every_pair_evaluated() {
        let obs = scene();
        let mut g = SplitMix64::new(5);
        let mut table = ClearanceTable::new(1, 1);
        for (case, m) in [3, 5, 2, 4].iter().cycle().take(40).enumerate() {
            let r = robot(*m);
            let n_obs = 1 + case % obs.len();
            let q: Vec<f64> = (0..2 * m).map(|_| -6.0 + 12.0 * g.uniform()).collect();
            let frames = r.frames(&q, Coordinates::Curvature).unwrap();
            table.update_per_obstacle(&r, &q, Coordinates::Curvature, &frames, &obs[..n_obs]);
            let all = brute(&r, &q, &obs[..n_obs]);
            for o in 0..n_obs {
                let want = all
                    .iter()
                    .map(|row| row[o])
                    .reduce(|a, b| if b.clearance < a.clearance { b } else { a })
                    .unwrap();
                assert_eq!(
                    table.obstacle_nearest(o),
                    Some(&want),
                    "case {case} obstacle {o}"
                );
            }
            let got = clearances(&r, &q, Coordinates::Curvature, &obs[..n_obs]).unwrap();
            assert_eq!(got.len(), n_obs);
            assert!(got
                .iter()
                .enumerate()
                .all(|(o, c)| Some(c) == table.obstacle_nearest(o)));
        }
        // a straight robot and a sphere on its axis beyond the tip: one answer, the tip
        let r = robot(3);
        let tip = [Obstacle::sphere([0.0, 0.0, 0.6], 0.05).unwrap()];
        let c = clearances(&r, &[0.0; 6], Coordinates::Curvature, &tip).unwrap()[0];
        assert_eq!(c.segment, 2);
        assert!((c.clearance - (0.6 - 0.45 - 0.05 - 0.012)).abs() < 1e-12);
    }
}

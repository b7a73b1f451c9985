//! The edge certificate: a proof that the straight edge between two configurations (in
//! curvature-vector coordinates) keeps a positive clearance, by adaptive bisection on a sound
//! bound of how far the backbone can move.
//!
//! **The bound.** Along the edge q(λ) = qa + λ·δ, λ ∈ [0, 1], every segment's curvature
//! vector changes at the constant rate δ_j. The backbone frame of segment j at arc length σ
//! into it is exp(σ·[−κy, κx, 0]^) (the torsion-free frame), and the differential of exp on
//! SO(3) has norm ≤ 1, so the frame turns at most at σ|δ_j| per unit λ, and the frame at any
//! arc length s turns at most at |Ω(s)| ≤ Σ_{j: s_j < s} |δ_j|·min(s − s_j, ℓ_j) (s_j the arc
//! length at segment j's start) — the envelope |Ω(σ)| ≤ |ω| + σ|κ̇| of the planner's substep
//! bound, with |ω| itself bounded by the proximal rates so that it holds at every q of the
//! edge, not only at its start. A point moves at |ṗ(s)| ≤ ∫₀ˢ |Ω| (p(s) = ∫₀ˢ R e_z), so every
//! point of segment i moves by at most D_i = Σ_{j<i} |δ_j| (ℓ_j²/2 + ℓ_j (e_i − e_j)) +
//! |δ_i| ℓ_i²/2 per unit λ (e_j the arc length at segment j's end). The distance to an
//! obstacle is 1-Lipschitz in the point, and a segment's clearance is its backbone distance
//! minus a constant radius, so c_i(λ) ≥ c_i(λa) − D_i |λ − λa|.
//!
//! **The certificate.** On [λa, λb] with both ends' clearances known, segment i's clearance
//! stays ≥ (c_i(λa) + c_i(λb) − D_i (λb − λa)) / 2 (the crossing of the two cones). If that
//! is > 0 for every segment, the piece is proven collision-free; otherwise its midpoint is
//! evaluated exactly and both halves are tried. A midpoint within the margin (or beyond a
//! limit) rejects the edge; since valid midpoints keep more than the margin, the bisection
//! ends once D_i·(λb − λa) < 2·margin. The proven piece bounds give the edge's certified
//! clearance: min over its proven pieces and segments of (c_i(λa) + c_i(λb) − D_i h)/2.
//!
//! **The limits.** The curvature and bend limits are disks in each segment's (κx, κy), which
//! are convex, so an edge between states within them stays within them. The stroke ranges
//! are proven along the whole edge by [`super::stroke`] (exact for the continuous-arc law,
//! whose tendon lengths are linear in q; a Lipschitz bound on the disk law's remainder).

use super::state::Checker;
use super::stroke::StrokeCertifier;
use crate::robot::Robot;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Deepest bisection of one edge (pieces of 2⁻⁴⁰ of it): a guard, never reached when the
/// margin is positive.
const MAX_DEPTH: u32 = 40;
/// Most midpoints evaluated for one edge before it is rejected unproven (a bound on the cost
/// of an edge grazing an obstacle with margin 0; with a positive margin the bisection needs
/// about D/margin of them).
const MAX_MIDPOINTS: usize = 1 << 16;
/// Most midpoints of one shortcut's edge: a shortcut is optional, so one that is not proven
/// within this budget (a long edge grazing an obstacle) is given up, rejected, which keeps
/// the smoothing's cost bounded; an edge of the search itself gets [`MAX_MIDPOINTS`].
pub(crate) const SHORTCUT_MIDPOINTS: usize = 1 << 9;

/// The displacement weights of one robot.
pub(crate) struct Certifier {
    m: usize,
    /// m × m, row i: displacement of segment i's points per unit |δ_j| (m²·… = m per 1/m).
    weights: Vec<f64>,
    /// The stroke certificate; None without stroke ranges.
    stroke: Option<StrokeCertifier>,
    /// Edges certified or rejected (motion checks).
    pub motion_checks: usize,
    /// Wall time spent certifying.
    pub time: Duration,
    /// Most midpoints per edge before it is rejected unproven.
    pub budget: usize,
}

impl Certifier {
    pub fn new(robot: &Robot) -> Self {
        let m = robot.n_segments();
        let mut weights = vec![0.0; m * m];
        for i in 0..m {
            let end_i = robot.arc_start(i + 1);
            for j in 0..=i {
                let l = robot.segments()[j].length();
                let end_j = robot.arc_start(j + 1);
                weights[i * m + j] = 0.5 * l * l + l * (end_i - end_j);
            }
        }
        Self {
            m,
            weights,
            stroke: StrokeCertifier::new(robot),
            motion_checks: 0,
            time: Duration::ZERO,
            budget: MAX_MIDPOINTS,
        }
    }

    /// D_i of the module documentation for the edge qa → qb, into `out` (m).
    pub fn bounds(&self, qa: &[f64], qb: &[f64], out: &mut [f64]) {
        let m = self.m;
        for (i, o) in out.iter_mut().enumerate().take(m) {
            *o = (0..=i)
                .map(|j| {
                    let d = (qb[2 * j] - qa[2 * j]).hypot(qb[2 * j + 1] - qa[2 * j + 1]);
                    self.weights[i * m + j] * d
                })
                .sum();
        }
    }

    /// The largest displacement any backbone point can make on the edge qa → qb (m): D of
    /// the tip segment, a metric on configurations.
    pub fn distance(&self, qa: &[f64], qb: &[f64]) -> f64 {
        let m = self.m;
        (0..m)
            .map(|j| {
                let d = (qb[2 * j] - qa[2 * j]).hypot(qb[2 * j + 1] - qa[2 * j + 1]);
                self.weights[(m - 1) * m + j] * d
            })
            .sum()
    }

    /// Proves the edge qa → qb collision-free and within every stroke range (see the module
    /// documentation); `ca`, `cb` are the per-segment clearances at its ends. Returns what it
    /// proved, the lower bound (m) on the clearance over the whole edge (+inf without
    /// obstacles), or None if the edge is not certified.
    pub fn certify_bound(
        &mut self,
        checker: &mut Checker,
        qa: &[f64],
        ca: &[f64],
        qb: &[f64],
        cb: &[f64],
    ) -> Option<f64> {
        let clock = Instant::now();
        let proved = self.prove(checker, qa, ca, qb, cb);
        self.time += clock.elapsed();
        proved
    }

    fn prove(
        &mut self,
        checker: &mut Checker,
        qa: &[f64],
        ca: &[f64],
        qb: &[f64],
        cb: &[f64],
    ) -> Option<f64> {
        self.motion_checks += 1;
        if let Some(s) = &self.stroke {
            if !s.certify(qa, qb) {
                return None;
            }
        }
        let m = self.m;
        let mut d = vec![0.0; m];
        self.bounds(qa, qb, &mut d);
        if checker.obstacles.is_empty() {
            return Some(f64::INFINITY);
        }
        let mut bound = f64::INFINITY;
        let mut qm = vec![0.0; qa.len()];
        let mut queue = VecDeque::new();
        let mut evaluated = 0;
        queue.push_back((0.0, 1.0, ca.to_vec(), cb.to_vec(), 0u32));
        // breadth first: a blocked edge is usually found blocked near its middle, early
        while let Some((la, lb, ca, cb, depth)) = queue.pop_front() {
            let h = lb - la;
            let piece = (0..m)
                .map(|i| 0.5 * (ca[i] + cb[i] - d[i] * h))
                .fold(f64::INFINITY, f64::min);
            if piece > 0.0 {
                bound = bound.min(piece);
                continue;
            }
            if depth >= MAX_DEPTH || evaluated >= self.budget {
                return None;
            }
            evaluated += 1;
            let lm = 0.5 * (la + lb);
            lerp(qa, qb, lm, &mut qm);
            let mut cm = vec![0.0; m];
            if !checker.valid(&qm, &mut cm) {
                return None;
            }
            queue.push_back((la, lm, ca, cm.clone(), depth + 1));
            queue.push_back((lm, lb, cm, cb, depth + 1));
        }
        Some(bound)
    }

    /// Whether [`Self::certify_bound`] certifies the edge, evaluating the ends' clearances
    /// first (two state checks); false if either end is not valid. (The binding's edge check
    /// and the tests; the planner itself keeps the bound.)
    #[cfg(any(test, feature = "python"))]
    pub fn certify_ends(&mut self, checker: &mut Checker, qa: &[f64], qb: &[f64]) -> bool {
        self.certify_ends_bound(checker, qa, qb).is_some()
    }

    /// [`Self::certify_bound`] evaluating the ends first; None if either is not valid.
    pub fn certify_ends_bound(
        &mut self,
        checker: &mut Checker,
        qa: &[f64],
        qb: &[f64],
    ) -> Option<f64> {
        let (mut ca, mut cb) = (vec![0.0; self.m], vec![0.0; self.m]);
        if !checker.valid(qa, &mut ca) || !checker.valid(qb, &mut cb) {
            return None;
        }
        self.certify_bound(checker, qa, &ca, qb, &cb)
    }
}

/// A path of certified edges: the waypoints, and per edge the lower bound on its clearance
/// that its certificate proved (m; +inf without obstacles).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Path {
    pub q: Vec<Vec<f64>>,
    pub bounds: Vec<f64>,
}

/// qa + λ (qb − qa) into `out`.
pub(crate) fn lerp(qa: &[f64], qb: &[f64], lambda: f64, out: &mut [f64]) {
    for (c, x) in out.iter_mut().enumerate() {
        *x = qa[c] + lambda * (qb[c] - qa[c]);
    }
}

//! The stroke certificate: a proof that every tendon with a declared stroke range stays
//! within it along the whole straight edge qa → qb (curvature-vector coordinates), not only
//! at the configurations evaluated.
//!
//! **The split.** The base-referenced change of a tendon of segment i with hole radius R
//! and direction b = (cos β, sin β) is c(q) = Σ_{k ≤ i} (L_k(q) − ℓ_k), L_k its passage
//! length through segment k (eq 19; ERRATA E7 for disks). Write it as c = A + N with
//!
//! * A(q) = −Σ_{k ≤ i} ℓ_k R u_k, u_k = κx_k cos β + κy_k sin β: the continuous-arc law,
//!   linear in q, hence exactly linear in λ along an edge;
//! * N(q) = Σ_{k ≤ i, disks} ℓ_k [(cos x_k − 1) − R (sinc x_k − 1) u_k], x_k = κ_k ds_k / 2
//!   (ds_k = ℓ_k / n_k): what the disk (chord) law adds, zero for arc segments.
//!
//! **The bound on N.** With |sin x| ≤ x, |1 − sinc x| ≤ x²/6 and |sinc′ x| ≤ x/3 (sinc x =
//! ∫₀¹ cos(tx) dt), the gradient of segment k's term with respect to (κx_k, κy_k) has norm
//! ≤ ℓ_k [(ds_k/2) x_k + R x_k²/2]. Along the edge |κ_k| is convex in λ, so its largest value
//! is at an end; with it, N is Lipschitz in λ with constant L = Σ_k ℓ_k [(ds_k/2) x̄_k +
//! R x̄_k²/2] |δ_k| (δ_k = qb_k − qa_k).
//!
//! **The certificate.** On a piece [λa, λb] of length h, N − (its linear interpolation)
//! vanishes at both ends and is Lipschitz with K = L + |N(λb) − N(λa)|/h, so it stays within
//! K·min(λ − λa, λb − λ); a slack f (hi − c or c − lo) that is f_a, f_b ≥ 0 at the ends stays
//! ≥ min(f_a, f_b, (f_a + f_b − K h)/2). The piece is proven when f_a + f_b ≥ L h + |ΔN| for
//! every slack; otherwise its midpoint is evaluated (outside the range rejects the edge) and
//! both halves are tried. For arc segments only (N ≡ 0) the ends decide: c is linear.

use crate::model::Segment;
use crate::robot::Robot;
use crate::special::sinc;

/// Deepest bisection of one edge's stroke proof (pieces of 2⁻⁴⁰ of it).
const MAX_DEPTH: u32 = 40;
/// Most midpoints evaluated for one edge before it is rejected unproven (an edge ending
/// exactly on a stroke limit of a disk segment may need the bisection to its depth).
const MAX_MIDPOINTS: usize = 1 << 12;

/// One stroke-limited tendon.
struct Tendon {
    /// The segment that owns it (its change sums over segments 0..=owner).
    owner: usize,
    radius: f64,
    dir: (f64, f64),
    lo: f64,
    hi: f64,
}

/// The stroke-limited tendons of one robot.
pub(crate) struct StrokeCertifier {
    tendons: Vec<Tendon>,
    /// (ℓ_k, ds_k/2 or None for arcs) per segment.
    segs: Vec<(f64, Option<f64>)>,
}

/// (A, N) of every stroke-limited tendon at one configuration.
type Parts = Vec<(f64, f64)>;

impl StrokeCertifier {
    /// None when no segment declares a stroke range.
    pub fn new(robot: &Robot) -> Option<Self> {
        let segments = robot.segments();
        let mut tendons = Vec::new();
        for (i, s) in segments.iter().enumerate() {
            let Some((lo, hi)) = s.stroke() else { continue };
            for &dir in s.tendon_directions() {
                tendons.push(Tendon {
                    owner: i,
                    radius: s.tendon_radius(),
                    dir,
                    lo,
                    hi,
                });
            }
        }
        if tendons.is_empty() {
            return None;
        }
        let segs = segments.iter().map(half_gap).collect();
        Some(Self { tendons, segs })
    }

    /// (A, N) of every tendon at q (see the module documentation).
    pub fn parts(&self, q: &[f64]) -> Parts {
        self.tendons
            .iter()
            .map(|t| {
                let (mut a, mut n) = (0.0, 0.0);
                for (k, &(l, half)) in self.segs.iter().enumerate().take(t.owner + 1) {
                    let u = q[2 * k] * t.dir.0 + q[2 * k + 1] * t.dir.1;
                    a -= l * t.radius * u;
                    if let Some(h) = half {
                        let x = h * q[2 * k].hypot(q[2 * k + 1]);
                        n += l * ((x.cos() - 1.0) - t.radius * (sinc(x) - 1.0) * u);
                    }
                }
                (a, n)
            })
            .collect()
    }

    /// The slacks (hi − c, c − lo) of tendon j from its parts; both ≥ 0 within range.
    fn slacks(&self, j: usize, (a, n): (f64, f64)) -> (f64, f64) {
        let c = a + n;
        (self.tendons[j].hi - c, c - self.tendons[j].lo)
    }

    /// Whether every tendon is within its range at q.
    #[cfg(test)]
    pub fn within(&self, q: &[f64]) -> bool {
        let p = self.parts(q);
        (0..self.tendons.len()).all(|j| {
            let (u, d) = self.slacks(j, p[j]);
            u >= 0.0 && d >= 0.0
        })
    }

    /// The Lipschitz constant in λ of every tendon's N along qa → qb (whole edge).
    pub fn lipschitz(&self, qa: &[f64], qb: &[f64]) -> Vec<f64> {
        let per_seg: Vec<(f64, f64)> = self
            .segs
            .iter()
            .enumerate()
            .map(|(k, &(l, half))| {
                let delta = (qb[2 * k] - qa[2 * k]).hypot(qb[2 * k + 1] - qa[2 * k + 1]);
                let Some(h) = half else {
                    return (0.0, 0.0);
                };
                let kmax = qa[2 * k]
                    .hypot(qa[2 * k + 1])
                    .max(qb[2 * k].hypot(qb[2 * k + 1]));
                let x = h * kmax;
                // ℓ (ds/2) x |δ| and ℓ x²/2 |δ| (times R per tendon)
                (l * h * x * delta, 0.5 * l * x * x * delta)
            })
            .collect();
        self.tendons
            .iter()
            .map(|t| {
                per_seg
                    .iter()
                    .take(t.owner + 1)
                    .map(|&(g, r)| g + t.radius * r)
                    .sum()
            })
            .collect()
    }

    /// Whether the edge qa → qb is proven within every stroke range (module documentation).
    pub fn certify(&self, qa: &[f64], qb: &[f64]) -> bool {
        let lip = self.lipschitz(qa, qb);
        let (pa, pb) = (self.parts(qa), self.parts(qb));
        let mut qm = vec![0.0; qa.len()];
        let mut stack = vec![(0.0, 1.0, pa, pb, 0u32)];
        let mut evaluated = 0;
        while let Some((la, lb, pa, pb, depth)) = stack.pop() {
            if self.piece_proven(&lip, lb - la, &pa, &pb) {
                continue;
            }
            if self.outside(&pa) || self.outside(&pb) {
                return false;
            }
            if depth >= MAX_DEPTH || evaluated >= MAX_MIDPOINTS {
                return false;
            }
            evaluated += 1;
            let lm = 0.5 * (la + lb);
            super::certify::lerp(qa, qb, lm, &mut qm);
            let pm = self.parts(&qm);
            if self.outside(&pm) {
                return false;
            }
            stack.push((la, lm, pa, pm.clone(), depth + 1));
            stack.push((lm, lb, pm, pb, depth + 1));
        }
        true
    }

    fn outside(&self, p: &Parts) -> bool {
        (0..self.tendons.len()).any(|j| {
            let (u, d) = self.slacks(j, p[j]);
            !(u >= 0.0 && d >= 0.0)
        })
    }

    /// f_a, f_b ≥ 0 and f_a + f_b ≥ L h + |ΔN| for both slacks of every tendon.
    fn piece_proven(&self, lip: &[f64], h: f64, pa: &Parts, pb: &Parts) -> bool {
        (0..self.tendons.len()).all(|j| {
            let (ua, da) = self.slacks(j, pa[j]);
            let (ub, db) = self.slacks(j, pb[j]);
            let need = lip[j] * h + (pb[j].1 - pa[j].1).abs();
            ua >= 0.0 && ub >= 0.0 && da >= 0.0 && db >= 0.0 && ua + ub >= need && da + db >= need
        })
    }
}

/// (ℓ, ds/2) of a disk segment, (ℓ, None) for the continuous-arc law.
fn half_gap(s: &Segment) -> (f64, Option<f64>) {
    (s.length(), s.disks().map(|n| 0.5 * s.length() / n as f64))
}

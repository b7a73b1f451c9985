//! Characteristic points and repulsion: the paper's eq (56) planner and its task-priority
//! form (ERRATA E18), as a [`StepMethod`].
//!
//! For characteristic point k (origin of Σk) the relevant clearance from obstacle o, c_ko, is
//! the smallest clearance of the two segments that meet at Σk (segments k and k+1, 1-based),
//! with the outward normal n_ko there. With the influence distance ρ and the margin μ, each
//! obstacle contributes a weight w_ko = clamp((ρ − c_ko)/(ρ − μ), 0, 2) (0 beyond ρ, 1 at the
//! margin, growing to 2 at μ − (ρ − μ)), and the point is given the repulsive velocity
//!
//!   Ṗ_k = v_rep · Σ_o w_ko n_ko      (the gradient direction of a potential of the clearance).
//!
//! With [`Alphas::Auto`], α_k = α_max · min(1, max_o w_ko) grows with proximity (the paper's
//! potential-field suggestion for the scale factors); [`Alphas::Fixed`] and
//! [`Alphas::Schedule`] give α directly. A point with no obstacle within ρ is passed with
//! α = 0 (no task; for the task-priority method this frees the point instead of pinning it).
//! Repulsion and α are evaluated at the start of each step and held over its RK4 stages
//! (zero-order hold).

use super::method::{Stage, StepMethod, StepStart};
use super::validate::DcmOptions;
use super::Alphas;
use crate::dcm::{DcmRequest, Method};
use crate::error::Result;
use crate::obstacles::Closest;
use nalgebra::Vector3;

/// The DCM's largest change of an obstacle distance per substep (m): its repulsion is held
/// over a substep, and its weight follows the clearance, so a coarser step lets the avoidance
/// lag.
pub const DISTANCE_STEP: f64 = 5e-4;

/// A substep whose later RK4 stages ask for a q̇ more than this many times larger (in norm)
/// than its first, by which its length was chosen, is taken again, shorter by that factor.
pub(crate) const STAGE_GROWTH: f64 = 2.0;

/// The damping of the task-priority method's stacked point task relative to its size
/// ([`DcmRequest::point_damping`]): d_s = max(d, 0.1 · ‖J_s N‖_F).
///
/// The stacked point task is often over-determined (two points, 6 rows, in the 5-dimensional
/// null space the tip leaves on a 4-segment arm), and J_s N then has singular values far
/// below its size but above zero (6e-5 against ‖J_s N‖_F ≈ 2.5e-2 in the scene of
/// `tests/unit/test_plan_verdict.py`). Damped by the planner's d = 1e-4 alone, such a
/// direction is amplified by σ/(σ² + d²) ≈ 4,400 and the amplification changes fast with q:
/// q̇(q) is then a stiff field, whose RK4 substeps must stay near 0.2 ms however slow the
/// path: 42,000–53,000 substeps (0.6–1.2 s) for that plan at dt = 0.005–0.02 s, against
/// 650–9,700 for `Method::Paper`, and the tip was lost at dt = 0.01 and 0.02 s. Damped by 0.1 · ‖J_s N‖_F, a direction with σ ≥ ‖J_s N‖_F is
/// realised to ≥ 99 %, σ = 0.3 ‖J_s N‖_F to 90 %, and directions that would need joint
/// speeds ≫ 10 / ‖J_s N‖_F per unit point speed fade out smoothly (gain ≤ 1/(2 d_s)). The
/// tip task stays exact (the result is projected into N(J)); only the point task, a
/// repulsion heuristic, is approximated. A single [`crate::dcm::dcm_step`] keeps 0 (E18).
pub(crate) const POINT_DAMPING: f64 = 0.1;

/// The DCM of eq (56) (`Method::Paper`) or of E18 (`Method::TaskPriority`) with repulsive
/// characteristic points.
pub(crate) struct DcmMethod<'a> {
    method: Method,
    points: &'a [usize],
    alphas: Alphas<'a>,
    opt: DcmOptions,
    wanted: Vec<bool>,
    /// Ṗ_k and α_k held over the current step.
    pvel: Vec<[f64; 3]>,
    alpha_now: Vec<f64>,
}

impl<'a> DcmMethod<'a> {
    /// `points` are checked frame indices 1..=m−1, `alphas` checked against them.
    pub fn new(
        method: Method,
        m: usize,
        points: &'a [usize],
        alphas: Alphas<'a>,
        opt: &DcmOptions,
    ) -> Self {
        // segments whose clearance feeds a characteristic point (they meet at its frame)
        let mut wanted = vec![false; m];
        for &k in points {
            wanted[k - 1] = true;
            wanted[k] = true;
        }
        Self {
            method,
            points,
            alphas,
            opt: *opt,
            wanted,
            pvel: vec![[0.0; 3]; points.len()],
            alpha_now: vec![0.0; points.len()],
        }
    }
}

impl StepMethod for DcmMethod<'_> {
    fn distance_step(&self) -> f64 {
        DISTANCE_STEP
    }

    /// The repulsion's influence distance `DcmOptions::influence`.
    fn influence(&self) -> f64 {
        self.opt.influence
    }

    fn wanted_segments(&self) -> &[bool] {
        &self.wanted
    }

    fn begin_step(&mut self, st: &StepStart) -> Result<()> {
        let n_obs = st.obstacles.len();
        let span = self.opt.influence - self.opt.margin;
        let s = self.points.len();
        for (idx, &k) in self.points.iter().enumerate() {
            let mut v = Vector3::zeros();
            let mut wmax: f64 = 0.0;
            for o in 0..n_obs {
                let mut best: Option<&Closest> = None;
                for seg in [k - 1, k] {
                    if let Some(c) = st.clearance.entry(seg, o) {
                        if best.is_none_or(|b| c.clearance < b.clearance) {
                            best = Some(c);
                        }
                    }
                }
                if let Some(c) = best {
                    let w = ((self.opt.influence - c.clearance) / span).clamp(0.0, 2.0);
                    if w > 0.0 {
                        v += c.normal * (w * self.opt.repulsion_speed);
                        wmax = wmax.max(w);
                    }
                }
            }
            self.pvel[idx] = [v[0], v[1], v[2]];
            self.alpha_now[idx] = if wmax > 0.0 {
                match self.alphas {
                    Alphas::Auto => self.opt.alpha_max * wmax.min(1.0),
                    Alphas::Fixed(a) => a[idx],
                    Alphas::Schedule(a) => a[st.interval * s + idx],
                }
            } else {
                0.0
            };
        }
        Ok(())
    }

    fn velocity(&mut self, stage: Stage<'_>, out: &mut [f64]) -> Result<()> {
        let request = DcmRequest {
            tip_velocity: stage.tip_velocity,
            task: stage.task,
            points: self.points,
            point_velocities: &self.pvel,
            alphas: &self.alpha_now,
            damping: self.opt.damping,
            point_damping: POINT_DAMPING,
            method: self.method,
        };
        stage.ws.solve(&request, out)
    }

    fn alphas(&self) -> &[f64] {
        &self.alpha_now
    }

    /// The null-space velocity of the repulsion can grow many times over a substep chosen
    /// from its start (30× in the scene of `tests/unit/test_plan_verdict.py`); such steps were
    /// where the plans depended on dt (a 20 ms step at dt = 0.02 s lost 0.8–1 mm of tip
    /// tracking that 5 ms steps did not).
    fn stage_growth(&self) -> Option<f64> {
        Some(STAGE_GROWTH)
    }
}

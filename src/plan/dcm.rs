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
use super::validate::PlanOptions;
use super::Alphas;
use crate::dcm::{DcmRequest, Method};
use crate::error::Result;
use crate::obstacles::Closest;
use nalgebra::Vector3;

/// A substep whose later RK4 stages ask for a q̇ more than this many times larger (in norm)
/// than its first, by which its length was chosen, is taken again, shorter by that factor.
pub(crate) const STAGE_GROWTH: f64 = 2.0;

/// The DCM of eq (56) (`Method::Paper`) or of E18 (`Method::TaskPriority`) with repulsive
/// characteristic points.
pub(crate) struct DcmMethod<'a> {
    method: Method,
    points: &'a [usize],
    alphas: Alphas<'a>,
    opt: PlanOptions,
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
        opt: &PlanOptions,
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

//! `method = "qp"`: reactive whole-arm avoidance with hard clearance constraints (velocity
//! dampers on the continuous backbone, after Haviland and Corke's NEO), as a [`StepMethod`].
//! The law itself, its QP and its options are in [`crate::whole_arm`]; this module adapts it
//! to the planner: the tip-task velocity comes from the integrator (closed loop on the tip
//! error), the kinematics from its workspace and the closest points from its clearance table
//! (every pair within the dampers' influence distance, exact at the start of every integration
//! substep); the rows ∂d/∂q are computed there and held over the substep's RK4 stages,
//! with the clearance carried to first order, d(q) = d(q0) + (∂d/∂q)(q − q0) (the tip task
//! and the limits are evaluated at every stage). A step whose QP needed the feasibility slack
//! is a [`StepMethod::shortfall`] that fails the plan.

use super::method::{Stage, StepMethod, StepStart};
use super::validate::QpOptions;
use crate::error::Result;
use crate::model::Task;
use crate::robot::Robot;
use crate::whole_arm::{DamperOptions, WholeArmLaw};

/// Largest obstacle-distance change per substep (m).
pub(crate) const DISTANCE_STEP: f64 = 2e-3;

/// Slack σ (m/s) above which a step counts as having relaxed the clearance dampers.
pub(crate) const SLACK_TOLERANCE: f64 = 1e-9;

pub(crate) struct QpMethod {
    law: WholeArmLaw,
    options: DamperOptions,
    wanted: Vec<bool>,
    /// Largest slack of the current step, and where the first step with slack began.
    step_slack: f64,
    step_t: f64,
}

impl QpMethod {
    /// The law's options are [`QpOptions::dampers`] (λ = damping²).
    pub fn new(robot: &Robot, options: &QpOptions) -> Self {
        Self {
            law: WholeArmLaw::new(robot),
            options: options.dampers(),
            // every pair within the dampers' influence distance is a row: the integrator's
            // clearance table evaluates them exactly at the start of every substep
            wanted: vec![true; robot.n_segments()],
            step_slack: 0.0,
            step_t: 0.0,
        }
    }
}

impl StepMethod for QpMethod {
    fn wanted_segments(&self) -> &[bool] {
        &self.wanted
    }

    fn begin_step(&mut self, start: &StepStart) -> Result<()> {
        self.step_slack = 0.0;
        self.step_t = start.t;
        self.law
            .hold_closest(start.robot, start.q, start.clearance.exact(), &self.options)?;
        Ok(())
    }

    /// The dampers' influence distance d_i.
    fn influence(&self) -> f64 {
        self.options.influence
    }

    fn velocity(&mut self, stage: Stage<'_>, out: &mut [f64]) -> Result<()> {
        let mut xd = [0.0; 6];
        xd[..stage.tip_velocity.len()].copy_from_slice(stage.tip_velocity);
        let res = self.law.velocity_held(
            stage.robot,
            stage.ws.kinematics(),
            stage.q,
            &self.options,
            stage.task == Task::Pose,
            &xd,
            out,
        )?;
        self.step_slack = self.step_slack.max(res.slack);
        Ok(())
    }

    /// The held closest points carry the clearance to first order and the dampers act on the
    /// rate, so a substep may move the arm farther than the DCM's held repulsion allows.
    fn distance_step(&self) -> f64 {
        DISTANCE_STEP
    }

    fn shortfall(&self) -> Option<String> {
        (self.step_slack > SLACK_TOLERANCE).then(|| {
            if self.step_slack.is_finite() {
                format!(
                    "the QP relaxed the clearance dampers by {:.3e} m/s in the step from t = \
                     {:.3} s (an obstacle within damper_safety that the arm could not leave)",
                    self.step_slack, self.step_t
                )
            } else {
                format!(
                    "no velocity satisfied the limit dampers in the step from t = {:.3} s",
                    self.step_t
                )
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{plan_dcm, Alphas, PlanMethod, PlanOptions, TipPath};
    use crate::error::Error;
    use crate::scenarios::fig6;

    #[test]
    fn fig6_succeeds_and_keeps_the_safety_distance() {
        let mut sc = fig6();
        sc.options.method = PlanMethod::Qp.into();
        let plan = sc.run().unwrap_err();
        // fig6 defines a characteristic point, which qp refuses by name
        assert!(
            matches!(plan, Error::Domain { arg: "points", .. }),
            "{plan:?}"
        );
        let plan = plan_dcm(
            &sc.robot,
            &sc.q0,
            TipPath::Positions(&sc.path),
            sc.dt,
            &sc.obstacles,
            &[],
            Alphas::Auto,
            &sc.options,
        )
        .unwrap();
        assert!(plan.success, "{}", plan.reason);
        assert!(plan.min_clearance() > 0.0015, "{}", plan.min_clearance());
        // the same with alphas given: refused by name
        let e = plan_dcm(
            &sc.robot,
            &sc.q0,
            TipPath::Positions(&sc.path),
            sc.dt,
            &sc.obstacles,
            &[],
            Alphas::Fixed(&[]),
            &PlanOptions {
                method: PlanMethod::Qp.into(),
                ..sc.options
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::Domain { arg: "alphas", .. }), "{e:?}");
    }
}

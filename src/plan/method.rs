//! The step interface: what a planning method is given and what it returns.
//!
//! The integrator ([`super::integrate`]) owns the time loop, the reference, the closed-loop tip
//! law, the limits and the recording. A method only turns "the robot at q, now, with this tip
//! velocity wanted and these obstacles around" into q̇. It is called in two places:
//!
//! * [`StepMethod::begin_step`] once at the start of every integration (sub)step, at the
//!   substep's start configuration, with the exact clearance table there: quantities the
//!   method holds over the step (zero-order hold) are computed here;
//! * [`StepMethod::velocity`] at each of the four RK4 stages of the step, with the stage's
//!   configuration (its kinematics loaded in the workspace) and the closed-loop tip-task
//!   velocity ẋ = ẋ_d + K·e of that stage; it writes q̇ (2m values, in the plan's
//!   coordinates).

use crate::clearance::ClearanceTable;
use crate::dcm::DcmWorkspace;
use crate::error::Result;
use crate::model::{Coordinates, Task};
use crate::obstacles::Obstacle;
use crate::robot::{Pose, Robot};

/// The state at the start of an integration (sub)step. (Not every method reads every field.)
#[allow(dead_code)]
pub(crate) struct StepStart<'a> {
    pub robot: &'a Robot,
    pub coords: Coordinates,
    /// Configuration at the start of the step.
    pub q: &'a [f64],
    /// Time (s) at the start of the step.
    pub t: f64,
    /// Index i of the sample interval [t_i, t_{i+1}] the step lies in.
    pub interval: usize,
    /// Frames Σ0 … Σm at q.
    pub frames: &'a [Pose],
    pub obstacles: &'a [Obstacle],
    /// Exact closest approaches at q (see [`StepMethod::wanted_segments`]).
    pub clearance: &'a ClearanceTable,
}

/// One RK4 stage of a step. (Not every method reads every field.)
#[allow(dead_code)]
pub(crate) struct Stage<'a> {
    pub robot: &'a Robot,
    pub coords: Coordinates,
    /// The stage configuration.
    pub q: &'a [f64],
    /// Time (s) of the stage.
    pub t: f64,
    pub task: Task,
    /// Closed-loop tip-task velocity ẋ at the stage (`task.rows()` values, base frame, hybrid
    /// rows: [ṗ] or [ṗ; ω]).
    pub tip_velocity: &'a [f64],
    pub obstacles: &'a [Obstacle],
    /// Holds the kinematics (twist columns, frames) at `q`; its solvers may be used.
    pub ws: &'a mut DcmWorkspace,
}

/// A planning method: one implementation per module of `src/plan/`.
pub(crate) trait StepMethod {
    /// Segments whose clearance to every obstacle within the influence distance the method
    /// needs exactly in [`StepStart::clearance`] (length m); the minimum is always exact.
    fn wanted_segments(&self) -> &[bool];

    /// The distance (m) within which the pairs of [`Self::wanted_segments`] are evaluated
    /// exactly, and beyond which the substep control does not cap their distance change.
    fn influence(&self) -> f64;

    /// Called at the start of every (sub)step.
    fn begin_step(&mut self, start: &StepStart) -> Result<()>;

    /// Writes q̇ (2m values, coordinates of the plan) at one RK4 stage.
    fn velocity(&mut self, stage: Stage<'_>, out: &mut [f64]) -> Result<()>;

    /// The scale factors α in use since the last `begin_step`, one per characteristic point
    /// (recorded in `Plan::alphas`); empty for a method without points.
    fn alphas(&self) -> &[f64] {
        &[]
    }

    /// The largest change of an obstacle distance per substep (m) the method's accuracy
    /// allows (the integrator also bounds it by a fraction of the clearance).
    fn distance_step(&self) -> f64;

    /// The integrator chooses a substep's length from q̇ at its start (the first RK4 stage);
    /// with Some(g), a substep whose later stages ask for a q̇ more than g times larger (in
    /// norm) is taken again, shorter by that factor (at most a few times). None: stages are
    /// not checked.
    fn stage_growth(&self) -> Option<f64> {
        None
    }

    /// A shortfall of the last step that makes the plan fail even if every sample is within
    /// tolerance (e.g. a relaxed hard constraint), described for the plan's `reason`; None
    /// when the method did what it was asked.
    fn shortfall(&self) -> Option<String> {
        None
    }
}

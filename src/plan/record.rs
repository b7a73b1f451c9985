//! The recorded plan: every per-sample quantity, written at the path's samples.

use super::clearance::ClearanceTable;
use super::path::TipReference;
use crate::dcm::DcmWorkspace;
use crate::error::Result;
use crate::model::{Coordinates, Reference};
use crate::obstacles::Obstacle;
use crate::robot::Robot;

/// A planned motion; every per-step array has T rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Number of samples T.
    pub n_steps: usize,
    /// 2m, n_tendons and the number of characteristic points s.
    pub n_config: usize,
    pub n_tendons: usize,
    pub n_points: usize,
    /// t_i = i·dt (s).
    pub t: Vec<f64>,
    /// T × 2m configurations in `PlanOptions::coords`.
    pub q: Vec<f64>,
    /// T × n_tendons base-referenced tendon lengths (m).
    pub tendon_lengths: Vec<f64>,
    /// |x_d − p| per step (m).
    pub tip_position_error: Vec<f64>,
    /// Angle of R_d Rᵀ per step (rad); NaN for a position task (orientation free).
    pub tip_orientation_error: Vec<f64>,
    /// Smallest clearance over obstacles and the whole backbone per step (m; +inf without
    /// obstacles).
    pub clearance: Vec<f64>,
    /// T × s scale factors actually used in the step starting at each sample (0: inactive).
    pub alphas: Vec<f64>,
    /// Whether any clearance was < 0.
    pub collided: bool,
    /// T × m: segment saturated at the end of the step reaching each sample.
    pub clipped: Vec<bool>,
    /// Number of saturations.
    pub clip_count: usize,
}

impl Plan {
    pub fn max_tip_position_error(&self) -> f64 {
        self.tip_position_error.iter().cloned().fold(0.0, f64::max)
    }
    /// Max orientation error (rad), NaN for a position task.
    pub fn max_tip_orientation_error(&self) -> f64 {
        self.tip_orientation_error
            .iter()
            .cloned()
            .fold(f64::NAN, f64::max)
    }
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().cloned().fold(f64::INFINITY, f64::min)
    }
}

/// Writes the samples of a plan.
pub(crate) struct Recorder<'a> {
    pub plan: Plan,
    robot: &'a Robot,
    coords: Coordinates,
    reference: &'a TipReference,
    obstacles: &'a [Obstacle],
    influence: f64,
}

impl<'a> Recorder<'a> {
    pub fn new(
        robot: &'a Robot,
        coords: Coordinates,
        reference: &'a TipReference,
        obstacles: &'a [Obstacle],
        influence: f64,
        n_points: usize,
    ) -> Self {
        let t_len = reference.len();
        let (m, n, nt) = (robot.n_segments(), robot.n_config(), robot.n_tendons());
        let plan = Plan {
            n_steps: t_len,
            n_config: n,
            n_tendons: nt,
            n_points,
            t: (0..t_len).map(|i| i as f64 * reference.dt).collect(),
            q: vec![0.0; t_len * n],
            tendon_lengths: vec![0.0; t_len * nt],
            tip_position_error: vec![0.0; t_len],
            tip_orientation_error: vec![f64::NAN; t_len],
            clearance: vec![f64::INFINITY; t_len],
            alphas: vec![0.0; t_len * n_points],
            collided: false,
            clipped: vec![false; t_len * m],
            clip_count: 0,
        };
        Self {
            plan,
            robot,
            coords,
            reference,
            obstacles,
            influence,
        }
    }

    /// Records sample i at q, whose kinematics `ws` holds, and refreshes `table` at q.
    pub fn sample(
        &mut self,
        i: usize,
        q: &[f64],
        ws: &DcmWorkspace,
        table: &mut ClearanceTable,
        wanted: &[bool],
    ) -> Result<()> {
        let (n, nt) = (self.plan.n_config, self.plan.n_tendons);
        let plan = &mut self.plan;
        plan.q[i * n..(i + 1) * n].copy_from_slice(q);
        let (e, a) = self.reference.errors(i, &ws.tip_pose());
        plan.tip_position_error[i] = e;
        plan.tip_orientation_error[i] = a;
        let c = table.update(
            self.robot,
            q,
            self.coords,
            ws.frames(),
            self.obstacles,
            self.influence,
            wanted,
        );
        plan.clearance[i] = c;
        if c < 0.0 {
            plan.collided = true;
        }
        self.robot.tendon_lengths_into(
            q,
            self.coords,
            Reference::Base,
            &mut plan.tendon_lengths[i * nt..(i + 1) * nt],
        )
    }

    /// Flags segment `seg` as saturated at sample i (counted once per sample).
    pub fn clip(&mut self, i: usize, seg: usize) {
        let m = self.robot.n_segments();
        let flag = &mut self.plan.clipped[i * m + seg];
        if !*flag {
            *flag = true;
            self.plan.clip_count += 1;
        }
    }

    /// The α row of sample i.
    pub fn alphas(&mut self, i: usize, alphas: &[f64]) {
        let s = self.plan.n_points;
        if s > 0 {
            self.plan.alphas[i * s..(i + 1) * s].copy_from_slice(alphas);
        }
    }
}

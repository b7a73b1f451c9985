//! The kinematic cache shared by the DCM step, the planner's integrator and the whole-arm
//! law: every segment's spatial twist columns and all frames at one configuration, from one
//! walk along the chain.

use crate::error::Result;
use crate::model::Coordinates;
use crate::robot::{Pose, Robot};
use nalgebra::Vector3;

/// Kinematic quantities at one configuration: spatial twist columns of every segment (in the
/// base frame, rows [v; ω]) and the origins of all frames. Hybrid position rows of the origin
/// of frame k are v_c + ω_c × p_k for the columns c < 2k.
#[derive(Debug, Clone)]
pub(crate) struct Kinematics {
    /// 2m columns of 6 values.
    pub cols: Vec<[f64; 6]>,
    /// Frames Σ0 … Σm.
    pub frames: Vec<Pose>,
}

impl Kinematics {
    pub fn new(m: usize) -> Self {
        Self {
            cols: vec![[0.0; 6]; 2 * m],
            frames: vec![Pose::identity(); m + 1],
        }
    }

    /// Fills the columns and frames at q. q is not checked here.
    pub fn update(&mut self, robot: &Robot, q: &[f64], coords: Coordinates) -> Result<()> {
        let m = robot.n_segments();
        let (cols, frames) = (&mut self.cols, &mut self.frames);
        frames[0] = Pose::identity();
        robot.visit_chain::<true>(
            q,
            coords,
            robot.convention(),
            m - 1,
            robot.segments()[m - 1].length(),
            |c, x| cols[c] = [x[0], x[1], x[2], x[3], x[4], x[5]],
            |k, t| frames[k] = *t,
        )?;
        Ok(())
    }

    /// Hybrid position row entries of the origin of frame k for column c (c < 2k).
    #[inline]
    pub fn hybrid_position_col(&self, c: usize, p: &Vector3<f64>) -> [f64; 3] {
        let x = &self.cols[c];
        // ṗ = v + ω × p
        [
            x[0] + x[4] * p[2] - x[5] * p[1],
            x[1] + x[5] * p[0] - x[3] * p[2],
            x[2] + x[3] * p[1] - x[4] * p[0],
        ]
    }

    pub fn tip(&self) -> &Pose {
        self.frames.last().unwrap()
    }
}

//! The discrete disk chain: the physical robot with n spacer disks per segment, each pair of
//! disks joined by a straight half-link, a bend δ = κℓ/n about the axis ⟂ to the bending
//! plane, and another half-link (the MuJoCo model of ERRATA E7). Its end-disk orientation is the
//! constant-curvature one; positions differ from the arc by O(1/n²).

use crate::error::{Error, Result};
use crate::model::{Convention, Coordinates};
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix3, Vector3};

impl Robot {
    /// Disks per segment, from `override_n` or each segment's `disks`.
    pub fn disk_counts(&self, override_n: Option<usize>) -> Result<Vec<usize>> {
        if override_n == Some(0) {
            return Err(Error::Domain {
                arg: "disks_per_segment",
                reason: "must be a positive integer".into(),
            });
        }
        self.segments()
            .iter()
            .enumerate()
            .map(|(i, s)| {
                override_n.or(s.disks()).ok_or_else(|| Error::Domain {
                    arg: "disks_per_segment",
                    reason: format!(
                        "segment {} declares no disks; pass disks_per_segment",
                        i + 1
                    ),
                })
            })
            .collect()
    }

    /// Frames of the base disk and of every disk of the chain, in order.
    pub fn disk_frames(
        &self,
        q: &[f64],
        coords: Coordinates,
        override_n: Option<usize>,
    ) -> Result<Vec<Pose>> {
        self.check_q(q)?;
        if self.convention() == Convention::Paper {
            return Err(Error::Domain {
                arg: "convention",
                reason: "disk frames are physical frames; build the robot with \
                         convention='torsion_free' (ERRATA E17)"
                    .into(),
            });
        }
        let counts = self.disk_counts(override_n)?;
        let mut out = Vec::with_capacity(1 + counts.iter().sum::<usize>());
        let mut t = Pose::identity();
        out.push(t);
        for (i, seg) in self.segments().iter().enumerate() {
            let n = counts[i];
            let ds = seg.length() / n as f64;
            let arc = self.arc(q, coords, i, ds);
            let half = Pose {
                r: Matrix3::identity(),
                p: Vector3::new(0.0, 0.0, 0.5 * ds),
            };
            let bend = Pose {
                r: arc.rotation_tf(),
                p: Vector3::zeros(),
            };
            let step = half.compose(&bend).compose(&half);
            for _ in 0..n {
                t = t.compose(&step);
                out.push(t);
            }
        }
        Ok(out)
    }
}

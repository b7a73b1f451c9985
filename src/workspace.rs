//! Configuration limits, seeded sampling of the reachable workspace, and manipulability.
//!
//! **Limits** are [`Robot::curvature_limits`] (in [`crate::robot`]).
//!
//! **Sampling** is uniform over that disk (in curvature-vector coordinates, D1) for every
//! segment independently, from a counter-based generator: sample i depends on (seed, i) only,
//! so parallel and serial runs agree bit for bit.

use crate::error::{Error, Result};
use crate::math::SplitMix64;
use crate::model::to_curvature;
use crate::model::{Convention, Coordinates, JacobianKind};
use crate::robot::{Point, Pose, Robot};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Largest number of f64 values a single result may hold (2²⁸ values, 2 GiB): a count argument
/// (`samples`, a batch size) whose result would be larger is refused up front by
/// [`check_count`], before anything is allocated.
pub const MAX_RESULT_VALUES: usize = 1 << 28;

/// Refuses `count` items of `values_per_item` f64 values each when the result would exceed
/// [`MAX_RESULT_VALUES`] (or overflow usize); the error names `arg` and the size.
pub fn check_count(arg: &'static str, count: usize, values_per_item: usize) -> Result<()> {
    match count.checked_mul(values_per_item) {
        Some(n) if n <= MAX_RESULT_VALUES => Ok(()),
        total => Err(Error::Domain {
            arg,
            reason: format!(
                "{count} items of {values_per_item} values each ({}) exceed the bound of \
                 {MAX_RESULT_VALUES} values (2 GiB) per result; split the work into smaller \
                 calls",
                total.map_or_else(
                    || "beyond the address space".to_string(),
                    |n| format!("{n} values, {:.3e} bytes", n as f64 * 8.0)
                )
            ),
        }),
    }
}

impl Robot {
    /// A random configuration in curvature coordinates, uniform over every segment's disk
    /// |κ_k| ≤ scale·K_k.
    pub fn random_curvature_config(
        &self,
        limits: &[f64],
        scale: f64,
        rng: &mut SplitMix64,
        out: &mut [f64],
    ) {
        for (k, &lim) in limits.iter().enumerate() {
            let r = scale * lim * rng.uniform().sqrt();
            let (s, c) = (2.0 * PI * rng.uniform()).sin_cos();
            out[2 * k] = r * c;
            out[2 * k + 1] = r * s;
        }
    }
}

/// Which Jacobian a manipulability measure is taken of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ManipulabilityKind {
    /// The 3 × 2m tip position Jacobian (m per 1/m).
    Position,
    /// The 6 × 2m hybrid Jacobian [ṗ; ω] (mixed units: m and rad per 1/m).
    Hybrid,
}

impl ManipulabilityKind {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "position" => Ok(Self::Position),
            "hybrid" => Ok(Self::Hybrid),
            _ => Err(Error::Choice {
                arg: "kind",
                got: s.into(),
                expected: "'position', 'hybrid'",
            }),
        }
    }
}

/// Yoshikawa's measure w = √det(J Jᵀ) = Π σ_i (0 when J has more rows than columns) and the
/// condition number σ_max/σ_min over the min(rows, cols) singular values, from a row-major
/// `rows` × `cols` matrix.
///
/// J is rank-deficient when a singular value is 0 or *numerically* 0: σ ≤ max(rows, cols)·ε·σ_max
/// (numpy's `matrix_rank` rule). Such a σ carries no significant digit (a backward-stable SVD
/// is exact only to ε·σ_max), so then w = 0 and the condition is +∞. This also keeps a
/// Jacobian with a column of ~1e150 (the paper frame near κ = 0 in curvature coordinates)
/// from giving w = σ_max·(noise)·… = ∞·0 = NaN. Otherwise w is the product, +∞ only
/// if w itself exceeds the float range (a partial product overflows only if σ_max > 1e154,
/// and then every σ > max(rows, cols)·ε·σ_max exceeds 1). NaN (both) for a non-finite J.
pub fn manipulability_of(j: &[f64], rows: usize, cols: usize) -> (f64, f64) {
    // nalgebra's SVD does not terminate on non-finite input: never hand it one
    if j.iter().any(|v| !v.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let jm = DMatrix::from_row_slice(rows, cols, j);
    let sv = jm.singular_values();
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    let smin = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    let negligible = rows.max(cols) as f64 * f64::EPSILON * smax;
    if smax == 0.0 || smin <= negligible {
        return (0.0, f64::INFINITY);
    }
    let w = if rows > cols {
        0.0
    } else {
        sv.iter().product::<f64>()
    };
    (w, smax / smin)
}

impl Robot {
    /// (Yoshikawa measure, condition number) of the tip Jacobian at q, taken with respect to
    /// the curvature-vector coordinates (D1) whatever `coords` q is given in, so that it is
    /// smooth at the straight pose (ERRATA S1, S6).
    pub fn manipulability(
        &self,
        q: &[f64],
        coords: Coordinates,
        kind: ManipulabilityKind,
    ) -> Result<(f64, f64)> {
        self.check_q(q)?;
        let n = self.n_config();
        let mut x = vec![0.0; n];
        to_curvature(q, coords, &mut x);
        let mut jac = vec![0.0; 6 * n];
        self.jacobian_into(
            &x,
            Coordinates::Curvature,
            Point::Frame(self.n_segments()),
            JacobianKind::Hybrid,
            &mut jac,
        )?;
        let rows = match kind {
            ManipulabilityKind::Position => 3,
            ManipulabilityKind::Hybrid => 6,
        };
        let (wy, cond) = manipulability_of(&jac[..rows * n], rows, n);
        if wy.is_nan() || cond.is_nan() {
            return Err(Error::Domain {
                arg: "q",
                reason: "the Jacobian at this configuration is not finite; no manipulability \
                         measure exists"
                    .into(),
            });
        }
        if wy.is_infinite() {
            return Err(Error::Domain {
                arg: "q",
                reason: "the Yoshikawa measure Π σ of the Jacobian at this configuration \
                         exceeds the float range"
                    .into(),
            });
        }
        Ok((wy, cond))
    }

    /// Number of values per workspace sample: q (2m, kappa_phi), tip position (3), tip
    /// rotation (9, row-major), position Yoshikawa measure, position condition number.
    pub fn workspace_stride(&self) -> usize {
        self.n_config() + 3 + 9 + 2
    }

    /// Samples `samples` configurations uniformly in the limits (see the module docs) and
    /// writes, per sample, the values listed by [`Robot::workspace_stride`]. Parallel on rayon;
    /// sample i depends only on (seed, i).
    pub fn sample_workspace_into(&self, samples: usize, seed: u64, out: &mut [f64]) -> Result<()> {
        let stride = self.workspace_stride();
        if out.len() != samples * stride {
            return Err(Error::Shape {
                arg: "out",
                expected: format!("({samples} * {stride},)"),
                got: format!("({},)", out.len()),
            });
        }
        let limits = self.curvature_limits();
        let n = self.n_config();
        let one = |i: usize, row: &mut [f64]| -> Result<()> {
            let mut rng = SplitMix64::stream(seed, i as u64);
            let mut x = vec![0.0; n];
            self.random_curvature_config(&limits, 1.0, &mut rng, &mut x);
            let mut jac = vec![0.0; 6 * n];
            let tip = tip_pose_and_jacobian(self, &x, Some(&mut jac));
            // kappa_phi of the robot's own convention (paper: φ_i = ψ_i − ψ_{i−1}, E17)
            let mut prev = 0.0;
            for k in 0..self.n_segments() {
                let (kx, ky) = (x[2 * k], x[2 * k + 1]);
                let kappa = kx.hypot(ky);
                let psi = if kappa > 0.0 { ky.atan2(kx) } else { 0.0 };
                row[2 * k] = kappa;
                row[2 * k + 1] = match self.convention() {
                    Convention::TorsionFree => psi,
                    Convention::Paper if kappa > 0.0 => {
                        let d = psi - prev;
                        prev = psi;
                        d.sin().atan2(d.cos())
                    }
                    Convention::Paper => 0.0,
                };
            }
            row[n..n + 3].copy_from_slice(tip.p.as_slice());
            for a in 0..3 {
                for b in 0..3 {
                    row[n + 3 + 3 * a + b] = tip.r[(a, b)];
                }
            }
            let (w, c) = manipulability_of(&jac[..3 * n], 3, n);
            row[n + 12] = w;
            row[n + 13] = c;
            Ok(())
        };
        if samples < 64 {
            for (i, row) in out.chunks_exact_mut(stride).enumerate() {
                one(i, row)?;
            }
            Ok(())
        } else {
            out.par_chunks_exact_mut(stride)
                .enumerate()
                .with_min_len(64)
                .try_for_each(|(i, row)| one(i, row))
        }
    }
}

/// Tip pose of the torsion-free chain at curvature coordinates `x` and, when `jac` is given,
/// its 6 × 2m hybrid Jacobian [ṗ; ω] (row-major) in curvature coordinates, from one chain walk.
/// It ignores the robot's convention (the caller handles the paper frame). No allocation.
pub(crate) fn tip_pose_and_jacobian(robot: &Robot, x: &[f64], jac: Option<&mut [f64]>) -> Pose {
    let (conv, coords) = (Convention::TorsionFree, Coordinates::Curvature);
    let m = robot.n_segments();
    // torsion-free in curvature coordinates fails only for a non-finite x: then the pose is
    // NaN, as the arithmetic would give, so the caller's residual test rejects the step
    let result = match jac {
        None => {
            let len = robot.segments()[m - 1].length();
            robot.visit_chain::<false>(x, coords, conv, m - 1, len, |_, _| {}, |_, _| {})
        }
        Some(out) => {
            robot.jacobian_pose_into(x, coords, conv, Point::Frame(m), JacobianKind::Hybrid, out)
        }
    };
    result.unwrap_or(Pose {
        r: nalgebra::Matrix3::from_element(f64::NAN),
        p: nalgebra::Vector3::from_element(f64::NAN),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Segment;
    use nalgebra::{Matrix3, Vector3};

    fn robot(conv: Convention) -> Robot {
        let segs = (0..3)
            .map(|_| Segment::new(0.2, 0.015, None, None, None, Some(10.0)).unwrap())
            .collect();
        Robot::new(segs, conv).unwrap()
    }

    #[test]
    fn samples_are_deterministic_fk_of_limited_configurations() {
        for conv in [Convention::TorsionFree, Convention::Paper] {
            let r = robot(conv);
            let s = r.workspace_stride();
            let (mut a, mut b) = (vec![0.0; 200 * s], vec![0.0; 300 * s]);
            r.sample_workspace_into(200, 9, &mut a).unwrap();
            r.sample_workspace_into(300, 9, &mut b).unwrap();
            assert_eq!(a[..], b[..200 * s]);
            for row in a.chunks_exact(s) {
                let q = &row[..6];
                assert!((0..3).all(|k| q[2 * k] <= 10.0));
                let tip = *r.frames(q, Coordinates::KappaPhi).unwrap().last().unwrap();
                assert!((tip.p - Vector3::from_column_slice(&row[6..9])).norm() < 1e-14);
                if conv == Convention::TorsionFree {
                    let rot = Matrix3::from_row_slice(&row[9..18]);
                    assert!((tip.r - rot).abs().max() < 1e-14);
                }
                let (w, c) = r
                    .manipulability(q, Coordinates::KappaPhi, ManipulabilityKind::Position)
                    .unwrap();
                if conv == Convention::TorsionFree {
                    assert!(
                        (w - row[18]).abs() <= 1e-12 * w.max(1e-300)
                            && (c - row[19]).abs() <= 1e-9 * c
                    );
                }
            }
        }
    }

    #[test]
    fn manipulability_at_the_straight_arm() {
        let r = robot(Convention::TorsionFree);
        let (w, c) = r
            .manipulability(
                &[0.0; 6],
                Coordinates::Curvature,
                ManipulabilityKind::Position,
            )
            .unwrap();
        assert!(w.abs() < 1e-15 && c == f64::INFINITY);
        let (w, c) = r
            .manipulability(
                &[1.0, 0.2, 3.0, 1.0, 5.0, -2.0],
                Coordinates::KappaPhi,
                ManipulabilityKind::Hybrid,
            )
            .unwrap();
        assert!(w > 0.0 && c.is_finite());
        assert!(ManipulabilityKind::parse("body").is_err());
    }

    #[test]
    fn manipulability_of_badly_scaled_and_huge_jacobians() {
        // the paper frame near κ = 0 in curvature coordinates has a hybrid column of
        // ~1/κ = 1e140; the other singular values are lost in its rounding (rank-deficient)
        let segs = (0..3)
            .map(|_| Segment::new(1e-6, 1e-9, None, None, None, None).unwrap())
            .collect();
        let r = Robot::new(segs, Convention::Paper).unwrap();
        for kappa in [1.01e-150, 1e-140, 1e-120, 1e-100] {
            for a in [5e8, 1.0] {
                let q = [a, 1.0, a, 0.0, kappa, 0.0];
                for kind in [ManipulabilityKind::Position, ManipulabilityKind::Hybrid] {
                    for c in [Coordinates::KappaPhi, Coordinates::Curvature] {
                        let (w, cond) = r.manipulability(&q, c, kind).unwrap();
                        assert!(w.is_finite() && w >= 0.0, "{q:?} {kind:?}: {w}");
                        assert!(cond >= 1.0 && !cond.is_nan(), "{q:?} {kind:?}: {cond}");
                    }
                }
            }
        }
        // exact values: diagonal and numerically rank-deficient matrices
        let d = [3.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.5];
        let (w, c) = manipulability_of(&d, 3, 3);
        assert!((w - 3.0).abs() < 1e-15 && (c - 6.0).abs() < 1e-14);
        let d = [1e140, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1e-6];
        assert_eq!(manipulability_of(&d, 3, 3), (0.0, f64::INFINITY));
        // a measure beyond the float range: +∞ here (a named refusal from Robot)
        let (w, c) = manipulability_of(&[1e200, 0.0, 0.0, 2e200], 2, 2);
        assert!(w == f64::INFINITY && (c - 2.0).abs() < 1e-15);
        let (w, _) = manipulability_of(&[1e150, 0.0, 0.0, 1e150], 2, 2);
        assert!((w / 1e300 - 1.0).abs() < 1e-15, "{w}");
        assert!(manipulability_of(&[f64::NAN, 0.0], 1, 2).0.is_nan());
    }
}

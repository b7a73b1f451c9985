//! Statics of the disk chain under tendon pulls, gravity and a tip wrench: the equilibrium
//! shape MuJoCo reaches for the model `tdcr.mjcf.to_mjcf` writes (ERRATA E7), by Newton's
//! method on the joint moments with analytic derivatives.
//!
//! The model, exactly as exported: per segment n disks at pitch ds = ℓ/n; a ball joint halfway
//! between neighbouring disks with isotropic stiffness EI/ds (bending and torsion, GJ = EI);
//! every tendon a chain of straight chords between its holes (R cos β, R sin β, 0) on the base
//! disk and every disk up to the end disk of its segment, with energy T·L; each moving disk's
//! weight m·g at its origin; the tip force and moment (base-frame components) at the end
//! disk's origin. Units SI (m, N, N·m, kg, m/s², rad).

mod banded;
mod chain;
mod continuation;
mod fit;
mod joints;
mod solve;
#[cfg(test)]
mod tests;

pub use chain::Chain;
pub use continuation::Path;
pub use joints::Hinge;

use crate::error::{check_finite, check_len, Error, Result};
use crate::model::Coordinates;
use crate::robot::{Pose, Robot};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Options of [`Robot::statics`]; per-segment values have one entry per segment.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticsOptions {
    /// Disks per segment (≥ 1 each).
    pub disks: Vec<usize>,
    /// Flexural rigidity EI per segment (N·m², > 0).
    pub bending_stiffness: Vec<f64>,
    /// Mass of each moving disk per segment (kg, ≥ 0).
    pub disk_mass: Vec<f64>,
    /// Gravitational acceleration (m/s², base frame).
    pub gravity: [f64; 3],
    /// Force and moment on the end disk, at its origin (N, N·m; base frame).
    pub tip_force: [f64; 3],
    pub tip_moment: [f64; 3],
    /// Initial configuration (robot's convention, kappa_phi); None: κ = M/EI per segment.
    pub q0: Option<Vec<f64>>,
    /// Converged when ‖g‖∞ ≤ tolerance × (largest single moment acting on a joint).
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl StaticsOptions {
    /// The defaults of `to_mjcf` for `robot`: each segment's disks (10 where unset),
    /// EI = 0.01 N·m², disk mass 1 g, no gravity and no tip load.
    pub fn for_robot(robot: &Robot) -> Self {
        let m = robot.n_segments();
        Self {
            disks: robot
                .segments()
                .iter()
                .map(|s| s.disks().unwrap_or(10))
                .collect(),
            bending_stiffness: vec![0.01; m],
            disk_mass: vec![1e-3; m],
            gravity: [0.0; 3],
            tip_force: [0.0; 3],
            tip_moment: [0.0; 3],
            q0: None,
            tolerance: 1e-10,
            max_iterations: 50,
        }
    }
}

/// The equilibrium (or the best point found) of [`Robot::statics`].
#[derive(Debug, Clone)]
pub struct StaticsResult {
    /// Base disk, then every disk of every segment (1 + Σn frames; physical, torsion-bearing).
    pub disk_frames: Vec<Pose>,
    /// Per segment the (κ, φ) whose discrete constant-curvature chain best fits its disks
    /// (robot's convention), and the largest distance of a disk from that chain (m).
    pub q: Vec<f64>,
    pub fit_residual: Vec<f64>,
    /// Base-referenced tendon lengths (m).
    pub tendon_lengths: Vec<f64>,
    pub converged: bool,
    pub reason: String,
    pub iterations: usize,
    /// ‖g‖∞ (N·m) at the result and the threshold it had to meet.
    pub residual: f64,
    pub tolerance: f64,
    /// Smallest eigenvalue of the symmetrised stiffness ∂g/∂ω (N·m/rad); under a tip moment
    /// where that is ≤ 0, the smallest real part of ∂g/∂ω's own eigenvalues; NaN if not
    /// reached.
    pub min_stiffness_eigenvalue: f64,
    /// d(tip position, tip rotation)/d(tensions), 6 × n_tendons row-major (m/N, rad/N; the
    /// rotation as a base-frame rotation vector). NaN unless converged.
    pub tip_jacobian: Vec<f64>,
    /// How the equilibrium was reached: Newton from the start, or continuation in the load.
    pub path: Path,
}

impl Robot {
    /// Static equilibrium of the disk chain under `tensions` (N, ≥ 0, `tendon_lengths` order)
    /// and the loads of `opts`. Bad input is an error naming the argument; a solve that fails
    /// (buckling, no convergence) is a result with `converged = false` and a reason.
    pub fn statics(&self, tensions: &[f64], opts: &StaticsOptions) -> Result<StaticsResult> {
        self.check_statics(tensions, opts)?;
        let chain = self.statics_chain(tensions, opts);
        let rot0 = self.statics_start(tensions, opts);
        let tol_rel = opts.tolerance;
        let out = solve::newton(&chain, rot0, tol_rel, opts.max_iterations);
        let (out, path) = continuation::rescue(&chain, out, tol_rel, opts.max_iterations);
        let lengths = chain.tendon_lengths(&out.state);
        let (world, origin) = (&out.state.world, &out.state.origin);
        Ok(self.statics_result(opts, world, origin, lengths, &out, path))
    }

    /// The result of either joint model from its disks' world rotations and origins (base disk
    /// first), its tendon lengths, its solver's outcome and the path that reached it.
    fn statics_result<S>(
        &self,
        opts: &StaticsOptions,
        world: &[Matrix3<f64>],
        origin: &[Vector3<f64>],
        tendon_lengths: Vec<f64>,
        out: &solve::Outcome<S>,
        path: Path,
    ) -> StaticsResult {
        let disk_frames: Vec<Pose> = world
            .iter()
            .zip(origin)
            .map(|(r, p)| Pose { r: *r, p: *p })
            .collect();
        let (mut q, fit_residual) = fit::fit_segments(self, &opts.disks, &disk_frames);
        self.convention().from_torsion_free(&mut q);
        StaticsResult {
            disk_frames,
            q,
            fit_residual,
            tendon_lengths,
            converged: out.converged,
            reason: out.reason.clone(),
            iterations: out.iterations,
            residual: out.residual,
            tolerance: out.tolerance,
            min_stiffness_eigenvalue: out.min_eigenvalue,
            tip_jacobian: out.tip_jacobian.clone(),
            path,
        }
    }

    fn check_statics(&self, tensions: &[f64], opts: &StaticsOptions) -> Result<()> {
        let m = self.n_segments();
        check_len("tensions", tensions, self.n_tendons())?;
        check_finite("tensions", tensions)?;
        if let Some(i) = tensions.iter().position(|&t| t < 0.0) {
            return Err(Error::Domain {
                arg: "tensions",
                reason: format!("tensions[{i}] = {} N: tendons only pull (≥ 0)", tensions[i]),
            });
        }
        if opts.disks.len() != m {
            return Err(Error::Shape {
                arg: "disks_per_segment",
                expected: format!("({m},)"),
                got: format!("({},)", opts.disks.len()),
            });
        }
        if opts.disks.contains(&0) {
            return Err(Error::Domain {
                arg: "disks_per_segment",
                reason: "must be positive integers".into(),
            });
        }
        for (arg, v, positive) in [
            ("bending_stiffness", &opts.bending_stiffness, true),
            ("disk_mass", &opts.disk_mass, false),
        ] {
            check_len(arg, v, m)?;
            check_finite(arg, v)?;
            if let Some(i) = v
                .iter()
                .position(|&x| if positive { x <= 0.0 } else { x < 0.0 })
            {
                let bound = if positive { "> 0" } else { "≥ 0" };
                return Err(Error::Domain {
                    arg,
                    reason: format!("[{i}] = {} must be {bound}", v[i]),
                });
            }
        }
        check_finite("gravity", &opts.gravity)?;
        check_finite("tip_force", &opts.tip_force)?;
        check_finite("tip_moment", &opts.tip_moment)?;
        if let Some(q0) = &opts.q0 {
            self.check_q(q0).map_err(|e| e.for_arg("q0"))?;
        }
        if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
            return Err(Error::Domain {
                arg: "tolerance",
                reason: format!("must be finite and > 0, got {}", opts.tolerance),
            });
        }
        if opts.max_iterations == 0 {
            return Err(Error::Domain {
                arg: "max_iterations",
                reason: "must be ≥ 1".into(),
            });
        }
        Ok(())
    }

    /// The chain of `to_mjcf`: a tendon of segment i has holes at its own radius on the base
    /// disk and on every disk of segments 1 … i and ends on the end disk of segment i.
    fn statics_chain(&self, tensions: &[f64], opts: &StaticsOptions) -> Chain {
        let g = Vector3::from(opts.gravity);
        let mut chain = Chain {
            ds: Vec::new(),
            segment: Vec::new(),
            stiffness: Vec::new(),
            weight: Vec::new(),
            hole: Vec::new(),
            span: Vec::new(),
            tension: tensions.to_vec(),
            tip_force: Vector3::from(opts.tip_force),
            tip_moment: Vector3::from(opts.tip_moment),
            pulls: Vec::new(),
        };
        for (i, seg) in self.segments().iter().enumerate() {
            let n = opts.disks[i];
            let ds = seg.length() / n as f64;
            for _ in 0..n {
                chain.ds.push(ds);
                chain.segment.push(i);
                chain.stiffness.push(opts.bending_stiffness[i] / ds);
                chain.weight.push(g * opts.disk_mass[i]);
            }
            for &beta in seg.hole_angles() {
                let r = seg.tendon_radius();
                chain
                    .hole
                    .push(Vector3::new(r * beta.cos(), r * beta.sin(), 0.0));
                chain.span.push(chain.ds.len());
            }
        }
        chain.group_pulls();
        chain
    }

    /// κ = M/EI per segment, torsion-free [κ1, ψ1, …] (1/m, rad): M is the moment about the
    /// backbone of every tendon through the segment (its own and the distal ones) from
    /// straight-chain moment arms, EI `bending_stiffness[k]` (N·m²), ψ the moment's direction.
    /// The constant-curvature prediction without chord, gravity or load effects; a segment with
    /// EI ≤ 0 or no moment is straight (κ = ψ = 0). `tensions` has one entry per tendon (N).
    pub fn moment_over_stiffness(&self, tensions: &[f64], bending_stiffness: &[f64]) -> Vec<f64> {
        let m = self.n_segments();
        let mut q = vec![0.0; 2 * m];
        for k in 0..m {
            let mut mom = [0.0, 0.0];
            for i in k..m {
                let seg = &self.segments()[i];
                for (j, &beta) in seg.hole_angles().iter().enumerate() {
                    let t = tensions[self.tendon_range(i).start + j];
                    mom[0] += t * seg.tendon_radius() * beta.cos();
                    mom[1] += t * seg.tendon_radius() * beta.sin();
                }
            }
            if bending_stiffness[k] > 0.0 {
                q[2 * k] = mom[0].hypot(mom[1]) / bending_stiffness[k];
                if q[2 * k] > 0.0 {
                    q[2 * k + 1] = mom[1].atan2(mom[0]);
                }
            }
        }
        q
    }

    /// Joint rotations of the start: `q0`, else [`Robot::moment_over_stiffness`].
    fn statics_start(&self, tensions: &[f64], opts: &StaticsOptions) -> Vec<UnitQuaternion<f64>> {
        let qp = match &opts.q0 {
            Some(q0) => {
                let mut q = q0.clone();
                self.convention().to_torsion_free(&mut q);
                q
            }
            None => self.moment_over_stiffness(tensions, &opts.bending_stiffness),
        };
        let mut rot = Vec::new();
        for (i, seg) in self.segments().iter().enumerate() {
            let n = opts.disks[i];
            let r = self
                .arc(&qp, Coordinates::KappaPhi, i, seg.length() / n as f64)
                .rotation_tf();
            // r is orthonormal (a closed form): the direct conversion, not the iterative fit
            let qr = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
            rot.extend(std::iter::repeat_n(qr, n));
        }
        rot
    }
}

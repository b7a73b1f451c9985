//! # tdcr
//!
//! Kinematics and motion planning of tendon-driven continuum robots with piecewise constant
//! curvature, after Zhang et al., "Kinematics Modeling and Motion Planning of Tendon Driven
//! Continuum Manipulators", with the corrections of the project's ERRATA (see README).
//!
//! The crate is plain Rust on nalgebra. The Python binding (feature `python`) lives in
//! [`python`] and only converts arrays and maps [`Error`] to Python exceptions.
//!
//! Units are SI: metres, 1/m, radians. Configuration q = [κ1, φ1, κ2, φ2, …] or the curvature
//! vector [κx1, κy1, …]; twists are [v; ω].

pub mod batch;
pub mod clearance;
pub mod dcm;
pub mod disks;
pub mod error;
pub mod ik;
pub(crate) mod kinematics;
pub mod math;
pub mod model;
pub mod obstacles;
pub mod plan;
pub mod qp;
pub mod robot;
pub mod scenarios;
pub mod search;
mod simd;
pub mod special;
pub mod statics;
pub mod tendons;
pub mod whole_arm;
pub mod workspace;

#[cfg(test)]
mod core_tests;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
pub use ik::{IkOptions, IkSolution, Target, Task};
pub use model::{Convention, Coordinates, JacobianKind, Reference, Segment};
pub use robot::{Point, Pose, Robot};
pub use tendons::DEFAULT_TOLERANCE;
pub use workspace::ManipulabilityKind;

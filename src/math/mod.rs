//! Small numerical kernels shared by the IK solver and the planner: the SO(3) logarithm, a
//! Cholesky factorisation that refuses (numerically) singular matrices instead of returning
//! garbage, and the minimum-norm least-squares solve of a rank-deficient system by QR. All are
//! thin layers over nalgebra.

mod cholesky;
mod least_squares;
mod rng;
mod rotation;

pub use cholesky::{checked_cholesky, cholesky_solve, SINGULAR_RTOL};
pub use least_squares::min_norm_solve;
pub use rng::SplitMix64;
pub use rotation::so3_log;

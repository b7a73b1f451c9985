//! Benchmark support, not API: the native loop that `benchmarks/run.py` times next to the
//! Python call, so that the binding overhead (their difference) is measured in one run.

use super::convert::{core_err, guarded, input, int_arg};
use super::robot::PyRobot;
use crate::{Coordinates, JacobianKind, Point, Reference, Robot};
use pyo3::prelude::*;

/// Benchmark support, not API: runs `op` ("forward", "jacobian", "jacobian_spatial",
/// "tendon_lengths" (base reference) or "dcm" (tip_velocity [0.01, 0, 0] m/s)) `n` times in
/// the core at q, into one kept buffer, holding the GIL; returns a checksum. With it
/// benchmarks/run.py times the native call in the same interleaved run as the Python call,
/// so the binding overhead (their difference) sees the same machine noise.
#[pyfunction]
pub fn _native_loop(
    robot: &Bound<'_, PyRobot>,
    op: &str,
    q: &Bound<'_, PyAny>,
    n: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let r: &Robot = &robot.get().inner;
    let n = int_arg("n", n, 0)?;
    let x = input("q", q)?;
    let q: &[f64] = &x.data;
    r.check_q(q).map_err(core_err)?;
    let m = r.n_segments();
    let mut out = vec![0.0; (16 * (m + 1)).max(12 * m).max(r.n_tendons())];
    let kc = Coordinates::KappaPhi;
    let tip = Point::Frame(m);
    const OPS: [&str; 5] = [
        "forward",
        "jacobian",
        "jacobian_spatial",
        "tendon_lengths",
        "dcm",
    ];
    let which = OPS.iter().position(|&o| o == op).ok_or_else(|| {
        core_err(crate::Error::Choice {
            arg: "op",
            got: op.into(),
            expected: "'forward', 'jacobian', 'jacobian_spatial', 'tendon_lengths', 'dcm'",
        })
    })?;
    // one monomorphic loop per op, so that the dispatch is not timed
    fn run(
        n: usize,
        out: &mut [f64],
        mut f: impl FnMut(&mut [f64]) -> crate::Result<()>,
    ) -> crate::Result<f64> {
        let mut sum = 0.0;
        for _ in 0..n {
            f(out)?;
            sum += std::hint::black_box(out[1]);
        }
        Ok(sum)
    }
    let nt = r.n_tendons();
    guarded(|| match which {
        0 => run(n, &mut out[..16 * (m + 1)], |o| {
            r.forward_into(std::hint::black_box(q), kc, o)
        }),
        1 => run(n, &mut out[..12 * m], |o| {
            r.jacobian_into(std::hint::black_box(q), kc, tip, JacobianKind::Hybrid, o)
        }),
        2 => run(n, &mut out[..12 * m], |o| {
            r.jacobian_into(std::hint::black_box(q), kc, tip, JacobianKind::Spatial, o)
        }),
        3 => run(n, &mut out[..nt], |o| {
            r.tendon_lengths_into(std::hint::black_box(q), kc, Reference::Base, o)
        }),
        _ => run(n, &mut out[..2 * m], |o| {
            let tip = crate::dcm::DcmRequest::tip(&[0.01, 0.0, 0.0], crate::dcm::Task::Position);
            crate::dcm::dcm_step(r, std::hint::black_box(q), kc, &tip, o)
        }),
    })
}

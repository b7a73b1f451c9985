//! A temporary binding of the whole-arm law's stand-in integrator (until `method="qp"` is wired
//! into the planner).

use super::convert::{guarded, input};
use super::robot::PyRobot;
use crate::obstacles::Obstacle;
use crate::whole_arm::{preview_plan, DamperOptions};
use crate::Robot;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Preview of the qp planner: spheres (k, 4) [x, y, z, r], capsules (k, 7) [a, b, r].
#[pyfunction]
#[pyo3(signature = (robot, q0, tip_path, dt, spheres, capsules, *, gain=5.0, substeps=1, approach_speed=0.1, influence=0.03, safety=0.002))]
#[allow(clippy::too_many_arguments)]
pub fn _plan_qp_preview<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q0: &Bound<'py, PyAny>,
    tip_path: &Bound<'py, PyAny>,
    dt: f64,
    spheres: &Bound<'py, PyAny>,
    capsules: &Bound<'py, PyAny>,
    gain: f64,
    substeps: usize,
    approach_speed: f64,
    influence: f64,
    safety: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let r: &Robot = &robot.get().inner;
    let q0 = input("q0", q0)?.data.into_owned();
    let path = input("tip_path", tip_path)?.data.into_owned();
    let sp = input("spheres", spheres)?.data.into_owned();
    let cp = input("capsules", capsules)?.data.into_owned();
    let err = |e: crate::Error| PyValueError::new_err(e.to_string());
    let mut obs = Vec::new();
    for c in sp.chunks_exact(4) {
        obs.push(Obstacle::sphere([c[0], c[1], c[2]], c[3]).map_err(err)?);
    }
    for c in cp.chunks_exact(7) {
        obs.push(Obstacle::capsule([c[0], c[1], c[2]], [c[3], c[4], c[5]], c[6]).map_err(err)?);
    }
    let opts = DamperOptions {
        approach_speed,
        influence,
        safety,
        ..Default::default()
    };
    let plan = py.detach(|| {
        guarded(|| preview_plan(r, &q0, &path, dt, &obs, &opts, gain, substeps.max(1)))
    })?;
    let d = PyDict::new(py);
    let t = plan.clearance.len();
    d.set_item(
        "q",
        PyArray1::from_vec(py, plan.q).reshape(vec![t, q0.len()])?,
    )?;
    d.set_item(
        "tip_position_error",
        PyArray1::from_vec(py, plan.tip_position_error),
    )?;
    d.set_item("clearance", PyArray1::from_vec(py, plan.clearance))?;
    d.set_item("slack", PyArray1::from_vec(py, plan.slack))?;
    Ok(d)
}

//! Inverse kinematics, workspace sampling and manipulability. Thin: conversion only.
//!
//! The functions are private (`_core._ik_solve`, `_core._workspace_sample`,
//! `_core._manipulability`); the public API is `tdcr.ik`, `tdcr._workspace`.

use super::convert::{core_err, guarded, input, int_arg, map_items, opt_int_arg};
use super::robot::PyRobot;
use crate::ik::{IkOptions, IkSolution, Task};
use crate::workspace::ManipulabilityKind;
use crate::{batch, Coordinates};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Registers this file's functions on the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ik_solve, m)?)?;
    m.add_function(wrap_pyfunction!(workspace_sample, m)?)?;
    m.add_function(wrap_pyfunction!(manipulability, m)?)?;
    Ok(())
}

fn shape_str(s: &[usize]) -> String {
    format!(
        "({})",
        s.iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Solves IK for one target, (3,) or (4, 4), or a batch (N, 3) / (N, 4, 4). Returns a dict
/// of the IkResult fields (arrays with a leading N for a batch). Batches release the GIL and
/// run on rayon; each item is the same single solve, so results equal a loop bit for bit.
#[pyfunction]
#[pyo3(name = "_ik_solve", signature = (robot, target, q0=None, *, task="position", tol=1e-6, max_iterations=None, restarts=None, seed=None, coordinates="kappa_phi"))]
#[allow(clippy::too_many_arguments)]
fn ik_solve<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    target: &Bound<'py, PyAny>,
    q0: Option<&Bound<'py, PyAny>>,
    task: &str,
    tol: f64,
    max_iterations: Option<&Bound<'py, PyAny>>,
    restarts: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    coordinates: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let r = &robot.get().inner;
    // bounded so that (1 + restarts) · max_iterations cannot overflow
    let max_iterations = opt_int_arg("max_iterations", max_iterations, 1)?
        .unwrap_or(100)
        .min(1 << 31);
    let restarts = opt_int_arg("restarts", restarts, 0)?
        .unwrap_or(8)
        .min(1 << 31);
    let seed = opt_int_arg("seed", seed, 0)?.unwrap_or(0) as u64;
    let opts = IkOptions {
        task: Task::parse(task).map_err(core_err)?,
        tol,
        max_iterations,
        restarts,
        seed,
        coordinates: Coordinates::parse(coordinates).map_err(core_err)?,
    };
    opts.validate().map_err(core_err)?;
    let t = input("target", target)?;
    let (batch_n, tlen) = match t.shape.as_slice() {
        [3] => (None, 3),
        [4, 4] => (None, 16),
        [n, 3] => (Some(*n), 3),
        [n, 4, 4] => (Some(*n), 16),
        s => {
            return Err(PyValueError::new_err(format!(
                "target: expected shape (3,) or (4, 4), with an optional leading batch axis, \
                 got {}",
                shape_str(s)
            )))
        }
    };
    let nq = r.n_config();
    let q0_data: Option<(Vec<f64>, bool)> = match q0 {
        None => None,
        Some(obj) if obj.is_none() => None,
        Some(obj) => {
            let x = input("q0", obj)?;
            let per_item = match (x.shape.as_slice(), batch_n) {
                ([k], _) if *k == nq => false,
                ([n, k], Some(b)) if *k == nq && *n == b => true,
                (s, _) => {
                    return Err(PyValueError::new_err(format!(
                        "q0: expected shape ({nq},){}, got {}",
                        batch_n.map_or(String::new(), |b| format!(" or ({b}, {nq})")),
                        shape_str(s)
                    )))
                }
            };
            Some((x.data.into_owned(), per_item))
        }
    };
    let stride = IkSolution::stride(r);
    let n = batch_n.unwrap_or(1);
    let data: Vec<f64> = t.data.into_owned();
    let mut out = vec![0.0; n * stride];
    let solve_one = |i: usize, tgt: &[f64], o: &mut [f64]| -> crate::Result<()> {
        let q0 = q0_data.as_ref().map(|(d, per_item)| {
            if *per_item {
                &d[i * nq..(i + 1) * nq]
            } else {
                &d[..]
            }
        });
        r.inverse_kinematics_into(tgt, q0, &opts, o)
    };
    if batch_n.is_none() {
        guarded(|| solve_one(0, &data, &mut out))?;
    } else if n > 0 {
        // index each row so that q0 rows can follow their target
        let idx_rows: Vec<f64> = data
            .chunks_exact(tlen)
            .enumerate()
            .flat_map(|(i, c)| std::iter::once(i as f64).chain(c.iter().copied()))
            .collect();
        py.detach(|| {
            guarded(|| {
                batch::for_each(&idx_rows, tlen + 1, &mut out, stride, |row, o| {
                    solve_one(row[0] as usize, &row[1..], o)
                })
            })
        })?;
    }
    // split the flat rows into the result fields
    let nt = r.n_tendons();
    let col = |a: usize, w: usize| -> Vec<f64> {
        out.chunks_exact(stride)
            .flat_map(|row| row[a..a + w].iter().copied())
            .collect()
    };
    let d = PyDict::new(py);
    let q = col(0, nq);
    let lengths = col(nq, nt);
    let conv: Vec<bool> = out
        .chunks_exact(stride)
        .map(|r| r[nq + nt] != 0.0)
        .collect();
    let iters: Vec<i64> = out
        .chunks_exact(stride)
        .map(|r| r[nq + nt + 1] as i64)
        .collect();
    let perr = col(nq + nt + 2, 1);
    let oerr = col(nq + nt + 3, 1);
    match batch_n {
        None => {
            d.set_item("q", PyArray1::from_vec(py, q))?;
            d.set_item("tendon_lengths", PyArray1::from_vec(py, lengths))?;
            d.set_item("converged", conv[0])?;
            d.set_item("iterations", iters[0])?;
            d.set_item("position_error", perr[0])?;
            d.set_item("orientation_error", oerr[0])?;
        }
        Some(n) => {
            d.set_item("q", PyArray1::from_vec(py, q).reshape([n, nq])?)?;
            d.set_item(
                "tendon_lengths",
                PyArray1::from_vec(py, lengths).reshape([n, nt])?,
            )?;
            d.set_item("converged", PyArray1::from_vec(py, conv))?;
            d.set_item("iterations", PyArray1::from_vec(py, iters))?;
            d.set_item("position_error", PyArray1::from_vec(py, perr))?;
            d.set_item("orientation_error", PyArray1::from_vec(py, oerr))?;
        }
    }
    Ok(d)
}

/// Samples the reachable workspace: `samples` configurations uniform in the curvature limits
/// (seeded, parallel, GIL released). Returns a dict of arrays: q (N, 2m, kappa_phi),
/// points (N, 3) m, orientations (N, 3, 3), manipulability (N,), condition (N,) of the
/// position Jacobian in curvature coordinates.
#[pyfunction]
#[pyo3(name = "_workspace_sample", signature = (robot, samples, seed=None))]
fn workspace_sample<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    samples: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = int_arg("samples", samples, 1)?;
    let seed = opt_int_arg("seed", seed, 0)?.unwrap_or(0) as u64;
    let r = &robot.get().inner;
    let stride = r.workspace_stride();
    let len = n.checked_mul(stride).ok_or_else(|| {
        PyValueError::new_err(format!("samples: {n} samples do not fit in memory"))
    })?;
    let mut out: Vec<f64> = Vec::new();
    out.try_reserve_exact(len).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "samples: cannot allocate {n} workspace samples ({len} floats)"
        ))
    })?;
    out.resize(len, 0.0);
    py.detach(|| guarded(|| r.sample_workspace_into(n, seed, &mut out)))?;
    let nq = r.n_config();
    let col = |a: usize, w: usize| -> Vec<f64> {
        out.chunks_exact(stride)
            .flat_map(|row| row[a..a + w].iter().copied())
            .collect()
    };
    let d = PyDict::new(py);
    d.set_item("q", PyArray1::from_vec(py, col(0, nq)).reshape([n, nq])?)?;
    d.set_item(
        "points",
        PyArray1::from_vec(py, col(nq, 3)).reshape([n, 3])?,
    )?;
    d.set_item(
        "orientations",
        PyArray1::from_vec(py, col(nq + 3, 9)).reshape([n, 3, 3])?,
    )?;
    d.set_item("manipulability", PyArray1::from_vec(py, col(nq + 12, 1)))?;
    d.set_item("condition", PyArray1::from_vec(py, col(nq + 13, 1)))?;
    Ok(d)
}

/// (Yoshikawa measure, condition number) of the tip Jacobian, shape (2,) or (N, 2).
#[pyfunction]
#[pyo3(name = "_manipulability", signature = (robot, q, kind="position", *, coordinates="kappa_phi"))]
fn manipulability<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q: &Bound<'py, PyAny>,
    kind: &str,
    coordinates: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let r = &robot.get().inner;
    let kind = ManipulabilityKind::parse(kind).map_err(core_err)?;
    let c = Coordinates::parse(coordinates).map_err(core_err)?;
    map_items(
        py,
        "q",
        "2m configuration values",
        q,
        r.n_config(),
        &[2],
        |x, out| {
            let (w, cond) = r.manipulability(x, c, kind)?;
            out[0] = w;
            out[1] = cond;
            Ok(())
        },
    )
}

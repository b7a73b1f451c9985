//! DCM step, planner and scenario bindings.

use super::convert::{
    fast_new_array, guarded, input, input_vector, int_arg, real, shape_error, value_error,
};
use super::options::Wrap;
use super::robot::PyRobot;
use crate::dcm::{DcmRequest, Method, Task};
use crate::obstacles::Obstacle;
use crate::plan::{
    plan_dcm, Alphas, DcmOptions, MethodOptions, Plan, PlanMethod, PlanOptions, QpOptions, TipPath,
};
use crate::{Coordinates, Robot};
use numpy::{Ix1, PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

fn vector(arg: &'static str, obj: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<Vec<f64>> {
    let x = input(arg, obj)?;
    if x.shape != shape {
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        let expected = match dims.as_slice() {
            [d] => format!("({d},)"),
            _ => format!("({})", dims.join(", ")),
        };
        return Err(shape_error(arg, expected, &x.shape));
    }
    Ok(x.data.into_owned())
}

/// The `damping=` of `dcm_step`: a real number (d ≥ 0 is the core's check), extracted by the
/// rule of [`real`], so that `damping=True` or a str is refused under its name.
pub struct Damping(pub f64);

impl<'a, 'py> FromPyObject<'a, 'py> for Damping {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        real("damping", &obj).map(Damping)
    }
}

fn points_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    if obj.is_none() {
        return Ok(Vec::new());
    }
    let iter = obj
        .try_iter()
        .map_err(|_| PyTypeError::new_err("points: expected a sequence of frame indices"))?;
    iter.map(|p| int_arg("points", &p?, 1)).collect()
}

/// One step of the dynamic coordination method (eq 56 corrected per ERRATA E15, E16, E18).
///
/// Returns q̇ (2m,) in the units of ``coordinates`` per second.
///
/// Args:
///     robot: a :class:`tdcr.Robot`.
///     q: the configuration (2m,) in ``coordinates``.
///     tip_velocity: ṗ (3,) in m/s for ``task="position"``, or [ṗ; ω] (6,) in m/s and rad/s
///         for ``task="pose"``, base-frame components, matched with the hybrid Jacobian rows.
///     points: frame indices k (1 … m−1) of the characteristic points.
///     point_velocities: (s, 3) their planned velocities Ṗ_k (m/s).
///     alphas: (s,) their scale factors (default 1); 0 removes a point's task.
///     task: ``"position"`` or ``"pose"``.
///     damping: d ≥ 0 of every pseudo-inverse Jᵀ(JJᵀ + d²I)⁻¹ (ERRATA E15). The default 0 is
///         the exact Moore–Penrose inverse of eq (56), which a single step can afford: a
///         rank-deficient J (a straight arm, ERRATA S6) raises SingularError (a ValueError)
///         naming ``damping``. :func:`tdcr.plan_dcm` defaults to 1e-4 instead, because its
///         integration passes near singular configurations, where an undamped step would
///         blow up.
///     method: ``"paper"``: θ̇ = J⁺ẋ + (I − J⁺J) Σ α_k J_k⁺Ṗ_k; ``"task_priority"``:
///         θ̇ = J⁺ẋ + (J_s N)⁺(ẋ_s − J_s J⁺ẋ), the points stacked (ERRATA E18).
///     coordinates: ``"kappa_phi"`` or ``"curvature"``, of ``q`` and of the result.
#[pyfunction]
#[pyo3(
    signature = (robot, q, tip_velocity, *, points=None, point_velocities=None, alphas=None, task=Wrap(Task::Position), damping=Damping(0.0), method=Wrap(Method::Paper), coordinates=Wrap(Coordinates::KappaPhi)),
    text_signature = "(robot, q, tip_velocity, *, points=None, point_velocities=None, alphas=None, task=\"position\", damping=0.0, method=\"paper\", coordinates=\"kappa_phi\")"
)]
#[allow(clippy::too_many_arguments)]
pub fn dcm_step<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q: &Bound<'py, PyAny>,
    tip_velocity: &Bound<'py, PyAny>,
    points: Option<&Bound<'py, PyAny>>,
    point_velocities: Option<&Bound<'py, PyAny>>,
    alphas: Option<&Bound<'py, PyAny>>,
    task: Wrap<Task>,
    damping: Damping,
    method: Wrap<Method>,
    coordinates: Wrap<Coordinates>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let r: &Robot = &robot.get().inner;
    let (coords, task, method) = (coordinates.0, task.0, method.0);
    let damping = damping.0;
    let n = r.n_config();
    let qx = input_vector("q", q, n)?;
    if qx.shape != [n] {
        return Err(shape_error(
            "q",
            format!("({n},) (2m configuration values)"),
            &qx.shape,
        ));
    }
    let xd = input_vector("tip_velocity", tip_velocity, task.rows())?;
    if xd.shape != [task.rows()] {
        return Err(shape_error(
            "tip_velocity",
            format!("({},) for this task", task.rows()),
            &xd.shape,
        ));
    }
    let pts = points_arg(points)?;
    let s = pts.len();
    let pv: Vec<[f64; 3]> = match point_velocities {
        None if s == 0 => Vec::new(),
        None => {
            return Err(value_error(
                "point_velocities",
                format!("point_velocities: expected shape ({s}, 3) for {s} points, got None"),
            ))
        }
        Some(v) => vector("point_velocities", v, &[s, 3])?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    };
    let al = match alphas {
        None => vec![1.0; s],
        Some(a) => vector("alphas", a, &[s])?,
    };
    // uninitialised: the core's step writes all n values of q̇ or fails, and then the array
    // is dropped
    let (out, slice) = fast_new_array::<Ix1>(py, &[n], n)?;
    guarded(|| {
        let request = DcmRequest {
            tip_velocity: &xd.data,
            task,
            points: &pts,
            point_velocities: &pv,
            alphas: &al,
            damping,
            point_damping: 0.0,
            method,
        };
        crate::dcm::dcm_step(r, &qx.data, coords, &request, slice)
    })?;
    Ok(out)
}

pub(crate) fn obstacle_of(i: usize, item: &Bound<'_, PyAny>) -> PyResult<Obstacle> {
    let err = |e: PyErr| PyValueError::new_err(format!("obstacles[{i}]: {e}"));
    let t = item
        .cast::<PyTuple>()
        .map_err(|_| PyTypeError::new_err(format!("obstacles[{i}]: expected a tdcr obstacle")))?;
    let kind: String = t.get_item(0)?.extract()?;
    let v3 = |k: usize, name: &'static str| -> PyResult<[f64; 3]> {
        let v = vector(name, &t.get_item(k)?, &[3]).map_err(err)?;
        Ok([v[0], v[1], v[2]])
    };
    let o = match kind.as_str() {
        "sphere" => Obstacle::sphere(v3(1, "center")?, t.get_item(2)?.extract()?),
        "capsule" => Obstacle::capsule(v3(1, "a")?, v3(2, "b")?, t.get_item(3)?.extract()?),
        "box" => {
            let r = vector("rotation", &t.get_item(3)?, &[3, 3]).map_err(err)?;
            let rot = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
            Obstacle::oriented_box(v3(1, "center")?, v3(2, "half_extents")?, rot)
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "obstacles[{i}]: unknown kind {other:?}"
            )))
        }
    };
    o.map_err(|e| PyValueError::new_err(format!("obstacles[{i}]: {e}")))
}

fn array2<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    PyArray1::from_vec(py, data).reshape(vec![rows, cols])
}

fn plan_dict<'py>(py: Python<'py>, plan: Plan, m: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = plan.n_steps;
    d.set_item("t", PyArray1::from_vec(py, plan.t))?;
    d.set_item("q", array2(py, plan.q, t, plan.n_config)?)?;
    d.set_item(
        "tendon_lengths",
        array2(py, plan.tendon_lengths, t, plan.n_tendons)?,
    )?;
    d.set_item(
        "tip_position_error",
        PyArray1::from_vec(py, plan.tip_position_error),
    )?;
    d.set_item(
        "tip_orientation_error",
        PyArray1::from_vec(py, plan.tip_orientation_error),
    )?;
    d.set_item("clearance", PyArray1::from_vec(py, plan.clearance))?;
    d.set_item("alphas", array2(py, plan.alphas, t, plan.n_points)?)?;
    d.set_item("collided", plan.collided)?;
    let clipped = numpy::PyArray1::from_vec(py, plan.clipped).reshape(vec![t, m])?;
    d.set_item("clipped", clipped)?;
    d.set_item("clip_count", plan.clip_count)?;
    d.set_item("substeps", PyArray1::from_vec(py, plan.substeps))?;
    d.set_item("rate_limited", PyArray1::from_vec(py, plan.rate_limited))?;
    for (name, value) in [
        ("worst_tip_position_error", plan.worst_tip_position_error),
        (
            "worst_tip_position_error_time",
            plan.worst_tip_position_error_time,
        ),
        (
            "worst_tip_orientation_error",
            plan.worst_tip_orientation_error,
        ),
        (
            "worst_tip_orientation_error_time",
            plan.worst_tip_orientation_error_time,
        ),
        ("worst_clearance", plan.worst_clearance),
        ("worst_clearance_time", plan.worst_clearance_time),
        ("clearance_bound", plan.clearance_bound),
        ("clearance_bound_time", plan.clearance_bound_time),
    ] {
        d.set_item(name, value)?;
    }
    d.set_item("success", plan.success)?;
    d.set_item("reason", plan.reason)?;
    Ok(d)
}

/// A field of a method's options object (`tdcr.QPOptions` …) as a real number.
fn field(options: &Bound<'_, PyAny>, name: &'static str) -> PyResult<f64> {
    real(name, &options.getattr(name)?)
}

/// The method's options from a `tdcr.PaperOptions`, `tdcr.TaskPriorityOptions` or
/// `tdcr.QPOptions` (its `method` names the variant, its fields are the variant's), with the
/// characteristic points and scale factors of the two DCM methods (none for the QP); a
/// method's name gives its default options (no points).
fn method_options<'py>(
    options: &Bound<'py, PyAny>,
) -> PyResult<(MethodOptions, Vec<usize>, Option<Bound<'py, PyAny>>)> {
    if options.is_instance_of::<PyString>() {
        let method: Wrap<PlanMethod> = options.extract()?;
        return Ok((method.0.into(), Vec::new(), None));
    }
    let method: Wrap<PlanMethod> = options.getattr("method")?.extract()?;
    if method.0 == PlanMethod::Qp {
        let qp = QpOptions {
            damping: field(options, "damping")?,
            approach_speed: field(options, "approach_speed")?,
            damper_influence: field(options, "damper_influence")?,
            damper_safety: field(options, "damper_safety")?,
        };
        return Ok((MethodOptions::Qp(qp), Vec::new(), None));
    }
    let dcm = DcmOptions {
        damping: field(options, "damping")?,
        margin: field(options, "margin")?,
        influence: field(options, "influence")?,
        repulsion_speed: field(options, "repulsion_speed")?,
        alpha_max: field(options, "alpha_max")?,
    };
    let points = points_arg(Some(&options.getattr("points")?))?;
    let alphas = options.getattr("alphas")?;
    let alphas = if alphas.is_instance_of::<PyString>() {
        let name: String = alphas.extract()?;
        if name != "auto" {
            return Err(value_error(
                "alphas",
                format!("alphas: expected 'auto' or an array, got {name:?}"),
            ));
        }
        None
    } else {
        Some(alphas)
    };
    let variant = match method.0 {
        PlanMethod::Paper => MethodOptions::Paper(dcm),
        _ => MethodOptions::TaskPriority(dcm),
    };
    Ok((variant, points, alphas))
}

/// The planner's core (see ``tdcr.plan_dcm``, which wraps it): returns a dict of arrays.
///
/// ``method`` is a ``tdcr.PaperOptions``, ``tdcr.TaskPriorityOptions`` or ``tdcr.QPOptions``:
/// the method and its own options (for the DCM methods also the points and alphas), or a
/// method's name for its default options; the keywords are the options every method shares.
#[pyfunction]
#[pyo3(signature = (robot, q0, tip_path, dt, obstacles, method, *, hold_orientation, gain, coordinates, tracking_tolerance, orientation_tolerance, max_curvature_rate))]
#[allow(clippy::too_many_arguments)]
pub fn _plan_dcm<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q0: &Bound<'py, PyAny>,
    tip_path: &Bound<'py, PyAny>,
    dt: f64,
    obstacles: &Bound<'py, PyList>,
    method: &Bound<'py, PyAny>,
    hold_orientation: bool,
    gain: f64,
    coordinates: Wrap<Coordinates>,
    tracking_tolerance: f64,
    orientation_tolerance: f64,
    max_curvature_rate: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let r: &Robot = &robot.get().inner;
    let (method, pts, alphas) = method_options(method)?;
    let options = PlanOptions {
        tracking_tolerance,
        orientation_tolerance,
        max_curvature_rate,
        coords: coordinates.0,
        hold_orientation,
        gain,
        method,
    };
    let q0 = input("q0", q0)?.data.into_owned();
    let path = input("tip_path", tip_path)?;
    let (poses, t) = match path.shape.as_slice() {
        [t, 3] => (false, *t),
        [t, 4, 4] => (true, *t),
        s => {
            return Err(shape_error(
                "tip_path",
                "(T, 3) positions or (T, 4, 4) poses",
                s,
            ))
        }
    };
    let path_data = path.data.into_owned();
    let obs = obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle_of(i, &o))
        .collect::<PyResult<Vec<_>>>()?;
    let s = pts.len();
    let al: Option<(Vec<f64>, bool)> = match &alphas {
        None => None,
        Some(a) => {
            let x = input("alphas", a)?;
            if x.shape == [s] || (x.shape == [t, s]) {
                Some((x.data.into_owned(), x.shape.len() == 2))
            } else {
                return Err(shape_error(
                    "alphas",
                    format!("\"auto\", ({s},) or ({t}, {s}) for {s} points and {t} samples"),
                    &x.shape,
                ));
            }
        }
    };
    let m = r.n_segments();
    let plan = py.detach(|| {
        guarded(|| {
            let tip = if poses {
                TipPath::Poses(&path_data)
            } else {
                TipPath::Positions(&path_data)
            };
            let alphas = match &al {
                None => Alphas::Auto,
                Some((a, false)) => Alphas::Fixed(a),
                Some((a, true)) => Alphas::Schedule(a),
            };
            plan_dcm(r, &q0, tip, dt, &obs, &pts, alphas, &options)
        })
    })?;
    plan_dict(py, plan, m)
}

/// The geometry of a built-in scenario ("fig4", "fig5", "fig6" or "random" with `seed`) as a
/// dict, so the Python layer reuses the Rust definitions (one source of truth).
#[pyfunction]
#[pyo3(signature = (name, seed=0))]
pub fn _scenario<'py>(py: Python<'py>, name: &str, seed: u64) -> PyResult<Bound<'py, PyDict>> {
    let sc = match name {
        "fig4" => crate::scenarios::fig4(),
        "fig5" => crate::scenarios::fig5(),
        "fig6" => crate::scenarios::fig6(),
        "random" => crate::scenarios::random_scene(seed),
        other => {
            return Err(PyValueError::new_err(format!(
                "name: unknown scenario {other:?}, expected 'fig4', 'fig5', 'fig6' or 'random'"
            )))
        }
    };
    let d = PyDict::new(py);
    d.set_item("name", &sc.name)?;
    let segs = sc
        .robot
        .segments()
        .iter()
        .map(|s| Py::new(py, super::robot::PySegment { inner: s.clone() }))
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("segments", segs)?;
    d.set_item("convention", sc.robot.convention().name())?;
    d.set_item("q0_curvature", PyArray1::from_vec(py, sc.q0))?;
    let t = sc.path.len() / 3;
    d.set_item("tip_path", array2(py, sc.path, t, 3)?)?;
    d.set_item("dt", sc.dt)?;
    let obs = PyList::empty(py);
    for o in &sc.obstacles {
        match o {
            Obstacle::Sphere { center, radius } => {
                obs.append(("sphere", center.as_slice().to_vec(), *radius))?
            }
            Obstacle::Capsule { a, b, radius } => obs.append((
                "capsule",
                a.as_slice().to_vec(),
                b.as_slice().to_vec(),
                *radius,
            ))?,
            Obstacle::Box {
                center,
                half_extents,
                rotation,
            } => {
                let rows: Vec<Vec<f64>> = (0..3)
                    .map(|i| (0..3).map(|j| rotation[(i, j)]).collect())
                    .collect();
                obs.append((
                    "box",
                    center.as_slice().to_vec(),
                    half_extents.as_slice().to_vec(),
                    rows,
                ))?
            }
        }
    }
    d.set_item("obstacles", obs)?;
    d.set_item("points", sc.points)?;
    d.set_item("alphas", sc.alphas)?;
    let o = &sc.options;
    let opts = PyDict::new(py);
    opts.set_item("hold_orientation", o.hold_orientation)?;
    opts.set_item("gain", o.gain)?;
    opts.set_item("method", o.method.method().name())?;
    match &o.method {
        MethodOptions::Paper(m) | MethodOptions::TaskPriority(m) => {
            opts.set_item("damping", m.damping)?;
            opts.set_item("margin", m.margin)?;
            opts.set_item("influence", m.influence)?;
            opts.set_item("repulsion_speed", m.repulsion_speed)?;
            opts.set_item("alpha_max", m.alpha_max)?;
        }
        MethodOptions::Qp(m) => {
            opts.set_item("damping", m.damping)?;
            opts.set_item("approach_speed", m.approach_speed)?;
            opts.set_item("damper_influence", m.damper_influence)?;
            opts.set_item("damper_safety", m.damper_safety)?;
        }
    }
    opts.set_item("tracking_tolerance", o.tracking_tolerance)?;
    opts.set_item("orientation_tolerance", o.orientation_tolerance)?;
    opts.set_item("max_curvature_rate", o.max_curvature_rate)?;
    d.set_item("options", opts)?;
    Ok(d)
}

//! The binding of goal-directed planning ([`crate::search`]): arguments converted, the GIL
//! released for the search, the plan returned as a dict of arrays.

use super::convert::{guarded, input, shape_error};
use super::dcm::obstacle_of;
use super::robot::PyRobot;
use crate::ik::Target;
use crate::obstacles::Obstacle;
use crate::search::certify::Certifier;
use crate::search::state::Checker;
use crate::search::{plan_to, plan_to_batch, Goal, GoalPlan, PlanToOptions};
use crate::Robot;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The goal from a (3,), (4, 4) or (2m,) array; errors name `goal`.
fn goal_of(obj: &Bound<'_, PyAny>, n_config: usize) -> PyResult<Goal> {
    let x = input("goal", obj)?;
    let data = x.data.into_owned();
    match x.shape.as_slice() {
        [3] | [4, 4] => {
            let t = guarded(|| Target::from_slice(&data).map_err(|e| e.for_arg("goal")))?;
            Ok(match t {
                Target::Position(p) => Goal::Position(p),
                Target::Pose(p) => Goal::Pose(p),
            })
        }
        [n] if *n == n_config => Ok(Goal::Config(data)),
        s => Err(shape_error(
            "goal",
            format!("(3,) tip position, (4, 4) tip pose or ({n_config},) configuration"),
            s,
        )),
    }
}

fn rows<'py>(py: Python<'py>, data: Vec<f64>, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let r = data.len().checked_div(cols).unwrap_or(0);
    Ok(PyArray1::from_vec(py, data)
        .reshape(vec![r, cols])?
        .into_any())
}

fn plan_dict<'py>(py: Python<'py>, p: GoalPlan, m: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = p.n_config;
    d.set_item("t", PyArray1::from_vec(py, p.t))?;
    d.set_item("dt", p.dt)?;
    d.set_item("q", rows(py, p.q, n)?)?;
    d.set_item("tendon_lengths", rows(py, p.tendon_lengths, p.n_tendons)?)?;
    d.set_item(
        "tip_position_error",
        PyArray1::from_vec(py, p.tip_position_error),
    )?;
    d.set_item(
        "tip_orientation_error",
        PyArray1::from_vec(py, p.tip_orientation_error),
    )?;
    d.set_item("clearance", PyArray1::from_vec(py, p.clearance))?;
    let beyond = PyArray1::from_vec(py, p.beyond_limits).reshape(vec![p.n_steps, m])?;
    d.set_item("beyond_limits", beyond)?;
    d.set_item("waypoints", rows(py, p.waypoints, n)?)?;
    d.set_item("path", rows(py, p.path, n)?)?;
    d.set_item(
        "goal_position",
        PyArray1::from_vec(py, p.goal_position.to_vec()),
    )?;
    d.set_item("goal_configs", p.goal_configs)?;
    d.set_item("max_sample_step", p.max_sample_step)?;
    d.set_item("clearance_bound", p.clearance_bound)?;
    d.set_item("clearance_bound_time", p.clearance_bound_time)?;
    d.set_item("worst_clearance", p.worst_clearance)?;
    d.set_item("worst_clearance_time", p.worst_clearance_time)?;
    d.set_item("worst_tip_position_error", p.worst_tip_position_error)?;
    d.set_item("worst_tip_orientation_error", p.worst_tip_orientation_error)?;
    d.set_item("worst_tip_error_time", p.worst_tip_error_time)?;
    d.set_item("state_checks", p.state_checks)?;
    d.set_item("motion_checks", p.motion_checks)?;
    d.set_item("nodes", p.nodes)?;
    d.set_item("planning_time", p.planning_time)?;
    d.set_item("phase_time", p.phase_time.to_vec())?;
    d.set_item("certify_time", p.certify_time)?;
    d.set_item("seed", p.seed)?;
    d.set_item("success", p.success)?;
    d.set_item("reason", p.reason)?;
    Ok(d)
}

/// The options from one dict of the core's keywords (`tdcr.goal._options`), defaults of
/// [`PlanToOptions::new`] for a key left out or None (`max_tip_speed`, `dt`: None is none);
/// an unknown key or a wrong type is refused naming it.
fn options_of(r: &Robot, d: &Bound<'_, PyDict>) -> PyResult<PlanToOptions> {
    let mut o = PlanToOptions::new(r);
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let some = !v.is_none();
        let f = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            v.extract::<f64>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!("{key}: expected a number"))
            })
        };
        let u = |v: &Bound<'_, PyAny>| -> PyResult<u64> {
            v.extract::<u64>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!("{key}: expected an integer ≥ 0"))
            })
        };
        match key.as_str() {
            "time_limit" => o.time_limit = f(&v)?,
            "seed" => o.seed = u(&v)?,
            "goal_tolerance" => o.goal_tolerance = f(&v)?,
            "orientation_tolerance" => o.orientation_tolerance = f(&v)?,
            "margin" => o.margin = f(&v)?,
            "max_curvature_rate" => o.max_curvature_rate = f(&v)?,
            "max_tip_speed" => o.max_tip_speed = if some { Some(f(&v)?) } else { None },
            "dt" => o.dt = if some { Some(f(&v)?) } else { None },
            "max_sample_step" => o.max_sample_step = f(&v)?,
            "step" if some => o.step = f(&v)?,
            "step" => {}
            "ik_attempts" => o.ik_attempts = u(&v)? as usize,
            "goal_configs" => o.goal_configs = u(&v)? as usize,
            _ => {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "options: unknown option {key:?}"
                )))
            }
        }
    }
    Ok(o)
}

/// The core of ``tdcr.plan_to`` (which wraps it and checks its arguments): q0 and a
/// configuration goal in curvature-vector coordinates, the options as one dict; returns a
/// dict of arrays.
#[pyfunction]
pub fn _plan_to<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q0: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
    obstacles: &Bound<'py, PyList>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let r: &Robot = &robot.get().inner;
    let q0 = input("q0", q0)?;
    if q0.shape != [r.n_config()] {
        return Err(shape_error(
            "q0",
            format!("({},)", r.n_config()),
            q0.shape.as_slice(),
        ));
    }
    let q0 = q0.data.into_owned();
    let goal = goal_of(goal, r.n_config())?;
    let obs = obstacles_of(obstacles)?;
    let opt = options_of(r, options)?;
    let plan = py.detach(|| guarded(|| plan_to(r, &q0, &goal, &obs, &opt)))?;
    plan_dict(py, plan, r.n_segments())
}

fn obstacles_of(obstacles: &Bound<'_, PyList>) -> PyResult<Vec<Obstacle>> {
    obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle_of(i, &o))
        .collect()
}

/// The core of ``tdcr.plan_to_many``: N starts (N, 2m) and a list of N goals, planned in
/// parallel on rayon with the GIL released (seed + i for query i); returns a list of dicts.
#[pyfunction]
pub fn _plan_to_batch<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyRobot>,
    q0s: &Bound<'py, PyAny>,
    goals: &Bound<'py, PyList>,
    obstacles: &Bound<'py, PyList>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyList>> {
    let r: &Robot = &robot.get().inner;
    let n = r.n_config();
    let x = input("q0s", q0s)?;
    let count = match x.shape.as_slice() {
        [k, c] if *c == n => *k,
        s => return Err(shape_error("q0s", format!("(N, {n})"), s)),
    };
    if goals.len() != count {
        return Err(super::convert::value_error(
            "goals",
            format!(
                "goals: expected {count} goals, one per row of q0s, got {}",
                goals.len()
            ),
        ));
    }
    let q0s: Vec<Vec<f64>> = x.data.chunks(n.max(1)).map(|c| c.to_vec()).collect();
    let goals = goals
        .iter()
        .map(|g| goal_of(&g, n))
        .collect::<PyResult<Vec<Goal>>>()?;
    let obs = obstacles_of(obstacles)?;
    let opt = options_of(r, options)?;
    let plans = py.detach(|| guarded(|| plan_to_batch(r, &q0s, &goals, &obs, &opt)))?;
    let out = PyList::empty(py);
    for p in plans {
        out.append(plan_dict(py, p, r.n_segments())?)?;
    }
    Ok(out)
}

/// tdcr's own state check and edge certificate of goal-directed planning, for driving another
/// planner (e.g. OMPL) from Python through the same checks as ``tdcr.plan_to``.
/// Configurations are in curvature-vector coordinates.
#[pyclass(name = "_GoalChecks", module = "tdcr._core", frozen)]
pub struct PyGoalChecks {
    robot: Robot,
    obstacles: Vec<Obstacle>,
    margin: f64,
}

impl PyGoalChecks {
    fn config(&self, arg: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let x = input(arg, obj)?;
        let n = self.robot.n_config();
        if x.shape != [n] {
            return Err(shape_error(arg, format!("({n},)"), x.shape.as_slice()));
        }
        let q = x.data.into_owned();
        guarded(|| self.robot.check_q(&q).map_err(|e| e.for_arg(arg)))?;
        Ok(q)
    }
}

#[pymethods]
impl PyGoalChecks {
    #[new]
    fn new(
        robot: &Bound<'_, PyRobot>,
        obstacles: &Bound<'_, PyList>,
        margin: f64,
    ) -> PyResult<Self> {
        let obstacles = obstacles_of(obstacles)?;
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(super::convert::value_error(
                "margin",
                format!("margin: must be a finite number ≥ 0 (m), got {margin}"),
            ));
        }
        Ok(Self {
            robot: robot.get().inner.clone(),
            obstacles,
            margin,
        })
    }

    /// Whether q is within every limit and keeps more than the margin from every obstacle.
    fn state(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = self.config("q", q)?;
        let mut checker = Checker::new(&self.robot, &self.obstacles, self.margin);
        let mut c = vec![0.0; self.robot.n_segments()];
        Ok(checker.valid(&q, &mut c))
    }

    /// Whether the straight edge qa → qb (both valid states) is certified collision-free
    /// and within every stroke range.
    fn motion(&self, qa: &Bound<'_, PyAny>, qb: &Bound<'_, PyAny>) -> PyResult<bool> {
        let (qa, qb) = (self.config("qa", qa)?, self.config("qb", qb)?);
        let mut checker = Checker::new(&self.robot, &self.obstacles, self.margin);
        let mut cert = Certifier::new(&self.robot);
        Ok(cert.certify_ends(&mut checker, &qa, &qb))
    }

    /// The certificate's bound on the largest backbone displacement from qa to qb (m).
    fn distance(&self, qa: &Bound<'_, PyAny>, qb: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (qa, qb) = (self.config("qa", qa)?, self.config("qb", qb)?);
        Ok(Certifier::new(&self.robot).distance(&qa, &qb))
    }
}

//! The pyo3 + rust-numpy binding layer. It only converts arguments (`convert` for arrays and
//! numbers, `options` for option strings), releases the GIL for batches and maps
//! [`crate::Error`] to the `tdcr.TdcrError` tree (`convert`); all kinematics live in the core.

mod bench;
mod clearance;
mod convert;
mod dcm;
mod goal;
mod ik;
mod info;
mod options;
mod robot;
mod statics;

use pyo3::prelude::*;

/// The compiled core of tdcr. Import `tdcr`, not this module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::PySegment>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_function(wrap_pyfunction!(robot::to_curvature, m)?)?;
    m.add_function(wrap_pyfunction!(robot::to_kappa_phi, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_to_torsion_free, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_from_torsion_free, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_native_loop, m)?)?;
    m.add_function(wrap_pyfunction!(info::build_info, m)?)?;
    ik::register(m)?;
    statics::register(m)?;
    clearance::register(m)?;
    m.add_function(wrap_pyfunction!(dcm::dcm_step, m)?)?;
    m.add_function(wrap_pyfunction!(dcm::_plan_dcm, m)?)?;
    m.add_function(wrap_pyfunction!(dcm::_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(goal::_plan_to, m)?)?;
    m.add_function(wrap_pyfunction!(goal::_plan_to_batch, m)?)?;
    m.add_class::<goal::PyGoalChecks>()?;
    m.add("DEFAULT_TOLERANCE", crate::DEFAULT_TOLERANCE)?;
    for (name, value) in [
        ("GAIN", crate::plan::GAIN),
        ("DAMPING", crate::plan::DAMPING),
        ("MARGIN", crate::plan::MARGIN),
        ("INFLUENCE", crate::plan::INFLUENCE),
        ("REPULSION_SPEED", crate::plan::REPULSION_SPEED),
        ("ALPHA_MAX", crate::plan::ALPHA_MAX),
        ("APPROACH_SPEED", crate::whole_arm::APPROACH_SPEED),
        ("DAMPER_INFLUENCE", crate::whole_arm::DAMPER_INFLUENCE),
        ("DAMPER_SAFETY", crate::whole_arm::DAMPER_SAFETY),
        ("TRACKING_TOLERANCE", crate::plan::TRACKING_TOLERANCE),
        ("ORIENTATION_TOLERANCE", crate::plan::ORIENTATION_TOLERANCE),
        ("MAX_CURVATURE_RATE", crate::plan::MAX_CURVATURE_RATE),
        ("GOAL_TIME_LIMIT", crate::search::TIME_LIMIT),
        ("GOAL_TOLERANCE", crate::search::GOAL_TOLERANCE),
        ("GOAL_MARGIN", crate::search::GOAL_MARGIN),
        ("GOAL_MAX_SAMPLE_STEP", crate::search::MAX_SAMPLE_STEP),
    ] {
        m.add(name, value)?;
    }
    m.add("GOAL_IK_ATTEMPTS", crate::search::IK_ATTEMPTS)?;
    m.add("GOAL_CONFIGS", crate::search::GOAL_CONFIGS)?;
    convert::register_exceptions(m)?;
    Ok(())
}

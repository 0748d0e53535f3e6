//! `rehab._rehab`: Python bindings (pyo3, abi3) of the exact step planner of
//! Problem 1 (section III-B of the seed paper, Eq. 11 with the LIP of Eq. 6).
//! States are `(c_x, c_y, v_x, v_y)` in m and m/s in the support-foot frame,
//! CoP bounds in m, `omega` in rad/s, durations in s. Imported through the
//! pure-Python package `rehab`.

mod convert;
mod step_plan;
mod walk;

use convert::{scalar, to_py_err, vector, InfeasibleStepError, Inputs};
use pyo3::prelude::*;
use step_plan::{pairs, PyStepPlan};

/// Plans a step (Problem 1): the duration nearest `target_duration` (s)
/// within `duration_bounds` for which a CoP inside `[cop_min, cop_max]`
/// drives the LIP from `x0` to `xf`, and the minimum-energy CoP.
///
/// Raises `InfeasibleStepError` (a `ValueError`) if no such duration exists,
/// and `ValueError` naming the argument for invalid input.
#[pyfunction]
#[pyo3(
    signature = (x0, xf, target_duration, cop_min, cop_max, omega, duration_bounds = None),
    text_signature = "(x0, xf, target_duration, cop_min, cop_max, omega, duration_bounds=(0.0, inf))"
)]
#[allow(clippy::too_many_arguments)]
fn plan_step(
    py: Python<'_>,
    x0: &Bound<'_, PyAny>,
    xf: &Bound<'_, PyAny>,
    target_duration: &Bound<'_, PyAny>,
    cop_min: &Bound<'_, PyAny>,
    cop_max: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
    duration_bounds: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyStepPlan> {
    let inputs = Inputs {
        x0,
        xf,
        cop_min,
        cop_max,
        omega,
    };
    let target = scalar(target_duration, "target_duration")?;
    let bounds = match duration_bounds {
        Some(b) => vector(b, "duration_bounds", "(T_min, T_max)")?,
        None => [0.0, f64::INFINITY],
    };
    let problem = inputs.problem(target, bounds)?;
    rehab_core::planner::plan(&problem)
        .map(PyStepPlan::new)
        .map_err(|e| to_py_err(py, e))
}

/// All durations (s) for which a CoP inside `[cop_min, cop_max]` drives the
/// LIP from `x0` to `xf`, as sorted, disjoint `(lo, hi)` intervals; `hi` may
/// be `inf`, the list may be empty. Closed form, no target involved.
#[pyfunction]
#[pyo3(signature = (x0, xf, cop_min, cop_max, omega))]
fn feasible_durations(
    py: Python<'_>,
    x0: &Bound<'_, PyAny>,
    xf: &Bound<'_, PyAny>,
    cop_min: &Bound<'_, PyAny>,
    cop_max: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
) -> PyResult<Vec<(f64, f64)>> {
    let inputs = Inputs {
        x0,
        xf,
        cop_min,
        cop_max,
        omega,
    };
    let problem = inputs.problem(0.0, [0.0, f64::INFINITY])?;
    rehab_core::planner::feasible_durations(&problem)
        .map(|set| pairs(set.as_slice()))
        .map_err(|e| to_py_err(py, e))
}

#[pymodule]
fn _rehab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(plan_step, m)?)?;
    m.add_function(wrap_pyfunction!(feasible_durations, m)?)?;
    m.add_function(wrap_pyfunction!(walk::walk, m)?)?;
    m.add_class::<PyStepPlan>()?;
    m.add(
        "InfeasibleStepError",
        m.py().get_type::<InfeasibleStepError>(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

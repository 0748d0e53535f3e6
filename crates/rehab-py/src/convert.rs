//! Python inputs to the planner's types: vectors of a fixed length from
//! sequences or NumPy arrays, and `PlanError` to Python exceptions. Every
//! message names the Python argument at fault (`x0`, `omega`, ...).

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rehab_core::lip::LipState;
use rehab_core::planner::{PlanError, StepProblem};
use rehab_core::polygon::SupportPolygon;

pyo3::create_exception!(
    rehab,
    InfeasibleStepError,
    PyValueError,
    "No step duration within the bounds lets the CoP stay in the support \
     polygon and reach the end state. A subclass of ValueError; the attribute \
     `least_infeasible_duration` (s) is where the constraints are least \
     violated."
);

/// `N` numbers from a sequence or a 1-D array, else a `ValueError` naming
/// `field` (`what` describes the expected content, e.g. "(c_x, c_y, v_x, v_y)").
pub fn vector<const N: usize>(
    obj: &Bound<'_, PyAny>,
    field: &str,
    what: &str,
) -> PyResult<[f64; N]> {
    let array = obj
        .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
        .map_err(|e| PyValueError::new_err(format!("{field} must be {N} numbers {what}: {e}")))?;
    let shape = array.shape().to_vec();
    let view = array.as_array();
    let values: Vec<f64> = view.iter().copied().collect();
    fixed(&values, &shape, field, what).map_err(PyValueError::new_err)
}

/// The `N` values of a 1-D array of `shape`, or the message naming `field`.
pub fn fixed<const N: usize>(
    values: &[f64],
    shape: &[usize],
    field: &str,
    what: &str,
) -> Result<[f64; N], String> {
    let wrong = || format!("{field} must be {N} numbers {what}, got an array of shape {shape:?}");
    if shape.len() != 1 {
        return Err(wrong());
    }
    <[f64; N]>::try_from(values).map_err(|_| wrong())
}

/// A float, else a `ValueError` naming `field`.
pub fn scalar(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    obj.extract::<f64>()
        .map_err(|e| PyValueError::new_err(format!("{field} must be a number: {e}")))
}

/// Validated inputs of `plan_step` / `feasible_durations` as a `StepProblem`.
pub struct Inputs<'a, 'py> {
    /// `x0`: `(c_x, c_y, v_x, v_y)` (m, m/s).
    pub x0: &'a Bound<'py, PyAny>,
    /// `xf`: `(c_x, c_y, v_x, v_y)` (m, m/s).
    pub xf: &'a Bound<'py, PyAny>,
    /// `cop_min`: `(u_x, u_y)` (m).
    pub cop_min: &'a Bound<'py, PyAny>,
    /// `cop_max`: `(u_x, u_y)` (m).
    pub cop_max: &'a Bound<'py, PyAny>,
    /// `omega` (rad/s).
    pub omega: &'a Bound<'py, PyAny>,
}

const STATE: &str = "(c_x, c_y, v_x, v_y)";
const POINT: &str = "(u_x, u_y)";

impl Inputs<'_, '_> {
    /// The problem with the given target duration and bounds (s).
    pub fn problem(
        &self,
        target_duration: f64,
        duration_bounds: [f64; 2],
    ) -> PyResult<StepProblem> {
        Ok(StepProblem {
            initial: LipState::from_array(vector(self.x0, "x0", STATE)?),
            terminal: LipState::from_array(vector(self.xf, "xf", STATE)?),
            omega: scalar(self.omega, "omega")?,
            polygon: SupportPolygon::new(
                vector(self.cop_min, "cop_min", POINT)?,
                vector(self.cop_max, "cop_max", POINT)?,
            ),
            target_duration,
            duration_bounds,
        })
    }
}

/// The Python exception for a planner error: `InfeasibleStepError` with its
/// `least_infeasible_duration`, or a `ValueError` whose message names the field.
pub fn to_py_err(py: Python<'_>, error: PlanError) -> PyErr {
    let message = error.to_string();
    match error {
        PlanError::Infeasible {
            least_infeasible_duration,
        } => {
            let err = InfeasibleStepError::new_err(message);
            // Setting an attribute on a fresh exception instance cannot fail
            // in practice; if it did, the error would still be raised.
            let _ = err
                .value(py)
                .setattr("least_infeasible_duration", least_infeasible_duration);
            err
        }
        _ => PyValueError::new_err(message),
    }
}

#[cfg(test)]
mod tests {
    use super::fixed;

    #[test]
    fn fixed_accepts_the_exact_length() {
        let v = fixed::<4>(&[1.0, 2.0, 3.0, 4.0], &[4], "x0", "(...)");
        assert_eq!(v, Ok([1.0, 2.0, 3.0, 4.0]));
    }

    #[test]
    fn fixed_rejects_wrong_length_and_shape_naming_the_field() {
        for (values, shape) in [
            (&[1.0, 2.0, 3.0][..], &[3usize][..]),
            (&[1.0, 2.0, 3.0, 4.0, 5.0][..], &[5][..]),
            (&[1.0, 2.0, 3.0, 4.0][..], &[2, 2][..]),
            (&[1.0][..], &[][..]),
        ] {
            let err = fixed::<4>(values, shape, "xf", "(c_x, c_y, v_x, v_y)");
            let Err(message) = err else {
                panic!("accepted {values:?} of shape {shape:?}");
            };
            assert!(message.starts_with("xf must be 4 numbers"), "{message}");
        }
    }
}

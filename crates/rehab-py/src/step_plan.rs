//! `rehab.StepPlan`: the answer to Problem 1 (`T^opt`, the feasible
//! durations, the minimum-energy CoP `u*(t)` and state `x*(t)` of the LIP,
//! Eq. 6) wrapped for Python. Times in s, positions in m, velocities in m/s.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayDyn, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rehab_core::planner::{Interval, Method, SegmentKind, StepPlan};

/// A planned step: the duration `T^opt` (s) nearest the target, the feasible
/// durations, and the minimum-energy CoP of each axis over `[0, T^opt]`.
#[pyclass(frozen, name = "StepPlan", module = "rehab")]
pub struct PyStepPlan {
    plan: StepPlan,
}

impl PyStepPlan {
    pub fn new(plan: StepPlan) -> Self {
        Self { plan }
    }
}

/// Python-facing name of a segment kind.
pub fn kind_name(kind: SegmentKind) -> &'static str {
    match kind {
        SegmentKind::Min => "min",
        SegmentKind::Max => "max",
        SegmentKind::Free => "free",
    }
}

/// Python-facing name of how an axis was solved.
pub fn method_name(method: Method) -> &'static str {
    match method {
        Method::Empty => "empty",
        Method::Newton => "newton",
        Method::BangBang => "bang_bang",
        Method::BestEffort => "best_effort",
    }
}

/// Intervals as `(lo, hi)` pairs (s); `hi` may be infinite.
pub fn pairs(intervals: &[Interval]) -> Vec<(f64, f64)> {
    intervals.iter().map(|i| (i.lo, i.hi)).collect()
}

/// `f` at every time of `times`, `K` values each, flattened in order; a NaN
/// time gives NaN values (the core would read it as 0).
pub fn evaluate<const K: usize>(times: &[f64], f: impl Fn(f64) -> [f64; K]) -> Vec<f64> {
    let mut out = Vec::with_capacity(times.len() * K);
    for &t in times {
        if t.is_nan() {
            out.extend([f64::NAN; K]);
        } else {
            out.extend(f(t));
        }
    }
    out
}

/// Evaluates `f` over a float or array `t`, returning shape `t.shape + (K,)`.
fn vectorised<'py, const K: usize>(
    t: &Bound<'py, PyAny>,
    f: impl Fn(f64) -> [f64; K] + Send,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = t.py();
    let array = t
        .extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>()
        .map_err(|e| {
            PyValueError::new_err(format!("t must be a float or an array of floats (s): {e}"))
        })?;
    let mut shape = array.shape().to_vec();
    shape.push(K);
    // Copy first: another thread may write the array while the GIL is released.
    let times: Vec<f64> = array.as_array().iter().copied().collect();
    let values = py.detach(|| evaluate(&times, f));
    let out = ArrayD::from_shape_vec(IxDyn(&shape), values)
        .map_err(|e| PyValueError::new_err(format!("t: {e}")))?;
    Ok(out.into_pyarray(py))
}

fn axis_index(axis: i64) -> PyResult<usize> {
    match axis {
        0 => Ok(0),
        1 => Ok(1),
        _ => Err(PyValueError::new_err(format!(
            "axis must be 0 (x) or 1 (y), got {axis}"
        ))),
    }
}

#[pymethods]
impl PyStepPlan {
    /// The planned duration `T^opt` (s): the target if feasible, else the
    /// nearest allowed feasible duration.
    #[getter]
    fn duration(&self) -> f64 {
        self.plan.duration()
    }

    /// The target duration `T^t` the plan was asked for (s).
    #[getter]
    fn target_duration(&self) -> f64 {
        self.plan.target_duration()
    }

    /// Whether the target was granted (`duration == target_duration`).
    #[getter]
    fn grants_target(&self) -> bool {
        self.plan.grants_target()
    }

    /// All feasible durations as sorted, disjoint `(lo, hi)` intervals (s),
    /// ignoring `duration_bounds`; `hi` may be `inf`.
    #[getter]
    fn feasible_durations(&self) -> Vec<(f64, f64)> {
        pairs(self.plan.feasible_durations())
    }

    /// The feasible durations within `duration_bounds`, as `(lo, hi)` (s).
    #[getter]
    fn allowed_durations(&self) -> Vec<(f64, f64)> {
        pairs(self.plan.allowed_durations().as_slice())
    }

    /// `int_0^T |u|^2 dt` over both axes (m^2 s).
    #[getter]
    fn energy(&self) -> f64 {
        self.plan.energy()
    }

    /// How each axis (x, y) was solved: "newton", "bang_bang" (at an end of
    /// the feasible set), "empty" (zero duration) or "best_effort".
    #[getter]
    fn methods(&self) -> (&'static str, &'static str) {
        (
            method_name(self.plan.axis(0).method()),
            method_name(self.plan.axis(1).method()),
        )
    }

    /// Largest mismatch of the reference with the boundary conditions (m).
    #[getter]
    fn residual(&self) -> f64 {
        self.plan.residual()
    }

    /// Reference CoP `u*(t)` (m) at `t` (s, clamped to `[0, duration]`):
    /// a float gives shape `(2,)`, an array of shape `S` gives `S + (2,)`.
    /// NaN times give NaN.
    fn cop<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let plan = self.plan;
        vectorised(t, move |t| plan.cop(t))
    }

    /// Reference LIP state `x*(t) = (c_x, c_y, v_x, v_y)` (m, m/s) at `t`
    /// (s, clamped to `[0, duration]`): a float gives shape `(4,)`, an array
    /// of shape `S` gives `S + (4,)`. NaN times give NaN.
    fn state<'py>(&self, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let plan = self.plan;
        vectorised(t, move |t| plan.state(t).to_array())
    }

    /// Path velocities `(min, max)` that keep the step feasible with
    /// `remaining_length` (>= 0, any unit) still to travel: the unit per
    /// second. `(0, inf)` means any slower / faster; `(0, 0)` if none.
    fn velocity_bounds(&self, remaining_length: f64) -> PyResult<(f64, f64)> {
        if !(remaining_length.is_finite() && remaining_length >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "remaining_length must be finite and >= 0, got {remaining_length}"
            )));
        }
        Ok(self.plan.velocity_bounds(remaining_length))
    }

    /// The CoP of `axis` (0 = x, 1 = y) as time-ordered segments
    /// `(start, end, kind)` (s), kind "min", "max" or "free".
    fn segments(&self, axis: i64) -> PyResult<Vec<(f64, f64, &'static str)>> {
        let cop = self.plan.axis(axis_index(axis)?);
        Ok(cop
            .segments()
            .iter()
            .map(|s| (s.start, s.end, kind_name(s.kind)))
            .collect())
    }

    /// Dual multipliers `(mu1, mu2)` (m) of `axis`: on a free segment the CoP
    /// is `mu1 exp(-omega t) + mu2 exp(-omega (T - t))`.
    fn multipliers(&self, axis: i64) -> PyResult<(f64, f64)> {
        let [a, b] = self.plan.axis(axis_index(axis)?).multipliers();
        Ok((a, b))
    }

    fn __repr__(&self) -> String {
        format!(
            "StepPlan(duration={}, target_duration={}, energy={}, methods={:?})",
            self.plan.duration(),
            self.plan.target_duration(),
            self.plan.energy(),
            self.methods()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::{evaluate, kind_name, method_name};
    use rehab_core::planner::{Method, SegmentKind};

    #[test]
    fn evaluate_keeps_order_and_maps_nan_to_nan() {
        let out = evaluate(&[1.0, f64::NAN, 3.0], |t| [t, 2.0 * t]);
        assert_eq!(out.len(), 6);
        assert_eq!(out[0..2], [1.0, 2.0]);
        assert!(out[2].is_nan() && out[3].is_nan());
        assert_eq!(out[4..6], [3.0, 6.0]);
    }

    #[test]
    fn names_are_distinct() {
        let kinds = [SegmentKind::Min, SegmentKind::Max, SegmentKind::Free].map(kind_name);
        assert_eq!(kinds, ["min", "max", "free"]);
        let methods = [
            Method::Empty,
            Method::Newton,
            Method::BangBang,
            Method::BestEffort,
        ]
        .map(method_name);
        assert_eq!(methods, ["empty", "newton", "bang_bang", "best_effort"]);
    }
}

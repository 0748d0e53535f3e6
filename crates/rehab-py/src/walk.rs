//! `rehab._rehab.walk`: one walk of `rehab_walk` (the same as `rehab walk`:
//! the same spec gives the same summary and the same log bytes), run with
//! the GIL released, and every tick's figures as columns. Units: m, m/s,
//! rad/s, N, s; rates are normalised velocities (1 = nominal).

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use rehab_control::Settings;
use rehab_core::gait::PhaseKind;
use rehab_sim::lip::TickData;
use rehab_walk::{PatientBody, PlantKind, Push, Reading, StrategyKind, WalkSpec, MAX_STEPS};

/// A `ValueError` naming the argument `name`.
fn bad(name: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {message}"))
}

/// A choice by name (`plant`, `strategy`, `reading`).
fn choice<T: std::str::FromStr<Err = String>>(name: &str, text: &str) -> PyResult<T> {
    text.parse().map_err(|e| bad(name, e))
}

/// The TOML text of a Python leaf value: a bool, a number, or a word (a
/// choice, written bare as `--set` takes it).
fn toml_value(path: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(value.extract::<bool>()?.to_string());
    }
    if value.is_instance_of::<PyInt>() {
        let v: i64 = value
            .extract()
            .map_err(|e| bad("settings", format!("{path}: {e}")))?;
        return Ok(v.to_string());
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(format!("{:?}", value.extract::<f64>()?));
    }
    if value.is_instance_of::<PyString>() {
        return value.extract::<String>();
    }
    Err(bad(
        "settings",
        format!(
            "{path}: a bool, a number or a word, got {}",
            value.get_type().name()?
        ),
    ))
}

/// Every leaf of `dict` as `path=value`, nested tables and dotted keys alike.
fn assignments(prefix: &str, dict: &Bound<'_, PyDict>, out: &mut Vec<String>) -> PyResult<()> {
    for (key, value) in dict.iter() {
        let key: String = key
            .extract()
            .map_err(|_| bad("settings", "keys must be strings"))?;
        let path = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match value.cast::<PyDict>() {
            Ok(inner) => assignments(&path, inner, out)?,
            Err(_) => out.push(format!("{path}={}", toml_value(&path, &value)?)),
        }
    }
    Ok(())
}

/// The settings of a walk: the defaults of its reading, then `settings` (a
/// TOML text, or a dict of paths to values, nested or dotted).
fn settings_of(reading: Reading, settings: Option<&Bound<'_, PyAny>>) -> PyResult<Settings> {
    let mut s = WalkSpec::default_settings(reading);
    let Some(given) = settings else {
        return Ok(s);
    };
    if let Ok(text) = given.extract::<String>() {
        s.merge_toml(&text, "settings")
            .map_err(|e| bad("settings", e))?;
        return Ok(s);
    }
    let dict = given
        .cast::<PyDict>()
        .map_err(|_| bad("settings", "a TOML text or a dict of paths to values"))?;
    let mut list = Vec::new();
    assignments("", dict, &mut list)?;
    for a in &list {
        s.set(a).map_err(|e| bad("settings", e))?;
    }
    Ok(s)
}

/// `(height, mass[, step])` (m, kg, m).
fn patient_of(patient: Option<Vec<f64>>) -> PyResult<Option<PatientBody>> {
    let Some(p) = patient else {
        return Ok(None);
    };
    let text = p
        .iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",");
    PatientBody::parse(&text)
        .map(Some)
        .map_err(|e| bad("patient", e))
}

/// The phase's code in the `phase` column: 0 initial double support, 1
/// single, 2 double, 3 final double, 4 done.
fn phase_code(p: Option<PhaseKind>) -> u8 {
    match p {
        Some(PhaseKind::InitialDouble) => 0,
        Some(PhaseKind::Single) => 1,
        Some(PhaseKind::Double) => 2,
        Some(PhaseKind::FinalDouble) => 3,
        None => 4,
    }
}

/// Every tick's figures, a column each; pairs and quadruples as rows.
#[derive(Default)]
struct Columns {
    time_s: Vec<f64>,
    phase: Vec<u8>,
    step: Vec<u64>,
    sigma: Vec<f64>,
    target_rate: Vec<f64>,
    planned_rate: Vec<f64>,
    rate_bounds: Vec<[f64; 2]>,
    cop: Vec<[f64; 2]>,
    reference_cop: Vec<[f64; 2]>,
    desired_cop: Vec<[f64; 2]>,
    com: Vec<[f64; 4]>,
    reference_com: Vec<[f64; 4]>,
    dcm: Vec<[f64; 2]>,
    reference_dcm: Vec<[f64; 2]>,
    support_box: Vec<[f64; 4]>,
    foot_force_n: Vec<[f64; 2]>,
    flags: Vec<u32>,
}

impl Columns {
    fn push(&mut self, d: &TickData<'_>) {
        let t = d.telemetry;
        self.time_s.push(t.time_s);
        self.phase.push(phase_code(t.phase));
        self.step.push(t.step as u64);
        self.sigma.push(t.sigma);
        self.target_rate.push(t.target_rate);
        self.planned_rate.push(t.planned_rate);
        self.rate_bounds.push(t.rate_bounds);
        self.cop.push(d.plant.cop);
        self.reference_cop.push(t.reference_cop);
        self.desired_cop.push(t.desired_cop);
        self.com.push(d.plant.com);
        self.reference_com.push(t.reference_state);
        self.dcm.push(t.dcm);
        self.reference_dcm.push(t.reference_dcm);
        self.support_box.push(d.plant.support_box);
        self.foot_force_n.push(d.plant.foot_force_n);
        self.flags.push(t.flags);
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        fn rows<'py, const N: usize>(
            py: Python<'py>,
            v: Vec<[f64; N]>,
        ) -> PyResult<Bound<'py, PyArray2<f64>>> {
            let n = v.len();
            let flat: Vec<f64> = v.into_iter().flatten().collect();
            flat.into_pyarray(py)
                .reshape([n, N])
                .map_err(|e| PyValueError::new_err(e.to_string()))
        }
        let d = PyDict::new(py);
        let one = |v: Vec<f64>| -> Bound<'_, PyArray1<f64>> { v.into_pyarray(py) };
        d.set_item("time_s", one(self.time_s))?;
        d.set_item("phase", self.phase.into_pyarray(py))?;
        d.set_item("step", self.step.into_pyarray(py))?;
        d.set_item("sigma", one(self.sigma))?;
        d.set_item("target_rate", one(self.target_rate))?;
        d.set_item("planned_rate", one(self.planned_rate))?;
        d.set_item("rate_bounds", rows(py, self.rate_bounds)?)?;
        d.set_item("cop", rows(py, self.cop)?)?;
        d.set_item("reference_cop", rows(py, self.reference_cop)?)?;
        d.set_item("desired_cop", rows(py, self.desired_cop)?)?;
        d.set_item("com", rows(py, self.com)?)?;
        d.set_item("reference_com", rows(py, self.reference_com)?)?;
        d.set_item("dcm", rows(py, self.dcm)?)?;
        d.set_item("reference_dcm", rows(py, self.reference_dcm)?)?;
        d.set_item("support_box", rows(py, self.support_box)?)?;
        d.set_item("foot_force_n", rows(py, self.foot_force_n)?)?;
        d.set_item("flags", self.flags.into_pyarray(py))?;
        Ok(d)
    }
}

/// Runs one walk; see `rehab.walk` (python/rehab/walk.py) for the
/// arguments. Returns `(summary, ticks)`: the JSON summary of `rehab walk
/// --json` as text, and the per-tick columns (or `None` without `ticks`).
/// A bad argument raises `ValueError` naming it; a walk that falls returns.
#[pyfunction]
#[pyo3(signature = (
    *, plant = "lip", strategy = "op", profile = "nominal", patient = None,
    noise_seed = None, settings = None, steps = 10, log = None, loss = 0.0,
    planner_aware = false, reading = "eq5", pushes = Vec::new(), ticks = true
))]
#[allow(clippy::too_many_arguments)]
pub fn walk<'py>(
    py: Python<'py>,
    plant: &str,
    strategy: &str,
    profile: &str,
    patient: Option<Vec<f64>>,
    noise_seed: Option<i128>,
    settings: Option<&Bound<'py, PyAny>>,
    steps: i64,
    log: Option<PathBuf>,
    loss: f64,
    planner_aware: bool,
    reading: &str,
    pushes: Vec<String>,
    ticks: bool,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    let reading: Reading = choice("reading", reading)?;
    let noise_seed = match noise_seed {
        None => None,
        Some(s) => {
            Some(u64::try_from(s).map_err(|_| bad("noise_seed", format!("in 0..2^64, got {s}")))?)
        }
    };
    if !(1..=MAX_STEPS as i64).contains(&steps) {
        return Err(bad("steps", format!("in 1..={MAX_STEPS}, got {steps}")));
    }
    let spec = WalkSpec {
        plant: choice::<PlantKind>("plant", plant)?,
        strategy: choice::<StrategyKind>("strategy", strategy)?,
        steps: steps as usize,
        profile: profile.to_string(),
        loss_m: loss,
        planner_aware,
        reading,
        noise_seed,
        settings: settings_of(reading, settings)?,
        patient: patient_of(patient)?,
        pushes: pushes
            .iter()
            .map(|p| Push::parse(p).map_err(|e| bad("pushes", e)))
            .collect::<PyResult<_>>()?,
    };
    spec.config().map_err(|e| bad("walk", e))?;
    let mut columns = Columns::default();
    let outcome = py.detach(|| {
        rehab_walk::walk(&spec, log.as_deref(), &mut |d| {
            if ticks {
                columns.push(d);
            }
        })
        .map(|report| rehab_walk::summary_json(&spec, &report).to_string())
    });
    let summary = outcome.map_err(|e| bad("walk", e))?;
    let columns = if ticks {
        Some(columns.into_dict(py)?)
    } else {
        None
    };
    Ok((summary, columns))
}

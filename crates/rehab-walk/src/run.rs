//! A walk of a [`WalkSpec`] on its plant: the reduced plant's loop
//! (`rehab_sim::lip::run_walk_with`) or the full body's
//! (`rehab_sim::rapier::run_full_body_walk_with_gains`), an observer per
//! tick, and the MCAP log of [`crate::log`] if asked for.
use std::path::Path;

use rehab_core::walking::WalkGains;
use rehab_sim::lip::{run_walk_with, FallReason, TickData, WalkConfig, WalkReport};

use crate::body::full_body_of;
use crate::log::WalkLog;
use crate::spec::{PatientBody, PlantKind, WalkSpec};

/// Runs the walk of `cfg` on `plant` with an observer per tick; on the
/// full body with the whole-body walk's `gains` and the exoskeleton with
/// `patient` if given (both unused on the reduced plant, which has none).
pub fn run_on(
    plant: PlantKind,
    gains: WalkGains,
    patient: Option<&PatientBody>,
    cfg: &WalkConfig,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    match plant {
        PlantKind::Lip => run_walk_with(cfg, on_tick),
        PlantKind::Rapier => {
            let (model, gait) = full_body_of(patient)?;
            rehab_sim::rapier::run_full_body_walk_with_gains(cfg, &model, &gait, gains, on_tick)
        }
    }
}

/// Runs the walk of `spec`, logging every tick to `log` if given (the log
/// holds controller time only: the same spec gives the same bytes), with
/// `on_tick` called once per tick after the plant has moved.
///
/// # Errors
/// A spec the plants refuse ([`WalkSpec::config`]), a log that cannot be
/// written or lost records, a model or gait that cannot be built, in words.
/// A walk that falls is a report, not an error.
pub fn walk(
    spec: &WalkSpec,
    log: Option<&Path>,
    on_tick: &mut dyn FnMut(&TickData<'_>),
) -> Result<WalkReport, String> {
    let cfg = spec.config()?;
    let mut sink = match log {
        Some(p) => Some(WalkLog::create(p, spec)?),
        None => None,
    };
    let report = run_on(
        spec.plant,
        spec.walk_gains(),
        spec.patient.as_ref(),
        &cfg,
        &mut |d| {
            if let Some(s) = sink.as_mut() {
                s.tick(d);
            }
            on_tick(d);
        },
    )?;
    if let Some(s) = sink {
        s.finish(&report)?;
    }
    Ok(report)
}

/// A fall in words.
pub fn fall_reason(f: &Option<FallReason>) -> Option<String> {
    f.map(|f| match f {
        FallReason::TouchdownCapture(d) => {
            format!("touchdown_capture: DCM {d:.4} m outside the feet at touchdown")
        }
        FallReason::FinalCapture(d) => {
            format!("final_capture: DCM {d:.4} m outside the feet at the end")
        }
        FallReason::Diverged => "diverged: DCM more than 0.5 m from the support".to_string(),
        FallReason::Body => "body: pelvis tilted over 45 deg or below 0.5 m".to_string(),
    })
}

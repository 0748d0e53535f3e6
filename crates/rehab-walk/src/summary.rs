//! The JSON summary of a walk (`rehab walk --json`, the `summary` of
//! Python's `rehab.walk`, a campaign's row): the spec, the outcome, and
//! per step its duration (s), end-state error (m, m/s), CoP excess (m),
//! swing drag and support edge (s, N), the landing errors (m) and the
//! controller's tick times (ns).
use rehab_sim::lip::WalkReport;

use crate::run::fall_reason;
use crate::spec::WalkSpec;

/// The `--json` summary.
pub fn summary_json(spec: &WalkSpec, r: &WalkReport) -> serde_json::Value {
    serde_json::json!({
        "plant": spec.plant.name(),
        "strategy": spec.strategy.name(),
        "profile": spec.profile,
        "loss_m": spec.loss_m,
        "planner_aware": spec.planner_aware,
        "reading": spec.reading.name(),
        "noise_seed": spec.noise_seed,
        "patient": spec.patient.map(|p| serde_json::json!({
            "height_m": p.height_m,
            "mass_kg": p.mass_kg,
            "step_m": p.step_m,
        })),
        "pushes": spec.pushes.iter().map(|p| serde_json::json!({
            "force_n": p.force_n,
            "direction_deg": p.direction_deg,
            "at_s": p.at_s,
            "duration_s": p.duration_s,
        })).collect::<Vec<_>>(),
        "settings": spec
            .settings_changed()
            .into_iter()
            .map(|(path, value)| (path, serde_json::Value::String(value)))
            .collect::<serde_json::Map<_, _>>(),
        "steps_requested": spec.steps,
        "steps_completed": r.steps_completed,
        "fell": r.fell(),
        "fall_reason": fall_reason(&r.fall),
        "max_cop_excess_m": r.max_cop_excess_m,
        "end_state_errors_m": r.steps.iter().map(|s| s.end_state_error).collect::<Vec<_>>(),
        "step_durations_s": r.steps.iter().map(|s| s.duration_s).collect::<Vec<_>>(),
        "step_cop_excess_m": r.steps.iter().map(|s| s.max_cop_excess_m).collect::<Vec<_>>(),
        "swing_drag_s": r.steps.iter().map(|s| s.swing_drag.seconds).collect::<Vec<_>>(),
        "swing_drag_peak_n": r.steps.iter().map(|s| s.swing_drag.peak_n).collect::<Vec<_>>(),
        "support_edge_s": r.steps.iter().map(|s| s.support_edge.seconds).collect::<Vec<_>>(),
        "support_edge_longest_s": r.steps.iter().map(|s| s.support_edge.longest_s).collect::<Vec<_>>(),
        "landing_errors_m": r.landing_errors_m,
        "ticks": r.ticks,
        "fallback_ticks": r.fallback_ticks,
        "tick_max_ns": r.tick_max_ns,
        "tick_median_ns": r.tick_median_ns,
    })
}

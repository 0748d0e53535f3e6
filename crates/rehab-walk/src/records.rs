//! The records of a `rehab walk --log` run (MCAP channels of
//! `rehab_hal::log`): `/telemetry` ([`TickRecord`]: the controller's
//! `Telemetry` and `Commands` of one tick, plus the reduced plant's CoM and
//! CoP), `/sensors` ([`SensorsRecord`]: the controller's inputs, so that
//! `rehab replay` can run the controller again) and `/events`
//! (`rehab_hal::log::Event`). One record of each per 1 kHz tick.
//!
//! Units: m, m/s, rad, rad/s, N m, s; `time_ns` is the controller clock
//! (ns). Non-finite numbers (an absent injected rate) are JSON `null`.
use rehab_core::controller::{Commands, Mode, Sensors, Telemetry};
use rehab_core::gait::PhaseKind;
use rehab_core::kinematics::Side;
use rehab_hal::log::Record;
use rehab_sim::lip::PlantSample;
use serde::Serialize;

/// The controller clock in ns.
pub fn time_ns(time_s: f64) -> u64 {
    (time_s * 1e9).round().max(0.0) as u64
}

/// Name of a phase in the log.
pub fn phase_name(p: Option<PhaseKind>) -> &'static str {
    match p {
        Some(PhaseKind::InitialDouble) => "initial_double",
        Some(PhaseKind::Single) => "single",
        Some(PhaseKind::Double) => "double",
        Some(PhaseKind::FinalDouble) => "final_double",
        None => "done",
    }
}

fn side_name(s: Option<Side>) -> &'static str {
    match s {
        Some(Side::Left) => "left",
        Some(Side::Right) => "right",
        None => "none",
    }
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Run => "run",
        Mode::Hold => "hold",
        Mode::Stand => "stand",
    }
}

/// One tick of the controller (and the plant after it), topic `/telemetry`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TickRecord {
    /// Controller time (ns).
    pub time_ns: u64,
    /// Controller time (s), exact.
    pub time_s: f64,
    /// `initial_double`, `single`, `double`, `final_double` or `done`.
    pub phase: &'static str,
    /// Step number (0 in the initial double support).
    pub step: u64,
    /// Support foot: `left` or `right`.
    pub support: &'static str,
    /// Time since the start of the phase (s).
    pub phase_time_s: f64,
    /// Nominal single-support time reached (s).
    pub tau_s: f64,
    /// `sigma*` (rad).
    pub sigma: f64,
    /// `L_max` (rad).
    pub path_length: f64,
    /// `sigma_dot^t` (rad/s).
    pub target_velocity: f64,
    /// `sigma_dot^opt` (rad/s).
    pub planned_velocity: f64,
    /// Target rate (1 = nominal).
    pub target_rate: f64,
    /// Planned rate (1 = nominal).
    pub planned_rate: f64,
    /// Feasible rates `[min, max]` (OP; 0 otherwise).
    pub rate_bounds: [f64; 2],
    /// `T^t` (s).
    pub target_duration_s: f64,
    /// `T^opt` (s).
    pub duration_s: f64,
    /// `x*` (m, m/s, world).
    pub reference_state: [f64; 4],
    /// `u*` (m, world).
    pub reference_cop: [f64; 2],
    /// Excess of `u*` beyond the phase's polygon (m).
    pub reference_cop_excess_m: f64,
    /// `u^d` (m, world).
    pub desired_cop: [f64; 2],
    /// Measured DCM (m, world).
    pub dcm: [f64; 2],
    /// Reference DCM (m, world).
    pub reference_dcm: [f64; 2],
    /// `rehab_core::controller::flags` bits.
    pub flags: u32,
    /// Commands: `run`, `hold` or `stand`.
    pub mode: &'static str,
    /// Commands: joint torques (N m), left leg then right leg.
    pub torque: [f64; 12],
    /// Commands: swinging leg, `left`, `right` or `none`.
    pub swing: &'static str,
    /// Plant: CoM state `(x, y, vx, vy)` after the tick (m, m/s, world).
    pub plant_com: [f64; 4],
    /// Plant: CoP applied during the tick (m, world).
    pub plant_cop: [f64; 2],
    /// Plant: bounding box `[min_x, min_y, max_x, max_y]` of the reachable
    /// CoP of the feet on the ground (m, world).
    pub plant_support_box: [f64; 4],
    /// Plant: normal force on the left and the right sole (N; null on the
    /// reduced plant, which has no contact forces).
    pub plant_foot_force: [f64; 2],
}

impl TickRecord {
    /// The record of a tick.
    pub fn new(t: &Telemetry, c: &Commands, plant: &PlantSample) -> Self {
        Self {
            time_ns: time_ns(t.time_s),
            time_s: t.time_s,
            phase: phase_name(t.phase),
            step: t.step as u64,
            support: side_name(Some(t.support)),
            phase_time_s: t.phase_time_s,
            tau_s: t.tau_s,
            sigma: t.sigma,
            path_length: t.path_length,
            target_velocity: t.target_velocity,
            planned_velocity: t.planned_velocity,
            target_rate: t.target_rate,
            planned_rate: t.planned_rate,
            rate_bounds: t.rate_bounds,
            target_duration_s: t.target_duration_s,
            duration_s: t.duration_s,
            reference_state: t.reference_state,
            reference_cop: t.reference_cop,
            reference_cop_excess_m: t.reference_cop_excess_m,
            desired_cop: t.desired_cop,
            dcm: t.dcm,
            reference_dcm: t.reference_dcm,
            flags: t.flags,
            mode: mode_name(c.mode),
            torque: c.torque,
            swing: side_name(c.swing),
            plant_com: plant.com,
            plant_cop: plant.cop,
            plant_support_box: plant.support_box,
            plant_foot_force: plant.foot_force_n,
        }
    }
}

/// The controller's inputs of one tick, topic `/sensors`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SensorsRecord {
    /// Controller time of the tick they feed (ns).
    pub time_ns: u64,
    /// Joint positions (rad).
    pub q: [f64; 12],
    /// Joint velocities (rad/s).
    pub q_dot: [f64; 12],
    /// CoM (m, world).
    pub com: [f64; 2],
    /// CoM velocity (m/s, world).
    pub com_velocity: [f64; 2],
    /// Measured CoP (m, world).
    pub cop: [f64; 2],
    /// Injected target rate, `null` for none.
    pub injected_rate: f64,
}

impl SensorsRecord {
    /// The record of the inputs of the tick at `time_s`.
    pub fn new(time_s: f64, s: &Sensors) -> Self {
        Self {
            time_ns: time_ns(time_s),
            q: s.q,
            q_dot: s.q_dot,
            com: s.com,
            com_velocity: s.com_velocity,
            cop: s.cop,
            injected_rate: s.injected_rate,
        }
    }

    /// Back to controller inputs (`null` -> NaN).
    pub fn from_json(v: &serde_json::Value) -> Result<Sensors, String> {
        Ok(Sensors {
            q: array(v, "q")?,
            q_dot: array(v, "q_dot")?,
            com: array(v, "com")?,
            com_velocity: array(v, "com_velocity")?,
            cop: array(v, "cop")?,
            injected_rate: number(v.get("injected_rate").ok_or("sensors: no injected_rate")?),
        })
    }
}

fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn array<const N: usize>(v: &serde_json::Value, key: &str) -> Result<[f64; N], String> {
    let a = v
        .get(key)
        .and_then(|a| a.as_array())
        .ok_or_else(|| format!("sensors: no array '{key}'"))?;
    if a.len() != N {
        return Err(format!("sensors: '{key}' has {} values, not {N}", a.len()));
    }
    Ok(std::array::from_fn(|i| number(&a[i])))
}

const NUM: &str = r#"{"type": ["number", "null"]}"#;

fn arr(n: usize) -> String {
    format!(r#"{{"type": "array", "items": {NUM}, "minItems": {n}, "maxItems": {n}}}"#)
}

fn schema(title: &str, fields: &[(&str, String)]) -> String {
    let props: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!("    \"{k}\": {v}"))
        .collect();
    let names: Vec<String> = fields.iter().map(|(k, _)| format!("\"{k}\"")).collect();
    format!(
        "{{\n  \"$schema\": \"https://json-schema.org/draft/2020-12/schema\",\n  \"title\": \"{title}\",\n  \"type\": \"object\",\n  \"properties\": {{\n{}\n  }},\n  \"required\": [{}]\n}}",
        props.join(",\n"),
        names.join(", ")
    )
}

fn tick_schema() -> String {
    let n = || NUM.to_string();
    let int = || r#"{"type": "integer", "minimum": 0}"#.to_string();
    let s = || r#"{"type": "string"}"#.to_string();
    schema(
        "rehab.TickRecord",
        &[
            ("time_ns", int()),
            ("time_s", n()),
            ("phase", s()),
            ("step", int()),
            ("support", s()),
            ("phase_time_s", n()),
            ("tau_s", n()),
            ("sigma", n()),
            ("path_length", n()),
            ("target_velocity", n()),
            ("planned_velocity", n()),
            ("target_rate", n()),
            ("planned_rate", n()),
            ("rate_bounds", arr(2)),
            ("target_duration_s", n()),
            ("duration_s", n()),
            ("reference_state", arr(4)),
            ("reference_cop", arr(2)),
            ("reference_cop_excess_m", n()),
            ("desired_cop", arr(2)),
            ("dcm", arr(2)),
            ("reference_dcm", arr(2)),
            ("flags", int()),
            ("mode", s()),
            ("torque", arr(12)),
            ("swing", s()),
            ("plant_com", arr(4)),
            ("plant_cop", arr(2)),
            ("plant_support_box", arr(4)),
            ("plant_foot_force", arr(2)),
        ],
    )
}

fn sensors_schema() -> String {
    schema(
        "rehab.SensorsRecord",
        &[
            (
                "time_ns",
                r#"{"type": "integer", "minimum": 0}"#.to_string(),
            ),
            ("q", arr(12)),
            ("q_dot", arr(12)),
            ("com", arr(2)),
            ("com_velocity", arr(2)),
            ("cop", arr(2)),
            ("injected_rate", NUM.to_string()),
        ],
    )
}

static TICK_SCHEMA: std::sync::OnceLock<String> = std::sync::OnceLock::new();
static SENSORS_SCHEMA: std::sync::OnceLock<String> = std::sync::OnceLock::new();

impl Record for TickRecord {
    const TOPIC: &'static str = "/telemetry";
    const SCHEMA_NAME: &'static str = "rehab.TickRecord";
    fn schema() -> &'static str {
        TICK_SCHEMA.get_or_init(tick_schema)
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

impl Record for SensorsRecord {
    const TOPIC: &'static str = "/sensors";
    const SCHEMA_NAME: &'static str = "rehab.SensorsRecord";
    fn schema() -> &'static str {
        SENSORS_SCHEMA.get_or_init(sensors_schema)
    }
    fn log_time_ns(&self) -> u64 {
        self.time_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_and_list_every_field() {
        let rec = TickRecord::new(
            &Telemetry::default(),
            &Commands::default(),
            &PlantSample::default(),
        );
        let value = serde_json::to_value(rec).unwrap();
        let schema: serde_json::Value = serde_json::from_str(TickRecord::schema()).unwrap();
        let props = schema["properties"].as_object().unwrap();
        assert_eq!(props.len(), value.as_object().unwrap().len());
        for k in value.as_object().unwrap().keys() {
            assert!(props.contains_key(k), "{k}");
        }
        let s = SensorsRecord::new(0.0, &Sensors::default());
        let value = serde_json::to_value(s).unwrap();
        let schema: serde_json::Value = serde_json::from_str(SensorsRecord::schema()).unwrap();
        assert_eq!(
            schema["properties"].as_object().unwrap().len(),
            value.as_object().unwrap().len()
        );
    }

    #[test]
    fn sensors_round_trip_through_json_with_nan_as_null() {
        let mut s = Sensors::default();
        s.q[3] = 0.1 + 0.2;
        s.com = [1.0 / 3.0, -2.5e-7];
        s.cop = [0.25, -0.125];
        let json = serde_json::to_string(&SensorsRecord::new(1.5, &s)).unwrap();
        assert!(json.contains("\"injected_rate\":null"), "{json}");
        let back = SensorsRecord::from_json(&serde_json::from_str(&json).unwrap()).unwrap();
        assert_eq!(back.q, s.q);
        assert_eq!(back.com, s.com);
        assert_eq!(back.cop, s.cop);
        assert!(back.injected_rate.is_nan());
        assert_eq!(time_ns(1.5), 1_500_000_000);
    }
}

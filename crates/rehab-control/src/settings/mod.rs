//! One settings tree for a walk: every setting of the whole-body walk
//! ([`WalkGains`]: the DCM admittance of Eq. 7, the stack of tasks of
//! Appendix A, the soles' foot damping, the landing and the estimator),
//! read from TOML, set one by one by path, documented from the code.
//!
//! A setting's path is its field path in [`Settings`]
//! (`whole_body.foot_damping.gain_rad_per_m_s`); its unit is the suffix of
//! its name ([`unit_of`]: `_s` seconds, `_m` metres, `_n` newtons,
//! `_rad_per_m_s` rad/(m s), ...), or, for the unitless and the 1/s and
//! 1/s^2 gains, its doc says it. Three ways in, one tree:
//! - a TOML file ([`Settings::merge_toml`], `rehab walk --config FILE`):
//!   any subset of the tree, the rest keeps its value;
//! - one assignment ([`Settings::set`], `--set PATH=VALUE`);
//! - code (`Settings { whole_body: WalkGains { .. }, .. }`).
//!
//! The `plant` group holds the simulated plant's own settings
//! ([`PlantSettings`]), which a robot does not have.
//!
//! Every way in checks the path (an unknown one lists its neighbours), the
//! type (a number for a gain, `true`/`false` for a switch, a name for a
//! choice), and leaves the settings as they were when it fails. Whether the
//! values make a walk is the walk's own check when it starts
//! ([`rehab_core::walking::WalkError::InvalidGains`]).
//!
//! The docs of every setting come from the doc comments of the fields
//! (through their JSON schema, [`Settings::reference`]):
//! `rehab config --defaults` prints the tree as commented TOML, and
//! `docs/settings.md` is [`Settings::reference_markdown`].

mod reference;
mod tree;

pub use reference::{unit_of, SettingDoc};

use std::fmt;
use std::path::{Path, PathBuf};

use rehab_core::walking::WalkGains;
use serde::{Deserialize, Serialize};

/// Every setting of a walk. Missing keys of a file take their defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// The whole-body walk on the full-body plant or the robot: DCM
    /// admittance (Eq. 7), the stack of tasks (Appendix A), the soles'
    /// foot damping, touchdown and landing, the floating-base estimator.
    pub whole_body: WalkGains,
    /// The simulated full-body plant (`rehab_sim::rapier`): settings of
    /// the simulation, not of the controller; a robot has none.
    pub plant: PlantSettings,
    /// The online planner (Problem 1) of the full-body walk.
    pub planner: PlannerSettings,
}

/// Settings of the full-body walk's planner.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSettings {
    /// OP: Problem 1's single-support polygon shrunk by this on every side
    /// while it replans (m; the nominal cycle keeps the gait's margin). 0
    /// plans over the sole less the gait's margin; larger asks less of
    /// the sole's edges and takes longer steps where the patient slows.
    pub replan_margin_m: f64,
    /// OP: the same polygon shrunk by this more on its two lateral sides
    /// only while it replans (m; 0: no more than `replan_margin_m`).
    /// Keeps the replanned CoP off the sole's inner and outer edges
    /// without shortening its forward reach.
    pub replan_lateral_margin_m: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            replan_margin_m: 0.0,
            replan_lateral_margin_m: 0.0,
        }
    }
}

/// Settings of the simulated full-body plant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// Rapier's solver iterations per 1 ms step (substeps; a count, 1 to
    /// 16). The plant's cost is about linear in it; see
    /// docs/decisions.md, "Solver iterations of the full-body plant".
    pub solver_iterations: u32,
    /// The simulated sensors' noise, on a walk with a noise seed.
    pub noise: NoiseSettings,
}

impl Default for PlantSettings {
    fn default() -> Self {
        Self {
            solver_iterations: 4,
            noise: NoiseSettings::DEVICE,
        }
    }
}

/// Standard deviations of the simulated sensors' white noise, drawn every
/// 1 ms tick, on a walk given a noise seed (`rehab walk --noise-seed`);
/// without a seed the sensors are exact. The defaults are of the order of
/// the device's sensors ([`NoiseSettings::DEVICE`]); 0 turns one channel
/// off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSettings {
    /// Joint encoders (rad).
    pub joint_position_rad: f64,
    /// Joint rates (rad/s).
    pub joint_velocity_rad_s: f64,
    /// IMU gyroscope, per axis (rad/s).
    pub gyro_rad_s: f64,
    /// IMU accelerometer, per axis (m/s^2).
    pub accelerometer_m_s2: f64,
    /// Each foot's normal force (N).
    pub foot_force_n: f64,
    /// Each foot's measured CoP, per horizontal axis (m).
    pub cop_m: f64,
}

impl NoiseSettings {
    /// The device's sensors: encoders 1e-4 rad, joint rates 0.01 rad/s,
    /// gyroscope 0.005 rad/s, accelerometer 0.05 m/s^2, foot force 5 N,
    /// CoP 2 mm.
    pub const DEVICE: NoiseSettings = NoiseSettings {
        joint_position_rad: 1e-4,
        joint_velocity_rad_s: 0.01,
        gyro_rad_s: 0.005,
        accelerometer_m_s2: 0.05,
        foot_force_n: 5.0,
        cop_m: 0.002,
    };
}

impl Default for NoiseSettings {
    fn default() -> Self {
        Self::DEVICE
    }
}

/// Why settings could not be read or set. The settings are unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingsError {
    /// The settings file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// The text is not TOML.
    Syntax {
        /// Where it came from (a file, `--set`, log metadata).
        origin: String,
        /// The parser's message, with the line.
        reason: String,
    },
    /// No setting has this path.
    UnknownSetting {
        /// The path given.
        path: String,
        /// The settings at that level.
        known: Vec<String>,
    },
    /// A group of settings was given a value, or a value a group.
    NotAGroup {
        /// The path given.
        path: String,
    },
    /// The value has the wrong type for the setting (a number, a switch
    /// `true`/`false`, or one of the names of a choice).
    WrongType {
        /// The path given.
        path: String,
        /// What the setting takes.
        expected: String,
    },
    /// An assignment is not `PATH=VALUE`.
    NotAnAssignment {
        /// The text given.
        text: String,
    },
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Read { path, reason } => write!(f, "{}: {reason}", path.display()),
            // The caller names the origin (`--config FILE: ...`).
            Self::Syntax { reason, .. } => write!(f, "not TOML: {reason}"),
            Self::UnknownSetting { path, known } => write!(
                f,
                "no setting '{path}'; the settings there are: {}",
                known.join(", ")
            ),
            Self::NotAGroup { path } => write!(
                f,
                "'{path}' is a group of settings and a value at once: give a value to a setting, a table to a group"
            ),
            Self::WrongType { path, expected } => write!(f, "{path} takes {expected}"),
            Self::NotAnAssignment { text } => {
                write!(f, "'{text}': expected PATH=VALUE, e.g. whole_body.toe_off_rad=0.04")
            }
        }
    }
}

impl std::error::Error for SettingsError {}

impl Settings {
    /// The defaults with a TOML text over them ([`Self::merge_toml`]).
    ///
    /// # Errors
    /// See [`Self::merge_toml`].
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SettingsError> {
        let mut s = Self::default();
        s.merge_toml(text, origin)?;
        Ok(s)
    }

    /// The defaults with the TOML file at `path` over them.
    ///
    /// # Errors
    /// The file cannot be read, or see [`Self::merge_toml`].
    pub fn load(path: &Path) -> Result<Self, SettingsError> {
        let text = std::fs::read_to_string(path).map_err(|e| SettingsError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Sets every setting the TOML `text` names (any subset of the tree);
    /// `origin` names the text in errors.
    ///
    /// # Errors
    /// Not TOML, an unknown path, a wrong type; `self` is then unchanged.
    pub fn merge_toml(&mut self, text: &str, origin: &str) -> Result<(), SettingsError> {
        let over: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| SettingsError::Syntax {
                    origin: origin.to_string(),
                    reason: e.to_string().trim_end().to_string(),
                })?;
        let mut tree = tree::to_table(self);
        tree::overlay(&mut tree, over, "")?;
        *self = tree::from_table(tree)?;
        Ok(())
    }

    /// Sets one setting from `PATH=VALUE`, the value in TOML
    /// (`whole_body.toe_off_rad=0.04`, `whole_body.anchor_at_handover=false`,
    /// `whole_body.yaw_hold=single_support`; a bare word is read as a name).
    ///
    /// # Errors
    /// Not an assignment, an unknown path, a wrong type; `self` is then
    /// unchanged.
    pub fn set(&mut self, assignment: &str) -> Result<(), SettingsError> {
        let (path, value) = parse_assignment(assignment)?;
        let mut tree = tree::to_table(self);
        tree::set_path(&mut tree, &path, value)?;
        *self = tree::from_table(tree)?;
        Ok(())
    }

    /// The whole tree as TOML, every setting written (what a log keeps).
    pub fn to_toml(&self) -> String {
        toml::to_string(&tree::to_table(self)).unwrap_or_default()
    }

    /// Every setting whose value differs from `base`'s, as `(path, value)`
    /// in the tree's order, the value in TOML.
    pub fn differences(&self, base: &Self) -> Vec<(String, String)> {
        let (now, then) = (tree::flatten(self), tree::flatten(base));
        now.into_iter()
            .zip(then)
            .filter(|((_, a), (_, b))| a != b)
            .map(|((path, v), _)| (path, v.to_string()))
            .collect()
    }
}

/// `PATH=VALUE` into its path and its TOML value.
fn parse_assignment(text: &str) -> Result<(String, toml::Value), SettingsError> {
    let bad = || SettingsError::NotAnAssignment {
        text: text.to_string(),
    };
    let (path, value) = text.split_once('=').ok_or_else(bad)?;
    let (path, value) = (path.trim(), value.trim());
    if path.is_empty() || value.is_empty() {
        return Err(bad());
    }
    let parsed: Result<toml::Table, _> = format!("v = {value}").parse();
    let value = match parsed {
        Ok(mut t) => t.remove("v").ok_or_else(bad)?,
        // A bare word: the name of a choice (`yaw_hold=never`).
        Err(_) if value.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') => {
            toml::Value::String(value.to_string())
        }
        Err(e) => {
            return Err(SettingsError::Syntax {
                origin: format!("--set {text}"),
                reason: e.to_string().trim_end().to_string(),
            })
        }
    };
    Ok((path.to_string(), value))
}

#[cfg(test)]
mod tests;

//! The whole-body walk's gains by name, for retuning without recompiling
//! (`rehab walk --plant rapier --gain NAME=VALUE`). Each name is the field
//! path of [`WalkGains`] (nested gains with a dot:
//! `foot_damping.gain_rad_per_ms`, `landing_correction.filter_s`,
//! `wbc.swing_kp`), in the field's own units (the suffix says them:
//! `_s` seconds, `_m` metres, `_n` newtons, `_rad` radians, `_m_per_ns`
//! m/(N s); gains without a suffix are in 1/s or 1/s^2 as their docs say).
//! Switches take 0 (off) or 1 (on). The pelvis heading rule
//! ([`WalkGains::yaw_hold`]) is not a number and has no name here.
//!
//! Setting a value checks only that it is a number (infinity included:
//! `com_admittance_limit_m_s2` and `joint_range_margin_rad` are off at
//! infinity), and 0 or 1 for a switch; whether the gains make a walk is [`super::WholeBodyWalk::new`]'s
//! check ([`super::WalkError::InvalidGains`]), as for gains built in code.

use core::fmt;

use super::WalkGains;

/// A numeric gain: its name and where it lives.
type Number = (&'static str, fn(&mut WalkGains) -> &mut f64);
/// A switch: its name and where it lives.
type Switch = (&'static str, fn(&mut WalkGains) -> &mut bool);

/// Every numeric gain of [`WalkGains`], by name.
const NUMBERS: [Number; 52] = [
    ("com_admittance_gain", |g| &mut g.com_admittance_gain),
    ("com_admittance_damping", |g| &mut g.com_admittance_damping),
    ("com_admittance_limit_m_s2", |g| {
        &mut g.com_admittance_limit_m_s2
    }),
    ("com_tracking_kp", |g| &mut g.com_tracking_kp),
    ("desired_cop_filter_s", |g| &mut g.desired_cop_filter_s),
    ("static_feedforward", |g| &mut g.static_feedforward),
    ("joint_range_margin_rad", |g| &mut g.joint_range_margin_rad),
    ("foot_force_gain_m_per_ns", |g| {
        &mut g.foot_force_gain_m_per_ns
    }),
    ("foot_force_leak_s", |g| &mut g.foot_force_leak_s),
    ("foot_force_gain_landing_m_per_ns", |g| {
        &mut g.foot_force_gain_landing_m_per_ns
    }),
    ("foot_height_limit_m", |g| &mut g.foot_height_limit_m),
    ("final_com_drop_m", |g| &mut g.final_com_drop_m),
    ("toe_off_rad", |g| &mut g.toe_off_rad),
    ("toe_off_s", |g| &mut g.toe_off_s),
    ("swing_start_blend", |g| &mut g.swing_start_blend),
    ("foot_damping.gain_rad_per_ms", |g| {
        &mut g.foot_damping.gain_rad_per_ms
    }),
    ("foot_damping.double_support_gain_rad_per_ms", |g| {
        &mut g.foot_damping.double_support_gain_rad_per_ms
    }),
    ("foot_damping.leak_s", |g| &mut g.foot_damping.leak_s),
    ("foot_damping.lift_off_leak_s", |g| {
        &mut g.foot_damping.lift_off_leak_s
    }),
    ("foot_damping.limit_rad", |g| &mut g.foot_damping.limit_rad),
    ("foot_damping.margin_m", |g| &mut g.foot_damping.margin_m),
    ("foot_damping.min_force_n", |g| {
        &mut g.foot_damping.min_force_n
    }),
    ("landing_search_m_s", |g| &mut g.landing_search_m_s),
    ("landing_load_n", |g| &mut g.landing_load_n),
    ("landing_depth_m", |g| &mut g.landing_depth_m),
    ("touchdown_force_n", |g| &mut g.touchdown_force_n),
    ("touchdown_min_fraction", |g| &mut g.touchdown_min_fraction),
    ("estimator_contact_n", |g| &mut g.estimator_contact_n),
    ("handover_share", |g| &mut g.handover_share),
    ("read_from_fraction", |g| &mut g.read_from_fraction),
    ("swing_inertia_filter_s", |g| &mut g.swing_inertia_filter_s),
    ("swing_armature_kg_m2", |g| &mut g.swing_armature_kg_m2),
    ("landing_correction.filter_s", |g| {
        &mut g.landing_correction.filter_s
    }),
    ("landing_correction.from_fraction", |g| {
        &mut g.landing_correction.from_fraction
    }),
    ("landing_correction.damping", |g| {
        &mut g.landing_correction.damping
    }),
    ("landing_correction.limit_rad", |g| {
        &mut g.landing_correction.limit_rad
    }),
    ("landing_correction.forward_share", |g| {
        &mut g.landing_correction.forward_share
    }),
    ("landing_correction.min_rate", |g| {
        &mut g.landing_correction.min_rate
    }),
    ("wbc.sole_kp", |g| &mut g.wbc.sole_kp),
    ("wbc.sole_kd", |g| &mut g.wbc.sole_kd),
    ("wbc.swing_kp", |g| &mut g.wbc.swing_kp),
    ("wbc.swing_kd", |g| &mut g.wbc.swing_kd),
    ("wbc.com_height_kp", |g| &mut g.wbc.com_height_kp),
    ("wbc.com_height_kd", |g| &mut g.wbc.com_height_kd),
    ("wbc.pelvis_kp", |g| &mut g.wbc.pelvis_kp),
    ("wbc.pelvis_kd", |g| &mut g.wbc.pelvis_kd),
    ("wbc.posture_kp", |g| &mut g.wbc.posture_kp),
    ("wbc.posture_kd", |g| &mut g.wbc.posture_kd),
    ("wbc.damping", |g| &mut g.wbc.damping),
    ("wbc.joint_limit_margin_rad", |g| {
        &mut g.wbc.joint_limit_margin_rad
    }),
    ("wbc.joint_limit_kp", |g| &mut g.wbc.joint_limit_kp),
    ("wbc.joint_limit_kd", |g| &mut g.wbc.joint_limit_kd),
];

/// Every switch of [`WalkGains`], by name.
const SWITCHES: [Switch; 4] = [
    ("estimator_force_weighted", |g| {
        &mut g.estimator_force_weighted
    }),
    ("anchor_at_handover", |g| &mut g.anchor_at_handover),
    ("drive_swing_on_path", |g| &mut g.drive_swing_on_path),
    ("read_swing_inertia", |g| &mut g.read_swing_inertia),
];

/// Why a gain could not be set by name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainError {
    /// No gain has this name; [`WalkGains::names`] lists them.
    UnknownName,
    /// The value is NaN.
    NotANumber,
    /// A switch was given something other than 0 or 1.
    NotASwitch,
}

impl fmt::Display for GainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownName => write!(f, "no whole-body walk gain has this name"),
            Self::NotANumber => write!(f, "a gain must be a number, not NaN"),
            Self::NotASwitch => write!(f, "a switch takes 0 (off) or 1 (on)"),
        }
    }
}

impl core::error::Error for GainError {}

impl WalkGains {
    /// The names [`Self::set`] takes, numbers first, then switches.
    pub fn names() -> impl Iterator<Item = &'static str> {
        NUMBERS
            .iter()
            .map(|(n, _)| *n)
            .chain(SWITCHES.iter().map(|(n, _)| *n))
    }

    /// Sets the gain `name` to `value` (a switch: 0 or 1).
    ///
    /// # Errors
    /// [`GainError`]: the name is unknown, the value is NaN, or a switch
    /// is given neither 0 nor 1. The gains are unchanged then.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), GainError> {
        if value.is_nan() {
            return Err(GainError::NotANumber);
        }
        if let Some((_, field)) = NUMBERS.iter().find(|(n, _)| *n == name) {
            *field(self) = value;
            return Ok(());
        }
        if let Some((_, field)) = SWITCHES.iter().find(|(n, _)| *n == name) {
            // Exactly 0 or 1: a switch has no other values.
            let on = if value == 0.0 {
                false
            } else if value == 1.0 {
                true
            } else {
                return Err(GainError::NotASwitch);
            };
            *field(self) = on;
            return Ok(());
        }
        Err(GainError::UnknownName)
    }

    /// The value of the gain `name` (a switch: 0 or 1), `None` for an
    /// unknown name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        if let Some((_, field)) = NUMBERS.iter().find(|(n, _)| *n == name) {
            return Some(*field(&mut copy));
        }
        SWITCHES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, field)| if *field(&mut copy) { 1.0 } else { 0.0 })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn every_name_sets_its_own_field_and_no_other() {
        let base = WalkGains::default();
        let mut seen = 0;
        for name in WalkGains::names() {
            seen += 1;
            let mut g = base;
            let old = g.get(name).unwrap();
            // A switch flips; a number moves by a value no default has.
            let new = if SWITCHES.iter().any(|(n, _)| *n == name) {
                1.0 - old
            } else if old.is_finite() {
                old + 0.123_456
            } else {
                0.123_456
            };
            g.set(name, new).unwrap();
            assert_eq!(g.get(name), Some(new), "{name}");
            assert_ne!(g, base, "{name} changed nothing");
            // Every other name still reads its default.
            for other in WalkGains::names().filter(|o| *o != name) {
                let (a, b) = (g.get(other).unwrap(), base.get(other).unwrap());
                assert!(a == b || (a.is_nan() && b.is_nan()), "{name} moved {other}");
            }
        }
        assert_eq!(seen, NUMBERS.len() + SWITCHES.len());
    }

    #[test]
    fn names_are_unique() {
        for (i, a) in WalkGains::names().enumerate() {
            assert!(!WalkGains::names().skip(i + 1).any(|b| b == a), "{a} twice");
        }
    }

    #[test]
    fn bad_names_and_values_are_refused_and_change_nothing() {
        let base = WalkGains::default();
        let mut g = base;
        assert_eq!(g.set("no_such_gain", 1.0), Err(GainError::UnknownName));
        assert_eq!(
            g.set("com_admittance_gain", f64::NAN),
            Err(GainError::NotANumber)
        );
        assert_eq!(g.set("read_swing_inertia", 0.5), Err(GainError::NotASwitch));
        assert_eq!(g, base);
        assert_eq!(g.get("no_such_gain"), None);
    }

    #[test]
    fn infinity_is_a_value_a_gain_may_take() {
        let mut g = WalkGains::default();
        g.set("joint_range_margin_rad", 0.02).unwrap();
        g.set("joint_range_margin_rad", f64::INFINITY).unwrap();
        assert_eq!(g.joint_range_margin_rad, f64::INFINITY);
        g.set("com_admittance_gain", f64::INFINITY).unwrap();
        assert_eq!(g.com_admittance_gain, f64::INFINITY);
    }

    #[test]
    fn a_switch_takes_zero_and_one() {
        let mut g = WalkGains::default();
        g.set("read_swing_inertia", 1.0).unwrap();
        assert!(g.read_swing_inertia);
        g.set("read_swing_inertia", 0.0).unwrap();
        assert!(!g.read_swing_inertia);
    }
}

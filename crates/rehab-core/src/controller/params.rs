//! Parameters of the controller, in one typed struct validated once at
//! construction (never in the loop).
//!
//! | parameter | unit | default | effect |
//! |---|---|---|---|
//! | `strategy` | | OP | TR (Eqs. 9-10) or OP (Problem 1) |
//! | `dt_s` | s | 0.001 | tick period |
//! | `guide.kp`, `guide.kd` | N m/rad, N m s/rad | device PD gains | stiffness across the swing path (Eq. 3); higher keeps the leg closer to the path and makes Eq. (5) more sensitive to the patient's push |
//! | `rate_bounds` | 1 | [0.3, 2.0] | saturation of the patient's normalised velocity (Eq. 11 needs > 0) |
//! | `reading_filter_s` | s | 0 | first-order filter on the rate Eq. (5) reads, before it is saturated: a virtual inertia of the path coordinate. Needed when the reading is taken clean of the leg's own dynamics (`walking::WalkGains::read_swing_inertia`); 0 passes Eq. (5) through |
//! | `admittance` | | kp 3 /s, ki 1 /s^2, kd 0 | DCM feedback (Eq. 7), see `admittance` |
//! | `double_support_bounds` | 1 | [0.5, 3.0] | range of a double support's duration, times its nominal |
//! | `stance` | | side by side | how the feet stand at the start and the end of the walk (`gait::Stance`) |
//! | `blend_window_fraction`, `blend_lead_s` | 1, s | 0.5, 0.05 | the continuous CoP's windows (fraction of the phase, at least the nominal double support) and how early it reaches the next support |
//! | `replan_margin_m` | m | 0 | OP: Problem 1's polygon shrunk by this on every side while it replans a single support (the nominal cycle keeps the gait's): the CoP the robot can put under a rolling sole is smaller than the sole; larger picks longer steps that ask less of the sole's edges |
//! | `replan_lateral_margin_m` | m | 0 | OP: the same on the two lateral sides only, added to `replan_margin_m`: keeps the replanned CoP off the sole's inner and outer edges without shortening the forward reach |
//! | `double_support_cop` | | planned | the double support's `u*`: Problem 1's plan, or that plan made continuous with the phases around it (`blend`); the whole-body walk needs the latter |

use crate::admittance::{AdmittanceError, AdmittanceGains};
use crate::gait::{ScheduleError, Stance};
use crate::guide::{GuideError, VirtualGuide};
use crate::path::PathError;
use crate::reference::Strategy;

/// Device PD gains per leg joint (hip abduction, rotation, flexion, knee,
/// ankle flexion, inversion): the device's published gains.
pub const DEVICE_KP: [f64; 6] = [41000.0, 16000.0, 16000.0, 32000.0, 4500.0, 3500.0];
/// See [`DEVICE_KP`] (N m s/rad).
pub const DEVICE_KD: [f64; 6] = [500.0, 160.0, 120.0, 270.0, 15.0, 20.0];

/// Everything the controller can be tuned with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// TR or OP.
    pub strategy: Strategy,
    /// Tick period (s).
    pub dt_s: f64,
    /// Virtual-Guide gains (its velocity bounds are not used: the rate is
    /// saturated in normalised units, `rate_bounds`).
    pub guide: VirtualGuide,
    /// Saturation `[min, max]` of the patient's normalised velocity.
    pub rate_bounds: [f64; 2],
    /// Time constant (s) of a first-order filter on the rate Eq. (5) reads
    /// (0: none): `r += dt / (T + dt) (r_read - r)`.
    pub reading_filter_s: f64,
    /// DCM admittance gains (Eq. 7).
    pub admittance: AdmittanceGains,
    /// Allowed double-support durations, as multiples of the nominal.
    pub double_support_bounds: [f64; 2],
    /// How the feet stand at the start and the end of the walk: side by
    /// side (the first swing one step length, the last landing beside the
    /// support foot) or staggered (the left foot one step length behind,
    /// every swing two step lengths).
    pub stance: Stance,
    /// The reference CoP of the double supports.
    pub double_support_cop: DoubleSupportCop,
    /// With [`DoubleSupportCop::Continuous`]: the blend's windows, as a
    /// fraction of the phase (at least the nominal double support).
    pub blend_window_fraction: f64,
    /// With [`DoubleSupportCop::Continuous`]: how long before the end of
    /// the phase the CoP reaches the next support (s).
    pub blend_lead_s: f64,
    /// OP: Problem 1's single-support polygon shrunk by this while it
    /// replans (m, on every side; 0: the phase's polygon as it is).
    pub replan_margin_m: f64,
    /// OP: Problem 1's single-support polygon shrunk by this more on its
    /// two lateral sides while it replans (m; 0: no more than
    /// `replan_margin_m`).
    pub replan_lateral_margin_m: f64,
}

/// The reference CoP `u*` of a double support.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DoubleSupportCop {
    /// The minimum-energy plan of Problem 1: `u*` jumps at the phase's
    /// start and end (the LIP follows a jump; the reduced plant applies it).
    #[default]
    Planned,
    /// The plan plus [`super::blend::CopBlend`]: `u*` moves continuously
    /// from the previous support's CoP to the next one's, the DCM at the
    /// end unchanged (a whole robot must unload the foot it lifts).
    Continuous,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            strategy: Strategy::OnlinePlanning,
            dt_s: 0.001,
            guide: VirtualGuide {
                kp: DEVICE_KP,
                kd: DEVICE_KD,
                velocity_min: 1e-6,
                velocity_max: 1e6,
            },
            rate_bounds: [0.3, 2.0],
            reading_filter_s: 0.0,
            admittance: AdmittanceGains {
                kp: [3.0; 2],
                ki: [1.0; 2],
                kd: [0.0; 2],
                integral_limit_m_s: 0.05,
            },
            double_support_bounds: [0.5, 3.0],
            stance: Stance::SideBySide,
            double_support_cop: DoubleSupportCop::Planned,
            blend_window_fraction: 0.5,
            blend_lead_s: 0.05,
            replan_margin_m: 0.0,
            replan_lateral_margin_m: 0.0,
        }
    }
}

/// Why a controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerError {
    /// `dt_s` not finite or not > 0.
    InvalidTimeStep,
    /// `rate_bounds` not finite or not `0 < min <= max`.
    InvalidRateBounds,
    /// `reading_filter_s` not finite or negative.
    InvalidReadingFilter,
    /// `double_support_bounds` not finite or not `0 < min <= 1 <= max`.
    InvalidDoubleSupportBounds,
    /// `blend_window_fraction` not in `(0, 1]` or `blend_lead_s` not finite
    /// and >= 0.
    InvalidBlend,
    /// `replan_margin_m` or `replan_lateral_margin_m` not finite or not
    /// in `[0, 0.05]`.
    InvalidReplanMargin,
    /// The Virtual-Guide gains are invalid.
    Guide(GuideError),
    /// The admittance gains are invalid.
    Admittance(AdmittanceError),
    /// The swing trajectory does not make a path.
    Path(PathError),
    /// The swing trajectory does not last the nominal single support.
    SwingDuration {
        /// Its duration (s).
        swing_s: f64,
        /// The single support's (s).
        single_support_s: f64,
    },
    /// The walk could not be scheduled.
    Schedule(ScheduleError),
}

impl core::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InvalidTimeStep => write!(f, "dt_s must be finite and > 0"),
            Self::InvalidRateBounds => write!(f, "rate_bounds must satisfy 0 < min <= max"),
            Self::InvalidReadingFilter => {
                write!(f, "reading_filter_s must be finite and >= 0")
            }
            Self::InvalidDoubleSupportBounds => {
                write!(f, "double_support_bounds must satisfy 0 < min <= 1 <= max")
            }
            Self::InvalidBlend => write!(
                f,
                "blend_window_fraction must be in (0, 1] and blend_lead_s finite and >= 0"
            ),
            Self::InvalidReplanMargin => {
                write!(
                    f,
                    "replan_margin_m and replan_lateral_margin_m must be finite and in [0, 0.05] m"
                )
            }
            Self::Guide(e) => write!(f, "virtual guide: {e}"),
            Self::Admittance(e) => write!(f, "admittance: {e}"),
            Self::Path(e) => write!(f, "swing path: {e}"),
            Self::SwingDuration {
                swing_s,
                single_support_s,
            } => write!(
                f,
                "the swing trajectory lasts {swing_s} s, the single support {single_support_s} s"
            ),
            Self::Schedule(e) => write!(f, "schedule: {e}"),
        }
    }
}

impl core::error::Error for ControllerError {}

impl ControllerParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ControllerError> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(ControllerError::InvalidTimeStep);
        }
        let [a, b] = self.rate_bounds;
        if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= b) {
            return Err(ControllerError::InvalidRateBounds);
        }
        if !(self.reading_filter_s.is_finite() && self.reading_filter_s >= 0.0) {
            return Err(ControllerError::InvalidReadingFilter);
        }
        let [c, d] = self.double_support_bounds;
        if !(c.is_finite() && d.is_finite() && c > 0.0 && c <= 1.0 && d >= 1.0) {
            return Err(ControllerError::InvalidDoubleSupportBounds);
        }
        let (w, lead) = (self.blend_window_fraction, self.blend_lead_s);
        if !(w.is_finite() && w > 0.0 && w <= 1.0 && lead.is_finite() && lead >= 0.0) {
            return Err(ControllerError::InvalidBlend);
        }
        for m in [self.replan_margin_m, self.replan_lateral_margin_m] {
            if !(m.is_finite() && (0.0..=0.05).contains(&m)) {
                return Err(ControllerError::InvalidReplanMargin);
            }
        }
        self.guide.validate().map_err(ControllerError::Guide)?;
        self.admittance
            .validate()
            .map_err(ControllerError::Admittance)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn the_replan_margin_must_be_finite_and_in_range() {
        for bad in [f64::NAN, f64::INFINITY, -1e-3, 0.051] {
            let p = ControllerParams {
                replan_margin_m: bad,
                ..ControllerParams::default()
            };
            assert_eq!(p.validate(), Err(ControllerError::InvalidReplanMargin));
        }
        let ok = ControllerParams {
            replan_margin_m: 0.02,
            ..ControllerParams::default()
        };
        assert_eq!(ok.validate(), Ok(()));
    }

    #[test]
    fn the_reading_filter_must_be_finite_and_not_negative() {
        for bad in [f64::NAN, f64::INFINITY, -1e-3] {
            let p = ControllerParams {
                reading_filter_s: bad,
                ..ControllerParams::default()
            };
            assert_eq!(
                p.validate(),
                Err(ControllerError::InvalidReadingFilter),
                "{bad}"
            );
        }
        for good in [0.0, 0.05] {
            let p = ControllerParams {
                reading_filter_s: good,
                ..ControllerParams::default()
            };
            assert_eq!(p.validate(), Ok(()));
        }
        assert!(ControllerError::InvalidReadingFilter
            .to_string()
            .contains("reading_filter_s"));
    }
}

//! DCM admittance on the support leg, Eq. (7) of the seed paper:
//!
//! ```text
//! u_d = u* - (1 + kp/omega)(xi* - xi) - (ki/omega) int (xi* - xi) + kd (xi*' - xi')
//! ```
//!
//! per horizontal axis (diagonal gains), with `xi = c + c'/omega` the DCM
//! (m), `u*` the reference CoP (m), `omega` the LIP frequency (rad/s) and
//! `u_d` the desired CoP (m) handed to the support-leg stack of tasks.
//!
//! # Sign convention
//!
//! From the LIP, `xi' = omega (xi - u)`: the DCM runs away from the CoP. Let
//! `e = xi - xi*`. With exactly measured `xi'`, Eq. (7) gives
//! `u - u* = (1 + kp/omega) e + (ki/omega) int e - kd e'`, hence
//!
//! ```text
//! (1 - omega kd) e' = -kp e - ki int e
//! ```
//!
//! a stable error dynamics iff `kp > 0`, `ki >= 0` and `kd < 1/omega`. So when
//! the DCM lags behind its reference (`xi* - xi > 0`), the desired CoP moves
//! back (`u_d < u*`) and the DCM, diverging away from the CoP, catches up.
//!
//! # Gains
//!
//! | gain | unit | effect |
//! |---|---|---|
//! | `kp` | 1/s | DCM error convergence rate: `e' = -kp/(1 - omega kd) e` without the integral. Higher recovers faster from pushes but moves the CoP more (saturates sooner) and amplifies DCM estimation noise. Must be > 0. |
//! | `ki` | 1/s^2 | Removes steady DCM offsets (model error, CoM bias, constant external force). Too high overshoots and oscillates. 0 disables it. Its CoP contribution is bounded by `(ki/omega) integral_limit_m_s`. |
//! | `kd` | s | Feedback on the DCM rate error; scales the effective rates by `1/(1 - omega kd)`. Needs `kd < 1/omega` (checked at every update), and `xi'` is noisy (it involves the CoM acceleration). 0 disables it. |
//! | `integral_limit_m_s` | m s | Bound on `|int (xi* - xi)|` per axis (anti-windup, with conditional integration below). Must be > 0. |
//!
//! # Saturation and anti-windup
//!
//! `u_d` is clamped into the support polygon ([`SupportPolygon::clamp`]) and
//! [`AdmittanceOutput::saturated`] flags the clamped axes. The integral of
//! `xi* - xi` (explicit Euler, `dt` in s) is clamped to
//! `+-integral_limit_m_s`, and an increment is discarded (conditional
//! integration) when, with it, the axis output would lie outside the polygon
//! and the increment pushes it further out.
//!
//! # Fallback
//!
//! If the input is unusable (NaN/inf, `omega <= 0`, `dt <= 0`, invalid
//! polygon, `kd omega >= 1`, non-finite intermediate), the integral is left
//! untouched and the output is the reference CoP clamped into the polygon
//! (`NaN` coordinates go to its centre; with an invalid polygon, `u*` itself
//! where finite, else the last desired CoP), with
//! [`AdmittanceOutput::fault`] set. The output is never NaN.

use core::fmt;

use crate::polygon::SupportPolygon;

/// Invalid admittance gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AdmittanceError {
    /// `kp[axis]` is not finite or not > 0.
    InvalidProportional {
        /// 0 = X, 1 = Y.
        axis: usize,
    },
    /// `ki[axis]` is not finite or < 0.
    InvalidIntegral {
        /// 0 = X, 1 = Y.
        axis: usize,
    },
    /// `kd[axis]` is not finite or < 0.
    InvalidDerivative {
        /// 0 = X, 1 = Y.
        axis: usize,
    },
    /// `integral_limit_m_s` is not finite or not > 0.
    InvalidIntegralLimit,
}

impl fmt::Display for AdmittanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidProportional { axis } => {
                write!(f, "admittance kp[{axis}] must be finite and > 0")
            }
            Self::InvalidIntegral { axis } => {
                write!(f, "admittance ki[{axis}] must be finite and >= 0")
            }
            Self::InvalidDerivative { axis } => {
                write!(f, "admittance kd[{axis}] must be finite and >= 0")
            }
            Self::InvalidIntegralLimit => {
                write!(f, "admittance integral limit must be finite and > 0")
            }
        }
    }
}

/// Why an update fell back on the clamped reference CoP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdmittanceFault {
    /// A reference or measured quantity is NaN or infinite (or the law
    /// produced a non-finite intermediate).
    NonFiniteInput,
    /// `omega` is not finite or not > 0.
    InvalidOmega,
    /// `dt` is not finite or not > 0.
    InvalidTimeStep,
    /// The support polygon is not a valid rectangle.
    InvalidSupportPolygon,
    /// `kd[axis] omega >= 1`: the law would be unstable at this `omega`.
    DerivativeGainTooHigh,
}

impl fmt::Display for AdmittanceFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::NonFiniteInput => "admittance input is not finite",
            Self::InvalidOmega => "omega must be finite and > 0",
            Self::InvalidTimeStep => "time step must be finite and > 0",
            Self::InvalidSupportPolygon => "support polygon is invalid",
            Self::DerivativeGainTooHigh => "kd omega >= 1: admittance unstable",
        };
        f.write_str(s)
    }
}

/// Diagonal gains of Eq. (7); see the module table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmittanceGains {
    /// Proportional DCM gain per axis (1/s), > 0.
    pub kp: [f64; 2],
    /// Integral DCM gain per axis (1/s^2), >= 0.
    pub ki: [f64; 2],
    /// Derivative DCM gain per axis (s), >= 0 and < 1/omega.
    pub kd: [f64; 2],
    /// Bound on the magnitude of each axis's integral (m s), > 0.
    pub integral_limit_m_s: f64,
}

impl AdmittanceGains {
    /// Checks signs and finiteness (the `kd < 1/omega` condition is checked
    /// at each update, since `omega` is an input).
    pub fn validate(&self) -> Result<(), AdmittanceError> {
        for axis in 0..2 {
            let (kp, ki, kd) = (
                get(&self.kp, axis),
                get(&self.ki, axis),
                get(&self.kd, axis),
            );
            if !(kp.is_finite() && kp > 0.0) {
                return Err(AdmittanceError::InvalidProportional { axis });
            }
            if !(ki.is_finite() && ki >= 0.0) {
                return Err(AdmittanceError::InvalidIntegral { axis });
            }
            if !(kd.is_finite() && kd >= 0.0) {
                return Err(AdmittanceError::InvalidDerivative { axis });
            }
        }
        if !(self.integral_limit_m_s.is_finite() && self.integral_limit_m_s > 0.0) {
            return Err(AdmittanceError::InvalidIntegralLimit);
        }
        Ok(())
    }
}

/// One tick of input to Eq. (7), all in the support-foot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmittanceInput {
    /// `xi*`: reference DCM (m).
    pub reference_dcm: [f64; 2],
    /// `xi*'`: reference DCM rate (m/s).
    pub reference_dcm_rate: [f64; 2],
    /// `u*`: reference CoP (m).
    pub reference_cop: [f64; 2],
    /// `xi`: measured DCM (m).
    pub dcm: [f64; 2],
    /// `xi'`: measured DCM rate (m/s).
    pub dcm_rate: [f64; 2],
    /// `omega = sqrt(g / c_z)` (rad/s).
    pub omega: f64,
    /// `U`: the rectangle the CoP must stay in (m).
    pub support_polygon: SupportPolygon,
}

/// Result of one update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdmittanceOutput {
    /// `u_d` clamped into the support polygon (m); always finite.
    pub desired_cop: [f64; 2],
    /// `u_d` before clamping (m); equals `desired_cop` on fallback.
    pub unsaturated_cop: [f64; 2],
    /// Per axis: the clamp changed `u_d` (on fallback: it changed `u*`).
    pub saturated: [bool; 2],
    /// `Some` when the law was not applied and the fallback was output.
    pub fault: Option<AdmittanceFault>,
}

impl AdmittanceOutput {
    /// Whether any axis was clamped.
    pub fn is_saturated(&self) -> bool {
        self.saturated.iter().any(|s| *s)
    }
}

/// The DCM admittance law of Eq. (7) with its integral state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcmAdmittance {
    gains: AdmittanceGains,
    /// `int (xi* - xi) dt` per axis (m s).
    integral: [f64; 2],
    /// Last desired CoP output (m), the fallback of last resort.
    last_desired_cop: [f64; 2],
}

impl DcmAdmittance {
    /// A controller with validated gains and a zero integral.
    pub fn new(gains: AdmittanceGains) -> Result<Self, AdmittanceError> {
        gains.validate()?;
        Ok(Self {
            gains,
            integral: [0.0; 2],
            last_desired_cop: [0.0; 2],
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &AdmittanceGains {
        &self.gains
    }

    /// Replaces the gains (validated; unchanged on error). The integral is
    /// re-clamped to the new limit.
    pub fn set_gains(&mut self, gains: AdmittanceGains) -> Result<(), AdmittanceError> {
        gains.validate()?;
        self.gains = gains;
        let lim = gains.integral_limit_m_s;
        self.integral = self.integral.map(|i| i.max(-lim).min(lim));
        Ok(())
    }

    /// `int (xi* - xi) dt` per axis (m s).
    pub fn integral(&self) -> [f64; 2] {
        self.integral
    }

    /// Zeroes the integral (e.g. at a support-foot change: the frame moves).
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
    }

    /// One tick of Eq. (7) over `dt` (s).
    pub fn update(&mut self, input: &AdmittanceInput, dt: f64) -> AdmittanceOutput {
        match self.law(input, dt) {
            Ok((raw, integral)) => {
                self.integral = integral;
                let desired = input.support_polygon.clamp(raw);
                self.last_desired_cop = desired;
                AdmittanceOutput {
                    desired_cop: desired,
                    unsaturated_cop: raw,
                    saturated: [desired[0] != raw[0], desired[1] != raw[1]],
                    fault: None,
                }
            }
            Err(fault) => self.fallback(input, fault),
        }
    }

    /// The unsaturated `u_d` and the next integral, or why not.
    fn law(
        &self,
        input: &AdmittanceInput,
        dt: f64,
    ) -> Result<([f64; 2], [f64; 2]), AdmittanceFault> {
        let w = input.omega;
        if !(w.is_finite() && w > 0.0) {
            return Err(AdmittanceFault::InvalidOmega);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(AdmittanceFault::InvalidTimeStep);
        }
        let poly = &input.support_polygon;
        if !poly.is_valid() {
            return Err(AdmittanceFault::InvalidSupportPolygon);
        }
        let vectors = [
            input.reference_dcm,
            input.reference_dcm_rate,
            input.reference_cop,
            input.dcm,
            input.dcm_rate,
        ];
        if !vectors.iter().all(|v| v[0].is_finite() && v[1].is_finite()) {
            return Err(AdmittanceFault::NonFiniteInput);
        }
        let g = &self.gains;
        if g.kd.iter().any(|kd| kd * w >= 1.0) {
            return Err(AdmittanceFault::DerivativeGainTooHigh);
        }
        let lim = g.integral_limit_m_s;
        let (mut raw, mut integral) = ([0.0; 2], self.integral);
        for axis in 0..2 {
            let at = |v: &[f64; 2]| get(v, axis);
            let error = at(&input.reference_dcm) - at(&input.dcm);
            let rate_error = at(&input.reference_dcm_rate) - at(&input.dcm_rate);
            let (kp, ki, kd) = (at(&g.kp), at(&g.ki), at(&g.kd));
            let output = |i: f64| {
                at(&input.reference_cop) - (1.0 + kp / w) * error - ki / w * i + kd * rate_error
            };
            let old = at(&self.integral);
            let candidate = (old + error * dt).max(-lim).min(lim);
            let u = output(candidate);
            // Change of the output due to the increment.
            let push = -ki / w * (candidate - old);
            let winds_up = (u > at(&poly.max) && push > 0.0) || (u < at(&poly.min) && push < 0.0);
            let next = if winds_up { old } else { candidate };
            let u = output(next);
            if !(u.is_finite() && next.is_finite()) {
                return Err(AdmittanceFault::NonFiniteInput);
            }
            if let (Some(r), Some(i)) = (raw.get_mut(axis), integral.get_mut(axis)) {
                *r = u;
                *i = next;
            }
        }
        Ok((raw, integral))
    }

    /// The clamped reference CoP, flagged with `fault`.
    fn fallback(&mut self, input: &AdmittanceInput, fault: AdmittanceFault) -> AdmittanceOutput {
        let poly = &input.support_polygon;
        let reference = input.reference_cop;
        let desired = if poly.is_valid() {
            poly.clamp(reference)
        } else {
            let pick = |axis: usize| {
                let r = get(&reference, axis);
                if r.is_finite() {
                    r
                } else {
                    get(&self.last_desired_cop, axis)
                }
            };
            [pick(0), pick(1)]
        };
        self.last_desired_cop = desired;
        AdmittanceOutput {
            desired_cop: desired,
            unsaturated_cop: desired,
            saturated: [desired[0] != reference[0], desired[1] != reference[1]],
            fault: Some(fault),
        }
    }
}

fn get(v: &[f64; 2], axis: usize) -> f64 {
    v.get(axis).copied().unwrap_or(0.0)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests;

//! Virtual Guides on the swing leg, Eqs. (3)-(5) of the seed paper.
//!
//! With `P(sigma)` the path point (rad) and `T(sigma)` its unit tangent:
//!
//! ```text
//! (3)  tau_sw(sigma, sigma_dot) = Kp (P - q) + Kd (T sigma_dot - q_dot)     (N m)
//! (4)  T^T tau_sw(sigma, sigma_dot_t) = 0
//! (5)  sigma_dot_t = T^T [Kp (q - P) + Kd q_dot] / (T^T Kd T)              (rad/s)
//! ```
//!
//! `Kp` (N m/rad) and `Kd` (N m s/rad) are diagonal and positive. Eq. (5) is
//! the unique `sigma_dot` solving Eq. (4): the patient's effort along the path
//! is read as the velocity that would cancel the guide's resistance along it.
//! [`VirtualGuide::target_velocity`] saturates it into
//! `[velocity_min, velocity_max]` (rad/s, `velocity_min > 0`, as Eq. (11)
//! needs a strictly positive velocity); [`VirtualGuide::raw_target_velocity`]
//! is Eq. (5) alone.
//!
//! Bad input is a typed error, never a number: non-finite arguments give
//! [`GuideError::NonFiniteInput`], invalid gains the `validate` error, a
//! (near-)zero tangent [`GuideError::DegenerateTangent`]. The caller (safety
//! layer) decides the fallback.

use core::fmt;

use crate::path::JOINTS;

/// Why a Virtual Guide computation was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GuideError {
    /// `kp[joint]` is not finite or not strictly positive.
    InvalidStiffness {
        /// Joint index (0..6).
        joint: usize,
    },
    /// `kd[joint]` is not finite or not strictly positive.
    InvalidDamping {
        /// Joint index (0..6).
        joint: usize,
    },
    /// Velocity bounds not finite, `velocity_min <= 0`, or `velocity_max < velocity_min`.
    InvalidVelocityBounds,
    /// An argument (point, tangent, sigma_dot, q, q_dot) holds NaN or infinity.
    NonFiniteInput,
    /// `T^T Kd T` is zero or not finite: the tangent is (near) zero.
    DegenerateTangent,
}

impl fmt::Display for GuideError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidStiffness { joint } => write!(f, "kp[{joint}] must be finite and > 0"),
            Self::InvalidDamping { joint } => write!(f, "kd[{joint}] must be finite and > 0"),
            Self::InvalidVelocityBounds => {
                write!(
                    f,
                    "velocity bounds must be finite with 0 < velocity_min <= velocity_max"
                )
            }
            Self::NonFiniteInput => write!(f, "virtual guide input is not finite"),
            Self::DegenerateTangent => write!(f, "path tangent is degenerate (T^T Kd T = 0)"),
        }
    }
}

/// Gains and path-velocity bounds of the Virtual Guide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualGuide {
    /// Diagonal of `Kp_sw` (N m/rad), each > 0.
    pub kp: [f64; JOINTS],
    /// Diagonal of `Kd_sw` (N m s/rad), each > 0.
    pub kd: [f64; JOINTS],
    /// Lower bound of the target path velocity (rad/s), > 0.
    pub velocity_min: f64,
    /// Upper bound of the target path velocity (rad/s), >= `velocity_min`.
    pub velocity_max: f64,
}

impl VirtualGuide {
    /// Checks gains (finite, > 0) and bounds (finite, `0 < min <= max`).
    pub fn validate(&self) -> Result<(), GuideError> {
        let ok = |g: f64| g.is_finite() && g > 0.0;
        if let Some(joint) = self.kp.iter().position(|g| !ok(*g)) {
            return Err(GuideError::InvalidStiffness { joint });
        }
        if let Some(joint) = self.kd.iter().position(|g| !ok(*g)) {
            return Err(GuideError::InvalidDamping { joint });
        }
        if !(ok(self.velocity_min)
            && self.velocity_max.is_finite()
            && self.velocity_max >= self.velocity_min)
        {
            return Err(GuideError::InvalidVelocityBounds);
        }
        Ok(())
    }

    /// Eq. (3): swing-leg joint torques (N m) holding the leg on the path at
    /// `point` (rad) with tangent `tangent`, moving at `sigma_dot` (rad/s),
    /// from joint angles `q` (rad) and velocities `q_dot` (rad/s).
    pub fn torque(
        &self,
        point: &[f64; JOINTS],
        tangent: &[f64; JOINTS],
        sigma_dot: f64,
        q: &[f64; JOINTS],
        q_dot: &[f64; JOINTS],
    ) -> Result<[f64; JOINTS], GuideError> {
        self.validate()?;
        check_finite(&[point, tangent, q, q_dot], &[sigma_dot])?;
        Ok(core::array::from_fn(|j| {
            at(&self.kp, j) * (at(point, j) - at(q, j))
                + at(&self.kd, j) * (at(tangent, j) * sigma_dot - at(q_dot, j))
        }))
    }

    /// Eq. (5) saturated into `[velocity_min, velocity_max]`: the target
    /// velocity (rad/s) expressed by the patient.
    pub fn target_velocity(
        &self,
        point: &[f64; JOINTS],
        tangent: &[f64; JOINTS],
        q: &[f64; JOINTS],
        q_dot: &[f64; JOINTS],
    ) -> Result<f64, GuideError> {
        let raw = self.raw_target_velocity(point, tangent, q, q_dot)?;
        Ok(raw.max(self.velocity_min).min(self.velocity_max))
    }

    /// Eq. (5) without saturation (rad/s): the `sigma_dot` solving Eq. (4).
    pub fn raw_target_velocity(
        &self,
        point: &[f64; JOINTS],
        tangent: &[f64; JOINTS],
        q: &[f64; JOINTS],
        q_dot: &[f64; JOINTS],
    ) -> Result<f64, GuideError> {
        self.validate()?;
        check_finite(&[point, tangent, q, q_dot], &[])?;
        let (mut num, mut den) = (0.0, 0.0);
        for j in 0..JOINTS {
            let (t, kp, kd) = (at(tangent, j), at(&self.kp, j), at(&self.kd, j));
            num += t * (kp * (at(q, j) - at(point, j)) + kd * at(q_dot, j));
            den += t * kd * t;
        }
        if !(den.is_finite() && den > f64::MIN_POSITIVE) {
            return Err(GuideError::DegenerateTangent);
        }
        let raw = num / den;
        if raw.is_finite() {
            Ok(raw)
        } else {
            Err(GuideError::NonFiniteInput)
        }
    }
}

fn check_finite(vectors: &[&[f64; JOINTS]], scalars: &[f64]) -> Result<(), GuideError> {
    let finite = vectors.iter().all(|v| v.iter().all(|a| a.is_finite()))
        && scalars.iter().all(|a| a.is_finite());
    if finite {
        Ok(())
    } else {
        Err(GuideError::NonFiniteInput)
    }
}

fn at(v: &[f64; JOINTS], j: usize) -> f64 {
    v.get(j).copied().unwrap_or(0.0)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests;

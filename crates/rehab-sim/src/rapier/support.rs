//! The simulated external support: a hoist that, once the executive asks
//! for it, takes the robot's weight at the pelvis, the way a therapist
//! engages the hoist of a rehabilitation room at the end of a session.
//!
//! After `engage_delay_s` from the request, the hoist grips the pelvis
//! where it is (`x0`, `R0`) and its wrench on the pelvis ramps in over
//! `ramp_s` (`s` from 0 to 1, smoothstep):
//!
//! `F = s (m g e_z + K (x0 - x) - C v)`, `T = s (K_r theta - C_r omega)`
//!
//! with `m` the whole robot's mass (N, m, m/s, kg), `theta` the rotation
//! vector from the pelvis to `R0` (rad) and `omega` the pelvis's angular
//! velocity (rad/s), all in the world frame. Once the ramp is over the
//! hoist carries the robot: [`Hoist::carries`], the plant's `SUPPORTED`.
//! Withdrawing the request releases it at once.
//!
//! | gain | value | effect |
//! |---|---|---|
//! | `K` | 20 000 N/m | 4 cm of sag for 80 kg without the weight term; with it, none |
//! | `C` | 2 500 N s/m | about critical for 80-100 kg |
//! | `K_r` | 500 N m/rad | holds the pelvis's attitude |
//! | `C_r` | 50 N m s/rad | small enough for the pelvis link's own inertia at 1 kHz |

use nalgebra::{Isometry3, Vector3};

/// Settings of the hoist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoistConfig {
    /// From the request to the grip (s): the therapist's time.
    pub engage_delay_s: f64,
    /// Ramp of the wrench from the grip (s).
    pub ramp_s: f64,
    /// Translational stiffness (N/m).
    pub stiffness_n_m: f64,
    /// Translational damping (N s/m).
    pub damping_n_s_m: f64,
    /// Rotational stiffness (N m/rad).
    pub rotational_stiffness_nm_rad: f64,
    /// Rotational damping (N m s/rad).
    pub rotational_damping_nm_s_rad: f64,
}

impl Default for HoistConfig {
    fn default() -> Self {
        Self {
            engage_delay_s: 1.0,
            ramp_s: 0.5,
            stiffness_n_m: 20_000.0,
            damping_n_s_m: 2_500.0,
            rotational_stiffness_nm_rad: 500.0,
            rotational_damping_nm_s_rad: 50.0,
        }
    }
}

/// Where the hoist is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum HoistPhase {
    /// Not requested.
    Idle,
    /// Requested at this plant time, not gripping yet.
    Requested { at_s: f64 },
    /// Gripping the pelvis at `anchor` since `from_s`.
    Gripping { from_s: f64, anchor: Isometry3<f64> },
}

/// The hoist and its request.
#[derive(Clone, Debug, PartialEq)]
pub struct Hoist {
    config: HoistConfig,
    mass_kg: f64,
    phase: HoistPhase,
}

impl Hoist {
    /// A hoist for a robot of `mass_kg`.
    pub fn new(config: HoistConfig, mass_kg: f64) -> Self {
        Self {
            config,
            mass_kg,
            phase: HoistPhase::Idle,
        }
    }

    /// The executive's request at plant time `now_s`: a new request starts
    /// the delay, a repeated one changes nothing, a withdrawal releases.
    pub fn request(&mut self, requested: bool, now_s: f64) {
        self.phase = match (requested, self.phase) {
            (false, _) => HoistPhase::Idle,
            (true, HoistPhase::Idle) => HoistPhase::Requested { at_s: now_s },
            (true, phase) => phase,
        };
    }

    /// Whether the hoist carries the robot (the ramp is over).
    pub fn carries(&self, now_s: f64) -> bool {
        matches!(self.phase, HoistPhase::Gripping { from_s, .. }
            if now_s - from_s >= self.config.ramp_s)
    }

    /// The wrench (N, N m, world) on the pelvis for the step from `now_s`,
    /// given its pose and twist (m/s, rad/s, world); grips when the delay is
    /// over.
    pub fn wrench(
        &mut self,
        now_s: f64,
        pelvis: &Isometry3<f64>,
        linear_velocity_m_s: &Vector3<f64>,
        angular_velocity_rad_s: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        if let HoistPhase::Requested { at_s } = self.phase {
            if now_s - at_s >= self.config.engage_delay_s {
                self.phase = HoistPhase::Gripping {
                    from_s: now_s,
                    anchor: *pelvis,
                };
            }
        }
        let HoistPhase::Gripping { from_s, anchor } = self.phase else {
            return (Vector3::zeros(), Vector3::zeros());
        };
        let c = &self.config;
        let r = if c.ramp_s > 0.0 {
            ((now_s - from_s) / c.ramp_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let s = r * r * (3.0 - 2.0 * r);
        let weight = Vector3::z() * self.mass_kg * super::GRAVITY_M_S2;
        let offset = anchor.translation.vector - pelvis.translation.vector;
        let force = s * (weight + c.stiffness_n_m * offset - c.damping_n_s_m * linear_velocity_m_s);
        let theta = (anchor.rotation * pelvis.rotation.inverse()).scaled_axis();
        let torque = s
            * (c.rotational_stiffness_nm_rad * theta
                - c.rotational_damping_nm_s_rad * angular_velocity_rad_s);
        (force, torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hoist_grips_after_its_delay_ramps_and_releases_on_withdrawal() {
        let mut h = Hoist::new(HoistConfig::default(), 80.0);
        let at = Isometry3::translation(0.0, 0.0, 1.0);
        let still = Vector3::zeros();
        assert_eq!(h.wrench(0.0, &at, &still, &still).0, Vector3::zeros());
        h.request(true, 1.0);
        // Before the delay: nothing.
        assert_eq!(h.wrench(1.5, &at, &still, &still).0, Vector3::zeros());
        // Gripped at 2.0, half way up the ramp at 2.25, carrying at 2.5.
        let _ = h.wrench(2.0, &at, &still, &still);
        assert!(!h.carries(2.0));
        let half = h.wrench(2.25, &at, &still, &still).0;
        assert!((half.z - 0.5 * 80.0 * crate::rapier::GRAVITY_M_S2).abs() < 1e-9);
        h.request(true, 2.3);
        assert!(h.carries(2.5));
        let full = h
            .wrench(2.5, &Isometry3::translation(0.0, 0.0, 0.99), &still, &still)
            .0;
        assert!((full.z - (80.0 * crate::rapier::GRAVITY_M_S2 + 200.0)).abs() < 1e-9);
        h.request(false, 2.6);
        assert!(!h.carries(2.7));
        assert_eq!(h.wrench(2.7, &at, &still, &still).0, Vector3::zeros());
    }
}

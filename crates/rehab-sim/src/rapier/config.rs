//! Settings of the full-body plant: time step, solver, contact softness
//! (natural frequency in Hz, damping ratio), joint armature (kg m^2),
//! friction, initial joint configuration (rad), sensor noise standard
//! deviations and delay (ticks). Defaults follow measurements of rapier on
//! this robot (dt 1 ms, 4 solver iterations, 60 Hz / damping ratio 10
//! ground contact, armature 0.08 kg m^2, friction 1.0).

use rehab_core::kinematics::JOINT_COUNT;
use rehab_hal::urdf_gen::{FOOT_BOX_HEIGHT_M, FOOT_CONTACT_HALF_WIDTH_M, FOOT_CONTACT_X_M};

use super::PlantError;

/// Standard gravity (m/s^2), along world `-z`.
pub const GRAVITY_M_S2: f64 = 9.81;

/// Softness of a contact constraint (rapier's `SpringCoefficients`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSoftness {
    /// Natural frequency of the contact spring (Hz).
    pub natural_frequency_hz: f64,
    /// Damping ratio (1 = critical).
    pub damping_ratio: f64,
}

/// Standard deviations of the white Gaussian noise added to the measured
/// state (all zero: no noise). Each measured quantity gets an independent
/// draw every tick.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorNoise {
    /// Joint encoders (rad).
    pub joint_position_rad: f64,
    /// Joint velocities (rad/s).
    pub joint_velocity_rad_s: f64,
    /// IMU gyroscope, per axis (rad/s).
    pub gyro_rad_s: f64,
    /// IMU accelerometer, per axis (m/s^2).
    pub accelerometer_m_s2: f64,
    /// Foot normal force (N).
    pub foot_force_n: f64,
    /// Measured CoP, per horizontal axis (m).
    pub cop_m: f64,
}

impl SensorNoise {
    /// Noise of the order of the device's sensors (white, per tick):
    /// encoders 1e-4 rad, joint rates 0.01 rad/s, gyroscope 0.005 rad/s,
    /// accelerometer 0.05 m/s^2, foot force 5 N, CoP 2 mm. The standing
    /// balance survives 50 N pushes with it (`tests/balance_standing.rs`);
    /// `rehab walk --noise-seed` walks with it.
    pub const DEVICE: SensorNoise = SensorNoise::of(&rehab_control::NoiseSettings::DEVICE);

    /// The noise of the settings tree's `plant.noise`.
    pub const fn of(n: &rehab_control::NoiseSettings) -> SensorNoise {
        SensorNoise {
            joint_position_rad: n.joint_position_rad,
            joint_velocity_rad_s: n.joint_velocity_rad_s,
            gyro_rad_s: n.gyro_rad_s,
            accelerometer_m_s2: n.accelerometer_m_s2,
            foot_force_n: n.foot_force_n,
            cop_m: n.cop_m,
        }
    }

    fn values(&self) -> [f64; 6] {
        [
            self.joint_position_rad,
            self.joint_velocity_rad_s,
            self.gyro_rad_s,
            self.accelerometer_m_s2,
            self.foot_force_n,
            self.cop_m,
        ]
    }

    /// True when every standard deviation is zero.
    pub fn is_zero(&self) -> bool {
        self.values().iter().all(|s| *s == 0.0)
    }
}

/// The foot collision box in the sole frame (m): its bottom face lies on
/// the sole plane (`z = 0`), it spans `x_min_m..x_max_m` and
/// `-half_width_m..half_width_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootBox {
    /// Heel edge (m, sole frame x).
    pub x_min_m: f64,
    /// Toe edge (m, sole frame x).
    pub x_max_m: f64,
    /// Half width (m, sole frame y).
    pub half_width_m: f64,
    /// Box height above the sole plane (m).
    pub height_m: f64,
}

impl FootBox {
    /// How far the point `(x, y)` (m, sole frame) lies inside the box's
    /// footprint: the distance to its nearest edge, negative outside (by
    /// the larger axis' excess). NaN for a NaN point.
    pub fn edge_margin_m(&self, x: f64, y: f64) -> f64 {
        (x - self.x_min_m)
            .min(self.x_max_m - x)
            .min(self.half_width_m - y.abs())
    }
}

impl Default for FootBox {
    /// The contact rectangle of the model: x -0.073..0.2275 m, y +-0.0358 m
    /// (0.30 m x 0.072 m), 0.04 m thick.
    fn default() -> Self {
        Self {
            x_min_m: FOOT_CONTACT_X_M.0,
            x_max_m: FOOT_CONTACT_X_M.1,
            half_width_m: FOOT_CONTACT_HALF_WIDTH_M,
            height_m: FOOT_BOX_HEIGHT_M,
        }
    }
}

/// Settings of [`super::FullBodyPlant`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// Time step (s), one control tick.
    pub dt_s: f64,
    /// Rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Softness of contacts with the (static) ground.
    pub ground_contact: ContactSoftness,
    /// Softness of contacts between dynamic bodies (unused while
    /// self-contacts are off, kept for completeness).
    pub dynamic_contact: ContactSoftness,
    /// Armature (rotor inertia reflected on the joint, kg m^2) added to
    /// every joint's diagonal of the mass matrix.
    pub joint_armature_kg_m2: f64,
    /// Viscous joint damping (N m s/rad) rapier applies implicitly; 0 leaves
    /// all damping to the controller.
    pub joint_damping_nms_rad: f64,
    /// Friction coefficient of the feet and of the ground.
    pub friction: f64,
    /// Foot collision box in the sole frame.
    pub foot: FootBox,
    /// Initial joint configuration (rad), in the model's joint order.
    pub initial_q_rad: [f64; JOINT_COUNT],
    /// Initial pelvis horizontal position (m, world x and y); the height is
    /// derived from forward kinematics so that the lowest foot-box corner
    /// touches the ground (`z = 0`).
    pub initial_pelvis_xy_m: [f64; 2],
    /// Initial pelvis pitch (rad, about world y, positive leans forward);
    /// no roll nor yaw. 0: level.
    pub initial_pelvis_pitch_rad: f64,
    /// Noise on the measured state.
    pub noise: SensorNoise,
    /// Seed of the noise generator.
    pub noise_seed: u64,
    /// The measured state returned by `state()` lags the true state by this
    /// many ticks.
    pub sensor_delay_ticks: usize,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            solver_iterations: 4,
            ground_contact: ContactSoftness {
                natural_frequency_hz: 60.0,
                damping_ratio: 10.0,
            },
            dynamic_contact: ContactSoftness {
                natural_frequency_hz: 30.0,
                damping_ratio: 10.0,
            },
            joint_armature_kg_m2: 0.08,
            joint_damping_nms_rad: 0.0,
            friction: 1.0,
            foot: FootBox::default(),
            initial_q_rad: [0.0; JOINT_COUNT],
            initial_pelvis_xy_m: [0.0, 0.0],
            initial_pelvis_pitch_rad: 0.0,
            noise: SensorNoise::default(),
            noise_seed: 0,
            sensor_delay_ticks: 0,
        }
    }
}

/// Longest accepted sensor delay (ticks): 1 s at 1 kHz.
pub const MAX_SENSOR_DELAY_TICKS: usize = 1000;
/// Most solver iterations accepted.
pub const MAX_SOLVER_ITERATIONS: usize = 64;

impl PlantConfig {
    /// Checks every number: positive dt and contact settings, 1..=64 solver
    /// iterations, non-negative armature, damping, friction and noise, a
    /// non-degenerate foot box, finite initial configuration, bounded delay.
    pub fn validate(&self) -> Result<(), PlantError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let bad = |field: &'static str| Err(PlantError::InvalidConfig { field });
        if !positive(self.dt_s) {
            return bad("dt_s");
        }
        if self.solver_iterations == 0 || self.solver_iterations > MAX_SOLVER_ITERATIONS {
            return bad("solver_iterations");
        }
        for (c, name) in [
            (&self.ground_contact, "ground_contact"),
            (&self.dynamic_contact, "dynamic_contact"),
        ] {
            if !positive(c.natural_frequency_hz) || !positive(c.damping_ratio) {
                return bad(name);
            }
        }
        if !non_negative(self.joint_armature_kg_m2) {
            return bad("joint_armature_kg_m2");
        }
        if !non_negative(self.joint_damping_nms_rad) {
            return bad("joint_damping_nms_rad");
        }
        if !non_negative(self.friction) {
            return bad("friction");
        }
        let f = &self.foot;
        let foot_ok = f.x_min_m.is_finite()
            && f.x_max_m.is_finite()
            && f.x_max_m > f.x_min_m
            && positive(f.half_width_m)
            && positive(f.height_m);
        if !foot_ok {
            return bad("foot");
        }
        if self.initial_q_rad.iter().any(|q| !q.is_finite()) {
            return bad("initial_q_rad");
        }
        if self.initial_pelvis_xy_m.iter().any(|x| !x.is_finite()) {
            return bad("initial_pelvis_xy_m");
        }
        if !(self.initial_pelvis_pitch_rad.is_finite() && self.initial_pelvis_pitch_rad.abs() < 1.0)
        {
            return bad("initial_pelvis_pitch_rad");
        }
        if !self.noise.values().iter().all(|s| non_negative(*s)) {
            return bad("noise");
        }
        if self.sensor_delay_ticks > MAX_SENSOR_DELAY_TICKS {
            return bad("sensor_delay_ticks");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_config_is_valid() {
        assert_eq!(PlantConfig::default().validate().ok(), Some(()));
    }

    #[test]
    fn bad_fields_are_named() {
        let mut c = PlantConfig {
            dt_s: 0.0,
            ..PlantConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(PlantError::InvalidConfig { field: "dt_s" })
        ));
        c.dt_s = 1e-3;
        c.solver_iterations = 0;
        assert!(matches!(
            c.validate(),
            Err(PlantError::InvalidConfig {
                field: "solver_iterations"
            })
        ));
        c.solver_iterations = 4;
        c.noise.cop_m = -1.0;
        assert!(matches!(
            c.validate(),
            Err(PlantError::InvalidConfig { field: "noise" })
        ));
        c.noise.cop_m = 0.0;
        c.initial_q_rad[3] = f64::NAN;
        assert!(matches!(
            c.validate(),
            Err(PlantError::InvalidConfig {
                field: "initial_q_rad"
            })
        ));
    }
}

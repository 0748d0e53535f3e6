//! The full-body plant of the exoskeleton with its patient on
//! rapier3d-f64: one reduced-coordinate multibody (floating pelvis,
//! 12 revolute joints) built from the kinematic model
//! (`T_child = T_parent * T_origin * Rot(axis, q)`), box feet on a flat
//! ground, joint torques (N m) in, joint encoders (rad, rad/s), pelvis IMU,
//! foot forces (N) and CoPs (m), CoM (m, m/s) out, at 1 kHz.
//!
//! Settings and their measurements: `config`. Units SI, world frame z up,
//! ground at z = 0.

mod build;
mod config;
mod contact;
mod convert;
mod error;
mod noise;
mod pd;
mod plant;
mod posture;
mod served;
mod state;
mod support;
mod walk;

pub use config::{
    ContactSoftness, FootBox, PlantConfig, SensorNoise, GRAVITY_M_S2, MAX_SENSOR_DELAY_TICKS,
    MAX_SOLVER_ITERATIONS,
};
pub use contact::{combined_cop, FootContact};
pub use error::PlantError;
pub use noise::Gaussian;
pub use pd::{joint_pd, DEVICE_EFFORT_NM, DEVICE_KD, DEVICE_KP};
pub use plant::FullBodyPlant;
pub use posture::{standing_posture, STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M};
pub use served::{device_server_config, stance_config, standing_plant, ScheduledPush, ServedPlant};
pub use state::{is_fallen, Imu, PlantState, FALL_PELVIS_HEIGHT_M, FALL_TILT_RAD};
pub use support::{Hoist, HoistConfig};
pub use walk::{
    command_torque, run_full_body_walk, run_full_body_walk_with, run_full_body_walk_with_gains,
    STAND_AFTER_S,
};

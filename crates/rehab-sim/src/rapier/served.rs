//! The full-body plant as a served plant ([`Actuated`]): its measured
//! state copied into the wire message, its steps driven by the plant
//! server of `rehab-hal`, pushes scheduled by plant step, and the hoist
//! ([`Hoist`]) that answers the executive's request for a support.

use rehab_hal::msg::JointState;
use rehab_hal::plant_side::Actuated;

use nalgebra::Vector3;

use super::support::{Hoist, HoistConfig};
use super::FullBodyPlant;

/// A push of the pelvis at a given plant step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduledPush {
    /// Step at which the push starts.
    pub at_step: u64,
    /// Force (N, world).
    pub force_n: [f64; 3],
    /// Duration (s).
    pub duration_s: f64,
}

/// [`FullBodyPlant`] behind the plant server.
pub struct ServedPlant {
    plant: FullBodyPlant,
    steps: u64,
    pushes: Vec<ScheduledPush>,
    hoist: Option<Hoist>,
}

impl ServedPlant {
    /// Serves `plant`, applying `pushes` when their step comes, with the
    /// default hoist.
    pub fn new(plant: FullBodyPlant, pushes: Vec<ScheduledPush>) -> Self {
        Self::with_support(plant, pushes, Some(HoistConfig::default()))
    }

    /// [`ServedPlant::new`] with the hoist `support` (`None`: a plant with
    /// no support, which never reports one).
    pub fn with_support(
        plant: FullBodyPlant,
        pushes: Vec<ScheduledPush>,
        support: Option<HoistConfig>,
    ) -> Self {
        let mass_kg = plant.total_mass_kg();
        Self {
            plant,
            steps: 0,
            pushes,
            hoist: support.map(|c| Hoist::new(c, mass_kg)),
        }
    }

    /// The plant.
    pub fn plant(&self) -> &FullBodyPlant {
        &self.plant
    }
}

impl Actuated for ServedPlant {
    fn measure(&self, out: &mut JointState) {
        let s = self.plant.state();
        out.plant_time_s = s.time_s;
        out.position_rad = s.joint_positions_rad;
        out.velocity_rad_s = s.joint_velocities_rad_s;
        out.torque_nm = s.applied_torques_nm;
        out.imu_quaternion_wxyz = s.pelvis_quaternion_wxyz;
        out.imu_gyro_rad_s = s.imu.gyro_rad_s;
        out.imu_accelerometer_m_s2 = s.imu.accelerometer_m_s2;
        for (k, foot) in s.feet.iter().enumerate() {
            out.foot_force_n[k] = foot.normal_force_n.max(0.0);
            out.foot_cop_m[k] = if foot.in_contact {
                [foot.cop_world_m[0], foot.cop_world_m[1]]
            } else {
                [f64::NAN; 2]
            };
        }
    }

    fn step(&mut self, torque_nm: &[f64; 12]) {
        for p in &self.pushes {
            if p.at_step == self.steps {
                // Inputs were checked when the schedule was built.
                let _ = self.plant.apply_push(p.force_n, p.duration_s);
            }
        }
        if let Some(hoist) = &mut self.hoist {
            let truth = self.plant.true_state();
            let (force, torque) = hoist.wrench(
                truth.time_s,
                &truth.pelvis_pose(),
                &Vector3::from(truth.pelvis_linear_velocity_m_s),
                &Vector3::from(truth.pelvis_angular_velocity_rad_s),
            );
            if force != Vector3::zeros() || torque != Vector3::zeros() {
                // Finite by construction from a finite state; a refusal
                // leaves the step without the hoist.
                let _ = self.plant.apply_pelvis_wrench(force, torque);
            }
        }
        self.plant.step(torque_nm);
        self.steps += 1;
    }

    fn fallen(&self) -> bool {
        self.plant.true_state().fallen
    }

    fn request_support(&mut self, requested: bool) {
        let now = self.plant.true_state().time_s;
        if let Some(h) = &mut self.hoist {
            h.request(requested, now);
        }
    }

    fn supported(&self) -> bool {
        let now = self.plant.true_state().time_s;
        self.hoist.as_ref().is_some_and(|h| h.carries(now))
    }
}

/// The plant server's settings for this robot: the model's ranges and
/// efforts, the device's gains for `Hold` and as the damping fallback.
pub fn device_server_config(
    model: &rehab_core::kinematics::Model,
    clock: rehab_hal::clock::Clock,
    command_deadline: std::time::Duration,
    max_steps: Option<u64>,
) -> rehab_hal::plant_side::ServerConfig {
    use rehab_hal::device::{DEVICE_KD, DEVICE_KP};
    rehab_hal::plant_side::ServerConfig {
        clock,
        command_deadline,
        limits: rehab_hal::exec::device_limits(model),
        damping_kd: DEVICE_KD,
        hold_kp: DEVICE_KP,
        hold_kd: DEVICE_KD,
        max_steps,
    }
}

/// The full-body plant standing in the default standing posture.
pub fn standing_plant(
    model: &rehab_core::kinematics::Model,
) -> Result<FullBodyPlant, super::PlantError> {
    use rehab_core::kinematics::{STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M};
    let q = super::standing_posture(model, STANDING_PELVIS_LOWERING_M, STANDING_PELVIS_FORWARD_M)?;
    let config = super::PlantConfig {
        initial_q_rad: q,
        ..super::PlantConfig::default()
    };
    FullBodyPlant::new(model, &config)
}

/// The plant's settings standing in a walk's staggered stance (joints,
/// pelvis position and pitch of [`rehab_hal::gait_gen::StaggeredStance`]).
pub fn stance_config(stance: &rehab_hal::gait_gen::StaggeredStance) -> super::PlantConfig {
    super::PlantConfig {
        initial_q_rad: stance.q_rad,
        initial_pelvis_xy_m: stance.pelvis_xy_m,
        initial_pelvis_pitch_rad: stance.pelvis_pitch_rad,
        ..super::PlantConfig::default()
    }
}

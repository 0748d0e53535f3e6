//! The full-body plant: rapier's reduced-coordinate multibody dynamics
//! `M(q) nu' + h(q, nu) = S^T tau + sum_c J_c^T f_c` stepped at `dt`, with
//! the 12 joint torques `tau` (N m) applied as torque pairs (`+tau a` on
//! the child, `-tau a` on the parent, `a` the world-frame joint axis),
//! clamped to the model's efforts, and an optional push (N) on the pelvis.

use std::collections::VecDeque;

use nalgebra::{Isometry3, Point3, SVector, Translation3, UnitQuaternion, Vector3};
use rehab_core::kinematics::{Model, Side, BODY_COUNT, DOF, JOINT_COUNT};

use super::build::{build, foot_box_centre, foot_box_corners, Built};
use super::contact::{measure_foot, FootContact};
use super::convert::{iso_from_pose, vec_to_glam};
use super::noise::Gaussian;
use super::state::{is_fallen, Imu, PlantState};
use super::{PlantConfig, PlantError, GRAVITY_M_S2};

/// The exoskeleton + patient on a flat ground, in rapier3d-f64.
pub struct FullBodyPlant {
    model: Model,
    config: PlantConfig,
    built: Built,
    efforts_nm: [f64; JOINT_COUNT],
    time_s: f64,
    tick: u64,
    push_force_n: Vector3<f64>,
    push_ticks_left: u64,
    pelvis_wrench: Option<(Vector3<f64>, Vector3<f64>)>,
    truth: PlantState,
    measured: VecDeque<PlantState>,
    rng: Gaussian,
}

impl FullBodyPlant {
    /// Builds the plant from the model, at rest in `config.initial_q_rad`
    /// with the lowest foot-box corner on the ground.
    pub fn new(model: &Model, config: &PlantConfig) -> Result<Self, PlantError> {
        let built = build(model, config)?;
        let mut efforts_nm = [0.0; JOINT_COUNT];
        for (e, j) in efforts_nm.iter_mut().zip(model.joints().iter()) {
            *e = j.effort_nm;
        }
        let mut plant = Self {
            model: model.clone(),
            config: config.clone(),
            built,
            efforts_nm,
            time_s: 0.0,
            tick: 0,
            push_force_n: Vector3::zeros(),
            push_ticks_left: 0,
            pelvis_wrench: None,
            truth: placeholder_state(),
            measured: VecDeque::with_capacity(config.sensor_delay_ticks + 1),
            rng: Gaussian::new(config.noise_seed),
        };
        let truth = plant
            .measure([0.0; JOINT_COUNT], &Vector3::zeros())
            .ok_or(PlantError::MissingMultibody)?;
        plant.truth = truth;
        let first = plant.add_noise(&plant.truth.clone());
        plant.measured.push_back(first);
        Ok(plant)
    }

    /// One step of `dt`: clamps the torques to the efforts (a non-finite
    /// torque gives 0 N m), resets every link's user forces and torques,
    /// applies the torque pairs and the push, steps rapier, measures.
    pub fn step(&mut self, torques_nm: &[f64; JOINT_COUNT]) {
        let mut applied = [0.0; JOINT_COUNT];
        for ((a, t), e) in applied
            .iter_mut()
            .zip(torques_nm.iter())
            .zip(self.efforts_nm.iter())
        {
            *a = if t.is_finite() { t.clamp(-e, *e) } else { 0.0 };
        }
        let axes = self.world_axes();
        let world = &mut self.built.world;
        for h in self.built.bodies.iter() {
            if let Some(rb) = world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for (j, (axis, tau)) in axes.iter().zip(applied.iter()).enumerate() {
            let torque = vec_to_glam(&(axis * *tau));
            let child = self.built.bodies[j + 1];
            let parent = self.built.bodies[rehab_core::kinematics::parent_body(j)];
            if let Some(rb) = world.bodies.get_mut(child) {
                rb.add_torque(torque, false);
            }
            if let Some(rb) = world.bodies.get_mut(parent) {
                rb.add_torque(-torque, false);
            }
        }
        if self.push_ticks_left > 0 {
            if let Some(rb) = world.bodies.get_mut(self.built.bodies[0]) {
                rb.add_force(vec_to_glam(&self.push_force_n), false);
            }
            self.push_ticks_left -= 1;
        }
        if let Some((force, torque)) = self.pelvis_wrench.take() {
            if let Some(rb) = world.bodies.get_mut(self.built.bodies[0]) {
                rb.add_force(vec_to_glam(&force), false);
                rb.add_torque(vec_to_glam(&torque), false);
            }
        }
        world.step();
        self.tick += 1;
        self.time_s = self.tick as f64 * self.config.dt_s;
        let previous = Vector3::from(self.truth.pelvis_linear_velocity_m_s);
        if let Some(truth) = self.measure(applied, &previous) {
            self.truth = truth;
        }
        let noisy = self.add_noise(&self.truth.clone());
        self.measured.push_back(noisy);
        while self.measured.len() > self.config.sensor_delay_ticks + 1 {
            self.measured.pop_front();
        }
    }

    /// The measured state: the true state with the configured noise,
    /// `sensor_delay_ticks` old (the oldest available at start-up). Pelvis
    /// pose and twist and the CoM are noiseless.
    pub fn state(&self) -> PlantState {
        self.measured
            .front()
            .cloned()
            .unwrap_or_else(|| self.truth.clone())
    }

    /// The exact current state (no noise, no delay).
    pub fn true_state(&self) -> &PlantState {
        &self.truth
    }

    /// Pushes the pelvis (at its CoM) with a constant world-frame force (N)
    /// during the next `round(duration_s / dt)` steps, replacing any push
    /// under way. Refuses non-finite values or a negative duration.
    pub fn apply_push(
        &mut self,
        force_world_n: [f64; 3],
        duration_s: f64,
    ) -> Result<(), PlantError> {
        if force_world_n.iter().any(|f| !f.is_finite()) {
            return Err(PlantError::InvalidInput { what: "push force" });
        }
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(PlantError::InvalidInput {
                what: "push duration",
            });
        }
        self.push_force_n = Vector3::from(force_world_n);
        self.push_ticks_left = (duration_s / self.config.dt_s).round() as u64;
        Ok(())
    }

    /// A wrench on the pelvis (N and N m, world) for the next step only,
    /// added to any push: an external support's. Non-finite values are
    /// refused.
    pub fn apply_pelvis_wrench(
        &mut self,
        force_world_n: Vector3<f64>,
        torque_world_nm: Vector3<f64>,
    ) -> Result<(), PlantError> {
        if !(force_world_n.iter().chain(torque_world_nm.iter())).all(|v| v.is_finite()) {
            return Err(PlantError::InvalidInput {
                what: "pelvis wrench",
            });
        }
        self.pelvis_wrench = Some((force_world_n, torque_world_nm));
        Ok(())
    }

    /// The model the plant was built from.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The plant's settings.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Torque limits (N m) the plant clamps to, from the model.
    pub fn effort_limits_nm(&self) -> &[f64; JOINT_COUNT] {
        &self.efforts_nm
    }

    /// Number of rigid bodies in the rapier world.
    pub fn rigid_body_count(&self) -> usize {
        self.built.world.bodies.len()
    }

    /// Sum of the rapier bodies' masses (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.built
            .world
            .bodies
            .iter()
            .map(|(_, rb)| rb.mass())
            .sum()
    }

    /// World poses of the 13 model body frames, read from rapier.
    pub fn body_poses(&self) -> [Isometry3<f64>; BODY_COUNT] {
        let mut out = [Isometry3::identity(); BODY_COUNT];
        let Some(mb) = self
            .built
            .world
            .multibody_joints
            .get_multibody(self.built.multibody)
        else {
            return out;
        };
        for (b, pose) in out.iter_mut().enumerate() {
            if let Some(link) = mb.link(self.built.link_ids[b]) {
                *pose = iso_from_pose(link.local_to_world());
            }
        }
        out[0] *= self.pelvis_com_shift().inverse();
        out
    }

    /// World poses of the left and the right sole frames, read from rapier.
    pub fn sole_poses(&self) -> [Isometry3<f64>; 2] {
        let poses = self.body_poses();
        [Side::Left, Side::Right]
            .map(|side| poses[side.foot_body()] * self.model.sole_in_foot(side))
    }

    /// Depth of the lowest foot-box corner below the ground (m, positive
    /// when penetrating), left and right.
    pub fn foot_penetration_m(&self) -> [f64; 2] {
        let soles = self.sole_poses();
        let mut out = [0.0; 2];
        for (sole, depth) in soles.iter().zip(out.iter_mut()) {
            let lowest = foot_box_corners(&self.config.foot)
                .iter()
                .map(|c| sole.transform_point(&Point3::from(*c)).z)
                .fold(f64::INFINITY, f64::min);
            *depth = -lowest;
        }
        out
    }

    fn pelvis_com_shift(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.built.pelvis_com_m),
            UnitQuaternion::identity(),
        )
    }

    /// World-frame joint axes from rapier's current link poses.
    fn world_axes(&self) -> [Vector3<f64>; JOINT_COUNT] {
        let poses = self.body_poses();
        let mut axes = [Vector3::zeros(); JOINT_COUNT];
        for (j, (a, joint)) in axes.iter_mut().zip(self.model.joints().iter()).enumerate() {
            *a = poses[j + 1].rotation * joint.axis;
        }
        axes
    }

    /// The true state from rapier's current multibody state.
    fn measure(
        &self,
        applied: [f64; JOINT_COUNT],
        previous_pelvis_velocity: &Vector3<f64>,
    ) -> Option<PlantState> {
        let world = &self.built.world;
        let mb = world.multibody_joints.get_multibody(self.built.multibody)?;
        let root = mb.link(self.built.link_ids[0])?;
        let pelvis_com_pose = iso_from_pose(root.local_to_world());
        let pelvis = pelvis_com_pose * self.pelvis_com_shift().inverse();
        let mut q = [0.0; JOINT_COUNT];
        let mut qd = [0.0; JOINT_COUNT];
        for j in 0..JOINT_COUNT {
            let link = mb.link(self.built.link_ids[j + 1])?;
            q[j] = link.joint().coords()[3];
            qd[j] = *mb.joint_velocity(link).get(0)?;
        }
        let twist = mb.body_jacobian(self.built.link_ids[0]) * mb.generalized_velocity();
        let v_com = Vector3::new(twist[0], twist[1], twist[2]);
        let omega = Vector3::new(twist[3], twist[4], twist[5]);
        let origin = pelvis.translation.vector;
        let v_origin = v_com + omega.cross(&(origin - pelvis_com_pose.translation.vector));

        let kin = self.model.forward(&pelvis, &q).ok()?;
        let com = kin.com();
        let mut nu = SVector::<f64, DOF>::zeros();
        nu.fixed_rows_mut::<3>(0).copy_from(&v_origin);
        nu.fixed_rows_mut::<3>(3).copy_from(&omega);
        for (j, v) in qd.iter().enumerate() {
            nu[6 + j] = *v;
        }
        let com_velocity = self.model.com_jacobian(&kin) * nu;

        let dt = self.config.dt_s;
        let acceleration = if self.tick == 0 {
            Vector3::zeros()
        } else {
            (v_origin - previous_pelvis_velocity) / dt
        };
        let gravity = Vector3::new(0.0, 0.0, -GRAVITY_M_S2);
        let inverse = pelvis.rotation.inverse();
        let gyro = inverse * omega;
        let specific_force = inverse * (acceleration - gravity);

        let centre = foot_box_centre(&self.config.foot);
        let mut feet = [placeholder_foot(); 2];
        for (side, foot) in [Side::Left, Side::Right].into_iter().zip(feet.iter_mut()) {
            let bottom = kin
                .foot_pose(side)
                .transform_point(&Point3::new(centre.x, 0.0, 0.0));
            *foot = measure_foot(
                world,
                self.built.feet[side.index()],
                self.built.ground,
                dt,
                [bottom.x, bottom.y, bottom.z],
            );
        }
        let r = pelvis.rotation;
        Some(PlantState {
            time_s: self.time_s,
            tick: self.tick,
            joint_positions_rad: q,
            joint_velocities_rad_s: qd,
            applied_torques_nm: applied,
            pelvis_position_m: origin.into(),
            pelvis_quaternion_wxyz: [r.w, r.i, r.j, r.k],
            pelvis_linear_velocity_m_s: v_origin.into(),
            pelvis_angular_velocity_rad_s: omega.into(),
            imu: Imu {
                gyro_rad_s: gyro.into(),
                accelerometer_m_s2: specific_force.into(),
                linear_acceleration_world_m_s2: acceleration.into(),
            },
            feet,
            com_position_m: com.into(),
            com_velocity_m_s: com_velocity.into(),
            fallen: is_fallen(&pelvis),
        })
    }

    /// The measured copy of `truth`: encoder, IMU and force-sensor noise.
    fn add_noise(&mut self, truth: &PlantState) -> PlantState {
        let n = self.config.noise;
        let mut s = truth.clone();
        if n.is_zero() {
            return s;
        }
        let g = &mut self.rng;
        for q in s.joint_positions_rad.iter_mut() {
            *q = g.perturb(*q, n.joint_position_rad);
        }
        for v in s.joint_velocities_rad_s.iter_mut() {
            *v = g.perturb(*v, n.joint_velocity_rad_s);
        }
        for w in s.imu.gyro_rad_s.iter_mut() {
            *w = g.perturb(*w, n.gyro_rad_s);
        }
        for a in s.imu.accelerometer_m_s2.iter_mut() {
            *a = g.perturb(*a, n.accelerometer_m_s2);
        }
        for a in s.imu.linear_acceleration_world_m_s2.iter_mut() {
            *a = g.perturb(*a, n.accelerometer_m_s2);
        }
        for foot in s.feet.iter_mut() {
            if foot.in_contact {
                foot.normal_force_n = g.perturb(foot.normal_force_n, n.foot_force_n).max(0.0);
                for c in foot.cop_world_m.iter_mut().take(2) {
                    *c = g.perturb(*c, n.cop_m);
                }
            }
        }
        s
    }
}

fn placeholder_foot() -> FootContact {
    FootContact {
        in_contact: false,
        normal_force_n: 0.0,
        cop_world_m: [0.0; 3],
        contact_points: 0,
    }
}

fn placeholder_state() -> PlantState {
    PlantState {
        time_s: 0.0,
        tick: 0,
        joint_positions_rad: [0.0; JOINT_COUNT],
        joint_velocities_rad_s: [0.0; JOINT_COUNT],
        applied_torques_nm: [0.0; JOINT_COUNT],
        pelvis_position_m: [0.0; 3],
        pelvis_quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
        pelvis_linear_velocity_m_s: [0.0; 3],
        pelvis_angular_velocity_rad_s: [0.0; 3],
        imu: Imu {
            gyro_rad_s: [0.0; 3],
            accelerometer_m_s2: [0.0; 3],
            linear_acceleration_world_m_s2: [0.0; 3],
        },
        feet: [placeholder_foot(); 2],
        com_position_m: [0.0; 3],
        com_velocity_m_s: [0.0; 3],
        fallen: false,
    }
}

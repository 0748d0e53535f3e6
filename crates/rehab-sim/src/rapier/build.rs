//! Builds the rapier world from the one kinematic model: a multibody with
//! the floating pelvis as root and 12 revolute joints
//! (`T_child = T_parent * T_origin * Rot(axis, q)`, the model's forward
//! kinematics), body masses, CoMs and inertias (kg, m, kg m^2) from the
//! model, box feet on the sole frames, a flat ground (half-space `z <= 0`).
//!
//! The pelvis rigid body's frame is the model's pelvis frame shifted to the
//! pelvis CoM (same axes): rapier integrates a free root's translation with
//! its CoM velocity, so a root frame away from its CoM would drift. Every
//! other body keeps the model's body frame (the joint frame).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::na::Unit;
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, GenericJointBuilder, JointAxesMask, JointAxis, MassProperties,
    MultibodyIndex, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, SpringCoefficients,
};
use rehab_core::kinematics::{parent_body, Model, Side, BODY_COUNT, JOINT_COUNT};

use super::config::{ContactSoftness, FootBox, PlantConfig, GRAVITY_M_S2};
use super::convert::{iso_to_pose, mat_to_glam, vec_to_glam};
use super::PlantError;

/// The rapier world and the handles that tie it to the model.
pub(crate) struct Built {
    pub world: PhysicsWorld,
    /// Rigid body of model body `b`.
    pub bodies: [RigidBodyHandle; BODY_COUNT],
    /// Multibody link id of model body `b`.
    pub link_ids: [usize; BODY_COUNT],
    /// Foot colliders (left, right).
    pub feet: [ColliderHandle; 2],
    /// The ground half-space.
    pub ground: ColliderHandle,
    /// The robot's multibody.
    pub multibody: MultibodyIndex,
    /// Pelvis CoM in the model's pelvis frame (m): the rapier pelvis frame
    /// is the model's translated by it.
    pub pelvis_com_m: Vector3<f64>,
}

/// Rotation taking the x axis onto `axis` (unit): rapier's revolute joint
/// turns about the joint frames' x axis.
fn x_to_axis(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // `axis` is (anti)parallel to x: identity or a half turn about z.
        if axis.x >= 0.0 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), core::f64::consts::PI)
        }
    })
}

/// Centre of the foot box in the sole frame (m).
pub(crate) fn foot_box_centre(foot: &FootBox) -> Vector3<f64> {
    Vector3::new(
        0.5 * (foot.x_min_m + foot.x_max_m),
        0.0,
        0.5 * foot.height_m,
    )
}

/// The 8 corners of the foot box in the sole frame (m).
pub(crate) fn foot_box_corners(foot: &FootBox) -> [Vector3<f64>; 8] {
    let mut out = [Vector3::zeros(); 8];
    for (k, c) in out.iter_mut().enumerate() {
        let x = if k & 1 == 0 {
            foot.x_min_m
        } else {
            foot.x_max_m
        };
        let y = if k & 2 == 0 {
            -foot.half_width_m
        } else {
            foot.half_width_m
        };
        let z = if k & 4 == 0 { 0.0 } else { foot.height_m };
        *c = Vector3::new(x, y, z);
    }
    out
}

fn softness(c: &ContactSoftness) -> SpringCoefficients<f64> {
    SpringCoefficients::new(c.natural_frequency_hz, c.damping_ratio)
}

/// Initial pelvis pose: level, at the configured xy, as high as makes the
/// lowest foot-box corner touch `z = 0`.
pub(crate) fn initial_pelvis(
    model: &Model,
    config: &PlantConfig,
) -> Result<Isometry3<f64>, PlantError> {
    let [x, y] = config.initial_pelvis_xy_m;
    let pitch =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), config.initial_pelvis_pitch_rad);
    let at_zero = Isometry3::from_parts(Translation3::new(x, y, 0.0), pitch);
    let kin = model.forward(&at_zero, &config.initial_q_rad)?;
    let mut lowest = f64::INFINITY;
    for side in [Side::Left, Side::Right] {
        let sole = kin.foot_pose(side);
        for c in foot_box_corners(&config.foot) {
            lowest = lowest.min(sole.transform_point(&Point3::from(c)).z);
        }
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, -lowest),
        pitch,
    ))
}

/// Builds the world (see the module docs), placed in the initial
/// configuration with zero velocity, mass properties in effect.
pub(crate) fn build(model: &Model, config: &PlantConfig) -> Result<Built, PlantError> {
    config.validate()?;
    for (j, (joint, q)) in model
        .joints()
        .iter()
        .zip(config.initial_q_rad.iter())
        .enumerate()
    {
        if *q < joint.lower_rad || *q > joint.upper_rad {
            return Err(PlantError::InitialOutOfLimits { joint: j });
        }
    }
    let pelvis = initial_pelvis(model, config)?;
    let kin = model.forward(&pelvis, &config.initial_q_rad)?;
    let pelvis_com_m = model.bodies()[0].com_m;
    let to_pelvis_com =
        Isometry3::from_parts(Translation3::from(pelvis_com_m), UnitQuaternion::identity());

    let mut world = PhysicsWorld::new();
    world.gravity = vec_to_glam(&Vector3::new(0.0, 0.0, -GRAVITY_M_S2));
    let params = &mut world.integration_parameters;
    params.dt = config.dt_s;
    params.num_solver_iterations = config.solver_iterations;
    params.static_contact_softness = softness(&config.ground_contact);
    params.contact_softness = softness(&config.dynamic_contact);

    // Bodies.
    let mut bodies = [RigidBodyHandle::invalid(); BODY_COUNT];
    for (b, (handle, inertia)) in bodies.iter_mut().zip(model.bodies().iter()).enumerate() {
        let (pose, com) = if b == 0 {
            (kin.bodies()[0] * to_pelvis_com, Vector3::zeros())
        } else {
            (kin.bodies()[b], inertia.com_m)
        };
        let mprops = MassProperties::with_inertia_matrix(
            vec_to_glam(&com),
            inertia.mass_kg,
            mat_to_glam(&inertia.inertia_kg_m2),
        );
        let rb = RigidBodyBuilder::dynamic()
            .pose(iso_to_pose(&pose))
            .additional_mass_properties(mprops)
            .linear_damping(0.0)
            .angular_damping(0.0)
            .can_sleep(false)
            .build();
        *handle = world.bodies.insert(rb);
    }

    // Joints, in the model's order: joint j moves body j + 1.
    for (j, joint) in model.joints().iter().enumerate() {
        let parent = parent_body(j);
        let align = Isometry3::from_parts(Translation3::identity(), x_to_axis(&joint.axis));
        let in_parent = if parent == 0 {
            to_pelvis_com.inverse() * joint.origin
        } else {
            joint.origin
        };
        let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(iso_to_pose(&(in_parent * align)))
            .local_frame2(iso_to_pose(&align))
            .limits(JointAxis::AngX, [joint.lower_rad, joint.upper_rad])
            .contacts_enabled(false)
            .build();
        world
            .multibody_joints
            .insert(bodies[parent], bodies[j + 1], data, true)
            .ok_or(PlantError::JointRejected { joint: j })?;
    }

    // Colliders: the feet (massless boxes on the sole frames) and the ground.
    let foot = &config.foot;
    let half = Vector3::new(
        0.5 * (foot.x_max_m - foot.x_min_m),
        foot.half_width_m,
        0.5 * foot.height_m,
    );
    let mut feet = [ColliderHandle::invalid(); 2];
    for (side, handle) in [Side::Left, Side::Right].into_iter().zip(feet.iter_mut()) {
        let centre = Isometry3::from_parts(
            Translation3::from(foot_box_centre(foot)),
            UnitQuaternion::identity(),
        );
        let in_foot = model.sole_in_foot(side) * centre;
        let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
            .position(iso_to_pose(&in_foot))
            .density(0.0)
            .friction(config.friction)
            .build();
        *handle = world.colliders.insert_with_parent(
            collider,
            bodies[side.foot_body()],
            &mut world.bodies,
        );
    }
    let up = Unit::new_unchecked(vec_to_glam(&Vector3::z()));
    let ground = world.colliders.insert(
        ColliderBuilder::halfspace(up)
            .friction(config.friction)
            .build(),
    );

    // The multibody: self-contacts off, armature, damping, initial angles.
    let multibody = world
        .multibody_joints
        .rigid_body_link(bodies[0])
        .map(|l| l.multibody)
        .ok_or(PlantError::MissingMultibody)?;
    let mut link_ids = [0usize; BODY_COUNT];
    for (id, h) in link_ids.iter_mut().zip(bodies.iter()) {
        let link = world
            .multibody_joints
            .rigid_body_link(*h)
            .ok_or(PlantError::MissingMultibody)?;
        if link.multibody != multibody {
            return Err(PlantError::MissingMultibody);
        }
        *id = link.id;
    }
    let mb = world
        .multibody_joints
        .get_multibody_mut(multibody)
        .ok_or(PlantError::MissingMultibody)?;
    mb.set_self_contacts_enabled(false);
    let ndofs = mb.ndofs();
    if ndofs != 6 + JOINT_COUNT {
        return Err(PlantError::MissingMultibody);
    }
    let mut dofs = [0usize; JOINT_COUNT];
    for (j, dof) in dofs.iter_mut().enumerate() {
        *dof = mb
            .link(link_ids[j + 1])
            .ok_or(PlantError::MissingMultibody)?
            .assembly_id();
    }
    mb.damping_mut().fill(0.0);
    mb.armature_mut().fill(0.0);
    let mut displacement = vec![0.0; ndofs];
    for (j, dof) in dofs.iter().enumerate() {
        mb.damping_mut()[*dof] = config.joint_damping_nms_rad;
        mb.armature_mut()[*dof] = config.joint_armature_kg_m2;
        displacement[*dof] = config.initial_q_rad[j];
    }
    mb.forward_kinematics(&world.bodies, true);
    mb.apply_displacements(&displacement);
    mb.forward_kinematics(&world.bodies, false);
    mb.update_rigid_bodies(&mut world.bodies, true);

    // Mass properties take effect inside a step: one with dt = 0.
    world.integration_parameters.dt = 0.0;
    world.step();
    world.integration_parameters.dt = config.dt_s;

    Ok(Built {
        world,
        bodies,
        link_ids,
        feet,
        ground,
        multibody,
        pelvis_com_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn x_to_axis_maps_x_onto_the_axis() {
        for axis in [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(0.787842447, 0.0, 0.615876837).normalize(),
        ] {
            let r = x_to_axis(&axis);
            assert!((r * Vector3::x() - axis).norm() < 1e-12, "{axis:?}");
        }
    }

    #[test]
    fn corners_span_the_box() {
        let foot = FootBox::default();
        let c = foot_box_corners(&foot);
        let xs: Vec<f64> = c.iter().map(|v| v.x).collect();
        assert!(xs.contains(&foot.x_min_m) && xs.contains(&foot.x_max_m));
        let sum: Vector3<f64> = c.iter().sum();
        assert!((sum / 8.0 - foot_box_centre(&foot)).norm() < 1e-15);
    }
}

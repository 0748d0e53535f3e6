//! Compiled only under `#[cfg(test)]` (see `mod fixture;` in mod.rs).
//! Test fixture: the exoskeleton's kinematics (its published joint table)
//! with simple mass properties, mirrored left to right.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::{BodyInertia, JointModel, Model, JOINT_COUNT, LEG_JOINTS};

const DEG: f64 = core::f64::consts::PI / 180.0;

/// Joint origin, rotation (yaw, rad), axis, limits (deg), effort, velocity of
/// the left leg, from the note.
#[allow(clippy::approx_constant, clippy::type_complexity)]
fn left_leg() -> [(Vector3<f64>, f64, Vector3<f64>, f64, f64, f64, f64); LEG_JOINTS] {
    let incline = Vector3::new(0.788, 0.0, 0.616).normalize();
    [
        (
            Vector3::new(0.0, 0.089, 0.0),
            0.0,
            Vector3::x(),
            -10.0,
            17.0,
            350.0,
            2.62,
        ),
        (
            Vector3::new(-0.135, 0.169, 0.0),
            0.0,
            Vector3::z(),
            -10.0,
            20.0,
            180.0,
            4.19,
        ),
        (
            Vector3::new(0.135, 0.0, 0.0),
            0.0,
            Vector3::y(),
            -115.0,
            5.0,
            219.0,
            4.19,
        ),
        (
            Vector3::new(0.0, 0.0028, -0.443),
            0.0,
            Vector3::y(),
            0.0,
            110.0,
            219.0,
            4.19,
        ),
        (
            Vector3::new(0.0, -0.169, -0.418),
            8.0 * DEG,
            Vector3::y(),
            -16.0,
            9.0,
            184.0,
            3.14,
        ),
        (Vector3::zeros(), 0.0, incline, -18.0, 18.0, 82.0, 5.24),
    ]
}

/// Masses (kg) and CoMs (m, body frame) of the left leg's bodies.
const LEFT_BODIES: [(f64, [f64; 3]); LEG_JOINTS] = [
    (4.58, [-0.07, 0.08, 0.0]),
    (3.58, [0.07, 0.0, -0.03]),
    (16.35, [-0.02, -0.1, -0.2]),
    (13.07, [-0.02, -0.1, -0.2]),
    (1.68, [0.0, 0.0, 0.0]),
    (3.28, [0.06, 0.0, -0.1]),
];

fn body(mass: f64, com: [f64; 3]) -> BodyInertia {
    BodyInertia {
        mass_kg: mass,
        com_m: Vector3::from(com),
        inertia_kg_m2: Matrix3::from_diagonal(&Vector3::new(0.05, 0.06, 0.02)) * mass,
    }
}

/// The fixture model (about 150 kg).
pub fn model() -> Model {
    let mut joints = [JointModel {
        origin: Isometry3::identity(),
        axis: Vector3::x(),
        lower_rad: 0.0,
        upper_rad: 0.0,
        effort_nm: 1.0,
        velocity_rad_s: 1.0,
    }; JOINT_COUNT];
    let mut bodies = [body(64.72, [-0.04, 0.0, 0.284]); 13];
    for (k, (xyz, yaw, axis, lo, hi, effort, vel)) in left_leg().into_iter().enumerate() {
        let left = JointModel {
            origin: Isometry3::from_parts(
                Translation3::from(xyz),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            ),
            axis,
            lower_rad: lo * DEG,
            upper_rad: hi * DEG,
            effort_nm: effort,
            velocity_rad_s: vel,
        };
        let flips = matches!(k, 0 | 1 | 5);
        let right = JointModel {
            origin: Isometry3::from_parts(
                Translation3::new(xyz.x, -xyz.y, xyz.z),
                UnitQuaternion::from_euler_angles(0.0, 0.0, -yaw),
            ),
            lower_rad: if flips { -hi * DEG } else { lo * DEG },
            upper_rad: if flips { -lo * DEG } else { hi * DEG },
            ..left
        };
        joints[k] = left;
        joints[LEG_JOINTS + k] = right;
        let (m, c) = LEFT_BODIES[k];
        bodies[1 + k] = body(m, c);
        bodies[1 + LEG_JOINTS + k] = body(m, [c[0], -c[1], c[2]]);
    }
    let sole = Isometry3::translation(0.0, 0.0, -0.1545);
    match Model::new(joints, bodies, [sole, sole]) {
        Ok(m) => m,
        Err(e) => panic!("fixture model invalid: {e}"),
    }
}

/// Deterministic xorshift64* generator for the tests.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A configuration inside the limits, `margin` (fraction of the range)
    /// away from both ends.
    pub fn configuration(&mut self, model: &Model, margin: f64) -> [f64; JOINT_COUNT] {
        let (lo, hi) = model.limits_rad();
        let mut q = [0.0; JOINT_COUNT];
        for j in 0..JOINT_COUNT {
            let d = (hi[j] - lo[j]) * margin;
            q[j] = self.range(lo[j] + d, hi[j] - d);
        }
        q
    }

    /// A pelvis pose with a random position and orientation.
    pub fn pelvis(&mut self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(0.5, 1.5),
            ),
            UnitQuaternion::from_euler_angles(
                self.range(-0.5, 0.5),
                self.range(-0.5, 0.5),
                self.range(-3.0, 3.0),
            ),
        )
    }
}

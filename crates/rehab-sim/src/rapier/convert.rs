//! nalgebra (the model's math) <-> glam (rapier 0.36's public math) at the
//! boundary, by hand: vectors (m), unit quaternions, rigid poses, 3x3
//! matrices (kg m^2).

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra vector -> glam.
pub fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam vector -> nalgebra.
pub fn vec_from_glam(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion -> glam.
pub fn quat_to_glam(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// glam quaternion -> nalgebra (renormalised).
pub fn quat_from_glam(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// nalgebra isometry -> glam pose.
pub fn iso_to_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(
        vec_to_glam(&iso.translation.vector),
        quat_to_glam(&iso.rotation),
    )
}

/// glam pose -> nalgebra isometry.
pub fn iso_from_pose(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(vec_from_glam(pose.translation)),
        quat_from_glam(pose.rotation),
    )
}

/// nalgebra 3x3 matrix -> glam (column-major on both sides).
pub fn mat_to_glam(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_and_action() {
        let iso = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1),
        );
        let pose = iso_to_pose(&iso);
        let p = Vector3::new(0.7, 0.2, -0.4);
        let a = iso.transform_point(&nalgebra::Point3::from(p)).coords;
        let b = vec_from_glam(pose.transform_point(vec_to_glam(&p)));
        assert!((a - b).norm() < 1e-14);
        let back = iso_from_pose(&pose);
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
    }

    #[test]
    fn matrix_times_vector_agrees() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0);
        let v = Vector3::new(0.3, -1.0, 2.0);
        let a = m * v;
        let b = vec_from_glam(mat_to_glam(&m) * vec_to_glam(&v));
        assert!((a - b).norm() < 1e-14);
    }
}

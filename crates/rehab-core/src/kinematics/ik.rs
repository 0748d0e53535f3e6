//! Damped least-squares inverse kinematics of one leg: the 6 joint angles
//! (rad) that put the sole frame at a target pose relative to the pelvis.
//!
//! Per iteration, with the pose error `e = (p* - p, log(R* R^T))` (m, rad)
//! and the leg's 6 x 6 sole Jacobian `J` (pelvis frame):
//!
//! ```text
//! dq = J^T (J J^T + lambda^2 I)^-1 e,   q <- clamp(q + dq, q_min, q_max)
//! ```
//!
//! The step is scaled so that no joint moves more than
//! [`IK_MAX_STEP_RAD`] per iteration; the number of iterations is capped at
//! [`IK_MAX_ITERATIONS`] whatever the caller asks.

use core::fmt;
use nalgebra::{Isometry3, SMatrix, SVector, Vector3};

use super::{join_legs, Model, Side, JOINT_COUNT, LEG_JOINTS};

/// Hard cap on the iterations of one solve.
pub const IK_MAX_ITERATIONS: usize = 500;
/// Damping `lambda` of the least-squares step (m or rad).
pub const IK_DAMPING: f64 = 1e-3;
/// Position tolerance on the sole origin (m).
pub const IK_TOLERANCE_M: f64 = 1e-10;
/// Orientation tolerance on the sole frame (rad).
pub const IK_TOLERANCE_RAD: f64 = 1e-10;
/// Largest joint step of one iteration (rad).
pub const IK_MAX_STEP_RAD: f64 = 0.3;

/// A leg configuration found by [`Model::inverse_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles of the leg, proximal to distal (rad), within the limits.
    pub q: [f64; LEG_JOINTS],
    /// Distance from the sole origin to its target (m).
    pub position_residual_m: f64,
    /// Angle of the rotation from the sole frame to its target (rad).
    pub orientation_residual_rad: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// Why [`Model::inverse_kinematics`] gave no solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkError {
    /// The target pose holds a NaN or an infinity.
    NonFiniteTarget,
    /// The initial leg configuration holds a NaN or an infinity.
    NonFiniteInitial,
    /// The tolerance was not met within the iterations: the best iterate.
    NotConverged {
        /// The last (clamped) iterate and its residuals.
        best: IkSolution,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteTarget => write!(f, "inverse kinematics: target pose is not finite"),
            Self::NonFiniteInitial => write!(f, "inverse kinematics: initial configuration is not finite"),
            Self::NotConverged { best } => write!(
                f,
                "inverse kinematics did not converge in {} iterations (residual {:.3e} m, {:.3e} rad)",
                best.iterations, best.position_residual_m, best.orientation_residual_rad
            ),
        }
    }
}

impl Model {
    /// Solves for the leg angles that place `side`'s sole frame at
    /// `target` (pose in the pelvis frame), starting from `q_initial`
    /// (clamped into the limits first), in at most
    /// `min(max_iterations, IK_MAX_ITERATIONS)` iterations. Every iterate
    /// respects the joint limits.
    pub fn inverse_kinematics(
        &self,
        side: Side,
        target: &Isometry3<f64>,
        q_initial: &[f64; LEG_JOINTS],
        max_iterations: usize,
    ) -> Result<IkSolution, IkError> {
        let finite = target.translation.vector.iter().all(|x| x.is_finite())
            && target.rotation.coords.iter().all(|x| x.is_finite());
        if !finite {
            return Err(IkError::NonFiniteTarget);
        }
        if !q_initial.iter().all(|x| x.is_finite()) {
            return Err(IkError::NonFiniteInitial);
        }
        let (lo, hi) = self.limits_rad();
        let first = side.first_joint();
        let mut q = [0.0; LEG_JOINTS];
        for (k, (qk, q0)) in q.iter_mut().zip(q_initial.iter()).enumerate() {
            *qk = q0.clamp(lo[first + k], hi[first + k]);
        }
        let limit = max_iterations.min(IK_MAX_ITERATIONS);
        let mut best = IkSolution {
            q,
            position_residual_m: f64::INFINITY,
            orientation_residual_rad: f64::INFINITY,
            iterations: 0,
        };
        for iterations in 0..=limit {
            let Some((error, jac)) = self.leg_error(side, target, &q) else {
                return Err(IkError::NotConverged { best });
            };
            best = IkSolution {
                q,
                position_residual_m: error.fixed_rows::<3>(0).norm(),
                orientation_residual_rad: error.fixed_rows::<3>(3).norm(),
                iterations,
            };
            if best.position_residual_m <= IK_TOLERANCE_M
                && best.orientation_residual_rad <= IK_TOLERANCE_RAD
            {
                return Ok(best);
            }
            if iterations == limit {
                break;
            }
            let gram = jac * jac.transpose()
                + SMatrix::<f64, 6, 6>::identity() * (IK_DAMPING * IK_DAMPING);
            let Some(chol) = gram.cholesky() else {
                break;
            };
            let mut dq = jac.transpose() * chol.solve(&error);
            let largest = dq.amax();
            if largest > IK_MAX_STEP_RAD {
                dq *= IK_MAX_STEP_RAD / largest;
            }
            for (k, qk) in q.iter_mut().enumerate() {
                *qk = (*qk + dq[k]).clamp(lo[first + k], hi[first + k]);
            }
        }
        Err(IkError::NotConverged { best })
    }

    /// Pose error (position; rotation vector, both in the pelvis frame) of
    /// the sole of `side` and the leg's 6 x 6 block of the sole Jacobian,
    /// with the pelvis at the identity. `None` if the angles are not finite.
    fn leg_error(
        &self,
        side: Side,
        target: &Isometry3<f64>,
        q_leg: &[f64; LEG_JOINTS],
    ) -> Option<(SVector<f64, 6>, SMatrix<f64, 6, 6>)> {
        let zero = [0.0; LEG_JOINTS];
        let q: [f64; JOINT_COUNT] = match side {
            Side::Left => join_legs(q_leg, &zero),
            Side::Right => join_legs(&zero, q_leg),
        };
        let kin = self.forward(&Isometry3::identity(), &q).ok()?;
        let sole = kin.foot_pose(side);
        let dp: Vector3<f64> = target.translation.vector - sole.translation.vector;
        let dr: Vector3<f64> = (target.rotation * sole.rotation.inverse()).scaled_axis();
        let mut error = SVector::<f64, 6>::zeros();
        error.fixed_rows_mut::<3>(0).copy_from(&dp);
        error.fixed_rows_mut::<3>(3).copy_from(&dr);
        let full = self.foot_jacobian(&kin, side);
        let jac: SMatrix<f64, 6, 6> = full
            .fixed_view::<6, 6>(0, 6 + side.first_joint())
            .into_owned();
        Some((error, jac))
    }
}

//! Landing correction of the swing leg: the Virtual Guide's path `P(sigma)`
//! (Eqs. 3-5) is a path of joint angles, so where it puts the foot depends
//! on where the pelvis is. The stacks of tasks move the pelvis to balance
//! (Eq. 7, Appendix A), and on the rapier plant the nominal path then
//! landed every foot 1.4 cm outside its gait's sole (the footsteps of the
//! schedule lie 3 mm outside those).
//!
//! Each single-support tick the correction predicts the landing: the
//! forward kinematics of the measured support leg and estimated pelvis
//! with the swing leg at the end of its path `P(L)` plus the correction
//! `dq` (rad). The error `e` (m, world `x`, `y`) to the schedule's
//! footstep is mapped onto the swing leg's six joints by damped least
//! squares on the sole Jacobian `J` (6 x 6: the sole's position with its
//! height and orientation held), and `dq` follows it through a first-order
//! filter of time constant `filter_s`:
//!
//! ```text
//! dq <- dq + dt / (filter_s + dt) * J^T (J J^T + lambda^2 I)^-1 [e_x, e_y, 0, 0, 0, 0]
//! ```
//!
//! clamped to `limit_rad` per joint. The swing targets get `w(sigma) dq`,
//! with `w` a smoothstep from 0 at `from_fraction` of the path to 1 at its
//! end: the lift-off is the nominal one (a correction from the lift-off
//! tipped the robot), the touchdown lands on the footstep.
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `filter_s` | 0.05 s | How fast `dq` follows the predicted error; 0 turns the correction off. |
//! | `from_fraction` | 0.3 | Where along the path the correction starts to fade in. |
//! | `damping` | 0.02 | `lambda` of the least squares (the leg is nearly straight at touchdown). |
//! | `limit_rad` | 0.1 rad | Bound of `dq` per joint. |

use nalgebra::{Isometry3, SMatrix, SVector};

use crate::kinematics::{KinematicsError, Model, Side, JOINT_COUNT, LEG_JOINTS};

/// Gains of [`LandingCorrection`] (see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingCorrectionGains {
    /// Time constant (s) of the correction's filter; 0 or less: off.
    pub filter_s: f64,
    /// Fraction of the swing path (0 to 1) where the correction starts to
    /// fade in.
    pub from_fraction: f64,
    /// Damping `lambda` of the least squares.
    pub damping: f64,
    /// Bound of the correction per joint (rad).
    pub limit_rad: f64,
    /// Share (0 to 1) of the forward error (along the support sole's `x`)
    /// that is corrected; the lateral error is corrected in full.
    pub forward_share: f64,
    /// The correction runs only in steps planned at least this close to
    /// the nominal rate (nominal over planned duration); in slower steps it
    /// is dropped (see the module docs).
    pub min_rate: f64,
}

impl Default for LandingCorrectionGains {
    fn default() -> Self {
        Self {
            filter_s: 0.1,
            from_fraction: 0.5,
            damping: 0.02,
            limit_rad: 0.1,
            forward_share: 0.0,
            min_rate: 0.95,
        }
    }
}

impl LandingCorrectionGains {
    /// Whether the correction runs.
    pub fn is_on(&self) -> bool {
        self.filter_s > 0.0 && self.limit_rad > 0.0
    }

    /// The fade-in `w` and its derivative in `sigma / L`, at the fraction
    /// `r = sigma / L` of the path.
    pub fn weight(&self, r: f64) -> [f64; 2] {
        let from = self.from_fraction.clamp(0.0, 0.99);
        let span = 1.0 - from;
        let [w, dw] = super::smoothstep((r - from) / span);
        [w, dw / span]
    }
}

/// The swing leg's landing correction `dq` (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LandingCorrection {
    /// `dq` (rad), in the joint order and signs of the swing leg.
    delta_rad: [f64; LEG_JOINTS],
    /// The last predicted landing error (m, world `x`, `y`).
    error_m: [f64; 2],
}

impl LandingCorrection {
    /// Back to no correction (at a lift-off).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The correction `dq` (rad) of the swing leg's joints.
    pub fn delta_rad(&self) -> &[f64; LEG_JOINTS] {
        &self.delta_rad
    }

    /// The last predicted landing error (m, world `x`, `y`): footstep
    /// minus predicted sole origin.
    pub fn error_m(&self) -> [f64; 2] {
        self.error_m
    }

    /// One filter step. The landing of `swing` on the support sole
    /// `support_sole` (world) is predicted from the measured joints
    /// `q_rad`: where they put the swing sole relative to the support sole,
    /// plus what the nominal gait's legs still do from now
    /// (`q_nominal_rad`) to the touchdown (`q_nominal_end_rad`), plus the
    /// part `1 - weight` of `dq` the swing targets do not carry yet. `dq`
    /// moves towards the least-squares correction of the error to
    /// `footstep_m` (m, world). A non-finite result leaves `dq` as it was.
    ///
    /// # Errors
    /// The forward kinematics' refusal of a configuration.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        model: &Model,
        gains: &LandingCorrectionGains,
        q_rad: &[f64; JOINT_COUNT],
        q_nominal_rad: &[f64; JOINT_COUNT],
        q_nominal_end_rad: &[f64; JOINT_COUNT],
        swing: Side,
        weight: f64,
        support_sole: &Isometry3<f64>,
        footstep_m: [f64; 2],
        dt_s: f64,
    ) -> Result<(), KinematicsError> {
        if !gains.is_on() {
            self.reset();
            return Ok(());
        }
        let o = swing.first_joint();
        let support = match swing {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        };
        // The swing sole in the support sole's frame.
        let relative = |q: &[f64; JOINT_COUNT]| {
            model.forward(&Isometry3::identity(), q).map(|kin| {
                let rel = kin.foot_pose(support).inverse() * kin.foot_pose(swing);
                (rel.translation.vector, kin)
            })
        };
        let (measured, kin) = relative(q_rad)?;
        let (now, _) = relative(q_nominal_rad)?;
        let (end, _) = relative(q_nominal_end_rad)?;
        // d(swing sole)/d(swing joints) in the support sole's frame, then
        // in the world.
        let turn = support_sole.rotation * kin.foot_pose(support).rotation.inverse();
        let full = model.foot_jacobian(&kin, swing);
        let mut jac: SMatrix<f64, 6, LEG_JOINTS> =
            full.fixed_view::<6, LEG_JOINTS>(0, 6 + o).into();
        for mut column in jac.column_iter_mut() {
            let v = turn * nalgebra::Vector3::new(column[0], column[1], column[2]);
            let w = turn * nalgebra::Vector3::new(column[3], column[4], column[5]);
            for (k, x) in v.iter().chain(w.iter()).enumerate() {
                column[k] = *x;
            }
        }
        let pending = jac.fixed_rows::<3>(0) * SVector::<f64, LEG_JOINTS>::from(self.delta_rad);
        let predicted = support_sole * nalgebra::Point3::from(measured + end - now)
            + pending * (1.0 - weight.clamp(0.0, 1.0));
        let error = [footstep_m[0] - predicted.x, footstep_m[1] - predicted.y];
        let l2 = gains.damping * gains.damping;
        let jjt = jac * jac.transpose() + SMatrix::<f64, 6, 6>::identity() * l2;
        // The error in the support sole's frame, its forward part scaled.
        let local =
            support_sole.rotation.inverse() * nalgebra::Vector3::new(error[0], error[1], 0.0);
        let wanted = support_sole.rotation
            * nalgebra::Vector3::new(gains.forward_share.clamp(0.0, 1.0) * local.x, local.y, 0.0);
        let rhs = SVector::<f64, 6>::new(wanted.x, wanted.y, 0.0, 0.0, 0.0, 0.0);
        let Some(y) = jjt.cholesky().map(|c| c.solve(&rhs)) else {
            return Ok(());
        };
        let step = jac.transpose() * y;
        if !(step.iter().all(|s| s.is_finite()) && error.iter().all(|e| e.is_finite())) {
            return Ok(());
        }
        let alpha = (dt_s / (gains.filter_s + dt_s)).clamp(0.0, 1.0);
        for (d, s) in self.delta_rad.iter_mut().zip(step.iter()) {
            *d = (*d + alpha * s).clamp(-gains.limit_rad, gains.limit_rad);
        }
        self.error_m = error;
        Ok(())
    }
}

//! Landing correction of the swing leg (m, rad). The Virtual Guide's path
//! `P(sigma)` (Eqs. 3-5) is a path of joint angles, so where it puts the
//! foot depends on where the support leg holds the pelvis, and the stacks
//! of tasks move the pelvis to balance (Eq. 7, Appendix A). On the rapier
//! plant the nominal path landed every foot 0.7-1.8 cm outside its
//! footstep.
//!
//! Each single-support tick the correction predicts the landing, in the
//! support sole's frame `S` (anchored flat at `s`, world):
//!
//! ```text
//! p = s * ( r(q_measured) + r(q_nominal(1)) - r(q_nominal(sigma / L)) ) + (1 - w) J dq
//! ```
//!
//! with `r(q)` the swing sole's position relative to the support sole for
//! the joints `q` (forward kinematics), `q_nominal(f)` the nominal gait's
//! joints at the fraction `f` of its single support ([`super::PostureSchedule`]):
//! where the measured legs put the swing sole now, plus what the nominal
//! legs still do until the touchdown. `J` is the swing sole's Jacobian in
//! the swing leg's joints (world), `dq` the correction (rad), `w` its
//! fade-in. The lateral part of the error `e = footstep - p` (the forward
//! part times `forward_share`) is mapped onto the six swing joints by damped
//! least squares, the sole's height and orientation held, and `dq`
//! follows through a first-order filter of time constant `filter_s`:
//!
//! ```text
//! dq <- dq + dt / (filter_s + dt) * J^T (J J^T + lambda^2 I)^-1 [e_x, e_y, 0, 0, 0, 0]
//! ```
//!
//! clamped to `limit_rad` per joint. The swing targets get `w(sigma) dq`,
//! `w` a smoothstep from 0 at `from_fraction` of the path to 1 at its end:
//! the lift-off stays the nominal one.
//!
//! | gain | default | effect |
//! |---|---|---|
//! | `filter_s` | 0.1 s | How fast `dq` follows the predicted error; 0 turns the correction off. 0.05-0.2 s land the nominal walk within 0.8 cm. |
//! | `from_fraction` | 0.5 | Where along the path the correction fades in; 0.4-0.6 land within 0.8 cm, 0.3 fell in the final transfer. |
//! | `forward_share` | 0 | Share of the forward error corrected. The forward prediction swings by +-10 cm through the swing (the swing leg lags the nominal timing) and, corrected, the walk fell in its second step; the feet land within 0.5 cm forward without it. |
//! | `damping` | 0.02 | `lambda` of the least squares (the leg is nearly straight at touchdown). |
//! | `limit_rad` | 0.03 rad | Bound of `dq` per joint. The committed patient needs about 0.016 rad of hip abduction; with 0.1 rad the 1.55 m / 50 kg patient's poorer prediction (+-3 cm through the swing) threw its second foot 3 cm out and it fell in its fourth step; with 0.03 rad it lands ten steps. 0.02 rad: the nominal walk falls in the final transfer. |
//! | `min_rate` | 0.95 | The correction runs only in steps planned at least at this rate; slower, the nominal remaining motion is not the one the pelvis makes (the prediction missed by 1.5 cm at 60 %) and, corrected, the slowed walks fell. |

use nalgebra::{Isometry3, Point3, SMatrix, SVector, Vector3};

use crate::kinematics::{KinematicsError, Model, Side, JOINT_COUNT, LEG_JOINTS};

/// Gains of [`LandingCorrection`] (see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "settings",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema),
    serde(deny_unknown_fields)
)]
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
            limit_rad: 0.03,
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
    /// The swing sole relative to the support sole at the nominal
    /// touchdown (m): the same through a step, computed once after a
    /// [`Self::reset`].
    nominal_end_m: Option<Vector3<f64>>,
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
    /// (`q_nominal_rad`) to the touchdown (`q_nominal_end_rad`, read on the
    /// first update after a [`Self::reset`]: the same through a step), plus the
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
        let support = swing.other();
        // The swing sole in the support sole's frame.
        let relative = |q: &[f64; JOINT_COUNT]| {
            model.forward(&Isometry3::identity(), q).map(|kin| {
                let rel = kin.foot_pose(support).inverse() * kin.foot_pose(swing);
                (rel.translation.vector, kin)
            })
        };
        let (measured, kin) = relative(q_rad)?;
        let (now, _) = relative(q_nominal_rad)?;
        let end = match self.nominal_end_m {
            Some(end) => end,
            None => relative(q_nominal_end_rad)?.0,
        };
        self.nominal_end_m = Some(end);
        // d(swing sole)/d(swing joints) in the support sole's frame, then
        // in the world: both halves of the sole Jacobian turned.
        let turn = support_sole.rotation * kin.foot_pose(support).rotation.inverse();
        let full = model.foot_jacobian(&kin, swing);
        let mut jac: SMatrix<f64, 6, LEG_JOINTS> =
            full.fixed_view::<6, LEG_JOINTS>(0, 6 + o).into();
        for mut column in jac.column_iter_mut() {
            for row in [0, 3] {
                let turned = turn * Vector3::from(column.fixed_rows::<3>(row));
                column.fixed_rows_mut::<3>(row).copy_from(&turned);
            }
        }
        let pending = jac.fixed_rows::<3>(0) * SVector::<f64, LEG_JOINTS>::from(self.delta_rad);
        let predicted = support_sole * Point3::from(measured + end - now)
            + pending * (1.0 - weight.clamp(0.0, 1.0));
        let error = [footstep_m[0] - predicted.x, footstep_m[1] - predicted.y];
        let l2 = gains.damping * gains.damping;
        let jjt = jac * jac.transpose() + SMatrix::<f64, 6, 6>::identity() * l2;
        // The error in the support sole's frame, its forward part scaled.
        let local = support_sole.rotation.inverse() * Vector3::new(error[0], error[1], 0.0);
        let wanted = support_sole.rotation
            * Vector3::new(gains.forward_share.clamp(0.0, 1.0) * local.x, local.y, 0.0);
        let rhs = SVector::<f64, 6>::new(wanted.x, wanted.y, 0.0, 0.0, 0.0, 0.0);
        let Some(y) = jjt.cholesky().map(|c| c.solve(&rhs)) else {
            return Ok(());
        };
        let step = jac.transpose() * y;
        if !(step.iter().all(|s| s.is_finite()) && error.iter().all(|e| e.is_finite())) {
            return Ok(());
        }
        let alpha = dt_s / (gains.filter_s + dt_s);
        if !(alpha.is_finite() && alpha > 0.0) {
            return Ok(());
        }
        let alpha = alpha.min(1.0);
        for (d, s) in self.delta_rad.iter_mut().zip(step.iter()) {
            *d = (*d + alpha * s).clamp(-gains.limit_rad, gains.limit_rad);
        }
        self.error_m = error;
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::kinematics::fixture::model;

    /// The swing sole of `q` in the world, the support sole laid at
    /// `sole`.
    fn swing_sole(m: &Model, q: &[f64; JOINT_COUNT], sole: &Isometry3<f64>) -> [f64; 2] {
        let kin = m.forward(&Isometry3::identity(), q).unwrap();
        let rel = kin.foot_pose(Side::Right).inverse() * kin.foot_pose(Side::Left);
        let p = sole * nalgebra::Point3::from(rel.translation.vector);
        [p.x, p.y]
    }

    /// The tests' standing posture, its support sole, and where the swing
    /// sole stands in the world (m).
    fn standing_swing(m: &Model) -> ([f64; JOINT_COUNT], Isometry3<f64>, [f64; 2]) {
        let q = m.standing_posture(0.01, 0.04).unwrap();
        let sole = Isometry3::translation(0.1, -0.09, 0.0);
        let start = swing_sole(m, &q, &sole);
        (q, sole, start)
    }

    fn with_delta(q: &[f64; JOINT_COUNT], c: &LandingCorrection) -> [f64; JOINT_COUNT] {
        let mut q = *q;
        for (j, d) in c.delta_rad().iter().enumerate() {
            q[Side::Left.first_joint() + j] += d;
        }
        q
    }

    /// Two seconds of the correction at 1 kHz with the default gains, the
    /// nominal legs at `q` and the measured swing leg carrying the part
    /// `weight` of the correction.
    fn settle(
        m: &Model,
        q: &[f64; JOINT_COUNT],
        sole: &Isometry3<f64>,
        footstep: [f64; 2],
        weight: f64,
    ) -> LandingCorrection {
        let gains = LandingCorrectionGains::default();
        let mut c = LandingCorrection::default();
        for _ in 0..2000 {
            let mut measured = *q;
            for (j, d) in c.delta_rad().iter().enumerate() {
                measured[Side::Left.first_joint() + j] += weight * d;
            }
            c.update(
                m,
                &gains,
                &measured,
                q,
                q,
                Side::Left,
                weight,
                sole,
                footstep,
                1e-3,
            )
            .unwrap();
        }
        c
    }

    #[test]
    fn the_correction_moves_the_swing_sole_sideways_onto_its_footstep() {
        let m = model();
        let (q, sole, start) = standing_swing(&m);
        // The footstep 1 cm further out and 1 cm further forward.
        let footstep = [start[0] + 0.01, start[1] + 0.01];
        let gains = LandingCorrectionGains::default();
        // The measured leg follows the correction at once (w = 1).
        let c = settle(&m, &q, &sole, footstep, 1.0);
        let end = swing_sole(&m, &with_delta(&q, &c), &sole);
        assert!((end[1] - footstep[1]).abs() < 5e-4, "{end:?} {footstep:?}");
        // Forward share 0: the sole does not chase the forward error.
        assert!((end[0] - start[0]).abs() < 2e-3, "{end:?} {start:?}");
        assert!(c.error_m()[1].abs() < 5e-4);
        assert!(c.delta_rad().iter().all(|d| d.abs() <= gains.limit_rad));
    }

    #[test]
    fn the_part_of_the_correction_not_yet_applied_counts_in_the_prediction() {
        let m = model();
        let (q, sole, start) = standing_swing(&m);
        let footstep = [start[0], start[1] + 0.01];
        // w = 0: the measured leg never moves, the correction settles on
        // what the full weight will need instead of winding up.
        let c = settle(&m, &q, &sole, footstep, 0.0);
        let end = swing_sole(&m, &with_delta(&q, &c), &sole);
        assert!((end[1] - footstep[1]).abs() < 5e-4, "{end:?} {footstep:?}");
    }

    #[test]
    fn off_or_fed_nonsense_the_correction_stays_finite_and_does_not_panic() {
        let m = model();
        let (q, sole, _) = standing_swing(&m);
        let off = LandingCorrectionGains {
            filter_s: 0.0,
            ..LandingCorrectionGains::default()
        };
        let mut c = LandingCorrection::default();
        c.update(
            &m,
            &off,
            &q,
            &q,
            &q,
            Side::Left,
            1.0,
            &sole,
            [1.0, 1.0],
            1e-3,
        )
        .unwrap();
        assert_eq!(c.delta_rad(), &[0.0; LEG_JOINTS]);
        let gains = LandingCorrectionGains::default();
        let mut bad = q;
        bad[3] = f64::NAN;
        let cases = [
            (bad, [0.3, 0.1], 1e-3),
            (q, [f64::NAN, 0.1], 1e-3),
            (q, [1e9, -1e9], f64::INFINITY),
        ];
        for (measured, footstep, dt) in cases {
            let _ = c.update(
                &m,
                &gains,
                &measured,
                &q,
                &q,
                Side::Left,
                1.0,
                &sole,
                footstep,
                dt,
            );
        }
        assert!(c
            .delta_rad()
            .iter()
            .all(|d| d.is_finite() && d.abs() <= gains.limit_rad));
    }

    #[test]
    fn the_fade_in_runs_from_its_start_fraction_to_the_end_of_the_path() {
        let g = LandingCorrectionGains::default();
        assert_eq!(g.weight(0.0), [0.0, 0.0]);
        assert_eq!(g.weight(g.from_fraction), [0.0, 0.0]);
        assert_eq!(g.weight(1.0)[0], 1.0);
        let mut last = 0.0;
        for k in 0..=100 {
            let [w, dw] = g.weight(k as f64 / 100.0);
            assert!(w >= last && dw >= 0.0);
            last = w;
        }
    }
}

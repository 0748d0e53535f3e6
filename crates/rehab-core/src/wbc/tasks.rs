//! Construction of the four levels of SoT1 / SoT2 (see the parent module).

use nalgebra::{Isometry3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

use super::{
    FootReference, Level, Stack, Tasks, WbcError, WbcGains, WbcInput, MAX_LIMIT_ROWS, MAX_ROWS,
};
use crate::kinematics::{Kinematics, Model, Side, DOF, JOINT_COUNT};

/// Time step `h` (s) of the central difference giving `Jdot nu`.
pub const DRIFT_STEP_S: f64 = 1e-4;

/// The configuration `q (+) t nu`: pelvis `p + t v`, `exp(t [w]) R`,
/// joints `q + t q'`.
pub(super) fn displace(
    pelvis: &Isometry3<f64>,
    q: &[f64; JOINT_COUNT],
    nu: &SVector<f64, DOF>,
    t: f64,
) -> (Isometry3<f64>, [f64; JOINT_COUNT]) {
    let v = Vector3::new(nu[0], nu[1], nu[2]);
    let w = Vector3::new(nu[3], nu[4], nu[5]);
    let pose = Isometry3::from_parts(
        Translation3::from(pelvis.translation.vector + v * t),
        UnitQuaternion::from_scaled_axis(w * t) * pelvis.rotation,
    );
    let mut qt = *q;
    for (x, qd) in qt.iter_mut().zip(nu.iter().skip(6)) {
        *x += t * qd;
    }
    (pose, qt)
}

/// Rotation vector (rad, world frame) taking `current` to `target`:
/// `log(R_target R_current^T)`.
fn rotation_error(target: &UnitQuaternion<f64>, current: &UnitQuaternion<f64>) -> Vector3<f64> {
    (target * current.inverse()).scaled_axis()
}

/// Task Jacobians that need a drift term: the two soles and the CoM.
struct Jacobians {
    soles: [SMatrix<f64, 6, DOF>; 2],
    com: SMatrix<f64, 3, DOF>,
}

fn jacobians(model: &Model, kin: &Kinematics) -> Jacobians {
    Jacobians {
        soles: [
            model.foot_jacobian(kin, Side::Left),
            model.foot_jacobian(kin, Side::Right),
        ],
        com: model.com_jacobian(kin),
    }
}

#[allow(clippy::too_many_arguments)]
fn sole_rows(
    level: &mut Level,
    row: usize,
    kin: &Kinematics,
    side: Side,
    jac: &Jacobians,
    drift: &Jacobians,
    nu: &SVector<f64, DOF>,
    reference: &FootReference,
    gains: &WbcGains,
) {
    if row + 6 > MAX_ROWS {
        return;
    }
    let (j, dj) = match side {
        Side::Left => (&jac.soles[0], &drift.soles[0]),
        Side::Right => (&jac.soles[1], &drift.soles[1]),
    };
    let pose = kin.foot_pose(side);
    let twist = j * nu;
    let drift_term = dj * nu;
    let e_lin = reference.pose.translation.vector - pose.translation.vector;
    let e_ang = rotation_error(&reference.pose.rotation, &pose.rotation);
    let error = SVector::<f64, 6>::new(e_lin.x, e_lin.y, e_lin.z, e_ang.x, e_ang.y, e_ang.z);
    let v_ref = SVector::<f64, 6>::from(reference.velocity);
    let a_ref = SVector::<f64, 6>::from(reference.acceleration);
    let a_des = a_ref + error * gains.sole_kp + (v_ref - twist) * gains.sole_kd;
    level.jacobian.fixed_view_mut::<6, DOF>(row, 0).copy_from(j);
    level
        .target
        .fixed_view_mut::<6, 1>(row, 0)
        .copy_from(&(a_des - drift_term));
}

/// Joint rows `q_j'' = ff + kp (q_ref - q) + kd (qd_ref - qd)` for joints
/// `first..first + refs.len()`, written from `row`.
#[allow(clippy::too_many_arguments)]
fn joint_rows(
    level: &mut Level,
    row: usize,
    first: usize,
    q: &[f64; JOINT_COUNT],
    nu: &SVector<f64, DOF>,
    position: &[f64],
    velocity: &[f64],
    feedforward: &[f64],
    kp: f64,
    kd: f64,
) {
    for (k, ((p, v), ff)) in position
        .iter()
        .zip(velocity.iter())
        .zip(feedforward.iter())
        .enumerate()
    {
        let j = first + k;
        let (r, c) = (row + k, 6 + j);
        if r >= MAX_ROWS || c >= DOF {
            return;
        }
        let qj = q.get(j).copied().unwrap_or(0.0);
        let qdj = nu.get(c).copied().unwrap_or(0.0);
        level.jacobian[(r, c)] = 1.0;
        level.target[r] = ff + kp * (p - qj) + kd * (v - qdj);
    }
}

/// Joint-limit rows at level 0 from `row` on (see
/// [`WbcGains::joint_limit_margin_rad`]): the joints nearest to (or
/// braking into) their margin first, at most [`MAX_LIMIT_ROWS`]. Returns
/// how many were written.
fn limit_rows(
    level: &mut Level,
    row: usize,
    model: &Model,
    q: &[f64; JOINT_COUNT],
    nu: &SVector<f64, DOF>,
    gains: &WbcGains,
) -> usize {
    let margin = gains.joint_limit_margin_rad;
    if !margin.is_finite() {
        return 0;
    }
    let (lo, hi) = model.limits_rad();
    // (depth into the margin, joint, target acceleration)
    let mut active = [(0.0, 0usize, 0.0); MAX_LIMIT_ROWS];
    let mut count = 0;
    let brake = if gains.joint_limit_kd > 0.0 {
        1.0 / gains.joint_limit_kd
    } else {
        0.0
    };
    for j in 0..JOINT_COUNT {
        let (Some(&qj), Some(&l), Some(&h)) = (q.get(j), lo.get(j), hi.get(j)) else {
            continue;
        };
        let qd = nu.get(6 + j).copied().unwrap_or(0.0);
        let (low, high) = (l + margin, h - margin);
        if low >= high {
            continue;
        }
        // Where the joint stops if braked now.
        let stop = qj + qd * brake;
        let (depth, target) = if stop < low {
            (
                low - stop,
                gains.joint_limit_kp * (low - qj).max(0.0) - gains.joint_limit_kd * qd,
            )
        } else if stop > high {
            (
                stop - high,
                gains.joint_limit_kp * (high - qj).min(0.0) - gains.joint_limit_kd * qd,
            )
        } else {
            continue;
        };
        // Keep the deepest MAX_LIMIT_ROWS (replace the shallowest).
        if count < MAX_LIMIT_ROWS {
            if let Some(slot) = active.get_mut(count) {
                *slot = (depth, j, target);
            }
            count += 1;
        } else if let Some(slot) = active
            .iter_mut()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .filter(|s| s.0 < depth)
        {
            *slot = (depth, j, target);
        }
    }
    for (k, (_, j, target)) in active.iter().take(count).enumerate() {
        let r = row + k;
        if r >= MAX_ROWS || 6 + j >= DOF {
            return k;
        }
        level.jacobian[(r, 6 + j)] = 1.0;
        level.target[r] = *target;
    }
    count
}

fn check(input: &WbcInput, gains: &WbcGains) -> Result<(), WbcError> {
    if !gains.is_valid() {
        return Err(WbcError::InvalidGains);
    }
    let state_ok = input
        .pelvis
        .translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        && input.pelvis.rotation.coords.iter().all(|v| v.is_finite())
        && input.q.iter().chain(input.nu.iter()).all(|v| v.is_finite());
    if !state_ok {
        return Err(WbcError::NonFiniteState);
    }
    let b = &input.balance;
    if !(b.omega.is_finite() && b.omega > 0.0) {
        return Err(WbcError::InvalidOmega);
    }
    let balance_ok = b
        .desired_cop
        .iter()
        .chain(b.pelvis_roll_pitch_rad.iter())
        .chain(b.pelvis_rate_rad_s.iter())
        .chain(b.pelvis_yaw_rad.iter())
        .chain(b.standing_configuration_rad.iter())
        .chain([b.com_height_m, b.com_height_velocity_m_s].iter())
        .all(|v| v.is_finite());
    let stack_ok = match &input.stack {
        Stack::DoubleSupport(s) => s.left.is_finite() && s.right.is_finite(),
        Stack::SingleSupport(s) => {
            s.support_foot.is_finite()
                && s.swing_position_rad
                    .iter()
                    .chain(s.swing_velocity_rad_s.iter())
                    .chain(s.swing_acceleration_rad_s2.iter())
                    .all(|v| v.is_finite())
        }
    };
    if !(balance_ok && stack_ok) {
        return Err(WbcError::NonFiniteReference);
    }
    Ok(())
}

/// Writes the four levels of the stack of `input` into `tasks`: Jacobians
/// at the measured configuration and targets `a_des - Jdot nu` (see the
/// parent module for the task laws and the drift).
///
/// # Errors
/// [`WbcError::InvalidGains`], [`WbcError::NonFiniteState`],
/// [`WbcError::InvalidOmega`], [`WbcError::NonFiniteReference`],
/// [`WbcError::Kinematics`]; `tasks` may then be partly written.
pub fn build_tasks(
    model: &Model,
    input: &WbcInput,
    gains: &WbcGains,
    tasks: &mut Tasks,
) -> Result<(), WbcError> {
    check(input, gains)?;
    let nu = SVector::<f64, DOF>::from(input.nu);
    let kin = model.forward(&input.pelvis, &input.q)?;
    let jac = jacobians(model, &kin);
    let (p_plus, q_plus) = displace(&input.pelvis, &input.q, &nu, DRIFT_STEP_S);
    let (p_minus, q_minus) = displace(&input.pelvis, &input.q, &nu, -DRIFT_STEP_S);
    let plus = jacobians(model, &model.forward(&p_plus, &q_plus)?);
    let minus = jacobians(model, &model.forward(&p_minus, &q_minus)?);
    let inv_2h = 0.5 / DRIFT_STEP_S;
    let drift = Jacobians {
        soles: [
            (plus.soles[0] - minus.soles[0]) * inv_2h,
            (plus.soles[1] - minus.soles[1]) * inv_2h,
        ],
        com: (plus.com - minus.com) * inv_2h,
    };
    *tasks = Tasks::default();

    // Level 0.
    let [l0, l1, l2, l3] = &mut tasks.levels;
    match &input.stack {
        Stack::DoubleSupport(s) => {
            sole_rows(l0, 0, &kin, Side::Left, &jac, &drift, &nu, &s.left, gains);
            sole_rows(l0, 6, &kin, Side::Right, &jac, &drift, &nu, &s.right, gains);
        }
        Stack::SingleSupport(s) => {
            sole_rows(
                l0,
                0,
                &kin,
                s.support,
                &jac,
                &drift,
                &nu,
                &s.support_foot,
                gains,
            );
            joint_rows(
                l0,
                6,
                s.support.other().first_joint(),
                &input.q,
                &nu,
                &s.swing_position_rad,
                &s.swing_velocity_rad_s,
                &s.swing_acceleration_rad_s2,
                gains.swing_kp,
                gains.swing_kd,
            );
        }
    }
    l0.rows = 12 + limit_rows(l0, 12, model, &input.q, &nu, gains);

    // Level 1: CoM, LIP Eq. (6) in x, y and a height PD in z.
    let b = &input.balance;
    let c = kin.com();
    let c_dot = jac.com * nu;
    let c_drift = drift.com * nu;
    let w2 = b.omega * b.omega;
    let a_com = Vector3::new(
        w2 * (c.x - b.desired_cop[0]),
        w2 * (c.y - b.desired_cop[1]),
        gains.com_height_kp * (b.com_height_m - c.z)
            + gains.com_height_kd * (b.com_height_velocity_m_s - c_dot.z),
    );
    l1.jacobian
        .fixed_view_mut::<3, DOF>(0, 0)
        .copy_from(&jac.com);
    l1.target
        .fixed_view_mut::<3, 1>(0, 0)
        .copy_from(&(a_com - c_drift));
    l1.rows = 3;

    // Level 2: pelvis roll and pitch (world angular acceleration x, y),
    // and the yaw (z) when it is held.
    let (_, _, yaw) = input.pelvis.rotation.euler_angles();
    let target = UnitQuaternion::from_euler_angles(
        b.pelvis_roll_pitch_rad[0],
        b.pelvis_roll_pitch_rad[1],
        b.pelvis_yaw_rad.unwrap_or(yaw),
    );
    let e = rotation_error(&target, &input.pelvis.rotation);
    let rows = if b.pelvis_yaw_rad.is_some() { 3 } else { 2 };
    let rates = [b.pelvis_rate_rad_s[0], b.pelvis_rate_rad_s[1], 0.0];
    for (r, ((ek, wr), w)) in [e.x, e.y, e.z]
        .iter()
        .zip(rates.iter())
        .zip([nu[3], nu[4], nu[5]].iter())
        .enumerate()
        .take(rows)
    {
        l2.jacobian[(r, 3 + r)] = 1.0;
        l2.target[r] = gains.pelvis_kp * ek + gains.pelvis_kd * (wr - w);
    }
    l2.rows = rows;

    // Level 3: standing articular configuration, all 12 joints.
    joint_rows(
        l3,
        0,
        0,
        &input.q,
        &nu,
        &b.standing_configuration_rad,
        &[0.0; JOINT_COUNT],
        &[0.0; JOINT_COUNT],
        gains.posture_kp,
        gains.posture_kd,
    );
    l3.rows = JOINT_COUNT;
    Ok(())
}

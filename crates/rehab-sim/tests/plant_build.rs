//! Construction of the full-body plant: bodies, masses, initial poses,
//! errors, torque clamping, velocities against finite differences, noise
//! and delay.

mod common;

use nalgebra::Vector3;
use rehab_core::kinematics::{BODY_COUNT, JOINT_COUNT};
use rehab_sim::rapier::{FullBodyPlant, PlantConfig, PlantError, SensorNoise, GRAVITY_M_S2};

#[test]
fn body_count_and_total_mass_equal_the_model() {
    let model = common::model();
    let plant = common::standing_plant(&model);
    assert_eq!(plant.rigid_body_count(), BODY_COUNT);
    let m = plant.total_mass_kg();
    assert!(
        (m - model.total_mass_kg()).abs() < 1e-9 * model.total_mass_kg(),
        "rapier {m} kg, model {} kg",
        model.total_mass_kg()
    );
    // The note's figure for the exoskeleton + reference patient.
    assert!((m - 149.8).abs() < 0.1, "{m}");
}

#[test]
fn initial_poses_are_the_model_forward_kinematics_on_the_ground() {
    let model = common::model();
    let plant = common::standing_plant(&model);
    let q_stand = common::standing_q(&model);
    let s = plant.true_state().clone();
    for (q, q0) in s.joint_positions_rad.iter().zip(q_stand.iter()) {
        assert!((q - q0).abs() < 1e-12, "{q} vs {q0}");
    }
    let pelvis = s.pelvis_pose();
    assert!(pelvis.rotation.angle() < 1e-12);
    let kin = model.forward(&pelvis, &q_stand).unwrap();
    for (b, (rapier, fk)) in plant
        .body_poses()
        .iter()
        .zip(kin.bodies().iter())
        .enumerate()
    {
        let dp = (rapier.translation.vector - fk.translation.vector).norm();
        let dr = rapier.rotation.angle_to(&fk.rotation);
        assert!(dp < 1e-9 && dr < 1e-9, "body {b}: {dp} m, {dr} rad");
    }
    // Feet flat and on the ground at start.
    for p in plant.foot_penetration_m() {
        assert!(p.abs() < 1e-9, "{p}");
    }
    // CoM from the state equals the model's.
    let c = kin.com();
    assert!((Vector3::from(s.com_position_m) - c).norm() < 1e-12);
}

#[test]
fn bad_inputs_are_refused() {
    let model = common::model();
    let mut config = PlantConfig {
        dt_s: -1.0,
        ..PlantConfig::default()
    };
    assert!(matches!(
        FullBodyPlant::new(&model, &config),
        Err(PlantError::InvalidConfig { field: "dt_s" })
    ));
    config.dt_s = 1e-3;
    config.initial_q_rad[3] = -0.5; // knee range 0..110 deg
    assert!(matches!(
        FullBodyPlant::new(&model, &config),
        Err(PlantError::InitialOutOfLimits { joint: 3 })
    ));
    let mut plant = common::standing_plant(&model);
    assert!(plant.apply_push([f64::NAN, 0.0, 0.0], 0.1).is_err());
    assert!(plant.apply_push([1.0, 0.0, 0.0], -0.1).is_err());
    assert!(plant.apply_push([1.0, 0.0, 0.0], 0.1).is_ok());
}

#[test]
fn torques_are_clamped_to_the_model_efforts() {
    let model = common::model();
    let mut plant = common::standing_plant(&model);
    let mut tau = [0.0; JOINT_COUNT];
    for (j, t) in tau.iter_mut().enumerate() {
        *t = if j % 2 == 0 { 1e6 } else { -1e6 };
    }
    tau[5] = f64::NAN;
    tau[11] = 10.0;
    plant.step(&tau);
    let applied = plant.true_state().applied_torques_nm;
    for (j, (a, joint)) in applied.iter().zip(model.joints().iter()).enumerate() {
        let e = joint.effort_nm;
        let expected = match j {
            5 => 0.0,
            11 => 10.0,
            _ if j % 2 == 0 => e,
            _ => -e,
        };
        assert_eq!(*a, expected, "joint {j}");
    }
}

/// Joint rates and the CoM velocity are the time derivatives of the joint
/// angles and the CoM position, while the legs move.
///
/// Rapier integrates the positions with each substep's velocity including
/// the contacts' position-correction bias, then removes the bias from the
/// velocities it reports: the backward difference `(q_k - q_{k-1}) / dt`
/// differs from `qd_k` by the in-tick acceleration and, for the joints
/// closest to the ground contact (ankles), by that bias.
#[test]
fn velocities_match_finite_differences() {
    let model = common::model();
    let mut plant = common::standing_plant(&model);
    let q_stand = common::standing_q(&model);
    let dt = plant.config().dt_s;
    let mut states = Vec::new();
    for k in 0..400 {
        // Sway the hips and knees with the PD: real joint motion.
        let t = k as f64 * dt;
        let mut target = q_stand;
        let wave = (6.0 * t).sin();
        target[3] += 0.1 * wave;
        target[9] += 0.1 * wave;
        target[2] -= 0.05 * wave;
        target[8] -= 0.05 * wave;
        let s = plant.state();
        let tau = rehab_sim::rapier::joint_pd(
            &rehab_sim::rapier::DEVICE_KP,
            &rehab_sim::rapier::DEVICE_KD,
            &target,
            &[0.0; JOINT_COUNT],
            &s,
        );
        plant.step(&tau);
        states.push(plant.true_state().clone());
    }
    let mut err2 = [0.0f64; JOINT_COUNT];
    let mut vel2 = [0.0f64; JOINT_COUNT];
    let mut worst_c: f64 = 0.0;
    for w in states[100..].windows(3) {
        for j in 0..JOINT_COUNT {
            let (q0, q1) = (w[0].joint_positions_rad[j], w[1].joint_positions_rad[j]);
            let v1 = w[1].joint_velocities_rad_s[j];
            err2[j] += ((q1 - q0) / dt - v1).powi(2);
            vel2[j] += v1 * v1;
        }
        let fd =
            (Vector3::from(w[2].com_position_m) - Vector3::from(w[0].com_position_m)) / (2.0 * dt);
        worst_c = worst_c.max((fd - Vector3::from(w[1].com_velocity_m_s)).norm());
    }
    for leg in [0, 6] {
        // Hip flexion and knee: the commanded, fastest joints.
        for j in [leg + 2, leg + 3] {
            let rms = (vel2[j] / (states.len() - 102) as f64).sqrt();
            assert!(rms > 0.1, "joint {j} must move: {rms} rad/s rms");
            let relative = (err2[j] / vel2[j]).sqrt();
            assert!(relative < 0.02, "joint {j}: relative rms {relative}");
            println!("joint {j}: rms {rms:.3} rad/s, relative error {relative:.4}");
        }
        // Ankle flexion: the bias of the ground contact shows.
        let j = leg + 4;
        let relative = (err2[j] / vel2[j]).sqrt();
        assert!(relative < 0.1, "ankle {j}: relative rms {relative}");
        println!("ankle {j}: relative error {relative:.4}");
    }
    assert!(
        worst_c < 3e-3,
        "CoM velocity vs central difference: {worst_c} m/s"
    );
}

#[test]
fn noise_and_delay() {
    let model = common::model();
    let q_stand = common::standing_q(&model);
    let config = PlantConfig {
        noise: SensorNoise {
            joint_position_rad: 1e-3,
            foot_force_n: 5.0,
            ..SensorNoise::default()
        },
        noise_seed: 3,
        sensor_delay_ticks: 5,
        ..common::standing_config(&model)
    };
    let mut plant = FullBodyPlant::new(&model, &config).unwrap();
    let mut truth_knee = vec![plant.true_state().joint_positions_rad[3]];
    let mut errors = Vec::new();
    for _ in 0..2000 {
        common::pd_step_true(&mut plant, &q_stand);
        let measured = plant.state();
        let truth = plant.true_state();
        truth_knee.push(truth.joint_positions_rad[3]);
        // Delay: the measured state is the true state of 5 ticks ago.
        assert_eq!(measured.tick + 5, truth.tick.max(5));
        let lagged = truth_knee[measured.tick as usize];
        errors.push(measured.joint_positions_rad[3] - lagged);
    }
    // Noise: the error has the configured 1 mrad std-dev (2000 draws:
    // relative standard error 1.6 %).
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let var = errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / errors.len() as f64;
    assert!(mean.abs() < 1e-4, "{mean}");
    assert!((var.sqrt() - 1e-3).abs() < 1e-4, "{}", var.sqrt());
    // The true state carries no noise: the force sensors add theirs on top.
    let truth = plant.true_state().feet[0].normal_force_n;
    let measured = plant.state().feet[0].normal_force_n;
    assert!(measured != truth);
    let _ = GRAVITY_M_S2;
}

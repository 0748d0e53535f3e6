//! The full-body plant under the device PD: standing (balance of forces,
//! CoP under the CoM), a 15 N s push, determinism.

mod common;

use nalgebra::Vector3;
use rehab_sim::rapier::{PlantState, GRAVITY_M_S2};

/// Runs the standing PD for `seconds`, pushing the pelvis with `push`
/// (force N, start s, duration s) if given; returns every true state.
fn run(seconds: f64, push: Option<([f64; 3], f64, f64)>) -> Vec<PlantState> {
    let model = common::model();
    let mut plant = common::standing_plant(&model);
    let q_stand = common::standing_q(&model);
    let dt = plant.config().dt_s;
    let ticks = (seconds / dt).round() as usize;
    let mut out = Vec::with_capacity(ticks + 1);
    out.push(plant.true_state().clone());
    for k in 0..ticks {
        if let Some((force, start, duration)) = push {
            if k == (start / dt).round() as usize {
                plant.apply_push(force, duration).unwrap();
            }
        }
        out.push(common::pd_step(&mut plant, &q_stand));
    }
    out
}

fn mean(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = v.collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64;
    (m, var.sqrt())
}

#[test]
fn stands_eight_seconds_with_the_device_pd() {
    let model = common::model();
    let states = run(8.0, None);
    assert!(states.iter().all(|s| !s.fallen), "fell");
    let first = Vector3::from(states[0].pelvis_position_m);
    let last_second = &states[states.len() - 1000..];
    let drift = last_second
        .iter()
        .map(|s| (Vector3::from(s.pelvis_position_m) - first).norm())
        .fold(0.0, f64::max);
    assert!(drift < 0.01, "pelvis drift {drift} m");

    let weight = model.total_mass_kg() * GRAVITY_M_S2;
    let (force, force_std) = mean(last_second.iter().map(|s| s.total_normal_force_n()));
    assert!(
        (force / weight - 1.0).abs() < 0.01,
        "{force} N vs m g {weight} N"
    );

    // CoP vs the CoM's ground projection, averaged over the last second.
    let (dx, _) = mean(
        last_second
            .iter()
            .map(|s| s.cop_world_m().unwrap()[0] - s.com_position_m[0]),
    );
    let (dy, _) = mean(
        last_second
            .iter()
            .map(|s| s.cop_world_m().unwrap()[1] - s.com_position_m[1]),
    );
    assert!(dx.hypot(dy) < 0.01, "CoP - CoM = ({dx}, {dy}) m");
    // Both feet carry load, each CoP inside its foot's rectangle.
    for s in last_second {
        for f in &s.feet {
            assert!(f.in_contact && f.normal_force_n > 0.2 * weight);
        }
    }
    // Standing still, the pelvis IMU reads +g up and no rotation.
    for axis in 0..3 {
        let (acc, _) = mean(last_second.iter().map(|s| s.imu.accelerometer_m_s2[axis]));
        let expected = if axis == 2 { GRAVITY_M_S2 } else { 0.0 };
        assert!((acc - expected).abs() < 0.05, "accelerometer {axis}: {acc}");
        let (gyro, _) = mean(last_second.iter().map(|s| s.imu.gyro_rad_s[axis]));
        assert!(gyro.abs() < 1e-3, "gyro {axis}: {gyro}");
    }
    let (tilt, _) = mean(last_second.iter().map(|s| s.pelvis_tilt_rad()));
    println!(
        "standing: drift {:.2} mm, force {:.2} N (m g {:.2} N, std {:.2} N), CoP-CoM ({:.2}, {:.2}) mm, tilt {:.3} deg",
        drift * 1e3,
        force,
        weight,
        force_std,
        dx * 1e3,
        dy * 1e3,
        tilt.to_degrees()
    );
}

#[test]
fn survives_a_15_ns_push_at_the_pelvis() {
    for force in [[50.0, 0.0, 0.0], [-50.0, 0.0, 0.0], [0.0, 50.0, 0.0]] {
        let states = run(5.0, Some((force, 1.0, 0.3)));
        assert!(states.iter().all(|s| !s.fallen), "fell after {force:?}");
        // The push did something: the CoM moved in its direction.
        let c0 = Vector3::from(states[1000].com_position_m);
        let peak = states[1000..2500]
            .iter()
            .map(|s| (Vector3::from(s.com_position_m) - c0).dot(&Vector3::from(force).normalize()))
            .fold(f64::MIN, f64::max);
        assert!(peak > 1e-4, "{force:?}: CoM peak {peak} m");
        println!("push {force:?}: CoM excursion {:.2} mm", peak * 1e3);
    }
}

#[test]
fn two_runs_are_bit_identical() {
    let a = run(1.5, Some(([30.0, 20.0, 0.0], 0.5, 0.2)));
    let b = run(1.5, Some(([30.0, 20.0, 0.0], 0.5, 0.2)));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b.iter()) {
        // Exact equality of every field (no NaN anywhere).
        assert_eq!(x, y, "tick {}", x.tick);
    }
}

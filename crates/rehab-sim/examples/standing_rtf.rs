//! Real-time factor (simulated s / wall s) of the full-body plant standing
//! under the device PD, with foot penetration and force statistics.
//!
//! `cargo run -p rehab-sim --example standing_rtf [seconds] [solver_iterations]`

use std::time::Instant;

use rehab_core::kinematics::JOINT_COUNT;
use rehab_sim::rapier::{
    joint_pd, standing_posture, FullBodyPlant, PlantConfig, DEVICE_KD, DEVICE_KP, GRAVITY_M_S2,
    STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(10.0);
    let iterations: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(4);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    let model = rehab_hal::load_model_file(path)?;
    let q_stand = standing_posture(
        &model,
        STANDING_PELVIS_LOWERING_M,
        STANDING_PELVIS_FORWARD_M,
    )?;
    let config = PlantConfig {
        initial_q_rad: q_stand,
        solver_iterations: iterations,
        ..PlantConfig::default()
    };
    let mut plant = FullBodyPlant::new(&model, &config)?;
    let ticks = (seconds / config.dt_s).round() as usize;
    let weight = model.total_mass_kg() * GRAVITY_M_S2;
    let (mut pen_max, mut pen_sum, mut f_sum, mut f2_sum, mut n) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    let mut step_wall = 0.0;
    let start = Instant::now();
    for k in 0..ticks {
        let s = plant.state();
        let tau = joint_pd(&DEVICE_KP, &DEVICE_KD, &q_stand, &[0.0; JOINT_COUNT], &s);
        let t0 = Instant::now();
        plant.step(&tau);
        step_wall += t0.elapsed().as_secs_f64();
        if k >= ticks / 2 {
            let p = plant.foot_penetration_m();
            pen_max = pen_max.max(p[0]).max(p[1]);
            pen_sum += 0.5 * (p[0] + p[1]);
            let f = plant.true_state().total_normal_force_n();
            f_sum += f;
            f2_sum += f * f;
            n += 1.0;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let f_mean = f_sum / n;
    let f_std = (f2_sum / n - f_mean * f_mean).max(0.0).sqrt();
    let s = plant.true_state();
    println!(
        "simulated {seconds} s at dt {} s, {iterations} solver iterations",
        config.dt_s
    );
    println!(
        "wall {wall:.3} s: real-time factor {:.2} (step alone {:.1} us/step)",
        seconds / wall,
        step_wall / ticks as f64 * 1e6
    );
    println!(
        "second half: foot penetration mean {:.3} mm, max {:.3} mm; total normal force {:.3} N = {:.5} m g, std {:.3} N",
        pen_sum / n * 1e3,
        pen_max * 1e3,
        f_mean,
        f_mean / weight,
        f_std
    );
    println!(
        "fallen: {}, pelvis z {:.4} m",
        s.fallen, s.pelvis_position_m[2]
    );

    // A 50 N x 0.3 s forward push, then 3 s of recovery: force
    // fluctuation around a 21-tick moving average (high-frequency noise).
    plant.apply_push([50.0, 0.0, 0.0], 0.3)?;
    let mut forces = Vec::new();
    let mut worst_pen: f64 = 0.0;
    for _ in 0..3000 {
        let st = plant.state();
        let tau = joint_pd(&DEVICE_KP, &DEVICE_KD, &q_stand, &[0.0; JOINT_COUNT], &st);
        plant.step(&tau);
        forces.push(plant.true_state().total_normal_force_n());
        let p = plant.foot_penetration_m();
        worst_pen = worst_pen.max(p[0]).max(p[1]);
    }
    let mut hf2 = 0.0;
    let mut count = 0.0;
    for w in forces.windows(21) {
        let avg = w.iter().sum::<f64>() / 21.0;
        hf2 += (w[10] - avg).powi(2);
        count += 1.0;
    }
    let (fmin, fmax) = forces
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), f| (a.min(*f), b.max(*f)));
    println!(
        "push 15 N s: fallen {}, total force {:.1}..{:.1} N (m g {:.1}), high-frequency rms {:.3} N, max penetration {:.3} mm",
        plant.true_state().fallen,
        fmin,
        fmax,
        weight,
        (hf2 / count).sqrt(),
        worst_pen * 1e3
    );
    Ok(())
}

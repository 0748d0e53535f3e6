//! Diagnostic: stand with the device PD in a sagittal posture
//! (pelvis lowering and forward shift, m), push the pelvis, print the trajectory.
//!
//! `cargo run -p rehab-sim --example push_probe -- dz dx fx fy`

use rehab_core::kinematics::{Side, JOINT_COUNT};
use rehab_sim::rapier::{
    joint_pd, standing_posture, FullBodyPlant, PlantConfig, DEVICE_KD, DEVICE_KP,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let get = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let (dz, dx) = (get(0, 0.02), get(1, 0.04));
    let push = [get(2, -50.0), get(3, 0.0), 0.0];
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    let model = rehab_hal::load_model_file(path)?;
    let q = standing_posture(&model, dz, dx)?;
    println!("q {q:.4?}");
    let config = PlantConfig {
        initial_q_rad: q,
        ..PlantConfig::default()
    };
    let mut plant = FullBodyPlant::new(&model, &config)?;
    let s0 = plant.true_state().clone();
    let kin = model
        .forward(&s0.pelvis_pose(), &q)
        .map_err(|e| e.to_string())?;
    let ankle_x = kin.foot_pose(Side::Left).translation.x;
    println!(
        "CoM x {:.4} m, sole origin x {:.4} m: CoM - ankle {:.4} m (heel -0.073, toe +0.2275)",
        s0.com_position_m[0],
        ankle_x,
        s0.com_position_m[0] - ankle_x
    );
    for k in 0..5000 {
        if k == 1000 {
            plant.apply_push(push, 0.3)?;
        }
        let s = plant.state();
        let tau = joint_pd(&DEVICE_KP, &DEVICE_KD, &q, &[0.0; JOINT_COUNT], &s);
        plant.step(&tau);
        let s = plant.true_state();
        if k % 100 == 0 || s.fallen {
            let cop = s.cop_world_m().unwrap_or([f64::NAN; 3]);
            println!(
                "t {:.2} com x {:.4} y {:.4} cop x {:.4} y {:.4} F {:.0} {:.0} pts {} {} tilt {:.2} deg tau_ankle {:.0} {:.0}",
                s.time_s,
                s.com_position_m[0],
                s.com_position_m[1],
                cop[0],
                cop[1],
                s.feet[0].normal_force_n,
                s.feet[1].normal_force_n,
                s.feet[0].contact_points,
                s.feet[1].contact_points,
                s.pelvis_tilt_rad().to_degrees(),
                s.applied_torques_nm[4],
                s.applied_torques_nm[10]
            );
        }
        if s.fallen {
            break;
        }
    }
    Ok(())
}

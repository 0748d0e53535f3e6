//! The full-body standing balance ([`BalanceLaw`]: floating-base estimate,
//! DCM admittance Eq. 7, SoT1, device PD Eq. 8) on the rapier plant, in
//! lockstep in-process: standing, 50 N x 0.2 s pushes in four directions,
//! the estimator against the plant's truth, and the PD-only baseline.

mod common;

use nalgebra::Vector3;
use rehab_control::balance_law::BalanceLaw;
use rehab_hal::exec::{device_standing_law, ControlLaw};
use rehab_hal::msg::{JointCommand, JointState};
use rehab_hal::plant_side::Actuated;
use rehab_sim::rapier::{joint_pd, PlantState, ScheduledPush, ServedPlant};

/// What a run measured.
#[derive(Debug, Default)]
struct Run {
    fell: bool,
    /// Seconds until the fall, if any.
    fall_time_s: Option<f64>,
    /// Largest horizontal CoM distance from its initial position (m).
    max_com_excursion_m: f64,
    /// Horizontal CoM distance from its initial position at the end (m).
    final_com_drift_m: f64,
    /// Largest estimator errors against the truth: pelvis position (m),
    /// CoM (m), CoM velocity (m/s), pelvis linear velocity (m/s).
    max_pelvis_error_m: f64,
    max_com_error_m: f64,
    max_com_velocity_error_m_s: f64,
    max_pelvis_velocity_error_m_s: f64,
    /// Mean of the same over the run (m, m/s).
    mean_pelvis_error_m: f64,
    mean_com_error_m: f64,
    /// Ticks the balance law held its targets.
    fault_ticks: u64,
    /// Ticks the desired CoP was clamped.
    saturated_ticks: u64,
}

/// Runs `law` on the standing plant for `seconds` with `pushes`
/// (force N, start s, duration s); `estimates` compares the balance law's
/// estimate with the truth when `law` is a [`BalanceLaw`].
fn run_law<L: ControlLaw>(
    law: &mut L,
    seconds: f64,
    pushes: &[([f64; 3], f64, f64)],
    estimate: impl FnMut(&L) -> Option<rehab_core::balance::BalanceOutput>,
) -> Run {
    let model = common::model();
    let config = common::standing_config(&model);
    run_law_on(&model, &config, law, seconds, pushes, estimate)
}

/// [`run_law`] on the robot of `model` (another patient).
fn run_law_on<L: ControlLaw>(
    model: &rehab_core::kinematics::Model,
    config: &rehab_sim::rapier::PlantConfig,
    law: &mut L,
    seconds: f64,
    pushes: &[([f64; 3], f64, f64)],
    mut estimate: impl FnMut(&L) -> Option<rehab_core::balance::BalanceOutput>,
) -> Run {
    let plant = rehab_sim::rapier::FullBodyPlant::new(model, config).expect("plant builds");
    let dt = plant.config().dt_s;
    let schedule = pushes
        .iter()
        .map(|(f, start, duration)| ScheduledPush {
            at_step: (start / dt).round() as u64,
            force_n: *f,
            duration_s: *duration,
        })
        .collect();
    let mut served = ServedPlant::new(plant, schedule);
    let ticks = (seconds / dt).round() as u64;
    let mut state = JointState::default();
    let mut command = JointCommand::default();
    let c0 = Vector3::from(served.plant().true_state().com_position_m);
    let mut out = Run::default();
    let (mut sum_pelvis, mut sum_com) = (0.0, 0.0);
    let trace = std::env::var_os("BALANCE_TRACE").is_some();
    for k in 0..ticks {
        served.measure(&mut state);
        state.sequence = k + 1;
        if k == 0 {
            law.start(&state);
        }
        law.step(&state, &mut command);
        let measured = served.plant().state();
        let tau = joint_pd(
            &command.kp_nm_rad,
            &command.kd_nm_s_rad,
            &command.position_rad,
            &command.velocity_rad_s,
            &measured,
        );
        // The estimate of this tick is of the state before the step.
        let truth: PlantState = served.plant().true_state().clone();
        if let Some(o) = estimate(law) {
            if o.fault.is_some() {
                out.fault_ticks += 1;
            }
            if o.cop_saturated {
                out.saturated_ticks += 1;
            }
            if trace && k % 50 == 0 {
                let e = o.estimate;
                println!(
                    "t {:.3} c_true ({:.4} {:.4} {:.4}) c_est {:?} dcm {:?} u_d ({:.4} {:.4}) cop {:?} sat {} q*-q knee {:.4} ankle {:.4} tilt {:.4}",
                    truth.time_s,
                    truth.com_position_m[0],
                    truth.com_position_m[1],
                    truth.com_position_m[2],
                    e.map(|e| e.com_m),
                    e.map(|e| e.dcm_m),
                    o.desired_cop_m[0],
                    o.desired_cop_m[1],
                    e.and_then(|e| e.cop_m),
                    o.cop_saturated,
                    command.position_rad[3] - truth.joint_positions_rad[3],
                    command.position_rad[4] - truth.joint_positions_rad[4],
                    truth.pelvis_tilt_rad(),
                );
            }
            if let Some(e) = o.estimate {
                let dp =
                    (e.pelvis.translation.vector - Vector3::from(truth.pelvis_position_m)).norm();
                let dc = (Vector3::from(e.com_m) - Vector3::from(truth.com_position_m)).norm();
                let dcv = (Vector3::from(e.com_velocity_m_s)
                    - Vector3::from(truth.com_velocity_m_s))
                .norm();
                let dv = (Vector3::new(e.nu[0], e.nu[1], e.nu[2])
                    - Vector3::from(truth.pelvis_linear_velocity_m_s))
                .norm();
                out.max_pelvis_error_m = out.max_pelvis_error_m.max(dp);
                out.max_com_error_m = out.max_com_error_m.max(dc);
                out.max_com_velocity_error_m_s = out.max_com_velocity_error_m_s.max(dcv);
                out.max_pelvis_velocity_error_m_s = out.max_pelvis_velocity_error_m_s.max(dv);
                sum_pelvis += dp;
                sum_com += dc;
            }
        }
        served.step(&tau);
        let s = served.plant().true_state();
        let d = Vector3::from(s.com_position_m) - c0;
        out.max_com_excursion_m = out.max_com_excursion_m.max(d.xy().norm());
        out.final_com_drift_m = d.xy().norm();
        if s.fallen {
            out.fell = true;
            out.fall_time_s = Some(s.time_s);
            break;
        }
    }
    out.mean_pelvis_error_m = sum_pelvis / ticks as f64;
    out.mean_com_error_m = sum_com / ticks as f64;
    out
}

fn balance_run(seconds: f64, pushes: &[([f64; 3], f64, f64)]) -> Run {
    let model = common::model();
    let mut law = BalanceLaw::device(&model, 1e3).unwrap();
    let run = run_law(&mut law, seconds, pushes, |l| l.last_output().copied());
    assert_eq!(law.start_error(), None);
    run
}

fn pd_run(seconds: f64, pushes: &[([f64; 3], f64, f64)]) -> Run {
    let model = common::model();
    let mut law = device_standing_law(&model, 0.0, 1e3).unwrap();
    run_law(&mut law, seconds, pushes, |_| None)
}

const DIRECTIONS: [(&str, [f64; 3]); 4] = [
    ("front", [1.0, 0.0, 0.0]),
    ("back", [-1.0, 0.0, 0.0]),
    ("left", [0.0, 1.0, 0.0]),
    ("right", [0.0, -1.0, 0.0]),
];

#[test]
fn stands_five_seconds_and_the_estimator_tracks_the_truth() {
    let r = balance_run(5.0, &[]);
    println!("standing 5 s: {r:?}");
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert_eq!(r.fault_ticks, 0);
    assert!(
        r.final_com_drift_m < 0.005,
        "CoM drift {} m",
        r.final_com_drift_m
    );
    // Estimator vs truth: the soles sink 0.4-0.5 mm into the soft contact
    // and the anchor puts them at z = 0, so the position is off by about
    // that much.
    assert!(
        r.max_pelvis_error_m < 2e-3,
        "pelvis {} m",
        r.max_pelvis_error_m
    );
    assert!(r.max_com_error_m < 2e-3, "CoM {} m", r.max_com_error_m);
    assert!(
        r.max_com_velocity_error_m_s < 0.02,
        "CoM vel {} m/s",
        r.max_com_velocity_error_m_s
    );
}

#[test]
fn survives_50_n_pushes_of_0_2_s_in_four_directions() {
    for (name, dir) in DIRECTIONS {
        let force = dir.map(|d| 50.0 * d);
        let r = balance_run(4.0, &[(force, 1.0, 0.2)]);
        println!("balance, 50 N x 0.2 s {name}: {r:?}");
        assert!(!r.fell, "{name}: fell at {:?}", r.fall_time_s);
        assert!(r.max_com_excursion_m > 1e-4, "{name}: the push did nothing");
        assert!(
            r.max_pelvis_error_m < 5e-3,
            "{name}: pelvis estimate {} m",
            r.max_pelvis_error_m
        );
    }
}

/// The push the PD-only law and the balance law survive, by direction:
/// a scan (0.2 s pushes of increasing force), printed, not asserted.
/// `cargo test --test balance_standing -- --ignored --nocapture`.
#[test]
#[ignore = "slow scan, run by hand for the comparison"]
fn push_scan_balance_vs_pd_only() {
    for (name, dir) in DIRECTIONS {
        for force in [50.0, 100.0, 150.0, 200.0, 300.0] {
            let f = dir.map(|d| force * d);
            let pd = pd_run(3.5, &[(f, 0.5, 0.2)]);
            let bal = balance_run(3.5, &[(f, 0.5, 0.2)]);
            println!(
                "{name} {force} N x 0.2 s: PD-only fell {} (excursion {:.1} mm, final {:.1} mm), balance fell {} (excursion {:.1} mm, final {:.1} mm, saturated {} ticks)",
                pd.fell,
                pd.max_com_excursion_m * 1e3,
                pd.final_com_drift_m * 1e3,
                bal.fell,
                bal.max_com_excursion_m * 1e3,
                bal.final_com_drift_m * 1e3,
                bal.saturated_ticks
            );
            if pd.fell && bal.fell {
                break;
            }
        }
    }
}

/// From the scan above (gains chosen before it, from a linear one-mode
/// model): a 200 N x 0.2 s (40 N s) push to the front makes the PD-only
/// standing law fall and the balance law recover. To the back both fall at
/// 200 N (the heel is 7.3 cm behind the ankle); see the report.
#[test]
fn front_push_of_40_ns_fells_pd_only_not_the_balance_law() {
    let push = [([200.0, 0.0, 0.0], 0.5, 0.2)];
    let pd = pd_run(3.5, &push);
    let bal = balance_run(3.5, &push);
    println!("200 N x 0.2 s front: PD-only {pd:?}\nbalance {bal:?}");
    assert!(pd.fell, "PD-only survived");
    assert!(!bal.fell, "balance fell at {:?}", bal.fall_time_s);
}

#[test]
fn the_smallest_and_largest_patients_stand_and_reject_a_50_n_push() {
    // The URDF generator's patients (Winter's tables) at the ends of the
    // range the issue names, the same gains as for 1.75 m / 75 kg.
    for (height_m, mass_kg) in [(1.55, 50.0), (1.95, 110.0)] {
        let urdf = rehab_hal::generate_urdf(&rehab_hal::Patient { height_m, mass_kg }).unwrap();
        let model = rehab_hal::load_model_str(&urdf).unwrap();
        let mut law = BalanceLaw::device(&model, 10.0).unwrap();
        let r = run_law_on(
            &model,
            &common::standing_config(&model),
            &mut law,
            3.0,
            &[([50.0, 0.0, 0.0], 1.0, 0.2)],
            |l| l.last_output().copied(),
        );
        println!("patient {height_m} m / {mass_kg} kg: {r:?}");
        assert!(!r.fell, "{height_m} m / {mass_kg} kg fell: {r:?}");
        assert_eq!(r.fault_ticks, 0);
        assert!(r.max_com_excursion_m < 0.03, "{r:?}");
    }
}

#[test]
fn survives_50_n_pushes_with_sensor_noise_and_a_2_ms_delay() {
    // Noise of the order of the device's sensors (`SensorNoise::DEVICE`,
    // per tick, white); every measurement 2 ticks late.
    let model = common::model();
    let config = rehab_sim::rapier::PlantConfig {
        noise: rehab_sim::rapier::SensorNoise::DEVICE,
        noise_seed: 7,
        sensor_delay_ticks: 2,
        ..common::standing_config(&model)
    };
    for (name, dir) in [("front", [1.0, 0.0, 0.0]), ("back", [-1.0, 0.0, 0.0])] {
        let mut law = BalanceLaw::device(&model, 1e3).unwrap();
        let force = dir.map(|d| 50.0 * d);
        let r = run_law_on(&model, &config, &mut law, 4.0, &[(force, 1.0, 0.2)], |l| {
            l.last_output().copied()
        });
        println!("noise + 2 ms delay, 50 N x 0.2 s {name}: {r:?}");
        assert!(!r.fell, "{name}: fell at {:?}", r.fall_time_s);
        assert_eq!(r.fault_ticks, 0, "{name}");
        assert!(r.max_com_excursion_m < 0.03, "{name}: {r:?}");
        assert!(r.final_com_drift_m < 0.01, "{name}: {r:?}");
    }
}

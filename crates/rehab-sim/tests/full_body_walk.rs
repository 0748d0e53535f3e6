//! The whole-body walk ([`WalkLaw`]: the seed's controller with SoT1/SoT2
//! and the device PD) on the rapier plant, in lockstep in-process (issue 7).
//! `WALK_TRACE=1` prints a trace every 50 ms.

mod common;

use rehab_core::gait::PhaseKind;
use rehab_core::reference::Strategy;
use rehab_core::walking::WalkGains;
use rehab_hal::exec::ControlLaw;
use rehab_hal::msg::{JointCommand, JointState};
use rehab_hal::plant_side::Actuated;
use rehab_hal::walk_law::{InjectedRate, Landing, WalkLaw, WalkPlan};
use rehab_hal::NominalGait;
use rehab_sim::rapier::{joint_pd, FullBodyPlant, PlantConfig, ServedPlant};

/// What a walk measured.
#[derive(Debug, Default)]
struct Run {
    fell: bool,
    fall_time_s: Option<f64>,
    done: bool,
    landings: Vec<Landing>,
    durations_s: Vec<f64>,
    fault_ticks: u64,
    ticks: u64,
}

fn gait() -> NominalGait {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/gait/nominal.csv");
    NominalGait::read_csv(std::path::Path::new(path)).expect("nominal gait")
}

fn run(plan: WalkPlan, gains: WalkGains) -> Run {
    let model = common::model();
    let mut law = WalkLaw::new(&model, &gait(), plan, gains).expect("walk law");
    let stance = *law.stance();
    let config = PlantConfig {
        initial_q_rad: stance.q_rad,
        initial_pelvis_xy_m: stance.pelvis_xy_m,
        initial_pelvis_pitch_rad: stance.pelvis_pitch_rad,
        ..PlantConfig::default()
    };
    let plant = FullBodyPlant::new(&model, &config).expect("plant");
    let dt = plant.config().dt_s;
    let mut served = ServedPlant::new(plant, Vec::new());
    let mut state = JointState::default();
    let mut command = JointCommand::default();
    let mut out = Run::default();
    let trace = std::env::var_os("WALK_TRACE").is_some();
    let limit = (60.0 / dt) as u64;
    for k in 0..limit {
        served.measure(&mut state);
        state.sequence = k + 1;
        if k == 0 {
            law.start(&state);
            assert_eq!(law.start_error(), None);
        }
        let step = law.step(&state, &mut command);
        let measured = served.plant().state();
        let tau = joint_pd(
            &command.kp_nm_rad,
            &command.kd_nm_s_rad,
            &command.position_rad,
            &command.velocity_rad_s,
            &measured,
        );
        let truth = served.plant().true_state().clone();
        if trace && k % 50 == 0 {
            let t = law.telemetry().copied().unwrap_or_default();
            let o = law.last_output();
            println!(
                "t {:.3} {:?} step {} sigma {:.3}/{:.3} com ({:.3} {:.3} {:.3}) ref ({:.3} {:.3}) u_d ({:.3} {:.3}) cop {:?} fz {:.0}/{:.0} tilt {:.3} fault {:?}",
                truth.time_s,
                t.phase,
                t.step,
                t.sigma,
                t.path_length,
                truth.com_position_m[0],
                truth.com_position_m[1],
                truth.com_position_m[2],
                t.reference_state[0],
                t.reference_state[1],
                t.desired_cop[0],
                t.desired_cop[1],
                o.and_then(|o| o.estimate).and_then(|e| e.cop_m),
                truth.feet[0].normal_force_n,
                truth.feet[1].normal_force_n,
                truth.pelvis_tilt_rad(),
                o.and_then(|o| o.fault),
            );
        }
        served.step(&tau);
        out.ticks += 1;
        if served.fallen() {
            out.fell = true;
            out.fall_time_s = Some(truth.time_s);
            break;
        }
        if step == rehab_hal::exec::LawStep::Finished {
            out.done = true;
            break;
        }
    }
    out.landings = law.landings().to_vec();
    out.durations_s = law.single_support_durations_s().to_vec();
    out.fault_ticks = law.fault_ticks();
    let _ = PhaseKind::Single;
    out
}

#[test]
fn nominal_ten_steps_op() {
    let r = run(
        WalkPlan {
            steps: 10,
            strategy: Strategy::OnlinePlanning,
            rate: Some(InjectedRate::NOMINAL),
            hold_s: 1.0,
        },
        WalkGains::default(),
    );
    println!("{r:#?}");
    assert!(!r.fell, "fell at {:?}", r.fall_time_s);
    assert!(r.done);
    assert_eq!(r.landings.len(), 10);
}

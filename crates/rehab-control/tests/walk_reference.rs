//! The reference of the whole-body walk's controller ([`walk_controller`]:
//! the committed gait, staggered stance, continuous double-support CoP),
//! run on an ideal LIP whose CoP is the desired one: `u*` never jumps, the
//! desired CoP stays on the feet, and the walk ends at rest.
use std::path::Path;

use rehab_control::walk_law::{walk_controller, InjectedRate, WalkPlan};
use rehab_core::controller::{Commands, Sensors, Telemetry};
use rehab_core::gait::PhaseKind;
use rehab_core::kinematics::{mirror_leg, LEG_JOINTS};
use rehab_core::lip::LipState;
use rehab_core::reference::Strategy;
use rehab_hal::NominalGait;

fn gait() -> NominalGait {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    NominalGait::read_csv(&root.join("assets/gait/nominal.csv")).unwrap()
}

/// Runs `steps` steps at rate 1 and returns every tick's telemetry and the
/// final LIP state (world).
fn run(steps: usize) -> (Vec<Telemetry>, LipState, [f64; 2]) {
    let plan = WalkPlan {
        steps,
        strategy: Strategy::OnlinePlanning,
        rate: Some(InjectedRate::NOMINAL),
        hold_s: 0.0,
        ..WalkPlan::default()
    };
    let mut ctrl = walk_controller(&gait(), &plan).unwrap();
    let dt = ctrl.params().dt_s;
    let omega = ctrl.cycle().omega;
    let first = ctrl.schedule().phases()[0];
    let rest = first.to_world(first.initial.com());
    let mut x = LipState::from_array([rest[0], rest[1], 0.0, 0.0]);
    let start = ctrl.path().point(0.0);
    let mut s = Sensors {
        injected_rate: 1.0,
        ..Sensors::default()
    };
    s.q[..LEG_JOINTS].copy_from_slice(&start);
    s.q[LEG_JOINTS..].copy_from_slice(&mirror_leg(&start));
    let mut cmd = Commands::default();
    let mut log = Vec::new();
    while !ctrl.is_done() && log.len() < 100_000 {
        s.com = x.com();
        s.com_velocity = x.com_velocity();
        ctrl.tick(&s, &mut cmd);
        log.push(*ctrl.telemetry());
        x = x.advance(cmd.desired_cop, omega, dt);
        s.cop = cmd.desired_cop;
    }
    assert!(ctrl.is_done());
    let last = *ctrl.schedule().phases().last().unwrap();
    (log, x, last.to_world(last.terminal.com()))
}

#[test]
fn the_reference_cop_of_the_walk_law_is_continuous_and_the_walk_ends_at_rest() {
    let (log, x, goal) = run(4);
    let mut worst = (0.0, 0.0);
    for w in log.windows(2) {
        let d = (w[1].reference_cop[0] - w[0].reference_cop[0])
            .hypot(w[1].reference_cop[1] - w[0].reference_cop[1]);
        if d > worst.0 {
            worst = (d, w[1].time_s);
        }
    }
    // The planned CoP jumps by the half step width, 8.6 cm, at each lift-off;
    // blended, it moves by at most a few millimetres a tick.
    assert!(
        worst.0 < 0.006,
        "u* jumps by {} m at {} s",
        worst.0,
        worst.1
    );
    for t in &log {
        assert_eq!(
            t.flags & rehab_core::controller::flags::PLANNER_FALLBACK,
            0,
            "{t:?}"
        );
        if t.phase == Some(PhaseKind::Single) {
            assert!(t.reference_cop_excess_m <= 1e-9, "{t:?}");
        }
    }
    let c = x.com();
    assert!(
        (c[0] - goal[0]).hypot(c[1] - goal[1]) < 0.01,
        "{c:?} vs {goal:?}"
    );
}

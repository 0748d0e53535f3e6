//! Closed loop on the reduced plant: the checks of the controller's issue.
use rehab_core::reference::Strategy;
use rehab_sim::lip::{run_walk, Patient, SquareWave, WalkConfig};

fn walk(strategy: Strategy, patient: Patient) -> rehab_sim::lip::WalkReport {
    run_walk(&WalkConfig { steps: 10, strategy, patient, ..WalkConfig::default() }).unwrap()
}

#[test]
fn nominal_ten_steps() {
    for strategy in [Strategy::OnlinePlanning, Strategy::TimeRescaling] {
        let r = walk(strategy, Patient::Nominal);
        assert!(!r.fell(), "{strategy:?}: {:?}", r.fall);
        assert_eq!(r.steps_completed, 10);
        assert_eq!(r.max_cop_excess_m, 0.0, "{strategy:?}");
        for s in &r.steps {
            assert!(s.end_state_error < 1e-3, "{strategy:?} step {}: {}", s.step, s.end_state_error);
            assert!((s.duration_s - 0.95).abs() < 2e-3, "{strategy:?} step {}: {}", s.step, s.duration_s);
        }
        assert_eq!(r.fallback_ticks, 0);
    }
}

#[test]
fn sixty_percent_tr_leaves_the_polygon_op_does_not() {
    let wave = Patient::Injected(SquareWave { level: 0.6, start_s: 0.0, length_s: 10.0 });
    let tr = walk(Strategy::TimeRescaling, wave.clone());
    let op = walk(Strategy::OnlinePlanning, wave);
    println!("TR excess {:.4} m, OP excess {:.4} m", tr.max_cop_excess_m, op.max_cop_excess_m);
    assert!(tr.max_cop_excess_m > 1e-3, "TR reference CoP stays inside: {}", tr.max_cop_excess_m);
    assert_eq!(op.max_cop_excess_m, 0.0);
    assert!(!op.fell(), "{:?}", op.fall);
    for s in &op.steps {
        assert!(s.end_state_error < 1e-3, "OP step {}: {}", s.step, s.end_state_error);
    }
    // OP slows the steps down as asked: single supports about 1/0.6 longer.
    let mid = &op.steps[4];
    assert!(mid.duration_s > 1.3 * 0.95, "{}", mid.duration_s);
}

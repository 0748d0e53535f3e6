//! Arbitrary sensor input (NaN, infinities, jumps) never panics the
//! controller: it flags a fallback and keeps its outputs finite.
use proptest::prelude::*;
use rehab_core::controller::{flags, Commands, Controller, ControllerParams, Mode, Sensors};
use rehab_core::gait::{periodic_cycle, GaitParams};
use rehab_sim::lip::synthetic_swing;

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1.0..1.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
    ]
}

fn sensors() -> impl Strategy<Value = Sensors> {
    (
        prop::array::uniform12(number()),
        prop::array::uniform12(number()),
        prop::array::uniform4(number()),
        prop::array::uniform3(number()),
    )
        .prop_map(|(q, q_dot, c, extra)| Sensors {
            q,
            q_dot,
            com: [c[0], c[1]],
            com_velocity: [c[2], c[3]],
            cop: [extra[0], extra[1]],
            injected_rate: extra[2],
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn hostile_sequences(seq in prop::collection::vec(sensors(), 1..400)) {
        let cycle = periodic_cycle(&GaitParams::default()).unwrap();
        let swing = synthetic_swing(0.95, 0.01);
        let mut ctrl = Controller::new(&cycle, 3, &swing, 0.01, ControllerParams::default()).unwrap();
        let mut cmd = Commands::default();
        // Walk a while on sane input so every phase kind is reached, then feed garbage.
        let sane = Sensors { injected_rate: 1.0, ..Sensors::default() };
        for _ in 0..1300 {
            ctrl.tick(&sane, &mut cmd);
        }
        for s in &seq {
            ctrl.tick(s, &mut cmd);
            let t = ctrl.telemetry();
            prop_assert!(cmd.desired_cop.iter().all(|v| v.is_finite()), "{:?} from {:?}", cmd.desired_cop, s);
            prop_assert!(cmd.torque.iter().all(|v| v.is_finite()));
            let bad = !(s.q.iter().chain(&s.q_dot).chain(&s.com).chain(&s.com_velocity).all(|v| v.is_finite()));
            if bad && cmd.mode != Mode::Stand {
                prop_assert!(t.flags & flags::SENSOR_FAULT != 0);
                prop_assert_eq!(cmd.mode, Mode::Hold);
            }
            prop_assert!(t.reference_state.iter().all(|v| v.is_finite()));
        }
    }
}

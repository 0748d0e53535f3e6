//! Property tests of the planner (Problem 1): the contracts of a plan on
//! random physical problems, and no panic on arbitrary numbers.
use proptest::prelude::*;
use rehab_core::lip::LipState;
use rehab_core::planner::{feasible_durations, plan, PlanError, StepProblem};
use rehab_core::polygon::SupportPolygon;

/// Physical problems around a single-support step: CoM within a few
/// decimetres of the foot, velocities up to 0.6 m/s, feet-sized boxes.
fn physical() -> impl Strategy<Value = StepProblem> {
    (
        prop::array::uniform4(-0.25..0.25f64),
        prop::array::uniform4(-0.25..0.25f64),
        prop::array::uniform2(0.02..0.2f64),
        prop::array::uniform2(0.02..0.2f64),
        2.5..4.0f64,
        0.01..3.0f64,
        prop::array::uniform2(0.0..2.0f64),
    )
        .prop_map(|(a, b, lo, hi, omega, target, bounds)| StepProblem {
            initial: LipState::from_array([a[0], a[1], 2.0 * a[2], 2.0 * a[3]]),
            terminal: LipState::from_array([b[0], b[1], 2.0 * b[2], 2.0 * b[3]]),
            omega,
            polygon: SupportPolygon::new([-lo[0], -lo[1]], [hi[0], hi[1]]),
            target_duration: target,
            duration_bounds: if bounds[0] < 1.0 {
                [0.0, f64::INFINITY]
            } else {
                [bounds[1].min(bounds[0]), bounds[0].max(bounds[1])]
            },
        })
}

/// A problem feasible by construction: xf is where a CoP held inside the box
/// takes the LIP in `t` seconds.
fn feasible_by_construction() -> impl Strategy<Value = (StepProblem, f64)> {
    (
        physical(),
        prop::array::uniform3(0.0..1.0f64),
        prop::array::uniform3(0.0..1.0f64),
        0.2..2.0f64,
    )
        .prop_map(|(mut p, fx, fy, t)| {
            let box_ = p.polygon;
            let mut x = p.initial;
            for k in 0..3 {
                let cop = [
                    box_.min[0] + fx[k] * box_.width(0),
                    box_.min[1] + fy[k] * box_.width(1),
                ];
                x = x.advance(cop, p.omega, t / 3.0);
            }
            p.terminal = x;
            p.duration_bounds = [0.0, f64::INFINITY];
            (p, t)
        })
        // The LIP diverges: keep the end states a step could have.
        .prop_filter("end state within 1 m, 2 m/s", |(p, _)| {
            let x = p.terminal.to_array();
            x[0].abs() < 1.0 && x[1].abs() < 1.0 && x[2].abs() < 2.0 && x[3].abs() < 2.0
        })
}

fn check_plan(p: &StepProblem) -> Result<(), TestCaseError> {
    let Ok(plan) = plan(p) else { return Ok(()) };
    let t = plan.duration();
    prop_assert!(t.is_finite() && t >= p.duration_bounds[0] && t <= p.duration_bounds[1]);
    // T^opt is in the feasible set and nothing in the set is nearer T^t.
    let set = plan.allowed_durations();
    prop_assert!(set.contains(t));
    let d = (t - p
        .target_duration
        .clamp(p.duration_bounds[0], p.duration_bounds[1]))
    .abs();
    for i in set.as_slice() {
        prop_assert!(i.distance(p.target_duration) >= d - 1e-12);
    }
    // The CoP stays inside, the reference joins x0 to xf.
    for j in 0..=100 {
        let u = plan.cop(t * j as f64 / 100.0);
        prop_assert!(
            p.polygon.excess(u) <= 1e-12,
            "cop {u:?} outside {:?}",
            p.polygon
        );
    }
    let scale = 1e-6;
    let (end, xf) = (plan.state(t).to_array(), p.terminal.to_array());
    let (start, x0) = (plan.state(0.0).to_array(), p.initial.to_array());
    for k in 0..4 {
        prop_assert!(
            (end[k] - xf[k]).abs() < scale,
            "x*(T) {end:?} vs {xf:?} ({:?})",
            plan.axis(k % 2).method()
        );
        prop_assert!(
            (start[k] - x0[k]).abs() < scale,
            "x*(0) {start:?} vs {x0:?} ({:?})",
            plan.axis(k % 2).method()
        );
    }
    prop_assert!(plan.energy().is_finite() && plan.energy() >= 0.0);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_problems_keep_the_contracts(p in physical()) {
        check_plan(&p)?;
    }

    #[test]
    fn constructed_duration_is_feasible((p, t) in feasible_by_construction()) {
        let set = feasible_durations(&p).unwrap();
        prop_assert!(set.contains(t) || set.as_slice().iter().any(|i| i.distance(t) < 1e-9 * (1.0 + t)),
            "{t} not in {:?}", set.as_slice());
        let mut q = p;
        q.target_duration = t;
        let plan = plan(&q).unwrap();
        prop_assert!((plan.duration() - t).abs() < 1e-9 * (1.0 + t));
        check_plan(&q)?;
    }
}

fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MIN_POSITIVE / 4.0),
        Just(1e300),
        Just(-1e300),
        Just(0.0),
        -1.0..1.0f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_numbers_never_panic(v in prop::array::uniform12(any_number()), w in prop::array::uniform4(any_number())) {
        let p = StepProblem {
            initial: LipState::from_array([v[0], v[1], v[2], v[3]]),
            terminal: LipState::from_array([v[4], v[5], v[6], v[7]]),
            omega: v[8],
            polygon: SupportPolygon::new([v[9], v[10]], [v[11], w[0]]),
            target_duration: w[1],
            duration_bounds: [w[2], w[3]],
        };
        match plan(&p) {
            Ok(plan) => {
                prop_assert!(plan.duration().is_finite());
                prop_assert!(!plan.energy().is_nan());
                let t = plan.duration();
                for s in [0.0, 0.5 * t, t] {
                    prop_assert!(plan.cop(s).iter().all(|x| x.is_finite()));
                    prop_assert!(plan.state(s).to_array().iter().all(|x| !x.is_nan()));
                }
            }
            Err(PlanError::Infeasible { least_infeasible_duration }) => {
                prop_assert!(least_infeasible_duration.is_finite());
            }
            Err(_) => {}
        }
    }
}

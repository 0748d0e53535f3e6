//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
//! Golden vectors of the planner (derived independently; w = 3.3 unless noted) and the
//! planner's contracts on them.
use super::*;

const W: f64 = 3.3;
const INF: f64 = f64::INFINITY;

/// A 2-D problem from one real axis; the other axis idles at rest at 0 in
/// `[-0.05, 0.05]` (feasible at every duration, zero energy).
fn one_axis(
    axis: usize,
    x0: (f64, f64),
    xf: (f64, f64),
    lo: f64,
    hi: f64,
    target: f64,
) -> StepProblem {
    let mut a = [0.0; 4];
    let mut b = [0.0; 4];
    a[axis] = x0.0;
    a[axis + 2] = x0.1;
    b[axis] = xf.0;
    b[axis + 2] = xf.1;
    let mut min = [-0.05, -0.05];
    let mut max = [0.05, 0.05];
    min[axis] = lo;
    max[axis] = hi;
    StepProblem {
        initial: LipState::from_array(a),
        terminal: LipState::from_array(b),
        omega: W,
        polygon: SupportPolygon::new(min, max),
        target_duration: target,
        duration_bounds: [0.0, INF],
    }
}

fn at(mut p: StepProblem, t: f64) -> StepPlan {
    p.target_duration = t;
    p.duration_bounds = [t, t];
    plan(&p).unwrap()
}

fn tv1(target: f64) -> StepProblem {
    one_axis(0, (-0.05, 0.30), (0.10, 0.30), -0.10, 0.15, target)
}

fn tv2(target: f64) -> StepProblem {
    one_axis(1, (0.06, -0.12), (0.06, 0.12), -0.05, 0.05, target)
}

fn tv3(target: f64) -> StepProblem {
    StepProblem {
        initial: LipState::from_array([-0.05, 0.06, 0.30, -0.12]),
        terminal: LipState::from_array([0.10, 0.06, 0.30, 0.12]),
        omega: W,
        polygon: SupportPolygon::new([-0.10, -0.05], [0.15, 0.05]),
        target_duration: target,
        duration_bounds: [0.0, INF],
    }
}

fn tv4(target: f64) -> StepProblem {
    one_axis(0, (-0.05, 0.40), (0.05, 0.40), -0.10, 0.15, target)
}

fn tv5(target: f64) -> StepProblem {
    one_axis(0, (-0.05, 0.0), (0.05, 0.0), -0.10, 0.15, target)
}

fn tv6(target: f64) -> StepProblem {
    StepProblem {
        initial: LipState::from_array([0.903, 0.2065, -0.764, -0.0925]),
        terminal: LipState::from_array([0.1975, -0.122, -0.6925, -0.772]),
        omega: 1.0,
        polygon: SupportPolygon::new([0.0, 0.0], [1.0, 1.0]),
        target_duration: target,
        duration_bounds: [0.0, INF],
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn assert_set(p: &StepProblem, want: &[(f64, f64)]) {
    let s = feasible_durations(p).unwrap();
    let got = s.as_slice();
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(close(g.lo, w.0, 1e-9), "{got:?} vs {want:?}");
        assert!(
            (g.hi.is_infinite() && w.1.is_infinite()) || close(g.hi, w.1, 1e-9),
            "{got:?} vs {want:?}"
        );
    }
}

/// The reference reaches xf at T and starts at x0, and the CoP stays inside.
fn assert_consistent(p: &StepProblem, plan: &StepPlan) {
    let t = plan.duration();
    let (a, b) = (plan.state(0.0).to_array(), p.initial.to_array());
    for k in 0..4 {
        assert!((a[k] - b[k]).abs() < 1e-8, "x*(0) {a:?} vs x0 {b:?}");
    }
    let (a, b) = (plan.state(t).to_array(), p.terminal.to_array());
    for k in 0..4 {
        assert!((a[k] - b[k]).abs() < 1e-8, "x*(T) {a:?} vs xf {b:?}");
    }
    for j in 0..=200 {
        assert!(p.polygon.contains(plan.cop(t * j as f64 / 200.0)));
    }
}

#[test]
fn tv1_feasible_set_and_energies() {
    assert_set(&tv1(0.6), &[(0.3969278868, INF)]);
    let p = at(tv1(0.6), 0.6);
    let x = p.axis(0);
    assert_eq!(x.method(), Method::Newton);
    assert_eq!(x.segments().len(), 1);
    assert_eq!(x.segments()[0].kind, SegmentKind::Free);
    assert!(
        close(x.multipliers()[0], -0.004024345632, 1e-8),
        "{:?}",
        x.multipliers()
    );
    assert!(close(x.multipliers()[1], 0.06044483418, 1e-8));
    assert!(close(p.energy(), 5.051241108e-4, 1e-8), "{}", p.energy());
    assert!(close(x.cop(0.0), 0.004321226524, 1e-8));
    assert!(close(x.cop(0.3), 0.02096453844, 1e-8));
    assert!(close(x.cop(0.6), 0.05988919585, 1e-8));
    assert_consistent(&tv1(0.6), &p);

    let p = at(tv1(0.45), 0.45);
    let s = p.axis(0).segments();
    assert_eq!(s.len(), 2, "{s:?}");
    assert_eq!(
        (s[0].kind, s[1].kind),
        (SegmentKind::Free, SegmentKind::Max)
    );
    assert!(close(s[0].end, 0.4489566333, 1e-8));
    assert!(close(p.energy(), 2.341917288e-3, 1e-8));
    assert!(close(p.cop(0.0)[0], -0.09221284579, 1e-8));
    assert_consistent(&tv1(0.45), &p);

    assert!(close(at(tv1(1.2), 1.2).energy(), 8.655972942e-4, 1e-8));

    let p = plan(&tv1(0.2)).unwrap();
    assert!(close(p.duration(), 0.3969278868, 1e-9));
    let x = p.axis(0);
    assert_eq!(x.method(), Method::BangBang);
    let s = x.segments();
    assert_eq!((s[0].kind, s[1].kind), (SegmentKind::Min, SegmentKind::Max));
    assert!(close(s[0].end, 0.1984639434, 1e-8), "{s:?}");
    assert!(close(p.energy(), 6.450078160e-3, 1e-8));
    assert_consistent(&tv1(0.2), &p);
}

#[test]
fn tv2_symmetric_multipliers() {
    assert_set(&tv2(0.6), &[(0.2081682455, INF)]);
    for (t, mu, j) in [
        (0.6, 0.01352565331, 8.469116396e-5),
        (1.0, 0.03233664956, 3.935697049e-4),
    ] {
        let p = at(tv2(t), t);
        let m = p.axis(1).multipliers();
        assert!(close(m[0], mu, 1e-8) && close(m[1], mu, 1e-8), "{m:?}");
        assert!(close(p.energy(), j, 1e-8));
        assert_consistent(&tv2(t), &p);
    }
}

#[test]
fn tv3_two_axes() {
    assert_set(&tv3(0.6), &[(0.3969278868, INF)]);
    assert_eq!(plan(&tv3(0.6)).unwrap().duration(), 0.6);
    assert_eq!(plan(&tv3(2.0)).unwrap().duration(), 2.0);
    let p = plan(&tv3(0.3)).unwrap();
    assert!(close(p.duration(), 0.3969278868, 1e-9));
    assert!(!p.grants_target());
    let s = p.axis(0).segments();
    assert_eq!((s[0].kind, s[1].kind), (SegmentKind::Min, SegmentKind::Max));
    assert!(close(s[0].end, 0.1984639434, 1e-8));
    let y = p.axis(1);
    assert_eq!(y.method(), Method::Newton);
    assert!(
        close(y.multipliers()[0], -0.002898261175, 1e-8),
        "{:?}",
        y.multipliers()
    );
    assert!(close(y.multipliers()[1], -0.002898261175, 1e-8));
    assert!(close(y.energy(), 4.159559566e-6, 1e-8));
    assert_consistent(&tv3(0.3), &p);
}

#[test]
fn tv4_gap() {
    assert_set(
        &tv4(0.3),
        &[(0.2214641766, 0.4619816128), (0.6435606244, INF)],
    );
    for (tt, want) in [
        (0.3, 0.3),
        (0.55, 0.4619816128),
        (0.56, 0.6435606244),
        (0.1, 0.2214641766),
        (5.0, 5.0),
    ] {
        let p = plan(&tv4(tt)).unwrap();
        assert!(close(p.duration(), want, 1e-9), "{tt} -> {}", p.duration());
        assert_consistent(&tv4(tt), &p);
    }
    let p = at(tv4(0.8), 0.8);
    let s = p.axis(0).segments();
    assert_eq!(s.len(), 3, "{s:?}");
    assert_eq!(
        [s[0].kind, s[1].kind, s[2].kind],
        [SegmentKind::Max, SegmentKind::Free, SegmentKind::Min]
    );
    assert!(
        close(s[0].end, 0.1212621106, 1e-8) && close(s[1].end, 0.4924233509, 1e-8),
        "{s:?}"
    );
    assert!(close(p.energy(), 7.830365510e-3, 1e-8));
}

#[test]
fn tv5_rest_to_rest() {
    assert_set(&tv5(1.0), &[(0.6946762635, INF)]);
    let p = at(tv5(0.7247), 0.7247);
    let s = p.axis(0).segments();
    assert_eq!(
        [s[0].kind, s[1].kind, s[2].kind],
        [SegmentKind::Min, SegmentKind::Free, SegmentKind::Max]
    );
    assert!(
        close(s[0].end, 0.301109888, 1e-7) && close(s[1].end, 0.5922339676, 1e-8),
        "{s:?}"
    );
    assert!(close(p.energy(), 7.620105270e-3, 1e-8));
    assert!(close(at(tv5(1.5), 1.5).energy(), 3.305792238e-3, 1e-8));
}

#[test]
fn tv6_three_intervals() {
    assert_set(
        &tv6(1.0),
        &[
            (0.8976161147, 1.200704277),
            (1.452053967, 1.543806112),
            (3.549901958, INF),
        ],
    );
    for (tt, want) in [(1.3, 1.200704277), (2.5, 1.543806112), (1.0, 1.0)] {
        let p = plan(&tv6(tt)).unwrap();
        assert!(close(p.duration(), want, 1e-9), "{tt} -> {}", p.duration());
        assert_consistent(&tv6(tt), &p);
    }
}

#[test]
fn tv7_edges() {
    let rest = one_axis(0, (0.02, 0.0), (0.02, 0.0), -0.10, 0.15, 1.0);
    assert_set(&rest, &[(0.0, INF)]);
    let same = one_axis(0, (0.0, 0.3), (0.0, 0.3), -0.10, 0.15, 1.0);
    assert_set(&same, &[(0.0, 0.0), (1.348443938, INF)]);
    let none = one_axis(0, (0.1, 0.5), (0.12, 0.0), -0.10, 0.15, 1.0);
    assert_set(&none, &[]);
    match plan(&none) {
        Err(PlanError::Infeasible {
            least_infeasible_duration,
        }) => assert!(least_infeasible_duration.is_finite() && least_infeasible_duration >= 0.0),
        other => panic!("{other:?}"),
    }
    let tiny = one_axis(0, (0.0, 0.3), (3e-5, 0.3), -0.10, 0.15, 1.0);
    assert_set(
        &tiny,
        &[(9.998911273e-5, 1.000108938e-4), (1.347393188, INF)],
    );
    let p = plan(&tv1(300.0)).unwrap();
    assert_eq!(p.duration(), 300.0);
    assert!(p.energy().is_finite());
    assert!(p.state(300.0).to_array().iter().all(|v| v.is_finite()));
}

#[test]
fn bounds_clip_the_choice() {
    let mut p = tv4(0.55);
    p.duration_bounds = [0.0, 0.4];
    assert!(close(plan(&p).unwrap().duration(), 0.4, 1e-12));
    p.duration_bounds = [0.5, 0.6];
    assert!(matches!(plan(&p), Err(PlanError::Infeasible { .. })));
}

#[test]
fn invalid_input_is_typed() {
    let mut p = tv1(0.6);
    p.omega = 0.0;
    assert_eq!(plan(&p), Err(PlanError::NonPositiveOmega));
    let mut p = tv1(0.6);
    p.initial.axes[0].v = f64::NAN;
    assert_eq!(
        plan(&p),
        Err(PlanError::NonFinite {
            field: Field::Initial
        })
    );
    let mut p = tv1(0.6);
    p.polygon.max[1] = p.polygon.min[1];
    assert_eq!(plan(&p), Err(PlanError::EmptyPolygon));
    let mut p = tv1(0.6);
    p.duration_bounds = [1.0, 0.5];
    assert_eq!(plan(&p), Err(PlanError::InvalidDurationBounds));
    let mut p = tv1(0.6);
    p.target_duration = f64::INFINITY;
    assert_eq!(
        plan(&p),
        Err(PlanError::NonFinite {
            field: Field::TargetDuration
        })
    );
}

#[test]
fn warm_start_agrees_with_cold_over_a_step() {
    // Replan TV3 every millisecond from the previous reference state.
    let dt = 0.001;
    let mut planner = Planner::new();
    let mut problem = tv3(0.8);
    let mut warm_evals = 0usize;
    let mut n = 0usize;
    while problem.target_duration > 0.05 {
        let warm = planner.plan(&problem, dt).unwrap();
        let cold = plan(&problem).unwrap();
        assert!(close(warm.duration(), cold.duration(), 1e-12));
        assert!(
            close(warm.energy(), cold.energy(), 1e-7),
            "{} vs {}",
            warm.energy(),
            cold.energy()
        );
        warm_evals += warm.axis(0).evaluations() as usize + warm.axis(1).evaluations() as usize;
        n += 1;
        problem.initial = warm.state(dt);
        problem.target_duration = warm.duration() - dt;
    }
    // Warm starts converge in about one evaluation per axis.
    assert!(
        warm_evals < 4 * n,
        "{warm_evals} evaluations over {n} ticks"
    );
}

/// A patient's target can jump between ticks (Eq. 5 read on a real leg went
/// from 1.15 to 0.30 of the nominal rate in one millisecond on the rapier
/// plant). The previous plan's multipliers, shifted to a duration seconds
/// away, are a poor start: the warm-started plan must still meet its
/// boundary conditions, as a cold one does.
#[test]
fn a_target_that_jumps_still_plans_exactly() {
    let dt = 0.001;
    let mut worst: f64 = 0.0;
    let mut cases = 0usize;
    for first in [0.5, 0.7, 0.8, 1.0] {
        for second in [0.2, 0.4, 0.9, 1.5, 2.0, 2.6, 3.5, 5.0] {
            let mut planner = Planner::new();
            let mut problem = tv3(first);
            let Ok(p) = planner.plan(&problem, dt) else {
                continue;
            };
            problem.initial = p.state(dt);
            problem.target_duration = second;
            let Ok(warm) = planner.plan(&problem, dt) else {
                continue;
            };
            let cold = plan(&problem).unwrap();
            assert!(close(warm.duration(), cold.duration(), 1e-12));
            worst = worst.max(warm.residual());
            cases += 1;
        }
    }
    assert!(cases > 20, "{cases}");
    assert!(worst < 1e-9, "worst residual {worst} m");
}

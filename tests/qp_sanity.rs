//! Sanity tests of the Clarabel QP oracle of Problem 1 (seed paper, section
//! III-B) against the planner's golden vectors, the exact LIP
//! transition of `rehab_core::lip`, and its own discretisation.
mod common;

use common::qp::{generic_plan, min_energy_qp, qp_feasible, random_case, CaseKind, QpFailure};
use rehab_core::lip::LipState;
use std::time::Instant;

const W: f64 = 3.3;

/// A one-axis golden vector on X, with Y at rest at 0 in a box around 0.
struct AxisX {
    x0: [f64; 4],
    xf: [f64; 4],
    min: [f64; 2],
    max: [f64; 2],
}

fn tv1() -> AxisX {
    AxisX {
        x0: [-0.05, 0.0, 0.30, 0.0],
        xf: [0.10, 0.0, 0.30, 0.0],
        min: [-0.10, -0.05],
        max: [0.15, 0.05],
    }
}

fn tv5() -> AxisX {
    AxisX {
        x0: [-0.05, 0.0, 0.0, 0.0],
        xf: [0.05, 0.0, 0.0, 0.0],
        min: [-0.10, -0.05],
        max: [0.15, 0.05],
    }
}

/// TV2 lives on Y; X at rest at 0 in [-0.1, 0.1].
fn tv2() -> AxisX {
    AxisX {
        x0: [0.0, 0.06, 0.0, -0.12],
        xf: [0.0, 0.06, 0.0, 0.12],
        min: [-0.10, -0.05],
        max: [0.10, 0.05],
    }
}

fn energy(v: &AxisX, t: f64, n: usize) -> f64 {
    min_energy_qp(v.x0, v.xf, W, v.min, v.max, t, n)
        .unwrap_or_else(|e| panic!("QP failed at T={t}: {e:?}"))
        .energy
}

/// The discretised optimum lies above the exact one (restricted control),
/// and within 0.1 % of it for n = 2000.
fn check_energy(v: &AxisX, t: f64, exact: f64) {
    let j = energy(v, t, 2000);
    let rel = (j - exact) / exact;
    eprintln!("T={t}: J_qp(n=2000)={j:.10e}, exact {exact:.10e}, rel {rel:.3e}");
    assert!(
        (-1e-7..1e-3).contains(&rel),
        "T={t}: J_qp={j:.10e}, J_exact={exact:.10e}, rel={rel:.3e}"
    );
}

#[test]
fn tv1_energy_at_0_6() {
    check_energy(&tv1(), 0.6, 5.051241108e-4);
}

#[test]
fn tv1_energy_at_0_45_partly_saturated() {
    check_energy(&tv1(), 0.45, 2.341917288e-3);
}

#[test]
fn tv2_energy_at_0_6_on_y() {
    check_energy(&tv2(), 0.6, 8.469116396e-5);
}

#[test]
fn tv5_energy_at_1_5() {
    check_energy(&tv5(), 1.5, 3.305792238e-3);
}

#[test]
fn tv1_feasibility_boundary() {
    // Exact boundary 0.3969278868: infeasible just below, feasible just above.
    let v = tv1();
    let r = min_energy_qp(v.x0, v.xf, W, v.min, v.max, 0.39, 2000);
    assert!(
        matches!(r, Err(QpFailure::PrimalInfeasible { .. })),
        "T=0.39 should be primal infeasible: {:?}",
        r.map(|s| s.energy)
    );
    assert!(qp_feasible(v.x0, v.xf, W, v.min, v.max, 0.40, 2000));
    assert!(!qp_feasible(v.x0, v.xf, W, v.min, v.max, 0.3969, 2000));
    assert!(qp_feasible(v.x0, v.xf, W, v.min, v.max, 0.3970, 2000));
}

#[test]
fn empty_feasible_set_is_infeasible_everywhere() {
    // TV7: x0=(0.1,0.5), xf=(0.12,0) on X, box [-0.10,0.15]: empty set.
    let (x0, xf) = ([0.1, 0.0, 0.5, 0.0], [0.12, 0.0, 0.0, 0.0]);
    for t in [0.1, 0.3, 0.7, 1.5, 3.0] {
        let r = min_energy_qp(x0, xf, W, [-0.10, -0.05], [0.15, 0.05], t, 300);
        assert!(
            matches!(r, Err(QpFailure::PrimalInfeasible { .. })),
            "T={t}: {:?}",
            r.map(|s| s.energy)
        );
    }
}

#[test]
fn solution_reaches_terminal_state_under_exact_dynamics() {
    // Replay the QP's CoP through rehab_core's exact LIP transition (an
    // implementation independent of the condensed constraint rows).
    for (v, t) in [(tv1(), 0.45), (tv5(), 0.7247), (tv2(), 1.0), (tv1(), 1.2)] {
        let n = 400;
        let s = min_energy_qp(v.x0, v.xf, W, v.min, v.max, t, n).unwrap();
        let h = t / n as f64;
        let mut x = LipState::from_array(v.x0);
        for u in &s.cop {
            assert!(
                (0..2).all(|a| u[a] >= v.min[a] - 1e-9 && u[a] <= v.max[a] + 1e-9),
                "CoP {u:?} outside the box"
            );
            x = x.advance(*u, W, h);
        }
        let xf = LipState::from_array(v.xf);
        // A moment error d becomes a terminal DCM error d/E: scale the tolerance.
        let tol = 1e-8 * (W * t).exp();
        for a in 0..2 {
            let (got, want) = (x.axes[a], xf.axes[a]);
            assert!(
                (got.dcm(W) - want.dcm(W)).abs() < tol && (got.zeta(W) - want.zeta(W)).abs() < 1e-8,
                "T={t} axis {a}: reached {got:?}, wanted {want:?}"
            );
        }
    }
}

#[test]
fn refining_the_grid_never_raises_the_energy() {
    // The 2n-grid contains every n-grid control, so J(2n) <= J(n).
    let v = tv1();
    let (j1, j2) = (energy(&v, 0.45, 250), energy(&v, 0.45, 500));
    assert!(j2 <= j1 * (1.0 + 1e-9), "J(250)={j1:.10e} J(500)={j2:.10e}");
    let exact = 2.341917288e-3;
    assert!(j1 - exact > j2 - exact - 1e-12);
}

#[test]
fn generic_plan_finds_boundaries_of_golden_vectors() {
    let v = tv1();
    // TV1 / TV3: Tt=0.3 -> 0.3969278868 (bang-bang umin->umax, J=6.450078160e-3).
    let (t, j) = generic_plan(v.x0, v.xf, W, v.min, v.max, 0.3, (0.1, 3.0), 600).unwrap();
    assert!((t - 0.3969278868).abs() < 2e-4, "T_opt={t}");
    assert!((j - 6.450078160e-3).abs() < 2e-2 * 6.450078160e-3, "J={j}");
    // Feasible target: returned as is.
    let (t, _) = generic_plan(v.x0, v.xf, W, v.min, v.max, 0.6, (0.1, 3.0), 300).unwrap();
    assert_eq!(t, 0.6);
    // TV4, a gap [0.2214641766, 0.4619816128] U [0.6435606244, inf).
    let (x0, xf) = ([-0.05, 0.0, 0.40, 0.0], [0.05, 0.0, 0.40, 0.0]);
    for (tt, want) in [
        (0.55, 0.4619816128),
        (0.56, 0.6435606244),
        (0.15, 0.2214641766),
    ] {
        let (t, _) = generic_plan(x0, xf, W, v.min, v.max, tt, (0.1, 3.0), 600).unwrap();
        assert!((t - want).abs() < 2e-4, "Tt={tt}: T={t}, want {want}");
    }
    // Empty set.
    let r = generic_plan(
        [0.1, 0.0, 0.5, 0.0],
        [0.12, 0.0, 0.0, 0.0],
        W,
        v.min,
        v.max,
        0.5,
        (0.1, 3.0),
        200,
    );
    assert!(r.is_none());
}

#[test]
fn feasible_random_cases_are_feasible_at_their_duration() {
    for seed in 0..10 {
        let c = random_case(seed, CaseKind::Feasible);
        let r = c.qp(c.target_duration, 300);
        assert!(r.is_ok(), "seed {seed}: {c:?} -> {r:?}");
    }
}

#[test]
fn timing_report() {
    let v = tv1();
    for n in [300, 2000] {
        let start = Instant::now();
        let reps = if n == 300 { 20 } else { 5 };
        let mut iters = 0;
        for _ in 0..reps {
            iters = min_energy_qp(v.x0, v.xf, W, v.min, v.max, 0.45, n)
                .unwrap()
                .iterations;
        }
        let dt = start.elapsed().as_secs_f64() / reps as f64;
        eprintln!(
            "QP n={n}: {:.2} ms per solve ({iters} IPM iterations)",
            dt * 1e3
        );
    }
}

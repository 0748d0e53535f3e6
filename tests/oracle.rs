//! Oracle test of the exact planner of Problem 1 (seed paper, section III-B)
//! against an independent discretised QP solved by Clarabel
//! (`tests/common/qp.rs`), on 200 deterministic random cases.
//!
//! The QP restricts the CoP to `N` piecewise-constant values, so:
//! - its optimal energy is an upper bound on the exact one, and close to it
//!   (the gap shrinks like `(omega T / N)^2`);
//! - its feasible set of durations is contained in the exact one: a lower end
//!   of an exact interval moves later, an upper end earlier, by a tiny
//!   amount. Verdicts are therefore compared only away from the planner's
//!   boundaries (`BOUNDARY_MARGIN`), and boundaries found by bisection on the
//!   QP indicator are compared with a tolerance that includes that shift.
//!
//! Durations in s, CoP in m, energies in m^2 s.
mod common;

use common::qp::{random_case, Case, CaseKind};
use rehab_core::lip::LipState;
use rehab_core::planner::{feasible_durations, plan, PlanError, StepPlan, StepProblem};
use rehab_core::polygon::SupportPolygon;

/// Intervals of the QP (>= 300 as required of the oracle).
const N: usize = 300;
/// (a): the planner's energy may exceed the QP's by this fraction...
const ENERGY_REL_TOL: f64 = 1e-3;
/// ... plus this absolute floor (m^2 s) for tiny energies.
const ENERGY_ABS_TOL: f64 = 1e-9;
/// (a): the planner's energy may be below the QP's by at most this fraction
/// (the discretisation gap at N = 300 is ~1e-5 relative: a much larger gap
/// would mean a planner control that is not what it claims).
const ENERGY_BELOW_REL_TOL: f64 = 1e-2;
/// (b): durations closer than this (relative) to an end of one of the
/// planner's intervals are not compared.
const BOUNDARY_MARGIN: f64 = 0.015;
/// (c): grid step (s) of the outward scan of the QP feasibility indicator.
const SCAN_STEP_S: f64 = 0.02;
/// (c): bisection tolerance (s).
const BISECTION_TOL_S: f64 = 1e-7;
/// (c): allowed boundary shift from the discretisation (relative to T); the
/// measured shift at N = 300 is reported by the test.
const BOUNDARY_SHIFT_REL: f64 = 1e-3;

/// The case set: 208 cases, 100 feasible at their target by construction.
fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    v.extend((0..100).map(|s| random_case(s, CaseKind::Feasible)));
    v.extend((1000..1040).map(|s| random_case(s, CaseKind::ShortTarget)));
    v.extend((2000..2030).map(|s| random_case(s, CaseKind::LongTarget)));
    v.extend((3000..3030).map(|s| random_case(s, CaseKind::FarTerminal)));
    v.extend((4000..4008).map(|s| random_case(s, CaseKind::Unreachable)));
    v
}

fn problem(c: &Case, target: f64, bounds: [f64; 2]) -> StepProblem {
    StepProblem {
        initial: LipState::from_array(c.x0),
        terminal: LipState::from_array(c.xf),
        omega: c.omega,
        polygon: SupportPolygon::new(c.cop_min, c.cop_max),
        target_duration: target,
        duration_bounds: bounds,
    }
}

/// Checks that the planner's CoP is a valid control for the case: inside the
/// box at every sample, and reaching `xf` (the two moment equations of
/// planner.md, integrated independently with the midpoint rule on `m`
/// subintervals); returns the midpoint-rule energy.
fn check_control(c: &Case, p: &StepPlan, m: usize) -> Result<f64, String> {
    let t_end = p.duration();
    let w = c.omega;
    let h = t_end / m as f64;
    let e = (-w * t_end).exp();
    let mut mom = [[0.0; 2]; 2];
    let mut energy = 0.0;
    for k in 0..m {
        let t = (k as f64 + 0.5) * h;
        let u = p.cop(t);
        for a in 0..2 {
            if u[a] < c.cop_min[a] - 1e-12 || u[a] > c.cop_max[a] + 1e-12 {
                return Err(format!("CoP {u:?} at t={t} outside the box"));
            }
            mom[a][0] += w * h * (-w * t).exp() * u[a];
            mom[a][1] += w * h * (-w * (t_end - t)).exp() * u[a];
            energy += h * u[a] * u[a];
        }
    }
    for a in 0..2 {
        let xi = |x: &[f64; 4]| x[a] + x[a + 2] / w;
        let zeta = |x: &[f64; 4]| x[a] - x[a + 2] / w;
        let want = [xi(&c.x0) - e * xi(&c.xf), zeta(&c.xf) - e * zeta(&c.x0)];
        for r in 0..2 {
            let err = (mom[a][r] - want[r]).abs();
            // Midpoint rule on a CoP with kinks: O((w h)^2) of the box width.
            let d = c.cop_max[a] - c.cop_min[a];
            if err > 1e-5 * d {
                return Err(format!(
                    "axis {a} moment {r}: planner control gives {}, needed {} (err {err:.2e})",
                    mom[a][r], want[r]
                ));
            }
        }
    }
    Ok(energy)
}

/// (a) At the constructed duration (feasible by construction), the planner's
/// energy is never above the QP's by more than 0.1 % (+ a floor), not far
/// below it, and the planner's CoP is an admissible control reaching `xf`.
#[test]
fn planner_energy_is_at_most_the_qp_energy() {
    let mut failures = Vec::new();
    let (mut max_above, mut max_below) = (f64::NEG_INFINITY, 0.0_f64);
    let mut checked = 0;
    let feasible_at_constructed =
        |c: &&Case| !matches!(c.kind, CaseKind::FarTerminal | CaseKind::Unreachable);
    for c in cases().iter().filter(feasible_at_constructed) {
        let t = c.constructed_duration;
        let qp = match c.qp(t, N) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!(
                    "seed {} {:?} T={t}: QP failed {e:?}",
                    c.seed, c.kind
                ));
                continue;
            }
        };
        let p = match plan(&problem(c, t, [t, t])) {
            Ok(p) => p,
            Err(e) => {
                failures.push(format!(
                    "seed {} {:?} T={t}: planner {e:?}, QP energy {:.9e}",
                    c.seed, c.kind, qp.energy
                ));
                continue;
            }
        };
        checked += 1;
        let j = p.energy();
        let rel = (j - qp.energy) / qp.energy.max(1e-300);
        max_above = max_above.max(rel);
        max_below = max_below.max(-rel);
        if j > qp.energy * (1.0 + ENERGY_REL_TOL) + ENERGY_ABS_TOL
            || j < qp.energy * (1.0 - ENERGY_BELOW_REL_TOL) - ENERGY_ABS_TOL
        {
            failures.push(format!(
                "seed {} {:?} T={t}: planner J={j:.9e}, QP J={:.9e} (rel {rel:.3e})",
                c.seed, c.kind, qp.energy
            ));
        }
        match check_control(c, &p, 4000) {
            Ok(jq) if (jq - j).abs() <= 1e-4 * j + 1e-10 => {}
            Ok(jq) => failures.push(format!(
                "seed {} {:?} T={t}: planner energy {j:.9e} but its CoP integrates to {jq:.9e}",
                c.seed, c.kind
            )),
            Err(e) => failures.push(format!("seed {} {:?} T={t}: {e}", c.seed, c.kind)),
        }
    }
    eprintln!(
        "(a) {checked} cases: (J_planner - J_qp)/J_qp in [{:.3e}, {:.3e}]",
        -max_below, max_above
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// (b) Feasibility verdicts of the planner's closed-form set and of the QP
/// agree at several durations per case, away from the planner's boundaries.
#[test]
fn feasibility_verdicts_agree() {
    let mut failures = Vec::new();
    let (mut compared, mut skipped, mut infeasible_seen) = (0, 0, 0);
    for c in cases() {
        let set = match feasible_durations(&problem(&c, c.target_duration, [0.0, f64::INFINITY])) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("seed {}: feasible_durations {e:?}", c.seed));
                continue;
            }
        };
        let t0 = c.constructed_duration;
        for f in [0.3, 0.55, 0.8, 1.25, 1.8] {
            let t = t0 * f;
            let near = set.as_slice().iter().any(|iv| {
                (iv.lo > 0.0 && (t - iv.lo).abs() < BOUNDARY_MARGIN * iv.lo)
                    || (iv.hi.is_finite() && (t - iv.hi).abs() < BOUNDARY_MARGIN * iv.hi)
            });
            if near {
                skipped += 1;
                continue;
            }
            compared += 1;
            let planner = set.contains(t);
            let qp = c.qp(t, N);
            if !planner {
                infeasible_seen += 1;
            }
            if planner != qp.is_ok() {
                failures.push(format!(
                    "seed {} {:?} T={t:.6}: planner {} (set {:?}), QP {:?}",
                    c.seed,
                    c.kind,
                    if planner { "feasible" } else { "infeasible" },
                    set.as_slice(),
                    qp.map(|s| s.energy)
                ));
            }
        }
    }
    eprintln!("(b) {compared} durations compared ({infeasible_seen} infeasible), {skipped} skipped near a boundary");
    assert!(compared >= 800, "too few comparisons: {compared}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Nearest QP-feasible duration to `target` in `[lo, hi]`: scan outward on
/// both sides in steps of `SCAN_STEP_S` (bounds included), then bisect the
/// bracket(s) of the first step where a side is feasible.
fn qp_nearest_feasible(c: &Case, target: f64, lo: f64, hi: f64) -> Option<f64> {
    let feasible = |t: f64| c.qp_feasible(t, N);
    let target = target.clamp(lo, hi);
    if feasible(target) {
        return Some(target);
    }
    let (mut prev_up, mut prev_dn) = (target, target);
    let max_steps = ((hi - lo) / SCAN_STEP_S).ceil() as usize + 1;
    for k in 1..=max_steps {
        let up = (target + k as f64 * SCAN_STEP_S).min(hi);
        let dn = (target - k as f64 * SCAN_STEP_S).max(lo);
        let fu = up > prev_up && feasible(up);
        let fd = dn < prev_dn && feasible(dn);
        if fu || fd {
            let mut best: Option<f64> = None;
            for (mut bad, mut good, ok) in [(prev_up, up, fu), (prev_dn, dn, fd)] {
                if !ok {
                    continue;
                }
                for _ in 0..64 {
                    if (good - bad).abs() <= BISECTION_TOL_S {
                        break;
                    }
                    let mid = 0.5 * (bad + good);
                    if feasible(mid) {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                if best.is_none_or(|b| (good - target).abs() < (b - target).abs()) {
                    best = Some(good);
                }
            }
            return best;
        }
        if up >= hi && dn <= lo {
            break;
        }
        prev_up = up;
        prev_dn = dn;
    }
    None
}

/// (c) For cases whose target is infeasible, the planner's `T_opt` is the
/// nearest QP-feasible duration found by a dense scan plus bisection, within
/// the bisection tolerance plus the discretisation shift; when the planner
/// finds no feasible duration, neither does the scan.
#[test]
fn nearest_feasible_duration_matches_qp_scan() {
    let mut failures = Vec::new();
    let (mut moved, mut empty, mut granted) = (0, 0, 0);
    let mut max_shift = 0.0_f64;
    for c in cases().iter().filter(|c| c.kind != CaseKind::Feasible) {
        let (lo, hi) = c.duration_bounds;
        let target = c.target_duration;
        let pl = plan(&problem(c, target, [lo, hi]));
        let qp = qp_nearest_feasible(c, target, lo, hi);
        match (pl, qp) {
            (Ok(p), _) if p.duration() == target.clamp(lo, hi) => granted += 1, // compared in (b)
            (Ok(p), Some(tq)) => {
                moved += 1;
                let tp = p.duration();
                let shift = (tq - tp).abs();
                max_shift = max_shift.max(shift / tp);
                if shift > BISECTION_TOL_S + BOUNDARY_SHIFT_REL * tp {
                    failures.push(format!(
                        "seed {} {:?} target {target:.9}: planner T_opt={tp:.9}, QP scan {tq:.9} (diff {:.3e}); planner set {:?}",
                        c.seed,
                        c.kind,
                        tq - tp,
                        p.feasible_durations()
                    ));
                }
            }
            (Ok(p), None) => failures.push(format!(
                "seed {} {:?} target {target:.9}: planner T_opt={:.9}, QP scan found nothing; set {:?}",
                c.seed,
                c.kind,
                p.duration(),
                p.feasible_durations()
            )),
            (Err(PlanError::Infeasible { .. }), None) => empty += 1,
            (Err(e), q) => failures.push(format!(
                "seed {} {:?} target {target:.9}: planner {e:?}, QP scan {q:?}",
                c.seed, c.kind
            )),
        }
    }
    eprintln!(
        "(c) {moved} targets moved (max relative boundary shift {max_shift:.3e}), {empty} empty, {granted} granted"
    );
    assert!(moved >= 40, "too few infeasible targets: {moved}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

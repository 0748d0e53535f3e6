//! Independent oracle for Problem 1 of the seed paper (section III-B): the
//! minimum-energy CoP `u(t)` that takes the LIP `c'' = omega^2 (c - u)`
//! (Eq. 6) from `x0` to `xf` in exactly `T` seconds with `u` in the support
//! rectangle, solved as a discretised QP with Clarabel.
//!
//! States are `(c_x, c_y, v_x, v_y)` in m and m/s, the CoP in m, `omega` in
//! rad/s, durations in s, energies `int |u|^2 dt` in m^2 s.
//!
//! Discretisation: the CoP is held constant on `n` equal intervals of length
//! `h = T/n` (zero-order hold). The exact transition over one interval is
//! `x_{k+1} = A x_k + B u_k` (cosh/sinh). Condensing the states, the terminal
//! state is affine in `u`; written in the LIP's modal coordinates (DCM
//! `xi = c + v/omega`, convergent component `zeta = c - v/omega`) and with the
//! DCM row multiplied by `e^{-omega T}`, the four terminal equalities read,
//! per axis,
//!
//! ```text
//! sum_k e^{-omega t_k}       (1 - e^{-omega h}) u_k = xi0   - E xif
//! sum_k e^{-omega (T-t_k+1)} (1 - e^{-omega h}) u_k = zetaf - E zeta0
//! ```
//!
//! with `E = e^{-omega T}`. Every coefficient is in `(0, 1]`, nothing grows
//! like `e^{omega T}`; each row is then divided by `1 - E` (its coefficients
//! sum to 1) and the CoP is scaled by the largest box coordinate, so Clarabel
//! sees O(1) data. The cost `sum_k h |u_k|^2` is exact for a piecewise
//! constant CoP. Unknowns: `2n` CoP values; constraints: 4 equalities and
//! `4n` box rows.
//!
//! Only `clarabel` and `std` are used, so the file can be included by the
//! integration tests (`tests/common`) and by the benchmark (`#[path]`).
#![allow(dead_code)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, ZeroConeT},
};

/// Clarabel's gap and feasibility tolerances used by the oracle.
pub const QP_TOL: f64 = 1e-10;

/// Default number of QPs `generic_plan` may solve.
pub const GENERIC_MAX_QPS: usize = 60;

/// Bisection stops when the bracket is shorter than this (s).
pub const GENERIC_DURATION_TOL_S: f64 = 1e-6;

/// Number of coarse scan steps on each side of the target in `generic_plan`.
pub const GENERIC_SCAN_STEPS: usize = 12;

/// The solution of the discretised minimum-energy problem.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// `sum_k h |u_k|^2` (m^2 s).
    pub energy: f64,
    /// CoP `(u_x, u_y)` (m) on each of the `n` intervals.
    pub cop: Vec<[f64; 2]>,
    /// Clarabel's status: `Solved` or `AlmostSolved`.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Why the QP gave no solution.
#[derive(Clone, Debug, PartialEq)]
pub enum QpFailure {
    /// Non-finite input, `omega <= 0`, `duration <= 0`, `n == 0` or an empty box.
    InvalidInput(&'static str),
    /// Clarabel found a certificate of primal infeasibility: no CoP sequence
    /// in the box reaches `xf` in the given duration. `reduced_accuracy`
    /// is set for `AlmostPrimalInfeasible`.
    PrimalInfeasible { reduced_accuracy: bool },
    /// Any other terminal status (iteration limit of 100, numerical error,
    /// lack of progress...). Seen only very close to a feasibility boundary.
    Solver(SolverStatus),
    /// Clarabel refused the problem data (should not happen).
    Setup(String),
}

/// Modal coordinates of one axis: DCM and convergent component (m).
fn modal(c: f64, v: f64, omega: f64) -> (f64, f64) {
    (c + v / omega, c - v / omega)
}

/// Solve the discretised minimum-energy problem (see the module doc).
pub fn min_energy_qp(
    x0: [f64; 4],
    xf: [f64; 4],
    omega: f64,
    cop_min: [f64; 2],
    cop_max: [f64; 2],
    duration: f64,
    n: usize,
) -> Result<QpSolution, QpFailure> {
    let all_finite = x0
        .iter()
        .chain(xf.iter())
        .chain(cop_min.iter())
        .chain(cop_max.iter())
        .all(|v| v.is_finite());
    if !all_finite || !omega.is_finite() || !duration.is_finite() {
        return Err(QpFailure::InvalidInput("non-finite input"));
    }
    if omega <= 0.0 || duration <= 0.0 || n == 0 {
        return Err(QpFailure::InvalidInput(
            "omega, duration and n must be positive",
        ));
    }
    if !(cop_min[0] < cop_max[0] && cop_min[1] < cop_max[1]) {
        return Err(QpFailure::InvalidInput("empty CoP box"));
    }

    let nf = n as f64;
    let h = duration / nf;
    let e_total = (-omega * duration).exp();
    let m_total = -(-omega * duration).exp_m1();
    let m_h = -(-omega * h).exp_m1();
    let scale = cop_min
        .iter()
        .chain(cop_max.iter())
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    // Weight of interval k in the (scaled) DCM row; the convergent row uses
    // the mirror image (interval n-1-k).
    let weight: Vec<f64> = (0..n)
        .map(|k| (-omega * h * k as f64).exp() * m_h / m_total)
        .collect();

    let nv = 2 * n;
    // Objective (1/n) sum z^2 with z = u/scale: P = (2/n) I, q = 0.
    let p = CscMatrix::new(
        nv,
        nv,
        (0..=nv).collect(),
        (0..nv).collect(),
        vec![2.0 / nf; nv],
    );
    let q = vec![0.0; nv];

    let mut colptr = Vec::with_capacity(nv + 1);
    let mut rowval = Vec::with_capacity(4 * nv);
    let mut nzval = Vec::with_capacity(4 * nv);
    let mut b = vec![0.0; 4 + 2 * nv];
    for axis in 0..2 {
        let (xi0, zeta0) = modal(x0[axis], x0[axis + 2], omega);
        let (xif, zetaf) = modal(xf[axis], xf[axis + 2], omega);
        b[2 * axis] = (xi0 - e_total * xif) / (m_total * scale);
        b[2 * axis + 1] = (zetaf - e_total * zeta0) / (m_total * scale);
        for k in 0..n {
            let j = axis * n + k;
            colptr.push(rowval.len());
            rowval.extend_from_slice(&[2 * axis, 2 * axis + 1, 4 + 2 * j, 5 + 2 * j]);
            nzval.extend_from_slice(&[weight[k], weight[n - 1 - k], 1.0, -1.0]);
            b[4 + 2 * j] = cop_max[axis] / scale;
            b[5 + 2 * j] = -cop_min[axis] / scale;
        }
    }
    colptr.push(rowval.len());
    let a = CscMatrix::new(4 + 2 * nv, nv, colptr, rowval, nzval);
    let cones = [ZeroConeT(4), NonnegativeConeT(2 * nv)];

    let settings = DefaultSettings {
        verbose: std::env::var_os("QP_VERBOSE").is_some(),
        max_iter: 100,
        tol_gap_abs: QP_TOL,
        tol_gap_rel: QP_TOL,
        tol_feas: QP_TOL,
        tol_infeas_abs: QP_TOL,
        tol_infeas_rel: QP_TOL,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| QpFailure::Setup(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let cop: Vec<[f64; 2]> = (0..n)
                .map(|k| [sol.x[k] * scale, sol.x[n + k] * scale])
                .collect();
            let energy = cop.iter().map(|u| h * (u[0] * u[0] + u[1] * u[1])).sum();
            Ok(QpSolution {
                energy,
                cop,
                status: sol.status,
                iterations: sol.iterations,
            })
        }
        SolverStatus::PrimalInfeasible => Err(QpFailure::PrimalInfeasible {
            reduced_accuracy: false,
        }),
        SolverStatus::AlmostPrimalInfeasible => Err(QpFailure::PrimalInfeasible {
            reduced_accuracy: true,
        }),
        other => Err(QpFailure::Solver(other)),
    }
}

/// Whether the discretised problem is feasible at `duration`, from Clarabel's
/// status: `Solved`/`AlmostSolved` is feasible; anything else counts as
/// infeasible: a primal infeasibility certificate (full or reduced accuracy),
/// or `MaxIterations` (100) / `InsufficientProgress`. On 3000 durations of
/// the oracle's random cases taken away from boundaries every solve ended
/// `Solved` or `PrimalInfeasible`; the other statuses appeared only at the
/// bisection points of a boundary search, i.e. where the feasible set (or its
/// complement) is a sliver and either verdict is within the discretisation
/// error. Feasible solves take 8-40 interior-point iterations.
///
/// Near a boundary the verdict is that of the *discretised* problem: its
/// feasible set of durations is contained in the exact one (piecewise-constant
/// controls are a subset of all controls), so the QP's lower boundaries sit
/// slightly later and its upper boundaries slightly earlier than the exact
/// ones, by an amount that shrinks like `(omega T / n)^2`; within ~1e-9 of the
/// discrete boundary (Clarabel's tolerances) the verdict can go either way.
#[allow(clippy::too_many_arguments)]
pub fn qp_feasible(
    x0: [f64; 4],
    xf: [f64; 4],
    omega: f64,
    cop_min: [f64; 2],
    cop_max: [f64; 2],
    duration: f64,
    n: usize,
) -> bool {
    min_energy_qp(x0, xf, omega, cop_min, cop_max, duration, n).is_ok()
}

/// "The generic way" of solving Problem 1 with a QP solver: solve the QP at
/// the target duration (clamped into `bounds`); if it is infeasible, scan
/// outward from the target in `GENERIC_SCAN_STEPS` steps of
/// `(t_max - t_min)/GENERIC_SCAN_STEPS` on both sides (including the bounds
/// themselves), and at the first step where a side turns feasible, bisect the
/// feasibility indicator on the bracket(s) down to `GENERIC_DURATION_TOL_S`.
/// At most `GENERIC_MAX_QPS` QPs are solved. Returns the duration (s) and the
/// QP energy (m^2 s) there, or `None` if nothing feasible was found (or the
/// bounds are not finite and ordered). Feasible intervals narrower than a
/// scan step can be missed: that is a property of the generic method.
#[allow(clippy::too_many_arguments)]
pub fn generic_plan(
    x0: [f64; 4],
    xf: [f64; 4],
    omega: f64,
    cop_min: [f64; 2],
    cop_max: [f64; 2],
    target_duration: f64,
    bounds: (f64, f64),
    n: usize,
) -> Option<(f64, f64)> {
    let (lo, hi) = bounds;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && target_duration.is_finite()) {
        return None;
    }
    let mut qps = 0usize;
    let energy_at = |t: f64, qps: &mut usize| -> Option<f64> {
        *qps += 1;
        min_energy_qp(x0, xf, omega, cop_min, cop_max, t, n)
            .ok()
            .map(|s| s.energy)
    };
    let target = target_duration.clamp(lo, hi);
    if let Some(j) = energy_at(target, &mut qps) {
        return Some((target, j));
    }
    let step = (hi - lo) / GENERIC_SCAN_STEPS as f64;
    let (mut prev_up, mut prev_dn) = (target, target);
    for i in 1..=GENERIC_SCAN_STEPS {
        let up = (target + i as f64 * step).min(hi);
        let dn = (target - i as f64 * step).max(lo);
        let up_j = if up > prev_up {
            energy_at(up, &mut qps)
        } else {
            None
        };
        let dn_j = if dn < prev_dn {
            energy_at(dn, &mut qps)
        } else {
            None
        };
        if up_j.is_some() || dn_j.is_some() {
            // Brackets (infeasible end, feasible end, energy at feasible end).
            let mut brackets = Vec::new();
            if let Some(j) = up_j {
                brackets.push((prev_up, up, j));
            }
            if let Some(j) = dn_j {
                brackets.push((prev_dn, dn, j));
            }
            let mut best: Option<(f64, f64)> = None;
            for (mut bad, mut good, mut j_good) in brackets {
                while (good - bad).abs() > GENERIC_DURATION_TOL_S && qps < GENERIC_MAX_QPS {
                    let mid = 0.5 * (bad + good);
                    match energy_at(mid, &mut qps) {
                        Some(j) => {
                            good = mid;
                            j_good = j;
                        }
                        None => bad = mid,
                    }
                }
                if best.is_none_or(|(t, _)| (good - target).abs() < (t - target).abs()) {
                    best = Some((good, j_good));
                }
            }
            return best;
        }
        prev_up = up;
        prev_dn = dn;
        if qps >= GENERIC_MAX_QPS || (up >= hi && dn <= lo) {
            break;
        }
    }
    None
}

/// Exact LIP transition of the full state over `dt` (s) with the CoP held at
/// `cop` (m), through the modal coordinates:
/// `xi(t) = u + (xi0 - u) e^{omega t}`, `zeta(t) = u + (zeta0 - u) e^{-omega t}`.
pub fn advance_exact(x: [f64; 4], cop: [f64; 2], omega: f64, dt: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for axis in 0..2 {
        let (xi, zeta) = modal(x[axis], x[axis + 2], omega);
        let u = cop[axis];
        let xi1 = u + (xi - u) * (omega * dt).exp();
        let zeta1 = u + (zeta - u) * (-omega * dt).exp();
        out[axis] = 0.5 * (xi1 + zeta1);
        out[axis + 2] = 0.5 * omega * (xi1 - zeta1);
    }
    out
}

/// Exact state after the piecewise-constant CoP `pieces` = `(duration_s, cop_m)`.
pub fn simulate_pieces(x0: [f64; 4], omega: f64, pieces: &[(f64, [f64; 2])]) -> [f64; 4] {
    pieces
        .iter()
        .fold(x0, |x, &(dt, u)| advance_exact(x, u, omega, dt))
}

/// SplitMix64: a tiny deterministic generator for test cases.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in `[lo, hi]`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
}

/// How a random case was built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseKind {
    /// `xf` reached from `x0` by a random CoP in the box over the target
    /// duration: feasible at the target by construction.
    Feasible,
    /// As `Feasible`, but the target is a fraction (0.15-0.6) of the
    /// constructed duration: usually infeasible at the target.
    ShortTarget,
    /// The initial DCM lies outside the box on one axis, so long durations
    /// are infeasible; the target is 1.6-4 times the constructed duration.
    LongTarget,
    /// As `Feasible`, then the terminal DCM of one axis pushed 0.05-0.3 m
    /// away from the box (convergent component kept): the target is usually
    /// infeasible and longer durations become feasible.
    FarTerminal,
    /// As `Feasible`, then the terminal convergent component of one axis
    /// pushed 0.03-0.1 m outside the box (DCM kept): long durations are
    /// infeasible, often every duration.
    Unreachable,
}

/// A random instance of Problem 1.
#[derive(Clone, Debug)]
pub struct Case {
    /// Seed it was drawn from.
    pub seed: u64,
    /// How it was built.
    pub kind: CaseKind,
    /// Initial state `(c_x, c_y, v_x, v_y)` (m, m/s).
    pub x0: [f64; 4],
    /// Terminal state (m, m/s).
    pub xf: [f64; 4],
    /// LIP frequency (rad/s), in [2.5, 4].
    pub omega: f64,
    /// Support box lower corner (m).
    pub cop_min: [f64; 2],
    /// Support box upper corner (m).
    pub cop_max: [f64; 2],
    /// Duration (s) of the random CoP sequence that produced `xf`
    /// (before any `FarTerminal` change).
    pub constructed_duration: f64,
    /// Target duration (s) handed to the planner.
    pub target_duration: f64,
    /// Step duration bounds `[t_min, t_max]` (s).
    pub duration_bounds: (f64, f64),
}

/// Bounds `[t_min, t_max]` (s) used by every random case.
pub const CASE_DURATION_BOUNDS: (f64, f64) = (0.1, 3.0);

/// Draw a case of the given kind from `seed` (deterministic).
pub fn random_case(seed: u64, kind: CaseKind) -> Case {
    let mut rng = SplitMix64(seed ^ 0x5DEE_CE66_D1CE_5EED);
    let omega = rng.uniform(2.5, 4.0);
    // Boxes around the support-foot centre, optionally offset a little.
    let offset = [rng.uniform(-0.02, 0.02), rng.uniform(-0.01, 0.01)];
    let cop_min = [
        rng.uniform(-0.12, -0.04) + offset[0],
        rng.uniform(-0.06, -0.02) + offset[1],
    ];
    let cop_max = [
        rng.uniform(0.08, 0.20) + offset[0],
        rng.uniform(0.02, 0.06) + offset[1],
    ];
    let duration = rng.uniform(0.3, 1.5);
    // Initial DCM in the box (up to 1 cm outside), CoM anywhere near it.
    let outside_axis = rng.int(0, 1);
    let mut x0 = [0.0; 4];
    for axis in 0..2 {
        let (lo, hi) = (cop_min[axis], cop_max[axis]);
        let xi0 = if kind == CaseKind::LongTarget && axis == outside_axis {
            if rng.unit() < 0.5 {
                lo - rng.uniform(0.003, 0.03)
            } else {
                hi + rng.uniform(0.003, 0.03)
            }
        } else {
            rng.uniform(lo - 0.01, hi + 0.01)
        };
        let c0 = rng.uniform(lo - 0.05, hi + 0.05);
        x0[axis] = c0;
        x0[axis + 2] = omega * (xi0 - c0);
    }
    // Random piecewise-constant CoP strictly inside the box (5 % margin).
    let pieces_n = rng.int(1, 4);
    let mut cuts: Vec<f64> = (0..pieces_n - 1)
        .map(|_| rng.uniform(0.0, duration))
        .collect();
    cuts.push(duration);
    cuts.sort_by(f64::total_cmp);
    let mut pieces = Vec::new();
    let mut t_prev = 0.0;
    for t in cuts {
        let mut u = [0.0; 2];
        for axis in 0..2 {
            let d = cop_max[axis] - cop_min[axis];
            u[axis] = rng.uniform(cop_min[axis] + 0.05 * d, cop_max[axis] - 0.05 * d);
        }
        pieces.push((t - t_prev, u));
        t_prev = t;
    }
    let mut xf = simulate_pieces(x0, omega, &pieces);
    let target_duration = match kind {
        CaseKind::Feasible | CaseKind::FarTerminal | CaseKind::Unreachable => duration,
        CaseKind::ShortTarget => duration * rng.uniform(0.15, 0.6),
        CaseKind::LongTarget => duration * rng.uniform(1.6, 4.0),
    };
    if kind == CaseKind::FarTerminal {
        let axis = rng.int(0, 1);
        let (xif, zetaf) = modal(xf[axis], xf[axis + 2], omega);
        let push = rng.uniform(0.05, 0.3);
        let xif = if xif > 0.5 * (cop_min[axis] + cop_max[axis]) {
            xif + push
        } else {
            xif - push
        };
        xf[axis] = 0.5 * (xif + zetaf);
        xf[axis + 2] = 0.5 * omega * (xif - zetaf);
    }
    if kind == CaseKind::Unreachable {
        let axis = rng.int(0, 1);
        let (xif, _) = modal(xf[axis], xf[axis + 2], omega);
        let push = rng.uniform(0.03, 0.1);
        let zetaf = if rng.unit() < 0.5 {
            cop_min[axis] - push
        } else {
            cop_max[axis] + push
        };
        xf[axis] = 0.5 * (xif + zetaf);
        xf[axis + 2] = 0.5 * omega * (xif - zetaf);
    }
    Case {
        seed,
        kind,
        x0,
        xf,
        omega,
        cop_min,
        cop_max,
        constructed_duration: duration,
        target_duration,
        duration_bounds: CASE_DURATION_BOUNDS,
    }
}

impl Case {
    /// The QP at `duration` with `n` intervals.
    pub fn qp(&self, duration: f64, n: usize) -> Result<QpSolution, QpFailure> {
        min_energy_qp(
            self.x0,
            self.xf,
            self.omega,
            self.cop_min,
            self.cop_max,
            duration,
            n,
        )
    }

    /// The QP feasibility indicator at `duration`.
    pub fn qp_feasible(&self, duration: f64, n: usize) -> bool {
        self.qp(duration, n).is_ok()
    }
}

//! Clarabel oracle of the stack of tasks (seed paper, Appendix A): the
//! strict hierarchy that `rehab_core::wbc::solve_hierarchy` computes by
//! nullspace projections, solved instead as a sequence of equality
//! constrained QPs, level `k = 0..3`:
//!
//! ```text
//! x_k = argmin ||J_k x - r_k||^2 + lambda^2 ||x - x_{k-1}||^2
//!       subject to J_i x = J_i x_i   for all i < k        (x_{-1} = 0)
//! ```
//!
//! with the core's damping `lambda = WBC_DAMPING` (1e-6, so both solve the
//! same problem; its effect is ~1e-12 anyway). Each level is solved by
//! proximal-point iterations of well-conditioned Clarabel QPs (see
//! [`oracle`] for why a direct solve fails). The tasks `(J_k, r_k)` come
//! from `build_tasks` on the committed model `assets/atalante.urdf`, at
//! random configurations, for both SoT1 and SoT2. The core's residuals must
//! agree with the oracle's level by level, and so must the accelerations
//! (the four levels use all 18 DoF: ranks 12 + 3 + 2 + 1, so the solution is
//! unique).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::ZeroConeT,
};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion};
use rehab::core::kinematics::{split_legs, Model, Side, DOF};
use rehab::core::wbc::{
    build_tasks, solve_hierarchy_damped, BalanceReference, DoubleSupportStack, FootReference,
    HierarchySolution, SingleSupportStack, Stack, Tasks, WbcGains, WbcInput, LEVELS,
};

const QP_TOL: f64 = 1e-10;

mod common;

use common::fixture::{model, Rng};

/// Random sole references around a pose.
trait RandomReference {
    fn pose_offset(&mut self, pose: &Isometry3<f64>, d: f64) -> Isometry3<f64>;
    fn foot(&mut self, pose: &Isometry3<f64>) -> FootReference;
}

impl RandomReference for Rng {
    fn pose_offset(&mut self, pose: &Isometry3<f64>, d: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.range(-d, d), self.range(-d, d), self.range(-d, d)),
            UnitQuaternion::from_euler_angles(
                self.range(-d, d),
                self.range(-d, d),
                self.range(-d, d),
            ),
        ) * pose
    }
    fn foot(&mut self, pose: &Isometry3<f64>) -> FootReference {
        FootReference {
            pose: self.pose_offset(pose, 0.01),
            velocity: std::array::from_fn(|_| self.range(-0.1, 0.1)),
            acceleration: std::array::from_fn(|_| self.range(-0.5, 0.5)),
        }
    }
}

fn random_input(m: &Model, rng: &mut Rng, single: bool) -> WbcInput {
    let q = rng.q(m, 0.1);
    let pelvis = Isometry3::from_parts(
        Translation3::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(0.8, 1.1),
        ),
        UnitQuaternion::from_euler_angles(
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
            rng.range(-3.0, 3.0),
        ),
    );
    let nu: [f64; DOF] = std::array::from_fn(|_| rng.range(-0.5, 0.5));
    let kin = m.forward(&pelvis, &q).unwrap();
    let stack = if single {
        let support = if rng.range(0.0, 1.0) < 0.5 {
            Side::Left
        } else {
            Side::Right
        };
        let (l, r) = split_legs(&q);
        let swing = if support == Side::Left { r } else { l };
        Stack::SingleSupport(SingleSupportStack {
            support,
            support_foot: rng.foot(kin.foot_pose(support)),
            swing_position_rad: swing.map(|x| x + rng.range(-0.05, 0.05)),
            swing_velocity_rad_s: std::array::from_fn(|_| rng.range(-0.5, 0.5)),
            swing_acceleration_rad_s2: std::array::from_fn(|_| rng.range(-1.0, 1.0)),
        })
    } else {
        Stack::DoubleSupport(DoubleSupportStack {
            left: rng.foot(kin.foot_pose(Side::Left)),
            right: rng.foot(kin.foot_pose(Side::Right)),
        })
    };
    let c = kin.com();
    WbcInput {
        pelvis,
        q,
        nu,
        stack,
        balance: BalanceReference {
            desired_cop: [c.x + rng.range(-0.05, 0.05), c.y + rng.range(-0.05, 0.05)],
            omega: (9.81 / 0.9f64).sqrt(),
            com_height_m: c.z + rng.range(-0.02, 0.02),
            com_height_velocity_m_s: rng.range(-0.05, 0.05),
            pelvis_roll_pitch_rad: [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)],
            pelvis_rate_rad_s: [rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)],
            pelvis_yaw_rad: None,
            standing_configuration_rad: rng.q(m, 0.3),
        },
        dt_s: 1e-3,
    }
}

/// Level `k` of the task set as dense `(J, r)` with its meaningful rows.
fn level(tasks: &Tasks, k: usize) -> (DMatrix<f64>, DVector<f64>) {
    let l = &tasks.levels[k];
    let j = DMatrix::from_fn(l.rows, DOF, |r, c| l.jacobian[(r, c)]);
    let t = DVector::from_fn(l.rows, |r, _| l.target[r]);
    (j, t)
}

/// Proximal weight `rho` of the oracle's inner iterations (see [`oracle`]).
const PROX_WEIGHT: f64 = 1e-4;
/// Bound on the proximal iterations per level.
const PROX_MAX_ITERATIONS: usize = 300;

/// One Clarabel QP: `min ||J x - r||^2 + lambda^2 ||x - anchor||^2
/// + rho ||x - prox||^2` subject to `A x = b`.
#[allow(clippy::too_many_arguments)]
fn qp(
    j: &DMatrix<f64>,
    r: &DVector<f64>,
    lambda2: f64,
    anchor: &DVector<f64>,
    prox: &DVector<f64>,
    (ai, aj, av, b): (&[usize], &[usize], &[f64], &[f64]),
    k: usize,
) -> DVector<f64> {
    // 1/2 x^T P x + q^T x with P = 2 (J^T J + (lambda^2 + rho) I).
    let p_dense = (j.transpose() * j + DMatrix::identity(DOF, DOF) * (lambda2 + PROX_WEIGHT)) * 2.0;
    let q_vec = -(j.transpose() * r + anchor * lambda2 + prox * PROX_WEIGHT) * 2.0;
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for c in 0..DOF {
        for row in 0..=c {
            if p_dense[(row, c)] != 0.0 {
                pi.push(row);
                pj.push(c);
                pv.push(p_dense[(row, c)]);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(DOF, DOF, pi, pj, pv);
    let rows = b.len();
    let a = CscMatrix::new_from_triplets(rows, DOF, ai.to_vec(), aj.to_vec(), av.to_vec());
    let cones = if rows > 0 {
        vec![ZeroConeT(rows)]
    } else {
        vec![]
    };
    let settings = DefaultSettings {
        verbose: std::env::var_os("QP_VERBOSE").is_some(),
        max_iter: 200,
        tol_gap_abs: QP_TOL,
        tol_gap_rel: QP_TOL,
        tol_feas: QP_TOL,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, q_vec.as_slice(), &a, b, &cones, settings).unwrap();
    solver.solve();
    let status = solver.solution.status;
    assert!(
        matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved),
        "level {k}: {status:?}"
    );
    DVector::from_column_slice(&solver.solution.x)
}

/// The hierarchy as successive equality-constrained QPs solved by
/// Clarabel; returns `x_k` for each level.
///
/// Level `k`'s QP has curvature only `lambda^2 = 1e-12` along the
/// directions no level `<= k` constrains, which Clarabel cannot resolve
/// (its static regularisation is 1e-8: it stops with InsufficientProgress
/// or even PrimalInfeasible on these consistent problems). So each level is
/// solved by proximal-point iterations, each a strictly convex, well
/// conditioned Clarabel QP:
///
/// ```text
/// x^{j+1} = argmin ||J_k x - r_k||^2 + lambda^2 ||x - x_{k-1}||^2 + rho ||x - x^j||^2
///           subject to J_i x = J_i x_i (i < k),     x^0 = x_{k-1}
/// ```
///
/// Its fixed point is exactly the level-k problem (the `rho` term's
/// gradient vanishes there), and the increments stay in the directions the
/// level acts on, so it converges (linearly, rate `rho / (s^2 + rho)`) to
/// the same minimum-norm-increment solution as the nullspace projections.
fn oracle(tasks: &Tasks, lambda: f64) -> Vec<DVector<f64>> {
    let lambda2 = lambda * lambda;
    let mut solutions: Vec<DVector<f64>> = Vec::new();
    let mut previous = DVector::zeros(DOF);
    for k in 0..LEVELS {
        let (j, r) = level(tasks, k);
        // Equalities J_i x = J_i x_i, i < k.
        let (mut ai, mut aj, mut av, mut b) = (vec![], vec![], vec![], vec![]);
        for (i, xi) in solutions.iter().enumerate() {
            let (ji, _) = level(tasks, i);
            let vi = &ji * xi;
            for row in 0..ji.nrows() {
                let m = b.len();
                for c in 0..DOF {
                    if ji[(row, c)] != 0.0 {
                        ai.push(m);
                        aj.push(c);
                        av.push(ji[(row, c)]);
                    }
                }
                b.push(vi[row]);
            }
        }
        let mut x = previous.clone();
        let mut converged = false;
        // Convergence is measured on the task values of levels 0..=k, the
        // quantities the hierarchy determines: along the directions no
        // level <= k constrains, x only carries Clarabel's 1e-8 static
        // regularisation bias (a drift of ~1e-7 per iteration that changes
        // no task value); at level 3 the stacked Jacobians have rank 18, so
        // the task values determine x.
        let stacked = |x: &DVector<f64>| -> DVector<f64> {
            let values: Vec<f64> = (0..=k)
                .flat_map(|i| (&level(tasks, i).0 * x).iter().copied().collect::<Vec<_>>())
                .collect();
            DVector::from_vec(values)
        };
        for _ in 0..PROX_MAX_ITERATIONS {
            let next = qp(&j, &r, lambda2, &previous, &x, (&ai, &aj, &av, &b), k);
            let (t_next, t_x) = (stacked(&next), stacked(&x));
            let step = (&t_next - &t_x).amax();
            if std::env::var_os("PROX_TRACE").is_some() {
                println!("level {k}: task step {step:e} |t| {:e}", t_next.amax());
            }
            x = next;
            if step < 1e-10 * (1.0 + t_next.amax()) {
                converged = true;
                break;
            }
        }
        assert!(converged, "level {k}: proximal iterations did not converge");
        previous = x.clone();
        solutions.push(x);
    }
    solutions
}

fn check(single: bool, seed: u64, cases: usize) {
    check_with(single, seed, cases, &WbcGains::default());
}

fn check_with(single: bool, seed: u64, cases: usize, gains: &WbcGains) {
    let m = model();
    let mut rng = Rng(seed);
    let mut limit_rows = 0;
    let (mut worst_res, mut worst_acc) = (0.0f64, 0.0f64);
    for case in 0..cases {
        let input = random_input(&m, &mut rng, single);
        let mut tasks = Tasks::default();
        build_tasks(&m, &input, gains, &mut tasks).unwrap();
        let mut core = HierarchySolution::default();
        solve_hierarchy_damped(&tasks, gains.damping, &mut core).unwrap();
        limit_rows += tasks.levels[0].rows - 12;
        if tasks.levels[0].rows == 12 {
            assert_eq!(core.ranks, [12, 3, 2, 1], "case {case}");
        } else {
            // Joint-limit rows at level 0 take rank from the levels below.
            // (A limit row on a swing joint repeats that joint's own row.)
            assert!(core.ranks[0] >= 12, "case {case}: {:?}", core.ranks);
        }
        let xs = oracle(&tasks, gains.damping);
        let last = &xs[LEVELS - 1];
        for k in 0..LEVELS {
            let (j, r) = level(&tasks, k);
            let at_level = (&j * &xs[k] - &r).norm();
            let at_end = (&j * last - &r).norm();
            let d = (core.residuals[k] - at_level)
                .abs()
                .max((core.residuals[k] - at_end).abs());
            worst_res = worst_res.max(d);
            assert!(
                d < 1e-6 * (1.0 + at_level),
                "case {case} level {k}: core {} oracle {at_level} (end {at_end})",
                core.residuals[k]
            );
        }
        let core_x = DVector::from_column_slice(core.acceleration.as_slice());
        let d = (&core_x - last).amax();
        worst_acc = worst_acc.max(d);
        assert!(
            d < 1e-6 * (1.0 + last.amax()),
            "case {case}: acceleration differs by {d}"
        );
    }
    println!(
        "{} stack, {cases} cases ({limit_rows} joint-limit rows): worst residual difference {worst_res:.2e}, worst acceleration difference {worst_acc:.2e}",
        if single { "single support" } else { "double support" }
    );
    if gains.joint_limit_margin_rad.is_finite() {
        assert!(
            limit_rows >= cases,
            "only {limit_rows} joint-limit rows in {cases} cases"
        );
    }
}

#[test]
fn double_support_stack_matches_clarabel() {
    check(false, 0x5eed_0001, 60);
}

#[test]
fn single_support_stack_matches_clarabel() {
    check(true, 0x5eed_0002, 60);
}

/// The whole-body walk's stacks: joint-limit rows at level 0 (a margin of
/// 0.15 rad, wider than the 0.1 rad the random configurations keep from
/// the limits, so most cases have some) and the walk's damping 0.01, on
/// both sides. Found here: one double-support case in 30 has four limit
/// rows that leave the CoM task two directions; an SVD of that
/// rank-deficient level (the core's, before it moved to the eigenproblem
/// of `A A^T`) leaked into level 0, residual 4.8e3 where the oracle met it
/// to 0.08.
#[test]
fn stacks_with_joint_limit_rows_match_clarabel() {
    let gains = WbcGains {
        joint_limit_margin_rad: 0.15,
        damping: 0.01,
        ..WbcGains::default()
    };
    check_with(false, 0x5eed_0003, 30, &gains);
    check_with(true, 0x5eed_0004, 30, &gains);
}

//! Strict hierarchy of least-squares tasks by successive nullspace
//! projections (the classic prioritised inverse of Siciliano and Slotine,
//! as in the Stack of Tasks of Mansard et al.).
//!
//! Level `k` (0 = highest priority) is `J_k x = r_k`. With `x_{-1} = 0`,
//! `N_{-1} = I`:
//!
//! ```text
//! A_k = J_k N_{k-1},  b_k = r_k - J_k x_{k-1}
//! A_k A_k^T = U S^2 U^T,  v_i = A_k^T u_i / s_i   (bounded symmetric eigenproblem, one per level)
//! z_k = sum_{s_i > s_min} s_i / (s_i^2 + lambda^2) v_i u_i^T b_k
//! x_k = x_{k-1} + z_k
//! N_k = N_{k-1} - sum_{s_i > s_min} v_i v_i^T
//! ```
//!
//! `z_k` lies in the row space of `A_k`, itself inside the range of the
//! orthogonal projector `N_{k-1}`, so the higher levels' task values
//! `J_i x` (i < k) are unchanged by level `k`. When no singular value is
//! truncated this is exactly the problem
//!
//! ```text
//! x_k = argmin ||J_k x - r_k||^2 + lambda^2 ||x - x_{k-1}||^2
//!       subject to J_i x = J_i x_i  for all i < k
//! ```
//!
//! that the Clarabel oracle (`tests/sot_oracle.rs`) solves.
//!
//! The singular triplets come from the eigenproblem of `A_k A_k^T` rather
//! than an SVD of `A_k`: `v_i = A_k^T u_i / s_i` then lies in the row space
//! of `A_k`, inside the nullspace of the levels above, by construction. An
//! SVD (nalgebra's, of these zero-padded and often rank-deficient levels)
//! returned a `v` 2e-3 outside it when four joint-limit rows left the CoM
//! task two directions, and levels 2 and 3 then moved level 0 by 4.8e3.
//! The largest singular values are taken first, and no more directions
//! than are left (18 in all).
//!
//! # Damping and rank threshold
//!
//! - [`WBC_DAMPING`] `lambda = 1e-6`: bounds the gain `s/(s^2+lambda^2)` by
//!   `1/(2 lambda)` on nearly singular directions that pass the threshold,
//!   and costs a relative task error `lambda^2/s^2` (below `1e-9` for
//!   `s > 0.03`; measured in the tests: level 0 met to about `1e-10`,
//!   levels 1 and 2 to about `2e-9` on the fixture model). It is kept tiny so that a
//!   feasible level is met to about `1e-9` and the strict hierarchy is not
//!   blurred; it is a safety net, not a regulariser of the motion.
//! - [`WBC_RANK_THRESHOLD`] `s_min = 1e-7`: singular values at or below it
//!   are treated as zero (direction neither used nor removed from the
//!   nullspace). Padded zero rows give exactly zero singular values.
//!
//! Mixed units: rows are m/s^2 (positions) or rad/s^2 (angles), columns
//! m/s^2 (base linear) or rad/s^2 (base angular, joints); the singular
//! values and the residual norms mix them, as the paper's stacks do.

use nalgebra::{SMatrix, SVector};

use super::WbcError;
use crate::kinematics::DOF;

/// Maximum rows of one level (two 6D soles and up to
/// [`MAX_LIMIT_ROWS`] joint limits, or 12 joints).
pub const MAX_ROWS: usize = 12 + MAX_LIMIT_ROWS;
/// Most joint-limit rows at level 0 (see [`crate::wbc`]).
pub const MAX_LIMIT_ROWS: usize = 4;
/// Number of priority levels of both stacks (Appendix A: levels 0 to 3).
pub const LEVELS: usize = 4;
/// Damping `lambda` of the per-level least squares (see the module docs).
pub const WBC_DAMPING: f64 = 1e-6;
/// Singular values at or below this are treated as zero.
pub const WBC_RANK_THRESHOLD: f64 = 1e-7;
/// Convergence tolerance handed to nalgebra's symmetric eigensolver.
pub const SVD_EPS: f64 = 1e-15;
/// Iteration bound of one level's eigenproblem (nalgebra counts QR
/// sweeps); a 16 x 16 one converges in well under 100.
pub const SVD_MAX_ITERATIONS: usize = 1000;

/// One priority level: `rows` task rows `J x = r`; rows `rows..MAX_ROWS`
/// are zero (padding, they do not change the solution).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// Task Jacobian (rows x 18), zero-padded.
    pub jacobian: SMatrix<f64, MAX_ROWS, DOF>,
    /// Task target `r = a_des - Jdot nu`, zero-padded.
    pub target: SVector<f64, MAX_ROWS>,
    /// Number of meaningful rows.
    pub rows: usize,
}

impl Default for Level {
    fn default() -> Self {
        Self {
            jacobian: SMatrix::zeros(),
            target: SVector::zeros(),
            rows: 0,
        }
    }
}

/// The four levels of a stack, highest priority first.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tasks {
    /// Levels 0 to 3 of Appendix A.
    pub levels: [Level; LEVELS],
}

/// Result of [`solve_hierarchy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchySolution {
    /// Generalized acceleration `nu_dot` (18): base linear (m/s^2), base
    /// angular (rad/s^2), both world frame, then 12 joints (rad/s^2).
    pub acceleration: SVector<f64, DOF>,
    /// `||J_k nu_dot - r_k||` per level (mixed units, see module docs).
    pub residuals: [f64; LEVELS],
    /// Number of singular values kept per level (rank used).
    pub ranks: [usize; LEVELS],
}

impl Default for HierarchySolution {
    fn default() -> Self {
        Self {
            acceleration: SVector::zeros(),
            residuals: [0.0; LEVELS],
            ranks: [0; LEVELS],
        }
    }
}

/// Defines `$name`, one level's step at `$n` rows (nalgebra's eigensolver
/// wants a concrete size).
macro_rules! level_step {
    ($name:ident, $n:expr) => {
        /// One level's damped least-squares step `z` from the first `N` rows of
        /// `a` (the rest must be zero) and `b`; removes the directions it used
        /// from `nullspace` and counts them in `used`. Returns `z` and the rank
        /// used, `None` if the eigenproblem did not converge.
        fn $name(
            a: &SMatrix<f64, MAX_ROWS, DOF>,
            b: &SVector<f64, MAX_ROWS>,
            lambda2: f64,
            nullspace: &mut SMatrix<f64, DOF, DOF>,
            used: &mut usize,
        ) -> Option<(SVector<f64, DOF>, usize)> {
            let a_n: SMatrix<f64, $n, DOF> = a.fixed_rows::<$n>(0).into_owned();
            let b_n: SVector<f64, $n> = b.fixed_rows::<$n>(0).into_owned();
            let gram = a_n * a_n.transpose();
            let eig = gram.try_symmetric_eigen(SVD_EPS, SVD_MAX_ITERATIONS)?;
            let mut order = [0usize; $n];
            for (k, o) in order.iter_mut().enumerate() {
                *o = k;
            }
            let mu = &eig.eigenvalues;
            order.sort_unstable_by(|&i, &j| {
                let (x, y) = (
                    mu.get(j).copied().unwrap_or(0.0),
                    mu.get(i).copied().unwrap_or(0.0),
                );
                x.total_cmp(&y)
            });
            let mut dz = SVector::<f64, DOF>::zeros();
            let mut kept = [SVector::<f64, DOF>::zeros(); $n];
            let mut count = 0usize;
            for &i in order.iter() {
                let s = libm::sqrt(mu.get(i).copied().unwrap_or(0.0).max(0.0));
                if s <= WBC_RANK_THRESHOLD || *used >= DOF {
                    break;
                }
                let u_i = eig.eigenvectors.column(i);
                let mut v = a_n.transpose() * u_i / s;
                // Orthogonal to this level's directions kept so far (they are
                // already, up to rounding).
                for w in kept.iter().take(count) {
                    v -= w * w.dot(&v);
                }
                let norm = v.norm();
                if norm < 0.5 {
                    continue;
                }
                v /= norm;
                if let Some(slot) = kept.get_mut(count) {
                    *slot = v;
                }
                count += 1;
                dz += v * (s / (s * s + lambda2) * u_i.dot(&b_n));
                *nullspace -= v * v.transpose();
                *used += 1;
            }
            Some((dz, count))
        }
    };
}

level_step!(level_step_4, 4);
level_step!(level_step_12, 12);
level_step!(level_step_16, 16);

/// Solves the strict hierarchy `tasks` (see the module docs). Bounded work:
/// four symmetric eigenproblems of at most 16 x 16 (4, 12 or 16 rows) with at most
/// [`SVD_MAX_ITERATIONS`] sweeps each.
///
/// # Errors
/// [`WbcError::NonFiniteTask`] if a Jacobian or target is not finite,
/// [`WbcError::DecompositionFailed`] if an eigenproblem does not converge,
/// [`WbcError::NonFiniteSolution`] if the result is not finite.
pub fn solve_hierarchy(tasks: &Tasks, out: &mut HierarchySolution) -> Result<(), WbcError> {
    solve_hierarchy_damped(tasks, WBC_DAMPING, out)
}

/// [`solve_hierarchy`] with the damping `lambda` instead of
/// [`WBC_DAMPING`]: a larger one trades each level's accuracy on its
/// nearly singular directions (a stretched knee) for bounded accelerations
/// there (at most `1/(2 lambda)` per unit of task error).
///
/// # Errors
/// As [`solve_hierarchy`].
pub fn solve_hierarchy_damped(
    tasks: &Tasks,
    lambda: f64,
    out: &mut HierarchySolution,
) -> Result<(), WbcError> {
    for (level, l) in tasks.levels.iter().enumerate() {
        let finite =
            l.jacobian.iter().all(|v| v.is_finite()) && l.target.iter().all(|v| v.is_finite());
        if !finite {
            return Err(WbcError::NonFiniteTask { level });
        }
    }
    let lambda2 = lambda * lambda;
    let mut x = SVector::<f64, DOF>::zeros();
    let mut nullspace = SMatrix::<f64, DOF, DOF>::identity();
    let mut ranks = [0usize; LEVELS];
    let mut used = 0usize;
    for ((level, l), rank) in tasks.levels.iter().enumerate().zip(ranks.iter_mut()) {
        if used >= DOF {
            // No direction left: the lower levels cannot act.
            break;
        }
        let a = l.jacobian * nullspace;
        let b = l.target - l.jacobian * x;
        // The level's singular triplets from the symmetric eigenproblem of
        // `A A^T`, and `v = A^T u / s`: `v` is then in the row space of `A`,
        // inside the nullspace of the levels above, by construction.
        // (nalgebra's SVD of these padded, rank-deficient `A` returned `v`
        // up to 2e-3 outside it, and its singular values moved by 1e-5 under
        // 1e-16 perturbations; the lower levels then leaked into the higher
        // ones: see `tests/sot_oracle.rs`.)
        // Only the level's meaningful rows (the rest are zero padding):
        // the eigenproblem is solved at the smallest of 4, 12 and 16 rows.
        let step = if l.rows <= 4 {
            level_step_4(&a, &b, lambda2, &mut nullspace, &mut used)
        } else if l.rows <= 12 {
            level_step_12(&a, &b, lambda2, &mut nullspace, &mut used)
        } else {
            level_step_16(&a, &b, lambda2, &mut nullspace, &mut used)
        };
        let (dz, kept) = step.ok_or(WbcError::DecompositionFailed { level })?;
        *rank = kept;
        x += dz;
    }
    let mut residuals = [0.0; LEVELS];
    for (r, l) in residuals.iter_mut().zip(tasks.levels.iter()) {
        *r = (l.jacobian * x - l.target).norm();
    }
    if !x.iter().chain(residuals.iter()).all(|v| v.is_finite()) {
        return Err(WbcError::NonFiniteSolution);
    }
    out.acceleration = x;
    out.residuals = residuals;
    out.ranks = ranks;
    Ok(())
}

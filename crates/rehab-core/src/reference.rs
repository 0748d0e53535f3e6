//! Reference strategies of the seed's section III: from the patient's target
//! velocity to the schedule `sigma*` of the swing path and the LIP reference
//! `(x*, u*)` of the support leg.
//!
//! Both work in *nominal time* `tau` in `[0, T_nom]`: the swing path is the
//! nominal swing trajectory, `sigma = s(tau)`, and a path velocity is read as
//! the rate `r = d tau / dt` (1 = nominal, "normalised velocity" of the
//! seed's Fig. 7), `sigma_dot = r ds/dtau`.
//!
//! - **Time rescaling (TR)**, Eqs. (9)-(10): `tau` advances at the patient's
//!   rate, `x*(t) = x_nom(tau(t))` with the velocity scaled by `r`, and `u*`
//!   from Eq. (6): `u* = c* - c*''/omega^2 = c_nom - r^2 (c_nom - u_nom)`
//!   (the impulse of a rate step is not representable and is dropped). The
//!   CoP of this reference is not confined to the support polygon.
//! - **Online planning (OP)**, Eq. (11) and Problem 1: the target duration
//!   `T^t = (T_nom - tau) / r_t` (Eq. 11 read in normalised velocity: the
//!   patient keeps their normalised velocity until the end of the step; it is
//!   Eq. 11 exactly when the nominal path is travelled at constant speed),
//!   the planner's `T^opt`, the rate `r_opt = (T_nom - tau) / T^opt`, and
//!   `(x*, u*)` from the plan.
//!
//! Units: s, m, m/s.

use crate::lip::{AxisState, LipState};
use crate::planner::StepPlan;

/// How the reference follows the patient (selectable at run time).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// Time rescaling of the nominal gait (Eqs. 9-10): naive, CoP unconstrained.
    TimeRescaling,
    /// Online planning (Problem 1 at every tick).
    OnlinePlanning,
}

/// The reference of one tick, in the planning frame of the phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// `x*` (m, m/s).
    pub state: LipState,
    /// `u*` (m).
    pub cop: [f64; 2],
}

impl Reference {
    /// Reference DCM `xi* = c* + c*'/omega` (m).
    pub fn dcm(&self, omega: f64) -> [f64; 2] {
        self.state.dcm(omega)
    }

    /// Reference DCM rate `xi*' = omega (xi* - u*)` (m/s).
    pub fn dcm_rate(&self, omega: f64) -> [f64; 2] {
        let xi = self.dcm(omega);
        [omega * (xi[0] - self.cop[0]), omega * (xi[1] - self.cop[1])]
    }
}

/// TR, Eq. (10) and Eq. (6): the nominal plan at nominal time `tau` (s),
/// travelled at rate `rate` (dimensionless).
pub fn time_rescaled(nominal: &StepPlan, tau: f64, rate: f64) -> Reference {
    let x = nominal.state(tau);
    let u = nominal.cop(tau);
    let r2 = rate * rate;
    let one = |i: usize| {
        let a = x.axes.get(i).copied().unwrap_or_default();
        let ui = u.get(i).copied().unwrap_or(0.0);
        (AxisState::new(a.c, a.v * rate), a.c - r2 * (a.c - ui))
    };
    let (ax, ux) = one(0);
    let (ay, uy) = one(1);
    Reference {
        state: LipState { axes: [ax, ay] },
        cop: [ux, uy],
    }
}

/// OP, Eq. (11): the target duration (s) for `remaining_nominal` seconds of
/// nominal time at the patient's rate `rate` (> 0).
pub fn target_duration(remaining_nominal: f64, rate: f64) -> f64 {
    if rate > 0.0 {
        (remaining_nominal / rate).max(0.0)
    } else {
        f64::INFINITY
    }
}

/// OP: the rate that ends the step in `duration` (s): `(T_nom - tau) / T^opt`.
pub fn planned_rate(remaining_nominal: f64, duration: f64) -> f64 {
    if duration > 0.0 {
        remaining_nominal / duration
    } else {
        0.0
    }
}

/// OP: the reference at the start of the plan.
pub fn planned(plan: &StepPlan) -> Reference {
    Reference {
        state: plan.state(0.0),
        cop: plan.cop(0.0),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::planner::{plan, StepProblem};
    use crate::polygon::SupportPolygon;

    fn nominal() -> StepPlan {
        plan(&StepProblem {
            initial: LipState::from_array([-0.05, 0.06, 0.30, -0.12]),
            terminal: LipState::from_array([0.10, 0.06, 0.30, 0.12]),
            omega: 3.3,
            polygon: SupportPolygon::new([-0.10, -0.05], [0.15, 0.05]),
            target_duration: 0.6,
            duration_bounds: [0.6, 0.6],
        })
        .unwrap()
    }

    #[test]
    fn nominal_rate_is_the_nominal_plan() {
        let p = nominal();
        let r = time_rescaled(&p, 0.2, 1.0);
        assert_eq!(r.state, p.state(0.2));
        let u = p.cop(0.2);
        assert!((r.cop[0] - u[0]).abs() < 1e-12 && (r.cop[1] - u[1]).abs() < 1e-12);
    }

    #[test]
    fn rescaled_reference_satisfies_the_lip() {
        // Held rate r: c*(t) = c_nom(r t), so c*'' = r^2 c_nom'' and Eq. (6)
        // gives u* = c* - c*''/w^2. Check against a finite difference.
        let (p, r, w, h) = (nominal(), 0.6, 3.3, 1e-4);
        let t = 0.3; // wall time, tau = r t
        let c = |t: f64| time_rescaled(&p, r * t, r).state.com();
        let acc: [f64; 2] =
            core::array::from_fn(|i| (c(t + h)[i] - 2.0 * c(t)[i] + c(t - h)[i]) / (h * h));
        let now = time_rescaled(&p, r * t, r);
        for i in 0..2 {
            let u = now.state.com()[i] - acc[i] / (w * w);
            assert!((u - now.cop[i]).abs() < 1e-5, "{u} vs {}", now.cop[i]);
            // and the velocity is the derivative of the position
            let v = (c(t + h)[i] - c(t - h)[i]) / (2.0 * h);
            assert!((v - now.state.com_velocity()[i]).abs() < 1e-6);
        }
    }

    #[test]
    fn eq11_and_its_inverse() {
        assert!((target_duration(0.6, 0.5) - 1.2).abs() < 1e-15);
        assert!((planned_rate(0.6, 1.2) - 0.5).abs() < 1e-15);
        assert_eq!(target_duration(0.6, 0.0), f64::INFINITY);
        assert_eq!(planned_rate(0.6, 0.0), 0.0);
    }

    #[test]
    fn dcm_rate_follows_the_lip() {
        let r = Reference {
            state: LipState::from_array([0.01, 0.02, 0.3, -0.1]),
            cop: [0.0, 0.03],
        };
        let xi = r.dcm(3.3);
        let rate = r.dcm_rate(3.3);
        assert!((rate[0] - 3.3 * (xi[0] - 0.0)).abs() < 1e-15);
        assert!((rate[1] - 3.3 * (xi[1] - 0.03)).abs() < 1e-15);
    }
}

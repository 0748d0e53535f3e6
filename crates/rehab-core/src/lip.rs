//! Linear Inverted Pendulum, Eq. (6) of the seed paper: `c'' = omega^2 (c - u)`.
//!
//! Per horizontal axis, the state is the CoM position `c` (m) and velocity
//! `c'` (m/s); `u` is the CoP (m) and `omega = sqrt(g / c_z)` (rad/s).
//! The divergent component of motion (DCM) is `xi = c + c'/omega`, the
//! convergent one `zeta = c - c'/omega`:
//!
//! ```text
//! xi'   =  omega (xi - u)        zeta' = -omega (zeta - u)
//! ```
//!
//! X and Y are independent; `LipState` holds both axes in the order
//! `(c_x, c_y, v_x, v_y)` used throughout the crate and its bindings.

/// Standard gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// State of one LIP axis: CoM position (m) and velocity (m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxisState {
    /// CoM position along the axis (m).
    pub c: f64,
    /// CoM velocity along the axis (m/s).
    pub v: f64,
}

impl AxisState {
    /// A state from position (m) and velocity (m/s).
    pub const fn new(c: f64, v: f64) -> Self {
        Self { c, v }
    }

    /// Divergent component of motion `xi = c + v/omega` (m).
    pub fn dcm(&self, omega: f64) -> f64 {
        self.c + self.v / omega
    }

    /// Convergent component of motion `zeta = c - v/omega` (m).
    pub fn zeta(&self, omega: f64) -> f64 {
        self.c - self.v / omega
    }

    /// The state with the given DCM `xi` and convergent component `zeta`.
    pub fn from_components(xi: f64, zeta: f64, omega: f64) -> Self {
        Self {
            c: 0.5 * (xi + zeta),
            v: 0.5 * omega * (xi - zeta),
        }
    }

    /// Exact LIP transition over `dt` (s) with the CoP held at `u` (m).
    pub fn advance(&self, u: f64, omega: f64, dt: f64) -> Self {
        let (s, c) = (libm::sinh(omega * dt), libm::cosh(omega * dt));
        let d = self.c - u;
        Self {
            c: u + d * c + self.v / omega * s,
            v: d * omega * s + self.v * c,
        }
    }

    /// Whether both numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.c.is_finite() && self.v.is_finite()
    }
}

/// Horizontal LIP state of both axes: `(c_x, c_y, v_x, v_y)` in m and m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LipState {
    /// Axis X (forward), then axis Y (left).
    pub axes: [AxisState; 2],
}

impl LipState {
    /// From `(c_x, c_y, v_x, v_y)` in m and m/s.
    pub const fn from_array(x: [f64; 4]) -> Self {
        Self {
            axes: [AxisState::new(x[0], x[2]), AxisState::new(x[1], x[3])],
        }
    }

    /// As `(c_x, c_y, v_x, v_y)` in m and m/s.
    pub const fn to_array(&self) -> [f64; 4] {
        [
            self.axes[0].c,
            self.axes[1].c,
            self.axes[0].v,
            self.axes[1].v,
        ]
    }

    /// CoM position `(c_x, c_y)` (m).
    pub const fn com(&self) -> [f64; 2] {
        [self.axes[0].c, self.axes[1].c]
    }

    /// CoM velocity `(v_x, v_y)` (m/s).
    pub const fn com_velocity(&self) -> [f64; 2] {
        [self.axes[0].v, self.axes[1].v]
    }

    /// DCM `(xi_x, xi_y)` (m).
    pub fn dcm(&self, omega: f64) -> [f64; 2] {
        [self.axes[0].dcm(omega), self.axes[1].dcm(omega)]
    }

    /// Exact transition over `dt` (s) with the CoP held at `cop` (m).
    pub fn advance(&self, cop: [f64; 2], omega: f64, dt: f64) -> Self {
        Self {
            axes: [
                self.axes[0].advance(cop[0], omega, dt),
                self.axes[1].advance(cop[1], omega, dt),
            ],
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.axes[0].is_finite() && self.axes[1].is_finite()
    }
}

/// `omega = sqrt(g / height)` (rad/s) for a CoM height in metres.
pub fn omega_from_height(height_m: f64) -> f64 {
    libm::sqrt(GRAVITY / height_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_round_trip() {
        let w = 3.3;
        let s = AxisState::new(0.02, -0.31);
        let back = AxisState::from_components(s.dcm(w), s.zeta(w), w);
        assert!((back.c - s.c).abs() < 1e-15 && (back.v - s.v).abs() < 1e-15);
    }

    #[test]
    fn advance_matches_component_dynamics() {
        // xi(t) = u + (xi0 - u) e^{wt}, zeta(t) = u + (zeta0 - u) e^{-wt}
        let (w, u, dt) = (3.3, 0.04, 0.37);
        let s = AxisState::new(-0.05, 0.3);
        let n = s.advance(u, w, dt);
        let xi = u + (s.dcm(w) - u) * libm::exp(w * dt);
        let zeta = u + (s.zeta(w) - u) * libm::exp(-w * dt);
        assert!((n.dcm(w) - xi).abs() < 1e-13);
        assert!((n.zeta(w) - zeta).abs() < 1e-13);
    }

    #[test]
    fn state_array_order() {
        let x = LipState::from_array([1.0, 2.0, 3.0, 4.0]);
        assert_eq!(x.com(), [1.0, 2.0]);
        assert_eq!(x.com_velocity(), [3.0, 4.0]);
        assert_eq!(x.to_array(), [1.0, 2.0, 3.0, 4.0]);
    }
}

//! The reduced plant's dynamics: the LIP with the CoP saturated to what the
//! feet on the ground can reach, the swing leg, the footsteps, and the fall
//! criterion.
//!
//! Fall criterion (fixed before any map is run, never tuned to a claim): at
//! every touchdown, and at the end of the walk, the DCM must lie inside the
//! hull of the feet on the ground (their reachable CoP region); and at any
//! time the DCM must stay within 0.5 m of the support (a diverged walk).
//!
//! Reachable CoP: each foot's rectangle shrunk by `reachable_loss_m` on every
//! side (0 by default): the CoP a real foot reaches is smaller than its sole.

use rehab_core::kinematics::Side;
use rehab_core::lip::LipState;
use rehab_core::polygon::SupportPolygon;

use super::hull::ConvexPolygon;

/// Settings of the reduced plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LipPlantConfig {
    /// LIP frequency (rad/s).
    pub omega: f64,
    /// Tick (s).
    pub dt_s: f64,
    /// Sole rectangle in the sole frame (m), left foot (mirrored for the right).
    pub foot: SupportPolygon,
    /// Loss of reachable CoP range per side (m).
    pub reachable_loss_m: f64,
    /// Standing CoM along `x` in the sole frame (m): where the walk's
    /// schedule starts at rest, the gait's CoP cost origin
    /// (`GaitParams::cop_origin_x_m`).
    pub standing_com_x_m: f64,
    /// Swing-leg joint inertias (kg m^2), hip abduction .. ankle inversion.
    pub swing_inertia: [f64; 6],
    /// Viscous joint damping (N m s/rad).
    pub swing_damping: [f64; 6],
}

impl Default for LipPlantConfig {
    fn default() -> Self {
        Self {
            omega: rehab_core::lip::omega_from_height(0.90),
            dt_s: 0.001,
            foot: SupportPolygon::new([-0.073, -0.0358], [0.2275, 0.0358]),
            reachable_loss_m: 0.0,
            standing_com_x_m: rehab_core::gait::GaitParams::default().cop_origin_x_m,
            swing_inertia: [1.2, 0.6, 1.8, 0.6, 0.06, 0.04],
            swing_damping: [2.0; 6],
        }
    }
}

/// Why the walk was declared a fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FallReason {
    /// At touchdown the DCM was outside the hull of both feet, by this much (m).
    TouchdownCapture(f64),
    /// At the end the DCM was outside the stance, by this much (m).
    FinalCapture(f64),
    /// The DCM went further than 0.5 m from the support.
    Diverged,
    /// The full-body plant fell: pelvis tilt above 45 deg or the pelvis
    /// below 0.5 m ([`crate::rapier::FALL_TILT_RAD`],
    /// [`crate::rapier::FALL_PELVIS_HEIGHT_M`]).
    Body,
}

/// The reduced plant.
#[derive(Clone, Debug)]
pub struct LipPlant {
    cfg: LipPlantConfig,
    /// CoM state (world).
    pub state: LipState,
    /// CoP applied during the last step (world).
    pub cop: [f64; 2],
    /// Sole-frame origins of the feet (world): left, right.
    pub feet: [[f64; 2]; 2],
    /// The swinging leg, with its joints (rad) and rates (rad/s).
    pub swing: Option<Side>,
    /// Swing-leg joints (rad) and rates (rad/s), left-leg convention.
    pub q: [f64; 6],
    /// See `q`.
    pub q_dot: [f64; 6],
    footsteps: Vec<[f64; 2]>,
    next_footstep: usize,
    /// Fall, if any.
    pub fall: Option<FallReason>,
    /// Time (s).
    pub time_s: f64,
}

impl LipPlant {
    /// Standing at rest between both feet, `standing_com_x_m` ahead of the
    /// sole origins (the schedule's rest point), the given footsteps
    /// to come (`footsteps[0..2]` are the standing left and right feet).
    pub fn new(cfg: LipPlantConfig, footsteps: &[[f64; 2]]) -> Self {
        let left = footsteps.first().copied().unwrap_or([0.0, 0.0858]);
        let right = footsteps.get(1).copied().unwrap_or([0.0, -0.0858]);
        let state = LipState::from_array([
            0.5 * (left[0] + right[0]) + cfg.standing_com_x_m,
            0.5 * (left[1] + right[1]),
            0.0,
            0.0,
        ]);
        Self {
            cfg,
            state,
            cop: state.com(),
            feet: [left, right],
            swing: None,
            q: [0.0; 6],
            q_dot: [0.0; 6],
            footsteps: footsteps.to_vec(),
            next_footstep: 2,
            fall: None,
            time_s: 0.0,
        }
    }

    /// The reachable CoP region of one foot (world).
    pub fn foot_polygon(&self, side: Side) -> SupportPolygon {
        let f = self.feet[side.index()];
        let r = self.cfg.foot;
        let (lo_y, hi_y) = match side {
            Side::Left => (r.min[1], r.max[1]),
            Side::Right => (-r.max[1], -r.min[1]),
        };
        let l = self.cfg.reachable_loss_m;
        SupportPolygon::new(
            [f[0] + r.min[0] + l, f[1] + lo_y + l],
            [f[0] + r.max[0] - l, f[1] + hi_y - l],
        )
    }

    /// The reachable CoP region of the feet on the ground.
    pub fn support(&self) -> ConvexPolygon {
        match self.swing {
            Some(s) => {
                let stance = if s == Side::Left {
                    Side::Right
                } else {
                    Side::Left
                };
                ConvexPolygon::of_rectangles(&[self.foot_polygon(stance)])
            }
            None => ConvexPolygon::of_rectangles(&[
                self.foot_polygon(Side::Left),
                self.foot_polygon(Side::Right),
            ]),
        }
    }

    /// DCM (m, world).
    pub fn dcm(&self) -> [f64; 2] {
        self.state.dcm(self.cfg.omega)
    }

    /// One tick: the desired CoP (world), the swing leg named by the
    /// controller (lifted at a single support's start, put down at its end on
    /// the next footstep, re-seated at lift-off on `swing_start`: joints
    /// (rad) and rates (rad/s), the path's start and its nominal velocity
    /// there), the swing torques (left-leg convention) and the patient's.
    pub fn step(
        &mut self,
        desired_cop: [f64; 2],
        swing: Option<Side>,
        torque: &[f64; 6],
        patient: &[f64; 6],
        swing_start: (&[f64; 6], &[f64; 6]),
    ) {
        // Lift-off and touchdown.
        if swing != self.swing {
            if let Some(landing) = self.swing {
                if let Some(f) = self.footsteps.get(self.next_footstep).copied() {
                    self.feet[landing.index()] = f;
                }
                self.next_footstep += 1;
                self.swing = None;
                self.check_capture(false);
            }
            if swing.is_some() {
                self.q = *swing_start.0;
                self.q_dot = *swing_start.1;
            }
            self.swing = swing;
        }
        let dt = self.cfg.dt_s;
        let support = self.support();
        let cop = if desired_cop[0].is_finite() && desired_cop[1].is_finite() {
            support.project(desired_cop)
        } else {
            self.cop
        };
        self.cop = cop;
        self.state = self.state.advance(cop, self.cfg.omega, dt);
        if self.swing.is_some() {
            for j in 0..6 {
                let acc = (torque[j] + patient[j] - self.cfg.swing_damping[j] * self.q_dot[j])
                    / self.cfg.swing_inertia[j];
                self.q_dot[j] += acc * dt;
                self.q[j] += self.q_dot[j] * dt;
            }
        }
        if self.fall.is_none() && support.signed_distance(self.dcm()) > 0.5 {
            self.fall = Some(FallReason::Diverged);
        }
        self.time_s += dt;
    }

    /// Checks the DCM against the feet on the ground (a touchdown or the end).
    pub fn check_capture(&mut self, end: bool) {
        let d = self.support().signed_distance(self.dcm());
        if d > 0.0 && self.fall.is_none() {
            self.fall = Some(if end {
                FallReason::FinalCapture(d)
            } else {
                FallReason::TouchdownCapture(d)
            });
        }
    }
}

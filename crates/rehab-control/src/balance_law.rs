//! [`BalanceLaw`]: the full-body standing balance of
//! [`rehab_core::balance`] (floating-base estimate, DCM admittance of
//! Eq. 7, SoT1 of Appendix A) as a [`ControlLaw`] of the executive. Each
//! tick it sends a PD command with the SoT's joint targets `(q*, q*')`
//! (rad, rad/s) and the device gains (Eq. 8: `tau = Kp (q* - q) +
//! Kd (q*' - q')`, [`DEVICE_KP`], [`DEVICE_KD`]), no feed-forward.
//!
//! The anchor (soles flat on the ground `z = 0`, pelvis at `(x, y) =
//! (0, 0)` unless set with [`BalanceLaw::with_anchor`]) is latched from the
//! first state. The time step is the plant-time difference of successive
//! states (the nominal period for the first tick). A tick whose balance
//! step fails holds the last good targets; [`BalanceLaw::fault_ticks`]
//! counts them and [`BalanceLaw::last_output`] shows the reason.

use rehab_core::balance::{BalanceError, BalanceGains, BalanceOutput, StandingBalance};
use rehab_core::kinematics::{
    Model, PostureError, STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M,
};

use rehab_hal::device::{DEVICE_KD, DEVICE_KP};
use rehab_hal::exec::{ControlLaw, LawStep};
use rehab_hal::msg::{JointCommand, JointState, JOINTS};

use crate::measurement::{balance_measurement, NOMINAL_PERIOD_S};

/// Why a [`BalanceLaw`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BalanceLawError {
    /// No standing posture for the model.
    Posture(PostureError),
    /// The controller refused its settings.
    Balance(BalanceError),
    /// [`crate::executive::LawKind::Walk`] needs a gait
    /// ([`crate::executive::ExecutiveLaw::walk`]).
    NeedsGait,
}

impl std::fmt::Display for BalanceLawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Posture(e) => write!(f, "{e}"),
            Self::Balance(e) => write!(f, "{e}"),
            Self::NeedsGait => write!(f, "the walk law needs its gait"),
        }
    }
}

impl std::error::Error for BalanceLawError {}

/// Standing balance as an executive law (see the module docs).
#[derive(Clone, Debug)]
pub struct BalanceLaw {
    model: Model,
    balance: StandingBalance,
    kp: [f64; JOINTS],
    kd: [f64; JOINTS],
    pelvis_xy_m: [f64; 2],
    ground_z_m: f64,
    duration_s: f64,
    t0: f64,
    last_time_s: Option<f64>,
    last: Option<BalanceOutput>,
    start_error: Option<BalanceError>,
    fault_ticks: u64,
}

impl BalanceLaw {
    /// A law standing in `standing_rad` (posture reference and initial
    /// targets) with `gains`, finishing after `duration_s` of plant time.
    ///
    /// # Errors
    /// [`BalanceLawError::Balance`] for invalid settings.
    pub fn new(
        model: &Model,
        gains: BalanceGains,
        standing_rad: [f64; JOINTS],
        duration_s: f64,
    ) -> Result<Self, BalanceLawError> {
        let balance = StandingBalance::new(gains, standing_rad, standing_rad)
            .map_err(BalanceLawError::Balance)?;
        Ok(Self {
            model: model.clone(),
            balance,
            kp: DEVICE_KP,
            kd: DEVICE_KD,
            pelvis_xy_m: [0.0; 2],
            ground_z_m: 0.0,
            duration_s,
            t0: 0.0,
            last_time_s: None,
            last: None,
            start_error: None,
            fault_ticks: 0,
        })
    }

    /// The law with default gains in the model's default standing posture
    /// (the one the device's standing law holds).
    ///
    /// # Errors
    /// No posture, or invalid settings.
    pub fn device(model: &Model, duration_s: f64) -> Result<Self, BalanceLawError> {
        let q = model
            .standing_posture(STANDING_PELVIS_LOWERING_M, STANDING_PELVIS_FORWARD_M)
            .map_err(BalanceLawError::Posture)?;
        Self::new(model, BalanceGains::default(), q, duration_s)
    }

    /// Sets the world position of the anchor: pelvis `(x, y)` (m) and the
    /// ground height (m) at start.
    pub fn with_anchor(mut self, pelvis_xy_m: [f64; 2], ground_z_m: f64) -> Self {
        self.pelvis_xy_m = pelvis_xy_m;
        self.ground_z_m = ground_z_m;
        self
    }

    /// The core controller.
    pub fn balance(&self) -> &StandingBalance {
        &self.balance
    }

    /// The last tick's output.
    pub fn last_output(&self) -> Option<&BalanceOutput> {
        self.last.as_ref()
    }

    /// Why [`ControlLaw::start`] failed, if it did (every tick then holds).
    pub fn start_error(&self) -> Option<BalanceError> {
        self.start_error
    }

    /// Ticks that held the last good targets.
    pub fn fault_ticks(&self) -> u64 {
        self.fault_ticks
    }
}

impl ControlLaw for BalanceLaw {
    fn start(&mut self, first: &JointState) {
        self.t0 = first.plant_time_s;
        self.last_time_s = None;
        self.start_error = self
            .balance
            .start(
                &self.model,
                &balance_measurement(first),
                self.pelvis_xy_m,
                self.ground_z_m,
            )
            .err();
    }

    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep {
        let dt = match self.last_time_s {
            Some(t) => state.plant_time_s - t,
            None => NOMINAL_PERIOD_S,
        };
        // A plant that has not stepped since the last state (one waiting for
        // its first command publishes the same instant again) gets the same
        // targets: no time passed, so nothing is integrated, and it is not a
        // fault. Time going backwards is left to the stack's own checks.
        if dt == 0.0 {
            if let Some(last) = &self.last {
                *command = JointCommand::pd(
                    state.sequence,
                    last.joint_position_target_rad,
                    last.joint_velocity_target_rad_s,
                    self.kp,
                    self.kd,
                    [0.0; JOINTS],
                );
                return LawStep::Continue;
            }
        }
        self.last_time_s = Some(state.plant_time_s);
        let out = self
            .balance
            .step(&self.model, &balance_measurement(state), dt);
        if out.fault.is_some() {
            self.fault_ticks += 1;
        }
        *command = JointCommand::pd(
            state.sequence,
            out.joint_position_target_rad,
            out.joint_velocity_target_rad_s,
            self.kp,
            self.kd,
            [0.0; JOINTS],
        );
        self.last = Some(out);
        if state.plant_time_s - self.t0 >= self.duration_s {
            LawStep::Finished
        } else {
            LawStep::Continue
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_instant_repeats_the_targets_without_a_fault() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
        let model = rehab_hal::load_model_file(path).unwrap();
        let q = model
            .standing_posture(STANDING_PELVIS_LOWERING_M, STANDING_PELVIS_FORWARD_M)
            .unwrap();
        let mut law = BalanceLaw::device(&model, 10.0).unwrap();
        let mut state = JointState {
            sequence: 1,
            plant_time_s: 0.0,
            position_rad: q,
            foot_force_n: [735.0, 735.0],
            foot_cop_m: [[0.05, 0.086], [0.05, -0.086]],
            ..JointState::default()
        };
        law.start(&state);
        let mut first = JointCommand::default();
        law.step(&state, &mut first);
        // The same instant again, as a waiting plant publishes it.
        state.sequence = 2;
        let mut again = JointCommand::default();
        law.step(&state, &mut again);
        assert_eq!(law.fault_ticks(), 0);
        assert_eq!(again.state_sequence, 2);
        assert_eq!(again.position_rad, first.position_rad);
        assert_eq!(again.velocity_rad_s, first.velocity_rad_s);
        // Time moves on: a regular tick.
        state.sequence = 3;
        state.plant_time_s = 1e-3;
        let mut next = JointCommand::default();
        law.step(&state, &mut next);
        assert_eq!(law.fault_ticks(), 0);
    }
}

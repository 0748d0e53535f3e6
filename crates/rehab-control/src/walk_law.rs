//! [`WalkLaw`]: the whole-body walk of [`rehab_core::walking`] (the
//! seed's controller: Virtual Guides Eqs. 3-5, the planner of Problem 1 or
//! time rescaling, DCM admittance Eq. 7, SoT1/SoT2 of Appendix A) as a
//! [`ControlLaw`] of the executive.
//!
//! Each tick sends a PD command (Eq. 8, `tau = Kp (q* - q) + Kd (q*' -
//! q')`): the support joints at the device gains ([`DEVICE_KP`],
//! [`DEVICE_KD`]) towards the stack's targets, the swing leg at the
//! Virtual Guide's gains towards `(P(sigma*), sigma_dot* T(sigma*))`, which
//! is the guide's torque of Eq. (3) evaluated by the drives.
//!
//! The walk is the nominal gait's ([`NominalGait`]): its LIP cycle, its
//! swing leg as the path `P(sigma)` (sampled at 100 Hz), started from and
//! ended in the gait's staggered stance
//! ([`NominalGait::staggered_stance`]); every swing is a whole nominal
//! step. The target rate is injected ([`InjectedRate`], the seed's
//! protocol) or read from the patient through Eq. (5) (`None`).
//!
//! The law finishes `hold_s` after the schedule is over. A tick whose
//! walk step fails holds the last good targets ([`WalkLaw::fault_ticks`]).

use rehab_core::controller::{Controller, ControllerParams, DoubleSupportCop, Telemetry};
use rehab_core::gait::{periodic_cycle, PhaseKind, Stance};
use rehab_core::kinematics::{mirror_leg, Model, Side, JOINT_COUNT, LEG_JOINTS};
use rehab_core::reference::Strategy;
use rehab_core::walking::{PostureSchedule, WalkError, WalkGains, WalkOutput, WholeBodyWalk};

use rehab_hal::device::{DEVICE_KD, DEVICE_KP};
use rehab_hal::exec::{ControlLaw, LawStep};
use rehab_hal::gait_gen::{GaitPhase, NominalGait, StaggeredStance};
use rehab_hal::msg::{JointCommand, JointState};

use crate::measurement::{balance_measurement, NOMINAL_PERIOD_S};
use crate::step_rates::StepRates;

/// Sample period of the swing path handed to the controller (s).
pub const PATH_SAMPLE_S: f64 = 0.01;

/// The seed's injected target rate: `level` from `start_s` for
/// `length_s` into every single support, 1 elsewhere; with `per_step`, the
/// level of step `k` is its `k`-th rate (a pre-recorded protocol per step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InjectedRate {
    /// Rate during the drop (1 = nominal velocity).
    pub level: f64,
    /// Start of the drop from the start of each single support (s).
    pub start_s: f64,
    /// Length of the drop (s).
    pub length_s: f64,
    /// The drop's level per step, in place of `level` (empty: `level` in
    /// every step).
    pub per_step: StepRates,
}

impl InjectedRate {
    /// The nominal rate throughout.
    pub const NOMINAL: Self = Self {
        level: 1.0,
        start_s: 0.0,
        length_s: 0.0,
        per_step: StepRates::EMPTY,
    };

    /// A rate per step (the last repeating) over each whole single support.
    pub fn per_step(rates: StepRates) -> Self {
        Self {
            level: 1.0,
            start_s: 0.0,
            length_s: f64::INFINITY,
            per_step: rates,
        }
    }

    /// The rate at `phase_time_s` into the single support of step `step`
    /// (1-based).
    pub fn rate(&self, step: usize, phase_time_s: f64) -> f64 {
        if phase_time_s >= self.start_s && phase_time_s < self.start_s + self.length_s {
            self.per_step.at(step).unwrap_or(self.level)
        } else {
            1.0
        }
    }
}

/// What to walk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkPlan {
    /// Steps (each a whole nominal swing).
    pub steps: usize,
    /// TR or OP.
    pub strategy: Strategy,
    /// Injected target rate, or `None` to read Eq. (5).
    pub rate: Option<InjectedRate>,
    /// Saturation of the rate read by Eq. (5)
    /// ([`ControllerParams::rate_bounds`]).
    pub rate_bounds: [f64; 2],
    /// Filter on the rate read by Eq. (5), s
    /// ([`ControllerParams::reading_filter_s`]).
    pub reading_filter_s: f64,
    /// Standing time after the schedule (s).
    pub hold_s: f64,
    /// OP: Problem 1's polygon shrunk by this while it replans (m;
    /// [`ControllerParams::replan_margin_m`]).
    pub replan_margin_m: f64,
    /// OP: the lateral sides shrunk by this more (m;
    /// [`ControllerParams::replan_lateral_margin_m`]).
    pub replan_lateral_margin_m: f64,
}

impl Default for WalkPlan {
    fn default() -> Self {
        Self {
            steps: 10,
            strategy: Strategy::OnlinePlanning,
            rate: Some(InjectedRate::NOMINAL),
            rate_bounds: ControllerParams::default().rate_bounds,
            reading_filter_s: ControllerParams::default().reading_filter_s,
            hold_s: 1.0,
            replan_margin_m: ControllerParams::default().replan_margin_m,
            replan_lateral_margin_m: ControllerParams::default().replan_lateral_margin_m,
        }
    }
}

/// Why a [`WalkLaw`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum WalkLawError {
    /// The gait has no double support to stand in.
    NoStance,
    /// No periodic LIP cycle for the gait's figures.
    Cycle(String),
    /// The controller refused the gait or the plan.
    Controller(String),
    /// The walk refused its settings.
    Walk(WalkError),
    /// The gait's joint trajectories do not make a posture schedule.
    Posture(String),
}

impl std::fmt::Display for WalkLawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoStance => write!(f, "the gait has no double-support sample"),
            Self::Cycle(e) => write!(f, "LIP cycle: {e}"),
            Self::Controller(e) => write!(f, "controller: {e}"),
            Self::Walk(e) => write!(f, "{e}"),
            Self::Posture(e) => write!(f, "posture schedule: {e}"),
        }
    }
}

impl std::error::Error for WalkLawError {}

/// A touchdown, as measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    /// Step number (1-based).
    pub step: usize,
    /// The foot.
    pub side: Side,
    /// Where its sole origin landed (m, world `x`, `y`).
    pub landed_m: [f64; 2],
    /// The schedule's footstep (m).
    pub footstep_m: [f64; 2],
    /// Plant time (s).
    pub time_s: f64,
}

/// The whole-body walk as an executive law (see the module docs).
#[derive(Clone, Debug)]
pub struct WalkLaw {
    model: Model,
    walk: WholeBodyWalk,
    stance: StaggeredStance,
    plan: WalkPlan,
    guide_kp: [f64; LEG_JOINTS],
    guide_kd: [f64; LEG_JOINTS],
    last_time_s: Option<f64>,
    done_at_s: Option<f64>,
    last: Option<WalkOutput>,
    start_error: Option<WalkError>,
    fault_ticks: u64,
    landings: Vec<Landing>,
    single_support_s: Vec<f64>,
    phase: Option<(PhaseKind, usize)>,
    phase_start_s: f64,
    phase_events: bool,
}

/// The gait's swing leg (right leg, right convention) as the controller's
/// left-leg path, sampled every [`PATH_SAMPLE_S`].
fn left_path(gait: &NominalGait) -> Vec<[f64; LEG_JOINTS]> {
    let every = (PATH_SAMPLE_S * gait.rate_hz).round().max(1.0) as usize;
    gait.swing_leg()
        .iter()
        .step_by(every)
        .map(mirror_leg)
        .collect()
}

/// The controller a [`WalkLaw`] of `plan` on `gait` runs (its default
/// parameters with the plan's strategy, the staggered stance, the gait's
/// swing leg as the path): a replay of a full-body log builds the same one.
///
/// # Errors
/// See [`WalkLawError`].
pub fn walk_controller(gait: &NominalGait, plan: &WalkPlan) -> Result<Controller, WalkLawError> {
    let cycle = periodic_cycle(&gait.params).map_err(|e| WalkLawError::Cycle(e.to_string()))?;
    let params = ControllerParams {
        strategy: plan.strategy,
        stance: Stance::Staggered,
        double_support_cop: DoubleSupportCop::Continuous,
        rate_bounds: plan.rate_bounds,
        reading_filter_s: plan.reading_filter_s,
        replan_margin_m: plan.replan_margin_m,
        replan_lateral_margin_m: plan.replan_lateral_margin_m,
        ..ControllerParams::default()
    };
    let path = left_path(gait);
    let every = (PATH_SAMPLE_S * gait.rate_hz).round().max(1.0);
    Controller::new(&cycle, plan.steps, &path, every / gait.rate_hz, params)
        .map_err(|e| WalkLawError::Controller(e.to_string()))
}

/// The nominal gait's joint trajectories as the stacks' posture schedule,
/// sampled every [`PATH_SAMPLE_S`].
///
/// # Errors
/// [`WalkLawError::Posture`] if the gait has too many or too few samples.
pub fn posture_schedule(gait: &NominalGait) -> Result<PostureSchedule, WalkLawError> {
    let every = (PATH_SAMPLE_S * gait.rate_hz).round().max(1.0) as usize;
    let of = |phase: GaitPhase| -> Vec<[f64; JOINT_COUNT]> {
        gait.samples
            .iter()
            .filter(|s| s.phase == phase)
            .step_by(every)
            .map(|s| s.q)
            .collect()
    };
    PostureSchedule::new(
        &of(GaitPhase::Double),
        &of(GaitPhase::Single),
        every as f64 / gait.rate_hz,
    )
    .map_err(|e| WalkLawError::Posture(e.to_string()))
}

impl WalkLaw {
    /// The walk of `plan` on `gait` with `gains` and the controller's
    /// default parameters (its strategy set by the plan).
    ///
    /// # Errors
    /// See [`WalkLawError`].
    pub fn new(
        model: &Model,
        gait: &NominalGait,
        plan: WalkPlan,
        gains: WalkGains,
    ) -> Result<Self, WalkLawError> {
        let stance = gait.staggered_stance().ok_or(WalkLawError::NoStance)?;
        let controller = walk_controller(gait, &plan)?;
        let params = *controller.params();
        let walk = WholeBodyWalk::new(gains, controller, stance.q_rad)
            .map_err(WalkLawError::Walk)?
            .with_posture(posture_schedule(gait)?);
        Ok(Self {
            model: model.clone(),
            walk,
            stance,
            plan,
            guide_kp: params.guide.kp,
            guide_kd: params.guide.kd,
            last_time_s: None,
            done_at_s: None,
            last: None,
            start_error: None,
            fault_ticks: 0,
            landings: Vec::with_capacity(plan.steps + 1),
            single_support_s: Vec::with_capacity(plan.steps + 1),
            phase: None,
            phase_start_s: 0.0,
            phase_events: false,
        })
    }

    /// Tracks the swing leg with `kp` (N m/rad) and `kd` (N m s/rad)
    /// instead of the Virtual Guide's gains.
    pub fn with_swing_gains(mut self, kp: [f64; LEG_JOINTS], kd: [f64; LEG_JOINTS]) -> Self {
        self.guide_kp = kp;
        self.guide_kd = kd;
        self
    }

    /// Prints a JSON line on stdout at every phase change and touchdown
    /// (`{"event":"phase",...}`, `{"event":"touchdown",...}`): the
    /// executive process's progress, for people and for the process tests.
    /// It is a write from the control loop, about twice a second and only
    /// at those instants, formatted on the stack; an executive that cannot
    /// afford a blocking stdout leaves it off and reads
    /// [`WalkLaw::landings`] and the log instead.
    pub fn set_phase_events(&mut self, on: bool) {
        self.phase_events = on;
    }

    /// The stance the plant must start in.
    pub fn stance(&self) -> &StaggeredStance {
        &self.stance
    }

    /// The core walk.
    pub fn walk(&self) -> &WholeBodyWalk {
        &self.walk
    }

    /// The last tick's output.
    pub fn last_output(&self) -> Option<&WalkOutput> {
        self.last.as_ref()
    }

    /// The last tick's controller telemetry.
    pub fn telemetry(&self) -> Option<&Telemetry> {
        self.last.as_ref().map(|o| &o.telemetry)
    }

    /// Why [`ControlLaw::start`] failed, if it did.
    pub fn start_error(&self) -> Option<WalkError> {
        self.start_error
    }

    /// Ticks that held the last good targets.
    pub fn fault_ticks(&self) -> u64 {
        self.fault_ticks
    }

    /// The touchdowns so far.
    pub fn landings(&self) -> &[Landing] {
        &self.landings
    }

    /// Durations of the completed single supports (s).
    pub fn single_support_durations_s(&self) -> &[f64] {
        &self.single_support_s
    }

    /// Whether the schedule is over.
    pub fn is_done(&self) -> bool {
        self.walk.is_done()
    }

    fn command(&self, sequence: u64, out: &WalkOutput, command: &mut JointCommand) {
        let mut kp = DEVICE_KP;
        let mut kd = DEVICE_KD;
        if let Some(s) = out.swing {
            let o = s.first_joint();
            kp[o..o + LEG_JOINTS].copy_from_slice(&self.guide_kp);
            kd[o..o + LEG_JOINTS].copy_from_slice(&self.guide_kd);
        }
        *command = JointCommand::pd(
            sequence,
            out.joint_position_target_rad,
            out.joint_velocity_target_rad_s,
            kp,
            kd,
            out.feedforward_nm,
        );
    }

    fn record(&mut self, out: &WalkOutput, time_s: f64) {
        let t = &out.telemetry;
        let now = t.phase.map(|k| (k, t.step));
        if now != self.phase {
            if let Some((PhaseKind::Single, _)) = self.phase {
                self.single_support_s.push(time_s - self.phase_start_s);
            }
            self.phase = now;
            self.phase_start_s = time_s;
            if self.phase_events {
                let kind = now.map_or("done".to_string(), |(k, _)| format!("{k:?}"));
                println!(
                    "{{\"event\":\"phase\",\"phase\":\"{kind}\",\"step\":{},\"plant_time_s\":{time_s}}}",
                    t.step
                );
            }
        }
        if let Some((side, landed_m)) = out.landed {
            let feet = self.walk.controller().schedule().footsteps();
            let step = self.landings.len() + 1;
            let footstep_m = feet.get(step + 1).copied().unwrap_or([f64::NAN; 2]);
            self.landings.push(Landing {
                step,
                side,
                landed_m,
                footstep_m,
                time_s,
            });
            if self.phase_events {
                println!(
                    "{{\"event\":\"touchdown\",\"step\":{step},\"landed_m\":[{},{}],\"footstep_m\":[{},{}],\"plant_time_s\":{time_s}}}",
                    landed_m[0], landed_m[1], footstep_m[0], footstep_m[1]
                );
            }
        }
    }
}

impl ControlLaw for WalkLaw {
    fn start(&mut self, first: &JointState) {
        self.last_time_s = None;
        self.start_error = self
            .walk
            .start(&self.model, &balance_measurement(first), 0.0)
            .err();
    }

    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep {
        let dt = match self.last_time_s {
            Some(t) => state.plant_time_s - t,
            None => NOMINAL_PERIOD_S,
        };
        // A repeated plant instant: the same targets, nothing integrated.
        if dt == 0.0 {
            if let Some(last) = self.last {
                self.command(state.sequence, &last, command);
                return LawStep::Continue;
            }
        }
        self.last_time_s = Some(state.plant_time_s);
        let rate = match self.plan.rate {
            Some(r) => {
                let t = self.walk.controller().telemetry();
                if t.phase == Some(PhaseKind::Single) {
                    r.rate(t.step, t.phase_time_s + dt)
                } else {
                    1.0
                }
            }
            None => f64::NAN,
        };
        let out = self
            .walk
            .step(&self.model, &balance_measurement(state), rate, dt);
        if out.fault.is_some() {
            self.fault_ticks += 1;
        }
        self.record(&out, state.plant_time_s);
        self.command(state.sequence, &out, command);
        self.last = Some(out);
        if self.walk.is_done() {
            let done = *self.done_at_s.get_or_insert(state.plant_time_s);
            if state.plant_time_s - done >= self.plan.hold_s {
                return LawStep::Finished;
            }
        }
        LawStep::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::InjectedRate;
    use crate::step_rates::StepRates;

    #[test]
    fn an_injected_rate_per_step_gives_each_step_its_level_inside_the_window() {
        // The seed's square wave: the same level in every step.
        let wave = InjectedRate {
            level: 0.6,
            start_s: 0.2,
            length_s: 0.3,
            ..InjectedRate::NOMINAL
        };
        assert_eq!(wave.rate(1, 0.1), 1.0);
        assert_eq!(wave.rate(1, 0.2), 0.6);
        assert_eq!(wave.rate(7, 0.49), 0.6);
        assert_eq!(wave.rate(7, 0.5), 1.0);
        // One level a step, the last repeating, over whole single supports.
        let steps = InjectedRate::per_step(StepRates::new(&[1.0, 0.6, 0.8]).unwrap());
        for (step, want) in [(1, 1.0), (2, 0.6), (3, 0.8), (4, 0.8), (10, 0.8)] {
            assert_eq!(steps.rate(step, 0.0), want, "step {step}");
            assert_eq!(steps.rate(step, 1.9), want, "step {step}");
        }
        // Per-step levels inside a window: outside it, nominal.
        let windowed = InjectedRate {
            start_s: 0.3,
            length_s: 0.2,
            ..steps
        };
        assert_eq!(windowed.rate(2, 0.1), 1.0);
        assert_eq!(windowed.rate(2, 0.35), 0.6);
        assert_eq!(InjectedRate::NOMINAL.rate(3, 0.5), 1.0);
    }
}

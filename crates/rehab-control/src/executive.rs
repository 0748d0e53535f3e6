//! The laws an executive can run, chosen at start-up ([`LawKind`]), behind
//! one [`ControlLaw`]: joint PD to the standing posture, the standing
//! balance ([`BalanceLaw`]: Eq. 7 and SoT1) and the whole-body walk
//! ([`WalkLaw`]: Eqs. 3-5, Problem 1 or TR, Eq. 7, SoT1/SoT2).

use rehab_core::kinematics::Model;
use rehab_hal::exec::{ControlLaw, LawStep};
use rehab_hal::msg::{JointCommand, JointState};

use crate::balance_law::{BalanceLaw, BalanceLawError};
use crate::walk_law::{WalkLaw, WalkLawError, WalkPlan};

/// The control laws an executive can run, chosen at start-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    /// Joint PD to the standing posture ([`rehab_hal::exec::StandingLaw`]).
    Standing,
    /// DCM admittance and the stack of tasks SoT1 ([`BalanceLaw`]).
    Balance,
    /// The whole-body walk of the nominal gait
    /// ([`WalkLaw`]); the plant must start in the gait's
    /// staggered stance.
    Walk,
}

/// A law of either kind.
#[derive(Clone, Debug)]
pub enum ExecutiveLaw {
    /// See [`LawKind::Standing`].
    Standing(rehab_hal::exec::StandingLaw),
    /// See [`LawKind::Balance`].
    Balance(Box<BalanceLaw>),
    /// See [`LawKind::Walk`].
    Walk(Box<WalkLaw>),
}

impl ExecutiveLaw {
    /// The law of `kind` with the device's gains, for `duration_s` of plant
    /// time (`ramp_s`: the standing law's ramp to the posture). A walk
    /// needs its gait: [`Self::walk`]; asked here, it is refused.
    pub fn device(
        kind: LawKind,
        model: &Model,
        ramp_s: f64,
        duration_s: f64,
    ) -> Result<Self, BalanceLawError> {
        Ok(match kind {
            LawKind::Walk => return Err(BalanceLawError::NeedsGait),
            LawKind::Standing => Self::Standing(
                rehab_hal::exec::device_standing_law(model, ramp_s, duration_s)
                    .map_err(BalanceLawError::Posture)?,
            ),
            LawKind::Balance => Self::Balance(Box::new(BalanceLaw::device(model, duration_s)?)),
        })
    }

    /// The walk of `plan` on `gait` with the default gains.
    ///
    /// # Errors
    /// The walk law's refusal, as text.
    pub fn walk(
        model: &Model,
        gait: &rehab_hal::NominalGait,
        plan: WalkPlan,
    ) -> Result<Self, WalkLawError> {
        WalkLaw::new(model, gait, plan, Default::default()).map(|w| Self::Walk(Box::new(w)))
    }

    /// Ticks on which the balance or walk law held its targets after a
    /// fault (0 for the standing law).
    pub fn fault_ticks(&self) -> u64 {
        match self {
            Self::Standing(_) => 0,
            Self::Balance(b) => b.fault_ticks(),
            Self::Walk(w) => w.fault_ticks(),
        }
    }
}

impl ControlLaw for ExecutiveLaw {
    fn start(&mut self, first: &JointState) {
        match self {
            Self::Standing(l) => l.start(first),
            Self::Balance(l) => l.start(first),
            Self::Walk(l) => l.start(first),
        }
    }
    fn step(&mut self, state: &JointState, command: &mut JointCommand) -> LawStep {
        match self {
            Self::Standing(l) => l.step(state, command),
            Self::Balance(l) => l.step(state, command),
            Self::Walk(l) => l.step(state, command),
        }
    }
}

impl LawKind {
    /// Every kind, in the order a command line lists them.
    pub const ALL: [Self; 3] = [Self::Standing, Self::Balance, Self::Walk];

    /// `standing`, `balance` or `walk`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Standing => "standing",
            Self::Balance => "balance",
            Self::Walk => "walk",
        }
    }
}

impl std::str::FromStr for LawKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown law '{s}': standing, balance or walk"))
    }
}

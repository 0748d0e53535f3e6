//! The nominal walk at the LIP level (seed section II-C, Eq. 6): the
//! periodic single/double-support cycle (`cycle`) and the footsteps and
//! phases of an N-step walk from standing to standing, the feet side by
//! side or staggered (`sequence`).
//!
//! Frames: world `x` forward, `y` left, metres. A foot's support rectangle is
//! given in its sole frame (origin under the ankle); the planner works in a
//! frame centred on the rectangle of the support foot (single support) or on
//! the double-support rectangle (double support), so that the cost `int u^2`
//! pulls the CoP to the middle of the support, not to an edge.

pub mod cycle;
pub mod sequence;

pub use cycle::{periodic_cycle, GaitError, GaitParams, LipCycle};
pub use sequence::{Phase, PhaseKind, ScheduleError, Stance, WalkSchedule, MAX_STEPS};

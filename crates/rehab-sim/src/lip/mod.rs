//! The reduced plant: the LIP of Eq. (6) with its CoP saturated to the feet
//! on the ground (the physical limit the TR strategy breaks), a swing leg of
//! six joints with constant inertia driven by the Virtual-Guide torque plus a
//! patient torque, and footstep switching at the end of each single support.
//!
//! Units: m, m/s, rad, N m, s.

mod drag;
mod edge;
mod hull;
mod patient;
mod plant;
mod swing;
mod walk;

pub use drag::SwingDrag;
pub use edge::{SoleEdge, EDGE_M};
pub use hull::ConvexPolygon;
pub use patient::{Patient, SquareWave};
pub use plant::{FallReason, LipPlant, LipPlantConfig};
pub use swing::synthetic_swing;
pub use walk::{
    build_controller, patient_torque, run_walk, run_walk_with, step_record, PelvisPush,
    PlantSample, StepRecord, TickData, WalkConfig, WalkReport,
};

//! Plants the `rehab` controller runs against, kept apart so that a hardware
//! executive never links a simulator:
//!
//! - [`lip`]: the reduced plant, the LIP with its CoP saturated to the feet,
//!   a six-joint swing leg and patient models;
//! - [`rapier`]: the full-body plant, a rapier3d-f64 multibody (floating
//!   pelvis, 12 revolute joints, box feet on a flat ground).

#![forbid(unsafe_code)]

pub mod lip;
pub mod rapier;

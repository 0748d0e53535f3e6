//! Simulated plants of the exoskeleton with its patient.
//!
//! - [`rapier`]: the full-body plant, a rapier3d-f64 multibody (floating
//!   pelvis, 12 revolute joints, box feet on a flat ground).

#![forbid(unsafe_code)]

pub mod rapier;

//! `rehab-core`: the controller of patient-driven walking on a self-balanced
//! lower-limb exoskeleton (Brunet, Pétriaux, Di Meglio, Petit, *Enabling safe
//! walking rehabilitation on the exoskeleton Atalante*, 2023).
//!
//! `#![no_std]`, no allocation, no `unsafe`, no panics: every call does
//! bounded work and reports bad input as a typed error. Time and data come in
//! as arguments; the crate never sees a clock, a file or a socket.
#![no_std]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

// The property tests (proptest's macros name `::std`) need std in the
// extern prelude; the library itself stays no_std.
#[cfg(test)]
extern crate std;

pub mod admittance;
pub mod balance;
pub mod controller;
pub mod gait;
pub mod guide;
pub mod kinematics;
pub mod lip;
pub mod path;
pub mod planner;
pub mod polygon;
pub mod reference;
pub mod walking;
pub mod wbc;

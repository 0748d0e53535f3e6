//! `rehab-control`: the executive's control laws on top of `rehab-core`,
//! with the standard library but without any transport: each law is a
//! [`rehab_hal::exec::ControlLaw`] (the wire state in, the joint command
//! written into the caller's slot), so the same law runs in-process on a
//! simulated plant, in the executive process over iceoryx2, and in tests.
//!
//! - [`walk_law`]: the whole-body walk (Virtual Guides Eqs. 3-5, Problem 1
//!   or time rescaling, DCM admittance Eq. 7, SoT1/SoT2 of Appendix A,
//!   Eq. 8's PD);
//! - [`balance_law`]: the standing balance (Eq. 7, SoT1);
//! - [`executive`]: the law an executive runs, chosen at start-up;
//! - [`measurement`]: the wire state as the core's measurement;
//! - [`step_rates`]: a target rate per step (the seed's protocol);
//! - [`settings`]: one settings tree for every setting of a walk, read
//!   from TOML, set by path, documented from the code.
#![forbid(unsafe_code)]

pub mod balance_law;
pub mod executive;
pub mod measurement;
pub mod settings;
pub mod step_rates;
pub mod walk_law;

pub use settings::{NoiseSettings, PlannerSettings, PlantSettings, Settings, SettingsError};

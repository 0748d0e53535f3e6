//! `rehab-control`: what the executive runs on top of `rehab-core`, with
//! the standard library but without any transport.
//!
//! - [`settings`]: one settings tree for every setting of a walk, read
//!   from TOML, set by path, documented from the code.
#![forbid(unsafe_code)]

pub mod settings;

pub use settings::{Settings, SettingsError};

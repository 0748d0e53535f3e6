//! `rehab`: facade over the workspace crates.
pub use rehab_core as core;

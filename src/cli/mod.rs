//! One module per subcommand.
pub mod config;
pub mod exec;
pub mod gait;
pub mod model;
pub mod plan;
pub mod profile;
pub mod python;
pub mod records;
pub mod replay;
pub mod results;
pub mod stability;
pub mod walk;

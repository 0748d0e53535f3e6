//! One module per subcommand.
pub mod campaign;
pub mod config;
pub mod exec;
pub mod gait;
pub mod model;
pub mod plan;
pub mod python;
pub mod replay;
pub mod results;
pub mod results_campaigns;
pub mod stability;
pub mod walk;

//! One module per subcommand.
pub mod gait;
pub mod model;
pub mod plan;

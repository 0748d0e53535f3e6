//! One walk of the controller, the same wherever it is asked for: `rehab
//! walk`, `rehab.walk` in Python, the campaigns and the golden tests build a
//! [`WalkSpec`] (plant, strategy, profile, patient, sensor noise, settings),
//! run it with [`walk`] and read its [`summary_json`].
//!
//! - [`spec`]: what defines a walk, checked, and its log metadata;
//! - [`profile`]: the `--profile` syntax (who drives the swing leg);
//! - [`body`]: the robot's model and nominal gait, or another patient's;
//! - [`run`]: the walk on the reduced (`rehab_sim::lip`) or the full-body
//!   (`rehab_sim::rapier`) plant, with an observer per tick;
//! - [`log`] and [`records`]: the MCAP log of every tick;
//! - [`summary`]: the JSON summary of a walk.
//!
//! Units: m, m/s, rad, rad/s, N, N m, s, as the rest of the project.

#![forbid(unsafe_code)]

pub mod body;
pub mod log;
pub mod profile;
pub mod records;
pub mod run;
pub mod spec;
pub mod summary;

pub use body::{full_body, full_body_of};
pub use run::{fall_reason, run_on, walk};
pub use spec::{PatientBody, PlantKind, Push, Reading, StrategyKind, WalkSpec, MAX_STEPS};
pub use summary::summary_json;

//! `rehab-hal`: the std side of the controller, everything that touches the
//! OS. For now: the exoskeleton + patient model (URDF generation and
//! loading into [`rehab_core::kinematics::Model`]), the nominal gait
//! (generation, checks, CSV) and the MCAP run logger ([`log`]).

pub mod gait_gen;
pub mod log;
pub mod model;
pub mod urdf_gen;

pub use gait_gen::{generate_nominal_gait, GaitGenError, GaitShape, NominalGait};
pub use model::{load_model_file, load_model_str, ModelError};
pub use urdf_gen::{generate_urdf, Patient, PatientError};

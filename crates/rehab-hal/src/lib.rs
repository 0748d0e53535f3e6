//! `rehab-hal`: the std side of the controller, everything that touches the
//! OS: the exoskeleton + patient model (URDF generation and loading into
//! [`rehab_core::kinematics::Model`]), the nominal gait (generation,
//! checks, CSV), the MCAP run logger ([`log`]), and the joint IO between
//! an executive and a plant process: messages ([`msg`]), transports
//! ([`io`]: iceoryx2 and in-process), clocks ([`clock`]), the executive's
//! loop ([`exec`]) and the plant side's watchdog ([`plant_side`]). The
//! contract a hardware process implements: `docs/hardware.md`.

pub mod assets;
pub mod check;
pub mod clock;
pub mod device;
pub mod exec;
pub mod exec_log;
pub mod gait_gen;
pub mod io;
pub mod log;
pub mod model;
pub mod msg;
pub mod plant_side;
pub mod urdf_gen;

pub use gait_gen::{generate_nominal_gait, GaitGenError, GaitShape, NominalGait};
pub use model::{load_model_file, load_model_str, ModelError};
pub use urdf_gen::{generate_urdf, Patient, PatientError};

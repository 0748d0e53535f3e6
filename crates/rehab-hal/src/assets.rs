//! The committed model and gait, inside every binary: the exoskeleton with
//! the 1.75 m / 75 kg patient (`assets/atalante.urdf`) and its nominal gait
//! (`assets/gait/nominal.csv`, one step at 1 kHz). A binary copied to the
//! robot's computer needs no file to run them; a file given on the command
//! line (`--urdf`, `--gait`) replaces them.

use std::path::Path;

use rehab_core::kinematics::Model;

use crate::{load_model_file, load_model_str, NominalGait};

/// The committed URDF, as built in.
pub const ATALANTE_URDF: &str = include_str!("../../../assets/atalante.urdf");

/// The committed nominal gait's CSV, as built in.
pub const NOMINAL_GAIT_CSV: &str = include_str!("../../../assets/gait/nominal.csv");

/// The model of the URDF at `path`, or the built-in one.
///
/// # Errors
/// The file cannot be read or is not a model of this robot, in words
/// naming it.
pub fn model(path: Option<&Path>) -> Result<Model, String> {
    match path {
        Some(p) => load_model_file(p).map_err(|e| format!("{}: {e}", p.display())),
        None => load_model_str(ATALANTE_URDF).map_err(|e| format!("the built-in model: {e}")),
    }
}

/// The nominal gait of the CSV at `path`, or the built-in one.
///
/// # Errors
/// The file cannot be read or is not a gait, in words naming it.
pub fn gait(path: Option<&Path>) -> Result<NominalGait, String> {
    match path {
        Some(p) => NominalGait::read_csv(p).map_err(|e| format!("{}: {e}", p.display())),
        None => {
            NominalGait::from_csv(NOMINAL_GAIT_CSV).map_err(|e| format!("the built-in gait: {e}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in model and gait are the committed files, parsed alike.
    #[test]
    fn the_built_in_assets_are_the_committed_files() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let urdf = root.join("assets/atalante.urdf");
        let csv = root.join("assets/gait/nominal.csv");
        assert_eq!(std::fs::read_to_string(&urdf).unwrap(), ATALANTE_URDF);
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), NOMINAL_GAIT_CSV);
        let (a, b) = (model(None).unwrap(), model(Some(&urdf)).unwrap());
        assert_eq!(a.total_mass_kg(), b.total_mass_kg());
        assert_eq!(gait(None).unwrap(), gait(Some(&csv)).unwrap());
        assert!(model(Some(Path::new("/nonexistent.urdf")))
            .unwrap_err()
            .contains("/nonexistent.urdf"));
        assert!(gait(Some(Path::new("/nonexistent.csv")))
            .unwrap_err()
            .contains("/nonexistent.csv"));
    }
}

//! `rehab model`: writes the URDF of the exoskeleton with a patient of the
//! given height (m) and mass (kg) (Winter's tables; see
//! `rehab_hal::urdf_gen`). The committed `assets/atalante.urdf` is
//! `rehab model --patient-height 1.75 --patient-mass 75 --out assets/atalante.urdf`.
use std::path::PathBuf;

use clap::Args;
use rehab_hal::{generate_urdf, Patient};

#[derive(Args)]
pub struct ModelArgs {
    /// Patient height (m).
    #[arg(long, default_value_t = 1.75)]
    pub patient_height: f64,
    /// Patient mass (kg).
    #[arg(long, default_value_t = 75.0)]
    pub patient_mass: f64,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: &ModelArgs) -> Result<(), String> {
    let patient = Patient {
        height_m: a.patient_height,
        mass_kg: a.patient_mass,
    };
    let urdf = generate_urdf(&patient).map_err(|e| e.to_string())?;
    // The generated text must load back: fail here rather than downstream.
    rehab_hal::load_model_str(&urdf).map_err(|e| format!("generated URDF does not load: {e}"))?;
    match &a.out {
        Some(path) => {
            std::fs::write(path, urdf).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => {
            print!("{urdf}");
            Ok(())
        }
    }
}

//! `rehab gait`: generates the nominal gait (one step, see
//! `rehab_hal::gait_gen`), checks it and writes it as CSV. The committed
//! `assets/gait/nominal.csv` is meant to be this command's output with its
//! defaults.
use std::path::PathBuf;

use clap::Args;
use rehab_core::gait::GaitParams;
use rehab_hal::gait_gen::{check_gait, generate_with_shape, GaitShape};

#[derive(Args)]
pub struct GaitArgs {
    /// Step length (m).
    #[arg(long, default_value_t = 0.16)]
    pub step_length: f64,
    /// Single-support duration (s).
    #[arg(long, default_value_t = 0.95)]
    pub single_support: f64,
    /// Double-support duration (s).
    #[arg(long, default_value_t = 0.2)]
    pub double_support: f64,
    /// CoM height of the LIP and of the model (m).
    #[arg(long, default_value_t = 0.90)]
    pub com_height: f64,
    /// Sample rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Swing-foot clearance (m).
    #[arg(long, default_value_t = 0.05)]
    pub clearance: f64,
    /// Fraction of the single support at which the swing foot is highest.
    #[arg(long, default_value_t = 0.5)]
    pub swing_peak: f64,
    /// Forward lead of the swing foot (2 = minimum jerk).
    #[arg(long, default_value_t = 2)]
    pub swing_lead: u32,
    /// Constant forward pitch of the pelvis (deg).
    #[arg(long, default_value_t = 0.0)]
    pub pelvis_pitch: f64,
    /// The model.
    #[arg(long, default_value = "assets/atalante.urdf")]
    pub model: PathBuf,
    /// Output file.
    #[arg(long, default_value = "assets/gait/nominal.csv")]
    pub out: PathBuf,
}

pub fn run(a: &GaitArgs) -> Result<(), String> {
    let model = rehab_hal::load_model_file(&a.model).map_err(|e| e.to_string())?;
    let params = GaitParams {
        step_length_m: a.step_length,
        single_support_s: a.single_support,
        double_support_s: a.double_support,
        com_height_m: a.com_height,
        ..GaitParams::default()
    };
    let shape = GaitShape {
        swing_clearance_m: a.clearance,
        swing_peak: a.swing_peak,
        swing_lead: a.swing_lead,
        pelvis_pitch_rad: a.pelvis_pitch.to_radians(),
    };
    let gait = generate_with_shape(&model, &params, &shape, a.rate).map_err(|e| e.to_string())?;
    let report = check_gait(&gait, &model).map_err(|e| e.to_string())?;
    eprintln!("{}", report.summary());
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    gait.write_csv(&a.out).map_err(|e| e.to_string())
}

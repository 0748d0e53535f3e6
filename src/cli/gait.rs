//! `rehab gait`: generates the nominal gait (one step, see
//! `rehab_hal::gait_gen`), checks it and writes it as CSV. The committed
//! `assets/gait/nominal.csv` is this command's output with its defaults
//! (the test `committed_nominal_gait_is_regenerated` compares them).
use std::path::PathBuf;

use clap::Args;
use rehab_core::gait::GaitParams;
use rehab_hal::gait_gen::{self, check_gait, generate_with_shape, GaitShape};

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
    #[arg(long, default_value_t = gait_gen::NOMINAL_COM_HEIGHT_M)]
    pub com_height: f64,
    /// CoP cost origin of the LIP cycle along x in the sole frame (m, ahead
    /// of the ankle); default: `rehab_hal::gait_gen::NOMINAL_COP_ORIGIN_X_M`.
    #[arg(long)]
    pub cop_origin_x: Option<f64>,
    /// Sample rate (Hz).
    #[arg(long, default_value_t = gait_gen::NOMINAL_RATE_HZ)]
    pub rate: f64,
    /// Swing-foot clearance (m).
    #[arg(long, default_value_t = gait_gen::NOMINAL_SWING_CLEARANCE_M)]
    pub clearance: f64,
    /// Fraction of the single support at which the swing foot is highest.
    #[arg(long, default_value_t = gait_gen::NOMINAL_SWING_PEAK)]
    pub swing_peak: f64,
    /// Forward lead of the swing foot (2 = minimum jerk).
    #[arg(long, default_value_t = gait_gen::NOMINAL_SWING_LEAD)]
    pub swing_lead: u32,
    /// Constant forward pitch of the pelvis (deg).
    #[arg(long, default_value_t = gait_gen::NOMINAL_PELVIS_PITCH_DEG, allow_negative_numbers = true)]
    pub pelvis_pitch: f64,
    /// The model (default: the committed one, built in).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Another patient's height (m), with `--patient-mass`: the gait of the
    /// exoskeleton with that patient, built on this command's gait for
    /// `--model` (its LIP moved to the patient's CoM, see
    /// `rehab_hal::gait_gen::patient_gait`).
    #[arg(long, requires = "patient_mass")]
    pub patient_height: Option<f64>,
    /// Another patient's mass (kg), with `--patient-height`.
    #[arg(long, requires = "patient_height")]
    pub patient_mass: Option<f64>,
    /// Output file.
    #[arg(long, default_value = "assets/gait/nominal.csv")]
    pub out: PathBuf,
}

pub fn run(a: &GaitArgs) -> Result<(), String> {
    let model = rehab_hal::assets::model(a.model.as_deref())?;
    let params = GaitParams {
        step_length_m: a.step_length,
        single_support_s: a.single_support,
        double_support_s: a.double_support,
        com_height_m: a.com_height,
        cop_origin_x_m: a
            .cop_origin_x
            .unwrap_or(rehab_hal::gait_gen::NOMINAL_COP_ORIGIN_X_M),
        ..GaitParams::default()
    };
    let shape = GaitShape {
        swing_clearance_m: a.clearance,
        swing_peak: a.swing_peak,
        swing_lead: a.swing_lead,
        pelvis_pitch_rad: a.pelvis_pitch.to_radians(),
    };
    let mut gait =
        generate_with_shape(&model, &params, &shape, a.rate).map_err(|e| e.to_string())?;
    let mut model = model;
    if let (Some(height_m), Some(mass_kg)) = (a.patient_height, a.patient_mass) {
        let patient = rehab_hal::Patient { height_m, mass_kg };
        let urdf = rehab_hal::generate_urdf(&patient).map_err(|e| e.to_string())?;
        model = rehab_hal::load_model_str(&urdf).map_err(|e| e.to_string())?;
        gait = gait_gen::patient_gait(&model, &gait, a.step_length)
            .map_err(|e| format!("no nominal gait for {patient:?}: {e}"))?;
        eprintln!(
            "patient {height_m} m / {mass_kg} kg: CoM height {:.4} m, CoP cost origin {:.4} m, pelvis pitch {:.1} deg",
            gait.params.com_height_m,
            gait.params.cop_origin_x_m,
            gait.shape.pelvis_pitch_rad.to_degrees()
        );
    }
    let report = check_gait(&gait, &model).map_err(|e| e.to_string())?;
    eprintln!("{}", report.summary());
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    gait.write_csv(&a.out).map_err(|e| e.to_string())
}

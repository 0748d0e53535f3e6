//! Diagnostic (ignored by default: `cargo test -p rehab-hal --test
//! gait_feasibility -- --ignored --nocapture`): scans pelvis pitch and CoM
//! height around the nominal gait (`rehab_hal::gait_gen` module docs) and
//! prints where the gait of the committed model fails. With the model's hip
//! extension limit (+5 deg), ankle flexion range (-16..+9 deg) and flat
//! feet, the feasible neighbourhood is narrow: about a millimetre of CoM
//! height and a degree of pitch.
use rehab_core::gait::GaitParams;
use rehab_hal::gait_gen::{build, check_gait, nominal_params, GaitShape};

#[test]
#[ignore]
fn feasibility_scan() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    let m = rehab_hal::load_model_file(path).unwrap();
    // SCAN="cop_origin_x_m clearance_m peak lead"
    let d = GaitShape::default();
    let default = format!(
        "{} {} {} {}",
        GaitParams::default().cop_origin_x_m,
        d.swing_clearance_m,
        d.swing_peak,
        d.swing_lead
    );
    let a: Vec<f64> = std::env::var("SCAN")
        .unwrap_or(default)
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    for pitch_deg in [10.0, 11.0, 12.0] {
        for h in [0.9045, 0.905, 0.9055, 0.906] {
            let p = GaitParams {
                com_height_m: h,
                cop_origin_x_m: a[0],
                ..nominal_params()
            };
            let shape = GaitShape {
                swing_clearance_m: a[1],
                swing_peak: a[2],
                swing_lead: a[3] as u32,
                pelvis_pitch_rad: f64::to_radians(pitch_deg),
            };
            match build(&m, &p, &shape, 200.0) {
                Ok(g) => {
                    let r = check_gait(&g, &m);
                    println!(
                        "pitch {pitch_deg} deg, CoM {h} m: built\n{}",
                        r.map(|r| r.summary()).unwrap_or_else(|e| e.to_string())
                    );
                }
                Err(e) => println!("pitch {pitch_deg} deg, CoM {h} m: {e}"),
            }
        }
    }
}

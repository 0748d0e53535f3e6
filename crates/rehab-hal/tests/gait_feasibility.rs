//! Diagnostic (ignored by default: `cargo test -p rehab-hal --test
//! gait_feasibility -- --ignored --nocapture`): scans pelvis pitch and CoM
//! height and prints where the nominal gait of the committed model fails.
//! With the model's hip extension limit (+5 deg) and ankle flexion range
//! (-16..+9 deg), flat feet and the LIP cycle centred on the foot
//! rectangles, no combination found so far passes every sample.
use rehab_core::gait::GaitParams;
use rehab_hal::gait_gen::{build, check_gait, GaitShape};

#[test]
#[ignore]
fn feasibility_scan() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    let m = rehab_hal::load_model_file(path).unwrap();
    // SCAN="clearance_m peak lead"
    let a: Vec<f64> = std::env::var("SCAN")
        .unwrap_or("0.03 0.6 6".into())
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    for pitch_deg in [0.0, 10.0, 18.0, 22.0, 26.0] {
        for h in [0.89, 0.9, 0.905, 0.91] {
            let p = GaitParams {
                com_height_m: h,
                ..GaitParams::default()
            };
            let shape = GaitShape {
                swing_clearance_m: a[0],
                swing_peak: a[1],
                swing_lead: a[2] as u32,
                pelvis_pitch_rad: f64::to_radians(pitch_deg),
            };
            match build(&m, &p, &shape, 500.0) {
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

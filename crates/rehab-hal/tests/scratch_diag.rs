use rehab_core::gait::GaitParams;
use rehab_core::kinematics::IkError;
use rehab_hal::gait_gen::{build, check_gait, GaitGenError, GaitShape};

#[test]
#[ignore]
fn diag() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/atalante.urdf");
    let m = rehab_hal::load_model_file(path).unwrap();
    let (lo, hi) = m.limits_rad();
    let spec = std::env::var("DIAG").unwrap_or_default();
    for line in spec.split(';') {
        let a: Vec<f64> = line.split_whitespace().map(|x| x.parse().unwrap()).collect();
        if a.len() < 6 { continue; }
        let p = GaitParams { cop_origin_x_m: a[0], com_height_m: a[1], ..GaitParams::default() };
        let shape = GaitShape { swing_clearance_m: a[2], swing_peak: a[3], swing_lead: a[4] as u32, pelvis_pitch_rad: a[5].to_radians() };
        print!("{line}: ");
        match build(&m, &p, &shape, std::env::var("RATE").map(|r| r.parse().unwrap()).unwrap_or(200.0)) {
            Ok(g) => { g.write_csv(std::path::Path::new("/tmp/diag.csv")).unwrap(); println!("built\n{}", check_gait(&g, &m).map(|r| r.summary()).unwrap_or_else(|e| e.to_string())) }
            Err(GaitGenError::Ik { t_s, side, error: IkError::NotConverged { best } }) => {
                let o = side.index() * 6;
                let q: Vec<String> = best.q.iter().enumerate().map(|(j, q)| {
                    let (l, h) = (lo[o + j], hi[o + j]);
                    let tag = if (q - l).abs() < 1e-6 { "L" } else if (q - h).abs() < 1e-6 { "H" } else { "" };
                    format!("{:.1}{tag}", q.to_degrees())
                }).collect();
                println!("{side:?} t {t_s}: q {} res {:.1e}", q.join(" "), best.position_residual_m);
            }
            Err(e) => println!("{e}"),
        }
    }
}

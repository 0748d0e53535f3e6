//! The committed nominal gait `assets/gait/nominal.csv` is exactly what
//! `rehab gait` writes with its defaults (the generator's nominal
//! parameters and shape), and it passes every check.
use std::path::Path;

use rehab_hal::gait_gen::{
    check_gait, generate_nominal_gait, nominal_params, CheckThresholds, NominalGait,
    NOMINAL_RATE_HZ,
};

const REGENERATE: &str = "regenerate it with `cargo run -- gait --out assets/gait/nominal.csv` \
     (from the workspace root) and commit the new file if the change is intended";

#[test]
fn committed_nominal_gait_is_regenerated() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = rehab_hal::load_model_file(root.join("assets/atalante.urdf")).unwrap();
    let gait = generate_nominal_gait(&model, &nominal_params(), NOMINAL_RATE_HZ)
        .unwrap_or_else(|e| panic!("the nominal gait no longer passes its checks: {e}"));
    let path = root.join("assets/gait/nominal.csv");
    let committed = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; {REGENERATE}", path.display()));
    let text = gait.to_csv();
    if text != committed {
        let line = text
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .map_or("the line count".to_string(), |k| format!("line {}", k + 1));
        panic!(
            "assets/gait/nominal.csv differs from the generator's output at {line}; {REGENERATE}"
        );
    }
    // Read back, the committed file passes the checks too.
    let back = NominalGait::read_csv(&path).unwrap();
    check_gait(&back, &model)
        .unwrap()
        .verify(&CheckThresholds::default())
        .unwrap();
}

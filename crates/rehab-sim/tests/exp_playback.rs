//! Experiment: the nominal gait's joint trajectories played back open-loop
//! with the device PD on the rapier plant.
mod common;
use rehab_hal::gait_gen::GaitPhase;
use rehab_hal::NominalGait;
use rehab_sim::rapier::{is_fallen, joint_pd, stance_config, FullBodyPlant, DEVICE_KD, DEVICE_KP};

fn mirror(q: &[f64; 12]) -> [f64; 12] {
    let m = |l: &[f64]| [-l[0], -l[1], l[2], l[3], l[4], -l[5]];
    let (a, b) = (m(&q[0..6]), m(&q[6..12]));
    let mut o = [0.0; 12];
    o[..6].copy_from_slice(&b);
    o[6..].copy_from_slice(&a);
    o
}

#[test]
fn playback() {
    let model = common::model();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/gait/nominal.csv");
    let gait = NominalGait::read_csv(std::path::Path::new(path)).unwrap();
    let stance = gait.staggered_stance().unwrap();
    let mut plant = FullBodyPlant::new(&model, &stance_config(&stance)).unwrap();
    let n = gait.samples.len();
    let middle = 0.5 * gait.params.step_length_m;
    let k0 = (0..n)
        .filter(|&k| gait.samples[k].phase == GaitPhase::Double)
        .min_by(|&a, &b| (gait.samples[a].com_m[0] - middle).abs().total_cmp(&(gait.samples[b].com_m[0] - middle).abs()))
        .unwrap();
    let hold: usize = std::env::var("PB_HOLD").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let dt = 0.001;
    let mut step = 0usize;
    let mut k = k0;
    let mut t = 0usize;
    loop {
        let s = &gait.samples[k.min(n - 1)];
        let s1 = &gait.samples[(k + 1).min(n - 1)];
        let odd = step % 2 == 0; // the first step is mirrored
        let (q, q1) = if t < hold { (gait.samples[k0].q, gait.samples[k0].q) } else { (s.q, s1.q) };
        let (q, q1) = if odd { (mirror(&q), mirror(&q1)) } else { (q, q1) };
        let qd: [f64; 12] = std::array::from_fn(|j| if t < hold { 0.0 } else { (q1[j] - q[j]) / dt });
        let st = plant.state();
        let tau = joint_pd(&DEVICE_KP, &DEVICE_KD, &q, &qd, &st);
        plant.step(&tau);
        let tr = plant.true_state();
        if t % 50 == 0 {
            println!("t {:.3} step {step} k {k} com ({:.3} {:.3} {:.3}) fz {:.0}/{:.0} tilt {:.3} yaw {:.3}",
                tr.time_s, tr.com_position_m[0], tr.com_position_m[1], tr.com_position_m[2],
                tr.feet[0].normal_force_n, tr.feet[1].normal_force_n, tr.pelvis_tilt_rad(),
                tr.pelvis_pose().rotation.euler_angles().2);
        }
        if is_fallen(&tr.pelvis_pose()) { println!("FELL at {:.3} step {step}", tr.time_s); break; }
        t += 1;
        if t >= hold { k += 1; }
        if k >= n { k = 0; step += 1; }
        if step >= 6 { println!("6 steps"); break; }
    }
}

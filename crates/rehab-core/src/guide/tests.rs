//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
use super::*;

const P: [f64; JOINTS] = [0.1, -0.4, 0.6, 0.0, 0.2, -0.1];

fn guide(kp: [f64; JOINTS], kd: [f64; JOINTS]) -> VirtualGuide {
    VirtualGuide {
        kp,
        kd,
        velocity_min: 0.05,
        velocity_max: 3.0,
    }
}

fn isotropic() -> VirtualGuide {
    guide([100.0; JOINTS], [10.0; JOINTS])
}

fn anisotropic() -> VirtualGuide {
    guide(
        [120.0, 80.0, 200.0, 50.0, 90.0, 60.0],
        [8.0, 12.0, 5.0, 9.0, 3.0, 7.0],
    )
}

fn unit(v: [f64; JOINTS]) -> [f64; JOINTS] {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    core::array::from_fn(|j| v[j] / n)
}

fn dot(a: &[f64; JOINTS], b: &[f64; JOINTS]) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

fn tangent() -> [f64; JOINTS] {
    unit([0.3, -0.5, 0.8, 0.1, 0.2, -0.4])
}

/// A unit vector orthogonal to `tangent()` (Gram-Schmidt of e_0).
fn normal() -> [f64; JOINTS] {
    let t = tangent();
    let e = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let d = dot(&e, &t);
    unit(core::array::from_fn(|j| e[j] - d * t[j]))
}

#[test]
fn hand_computed_values() {
    // T = e_0, Kp = 100, Kd = 10: q - P = 0.01 e_0, q_dot = 0.5 e_0
    // -> sigma_dot_t = (100 * 0.01 + 10 * 0.5) / 10 = 0.6 rad/s.
    let g = isotropic();
    let t = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut q = P;
    q[0] += 0.01;
    let q_dot = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
    let v = g.target_velocity(&P, &t, &q, &q_dot).unwrap();
    assert!((v - 0.6).abs() < 1e-14);
    // tau_0 = 100 (-0.01) + 10 (0.6 - 0.5) = 0; tau at sigma_dot = 1:
    // 100 (-0.01) + 10 (1 - 0.5) = 4 N m.
    let tau = g.torque(&P, &t, 0.6, &q, &q_dot).unwrap();
    assert!(tau.iter().all(|x| x.abs() < 1e-13));
    let tau = g.torque(&P, &t, 1.0, &q, &q_dot).unwrap();
    assert!((tau[0] - 4.0).abs() < 1e-13 && tau[1..].iter().all(|x| *x == 0.0));
    // Off-path joint 2 by +0.02 rad with velocity -0.1 rad/s:
    // tau_2 = 100 (-0.02) + 10 (0 - (-0.1)) = -1 N m.
    q[2] += 0.02;
    let tau = g
        .torque(&P, &t, 0.6, &q, &[0.5, 0.0, -0.1, 0.0, 0.0, 0.0])
        .unwrap();
    assert!((tau[2] + 1.0).abs() < 1e-13);
}

#[test]
fn eq4_tangential_torque_vanishes_at_the_target_velocity() {
    let g = anisotropic();
    let t = tangent();
    let q = [0.12, -0.37, 0.55, 0.03, 0.22, -0.08];
    let q_dot = [0.4, -0.9, 1.1, 0.2, 0.1, -0.3];
    let v = g.raw_target_velocity(&P, &t, &q, &q_dot).unwrap();
    assert!(v > g.velocity_min && v < g.velocity_max, "{v}");
    let tau = g.torque(&P, &t, v, &q, &q_dot).unwrap();
    assert!(dot(&t, &tau).abs() < 1e-12, "{}", dot(&t, &tau));
    // And not at another velocity: T^T tau is affine in sigma_dot with
    // slope T^T Kd T.
    let tau2 = g.torque(&P, &t, v + 0.1, &q, &q_dot).unwrap();
    let slope: f64 = (0..JOINTS).map(|j| t[j] * g.kd[j] * t[j]).sum();
    assert!((dot(&t, &tau2) - 0.1 * slope).abs() < 1e-12);
}

#[test]
fn on_path_moving_along_it_gives_its_own_velocity() {
    let t = tangent();
    for g in [isotropic(), anisotropic()] {
        for sd in [0.3, 1.2, 2.5] {
            let q_dot: [f64; JOINTS] = core::array::from_fn(|j| t[j] * sd);
            let v = g.target_velocity(&P, &t, &P, &q_dot).unwrap();
            assert!((v - sd).abs() < 1e-14);
        }
    }
}

#[test]
fn saturates_into_the_velocity_bounds() {
    let g = isotropic();
    let t = tangent();
    // Pushing backwards: raw < 0 -> velocity_min.
    let back: [f64; JOINTS] = core::array::from_fn(|j| -t[j]);
    assert!(g.raw_target_velocity(&P, &t, &P, &back).unwrap() < 0.0);
    assert_eq!(
        g.target_velocity(&P, &t, &P, &back).unwrap(),
        g.velocity_min
    );
    // Far ahead on the path: raw = (Kp/Kd) * 1 rad = 10 rad/s -> velocity_max.
    let ahead: [f64; JOINTS] = core::array::from_fn(|j| P[j] + t[j]);
    let raw = g
        .raw_target_velocity(&P, &t, &ahead, &[0.0; JOINTS])
        .unwrap();
    assert!((raw - 10.0).abs() < 1e-13);
    assert_eq!(
        g.target_velocity(&P, &t, &ahead, &[0.0; JOINTS]).unwrap(),
        g.velocity_max
    );
}

#[test]
fn orthogonal_deviation_is_ignored_with_isotropic_gains() {
    let (t, n) = (tangent(), normal());
    assert!(dot(&t, &n).abs() < 1e-15);
    let sd = 0.8;
    let q: [f64; JOINTS] = core::array::from_fn(|j| P[j] + 0.05 * n[j]);
    let q_dot: [f64; JOINTS] = core::array::from_fn(|j| sd * t[j] - 0.7 * n[j]);
    let v = isotropic().target_velocity(&P, &t, &q, &q_dot).unwrap();
    assert!((v - sd).abs() < 1e-14);
    // With anisotropic gains the orthogonal part leaks into Eq. (5).
    let v = anisotropic().target_velocity(&P, &t, &q, &q_dot).unwrap();
    assert!((v - sd).abs() > 1e-3);
}

#[test]
fn rejects_non_finite_input_and_degenerate_tangent() {
    let g = isotropic();
    let t = tangent();
    let mut bad = P;
    bad[4] = f64::NAN;
    assert_eq!(
        g.target_velocity(&P, &t, &bad, &[0.0; JOINTS]),
        Err(GuideError::NonFiniteInput)
    );
    assert_eq!(
        g.target_velocity(&bad, &t, &P, &[0.0; JOINTS]),
        Err(GuideError::NonFiniteInput)
    );
    assert_eq!(
        g.torque(&P, &t, f64::INFINITY, &P, &[0.0; JOINTS]),
        Err(GuideError::NonFiniteInput)
    );
    assert_eq!(
        g.torque(&P, &t, 0.1, &P, &bad),
        Err(GuideError::NonFiniteInput)
    );
    assert_eq!(
        g.target_velocity(&P, &[0.0; JOINTS], &P, &[0.0; JOINTS]),
        Err(GuideError::DegenerateTangent)
    );
}

#[test]
fn validate_checks_gains_and_bounds() {
    assert_eq!(isotropic().validate(), Ok(()));
    let mut g = isotropic();
    g.kp[3] = 0.0;
    assert_eq!(g.validate(), Err(GuideError::InvalidStiffness { joint: 3 }));
    let mut g = isotropic();
    g.kd[5] = f64::NAN;
    assert_eq!(g.validate(), Err(GuideError::InvalidDamping { joint: 5 }));
    for (lo, hi) in [
        (0.0, 1.0),
        (-0.1, 1.0),
        (0.5, 0.4),
        (0.1, f64::INFINITY),
        (f64::NAN, 1.0),
    ] {
        let g = VirtualGuide {
            velocity_min: lo,
            velocity_max: hi,
            ..isotropic()
        };
        assert_eq!(
            g.validate(),
            Err(GuideError::InvalidVelocityBounds),
            "{lo} {hi}"
        );
    }
    // Invalid gains are refused by the laws themselves (no NaN out).
    let mut g = isotropic();
    g.kd[0] = -1.0;
    assert!(g
        .target_velocity(&P, &tangent(), &P, &[0.0; JOINTS])
        .is_err());
    assert!(g.torque(&P, &tangent(), 0.1, &P, &[0.0; JOINTS]).is_err());
}

#[test]
fn errors_display() {
    extern crate std;
    use std::string::ToString;
    assert!(GuideError::InvalidDamping { joint: 2 }
        .to_string()
        .contains("kd[2]"));
}

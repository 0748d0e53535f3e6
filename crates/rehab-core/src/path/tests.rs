//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
use super::*;
use core::f64::consts::PI;

const A: [f64; JOINTS] = [0.1, -0.2, 0.3, 0.0, 0.5, -0.6];
const B: [f64; JOINTS] = [0.4, 0.0, -0.3, 0.2, 0.1, 0.2];

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn close6(a: &[f64; JOINTS], b: &[f64; JOINTS], tol: f64) -> bool {
    a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y, tol))
}

fn norm6(a: &[f64; JOINTS]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `A + B g(t)` with `g(t) = t + 0.3 t^2`: a straight line run at a varying
/// (never zero) speed over `t in [0, 1]`.
fn line<const N: usize>() -> [[f64; JOINTS]; N] {
    let dt = 1.0 / (N - 1) as f64;
    core::array::from_fn(|k| {
        let t = k as f64 * dt;
        let g = t + 0.3 * t * t;
        core::array::from_fn(|j| A[j] + B[j] * g)
    })
}

/// Quarter circle of radius `R` in joints 0 and 1, angle
/// `theta(t) = (pi/2) (t + 0.1 sin(2 pi t) / (2 pi))` (speed varies, never 0).
const R: f64 = 0.5;
fn theta(t: f64) -> f64 {
    0.5 * PI * (t + 0.1 * (2.0 * PI * t).sin() / (2.0 * PI))
}
fn arc<const N: usize>() -> [[f64; JOINTS]; N] {
    let dt = 1.0 / (N - 1) as f64;
    core::array::from_fn(|k| {
        let th = theta(k as f64 * dt);
        [R * th.cos(), R * th.sin(), 0.2, -0.1, 0.0, 0.3]
    })
}

#[test]
fn gauss_legendre_is_exact_to_degree_15() {
    let sum: f64 = GL_WEIGHTS.iter().sum();
    assert!(close(sum, 2.0, 1e-15));
    let int14: f64 = GL_NODES
        .iter()
        .zip(GL_WEIGHTS.iter())
        .map(|(x, w)| w * x.powi(14))
        .sum();
    assert!(close(int14, 2.0 / 15.0, 1e-15));
    let int15: f64 = GL_NODES
        .iter()
        .zip(GL_WEIGHTS.iter())
        .map(|(x, w)| w * x.powi(15))
        .sum();
    assert!(close(int15, 0.0, 1e-15));
}

#[test]
fn straight_line_length_point_and_tangent() {
    let p = Path::<101>::from_samples(&line::<101>(), 0.01).unwrap();
    let nb = norm6(&B);
    // L_max = |B| (g(1) - g(0)) = 1.3 |B|.
    assert!(
        close(p.length(), 1.3 * nb, 1e-13),
        "{} vs {}",
        p.length(),
        1.3 * nb
    );
    let dir: [f64; JOINTS] = core::array::from_fn(|j| B[j] / nb);
    for k in 0..=40 {
        let sigma = p.length() * k as f64 / 40.0;
        assert!(close6(&p.tangent(sigma), &dir, 1e-12));
        let expected: [f64; JOINTS] = core::array::from_fn(|j| A[j] + dir[j] * sigma);
        assert!(close6(&p.point(sigma), &expected, 1e-12));
        // s^-1 on a line: g(t) = sigma / |B|, t = (-1 + sqrt(1 + 1.2 g)) / 0.6.
        let g = sigma / nb;
        let t = (-1.0 + (1.0 + 1.2 * g).sqrt()) / 0.6;
        assert!(close(p.time_at(sigma), t, 1e-12));
    }
}

#[test]
fn circle_arc_length_is_close_to_analytic() {
    let p = Path::<201>::from_samples(&arc::<201>(), 1.0 / 200.0).unwrap();
    let exact = R * 0.5 * PI;
    let rel = (p.length() - exact).abs() / exact;
    // Measured: 6.7e-11 with 201 samples, 5.4e-8 with 41 (O(h^4)).
    assert!(rel < 1e-9, "relative error {rel}");
    // The midpoint in arc length is at 45 degrees.
    let mid = p.point(0.5 * p.length());
    assert!(close(mid[0], R * (0.25 * PI).cos(), 1e-6));
    assert!(close(mid[1], R * (0.25 * PI).sin(), 1e-6));
    // The tangent there is (-sin, cos) at 45 degrees.
    let t = p.tangent(0.5 * p.length());
    assert!(close(t[0], -(0.25 * PI).sin(), 1e-5) && close(t[1], (0.25 * PI).cos(), 1e-5));
}

#[test]
fn point_of_sigma_at_time_is_the_nominal_trajectory() {
    let p = Path::<201>::from_samples(&arc::<201>(), 1.0 / 200.0).unwrap();
    for k in 0..=137 {
        let t = p.duration() * k as f64 / 137.0;
        let sigma = p.sigma_at(t);
        assert!(close6(&p.point(sigma), &p.nominal_point(t), 1e-12));
        assert!(close(p.time_at(sigma), t, 1e-11));
        // The nominal point also matches the analytic arc (interpolation error).
        let th = theta(t);
        let q = p.nominal_point(t);
        assert!(close(q[0], R * th.cos(), 1e-6) && close(q[1], R * th.sin(), 1e-6));
    }
}

#[test]
fn sigma_at_time_is_the_integral_of_speed() {
    // Analytic s(t) = R theta(t) on the arc.
    let p = Path::<201>::from_samples(&arc::<201>(), 1.0 / 200.0).unwrap();
    for k in 0..=20 {
        let t = k as f64 / 20.0;
        assert!(close(p.sigma_at(t), R * theta(t), 1e-6));
    }
}

#[test]
fn tangent_is_continuous_across_samples() {
    let p = Path::<41>::from_samples(&arc::<41>(), 1.0 / 40.0).unwrap();
    let eps = 1e-9;
    for k in 1..40 {
        let sigma = p.sigma_at(k as f64 / 40.0);
        let (before, after) = (p.tangent(sigma - eps), p.tangent(sigma + eps));
        assert!(close6(&before, &after, 1e-7), "jump at sample {k}");
    }
}

#[test]
fn tangent_has_unit_norm() {
    let p = Path::<41>::from_samples(&arc::<41>(), 1.0 / 40.0).unwrap();
    for k in 0..=333 {
        let sigma = p.length() * k as f64 / 333.0;
        assert!(close(norm6(&p.tangent(sigma)), 1.0, 1e-14));
    }
}

#[test]
fn tangent_matches_finite_difference_of_point() {
    let p = Path::<41>::from_samples(&arc::<41>(), 1.0 / 40.0).unwrap();
    let h = 1e-5;
    for k in 1..100 {
        let sigma = p.length() * k as f64 / 100.0;
        let (a, b) = (p.point(sigma + h), p.point(sigma - h));
        let fd: [f64; JOINTS] = core::array::from_fn(|j| (a[j] - b[j]) / (2.0 * h));
        assert!(close6(&fd, &p.tangent(sigma), 1e-6), "at sigma = {sigma}");
    }
}

#[test]
fn arguments_out_of_range_are_clamped() {
    let samples = arc::<41>();
    let p = Path::<41>::from_samples(&samples, 1.0 / 40.0).unwrap();
    assert!(close6(&p.point(-1.0), &samples[0], 1e-15));
    assert!(close6(&p.point(f64::NAN), &samples[0], 1e-15));
    assert!(close6(&p.point(p.length() + 1.0), &samples[40], 1e-15));
    assert!(close(p.time_at(1e9), 1.0, 1e-15) && p.time_at(-3.0) == 0.0);
    assert!(p.sigma_at(-1.0) == 0.0 && close(p.sigma_at(7.0), p.length(), 1e-15));
    assert!(p.sigma_at(f64::NAN) == 0.0);
}

#[test]
fn rejects_a_trajectory_that_stops() {
    // Holds still for three samples in the middle: zero centred difference.
    let mut samples = line::<21>();
    samples[11] = samples[10];
    samples[12] = samples[10];
    let err = Path::<21>::from_samples(&samples, 0.05).unwrap_err();
    assert!(
        matches!(err, PathError::SpeedVanishes { time_s } if close(time_s, 0.55, 1e-12)),
        "{err:?}"
    );
    // Starts at rest: y = t^2 has a zero one-sided difference at t = 0.
    let rest: [[f64; JOINTS]; 11] = core::array::from_fn(|k| {
        let t = k as f64 * 0.1;
        core::array::from_fn(|j| B[j] * t * t)
    });
    let err = Path::<11>::from_samples(&rest, 0.1).unwrap_err();
    assert_eq!(err, PathError::SpeedVanishes { time_s: 0.0 });
}

#[test]
fn rejects_bad_input() {
    let samples = line::<5>();
    assert_eq!(
        Path::<5>::from_slice(&samples[..1], 0.1).unwrap_err(),
        PathError::TooFewSamples { got: 1 }
    );
    assert_eq!(
        Path::<4>::from_slice(&samples, 0.1).unwrap_err(),
        PathError::TooManySamples {
            got: 5,
            capacity: 4
        }
    );
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(
            Path::<5>::from_samples(&samples, dt).unwrap_err(),
            PathError::InvalidTimeStep
        );
    }
    let mut bad = samples;
    bad[3][2] = f64::NAN;
    assert_eq!(
        Path::<5>::from_samples(&bad, 0.1).unwrap_err(),
        PathError::NonFiniteSample { index: 3 }
    );
    bad[3][2] = f64::INFINITY;
    assert_eq!(
        Path::<5>::from_samples(&bad, 0.1).unwrap_err(),
        PathError::NonFiniteSample { index: 3 }
    );
}

#[test]
fn rebuild_in_place_and_unchanged_on_error() {
    let mut p = Path::<41>::from_samples(&arc::<41>(), 1.0 / 40.0).unwrap();
    let before = p.length();
    assert!(p.rebuild(&line::<41>()[..3], f64::NAN).is_err());
    assert_eq!(p.length(), before);
    let l = line::<21>();
    p.rebuild(&l, 0.05).unwrap();
    assert_eq!(p.len(), 21);
    assert!(close(p.length(), 1.3 * norm6(&B), 1e-13));
    assert!(close6(&p.point(p.length()), &l[20], 1e-13));
}

#[test]
fn two_samples_make_a_segment() {
    let p = Path::<2>::from_samples(&[A, B], 0.5).unwrap();
    let d: [f64; JOINTS] = core::array::from_fn(|j| B[j] - A[j]);
    assert!(close(p.length(), norm6(&d), 1e-14));
    assert!(close(p.time_at(0.5 * p.length()), 0.25, 1e-14));
}

#[test]
fn nominal_swing_sized_path_fits_a_1024_capacity() {
    // ~950 samples at 1 kHz, partial fill of a Path<1024>.
    const M: usize = 950;
    let dt = 1e-3;
    let samples: [[f64; JOINTS]; M] = core::array::from_fn(|k| {
        let th = 0.5 * PI * k as f64 / (M - 1) as f64;
        [R * th.cos(), R * th.sin(), 0.1 * th, 0.0, 0.0, 0.0]
    });
    let p = Path::<1024>::from_slice(&samples, dt).unwrap();
    assert_eq!(p.len(), M);
    // Helix-like: |dq/dtheta| = sqrt(R^2 + 0.01).
    let exact = 0.5 * PI * (R * R + 0.01_f64).sqrt();
    assert!(close(p.length(), exact, 1e-9));
    assert!(close(p.duration(), 0.949, 1e-12));
    assert!(close6(&p.point(p.length()), &samples[M - 1], 1e-13));
}

#[test]
fn errors_display() {
    extern crate std;
    use std::string::ToString;
    assert!(PathError::SpeedVanishes { time_s: 0.5 }
        .to_string()
        .contains("0.5"));
    assert!(PathError::TooManySamples {
        got: 5,
        capacity: 4
    }
    .to_string()
    .contains('4'));
}

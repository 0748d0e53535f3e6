//! Tests of the parent module, compiled only under `#[cfg(test)]` (see its `mod tests;`).
use super::*;
use crate::lip::AxisState;

const OMEGA: f64 = 3.5;

/// 1 + kp/omega = (3, 2), ki/omega = (0.5, 0), kd = (0.1, 0.05) s.
fn gains() -> AdmittanceGains {
    AdmittanceGains {
        kp: [7.0, 3.5],
        ki: [1.75, 0.0],
        kd: [0.1, 0.05],
        integral_limit_m_s: 0.05,
    }
}

fn polygon() -> SupportPolygon {
    SupportPolygon::new([-0.1, -0.05], [0.15, 0.05])
}

fn input() -> AdmittanceInput {
    AdmittanceInput {
        reference_dcm: [0.10, 0.02],
        reference_dcm_rate: [0.3, 0.0],
        reference_cop: [0.05, 0.0],
        dcm: [0.08, 0.03],
        dcm_rate: [0.2, 0.1],
        omega: OMEGA,
        support_polygon: polygon(),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn hand_computed_output() {
    // e = xi* - xi = (0.02, -0.01), rate error = (0.1, -0.1), dt = 0.01:
    // integral = (2e-4, -1e-4),
    // u_x = 0.05 - 3 (0.02) - 0.5 (2e-4) + 0.1 (0.1) = -1e-4,
    // u_y = 0 - 2 (-0.01) - 0 + 0.05 (-0.1) = 0.015.
    let mut a = DcmAdmittance::new(gains()).unwrap();
    let out = a.update(&input(), 0.01);
    assert_eq!(out.fault, None);
    assert!(!out.is_saturated());
    assert!(close(a.integral()[0], 2e-4, 1e-18) && close(a.integral()[1], -1e-4, 1e-18));
    assert!(close(out.desired_cop[0], -1e-4, 1e-15), "{:?}", out);
    assert!(close(out.desired_cop[1], 0.015, 1e-15), "{:?}", out);
    // Second tick: integral (4e-4, -2e-4), u_x = -2e-4.
    let out = a.update(&input(), 0.01);
    assert!(close(out.desired_cop[0], -2e-4, 1e-15));
    assert!(close(out.desired_cop[1], 0.015, 1e-15));
    a.reset();
    assert_eq!(a.integral(), [0.0, 0.0]);
}

#[test]
fn dcm_behind_reference_moves_the_cop_back() {
    let mut a = DcmAdmittance::new(gains()).unwrap();
    let mut i = input();
    i.reference_dcm_rate = [0.0; 2];
    i.dcm_rate = [0.0; 2];
    i.dcm = [0.09, 0.02]; // x behind by 1 cm, y on reference
    let out = a.update(&i, 1e-3);
    assert!(out.desired_cop[0] < i.reference_cop[0]);
    assert!(close(out.desired_cop[1], i.reference_cop[1], 1e-15));
    // Ahead: moves forward.
    i.dcm = [0.11, 0.02];
    a.reset();
    assert!(a.update(&i, 1e-3).desired_cop[0] > i.reference_cop[0]);
}

#[test]
fn saturation_is_flagged() {
    let mut a = DcmAdmittance::new(gains()).unwrap();
    let mut i = input();
    i.support_polygon = SupportPolygon::new([-0.1, -0.05], [0.15, 0.01]);
    let out = a.update(&i, 0.01);
    assert_eq!(out.saturated, [false, true]);
    assert!(close(out.unsaturated_cop[1], 0.015, 1e-15));
    assert_eq!(out.desired_cop[1], 0.01);
    assert!(close(out.desired_cop[0], -1e-4, 1e-15));
}

#[test]
fn anti_windup_stops_the_integral_while_saturated() {
    // DCM 20 cm ahead: u_x = u* + 3 (0.2) + ... far above max_x; the
    // increment (-0.2 dt) would push u_x further up.
    let mut i = input();
    i.reference_dcm_rate = [0.0; 2];
    i.dcm_rate = [0.0; 2];
    i.dcm = [0.30, 0.02];
    let mut a = DcmAdmittance::new(gains()).unwrap();
    for _ in 0..500 {
        let out = a.update(&i, 1e-3);
        assert!(out.saturated[0] && out.desired_cop[0] == 0.15);
    }
    assert_eq!(a.integral()[0], 0.0);
    // Without the polygon limit the integral winds: -0.2 m * 0.5 s = -0.1,
    // clamped to -0.05 m s.
    i.support_polygon = SupportPolygon::new([-10.0, -10.0], [10.0, 10.0]);
    for _ in 0..500 {
        assert!(!a.update(&i, 1e-3).is_saturated());
    }
    assert_eq!(a.integral()[0], -0.05);
}

#[test]
fn integral_unwinds_while_saturated_when_the_error_reverses() {
    // Saturated high on x by a big feedforward, but DCM behind: the increment
    // lowers u_x, so it is kept.
    let mut i = input();
    i.reference_dcm_rate = [0.0; 2];
    i.dcm_rate = [0.0; 2];
    i.reference_cop = [0.5, 0.0];
    i.dcm = [0.09, 0.02];
    let mut a = DcmAdmittance::new(gains()).unwrap();
    let mut integral = 0.0;
    for _ in 0..10 {
        let out = a.update(&i, 1e-3);
        assert!(out.saturated[0]);
        integral += 0.01 * 1e-3;
    }
    assert!(close(a.integral()[0], integral, 1e-15));
}

/// A LIP with an initial DCM error, tracking a bounded reference driven by a
/// sinusoidal CoP, closed by Eq. (7) at 1 kHz: the DCM error vanishes.
#[test]
fn closed_loop_lip_converges_to_the_reference() {
    let (amp, freq) = (0.03, 2.0);
    let w = OMEGA;
    let den = w * w + freq * freq;
    // Bounded solution of xi' = w (xi - u*) for u* = amp sin(freq t).
    let xi_ref = |t: f64| amp * (w * w * (freq * t).sin() + w * freq * (freq * t).cos()) / den;
    let u_ref = |t: f64| amp * (freq * t).sin();
    let gains = AdmittanceGains {
        kp: [10.0, 10.0],
        ki: [20.0, 20.0],
        kd: [0.05, 0.05],
        integral_limit_m_s: 0.1,
    };
    // Error poles: 0.825 s^2 + 10 s + 20 = 0 -> s = -2.53, -9.59 (1/s).
    let mut a = DcmAdmittance::new(gains).unwrap();
    let dt = 1e-3;
    let mut saturated_ticks = 0;
    // Plant: x starts 3 cm DCM ahead, y 2 cm behind (reference y: 0).
    let mut x = AxisState::from_components(xi_ref(0.0) + 0.03, 0.0, w);
    let mut y = AxisState::from_components(-0.02, 0.0, w);
    let mut applied = [u_ref(0.0), 0.0];
    let mut max_excess: f64 = 0.0;
    let poly = SupportPolygon::new([-0.1, -0.06], [0.15, 0.06]);
    for k in 0..4000 {
        let t = k as f64 * dt;
        let xi = [x.dcm(w), y.dcm(w)];
        let reference_dcm = [xi_ref(t), 0.0];
        let out = a.update(
            &AdmittanceInput {
                reference_dcm,
                reference_dcm_rate: [w * (reference_dcm[0] - u_ref(t)), 0.0],
                reference_cop: [u_ref(t), 0.0],
                dcm: xi,
                // Measured rate from the CoP applied over the last tick.
                dcm_rate: [w * (xi[0] - applied[0]), w * (xi[1] - applied[1])],
                omega: w,
                support_polygon: poly,
            },
            dt,
        );
        assert_eq!(out.fault, None);
        saturated_ticks += usize::from(out.is_saturated());
        max_excess = max_excess.max(poly.excess(out.desired_cop));
        applied = out.desired_cop;
        x = x.advance(applied[0], w, dt);
        y = y.advance(applied[1], w, dt);
    }
    let t = 4000.0 * dt;
    // Measured: x error -7.5e-6 (residual of the held CoP against the
    // continuous sinusoid), y error 2.2e-7, 44 saturated ticks.
    assert!(saturated_ticks > 0);
    assert_eq!(max_excess, 0.0);
    assert!(
        (x.dcm(w) - xi_ref(t)).abs() < 3e-5,
        "x error {}",
        x.dcm(w) - xi_ref(t)
    );
    assert!(y.dcm(w).abs() < 1e-5, "y error {}", y.dcm(w));
}

/// The same loop with the sign of the feedback flipped diverges: the test
/// above can fail.
#[test]
fn closed_loop_with_flipped_sign_diverges() {
    let w = OMEGA;
    let gains = AdmittanceGains {
        kp: [5.0, 5.0],
        ki: [0.0, 0.0],
        kd: [0.0, 0.0],
        integral_limit_m_s: 0.1,
    };
    let mut a = DcmAdmittance::new(gains).unwrap();
    let mut x = AxisState::from_components(0.01, 0.0, w);
    let big = SupportPolygon::new([-10.0, -10.0], [10.0, 10.0]);
    for _ in 0..1000 {
        let xi = x.dcm(w);
        // Feed the error with the wrong sign (reference and measure swapped).
        let out = a.update(
            &AdmittanceInput {
                reference_dcm: [xi, 0.0],
                reference_dcm_rate: [0.0; 2],
                reference_cop: [0.0; 2],
                dcm: [0.0, 0.0],
                dcm_rate: [0.0; 2],
                omega: w,
                support_polygon: big,
            },
            1e-3,
        );
        x = x.advance(out.desired_cop[0], w, 1e-3);
    }
    assert!(x.dcm(w).abs() > 1.0);
}

#[test]
fn nan_measurement_falls_back_on_the_clamped_reference_cop() {
    let mut a = DcmAdmittance::new(gains()).unwrap();
    a.update(&input(), 0.01);
    let before = a.integral();
    let mut i = input();
    i.dcm[1] = f64::NAN;
    i.reference_cop = [0.3, 0.0]; // outside: clamped to 0.15
    let out = a.update(&i, 0.01);
    assert_eq!(out.fault, Some(AdmittanceFault::NonFiniteInput));
    assert_eq!(out.desired_cop, [0.15, 0.0]);
    assert_eq!(out.saturated, [true, false]);
    assert_eq!(a.integral(), before);
    // NaN reference CoP too: centre of the polygon on that axis.
    i.reference_cop = [f64::NAN, 0.0];
    let out = a.update(&i, 0.01);
    assert!(close(out.desired_cop[0], 0.025, 1e-15) && out.desired_cop[1] == 0.0);
    i.dcm_rate[0] = f64::INFINITY;
    i.dcm[1] = 0.0;
    assert_eq!(
        a.update(&i, 0.01).fault,
        Some(AdmittanceFault::NonFiniteInput)
    );
}

#[test]
fn other_faults_are_flagged_and_finite() {
    let mut a = DcmAdmittance::new(gains()).unwrap();
    let cases: [(AdmittanceInput, f64, AdmittanceFault); 5] = [
        (
            AdmittanceInput {
                omega: 0.0,
                ..input()
            },
            0.01,
            AdmittanceFault::InvalidOmega,
        ),
        (
            AdmittanceInput {
                omega: f64::NAN,
                ..input()
            },
            0.01,
            AdmittanceFault::InvalidOmega,
        ),
        (input(), 0.0, AdmittanceFault::InvalidTimeStep),
        (input(), f64::NAN, AdmittanceFault::InvalidTimeStep),
        // kd_x omega = 0.1 * 12 >= 1
        (
            AdmittanceInput {
                omega: 12.0,
                ..input()
            },
            0.01,
            AdmittanceFault::DerivativeGainTooHigh,
        ),
    ];
    for (i, dt, fault) in cases {
        let out = a.update(&i, dt);
        assert_eq!(out.fault, Some(fault));
        assert_eq!(out.desired_cop, [0.05, 0.0]);
    }
    assert_eq!(a.integral(), [0.0, 0.0]);
    // Invalid polygon: u* where finite, else the last desired CoP.
    let inverted = SupportPolygon::new([0.1, 0.0], [-0.1, 0.1]);
    let i = AdmittanceInput {
        support_polygon: inverted,
        reference_cop: [0.07, f64::NAN],
        ..input()
    };
    let out = a.update(&i, 0.01);
    assert_eq!(out.fault, Some(AdmittanceFault::InvalidSupportPolygon));
    assert_eq!(out.desired_cop, [0.07, 0.0]);
    let nan_poly = SupportPolygon::new([f64::NAN, 0.0], [0.1, 0.1]);
    let out = a.update(
        &AdmittanceInput {
            support_polygon: nan_poly,
            ..i
        },
        0.01,
    );
    assert!(out.desired_cop.iter().all(|c| c.is_finite()));
}

#[test]
fn gains_are_validated() {
    assert_eq!(gains().validate(), Ok(()));
    let bad = |f: fn(&mut AdmittanceGains)| {
        let mut g = gains();
        f(&mut g);
        g.validate().unwrap_err()
    };
    assert_eq!(
        bad(|g| g.kp[1] = 0.0),
        AdmittanceError::InvalidProportional { axis: 1 }
    );
    assert_eq!(
        bad(|g| g.ki[0] = -1.0),
        AdmittanceError::InvalidIntegral { axis: 0 }
    );
    assert_eq!(
        bad(|g| g.kd[1] = f64::NAN),
        AdmittanceError::InvalidDerivative { axis: 1 }
    );
    assert_eq!(
        bad(|g| g.integral_limit_m_s = 0.0),
        AdmittanceError::InvalidIntegralLimit
    );
    assert!(DcmAdmittance::new(AdmittanceGains {
        kp: [f64::INFINITY, 1.0],
        ..gains()
    })
    .is_err());
    let mut a = DcmAdmittance::new(gains()).unwrap();
    for _ in 0..100 {
        a.update(&input(), 0.01);
    }
    a.set_gains(AdmittanceGains {
        integral_limit_m_s: 0.001,
        ..gains()
    })
    .unwrap();
    assert_eq!(a.integral(), [0.001, -0.001]);
    assert!(a
        .set_gains(AdmittanceGains {
            integral_limit_m_s: -1.0,
            ..gains()
        })
        .is_err());
}

#[test]
fn errors_display() {
    extern crate std;
    use std::string::ToString;
    assert!(AdmittanceError::InvalidIntegral { axis: 1 }
        .to_string()
        .contains("ki[1]"));
    assert!(AdmittanceFault::DerivativeGainTooHigh
        .to_string()
        .contains("kd"));
}

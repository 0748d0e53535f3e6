//! The nominal gait of another patient: the committed gait's leg motion
//! kept, its LIP moved to where that patient's CoM is (units m, rad).
//!
//! The exoskeleton's links do not change with the patient; the patient's
//! segments do (`urdf_gen`: Winter's fractions of height and mass), so the
//! whole-body CoM sits elsewhere in the pelvis frame. The committed gait's
//! LIP height and CoP cost origin were found by hand for one patient: the
//! legs leave little room (see the module docs of `gait_gen`), and the
//! same LIP on a 1.55 m / 50 kg or a 1.95 m / 110 kg patient asks the legs
//! for poses they cannot reach (the inverse kinematics stops 1-5 cm short
//! at mid-stance). [`patient_params`] keeps the template's pelvis and joint
//! trajectories instead: it runs the template's samples through the new
//! model and shifts the LIP by the mean change of the CoM,
//!
//! ```text
//! com_height' = com_height + mean_k (c'_z(q_k, p_k) - c_z,k)
//! cop_origin' = cop_origin + mean_k (c'_x(q_k, p_k) - c_x,k)
//! ```
//!
//! with `(q_k, p_k)` the template's joints and pelvis pose at sample `k`,
//! `c'` the new model's CoM there and `c_k` the template's. The LIP cycle
//! moves with its cost origin, so the generated gait's pelvis follows the
//! template's to within the change of the CoM's swing.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rehab_core::gait::{periodic_cycle, GaitParams};
use rehab_core::kinematics::Model;

use super::{generate_with_shape, GaitGenError, GaitShape, NominalGait};

/// `template`'s parameters with the LIP height and the CoP cost origin
/// moved to `model`'s CoM (see the module docs).
///
/// # Errors
/// [`GaitGenError::Kinematics`] if a template sample does not go through
/// `model`'s forward kinematics.
pub fn patient_params(model: &Model, template: &NominalGait) -> Result<GaitParams, GaitGenError> {
    let pitch = UnitQuaternion::from_euler_angles(0.0, template.shape.pelvis_pitch_rad, 0.0);
    let (mut dz, mut dx) = (0.0, 0.0);
    for s in &template.samples {
        let [x, y, z] = s.pelvis_m;
        let pelvis = Isometry3::from_parts(Translation3::new(x, y, z), pitch);
        let com = model
            .forward(&pelvis, &s.q)
            .map_err(GaitGenError::Kinematics)?
            .com();
        dz += com.z - s.com_m[2];
        dx += com.x - s.com_m[0];
    }
    let n = template.samples.len().max(1) as f64;
    Ok(GaitParams {
        com_height_m: template.params.com_height_m + dz / n,
        cop_origin_x_m: template.params.cop_origin_x_m + dx / n,
        ..template.params
    })
}

/// The nominal gait of `model` with steps of `step_length_m` (m), built on
/// `template` ([`patient_params`], the template's shape and rate), checked
/// like every nominal gait. Where
/// the moved cost origin leaves no periodic LIP cycle, its shift is halved
/// until one exists.
///
/// # Errors
/// See [`patient_params`] and [`generate_with_shape`].
pub fn patient_gait(
    model: &Model,
    template: &NominalGait,
    step_length_m: f64,
) -> Result<NominalGait, GaitGenError> {
    let mut params = GaitParams {
        step_length_m,
        ..patient_params(model, template)?
    };
    // Near the heel the double-support rectangle no longer holds the cost
    // origin and no cycle exists: move back towards the template's origin
    // (halving the shift) until one does.
    let original = template.params.cop_origin_x_m;
    for _ in 0..ORIGIN_HALVINGS {
        if periodic_cycle(&params).is_ok() {
            break;
        }
        params.cop_origin_x_m = 0.5 * (params.cop_origin_x_m + original);
    }
    // The legs leave little room: the nearest pelvis pitch and LIP height
    // for which the gait passes its checks, the first error otherwise.
    let mut first = None;
    for dh in HEIGHT_STEPS_M {
        for dp in PITCH_STEPS_DEG {
            let p = GaitParams {
                com_height_m: params.com_height_m + dh,
                ..params
            };
            let shape = GaitShape {
                pelvis_pitch_rad: template.shape.pelvis_pitch_rad + dp.to_radians(),
                ..template.shape
            };
            match generate_with_shape(model, &p, &shape, template.rate_hz) {
                Ok(g) => return Ok(g),
                Err(e) => {
                    first.get_or_insert(e);
                }
            }
        }
    }
    Err(first.unwrap_or(GaitGenError::InvalidShape("pelvis_pitch_rad")))
}

/// LIP height changes tried by [`patient_gait`], nearest first (m).
const HEIGHT_STEPS_M: [f64; 5] = [0.0, -0.005, 0.005, -0.01, 0.01];
/// Pelvis pitch changes tried by [`patient_gait`], nearest first (deg).
const PITCH_STEPS_DEG: [f64; 7] = [0.0, 2.0, -2.0, 4.0, -4.0, 6.0, -6.0];

/// Most halvings of the cost origin's shift in [`patient_gait`].
const ORIGIN_HALVINGS: usize = 8;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::gait_gen::{generate_nominal_gait, nominal_params, NOMINAL_RATE_HZ};
    use crate::urdf_gen::{generate_urdf, Patient, DEFAULT_PATIENT};

    fn model_of(p: Patient) -> Model {
        crate::load_model_str(&generate_urdf(&p).unwrap()).unwrap()
    }

    #[test]
    fn the_template_patient_keeps_its_parameters() {
        let model = model_of(DEFAULT_PATIENT);
        let template = generate_nominal_gait(&model, &nominal_params(), NOMINAL_RATE_HZ).unwrap();
        let p = patient_params(&model, &template).unwrap();
        assert!((p.com_height_m - template.params.com_height_m).abs() < 1e-9);
        assert!((p.cop_origin_x_m - template.params.cop_origin_x_m).abs() < 1e-9);
    }

    #[test]
    fn the_smallest_and_largest_patients_get_a_checked_gait_with_the_template_legs() {
        let template = generate_nominal_gait(
            &model_of(DEFAULT_PATIENT),
            &nominal_params(),
            NOMINAL_RATE_HZ,
        )
        .unwrap();
        for (patient, step) in [
            (
                Patient {
                    height_m: 1.95,
                    mass_kg: 110.0,
                },
                0.16,
            ),
            (
                Patient {
                    height_m: 1.55,
                    mass_kg: 50.0,
                },
                0.14,
            ),
        ] {
            let model = model_of(patient);
            // The template's LIP does not fit this patient ...
            assert!(generate_nominal_gait(&model, &nominal_params(), NOMINAL_RATE_HZ).is_err());
            // ... the moved one does, and the legs move as the template's.
            let gait = patient_gait(&model, &template, step).unwrap();
            let worst = gait
                .samples
                .iter()
                .zip(&template.samples)
                .flat_map(|(a, b)| a.q.iter().zip(&b.q).map(|(x, y)| (x - y).abs()))
                .fold(0.0, f64::max);
            eprintln!("{patient:?}: joints differ by at most {worst} rad");
            assert!(worst < 0.08, "{patient:?}: joints differ by {worst} rad");
        }
    }
}

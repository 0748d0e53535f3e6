//! The robot of a full-body walk: the committed model and nominal gait
//! (built into the binaries, `rehab_hal::assets`), or those of another
//! patient ([`crate::PatientBody`]).
use crate::spec::PatientBody;

/// The model and gait of a full-body walk: the committed ones, or those of
/// `patient`.
///
/// # Errors
/// See [`full_body`] and [`PatientBody::body`].
pub fn full_body_of(
    patient: Option<&PatientBody>,
) -> Result<(rehab_core::kinematics::Model, rehab_hal::NominalGait), String> {
    match patient {
        Some(p) => p.body(),
        None => full_body(),
    }
}

/// The robot's model and nominal gait, for the full-body plant: the
/// committed ones, built into the binary (`rehab_hal::assets`).
pub fn full_body() -> Result<(rehab_core::kinematics::Model, rehab_hal::NominalGait), String> {
    Ok((
        rehab_hal::assets::model(None)?,
        rehab_hal::assets::gait(None)?,
    ))
}

//! URDF (urdf-rs) -> [`rehab_core::kinematics::Model`], validated.
//!
//! The URDF must hold the 12 revolute joints of
//! [`rehab_core::kinematics::JOINT_NAMES`], each leg a chain from the root
//! link (the floating pelvis) in that order, and a fixed joint from each
//! foot to a `left_sole` / `right_sole` frame link. Each error names the
//! link or joint at fault. Units: m, rad, kg, kg m^2, N m, rad/s.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rehab_core::kinematics::{
    BodyInertia, JointModel, Model, ModelValidationError, Side, BODY_COUNT, JOINT_COUNT,
    JOINT_NAMES, LEG_JOINTS, SOLE_NAMES,
};
use urdf_rs::{JointType, Robot};

/// Shortest accepted joint axis before normalisation.
const MIN_AXIS_NORM: f64 = 1e-9;

/// Why a URDF could not become a [`Model`].
#[derive(Debug)]
pub enum ModelError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The text is not a URDF urdf-rs can parse.
    Parse(String),
    /// A required joint is absent.
    MissingJoint {
        /// Its expected name.
        name: String,
    },
    /// A joint's child link is not defined.
    MissingLink {
        /// The link name.
        name: String,
    },
    /// A joint is not revolute.
    NotRevolute {
        /// The joint name.
        joint: String,
    },
    /// A joint's parent is not the previous joint's child (or, for a hip,
    /// not the root link): the chain is out of order.
    WrongOrder {
        /// The joint name.
        joint: String,
        /// The parent link its position in the order requires.
        expected_parent: String,
        /// The parent link the URDF gives.
        found_parent: String,
    },
    /// A link that must carry mass has mass <= 0.
    NonPositiveMass {
        /// The link name.
        link: String,
    },
    /// A joint axis is (nearly) zero.
    ZeroAxis {
        /// The joint name.
        joint: String,
    },
    /// A number is NaN or infinite.
    NonFinite {
        /// Which element holds it, e.g. `joint left_knee origin`.
        element: String,
    },
    /// A joint's limits are inverted or its effort or velocity is not positive.
    InvalidLimits {
        /// The joint name.
        joint: String,
    },
    /// A foot has no fixed joint to its sole frame link.
    MissingSole {
        /// The sole link expected.
        link: String,
    },
    /// A link outside the model's bodies carries mass, which would be lost.
    UnexpectedMass {
        /// The link name.
        link: String,
    },
    /// The assembled model fails [`Model::validate`] (e.g. an unphysical
    /// inertia), naming the link or joint.
    Invalid {
        /// The link or joint name.
        element: String,
        /// The core's error.
        error: ModelValidationError,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "cannot read {}: {source}", path.display()),
            Self::Parse(e) => write!(f, "URDF parse error: {e}"),
            Self::MissingJoint { name } => write!(f, "URDF has no joint {name}"),
            Self::MissingLink { name } => write!(f, "URDF has no link {name}"),
            Self::NotRevolute { joint } => write!(f, "joint {joint} must be revolute"),
            Self::WrongOrder {
                joint,
                expected_parent,
                found_parent,
            } => write!(
                f,
                "joint {joint} is out of order: its parent is {found_parent}, expected {expected_parent}"
            ),
            Self::NonPositiveMass { link } => write!(f, "link {link} must have a positive mass"),
            Self::ZeroAxis { joint } => write!(f, "joint {joint} has a zero axis"),
            Self::NonFinite { element } => write!(f, "{element} holds a NaN or an infinity"),
            Self::InvalidLimits { joint } => write!(
                f,
                "joint {joint}: lower limit above upper, or non-positive effort or velocity"
            ),
            Self::MissingSole { link } => write!(f, "URDF has no fixed joint from the foot to {link}"),
            Self::UnexpectedMass { link } => {
                write!(f, "link {link} carries mass but is not one of the model's bodies")
            }
            Self::Invalid { element, error } => write!(f, "{element}: {error}"),
        }
    }
}

impl std::error::Error for ModelError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Loads a URDF file into a validated [`Model`].
pub fn load_model_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_model_str(&text)
}

/// Loads URDF text into a validated [`Model`].
pub fn load_model_str(text: &str) -> Result<Model, ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse(e.to_string()))?;
    model_from_robot(&robot)
}

fn finite(values: &[f64], element: impl FnOnce() -> String) -> Result<(), ModelError> {
    if values.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::NonFinite { element: element() })
    }
}

fn pose(xyz: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Converts a parsed URDF into a validated [`Model`].
pub fn model_from_robot(robot: &Robot) -> Result<Model, ModelError> {
    let find_joint = |name: &str| {
        robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| ModelError::MissingJoint {
                name: name.to_string(),
            })
    };
    let find_link = |name: &str| {
        robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| ModelError::MissingLink {
                name: name.to_string(),
            })
    };
    // The root (floating pelvis) is the left hip's parent, a child of no joint.
    let root = find_joint(JOINT_NAMES[0])?.parent.link.clone();
    if let Some(j) = robot.joints.iter().find(|j| j.child.link == root) {
        return Err(ModelError::WrongOrder {
            joint: JOINT_NAMES[0].to_string(),
            expected_parent: "the root link (child of no joint)".to_string(),
            found_parent: format!("{root} (child of {})", j.name),
        });
    }
    let mut body_links = vec![root.clone()];
    let mut joints = Vec::with_capacity(JOINT_COUNT);
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let joint = find_joint(name)?;
        if joint.joint_type != JointType::Revolute {
            return Err(ModelError::NotRevolute {
                joint: name.to_string(),
            });
        }
        let expected_parent = if j % LEG_JOINTS == 0 {
            &root
        } else {
            &body_links[j]
        };
        if &joint.parent.link != expected_parent {
            return Err(ModelError::WrongOrder {
                joint: name.to_string(),
                expected_parent: expected_parent.clone(),
                found_parent: joint.parent.link.clone(),
            });
        }
        finite(
            &[&joint.origin.xyz[..], &joint.origin.rpy[..]].concat(),
            || format!("joint {name} origin"),
        )?;
        finite(&joint.axis.xyz[..], || format!("joint {name} axis"))?;
        let l = &joint.limit;
        finite(&[l.lower, l.upper, l.effort, l.velocity], || {
            format!("joint {name} limit")
        })?;
        let axis = Vector3::from(*joint.axis.xyz);
        let norm = axis.norm();
        if norm < MIN_AXIS_NORM {
            return Err(ModelError::ZeroAxis {
                joint: name.to_string(),
            });
        }
        if l.lower > l.upper || l.effort <= 0.0 || l.velocity <= 0.0 {
            return Err(ModelError::InvalidLimits {
                joint: name.to_string(),
            });
        }
        joints.push(JointModel {
            origin: pose(&joint.origin.xyz, &joint.origin.rpy),
            axis: axis / norm,
            lower_rad: l.lower,
            upper_rad: l.upper,
            effort_nm: l.effort,
            velocity_rad_s: l.velocity,
        });
        find_link(&joint.child.link)?;
        body_links.push(joint.child.link.clone());
    }
    let mut bodies = Vec::with_capacity(BODY_COUNT);
    for name in &body_links {
        bodies.push(body_inertia(find_link(name)?)?);
    }
    let mut soles = Vec::with_capacity(2);
    for side in [Side::Left, Side::Right] {
        let sole_name = SOLE_NAMES[side.index()];
        let foot = &body_links[side.foot_body()];
        let joint = robot
            .joints
            .iter()
            .find(|j| {
                j.child.link == sole_name
                    && &j.parent.link == foot
                    && j.joint_type == JointType::Fixed
            })
            .ok_or_else(|| ModelError::MissingSole {
                link: sole_name.to_string(),
            })?;
        finite(
            &[&joint.origin.xyz[..], &joint.origin.rpy[..]].concat(),
            || format!("joint {} origin", joint.name),
        )?;
        soles.push(pose(&joint.origin.xyz, &joint.origin.rpy));
    }
    for link in &robot.links {
        if !body_links.contains(&link.name) && link.inertial.mass.value != 0.0 {
            return Err(ModelError::UnexpectedMass {
                link: link.name.clone(),
            });
        }
    }
    let joints: [JointModel; JOINT_COUNT] = joints
        .try_into()
        .map_err(|_| ModelError::Parse("joint count".into()))?;
    let bodies: [BodyInertia; BODY_COUNT] = bodies
        .try_into()
        .map_err(|_| ModelError::Parse("body count".into()))?;
    let soles: [Isometry3<f64>; 2] = soles
        .try_into()
        .map_err(|_| ModelError::Parse("sole count".into()))?;
    Model::new(joints, bodies, soles).map_err(|error| {
        let element = match error {
            ModelValidationError::NonFiniteJoint { joint }
            | ModelValidationError::AxisNotUnit { joint }
            | ModelValidationError::InvertedLimits { joint }
            | ModelValidationError::NonPositiveEffortOrVelocity { joint } => {
                format!("joint {}", JOINT_NAMES.get(joint).copied().unwrap_or("?"))
            }
            ModelValidationError::NonFiniteBody { body }
            | ModelValidationError::NonPositiveMass { body }
            | ModelValidationError::InvalidInertia { body } => {
                format!("link {}", body_links.get(body).map_or("?", |s| s.as_str()))
            }
            ModelValidationError::NonFiniteSole { side } => {
                format!("link {}", SOLE_NAMES.get(side).copied().unwrap_or("?"))
            }
        };
        ModelError::Invalid { element, error }
    })
}

/// Mass properties of a link in its frame (the inertial origin's rotation
/// applied to the inertia tensor).
fn body_inertia(link: &urdf_rs::Link) -> Result<BodyInertia, ModelError> {
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    let name = &link.name;
    finite(
        &[
            &inertial.origin.xyz[..],
            &inertial.origin.rpy[..],
            &[
                inertial.mass.value,
                i.ixx,
                i.ixy,
                i.ixz,
                i.iyy,
                i.iyz,
                i.izz,
            ][..],
        ]
        .concat(),
        || format!("link {name} inertial"),
    )?;
    if inertial.mass.value <= 0.0 {
        return Err(ModelError::NonPositiveMass { link: name.clone() });
    }
    let frame = pose(&inertial.origin.xyz, &inertial.origin.rpy);
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let r = frame.rotation.to_rotation_matrix().into_inner();
    Ok(BodyInertia {
        mass_kg: inertial.mass.value,
        com_m: frame.translation.vector,
        inertia_kg_m2: r * local * r.transpose(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf_gen::{generate_urdf, DEFAULT_PATIENT};

    fn urdf() -> String {
        generate_urdf(&DEFAULT_PATIENT).unwrap()
    }

    /// The generated text with the first occurrence of `from` after `anchor`
    /// replaced by `to`.
    fn edit(anchor: &str, from: &str, to: &str) -> String {
        let text = urdf();
        let start = text.find(anchor).expect("anchor");
        let at = start + text[start..].find(from).expect("from");
        format!("{}{}{}", &text[..at], to, &text[at + from.len()..])
    }

    /// The generated text with the value of attribute `attr` (first after
    /// `anchor`) set to `value`.
    fn set_attr(anchor: &str, attr: &str, value: &str) -> String {
        let text = urdf();
        let start = text.find(anchor).expect("anchor");
        let key = format!("{attr}=\"");
        let at = start + text[start..].find(&key).expect("attr") + key.len();
        let end = at + text[at..].find('"').expect("quote");
        format!("{}{}{}", &text[..at], value, &text[end..])
    }

    #[test]
    fn generated_urdf_loads() {
        let model = load_model_str(&urdf()).unwrap();
        assert!((model.total_mass_kg() - 149.8).abs() < 1e-6);
    }

    #[test]
    fn missing_joint_is_named() {
        let text = urdf().replace("name=\"right_knee\"", "name=\"right_knee_renamed\"");
        match load_model_str(&text) {
            Err(ModelError::MissingJoint { name }) => assert_eq!(name, "right_knee"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn wrong_order_is_named() {
        // The knee hung on the hip rotation link instead of the thigh.
        let text = edit(
            "name=\"left_knee\"",
            "<parent link=\"left_thigh\"/>",
            "<parent link=\"left_hip_rotation_link\"/>",
        );
        match load_model_str(&text) {
            Err(e @ ModelError::WrongOrder { .. }) => {
                let ModelError::WrongOrder {
                    joint,
                    expected_parent,
                    found_parent,
                } = &e
                else {
                    unreachable!()
                };
                assert_eq!(
                    (joint.as_str(), expected_parent.as_str()),
                    ("left_knee", "left_thigh")
                );
                assert_eq!(found_parent, "left_hip_rotation_link");
                assert!(e.to_string().contains("left_knee"));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn zero_axis_is_named() {
        let text = edit(
            "name=\"left_ankle_flexion\"",
            "<axis xyz=\"0.000000000 1.000000000 0.000000000\"/>",
            "<axis xyz=\"0 0 0\"/>",
        );
        match load_model_str(&text) {
            Err(ModelError::ZeroAxis { joint }) => assert_eq!(joint, "left_ankle_flexion"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn negative_mass_is_named() {
        let text = edit(
            "<link name=\"right_shank\">",
            "<mass value=\"",
            "<mass value=\"-",
        );
        match load_model_str(&text) {
            Err(ModelError::NonPositiveMass { link }) => assert_eq!(link, "right_shank"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nan_is_named() {
        let text = edit(
            "name=\"left_hip_rotation\"",
            "<origin xyz=\"-0.135000000",
            "<origin xyz=\"NaN",
        );
        match load_model_str(&text) {
            Err(ModelError::NonFinite { element }) => {
                assert_eq!(element, "joint left_hip_rotation origin")
            }
            other => panic!("{other:?}"),
        }
        let text = set_attr("<link name=\"left_thigh\">", "ixx", "inf");
        match load_model_str(&text) {
            Err(ModelError::NonFinite { element }) => {
                assert_eq!(element, "link left_thigh inertial")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn other_defects_are_named() {
        let text = edit(
            "name=\"right_hip_flexion\"",
            "type=\"revolute\"",
            "type=\"continuous\"",
        );
        assert!(
            matches!(load_model_str(&text), Err(ModelError::NotRevolute { joint }) if joint == "right_hip_flexion")
        );
        let text = urdf().replace("<child link=\"left_sole\"/>", "<child link=\"left_toe\"/>");
        assert!(
            matches!(load_model_str(&text), Err(ModelError::MissingSole { link }) if link == "left_sole")
        );
        let text = set_attr("<link name=\"pelvis\">", "ixx", "9");
        assert!(
            matches!(load_model_str(&text), Err(ModelError::Invalid { element, .. }) if element == "link pelvis")
        );
        assert!(matches!(
            load_model_str("<robot"),
            Err(ModelError::Parse(_))
        ));
        assert!(matches!(
            load_model_file("/nonexistent/x.urdf"),
            Err(ModelError::Io { .. })
        ));
    }
}

//! URDF generator: the exoskeleton Atalante with a patient of given height
//! H (m) and mass M (kg), from the exoskeleton's published figures (joint
//! table, link masses, foot rectangle) and Winter's anthropometric tables
//! (Table 4.1).
//!
//! # How exoskeleton and patient are split
//!
//! The note's link masses are exoskeleton + patient for a reference patient
//! of 75 kg and 1.84 m ([`REFERENCE_PATIENT`]). Each URDF link is the sum
//! (masses, first moments, parallel-axis inertias) of
//!
//! - a fixed exoskeleton part: the note's link mass minus the Winter segment
//!   of the reference patient carried by that link (HAT on the pelvis, thigh,
//!   shank, foot; the hip and ankle-flexion links are exoskeleton only), so
//!   the exoskeleton weighs 74.8 kg whatever the patient; and
//! - the patient's Winter segment for (H, M): mass `f M`, CoM at `r L` from
//!   the proximal joint, radius of gyration `rho L` about the transverse axes
//!   and `0.3 rho L` about the long axis, with `L` the segment length
//!   (thigh 0.245 H, shank 0.246 H, foot 0.152 H, HAT 0.288 H: greater
//!   trochanter to glenohumeral joint, Winter Fig. 4.1).
//!
//! The patient's joints are assumed to sit on the exoskeleton's axes (the
//! patient's leg line is the hip-knee-ankle line, `0.169 m` medial of the
//! thigh and shank frames); the foot's CoM is a quarter foot length in front
//! of the ankle, half of Winter's ankle height (0.039 H) below it.
//!
//! The exoskeleton parts' CoMs are not in the note: they are placed at the
//! centres of their structures, except the pelvis part, derived from the
//! note's combined pelvis CoM `(-0.040, 0, 0.284)` m, and the thigh and
//! shank structures, placed [`EXO_LEG_STRUCTURE_X_M`] = 0.052 m behind the
//! leg line: that one tuned value puts the reference patient's standing CoM 0.035 m behind the ankles as
//! in the note (the standing CoM height, 0.917 m above the soles against the
//! note's 0.918 m, is not tuned). Exoskeleton inertias are those of uniform
//! boxes of the structures' sizes.
//!
//! The text is deterministic (fixed 9-decimal formatting), so the committed
//! `assets/atalante.urdf` can be compared with the generator's output.

use core::fmt;
use std::fmt::Write as _;

use nalgebra::{Matrix3, Vector3};

/// A patient: height (m) and mass (kg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patient {
    /// Standing height (m).
    pub height_m: f64,
    /// Body mass (kg).
    pub mass_kg: f64,
}

/// The patient of the note's combined link masses (75 kg, 1.84 m).
pub const REFERENCE_PATIENT: Patient = Patient {
    height_m: 1.84,
    mass_kg: 75.0,
};

/// The patient of the committed `assets/atalante.urdf`.
pub const DEFAULT_PATIENT: Patient = Patient {
    height_m: 1.75,
    mass_kg: 75.0,
};

/// Accepted patient heights (m), inclusive: adult human range.
pub const HEIGHT_RANGE_M: (f64, f64) = (1.40, 2.10);
/// Accepted patient masses (kg), inclusive: adult human range.
pub const MASS_RANGE_KG: (f64, f64) = (35.0, 150.0);

/// Foot contact rectangle in the sole frame (note): x from -0.073 to
/// +0.2275 m (heel to toe).
pub const FOOT_CONTACT_X_M: (f64, f64) = (-0.073, 0.2275);
/// Foot contact rectangle half width in the sole frame (m): y in +-0.0358.
pub const FOOT_CONTACT_HALF_WIDTH_M: f64 = 0.0358;
/// Ankle to sole frame (m), along the foot's -z.
pub const ANKLE_TO_SOLE_M: f64 = 0.1545;
/// Thickness of the foot box (m), its bottom face on the sole plane.
pub const FOOT_BOX_HEIGHT_M: f64 = 0.04;

/// Why a patient is refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PatientError {
    /// Height or mass is NaN or infinite.
    NonFinite,
    /// Height outside [`HEIGHT_RANGE_M`].
    HeightOutOfRange {
        /// The height given (m).
        height_m: f64,
    },
    /// Mass outside [`MASS_RANGE_KG`].
    MassOutOfRange {
        /// The mass given (kg).
        mass_kg: f64,
    },
}

impl fmt::Display for PatientError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "patient height and mass must be finite numbers"),
            Self::HeightOutOfRange { height_m } => write!(
                f,
                "patient height {height_m} m is outside {}..{} m",
                HEIGHT_RANGE_M.0, HEIGHT_RANGE_M.1
            ),
            Self::MassOutOfRange { mass_kg } => write!(
                f,
                "patient mass {mass_kg} kg is outside {}..{} kg",
                MASS_RANGE_KG.0, MASS_RANGE_KG.1
            ),
        }
    }
}

impl std::error::Error for PatientError {}

impl Patient {
    /// Checks the height and mass against the plausible ranges.
    pub fn validate(&self) -> Result<(), PatientError> {
        if !self.height_m.is_finite() || !self.mass_kg.is_finite() {
            return Err(PatientError::NonFinite);
        }
        if !(HEIGHT_RANGE_M.0..=HEIGHT_RANGE_M.1).contains(&self.height_m) {
            return Err(PatientError::HeightOutOfRange {
                height_m: self.height_m,
            });
        }
        if !(MASS_RANGE_KG.0..=MASS_RANGE_KG.1).contains(&self.mass_kg) {
            return Err(PatientError::MassOutOfRange {
                mass_kg: self.mass_kg,
            });
        }
        Ok(())
    }
}

/// A rigid part: mass (kg), CoM (m) and inertia about the CoM (kg m^2),
/// in the link frame.
#[derive(Clone, Copy, Debug)]
struct Part {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Part {
    /// A uniform box of sides `size` (m) centred on `com`.
    fn solid_box(mass: f64, com: [f64; 3], size: [f64; 3]) -> Self {
        let [a, b, c] = size.map(|s| s * s);
        Self {
            mass,
            com: Vector3::from(com),
            inertia: Matrix3::from_diagonal(&Vector3::new(b + c, a + c, a + b)) * (mass / 12.0),
        }
    }

    /// A Winter segment: mass, CoM, long axis (unit), length and radius of
    /// gyration (fraction of the length) about the transverse axes.
    fn segment(
        mass: f64,
        com: Vector3<f64>,
        long_axis: Vector3<f64>,
        length: f64,
        rho: f64,
    ) -> Self {
        let transverse = mass * (rho * length).powi(2);
        let long = mass * (LONG_AXIS_GYRATION * rho * length).powi(2);
        let uu = long_axis * long_axis.transpose();
        Self {
            mass,
            com,
            inertia: (Matrix3::identity() - uu) * transverse + uu * long,
        }
    }

    /// Sum of parts (parallel-axis theorem).
    fn combine(parts: &[Part]) -> Part {
        let mass: f64 = parts.iter().map(|p| p.mass).sum();
        let com = parts.iter().map(|p| p.com * p.mass).sum::<Vector3<f64>>() / mass;
        let inertia = parts
            .iter()
            .map(|p| {
                let d = p.com - com;
                p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
            })
            .sum();
        Part { mass, com, inertia }
    }

    /// The part reflected through the sagittal plane (`y -> -y`).
    fn mirrored(&self) -> Part {
        let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        Part {
            mass: self.mass,
            com: m * self.com,
            inertia: m * self.inertia * m,
        }
    }
}

/// Long-axis radius of gyration as a fraction of the transverse one.
const LONG_AXIS_GYRATION: f64 = 0.3;

/// Winter's Table 4.1 (fractions of body mass; CoM from the proximal end
/// and radius of gyration, fractions of the segment length) and segment
/// lengths (fractions of height).
struct Winter {
    mass: f64,
    com: f64,
    rho: f64,
    length: f64,
}
const WINTER_FOOT: Winter = Winter {
    mass: 0.0145,
    com: 0.50,
    rho: 0.475,
    length: 0.152,
};
const WINTER_SHANK: Winter = Winter {
    mass: 0.0465,
    com: 0.433,
    rho: 0.302,
    length: 0.246,
};
const WINTER_THIGH: Winter = Winter {
    mass: 0.100,
    com: 0.433,
    rho: 0.323,
    length: 0.245,
};
const WINTER_HAT: Winter = Winter {
    mass: 0.678,
    com: 0.626,
    rho: 0.496,
    length: 0.288,
};
/// Winter's ankle height (fraction of height).
const WINTER_ANKLE_HEIGHT: f64 = 0.039;

/// Lateral offset (m) of the patient's leg line from the thigh and shank
/// frames (the hip rotation origin's `y`, undone at the ankle).
const LEG_LINE_Y_M: f64 = -0.169;

/// Note's combined (exo + reference patient) link masses (kg), left leg
/// proximal to distal, and the pelvis with its CoM (m, hip frame).
const NOTE_LEG_MASSES_KG: [f64; 6] = [4.58, 3.58, 16.35, 13.07, 1.68, 3.28];
const NOTE_PELVIS_MASS_KG: f64 = 64.72;
const NOTE_PELVIS_COM_M: [f64; 3] = [-0.040, 0.0, 0.284];

/// The six patient segments (pelvis HAT, thigh, shank, foot; None for the
/// exoskeleton-only links) in the link frames, left side.
fn patient_parts(p: &Patient) -> [Option<Part>; 7] {
    let (h, m) = (p.height_m, p.mass_kg);
    let hat_len = WINTER_HAT.length * h;
    let hat = Part::segment(
        WINTER_HAT.mass * m,
        Vector3::new(0.0, 0.0, WINTER_HAT.com * hat_len),
        Vector3::z(),
        hat_len,
        WINTER_HAT.rho,
    );
    let thigh_len = WINTER_THIGH.length * h;
    let thigh = Part::segment(
        WINTER_THIGH.mass * m,
        Vector3::new(0.0, LEG_LINE_Y_M, -WINTER_THIGH.com * thigh_len),
        Vector3::z(),
        thigh_len,
        WINTER_THIGH.rho,
    );
    // Shank frame: patient's knee at (0, -0.169 - 0.0028, 0), ankle at
    // (0, -0.169, -0.418); the CoM lies on that line.
    let knee = Vector3::new(0.0, LEG_LINE_Y_M - KNEE_Y_M, 0.0);
    let ankle = Vector3::new(0.0, LEG_LINE_Y_M, -SHANK_M);
    let down = (ankle - knee).normalize();
    let shank_len = WINTER_SHANK.length * h;
    let shank = Part::segment(
        WINTER_SHANK.mass * m,
        knee + down * (WINTER_SHANK.com * shank_len),
        down,
        shank_len,
        WINTER_SHANK.rho,
    );
    let foot_len = WINTER_FOOT.length * h;
    let foot = Part::segment(
        WINTER_FOOT.mass * m,
        Vector3::new(
            (WINTER_FOOT.com - 0.25) * foot_len,
            0.0,
            -0.5 * WINTER_ANKLE_HEIGHT * h,
        ),
        Vector3::x(),
        foot_len,
        WINTER_FOOT.rho,
    );
    [
        Some(hat),
        None,
        None,
        Some(thigh),
        Some(shank),
        None,
        Some(foot),
    ]
}

/// Knee origin `y` in the thigh frame (m) and shank length (m), from the note.
const KNEE_Y_M: f64 = 0.0028;
const SHANK_M: f64 = 0.418;

/// Fore-aft position (m, thigh and shank frames) of the exoskeleton's thigh
/// and shank structures' CoMs: the one value tuned so that the reference
/// patient's standing CoM is 0.035 m behind the ankles, as in the note.
pub const EXO_LEG_STRUCTURE_X_M: f64 = -0.052;

/// The fixed exoskeleton parts (pelvis first, then the left leg), derived
/// from the note at the reference patient (see the module docs).
fn exoskeleton_parts() -> [Part; 7] {
    let reference = patient_parts(&REFERENCE_PATIENT);
    let patient_mass = |k: usize| reference[k].map_or(0.0, |p| p.mass);
    let exo_mass = |k: usize| match k {
        0 => NOTE_PELVIS_MASS_KG - patient_mass(0),
        _ => NOTE_LEG_MASSES_KG[k - 1] - patient_mass(k),
    };
    // Pelvis: the combined CoM of the note minus the reference HAT.
    let hat = reference[0].map_or(Vector3::zeros(), |p| p.com * p.mass);
    let pelvis_com = (Vector3::from(NOTE_PELVIS_COM_M) * NOTE_PELVIS_MASS_KG - hat) / exo_mass(0);
    [
        Part::solid_box(exo_mass(0), pelvis_com.into(), [0.25, 0.45, 0.35]),
        Part::solid_box(exo_mass(1), [-0.0675, 0.0845, 0.0], [0.18, 0.20, 0.12]),
        Part::solid_box(exo_mass(2), [0.0675, 0.0, -0.03], [0.18, 0.10, 0.12]),
        Part::solid_box(
            exo_mass(3),
            [EXO_LEG_STRUCTURE_X_M, 0.0, -0.2215],
            [0.10, 0.08, 0.443],
        ),
        Part::solid_box(
            exo_mass(4),
            [EXO_LEG_STRUCTURE_X_M, -0.03, -0.209],
            [0.10, 0.08, 0.418],
        ),
        Part::solid_box(exo_mass(5), [0.0, 0.0, 0.0], [0.10, 0.10, 0.10]),
        Part::solid_box(exo_mass(6), [0.05, 0.0, -0.11], [0.30, 0.072, 0.09]),
    ]
}

/// Mass of the exoskeleton alone (kg).
pub fn exoskeleton_mass_kg() -> f64 {
    let parts = exoskeleton_parts();
    parts[0].mass + 2.0 * parts[1..].iter().map(|p| p.mass).sum::<f64>()
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// One joint of the left leg (the right mirrors it).
struct JointSpec {
    suffix: &'static str,
    xyz: [f64; 3],
    yaw_rad: f64,
    axis: [f64; 3],
    lower_deg: f64,
    upper_deg: f64,
    effort_nm: f64,
    velocity_rad_s: f64,
    /// The angle's sign flips on the right leg (frontal, transverse, inversion).
    mirrored_sign: bool,
}

/// (3.14 rad/s is the note's ankle-flexion speed limit, not pi.)
#[allow(clippy::approx_constant)]
fn joint_specs() -> [JointSpec; 6] {
    let incline = Vector3::new(0.788, 0.0, 0.616).normalize();
    let js = |suffix,
              xyz,
              yaw_rad,
              axis,
              lower_deg,
              upper_deg,
              effort_nm,
              velocity_rad_s,
              mirrored_sign| JointSpec {
        suffix,
        xyz,
        yaw_rad,
        axis,
        lower_deg,
        upper_deg,
        effort_nm,
        velocity_rad_s,
        mirrored_sign,
    };
    [
        js(
            "hip_abduction",
            [0.0, 0.089, 0.0],
            0.0,
            [1.0, 0.0, 0.0],
            -10.0,
            17.0,
            350.0,
            2.62,
            true,
        ),
        js(
            "hip_rotation",
            [-0.135, 0.169, 0.0],
            0.0,
            [0.0, 0.0, 1.0],
            -10.0,
            20.0,
            180.0,
            4.19,
            true,
        ),
        js(
            "hip_flexion",
            [0.135, 0.0, 0.0],
            0.0,
            [0.0, 1.0, 0.0],
            -115.0,
            5.0,
            219.0,
            4.19,
            false,
        ),
        js(
            "knee",
            [0.0, KNEE_Y_M, -0.443],
            0.0,
            [0.0, 1.0, 0.0],
            0.0,
            110.0,
            219.0,
            4.19,
            false,
        ),
        js(
            "ankle_flexion",
            [0.0, -0.169, -SHANK_M],
            8.0 * DEG,
            [0.0, 1.0, 0.0],
            -16.0,
            9.0,
            184.0,
            3.14,
            false,
        ),
        js(
            "ankle_inversion",
            [0.0; 3],
            0.0,
            [incline.x, incline.y, incline.z],
            -18.0,
            18.0,
            82.0,
            5.24,
            true,
        ),
    ]
}

/// Link names of one leg, proximal to distal (prefixed by `left_`/`right_`).
const LEG_LINKS: [&str; 6] = [
    "hip_abduction_link",
    "hip_rotation_link",
    "thigh",
    "shank",
    "ankle_flexion_link",
    "foot",
];

/// Fixed 9-decimal formatting without negative zeros.
fn num(x: f64) -> String {
    let s = format!("{x:.9}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

fn vec3(v: [f64; 3]) -> String {
    format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]))
}

/// Appends a `<link>` with its inertial and simple geometry.
fn write_link(out: &mut String, name: &str, part: &Part, shapes: &[Shape]) {
    let i = &part.inertia;
    let _ = writeln!(out, "  <link name=\"{name}\">");
    let _ = writeln!(out, "    <inertial>");
    let _ = writeln!(
        out,
        "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
        vec3(part.com.into())
    );
    let _ = writeln!(out, "      <mass value=\"{}\"/>", num(part.mass));
    let _ = writeln!(
        out,
        "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
        num(i[(0, 0)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 1)]),
        num(i[(1, 2)]),
        num(i[(2, 2)])
    );
    let _ = writeln!(out, "    </inertial>");
    for shape in shapes {
        let tags: &[&str] = if shape.collision {
            &["visual", "collision"]
        } else {
            &["visual"]
        };
        for tag in tags {
            let _ = writeln!(out, "    <{tag}>");
            let _ = writeln!(
                out,
                "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
                vec3(shape.xyz)
            );
            let _ = writeln!(out, "      <geometry>");
            match shape.geometry {
                Geometry::Box(s) => {
                    let _ = writeln!(out, "        <box size=\"{}\"/>", vec3(s));
                }
                Geometry::Cylinder { radius, length } => {
                    let _ = writeln!(
                        out,
                        "        <cylinder radius=\"{}\" length=\"{}\"/>",
                        num(radius),
                        num(length)
                    );
                }
            }
            let _ = writeln!(out, "      </geometry>");
            let _ = writeln!(out, "    </{tag}>");
        }
    }
    let _ = writeln!(out, "  </link>");
}

#[derive(Clone, Copy)]
enum Geometry {
    Box([f64; 3]),
    /// Along the link's z axis.
    Cylinder {
        radius: f64,
        length: f64,
    },
}

#[derive(Clone, Copy)]
struct Shape {
    xyz: [f64; 3],
    geometry: Geometry,
    collision: bool,
}

/// Visual shapes of the pelvis and the left leg's links (the right mirrors
/// them); the foot box, bottom face on the sole plane, is the only collision.
fn shapes(p: &Patient) -> [Vec<Shape>; 7] {
    let h = p.height_m;
    let visual = |xyz, geometry| Shape {
        xyz,
        geometry,
        collision: false,
    };
    let (x0, x1) = FOOT_CONTACT_X_M;
    let foot_box = Shape {
        xyz: [
            0.5 * (x0 + x1),
            0.0,
            -ANKLE_TO_SOLE_M + 0.5 * FOOT_BOX_HEIGHT_M,
        ],
        geometry: Geometry::Box([x1 - x0, 2.0 * FOOT_CONTACT_HALF_WIDTH_M, FOOT_BOX_HEIGHT_M]),
        collision: true,
    };
    let hat_len = WINTER_HAT.length * h;
    [
        vec![
            visual([-0.05, 0.0, 0.1], Geometry::Box([0.25, 0.45, 0.2])),
            visual(
                [0.0, 0.0, 0.5 * hat_len],
                Geometry::Cylinder {
                    radius: 0.15,
                    length: hat_len,
                },
            ),
        ],
        vec![visual(
            [-0.0675, 0.0845, 0.0],
            Geometry::Box([0.18, 0.08, 0.08]),
        )],
        vec![visual(
            [0.0, 0.0, 0.0],
            Geometry::Cylinder {
                radius: 0.05,
                length: 0.1,
            },
        )],
        vec![
            visual([0.0, 0.0, -0.2215], Geometry::Box([0.06, 0.04, 0.443])),
            visual(
                [0.0, LEG_LINE_Y_M, -0.2215],
                Geometry::Cylinder {
                    radius: 0.07,
                    length: 0.443,
                },
            ),
        ],
        vec![
            visual([0.0, 0.0, -0.209], Geometry::Box([0.06, 0.04, 0.418])),
            visual(
                [0.0, LEG_LINE_Y_M, -0.209],
                Geometry::Cylinder {
                    radius: 0.05,
                    length: 0.418,
                },
            ),
        ],
        vec![visual([0.0, 0.0, 0.0], Geometry::Box([0.08, 0.08, 0.08]))],
        vec![foot_box],
    ]
}

fn mirror_shape(s: &Shape) -> Shape {
    Shape {
        xyz: [s.xyz[0], -s.xyz[1], s.xyz[2]],
        ..*s
    }
}

/// The URDF text of the exoskeleton with `patient` (see the module docs).
pub fn generate_urdf(patient: &Patient) -> Result<String, PatientError> {
    patient.validate()?;
    let exo = exoskeleton_parts();
    let person = patient_parts(patient);
    let links: Vec<Part> = exo
        .iter()
        .zip(person.iter())
        .map(|(e, p)| match p {
            Some(p) => Part::combine(&[*e, *p]),
            None => *e,
        })
        .collect();
    let shapes = shapes(patient);
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- Generated by `rehab model` (patient height {} m, mass {} kg): do not edit, regenerate. -->",
        patient.height_m, patient.mass_kg
    );
    let _ = writeln!(
        out,
        "<!-- Exoskeleton Atalante ({} kg) with its patient's segments from Winter's tables. -->",
        num(exoskeleton_mass_kg())
    );
    let _ = writeln!(
        out,
        "<!-- Floating base: pelvis. Foot contact rectangle in the *_sole frames: x {}..{} m, y +-{} m. -->",
        FOOT_CONTACT_X_M.0, FOOT_CONTACT_X_M.1, FOOT_CONTACT_HALF_WIDTH_M
    );
    let _ = writeln!(out, "<robot name=\"atalante\">");
    write_link(&mut out, "pelvis", &links[0], &shapes[0]);
    for side in ["left", "right"] {
        let right = side == "right";
        for (k, spec) in joint_specs().iter().enumerate() {
            let link = format!("{side}_{}", LEG_LINKS[k]);
            let parent = if k == 0 {
                "pelvis".to_string()
            } else {
                format!("{side}_{}", LEG_LINKS[k - 1])
            };
            let (mut lower, mut upper) = (spec.lower_deg * DEG, spec.upper_deg * DEG);
            let (mut xyz, mut yaw) = (spec.xyz, spec.yaw_rad);
            let mut part = links[k + 1];
            let mut link_shapes = shapes[k + 1].clone();
            if right {
                xyz[1] = -xyz[1];
                yaw = -yaw;
                part = part.mirrored();
                link_shapes = link_shapes.iter().map(mirror_shape).collect();
                if spec.mirrored_sign {
                    (lower, upper) = (-upper, -lower);
                }
            }
            let _ = writeln!(
                out,
                "  <joint name=\"{side}_{}\" type=\"revolute\">",
                spec.suffix
            );
            let _ = writeln!(
                out,
                "    <origin xyz=\"{}\" rpy=\"0 0 {}\"/>",
                vec3(xyz),
                num(yaw)
            );
            let _ = writeln!(out, "    <parent link=\"{parent}\"/>");
            let _ = writeln!(out, "    <child link=\"{link}\"/>");
            let _ = writeln!(out, "    <axis xyz=\"{}\"/>", vec3(spec.axis));
            let _ = writeln!(
                out,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
                num(lower),
                num(upper),
                num(spec.effort_nm),
                num(spec.velocity_rad_s)
            );
            let _ = writeln!(out, "  </joint>");
            write_link(&mut out, &link, &part, &link_shapes);
        }
        let _ = writeln!(out, "  <joint name=\"{side}_sole_joint\" type=\"fixed\">");
        let _ = writeln!(
            out,
            "    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>",
            num(-ANKLE_TO_SOLE_M)
        );
        let _ = writeln!(out, "    <parent link=\"{side}_foot\"/>");
        let _ = writeln!(out, "    <child link=\"{side}_sole\"/>");
        let _ = writeln!(out, "  </joint>");
        let _ = writeln!(out, "  <link name=\"{side}_sole\"/>");
    }
    let _ = writeln!(out, "</robot>");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asset_path() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/atalante.urdf")
    }

    #[test]
    fn committed_asset_is_the_generator_output() {
        let expected = generate_urdf(&DEFAULT_PATIENT).unwrap();
        let committed = std::fs::read_to_string(asset_path()).unwrap_or_default();
        assert!(
            committed == expected,
            "assets/atalante.urdf differs from the generator output; regenerate it with\n  \
             cargo run --bin rehab -- model --patient-height 1.75 --patient-mass 75 --out assets/atalante.urdf"
        );
        crate::load_model_file(asset_path()).unwrap();
    }

    #[test]
    fn generator_is_deterministic_and_depends_on_the_patient() {
        let a = generate_urdf(&DEFAULT_PATIENT).unwrap();
        assert_eq!(a, generate_urdf(&DEFAULT_PATIENT).unwrap());
        assert_ne!(a, generate_urdf(&REFERENCE_PATIENT).unwrap());
    }

    #[test]
    fn exoskeleton_is_fixed_and_patient_adds_its_mass() {
        // Note: about 75 kg of exoskeleton; hand sum of the note's masses
        // minus Winter's segments of the 75 kg reference patient = 74.8 kg.
        assert!((exoskeleton_mass_kg() - 74.8).abs() < 1e-9);
        for (h, m) in [(1.75, 75.0), (1.60, 55.0), (1.95, 110.0)] {
            let p = Patient {
                height_m: h,
                mass_kg: m,
            };
            let model = crate::load_model_str(&generate_urdf(&p).unwrap()).unwrap();
            assert!((model.total_mass_kg() - (74.8 + m)).abs() < 1e-6, "{h} {m}");
        }
    }

    #[test]
    fn reference_patient_reproduces_the_note_link_masses() {
        let model = crate::load_model_str(&generate_urdf(&REFERENCE_PATIENT).unwrap()).unwrap();
        let b = model.bodies();
        assert!((b[0].mass_kg - 64.72).abs() < 1e-6);
        assert!((b[0].com_m - Vector3::new(-0.040, 0.0, 0.284)).norm() < 1e-6);
        for (k, m) in NOTE_LEG_MASSES_KG.iter().enumerate() {
            assert!((b[1 + k].mass_kg - m).abs() < 1e-6 && (b[7 + k].mass_kg - m).abs() < 1e-6);
        }
    }

    #[test]
    fn reference_patient_stands_as_in_the_note() {
        // Standing (q = 0): CoM 0.918 m above the soles, 0.035 m behind the
        // ankles (note); the module docs say 0.917 m and 0.035 m.
        let model = crate::load_model_str(&generate_urdf(&REFERENCE_PATIENT).unwrap()).unwrap();
        let kin = model
            .forward(&nalgebra::Isometry3::identity(), &[0.0; 12])
            .unwrap();
        let com = kin.com();
        let height = com.z + 0.443 + SHANK_M + ANKLE_TO_SOLE_M;
        let ankle_x = kin.bodies()[6].translation.x;
        println!(
            "reference standing CoM {height:.4} m above the soles, {:.4} m behind the ankles",
            ankle_x - com.x
        );
        assert!((height - 0.918).abs() < 0.002, "{height}");
        assert!(
            (ankle_x - com.x - 0.035).abs() < 0.002,
            "{}",
            ankle_x - com.x
        );
    }

    #[test]
    fn implausible_patients_are_refused() {
        let p = |height_m, mass_kg| generate_urdf(&Patient { height_m, mass_kg });
        assert_eq!(p(f64::NAN, 75.0), Err(PatientError::NonFinite));
        assert_eq!(
            p(0.5, 75.0),
            Err(PatientError::HeightOutOfRange { height_m: 0.5 })
        );
        assert_eq!(
            p(1.75, -3.0),
            Err(PatientError::MassOutOfRange { mass_kg: -3.0 })
        );
        assert!(p(1.75, 400.0).is_err());
    }

    #[test]
    fn combined_inertia_obeys_the_parallel_axis_theorem() {
        // Two point-like boxes 1 kg at +-0.5 m on x: I_yy = I_zz = 2 * 0.25.
        let tiny = [1e-6; 3];
        let c = Part::combine(&[
            Part::solid_box(1.0, [0.5, 0.0, 0.0], tiny),
            Part::solid_box(1.0, [-0.5, 0.0, 0.0], tiny),
        ]);
        assert!(c.com.norm() < 1e-15);
        assert!((c.inertia[(1, 1)] - 0.5).abs() < 1e-9 && (c.inertia[(2, 2)] - 0.5).abs() < 1e-9);
        assert!(c.inertia[(0, 0)].abs() < 1e-9);
    }
}

//! CSV text of a nominal gait: `#` comment lines (a description, the
//! columns with their units, then `# key = value` figures), one header line
//! of column names, one line per sample. Numbers are written with
//! [`DECIMALS`] decimals (nm, nrad), so the text is deterministic.
//!
//! Columns: `t` (s), `phase` (0 = double, 1 = single support), `q0..q11`
//! (rad, in [`JOINT_NAMES`] order), `pelvis_x,y,z`, `com_x,y,z`,
//! `cop_x,y`, `left_foot_x,y,z`, `right_foot_x,y,z` (m, world frame of
//! [`super`]).

use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

use rehab_core::gait::GaitParams;
use rehab_core::kinematics::{JOINT_COUNT, JOINT_NAMES};
use rehab_core::polygon::SupportPolygon;

use super::{GaitPhase, GaitSample, GaitShape, NominalGait};

/// Decimals of every number written.
pub const DECIMALS: usize = 9;
/// Number of columns.
pub const COLUMN_COUNT: usize = 2 + JOINT_COUNT + 3 + 3 + 2 + 3 + 3;

/// Why a gait could not be read or written.
#[derive(Debug)]
pub enum CsvError {
    /// The file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A `# key = value` figure is absent (its key).
    MissingFigure(&'static str),
    /// The header line is absent or does not list the expected columns.
    BadHeader {
        /// The expected header.
        expected: String,
        /// What the file holds (empty if nothing).
        found: String,
    },
    /// A line has the wrong number of fields.
    FieldCount {
        /// Line number (1-based).
        line: usize,
        /// Fields found.
        found: usize,
    },
    /// A field or a figure is not a finite number.
    BadNumber {
        /// Line number (1-based).
        line: usize,
        /// Column (or figure) name.
        column: String,
    },
    /// The phase is neither 0 nor 1.
    BadPhase {
        /// Line number (1-based).
        line: usize,
    },
    /// No sample lines.
    Empty,
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::MissingFigure(k) => write!(f, "figure `# {k} = ...` is missing"),
            Self::BadHeader { expected, found } => {
                write!(f, "header `{found}` is not the expected `{expected}`")
            }
            Self::FieldCount { line, found } => {
                write!(f, "line {line}: {found} fields instead of {COLUMN_COUNT}")
            }
            Self::BadNumber { line, column } => {
                write!(f, "line {line}: {column} is not a finite number")
            }
            Self::BadPhase { line } => write!(f, "line {line}: phase must be 0 or 1"),
            Self::Empty => write!(f, "no samples"),
        }
    }
}

impl std::error::Error for CsvError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The column names, in order.
pub fn column_names() -> Vec<String> {
    let mut c = vec!["t".to_string(), "phase".to_string()];
    c.extend((0..JOINT_COUNT).map(|j| format!("q{j}")));
    for group in ["pelvis", "com"] {
        c.extend(["x", "y", "z"].map(|a| format!("{group}_{a}")));
    }
    c.extend(["cop_x".to_string(), "cop_y".to_string()]);
    for group in ["left_foot", "right_foot"] {
        c.extend(["x", "y", "z"].map(|a| format!("{group}_{a}")));
    }
    c
}

/// Keys of the figures, in the order written.
const FIGURES: [&str; 16] = [
    "rate_hz",
    "step_length_m",
    "step_width_m",
    "single_support_s",
    "double_support_s",
    "com_height_m",
    "cop_margin_m",
    "cop_origin_x_m",
    "foot_min_x_m",
    "foot_min_y_m",
    "foot_max_x_m",
    "foot_max_y_m",
    "swing_clearance_m",
    "swing_peak",
    "swing_lead",
    "pelvis_pitch_rad",
];

fn number(v: f64) -> String {
    let s = format!("{v:.DECIMALS$}");
    // One spelling of zero.
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

impl NominalGait {
    fn figures(&self) -> [f64; 16] {
        let p = &self.params;
        [
            self.rate_hz,
            p.step_length_m,
            p.step_width_m,
            p.single_support_s,
            p.double_support_s,
            p.com_height_m,
            p.cop_margin_m,
            p.cop_origin_x_m,
            p.foot.min[0],
            p.foot.min[1],
            p.foot.max[0],
            p.foot.max[1],
            self.shape.swing_clearance_m,
            self.shape.swing_peak,
            f64::from(self.shape.swing_lead),
            self.shape.pelvis_pitch_rad,
        ]
    }

    /// The CSV text (see the module docs).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let joints = JOINT_NAMES
            .iter()
            .enumerate()
            .map(|(j, n)| format!("q{j} {n}"))
            .collect::<Vec<_>>()
            .join(", ");
        let lines = [
            "rehab nominal gait (rehab gait): one step, double support (weight from the rear right foot",
            "to the left foot) then single support on the left foot while the right foot swings from",
            "step_length_m behind it to step_length_m ahead; the next step is this one mirrored",
            "(y -> -y, legs swapped) and shifted by step_length_m along x.",
            "world frame: x forward, y left, z up (m), on the ground; x = 0 at the CoP cost origin of the",
            "rear foot (cop_origin_x_m ahead of its sole origin), y = 0 midway between the feet. The pelvis",
            "keeps a constant pitch pelvis_pitch_rad (positive leans forward), no roll nor yaw.",
            "columns: t (s), phase (0 = double support, 1 = single support), q0..q11 (rad),",
            "pelvis_x,y,z (m, pelvis frame origin), com_x,y,z (m, whole-body CoM, forward kinematics),",
            "cop_x,y (m, CoP of the LIP cycle), left_foot_x,y,z and right_foot_x,y,z (m, sole frame origins).",
        ];
        for l in lines {
            let _ = writeln!(out, "# {l}");
        }
        let _ = writeln!(out, "# joints: {joints}");
        for (k, v) in FIGURES.iter().zip(self.figures()) {
            let _ = writeln!(out, "# {k} = {}", number(v));
        }
        let _ = writeln!(out, "{}", column_names().join(","));
        for s in &self.samples {
            let mut fields = vec![number(s.t_s), s.phase.code().to_string()];
            fields.extend(s.q.iter().map(|v| number(*v)));
            fields.extend(s.pelvis_m.iter().map(|v| number(*v)));
            fields.extend(s.com_m.iter().map(|v| number(*v)));
            fields.extend(s.cop_m.iter().map(|v| number(*v)));
            fields.extend(s.feet_m.iter().flatten().map(|v| number(*v)));
            let _ = writeln!(out, "{}", fields.join(","));
        }
        out
    }

    /// Writes [`NominalGait::to_csv`] to `path`.
    pub fn write_csv(&self, path: &Path) -> Result<(), CsvError> {
        std::fs::write(path, self.to_csv()).map_err(|source| CsvError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a gait written by [`NominalGait::write_csv`].
    pub fn read_csv(path: &Path) -> Result<Self, CsvError> {
        let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_csv(&text)
    }

    /// Parses the text of [`NominalGait::to_csv`].
    pub fn from_csv(text: &str) -> Result<Self, CsvError> {
        let mut figures = [None; 16];
        let mut lines = text.lines().enumerate();
        let expected = column_names().join(",");
        let mut header = None;
        for (i, line) in lines.by_ref() {
            let Some(comment) = line.strip_prefix('#') else {
                header = Some(line.trim());
                break;
            };
            let Some((key, value)) = comment.split_once('=') else {
                continue;
            };
            if let Some(slot) = FIGURES.iter().position(|k| *k == key.trim()) {
                let v = parse(value, i + 1, key.trim())?;
                figures[slot] = Some(v);
            }
        }
        if header != Some(expected.as_str()) {
            return Err(CsvError::BadHeader {
                expected,
                found: header.unwrap_or("").to_string(),
            });
        }
        let mut f = [0.0; 16];
        for ((v, slot), key) in f.iter_mut().zip(figures).zip(FIGURES) {
            *v = slot.ok_or(CsvError::MissingFigure(key))?;
        }
        let names = column_names();
        let mut samples = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != COLUMN_COUNT {
                return Err(CsvError::FieldCount {
                    line: i + 1,
                    found: fields.len(),
                });
            }
            let mut v = [0.0; COLUMN_COUNT];
            for ((x, field), name) in v.iter_mut().zip(&fields).zip(&names) {
                *x = parse(field, i + 1, name)?;
            }
            let phase = match fields[1].trim() {
                "0" => GaitPhase::Double,
                "1" => GaitPhase::Single,
                _ => return Err(CsvError::BadPhase { line: i + 1 }),
            };
            let at = |k: usize| v[k];
            samples.push(GaitSample {
                t_s: v[0],
                phase,
                q: core::array::from_fn(|j| at(2 + j)),
                pelvis_m: core::array::from_fn(|j| at(14 + j)),
                com_m: core::array::from_fn(|j| at(17 + j)),
                cop_m: core::array::from_fn(|j| at(20 + j)),
                feet_m: [
                    core::array::from_fn(|j| at(22 + j)),
                    core::array::from_fn(|j| at(25 + j)),
                ],
            });
        }
        if samples.is_empty() {
            return Err(CsvError::Empty);
        }
        Ok(Self {
            params: GaitParams {
                step_length_m: f[1],
                step_width_m: f[2],
                single_support_s: f[3],
                double_support_s: f[4],
                com_height_m: f[5],
                cop_margin_m: f[6],
                cop_origin_x_m: f[7],
                foot: SupportPolygon::new([f[8], f[9]], [f[10], f[11]]),
            },
            rate_hz: f[0],
            shape: GaitShape {
                swing_clearance_m: f[12],
                swing_peak: f[13],
                swing_lead: f[14].clamp(0.0, 100.0) as u32,
                pelvis_pitch_rad: f[15],
            },
            samples,
        })
    }
}

fn parse(field: &str, line: usize, column: &str) -> Result<f64, CsvError> {
    field
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| CsvError::BadNumber {
            line,
            column: column.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> NominalGait {
        let s = |t: f64, phase| GaitSample {
            t_s: t,
            phase,
            q: core::array::from_fn(|j| 0.01 * j as f64 - t),
            pelvis_m: [t, -0.0, 1.0],
            com_m: [t, 0.001, 0.9],
            cop_m: [0.1 * t, -0.0000000001],
            feet_m: [[0.16, 0.09, 0.0], [0.0, -0.09, t]],
        };
        NominalGait {
            params: GaitParams {
                cop_origin_x_m: 0.0125,
                ..GaitParams::default()
            },
            rate_hz: 1000.0,
            shape: GaitShape::default(),
            samples: vec![s(0.0, GaitPhase::Double), s(0.001, GaitPhase::Single)],
        }
    }

    #[test]
    fn round_trip_within_rounding() {
        let g = tiny();
        let text = g.to_csv();
        assert!(!text.contains("-0.000000000"), "{text}");
        let back = NominalGait::from_csv(&text).unwrap();
        assert_eq!(back.params, g.params);
        assert_eq!(back.rate_hz, g.rate_hz);
        assert_eq!(back.samples.len(), 2);
        for (a, b) in back.samples.iter().zip(&g.samples) {
            assert_eq!(a.phase, b.phase);
            assert!((a.t_s - b.t_s).abs() < 1e-9);
            for (x, y) in a.q.iter().zip(&b.q) {
                assert!((x - y).abs() <= 0.5e-9);
            }
            assert_eq!(a.feet_m[1][2], b.feet_m[1][2]);
        }
        // Written again, the text is identical.
        assert_eq!(back.to_csv(), text);
    }

    #[test]
    fn errors_are_typed() {
        let text = tiny().to_csv();
        let bad = text.replace("# rate_hz = 1000.000000000\n", "");
        assert!(matches!(
            NominalGait::from_csv(&bad),
            Err(CsvError::MissingFigure("rate_hz"))
        ));
        let bad = text.replace(",q11,", ",q12,");
        assert!(matches!(
            NominalGait::from_csv(&bad),
            Err(CsvError::BadHeader { .. })
        ));
        let mut lines: Vec<&str> = text.lines().collect();
        let last = lines.len() - 1;
        let short = lines[last].rsplit_once(',').unwrap().0.to_string();
        lines[last] = &short;
        assert!(matches!(
            NominalGait::from_csv(&lines.join("\n")),
            Err(CsvError::FieldCount { found: 27, .. })
        ));
        let bad = text.replacen("\n0.001000000,1,", "\n0.001000000,2,", 1);
        assert!(matches!(
            NominalGait::from_csv(&bad),
            Err(CsvError::BadPhase { .. })
        ));
        let bad = text.replacen("\n0.001000000,1,", "\nabc,1,", 1);
        assert!(matches!(
            NominalGait::from_csv(&bad),
            Err(CsvError::BadNumber { ref column, .. }) if column == "t"
        ));
        let header_only: String = text
            .lines()
            .take_while(|l| !l.starts_with("0.0"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(matches!(
            NominalGait::from_csv(&header_only),
            Err(CsvError::Empty)
        ));
    }
}

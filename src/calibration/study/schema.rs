//! The study problem file (TOML, `deny_unknown_fields`): its schema and its
//! validated reading into a [`StudyProblem`].

#[allow(unused_imports)]
use super::*;
use std::path::PathBuf;

/// A study: the nominal platform, the actual parameters (or how to draw
/// them), reference identified sets to compare with, and the settings.
#[derive(Debug, Clone)]
pub struct StudyProblem {
    /// The nominal platform (its frame is the frame of every pose).
    pub platform: Platform,
    /// Actual parameters (conventional order); `None`: drawn within
    /// `±actual_half_width` of the nominal (seeded).
    pub actual: Option<DVector<f64>>,
    /// Half-width of the drawn deviations (platform unit).
    pub actual_half_width: f64,
    /// Reference identified sets (e.g. Table C.1's Iden1, Iden2) compensated
    /// alongside ours: `(name, parameters)`.
    pub references: Vec<(String, DVector<f64>)>,
    /// Angle (radians) by which the platform file's plate frame is turned
    /// about Z relative to the frame in which the home pose is unrotated
    /// (Table C.1: π, its plate frame is eq. (2.1)'s turned 180°). Candidate
    /// and target poses are drawn and checked in the unrotated frame and
    /// converted: `R = R_home·Rz(−turn)`, since `p_file = Rz(turn)·p_home`.
    pub plate_frame_turn: f64,
    /// Markdown notes for the report (at most [`MAX_NOTES`] bytes).
    pub notes: Option<String>,
    /// Settings.
    pub options: StudyOptions,
    /// The problem file (empty for a problem built in code) and its text:
    /// where an error found after reading (a product of sizes over its
    /// cap, a bad value met during the run) is located
    /// ([`StudyProblem::file_error`]).
    pub source: (PathBuf, String),
}

/// The study file's top-level keys and tables (a message that starts with
/// one, or with a dotted key path, is about that field).
const KEYS: [&str; 11] = [
    "platform",
    "plate_frame_turn_deg",
    "notes",
    "seed",
    "actual",
    "noise",
    "poses",
    "compensation",
    "convergence",
    "reference",
    "identify",
];

/// Longest `notes` text of a problem file (bytes).
pub const MAX_NOTES: usize = 20_000;

impl StudyProblem {
    /// The platform with its plate frame turned back by
    /// [`StudyProblem::plate_frame_turn`] (joints and socket directions):
    /// the frame poses are sampled and checked in.
    pub fn sampling_platform(&self) -> Result<Platform, PlatformError> {
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -self.plate_frame_turn);
        self.platform.rotated_plate(&r)
    }

    /// An error about this problem's file, from a message that starts with
    /// the field it is about as spelt in the file (`poses.count: …`,
    /// `reference.Iden1: …`, the convention of every study check): the
    /// file, that field and the line where the file sets it (the table's
    /// line, or none when the field is left at its default). A message
    /// without a leading field is about the file as a whole.
    pub fn file_error(&self, message: String) -> FileError {
        let (file, text) = &self.source;
        let head = message.split([':', ' ']).next().unwrap_or("");
        let is_key = !head.is_empty()
            && head
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "._[]".contains(c))
            && head.chars().next().is_some_and(|c| c.is_ascii_lowercase())
            && (head.contains('.') || KEYS.contains(&head));
        if !is_key {
            return FileError::Parse {
                file: file.clone(),
                line: None,
                field: None,
                message,
            };
        }
        let table = head.split('.').next().unwrap_or(head);
        let line =
            crate::input::key_line(text, head).or_else(|| crate::input::key_line(text, table));
        FileError::Invalid {
            file: file.clone(),
            field: head.to_string(),
            line,
            message: message[head.len()..]
                .trim_start_matches(':')
                .trim_start()
                .to_string(),
        }
    }

    /// A pose of the sampling platform in the file's plate frame.
    pub fn to_file_frame(&self, pose: &Pose) -> Pose {
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -self.plate_frame_turn);
        Pose::new(pose.position, pose.rotation * r)
    }
}

// ---------------------------------------------------------------------------
// The problem file.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    platform: toml::Spanned<String>,
    #[serde(default)]
    plate_frame_turn_deg: Option<toml::Spanned<f64>>,
    #[serde(default)]
    notes: Option<toml::Spanned<String>>,
    #[serde(default)]
    seed: Option<toml::Spanned<i64>>,
    #[serde(default)]
    actual: RawActual,
    #[serde(default)]
    noise: RawNoise,
    #[serde(default)]
    poses: RawPoses,
    #[serde(default)]
    compensation: RawCompensation,
    #[serde(default)]
    convergence: RawConvergence,
    #[serde(default)]
    reference: std::collections::BTreeMap<String, toml::Spanned<String>>,
    #[serde(default)]
    identify: RawIdentify,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActual {
    params: Option<toml::Spanned<String>>,
    half_width: Option<toml::Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    kind: Option<toml::Spanned<String>>,
    level: Option<toml::Spanned<String>>,
    position: Option<toml::Spanned<f64>>,
    angle_deg: Option<toml::Spanned<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPoses {
    source: Option<toml::Spanned<String>>,
    count: Option<toml::Spanned<i64>>,
    criterion: Option<toml::Spanned<String>>,
    candidates: Option<toml::Spanned<i64>>,
    margin: Option<toml::Spanned<f64>>,
    max_angle_deg: Option<toml::Spanned<f64>>,
    list: Option<toml::Spanned<Vec<[f64; 6]>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompensation {
    targets: Option<toml::Spanned<i64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConvergence {
    counts: Option<toml::Spanned<Vec<i64>>>,
    seeds: Option<toml::Spanned<i64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIdentify {
    max_iterations: Option<toml::Spanned<i64>>,
}

/// Read a study problem file (TOML, unknown fields refused); paths inside
/// it are relative to its folder. `seed` overrides the file's seed.
/// Every value is checked before any work; errors name the file, the
/// field and the line.
pub fn load_problem(path: &Path, seed: Option<u64>) -> Result<StudyProblem, FileError> {
    let text = crate::input::read_text(path)?;
    let raw: RawFile = crate::input::from_toml(&text, path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let inv = |field: &str, span: std::ops::Range<usize>, msg: String| FileError::Invalid {
        file: path.to_path_buf(),
        field: field.into(),
        line: Some(line_of(&text, span.start)),
        message: msg,
    };
    let count = |field: &str, v: &Option<toml::Spanned<i64>>, default: usize, max: usize| match v {
        None => Ok(default),
        Some(s) if (0..=max as i64).contains(s.get_ref()) => Ok(*s.get_ref() as usize),
        Some(s) => Err(inv(
            field,
            s.span(),
            format!("must be in 0..={max}, got {}", s.get_ref()),
        )),
    };
    let real = |field: &str, v: &toml::Spanned<f64>, lo: f64, hi: f64| {
        let x = *v.get_ref();
        if x.is_finite() && (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(inv(
                field,
                v.span(),
                format!(
                    "must be finite and in [{}, {}], got {}",
                    crate::input::show(lo),
                    crate::input::show(hi),
                    crate::input::show(x)
                ),
            ))
        }
    };
    let platform_path = dir.join(raw.platform.get_ref());
    let platform = Platform::from_file(&platform_path).map_err(|e| {
        inv(
            "platform",
            raw.platform.span(),
            format!("{}: {e}", platform_path.display()),
        )
    })?;
    let unit = platform.units();
    let nominal = ConventionalModel::new(&platform);
    let params = |field: &str, s: &toml::Spanned<String>| -> Result<DVector<f64>, FileError> {
        let p = dir.join(s.get_ref());
        let f = crate::model::accurate::ParamsFile::from_file(&p)
            .map_err(|e| inv(field, s.span(), e.to_string()))?;
        let m = f
            .apply_conventional(&nominal, unit)
            .map_err(|e| inv(field, s.span(), e.to_string()))?;
        Ok(m.parameters())
    };
    let mut options = StudyOptions {
        seed: 1,
        ..Default::default()
    };
    options.seed = match (seed, &raw.seed) {
        (Some(s), _) => s,
        (None, Some(s)) if *s.get_ref() >= 0 => *s.get_ref() as u64,
        (None, Some(s)) => return Err(inv("seed", s.span(), "must be >= 0".into())),
        (None, None) => 1,
    };
    let actual = raw
        .actual
        .params
        .as_ref()
        .map(|s| params("actual.params", s))
        .transpose()?;
    let length = nominal.characteristic_length();
    let actual_half_width = match &raw.actual.half_width {
        Some(v) => real("actual.half_width", v, 0.0, 0.1 * length)?,
        // Default: a few times the default scale of a length parameter.
        None => 5e-3 * length,
    };
    if let (Some(_), Some(s)) = (&actual, &raw.actual.half_width) {
        return Err(inv(
            "actual.half_width",
            s.span(),
            "give either actual.params or actual.half_width".into(),
        ));
    }
    // Noise.
    let kind = match &raw.noise.kind {
        None => NoiseKind::Uniform,
        Some(s) => match s.get_ref().as_str() {
            "uniform" => NoiseKind::Uniform,
            "gaussian" => NoiseKind::Gaussian,
            o => {
                return Err(inv(
                    "noise.kind",
                    s.span(),
                    format!("`{o}`: use uniform or gaussian"),
                ))
            }
        },
    };
    options.noise = match &raw.noise.level {
        None => StudyNoise::case(1.0, unit, kind),
        Some(s) => match s.get_ref().as_str() {
            "case2" => StudyNoise::case(1.0, unit, kind),
            "case3" => StudyNoise::case(0.1, unit, kind),
            "none" => StudyNoise {
                kind,
                ..Default::default()
            },
            "custom" => StudyNoise {
                kind,
                position: raw
                    .noise
                    .position
                    .as_ref()
                    .map(|v| real("noise.position", v, 0.0, 0.01 * length))
                    .transpose()?
                    .unwrap_or(0.0),
                angle: raw
                    .noise
                    .angle_deg
                    .as_ref()
                    .map(|v| real("noise.angle_deg", v, 0.0, 1.0))
                    .transpose()?
                    .unwrap_or(0.0)
                    .to_radians(),
            },
            o => {
                return Err(inv(
                    "noise.level",
                    s.span(),
                    format!("`{o}`: use case2, case3, none or custom"),
                ))
            }
        },
    };
    let custom = raw
        .noise
        .level
        .as_ref()
        .is_some_and(|s| s.get_ref() == "custom");
    if !custom {
        if let Some(v) = raw.noise.position.as_ref() {
            return Err(inv(
                "noise.position",
                v.span(),
                "only with level = \"custom\"".into(),
            ));
        }
        if let Some(v) = raw.noise.angle_deg.as_ref() {
            return Err(inv(
                "noise.angle_deg",
                v.span(),
                "only with level = \"custom\"".into(),
            ));
        }
    }
    // Poses.
    let p = &raw.poses;
    options.poses = count("poses.count", &p.count, 28, MAX_POSES)?;
    options.candidates = count("poses.candidates", &p.candidates, 400, MAX_STUDY_CANDIDATES)?;
    if let Some(v) = &p.margin {
        options.margin = real("poses.margin", v, 0.0, 0.99)?;
    }
    if let Some(v) = &p.max_angle_deg {
        options.max_angle = real("poses.max_angle_deg", v, 0.0, 60.0)?.to_radians();
    }
    let criterion = match &p.criterion {
        None => Criterion::D,
        Some(s) => Criterion::parse(s.get_ref()).ok_or_else(|| {
            inv(
                "poses.criterion",
                s.span(),
                format!("`{}`: use O1, O3, O4, D, A or E", s.get_ref()),
            )
        })?,
    };
    options.source = match p.source.as_ref().map(|s| (s.get_ref().as_str(), s.span())) {
        None | Some(("selected", _)) => PoseSource::Selected(criterion),
        Some(("random", _)) => PoseSource::Random,
        Some(("listed", span)) => {
            let list = p.list.as_ref().ok_or_else(|| {
                inv(
                    "poses.list",
                    span.clone(),
                    "source = \"listed\" needs poses.list".into(),
                )
            })?;
            if list.get_ref().len() > MAX_POSES {
                return Err(inv(
                    "poses.list",
                    list.span(),
                    format!("at most {MAX_POSES} poses"),
                ));
            }
            let mut v = Vec::new();
            for row in list.get_ref() {
                if row.iter().any(|x| !x.is_finite()) || row[3..].iter().any(|a| a.abs() > 90.0) {
                    return Err(inv(
                        "poses.list",
                        list.span(),
                        "poses must be finite, angles within ±90°".into(),
                    ));
                }
                v.push(Pose::from_rpy_deg(
                    row[0], row[1], row[2], row[3], row[4], row[5],
                ));
            }
            PoseSource::Listed(v)
        }
        Some((o, span)) => {
            return Err(inv(
                "poses.source",
                span,
                format!("`{o}`: use selected, random or listed"),
            ))
        }
    };
    options.targets = count(
        "compensation.targets",
        &raw.compensation.targets,
        20,
        MAX_STUDY_TARGETS,
    )?;
    if let Some(c) = &raw.convergence.counts {
        if c.get_ref().len() > MAX_COUNTS {
            return Err(inv(
                "convergence.counts",
                c.span(),
                format!("at most {MAX_COUNTS} counts"),
            ));
        }
        options.counts = c
            .get_ref()
            .iter()
            .map(|&x| {
                if (MIN_POSES as i64..=MAX_POSES as i64).contains(&x) {
                    Ok(x as usize)
                } else {
                    Err(inv(
                        "convergence.counts",
                        c.span(),
                        format!("{x} is outside {MIN_POSES}..={MAX_POSES}"),
                    ))
                }
            })
            .collect::<Result<_, _>>()?;
    }
    options.seeds_per_count = count("convergence.seeds", &raw.convergence.seeds, 3, MAX_SEEDS)?;
    if let Some(v) = &raw.identify.max_iterations {
        options.identify.max_iterations =
            count("identify.max_iterations", &Some(v.clone()), 50, 10_000)? as u64;
    }
    let mut references = Vec::new();
    for (name, s) in &raw.reference {
        references.push((name.clone(), params(&format!("reference.{name}"), s)?));
    }
    let plate_frame_turn = match &raw.plate_frame_turn_deg {
        Some(v) => real("plate_frame_turn_deg", v, -180.0, 180.0)?.to_radians(),
        None => 0.0,
    };
    if let Some(n) = &raw.notes {
        if n.get_ref().len() > MAX_NOTES {
            return Err(inv("notes", n.span(), format!("at most {MAX_NOTES} bytes")));
        }
    }
    let problem = StudyProblem {
        notes: raw.notes.map(|n| n.into_inner()),
        plate_frame_turn,
        platform,
        actual,
        actual_half_width,
        references,
        options,
        source: (path.to_path_buf(), text.clone()),
    };
    // Cross-field checks, reported against the file with their line.
    problem
        .options
        .validate()
        .map_err(|e| problem.file_error(e.to_string()))?;
    Ok(problem)
}

//! The study's settings: noise, pose source, counts and ranges, validated
//! before any work, and the study's own count of its work.

#[allow(unused_imports)]
use super::*;

/// Shape of the measurement noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum NoiseKind {
    /// Uniform in `±half-width`.
    #[default]
    Uniform,
    /// Gaussian with `σ = half-width/√3` (the uniform's variance).
    Gaussian,
}

/// Measurement noise (platform unit, radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct StudyNoise {
    /// Shape.
    pub kind: NoiseKind,
    /// Position half-width (platform unit).
    pub position: f64,
    /// Orientation half-width per axis (radians).
    pub angle: f64,
}

impl StudyNoise {
    /// The seed's Case 2 (`scale = 1`) or Case 3 (`scale = 0.1`) in `unit`.
    pub fn case(scale: f64, unit: Unit, kind: NoiseKind) -> Self {
        StudyNoise {
            kind,
            position: scale * CASE2_POSITION_IN * Unit::In.factor_to(unit),
            angle: (scale * CASE2_ANGLE_DEG).to_radians(),
        }
    }
}

/// Where the measurement poses come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseSource {
    /// Listed in the problem file.
    Listed(Vec<Pose>),
    /// Selected from the candidates by an observability criterion ([`exchange`]).
    Selected(Criterion),
    /// A random subset of the candidates.
    Random,
}

/// Settings of a study (plain data with [`Default`] and [`StudyOptions::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Seed of every draw.
    pub seed: u64,
    /// Number of measurement poses (ignored for listed poses).
    pub poses: usize,
    /// Measurement poses.
    pub source: PoseSource,
    /// Measurement noise.
    pub noise: StudyNoise,
    /// Feasible candidate poses drawn for selection and random sets.
    pub candidates: usize,
    /// Smallest relative constraint margin of candidates and targets.
    pub margin: f64,
    /// Largest |roll|, |pitch|, |yaw| of candidates and targets (radians).
    pub max_angle: f64,
    /// Number of compensated random workspace targets.
    pub targets: usize,
    /// Pose counts of the parameter-error-vs-poses study (may be empty).
    pub counts: Vec<usize>,
    /// Seeds (random pose sets and noise draws) per count.
    pub seeds_per_count: usize,
    /// Identification settings.
    pub identify: IdentifyOptions,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            seed: 1,
            poses: 28,
            source: PoseSource::Selected(Criterion::D),
            noise: StudyNoise::default(),
            candidates: 400,
            margin: 0.05,
            max_angle: 10f64.to_radians(),
            targets: 20,
            counts: Vec::new(),
            seeds_per_count: 3,
            identify: IdentifyOptions {
                history: false,
                ..Default::default()
            },
        }
    }
}

/// Least number of full-pose measurements for the 42 conventional parameters.
pub const MIN_POSES: usize = 7;

/// Seconds per identification of the calibration study (the whole
/// `problems/calibration.toml` study, 1.28 s, has 31 identifications and
/// its selections: BENCHMARKS.md, "The calibration study").
pub const SECONDS_PER_IDENTIFICATION: f64 = 0.041;

impl StudyOptions {
    /// Work of the simulated calibration study ([`run`]): its
    /// identifications, counted from the options (exact): the main
    /// campaign, random and selected sets at every count and seed of the
    /// parameter-error study, and (unless the poses are listed) the gain
    /// comparison, one selected and `max(seeds, 5)` random sets. The
    /// per-unit cost includes the selections.
    pub fn identifications(&self) -> crate::estimate::Estimate {
        let study = 2u64
            .saturating_mul(self.counts.len() as u64)
            .saturating_mul(self.seeds_per_count as u64);
        let gain = match self.source {
            PoseSource::Listed(_) => 0,
            _ => 1 + self.seeds_per_count.max(5) as u64,
        };
        let n = 1u64.saturating_add(study).saturating_add(gain);
        crate::estimate::Estimate::new(
            "simulate-calibration",
            "identifications",
            n,
            n,
            format!(
                "({} candidates, {} count(s) × {} seed(s))",
                crate::estimate::thousands(self.candidates as u64),
                self.counts.len(),
                self.seeds_per_count
            ),
            SECONDS_PER_IDENTIFICATION,
        )
    }
}

impl StudyOptions {
    /// Check every count and range before any work.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |m: String| Err(CalibrationError::BadInput(m));
        let n = match &self.source {
            PoseSource::Listed(p) => p.len(),
            _ => self.poses,
        };
        if !(MIN_POSES..=MAX_POSES).contains(&n) {
            return bad(format!(
                "poses.count: the 42 parameters need {MIN_POSES}..={MAX_POSES} poses (6 residuals each), got {n}"
            ));
        }
        if !matches!(self.source, PoseSource::Listed(_)) && n > self.candidates {
            return bad(format!(
                "poses.count: {n} is larger than poses.candidates {}",
                self.candidates
            ));
        }
        if self.candidates == 0 || self.candidates > MAX_STUDY_CANDIDATES {
            return bad(format!(
                "poses.candidates: must be in 1..={MAX_STUDY_CANDIDATES}, got {}",
                self.candidates
            ));
        }
        if !(self.margin.is_finite() && (0.0..1.0).contains(&self.margin)) {
            return bad(format!(
                "poses.margin: must be in [0, 1), got {}",
                self.margin
            ));
        }
        if !(self.max_angle.is_finite() && (0.0..=60f64.to_radians()).contains(&self.max_angle)) {
            return bad("poses.max_angle_deg: must be in [0, 60]".into());
        }
        if self.targets == 0 || self.targets > MAX_STUDY_TARGETS {
            return bad(format!(
                "compensation.targets: must be in 1..={MAX_STUDY_TARGETS}, got {}",
                self.targets
            ));
        }
        if self.counts.len() > MAX_COUNTS {
            return bad(format!("convergence.counts: at most {MAX_COUNTS} counts"));
        }
        for &c in &self.counts {
            if c < MIN_POSES || c > self.candidates.min(MAX_POSES) {
                return bad(format!(
                    "convergence.counts: {c} is outside {MIN_POSES}..={} (the candidates)",
                    self.candidates.min(MAX_POSES)
                ));
            }
        }
        if self.seeds_per_count == 0 || self.seeds_per_count > MAX_SEEDS {
            return bad(format!("convergence.seeds: must be in 1..={MAX_SEEDS}"));
        }
        let StudyNoise {
            position, angle, ..
        } = self.noise;
        if !(position.is_finite() && position >= 0.0 && angle.is_finite() && angle >= 0.0) {
            return bad("noise: half-widths must be finite and >= 0".into());
        }
        if angle > 1f64.to_radians() {
            return bad("noise.angle_deg: must be at most 1 degree".into());
        }
        // The study file's `[identify]` table sets these options.
        self.identify.validate().map_err(|e| match e {
            CalibrationError::InvalidOption { field, message } => {
                CalibrationError::BadInput(format!("identify.{field}: {message}"))
            }
            e => e,
        })
    }
}

//! The end-to-end calibration study of section 5.3 and chapter 6 (issue 11):
//! draw (or take) the actual parameters, simulate a measurement campaign on
//! a chosen, selected or random pose set with noise, identify the
//! parameters ([`identify`]), compensate random workspace targets with the
//! identified model (section 6.1) and report the pose errors before and
//! after (Figs. 6.1–6.3), the parameter errors against the number of poses
//! (Figs. 5.4, 5.6) and the gain of selected poses over random ones.
//!
//! Conventional model only (42 parameters `b1x … p6z, off1 … off6`, all of
//! them identified from full pose measurements, eqs. 5.3–5.12).
//!
//! Errors of a target: the platform with the *actual* parameters is driven
//! with readings computed by a model (nominal: "before", identified:
//! "after"); its pose is the actual model's forward kinematics of those
//! readings, compared with the target (position distance in the platform
//! unit, rotation angle in degrees).
//!
//! Noise: uniform in `±h` per coordinate (the seed's Cases 2 and 3), or
//! Gaussian with the same variance, `σ = h/√3` (a choice: the seed gives only
//! uniform noise; equal variance makes the two comparable). Orientation
//! noise is a small rotation `exp([ε]×)` after the true rotation, as in
//! [`super::simulate::measure`]. Gaussian draws use Box–Muller by hand
//! because `rand_distr` is not a dependency of the crate.

use super::identify::{identify, IdentifyOptions, IdentifyStatus};
use super::measurements::{Measurement, Measurements, Observation};
use super::select::{
    exchange, random_set, sample_candidates, scaled_blocks, CandidateOptions, Criterion,
    SelectOptions,
};
use super::CalibrationError;
use crate::input::{line_of, FileError};
use crate::model::{ConventionalModel, FkOptions, KinematicModel, ParameterKind};
use crate::platform::{Platform, PlatformError};
use crate::pose::Pose;
use crate::progress::Progress;
use crate::units::Unit;
use nalgebra::{DVector, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest number of measurement poses, targets, candidates, counts, seeds.
pub const MAX_POSES: usize = 2_000;
/// Largest number of compensated targets.
pub const MAX_TARGETS: usize = 10_000;
/// Largest number of candidate poses.
pub const MAX_CANDIDATES: usize = 20_000;
/// Largest number of pose counts in the convergence study.
pub const MAX_COUNTS: usize = 50;
/// Largest number of seeds per count.
pub const MAX_SEEDS: usize = 100;

/// The seed's Case 2 noise: ±0.0024 in position, ±0.0285° orientation (section 5.3).
pub const CASE2_POSITION_IN: f64 = 0.0024;
/// See [`CASE2_POSITION_IN`].
pub const CASE2_ANGLE_DEG: f64 = 0.0285;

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
        if self.candidates == 0 || self.candidates > MAX_CANDIDATES {
            return bad(format!(
                "poses.candidates: must be in 1..={MAX_CANDIDATES}, got {}",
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
        if self.targets == 0 || self.targets > MAX_TARGETS {
            return bad(format!(
                "compensation.targets: must be in 1..={MAX_TARGETS}, got {}",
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
        self.identify.validate()
    }
}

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
}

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

    /// A pose of the sampling platform in the file's plate frame.
    pub fn to_file_frame(&self, pose: &Pose) -> Pose {
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -self.plate_frame_turn);
        Pose::new(pose.position, pose.rotation * r)
    }
}

/// Pose errors over the compensated targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorSummary {
    /// Largest position error (platform unit).
    pub position_max: f64,
    /// Median position error (platform unit).
    pub position_median: f64,
    /// Largest rotation error (degrees).
    pub rotation_max_deg: f64,
    /// Targets whose forward kinematics failed (not in the statistics).
    pub failed: usize,
}

/// Errors at one target: `[position, rotation_deg]`, `None` if FK failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetErrors {
    /// The target.
    pub target: [f64; 6],
    /// Driven by the nominal readings.
    pub before: Option<[f64; 2]>,
    /// Driven by our identified readings.
    pub after: Option<[f64; 2]>,
    /// Driven by each reference set's readings.
    pub references: Vec<Option<[f64; 2]>>,
}

/// One reference set's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceOutcome {
    /// Name.
    pub name: String,
    /// Errors after compensating with it.
    pub after: ErrorSummary,
    /// `|u_ref − u_actual|` over the length parameters (platform unit).
    pub parameter_error_norm: f64,
    /// The reference parameters (conventional order).
    pub parameters: Vec<f64>,
}

/// Parameter errors at one pose count.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CountPoint {
    /// Number of poses.
    pub count: usize,
    /// `|u_id − u_actual|` of each random set (seeds `0..`), `None` if failed.
    pub random: Vec<Option<f64>>,
    /// Mean over the random sets that identified.
    pub random_mean: Option<f64>,
    /// The selected set (same noise seeds), mean over noise draws.
    pub selected_mean: Option<f64>,
    /// Identifications that did not converge (random and selected).
    pub not_converged: usize,
}

/// The result of [`run`].
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    /// Length unit of every length.
    pub units: String,
    /// Parameter names.
    pub names: Vec<String>,
    /// Nominal, actual and identified parameters.
    pub nominal: Vec<f64>,
    /// See `nominal`.
    pub actual: Vec<f64>,
    /// See `nominal`.
    pub identified: Vec<f64>,
    /// The measurement poses `[x, y, z, roll°, pitch°, yaw°]`.
    pub poses: Vec<[f64; 6]>,
    /// Status of the identification.
    pub status: IdentifyStatus,
    /// Iterations of the identification.
    pub iterations: u64,
    /// RMS data residual before and after identification (platform unit).
    pub residual_rms_before: f64,
    /// See `residual_rms_before`.
    pub residual_rms_after: f64,
    /// Rank of the identification Jacobian at the answer.
    pub rank: usize,
    /// Errors of the targets driven by the nominal readings.
    pub before: ErrorSummary,
    /// Errors of the targets driven by the identified readings.
    pub after: ErrorSummary,
    /// `|u_nominal − u_actual|`, length parameters (platform unit).
    pub initial_parameter_error_norm: f64,
    /// `|u_identified − u_actual|`, length parameters (platform unit).
    pub parameter_error_norm: f64,
    /// Per target.
    pub targets: Vec<TargetErrors>,
    /// Reference sets.
    pub references: Vec<ReferenceOutcome>,
    /// Parameter error against pose count.
    pub convergence: Vec<CountPoint>,
    /// Selected-versus-random at the study's count: `(selected, median random)`
    /// parameter error norms; `None` for listed poses.
    pub gain: Option<Gain>,
}

/// Selected poses against random ones at the same count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gain {
    /// Pose count.
    pub count: usize,
    /// Parameter error norm with the selected set.
    pub selected: f64,
    /// Median parameter error norm over the random sets.
    pub random_median: f64,
    /// Random sets whose identification failed (not in the median).
    pub random_failed: usize,
    /// `random_median / selected`.
    pub ratio: f64,
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// A standard normal draw (Box–Muller).
fn gauss(r: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - r.random::<f64>();
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn draw(r: &mut ChaCha8Rng, h: f64, kind: NoiseKind) -> f64 {
    if h <= 0.0 {
        return 0.0;
    }
    match kind {
        NoiseKind::Uniform => r.random_range(-h..=h),
        NoiseKind::Gaussian => h / 3f64.sqrt() * gauss(r),
    }
}

/// Simulated measurements of `actual` at `poses`: exact readings, measured
/// poses with noise (module docs), from `seed`.
pub fn campaign<M: KinematicModel + ?Sized>(
    actual: &M,
    poses: &[Pose],
    noise: &StudyNoise,
    seed: u64,
) -> Result<Measurements, CalibrationError> {
    let mut r = rng(seed, 0x0c4a_3a19);
    let mut rows = Vec::with_capacity(poses.len());
    for (k, pose) in poses.iter().enumerate() {
        let readings = actual.readings(pose)?;
        let dq = Vector3::from_fn(|_, _| draw(&mut r, noise.position, noise.kind));
        let e = Vector3::from_fn(|_, _| draw(&mut r, noise.angle, noise.kind));
        let rot = pose.rotation.matrix() * crate::pose::exp_so3(&e);
        rows.push(Measurement {
            line: k + 1,
            observation: Observation::Pose(Pose::new(
                pose.position + dq,
                nalgebra::Rotation3::from_matrix_unchecked(rot),
            )),
            readings,
        });
    }
    Ok(Measurements {
        file: PathBuf::from("<simulated>"),
        rows,
    })
}

/// `|a − b|` over the length and offset parameters.
pub fn length_error_norm(kinds: &[ParameterKind], a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    kinds
        .iter()
        .enumerate()
        .filter(|(_, k)| **k != ParameterKind::Angle)
        .map(|(i, _)| (a[i] - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Pose error `[position, rotation°]` of the actual platform driven by
/// `driver`'s readings at `target`; `None` if a kinematic solve failed.
fn drive<A: KinematicModel + ?Sized, D: KinematicModel + ?Sized>(
    actual: &A,
    driver: &D,
    target: &Pose,
    fk: &FkOptions,
) -> Option<[f64; 2]> {
    let r: Vector6<f64> = driver.readings(target).ok()?;
    let reached = actual.forward(&r, Some(target), fk).ok()?.pose;
    let e = [
        target.position_distance(&reached),
        target.rotation_distance(&reached).to_degrees(),
    ];
    e.iter().all(|v| v.is_finite()).then_some(e)
}

/// Max, median and max rotation of the errors that exist.
pub fn summarise(errors: &[Option<[f64; 2]>]) -> ErrorSummary {
    let ok: Vec<[f64; 2]> = errors.iter().flatten().copied().collect();
    let mut pos: Vec<f64> = ok.iter().map(|e| e[0]).collect();
    pos.sort_by(f64::total_cmp);
    let median = if pos.is_empty() {
        0.0
    } else if pos.len() % 2 == 1 {
        pos[pos.len() / 2]
    } else {
        0.5 * (pos[pos.len() / 2 - 1] + pos[pos.len() / 2])
    };
    ErrorSummary {
        position_max: pos.last().copied().unwrap_or(0.0),
        position_median: median,
        rotation_max_deg: ok.iter().map(|e| e[1]).fold(0.0, f64::max),
        failed: errors.len() - ok.len(),
    }
}

fn pose_row(p: &Pose) -> [f64; 6] {
    let (r, pi, y) = p.rpy();
    [
        p.position.x,
        p.position.y,
        p.position.z,
        r.to_degrees(),
        pi.to_degrees(),
        y.to_degrees(),
    ]
}

/// Identify from `poses` with noise seed `seed`: the identified parameters
/// and whether the identification converged.
fn identify_at(
    nominal: &ConventionalModel,
    actual: &ConventionalModel,
    poses: &[Pose],
    noise: &StudyNoise,
    seed: u64,
    options: &IdentifyOptions,
) -> Result<(DVector<f64>, bool), CalibrationError> {
    let data = campaign(actual, poses, noise, seed)?;
    let free: Vec<usize> = (0..nominal.parameter_count()).collect();
    let id = identify(nominal, &data, &free, options)?;
    Ok((id.model.parameters(), id.status.is_success()))
}

/// Run the study. Bad settings are an `Err`; a failed or non-converged
/// identification is a status in the result (never hidden).
pub fn run(
    problem: &StudyProblem,
    progress: &dyn Progress,
) -> Result<StudyResult, CalibrationError> {
    let o = &problem.options;
    o.validate()?;
    let nominal = ConventionalModel::new(&problem.platform);
    let u0 = nominal.parameters();
    let m = u0.len();
    let kinds = nominal.parameter_kinds();
    let h = problem.actual_half_width;
    if !(h.is_finite() && h >= 0.0) {
        return Err(CalibrationError::BadInput(
            "actual.half_width must be finite and >= 0".into(),
        ));
    }
    let ua = match &problem.actual {
        Some(u) if u.len() == m && u.iter().all(|v| v.is_finite()) => u.clone(),
        Some(u) => {
            return Err(CalibrationError::BadInput(format!(
                "actual parameters: need {m} finite values, got {}",
                u.len()
            )))
        }
        None => {
            let mut r = rng(o.seed, 0xac7a);
            DVector::from_fn(m, |k, _| {
                u0[k] + if h > 0.0 { r.random_range(-h..=h) } else { 0.0 }
            })
        }
    };
    for (name, u) in &problem.references {
        if u.len() != m || u.iter().any(|v| !v.is_finite()) {
            return Err(CalibrationError::BadInput(format!(
                "reference {name}: need {m} finite values"
            )));
        }
    }
    let actual = nominal.with_parameters(&ua)?;
    let n_work = 3 + o.counts.len() as u64 * o.seeds_per_count as u64;
    progress.set_total(n_work);

    // Candidates (measurement poses) and targets: feasible, seeded, separate streams.
    let need_candidates = !matches!(o.source, PoseSource::Listed(_)) || !o.counts.is_empty();
    let cand_opts = CandidateOptions {
        count: o.candidates,
        margin: o.margin,
        max_angle: o.max_angle,
        seed: o.seed,
        ..Default::default()
    };
    let sel = |e: super::select::SelectError| CalibrationError::BadInput(e.to_string());
    let sampling = problem.sampling_platform().map_err(|e| {
        CalibrationError::BadInput(format!(
            "the platform with its plate frame turned by plate_frame_turn_deg: {e}"
        ))
    })?;
    let candidates: Vec<Pose> = if need_candidates {
        sample_candidates(&sampling, &cand_opts, &())
            .map_err(sel)?
            .candidates
            .iter()
            .map(|c| problem.to_file_frame(&c.pose))
            .collect()
    } else {
        Vec::new()
    };
    let targets: Vec<Pose> = sample_candidates(
        &sampling,
        &CandidateOptions {
            count: o.targets,
            seed: o.seed ^ 0x7a26_e75e,
            ..cand_opts
        },
        &(),
    )
    .map_err(sel)?
    .candidates
    .iter()
    .map(|c| problem.to_file_frame(&c.pose))
    .collect();
    let free: Vec<usize> = (0..m).collect();
    // The selected set (at any count) from the candidates' scaled blocks.
    let blocks = if need_candidates {
        Some(
            scaled_blocks(
                &nominal,
                &candidates,
                &free,
                nominal.characteristic_length(),
            )
            .map_err(sel)?,
        )
    } else {
        None
    };
    let select_at = |count: usize, criterion: Criterion| -> Result<Vec<Pose>, CalibrationError> {
        let b = blocks.as_ref().expect("candidates exist");
        let s = exchange(
            b,
            &SelectOptions {
                count,
                criterion,
                ..Default::default()
            },
        )
        .map_err(sel)?;
        Ok(s.indices.iter().map(|&i| candidates[i]).collect())
    };
    let random_at = |count: usize, draw: u64| -> Vec<Pose> {
        random_set(candidates.len(), count, o.seed, draw)
            .iter()
            .map(|&i| candidates[i])
            .collect()
    };
    let criterion = match o.source {
        PoseSource::Selected(c) => c,
        _ => Criterion::D,
    };
    let poses: Vec<Pose> = match &o.source {
        PoseSource::Listed(p) => {
            // Listed poses must be inside the workspace (checked in the home frame).
            let back =
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), problem.plate_frame_turn);
            for (k, pose) in p.iter().enumerate() {
                let home = Pose::new(pose.position, pose.rotation * back);
                let rep = crate::constraints::check(&sampling, &home);
                if !rep.feasible {
                    return Err(CalibrationError::BadInput(format!(
                        "poses.list: pose {} is outside the workspace (binding constraint: {})",
                        k + 1,
                        rep.binding.name()
                    )));
                }
            }
            p.clone()
        }
        PoseSource::Selected(c) => select_at(o.poses, *c)?,
        PoseSource::Random => random_at(o.poses, 0),
    };
    progress.advance(1);

    // The campaign and the identification.
    let data = campaign(&actual, &poses, &o.noise, o.seed)?;
    let id = identify(&nominal, &data, &free, &o.identify)?;
    let ui = id.model.parameters();
    progress.advance(1);

    // Compensation of the targets.
    let fk = o.identify.fk;
    let refs: Vec<ConventionalModel> = problem
        .references
        .iter()
        .map(|(_, u)| nominal.with_parameters(u))
        .collect::<Result<_, _>>()?;
    let per: Vec<TargetErrors> = targets
        .par_iter()
        .map(|t| TargetErrors {
            target: pose_row(t),
            before: drive(&actual, &nominal, t, &fk),
            after: drive(&actual, &id.model, t, &fk),
            references: refs.iter().map(|r| drive(&actual, r, t, &fk)).collect(),
        })
        .collect();
    let before = summarise(&per.iter().map(|t| t.before).collect::<Vec<_>>());
    let after = summarise(&per.iter().map(|t| t.after).collect::<Vec<_>>());
    let references = problem
        .references
        .iter()
        .enumerate()
        .map(|(k, (name, u))| ReferenceOutcome {
            name: name.clone(),
            after: summarise(&per.iter().map(|t| t.references[k]).collect::<Vec<_>>()),
            parameter_error_norm: length_error_norm(&kinds, u, &ua),
            parameters: u.iter().copied().collect(),
        })
        .collect();
    progress.advance(1);

    // Parameter errors against the number of poses (Figs. 5.4, 5.6), random
    // sets and the selected set, averaged over noise seeds; outermost loop
    // in parallel.
    let mut jobs = Vec::new();
    for (ci, &c) in o.counts.iter().enumerate() {
        for s in 0..o.seeds_per_count {
            jobs.push((ci, c, s as u64));
        }
    }
    let selected_sets: Vec<Vec<Pose>> = o
        .counts
        .iter()
        .map(|&c| select_at(c, criterion))
        .collect::<Result<_, _>>()?;
    type Outcome = (usize, Option<(f64, bool)>, Option<(f64, bool)>);
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|&(ci, c, s)| {
            let noise_seed = o.seed.wrapping_add(1000 + s);
            let rnd = identify_at(
                &nominal,
                &actual,
                &random_at(c, 1 + s),
                &o.noise,
                noise_seed,
                &o.identify,
            )
            .ok()
            .map(|(u, ok)| (length_error_norm(&kinds, &u, &ua), ok));
            let sel = identify_at(
                &nominal,
                &actual,
                &selected_sets[ci],
                &o.noise,
                noise_seed,
                &o.identify,
            )
            .ok()
            .map(|(u, ok)| (length_error_norm(&kinds, &u, &ua), ok));
            progress.advance(1);
            (ci, rnd, sel)
        })
        .collect();
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let convergence: Vec<CountPoint> = o
        .counts
        .iter()
        .enumerate()
        .map(|(ci, &c)| {
            let mine: Vec<_> = outcomes.iter().filter(|x| x.0 == ci).collect();
            let ok = |x: &Option<(f64, bool)>| x.and_then(|(e, ok)| ok.then_some(e));
            let random: Vec<Option<f64>> = mine.iter().map(|x| ok(&x.1)).collect();
            let sels: Vec<f64> = mine.iter().filter_map(|x| ok(&x.2)).collect();
            let rs: Vec<f64> = random.iter().flatten().copied().collect();
            CountPoint {
                count: c,
                not_converged: mine
                    .iter()
                    .map(|x| ok(&x.1).is_none() as usize + ok(&x.2).is_none() as usize)
                    .sum(),
                random_mean: mean(&rs),
                selected_mean: mean(&sels),
                random,
            }
        })
        .collect();
    let gain = match o.source {
        PoseSource::Listed(_) => None,
        _ => {
            // The study's count: selected set against random sets, same noise seed.
            let sel_poses = select_at(o.poses, criterion)?;
            let s = identify_at(&nominal, &actual, &sel_poses, &o.noise, o.seed, &o.identify)?;
            let draws = o.seeds_per_count.max(5);
            let rnd: Vec<Option<f64>> = (0..draws as u64)
                .into_par_iter()
                .map(|d| {
                    identify_at(
                        &nominal,
                        &actual,
                        &random_at(o.poses, 100 + d),
                        &o.noise,
                        o.seed,
                        &o.identify,
                    )
                    .ok()
                    .and_then(|(u, ok)| ok.then(|| length_error_norm(&kinds, &u, &ua)))
                })
                .collect();
            let mut v: Vec<f64> = rnd.iter().flatten().copied().collect();
            v.sort_by(f64::total_cmp);
            if v.is_empty() || !s.1 {
                None
            } else {
                let med = if v.len() % 2 == 1 {
                    v[v.len() / 2]
                } else {
                    0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
                };
                let se = length_error_norm(&kinds, &s.0, &ua);
                Some(Gain {
                    count: o.poses,
                    selected: se,
                    random_median: med,
                    random_failed: draws - v.len(),
                    ratio: if se > 0.0 { med / se } else { f64::INFINITY },
                })
            }
        }
    };
    Ok(StudyResult {
        units: problem.platform.units().as_str().into(),
        names: nominal.parameter_names(),
        nominal: u0.iter().copied().collect(),
        actual: ua.iter().copied().collect(),
        identified: ui.iter().copied().collect(),
        poses: poses.iter().map(pose_row).collect(),
        status: id.status.clone(),
        iterations: id.iterations,
        residual_rms_before: id.residual_rms_before,
        residual_rms_after: id.residual_rms_after,
        rank: id.rank,
        before,
        after,
        initial_parameter_error_norm: length_error_norm(&kinds, &u0, &ua),
        parameter_error_norm: length_error_norm(&kinds, &ui, &ua),
        targets: per,
        references,
        convergence,
        gain,
    })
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
                format!("must be finite and in [{lo}, {hi}], got {x}"),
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
    options.candidates = count("poses.candidates", &p.candidates, 400, MAX_CANDIDATES)?;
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
        MAX_TARGETS,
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
    // Cross-field checks, reported against the file.
    options.validate().map_err(|e| {
        let msg = e.to_string();
        let field = msg.split_whitespace().next().unwrap_or("poses");
        let field = field.trim_end_matches(':').to_string();
        let known = field.contains('.') && !field.contains(' ');
        FileError::Invalid {
            file: path.to_path_buf(),
            field: if known { field } else { "identify".into() },
            line: None,
            message: msg,
        }
    })?;
    let plate_frame_turn = match &raw.plate_frame_turn_deg {
        Some(v) => real("plate_frame_turn_deg", v, -180.0, 180.0)?.to_radians(),
        None => 0.0,
    };
    if let Some(n) = &raw.notes {
        if n.get_ref().len() > MAX_NOTES {
            return Err(inv("notes", n.span(), format!("at most {MAX_NOTES} bytes")));
        }
    }
    Ok(StudyProblem {
        notes: raw.notes.map(|n| n.into_inner()),
        plate_frame_turn,
        platform,
        actual,
        actual_half_width,
        references,
        options,
    })
}

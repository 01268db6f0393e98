//! The Monte Carlo study of section 4.2: seeded draws of the actual
//! parameters within the tolerances, the reached pose at every commanded
//! pose, and the statistics of the pose deviation, with every failed
//! forward kinematics counted.

use super::statistics::{Accumulator, PoseStats};
use super::{ErrorSource, ToleranceError, Tolerances};
use crate::model::{FkOptions, KinematicModel, ModelError};
use crate::pose::{Pose, PoseDeviation, PoseRecord};
use crate::poses::{PoseSet, PoseSetKind};
use crate::progress::Progress;
use crate::sampling::{draw_rng, uniform_deviations};
use nalgebra::{DVector, Vector6};
use rayon::prelude::*;
use serde::Serialize;

/// Most draws of one run, from the problem file or the command line.
pub const MAX_DRAWS: usize = 10_000_000;
/// Most forward kinematics solves of one run (draws × poses × sources),
/// checked before any work: about an hour of the accurate model on two
/// cores.
pub const MAX_EVALUATIONS: u64 = 100_000_000;

/// Settings of [`monte_carlo`] (not those of the workspace volume's Monte
/// Carlo check, `workspace::montecarlo`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccuracyOptions {
    /// Number of draws (1 ..= [`MAX_DRAWS`]).
    pub draws: usize,
    /// RNG seed of [`draw_rng`].
    pub rng_seed: u64,
    /// Forward kinematics settings.
    pub fk: FkOptions,
}

impl Default for AccuracyOptions {
    fn default() -> Self {
        AccuracyOptions {
            draws: 100,
            rng_seed: 0,
            fk: FkOptions::default(),
        }
    }
}

impl AccuracyOptions {
    /// `draws` within 1 ..= [`MAX_DRAWS`].
    pub fn validate(&self) -> Result<(), ToleranceError> {
        if !(1..=MAX_DRAWS).contains(&self.draws) {
            return Err(ToleranceError::Options(format!(
                "draws must be in 1..={MAX_DRAWS} (got {})",
                self.draws
            )));
        }
        Ok(())
    }
}

/// Results of one pose set for one error source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetResult {
    /// Name of the pose set.
    pub name: String,
    /// Its kind.
    pub kind: PoseSetKind,
    /// Commanded poses.
    pub poses: Vec<PoseRecord>,
    /// Statistics over the draws at each pose.
    pub stats: Vec<PoseStats>,
    /// Deviations of draw 0 at each pose (one realisation, as in the
    /// dissertation's figures); `None` where the forward kinematics failed.
    pub example: Vec<Option<PoseDeviation>>,
}

/// Results of one error source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceResult {
    /// The source.
    pub source: ErrorSource,
    /// One entry per pose set.
    pub sets: Vec<SetResult>,
    /// Largest `|component|` of `[dx, dy, dz, dl, dR, dP, dY]` over every
    /// converged pose and draw; `None` if none converged.
    pub max_abs: Option<[f64; 7]>,
    /// Forward kinematics solves (draws × poses).
    pub evaluations: usize,
    /// Solves that failed (or whose drawn model could not be built).
    pub failures: usize,
    /// Draws with at least one failed pose.
    pub failed_draws: usize,
    /// Poses at which no draw converged (their statistics are empty).
    pub empty_poses: usize,
    /// The first failure in draw order (with its residual where the solver
    /// gave one), so a count of failures comes with a reason.
    pub first_failure: Option<FirstFailure>,
}

/// One failed solve: where and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstFailure {
    /// Draw index.
    pub draw: usize,
    /// Pose set.
    pub set: String,
    /// Pose index in the set.
    pub pose: usize,
    /// The solver's message (e.g. "did not converge after 50 iterations
    /// (residual …)").
    pub reason: String,
}

impl SourceResult {
    /// Whether at least one solve converged.
    pub fn any_converged(&self) -> bool {
        self.failures < self.evaluations
    }
}

/// Monte Carlo results (of the accuracy analysis; not the workspace
/// volume's `workspace::montecarlo`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyResult {
    /// Draws.
    pub draws: usize,
    /// RNG seed.
    pub rng_seed: u64,
    /// Tolerances used (platform unit, radians).
    pub tolerances: Tolerances,
    /// One entry per requested source.
    pub sources: Vec<SourceResult>,
}

impl AccuracyResult {
    /// The result of `source`, if it was run.
    pub fn source(&self, source: ErrorSource) -> Option<&SourceResult> {
        self.sources.iter().find(|s| s.source == source)
    }

    /// Whether some source had no converged solve at all.
    pub fn some_source_empty(&self) -> bool {
        self.sources.iter().any(|s| !s.any_converged())
    }
}

/// The reached pose for a commanded pose: readings by the nominal inverse
/// kinematics, pose by the forward kinematics of `actual` started at the
/// commanded pose.
pub fn reached_pose<N: KinematicModel + ?Sized, A: KinematicModel + ?Sized>(
    nominal: &N,
    actual: &A,
    commanded: &Pose,
    fk: &FkOptions,
) -> Result<Pose, ModelError> {
    let readings = nominal.readings(commanded)?;
    Ok(actual.forward(&readings, Some(commanded), fk)?.pose)
}

/// Deviations `(δp, δr)` of one draw at every pose of every set: the model
/// with parameters `nominal + delta`, started at each commanded pose; for
/// a failed solve, why it failed.
fn draw_deviations_at<M: KinematicModel>(
    nominal: &M,
    nominal_parameters: &DVector<f64>,
    readings: &[Vec<Vector6<f64>>],
    sets: &[PoseSet],
    delta: &DVector<f64>,
    fk: &FkOptions,
) -> Vec<Vec<Result<Vector6<f64>, String>>> {
    let actual = match nominal.with_parameters(&(nominal_parameters + delta)) {
        Ok(m) => m,
        Err(e) => {
            let why = format!("the drawn model is invalid: {e}");
            return sets
                .iter()
                .map(|s| vec![Err(why.clone()); s.poses.len()])
                .collect();
        }
    };
    sets.iter()
        .zip(readings)
        .map(|(set, rs)| {
            set.poses
                .iter()
                .zip(rs)
                .map(|(x, r)| {
                    let s = actual.forward(r, Some(x), fk).map_err(|e| e.to_string())?;
                    let e = x.deviation_to(&s.pose);
                    if s.residual.is_finite() && e.iter().all(|v| v.is_finite()) {
                        Ok(e)
                    } else {
                        Err("forward kinematics returned a non-finite pose".to_string())
                    }
                })
                .collect()
        })
        .collect()
}

/// Per-source partial results of the rayon fold.
/// Contiguous blocks of draws accumulated in parallel (enough for load
/// balance on many cores, few enough that their accumulators stay small).
const MERGE_BLOCKS: usize = 64;

#[derive(Clone)]
struct SourceAcc {
    sets: Vec<Vec<Accumulator>>,
    failed_draws: usize,
    /// The failure of the lowest draw index (deterministic whatever the
    /// threads): draw, set, pose, reason.
    first_failure: Option<FirstFailure>,
}

/// The Monte Carlo study: `options.draws` draws of the actual parameters
/// uniform within `tolerances` around the parameters of `nominal` (the
/// model at its nominal parameters, e.g. `AccurateModel::new`); for each
/// draw and each source the pose deviation at every commanded pose. Draw
/// `k` uses [`draw_rng`]`(rng_seed, k)` and one vector of deviations, of
/// which each source keeps its own parameters (so "all" is the sum of the
/// individual sources of the same draw). Parallel over draws (the
/// statistics merged by [`Accumulator::merge`]); `progress` advances once a
/// draw. A failed solve is counted, never averaged in; statistics of a
/// pose where every draw failed are `None`.
pub fn monte_carlo<M: KinematicModel>(
    nominal: &M,
    tolerances: &Tolerances,
    sets: &[PoseSet],
    sources: &[ErrorSource],
    options: &AccuracyOptions,
    progress: &dyn Progress,
) -> Result<AccuracyResult, ToleranceError> {
    options.validate()?;
    let sizes: Vec<usize> = sets.iter().map(|s| s.poses.len()).collect();
    let poses: usize = sizes.iter().sum();
    let evaluations = (options.draws as u64)
        .saturating_mul(poses as u64)
        .saturating_mul(sources.len() as u64);
    if evaluations > MAX_EVALUATIONS {
        return Err(ToleranceError::Options(format!(
            "{} draws × {poses} poses × {} sources = {evaluations} forward kinematics solves, more than the cap of {MAX_EVALUATIONS}; ask for fewer draws or poses",
            options.draws,
            sources.len()
        )));
    }
    let readings: Vec<Vec<Vector6<f64>>> = sets
        .iter()
        .map(|s| {
            s.poses
                .iter()
                .map(|x| nominal.readings(x))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let names = nominal.parameter_names();
    let u0 = nominal.parameters();
    let all = tolerances.half_widths_for(&names, ErrorSource::All);
    let masks: Vec<DVector<f64>> = sources.iter().map(|s| s.mask(&names)).collect();
    let fresh = || -> Vec<SourceAcc> {
        sources
            .iter()
            .map(|_| SourceAcc {
                sets: sizes.iter().map(|&n| vec![Accumulator::new(); n]).collect(),
                failed_draws: 0,
                first_failure: None,
            })
            .collect()
    };
    progress.set_total(options.draws as u64);
    let step = |mut acc: Vec<SourceAcc>, k: usize| {
        let delta = uniform_deviations(&all, &mut draw_rng(options.rng_seed, k as u64));
        for (si, mask) in masks.iter().enumerate() {
            let errors = draw_deviations_at(
                nominal,
                &u0,
                &readings,
                sets,
                &delta.component_mul(mask),
                &options.fk,
            );
            let mut failed = false;
            let a_src = &mut acc[si];
            for (i, (a_set, e_set)) in a_src.sets.iter_mut().zip(&errors).enumerate() {
                for (j, (a, e)) in a_set.iter_mut().zip(e_set).enumerate() {
                    match e {
                        Ok(e) => a.add(e),
                        Err(why) => {
                            a.add_failure();
                            if !failed && a_src.first_failure.as_ref().is_none_or(|f| k < f.draw) {
                                a_src.first_failure = Some(FirstFailure {
                                    draw: k,
                                    set: sets[i].name.clone(),
                                    pose: j,
                                    reason: why.clone(),
                                });
                            }
                            failed = true;
                        }
                    }
                }
            }
            a_src.failed_draws += failed as usize;
        }
        progress.advance(1);
        acc
    };
    let merge = |mut a: Vec<SourceAcc>, b: Vec<SourceAcc>| {
        for (x, y) in a.iter_mut().zip(&b) {
            x.failed_draws += y.failed_draws;
            if let Some(f) = &y.first_failure {
                if x.first_failure.as_ref().is_none_or(|g| f.draw < g.draw) {
                    x.first_failure = Some(f.clone());
                }
            }
            for (xs, ys) in x.sets.iter_mut().zip(&y.sets) {
                for (p, q) in xs.iter_mut().zip(ys) {
                    p.merge(q);
                }
            }
        }
        a
    };
    // Draws in a fixed number of contiguous blocks, each accumulated in
    // draw order and the blocks merged in block order: the statistics are
    // the same bits whatever the threads (a rayon fold/reduce would merge in
    // an order that depends on scheduling).
    let blocks = options.draws.clamp(1, MERGE_BLOCKS);
    let acc = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let (lo, hi) = (b * options.draws / blocks, (b + 1) * options.draws / blocks);
            (lo..hi).fold(fresh(), step)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .reduce(merge)
        .unwrap_or_else(fresh);
    let first = uniform_deviations(&all, &mut draw_rng(options.rng_seed, 0));
    let mut out = Vec::with_capacity(sources.len());
    for (si, source) in sources.iter().enumerate() {
        let example = draw_deviations_at(
            nominal,
            &u0,
            &readings,
            sets,
            &first.component_mul(&masks[si]),
            &options.fk,
        );
        let mut max_abs: Option<[f64; 7]> = None;
        let mut failures = 0;
        let mut empty_poses = 0;
        let set_results = sets
            .iter()
            .zip(&acc[si].sets)
            .zip(example)
            .map(|((set, accs), ex)| {
                let stats: Vec<PoseStats> = accs.iter().map(Accumulator::stats).collect();
                for s in &stats {
                    failures += s.failures;
                    match &s.errors {
                        None => empty_poses += 1,
                        Some(e) => {
                            let m = max_abs.get_or_insert([0.0; 7]);
                            for (m, x) in m.iter_mut().zip(&e.max_abs) {
                                *m = m.max(*x);
                            }
                        }
                    }
                }
                SetResult {
                    name: set.name.clone(),
                    kind: set.kind,
                    poses: set.poses.iter().map(PoseRecord::from).collect(),
                    stats,
                    example: ex
                        .iter()
                        .map(|e| e.as_ref().ok().map(PoseDeviation::from_vector))
                        .collect(),
                }
            })
            .collect();
        out.push(SourceResult {
            source: *source,
            sets: set_results,
            max_abs,
            evaluations: options.draws * poses,
            failures,
            failed_draws: acc[si].failed_draws,
            empty_poses,
            first_failure: acc[si].first_failure.clone(),
        });
    }
    Ok(AccuracyResult {
        draws: options.draws,
        rng_seed: options.rng_seed,
        tolerances: *tolerances,
        sources: out,
    })
}

/// Seconds per general (accurate-model) forward kinematics solve on two
/// cores: `accuracy problems/tolerances.toml`, 637,000 solves in 4.3 s wall
/// (BENCHMARKS.md, "Accurate model").
pub const SECONDS_PER_ACCURATE_FK: f64 = 6.8e-6;

/// Work of the accuracy Monte Carlo ([`monte_carlo`]): draws × poses ×
/// sources general forward kinematics solves (exact).
pub fn accuracy_work(draws: usize, poses: usize, sources: usize) -> crate::estimate::Estimate {
    let n = (draws as u64)
        .saturating_mul(poses as u64)
        .saturating_mul(sources as u64);
    crate::estimate::Estimate::new(
        "accuracy",
        "forward kinematics solves",
        n,
        n,
        format!("({draws} draws × {poses} poses × {sources} error sources)"),
        SECONDS_PER_ACCURATE_FK,
    )
}

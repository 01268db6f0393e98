//! Candidate poses (seeded, feasible with a margin, within a tilt) and their
//! scaled identification-Jacobian blocks; see the module doc of `select`.

#[allow(unused_imports)]
use super::*;

/// Orientation and margin limits of the candidate poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CandidateOptions {
    /// Number of candidates N.
    pub count: usize,
    /// Smallest relative margin on every constraint ([`check`]'s `relative`).
    pub margin: f64,
    /// Largest |roll|, |pitch|, |yaw| (radians); drawn uniformly within.
    pub max_angle: f64,
    /// Seed of the draws.
    pub seed: u64,
    /// Largest number of poses drawn before giving up.
    pub max_attempts: usize,
}

impl Default for CandidateOptions {
    fn default() -> Self {
        CandidateOptions {
            count: 2000,
            margin: 0.05,
            max_angle: 10f64.to_radians(),
            seed: 1,
            max_attempts: 2_000_000,
        }
    }
}

impl CandidateOptions {
    /// Check ranges.
    pub fn validate(&self) -> Result<(), SelectError> {
        let bad = |s: String| Err(SelectError::BadOption(s));
        if self.count == 0 || self.count > MAX_SELECTION_CANDIDATES {
            return bad(format!(
                "`candidates` must be in 1..={MAX_SELECTION_CANDIDATES} (got {})",
                self.count
            ));
        }
        if !(self.margin.is_finite() && (0.0..1.0).contains(&self.margin)) {
            return bad(format!(
                "`margin` is a relative margin in [0, 1) (got {})",
                self.margin
            ));
        }
        if !(self.max_angle.is_finite() && (0.0..=(60f64).to_radians()).contains(&self.max_angle)) {
            return bad(format!(
                "`max_angle` must be in [0, 60] degrees (got {})",
                self.max_angle.to_degrees()
            ));
        }
        if self.max_attempts == 0 || self.max_attempts > 100_000_000 {
            return bad("max_attempts must be in 1..=100000000".into());
        }
        Ok(())
    }
}

/// One candidate pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The pose.
    pub pose: Pose,
    /// Its smallest relative margin over all constraints.
    pub margin: f64,
}

/// Sampled candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSet {
    /// The candidates, in draw order.
    pub candidates: Vec<Candidate>,
    /// How many poses were drawn.
    pub attempts: usize,
}

/// Draw `k`: orientation uniform in the box `±max_angle`, position uniform
/// in the bounding box of that orientation's workspace
/// ([`LegFrame::bounding_box`]); `None` when the box is empty.
pub(super) fn draw(platform: &Platform, opts: &CandidateOptions, k: u64) -> Option<Pose> {
    let mut rng = draw_rng(opts.seed, k);
    let a = opts.max_angle;
    let mut ang = || {
        if a > 0.0 {
            rng.random_range(-a..=a)
        } else {
            0.0
        }
    };
    let (roll, pitch, yaw) = (ang(), ang(), ang());
    let pose0 = Pose::from_rpy(0.0, 0.0, 0.0, roll, pitch, yaw);
    let (lo, hi) = LegFrame::new(platform, &pose0.rotation).bounding_box()?;
    let mut rng = draw_rng(opts.seed ^ 0x5e1e_c7ed, k);
    let p = nalgebra::Vector3::from_fn(|i, _| rng.random_range(lo[i]..hi[i]));
    Some(Pose::new(p, pose0.rotation))
}

/// Sample `opts.count` candidate poses inside the workspace, each with a
/// relative margin ≥ `opts.margin` on every constraint. Deterministic for a
/// seed (draws are numbered; blocks are drawn in parallel and kept in draw
/// order). Fails with [`SelectError::TooFewCandidates`] after
/// `opts.max_attempts` draws.
pub fn sample_candidates(
    platform: &Platform,
    opts: &CandidateOptions,
    progress: &dyn Progress,
) -> Result<CandidateSet, SelectError> {
    opts.validate()?;
    progress.set_total(opts.count as u64);
    let mut out = Vec::with_capacity(opts.count);
    let mut attempts = 0usize;
    let mut best = f64::NEG_INFINITY;
    const BLOCK: usize = 4096;
    while out.len() < opts.count && attempts < opts.max_attempts {
        let n = BLOCK.min(opts.max_attempts - attempts);
        let block: Vec<(Option<Candidate>, f64)> = (attempts..attempts + n)
            .into_par_iter()
            .map(|k| match draw(platform, opts, k as u64) {
                None => (None, f64::NEG_INFINITY),
                Some(pose) => {
                    let m = check(platform, &pose).binding.relative;
                    if m >= opts.margin {
                        (Some(Candidate { pose, margin: m }), m)
                    } else {
                        (None, m)
                    }
                }
            })
            .collect();
        for (k, (c, m)) in block.into_iter().enumerate() {
            best = best.max(m);
            if let Some(c) = c {
                if out.len() < opts.count {
                    out.push(c);
                    progress.advance(1);
                    if out.len() == opts.count {
                        attempts += k + 1;
                        return Ok(CandidateSet {
                            candidates: out,
                            attempts,
                        });
                    }
                }
            }
        }
        attempts += n;
    }
    if out.len() < opts.count {
        return Err(SelectError::TooFewCandidates {
            found: out.len(),
            wanted: opts.count,
            attempts,
            margin: opts.margin,
            best: if best.is_finite() { best } else { -1.0 },
        });
    }
    Ok(CandidateSet {
        candidates: out,
        attempts,
    })
}

/// The pose-error Jacobian `∂δx/∂u` of one pose (6×m, every parameter,
/// unscaled; module docs): [`crate::model::sensitivity::pose_error_jacobian`],
/// rows `(δp, δr)`. (Not [`crate::calibration::identification_jacobian`],
/// the scaled Jacobian of a whole data set's identification residual.)
pub fn pose_parameter_jacobian<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
) -> Result<DMatrix<f64>, ModelError> {
    crate::model::sensitivity::pose_error_jacobian(model, pose, None, None)
}

/// Indices of the parameters named by `set` (the model's selection syntax:
/// comma-separated names or globs, a leading `-` removes;
/// [`KinematicModel::select_parameters`]); `None` means all.
pub fn free_parameters<M: KinematicModel + ?Sized>(
    model: &M,
    set: Option<&str>,
) -> Result<Vec<usize>, SelectError> {
    match set {
        None => Ok((0..model.parameter_count()).collect()),
        Some(set) => model
            .select_parameters(set)
            .map_err(|e| SelectError::BadOption(format!("`free`: {e}"))),
    }
}

/// The scaled identification blocks `H_i` (6×m, free columns only) of the
/// candidates (module docs for the scaling), in parallel.
pub fn scaled_blocks<M: KinematicModel + ?Sized>(
    model: &M,
    poses: &[Pose],
    free: &[usize],
    length_scale: f64,
) -> Result<Vec<DMatrix<f64>>, SelectError> {
    if !(length_scale.is_finite() && length_scale > 0.0) {
        return Err(SelectError::BadOption(format!(
            "length scale must be positive (got {length_scale})"
        )));
    }
    let kinds = model.parameter_kinds();
    let angle: Vec<bool> = free
        .iter()
        .map(|&k| kinds[k] == crate::model::ParameterKind::Angle)
        .collect();
    poses
        .par_iter()
        .map(|p| {
            let j = pose_parameter_jacobian(model, p)?;
            let mut h = DMatrix::zeros(6, free.len());
            for (c, &k) in free.iter().enumerate() {
                let s = if angle[c] { 1.0 } else { length_scale };
                for r in 0..6 {
                    let row = if r < 3 { 1.0 / length_scale } else { 1.0 };
                    h[(r, c)] = j[(r, k)] * s * row;
                }
            }
            Ok(h)
        })
        .collect()
}

/// Seconds per candidate pose of a selection (drawn, checked, its
/// identification Jacobian, its share of the greedy start and exchange):
/// 2,000 candidates in 1.02 s (BENCHMARKS.md, "Pose selection").
pub const SECONDS_PER_CANDIDATE: f64 = 5.1e-4;

/// Seconds per candidate-pose pair of a selection's exchange (each sweep
/// tries every candidate against every selected pose): the benchmarked
/// selection, 30 poses of 2,000 candidates in 1.02 s (BENCHMARKS.md, "Pose
/// selection"), is 60,000 pairs.
pub const SECONDS_PER_SELECTION_PAIR: f64 = 1.7e-5;

impl CandidateOptions {
    /// Work of a pose selection: `count` candidate poses drawn (of at most
    /// `max_attempts` draws), each with its identification Jacobian.
    pub fn work(&self) -> crate::estimate::Estimate {
        crate::estimate::Estimate::new(
            "select-poses",
            "candidates",
            self.count as u64,
            self.count as u64,
            format!(
                "(at most {} draws)",
                crate::estimate::thousands(self.max_attempts as u64)
            ),
            SECONDS_PER_CANDIDATE,
        )
    }

    /// Work of a pose selection of `count` poses from these candidates,
    /// counted by its every factor: candidate × selected-pose pairs (the
    /// exchange tries every candidate against every selected pose, so the
    /// work grows with K as well as with N).
    pub fn work_with_count(&self, count: usize) -> crate::estimate::Estimate {
        let n = (self.count as u64).saturating_mul(count.max(1) as u64);
        crate::estimate::Estimate::new(
            "select-poses",
            "candidate-pose pairs",
            n,
            n,
            format!(
                "({} candidates × {count} poses, at most {} draws)",
                crate::estimate::thousands(self.count as u64),
                crate::estimate::thousands(self.max_attempts as u64)
            ),
            SECONDS_PER_SELECTION_PAIR,
        )
    }
}

//! Accuracy under manufacturing tolerances (section 4.2).
//!
//! The seed's procedure, for each error source and for all sources together:
//!
//! 1. draw actual parameters uniformly within the tolerances around the
//!    nominal ones (seeded: [`draw_rng`]);
//! 2. for commanded poses `x_n` along trajectories and over a grid of the
//!    workspace, compute the readings by the nominal inverse kinematics;
//! 3. solve the general forward kinematics of the accurate model with the
//!    actual parameters for the reached pose `x_a` (started at `x_n`, so it
//!    follows the commanded assembly mode);
//! 4. report the pose error ([`PoseError`], eqs. 5.5–5.7, from `x_n` to `x_a`).
//!
//! [`monte_carlo`] repeats this over many draws (rayon over draws, progress
//! through [`Progress`]); [`first_order`] propagates the tolerance
//! covariance through the identification-type Jacobian
//! `∂δx/∂u = −T·J_m⁻¹·∂r/∂u` instead, `J_m` the manipulator Jacobian and
//! `T` the change from a base-frame twist to the plate-frame error of
//! eqs. (5.5)–(5.7). The two agree to sampling error for small tolerances
//! (`tests/accuracy.rs`).
//!
//! A tolerance problem file (`problems/tolerances.toml`):
//!
//! ```toml
//! platform = "fau.toml"   # relative to this file
//! seed = 20261213
//! draws = 200
//! units = "in"            # unit of the tolerances (default: the platform's)
//!
//! [tolerances]            # half-widths of the uniform distributions
//! joint_length = 0.004    # |Δa|, |Δd| of T1..T6 (U- and ball joints, installation)
//! joint_angle = 0.1       # degrees: |Δα| of T1..T6 and |Δθ3|
//! plate = 0.012           # |Δpx|, |Δpy|, |Δpz| of the plate joints
//! base_a = 0.24           # |Δa0| of T0
//! base_d = 0.12           # |Δd0|
//! base_alpha = 1.0        # degrees, |Δα0|
//! base_theta = 0.0        # degrees, |Δθ0| (not in the seed's list)
//! offset = 0.024          # |δd3|
//!
//! [[trajectory]]          # straight line, `points` poses from `from` to `to`
//! name = "X"
//! from = [-1.0, 0.0, 6.0, 0.0, 0.0, 0.0]   # x, y, z (platform unit), roll, pitch, yaw (degrees)
//! to = [1.0, 0.0, 6.0, 0.0, 0.0, 0.0]
//! points = 21
//!
//! [grid]                  # x, y, z: [min, max, count]; orientation fixed
//! x = [-2.0, 2.0, 21]
//! y = [-2.0, 2.0, 21]
//! z = [6.0, 6.0, 1]
//! rpy = [0.0, 0.0, 0.0]
//! ```
//!
//! Commanded poses where the platform's constraints do not hold are left
//! out (and counted).

use crate::constraints::is_feasible;
use crate::input::{line_of, FileError};
use crate::model::accurate::{AccurateModel, LEG_PARAMETERS, PARAMETERS};
use crate::model::{FkOptions, KinematicModel, ModelError};
use crate::platform::Platform;
use crate::pose::{Pose, PoseRecord};
use crate::progress::Progress;
use crate::units::Unit;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::Spanned;

/// Errors of the accuracy analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ToleranceError {
    /// The problem file, or the platform file it names, cannot be used.
    #[error(transparent)]
    File(#[from] FileError),
    /// A kinematic computation failed (e.g. a commanded pose at a singularity).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Half-widths of the uniform tolerance distributions, in the platform's
/// length unit and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// `|Δa|`, `|Δd|` of the joint transforms `T1`…`T6`.
    pub joint_length: f64,
    /// `|Δα|` of `T1`…`T6` and `|Δθ3|`.
    pub joint_angle: f64,
    /// `|Δp_x|`, `|Δp_y|`, `|Δp_z|` of the plate joints.
    pub plate: f64,
    /// `|Δa0|`.
    pub base_a: f64,
    /// `|Δd0|`.
    pub base_d: f64,
    /// `|Δα0|`.
    pub base_alpha: f64,
    /// `|Δθ0|`.
    pub base_theta: f64,
    /// `|δd3|`, the leg offsets.
    pub offset: f64,
}

impl Tolerances {
    /// The seed's tolerances of section 4.2 (inches and degrees) expressed in
    /// `unit`; `base_theta` is 0 as in the seed's list.
    pub fn seed(unit: Unit) -> Self {
        let f = Unit::In.factor_to(unit);
        Tolerances {
            joint_length: 0.004 * f,
            joint_angle: 0.1f64.to_radians(),
            plate: 0.012 * f,
            base_a: 0.24 * f,
            base_d: 0.12 * f,
            base_alpha: 1f64.to_radians(),
            base_theta: 0.0,
            offset: 0.024 * f,
        }
    }

    /// Every tolerance times `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Tolerances {
            joint_length: self.joint_length * k,
            joint_angle: self.joint_angle * k,
            plate: self.plate * k,
            base_a: self.base_a * k,
            base_d: self.base_d * k,
            base_alpha: self.base_alpha * k,
            base_theta: self.base_theta * k,
            offset: self.offset * k,
        }
    }

    /// Half-widths of the 132 parameters (model order) for `source`; zero
    /// for parameters outside it.
    pub fn half_widths(&self, source: ErrorSource) -> DVector<f64> {
        DVector::from_fn(PARAMETERS, |i, _| {
            let k = i % LEG_PARAMETERS;
            if !source.includes(k) {
                return 0.0;
            }
            match k {
                0 => self.base_a,
                1 => self.base_d,
                2 => self.base_alpha,
                3 => self.base_theta,
                18..=20 => self.plate,
                21 => self.offset,
                _ if crate::model::accurate::LEG_PARAMETER_IS_ANGLE[k] => self.joint_angle,
                _ => self.joint_length,
            }
        })
    }
}

/// The error sources of section 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorSource {
    /// D-H parameters of the U- and ball joints and their installation (`T1`…`T6`).
    Joints,
    /// Plate joint positions `p`.
    Plate,
    /// Base joint D-H parameters (`T0`).
    Base,
    /// Leg offsets `δd3`.
    Offsets,
    /// All of the above together.
    All,
}

impl ErrorSource {
    /// The five sources, individual ones first.
    pub const EVERY: [ErrorSource; 5] = [
        ErrorSource::Joints,
        ErrorSource::Plate,
        ErrorSource::Base,
        ErrorSource::Offsets,
        ErrorSource::All,
    ];

    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            ErrorSource::Joints => "joints",
            ErrorSource::Plate => "plate",
            ErrorSource::Base => "base",
            ErrorSource::Offsets => "offsets",
            ErrorSource::All => "all",
        }
    }

    /// Whether leg parameter `k` (0..22) belongs to this source.
    pub fn includes(self, k: usize) -> bool {
        match self {
            ErrorSource::Base => k <= 3,
            ErrorSource::Joints => (4..=17).contains(&k),
            ErrorSource::Plate => (18..=20).contains(&k),
            ErrorSource::Offsets => k == 21,
            ErrorSource::All => k < LEG_PARAMETERS,
        }
    }
}

/// Pose error from a commanded pose `x_n` to the reached pose `x_a`: the
/// first-order error of eqs. (5.5)–(5.7), `(δr, δp) ` in the plate frame of
/// `x_n`, named as in the seed's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseError {
    /// `δp_x` (length unit).
    pub dx: f64,
    /// `δp_y`.
    pub dy: f64,
    /// `δp_z`.
    pub dz: f64,
    /// `dl = |δp|`.
    pub dl: f64,
    /// `dR`: rotation error about Z (radians), `δr_z`.
    pub d_roll: f64,
    /// `dP`: about Y, `δr_y`.
    pub d_pitch: f64,
    /// `dY`: about X, `δr_x`.
    pub d_yaw: f64,
}

impl PoseError {
    /// Names of the components in the order of [`PoseError::to_array`].
    pub const NAMES: [&'static str; 7] = ["dx", "dy", "dz", "dl", "dR", "dP", "dY"];

    /// From `(δr, δp)` as returned by [`Pose::error_to`].
    pub fn from_vector(e: &Vector6<f64>) -> Self {
        PoseError {
            dx: e[3],
            dy: e[4],
            dz: e[5],
            dl: (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt(),
            d_roll: e[2],
            d_pitch: e[1],
            d_yaw: e[0],
        }
    }

    /// `[dx, dy, dz, dl, dR, dP, dY]`.
    pub fn to_array(&self) -> [f64; 7] {
        [
            self.dx,
            self.dy,
            self.dz,
            self.dl,
            self.d_roll,
            self.d_pitch,
            self.d_yaw,
        ]
    }

    /// Largest of `|dR|, |dP|, |dY|` (radians).
    pub fn max_angle(&self) -> f64 {
        self.d_roll
            .abs()
            .max(self.d_pitch.abs())
            .max(self.d_yaw.abs())
    }
}

/// The random number generator of draw `draw`: ChaCha8 seeded with `seed`,
/// stream `draw`, so that every draw is reproducible whatever the order or
/// the number of threads.
pub fn draw_rng(seed: u64, draw: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(draw);
    rng
}

/// Deviations uniform in `[−h_i, h_i]` (zero where `h_i = 0`).
pub fn draw_deviations(half_widths: &DVector<f64>, rng: &mut impl Rng) -> DVector<f64> {
    half_widths.map(|h| {
        if h > 0.0 {
            rng.random_range(-h..h)
        } else {
            0.0
        }
    })
}

/// The reached pose for a commanded pose: readings by the nominal inverse
/// kinematics, pose by the general forward kinematics of `actual` started
/// at the commanded pose.
pub fn reached_pose(
    nominal: &AccurateModel,
    actual: &AccurateModel,
    commanded: &Pose,
    fk: &FkOptions,
) -> Result<Pose, ModelError> {
    let readings = nominal.readings(commanded)?;
    Ok(actual.forward(&readings, Some(commanded), fk)?.pose)
}

/// A named list of commanded poses (a trajectory or the grid).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// Name (`"X"`, `"grid"`, …).
    pub name: String,
    /// The feasible commanded poses.
    pub poses: Vec<Pose>,
    /// How many poses of the definition were left out as infeasible.
    pub infeasible: usize,
}

/// Statistics of the pose error at one commanded pose over the draws.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseStats {
    /// Draws whose forward kinematics converged.
    pub count: usize,
    /// Draws whose forward kinematics failed.
    pub failures: usize,
    /// Mean of `[dx, dy, dz, dl, dR, dP, dY]`.
    pub mean: [f64; 7],
    /// Root mean square of each component.
    pub rms: [f64; 7],
    /// Largest absolute value of each component.
    pub max_abs: [f64; 7],
    /// Sample covariance of `(δr, δp)`.
    pub covariance: [[f64; 6]; 6],
    /// Standard error of each diagonal entry of `covariance`,
    /// `√((m₄ − s⁴)/n)` (the sampling error of a variance).
    pub variance_standard_error: [f64; 6],
}

/// Running sums of one commanded pose (merged across rayon threads).
#[derive(Debug, Clone)]
struct Acc {
    n: usize,
    fail: usize,
    sum7: [f64; 7],
    sq7: [f64; 7],
    max7: [f64; 7],
    sum6: Vector6<f64>,
    outer: Matrix6<f64>,
    fourth: [f64; 6],
}

impl Acc {
    fn new() -> Self {
        Acc {
            n: 0,
            fail: 0,
            sum7: [0.0; 7],
            sq7: [0.0; 7],
            max7: [0.0; 7],
            sum6: Vector6::zeros(),
            outer: Matrix6::zeros(),
            fourth: [0.0; 6],
        }
    }

    fn add(&mut self, e: Option<&Vector6<f64>>) {
        let Some(e) = e else {
            self.fail += 1;
            return;
        };
        self.n += 1;
        let a = PoseError::from_vector(e).to_array();
        for (k, x) in a.iter().enumerate() {
            self.sum7[k] += x;
            self.sq7[k] += x * x;
            self.max7[k] = self.max7[k].max(x.abs());
        }
        self.sum6 += e;
        self.outer += e * e.transpose();
        for k in 0..6 {
            self.fourth[k] += e[k].powi(4);
        }
    }

    fn merge(&mut self, o: &Acc) {
        self.n += o.n;
        self.fail += o.fail;
        for k in 0..7 {
            self.sum7[k] += o.sum7[k];
            self.sq7[k] += o.sq7[k];
            self.max7[k] = self.max7[k].max(o.max7[k]);
        }
        self.sum6 += o.sum6;
        self.outer += o.outer;
        for k in 0..6 {
            self.fourth[k] += o.fourth[k];
        }
    }

    /// The statistics. The covariance is the sample covariance about the
    /// sample mean (divisor n − 1); the standard error of its diagonal uses
    /// the second and fourth moments about zero, the mean of the error to
    /// first order for tolerances symmetric about nominal.
    fn stats(&self) -> PoseStats {
        let n = self.n.max(1) as f64;
        let mean6 = self.sum6 / n;
        let cov = if self.n > 1 {
            (self.outer - mean6 * mean6.transpose() * n) / (n - 1.0)
        } else {
            Matrix6::zeros()
        };
        let var_se = std::array::from_fn(|k| {
            let m2 = self.outer[(k, k)] / n;
            let m4 = self.fourth[k] / n;
            ((m4 - m2 * m2).max(0.0) / n).sqrt()
        });
        PoseStats {
            count: self.n,
            failures: self.fail,
            mean: std::array::from_fn(|k| self.sum7[k] / n),
            rms: std::array::from_fn(|k| (self.sq7[k] / n).sqrt()),
            max_abs: self.max7,
            covariance: std::array::from_fn(|i| std::array::from_fn(|j| cov[(i, j)])),
            variance_standard_error: var_se,
        }
    }
}

/// Monte Carlo settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloOptions {
    /// Number of draws.
    pub draws: usize,
    /// Seed of [`draw_rng`].
    pub seed: u64,
    /// Forward kinematics settings.
    pub fk: FkOptions,
}

impl Default for MonteCarloOptions {
    fn default() -> Self {
        MonteCarloOptions {
            draws: 100,
            seed: 0,
            fk: FkOptions::default(),
        }
    }
}

/// Results of one pose set for one error source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetResult {
    /// Name of the pose set.
    pub name: String,
    /// Commanded poses.
    pub poses: Vec<PoseRecord>,
    /// Statistics over the draws at each pose.
    pub stats: Vec<PoseStats>,
    /// Errors of draw 0 at each pose (one realisation, as in the seed's
    /// figures); `None` where the forward kinematics failed.
    pub example: Vec<Option<PoseError>>,
}

/// Results of one error source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceResult {
    /// The source.
    pub source: ErrorSource,
    /// One entry per pose set.
    pub sets: Vec<SetResult>,
    /// Largest `|component|` over every pose and draw.
    pub max_abs: [f64; 7],
    /// Forward kinematics failures over every pose and draw.
    pub failures: usize,
}

/// Monte Carlo results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloResult {
    /// Draws.
    pub draws: usize,
    /// Seed.
    pub seed: u64,
    /// Tolerances used.
    pub tolerances: Tolerances,
    /// One entry per requested source.
    pub sources: Vec<SourceResult>,
}

impl MonteCarloResult {
    /// The result of `source`, if it was run.
    pub fn source(&self, source: ErrorSource) -> Option<&SourceResult> {
        self.sources.iter().find(|s| s.source == source)
    }
}

/// Errors `(δr, δp)` of one draw at every pose of every set, for `source`.
fn draw_errors(
    nominal: &AccurateModel,
    readings: &[Vec<Vector6<f64>>],
    sets: &[PoseSet],
    delta: &DVector<f64>,
    fk: &FkOptions,
) -> Vec<Vec<Option<Vector6<f64>>>> {
    let actual = match nominal.with_deviations(delta) {
        Ok(m) => m,
        Err(_) => return sets.iter().map(|s| vec![None; s.poses.len()]).collect(),
    };
    sets.iter()
        .zip(readings)
        .map(|(set, rs)| {
            set.poses
                .iter()
                .zip(rs)
                .map(|(x, r)| {
                    actual
                        .forward(r, Some(x), fk)
                        .ok()
                        .map(|s| x.error_to(&s.pose))
                })
                .collect()
        })
        .collect()
}

/// The Monte Carlo study: `options.draws` draws of the actual parameters
/// uniform within `tolerances`; for each draw and each source the pose
/// error at every commanded pose. Draw `k` uses [`draw_rng`]`(seed, k)` and
/// one 132-vector of deviations, of which each source keeps its own
/// parameters (so "all" is the sum of the individual sources of the same
/// draw). Parallel over draws; `progress` advances once a draw.
pub fn monte_carlo(
    nominal: &AccurateModel,
    tolerances: &Tolerances,
    sets: &[PoseSet],
    sources: &[ErrorSource],
    options: &MonteCarloOptions,
    progress: &dyn Progress,
) -> Result<MonteCarloResult, ToleranceError> {
    let nominal = nominal.nominal_model();
    let readings: Vec<Vec<Vector6<f64>>> = sets
        .iter()
        .map(|s| {
            s.poses
                .iter()
                .map(|x| nominal.readings(x))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let all = tolerances.half_widths(ErrorSource::All);
    let masks: Vec<DVector<f64>> = sources
        .iter()
        .map(|s| {
            DVector::from_fn(PARAMETERS, |i, _| {
                if s.includes(i % LEG_PARAMETERS) {
                    1.0
                } else {
                    0.0
                }
            })
        })
        .collect();
    let sizes: Vec<usize> = sets.iter().map(|s| s.poses.len()).collect();
    let fresh = || -> Vec<Vec<Vec<Acc>>> {
        sources
            .iter()
            .map(|_| sizes.iter().map(|&n| vec![Acc::new(); n]).collect())
            .collect()
    };
    progress.set_total(options.draws as u64);
    let acc = (0..options.draws)
        .into_par_iter()
        .fold(fresh, |mut acc, k| {
            let delta = draw_deviations(&all, &mut draw_rng(options.seed, k as u64));
            for (si, mask) in masks.iter().enumerate() {
                let errors = draw_errors(
                    &nominal,
                    &readings,
                    sets,
                    &delta.component_mul(mask),
                    &options.fk,
                );
                for (a_set, e_set) in acc[si].iter_mut().zip(&errors) {
                    for (a, e) in a_set.iter_mut().zip(e_set) {
                        a.add(e.as_ref());
                    }
                }
            }
            progress.advance(1);
            acc
        })
        .reduce(fresh, |mut a, b| {
            for (xs, ys) in a.iter_mut().zip(&b) {
                for (x, y) in xs.iter_mut().zip(ys) {
                    for (p, q) in x.iter_mut().zip(y) {
                        p.merge(q);
                    }
                }
            }
            a
        });
    let first = draw_deviations(&all, &mut draw_rng(options.seed, 0));
    let mut out = Vec::with_capacity(sources.len());
    for (si, source) in sources.iter().enumerate() {
        let example = if options.draws > 0 {
            draw_errors(
                &nominal,
                &readings,
                sets,
                &first.component_mul(&masks[si]),
                &options.fk,
            )
        } else {
            sizes.iter().map(|&n| vec![None; n]).collect()
        };
        let mut max_abs = [0f64; 7];
        let mut failures = 0;
        let set_results = sets
            .iter()
            .zip(&acc[si])
            .zip(example)
            .map(|((set, accs), ex)| {
                let stats: Vec<PoseStats> = accs.iter().map(Acc::stats).collect();
                for s in &stats {
                    failures += s.failures;
                    for (m, x) in max_abs.iter_mut().zip(&s.max_abs) {
                        *m = m.max(*x);
                    }
                }
                SetResult {
                    name: set.name.clone(),
                    poses: set.poses.iter().map(PoseRecord::from).collect(),
                    stats,
                    example: ex
                        .iter()
                        .map(|e| e.as_ref().map(PoseError::from_vector))
                        .collect(),
                }
            })
            .collect();
        out.push(SourceResult {
            source: *source,
            sets: set_results,
            max_abs,
            failures,
        });
    }
    Ok(MonteCarloResult {
        draws: options.draws,
        seed: options.seed,
        tolerances: *tolerances,
        sources: out,
    })
}

/// First-order propagation at one pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstOrder {
    /// Covariance of `(δr, δp)` (plate frame of the commanded pose):
    /// `J Σ_u Jᵀ` with `Σ_u = diag(h_i²/3)` (uniform on `[−h_i, h_i]`).
    pub covariance: [[f64; 6]; 6],
    /// Standard deviations of `[dx, dy, dz, dl, dR, dP, dY]`, where `dl`
    /// stands for `√E[dl²] = √tr Σ_pp`.
    pub std: [f64; 7],
}

/// The identification-type Jacobian `∂(δr, δp)/∂u` (6×132) at `pose` for
/// the model's parameters: readings fixed, `J_m δt + (∂r/∂u) δu = 0` gives
/// the base-frame twist `δt = (v, ω) = −J_m⁻¹ (∂r/∂u) δu`, and the error of
/// eqs. (5.5)–(5.7) is `(Rᵀω, Rᵀv)`.
pub fn error_jacobian(model: &AccurateModel, pose: &Pose) -> Result<DMatrix<f64>, ModelError> {
    let jm = model.readings_jacobian(pose)?;
    let ju = model.parameter_jacobian(pose)?;
    let lu = jm.lu();
    let rt = pose.rotation.matrix().transpose();
    let mut out = DMatrix::zeros(6, ju.ncols());
    for c in 0..ju.ncols() {
        let col = Vector6::from_iterator(ju.column(c).iter().copied());
        let t = lu.solve(&-col).ok_or(ModelError::Singular {
            what: "error propagation: singular manipulator Jacobian",
            iterations: 0,
            residual: f64::NAN,
        })?;
        let v = rt * t.fixed_rows::<3>(0);
        let w = rt * t.fixed_rows::<3>(3);
        for k in 0..3 {
            out[(k, c)] = w[k];
            out[(k + 3, c)] = v[k];
        }
    }
    Ok(out)
}

/// First-order propagation of the tolerance covariance to the pose error
/// at `pose`, linearised at the nominal parameters of `model`.
pub fn first_order(
    model: &AccurateModel,
    pose: &Pose,
    half_widths: &DVector<f64>,
) -> Result<FirstOrder, ModelError> {
    let j = error_jacobian(&model.nominal_model(), pose)?;
    let var = half_widths.map(|h| h * h / 3.0);
    let js = &j * DMatrix::from_diagonal(&var);
    let cov = &js * j.transpose();
    let sd = |k: usize| cov[(k, k)].max(0.0).sqrt();
    let std = [
        sd(3),
        sd(4),
        sd(5),
        (cov[(3, 3)] + cov[(4, 4)] + cov[(5, 5)]).max(0.0).sqrt(),
        sd(2),
        sd(1),
        sd(0),
    ];
    Ok(FirstOrder {
        covariance: std::array::from_fn(|a| std::array::from_fn(|b| cov[(a, b)])),
        std,
    })
}

/// A straight trajectory of the problem file.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Name.
    pub name: String,
    /// Start `[x, y, z, roll, pitch, yaw]` (length unit, degrees).
    pub from: [f64; 6],
    /// End.
    pub to: [f64; 6],
    /// Number of poses (≥ 2).
    pub points: usize,
}

impl Trajectory {
    /// The poses, equally spaced in every coordinate.
    pub fn poses(&self) -> Vec<Pose> {
        (0..self.points)
            .map(|k| {
                let t = k as f64 / (self.points - 1) as f64;
                let c: [f64; 6] =
                    std::array::from_fn(|i| self.from[i] + t * (self.to[i] - self.from[i]));
                Pose::from_rpy_deg(c[0], c[1], c[2], c[3], c[4], c[5])
            })
            .collect()
    }
}

/// The grid of the problem file.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// `[min, max]` and count along X, Y, Z.
    pub axes: [(f64, f64, usize); 3],
    /// Roll, pitch, yaw (degrees) of every grid pose.
    pub rpy: [f64; 3],
}

impl Grid {
    /// The grid poses (x fastest, then y, then z).
    pub fn poses(&self) -> Vec<Pose> {
        let at = |(lo, hi, n): (f64, f64, usize), k: usize| {
            if n == 1 {
                lo
            } else {
                lo + (hi - lo) * k as f64 / (n - 1) as f64
            }
        };
        let mut out = Vec::new();
        for iz in 0..self.axes[2].2 {
            for iy in 0..self.axes[1].2 {
                for ix in 0..self.axes[0].2 {
                    out.push(Pose::from_rpy_deg(
                        at(self.axes[0], ix),
                        at(self.axes[1], iy),
                        at(self.axes[2], iz),
                        self.rpy[0],
                        self.rpy[1],
                        self.rpy[2],
                    ));
                }
            }
        }
        out
    }
}

/// A tolerance problem: platform, tolerances, commanded poses and the
/// Monte Carlo settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceProblem {
    /// The platform (nominal geometry).
    pub platform: Platform,
    /// Seed of the draws.
    pub seed: u64,
    /// Number of Monte Carlo draws.
    pub draws: usize,
    /// Tolerances in the platform's unit and radians.
    pub tolerances: Tolerances,
    /// Trajectories.
    pub trajectories: Vec<Trajectory>,
    /// The workspace grid, if any.
    pub grid: Option<Grid>,
}

impl ToleranceProblem {
    /// The commanded pose sets: the trajectories, then `"grid"`, each with
    /// its infeasible poses left out.
    pub fn pose_sets(&self) -> Vec<PoseSet> {
        let mut named: Vec<(String, Vec<Pose>)> = self
            .trajectories
            .iter()
            .map(|t| (t.name.clone(), t.poses()))
            .collect();
        if let Some(g) = &self.grid {
            named.push(("grid".to_string(), g.poses()));
        }
        named
            .into_iter()
            .map(|(name, all)| {
                let n = all.len();
                let poses: Vec<Pose> = all
                    .into_iter()
                    .filter(|p| is_feasible(&self.platform, p))
                    .collect();
                PoseSet {
                    name,
                    infeasible: n - poses.len(),
                    poses,
                }
            })
            .collect()
    }

    /// Read and validate a problem file; the platform path is relative to it.
    pub fn from_file(path: &Path) -> Result<Self, ToleranceError> {
        Self::from_toml_str(&crate::input::read_text(path)?, path)
    }

    /// Parse a problem; `file` names it in errors and locates the platform.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ToleranceError> {
        let raw: RawProblem = crate::input::from_toml(text, file)?;
        let invalid = |field: &str, span: std::ops::Range<usize>, message: String| {
            ToleranceError::File(FileError::Invalid {
                file: file.to_path_buf(),
                field: field.to_string(),
                line: Some(line_of(text, span.start)),
                message,
            })
        };
        let dir = file.parent().unwrap_or(Path::new(""));
        let platform = Platform::from_file(&dir.join(raw.platform.get_ref()))?;
        let units = raw
            .units
            .as_ref()
            .map(|u| *u.get_ref())
            .unwrap_or(platform.units);
        let f = units.factor_to(platform.units);
        let t = &raw.tolerances;
        let check =
            |field: &str, v: &Option<Spanned<f64>>, angle: bool| -> Result<f64, ToleranceError> {
                let Some(v) = v else { return Ok(0.0) };
                let x = *v.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    return Err(invalid(
                        &format!("tolerances.{field}"),
                        v.span(),
                        format!("must be a finite number >= 0 (got {x})"),
                    ));
                }
                Ok(if angle { x.to_radians() } else { x * f })
            };
        let tolerances = Tolerances {
            joint_length: check("joint_length", &t.joint_length, false)?,
            joint_angle: check("joint_angle", &t.joint_angle, true)?,
            plate: check("plate", &t.plate, false)?,
            base_a: check("base_a", &t.base_a, false)?,
            base_d: check("base_d", &t.base_d, false)?,
            base_alpha: check("base_alpha", &t.base_alpha, true)?,
            base_theta: check("base_theta", &t.base_theta, true)?,
            offset: check("offset", &t.offset, false)?,
        };
        let draws = *raw.draws.get_ref();
        if draws == 0 || draws > 10_000_000 {
            return Err(invalid(
                "draws",
                raw.draws.span(),
                format!("must be in 1..=10000000 (got {draws})"),
            ));
        }
        let mut trajectories = Vec::new();
        for (i, tr) in raw.trajectory.iter().enumerate() {
            let points = *tr.points.get_ref();
            if !(2..=100_000).contains(&points) {
                return Err(invalid(
                    &format!("trajectory[{i}].points"),
                    tr.points.span(),
                    format!("must be in 2..=100000 (got {points})"),
                ));
            }
            for (name, v) in [("from", &tr.from), ("to", &tr.to)] {
                if v.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(invalid(
                        &format!("trajectory[{i}].{name}"),
                        v.span(),
                        "must be finite".into(),
                    ));
                }
            }
            trajectories.push(Trajectory {
                name: tr.name.clone(),
                from: *tr.from.get_ref(),
                to: *tr.to.get_ref(),
                points,
            });
        }
        let grid = match &raw.grid {
            None => None,
            Some(g) => {
                let mut axes = [(0.0, 0.0, 1usize); 3];
                for (k, (name, v)) in [("x", &g.x), ("y", &g.y), ("z", &g.z)]
                    .into_iter()
                    .enumerate()
                {
                    let [lo, hi, n] = *v.get_ref();
                    if !(lo.is_finite()
                        && hi.is_finite()
                        && lo <= hi
                        && (1.0..=1000.0).contains(&n)
                        && n.fract() == 0.0)
                    {
                        return Err(invalid(
                            &format!("grid.{name}"),
                            v.span(),
                            format!("must be [min, max, count] with min <= max and count a whole number in 1..=1000 (got [{lo}, {hi}, {n}])"),
                        ));
                    }
                    axes[k] = (lo, hi, n as usize);
                }
                let rpy = g.rpy.as_ref().map(|r| *r.get_ref()).unwrap_or([0.0; 3]);
                Some(Grid { axes, rpy })
            }
        };
        if trajectories.is_empty() && grid.is_none() {
            return Err(FileError::Invalid {
                file: file.to_path_buf(),
                field: "trajectory".into(),
                line: None,
                message: "give at least one [[trajectory]] or a [grid]".into(),
            }
            .into());
        }
        Ok(ToleranceProblem {
            platform,
            seed: raw.seed.map(|s| s.into_inner()).unwrap_or(0),
            draws,
            tolerances,
            trajectories,
            grid,
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    platform: Spanned<String>,
    seed: Option<Spanned<u64>>,
    draws: Spanned<usize>,
    units: Option<Spanned<Unit>>,
    tolerances: RawTolerances,
    #[serde(default)]
    trajectory: Vec<RawTrajectory>,
    grid: Option<RawGrid>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTolerances {
    joint_length: Option<Spanned<f64>>,
    joint_angle: Option<Spanned<f64>>,
    plate: Option<Spanned<f64>>,
    base_a: Option<Spanned<f64>>,
    base_d: Option<Spanned<f64>>,
    base_alpha: Option<Spanned<f64>>,
    base_theta: Option<Spanned<f64>>,
    offset: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    name: String,
    from: Spanned<[f64; 6]>,
    to: Spanned<[f64; 6]>,
    points: Spanned<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    x: Spanned<[f64; 3]>,
    y: Spanned<[f64; 3]>,
    z: Spanned<[f64; 3]>,
    rpy: Option<Spanned<[f64; 3]>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_partition_the_leg_parameters() {
        for k in 0..LEG_PARAMETERS {
            let n = ErrorSource::EVERY[..4]
                .iter()
                .filter(|s| s.includes(k))
                .count();
            assert_eq!(n, 1, "parameter {k}");
            assert!(ErrorSource::All.includes(k));
        }
        let t = Tolerances::seed(Unit::Ft);
        let h = t.half_widths(ErrorSource::Base);
        assert!((h[0] - 0.02).abs() < 1e-15);
        assert!((h[22 + 1] - 0.01).abs() < 1e-15);
        assert_eq!(h[4], 0.0);
        let h = t.half_widths(ErrorSource::All);
        assert!((h[21] - 0.002).abs() < 1e-15);
        assert!((h[6] - 0.1f64.to_radians()).abs() < 1e-15);
        assert!((h[5] - 0.004 / 12.0).abs() < 1e-15);
    }

    #[test]
    fn draws_are_reproducible_and_within_tolerance() {
        let h = Tolerances::seed(Unit::In).half_widths(ErrorSource::All);
        let a = draw_deviations(&h, &mut draw_rng(7, 3));
        let b = draw_deviations(&h, &mut draw_rng(7, 3));
        let c = draw_deviations(&h, &mut draw_rng(7, 4));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().zip(h.iter()).all(|(x, h)| x.abs() <= *h));
    }

    #[test]
    fn pose_error_names_follow_the_seed() {
        let e = PoseError::from_vector(&Vector6::new(0.1, 0.2, 0.3, 3.0, 4.0, 0.0));
        assert_eq!((e.d_yaw, e.d_pitch, e.d_roll), (0.1, 0.2, 0.3));
        assert_eq!(e.dl, 5.0);
        assert_eq!(e.to_array()[3], 5.0);
    }
}

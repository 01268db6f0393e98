//! The tolerance problem file: platform, tolerances, commanded poses and
//! the Monte Carlo settings, validated before any work.
//!
//! ```toml
//! platform = "fau.toml"   # relative to this file
//! seed = 20261213         # RNG seed of the draws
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
//! base_theta = 0.0        # degrees, |Δθ0| (not in the dissertation's list)
//! offset = 0.024          # |δd3|
//!
//! [[trajectory]]          # straight line, `points` poses from `from` to `to`
//! name = "X"              # letters, digits, '_' and '-' (it names figure files)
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
//! Caps, each checked with the field named: `draws` ≤
//! [`MAX_DRAWS`], at most
//! [`MAX_TRAJECTORIES`] trajectories of at most
//! [`MAX_TRAJECTORY_POINTS`] points, a grid of at most [`MAX_GRID_POSES`]
//! poses (the product of its counts, checked before any pose is made).
//! Commanded poses where the platform's constraints do not hold are left
//! out (and counted).

use super::montecarlo::MAX_DRAWS;
use super::{ToleranceError, Tolerances};
use crate::input::{line_of, FileError};
use crate::platform::Platform;
use crate::poses::{Grid, PoseSet, PoseSetKind, Trajectory, MAX_GRID_POSES, MAX_TRAJECTORY_POINTS};
use crate::units::Unit;
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// Most `[[trajectory]]` tables of one problem.
pub const MAX_TRAJECTORIES: usize = 1000;
/// Longest trajectory name (it becomes part of file names).
pub const MAX_NAME_CHARS: usize = 64;

/// A tolerance problem: platform, tolerances, commanded poses and the
/// Monte Carlo settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceProblem {
    /// The platform (nominal geometry).
    pub platform: Platform,
    /// RNG seed of the draws (file key `seed`).
    pub rng_seed: u64,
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
    /// The commanded pose sets: the trajectories (kind
    /// [`PoseSetKind::Trajectory`]), then the grid (named `"grid"`, kind
    /// [`PoseSetKind::Grid`]), each with its infeasible poses left out.
    pub fn pose_sets(&self) -> Vec<PoseSet> {
        let mut out: Vec<PoseSet> = self
            .trajectories
            .iter()
            .map(|t| {
                PoseSet::feasible(
                    t.name.clone(),
                    PoseSetKind::Trajectory,
                    t.poses(),
                    &self.platform,
                )
            })
            .collect();
        if let Some(g) = &self.grid {
            out.push(PoseSet::feasible(
                "grid",
                PoseSetKind::Grid,
                g.poses(),
                &self.platform,
            ));
        }
        out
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
            .unwrap_or(platform.units());
        let f = units.factor_to(platform.units());
        let t = &raw.tolerances;
        let check = |field: &str,
                     v: &Option<Spanned<f64>>,
                     angle: bool|
         -> Result<f64, ToleranceError> {
            let Some(v) = v else { return Ok(0.0) };
            let x = *v.get_ref();
            if !(x.is_finite() && x >= 0.0) {
                return Err(invalid(
                    &format!("tolerances.{field}"),
                    v.span(),
                    format!("must be a finite number >= 0 (got {x})"),
                ));
            }
            if angle && x > 90.0 {
                return Err(invalid(
                    &format!("tolerances.{field}"),
                    v.span(),
                    format!("must be at most 90 degrees (got {x})"),
                ));
            }
            // A length tolerance is a manufacturing error: beyond the
            // platform's own size it is no tolerance (and the draws
            // would give platforms no kinematics can solve).
            let size = platform.size();
            if !angle && x * f > size {
                return Err(invalid(
                        &format!("tolerances.{field}"),
                        v.span(),
                        format!(
                            "must be at most the platform size {} {} (the largest joint radius; got {})",
                            crate::input::show(size / f),
                            units.as_str(),
                            crate::input::show(x)
                        ),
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
        if draws == 0 || draws > MAX_DRAWS {
            return Err(invalid(
                "draws",
                raw.draws.span(),
                format!("must be in 1..={MAX_DRAWS} (got {draws})"),
            ));
        }
        if raw.trajectory.len() > MAX_TRAJECTORIES {
            return Err(invalid(
                "trajectory",
                raw.trajectory[MAX_TRAJECTORIES].name.span(),
                format!(
                    "at most {MAX_TRAJECTORIES} trajectories (got {})",
                    raw.trajectory.len()
                ),
            ));
        }
        let mut trajectories: Vec<Trajectory> = Vec::new();
        for (i, tr) in raw.trajectory.iter().enumerate() {
            let name = tr.name.get_ref();
            let name_ok = !name.is_empty()
                && name.chars().count() <= MAX_NAME_CHARS
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !name_ok {
                return Err(invalid(
                    &format!("trajectory[{i}].name"),
                    tr.name.span(),
                    format!("must be 1 to {MAX_NAME_CHARS} letters, digits, '_' or '-' (it names figure files)"),
                ));
            }
            if name == "grid" || trajectories.iter().any(|t| &t.name == name) {
                return Err(invalid(
                    &format!("trajectory[{i}].name"),
                    tr.name.span(),
                    format!("`{name}` is taken (by another trajectory or the grid)"),
                ));
            }
            let points = *tr.points.get_ref();
            if !(2..=MAX_TRAJECTORY_POINTS).contains(&points) {
                return Err(invalid(
                    &format!("trajectory[{i}].points"),
                    tr.points.span(),
                    format!("must be in 2..={MAX_TRAJECTORY_POINTS} (got {points})"),
                ));
            }
            for (field, v) in [("from", &tr.from), ("to", &tr.to)] {
                if v.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(invalid(
                        &format!("trajectory[{i}].{field}"),
                        v.span(),
                        "must be finite".into(),
                    ));
                }
            }
            trajectories.push(Trajectory {
                name: name.clone(),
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
                let rpy = match &g.rpy {
                    None => [0.0; 3],
                    Some(r) => {
                        if r.get_ref()
                            .iter()
                            .any(|a| !(a.is_finite() && a.abs() <= 360.0))
                        {
                            return Err(invalid(
                                "grid.rpy",
                                r.span(),
                                "must be three finite angles within ±360 degrees".into(),
                            ));
                        }
                        *r.get_ref()
                    }
                };
                let grid = Grid { axes, rpy };
                if grid.pose_count() > MAX_GRID_POSES {
                    return Err(invalid(
                        "grid",
                        g.x.span(),
                        format!(
                            "{} × {} × {} = {} poses, more than the cap of {MAX_GRID_POSES}",
                            axes[0].2,
                            axes[1].2,
                            axes[2].2,
                            grid.pose_count()
                        ),
                    ));
                }
                Some(grid)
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
            rng_seed: raw.seed.map(|s| s.into_inner()).unwrap_or(0),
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
    name: Spanned<String>,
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

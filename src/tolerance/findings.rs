//! What a run of the accuracy analysis says about the dissertation's
//! conclusions of section 4.2 (base tolerance dominates, about 1 in and 5°
//! for the base tolerance, "rocking", joint errors negligible, largest
//! errors at the workspace boundary) and about first-order propagation, as
//! data: [`AccuracyFindings`] is computed here and only rendered by
//! `report::accuracy`.
//!
//! Units: lengths in the platform's unit, angles in degrees (fields ending
//! in `_deg`). A finding over an empty set (every draw failed) is `None`,
//! never a number.

use super::first_order::FirstOrder;
use super::montecarlo::{AccuracyResult, SourceResult};
use super::ErrorSource;
use crate::constraints::check;
use crate::platform::Platform;
use crate::pose::PoseDeviation;
use crate::poses::{PoseSet, PoseSetKind};
use serde::Serialize;

/// Summary of one error source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceFindings {
    /// The source.
    pub source: ErrorSource,
    /// Largest `dl` over every pose and draw.
    pub max_dl: Option<f64>,
    /// Largest `|dR|, |dP|, |dY|` over every pose and draw.
    pub max_angle_deg: Option<f64>,
    /// Largest `dl` over the trajectories and every draw.
    pub max_dl_trajectories: Option<f64>,
    /// Largest angle over the trajectories and every draw.
    pub max_angle_trajectories_deg: Option<f64>,
    /// Largest `dl` of draw 0 along the trajectories (one realisation, as
    /// in each of the dissertation's figures).
    pub draw0_max_dl_trajectories: Option<f64>,
    /// Largest angle of draw 0 along the trajectories.
    pub draw0_max_angle_trajectories_deg: Option<f64>,
    /// Forward kinematics solves.
    pub evaluations: usize,
    /// Failed solves.
    pub failures: usize,
    /// Draws with at least one failed pose.
    pub failed_draws: usize,
    /// Poses where every draw failed.
    pub empty_poses: usize,
}

/// The base tolerance against the next largest individual source (Fig. 4.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dominance {
    /// Largest `dl` of the base source.
    pub base_max_dl: f64,
    /// Largest `dl` of the joints, plate and offsets sources.
    pub next_max_dl: f64,
    /// `base / next`; `None` when `next` is zero.
    pub ratio: Option<f64>,
}

/// Sign changes of `dR`, `dP`, `dY` (summed) along one trajectory, draw 0
/// of the base source ("rocking", Fig. 4.3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignChanges {
    /// Trajectory.
    pub set: String,
    /// Sign changes (values below 1e-12 rad ignored).
    pub changes: usize,
}

/// A grid pose with its error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridPoint {
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Relative margin of the binding constraint (0 = workspace boundary).
    pub relative_margin: f64,
    /// rms `dl` over the draws, all sources.
    pub rms_dl: f64,
}

/// Errors near and far from the workspace boundary over the grid
/// (conclusion 3: "always occur at the workspace boundary").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundaryFinding {
    /// Grid poses with statistics.
    pub poses: usize,
    /// Mean rms `dl` of the fifth of the poses nearest the boundary.
    pub near_mean_rms_dl: f64,
    /// Mean rms `dl` of the fifth farthest from it.
    pub far_mean_rms_dl: f64,
    /// The pose of largest rms `dl`.
    pub largest: GridPoint,
    /// The pose of smallest rms `dl`.
    pub smallest: GridPoint,
}

/// The range of a ratio over poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RatioRange {
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Poses it was taken over.
    pub poses: usize,
}

/// The findings of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyFindings {
    /// Length unit of every length below.
    pub length_unit: String,
    /// One entry per source run.
    pub sources: Vec<SourceFindings>,
    /// Base against the next largest source.
    pub base_dominance: Option<Dominance>,
    /// Sign changes along each trajectory.
    pub rocking: Vec<SignChanges>,
    /// Largest `dl` of the joints source as a share of the base source's.
    pub joints_share_of_base: Option<f64>,
    /// Largest `dl` of all sources together over the base source's.
    pub all_over_base: Option<f64>,
    /// Near and far from the boundary over the grid, if there is one.
    pub boundary: Option<BoundaryFinding>,
    /// rms `dl` of the Monte Carlo over the first-order one along the
    /// trajectories (all sources).
    pub monte_carlo_over_first_order: Option<RatioRange>,
}

/// Number of sign changes of `v`, ignoring values of magnitude ≤ 1e-12.
pub fn sign_changes(v: &[f64]) -> usize {
    let s: Vec<f64> = v.iter().copied().filter(|x| x.abs() > 1e-12).collect();
    s.windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count()
}

/// The relative margin of the binding constraint at every pose of `set`.
pub fn relative_margins(platform: &Platform, set: &PoseSet) -> Vec<f64> {
    set.poses
        .iter()
        .map(|p| check(platform, p).binding.relative)
        .collect()
}

/// Indices of the trajectories with at least two poses.
pub fn trajectory_indices(sets: &[PoseSet]) -> Vec<usize> {
    (0..sets.len())
        .filter(|&i| sets[i].kind == PoseSetKind::Trajectory && sets[i].poses.len() >= 2)
        .collect()
}

/// Index of the first non-empty grid.
pub fn grid_index(sets: &[PoseSet]) -> Option<usize> {
    sets.iter()
        .position(|s| s.kind == PoseSetKind::Grid && !s.poses.is_empty())
}

fn fold_max(it: impl Iterator<Item = f64>) -> Option<f64> {
    it.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
}

fn max_angle(m: &[f64; 7]) -> f64 {
    m[4..].iter().fold(0f64, |a, v| a.max(*v))
}

fn source_findings(s: &SourceResult, traj: &[usize]) -> SourceFindings {
    let on_traj = |c: &dyn Fn(&[f64; 7]) -> f64| {
        fold_max(traj.iter().flat_map(|&i| {
            s.sets[i]
                .stats
                .iter()
                .filter_map(|st| st.errors.as_ref().map(|e| c(&e.max_abs)))
                .collect::<Vec<_>>()
        }))
    };
    let draw0 = |f: &dyn Fn(&PoseDeviation) -> f64| {
        fold_max(traj.iter().flat_map(|&i| {
            s.sets[i]
                .example
                .iter()
                .flatten()
                .map(f)
                .collect::<Vec<_>>()
        }))
    };
    SourceFindings {
        source: s.source,
        max_dl: s.max_abs.map(|m| m[3]),
        max_angle_deg: s.max_abs.map(|m| max_angle(&m).to_degrees()),
        max_dl_trajectories: on_traj(&|m| m[3]),
        max_angle_trajectories_deg: on_traj(&|m| max_angle(m)).map(f64::to_degrees),
        draw0_max_dl_trajectories: draw0(&|e| e.dl),
        draw0_max_angle_trajectories_deg: draw0(&|e| e.max_angle()).map(f64::to_degrees),
        evaluations: s.evaluations,
        failures: s.failures,
        failed_draws: s.failed_draws,
        empty_poses: s.empty_poses,
    }
}

impl AccuracyFindings {
    /// The findings of `mc` over `sets` (the sets it was run on), with the
    /// first-order propagation `first` (all sources; one entry per pose of
    /// each set).
    pub fn new(
        platform: &Platform,
        sets: &[PoseSet],
        mc: &AccuracyResult,
        first: &[Vec<FirstOrder>],
    ) -> Self {
        let traj = trajectory_indices(sets);
        let sources: Vec<SourceFindings> = mc
            .sources
            .iter()
            .map(|s| source_findings(s, &traj))
            .collect();
        let max_dl = |src: ErrorSource| {
            sources
                .iter()
                .find(|f| f.source == src)
                .and_then(|f| f.max_dl)
        };
        let base = max_dl(ErrorSource::Base);
        let next = fold_max(
            [
                ErrorSource::Joints,
                ErrorSource::Plate,
                ErrorSource::Offsets,
            ]
            .into_iter()
            .filter_map(max_dl),
        );
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) if b > 0.0 => Some(a / b),
            _ => None,
        };
        let base_dominance = match (base, next) {
            (Some(b), Some(n)) => Some(Dominance {
                base_max_dl: b,
                next_max_dl: n,
                ratio: ratio(Some(b), Some(n)),
            }),
            _ => None,
        };
        let rocking = match mc.source(ErrorSource::Base) {
            None => Vec::new(),
            Some(b) => traj
                .iter()
                .map(|&i| {
                    let ex = &b.sets[i].example;
                    let changes = (0..3)
                        .map(|c| {
                            let v: Vec<f64> = ex
                                .iter()
                                .flatten()
                                .map(|e| [e.d_roll, e.d_pitch, e.d_yaw][c])
                                .collect();
                            sign_changes(&v)
                        })
                        .sum();
                    SignChanges {
                        set: sets[i].name.clone(),
                        changes,
                    }
                })
                .collect(),
        };
        let all = mc.source(ErrorSource::All);
        let boundary = match (grid_index(sets), all) {
            (Some(g), Some(all)) => {
                let set = &sets[g];
                let margins = relative_margins(platform, set);
                let ok: Vec<(usize, f64)> = (0..set.poses.len())
                    .filter_map(|k| all.sets[g].stats[k].rms(3).map(|v| (k, v)))
                    .collect();
                if ok.is_empty() {
                    None
                } else {
                    let mut order = ok.clone();
                    order.sort_by(|a, b| margins[a.0].total_cmp(&margins[b.0]));
                    let q = (order.len() / 5).max(1);
                    let mean =
                        |xs: &[(usize, f64)]| xs.iter().map(|x| x.1).sum::<f64>() / xs.len() as f64;
                    let point = |(k, v): (usize, f64)| GridPoint {
                        x: set.poses[k].position.x,
                        y: set.poses[k].position.y,
                        relative_margin: margins[k],
                        rms_dl: v,
                    };
                    let kmax = ok
                        .iter()
                        .copied()
                        .max_by(|a, b| a.1.total_cmp(&b.1))
                        .expect("non-empty");
                    let kmin = ok
                        .iter()
                        .copied()
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .expect("non-empty");
                    Some(BoundaryFinding {
                        poses: ok.len(),
                        near_mean_rms_dl: mean(&order[..q]),
                        far_mean_rms_dl: mean(&order[order.len() - q..]),
                        largest: point(kmax),
                        smallest: point(kmin),
                    })
                }
            }
            _ => None,
        };
        let monte_carlo_over_first_order = all.and_then(|all| {
            let r: Vec<f64> = traj
                .iter()
                .flat_map(|&i| (0..sets[i].poses.len()).map(move |k| (i, k)))
                .filter_map(|(i, k)| {
                    let fo = first[i][k].std[3];
                    all.sets[i].stats[k]
                        .rms(3)
                        .filter(|_| fo > 0.0)
                        .map(|v| v / fo)
                })
                .collect();
            (!r.is_empty()).then(|| RatioRange {
                min: r.iter().copied().fold(f64::INFINITY, f64::min),
                max: r.iter().copied().fold(0.0, f64::max),
                poses: r.len(),
            })
        });
        AccuracyFindings {
            length_unit: platform.units().as_str().to_string(),
            joints_share_of_base: ratio(max_dl(ErrorSource::Joints), base),
            all_over_base: ratio(max_dl(ErrorSource::All), base),
            sources,
            base_dominance,
            rocking,
            boundary,
            monte_carlo_over_first_order,
        }
    }

    /// The findings of `source`, if it was run.
    pub fn source(&self, source: ErrorSource) -> Option<&SourceFindings> {
        self.sources.iter().find(|s| s.source == source)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_changes_ignore_zeros() {
        assert_eq!(sign_changes(&[1.0, 0.0, -1.0, -2.0, 3.0]), 2);
        assert_eq!(sign_changes(&[]), 0);
    }

    #[test]
    fn max_of_nothing_is_none() {
        assert_eq!(fold_max(std::iter::empty()), None);
        assert_eq!(fold_max([1.0, 3.0, 2.0].into_iter()), Some(3.0));
    }
}

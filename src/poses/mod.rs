//! Sets of commanded poses, shared by the accuracy analysis (section 4.2),
//! pose selection and the calibration study: straight [`Trajectory`]s, a
//! workspace [`Grid`] and poses listed in a file, each kept as a [`PoseSet`]
//! that knows its [`PoseSetKind`]; the bounded CSV readers of poses and leg
//! readings ([`csv`]); and forward kinematics along a sequence of readings
//! with a warm start and a cold retry ([`track`]).

pub mod csv;
pub mod track;

pub use self::csv::{
    cells, read_pose_rows_for, read_poses, read_readings, read_rows, CsvLimits, POSE_COLUMNS,
    READING_COLUMNS,
};
pub use track::{forward_track, TrackOptions, TrackPoint};

use crate::constraints::is_feasible;
use crate::platform::Platform;
use crate::pose::Pose;
use serde::Serialize;

/// Largest number of poses of one [`Grid`] (the product of its three
/// counts): a grid is checked against it before any pose is made.
pub const MAX_GRID_POSES: usize = 100_000;
/// Largest number of poses of one [`Trajectory`].
pub const MAX_TRAJECTORY_POINTS: usize = 100_000;

/// What a pose set is, so that reports tell trajectories (figures along the
/// direction of travel) from grids (maps over a workspace slice) by kind
/// rather than by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseSetKind {
    /// Poses equally spaced along a straight line ([`Trajectory`]).
    Trajectory,
    /// Poses on a regular grid ([`Grid`]).
    Grid,
    /// Poses listed one by one (e.g. read from a CSV file).
    Listed,
}

/// A named list of commanded poses of one kind.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// Name (`"X"`, `"grid"`, …).
    pub name: String,
    /// What the set is.
    pub kind: PoseSetKind,
    /// The commanded poses (the feasible ones when made by
    /// [`PoseSet::feasible`]).
    pub poses: Vec<Pose>,
    /// How many poses of the definition were left out as infeasible.
    pub infeasible: usize,
}

impl PoseSet {
    /// A set of every pose given, none left out.
    pub fn new(name: impl Into<String>, kind: PoseSetKind, poses: Vec<Pose>) -> Self {
        PoseSet {
            name: name.into(),
            kind,
            poses,
            infeasible: 0,
        }
    }

    /// The poses of `all` where the platform's constraints hold; the others
    /// are counted in [`PoseSet::infeasible`].
    pub fn feasible(
        name: impl Into<String>,
        kind: PoseSetKind,
        all: Vec<Pose>,
        platform: &Platform,
    ) -> Self {
        let n = all.len();
        let poses: Vec<Pose> = all
            .into_iter()
            .filter(|p| is_feasible(platform, p))
            .collect();
        PoseSet {
            name: name.into(),
            kind,
            infeasible: n - poses.len(),
            poses,
        }
    }

    /// The coordinate of pose `k` along the axis (X, Y or Z) on which the
    /// set travels farthest from its first to its last pose: the abscissa of
    /// figures along a trajectory. `None` if `k` is out of range.
    pub fn travel_coordinate(&self, k: usize) -> Option<f64> {
        let a = self.poses.first()?.position;
        let b = self.poses.last()?.position;
        let d = b - a;
        let axis = (0..3)
            .max_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
            .unwrap_or(0);
        Some(self.poses.get(k)?.position[axis])
    }
}

/// A straight trajectory: `points` poses equally spaced in every coordinate
/// from `from` to `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Name.
    pub name: String,
    /// Start `[x, y, z, roll, pitch, yaw]` (length unit, degrees).
    pub from: [f64; 6],
    /// End.
    pub to: [f64; 6],
    /// Number of poses (2 ..= [`MAX_TRAJECTORY_POINTS`]).
    pub points: usize,
}

impl Trajectory {
    /// The poses, equally spaced in every coordinate (roll, pitch and yaw
    /// interpolated as angles, not along a geodesic).
    pub fn poses(&self) -> Vec<Pose> {
        let last = self.points.max(2) - 1;
        (0..self.points)
            .map(|k| {
                let t = k as f64 / last as f64;
                let c: [f64; 6] =
                    std::array::from_fn(|i| self.from[i] + t * (self.to[i] - self.from[i]));
                Pose::from_rpy_deg(c[0], c[1], c[2], c[3], c[4], c[5])
            })
            .collect()
    }
}

/// A regular grid of positions at one orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// `[min, max]` and count along X, Y, Z.
    pub axes: [(f64, f64, usize); 3],
    /// Roll, pitch, yaw (degrees) of every grid pose.
    pub rpy: [f64; 3],
}

impl Grid {
    /// Number of poses, the product of the three counts (saturating, so
    /// that an absurd grid is refused by comparing with
    /// [`MAX_GRID_POSES`] rather than overflowing).
    pub fn pose_count(&self) -> usize {
        self.axes.iter().fold(1usize, |n, a| n.saturating_mul(a.2))
    }

    /// The grid poses (x fastest, then y, then z). Check
    /// [`Grid::pose_count`] first: this allocates them all.
    pub fn poses(&self) -> Vec<Pose> {
        let at = |(lo, hi, n): (f64, f64, usize), k: usize| {
            if n == 1 {
                lo
            } else {
                lo + (hi - lo) * k as f64 / (n - 1) as f64
            }
        };
        let mut out = Vec::with_capacity(self.pose_count().min(MAX_GRID_POSES));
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

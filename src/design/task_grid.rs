//! The task region of a prescribed-workspace synthesis problem
//! ([`super::task`]): a box of positions sampled on a grid (ends included)
//! times a box of orientations sampled per axis, and its poses.

use crate::pose::Pose;
use crate::workspace::orientation::RpyBox;
use serde::Serialize;

/// A box of positions sampled on a grid (ends included) times a box of
/// orientations sampled per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskGrid {
    /// Position ranges `[lo, hi]` along x, y, z (platform units).
    pub ranges: [[f64; 2]; 3],
    /// Samples per position axis (a zero-width range takes one).
    pub points: [usize; 3],
    /// Orientation box (degrees).
    pub rpy: RpyBox,
    /// Samples per orientation axis.
    pub samples: usize,
}

/// One sampled pose of a task region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskPose {
    /// The pose.
    pub pose: Pose,
    /// Its roll, pitch, yaw (degrees), as sampled.
    pub rpy: [f64; 3],
}

impl TaskPose {
    /// `(x, y, z, roll, pitch, yaw)` for messages and reports.
    pub fn describe(&self) -> String {
        let p = self.pose.position;
        format!(
            "(x, y, z) = ({}, {}, {}), (roll, pitch, yaw) = ({}, {}, {}) deg",
            short(p.x),
            short(p.y),
            short(p.z),
            short(self.rpy[0]),
            short(self.rpy[1]),
            short(self.rpy[2])
        )
    }
}

fn short(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

fn axis(r: [f64; 2], n: usize) -> Vec<f64> {
    if r[0] == r[1] || n <= 1 {
        vec![0.5 * (r[0] + r[1])]
    } else {
        (0..n)
            .map(|k| r[0] + (r[1] - r[0]) * k as f64 / (n - 1) as f64)
            .collect()
    }
}

impl TaskGrid {
    /// The number of poses of [`TaskGrid::poses`].
    pub fn len(&self) -> usize {
        let n = |r: [f64; 2], k: usize| if r[0] == r[1] { 1 } else { k.max(1) };
        let o = n(self.rpy.roll, self.samples)
            * n(self.rpy.pitch, self.samples)
            * n(self.rpy.yaw, self.samples);
        n(self.ranges[0], self.points[0])
            * n(self.ranges[1], self.points[1])
            * n(self.ranges[2], self.points[2])
            * o
    }

    /// Whether the grid has no pose (never, for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every pose: positions on the grid (x slowest), and at each the
    /// orientations of the box (roll slowest), R = Rz(roll)·Ry(pitch)·Rx(yaw).
    pub fn poses(&self) -> Vec<TaskPose> {
        let xs = axis(self.ranges[0], self.points[0]);
        let ys = axis(self.ranges[1], self.points[1]);
        let zs = axis(self.ranges[2], self.points[2]);
        let ang = |r: [f64; 2]| axis(r, self.samples);
        let (rs, ps, ws) = (ang(self.rpy.roll), ang(self.rpy.pitch), ang(self.rpy.yaw));
        let mut out = Vec::with_capacity(self.len());
        for &x in &xs {
            for &y in &ys {
                for &z in &zs {
                    for &r in &rs {
                        for &p in &ps {
                            for &w in &ws {
                                out.push(TaskPose {
                                    pose: Pose::from_rpy_deg(x, y, z, r, p, w),
                                    rpy: [r, p, w],
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// The same region sampled with other counts.
    pub fn resampled(&self, points: [usize; 3], samples: usize) -> TaskGrid {
        TaskGrid {
            points,
            samples,
            ..*self
        }
    }
}

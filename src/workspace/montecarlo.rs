//! Monte Carlo workspace volume: uniform positions in the bounding box,
//! tested with [`crate::constraints::is_feasible`] — an independent check of
//! the line method and the seed's method that shares nothing with them but
//! the pointwise constraints.

use super::{frames, set_bounding_box, OrientationSet, SetMode, WorkspaceError};
use crate::constraints::is_feasible;
use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

/// Options of [`monte_carlo_volume`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloOptions {
    /// Number of samples.
    pub samples: usize,
    /// Seed of the random stream (chunk `k` uses `seed + k`, so results do
    /// not depend on the thread count).
    pub seed: u64,
}

impl Default for MonteCarloOptions {
    fn default() -> Self {
        MonteCarloOptions {
            samples: 1_000_000,
            seed: 1,
        }
    }
}

/// A Monte Carlo volume with its standard error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloResult {
    /// `V_box · hits / samples`.
    pub volume: f64,
    /// One standard error, `V_box √(p(1−p)/N)`.
    pub volume_error: f64,
    /// Samples drawn.
    pub samples: usize,
    /// Feasible samples.
    pub hits: usize,
    /// Volume of the sampling box.
    pub box_volume: f64,
}

const CHUNK: usize = 4096;

/// Monte Carlo estimate of the workspace volume of the orientation set.
pub fn monte_carlo_volume(
    platform: &Platform,
    set: &OrientationSet,
    opts: &MonteCarloOptions,
) -> Result<MonteCarloResult, WorkspaceError> {
    if opts.samples == 0 {
        return Err(WorkspaceError::InvalidOption {
            field: "samples",
            message: "must be at least 1".into(),
        });
    }
    let fr = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&fr, set.mode) else {
        return Ok(MonteCarloResult {
            volume: 0.0,
            volume_error: 0.0,
            samples: opts.samples,
            hits: 0,
            box_volume: 0.0,
        });
    };
    let ext = hi - lo;
    let box_volume = ext.x * ext.y * ext.z;
    let chunks = opts.samples.div_ceil(CHUNK);
    let hits: usize = (0..chunks)
        .into_par_iter()
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(opts.seed.wrapping_add(k as u64));
            let n = CHUNK.min(opts.samples - k * CHUNK);
            let mut h = 0;
            for _ in 0..n {
                let q = Vector3::new(
                    lo.x + ext.x * rng.random::<f64>(),
                    lo.y + ext.y * rng.random::<f64>(),
                    lo.z + ext.z * rng.random::<f64>(),
                );
                let ok = match set.mode {
                    SetMode::All => set
                        .rotations
                        .iter()
                        .all(|r| is_feasible(platform, &Pose::new(q, *r))),
                    SetMode::Any => set
                        .rotations
                        .iter()
                        .any(|r| is_feasible(platform, &Pose::new(q, *r))),
                };
                h += ok as usize;
            }
            h
        })
        .sum();
    let p = hits as f64 / opts.samples as f64;
    Ok(MonteCarloResult {
        volume: box_volume * p,
        volume_error: box_volume * (p * (1.0 - p) / opts.samples as f64).sqrt(),
        samples: opts.samples,
        hits,
        box_volume,
    })
}

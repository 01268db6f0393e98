//! The black-box objective of the design benchmarks and a differential
//! evolution on it (shared by `benches/design.rs` and
//! `benches/orientation_box.rs`): the same variables, bounds, linear rows
//! and constraints as the SCP, each candidate's volume by the adaptive
//! quadrature.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use stewart_opt::design::draw::{gap_feasible_platform, uniform_design};
use stewart_opt::design::scp::min_inverse_condition;
use stewart_opt::design::DesignProblem;
use stewart_opt::workspace::{find_centre, frames, volume, VolumeOptions};

/// The volume of the design `x` (adaptive quadrature, tolerance 1e-3) when
/// it meets the linear constraints, the joint gap and the conditioning bound
/// (sample about its own centre), else `None`: the black-box objective of
/// the random search and of differential evolution.
pub fn feasible_volume(p: &DesignProblem, x: &[f64]) -> Option<f64> {
    let line = p.line_options();
    let opts = VolumeOptions {
        boundary: false,
        ..p.volume_options(1e-3)
    };
    if p.linear.iter().any(|l| {
        l.coefficients
            .iter()
            .zip(x)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            > l.max
    }) {
        return None;
    }
    let pl = gap_feasible_platform(p, x)?;
    let fr = frames(&pl, &p.objective).ok()?;
    let c = find_centre(&fr, p.objective.mode, 12, &line)?;
    if let Some(m) = p.sample_inverse_condition {
        if min_inverse_condition(&pl, &p.objective, &c, &line) < m {
            return None;
        }
    }
    Some(volume(&pl, &p.objective, &opts).ok()?.volume)
}

/// Differential evolution (DE/rand/1/bin, F = 0.7, CR = 0.9, written here so
/// that it runs in the same process and on the same black box) on the same
/// black-box objective: `pop` designs for `generations` generations (`pop ×
/// (generations + 1)` evaluations), infeasible designs never replace a
/// feasible one; the best feasible volume.
pub fn differential_evolution(p: &DesignProblem, pop: usize, generations: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = p.variables.len();
    let mut xs: Vec<Vec<f64>> = (0..pop).map(|_| uniform_design(p, &mut rng)).collect();
    let score = |v: Option<f64>| v.unwrap_or(-1.0);
    let mut fs: Vec<f64> = xs
        .par_iter()
        .map(|x| score(feasible_volume(p, x)))
        .collect();
    for _ in 0..generations {
        let trials: Vec<Vec<f64>> = (0..pop)
            .map(|i| {
                let pick = |rng: &mut ChaCha8Rng, not: &[usize]| loop {
                    let k = rng.random_range(0..pop);
                    if !not.contains(&k) {
                        break k;
                    }
                };
                let a = pick(&mut rng, &[i]);
                let b = pick(&mut rng, &[i, a]);
                let c = pick(&mut rng, &[i, a, b]);
                let jr = rng.random_range(0..n);
                (0..n)
                    .map(|j| {
                        let v = &p.variables[j];
                        if j == jr || rng.random_range(0.0..1.0) < 0.9 {
                            (xs[a][j] + 0.7 * (xs[b][j] - xs[c][j])).clamp(v.min, v.max)
                        } else {
                            xs[i][j]
                        }
                    })
                    .collect()
            })
            .collect();
        let ft: Vec<f64> = trials
            .par_iter()
            .map(|x| score(feasible_volume(p, x)))
            .collect();
        for ((x, f), (t, g)) in xs
            .iter_mut()
            .zip(fs.iter_mut())
            .zip(trials.into_iter().zip(ft))
        {
            if g >= *f {
                *x = t;
                *f = g;
            }
        }
    }
    fs.into_iter().fold(0.0, f64::max)
}

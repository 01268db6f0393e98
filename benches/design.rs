//! Design optimisation (issue 9): `design problems/max_volume.toml` against a
//! 1,000-design random search and a 1,000-evaluation differential evolution
//! over the same variables and constraints (time of each, and the best volume
//! of each, printed to stderr), and the volume
//! gradient by the shape derivative against one fixed-node volume and
//! against central differences (2n + 1 fixed-node volumes), n = 7.

mod objective;

use criterion::{criterion_group, criterion_main, Criterion};
use objective::{differential_evolution, feasible_volume};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;
use stewart_opt::design::draw::uniform_design;
use stewart_opt::design::{optimise, DesignProblem, ScpOptions};
use stewart_opt::workspace::{
    find_centre, fixed_node_volume, frames, volume_gradient, DesignVar, FrozenRule, LineOptions,
};

/// Best feasible volume of `n` uniform random designs in the box (seeded),
/// each checked against the linear constraints, the joint gap and the
/// conditioning bound, each volume by the adaptive quadrature (tolerance 1e-3).
fn random_search(p: &DesignProblem, n: usize, seed: u64) -> (f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<Vec<f64>> = (0..n).map(|_| uniform_design(p, &mut rng)).collect();
    let results: Vec<Option<f64>> = draws.par_iter().map(|x| feasible_volume(p, x)).collect();
    let feasible = results.iter().flatten().count();
    (results.into_iter().flatten().fold(0.0, f64::max), feasible)
}

fn bench(c: &mut Criterion) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/max_volume.toml");
    let p = DesignProblem::from_file(&file).unwrap();
    let opts = ScpOptions {
        max_iterations: p.solver.max_iterations,
        ..Default::default()
    };
    let r = optimise(&p, &opts, 1e-3, &()).unwrap();
    let (best, feasible) = random_search(&p, 1000, 7);
    let de = differential_evolution(&p, 20, 49, 7);
    eprintln!(
        "design: V = {:.4} ± {:.1e} (status {}); random search of 1000 designs: best V = {best:.4} ({feasible} feasible); differential evolution, 20 x 50 designs: best V = {de:.4}",
        r.volume.volume,
        r.volume.volume_error,
        r.status.as_str()
    );
    let mut g = c.benchmark_group("design");
    g.sample_size(10);
    g.bench_function("design max_volume.toml (4 starts)", |b| {
        b.iter(|| black_box(optimise(&p, &opts, 1e-3, &()).unwrap().volume.volume))
    });
    g.bench_function("random search, 1000 designs", |b| {
        b.iter(|| black_box(random_search(&p, 1000, 7)))
    });
    g.bench_function("differential evolution, 20 x 50 designs", |b| {
        b.iter(|| black_box(differential_evolution(&p, 20, 49, 7)))
    });
    g.finish();

    // gradient vs one volume vs central differences, on the frozen rule of the start
    let d = p.start.clone();
    let pl = d.platform().unwrap();
    let line = LineOptions::default();
    let fr = frames(&pl, &p.objective).unwrap();
    let centre = find_centre(&fr, p.objective.mode, 12, &line).unwrap();
    let rule = FrozenRule {
        centre,
        panels: opts.panels,
        azimuth: opts.azimuth,
    };
    let vars = DesignVar::ALL;
    let mut g = c.benchmark_group("gradient");
    g.bench_function("fixed-node volume", |b| {
        b.iter(|| black_box(fixed_node_volume(&pl, &p.objective, &rule, &line).unwrap()))
    });
    g.bench_function("volume + shape-derivative gradient (7 variables)", |b| {
        b.iter(|| black_box(volume_gradient(&d, &vars, &p.objective, &rule, &line).unwrap()))
    });
    g.bench_function("central differences (15 fixed-node volumes)", |b| {
        b.iter(|| {
            let mut s = fixed_node_volume(&pl, &p.objective, &rule, &line).unwrap();
            for v in vars {
                for h in [-1e-4, 1e-4] {
                    let q = d.with(v, d.get(v) + h).platform().unwrap();
                    s += fixed_node_volume(&q, &p.objective, &rule, &line).unwrap();
                }
            }
            black_box(s)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Workspace volume of the standard platform (issue 3): the exact-line
//! method at its default accuracy against the seed's method (section 2.2,
//! eq. 2.15) at the same accuracy, measured in the same run, and the
//! orientation-box workspace (roll, pitch, yaw each 0..10°, vertices only,
//! which the convergence study shows is within 1e-5 of denser samplings).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use stewart_opt::progress::Progress;
use stewart_opt::workspace::slice::{seed_volume, SeedOptions, SeedSearch};
use stewart_opt::workspace::{
    volume, volume_with_progress, OrientationSet, RpyBox, SetMode, VolumeOptions,
};
use stewart_opt::Platform;

fn bench(c: &mut Criterion) {
    let p = Platform::standard();
    let set = OrientationSet::identity();

    let line = volume(&p, &set, &VolumeOptions::default()).unwrap();
    let seed_opts = SeedOptions {
        dz: 0.04,
        dr: 0.01,
        dgamma_deg: 2.0,
        search: SeedSearch::Full,
        r_max: Some(3.5),
        z0: Some(3.9),
        z1: Some(7.6),
    };
    let seed = seed_volume(&p, &set, &seed_opts).unwrap();
    eprintln!(
        "exact-line V = {:.5} ± {:.1e} (rel {:.1e}, {} rays); seed V = {:.5} ± {:.1e} (rel {:.1e}, {} tests)",
        line.volume,
        line.volume_error,
        line.volume_error / line.volume,
        line.rays,
        seed.volume,
        seed.volume_error,
        seed.volume_error / seed.volume,
        seed.evaluations
    );

    let mut g = c.benchmark_group("workspace_standard_zero_rotation");
    g.sample_size(20);
    g.bench_function("exact_line_rel_1e-3", |b| {
        b.iter(|| volume(black_box(&p), &set, &VolumeOptions::default()).unwrap())
    });
    g.sample_size(10);
    g.bench_function("seed_full_scan_rel_1e-3", |b| {
        b.iter(|| seed_volume(black_box(&p), &set, &seed_opts).unwrap())
    });
    // the fast search of Fig. 2.6 at the same steps (biased: it misses the
    // holes of the lower slices, see reports/standard/README.md)
    let fast_opts = SeedOptions {
        search: SeedSearch::Fast,
        ..seed_opts
    };
    let fast = seed_volume(&p, &set, &fast_opts).unwrap();
    eprintln!(
        "seed fast search V = {:.5} ± {:.1e} ({} tests)",
        fast.volume, fast.volume_error, fast.evaluations
    );
    g.bench_function("seed_fast_search_same_steps", |b| {
        b.iter(|| seed_volume(black_box(&p), &set, &fast_opts).unwrap())
    });
    g.finish();

    let boxed = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 10.0), 2, SetMode::All);
    let opts = VolumeOptions {
        tolerance: 1e-2,
        ..Default::default()
    };
    let r = volume(&p, &boxed, &opts).unwrap();
    eprintln!(
        "box 0..10°: V = {:.5} ± {:.1e} (rel {:.1e})",
        r.volume,
        r.volume_error,
        r.volume_error / r.volume
    );
    let mut g = c.benchmark_group("workspace_orientation_box");
    g.sample_size(10);
    g.bench_function("rpy_0_10_vertices_rel_1e-2", |b| {
        b.iter(|| volume(black_box(&p), &boxed, &opts).unwrap())
    });
    g.finish();

    // progress per quadrature row (issue 8): an atomic add a row against no
    // progress sink, same options, same run
    let counter = Counter(AtomicU64::new(0));
    let mut g = c.benchmark_group("workspace_progress");
    g.sample_size(20);
    g.bench_function("default_no_progress", |b| {
        b.iter(|| volume(black_box(&p), &set, &VolumeOptions::default()).unwrap())
    });
    g.bench_function("default_counting_progress", |b| {
        b.iter(|| {
            volume_with_progress(black_box(&p), &set, &VolumeOptions::default(), &counter).unwrap()
        })
    });
    g.finish();
}

/// Issue 18: the well-conditioned workspace (the certified search of
/// `κ⁻¹ ≥ c` along every ray), the GCI, and the volume at tolerance 1e-6
/// (adaptive azimuth), each against the default volume in the same run.
fn bench_issue18(c: &mut Criterion) {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let conditioned = |min: f64, gci: bool| VolumeOptions {
        line: stewart_opt::workspace::LineOptions {
            min_inverse_condition: min,
            ..Default::default()
        },
        gci,
        ..Default::default()
    };
    let tight = VolumeOptions {
        tolerance: 1e-6,
        max_panels: 256,
        boundary: false,
        ..Default::default()
    };
    for (name, o) in [
        ("c=0.085", conditioned(0.085, false)),
        ("gci", conditioned(0.0, true)),
        ("tol 1e-6", tight),
    ] {
        let r = volume(&p, &set, &o).unwrap();
        eprintln!(
            "{name}: V = {:.7} ± {:.1e} ({:?}), {} rays, gci {:?}",
            r.volume, r.volume_error, r.status, r.rays, r.gci
        );
    }
    let mut g = c.benchmark_group("workspace_issue18");
    g.sample_size(10);
    g.bench_function("default_baseline", |b| {
        b.iter(|| volume(black_box(&p), &set, &VolumeOptions::default()).unwrap())
    });
    g.bench_function("min_inverse_condition_0.05_no_crossing", |b| {
        b.iter(|| volume(black_box(&p), &set, &conditioned(0.05, false)).unwrap())
    });
    g.bench_function("min_inverse_condition_0.085_cutting", |b| {
        b.iter(|| volume(black_box(&p), &set, &conditioned(0.085, false)).unwrap())
    });
    // the same two volumes with the Lipschitz certificate alone (the
    // search before the pencil certificate), in the same run
    let lipschitz = |min: f64| {
        let mut o = conditioned(min, false);
        o.line.conditioning_certificate =
            stewart_opt::workspace::conditioning::Certificate::Lipschitz;
        o
    };
    for min in [0.05, 0.085] {
        let (a, b) = (
            volume(&p, &set, &conditioned(min, false)).unwrap(),
            volume(&p, &set, &lipschitz(min)).unwrap(),
        );
        eprintln!(
            "c={min}: pencil V = {:.9} ({} rays), Lipschitz V = {:.9} ({} rays)",
            a.volume, a.rays, b.volume, b.rays
        );
    }
    g.bench_function("min_inverse_condition_0.05_no_crossing_lipschitz", |b| {
        b.iter(|| volume(black_box(&p), &set, &lipschitz(0.05)).unwrap())
    });
    g.bench_function("min_inverse_condition_0.085_cutting_lipschitz", |b| {
        b.iter(|| volume(black_box(&p), &set, &lipschitz(0.085)).unwrap())
    });
    g.bench_function("gci", |b| {
        b.iter(|| volume(black_box(&p), &set, &conditioned(0.0, true)).unwrap())
    });
    g.bench_function("tolerance_1e-6", |b| {
        b.iter(|| volume(black_box(&p), &set, &tight).unwrap())
    });
    g.finish();
}

/// Issue 18 item 1: one evaluation of the design optimiser's GCI objective
/// (the fixed-node GCI and its gradient in all seven design variables, with
/// the volume's and its gradient from the same rays) against one
/// fixed-node volume and one volume with its gradient on the same frozen
/// rule (the optimiser's default: 2 panels × 24 azimuths), in the same run.
fn bench_gci_gradient(c: &mut Criterion) {
    use stewart_opt::workspace::{
        fixed_node_gci, fixed_node_volume, gci_gradient, volume_gradient, Design, DesignVar,
        FrozenRule, LineOptions,
    };
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let d = Design::from_platform(&p).unwrap();
    let vars = DesignVar::ALL;
    let line = LineOptions::default();
    let rule = FrozenRule {
        centre: volume(&p, &set, &VolumeOptions::default())
            .unwrap()
            .centre
            .into(),
        panels: 2,
        azimuth: 24,
    };
    let g = gci_gradient(&d, &vars, &set, &rule, &line).unwrap();
    eprintln!(
        "frozen rule: V = {:.6}, GCI = {:.6}, {} rays",
        g.volume, g.gci, g.rays
    );
    let mut gr = c.benchmark_group("design_gci_objective");
    gr.sample_size(10);
    gr.bench_function("fixed_node_volume", |b| {
        b.iter(|| fixed_node_volume(black_box(&p), &set, &rule, &line).unwrap())
    });
    gr.bench_function("volume_gradient_7_vars", |b| {
        b.iter(|| volume_gradient(black_box(&d), &vars, &set, &rule, &line).unwrap())
    });
    gr.bench_function("fixed_node_gci", |b| {
        b.iter(|| fixed_node_gci(black_box(&p), &set, &rule, &line).unwrap())
    });
    gr.bench_function("gci_gradient_7_vars", |b| {
        b.iter(|| gci_gradient(black_box(&d), &vars, &set, &rule, &line).unwrap())
    });
    gr.finish();
}

/// A progress sink that counts rows with atomics, as the CLI's bar does.
struct Counter(AtomicU64);
impl Progress for Counter {
    fn set_total(&self, t: u64) {
        self.0.store(t, Ordering::Relaxed);
    }
    fn advance(&self, n: u64) {
        self.0.fetch_add(n, Ordering::Relaxed);
    }
}

criterion_group!(benches, bench, bench_issue18, bench_gci_gradient);
criterion_main!(benches);

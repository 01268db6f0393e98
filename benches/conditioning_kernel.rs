//! The 6×6 kernels of the conditioning search's evaluation (issue 18,
//! branch s5-speed), each against nalgebra's in the same run, and one
//! fixed-node volume with the sampled conditioning search at the start of
//! `problems/max_volume.toml`. Kept apart from `design.rs`, whose set-up runs
//! whole designs.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use stewart_opt::design::{DesignProblem, ScpOptions};
use stewart_opt::workspace::{find_centre, fixed_node_volume, frames, FrozenRule, LineOptions};

/// The 6×6 kernels of the conditioning search's evaluation (issue 18,
/// branch s5-speed): nalgebra's Cholesky factor and two solves, Gram matrix
/// and product against the hand-written ones (bit-identical results), on
/// the Gram matrices of the scaled Jacobian along a line through the
/// Standard Platform's workspace; and one fixed-node volume with the
/// sampled conditioning search (κ⁻¹ ≥ 0.05), what each of the optimiser's
/// iterations evaluates on `max_volume.toml`.
fn bench_kernels(c: &mut Criterion) {
    use nalgebra::{Cholesky, Vector3, Vector6};
    use stewart_opt::workspace::bracket::{gram, mul, Factor6};
    use stewart_opt::workspace::conditioning::{scaled_jacobian, Certificate};
    use stewart_opt::workspace::line::LegFrame;
    let pl = stewart_opt::Platform::standard();
    let frame = LegFrame::new(&pl, &nalgebra::Rotation3::identity());
    let js: Vec<_> = (0..64)
        .map(|k| {
            let q = Vector3::new(0.3, -0.2, 4.2 + 0.05 * k as f64);
            scaled_jacobian(&frame, &q)
        })
        .collect();
    let gs: Vec<_> = js.iter().map(gram).collect();
    let (b0, b1) = (
        Vector6::new(1.0, 0.5, -0.3, 0.2, 0.1, -0.7),
        Vector6::new(-0.2, 0.4, 0.9, -0.1, 0.3, 0.2),
    );
    let mut g = c.benchmark_group("conditioning_kernel");
    g.bench_function("64 x (6x6 Cholesky + 2 solves), nalgebra", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for m in &gs {
                let ch = Cholesky::new(*black_box(m)).unwrap();
                s += ch.solve(&b0)[0] + ch.solve(&b1)[5];
            }
            s
        })
    });
    g.bench_function("64 x (6x6 Cholesky + 2 solves), Factor6", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for m in &gs {
                let ch = Factor6::new(black_box(m)).unwrap();
                s += ch.solve(&b0)[0] + ch.solve(&b1)[5];
            }
            s
        })
    });
    g.bench_function("64 x (Gram + product), nalgebra", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for j in &js {
                let m = black_box(j).transpose() * black_box(j);
                s += (m * b0)[0];
            }
            s
        })
    });
    g.bench_function("64 x (Gram + product), hand", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for j in &js {
                let m = gram(black_box(j));
                s += mul(&m, &b0)[0];
            }
            s
        })
    });
    let p = DesignProblem::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/max_volume.toml"),
    )
    .unwrap();
    let d = p.start.clone();
    let pl = d.platform().unwrap();
    let line = LineOptions {
        min_inverse_condition: 0.05,
        conditioning_certificate: Certificate::Sampled,
        ..Default::default()
    };
    let opts = ScpOptions::default();
    let fr = frames(&pl, &p.objective).unwrap();
    let centre = find_centre(&fr, p.objective.mode, 12, &line).unwrap();
    let rule = FrozenRule {
        centre,
        panels: opts.panels,
        azimuth: opts.azimuth,
    };
    g.bench_function(
        "fixed-node volume, sampled kappa >= 0.05 (max_volume start)",
        |b| b.iter(|| black_box(fixed_node_volume(&pl, &p.objective, &rule, &line).unwrap())),
    );
    g.finish();
}

criterion_group!(benches, bench_kernels);
criterion_main!(benches);

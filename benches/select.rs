//! Pose selection and compensation (issue 11) on the FAU platform:
//! - selection of 30 poses from 2,000 feasible candidates for the 42
//!   conventional parameters (D criterion): the whole call (candidates,
//!   scaled identification Jacobians, greedy build-up + DETMAX/Fedorov
//!   exchange) and the exchange alone, against a random-restart exchange
//!   baseline (exchange from 5 random sets, best kept) in the same run;
//! - the criteria of one set from its information matrix (O1, O3, O4
//!   through observability's indices, D, A, E);
//! - the A-optimal convex relaxation (clarabel SOCP) on 120 candidates;
//! - compensation per pose: the conventional closed form (controller path)
//!   against the accurate model's per-leg Newton–Raphson.

use criterion::{criterion_group, criterion_main, Criterion as Bench};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use stewart_opt::calibration::compensate::{accurate_readings, conventional_readings};
use stewart_opt::calibration::select::{
    criteria, exchange, information, random_restart_exchange, relax_a_optimal, sample_candidates,
    scaled_blocks, CandidateOptions, Criterion, SelectOptions,
};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

fn candidates(p: &Platform, n: usize) -> Vec<Pose> {
    let o = CandidateOptions {
        count: n,
        ..CandidateOptions::default()
    };
    sample_candidates(p, &o, &())
        .unwrap()
        .candidates
        .iter()
        .map(|c| c.pose)
        .collect()
}

fn selection(c: &mut Bench) {
    let p = fau();
    let m = ConventionalModel::new(&p);
    let free: Vec<usize> = (0..42).collect();
    let so = SelectOptions {
        count: 30,
        criterion: Criterion::D,
        ..SelectOptions::default()
    };
    let mut g = c.benchmark_group("select");
    g.sample_size(10);
    g.bench_function(
        "whole call: 2000 candidates + Jacobians + greedy/exchange, K=30, m=42",
        |b| {
            b.iter(|| {
                let poses = candidates(&p, 2000);
                let blocks = scaled_blocks(&m, &poses, &free, p.plate_radius()).unwrap();
                black_box(exchange(&blocks, &so).unwrap().value)
            })
        },
    );
    let poses = candidates(&p, 2000);
    let blocks = scaled_blocks(&m, &poses, &free, p.plate_radius()).unwrap();
    let ours = exchange(&blocks, &so).unwrap();
    let base = random_restart_exchange(&blocks, &so, 5, 1).unwrap();
    eprintln!(
        "select: greedy+exchange D = {:.6} ({} exchanges); random-restart baseline (5 restarts) D = {:.6}",
        ours.value, ours.exchanges, base.value
    );
    let info = information(&blocks, &ours.indices);
    g.bench_function("criteria O1-O4, D, A, E of one set, K=30, m=42", |b| {
        b.iter(|| black_box(criteria(&info, 30).o1))
    });
    g.bench_function("greedy + exchange, K=30 of 2000, m=42", |b| {
        b.iter(|| black_box(exchange(&blocks, &so).unwrap().value))
    });
    g.bench_function(
        "baseline: exchange from 5 random sets, K=30 of 2000, m=42",
        |b| b.iter(|| black_box(random_restart_exchange(&blocks, &so, 5, 1).unwrap().value)),
    );
    let small: Vec<_> = blocks[..120].to_vec();
    let sa = SelectOptions {
        count: 10,
        criterion: Criterion::A,
        ..SelectOptions::default()
    };
    g.bench_function(
        "A-optimal relaxation (clarabel SOCP), 120 candidates, m=42",
        |b| b.iter(|| black_box(relax_a_optimal(&small, &sa).unwrap().bound)),
    );
    g.finish();
}

fn compensation(c: &mut Bench) {
    let p = fau();
    let poses = candidates(&p, 256);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let nominal = ConventionalModel::new(&p);
    let u = nominal
        .parameters()
        .map(|x| x + rng.random_range(-0.02..0.02));
    let conv = nominal.with_parameters(&u).unwrap();
    let acc = AccurateModel::new(&p);
    let d = DVector::from_fn(132, |_, _| rng.random_range(-1e-3..1e-3));
    let acc = acc.with_deviations(&d).unwrap();
    let mut g = c.benchmark_group("compensate");
    let mut k = 0;
    g.bench_function("conventional closed form, one pose", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            black_box(conventional_readings(&conv, &poses[k]))
        })
    });
    let mut k = 0;
    g.bench_function(
        "accurate per-leg Newton-Raphson, one pose (baseline)",
        |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                black_box(accurate_readings(&acc, &poses[k]).unwrap())
            })
        },
    );
    g.finish();
}

criterion_group!(benches, selection, compensation);
criterion_main!(benches);

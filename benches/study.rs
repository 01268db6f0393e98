//! The whole `problems/calibration.toml` study (issue 11's figure: ≤ 10 s on
//! the 2-core sandbox), and the same study with random instead of selected
//! measurement poses as the baseline of the same run.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;
use std::time::Duration;
use stewart_opt::calibration::study::{load_problem, run, PoseSource};

fn study(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("problems/calibration.toml");
    let selected = load_problem(&path, None).unwrap();
    let mut random = selected.clone();
    random.options.source = PoseSource::Random;
    let mut g = c.benchmark_group("calibration_study");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("calibration.toml (selected poses)", |b| {
        b.iter(|| run(&selected, &()).unwrap())
    });
    g.bench_function("calibration.toml with random poses (baseline)", |b| {
        b.iter(|| run(&random, &()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, study);
criterion_main!(benches);

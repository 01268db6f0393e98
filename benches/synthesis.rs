//! Prescribed-workspace synthesis (issue 9): `design problems/task_box.toml`
//! (three variables), and on a one-variable version of it (the stroke only,
//! radii fixed at the Standard Platform's) the synthesis against the
//! baseline — a bisection on S to 1e-6 with the project's constraint
//! checker at every task sample.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use stewart_opt::constraints::{check, ConstraintKind};
use stewart_opt::design::{synthesise, Synthesis, TaskProblem};

fn bisection(s: &Synthesis, lo: f64, hi: f64) -> f64 {
    let feasible = |x: f64| {
        let p = s.platform(&[x]).unwrap();
        s.poses().iter().all(|tp| {
            check(&p, &tp.pose)
                .margins
                .iter()
                .filter(|m| m.kind != ConstraintKind::Interference)
                .all(|m| m.holds())
        })
    };
    let (mut lo, mut hi) = (lo, hi);
    while hi - lo > 1e-6 {
        let m = 0.5 * (lo + hi);
        if feasible(m) {
            hi = m
        } else {
            lo = m
        }
    }
    hi
}

fn bench(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let p = TaskProblem::from_file(&dir.join("task_box.toml")).unwrap();
    let text = std::fs::read_to_string(dir.join("task_box.toml")).unwrap();
    let one = text
        .replace("Rb = { min = 2.0, max = 3.5 }\n", "")
        .replace("Rp = { min = 0.5, max = 2.0 }\n", "")
        .replace(
            "[[linear]]             # Rp <= 0.8 Rb\ncoefficients = { Rp = 1.0, Rb = -0.8 }\nmax = 0.0\n",
            "",
        );
    let p1 = TaskProblem::from_toml_str(&one, &dir.join("task_box_s.toml")).unwrap();
    assert_eq!(p1.variables.len(), 1);
    let r = synthesise(&p).unwrap();
    let r1 = synthesise(&p1).unwrap();
    let s1 = Synthesis::new(&p1, Default::default()).unwrap();
    let b1 = bisection(&s1, 0.5, 3.0);
    eprintln!(
        "synthesis task_box.toml: S = {:.6} ({} iterations, status {}); S only: synthesis {:.7}, bisection {b1:.7} ({} task samples)",
        r.objective,
        r.iterations,
        r.status.as_str(),
        r1.objective,
        s1.poses().len()
    );
    let mut g = c.benchmark_group("synthesis");
    g.sample_size(10);
    g.bench_function("task_box.toml (Rb, Rp, S; with dense verification)", |b| {
        b.iter(|| black_box(synthesise(&p).unwrap().objective))
    });
    g.bench_function("S only: synthesis (with dense verification)", |b| {
        b.iter(|| black_box(synthesise(&p1).unwrap().objective))
    });
    g.bench_function("S only: bisection to 1e-6 with the checker", |b| {
        b.iter(|| black_box(bisection(&s1, 0.5, 3.0)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The orientation box of issue 18 item 4: the rays of one frozen rule
//! through `set_on_line` (orientations sharing the line's work) against the
//! plain intersection of every orientation's feasible set, on
//! `problems/max_volume_box5.toml` (kept apart from `benches/design.rs`,
//! whose set-up runs whole designs); and the whole box design by the SCP
//! against a differential evolution on the same black box (same variables,
//! bounds, linear row and constraints, each candidate's volume by the
//! adaptive quadrature), with the 15-pose conditioning sample in place of
//! the workspace-wide bound (`sample_inverse_condition = 0.05`: the
//! certified workspace-wide search is too slow for a design yet).

mod objective;

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use stewart_opt::design::DesignProblem;
use stewart_opt::workspace::{find_centre, frames, LineOptions};

/// The orientation box of issue 18 item 4 (`problems/max_volume_box5.toml`,
/// 8 vertex orientations, mode all) at its start design: one frozen rule's
/// rays (4 panels x 15 nodes x 48 azimuths = 2,880) through
/// `set_on_line`, whose orientations share the line's work (closed forms of
/// every orientation first, then interference, then conditioning, on what
/// is left), against the plain intersection of every orientation's whole
/// feasible set (the baseline, written here on the public per-orientation
/// function), without and with the workspace-side conditioning bound.
fn bench_box(c: &mut Criterion) {
    use stewart_opt::workspace::line::IntervalSet;
    use stewart_opt::workspace::rays::{direction, ray_length};
    use stewart_opt::workspace::set::{orientation_on_line, set_bounding_box, set_on_line};
    use stewart_opt::workspace::SetMode;
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/max_volume_box5.toml");
    let p = DesignProblem::from_file(&file).unwrap();
    let pl = p.start.platform().unwrap();
    let fr = frames(&pl, &p.objective).unwrap();
    let plain_line = LineOptions::default();
    let centre = find_centre(&fr, p.objective.mode, 12, &plain_line).unwrap();
    let fr: Vec<_> = fr.into_iter().map(|f| f.with_origin(centre)).collect();
    let (lo, hi) = set_bounding_box(&fr, SetMode::All).unwrap();
    let t_max = ray_length(&centre, &lo, &hi);
    let rays: Vec<_> = (0..60)
        .flat_map(|i| {
            let mu = -1.0 + (i as f64 + 0.5) / 30.0;
            (0..48).map(move |k| direction(mu, (k as f64 + 0.5) * std::f64::consts::TAU / 48.0))
        })
        .collect();
    let shared = |line: &LineOptions| {
        let mut out = IntervalSet::empty();
        rays.iter()
            .map(|u| {
                set_on_line(&fr, SetMode::All, &centre, u, 0.0, t_max, line, &mut out);
                out.moment(2)
            })
            .sum::<f64>()
    };
    let plain = |line: &LineOptions| {
        let (mut one, mut tmp, mut acc) = (
            IntervalSet::empty(),
            IntervalSet::empty(),
            IntervalSet::empty(),
        );
        rays.iter()
            .map(|u| {
                let mut out = IntervalSet::domain(0.0, t_max);
                for f in &fr {
                    orientation_on_line(f, &centre, u, 0.0, t_max, line, &mut one, &mut tmp);
                    out.intersect_set_into(&one, &mut acc);
                    out = acc;
                }
                out.moment(2)
            })
            .sum::<f64>()
    };
    let cond_line = p.line_options();
    for line in [&plain_line, &cond_line] {
        let (a, b) = (shared(line), plain(line));
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
    }
    let mut g = c.benchmark_group("orientation box");
    g.sample_size(10);
    g.bench_function("2880 rays x 8 orientations, shared (set_on_line)", |b| {
        b.iter(|| black_box(shared(&plain_line)))
    });
    g.bench_function("2880 rays x 8 orientations, plain intersection", |b| {
        b.iter(|| black_box(plain(&plain_line)))
    });
    g.bench_function("2880 rays x 8 orientations, kappa >= 0.05, shared", |b| {
        b.iter(|| black_box(shared(&cond_line)))
    });
    g.bench_function("2880 rays x 8 orientations, kappa >= 0.05, plain", |b| {
        b.iter(|| black_box(plain(&cond_line)))
    });
    g.finish();
}

/// The box design (`max_volume_box5.toml` with the conditioning bound as
/// the 15-pose sample) by the SCP against differential evolution,
/// 16 designs × 20 generations (336 black-box volumes); the volumes and the
/// SCP's status and evaluation count printed to stderr.
fn bench_box_design(c: &mut Criterion) {
    use stewart_opt::design::{optimise, ScpOptions};
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/max_volume_box5.toml");
    let mut p = DesignProblem::from_file(&file).unwrap();
    p.sample_inverse_condition = p.min_inverse_condition.take();
    let opts = ScpOptions::for_problem(&p);
    let t = std::time::Instant::now();
    let r = optimise(&p, &opts, 1e-3, &()).unwrap();
    let scp_time = t.elapsed().as_secs_f64();
    let iterations: usize = r.local_optima.iter().map(|l| l.iterations).sum();
    let t = std::time::Instant::now();
    let de = objective::differential_evolution(&p, 16, 20, 7);
    let de_time = t.elapsed().as_secs_f64();
    eprintln!(
        "box design: SCP V = {:.4} ± {:.1e} (status {}, stop {}, {} iterations over {} starts, {:.1} s); differential evolution 16 x 21 = 336 volumes: best V = {de:.4} ({de_time:.1} s)",
        r.volume.volume,
        r.volume.volume_error,
        r.status.as_str(),
        r.optimum().stop.as_str(),
        iterations,
        r.local_optima.len(),
        scp_time
    );
    let mut g = c.benchmark_group("orientation box design");
    g.sample_size(10);
    g.bench_function("design max_volume_box5 (sample bound, 4 starts)", |b| {
        b.iter(|| black_box(optimise(&p, &opts, 1e-3, &()).unwrap().volume.volume))
    });
    g.bench_function("differential evolution, 16 x 21 designs", |b| {
        b.iter(|| black_box(objective::differential_evolution(&p, 16, 20, 7)))
    });
    g.finish();
}

criterion_group!(benches, bench_box, bench_box_design);
criterion_main!(benches);

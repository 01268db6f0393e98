//! The orientation box of issue 18 item 4: the rays of one frozen rule
//! through `set_on_line` (orientations sharing the line's work) against the
//! plain intersection of every orientation's feasible set, on
//! `problems/max_volume_box5.toml` (kept apart from `benches/design.rs`,
//! whose set-up runs whole designs).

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

criterion_group!(benches, bench_box);
criterion_main!(benches);

//! The design optimiser at kinks of the volume (issue 9): an optimum on the
//! ridge `tilt_b = tilt_p` (at zero rotation the base and plate joint cones
//! of a leg coincide there) against a dense grid, the nonsmooth
//! stationarity measure (gradient sampling) on and off the ridge and on a
//! smooth case, and the progress messages.

use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use stewart_opt::design::{
    optimise, DesignProblem, DesignStatus, Scp, ScpOptions, StepKind, StopReason,
};
use stewart_opt::progress::Progress;
use stewart_opt::workspace::{
    find_centre, fixed_node_volume, frames, volume, DesignVar, FrozenRule, LineOptions,
    VolumeOptions,
};

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn parse(text: &str) -> DesignProblem {
    DesignProblem::from_toml_str(text, &problems().join("test_kink.toml")).unwrap()
}

const HEAD: &str = "name = \"t\"\nplatform = \"standard.toml\"\n";

/// tilt_b and tilt_p alone, everything else the Standard Platform.
fn tilts() -> DesignProblem {
    parse(&format!(
        "{HEAD}[variables]\ntilt_b = {{ min = 0.0, max = 20.0, start = 2.0 }}\ntilt_p = {{ min = 0.0, max = 20.0, start = 12.0 }}\n[solver]\nstarts = 1\n"
    ))
}

fn adaptive(p: &DesignProblem, tb: f64, tp: f64) -> f64 {
    let pl = p
        .start
        .with(DesignVar::TiltB, tb)
        .with(DesignVar::TiltP, tp)
        .platform()
        .unwrap();
    volume(&pl, &p.objective, &VolumeOptions::default())
        .unwrap()
        .volume
}

/// Dense grid of the adaptive volume: 2° over the box, then 0.5° over ±2°
/// around its best, then 0.25° over ±0.5° around that (resolution 0.25°). Returns (tb, tp, V); computed once for
/// the tests of this file.
fn dense_grid(p: &DesignProblem) -> (f64, f64, f64) {
    static GRID: OnceLock<(f64, f64, f64)> = OnceLock::new();
    *GRID.get_or_init(|| grid_search(p))
}

fn grid_search(p: &DesignProblem) -> (f64, f64, f64) {
    let best = |pts: Vec<(f64, f64)>| {
        pts.into_par_iter()
            .map(|(a, b)| (a, b, adaptive(p, a, b)))
            .collect::<Vec<_>>()
            .into_iter()
            .fold((0.0, 0.0, 0.0), |m, x| if x.2 > m.2 { x } else { m })
    };
    // around (c0, c1): (2k + 1)² points spaced h, inside the box
    let around = |c: (f64, f64, f64), k: i32, h: f64| -> Vec<(f64, f64)> {
        (-k..=k)
            .flat_map(|i| (-k..=k).map(move |j| (i, j)))
            .map(|(i, j)| {
                (
                    (c.0 + h * i as f64).clamp(0.0, 20.0),
                    (c.1 + h * j as f64).clamp(0.0, 20.0),
                )
            })
            .collect()
    };
    let coarse = best(around((10.0, 10.0, 0.0), 5, 2.0));
    let medium = best(around(coarse, 4, 0.5));
    best(around(medium, 2, 0.25))
}

#[test]
fn a_ridge_optimum_matches_the_dense_grid_and_is_certified_nonsmooth_stationary() {
    let p = tilts();
    // The volume is flat along the ridge near its optimum (0.01 % over
    // ±0.25°): the default frozen rule (2 panels, 24 azimuths) shifts the
    // optimum of the objective the optimiser sees by its quadrature error
    // (to 15.06° against the grid's 14.75°, volume 7e-5 below); a finer
    // rule puts it within the grid's resolution.
    let opts = ScpOptions {
        panels: 4,
        azimuth: 48,
        ..Default::default()
    };
    let r = optimise(&p, &opts, 1e-3, &()).unwrap();
    let l = r.optimum();
    assert_eq!(l.stop, StopReason::NonsmoothStationary, "{:#?}", l.history);
    assert_eq!(r.status, DesignStatus::Solved);
    let st = &l.stationarity;
    assert!(st.stationary && st.measure <= st.tolerance, "{st:?}");
    // certified at the final radius: `ε_min`, or the volume's resolution
    // radius (where it cannot change by more than its tolerance) if larger,
    // at most ε₀/10 (at least one shrink)
    let d = ScpOptions::default();
    assert!(
        st.epsilon >= d.min_sampling_radius * (1.0 - 1e-9)
            && st.epsilon <= 0.1 * d.sampling_radius * (1.0 + 1e-9),
        "{st:?}"
    );
    assert!(l.history.iter().any(|i| i.step == StepKind::ShrinkEpsilon));
    assert!(st.samples > p.variables.len());
    // the run went through the nonsmooth phase (bundle steps at the kink)
    assert!(l.history.iter().any(|i| i.step == StepKind::Bundle));
    let g = dense_grid(&p);
    assert!(
        (l.x[0] - g.0).abs() <= 0.25 + 1e-9 && (l.x[1] - g.1).abs() <= 0.25 + 1e-9,
        "optimum {:?} vs grid {g:?}",
        l.x
    );
    assert!(
        r.volume.volume >= g.2 * (1.0 - 2e-3),
        "{} vs grid {g:?}",
        r.volume.volume
    );
    // on the ridge, and the certificate's weights sit on both of its sides
    assert!((l.x[0] - l.x[1]).abs() < 0.05, "{:?}", l.x);
    let side = |f: &dyn Fn(&Vec<f64>) -> bool| -> f64 {
        st.points
            .iter()
            .zip(&st.weights)
            .filter(|(x, _)| f(x))
            .map(|(_, w)| w)
            .sum()
    };
    let above = side(&|x| x[0] > x[1]);
    let below = side(&|x| x[0] < x[1]);
    assert!(
        above > 0.05 && below > 0.05,
        "weights {above} / {below}: {st:?}"
    );
}

#[test]
fn the_measure_is_small_on_the_ridge_optimum_and_large_off_it() {
    let p = tilts();
    let scp = Scp::new(&p, ScpOptions::default()).unwrap();
    let g = dense_grid(&p);
    // the grid optimum is on the ridge (to its resolution)
    assert!((g.0 - g.1).abs() <= 0.25 + 1e-9, "{g:?}");
    // at the grid point the sample must reach across the grid's resolution
    let on = scp.stationarity_at(&[g.0, g.1], 0.25 / 20.0, 3).unwrap();
    // interior points off the ridge, not at a bound
    let off = scp.stationarity_at(&[4.0, 12.0], 1e-4, 3).unwrap();
    let off2 = scp.stationarity_at(&[10.0, 6.0], 1e-4, 3).unwrap();
    assert!(
        on.measure < 0.1 * off.measure.min(off2.measure),
        "{on:?} {off:?} {off2:?}"
    );
    assert!(on.measure < 2e-2, "{on:?}");
    assert!(!off.stationary && !off2.stationary, "{off:?} {off2:?}");
    assert!(off.active.is_empty(), "no bound near (4, 12): {off:?}");
    // off the ridge the volume is smooth: the measure is the gradient's norm
    // (relative volume, scaled variables), checked by central differences of
    // the optimiser's objective (the fixed-node volume on a rule centred in
    // the design's workspace)
    let line = LineOptions::default();
    let o = ScpOptions::default();
    let at = |tb: f64, tp: f64| {
        p.start
            .with(DesignVar::TiltB, tb)
            .with(DesignVar::TiltP, tp)
            .platform()
            .unwrap()
    };
    let p0 = at(4.0, 12.0);
    let fr = frames(&p0, &p.objective).unwrap();
    let rule = FrozenRule {
        centre: find_centre(&fr, p.objective.mode, 12, &line).unwrap(),
        panels: o.panels,
        azimuth: o.azimuth,
    };
    let fv = |tb: f64, tp: f64| fixed_node_volume(&at(tb, tp), &p.objective, &rule, &line).unwrap();
    let h = 1e-3;
    let v = fv(4.0, 12.0);
    let d0 = (fv(4.0 + h, 12.0) - fv(4.0 - h, 12.0)) / (2.0 * h);
    let d1 = (fv(4.0, 12.0 + h) - fv(4.0, 12.0 - h)) / (2.0 * h);
    let fd = 20.0 * (d0 * d0 + d1 * d1).sqrt() / v;
    assert!(
        (off.measure - fd).abs() <= 0.02 * fd,
        "measure {} vs finite differences {fd}",
        off.measure
    );
    // and the weights are on the design's own side of the ridge
    assert!(off.points.iter().all(|x| x[0] < x[1]));
}

#[test]
fn on_a_smooth_problem_the_measure_agrees_with_the_kkt_check() {
    let p = parse(&format!(
        "{HEAD}[variables]\nRp = {{ min = 0.6, max = 2.0 }}\nalpha_p = {{ min = 5.0, max = 55.0 }}\n[solver]\nstarts = 1\n"
    ));
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &()).unwrap();
    let l = r.optimum();
    assert!(l.stop.converged(), "{:?}", l.stop);
    assert!(l.kkt.stationarity < 2e-3, "{:?}", l.kkt);
    assert!(l.stationarity.stationary, "{:?}", l.stationarity);
    assert!(l.stationarity.measure < 2e-3, "{:?}", l.stationarity);
    // the same bound binds in both (names of the certificate's cone)
    let smooth: Vec<&str> = l.active.iter().map(|a| a.name.as_str()).collect();
    for a in &l.stationarity.active {
        if a.multiplier > 1e-3 {
            assert!(smooth.contains(&a.name.as_str()), "{a:?} vs {smooth:?}");
        }
    }
    // at the start, not stationary in either sense
    let scp = Scp::new(&p, ScpOptions::default()).unwrap();
    let s0 = scp.stationarity_at(&l.start, 1e-4, 1).unwrap();
    assert!(s0.measure > 10.0 * s0.tolerance, "{s0:?}");
}

struct Recorder {
    total: AtomicU64,
    done: AtomicU64,
    messages: Mutex<Vec<String>>,
}

impl Progress for Recorder {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn message(&self, text: &str) {
        self.messages.lock().unwrap().push(text.to_string());
    }
}

#[test]
fn progress_says_start_iteration_and_volume_and_the_bar_advances() {
    let p = parse(&format!(
        "{HEAD}[variables]\nRp = {{ min = 0.6, max = 2.0 }}\n[solver]\nstarts = 2\n"
    ));
    let rec = Recorder {
        total: AtomicU64::new(0),
        done: AtomicU64::new(0),
        messages: Mutex::new(Vec::new()),
    };
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &rec).unwrap();
    let total = rec.total.load(Ordering::Relaxed);
    assert!(total > 0);
    assert_eq!(rec.done.load(Ordering::Relaxed), total, "the bar ends full");
    let msgs = rec.messages.lock().unwrap();
    let iterations: usize = r.local_optima.iter().map(|l| l.history.len()).sum();
    assert_eq!(msgs.len(), iterations, "one message per iteration");
    let mut seen = [false; 2];
    for m in msgs.iter() {
        // "start k of n, iteration i, volume v"
        let parts: Vec<&str> = m.split(", ").collect();
        assert_eq!(parts.len(), 3, "{m}");
        let k: usize = parts[0]
            .strip_prefix("start ")
            .and_then(|x| x.strip_suffix(" of 2"))
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{m}"));
        assert!((1..=2).contains(&k), "{m}");
        seen[k - 1] = true;
        let i: usize = parts[1]
            .strip_prefix("iteration ")
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{m}"));
        assert!(i >= 1 && i <= ScpOptions::default().max_iterations, "{m}");
        let v: f64 = parts[2]
            .strip_prefix("volume ")
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("{m}"));
        assert!(v.is_finite() && v > 0.0, "{m}");
        // the volume is that start's iterate's after iteration i
        let l = r
            .local_optima
            .iter()
            .find(|l| l.start_index == k - 1)
            .unwrap();
        let h = &l.history[i - 1];
        assert!((h.volume - v).abs() <= 1e-4 * v.max(1.0), "{m} vs {h:?}");
    }
    assert!(seen[0] && seen[1], "both starts report");
}

#[test]
fn bad_sampling_options_are_refused() {
    let p = tilts();
    for (o, field) in [
        (
            ScpOptions {
                samples: 2,
                ..Default::default()
            },
            "samples",
        ),
        (
            ScpOptions {
                samples: 5000,
                ..Default::default()
            },
            "samples",
        ),
        (
            ScpOptions {
                sampling_radius: f64::NAN,
                ..Default::default()
            },
            "sampling_radius",
        ),
        (
            ScpOptions {
                min_sampling_radius: 0.1,
                ..Default::default()
            },
            "min_sampling_radius",
        ),
        (
            ScpOptions {
                stationarity_tolerance: 0.0,
                ..Default::default()
            },
            "stationarity_tolerance",
        ),
    ] {
        match Scp::new(&p, o) {
            Err(stewart_opt::design::DesignError::InvalidOption { field: f, .. }) => {
                assert_eq!(f, field)
            }
            Err(e) => panic!("{field}: {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    let scp = Scp::new(&p, ScpOptions::default()).unwrap();
    assert!(scp.stationarity_at(&[1.0], 1e-3, 1).is_err());
    assert!(scp.stationarity_at(&[1.0, f64::INFINITY], 1e-3, 1).is_err());
    assert!(scp.stationarity_at(&[1.0, 2.0], 0.0, 1).is_err());
}

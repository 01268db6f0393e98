//! Progress that really advances (issue 8, class 3): the workspace volume
//! and the orientation-convergence study report one unit per quadrature
//! row, grow their total as the adaptive rule refines, end with position =
//! total, and compute the same volume with and without a progress sink;
//! and the work estimates made before starting match the work done.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use stewart_opt::estimate;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::poses::{PoseSet, PoseSetKind};
use stewart_opt::progress::Progress;
use stewart_opt::tolerance::{
    accuracy_work, monte_carlo, AccuracyOptions, ErrorSource, Tolerances,
};
use stewart_opt::workspace::convergence_line_solves;
use stewart_opt::workspace::volume::ROWS_PER_PANEL;
use stewart_opt::workspace::{
    orientation_convergence, orientation_convergence_with_progress, volume, volume_with_progress,
    OrientationSet, RpyBox, SetMode, VolumeOptions, VolumeStatus,
};
use stewart_opt::Platform;
use stewart_opt::{Pose, Unit};

/// Records every call: the advances, the totals, and whether the position
/// ever went past the announced total or the total ever shrank.
#[derive(Default)]
struct Recorder {
    position: AtomicU64,
    advances: AtomicU64,
    totals: Mutex<Vec<u64>>,
    overrun: AtomicBool,
    messages: Mutex<Vec<String>>,
}

impl Progress for Recorder {
    fn set_total(&self, total: u64) {
        self.totals.lock().unwrap().push(total);
    }
    fn advance(&self, n: u64) {
        let pos = self.position.fetch_add(n, Ordering::SeqCst) + n;
        self.advances.fetch_add(1, Ordering::SeqCst);
        let total = self.totals.lock().unwrap().last().copied().unwrap_or(0);
        if pos > total {
            self.overrun.store(true, Ordering::SeqCst);
        }
    }
    fn message(&self, text: &str) {
        self.messages.lock().unwrap().push(text.to_string());
    }
}

impl Recorder {
    fn position(&self) -> u64 {
        self.position.load(Ordering::SeqCst)
    }
    fn final_total(&self) -> u64 {
        self.totals.lock().unwrap().last().copied().unwrap_or(0)
    }
    /// The totals never shrink (the bar only grows).
    fn monotone(&self) -> bool {
        self.totals.lock().unwrap().windows(2).all(|w| w[0] <= w[1])
    }
}

/// Rows an adaptive volume computed: 15 per initial panel and 30 per split.
fn rows_computed(panels: usize, initial: usize) -> u64 {
    (2 * panels as u64 - initial as u64) * ROWS_PER_PANEL
}

#[test]
fn volume_progress_advances_per_row_and_ends_at_the_total() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let opts = VolumeOptions::default();
    let rec = Recorder::default();
    let with = volume_with_progress(&p, &set, &opts, &rec).unwrap();
    let without = volume(&p, &set, &opts).unwrap();
    assert_eq!(with, without, "progress must not change the result");
    assert_eq!(with.status, VolumeStatus::Solved);
    assert!(
        with.panels > opts.initial_panels,
        "the default rule refines"
    );
    let rows = rows_computed(with.panels, opts.initial_panels);
    assert_eq!(
        rec.advances.load(Ordering::SeqCst),
        rows,
        "one advance a row"
    );
    assert_eq!(rec.position(), rows);
    assert_eq!(rec.final_total(), rows, "final position = final total");
    assert!(rec.monotone(), "totals only grow");
    assert!(
        !rec.overrun.load(Ordering::SeqCst),
        "position never past the total"
    );
    // the total grew with the refinement, from the initial rule
    let totals = rec.totals.lock().unwrap().clone();
    assert_eq!(totals[0], opts.initial_panels as u64 * ROWS_PER_PANEL);
    assert_eq!(totals.len(), 1 + with.panels - opts.initial_panels);
}

#[test]
fn dexterous_box_volume_and_empty_workspace_report_honestly() {
    let p = Platform::standard();
    let set = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 10.0), 2, SetMode::All);
    let opts = VolumeOptions {
        tolerance: 1e-2,
        ..Default::default()
    };
    let rec = Recorder::default();
    let r = volume_with_progress(&p, &set, &opts, &rec).unwrap();
    assert_eq!(r, volume(&p, &set, &opts).unwrap());
    assert_eq!(rec.position(), rows_computed(r.panels, opts.initial_panels));
    assert_eq!(rec.position(), rec.final_total());
    // an empty workspace (no orientation is feasible anywhere): total 0, no advance
    let tilted = OrientationSet::rpy_deg(0.0, 89.0, 0.0);
    let rec = Recorder::default();
    let e = volume_with_progress(&p, &tilted, &VolumeOptions::default(), &rec).unwrap();
    assert_eq!(e.status, VolumeStatus::Empty);
    assert_eq!(rec.position(), 0);
    assert_eq!(rec.final_total(), 0);
}

#[test]
fn convergence_progress_covers_every_sampling() {
    let p = Platform::standard();
    let rpy = RpyBox::uniform(0.0, 10.0);
    let ns = [2, 3];
    let opts = VolumeOptions {
        tolerance: 1e-2,
        ..Default::default()
    };
    let rec = Recorder::default();
    let with =
        orientation_convergence_with_progress(&p, &rpy, SetMode::All, &ns, &opts, &rec).unwrap();
    assert_eq!(
        with,
        orientation_convergence(&p, &rpy, SetMode::All, &ns, &opts).unwrap()
    );
    // rows of both volumes, recomputed one by one
    let rows: u64 = ns
        .iter()
        .map(|&n| {
            let r = volume(
                &p,
                &OrientationSet::sampled_box(&rpy, n, SetMode::All),
                &opts,
            )
            .unwrap();
            rows_computed(r.panels, opts.initial_panels)
        })
        .sum();
    assert!(rows >= 2 * 2 * ROWS_PER_PANEL);
    assert_eq!(rec.advances.load(Ordering::SeqCst), rows);
    assert_eq!(rec.position(), rows);
    assert_eq!(rec.final_total(), rows);
    assert!(rec.monotone());
    assert!(!rec.overrun.load(Ordering::SeqCst));
    assert_eq!(rec.messages.lock().unwrap().len(), ns.len());
}

/// For a frozen rule (no refinement) the estimate is exact: the line solves
/// at the quadrature nodes are rows × azimuths × orientations, and the rays
/// the volume reports (nodes plus kink bisections) lie within the stated
/// upper bound.
#[test]
fn estimate_is_exact_for_a_frozen_rule() {
    let p = Platform::standard();
    let set = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 5.0), 2, SetMode::All);
    let centre = volume(&p, &set, &VolumeOptions::default()).unwrap().centre;
    let opts = VolumeOptions::frozen(centre.into(), 3, 24, 1e-3);
    let e = opts.line_solves(set.rotations.len());
    let rec = Recorder::default();
    let r = volume_with_progress(&p, &set, &opts, &rec).unwrap();
    assert_eq!(r.panels, 3);
    let node_solves = rec.position() * opts.azimuth as u64 * set.rotations.len() as u64;
    assert_eq!(e.units, node_solves);
    assert_eq!(e.units, 3 * 15 * 24 * 8);
    let solves = r.rays as u64 * set.rotations.len() as u64;
    assert!(
        solves >= e.units && solves <= e.max_units,
        "{solves} vs {e:?}"
    );
    assert!(e.seconds.is_finite() && e.seconds > 0.0);
}

/// For adaptive rules the estimate counts the initial rule (a lower bound)
/// and the budget (an upper bound); on the benchmarked cases the work done
/// is within the stated factor [`estimate::TYPICAL_REFINEMENT`] of the
/// initial rule (measured: 6.4, 1.8, 3.6 and 6.1 for the cases below).
const ADAPTIVE_FACTOR: f64 = estimate::TYPICAL_REFINEMENT as f64;

#[test]
fn estimate_is_within_the_stated_factor_for_adaptive_rules() {
    let p = Platform::standard();
    let cases = [
        (OrientationSet::identity(), 1e-3),
        (OrientationSet::identity(), 1e-2),
        (
            OrientationSet::sampled_box(&RpyBox::uniform(0.0, 10.0), 2, SetMode::All),
            1e-2,
        ),
        (
            OrientationSet::sampled_box(&RpyBox::uniform(-5.0, 5.0), 2, SetMode::Any),
            1e-2,
        ),
    ];
    for (set, tolerance) in cases {
        let opts = VolumeOptions {
            tolerance,
            ..Default::default()
        };
        let e = opts.line_solves(set.rotations.len());
        let r = volume(&p, &set, &opts).unwrap();
        let solves = r.rays as u64 * set.rotations.len() as u64;
        let ratio = solves as f64 / e.units as f64;
        eprintln!(
            "{:?} tol {tolerance}: {solves} solves, estimate {}, ratio {ratio:.2}",
            set.mode, e.units
        );
        assert!(
            solves >= e.units && solves <= e.max_units,
            "{solves} vs {e:?}"
        );
        assert!(
            ratio <= ADAPTIVE_FACTOR,
            "ratio {ratio} beyond {ADAPTIVE_FACTOR}"
        );
    }
}

#[test]
fn convergence_estimate_sums_its_samplings() {
    let rpy = RpyBox::uniform(0.0, 10.0);
    let opts = VolumeOptions::default();
    let e = convergence_line_solves(&rpy, &[2, 3, 4], &opts);
    assert_eq!(e.units, (8 + 27 + 64) * 30 * 32);
    assert!(e.max_units > e.units);
    assert!(e.line().contains("convergence study"));
}

/// The accuracy estimate is the number of forward-kinematics solves the
/// Monte Carlo really does: every (draw, pose, source) is counted by the
/// run's statistics as a converged solve or a failure.
#[test]
fn accuracy_estimate_is_the_solve_count_of_a_run() {
    let platform = Platform::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml"),
    )
    .unwrap();
    let model = AccurateModel::new(&platform);
    let tol = Tolerances::dissertation(Unit::Ft);
    let poses = vec![
        Pose::from_rpy_deg(0.0, 0.0, 5.5, 0.0, 0.0, 0.0),
        Pose::from_rpy_deg(2.0, -1.0, 5.0, 10.0, -5.0, 5.0),
        Pose::from_rpy_deg(-0.5, 1.5, 6.5, -8.0, 6.0, 0.0),
    ];
    let sets = vec![
        PoseSet::new("a", PoseSetKind::Listed, poses[..2].to_vec()),
        PoseSet::new("b", PoseSetKind::Listed, poses[2..].to_vec()),
    ];
    let sources = [ErrorSource::All, ErrorSource::Base];
    let opts = AccuracyOptions {
        draws: 7,
        rng_seed: 5,
        ..AccuracyOptions::default()
    };
    let e = accuracy_work(opts.draws, poses.len(), sources.len());
    let mc = monte_carlo(&model, &tol, &sets, &sources, &opts, &()).unwrap();
    let done: usize = mc
        .sources
        .iter()
        .flat_map(|s| &s.sets)
        .flat_map(|s| &s.stats)
        .map(|p| p.count + p.failures)
        .sum();
    assert_eq!(e.units, done as u64);
    assert_eq!(e.units, 7 * 3 * 2);
    assert_eq!(e.max_units, e.units);
    // no overflow, no inf, for absurd sizes (refused by the cap before work)
    let huge = accuracy_work(usize::MAX, usize::MAX, 5);
    assert_eq!(huge.units, u64::MAX);
    assert!(huge.seconds.is_finite());
}

/// The command line prints the estimate on stderr before the work (unless
/// `--quiet`), and puts it in the one JSON object on stdout.
#[test]
fn workspace_cli_prints_and_reports_the_estimate() {
    let dir = std::env::temp_dir().join(format!("stewart-progress-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy("problems/standard.toml", dir.join("standard.toml")).unwrap();
    let problem = dir.join("box.toml");
    std::fs::write(
        &problem,
        "name = \"box\"\nplatform = \"standard.toml\"\n[workspace]\nroll = [0.0, 10.0]\n\
         pitch = [0.0, 10.0]\nyaw = [0.0, 10.0]\nsamples = 2\nconvergence = [2, 3]\n\
         azimuth = 16\ntolerance = 1e-2\n",
    )
    .unwrap();
    let run = |quiet: bool, out: &str| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_stewart-opt"));
        c.arg("workspace")
            .arg(&problem)
            .args(["--json", "--out"])
            .arg(dir.join(out));
        if quiet {
            c.arg("--quiet");
        }
        c.output().unwrap()
    };
    let o = run(false, "a");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let e = &v["estimate"];
    // 8 orientations and the study n = 2, 3 (8 + 27), 30 rows × 16 azimuths
    assert_eq!(e["units"].as_u64(), Some((8 + 8 + 27) * 30 * 16));
    assert!(e["max_units"].as_u64().unwrap() > e["units"].as_u64().unwrap());
    assert!(e["seconds"].as_f64().unwrap().is_finite());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("workspace: 20,640 line solves under the initial rule over 8 orientation(s) and a convergence study of 2 sampling(s)"),
        "{err}"
    );
    let q = run(true, "b");
    assert!(q.status.success());
    assert!(
        q.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&q.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

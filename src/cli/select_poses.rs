//! `stewart-opt select-poses PLATFORM --count K`: choose K of N feasible
//! candidate poses that maximise an observability criterion of the scaled
//! identification Jacobian (issue 11; library: `calibration::select`).
//! Writes the poses CSV (`--out`, columns of `ik --poses`) and the report
//! folder (criterion against random sets, the poses in XY and XZ, criterion
//! against K).

use super::io::POSE_COLUMNS;
use super::progress::bar;
use super::{
    build_model, check_new_file, load_platform, print_json, write_new_file, CliError, Global,
    ModelArgs,
};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use stewart_opt::calibration::select::{
    criteria, exchange, free_parameters, information, random_set_values, relax_a_optimal,
    relax_d_optimal, round_and_polish, sample_candidates, scaled_blocks, CandidateOptions,
    CriteriaValues, Criterion, Relaxation, SelectError, SelectOptions, Selection,
};
use stewart_opt::pose::Pose;
use stewart_opt::report::svg::{Mark, Plot, Series};
use stewart_opt::report::Report;
use stewart_opt::KinematicModel;

/// Random sets the selection is compared with.
const RANDOM_SETS: usize = 500;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Greedy build-up and DETMAX/Fedorov exchange.
    Exchange,
    /// A- or D-optimal convex relaxation (clarabel cones), rounded, polished by exchange.
    Relax,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// Number of poses K to select.
    #[arg(long)]
    pub count: usize,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Free parameters: comma-separated names or globs (`b*,off?`); default all.
    #[arg(long, value_name = "SET")]
    pub free: Option<String>,
    /// Criterion to maximise: O1, O3, O4, D, A or E.
    #[arg(long, default_value = "D")]
    pub criterion: String,
    /// Selection method.
    #[arg(long, value_enum, default_value = "exchange")]
    pub method: Method,
    /// Number of candidate poses N.
    #[arg(long, default_value_t = 2000)]
    pub candidates: usize,
    /// Smallest relative margin of every candidate on every constraint (as `check` computes it);
    /// at most 1000 draws per candidate (at least 100000) are tried.
    #[arg(long, default_value_t = 0.05)]
    pub margin: f64,
    /// Largest |roll|, |pitch|, |yaw| of the candidates (degrees).
    #[arg(long, default_value_t = 10.0, value_name = "DEG")]
    pub max_angle: f64,
    /// Seed of the candidate draws and random sets.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the selected poses to this CSV (never overwritten).
    #[arg(long, value_name = "POSES.csv")]
    pub out: Option<PathBuf>,
    /// Report folder (default: reports/<platform name>/select_poses/).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Do not write the report folder.
    #[arg(long)]
    pub no_report: bool,
}

fn input(e: SelectError) -> CliError {
    match e {
        SelectError::Model(m) => CliError::Failed(m.to_string()),
        SelectError::Relaxation(m) => CliError::Failed(format!("convex relaxation: {m}")),
        e => CliError::Input(e.to_string()),
    }
}

/// A finite number or `null`.
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

fn criteria_json(c: &CriteriaValues) -> Value {
    json!({
        "O1": num(c.o1), "O3": num(c.o3), "O4": num(c.o4),
        "D": num(c.d), "A": num(c.a), "E": num(c.e), "rank": c.rank, "poses": c.poses,
    })
}

/// A value for text output: scientific, or `n/a (rank deficient)`.
fn show(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6e}")
    } else {
        "n/a (rank deficient)".into()
    }
}

/// A value for CSV output: empty when not finite.
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn pose_row(p: &Pose) -> Vec<String> {
    p.to_array_deg().iter().map(|v| format!("{v}")).collect()
}

/// Tilt of a pose: the angle of its rotation (degrees).
fn tilt_deg(p: &Pose) -> f64 {
    Pose::identity().rotation_distance(p).to_degrees()
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let criterion = Criterion::parse(&args.criterion).ok_or_else(|| {
        CliError::Input(format!(
            "--criterion: '{}' is not one of O1, O3, O4, D, A, E",
            args.criterion
        ))
    })?;
    if args.method == Method::Relax && !matches!(criterion, Criterion::A | Criterion::D) {
        return Err(CliError::Input(format!(
            "--method relax solves the A- or D-optimal relaxation (second-order and exponential cones); criterion {} needs a PSD cone, use --method exchange",
            criterion.name()
        )));
    }
    if !(args.max_angle.is_finite() && (0.0..=60.0).contains(&args.max_angle)) {
        return Err(CliError::Input(format!(
            "--max-angle must be in [0, 60] degrees (got {})",
            args.max_angle
        )));
    }
    let copts = CandidateOptions {
        count: args.candidates,
        margin: args.margin,
        max_angle: args.max_angle.to_radians(),
        seed: args.seed,
        // about 60 draws a candidate at the default margin on the FAU platform
        max_attempts: args
            .candidates
            .saturating_mul(1000)
            .clamp(100_000, 20_000_000),
    };
    copts.validate().map_err(input)?;
    let model = build_model(&platform, &args.model)?;
    let names = model.parameter_names();
    let free = free_parameters(&model, args.free.as_deref()).map_err(input)?;
    let sopts = SelectOptions {
        count: args.count,
        criterion,
        ..SelectOptions::default()
    };
    // K against the parameters and N before any work
    sopts.validate(args.candidates, free.len()).map_err(input)?;
    if let Some(out) = &args.out {
        check_new_file(out, "--out")?;
    }
    let report_dir = (!args.no_report).then(|| {
        args.report.clone().unwrap_or_else(|| {
            PathBuf::from("reports")
                .join(platform.name())
                .join("select_poses")
        })
    });
    // The report folder is checked before any work (the one mechanism).
    let report_out = match &report_dir {
        Some(d) => Some(super::output_dir(d, global)?),
        None => None,
    };

    let estimate = copts.work();
    super::announce(&estimate, global);
    let progress = bar(global.quiet, "candidates");
    let set = sample_candidates(&platform, &copts, &progress).map_err(input)?;
    progress.finish_and_clear();
    let poses: Vec<Pose> = set.candidates.iter().map(|c| c.pose).collect();
    let scale = platform.plate_radius();
    let blocks = scaled_blocks(&model, &poses, &free, scale).map_err(input)?;

    let (selection, relaxation, rounded): (Selection, Option<Relaxation>, Option<Selection>) =
        match args.method {
            Method::Exchange => (exchange(&blocks, &sopts).map_err(input)?, None, None),
            Method::Relax => {
                let r = if criterion == Criterion::D {
                    relax_d_optimal(&blocks, &sopts)
                } else {
                    relax_a_optimal(&blocks, &sopts)
                }
                .map_err(input)?;
                let (rounded, polished) = round_and_polish(&blocks, &r, &sopts);
                (polished, Some(r), Some(rounded))
            }
        };
    let random = random_set_values(&blocks, args.count, criterion, RANDOM_SETS, args.seed);
    let mut sorted: Vec<f64> = random.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let beaten = random.iter().filter(|&&v| v < selection.value).count();
    let chosen: Vec<Pose> = selection.indices.iter().map(|&i| poses[i]).collect();

    let mut written = None;
    if let Some(out) = &args.out {
        let text = stewart_opt::report::csv_text(&POSE_COLUMNS, chosen.iter().map(pose_row))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        write_new_file(out, "--out", &text)?;
        written = Some(out.display().to_string());
    }
    let mut report_path = None;
    if let (Some(dir), Some(o)) = (&report_dir, &report_out) {
        o.create().map_err(CliError::Output)?;
        let progress = bar(global.quiet, "criterion vs K");
        let p = write_report(
            dir, &platform, args, criterion, &blocks, &poses, &selection, &sorted, &sopts,
            &progress,
        )
        .map_err(|e| CliError::Failed(e.to_string()))?;
        progress.finish_and_clear();
        report_path = Some(p.display().to_string());
    }

    let unit = platform.units().as_str();
    if global.json {
        let rows: Vec<Value> = selection
            .indices
            .iter()
            .map(|&i| {
                let a = poses[i].to_array_deg();
                json!({"candidate": i, "x": a[0], "y": a[1], "z": a[2], "roll_deg": a[3],
                       "pitch_deg": a[4], "yaw_deg": a[5], "margin": set.candidates[i].margin})
            })
            .collect();
        let relax = relaxation.as_ref().map(|r| {
            json!({"status": r.status, "iterations": r.iterations, "pool": r.pool.len(),
                   "bound_applies_to": "sets of K distinct poses of the pool (the first candidates); the polished set may use any candidate",
                   "bound": num(r.bound), "primal": num(r.primal), "gap": r.gap,
                   "residuals": r.residuals,
                   "rounded_value": num(rounded.as_ref().map(|s| s.value).unwrap_or(f64::NAN)),
                   "support": r.weights.iter().filter(|&&w| w > 1e-6).count()})
        });
        print_json(&json!({
            "command": "select-poses",
            "estimate": estimate,
            "platform": platform.name(),
            "units": unit,
            "model": format!("{:?}", args.model.model).to_lowercase(),
            "criterion": criterion.name(),
            "method": format!("{:?}", args.method).to_lowercase(),
            "count": args.count,
            "free_parameters": free.iter().map(|&k| names[k].clone()).collect::<Vec<_>>(),
            "scaling": {"length_scale": scale, "length_unit": unit, "angle_scale_rad": 1.0},
            "candidates": {"count": poses.len(), "attempts": set.attempts, "margin": args.margin,
                           "max_angle_deg": args.max_angle, "seed": args.seed},
            "value": num(selection.value),
            "criteria": criteria_json(&selection.criteria),
            "status": selection.status,
            "exchanges": selection.exchanges,
            "random_sets": {"count": RANDOM_SETS, "median": num(median),
                            "best": num(*sorted.last().unwrap_or(&f64::NAN)),
                            "worst": num(sorted[0]), "beaten": beaten},
            "relaxation": relax,
            "poses": rows,
            "out": written,
            "report_dir": report_path,
        }));
        return rank_status(&selection, free.len());
    }
    println!(
        "platform {} ({unit}), {} model, {} free parameters, criterion {} ({:?})",
        platform.name(),
        format!("{:?}", args.model.model).to_lowercase(),
        free.len(),
        criterion.name(),
        args.method
    );
    println!(
        "candidates: {} (relative margin >= {}, |angles| <= {} deg, seed {}, {} draws)",
        poses.len(),
        args.margin,
        args.max_angle,
        args.seed,
        set.attempts
    );
    println!(
        "selected {} poses: {} = {} ({:?}, {} exchanges); random sets of {}: median {}, best {}; beats {beaten} of {RANDOM_SETS}",
        args.count,
        criterion.name(),
        show(selection.value),
        selection.status,
        selection.exchanges,
        args.count,
        show(median),
        show(sorted.last().copied().unwrap_or(f64::NAN))
    );
    let c = &selection.criteria;
    println!(
        "criteria: O1 {}  O3 {}  O4 {}  D {}  A {}  E {}  rank {}/{}",
        show(c.o1),
        show(c.o3),
        show(c.o4),
        show(c.d),
        show(c.a),
        show(c.e),
        c.rank,
        free.len()
    );
    if let Some(r) = &relaxation {
        println!(
            "relaxation: {} in {} iterations on the first {} candidates; bound for K-sets of those {}, duality gap {:.1e}; rounded {}, polished over all candidates {}",
            r.status,
            r.iterations,
            r.pool.len(),
            show(r.bound),
            r.gap,
            show(rounded.as_ref().map(|s| s.value).unwrap_or(f64::NAN)),
            show(selection.value)
        );
    }
    println!(
        "{:>5} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10} {:>8}",
        "cand", "x", "y", "z", "roll", "pitch", "yaw", "margin"
    );
    for &i in &selection.indices {
        let a = poses[i].to_array_deg();
        println!(
            "{i:>5} {:>12.6} {:>12.6} {:>12.6} {:>10.4} {:>10.4} {:>10.4} {:>8.4}",
            a[0], a[1], a[2], a[3], a[4], a[5], set.candidates[i].margin
        );
    }
    if let Some(w) = written {
        println!("poses: {w}");
    }
    if let Some(r) = report_path {
        println!("report: {r}");
    }
    rank_status(&selection, free.len())
}

/// A rank-deficient selection is reported (exit code 1) after its output.
fn rank_status(selection: &Selection, free: usize) -> Result<(), CliError> {
    if selection.status == stewart_opt::calibration::select::SelectStatus::RankDeficient {
        return Err(CliError::Failed(format!(
            "the selected poses identify only {} of the {free} free parameters (rank {}): some free parameters cannot be told apart from pose measurements; fix some of them (narrow --free)",
            selection.criteria.rank, selection.criteria.rank
        )));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn write_report(
    dir: &Path,
    platform: &stewart_opt::Platform,
    args: &Args,
    criterion: Criterion,
    blocks: &[nalgebra::DMatrix<f64>],
    poses: &[Pose],
    selection: &Selection,
    random_sorted: &[f64],
    sopts: &SelectOptions,
    progress: &super::progress::Bar,
) -> Result<PathBuf, stewart_opt::report::ReportError> {
    let unit = platform.units().as_str();
    let name = criterion.name();
    let mut report = Report::new(dir, "select_poses", "Optimal pose selection")?;

    // 1. the chosen set against the distribution over random sets
    let n = random_sorted.len() as f64;
    let cdf: Vec<(f64, f64)> = random_sorted
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, &v)| (v, (k + 1) as f64 / n))
        .collect();
    let mut plot = Plot::new(
        format!(
            "criterion {name} of {} random feasible sets of {} poses (CDF) and of the selected set",
            random_sorted.len(),
            args.count
        ),
        format!("criterion {name} (scaled identification Jacobian)"),
        "fraction of random sets below",
    )
    .with(Series::new("random sets", cdf.clone()).with_mark(Mark::Line));
    if selection.value.is_finite() {
        plot = plot.with(
            Series::new(
                "selected set",
                vec![(selection.value, 0.0), (selection.value, 1.0)],
            )
            .with_mark(Mark::Line)
            .with_colour(3),
        );
    }
    report.plot(
        "criterion_vs_random.svg",
        &plot,
        "Empirical distribution of the criterion over random feasible sets of the same size (same candidates), and the selected set's value (vertical line).",
    )?;
    report.csv(
        "random_sets.csv",
        &["criterion", "fraction_below"],
        cdf.iter()
            .map(|(v, f)| vec![format!("{v}"), format!("{f}")]),
        "The random sets' criterion values, sorted (a value of -inf, i.e. a rank-deficient set, is left out).",
    )?;

    // 2. the chosen poses in XY and XZ, coloured by tilt
    let bins = [0.0, 2.5, 5.0, 7.5, 10.0, f64::INFINITY];
    for (file, (a, b), label) in [
        ("poses_xy.svg", (0usize, 1usize), ("x", "y")),
        ("poses_xz.svg", (0usize, 2usize), ("x", "z")),
    ] {
        let mut plot = Plot::new(
            format!(
                "selected poses ({} of {} candidates), {label:?} view, coloured by tilt",
                args.count,
                poses.len()
            ),
            format!("{} [{unit}]", label.0),
            format!("{} [{unit}]", label.1),
        );
        plot.equal_aspect = true;
        plot = plot.with(
            Series::new(
                "candidates",
                poses
                    .iter()
                    .map(|p| (p.position[a], p.position[b]))
                    .collect(),
            )
            .with_mark(Mark::Points)
            .with_colour(7),
        );
        for w in 0..bins.len() - 1 {
            let pts: Vec<(f64, f64)> = selection
                .indices
                .iter()
                .map(|&i| &poses[i])
                .filter(|p| {
                    let t = tilt_deg(p);
                    t >= bins[w] && t < bins[w + 1]
                })
                .map(|p| (p.position[a], p.position[b]))
                .collect();
            if !pts.is_empty() {
                let label = if bins[w + 1].is_finite() {
                    format!("selected, tilt {}–{} deg", bins[w], bins[w + 1])
                } else {
                    format!("selected, tilt >= {} deg", bins[w])
                };
                plot = plot.with(
                    Series::new(label, pts)
                        .with_mark(Mark::Points)
                        .with_colour(w),
                );
            }
        }
        report.plot(
            file,
            &plot,
            &format!("Selected poses (coloured by the angle of their rotation) among all candidates (grey), {}{} view.", label.0, label.1),
        )?;
    }
    report.csv(
        "selected_poses.csv",
        &[
            "candidate",
            "x",
            "y",
            "z",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "tilt_deg",
        ],
        selection.indices.iter().map(|&i| {
            let mut r = vec![i.to_string()];
            r.extend(pose_row(&poses[i]));
            r.push(format!("{}", tilt_deg(&poses[i])));
            r
        }),
        &format!("The selected poses (lengths in {unit}, angles in degrees)."),
    )?;

    // 3. criterion against K
    let m = blocks[0].ncols();
    let kmin = m.div_ceil(6).max(1);
    let kmax = (2 * args.count).min(blocks.len()).max(kmin);
    let steps = 6usize;
    let mut ks: Vec<usize> = (0..steps)
        .map(|s| kmin + (kmax - kmin) * s / (steps - 1))
        .collect();
    ks.push(args.count);
    ks.sort_unstable();
    ks.dedup();
    progress.0.set_length(ks.len() as u64);
    let mut rows = Vec::new();
    for &k in &ks {
        let so = SelectOptions { count: k, ..*sopts };
        let s = if k == args.count {
            selection.clone()
        } else {
            exchange(blocks, &so)
                .map_err(|e| stewart_opt::report::ReportError::Data(e.to_string()))?
        };
        let mut r = random_set_values(blocks, k, criterion, 100, args.seed ^ k as u64);
        r.sort_by(f64::total_cmp);
        rows.push((k, s.value, r[r.len() / 2]));
        progress.0.inc(1);
    }
    let finite =
        |v: &[(usize, f64, f64)], pick: fn(&(usize, f64, f64)) -> f64| -> Vec<(f64, f64)> {
            v.iter()
                .filter(|t| pick(t).is_finite())
                .map(|t| (t.0 as f64, pick(t)))
                .collect()
        };
    let plot = Plot::new(
        format!("criterion {name} against the number of poses K"),
        "number of poses K",
        format!("criterion {name}"),
    )
    .with(Series::new("selected (exchange)", finite(&rows, |t| t.1)))
    .with(Series::new(
        "median of 100 random sets",
        finite(&rows, |t| t.2),
    ));
    report.plot(
        "criterion_vs_k.svg",
        &plot,
        "Criterion of the selected set and the median random set against K (the minimum K is the smallest with 6K >= free parameters).",
    )?;
    report.csv(
        "criterion_vs_k.csv",
        &["K", "selected", "random_median"],
        rows.iter()
            .map(|(k, s, r)| vec![k.to_string(), cell(*s), cell(*r)]),
        "Criterion against K (empty: rank-deficient set).",
    )?;
    let c = criteria(&information(blocks, &selection.indices), args.count);
    report.text(&format!(
        "Platform `{}` ({unit}), {} model, {m} free parameters; {} candidates with relative margin >= {} and |angles| <= {} deg (seed {}). \
Criterion {name} on the scaled identification Jacobian (lengths in units of the plate radius {}, angles in rad).\n\n\
Selected {} poses ({:?}): {name} = {}; the median of {} random feasible sets of the same size is {}, the best {}.\n\n\
All criteria of the selected set: O1 {}, O3 {}, O4 {}, D {}, A {}, E {}, rank {}/{m}.\n",
        platform.name(),
        format!("{:?}", args.model.model).to_lowercase(),
        poses.len(),
        args.margin,
        args.max_angle,
        args.seed,
        platform.plate_radius(),
        args.count,
        args.method,
        show(selection.value),
        random_sorted.len(),
        show(random_sorted[random_sorted.len() / 2]),
        show(random_sorted.last().copied().unwrap_or(f64::NAN)),
        show(c.o1), show(c.o3), show(c.o4), show(c.d), show(c.a), show(c.e), c.rank,
    ));
    report.finish(&format!("Platform {}", platform.name()), None)
}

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
use std::path::PathBuf;
use stewart_opt::calibration::select::{
    compare_with_random, criterion_against_k, exchange, free_parameters, relax_a_optimal,
    relax_d_optimal, round_and_polish, sample_candidates, scaled_blocks, CandidateOptions,
    CriteriaValues, Criterion, Relaxation, SelectError, SelectOptions, Selection,
};
use stewart_opt::pose::Pose;
pub(super) use stewart_opt::report::select::{pose_row, show, SelectView};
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
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// Number of poses K to select.
    #[arg(long, required_unless_present = "add", conflicts_with = "add")]
    pub count: Option<usize>,
    /// Add K poses to the poses already measured (`--poses EXISTING.csv`): the existing ones stay, the K added maximise the criterion of the union.
    #[arg(long, value_name = "K", requires = "poses")]
    pub add: Option<usize>,
    /// The poses already measured (CSV x,y,z,roll_deg,pitch_deg,yaw_deg), with --add.
    #[arg(long, value_name = "EXISTING.csv", requires = "add")]
    pub poses: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Free parameters: comma-separated names or globs (`b*,off?`; a leading `-` removes); default all.
    #[arg(long, value_name = "SET", allow_hyphen_values = true)]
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

/// A selection error, typed through the library's one error (its kind
/// gives the exit code, its field the flag).
pub(super) fn input(e: SelectError) -> CliError {
    CliError::from(e)
}

/// A finite number or `null`.
pub(super) fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

pub(super) fn criteria_json(c: &CriteriaValues) -> Value {
    json!({
        "O1": num(c.o1), "O3": num(c.o3), "O4": num(c.o4),
        "D": num(c.d), "A": num(c.a), "E": num(c.e), "rank": c.rank, "poses": c.poses,
    })
}

/// What `select-poses` and `select-poses --add` both start from, checked
/// before any work.
pub(super) struct Setup {
    pub platform: stewart_opt::Platform,
    pub criterion: Criterion,
    pub copts: CandidateOptions,
    pub model: stewart_opt::model::Model,
    pub free: Vec<usize>,
}

/// Read and check the platform, criterion, method, output paths, candidate
/// options, model and free set.
pub(super) fn setup(args: &Args) -> Result<Setup, CliError> {
    let platform = load_platform(&args.platform)?;
    let criterion = Criterion::parse(&args.criterion).ok_or_else(|| CliError::Arg {
        arg: "--criterion".into(),
        message: format!(
            "'{}' is not one of O1, O3, O4, D, A, E",
            stewart_opt::input::truncate_echo(&args.criterion)
        ),
    })?;
    if args.method == Method::Relax && !matches!(criterion, Criterion::A | Criterion::D) {
        return Err(CliError::Arg {
            arg: "--method".into(),
            message: format!(
                "relax solves the A- or D-optimal relaxation (second-order and exponential cones); criterion {} needs a PSD cone, use --method exchange",
                criterion.name()
            ),
        });
    }
    super::distinct_outputs(&[
        ("--out", args.out.as_deref()),
        ("--report", args.report.as_deref()),
    ])?;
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
    let free = free_parameters(&model, args.free.as_deref()).map_err(input)?;
    Ok(Setup {
        platform,
        criterion,
        copts,
        model,
        free,
    })
}

/// The output paths of `select-poses` (with or without `--add`), checked
/// before any work: `--out` must be a new file, the report folder
/// (`--report`, default `reports/<platform>/select_poses/`) one this
/// program may write. `None` with `--no-report`.
pub(super) fn check_outputs(
    args: &Args,
    platform: &stewart_opt::Platform,
    global: Global,
) -> Result<(Option<PathBuf>, Option<stewart_opt::report::OutputDir>), CliError> {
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
    let report_out = match &report_dir {
        Some(d) => Some(super::output_dir_for(d, global, "--report")?),
        None => None,
    };
    Ok((report_dir, report_out))
}

/// `select-poses` without `--add` (that is [`super::select_add::run`]).
pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let Setup {
        platform,
        criterion,
        copts,
        model,
        free,
    } = setup(args)?;
    let names = model.parameter_names();
    let count = args.count.unwrap_or(0);
    let sopts = SelectOptions {
        count,
        criterion,
        ..SelectOptions::default()
    };
    // K against the parameters and N before any work
    sopts.validate(args.candidates, free.len()).map_err(input)?;
    let (report_dir, report_out) = check_outputs(args, &platform, global)?;

    // Work counted by every factor: candidates × selected poses, for the
    // selection and (with a report) the criterion-against-K figure's.
    let counts = stewart_opt::calibration::select::selection_counts(
        free.len(),
        sopts.count,
        copts.count,
        report_dir.is_some(),
    );
    let figure: u64 = counts[1..].iter().map(|&k| k as u64).sum();
    stewart_opt::work::check_sum(
        "candidate-pose pairs",
        &[
            &[
                ("candidates", copts.count as u64),
                ("count", sopts.count as u64),
            ],
            &[("candidates", copts.count as u64), ("", figure)],
        ],
        stewart_opt::work::MAX_SELECTION_PAIRS,
    )?;
    // The estimate from a pilot of the same work (draws and a selection).
    let estimate = stewart_opt::calibration::select::selection_estimate(
        &platform,
        &model,
        &free,
        platform.plate_radius(),
        &copts,
        &sopts,
        &counts,
    );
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
    let random = compare_with_random(
        &blocks,
        count,
        criterion,
        RANDOM_SETS,
        args.seed,
        selection.value,
    );
    let (sorted, median, beaten) = (&random.sorted, random.median, random.beaten);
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
        o.create().map_err(CliError::from)?;
        let progress = bar(global.quiet, "criterion vs K");
        let k_rows = criterion_against_k(&blocks, &selection, &sopts, 100, args.seed, &progress)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        progress.finish_and_clear();
        let model_name = format!("{:?}", args.model.model).to_lowercase();
        let method = format!("{:?}", args.method);
        let view = SelectView {
            platform: platform.name(),
            unit: platform.units().as_str(),
            model: &model_name,
            method: &method,
            criterion,
            count,
            parameters: free.len(),
            margin: args.margin,
            max_angle_deg: args.max_angle,
            seed: args.seed,
            plate_radius: platform.plate_radius(),
            poses: &poses,
            selection: &selection,
            random: &random,
            k_rows: &k_rows,
        };
        let p = stewart_opt::report::select::write(dir, &view)
            .map_err(|e| CliError::Failed(e.to_string()))?;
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
            "count": count,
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
        count,
        criterion.name(),
        show(selection.value),
        selection.status,
        selection.exchanges,
        count,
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

//! The `select-poses` command's arguments and what its two variants (a
//! new set, `cli/select_poses.rs`; `--add` to a measured set,
//! `cli/select_add.rs`) share: the checked setup, the output checks and
//! the criteria's JSON.

use super::{build_model, check_new_file, load_platform, CliError, Global, ModelArgs};
use serde_json::{json, Value};
use std::path::PathBuf;
use stewart_opt::calibration::select::{
    free_parameters, CandidateOptions, CriteriaValues, Criterion, SelectError,
};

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
pub fn input(e: SelectError) -> CliError {
    CliError::from(e)
}

/// A finite number or `null`.
pub fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

pub fn criteria_json(c: &CriteriaValues) -> Value {
    json!({
        "O1": num(c.o1), "O3": num(c.o3), "O4": num(c.o4),
        "D": num(c.d), "A": num(c.a), "E": num(c.e), "rank": c.rank, "poses": c.poses,
    })
}

/// What `select-poses` and `select-poses --add` both start from, checked
/// before any work.
pub struct Setup {
    pub platform: stewart_opt::Platform,
    pub criterion: Criterion,
    pub copts: CandidateOptions,
    pub model: stewart_opt::model::Model,
    pub free: Vec<usize>,
}

/// Read and check the platform, criterion, method, output paths, candidate
/// options, model and free set.
pub fn setup(args: &Args) -> Result<Setup, CliError> {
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
pub fn check_outputs(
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

//! Command-line front end: one file per command; each parses its arguments,
//! calls the library and prints text or one JSON object (`--json`).
//!
//! Exit codes: 0 success, 1 a computation failed (e.g. forward kinematics did
//! not converge), 2 bad input (arguments, files, values).

mod accuracy;
mod check;
mod compensate;
mod design;
mod fk;
mod identify;
mod ik;
mod io;
mod noise_args;
mod observe;
mod platform;
mod progress;
mod select_add;
mod select_poses;
mod simulate_calibration;
mod sweep;
mod workspace;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_opt::model::Model;
use stewart_opt::Platform;

/// Design, workspace evaluation and kinematic calibration of Stewart–Gough platforms.
#[derive(Debug, Parser)]
#[command(name = "stewart-opt", version, about, long_about = None)]
pub struct Cli {
    /// Print one JSON object on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    /// Hide progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inverse kinematics: leg readings for poses (eqs. 2.2-2.3).
    Ik(ik::Args),
    /// Forward kinematics: poses from leg readings (eq. 4.1).
    Fk(fk::Args),
    /// Every constraint's margin at poses, and which one binds (section 2.1.2).
    Check(check::Args),
    /// The validated platform: joints, mounting directions, limits, and the poses at Lmin, mid-stroke and Lmax.
    Platform(platform::Args),
    /// Workspace volume ± estimate, z-range, boundary shares and the report folder (section 2.2).
    Workspace(workspace::Args),
    /// The parameter studies of section 2.3 defined in a problem file, with figures and data.
    Sweep(sweep::Args),
    /// Design optimisation: the platform with the largest workspace under bounds and constraints (section 2.3).
    Design(design::Args),
    /// Pose accuracy under manufacturing tolerances (section 4.2): Monte Carlo, first order, figures.
    Accuracy(accuracy::Args),
    /// Observability of a parameter set from a pose set: singular values, rank, O1-O5, null space, base set.
    Observe(observe::Args),
    /// Parameter identification from measured poses and readings (chapter 5).
    Identify(identify::Args),
    /// Choose K measurement poses that maximise an observability criterion (sections 5.2-5.3).
    SelectPoses(select_poses::Args),
    /// Leg readings that put the identified platform at target poses (chapter 6).
    Compensate(compensate::Args),
    /// The end-to-end calibration study: simulate, identify, compensate (section 5.3, chapter 6).
    SimulateCalibration(simulate_calibration::Args),
}

/// `--force`, on the commands that write a report folder only.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ForceArg {
    /// Write into a report folder that holds files this program did not
    /// write (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
}

/// Global flags every command sees.
#[derive(Debug, Clone, Copy)]
pub struct Global {
    pub json: bool,
    pub quiet: bool,
    /// `--force`: write reports into a folder with files this program did not write.
    pub force: bool,
}

/// Refuse an output file (chosen by `flag`, e.g. `--out`) that exists,
/// whose folder does not, or where no file can be created, before any work:
/// files are never overwritten ([`stewart_opt::output::check_new`]).
pub fn check_new_file(path: &Path, flag: &str) -> Result<(), CliError> {
    stewart_opt::output::check_new(path).map_err(|error| CliError::Output {
        flag: flag.to_string(),
        error,
    })
}

/// Write `text` to the new file `path` with the one race-free writer
/// ([`stewart_opt::output::write_new`]: exclusive temporary, then a link
/// that never replaces a file).
pub fn write_new_file(path: &Path, flag: &str, text: &str) -> Result<(), CliError> {
    stewart_opt::output::write_new(path, text.as_bytes()).map_err(|error| match error {
        stewart_opt::report::ReportError::Refused { .. } => CliError::Output {
            flag: flag.to_string(),
            error,
        },
        e => CliError::Failed(e.to_string()),
    })
}

/// Refuse two output flags naming the same path (`--out X --report X`)
/// before any work.
pub fn distinct_outputs(outputs: &[(&str, Option<&Path>)]) -> Result<(), CliError> {
    let key = |p: &Path| {
        let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        abs.components().collect::<PathBuf>()
    };
    for (i, (fa, a)) in outputs.iter().enumerate() {
        for (fb, b) in &outputs[i + 1..] {
            if let (Some(a), Some(b)) = (a, b) {
                if key(a) == key(b) {
                    return Err(CliError::Arg {
                        arg: fb.to_string(),
                        message: format!(
                            "`{}` is also given to {fa}; give each output its own path",
                            a.display()
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The library's fields (option names, e.g. `count`, `free`) and the flags
/// that set them: the one table by which the command line names a library
/// error's field as the user gave it. Library messages name fields in
/// backticks (`` `count` ``); the command line prints the flag instead.
pub const FLAGS: &[(&str, &str)] = &[
    ("count", "--count"),
    ("candidates", "--candidates"),
    ("margin", "--margin"),
    ("max_angle", "--max-angle"),
    ("free", "--free"),
    ("max_iterations", "--max-iterations"),
    ("tsvd_tolerance", "--tsvd-tolerance"),
    ("tikhonov_weight", "--tikhonov-weight"),
    ("rank_tolerance", "--rank-tolerance"),
    ("residual", "--residual"),
    ("method", "--method"),
    ("model", "--model"),
    ("params", "--params"),
    ("seed", "--seed"),
    ("force", "--force"),
    ("out", "--out"),
    ("pose", "--pose"),
    ("poses", "--poses"),
    ("measurements", "MEASUREMENTS"),
    ("noise_position", "--noise-position"),
    ("noise_rotation", "--noise-rotation-deg"),
    ("noise_reading", "--noise-reading"),
    ("loss_scale", "--loss-scale"),
    ("tracker_start", "--tracker-frame"),
    ("target_start", "--target-offset"),
];

/// The flag that sets library field `field`, from [`FLAGS`].
pub fn flag_of(field: &str) -> Option<&'static str> {
    FLAGS.iter().find(|(f, _)| *f == field).map(|(_, g)| *g)
}

/// `message` with every backticked library field of [`FLAGS`] written as
/// its flag (`` `count` 30 `` → `--count 30`).
pub fn with_flags(message: &str) -> String {
    let mut out = message.to_string();
    for (f, g) in FLAGS {
        out = out.replace(&format!("`{f}`"), g);
    }
    out
}

/// The flag a library error is about: its field's flag, or the first flag
/// its message names in backticks. Only bad values ([`ErrorKind::Invalid`])
/// are named by flag; a file's errors keep the file's key path.
///
/// [`ErrorKind::Invalid`]: stewart_opt::ErrorKind::Invalid
fn lib_flag(e: &stewart_opt::Error) -> Option<&'static str> {
    if e.kind() != stewart_opt::ErrorKind::Invalid {
        return None;
    }
    if let Some(g) = e.field().and_then(flag_of) {
        return Some(g);
    }
    let m = e.to_string();
    FLAGS
        .iter()
        .filter_map(|(f, g)| m.find(&format!("`{f}`")).map(|k| (k, *g)))
        .min()
        .map(|(_, g)| g)
}

/// `doc` without its `estimate` key: a pilot-timed estimate differs from run
/// to run, so report files (which `reports/regenerate.sh` rebuilds byte for
/// byte) leave it out; the `--json` output keeps it.
pub fn without_timing(doc: &serde_json::Value) -> serde_json::Value {
    let mut d = doc.clone();
    if let Some(m) = d.as_object_mut() {
        m.remove("estimate");
    }
    d
}

/// Print a work estimate on stderr before long work, unless `--quiet`
/// (with `--json` too: stdout stays one object, which carries the estimate).
pub fn announce(estimate: &stewart_opt::estimate::Estimate, global: Global) {
    if !global.quiet {
        eprintln!("{}", estimate.line());
    }
}

/// A command's failure, mapped to the exit code: 1 for a computation that
/// failed, 2 for bad input of any kind (arguments, files, values, output
/// paths). With `--json` it is printed as one JSON object on stdout,
/// `{"error": {"kind", "message", "file", "line", "field"}}` (see [`CliError::to_json`]).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input described by a message only: exit code 2.
    #[error("{0}")]
    Input(String),
    /// A computation failed: exit code 1.
    #[error("{0}")]
    Failed(String),
    /// A bad command-line argument (`arg` is its flag, e.g. `--tolerance`): exit code 2.
    #[error("{arg}: {message}")]
    Arg { arg: String, message: String },
    /// A bad input file (file, line and field are known): exit code 2.
    #[error("{0}")]
    File(stewart_opt::input::FileError),
    /// An output path that cannot be used, found before any work: exit code 2.
    /// The message names the flag that chooses the path (`--out`, `--report`).
    #[error("{flag}: {}", with_flags(&error.to_string()))]
    Output {
        flag: String,
        error: stewart_opt::report::ReportError,
    },
    /// A library error: its kind gives the exit code and the JSON `kind`,
    /// and a bad value's field is named by the flag that set it ([`FLAGS`]).
    #[error("{}", lib_message(.0))]
    Lib(stewart_opt::Error),
}

fn lib_message(e: &stewart_opt::Error) -> String {
    let m = e.to_string();
    if e.kind() == stewart_opt::ErrorKind::File {
        // A file's keys are named as spelt in the file.
        return m;
    }
    let m = with_flags(&m);
    match lib_flag(e) {
        Some(flag) if !m.contains(flag) => format!("{flag}: {m}"),
        _ => m,
    }
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Failed(_) => 1,
            CliError::Lib(e) => e.exit_code(),
            _ => 2,
        }
    }

    /// The kind named in the JSON error object.
    pub fn kind(&self) -> &'static str {
        use stewart_opt::ErrorKind as K;
        match self {
            CliError::Input(_) => "input",
            CliError::Failed(_) => "failed",
            CliError::Arg { .. } => "argument",
            CliError::File(_) => "file",
            CliError::Output { .. } => "output",
            CliError::Lib(e) => match e.kind() {
                K::File => "file",
                K::Invalid if lib_flag(e).is_some() => "argument",
                K::Invalid => "input",
                K::Output | K::Write => "output",
                _ => "failed",
            },
        }
    }

    /// `{"error": {"kind", "message", "file", "line", "field"}}`; absent
    /// parts are `null`. `message` is the full text also printed on stderr.
    pub fn to_json(&self) -> serde_json::Value {
        let (file, line, field) = match self {
            CliError::File(e) => (
                Some(e.file().display().to_string()),
                e.line(),
                e.field().map(str::to_string),
            ),
            CliError::Arg { arg, .. } => (None, None, Some(arg.clone())),
            CliError::Output { flag, error } => (
                error.path().map(|p| p.display().to_string()),
                None,
                Some(flag.clone()),
            ),
            CliError::Lib(e) => (
                e.file().map(|p| p.display().to_string()),
                e.line(),
                lib_flag(e)
                    .map(str::to_string)
                    .or_else(|| e.field().map(str::to_string)),
            ),
            _ => (None, None, None),
        };
        serde_json::json!({ "error": {
            "kind": self.kind(),
            "message": stewart_opt::input::short_numbers(&self.to_string()),
            "file": file,
            "line": line,
            "field": field,
        }})
    }
}

impl From<stewart_opt::input::FileError> for CliError {
    /// A file error without a file is a bad command-line value whose
    /// "field" is the flag (the numeric checks of [`stewart_opt::input`]
    /// are used for both).
    fn from(e: stewart_opt::input::FileError) -> Self {
        match e {
            stewart_opt::input::FileError::Invalid {
                file,
                field,
                message,
                ..
            } if file.as_os_str().is_empty() => CliError::Arg {
                arg: flag_of(&field).map(str::to_string).unwrap_or(field),
                message,
            },
            e => CliError::File(e),
        }
    }
}

impl From<stewart_opt::Error> for CliError {
    fn from(e: stewart_opt::Error) -> Self {
        match e {
            stewart_opt::Error::File(f) => f.into(),
            e => CliError::Lib(e),
        }
    }
}

/// Every wing's error reaches the command line through [`stewart_opt::Error`]
/// (typed, no string round trip): `?` works on each.
macro_rules! through_library_error {
    ($($t:ty),* $(,)?) => {$(
        impl From<$t> for CliError {
            fn from(e: $t) -> Self {
                stewart_opt::Error::from(e).into()
            }
        }
    )*};
}
through_library_error!(
    stewart_opt::ModelError,
    stewart_opt::PlatformError,
    stewart_opt::model::SelectionError,
    stewart_opt::calibration::CalibrationError,
    stewart_opt::calibration::select::SelectError,
    stewart_opt::design::DesignError,
    stewart_opt::design::synthesis::SynthesisError,
    stewart_opt::design::stationarity::StationarityError,
    stewart_opt::workspace::WorkspaceError,
    stewart_opt::tolerance::ToleranceError,
    stewart_opt::report::ReportError,
);

/// Print a warning on stderr (also with `--json`: stdout keeps its one object).
pub fn warn(message: &str) {
    eprintln!("warning: {}", stewart_opt::input::short_numbers(message));
}

/// Which kinematic model to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelKind {
    /// Joints as points: 42 parameters (chapter 2, section 4.1).
    Conventional,
    /// Joint-link trains of D-H transforms: 132 parameters (chapter 3, section 4.1).
    Accurate,
}

/// Model selection flags shared by `ik` and `fk`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Kinematic model.
    #[arg(long, value_enum, default_value = "conventional")]
    pub model: ModelKind,
    /// Parameter file for the model (TOML).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
}

/// The poses a command works on: one on the command line or a CSV file.
#[derive(Debug, clap::Args)]
pub struct PoseArgs {
    /// One pose: x,y,z,roll,pitch,yaw (angles in degrees; roll about Z, pitch about Y, yaw about X).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z,ROLL,PITCH,YAW")]
    pub pose: Option<String>,
    /// CSV file of poses with columns x,y,z,roll_deg,pitch_deg,yaw_deg.
    #[arg(long, value_name = "FILE.csv")]
    pub poses: Option<PathBuf>,
}

impl PoseArgs {
    /// The poses, each with a label naming where it came from.
    pub fn read(&self) -> Result<Vec<(String, stewart_opt::Pose)>, CliError> {
        io::poses(&self.pose, &self.poses)
    }

    /// The poses, each value checked against the platform before any work
    /// ([`pose_checks`]): a bad value names `--pose` and the column, or the
    /// file, its line and the column.
    pub fn read_for(
        &self,
        platform: &Platform,
    ) -> Result<Vec<(String, stewart_opt::Pose)>, CliError> {
        match (&self.pose, &self.poses) {
            (Some(p), None) => {
                let a = io::parse_six("--pose", p, &io::POSE_COLUMNS)?;
                pose_checks(platform, &a).map_err(|(c, message)| CliError::Arg {
                    arg: "--pose".into(),
                    message: format!("`{}` {message}", io::POSE_COLUMNS[c]),
                })?;
                Ok(vec![("--pose".into(), io::pose_from(a))])
            }
            (None, Some(f)) => {
                let rows = io::read_pose_rows_for(f, platform)?;
                Ok(rows
                    .into_iter()
                    .map(|(line, a)| (format!("{}:{line}", f.display()), io::pose_from(a)))
                    .collect())
            }
            _ => self.read(),
        }
    }
}

/// Apply `check` to every CSV row; the first bad value becomes a file
/// error naming the file, the line and the column.
pub fn check_rows(
    file: &Path,
    rows: &[(usize, [f64; 6])],
    columns: &[&str; 6],
    check: impl Fn(&[f64; 6]) -> Result<(), (usize, String)>,
) -> Result<(), CliError> {
    for (line, a) in rows {
        check(a).map_err(|(c, message)| {
            CliError::File(stewart_opt::input::FileError::Invalid {
                file: file.to_path_buf(),
                field: columns[c].to_string(),
                line: Some(*line),
                message,
            })
        })?;
    }
    Ok(())
}

/// Range checks of a pose for `platform`: see [`Platform::check_pose_values`].
pub fn pose_checks(platform: &Platform, a: &[f64; 6]) -> Result<(), (usize, String)> {
    platform.check_pose_values(a)
}

/// Leg offsets `off_i` of a model (parameters `off<i>` or `leg<i>.off`; 0 when absent),
/// so that actual length = reading + off.
pub fn leg_offsets(model: &dyn stewart_opt::KinematicModel) -> [f64; 6] {
    let names = model.parameter_names();
    let values = model.parameters();
    let mut off = [0.0; 6];
    for (i, o) in off.iter_mut().enumerate() {
        let a = format!("off{}", i + 1);
        let b = format!("leg{}.off", i + 1);
        if let Some(k) = names.iter().position(|n| *n == a || *n == b) {
            *o = values[k];
        }
    }
    off
}

/// Range checks of six leg readings: see [`Platform::check_readings`].
pub fn leg_checks(
    platform: &Platform,
    off: &[f64; 6],
    r: &[f64; 6],
) -> Result<(), (usize, String)> {
    platform.check_readings(off, r)
}

/// The legs outside `[Lmin, Lmax]`: see [`Platform::legs_out_of_limits`].
pub fn legs_out_of_limits(platform: &Platform, off: &[f64; 6], r: &[f64]) -> Vec<(usize, f64)> {
    platform.legs_out_of_limits(off, r)
}

/// The JSON record of legs outside the limits.
pub fn out_of_limits_json(legs: &[(usize, f64)]) -> serde_json::Value {
    serde_json::Value::Array(
        legs.iter()
            .map(|(i, l)| serde_json::json!({ "leg": i, "length": l }))
            .collect(),
    )
}

/// A number for text output: `v` formatted by `f`, or `n/a` when it is not finite.
pub fn finite_or(v: f64, f: impl Fn(f64) -> String, otherwise: &str) -> String {
    if v.is_finite() {
        f(v)
    } else {
        otherwise.to_string()
    }
}

impl From<ModelKind> for stewart_opt::model::ModelChoice {
    fn from(k: ModelKind) -> Self {
        match k {
            ModelKind::Conventional => stewart_opt::model::ModelChoice::Conventional,
            ModelKind::Accurate => stewart_opt::model::ModelChoice::Accurate,
        }
    }
}

/// Build the kinematic model chosen on the command line, with the values of
/// `--params` ([`Model::load`]).
pub fn build_model(platform: &Platform, args: &ModelArgs) -> Result<Model, CliError> {
    load_model(platform, args.model, args.params.as_deref(), "--params")
}

/// [`Model::load`] of the parameter file given to `flag` (`--params`,
/// `--truth`): a file that cannot be read at all is a bad `flag` argument;
/// other errors keep the file, its line and the field.
pub fn load_model(
    platform: &Platform,
    kind: ModelKind,
    params: Option<&Path>,
    flag: &str,
) -> Result<Model, CliError> {
    Model::load(platform, kind.into(), params).map_err(|e| match e {
        stewart_opt::input::FileError::Io { .. } => CliError::Arg {
            arg: flag.into(),
            message: e.to_string(),
        },
        e => CliError::File(e),
    })
}

/// Check a report folder before any work (see [`stewart_opt::report`]):
/// a bad path, or a folder with a user's files without `--force`, is bad
/// input (exit 2) found before the computation starts.
pub fn output_dir(dir: &Path, global: Global) -> Result<stewart_opt::report::OutputDir, CliError> {
    output_dir_for(dir, global, "--out")
}

/// [`output_dir`] of the folder given to `flag` (`--out`, `--report`).
pub fn output_dir_for(
    dir: &Path,
    global: Global,
    flag: &str,
) -> Result<stewart_opt::report::OutputDir, CliError> {
    stewart_opt::report::OutputDir::check(dir, global.force).map_err(|error| CliError::Output {
        flag: flag.into(),
        error,
    })
}

/// Read and validate a platform file.
pub fn load_platform(path: &Path) -> Result<Platform, CliError> {
    Ok(Platform::from_file(path)?)
}

/// Set once the JSON object has been printed (by [`main`] at the end, or
/// by the panic hook), so that stdout holds exactly one object.
static JSON_PRINTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// A command's JSON result, held until the command returns: [`main`]
/// prints it then, with the command's error (if it then fails, e.g. a
/// target outside the workspace or rows that did not converge) added as
/// its `error` key — one mechanism for every command that reports a
/// result and fails.
static JSON_RESULT: std::sync::Mutex<Option<serde_json::Value>> = std::sync::Mutex::new(None);

/// Set the command's JSON result (printed by [`main`] as the single
/// object on stdout).
pub fn print_json(value: &serde_json::Value) {
    if let Ok(mut r) = JSON_RESULT.lock() {
        *r = Some(value.clone());
    }
}

/// Print `value` as the single JSON object on stdout (once).
fn emit_json(value: &serde_json::Value) {
    if !JSON_PRINTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
        println!(
            "{}",
            serde_json::to_string_pretty(value).unwrap_or_else(|_| "{}".into())
        );
    }
}

fn take_json_result() -> Option<serde_json::Value> {
    JSON_RESULT.lock().ok().and_then(|mut r| r.take())
}

/// The command line as clap sees it: every argument that takes a value
/// accepts a negative number (`--tolerance -1` reaches the command's check,
/// which says "must be positive", instead of being taken for a flag).
fn command() -> clap::Command {
    use clap::CommandFactory;
    fn negative_ok(c: clap::Command) -> clap::Command {
        c.mut_args(|a| {
            if a.get_action().takes_values() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(negative_ok)
    }
    negative_ok(Cli::command())
}

/// `--flag -1e-300` → `--flag=-1e-300` for every long option that takes a
/// value when the next word is a number with a minus sign that clap would
/// take for a flag (clap recognises `-1` and `-1.5e3`, not `-1e-300`,
/// `-inf` or `-nan`); so every negative number reaches the command's own
/// check, which names the real problem.
fn join_negative_values(
    cmd: &clap::Command,
    args: Vec<std::ffi::OsString>,
) -> Vec<std::ffi::OsString> {
    fn longs(c: &clap::Command, out: &mut Vec<String>) {
        for a in c.get_arguments() {
            if a.get_action().takes_values() {
                if let Some(l) = a.get_long() {
                    out.push(format!("--{l}"));
                }
            }
        }
        for s in c.get_subcommands() {
            longs(s, out);
        }
    }
    let mut flags = Vec::new();
    longs(cmd, &mut flags);
    let mut out = Vec::with_capacity(args.len());
    let mut it = args.into_iter().peekable();
    while let Some(a) = it.next() {
        let is_flag = a.to_str().is_some_and(|s| flags.iter().any(|f| f == s));
        let next_negative = it.peek().and_then(|n| n.to_str()).is_some_and(|n| {
            n.starts_with('-')
                && n.len() > 1
                && n[1..]
                    .split(',')
                    .next()
                    .is_some_and(|v| v.parse::<f64>().is_ok())
        });
        if is_flag && next_negative {
            let mut joined = a;
            joined.push("=");
            joined.push(it.next().unwrap_or_default());
            out.push(joined);
        } else {
            out.push(a);
        }
    }
    out
}

/// Report an argument error of clap: text on stderr as clap prints it, and
/// with `--json` also one error object on stdout; exit code 2 (0 for
/// `--help` and `--version`, printed as clap prints them).
fn argument_error(e: clap::Error, json: bool) -> ExitCode {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) || !json
    {
        let code = e.exit_code();
        let _ = e.print();
        return ExitCode::from(code.clamp(0, 255) as u8);
    }
    let field = match e.get(ContextKind::InvalidArg) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        Some(ContextValue::Strings(v)) => v.first().cloned(),
        _ => None,
    }
    // `--max-iterations <MAX_ITERATIONS>` → `--max-iterations`
    .map(|f| f.split_whitespace().next().unwrap_or("").to_string());
    let rendered = e.render().to_string();
    let message = rendered
        .lines()
        .next()
        .unwrap_or("invalid arguments")
        .trim_start_matches("error: ")
        .to_string();
    eprintln!("{}", rendered.trim_end());
    emit_json(&serde_json::json!({ "error": {
        "kind": "argument",
        "message": stewart_opt::input::truncate_echo(&message),
        "file": null, "line": null, "field": field,
    }}));
    ExitCode::from(2)
}

/// Parse arguments, run the command, map the outcome to an exit code.
pub fn main() -> ExitCode {
    use clap::FromArgMatches;
    let cmd = command();
    let args = join_negative_values(&cmd, std::env::args_os().collect());
    let json_requested = args.iter().any(|a| a == "--json");
    let cli = match cmd
        .try_get_matches_from(&args)
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e) => return argument_error(e, json_requested),
    };
    let global = Global {
        json: cli.json,
        quiet: cli.quiet,
        force: match &cli.command {
            Command::Workspace(a) => a.write.force,
            Command::Sweep(a) => a.write.force,
            Command::Design(a) => a.write.force,
            Command::Accuracy(a) => a.write.force,
            Command::Observe(a) => a.write.force,
            Command::Identify(a) => a.write.force,
            Command::SelectPoses(a) => a.write.force,
            Command::SimulateCalibration(a) => a.write.force,
            _ => false,
        },
    };
    if global.json {
        // A bug must still leave one JSON object on stdout for scripts
        // (exit code 101, Rust's for a panic); the text goes to stderr.
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            default(info);
            if !JSON_PRINTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
                println!(
                    "{}",
                    serde_json::json!({ "error": {
                        "kind": "internal",
                        "message": format!("internal error (please report it): {info}"),
                        "file": null, "line": null, "field": null,
                    }})
                );
            }
        }));
    }
    let result = match &cli.command {
        Command::Ik(a) => ik::run(a, global),
        Command::Fk(a) => fk::run(a, global),
        Command::Check(a) => check::run(a, global),
        Command::Platform(a) => platform::run(a, global),
        Command::Workspace(a) => workspace::run(a, global),
        Command::Sweep(a) => sweep::run(a, global),
        Command::Accuracy(a) => accuracy::run(a, global),
        Command::Observe(a) => observe::run(a, global),
        Command::Identify(a) => identify::run(a, global),
        Command::SelectPoses(a) if a.add.is_some() => select_add::run(a, global),
        Command::SelectPoses(a) => select_poses::run(a, global),
        Command::Compensate(a) => compensate::run(a, global),
        Command::Design(a) => design::run(a, global),
        Command::SimulateCalibration(a) => simulate_calibration::run_cmd(a, global),
    };
    let stored = take_json_result();
    match result {
        Ok(()) => {
            if let Some(v) = stored {
                emit_json(&v);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            // Every number of a message in its short form, whatever printed it.
            eprintln!(
                "error: {}",
                stewart_opt::input::short_numbers(&e.to_string())
            );
            if global.json {
                let err = e.to_json();
                match stored {
                    // The result object, with the failure as its `error`.
                    Some(serde_json::Value::Object(mut m)) => {
                        m.insert("error".into(), err["error"].clone());
                        emit_json(&serde_json::Value::Object(m));
                    }
                    _ => emit_json(&err),
                }
            }
            ExitCode::from(e.exit_code())
        }
    }
}

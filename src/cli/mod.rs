//! Command-line front end: one file per command; each parses its arguments,
//! calls the library and prints text or one JSON object (`--json`).
//!
//! Exit codes: 0 success, 1 a computation failed (e.g. forward kinematics did
//! not converge), 2 bad input (arguments, files, values).

mod accuracy;
mod check;
mod compensate;
mod fk;
mod identify;
mod ik;
mod io;
mod observe;
mod platform;
mod select_poses;
mod simulate_calibration;
mod sweep;
mod workspace;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_opt::model::Model;
use stewart_opt::{ConventionalModel, Platform};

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
    /// Pose accuracy under manufacturing tolerances (section 4.2): Monte Carlo, first order, figures.
    Accuracy(accuracy::Args),
    /// Observability of a parameter set from a pose set: singular values, rank, O1-O5, null space, base set.
    Observe(observe::Args),
    /// Parameter identification from measured poses and readings (chapter 5).
    Identify(identify::Args),
    /// Choose K measurement poses that maximise an observability criterion (issue 11).
    SelectPoses(select_poses::Args),
    /// Leg readings that put the identified platform at target poses (chapter 6).
    Compensate(compensate::Args),
    /// The end-to-end calibration study: simulate, identify, compensate (section 5.3, chapter 6).
    SimulateCalibration(simulate_calibration::Args),
}

/// Global flags every command sees.
#[derive(Debug, Clone, Copy)]
pub struct Global {
    pub json: bool,
    pub quiet: bool,
}

/// A command's failure, mapped to the exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: exit code 2.
    #[error("{0}")]
    Input(String),
    /// A computation failed: exit code 1.
    #[error("{0}")]
    Failed(String),
}

impl From<stewart_opt::PlatformError> for CliError {
    fn from(e: stewart_opt::PlatformError) -> Self {
        CliError::Input(e.to_string())
    }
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
}

/// Build the kinematic model chosen on the command line, with the values of
/// `--params` (conventional names for `--model conventional`, `leg<j>.<name>`
/// for `--model accurate`).
pub fn build_model(platform: &Platform, args: &ModelArgs) -> Result<Model, CliError> {
    use stewart_opt::model::accurate::{AccurateModel, ParamsFile};
    let file = match &args.params {
        Some(p) => Some(ParamsFile::from_file(p).map_err(|e| CliError::Input(e.to_string()))?),
        None => None,
    };
    let input = |e: stewart_opt::input::FileError| CliError::Input(e.to_string());
    Ok(match args.model {
        ModelKind::Conventional => {
            let m = ConventionalModel::new(platform);
            match &file {
                Some(f) => {
                    Model::Conventional(f.apply_conventional(&m, platform.units).map_err(input)?)
                }
                None => Model::Conventional(m),
            }
        }
        ModelKind::Accurate => match &file {
            Some(f) => Model::Accurate(f.apply(platform).map_err(input)?),
            None => Model::Accurate(AccurateModel::new(platform)),
        },
    })
}

/// Read and validate a platform file.
pub fn load_platform(path: &Path) -> Result<Platform, CliError> {
    Ok(Platform::from_file(path)?)
}

/// Print a JSON value as the single object on stdout.
pub fn print_json(value: &serde_json::Value) {
    println!(
        "{}",
        serde_json::to_string_pretty(value).unwrap_or_else(|_| "{}".into())
    );
}

/// Parse arguments, run the command, map the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let global = Global {
        json: cli.json,
        quiet: cli.quiet,
    };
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
        Command::SelectPoses(a) => select_poses::run(a, global),
        Command::Compensate(a) => compensate::run(a, global),
        Command::SimulateCalibration(a) => simulate_calibration::run_cmd(a, global),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                CliError::Input(_) => ExitCode::from(2),
                CliError::Failed(_) => ExitCode::from(1),
            }
        }
    }
}

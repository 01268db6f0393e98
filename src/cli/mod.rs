//! Command-line front end: one file per command; each parses its arguments,
//! calls the library and prints text or one JSON object (`--json`).
//!
//! Exit codes: 0 success, 1 a computation failed (e.g. forward kinematics did
//! not converge), 2 bad input (arguments, files, values).

mod accuracy;
mod check;
mod design;
mod fk;
mod ik;
mod io;
mod platform;
mod sweep;
mod workspace;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_opt::{ConventionalModel, KinematicModel, Platform};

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
    /// Design optimisation: the platform with the largest workspace under bounds and constraints (issue 9).
    Design(design::Args),
    /// Pose accuracy under manufacturing tolerances (section 4.2): Monte Carlo, first order, figures.
    Accuracy(accuracy::Args),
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

/// Build the kinematic model chosen on the command line.
pub fn build_model(
    platform: &Platform,
    args: &ModelArgs,
) -> Result<Box<dyn KinematicModel>, CliError> {
    match args.model {
        ModelKind::Conventional => {
            if let Some(p) = &args.params {
                return Err(CliError::Input(format!(
                    "{}: --params is only used with --model accurate",
                    p.display()
                )));
            }
            Ok(Box::new(ConventionalModel::new(platform)))
        }
        ModelKind::Accurate => match &args.params {
            Some(p) => Ok(Box::new(
                stewart_opt::model::accurate::AccurateModel::from_params_file(platform, p)
                    .map_err(|e| CliError::Input(e.to_string()))?,
            )),
            None => Ok(Box::new(stewart_opt::model::accurate::AccurateModel::new(
                platform,
            ))),
        },
    }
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
        Command::Design(a) => design::run(a, global),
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

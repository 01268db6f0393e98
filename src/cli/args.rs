use std::path::PathBuf;

use clap::ValueEnum;
use stewart_opt::Platform;

use super::cli_error::CliError;
use super::io;
use super::values::pose_checks;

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

impl From<ModelKind> for stewart_opt::model::ModelChoice {
    fn from(k: ModelKind) -> Self {
        match k {
            ModelKind::Conventional => stewart_opt::model::ModelChoice::Conventional,
            ModelKind::Accurate => stewart_opt::model::ModelChoice::Accurate,
        }
    }
}

use std::path::Path;

use stewart_opt::model::Model;
use stewart_opt::Platform;

use super::args::{ModelArgs, ModelKind};
use super::cli_error::CliError;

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

/// Read and validate a platform file.
pub fn load_platform(path: &Path) -> Result<Platform, CliError> {
    Ok(Platform::from_file(path)?)
}

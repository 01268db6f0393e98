use std::path::{Path, PathBuf};

use super::args::Global;
use super::cli_error::CliError;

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

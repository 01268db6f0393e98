use super::flags::{flag_of, with_flags, FLAGS};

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

/// The flag a message of bad input is about, when the message starts by
/// naming it (`--draws must be in …`, `--params: …`, `give exactly one of
/// --pose … or --poses …`): such a message is an argument error, and its
/// JSON names the flag (`kind: "argument"`, `field`), as [`CliError::Arg`]
/// does. Advice naming a flag later in a message does not count.
fn leading_flag(message: &str) -> Option<String> {
    let m = message
        .strip_prefix("give exactly one of ")
        .unwrap_or(message);
    let rest = m.strip_prefix("--")?;
    let name: String = rest
        .chars()
        .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-')
        .collect();
    (!name.is_empty()).then(|| format!("--{name}"))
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
            CliError::Input(m) if leading_flag(m).is_some() => "argument",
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
            CliError::Input(m) => (None, None, leading_flag(m)),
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

//! Command-line front end: one file per command; each parses its arguments,
//! calls the library and prints text or one JSON object (`--json`).
//!
//! Exit codes: 0 success, 1 a computation failed (e.g. forward kinematics did
//! not converge), 2 bad input (arguments, files, values).

mod accuracy;
mod args;
mod calibration_args;
mod check;
mod cli_error;
mod compensate;
mod design;
mod fk;
mod flags;
mod identify;
mod identify_output;
mod ik;
mod io;
mod json;
mod load;
mod noise_args;
mod observe;
mod outputs;
mod platform;
mod print;
mod progress;
mod select_add;
mod select_args;
mod select_poses;
mod simulate_calibration;
mod sweep;
mod values;
mod workspace;

pub use args::*;
pub use cli_error::*;
pub use json::print_json;
pub use load::*;
pub use outputs::*;
pub use print::*;
pub use values::*;

use clap::{Parser, Subcommand};
use json::{emit_json, take_json_result, JSON_PRINTED};
use std::process::ExitCode;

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
    SelectPoses(select_args::Args),
    /// Leg readings that put the identified platform at target poses (chapter 6).
    Compensate(compensate::Args),
    /// The end-to-end calibration study: simulate, identify, compensate (section 5.3, chapter 6).
    SimulateCalibration(simulate_calibration::Args),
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

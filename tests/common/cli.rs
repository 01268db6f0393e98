//! Shared helpers of the command-line tests: a fresh temporary folder and
//! one run of the binary, in the shapes the tests read it (exit code and
//! text, the code as an `Option`, the JSON on stdout, the whole output).
//! Include with `#[path = "common/cli.rs"] mod cli;`.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

/// A fresh, empty folder `<temp>/stewart-<test>-<pid>-<name>`.
pub fn tmp(test: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-{test}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the binary with `args`: its whole output (status, stdout, stderr).
pub fn output(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// Run the binary: exit code (`None` when killed by a signal), stdout,
/// stderr.
pub fn run_code(args: &[&str]) -> (Option<i32>, String, String) {
    let o = output(args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Run the binary: exit code (-1 when killed), stdout, stderr.
pub fn run(args: &[&str]) -> (i32, String, String) {
    let (code, out, err) = run_code(args);
    (code.unwrap_or(-1), out, err)
}

/// Run the binary with `args` as given: exit code, stdout parsed as one
/// JSON object (`Null` when it is not one), stderr.
pub fn run_parsed(args: &[&str]) -> (i32, serde_json::Value, String) {
    let (code, out, err) = run(args);
    (
        code,
        serde_json::from_str(&out).unwrap_or(serde_json::Value::Null),
        err,
    )
}

/// Run the binary with `--json`: exit code, the JSON object on stdout
/// (`Null` when stdout is not one), stderr.
pub fn run_json(args: &[&str]) -> (i32, serde_json::Value, String) {
    let mut a = args.to_vec();
    a.push("--json");
    run_parsed(&a)
}

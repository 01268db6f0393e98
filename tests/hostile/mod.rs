//! The hostile-input corpus harness (issue 8): a table of cases, each a
//! command line run through the binary, with the exit code it must give and
//! the words its message must contain (the field or argument). Every case
//! is run twice, as text and with `--json`, and both runs are checked:
//!
//! - the exit code is the expected one, the same in both runs, and nothing
//!   panicked;
//! - the message (stderr, and the JSON error's `message`) names the field
//!   or argument (every needle);
//! - with `--json`, stdout is exactly one JSON object (an `error` object
//!   for a failing case with exit code 2);
//! - no output contains `NaN` or `inf` — except a token the case itself
//!   passed in, which a message may echo.
//!
//! A later capability adds its cases with one line each: `case(...)`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

/// One hostile input.
#[derive(Debug, Clone)]
pub struct Case {
    /// Short name for failure messages.
    pub name: String,
    /// Arguments (without `--json`).
    pub args: Vec<String>,
    /// Expected exit code.
    pub code: i32,
    /// Words the message must contain.
    pub needles: Vec<String>,
    /// With `--json`: keys of the `error` object and the values they must
    /// have (`kind`, `field`, `line`, `file`), set with [`Case::expect`].
    pub error: Vec<(String, serde_json::Value)>,
    /// A failing case whose text run prints its result on stdout before
    /// failing (e.g. `compensate`'s table of targets), set with
    /// [`Case::with_result`]; with `--json` that result is the one object,
    /// with the `error` key.
    pub result_on_failure: bool,
}

impl Case {
    /// With `--json`, the `error` object's `key` must be `value`
    /// (`.expect("kind", "argument")`, `.expect("line", 3)`).
    pub fn expect(mut self, key: &str, value: impl Into<serde_json::Value>) -> Self {
        self.error.push((key.to_string(), value.into()));
        self
    }

    /// See [`Case::result_on_failure`].
    pub fn with_result(mut self) -> Self {
        self.result_on_failure = true;
        self
    }
}

/// A case: `args` split on spaces is not enough for paths with spaces, so
/// pass the arguments as a list.
pub fn case(name: impl Into<String>, args: &[&str], code: i32, needles: &[&str]) -> Case {
    Case {
        name: name.into(),
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        needles: needles.iter().map(|s| s.to_string()).collect(),
        error: Vec::new(),
        result_on_failure: false,
    }
}

/// A number echoed at full length: a run of 40 or more digits (1e308
/// printed as 309 digits, 1e-320 as 320 zeros) instead of the short form.
fn long_number(text: &str) -> Option<String> {
    text.split(|c: char| !c.is_ascii_digit())
        .find(|w| w.len() >= 40)
        .map(|w| format!("{}… ({} digits)", &w[..20], w.len()))
}

/// Rust `Debug` text of a struct variant in a message (`Failed { message: `).
fn debug_text(text: &str) -> Option<String> {
    for (k, _) in text.match_indices(" { ") {
        let start = text[..k]
            .rfind(|c: char| !c.is_ascii_alphanumeric())
            .map_or(0, |i| i + 1);
        let name = &text[start..k];
        let rest = &text[k + 3..];
        let field: String = rest
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || *c == '_')
            .collect();
        if name.chars().next().is_some_and(|c| c.is_ascii_uppercase())
            && !field.is_empty()
            && rest[field.len()..].starts_with(": ")
        {
            return Some(format!("{name} {{ {field}: …"));
        }
    }
    None
}

/// A scratch folder for one test binary, removed and made anew.
pub fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-opt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write a file into `dir` and return its path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// Tokens that must not appear in any output.
fn bad_tokens(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| {
            let l = w.to_ascii_lowercase();
            l == "nan" || l == "inf" || l == "infinity"
        })
        .map(str::to_string)
        .collect()
}

fn check_one(c: &Case, cwd: &Path) -> Result<(), String> {
    let passed_in: Vec<String> = c
        .args
        .iter()
        .flat_map(|a| bad_tokens(a))
        .chain(
            c.args
                .iter()
                .map(|a| cwd.join(a))
                .filter(|p| std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.len() < 1 << 20))
                .filter_map(|p| std::fs::read_to_string(p).ok())
                .flat_map(|t| bad_tokens(&t)),
        )
        .map(|t| t.to_ascii_lowercase())
        .collect();
    let mut codes = Vec::new();
    for json in [false, true] {
        let mut cmd = Command::new(BIN);
        cmd.args(&c.args).current_dir(cwd);
        if json {
            cmd.arg("--json");
        }
        let out = cmd
            .output()
            .map_err(|e| format!("{}: cannot run: {e}", c.name))?;
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let mode = if json { "--json" } else { "text" };
        let code = out.status.code().unwrap_or(-1);
        codes.push(code);
        if code != c.code {
            return Err(format!(
                "{} ({mode}): exit code {code}, expected {}\nstderr: {stderr}\nstdout: {}",
                c.name,
                c.code,
                &stdout[..stdout.len().min(400)]
            ));
        }
        if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
            return Err(format!("{} ({mode}): panicked: {stderr}", c.name));
        }
        for n in &c.needles {
            if !stderr.contains(n.as_str()) {
                return Err(format!(
                    "{} ({mode}): message must contain `{n}`: {stderr}",
                    c.name
                ));
            }
        }
        if let Some(n) = long_number(&stdout).or_else(|| long_number(&stderr)) {
            return Err(format!("{} ({mode}): a number echoed in full: {n}", c.name));
        }
        if let Some(d) = debug_text(&stderr) {
            return Err(format!(
                "{} ({mode}): Rust Debug text in a message: {d}: {stderr}",
                c.name
            ));
        }
        for t in bad_tokens(&stdout).into_iter().chain(bad_tokens(&stderr)) {
            if !passed_in.contains(&t.to_ascii_lowercase()) {
                return Err(format!(
                    "{} ({mode}): output contains `{t}`:\n{stdout}\n{stderr}",
                    c.name
                ));
            }
        }
        if json {
            let v: serde_json::Value = serde_json::from_str(&stdout).map_err(|e| {
                format!(
                    "{} (--json): stdout is not one JSON object ({e}): {stdout}",
                    c.name
                )
            })?;
            if !v.is_object() {
                return Err(format!(
                    "{} (--json): stdout is not an object: {stdout}",
                    c.name
                ));
            }
            for (k, want) in &c.error {
                let got = &v["error"][k.as_str()];
                let ok = match (want, got) {
                    // A file is compared by its name's end (paths are absolute).
                    (serde_json::Value::String(w), serde_json::Value::String(g)) if k == "file" => {
                        g.ends_with(w.as_str())
                    }
                    _ => got == want,
                };
                if !ok {
                    return Err(format!(
                        "{} (--json): error.{k} must be {want}, is {got}: {stdout}",
                        c.name
                    ));
                }
            }
            if c.code == 2 {
                let e = &v["error"];
                for k in ["kind", "message", "file", "line", "field"] {
                    if e.get(k).is_none() {
                        return Err(format!(
                            "{} (--json): error object lacks `{k}`: {stdout}",
                            c.name
                        ));
                    }
                }
                let m = e["message"].as_str().unwrap_or("");
                let f = e["field"].as_str().unwrap_or("");
                for n in &c.needles {
                    if !m.contains(n.as_str()) && f != n {
                        return Err(format!(
                            "{} (--json): error must name `{n}`: {stdout}",
                            c.name
                        ));
                    }
                }
            }
        } else if c.code == 2 && !stdout.is_empty() && !c.result_on_failure {
            return Err(format!(
                "{} (text): stdout must be empty on bad input: {stdout}",
                c.name
            ));
        }
    }
    Ok(())
}

/// Run every case (on two threads, the sandbox's cores) in `cwd`; panic
/// with the list of failures.
pub fn run_all(cases: &[Case], cwd: &Path) {
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(c) = cases.get(k) else { break };
                if let Err(e) = check_one(c, cwd) {
                    failures.lock().unwrap().push(e);
                }
            });
        }
    });
    let f = failures.into_inner().unwrap();
    assert!(
        f.is_empty(),
        "{} of {} case(s) failed:\n\n{}",
        f.len(),
        cases.len(),
        f.join("\n\n")
    );
}

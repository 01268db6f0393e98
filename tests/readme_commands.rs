//! The README runs as written (issue 19): every command of every ```sh
//! block is run in a temporary copy of the repository, must exit 0, and
//! must leave the committed reports unchanged; every flag the README names
//! exists in the `--help` of a command, and every shipped file it names
//! exists.
//!
//! How a README command line is run (the rules, in order):
//! 1. Lines ending in `\` are joined with the next; empty lines and lines
//!    that are only a `# comment` are skipped.
//! 2. **Skipped by rule:** lines starting with `cargo build`, `cargo
//!    install`, `cargo test` or `cargo bench` (they build or test this
//!    project, which this test is part of), and `bash
//!    reports/regenerate.sh` (it rebuilds every committed report: the
//!    release step, slow, and checked byte for byte by the lead).
//! 3. `cargo run --release --example NAME --` becomes the example's binary
//!    (built by cargo next to this test; built with `cargo build --example`
//!    when missing), `cargo run --release --` becomes `stewart-opt`, and
//!    `stewart-opt` is the binary under test (first on `PATH`).
//! 4. `/tmp/stewart-opt` (where the README's examples write) becomes a
//!    folder of this run, so a file left by an earlier run is no obstacle.
//! 5. The line runs through `bash -c` in the copy (so quotes, globs in
//!    quotes and trailing comments mean what they mean to a user), and must
//!    exit 0.
//!
//! After all blocks, every file under `reports/` of the copy is byte for
//! byte the committed one, and none was added or removed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn readme() -> String {
    std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap()
}

/// The logical command lines of the README's ```sh blocks.
fn sh_commands(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in md.lines() {
        let t = line.trim_end();
        if !in_sh {
            in_sh = t.trim_start() == "```sh";
            continue;
        }
        if t.trim_start().starts_with("```") {
            in_sh = false;
            continue;
        }
        if let Some(head) = t.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        pending.push_str(t);
        let cmd = std::mem::take(&mut pending);
        let c = cmd.trim();
        if !c.is_empty() && !c.starts_with('#') {
            out.push(c.to_string());
        }
    }
    out
}

/// Rule 2: the lines that are not run.
fn skipped(cmd: &str) -> bool {
    [
        "cargo build",
        "cargo install",
        "cargo test",
        "cargo bench",
        "bash reports/regenerate.sh",
    ]
    .iter()
    .any(|p| cmd.starts_with(p))
}

/// Every file under `dir` (relative path → bytes).
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        if name == "target" || name == ".git" {
            continue;
        }
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(&name));
        } else {
            std::fs::copy(&p, to.join(&name)).unwrap();
        }
    }
}

/// The binary of example `name`, built now with the test profile (as
/// `cargo test` builds examples; up to date, this is a no-op) next to this
/// test's own target folder.
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/readme_commands-… → target/<profile>/examples/
    let dir = exe.parent().unwrap().parent().unwrap().join("examples");
    let status = Command::new(env!("CARGO"))
        .args(["build", "--quiet", "--profile", "test", "--example", name])
        .current_dir(ROOT)
        .status()
        .unwrap();
    assert!(status.success(), "cargo build --example {name} failed");
    let path = dir.join(name);
    assert!(path.exists(), "{} not built", path.display());
    path
}

/// Rule 3: the command as it runs here.
fn translate(cmd: &str) -> String {
    if let Some(rest) = cmd.strip_prefix("cargo run --release --example ") {
        let (name, args) = rest.split_once(" -- ").unwrap_or((rest, ""));
        return format!("{} {args}", example(name.trim()).display());
    }
    if let Some(rest) = cmd.strip_prefix("cargo run --release -- ") {
        return format!("stewart-opt {rest}");
    }
    assert!(
        !cmd.starts_with("cargo "),
        "a cargo command this test has no rule for: {cmd}"
    );
    cmd.to_string()
}

#[test]
fn every_readme_command_runs_and_no_committed_report_changes() {
    let md = readme();
    let cmds = sh_commands(&md);
    assert!(cmds.len() > 30, "found only {} commands", cmds.len());
    let base = std::env::temp_dir().join(format!("stewart-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let repo = base.join("repo");
    copy_dir(Path::new(ROOT), &repo);
    let bin = base.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(BIN, bin.join("stewart-opt")).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let reports_before = tree(&Path::new(ROOT).join("reports"));
    let mut ran = 0;
    for cmd in &cmds {
        if skipped(cmd) {
            continue;
        }
        let scratch = base.join("tmp").display().to_string();
        let line = translate(cmd).replace("/tmp/stewart-opt", &scratch);
        let t0 = std::time::Instant::now();
        let o = Command::new("bash")
            .args(["-c", &line])
            .current_dir(&repo)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "README command failed: {cmd}\nstdout: {}\nstderr: {}",
            String::from_utf8_lossy(&o.stdout)
                .chars()
                .take(2000)
                .collect::<String>(),
            String::from_utf8_lossy(&o.stderr)
        );
        ran += 1;
        eprintln!("{:6.2} s  {cmd}", t0.elapsed().as_secs_f64());
    }
    assert!(ran > 25, "ran only {ran} commands");
    let reports_after = tree(&repo.join("reports"));
    let before: BTreeSet<_> = reports_before.keys().collect();
    let after: BTreeSet<_> = reports_after.keys().collect();
    assert_eq!(
        before, after,
        "the README's commands added or removed files under reports/"
    );
    for (k, v) in &reports_before {
        assert!(
            &reports_after[k] == v,
            "the README's commands changed reports/{}",
            k.display()
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// The help text of `stewart-opt ARGS --help`.
fn help(args: &[&str]) -> String {
    let o = Command::new(BIN).args(args).arg("--help").output().unwrap();
    assert!(o.status.success(), "{args:?} --help");
    String::from_utf8(o.stdout).unwrap()
}

fn flags_in(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let b = text.as_bytes();
    let mut i = 0;
    while i + 2 < b.len() {
        let starts = b[i] == b'-'
            && b[i + 1] == b'-'
            && b[i + 2].is_ascii_lowercase()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'-'));
        if starts {
            let mut j = i + 2;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'-') {
                j += 1;
            }
            out.insert(text[i..j].to_string());
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn every_flag_the_readme_names_exists_and_help_is_clean() {
    let md = readme();
    let top = help(&[]);
    let subs: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|s| s != "help")
        .collect();
    assert!(subs.len() >= 13, "{subs:?}");
    let helps: BTreeMap<String, String> = subs.iter().map(|s| (s.clone(), help(&[s]))).collect();
    for (s, h) in helps.iter().chain([(&"(top)".to_string(), &top)]) {
        // no issue numbers, readable defaults
        assert!(!h.contains("(issue"), "{s} --help names an issue:\n{h}");
        assert!(
            !h.contains("0.00000"),
            "{s} --help prints a default unreadably:\n{h}"
        );
    }
    // --force on the commands that write a report folder, and only there
    for (s, h) in &helps {
        let writes = [
            "workspace",
            "sweep",
            "design",
            "accuracy",
            "observe",
            "identify",
            "select-poses",
            "simulate-calibration",
        ]
        .contains(&s.as_str());
        assert_eq!(h.contains("--force"), writes, "{s}: --force");
    }
    // every flag of every stewart-opt command line is in that command's help
    for cmd in sh_commands(&md) {
        let c = translate_for_help(&cmd);
        let Some(rest) = c.strip_prefix("stewart-opt ") else {
            continue;
        };
        let sub = rest.split_whitespace().next().unwrap();
        let h = &helps[sub];
        let line = c.split(" #").next().unwrap();
        for f in flags_in(line) {
            assert!(h.contains(&f), "`{cmd}`: {f} is not in `{sub} --help`");
        }
    }
    // every flag named in the prose is in some command's help (cargo's own
    // flags aside)
    let all: String = helps.values().chain([&top]).cloned().collect();
    for f in flags_in(&md) {
        if [
            "--release",
            "--locked",
            "--path",
            "--example",
            "--help",
            "--lib",
            "--no-default-features",
        ]
        .contains(&f.as_str())
        {
            continue;
        }
        assert!(
            all.contains(&f),
            "the README names {f}, which no command has"
        );
    }
}

/// `cargo run --release -- ARGS` as `stewart-opt ARGS` (no example build).
fn translate_for_help(cmd: &str) -> String {
    match cmd.strip_prefix("cargo run --release -- ") {
        Some(rest) => format!("stewart-opt {rest}"),
        None => cmd.to_string(),
    }
}

#[test]
fn every_shipped_file_the_readme_names_exists() {
    let md = readme();
    let mut named = BTreeSet::new();
    for tok in md.split(|c: char| c.is_whitespace() || "`()[],;:'\"".contains(c)) {
        let t = tok.trim_end_matches(['.', '/']);
        let shipped = [
            "problems/",
            "reports/",
            "examples/",
            "src/",
            "tests/",
            "benches/",
        ]
        .iter()
        .any(|p| t.starts_with(p));
        // placeholders (`reports/<problem name>/`), globs and ellipses are not files
        if shipped && !t.contains(['<', '>', '*', '…', '{']) {
            named.insert(t.to_string());
        }
    }
    assert!(named.len() > 20, "{named:?}");
    for n in &named {
        assert!(
            Path::new(ROOT).join(n).exists(),
            "the README names {n}, which is not in the repository"
        );
    }
}

/// `sweep --only NAME` rewrites that sweep and keeps the others listed in
/// the folder's README.md and index.json.
#[test]
fn sweep_only_merges_into_the_index() {
    let dir = std::env::temp_dir().join(format!("stewart-sweep-only-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        Path::new(ROOT).join("problems/standard.toml"),
        dir.join("standard.toml"),
    )
    .unwrap();
    std::fs::write(
        dir.join("p.toml"),
        r#"name = "two"
platform = "standard.toml"

[[sweep]]
name = "stroke_a"
kind = "stroke"
C = 1.5
values = [1.0, 2.0]

[[sweep]]
name = "ratio_b"
kind = "radius_ratio"
values = [1.0, 2.0]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let o = Command::new(BIN)
            .args(["sweep", dir.join("p.toml").to_str().unwrap(), "--quiet"])
            .args(["--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[]);
    let full_md = std::fs::read_to_string(out.join("README.md")).unwrap();
    let full_index = std::fs::read_to_string(out.join("index.json")).unwrap();
    run(&["--only", "ratio_b"]);
    let md = std::fs::read_to_string(out.join("README.md")).unwrap();
    for f in [
        "stroke_a.svg",
        "stroke_a.csv",
        "ratio_b.svg",
        "* `stroke_a`:",
        "* `ratio_b`:",
    ] {
        assert!(md.contains(f), "{f} missing after --only:\n{md}");
    }
    // the same sweeps, same order: the merged index is the full run's
    assert_eq!(md, full_md);
    assert_eq!(
        std::fs::read_to_string(out.join("index.json")).unwrap(),
        full_index
    );
    run(&["--only", "stroke_a"]);
    assert_eq!(
        std::fs::read_to_string(out.join("README.md")).unwrap(),
        full_md
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! The hostile corpus, part II (issue 20): the newer commands (`design`,
//! `identify`, `observe`, `select-poses`, `compensate`,
//! `simulate-calibration`) held to the promises of the older ones, one
//! class of the issue at a time. Each class is fixed by a mechanism in
//! shared code (the one CSV cell splitter and pose reader, the one error
//! type and its field → flag table, the one output writer, the deferred
//! JSON result), so each case here is a probe of that mechanism through a
//! command, not a special case. Every case runs twice (text and `--json`,
//! see `tests/hostile/mod.rs`); besides its own expectations every case is
//! checked for panics, NaN/inf, numbers echoed at full length (1e308 as
//! 309 digits) and Rust `Debug` text in messages. Every case fails (or
//! succeeds) before any long work, so the file runs in seconds.
//!
//! # The matrix: class × command
//!
//! Where each class of the issue is probed for each command (C
//! `hostile_corpus.rs`, II this file, M `hostile_matrix.rs` (one case a
//! cell, re-verified for the older commands), R `hostile_readers.rs`, A
//! `hostile_accuracy.rs`, O `output_safety.rs`, E `estimates.rs`, S
//! `identify_statuses.rs`; `·` where the class does not apply: no long
//! work, no file of that kind):
//!
//! | command              | 1 echo | 2 readers | 3 args | 4 failed | 5 json | 6 caps | 7 estimate |
//! |----------------------|--------|-----------|--------|----------|--------|--------|------------|
//! | ik, check            | C M    | II R M    | C M    | ·        | C M    | ·      | ·          |
//! | fk                   | C M    | R M       | C M    | C M      | C M    | ·      | ·          |
//! | platform             | C M    | M         | C M    | ·        | II M   | ·      | ·          |
//! | workspace            | C M    | ·         | C O M  | II       | C M    | C      | E          |
//! | sweep                | C M    | ·         | C M    | II       | C M    | II     | E          |
//! | design (and task)    | II C   | ·         | C O    | II C     | II C   | II     | E          |
//! | accuracy             | A M    | A M       | A M    | A        | A M    | A M    | E          |
//! | observe              | II     | II        | II     | II       | II     | II     | E          |
//! | identify             | II     | II        | II     | II S     | II S   | II     | E          |
//! | select-poses         | II     | ·         | II     | ·        | II     | II     | E          |
//! | compensate           | II     | II        | II     | II       | II     | ·      | E          |
//! | simulate-calibration | II     | ·         | II     | II       | II     | II     | E          |
//!
//! Class 8 (the first corpus's left-overs) is [`leftovers`] (and M's
//! class 8 cases). `compensate`'s work is one factor, its targets, bounded
//! by the pose reader's row cap; it is pilot-timed like the others. The
//! synthesis (`design` with a `[task]`) caps its task samples × iterations
//! and is pilot-timed (`design::synthesis::work`). `sweep` caps each sweep
//! and the sum over the file's sweeps ([`products`]).

mod hostile;

use hostile::{case, run_all, scratch, write, Case};

const PLATFORM: &str = r#"name = "t"
units = "in"

[geometry]
Rb = 3.0
Rp = 1.0
alpha_b = 30.0
alpha_p = 15.0

[limits]
Lmin = 4.5
Lmax = 7.5
theta_b_max = 45.0
theta_p_max = 45.0
D = 0.1
"#;

const MEAS_HEADER: &str = "x,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n";
const MEAS_ROW: &str = "0,0,5.5,0,0,0,5.5,5.5,5.5,5.5,5.5,5.5\n";

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn push(cases: &mut Vec<Case>, name: &str, args: &[&str], code: i32, needles: &[&str]) -> usize {
    cases.push(case(name, args, code, needles));
    cases.len() - 1
}

/// Class 1: every echo of a number goes through the short form (the
/// harness refuses a run of 40+ digits in any output).
fn echoes(dir: &std::path::Path, p: &str, out: &str, cases: &mut Vec<Case>) {
    let huge = write(
        dir,
        "huge_meas.csv",
        &format!("{MEAS_HEADER}0,0,1e308,0,0,0,5.5,5.5,5.5,5.5,5.5,5.5\n"),
    );
    let k = push(
        cases,
        "identify z = 1e308 echoed short",
        &["identify", p, &huge, "--out", out],
        2,
        &["1e308", "huge_meas.csv"],
    );
    cases[k] = cases[k]
        .clone()
        .expect("kind", "file")
        .expect("line", 2)
        .expect("field", "z");
    let tiny = write(
        dir,
        "tiny_meas.csv",
        &format!("{MEAS_HEADER}0,0,5.5,0,0,0,1e-320,5.5,5.5,5.5,5.5,5.5\n"),
    );
    push(
        cases,
        "identify reading 1e-320 echoed short",
        &["identify", p, &tiny, "--out", out],
        2,
        &["tiny_meas.csv", "l1"],
    );
    let q = write(
        dir,
        "quat_meas.csv",
        "x,y,z,qw,qx,qy,qz,l1,l2,l3,l4,l5,l6\n0,0,5.5,1e308,0,0,0,5.5,5.5,5.5,5.5,5.5,5.5\n",
    );
    push(
        cases,
        "identify quaternion 1e308 echoed short",
        &["identify", p, &q, "--out", out],
        2,
        &["quat_meas.csv", "qw"],
    );
    for (name, body, field) in [
        (
            "design variables max 1e308",
            "name = \"d\"\nplatform = \"good.toml\"\n[objective]\nmode = \"all\"\n[variables]\nRb = { min = 2.0, max = 1e308 }\n",
            "variables.Rb",
        ),
        (
            "design variables min 1e-320",
            "name = \"d\"\nplatform = \"good.toml\"\n[objective]\nmode = \"all\"\n[variables]\nRb = { min = 1e-320, max = 3.0 }\n",
            "variables.Rb",
        ),
    ] {
        let f = write(dir, &format!("{}.toml", name.replace(' ', "_")), body);
        let k = push(cases, name, &["design", &f, "--out", out], 2, &[field]);
        cases[k] = cases[k].clone().expect("kind", "file");
    }
}

/// Class 2: one pose reader with one set of range rules, file lines
/// counted from the header line, a BOM and quoted cells accepted by every
/// CSV reader.
fn readers(dir: &std::path::Path, p: &str, out: &str, cases: &mut Vec<Case>) {
    let roll = write(
        dir,
        "roll400.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,0,0\n0,0,5.5,400,0,0\n",
    );
    let z = write(
        dir,
        "z1e308.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,1e308,0,0,0\n",
    );
    let params = write(dir, "dev.toml", "mode = \"deviations\"\n");
    for (cmd, extra) in [
        ("ik", vec![]),
        ("check", vec![]),
        ("observe", vec!["--out", out]),
        ("compensate", vec!["--params", params.as_str()]),
    ] {
        for (file, field, line, label) in
            [(&roll, "roll_deg", 3, "roll 400"), (&z, "z", 2, "z 1e308")]
        {
            let mut a = vec![cmd, p, "--poses", file.as_str()];
            a.extend(extra.iter().copied());
            let k = push(
                cases,
                &format!("{cmd} {label} refused like ik"),
                &a,
                2,
                &[field],
            );
            cases[k] = cases[k]
                .clone()
                .expect("kind", "file")
                .expect("field", field)
                .expect("line", line);
        }
    }
    // A BOM and quoted cells: accepted by the pose reader ...
    let bom = write(
        dir,
        "bom_poses.csv",
        "\u{feff}\"x\",y,z,roll_deg,pitch_deg,\"yaw_deg\"\n\"0\",0,5.5,0,0,\"0\"\n",
    );
    push(
        cases,
        "ik pose CSV with BOM and quotes",
        &["ik", p, "--poses", &bom],
        0,
        &[],
    );
    push(
        cases,
        "check pose CSV with BOM and quotes",
        &["check", p, "--poses", &bom],
        0,
        &[],
    );
    let bom_legs = write(
        dir,
        "bom_legs.csv",
        "\u{feff}l1,l2,l3,l4,l5,\"l6\"\n6,6,6,6,6,\"6\"\n",
    );
    push(
        cases,
        "fk leg CSV with BOM and quotes",
        &["fk", p, "--lengths", &bom_legs],
        0,
        &[],
    );
    // ... and by the measurement reader: the header is read, and the bad
    // cell on line 3 is named with its file, line and column.
    let meas = write(
        dir,
        "bom_meas.csv",
        &format!(
            "\u{feff}\"x\",y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n{MEAS_ROW}\"0\",0,5.5,0,0,0,5.5,5.5,\"oops\",5.5,5.5,5.5\n"
        ),
    );
    let k = push(
        cases,
        "identify measurement CSV with BOM and quotes: line 3 l3",
        &["identify", p, &meas, "--out", out],
        2,
        &["bom_meas.csv:3", "l3"],
    );
    cases[k] = cases[k]
        .clone()
        .expect("kind", "file")
        .expect("file", "bom_meas.csv")
        .expect("line", 3)
        .expect("field", "l3");
    let roll_meas = write(
        dir,
        "roll_meas.csv",
        &format!("{MEAS_HEADER}{MEAS_ROW}0,0,5.5,400,0,0,5.5,5.5,5.5,5.5,5.5,5.5\n"),
    );
    let k = push(
        cases,
        "identify roll 400 refused like ik",
        &["identify", p, &roll_meas, "--out", out],
        2,
        &["roll_deg"],
    );
    cases[k] = cases[k]
        .clone()
        .expect("line", 3)
        .expect("field", "roll_deg");
    let open_quote = write(
        dir,
        "open_quote.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n\"0,0,5.5,0,0,0\n",
    );
    let k = push(
        cases,
        "unterminated quote names the line",
        &["ik", p, "--poses", &open_quote],
        2,
        &["open_quote.csv:2", "quote"],
    );
    cases[k] = cases[k].clone().expect("line", 2);
}

/// Class 3: every argument checked before any work and named as the user
/// gave it. The measurement file of these cases does not exist: an error
/// that names the argument proves the argument was checked first.
fn arguments(dir: &std::path::Path, p: &str, out: &str, cases: &mut Vec<Case>) {
    let missing = "/nonexistent/m.csv";
    let id = |extra: &[&str]| {
        let mut a = s(&["identify", p, missing, "--out", out]);
        a.extend(s(extra));
        a
    };
    let mut add = |name: &str, args: Vec<String>, needle: &str, kind: &str| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        cases.push(
            case(name, &a, 2, &[needle])
                .expect("kind", kind)
                .expect("field", needle),
        );
    };
    add(
        "identify --tsvd-tolerance 1 before the data",
        id(&["--regularise", "tsvd", "--tsvd-tolerance", "1"]),
        "--tsvd-tolerance",
        "argument",
    );
    add(
        "identify --tikhonov-weight 0 before the data",
        id(&["--regularise", "tikhonov", "--tikhonov-weight", "0"]),
        "--tikhonov-weight",
        "argument",
    );
    add(
        "identify --max-iterations 0 (the library's one rule)",
        id(&["--max-iterations", "0"]),
        "--max-iterations",
        "argument",
    );
    add(
        "identify --max-iterations 20000 (the library's one rule)",
        id(&["--max-iterations", "20000"]),
        "--max-iterations",
        "argument",
    );
    add(
        "identify --out-params /proc/p.toml before the data",
        id(&["--out-params", "/proc/p.toml"]),
        "--out-params",
        "output",
    );
    add(
        "identify --truth nope.toml named --truth",
        id(&["--truth", "/nonexistent/nope.toml"]),
        "--truth",
        "argument",
    );
    add(
        "identify --free -b1x parsed as a value",
        id(&["--free", "-q9"]),
        "--free",
        "argument",
    );
    add(
        "identify --free unknown",
        id(&["--free", "zz*"]),
        "--free",
        "argument",
    );
    let existing = write(dir, "existing.csv", "x\n");
    let sel = |extra: &[&str]| {
        let mut a = s(&["select-poses", p, "--count", "10"]);
        a.extend(s(extra));
        a
    };
    add(
        "select-poses bad --report named --report",
        sel(&["--report", &existing]),
        "--report",
        "output",
    );
    let same = dir.join("same_out").to_string_lossy().into_owned();
    add(
        "select-poses --out X --report X refused before work",
        sel(&["--out", &same, "--report", &same]),
        "--report",
        "argument",
    );
    add(
        "select-poses --free -b1x parsed as a value",
        sel(&["--free", "-q9", "--no-report"]),
        "--free",
        "argument",
    );
    add(
        "select-poses --count 0 is an argument",
        sel(&["--count", "0", "--no-report"]),
        "--count",
        "argument",
    );
    add(
        "select-poses K > N names --count",
        sel(&["--count", "30", "--candidates", "10", "--no-report"]),
        "--count",
        "argument",
    );
    add(
        "select-poses --margin 2 is an argument",
        sel(&["--margin", "2", "--no-report"]),
        "--margin",
        "argument",
    );
    add(
        "select-poses --criterion Q is an argument",
        sel(&["--criterion", "Q", "--no-report"]),
        "--criterion",
        "argument",
    );
    add(
        "select-poses existing --out is output",
        sel(&["--out", &existing, "--no-report"]),
        "--out",
        "output",
    );
    let poses = write(
        dir,
        "ok_poses.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,0,0\n",
    );
    add(
        "observe --rank-tolerance 2 is an argument",
        s(&[
            "observe",
            p,
            "--poses",
            &poses,
            "--rank-tolerance",
            "2",
            "--out",
            out,
        ]),
        "--rank-tolerance",
        "argument",
    );
    add(
        "observe --free -b1x parsed as a value",
        s(&[
            "observe", p, "--poses", &poses, "--free", "-q9", "--out", out,
        ]),
        "--free",
        "argument",
    );
    add(
        "compensate existing --out is output",
        s(&["compensate", p, "--poses", &poses, "--out", &existing]),
        "--out",
        "output",
    );
    add(
        "compensate --out /proc/r.csv before work",
        s(&["compensate", p, "--poses", &poses, "--out", "/proc/r.csv"]),
        "--out",
        "output",
    );
    add(
        "compensate missing --params is an argument",
        s(&[
            "compensate",
            p,
            "--poses",
            &poses,
            "--params",
            "/nonexistent/x.toml",
        ]),
        "--params",
        "argument",
    );
}

/// Class 4 and 5: failed computations are failures; `--json` errors have
/// the right kind and location; a result that fails carries its `error`.
fn failures(dir: &std::path::Path, p: &str, cases: &mut Vec<Case>) {
    // A target outside the workspace: exit 2, and the JSON result object
    // carries the error (the harness checks `error.kind` etc.).
    let far = write(
        dir,
        "far_target.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,0,0\n0,0,50,0,0,0\n",
    );
    let k = push(
        cases,
        "compensate target outside: result with error",
        &["compensate", p, "--poses", &far],
        2,
        &["far_target.csv:3", "outside the workspace"],
    );
    cases[k] = cases[k].clone().expect("kind", "input").with_result();
    // A platform without `name`: the key is `name`, not `platform.name`.
    let noname = write(dir, "noname.toml", &PLATFORM.replace("name = \"t\"\n", ""));
    let k = push(
        cases,
        "missing name key is `name`",
        &["platform", &noname],
        2,
        &["noname.toml", "name"],
    );
    cases[k] = cases[k].clone().expect("field", "name");
    // An infeasible design (no design holds the joint gap) exits 1 and
    // writes no design file.
    let infeasible = write(
        dir,
        "infeasible.toml",
        "name = \"inf\"\nplatform = \"good.toml\"\n[objective]\nmode = \"all\"\nroll = [0.0, 0.0]\npitch = [0.0, 0.0]\nyaw = [0.0, 0.0]\nsamples = 1\n[variables]\nRb = { min = 2.5, max = 3.0 }\n[constraints]\njoint_gap = 7.0\n[solver]\nstarts = 1\nmax_iterations = 3\nseed = 1\n",
    );
    let infeasible_out = dir.join("inf_out").to_string_lossy().into_owned();
    let k = push(
        cases,
        "infeasible design exits 1",
        &["design", &infeasible, "--out", &infeasible_out],
        1,
        &["infeasible"],
    );
    cases[k] = cases[k].clone().expect("kind", "failed");
}

/// Class 8: the left-overs of the first corpus, checked with the other
/// fields of their files before any work.
fn leftovers(dir: &std::path::Path, out: &str, cases: &mut Vec<Case>) {
    let ws = |name: &str, extra: &str| {
        format!(
            "name = \"{name}\"\nplatform = \"good.toml\"\n[workspace]\nmode = \"all\"\nroll = [0.0, 0.0]\npitch = [0.0, 0.0]\nyaw = [0.0, 0.0]\nsamples = 1\n{extra}"
        )
    };
    let sweep = |body: &str| {
        format!("name = \"s\"\nplatform = \"good.toml\"\n[[sweep]]\nname = \"a\"\n{body}")
    };
    for (name, file, body, cmd, field) in [
        (
            "workspace name of 300 characters",
            "w_name.toml",
            ws(&"n".repeat(300), ""),
            "workspace",
            "name",
        ),
        (
            "workspace tolerance 1e-300",
            "w_tol.toml",
            ws("w", "tolerance = 1e-300\n"),
            "workspace",
            "workspace.tolerance",
        ),
        (
            "sweep C = nan",
            "s_c.toml",
            sweep("kind = \"stroke\"\nC = nan\nvalues = [1.0, 2.0]\n"),
            "sweep",
            "sweep[0].C",
        ),
        (
            "sweep stroke value gives a bad platform",
            "s_v.toml",
            sweep("kind = \"stroke\"\nC = 1.5\nvalues = [1.0, 1e7]\n"),
            "sweep",
            "sweep[0].values[1]",
        ),
        (
            "sweep rotation_z at 1e308",
            "s_z.toml",
            sweep("kind = \"rotation_z\"\nposition = [0.0, 0.0, 1e308]\nvalues = [0.0, 10.0]\n"),
            "sweep",
            "sweep[0].position",
        ),
    ] {
        let f = write(dir, file, &body);
        cases.push(
            case(name, &[cmd, &f, "--out", out], 2, &[file, field])
                .expect("kind", "file")
                .expect("field", field),
        );
    }
}

/// Class 6 and 4: work bounded by the product of the sizes (each factor
/// within its own cap), and a warning where the answer is not meaningful.
fn products(dir: &std::path::Path, p: &str, out: &str, cases: &mut Vec<Case>) {
    // Two sweeps each within the cap of line solves, their sum over it: the
    // larger share's values named with file and line.
    let sweeps = write(
        dir,
        "two_sweeps.toml",
        "name = \"s\"\nplatform = \"good.toml\"\n[[sweep]]\nname = \"a\"\nkind = \"orientation_box\"\nsamples = 50\nvalues = [1.0, 2.0, 3.0]\n[[sweep]]\nname = \"b\"\nkind = \"orientation_box\"\nsamples = 50\nvalues = [1.0, 2.0, 3.0]\n",
    );
    let sweep_out = format!("{out}_two_sweeps");
    cases.push(
        case(
            "sweep: two sweeps within the cap each, over it together",
            &["sweep", &sweeps, "--out", &sweep_out],
            2,
            &[
                "two_sweeps.toml:12",
                "sweep[0]",
                "sweep[1]",
                "together",
                "line solves",
            ],
        )
        .expect("kind", "file")
        .expect("field", "sweep[1].values")
        .expect("line", 12),
    );
    cases.push(
        case(
            "select-poses candidates × count over the cap",
            &[
                "select-poses",
                p,
                "--count",
                "2000",
                "--candidates",
                "50000",
                "--no-report",
            ],
            2,
            &["--candidates", "--count", "candidate-pose pairs"],
        )
        .expect("kind", "argument")
        .expect("field", "--candidates"),
    );
    // 30,000 poses × 6 × 132 accurate-model parameters: each size is
    // allowed, their product is not (refused before any kinematics).
    let mut many = String::from("x,y,z,roll_deg,pitch_deg,yaw_deg\n");
    for k in 0..30_000 {
        many.push_str(&format!("0,0,{},0,0,0\n", 5.0 + (k % 100) as f64 * 1e-3));
    }
    let many = write(dir, "many_poses.csv", &many);
    cases.push(
        case(
            "observe poses × 6 × parameters over the cap",
            &[
                "observe", p, "--poses", &many, "--model", "accurate", "--free", "*", "--out", out,
            ],
            2,
            &["--poses", "bytes of peak memory"],
        )
        .expect("kind", "argument")
        .expect("field", "--poses"),
    );
    // 30,000 measurements × 6 × (132 + 3) unknowns: refused before any
    // kinematics, the positional argument named as the usage names it.
    let mut meas = String::from(MEAS_HEADER);
    for k in 0..30_000 {
        meas.push_str(&format!(
            "0,0,{},0,0,0,5.5,5.5,5.5,5.5,5.5,5.5\n",
            5.0 + (k % 100) as f64 * 1e-3
        ));
    }
    let meas = write(dir, "many_meas.csv", &meas);
    cases.push(
        case(
            "identify measurements × 6 × unknowns over the cap",
            &[
                "identify", p, &meas, "--model", "accurate", "--free", "*", "--out", out,
            ],
            2,
            &["MEASUREMENTS", "bytes of peak memory"],
        )
        .expect("kind", "argument")
        .expect("field", "MEASUREMENTS"),
    );
    let sing = write(
        dir,
        "pitch90.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,90,0\n0.1,0,5.5,0,0,0\n0,0.1,5.5,5,0,0\n0,0,5.6,0,5,0\n0,0,5.5,0,0,5\n0.1,0.1,5.5,0,0,0\n0,0,5.7,3,3,3\n",
    );
    let sing_out = dir.join("sing_out").to_string_lossy().into_owned();
    cases.push(case(
        "observe at the angles' singularity warns",
        &[
            "observe", p, "--poses", &sing, "--free", "b*", "--out", &sing_out, "--force",
        ],
        0,
        &["pitch90.csv:2", "roll/yaw singularity"],
    ));
}

/// Class 6 for the study and the design (each size within its own cap,
/// their product or sum of products not), and class 5 for the study file:
/// errors found after reading — a cap, a bad value met during the run —
/// name the file, the field as spelt in it and its line.
fn study_and_design_work(dir: &std::path::Path, out: &str, cases: &mut Vec<Case>) {
    let study =
        |file: &str, body: &str| write(dir, file, &format!("platform = \"good.toml\"\n{body}"));
    // identification rows: Σ counts × 2 × seeds × 6 (line 5 sets `counts`)
    let counts = ["500"; 10].join(", ");
    let rows = study(
        "study_rows.toml",
        &format!("[poses]\ncandidates = 2000\n[convergence]\ncounts = [{counts}]\nseeds = 100\n"),
    );
    cases.push(
        case(
            "study counts × seeds over the identification cap",
            &["simulate-calibration", &rows, "--out", out],
            2,
            &[
                "study_rows.toml:5",
                "`convergence.counts`",
                "`convergence.seeds` 100",
                "identification rows",
            ],
        )
        .expect("kind", "file")
        .expect("field", "convergence.counts")
        .expect("line", 5),
    );
    // selection pairs: candidates × count × 2 (line 3 sets `candidates`)
    let pairs = study(
        "study_pairs.toml",
        "[poses]\ncandidates = 20000\ncount = 2000\n",
    );
    cases.push(
        case(
            "study candidates × count over the selection cap",
            &["simulate-calibration", &pairs, "--out", out],
            2,
            &[
                "study_pairs.toml:3",
                "`poses.count` 2,000",
                "candidate-pose pairs",
            ],
        )
        .expect("kind", "file")
        .expect("field", "poses.candidates")
        .expect("line", 3),
    );
    // A listed pose outside the workspace, found during the run: the
    // file, `poses.list` and the line of the list.
    let mut list = String::from("[poses]\nsource = \"listed\"\nlist = [\n");
    for k in 0..7 {
        list.push_str(&format!(
            "  [0.0, 0.0, {}, 0.0, 0.0, 0.0],\n",
            5.4 + 0.05 * k as f64
        ));
    }
    list.push_str("  [0.0, 0.0, 50.0, 0.0, 0.0, 0.0],\n]\n");
    let outside = study("study_outside.toml", &list);
    cases.push(
        case(
            "study listed pose outside: file, field, line",
            &["simulate-calibration", &outside, "--out", out],
            2,
            &["study_outside.toml:4", "poses.list", "pose 8"],
        )
        .expect("kind", "file")
        .expect("field", "poses.list")
        .expect("line", 4),
    );
    // Class 1 in the study file: every echo in the short form.
    for (file, body, field, line) in [
        (
            "study_hw.toml",
            "[actual]\nhalf_width = 1e308\n",
            "actual.half_width",
            3,
        ),
        (
            "study_noise.toml",
            "[noise]\nlevel = \"custom\"\nposition = 1e-320\nangle_deg = 1e308\n",
            "noise.angle_deg",
            5,
        ),
        (
            "study_margin.toml",
            "[poses]\nmargin = 1e308\n",
            "poses.margin",
            3,
        ),
    ] {
        let f = study(file, body);
        cases.push(
            case(
                format!("study {field} echoed short"),
                &["simulate-calibration", &f, "--out", out],
                2,
                &[file, field],
            )
            .expect("kind", "file")
            .expect("field", field)
            .expect("line", line),
        );
    }
    // A missing `platform` key is `platform`, whatever key comes first.
    let noplat = write(dir, "study_noplat.toml", "seed = 1\n[poses]\ncount = 28\n");
    cases.push(
        case(
            "study without platform names `platform`",
            &["simulate-calibration", &noplat, "--out", out],
            2,
            &["study_noplat.toml", "platform"],
        )
        .expect("kind", "file")
        .expect("field", "platform"),
    );
    // ... in workspace and design files too (their first key is `name`).
    for (cmd, file, body) in [
        (
            "workspace",
            "ws_noplat.toml",
            "name = \"w\"\n[workspace]\nmode = \"all\"\n",
        ),
        (
            "design",
            "design_noplat.toml",
            "name = \"d\"\n[variables]\nRb = { min = 2.5, max = 3.5 }\n",
        ),
    ] {
        let f = write(dir, file, body);
        cases.push(
            case(
                format!("{cmd} file without platform names `platform`"),
                &[cmd, &f, "--out", out],
                2,
                &[file, "platform"],
            )
            .expect("kind", "file")
            .expect("field", "platform"),
        );
    }
    // design: starts × iterations × orientations × rays (line 12: starts)
    let design = write(
        dir,
        "design_work.toml",
        "name = \"w\"\nplatform = \"good.toml\"\n[objective]\nmode = \"all\"\nroll = [0.0, 10.0]\npitch = [0.0, 10.0]\nyaw = [0.0, 10.0]\nsamples = 4\n[variables]\nRb = { min = 2.5, max = 3.5 }\n[solver]\nstarts = 16\nmax_iterations = 200\n",
    );
    cases.push(
        case(
            "design starts × iterations × orientations over the cap",
            &["design", &design, "--out", out],
            2,
            &[
                "design_work.toml:12",
                "`solver.starts` 16",
                "`solver.max_iterations` 200",
                "`objective.samples` 4",
                "line solves",
            ],
        )
        .expect("kind", "file")
        .expect("field", "solver.starts")
        .expect("line", 12),
    );
}

/// Gaps of the class × command matrix (see the table at the top of this
/// file): echoes of flags and design constraints, flags of the study
/// command, caps of the older commands through the newer readers.
fn matrix_gaps(dir: &std::path::Path, p: &str, out: &str, cases: &mut Vec<Case>) {
    // Class 1 through flags: the value echoed in the short form, the flag named.
    for (cmd, flag, v) in [
        ("select-poses", "--margin", "1e308"),
        ("select-poses", "--max-angle", "1e308"),
        ("select-poses", "--margin", "-1e-320"),
    ] {
        cases.push(
            case(
                format!("{cmd} {flag} {v} echoed short"),
                &[cmd, p, "--count", "10", flag, v, "--no-report"],
                2,
                &[flag],
            )
            .expect("kind", "argument")
            .expect("field", flag),
        );
    }
    let poses = write(
        dir,
        "gap_poses.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,0,0\n",
    );
    for (flag, v) in [
        ("--noise-position", "1e308"),
        ("--noise-rotation-deg", "-1e-320"),
    ] {
        cases.push(
            case(
                format!("observe {flag} {v} echoed short"),
                &["observe", p, "--poses", &poses, flag, v, "--out", out],
                2,
                &[flag],
            )
            .expect("kind", "argument")
            .expect("field", flag),
        );
    }
    // Class 1 and 5 in a design file's constraints: file, field and line.
    for (key, v, field) in [
        ("joint_gap", "1e308", "constraints.joint_gap"),
        (
            "min_inverse_condition",
            "-1e-320",
            "constraints.min_inverse_condition",
        ),
    ] {
        let f = write(
            dir,
            &format!("gap_{key}.toml"),
            &format!("name = \"g\"\nplatform = \"good.toml\"\n[objective]\nmode = \"all\"\n[variables]\nRb = {{ min = 2.5, max = 3.5 }}\n[constraints]\n{key} = {v}\n"),
        );
        cases.push(
            case(
                format!("design {field} = {v}"),
                &["design", &f, "--out", out],
                2,
                &[field],
            )
            .expect("kind", "file")
            .expect("field", field)
            .expect("line", 8),
        );
    }
    // Class 4: an identification that stops at its iteration limit is a
    // failure (exit 1, kind `failed`), in identify and in the study.
    let root = env!("CARGO_MANIFEST_DIR");
    let fau = format!("{root}/problems/fau.toml");
    let meas = format!("{root}/problems/calibration_case2/measurements.csv");
    let id_out = dir.join("gap_id").to_string_lossy().into_owned();
    cases.push(
        case(
            "identify stopped at --max-iterations 1 is a failure",
            &[
                "identify",
                &fau,
                &meas,
                "--max-iterations",
                "1",
                "--out",
                &id_out,
                "--force",
            ],
            1,
            &[],
        )
        .expect("kind", "failed"),
    );
    let short = write(
        dir,
        "gap_short_study.toml",
        &format!("platform = \"{fau}\"\n[poses]\ncandidates = 60\ncount = 10\n[compensation]\ntargets = 2\n[convergence]\nseeds = 1\n[identify]\nmax_iterations = 1\n"),
    );
    let study_out = dir.join("gap_study_out").to_string_lossy().into_owned();
    cases.push(
        case(
            "study identification stopped at its limit is a failure",
            &[
                "simulate-calibration",
                &short,
                "--out",
                &study_out,
                "--force",
            ],
            1,
            &[],
        )
        .expect("kind", "failed"),
    );
    // Class 3 for the study command: a bad --out is named before any work.
    let study = write(dir, "gap_study.toml", "platform = \"good.toml\"\n");
    let existing = write(dir, "gap_existing.txt", "x\n");
    cases.push(
        case(
            "simulate-calibration --out a file is output",
            &["simulate-calibration", &study, "--out", &existing],
            2,
            &["--out"],
        )
        .expect("kind", "output")
        .expect("field", "--out"),
    );
}

#[test]
fn hostile_corpus_ii() {
    let dir = scratch("hostile-ii");
    let p = write(&dir, "good.toml", PLATFORM);
    let out = dir.join("out").to_string_lossy().into_owned();
    let mut cases = Vec::new();
    echoes(&dir, &p, &out, &mut cases);
    readers(&dir, &p, &out, &mut cases);
    arguments(&dir, &p, &out, &mut cases);
    failures(&dir, &p, &mut cases);
    leftovers(&dir, &out, &mut cases);
    products(&dir, &p, &out, &mut cases);
    study_and_design_work(&dir, &out, &mut cases);
    matrix_gaps(&dir, &p, &out, &mut cases);
    eprintln!("hostile corpus II: {} cases", cases.len());
    run_all(&cases, &dir);
    // No design file that looks like a result was written by the
    // infeasible design.
    assert!(!dir.join("inf_out").join("design.toml").exists());
    // Refused outputs were never created.
    assert!(!dir.join("same_out").exists());
    assert_eq!(
        std::fs::read_to_string(dir.join("existing.csv")).unwrap(),
        "x\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

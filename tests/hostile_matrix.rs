//! The class × command matrix of `tests/hostile_ii.rs`, re-verified for the
//! older commands (`platform`, `ik`, `check`, `fk`, `workspace`, `sweep`,
//! `accuracy`) by one actual case per cell (issue 20): each case names its
//! cell, `class N command`. Every case runs as text and with `--json`
//! through the shared harness (`tests/hostile/mod.rs`), which also checks
//! for panics, NaN/inf, numbers echoed in full and Rust `Debug` text.
//!
//! The classes: 1 echoes in the short form; 2 the readers' range rules,
//! a BOM and quoted cells accepted; 3 every argument checked before work
//! and named as given; 4 failed computations exit 1; 5 `--json` errors
//! with kind, field, file and line; 6 work capped by the product of the
//! sizes; 8 the first corpus's leftovers. Cells where a class does not
//! apply (no file of that kind, no long work) have no case; they are `·`
//! in the matrix.
//!
//! Defects this file found, fixed in shared code: an input message that
//! starts by naming a flag (`--draws must be …`, `give exactly one of
//! --pose …`) was `kind: "input"` with no field (now `argument`, the flag:
//! `cli_error.rs`); `accuracy`'s file errors lost their file, line and
//! field in the JSON; its draws × poses cap named no field and no line (now
//! `work::check_product`, located in the file or named by `--draws`); a
//! length tolerance of 1e308 ran the whole Monte Carlo and exited 1 (now
//! refused beyond the platform's size, with field and line); `sweep --only`
//! with an unknown name was no argument error.

mod hostile;

use hostile::{case, run_all, scratch, write, Case};

const PLATFORM: &str = include_str!("../problems/standard.toml");
const POSE_HEADER: &str = "x,y,z,roll_deg,pitch_deg,yaw_deg\n";
const LEG_HEADER: &str = "l1,l2,l3,l4,l5,l6\n";

fn problems(name: &str) -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(name),
    )
    .unwrap()
}

/// `text` with the first line starting with `from` replaced by `to`.
fn replaced(text: &str, from: &str, to: &str) -> String {
    let mut done = false;
    text.lines()
        .map(|l| {
            if !done && l.starts_with(from) {
                done = true;
                to.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn the_older_commands_cells() {
    let dir = scratch("hostile-matrix");
    let d = |n: &str, t: &str| write(&dir, n, t);
    let p = d("p.toml", PLATFORM);
    d("standard.toml", PLATFORM);
    d("fau.toml", &problems("fau.toml"));
    d("standard_notes.md", &problems("standard_notes.md"));
    let out = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let mut cases: Vec<Case> = Vec::new();
    let mut add = |c: Case| cases.push(c);

    // platform
    let rb = d("rb.toml", &replaced(PLATFORM, "Rb = 3.0", "Rb = 1e308"));
    add(case(
        "class 1 platform: Rb = 1e308 echoed short",
        &["platform", &rb],
        2,
        &["geometry.Rb", "1e308"],
    )
    .expect("field", "geometry.Rb")
    .expect("line", 7));
    let bom = d("bom.toml", &format!("\u{feff}{PLATFORM}"));
    add(case(
        "class 2 platform: a BOM accepted",
        &["platform", &bom],
        0,
        &[],
    ));
    add(case(
        "class 3 platform: a missing file named",
        &["platform", &out("nope.toml")],
        2,
        &["nope.toml"],
    )
    .expect("kind", "file"));
    let noname = d(
        "noname.toml",
        &PLATFORM
            .lines()
            .filter(|l| !l.starts_with("name"))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    add(case(
        "class 5 platform: a missing name is `name`",
        &["platform", &noname],
        2,
        &["name"],
    )
    .expect("field", "name")
    .expect("kind", "file"));
    let long = d(
        "long.toml",
        &replaced(
            PLATFORM,
            "name =",
            &format!("name = \"{}\"", "a".repeat(300)),
        ),
    );
    add(case(
        "class 8 platform: a 300-character name refused with its field",
        &["platform", &long],
        2,
        &["name"],
    )
    .expect("field", "name")
    .expect("line", 3));

    // ik and check: the one pose reader
    let pbom = d("pbom.csv", &format!("\u{feff}{POSE_HEADER}0,0,5.5,0,0,0\n"));
    let quoted = d(
        "quoted.csv",
        &format!("{POSE_HEADER}\"0\",\"0\",\"5.5\",\"0\",\"0\",\"0\"\n"),
    );
    let roll = d("roll.csv", &format!("{POSE_HEADER}0,0,5.5,400,0,0\n"));
    let huge = d("huge.csv", &format!("{POSE_HEADER}0,0,1e308,0,0,0\n"));
    for cmd in ["ik", "check"] {
        add(case(
            format!("class 1 {cmd}: --pose yaw 1e308 echoed short"),
            &[cmd, &p, "--pose", "0,0,5.5,0,0,1e308"],
            2,
            &["--pose", "1e308"],
        )
        .expect("kind", "argument")
        .expect("field", "--pose"));
        add(case(
            format!("class 2 {cmd}: a pose CSV with a BOM"),
            &[cmd, &p, "--poses", &pbom],
            0,
            &[],
        ));
        add(case(
            format!("class 2 {cmd}: quoted cells"),
            &[cmd, &p, "--poses", &quoted],
            0,
            &[],
        ));
        add(case(
            format!("class 2 {cmd}: roll 400 refused at its line"),
            &[cmd, &p, "--poses", &roll],
            2,
            &["roll_deg", "roll.csv"],
        )
        .expect("line", 2)
        .expect("field", "roll_deg"));
        add(case(
            format!("class 2 {cmd}: z = 1e308 refused at its line"),
            &[cmd, &p, "--poses", &huge],
            2,
            &["huge.csv"],
        )
        .expect("line", 2)
        .expect("field", "z"));
        add(case(
            format!("class 3 {cmd}: a missing poses file"),
            &[cmd, &p, "--poses", &out("nope.csv")],
            2,
            &["nope.csv"],
        )
        .expect("kind", "file"));
        add(case(
            format!("class 5 {cmd}: no pose given is an argument error"),
            &[cmd, &p],
            2,
            &["--pose"],
        )
        .expect("kind", "argument")
        .expect("field", "--pose"));
    }

    // fk: the one reading reader
    let lbom = d(
        "lbom.csv",
        &format!("\u{feff}{LEG_HEADER}5.5,5.5,5.5,5.5,5.5,5.5\n"),
    );
    let lhuge = d(
        "lhuge.csv",
        &format!("{LEG_HEADER}1e308,5.5,5.5,5.5,5.5,5.5\n"),
    );
    let lfar = d("lfar.csv", &format!("{LEG_HEADER}50,5.5,5.5,5.5,5.5,5.5\n"));
    add(case(
        "class 1 fk: l1 = 1e308 echoed short",
        &["fk", &p, "--lengths", &lhuge],
        2,
        &["l1", "1e308"],
    )
    .expect("line", 2)
    .expect("field", "l1"));
    add(case(
        "class 2 fk: a readings CSV with a BOM",
        &["fk", &p, "--lengths", &lbom],
        0,
        &[],
    ));
    add(case(
        "class 3 fk: --tolerance -1 named",
        &[
            "fk",
            &p,
            "--legs",
            "5.5,5.5,5.5,5.5,5.5,5.5",
            "--tolerance",
            "-1",
        ],
        2,
        &["--tolerance"],
    )
    .expect("kind", "argument")
    .expect("field", "--tolerance"));
    add(case(
        "class 4 fk: readings no pose reaches fail (exit 1)",
        &["fk", &p, "--lengths", &lfar],
        1,
        &["forward kinematics failed"],
    ));
    add(case(
        "class 5 fk: no readings given is an argument error",
        &["fk", &p],
        2,
        &["--legs"],
    )
    .expect("kind", "argument")
    .expect("field", "--legs"));

    // workspace
    let ws = problems("standard_workspace.toml");
    let wtol = d(
        "ws_tol.toml",
        &replaced(&ws, "tolerance =", "tolerance = 1e308"),
    );
    let wtiny = d(
        "ws_tiny.toml",
        &replaced(&ws, "tolerance =", "tolerance = 1e-300"),
    );
    let wok = d("ws.toml", &ws);
    add(case(
        "class 1 workspace: tolerance 1e308 echoed short",
        &["workspace", &wtol, "--out", &out("w1")],
        2,
        &["workspace.tolerance", "1e308"],
    )
    .expect("line", 14));
    add(case(
        "class 3 workspace: an --out that cannot be made",
        &["workspace", &wok, "--out", "/proc/x/y"],
        2,
        &["--out"],
    )
    .expect("kind", "output")
    .expect("field", "--out"));
    add(case(
        "class 8 workspace: a tolerance no rule can reach refused",
        &["workspace", &wtiny, "--out", &out("w2")],
        2,
        &["workspace.tolerance"],
    )
    .expect("field", "workspace.tolerance")
    .expect("line", 14));

    // sweep
    let sw = problems("standard_sweeps.toml");
    let snan = d("sw_nan.toml", &replaced(&sw, "C = 1.5", "C = nan"));
    let shuge = d(
        "sw_huge.toml",
        &replaced(&sw, "values = [0.5, 1.0", "values = [1e308, 1.0, 1.5]"),
    );
    let sok = d("sw.toml", &sw);
    add(case(
        "class 1 sweep: a value 1e308 echoed short",
        &[
            "sweep",
            &shuge,
            "--only",
            "fig_2_13_stroke",
            "--out",
            &out("s1"),
        ],
        2,
        &["sweep[2].values[0]", "1e308"],
    )
    .expect("field", "sweep[2].values[0]"));
    add(case(
        "class 3 sweep: --only an unknown name is an argument error",
        &["sweep", &sok, "--only", "nope", "--out", &out("s2")],
        2,
        &["--only", "nope"],
    )
    .expect("kind", "argument")
    .expect("field", "--only"));
    add(case(
        "class 8 sweep: C = NaN named",
        &[
            "sweep",
            &snan,
            "--only",
            "fig_2_13_stroke",
            "--out",
            &out("s3"),
        ],
        2,
        &["sweep[2].C"],
    )
    .expect("field", "sweep[2].C")
    .expect("line", 25));

    // accuracy
    let tol = problems("tolerances.toml");
    let thuge = d(
        "tol_huge.toml",
        &replaced(&tol, "joint_length =", "joint_length = 1e308"),
    );
    let tdraws = d(
        "tol_draws.toml",
        &replaced(&tol, "draws =", "draws = 10000000"),
    );
    let tok = d("tol.toml", &tol);
    add(case(
        "class 1+2 accuracy: a length tolerance 1e308 refused with field and line",
        &["accuracy", &thuge, "--out", &out("a1")],
        2,
        &["tolerances.joint_length", "1e308"],
    )
    .expect("kind", "file")
    .expect("field", "tolerances.joint_length")
    .expect("line", 15));
    add(case(
        "class 3 accuracy: --draws 0 is an argument error",
        &["accuracy", &tok, "--draws", "0", "--out", &out("a2")],
        2,
        &["--draws"],
    )
    .expect("kind", "argument")
    .expect("field", "--draws"));
    add(case(
        "class 6 accuracy: draws × poses over the cap, the file's field and line",
        &["accuracy", &tdraws, "--out", &out("a3")],
        2,
        &["draws", "commanded poses"],
    )
    .expect("kind", "file")
    .expect("field", "draws")
    .expect("line", 11));
    add(case(
        "class 6 accuracy: --draws × poses over the cap, named by the flag",
        &["accuracy", &tok, "--draws", "1000000", "--out", &out("a4")],
        2,
        &["--draws"],
    )
    .expect("kind", "argument")
    .expect("field", "--draws"));

    run_all(&cases, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

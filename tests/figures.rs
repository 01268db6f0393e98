//! Every kind of committed figure, rendered from small inputs (issue 19):
//! each report-writing command runs once into a temporary folder, and every
//! SVG it writes must be non-empty, name its axes (the `<desc>` the figure
//! module writes) with labels that are drawn and carry a unit (or are a
//! count), and hold no NaN, inf or `-0` text.

use std::path::{Path, PathBuf};
use std::process::Command;
use stewart_opt::report::svg::{axes_of, texts};

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn run(dir: &Path, args: &[&str]) {
    let o = Command::new(BIN)
        .args(args)
        .arg("--quiet")
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn svgs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            svgs(&p, out);
        } else if p.extension().is_some_and(|x| x == "svg") {
            out.push(p);
        }
    }
}

/// A label with its unit: `(…)` or `[…]`, or a count (iterations,
/// indices, numbers of items) or a named parameter axis.
fn has_unit(label: &str) -> bool {
    (label.contains('(') && label.contains(')'))
        || (label.contains('[') && label.contains(']'))
        || ["iteration", "parameter"].contains(&label)
}

#[test]
fn every_figure_kind_renders_with_labelled_axes_and_finite_text() {
    let base = std::env::temp_dir().join(format!("stewart-figures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let w = base.join("work");
    std::fs::create_dir_all(&w).unwrap();
    let problems = Path::new(ROOT).join("problems");
    for e in std::fs::read_dir(&problems).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, w.join(p.file_name().unwrap())).unwrap();
        }
    }
    // small problems of every workspace and sweep figure
    std::fs::write(
        w.join("box.toml"),
        r#"name = "box"
platform = "standard.toml"
[workspace]
mode = "all"
roll = [0.0, 5.0]
pitch = [0.0, 5.0]
yaw = [0.0, 5.0]
samples = 2
convergence = [2, 3]
tolerance = 3e-2
"#,
    )
    .unwrap();
    std::fs::write(
        w.join("sweeps.toml"),
        r#"name = "sweeps"
platform = "standard.toml"
[[sweep]]
name = "joint_angle"
kind = "joint_angle"
values = [30.0, 45.0]
orientations = [[0, 0, 0], [5, 5, 5]]
[[sweep]]
name = "joint_angle_nominal"
kind = "joint_angle"
mounting = "nominal"
values = [30.0, 45.0]
[[sweep]]
name = "stroke"
kind = "stroke"
C = 1.5
values = [1.0, 2.0, 3.0]
[[sweep]]
name = "rotation_z"
kind = "rotation_z"
position = [0.0, 0.0, 5.0]
values = [0.0, 90.0, 170.0]
[[sweep]]
name = "plate_angle"
kind = "plate_angle"
values = [10.0, 30.0]
[[sweep]]
name = "radius_ratio"
kind = "radius_ratio"
values = [1.0, 3.0]
[[sweep]]
name = "orientation_box"
kind = "orientation_box"
samples = 2
values = [0.0, 5.0]
"#,
    )
    .unwrap();
    let o = |name: &str| base.join("out").join(name).to_string_lossy().into_owned();
    let case2 = Path::new(ROOT).join("problems/calibration_case2");
    let c2 = |f: &str| case2.join(f).to_string_lossy().into_owned();
    run(
        &w,
        &[
            "workspace",
            "standard_workspace.toml",
            "--out",
            &o("standard"),
        ],
    );
    run(&w, &["workspace", "box.toml", "--out", &o("box")]);
    run(&w, &["sweep", "sweeps.toml", "--out", &o("standard")]);
    run(
        &w,
        &["design", "max_volume.toml", "--out", &o("max_volume")],
    );
    run(&w, &["design", "task_box.toml", "--out", &o("task_box")]);
    // the GCI design's own convergence figure (`convergence_gci`): the
    // shipped max_gci with one start
    let gci = std::fs::read_to_string(w.join("max_gci.toml"))
        .unwrap()
        .replace("starts = 4", "starts = 1");
    assert!(gci.contains("starts = 1"));
    std::fs::write(w.join("gci_one_start.toml"), gci).unwrap();
    run(
        &w,
        &["design", "gci_one_start.toml", "--out", &o("max_gci")],
    );
    run(
        &w,
        &[
            "accuracy",
            "tolerances.toml",
            "--draws",
            "4",
            "--out",
            &o("accuracy"),
        ],
    );
    let select = ["--count", "8", "--candidates", "60", "--report"];
    run(
        &w,
        &[&["select-poses", "fau.toml"][..], &select, &[&o("select")]].concat(),
    );
    run(
        &w,
        &[
            "simulate-calibration",
            "table_c1.toml",
            "--out",
            &o("table_c1"),
        ],
    );
    let id = [
        "identify",
        "fau.toml",
        &c2("measurements.csv"),
        "--truth",
        &c2("truth.toml"),
        "--out",
        &o("fau_calibration"),
    ];
    run(&w, &id);
    let poses = c2("poses.csv");
    let obs = [
        "observe", "fau.toml", "--poses", &poses, "--model", "accurate",
    ];
    run(
        &w,
        &[
            &obs[..],
            &["--free", "leg*.*", "--out", &o("fau_calibration")],
        ]
        .concat(),
    );

    let mut files = Vec::new();
    svgs(&base.join("out"), &mut files);
    // one of every committed figure name (the slices are numbered)
    let mut committed = Vec::new();
    svgs(&Path::new(ROOT).join("reports"), &mut committed);
    let stem = |p: &Path| {
        let s = p.file_stem().unwrap().to_string_lossy().into_owned();
        let s = s.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_');
        s.trim_start_matches(|c: char| c.is_ascii_digit() || c == '_')
            .to_string()
    };
    let kinds = |v: &[PathBuf]| {
        v.iter()
            .map(|p| {
                // sweeps are named by the problem file: their kind is the name's tail
                let s = stem(p);
                let kind = [
                    "joint_angle_nominal",
                    "joint_angle",
                    "stroke",
                    "rotation_z",
                    "plate_angle",
                    "radius_ratio",
                    "orientation_box",
                ]
                .into_iter()
                .find(|k| s.ends_with(k));
                kind.map(str::to_string).unwrap_or(s)
            })
            .collect::<std::collections::BTreeSet<_>>()
    };
    let rendered = kinds(&files);
    for k in kinds(&committed) {
        // the accuracy figures are per trajectory axis (…_X, _Y, _Z)
        let k2 = k.trim_end_matches(['X', 'Y', 'Z']).trim_end_matches('_');
        assert!(
            rendered
                .iter()
                .any(|r| r == &k || r.trim_end_matches(['X', 'Y', 'Z']).trim_end_matches('_') == k2),
            "no figure of the committed kind `{k}` was rendered (have {rendered:?})"
        );
    }
    assert!(files.len() >= 40, "{} figures", files.len());
    for f in &files {
        let svg = std::fs::read_to_string(f).unwrap();
        let name = f.display();
        assert!(svg.starts_with("<svg") && svg.len() > 2000, "{name}: empty");
        assert!(
            svg.contains("<circle") || svg.contains("<polyline") || svg.contains("<path"),
            "{name}: no data drawn"
        );
        let axes = axes_of(&svg);
        assert!(!axes.is_empty(), "{name}: no axes described");
        let t = texts(&svg);
        let unescape = |s: &str| {
            s.replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&amp;", "&")
        };
        let drawn: Vec<String> = t.iter().map(|s| unescape(s)).collect();
        for (x, y) in &axes {
            for l in [x, y] {
                let l = unescape(l);
                assert!(has_unit(&l), "{name}: axis `{l}` has no unit");
                assert!(drawn.contains(&l), "{name}: axis `{l}` not drawn");
            }
        }
        for s in &drawn {
            let lower = s.to_lowercase();
            assert!(
                !lower
                    .split(|c: char| !c.is_alphanumeric())
                    .any(|w| w == "nan" || w == "inf" || w == "infinity"),
                "{name}: text `{s}`"
            );
            assert!(
                !(s.starts_with('-') && s.parse::<f64>() == Ok(0.0)),
                "{name}: `{s}`"
            );
            // integer ticks on count axes: no "5.0"
            assert!(
                !s.ends_with(".0") || s.parse::<f64>().is_err(),
                "{name}: tick `{s}`"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}

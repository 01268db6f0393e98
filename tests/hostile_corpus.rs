//! The hostile-input corpus (issue 8): generated cases across every command
//! and file kind — platform files, workspace and sweep problem files,
//! tolerance problem files, pose and leg CSV files, and the command-line
//! arguments of ik, fk, check, platform, workspace, sweep, accuracy, design,
//! observe, identify, select-poses, compensate and simulate-calibration.
//! See `tests/hostile/mod.rs` for what each case asserts.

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

/// `PLATFORM` with the line `key = ...` of `section` replaced by `key = value`.
fn with(key: &str, value: &str) -> String {
    PLATFORM
        .lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// Values that are bad for every numeric field of a platform file.
const BAD_NUMBERS: [&str; 11] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "-1.0",
    "\"3.0\"",
    "true",
    "[1.0]",
    "{ a = 1 }",
    "-1e-300",
];

/// The platform's numeric fields: TOML key, key path, and a bad value
/// special to it (zero is fine for D only).
const FIELDS: [(&str, &str); 9] = [
    ("Rb", "geometry.Rb"),
    ("Rp", "geometry.Rp"),
    ("alpha_b", "geometry.alpha_b"),
    ("alpha_p", "geometry.alpha_p"),
    ("Lmin", "limits.Lmin"),
    ("Lmax", "limits.Lmax"),
    ("theta_b_max", "limits.theta_b_max"),
    ("theta_p_max", "limits.theta_p_max"),
    ("D", "limits.D"),
];

/// A command line using platform file `p`, one per command that reads one.
fn platform_command(k: usize, p: &str) -> Vec<String> {
    let v: Vec<&str> = match k % 4 {
        0 => vec!["ik", p, "--pose", "0,0,5,0,0,0"],
        1 => vec!["fk", p, "--legs", "6,6,6,6,6,6"],
        2 => vec!["check", p, "--pose", "0,0,5,0,0,0"],
        _ => vec!["platform", p],
    };
    v.into_iter().map(String::from).collect()
}

fn platform_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    let mut k = 0;
    // Every bad number in every numeric field.
    for (key, path) in FIELDS {
        let extra: &[&str] = match key {
            "D" => &["1e5"], // larger than the platform
            "alpha_b" | "alpha_p" => &["0.0", "60.0", "1e5"],
            "theta_b_max" | "theta_p_max" => &["0.0", "181.0"],
            "Lmax" => &["0.0", "4.0", "1e7"],
            "Lmin" => &["0.0", "1e-300", "8.0"],
            _ => &["0.0"],
        };
        for v in BAD_NUMBERS.iter().chain(extra) {
            let name = format!("p{k}.toml");
            let p = write(dir, &name, &with(key, v));
            let mut c = case(format!("{path} = {v}"), &[], 2, &[&name, path]);
            c.args = platform_command(k, &p);
            cases.push(c);
            k += 1;
        }
    }
    // Structure: duplicate keys, unknown keys, bad enums, lengths, names.
    let explicit = "name = \"t\"\nunits = \"in\"\n[geometry]\nb1 = [1.0, 0.0, 0.0]\nb2 = [0.0, 1.0, 0.0]\nb3 = [-1.0, 0.0, 0.0]\nb4 = [0.0, -1.0, 0.0]\nb5 = [0.7, 0.7, 0.0]\nb6 = [-0.7, 0.7, 0.0]\np1 = [0.5, 0.0, 0.0]\np2 = [0.0, 0.5, 0.0]\np3 = [-0.5, 0.0, 0.0]\np4 = [0.0, -0.5, 0.0]\np5 = [0.35, 0.35, 0.0]\np6 = [-0.35, 0.35, 0.0]\n[limits]\nLmin = 1.0\nLmax = 2.0\ntheta_b_max = 45.0\ntheta_p_max = 45.0\nD = 0.01\n";
    let structural: Vec<(String, &str)> = vec![
        (PLATFORM.replace("Rp = 1.0\n", "Rp = 1.0\nRb = 4.0\n"), "geometry.Rb"),
        (PLATFORM.replace("D = 0.1\n", "D = 0.1\nfoo = 1\n"), "limits.foo"),
        (PLATFORM.replace("Lmax = 7.5\n", ""), "limits.Lmax"),
        (PLATFORM.replace("theta_b_max = 45.0\n", ""), "limits.theta_b_max"),
        (PLATFORM.replace("units = \"in\"", "units = \"furlong\""), "units"),
        (PLATFORM.replace("name = \"t\"", "name = \"a/b\""), "name"),
        (PLATFORM.replace("name = \"t\"", "name = 3"), "name"),
        (PLATFORM.replace("name = \"t\"", "name = \"\""), "name"),
        (PLATFORM.replace("name = \"t\"", "name = \".hidden\""), "name"),
        (PLATFORM.replace("name = \"t\"", &format!("name = \"{}\"", "n".repeat(500))), "name"),
        (PLATFORM.to_string() + "[joints]\nmounting = \"sideways\"\n", "joints.mounting"),
        (PLATFORM.to_string() + "[joints]\nmounting = \"explicit\"\n", "joints.nb1"),
        (PLATFORM.to_string() + "[joints]\nnb1 = [0.0, 0.0, 1.0]\n", "joints.nb2"),
        (PLATFORM.to_string() + "[extra]\nx = 1\n", "extra"),
        (PLATFORM.replace("Lmin = 4.5\nLmax = 7.5\n", "S = 3.0\nC = 1e308\n"), "limits.C"),
        (PLATFORM.replace("Lmin = 4.5\nLmax = 7.5\n", "S = -3.0\nC = 1.5\n"), "limits.S"),
        (PLATFORM.replace("Lmin = 4.5\nLmax = 7.5\n", "Lmin = 4.5\nLmax = 7.5\nS = 3.0\n"), "limits"),
        (explicit.replace("b1 = [1.0, 0.0, 0.0]", "b1 = [1.0, 0.0]"), "geometry.b1"),
        (explicit.replace("b1 = [1.0, 0.0, 0.0]", "b1 = [1e308, 0.0, 0.0]"), "geometry.b1"),
        (explicit.replace("b1 = [1.0, 0.0, 0.0]", "b1 = [nan, 0.0, 0.0]"), "geometry.b1"),
        (explicit.replace("b6 = [-0.7, 0.7, 0.0]\n", ""), "geometry.b6"),
        (explicit.replace("p2 = [0.0, 0.5, 0.0]", "p2 = [0.5, 0.0, 0.0]"), "geometry.p2"),
        (explicit.replace("Lmax = 2.0", "Lmax = 5000.0"), "limits.Lmax"),
        (explicit.to_string() + "[joints]\nmounting = \"explicit\"\nnb1 = [0.0, 0.0, 2.0]\nnb2 = [0.0, 0.0, 1.0]\nnb3 = [0.0, 0.0, 1.0]\nnb4 = [0.0, 0.0, 1.0]\nnb5 = [0.0, 0.0, 1.0]\nnb6 = [0.0, 0.0, 1.0]\nnp1 = [0.0, 0.0, 1.0]\nnp2 = [0.0, 0.0, 1.0]\nnp3 = [0.0, 0.0, 1.0]\nnp4 = [0.0, 0.0, 1.0]\nnp5 = [0.0, 0.0, 1.0]\nnp6 = [0.0, 0.0, 1.0]\n", "joints.nb1"),
        ("name = \"t\"\nunits = \"in\"\n[geometry\nRb = 3.0\n".to_string(), "geometry"),
        (PLATFORM.replace("Rb = 3.0", "Rb = 3.0 3.0"), "geometry.Rb"),
        (PLATFORM.replace("Rb = 3.0", "Rb = 1e-9\nRp = 1e-9\n").replace("Rp = 1.0\n", ""), "geometry"),
    ];
    for (j, (text, field)) in structural.into_iter().enumerate() {
        for cmd in 0..4 {
            let name = format!("s{j}_{cmd}.toml");
            let p = write(dir, &name, &text);
            let mut c = case(
                format!("structure {j} ({field}), command {cmd}"),
                &[],
                2,
                &[&name, field],
            );
            c.args = platform_command(cmd, &p);
            cases.push(c);
        }
    }
}

/// Arguments of ik, check and fk: poses, legs, tolerances, counts, choices.
fn argument_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    let p = write(dir, "good.toml", PLATFORM);
    let cols = ["x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg"];
    for (c, col) in cols.iter().enumerate() {
        let bad: &[&str] = if c < 3 {
            &["nan", "inf", "1e308", "-1e9", "abc"]
        } else {
            &["nan", "-inf", "1e308", "400", "abc"]
        };
        for (k, v) in bad.iter().enumerate() {
            let mut a = ["0", "0", "5", "0", "0", "0"];
            a[c] = v;
            let pose = a.join(",");
            let cmd = if k % 2 == 0 { "ik" } else { "check" };
            cases.push(case(
                format!("{cmd} --pose {pose}"),
                &[cmd, &p, "--pose", &pose],
                2,
                &["--pose", col],
            ));
        }
        // fk --start
        for v in ["nan", "1e308", "abc"] {
            let mut a = ["0", "0", "5", "0", "0", "0"];
            a[c] = v;
            let start = a.join(",");
            cases.push(case(
                format!("fk --start {start}"),
                &["fk", &p, "--legs", "6,6,6,6,6,6", "--start", &start],
                2,
                &["--start", col],
            ));
        }
    }
    for c in 0..6 {
        for v in ["-1", "0", "nan", "inf", "1e308", "abc", "-1e308"] {
            let mut a = ["6"; 6];
            a[c] = v;
            let legs = a.join(",");
            let col = format!("l{}", c + 1);
            cases.push(case(
                format!("fk --legs {legs}"),
                &["fk", &p, "--legs", &legs],
                2,
                &["--legs", &col],
            ));
        }
    }
    for v in ["1,2,3", "1,2,3,4,5,6,7", "", ",,,,,"] {
        cases.push(case(
            format!("ik --pose '{v}'"),
            &["ik", &p, "--pose", v],
            2,
            &["--pose"],
        ));
        cases.push(case(
            format!("fk --legs '{v}'"),
            &["fk", &p, "--legs", v],
            2,
            &["--legs"],
        ));
    }
    for v in ["-1", "0", "1", "2", "nan", "inf", "abc", "-1e-300"] {
        cases.push(case(
            format!("fk --tolerance {v}"),
            &["fk", &p, "--legs", "6,6,6,6,6,6", "--tolerance", v],
            2,
            &["--tolerance"],
        ));
    }
    for v in ["-1", "0", "100000000", "abc", "1.5"] {
        cases.push(case(
            format!("fk --max-iterations {v}"),
            &["fk", &p, "--legs", "6,6,6,6,6,6", "--max-iterations", v],
            2,
            &["--max-iterations"],
        ));
    }
    // Out-of-range requests answered with a flag and a warning (exit 0),
    // and valid requests whose output must hold no NaN or inf.
    let warned: [(&[&str], &str); 6] = [
        (
            &["ik", &p, "--pose", "0,0,20,0,0,0"],
            "outside the leg limits",
        ),
        (
            &["ik", &p, "--pose", "0,0,2,0,0,0"],
            "outside the leg limits",
        ),
        (
            &["fk", &p, "--legs", "20,20,20,20,20,20"],
            "outside the limits",
        ),
        (&["fk", &p, "--legs", "4,4,4,4,4,4"], "outside the limits"),
        (&["fk", &p, "--legs", "7.6,7.6,7.6,7.6,7.6,7.6"], "leg 6"),
        (
            &["ik", &p, "--pose", "0,0,5,0,0,0", "--model", "accurate"],
            "",
        ),
    ];
    for (args, needle) in warned {
        let needles: &[&str] = if needle.is_empty() { &[] } else { &[needle] };
        cases.push(case(
            format!("warned: {}", args.join(" ")),
            args,
            0,
            needles,
        ));
    }
    for args in [
        &["ik", &p, "--pose", "0,0,5,90,0,0"][..],
        &["check", &p, "--pose", "0,0,5,90,0,0"],
        &["check", &p, "--pose", "3,3,9,30,30,30"],
        &["platform", &p],
        &["fk", &p, "--legs", "6,6,6,6,6,6", "--method", "seed"],
        &[
            "fk",
            &p,
            "--legs",
            "6,6,6,6,6,6",
            "--method",
            "gauss-newton",
        ],
        &[
            "fk",
            &p,
            "--legs",
            "6,6,6,6,6,6",
            "--method",
            "levenberg-marquardt",
        ],
    ] {
        cases.push(case(format!("valid: {}", args.join(" ")), args, 0, &[]));
    }
    // Requests that fail to compute: exit 1, the residual said.
    cases.push(case(
        "fk unreachable",
        &["fk", &p, "--legs", "40,5,5,5,5,5"],
        1,
        &["failed for 1 of 1 row"],
    ));
    // Parameter files of the accurate model (`--params`).
    let params: [(&str, &str); 6] = [
        ("mode = \"deviations\"\n[leg1]\noff = \"x\"\n", "leg1.off"),
        ("mode = \"deviations\"\n[leg1]\nbogus = 1.0\n", "leg1.bogus"),
        ("mode = \"sideways\"\n", "mode"),
        ("mode = \"deviations\"\n[leg9]\noff = 0.1\n", "leg9"),
        (
            "mode = \"deviations\"\n[leg1]\noff = 0.1\noff = 0.2\n",
            "leg1.off",
        ),
        ("mode = \"deviations\"\nunits = \"cubit\"\n", "units"),
    ];
    for (k, (text, field)) in params.iter().enumerate() {
        let name = format!("params{k}.toml");
        let f = write(dir, &name, text);
        for cmd in ["ik", "fk"] {
            let (flag, value) = if cmd == "ik" {
                ("--pose", "0,0,5,0,0,0")
            } else {
                ("--legs", "6,6,6,6,6,6")
            };
            cases.push(case(
                format!("{cmd} --params {field}"),
                &[cmd, &p, flag, value, "--model", "accurate", "--params", &f],
                2,
                &[&name, field],
            ));
        }
    }
    cases.push(case(
        "fk --method bogus",
        &["fk", &p, "--legs", "6,6,6,6,6,6", "--method", "bogus"],
        2,
        &["--method"],
    ));
    cases.push(case(
        "ik --model bogus",
        &["ik", &p, "--pose", "0,0,5,0,0,0", "--model", "bogus"],
        2,
        &["--model"],
    ));
    cases.push(case(
        "ik --params naming a platform file",
        &["ik", &p, "--pose", "0,0,5,0,0,0", "--params", &p],
        2,
        &["good.toml", "geometry"],
    ));
    cases.push(case(
        "ik both --pose and --poses",
        &["ik", &p, "--pose", "0,0,5,0,0,0", "--poses", &p],
        2,
        &["--pose"],
    ));
    cases.push(case("ik neither pose", &["ik", &p], 2, &["--pose"]));
    cases.push(case("fk neither legs", &["fk", &p], 2, &["--legs"]));
    cases.push(case(
        "ik --bogus flag",
        &["ik", &p, "--bogus"],
        2,
        &["--bogus"],
    ));
    cases.push(case(
        "missing platform file",
        &["platform", "/nonexistent/x.toml"],
        2,
        &["/nonexistent/x.toml"],
    ));
    cases.push(case(
        "platform is a folder",
        &["platform", "/tmp"],
        2,
        &["/tmp"],
    ));
    cases.push(case(
        "platform is /dev/zero",
        &["platform", "/dev/zero"],
        2,
        &["/dev/zero"],
    ));
    // CSV files of poses and legs: a bad value in a column of row 2.
    for (c, col) in cols.iter().enumerate() {
        for v in ["nan", "1e308", "abc"] {
            let mut a = ["0", "0", "5", "0", "0", "0"];
            a[c] = v;
            let name = format!("poses_{c}_{v}.csv");
            let f = write(
                dir,
                &name,
                &format!(
                    "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5,0,0,0\n{}\n",
                    a.join(",")
                ),
            );
            cases.push(case(
                format!("ik --poses {name}"),
                &["ik", &p, "--poses", &f],
                2,
                &[&name, col],
            ));
        }
    }
    for c in 0..6 {
        for v in ["-1", "0", "1e308"] {
            let mut a = ["6"; 6];
            a[c] = v;
            let name = format!("legs_{c}_{v}.csv");
            let col = format!("l{}", c + 1);
            let f = write(
                dir,
                &name,
                &format!("l1,l2,l3,l4,l5,l6\n6,6,6,6,6,6\n{}\n", a.join(",")),
            );
            cases.push(case(
                format!("fk --lengths {name}"),
                &["fk", &p, "--lengths", &f],
                2,
                &[&name, &col],
            ));
        }
    }
}

/// Workspace and sweep problem files, and their `--out` arguments.
fn problem_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    write(dir, "standard.toml", PLATFORM);
    let ws =
        |body: &str| format!("name = \"w\"\nplatform = \"standard.toml\"\n\n[workspace]\n{body}\n");
    let workspace: [(&str, &str); 16] = [
        ("tolerance = -1.0", "workspace.tolerance"),
        ("tolerance = 0.0", "workspace.tolerance"),
        ("tolerance = nan", "workspace.tolerance"),
        ("tolerance = \"x\"", "workspace.tolerance"),
        ("azimuth = -3", "workspace.azimuth"),
        ("azimuth = 100000000", "workspace.azimuth"),
        ("mode = \"bogus\"", "workspace.mode"),
        ("samples = 0", "workspace.samples"),
        ("samples = 100000", "workspace.samples"),
        ("foo = 1", "workspace.foo"),
        ("roll = [0.0]", "workspace.roll"),
        ("roll = [1e308, 1e308]", "workspace.roll"),
        ("pitch = [10.0, -10.0]", "workspace.pitch"),
        ("tolerance = 1e-3\ntolerance = 1e-3", "workspace.tolerance"),
        // estimated work beyond the cap of line solves (src/estimate.rs)
        (
            "roll = [0.0, 10.0]\npitch = [0.0, 10.0]\nyaw = [0.0, 10.0]\nsamples = 64\nazimuth = 1024",
            "workspace.samples",
        ),
        (
            "roll = [0.0, 10.0]\npitch = [0.0, 10.0]\nyaw = [0.0, 10.0]\nconvergence = [64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64, 64]",
            "workspace.convergence",
        ),
    ];
    for (k, (body, field)) in workspace.iter().enumerate() {
        let name = format!("w{k}.toml");
        let f = write(dir, &name, &ws(body));
        let out = dir.join(format!("wout{k}")).to_string_lossy().into_owned();
        cases.push(case(
            format!("workspace {body}"),
            &["workspace", &f, "--out", &out],
            2,
            &[&name, field],
        ));
    }
    let top: [(&str, &str); 5] = [
        ("name = \"w\"\nplatform = \"missing.toml\"\n[workspace]\n", "missing.toml"),
        ("name = \"w\"\n[workspace]\n", "platform"),
        ("name = \"w\"\nplatform = \"standard.toml\"\nbogus = 1\n[workspace]\n", "bogus"),
        ("name = \"a/b\"\nplatform = \"standard.toml\"\n[workspace]\n", "name"),
        ("name = \"w\"\nplatform = \"standard.toml\"\n[[sweep]]\nname = \"s\"\nkind = \"bogus\"\nvalues = [1.0]\n", "sweep[0].kind"),
    ];
    for (k, (text, needle)) in top.iter().enumerate() {
        let name = format!("top{k}.toml");
        let f = write(dir, &name, text);
        let out = dir.join(format!("tout{k}")).to_string_lossy().into_owned();
        let cmd = if k == 4 { "sweep" } else { "workspace" };
        cases.push(case(
            format!("{cmd} {needle}"),
            &[cmd, &f, "--out", &out],
            2,
            &[&name, needle],
        ));
    }
    let sweep =
        |body: &str| format!("name = \"w\"\nplatform = \"standard.toml\"\n\n[[sweep]]\n{body}\n");
    let sweeps: [(&str, &str); 8] = [
        ("name = \"a/b\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]", "sweep[0].name"),
        ("name = \"workspace\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]", "sweep[0].name"),
        ("name = \"README\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]", "sweep[0].name"),
        ("name = \"slice_xy_0\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]", "sweep[0].name"),
        ("name = \"s\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]\n[[sweep]]\nname = \"s\"\nkind = \"stroke\"\nC = 1.5\nvalues = [2.0]", "sweep[1].name"),
        ("name = \"s\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]\nfoo = 2", "sweep[0].foo"),
        ("name = \"s\"\nkind = \"stroke\"\nC = \"x\"\nvalues = [1.0]", "sweep[0].C"),
        ("name = \"s\"\nkind = \"orientation_box\"\nvalues = [10.0]\nsamples = 64\nazimuth = 1024", "sweep[0].samples"),
    ];
    for (k, (body, field)) in sweeps.iter().enumerate() {
        let name = format!("sw{k}.toml");
        let f = write(dir, &name, &sweep(body));
        let out = dir.join(format!("swout{k}")).to_string_lossy().into_owned();
        cases.push(case(
            format!("sweep {field}"),
            &["sweep", &f, "--out", &out],
            2,
            &[&name, field],
        ));
    }
    // Output paths refused before any work.
    let good = write(dir, "good_ws.toml", &ws("tolerance = 1e-2\nazimuth = 8"));
    let good_sw = write(
        dir,
        "good_sw.toml",
        &sweep("name = \"s\"\nkind = \"stroke\"\nC = 1.5\nvalues = [1.0]"),
    );
    let file = write(dir, "a_file.txt", "mine");
    let user = dir.join("user_folder");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("README.md"), "mine").unwrap();
    let user = user.to_string_lossy().into_owned();
    let under_file = format!("{file}/sub");
    for (cmd, f) in [("workspace", &good), ("sweep", &good_sw)] {
        cases.push(case(
            format!("{cmd} --out FILE"),
            &[cmd, f, "--out", &file],
            2,
            &["a_file.txt", "--out"],
        ));
        cases.push(case(
            format!("{cmd} --out USER FOLDER"),
            &[cmd, f, "--out", &user],
            2,
            &["user_folder", "--force"],
        ));
        cases.push(case(
            format!("{cmd} --out FILE/sub"),
            &[cmd, f, "--out", &under_file],
            2,
            &["a_file.txt"],
        ));
        cases.push(case(
            format!("{cmd} --out /proc/x"),
            &[cmd, f, "--out", "/proc/stewart/x"],
            2,
            &["/proc/stewart/x"],
        ));
        cases.push(case(
            format!("{cmd} --out ''"),
            &[cmd, f, "--out", ""],
            2,
            &["--out"],
        ));
    }
    cases.push(case(
        "sweep --only missing",
        &[
            "sweep",
            &good_sw,
            "--only",
            "zzz",
            "--out",
            &dir.join("o1").to_string_lossy(),
        ],
        2,
        &["zzz"],
    ));
}

/// Tolerance problem files and the arguments of `accuracy`.
fn accuracy_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    write(dir, "fau.toml", PLATFORM);
    let base = "platform = \"fau.toml\"\nseed = 1\ndraws = 4\nunits = \"in\"\n\n[tolerances]\njoint_length = 0.004\njoint_angle = 0.1\nplate = 0.012\nbase_a = 0.24\nbase_alpha = 1.0\nbase_d = 0.12\nbase_theta = 0.0\noffset = 0.024\n\n[[trajectory]]\nname = \"X\"\nfrom = [-0.5, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [0.5, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 3\n";
    let edits: Vec<(String, &str)> = vec![
        (base.replace("seed = 1", "seed = \"x\""), "seed"),
        (base.replace("draws = 4", "draws = \"x\""), "draws"),
        (
            base.replace("units = \"in\"", "units = \"parsec\""),
            "units",
        ),
        (
            base.replace("plate = 0.012", "plate = \"x\""),
            "tolerances.plate",
        ),
        (
            base.replace("offset = 0.024", "offset = 0.024\noffset = 0.1"),
            "tolerances.offset",
        ),
        (
            base.replace("points = 3", "points = \"3\""),
            "trajectory[0].points",
        ),
        (
            base.replace(
                "from = [-0.5, 0.0, 5.5, 0.0, 0.0, 0.0]",
                "from = [-0.5, 0.0, 5.5]",
            ),
            "trajectory[0].from",
        ),
        (base.to_string() + "bogus = 1\n", "trajectory[0].bogus"),
        (
            base.replace("[tolerances]", "extra = 1\n[tolerances]"),
            "extra",
        ),
        (
            base.replace("platform = \"fau.toml\"", "platform = \"nope.toml\""),
            "nope.toml",
        ),
    ];
    for (k, (text, field)) in edits.iter().enumerate() {
        let name = format!("tol{k}.toml");
        let f = write(dir, &name, text);
        let out = dir.join(format!("aout{k}")).to_string_lossy().into_owned();
        // A missing platform file is named itself (the problem file is not, yet).
        let needles: Vec<&str> = if field.ends_with(".toml") {
            vec![field]
        } else {
            vec![&name, field]
        };
        cases.push(case(
            format!("accuracy {field}"),
            &["accuracy", &f, "--out", &out],
            2,
            &needles,
        ));
    }
    let f = write(dir, "tol_good.toml", base);
    for (arg, v) in [
        ("--draws", "-1"),
        ("--draws", "abc"),
        ("--seed", "-1"),
        ("--seed", "1.5"),
        ("--draws", "0"),
    ] {
        let out = dir.join("aout_arg").to_string_lossy().into_owned();
        cases.push(case(
            format!("accuracy {arg} {v}"),
            &["accuracy", &f, arg, v, "--out", &out],
            2,
            &[arg],
        ));
    }
}

/// The calibration and design commands (issues 9–11): counts, margins,
/// selections, measurement and target files, problem files, output paths.
fn calibration_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    let p = write(dir, "good.toml", PLATFORM);
    let out = dir.join("cal_out").to_string_lossy().into_owned();
    let bad_csv = write(dir, "short.csv", "x,y,z\n1,2\n");
    let nan_meas = write(
        dir,
        "nan_meas.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n0,0,nan,0,0,0,1,1,1,1,1,1\n",
    );
    let poses = write(
        dir,
        "poses.csv",
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5.5,0,0,0\n",
    );
    let sel = |extra: &[&str]| {
        let mut a = vec!["select-poses", p.as_str(), "--no-report"];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    for (name, args, needles) in [
        (
            "select-poses --count 0",
            sel(&["--count", "0"]),
            vec!["--count"],
        ),
        (
            "select-poses --count -3",
            sel(&["--count", "-3"]),
            vec!["--count"],
        ),
        (
            "select-poses K > N",
            sel(&["--count", "30", "--candidates", "10"]),
            vec!["--candidates"],
        ),
        (
            "select-poses --margin 2",
            sel(&["--count", "10", "--margin", "2"]),
            vec!["--margin"],
        ),
        (
            "select-poses --margin inf",
            sel(&["--count", "10", "--margin", "inf"]),
            vec!["--margin"],
        ),
        (
            "select-poses --max-angle -5",
            sel(&["--count", "10", "--max-angle", "-5"]),
            vec!["--max-angle"],
        ),
        (
            "select-poses --free unknown",
            sel(&["--count", "10", "--free", "q*"]),
            vec!["--free"],
        ),
        (
            "select-poses --candidates 1e9",
            sel(&["--count", "10", "--candidates", "1000000000"]),
            vec!["--candidates"],
        ),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        cases.push(case(name, &a, 2, &needles));
    }
    let more: Vec<(&str, Vec<&str>, Vec<&str>)> = vec![
        (
            "observe short csv",
            vec!["observe", &p, "--poses", &bad_csv, "--out", &out],
            vec!["short.csv"],
        ),
        (
            "observe /dev/zero",
            vec!["observe", &p, "--poses", "/dev/zero", "--out", &out],
            vec!["/dev/zero"],
        ),
        (
            "observe --free unknown",
            vec![
                "observe", &p, "--poses", &poses, "--free", "nope", "--out", &out,
            ],
            vec!["--free"],
        ),
        (
            "identify short csv",
            vec!["identify", &p, &bad_csv, "--out", &out],
            vec!["short.csv"],
        ),
        (
            "identify nan row",
            vec!["identify", &p, &nan_meas, "--out", &out],
            vec!["nan_meas.csv:2"],
        ),
        (
            "identify /dev/zero",
            vec!["identify", &p, "/dev/zero", "--out", &out],
            vec!["/dev/zero"],
        ),
        (
            "compensate short csv",
            vec!["compensate", &p, "--poses", &bad_csv],
            vec!["short.csv"],
        ),
        (
            "compensate missing params",
            vec![
                "compensate",
                &p,
                "--poses",
                &poses,
                "--params",
                "/nonexistent/x.toml",
            ],
            vec!["--params"],
        ),
        (
            "design missing file",
            vec!["design", "/nonexistent/p.toml", "--out", &out],
            vec!["/nonexistent/p.toml"],
        ),
        (
            "design on a platform file",
            vec!["design", &p, "--out", &out],
            vec!["good.toml"],
        ),
        (
            "simulate-calibration on a platform file",
            vec!["simulate-calibration", &p, "--out", &out],
            vec!["good.toml"],
        ),
        (
            "simulate-calibration missing",
            vec!["simulate-calibration", "/nonexistent/c.toml", "--out", &out],
            vec!["/nonexistent/c.toml"],
        ),
    ];
    for (name, a, needles) in more {
        cases.push(case(name, &a, 2, &needles));
    } // absurd magnitudes in parameter files and slice heights (class 1)
    let slices = write(
        dir,
        "slices.toml",
        "name = \"s\"\nplatform = \"good.toml\"\n[workspace]\nslices = [5.0, 1e308]\n",
    );
    cases.push(case(
        "workspace slice at 1e308",
        &["workspace", &slices, "--out", &out],
        2,
        &["workspace.slices"],
    ));
    for (k, (body, field)) in [
        ("mode = \"deviations\"\noff1 = -1e300\n", "off1"),
        ("mode = \"deviations\"\nb2x = 1e9\n", "b2x"),
        ("mode = \"deviations\"\n[leg1]\noff = -1e300\n", "leg1.off"),
        (
            "mode = \"deviations\"\n[leg3]\nalpha0 = 1e5\n",
            "leg3.alpha0",
        ),
    ]
    .iter()
    .enumerate()
    {
        let f = write(dir, &format!("absurd{k}.toml"), body);
        let model = if field.starts_with("leg") {
            "accurate"
        } else {
            "conventional"
        };
        cases.push(case(
            format!("ik --params absurd {field}"),
            &[
                "ik",
                &p,
                "--pose",
                "0,0,5.5,0,0,0",
                "--model",
                model,
                "--params",
                &f,
            ],
            2,
            &[field],
        ));
    }
}

/// Prescribed-workspace synthesis files (`design` with a `[task]` table):
/// each bad field exits 2 naming it; a task no design reaches exits 1.
fn task_box_cases(dir: &std::path::Path, cases: &mut Vec<Case>) {
    write(dir, "standard.toml", PLATFORM);
    write(dir, "wide_angle.toml", &with("theta_b_max", "100.0"));
    let good = "name = \"tb\"\nplatform = \"standard.toml\"\nminimise = \"S\"\n\
                [task]\nx = [-0.5, 0.5]\ny = [-0.5, 0.5]\nz = [5.0, 5.5]\npoints = [2, 2, 2]\n\
                roll = [-5.0, 5.0]\nsamples = 2\n\
                [variables]\nRb = { min = 2.0, max = 3.5 }\nS = { min = 0.5, max = 3.0 }\n\
                [constraints]\njoint_gap = 0.25\n[verify]\npoints = [3, 3, 3]\nsamples = 2\n";
    let edits: Vec<(&str, String, &str, i32)> = vec![
        (
            "minimise Rp",
            good.replace("minimise = \"S\"", "minimise = \"Rp\""),
            "minimise",
            2,
        ),
        (
            "minimise unknown",
            good.replace("minimise = \"S\"", "minimise = \"volume\""),
            "minimise",
            2,
        ),
        (
            "minimised variable not free",
            good.replace("S = { min = 0.5, max = 3.0 }\n", ""),
            "minimise",
            2,
        ),
        (
            "minimise Rb with S free",
            good.replace("minimise = \"S\"", "minimise = \"Rb\""),
            "variables.S",
            2,
        ),
        (
            "min > max",
            good.replace(
                "S = { min = 0.5, max = 3.0 }",
                "S = { min = 3.0, max = 0.5 }",
            ),
            "variables.S.min",
            2,
        ),
        (
            "unknown variable",
            good.replace(
                "[variables]\n",
                "[variables]\nQ = { min = 1.0, max = 2.0 }\n",
            ),
            "variables.Q",
            2,
        ),
        (
            "fixed variable alpha_b",
            good.replace(
                "[variables]\n",
                "[variables]\nalpha_b = { min = 5.0, max = 50.0 }\n",
            ),
            "variables.alpha_b",
            2,
        ),
        (
            "variable nan",
            good.replace(
                "S = { min = 0.5, max = 3.0 }",
                "S = { min = nan, max = 3.0 }",
            ),
            "variables.S.min",
            2,
        ),
        (
            "start outside bounds",
            good.replace(
                "S = { min = 0.5, max = 3.0 }",
                "S = { min = 0.5, max = 3.0, start = 9.0 }",
            ),
            "variables.S.start",
            2,
        ),
        (
            "points 0",
            good.replace("points = [2, 2, 2]", "points = [0, 2, 2]"),
            "task.points",
            2,
        ),
        (
            "points huge",
            good.replace("points = [2, 2, 2]", "points = [1000000, 2, 2]"),
            "task.points",
            2,
        ),
        (
            "too many task poses",
            good.replace("points = [2, 2, 2]\n", "points = [21, 21, 21]\n"),
            "task.points",
            2,
        ),
        (
            "points short",
            good.replace("points = [2, 2, 2]", "points = [2, 2]"),
            "task.points",
            2,
        ),
        (
            "task x nan",
            good.replace("x = [-0.5, 0.5]", "x = [nan, 0.5]"),
            "task.x",
            2,
        ),
        (
            "task z 1e308",
            good.replace("z = [5.0, 5.5]", "z = [1e308, 1e308]"),
            "task.z",
            2,
        ),
        (
            "task z 1e308 echoed short",
            good.replace("z = [5.0, 5.5]", "z = [1e308, 1e308]"),
            "got [1e308, 1e308]",
            2,
        ),
        (
            "task z reversed",
            good.replace("z = [5.0, 5.5]", "z = [5.5, 5.0]"),
            "task.z",
            2,
        ),
        (
            "task roll 1e9",
            good.replace("roll = [-5.0, 5.0]", "roll = [-1e9, 5.0]"),
            "task.roll",
            2,
        ),
        (
            "task samples 0",
            good.replace("samples = 2\n[variables]", "samples = 0\n[variables]"),
            "task.samples",
            2,
        ),
        (
            "task unknown key",
            good.replace("[task]\n", "[task]\nfoo = 1\n"),
            "task.foo",
            2,
        ),
        (
            "task missing z",
            good.replace("z = [5.0, 5.5]\n", ""),
            "task",
            2,
        ),
        (
            "verify points huge",
            good.replace("points = [3, 3, 3]", "points = [42, 3, 3]"),
            "verify.points",
            2,
        ),
        (
            "verify samples 99",
            good.replace(
                "[verify]\npoints = [3, 3, 3]\nsamples = 2",
                "[verify]\npoints = [3, 3, 3]\nsamples = 99",
            ),
            "verify.samples",
            2,
        ),
        (
            "solver tolerance nan",
            format!("{good}[solver]\ntolerance = nan\n"),
            "solver.tolerance",
            2,
        ),
        (
            "solver iterations 0",
            format!("{good}[solver]\nmax_iterations = 0\n"),
            "solver.max_iterations",
            2,
        ),
        (
            "joint gap violated at start",
            good.replace("joint_gap = 0.25", "joint_gap = 2.0"),
            "constraints.joint_gap",
            2,
        ),
        (
            "joint angle limit over 90",
            good.replace(
                "platform = \"standard.toml\"",
                "platform = \"wide_angle.toml\"",
            ),
            "platform",
            2,
        ),
        (
            "start misses the task",
            good.replace(
                "S = { min = 0.5, max = 3.0 }",
                "S = { min = 0.5, max = 3.0, start = 1.0 }",
            ),
            "task",
            2,
        ),
        (
            "bound decides the optimum",
            good.replace(
                "S = { min = 0.5, max = 3.0 }",
                "S = { min = 2.9, max = 3.0 }",
            ),
            "variables.S.min",
            2,
        ),
        (
            "task box outside reach",
            good.replace("x = [-0.5, 0.5]", "x = [-6.0, 6.0]"),
            "no design",
            1,
        ),
    ];
    for (k, (name, body, needle, code)) in edits.iter().enumerate() {
        let file = format!("task{k}.toml");
        let f = write(dir, &file, body);
        let out = dir
            .join(format!("task_out{k}"))
            .to_string_lossy()
            .into_owned();
        let needles: Vec<&str> = if *code == 2 {
            vec![&file, needle]
        } else {
            vec![needle]
        };
        cases.push(case(
            format!("design task: {name}"),
            &["design", &f, "--out", &out],
            *code,
            &needles,
        ));
    }
}

#[test]
fn hostile_corpus() {
    let dir = scratch("hostile");
    let mut cases = Vec::new();
    platform_cases(&dir, &mut cases);
    argument_cases(&dir, &mut cases);
    problem_cases(&dir, &mut cases);
    accuracy_cases(&dir, &mut cases);
    calibration_cases(&dir, &mut cases);
    task_box_cases(&dir, &mut cases);
    assert!(cases.len() >= 300, "the corpus has {} cases", cases.len());
    eprintln!("hostile corpus: {} cases", cases.len());
    run_all(&cases, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

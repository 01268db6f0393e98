//! The command line end to end: `--json` prints one object, `ik` → `fk`
//! round trips, CSV batches, and the singularity the condition number shows.

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

fn standard() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("problems/standard.toml")
        .display()
        .to_string()
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = Command::new(BIN).args(args).arg("--json").output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// The readings of an `ik --json` result as a leg CSV file (columns l1..l6).
fn readings_csv(ik: &serde_json::Value) -> String {
    let mut text = String::from("l1,l2,l3,l4,l5,l6\n");
    for r in ik["results"].as_array().unwrap() {
        let v: Vec<String> = r["readings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().to_string())
            .collect();
        text.push_str(&v.join(","));
        text.push('\n');
    }
    text
}

#[test]
fn ik_then_fk_returns_the_pose() {
    let ik = json(&["ik", &standard(), "--pose", "0.4,-0.3,5.6,12,-4,3"]);
    assert_eq!(ik["command"], "ik");
    let r: Vec<String> = ik["results"][0]["readings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().to_string())
        .collect();
    let fk = json(&["fk", &standard(), "--legs", &r.join(",")]);
    let p = &fk["results"][0]["pose"];
    assert_eq!(fk["results"][0]["status"], "converged");
    for (k, want) in [
        ("x", 0.4),
        ("y", -0.3),
        ("z", 5.6),
        ("roll_deg", 12.0),
        ("pitch_deg", -4.0),
        ("yaw_deg", 3.0),
    ] {
        assert!(
            (p[k].as_f64().unwrap() - want).abs() < 1e-9,
            "{k}: {}",
            p[k]
        );
    }
    let q = p["quaternion_wxyz"].as_array().unwrap();
    let n: f64 = q.iter().map(|v| v.as_f64().unwrap().powi(2)).sum();
    assert!((n - 1.0).abs() < 1e-12);
}

#[test]
fn csv_batches_round_trip_with_warm_starts() {
    let dir = std::env::temp_dir().join(format!("stewart-opt-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let poses = dir.join("poses.csv");
    let mut text = String::from("x,y,z,roll_deg,pitch_deg,yaw_deg\n");
    for k in 0..20 {
        let t = k as f64 * 0.1;
        text.push_str(&format!(
            "{},{},{},{},{},{}\n",
            t.cos() - 1.0,
            t.sin(),
            5.5 + 0.1 * t,
            5.0 * t,
            2.0,
            -1.0
        ));
    }
    std::fs::write(&poses, &text).unwrap();
    let ik = json(&["ik", &standard(), "--poses", poses.to_str().unwrap()]);
    let rows = ik["results"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    let legs = dir.join("legs.csv");
    std::fs::write(&legs, readings_csv(&ik)).unwrap();
    let fk = json(&["fk", &standard(), "--lengths", legs.to_str().unwrap()]);
    assert_eq!(fk["failures"], 0);
    for (k, r) in fk["results"].as_array().unwrap().iter().enumerate() {
        let want = &rows[k]["pose"];
        for c in ["x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg"] {
            assert!((r["pose"][c].as_f64().unwrap() - want[c].as_f64().unwrap()).abs() < 1e-9);
        }
        assert_eq!(r["source"], format!("{}:{}", legs.display(), k + 2));
    }
    // every solver gives the same answer
    for m in ["gauss-newton", "levenberg-marquardt", "seed"] {
        let other = json(&[
            "fk",
            &standard(),
            "--lengths",
            legs.to_str().unwrap(),
            "--method",
            m,
            "--cold",
        ]);
        assert_eq!(other["method"], m.replace("seed", "seed-finite-difference"));
        let a = other["results"][7]["pose"]["z"].as_f64().unwrap();
        let b = fk["results"][7]["pose"]["z"].as_f64().unwrap();
        assert!((a - b).abs() < 1e-9, "{m}");
    }
}

#[test]
fn check_reports_every_margin_and_the_binding_one() {
    let v = json(&["check", &standard(), "--pose", "0,0,7.1,0,0,0"]);
    let r = &v["results"][0];
    assert_eq!(r["margins"].as_array().unwrap().len(), 30);
    assert_eq!(r["feasible"], true);
    assert_eq!(r["binding"]["kind"], "leg_max");
    let v = json(&["check", &standard(), "--pose", "0,0,7.6,0,0,0"]);
    assert_eq!(v["results"][0]["feasible"], false);
    assert!(v["results"][0]["binding"]["margin"].as_f64().unwrap() < 0.0);
    // angles are reported in degrees
    let m = v["results"][0]["margins"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "base_joint[1]")
        .unwrap()
        .clone();
    assert_eq!(m["unit"], "deg");
    assert!((m["limit"].as_f64().unwrap() - 45.0).abs() < 1e-12);
}

#[test]
fn condition_number_shows_the_rotation_singularity() {
    // Fichter (1986): the symmetric platform is singular when turned 90° about Z.
    let c = |roll: &str| {
        let v = json(&["ik", &standard(), "--pose", &format!("0,0,5,{roll},0,0")]);
        v["results"][0]["condition_number"].as_f64()
    };
    assert!(c("90").is_none_or(|x| x > 1e12), "singular at 90°");
    let c0 = c("0").unwrap();
    let c89 = c("89").unwrap();
    assert!(c0 < 20.0 && c89 > 10.0 * c0, "{c0} {c89}");
}

#[test]
fn condition_number_does_not_depend_on_the_unit() {
    let text = std::fs::read_to_string(standard()).unwrap();
    let mm = text
        .replace("units = \"in\"", "units = \"mm\"")
        .replace("Rb = 3.0", "Rb = 76.2")
        .replace("Rp = 1.0", "Rp = 25.4")
        .replace("Lmin = 4.5", "Lmin = 114.3")
        .replace("Lmax = 7.5", "Lmax = 190.5")
        .replace("D = 0.1", "D = 2.54");
    let dir = std::env::temp_dir().join(format!("stewart-opt-cli-mm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("mm.toml");
    std::fs::write(&f, mm).unwrap();
    let a = json(&["ik", &standard(), "--pose", "0.2,0.1,5.5,10,3,-2"]);
    let b = json(&[
        "ik",
        f.to_str().unwrap(),
        "--pose",
        "5.08,2.54,139.7,10,3,-2",
    ]);
    let ca = a["results"][0]["condition_number"].as_f64().unwrap();
    let cb = b["results"][0]["condition_number"].as_f64().unwrap();
    assert!((ca - cb).abs() < 1e-9 * ca);
    let la = a["results"][0]["readings"][0].as_f64().unwrap();
    let lb = b["results"][0]["readings"][0].as_f64().unwrap();
    assert!((la * 25.4 - lb).abs() < 1e-9);
    assert_eq!(b["units"], "mm");
}

#[test]
fn a_jump_between_rows_still_finds_the_commanded_pose() {
    // Row 2 jumps far from row 1 (1.5 across, 1 up, 30° about Z): the warm
    // start from row 1 is far off, and row 2 must still reach its pose
    // (the command retries from the seed's start when a warm start fails).
    let dir = std::env::temp_dir().join(format!("stewart-opt-cli-jump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let poses = dir.join("jump.csv");
    std::fs::write(
        &poses,
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n1.5,0,5,0,0,0\n0,0,6,30,0,0\n",
    )
    .unwrap();
    let ik = json(&["ik", &standard(), "--poses", poses.to_str().unwrap()]);
    let legs = dir.join("jump_legs.csv");
    std::fs::write(&legs, readings_csv(&ik)).unwrap();
    let fk = json(&["fk", &standard(), "--lengths", legs.to_str().unwrap()]);
    assert_eq!(fk["failures"], 0);
    let p = &fk["results"][1]["pose"];
    assert!((p["roll_deg"].as_f64().unwrap() - 30.0).abs() < 1e-9);
    assert!((p["z"].as_f64().unwrap() - 6.0).abs() < 1e-9);
}

#[test]
fn platform_command_shows_geometry_and_stations() {
    let v = json(&["platform", &standard()]);
    assert_eq!(v["mounting"], "normal");
    assert_eq!(v["base_joints"].as_array().unwrap().len(), 6);
    // With all legs equal and no rotation the plate sits at z = sqrt(L² − run²),
    // run² = Rb² + Rp² − 2·Rb·Rp·cos(αb − αp).
    let run2 = 10.0 - 6.0 * 15f64.to_radians().cos();
    for (k, l) in [(0, 4.5f64), (1, 6.0), (2, 7.5)] {
        let s = &v["stations"][k];
        assert_eq!(s["leg_length"], l);
        assert!((s["pose"]["z"].as_f64().unwrap() - (l * l - run2).sqrt()).abs() < 1e-10);
        assert!(s["pose"]["roll_deg"].as_f64().unwrap().abs() < 1e-9);
    }
    assert!((v["limits"]["theta_b_max_deg"].as_f64().unwrap() - 45.0).abs() < 1e-12);
}

#[test]
fn accurate_model_on_the_command_line() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("problems");
    let fau = root.join("fau.toml").display().to_string();
    let params = root.join("fau_deviations.toml").display().to_string();
    let pose = "0.3,-0.2,5.5,5,2,-3";
    let acc = json(&[
        "ik", &fau, "--pose", pose, "--model", "accurate", "--params", &params,
    ]);
    let conv = json(&["ik", &fau, "--pose", pose]);
    assert_eq!(acc["model"], "accurate");
    assert!(conv["results"][0].get("joints").is_none());
    let joints = acc["results"][0]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 6);
    for leg in 0..6 {
        let r = acc["results"][0]["readings"][leg].as_f64().unwrap();
        let c = conv["results"][0]["readings"][leg].as_f64().unwrap();
        let d3 = joints[leg]["d3"].as_f64().unwrap();
        // the deviations move each leg by well under an inch, but they move it
        assert!(
            (r - c).abs() < 0.1 && (r - c).abs() > 1e-6,
            "leg {leg}: {r} vs {c}"
        );
        // reading = d3 − off with |off| < 0.024 in = 0.002 ft
        assert!((r - d3).abs() < 0.002, "leg {leg}");
    }
    // fk with the same parameters returns the pose
    let legs: Vec<String> = acc["results"][0]["readings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().to_string())
        .collect();
    let fk = json(&[
        "fk",
        &fau,
        "--legs",
        &legs.join(","),
        "--model",
        "accurate",
        "--params",
        &params,
    ]);
    let p = &fk["results"][0]["pose"];
    for (k, want) in [
        ("x", 0.3),
        ("y", -0.2),
        ("z", 5.5),
        ("roll_deg", 5.0),
        ("pitch_deg", 2.0),
        ("yaw_deg", -3.0),
    ] {
        assert!((p[k].as_f64().unwrap() - want).abs() < 1e-9, "{k}");
    }
}

//! Simulate the seed's calibration Case 1/2 (section 5.3) on the FAU
//! platform and write the files `identify` reads:
//!
//! ```text
//! cargo run --release --example calibration_case -- OUT_DIR [POSES] [NOISE: 0|1] [SEED]
//! ```
//!
//! writes `OUT_DIR/truth.toml` (the "actual" conventional parameters, the
//! seed's error magnitudes drawn from SEED), `OUT_DIR/measurements.csv`
//! (the measured poses and exact readings; NOISE=1 adds Case 2's
//! theodolite noise, ±0.0024 in and ±0.0285°) and `OUT_DIR/poses.csv`.
//! POSES is a number of poses spread over the workspace (default 8) or a
//! poses CSV (`x,y,z,roll_deg,pitch_deg,yaw_deg`, e.g. the output of
//! `select-poses --out`) to measure at.
//!
//! The run is deterministic; run again with the same arguments it finds the
//! same files and succeeds without writing. A file that exists with other
//! contents is never overwritten (error).

use std::path::{Path, PathBuf};
use stewart_opt::calibration::scales;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::model::accurate::ParamsMode;
use stewart_opt::poses::csv::{read_poses, CsvLimits};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, KinematicModel, Platform};

#[path = "common/mod.rs"]
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(
        args.get(1)
            .ok_or("usage: calibration_case OUT_DIR [POSES] [NOISE] [SEED]")?,
    );
    let poses_arg = args.get(2).map_or("8", String::as_str);
    let noisy = args.get(3).is_some_and(|s| s == "1");
    let seed: u64 = args.get(4).map_or(Ok(1), |s| s.parse())?;
    let platform = Platform::from_file(Path::new("problems/fau.toml"))?;
    let nominal = ConventionalModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let truth = nominal.with_parameters(&perturbed_parameters(&nominal.parameters(), &s, seed))?;
    let poses = match poses_arg.parse::<usize>() {
        Ok(n) if (1..=10_000).contains(&n) => spread_poses(n, 5.8, 1.2, 0.7, 12.0, seed + 1000),
        Ok(_) => return Err("POSES must be in 1..=10000 or a poses CSV".into()),
        Err(_) => read_poses(Path::new(poses_arg), &CsvLimits::default())?
            .into_iter()
            .map(|(_, p)| p)
            .collect(),
    };
    let noise = if noisy {
        Noise {
            position: 0.0024 / 12.0,
            angle: 0.0285f64.to_radians(),
            reading: 0.0,
        }
    } else {
        Noise::default()
    };
    let data = measure(&truth, &poses, None, &noise, seed + 2000)?;
    let mut p = String::from("x,y,z,roll_deg,pitch_deg,yaw_deg\n");
    for pose in &poses {
        let a = pose.to_array_deg();
        p.push_str(&a.map(|v| format!("{v:?}")).join(","));
        p.push('\n');
    }
    let files = [
        (
            "truth.toml",
            truth.to_params_toml(ParamsMode::Full, Unit::Ft, Unit::Ft),
        ),
        ("measurements.csv", data.to_csv()),
        ("poses.csv", p),
    ];
    // Every file checked before any is written; never overwritten.
    if !common::write_files(&out, &files)? {
        return Ok(());
    }
    eprintln!(
        "wrote {}/truth.toml, measurements.csv, poses.csv",
        out.display()
    );
    Ok(())
}

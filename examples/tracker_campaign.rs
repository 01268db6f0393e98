//! The shipped tracker campaign of the README's calibration walkthrough
//! (`problems/calibration_tracker/`), made once by this seeded program:
//!
//! ```text
//! cargo run --release --example tracker_campaign -- OUT_DIR
//! ```
//!
//! reads `OUT_DIR/poses.csv` (where to measure: the output of
//! `stewart-opt select-poses problems/fau.toml --count 30 --candidates 300
//! --out OUT_DIR/poses.csv`) and writes, for the FAU platform
//! (`problems/fau.toml`, feet):
//! - `truth.toml`: the "actual" platform, the seed's error magnitudes
//!   (section 5.3) drawn from seed [`SEED`];
//! - `measurements.csv`: a laser-tracker campaign at those poses, in the
//!   tracker's own frame (standing about 2.5 m from the base, turned 95°
//!   about z and tilted 15° and 12°: [`tracker`]), of a target nest on the
//!   plate ([`target`]), with the seed's Case 2 noise (uniform ±0.0024 in,
//!   ±0.0285°), exact readings, and one bad row: row [`BAD_ROW`]'s x is off
//!   by [`BAD_OFFSET_IN`] in (a tracker that lost the beam);
//! - `validation.csv`: 10 held-out poses spread over the workspace,
//!   measured the same way (no bad row);
//! - `campaign.toml`: the campaign's noise model for `identify --campaign`.
//!
//! The run is deterministic; run again it finds the same files and writes
//! nothing. A file that exists with other contents is never overwritten
//! (error). `tests/walkthrough.rs` checks that the shipped files are what
//! this program makes.

use nalgebra::{Rotation3, Vector3};
use std::path::{Path, PathBuf};
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{scales, Frames, Measurements, Observation};
use stewart_opt::model::accurate::ParamsMode;
use stewart_opt::poses::csv::{read_poses, CsvLimits};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

#[path = "common/mod.rs"]
mod common;

/// The seed of the actual platform; the noise draws use `SEED + 1` (the
/// campaign) and `SEED + 2` (the validation poses' noise), the validation
/// poses `SEED + 3`.
pub const SEED: u64 = 16;
/// The data row (counted from 1) whose position is off.
pub const BAD_ROW: usize = 9;
/// How far row [`BAD_ROW`]'s x is off (inches).
pub const BAD_OFFSET_IN: f64 = 0.5;

/// The tracker frame: the pose of {B} in the tracker's frame (feet).
pub fn tracker() -> Pose {
    Pose::new(
        Vector3::new(-8.2, 2.6, 1.4),
        Rotation3::from_axis_angle(&Vector3::z_axis(), 95f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -15f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 12f64.to_radians()),
    )
}

/// The target nest's frame in {P} (feet).
pub fn target() -> Pose {
    Pose::new(
        Vector3::new(0.15, -0.2, 0.08),
        Rotation3::from_euler_angles(0.1, -0.05, 0.3),
    )
}

/// The seed's Case 2 noise (half-widths, feet and radians).
fn case2() -> Noise {
    Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    }
}

fn in_tracker(mut data: Measurements) -> Measurements {
    let f = Frames {
        tracker: tracker(),
        target: target(),
    };
    for m in &mut data.rows {
        if let Observation::Pose(x) = m.observation {
            m.observation = Observation::Pose(f.measure(&x));
        }
    }
    data
}

/// The files of the campaign measured at `poses` (name, contents).
pub fn files(poses: &[Pose]) -> Result<Vec<(&'static str, String)>, Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let platform = Platform::from_file(&root.join("problems/fau.toml"))?;
    let nominal = ConventionalModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let truth = nominal.with_parameters(&perturbed_parameters(&nominal.parameters(), &s, SEED))?;
    let mut data = in_tracker(measure(&truth, poses, None, &case2(), SEED + 1)?);
    let bad = data
        .rows
        .get_mut(BAD_ROW - 1)
        .ok_or("fewer poses than the bad row's number")?;
    if let Observation::Pose(p) = &mut bad.observation {
        p.position.x += BAD_OFFSET_IN / 12.0;
    }
    let held = spread_poses(10, 5.8, 1.0, 0.6, 10.0, SEED + 3);
    let validation = in_tracker(measure(&truth, &held, None, &case2(), SEED + 2)?);
    let campaign = "# The tracker campaign of problems/calibration_tracker/measurements.csv, for\n\
# `identify --campaign`: the noise as 1σ per channel (the seed's Case 2 tracker, uniform\n\
# ±0.0024 in and ±0.0285°, σ = half-width/√3); readings exact (estimated if left out).\n\
units = \"ft\"            # the measurement file's lengths\n\
\n\
[noise]\n\
position = 0.00011547   # ft per coordinate (0.0024 in / √3 / 12)\n\
rotation_deg = 0.016454 # degrees per axis (0.0285° / √3)\n";
    Ok(vec![
        (
            "truth.toml",
            truth.to_params_toml(ParamsMode::Full, Unit::Ft, Unit::Ft),
        ),
        ("measurements.csv", data.to_csv()),
        ("validation.csv", validation.to_csv()),
        ("campaign.toml", campaign.to_string()),
    ])
}

#[allow(dead_code)]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: tracker_campaign OUT_DIR (reads OUT_DIR/poses.csv)")?,
    );
    let poses: Vec<Pose> = read_poses(&out.join("poses.csv"), &CsvLimits::default())?
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    let files = files(&poses)?;
    // Every file checked before any is written; never overwritten.
    if !common::write_files(&out, &files)? {
        return Ok(());
    }
    eprintln!(
        "wrote {}/truth.toml, measurements.csv, validation.csv, campaign.toml",
        out.display()
    );
    Ok(())
}

//! Inverse and forward kinematics and constraint margins of a shipped platform.
//!
//! Run: `cargo run --release --example kinematics [problems/standard.toml]`

use std::path::PathBuf;
use stewart_opt::constraints::check;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "problems/standard.toml".into());
    let platform = Platform::from_file(&path)?;
    let model = ConventionalModel::new(&platform);

    // A pose: 0.5 along X, 5.5 up, roll 10° about Z (the seed's convention R = Rz·Ry·Rx).
    let pose = Pose::from_rpy_deg(0.5, 0.0, 5.5, 10.0, 0.0, 0.0);
    let readings = model.readings(&pose)?;
    println!(
        "leg readings ({}): {:.6?}",
        platform.units(),
        readings.as_slice()
    );

    // Back to the pose from the seed's start (eq. 4.2).
    let fk = model.forward(&readings, None, &FkOptions::default())?;
    println!(
        "forward kinematics: {} iterations, leg residual {:.1e}, position error {:.1e}",
        fk.iterations,
        fk.residual,
        fk.pose.position_distance(&pose)
    );

    // Every constraint's margin; the binding one.
    let report = check(&platform, &pose);
    println!(
        "feasible: {}, binding: {} (relative margin {:.3})",
        report.feasible,
        report.binding.name(),
        report.binding.relative
    );
    Ok(())
}

//! The accurate model of chapter 3 in a few lines: build it from a platform
//! file, perturb it within the seed's tolerances, and compare the pose the
//! platform reaches with the commanded one (section 4.2), then write the
//! perturbed model as a parameter file.
//!
//! Run with `cargo run --release --example accurate_fk`.

use std::path::Path;
use stewart_opt::model::accurate::{AccurateModel, ParamsMode};
use stewart_opt::pose::PoseDeviation;
use stewart_opt::tolerance::{draw_deviations, draw_rng, reached_pose, ErrorSource, Tolerances};
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose, Unit};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let platform =
        Platform::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml"))?;
    let nominal = AccurateModel::new(&platform);
    let pose = Pose::from_rpy_deg(0.5, -0.3, 5.8, 5.0, -3.0, 2.0);

    // With nominal parameters the accurate model is the conventional one.
    let conventional = ConventionalModel::new(&platform).readings(&pose)?;
    let accurate = nominal.readings(&pose)?;
    println!(
        "nominal readings differ from the conventional ones by {:.1e} ft",
        (accurate - conventional).amax()
    );

    // The joints of leg 1 (theta1, theta2, d3, theta4, theta5, theta6).
    let v = nominal.leg(0).closed_form(&pose)?;
    println!(
        "leg 1 joints: theta1 {:.3} deg, theta2 {:.3} deg, d3 {:.6} ft, theta4 {:.3} deg, theta5 {:.3} deg, theta6 {:.3} deg",
        v[0].to_degrees(), v[1].to_degrees(), v[2], v[3].to_degrees(), v[4].to_degrees(), v[5].to_degrees()
    );

    // Actual parameters drawn within the seed's tolerances (in inches, converted to ft).
    let tolerances = Tolerances::dissertation(Unit::Ft);
    let delta = draw_deviations(
        &tolerances.half_widths(ErrorSource::All),
        &mut draw_rng(1, 0),
    );
    let actual = nominal.with_deviations(&delta)?;
    let reached = reached_pose(&nominal, &actual, &pose, &FkOptions::default())?;
    let e = PoseDeviation::between(&pose, &reached);
    println!(
        "pose error: dl = {:.4} in, dR = {:.3} deg, dP = {:.3} deg, dY = {:.3} deg",
        e.dl * 12.0,
        e.d_roll.to_degrees(),
        e.d_pitch.to_degrees(),
        e.d_yaw.to_degrees()
    );

    // Forward kinematics of the perturbed model from its readings alone.
    let readings = actual.readings(&pose)?;
    let sol = actual.forward(&readings, None, &FkOptions::default())?;
    println!(
        "forward kinematics: {} iterations, pose recovered to {:.1e} ft",
        sol.iterations,
        sol.pose.position_distance(&pose)
    );

    let text = actual.to_params_toml(ParamsMode::Deviations, Unit::Ft, Unit::In);
    println!("\nthe drawn model as a parameter file (first lines):");
    for line in text.lines().take(8) {
        println!("  {line}");
    }
    Ok(())
}

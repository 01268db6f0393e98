//! `stewart-opt platform`: the validated platform as the program sees it —
//! joints, mounting directions, limits, and the poses with all legs at
//! Lmin, mid-stroke and Lmax.

use super::{finite_or, io, load_platform, print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::model::condition_number;
use stewart_opt::pose::PoseRecord;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML).
    pub platform: PathBuf,
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let model = ConventionalModel::new(&platform);
    let lim = platform.limits();
    let scale = platform.plate_radius();
    let mut stations = Vec::new();
    for (name, l) in [
        ("all legs at Lmin", lim.l_min),
        ("mid-stroke", 0.5 * (lim.l_min + lim.l_max)),
        ("all legs at Lmax", lim.l_max),
    ] {
        let r = nalgebra::Vector6::repeat(l);
        let fk = model
            .forward(&r, None, &FkOptions::default())
            .map_err(|e| {
                CliError::Failed(format!(
                    "forward kinematics with all legs at {}: {e}",
                    stewart_opt::input::show(l)
                ))
            })?;
        let cond = condition_number(
            &model
                .readings_jacobian(&fk.pose)
                .map_err(|e| CliError::Failed(e.to_string()))?,
            scale,
        );
        stations.push((name, l, fk.pose, cond));
    }
    if global.json {
        print_json(&json!({
            "command": "platform",
            "platform": platform.name(),
            "units": platform.units().as_str(),
            "generator": platform.generator().map(|g| json!({
                "Rb": g.rb, "Rp": g.rp, "alpha_b_deg": g.alpha_b.to_degrees(), "alpha_p_deg": g.alpha_p.to_degrees(),
            })),
            "base_joints": platform.base_joints().iter().map(v3).collect::<Vec<_>>(),
            "plate_joints": platform.plate_joints().iter().map(v3).collect::<Vec<_>>(),
            "mounting": platform.mounting().to_string(),
            "base_directions": platform.base_directions().iter().map(v3).collect::<Vec<_>>(),
            "plate_directions": platform.plate_directions().iter().map(v3).collect::<Vec<_>>(),
            "limits": {
                "Lmin": lim.l_min, "Lmax": lim.l_max,
                "theta_b_max_deg": lim.theta_b_max.to_degrees(), "theta_p_max_deg": lim.theta_p_max.to_degrees(),
                "D": lim.link_diameter,
            },
            "stations": stations.iter().map(|(name, l, pose, cond)| json!({
                "name": name, "leg_length": l, "pose": PoseRecord::from(pose),
                "condition_number": if cond.is_finite() { json!(cond) } else { json!(null) },
            })).collect::<Vec<_>>(),
        }));
        return Ok(());
    }
    let u = platform.units();
    println!(
        "platform `{}` (lengths in {u}, angles in degrees)",
        platform.name()
    );
    if let Some(g) = platform.generator() {
        println!(
            "joints by eq. (2.1): Rb = {}, Rp = {}, alpha_b = {}, alpha_p = {}",
            io::short(g.rb),
            io::short(g.rp),
            io::short(g.alpha_b.to_degrees()),
            io::short(g.alpha_p.to_degrees())
        );
    }
    println!("mounting: {}", platform.mounting());
    table(
        "base joint b_i (in {B})",
        platform.base_joints(),
        "plate joint p_i (in {P})",
        platform.plate_joints(),
    );
    table(
        "base socket n_b_i (in {B})",
        platform.base_directions(),
        "plate socket n_p_i (in {P})",
        platform.plate_directions(),
    );
    println!(
        "limits: Lmin = {}, Lmax = {}, theta_b_max = {}, theta_p_max = {}, D = {}",
        io::short(lim.l_min),
        io::short(lim.l_max),
        io::short(lim.theta_b_max.to_degrees()),
        io::short(lim.theta_p_max.to_degrees()),
        io::short(lim.link_diameter)
    );
    for (name, l, pose, cond) in &stations {
        let a = pose.to_array_deg();
        println!(
            "{name:<17} (legs {l}): x = {}, y = {}, z = {}, roll = {}, pitch = {}, yaw = {}; condition number {}",
            io::fixed6(a[0]),
            io::fixed6(a[1]),
            io::fixed6(a[2]),
            io::fixed6(a[3]),
            io::fixed6(a[4]),
            io::fixed6(a[5]),
            finite_or(*cond, |c| format!("{c:.3}"), "singular")
        );
    }
    Ok(())
}

/// Two columns of six vectors, one row a leg.
fn table(
    left: &str,
    a: &[nalgebra::Vector3<f64>; 6],
    right: &str,
    b: &[nalgebra::Vector3<f64>; 6],
) {
    let f = |v: &nalgebra::Vector3<f64>| {
        format!(
            "({}, {}, {})",
            io::fixed6(v.x),
            io::fixed6(v.y),
            io::fixed6(v.z)
        )
    };
    println!("{:<4} {left:>36} {right:>36}", "leg");
    for i in 0..6 {
        println!("{:<4} {:>36} {:>36}", i + 1, f(&a[i]), f(&b[i]));
    }
}

//! `stewart-opt ik`: leg readings for poses.

use super::{
    build_model, finite_or, io, leg_offsets, legs_out_of_limits, load_platform, out_of_limits_json,
    print_json, warn, CliError, Global, ModelArgs, PoseArgs,
};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::model::condition_number;
use stewart_opt::pose::PoseRecord;
use stewart_opt::KinematicModel;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML).
    pub platform: PathBuf,
    #[command(flatten)]
    pub poses: PoseArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let poses = args.poses.read_for(&platform)?;
    let model = build_model(&platform, &args.model)?;
    let off = leg_offsets(&model);
    let scale = platform.plate_radius();
    let mut results = Vec::with_capacity(poses.len());
    for (source, pose) in &poses {
        let r = model
            .readings(pose)
            .map_err(|e| CliError::Failed(format!("{source}: inverse kinematics: {e}")))?;
        let j = model
            .readings_jacobian(pose)
            .map_err(|e| CliError::Failed(format!("{source}: manipulator Jacobian: {e}")))?;
        let joints = model
            .joint_variables(pose)
            .map_err(|e| CliError::Failed(format!("{source}: joint variables: {e}")))?;
        if r.iter().any(|v| !v.is_finite()) {
            return Err(CliError::Failed(format!(
                "{source}: inverse kinematics gave a non-finite leg reading"
            )));
        }
        let outside = legs_out_of_limits(&platform, &off, r.as_slice());
        if !outside.is_empty() {
            let legs: Vec<String> = outside
                .iter()
                .map(|(i, l)| format!("leg {i} = {}", io::short(*l)))
                .collect();
            warn(&format!(
                "{source}: {} outside the leg limits [{}, {}] {}",
                legs.join(", "),
                io::short(platform.limits().l_min),
                io::short(platform.limits().l_max),
                platform.units()
            ));
        }
        results.push((
            source,
            pose,
            r,
            condition_number(&j, scale),
            joints,
            outside,
        ));
    }
    if global.json {
        let rows: Vec<_> = results
            .iter()
            .map(|(source, pose, r, c, joints, outside)| {
                let mut row = json!({
                    "source": source,
                    "pose": PoseRecord::from(*pose),
                    "readings": r.as_slice(),
                    "within_limits": outside.is_empty(),
                    "out_of_limits": out_of_limits_json(outside),
                    "condition_number": if c.is_finite() { json!(c) } else { json!(null) },
                });
                if let Some(j) = joints {
                    row["joints"] = json!(j.iter().map(joint_record).collect::<Vec<_>>());
                }
                row
            })
            .collect();
        print_json(&json!({
            "command": "ik",
            "platform": platform.name(),
            "units": platform.units().as_str(),
            "model": format!("{:?}", args.model.model).to_lowercase(),
            "results": rows,
        }));
    } else {
        println!("# leg readings in {}; condition number of the manipulator Jacobian (rotations scaled by the plate radius)", platform.units());
        println!("# `condition` is empty at a singular pose; `limits` says which legs are outside [Lmin, Lmax]");
        println!("x,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6,condition,limits");
        for (_, pose, r, c, _, outside) in &results {
            let a = pose.to_array_deg();
            let cells: Vec<String> = a.iter().chain(r.iter()).map(|v| io::fixed(*v)).collect();
            let limits = if outside.is_empty() {
                "ok".to_string()
            } else {
                outside
                    .iter()
                    .map(|(i, _)| format!("l{i}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            println!(
                "{},{},{limits}",
                cells.join(","),
                finite_or(*c, |c| format!("{c:.6}"), "")
            );
        }
        if results.iter().any(|r| r.4.is_some()) {
            println!(
                "# joint variables of each leg (degrees; d3 in {})",
                platform.units()
            );
            println!("row,leg,theta1,theta2,d3,theta4,theta5,theta6");
            for (k, (_, _, _, _, joints, _)) in results.iter().enumerate() {
                for (leg, j) in joints.iter().flatten().enumerate() {
                    let v = joint_record(j);
                    let cells: Vec<String> =
                        ["theta1", "theta2", "d3", "theta4", "theta5", "theta6"]
                            .iter()
                            .map(|n| v[n].as_f64().map(io::fixed).unwrap_or_default())
                            .collect();
                    println!("{},{},{}", k + 1, leg + 1, cells.join(","));
                }
            }
        }
    }
    Ok(())
}

/// One leg's joint variables as JSON: angles in degrees, `d3` in length units.
fn joint_record(j: &nalgebra::Vector6<f64>) -> serde_json::Value {
    json!({
        "theta1": j[0].to_degrees(), "theta2": j[1].to_degrees(), "d3": j[2],
        "theta4": j[3].to_degrees(), "theta5": j[4].to_degrees(), "theta6": j[5].to_degrees(),
    })
}

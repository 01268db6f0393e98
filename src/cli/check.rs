//! `stewart-opt check`: every constraint's margin at poses, and which binds.

use super::{finite_or, load_platform, print_json, CliError, Global, PoseArgs};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::constraints::{check, ConstraintKind, Margin};
use stewart_opt::model::condition_number;
use stewart_opt::pose::PoseRecord;
use stewart_opt::{ConventionalModel, KinematicModel};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML).
    pub platform: PathBuf,
    #[command(flatten)]
    pub poses: PoseArgs,
}

fn is_angle(m: &Margin) -> bool {
    matches!(
        m.kind,
        ConstraintKind::BaseJoint | ConstraintKind::PlateJoint
    )
}

/// Value, limit and margin in output units (degrees for angles).
fn shown(m: &Margin) -> (f64, f64, f64) {
    if is_angle(m) {
        (
            m.value.to_degrees(),
            m.limit.to_degrees(),
            m.margin.to_degrees(),
        )
    } else {
        (m.value, m.limit, m.margin)
    }
}

fn margin_json(m: &Margin, unit: &str) -> serde_json::Value {
    let (v, l, g) = shown(m);
    json!({
        "name": m.name(), "kind": m.kind, "index": m.index, "value": v, "limit": l,
        "margin": g, "relative": m.relative, "holds": m.holds(),
        "unit": if is_angle(m) { "deg" } else { unit },
    })
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let poses = args.poses.read_for(&platform)?;
    let model = ConventionalModel::new(&platform);
    let unit = platform.units().as_str();
    let scale = platform.plate_radius();
    let reports: Vec<_> = poses
        .iter()
        .map(|(source, pose)| {
            let cond = model
                .readings_jacobian(pose)
                .map(|j| condition_number(&j, scale))
                .unwrap_or(f64::INFINITY);
            (source, pose, check(&platform, pose), cond)
        })
        .collect();
    if global.json {
        let results: Vec<_> = reports
            .iter()
            .map(|(source, pose, r, cond)| {
                json!({
                    "source": source,
                    "pose": PoseRecord::from(*pose),
                    "feasible": r.feasible,
                    "binding": margin_json(&r.binding, unit),
                    "condition_number": if cond.is_finite() { json!(cond) } else { json!(null) },
                    "margins": r.margins.iter().map(|m| margin_json(m, unit)).collect::<Vec<_>>(),
                })
            })
            .collect();
        print_json(&json!({
            "command": "check",
            "platform": platform.name(),
            "units": unit,
            "mounting": platform.mounting().to_string(),
            "results": results,
        }));
        return Ok(());
    }
    for (source, pose, r, cond) in &reports {
        let a = pose.to_array_deg();
        println!(
            "pose ({source}): x={} y={} z={} {unit}, roll={} pitch={} yaw={} deg",
            a[0], a[1], a[2], a[3], a[4], a[5]
        );
        let (_, _, g) = shown(&r.binding);
        println!(
            "feasible: {}   binding: {} ({}, margin {g:.6} {}, relative {:.4})   condition number: {}",
            if r.feasible { "yes" } else { "no" },
            r.binding.name(),
            r.binding.kind,
            if is_angle(&r.binding) { "deg" } else { unit },
            r.binding.relative,
            finite_or(*cond, |c| format!("{c:.3}"), "singular")
        );
        println!(
            "{:<18} {:>14} {:>14} {:>14} {:>10}  unit",
            "constraint", "value", "limit", "margin", "relative"
        );
        for m in &r.margins {
            let (v, l, g) = shown(m);
            println!(
                "{:<18} {v:>14.6} {l:>14.6} {g:>14.6} {:>10.4}  {}{}",
                m.name(),
                m.relative,
                if is_angle(m) { "deg" } else { unit },
                if m.holds() { "" } else { "  VIOLATED" }
            );
        }
        println!();
    }
    Ok(())
}

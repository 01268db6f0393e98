//! `stewart-opt compensate PLATFORM --params IDENTIFIED.toml --poses
//! TARGETS.csv`: the leg readings that put the real platform at each target
//! according to the identified model (chapter 6; library:
//! `calibration::compensate`). JSON: `readings` (one `[l1, …, l6]` per
//! target, file order) and per target the predicted pose error of the
//! uncompensated (nominal) readings. `--out` writes a CSV with columns
//! `l1..l6` that `fk --lengths` reads. Targets outside the workspace are
//! listed by row with the violated constraints; then no CSV is written and
//! the exit code is 2.

use super::io::{pose_from, LEG_COLUMNS};
use super::{check_new_file, write_new_file};
use super::{load_platform, print_json, CliError, Global, ModelKind};
use serde_json::{json, Value};
use std::path::PathBuf;
use stewart_opt::calibration::compensate::{compensate, TargetDeviation, TargetOutcome};
use stewart_opt::constraints::{ConstraintKind, Margin};
use stewart_opt::KinematicModel;
use stewart_opt::{FkOptions, Pose};

/// Largest number of target rows.
const MAX_ROWS: usize = 1_000_000;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML): the nominal platform.
    pub platform: PathBuf,
    /// Identified parameters (TOML parameter file: conventional `b1x … off6` or accurate `leg<j>.<name>`).
    #[arg(long, value_name = "IDENTIFIED.toml")]
    pub params: Option<PathBuf>,
    /// Target poses: CSV with columns x,y,z,roll_deg,pitch_deg,yaw_deg.
    #[arg(long, value_name = "TARGETS.csv")]
    pub poses: PathBuf,
    /// Kinematic model of the identified parameters.
    #[arg(long, value_enum, default_value = "conventional")]
    pub model: ModelKind,
    /// Write the readings to this CSV (columns l1..l6; never overwritten).
    #[arg(long, value_name = "READINGS.csv")]
    pub out: Option<PathBuf>,
}

fn is_angle(m: &Margin) -> bool {
    matches!(
        m.kind,
        ConstraintKind::BaseJoint | ConstraintKind::PlateJoint
    )
}

fn dev_json(d: &TargetDeviation) -> Value {
    json!({"position": d.position, "rotation_deg": d.rotation_deg, "vector": d.vector})
}

/// Targets of the pilot that prices the compensation at start-up.
const PILOT_TARGETS: usize = 4;

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    // The one pose reader and its range rules (as ik and check).
    let rows = super::io::read_pose_rows_for(&args.poses, &platform)?;
    if rows.len() > MAX_ROWS {
        return Err(CliError::Input(format!(
            "{}: {} rows; at most {MAX_ROWS}",
            args.poses.display(),
            rows.len()
        )));
    }
    if let Some(out) = &args.out {
        check_new_file(out, "--out")?;
    }
    let targets: Vec<Pose> = rows.iter().map(|(_, a)| pose_from(*a)).collect();
    let fk = FkOptions::default();
    // The identified model from `--params` (conventional names `b1x … off6`
    // or accurate `leg<j>.<name>`, the parameter files every command reads);
    // the nominal model has the same nominal parameters.
    let identified = super::build_model(
        &platform,
        &super::ModelArgs {
            model: args.model,
            params: args.params.clone(),
        },
    )?;
    let nominal = identified
        .with_parameters(&identified.nominal_parameters())
        .map_err(|e| CliError::Input(format!("--params: {e}")))?;
    // The work (a compensation and its check a target), priced by a pilot
    // of the same work on the first targets, timed now.
    let k = targets.len().min(PILOT_TARGETS);
    let count = stewart_opt::work::Count::fixed(
        "compensate",
        "targets",
        targets.len() as u64,
        format!("({:?} model)", args.model).to_lowercase(),
    );
    let (estimate, _) = stewart_opt::work::timed(count, k as u64, || {
        compensate(&platform, &identified, &nominal, &targets[..k], &fk).ok()
    });
    super::announce(&estimate, global);
    let outcomes = compensate(&platform, &identified, &nominal, &targets, &fk)?;

    let file = args.poses.display().to_string();
    let unit = platform.units().as_str();
    let mut outside = Vec::new();
    let mut failed = Vec::new();
    for ((line, _), o) in rows.iter().zip(&outcomes) {
        match o {
            TargetOutcome::OutsideWorkspace { violated } => outside.push((*line, violated)),
            TargetOutcome::Failed { message } => failed.push((*line, message.clone())),
            TargetOutcome::Compensated { .. } => {}
        }
    }
    let complete = outside.is_empty() && failed.is_empty();
    let mut written = None;
    if complete {
        if let Some(out) = &args.out {
            let text = stewart_opt::report::csv_text(
                &LEG_COLUMNS,
                outcomes.iter().map(|o| match o {
                    TargetOutcome::Compensated { readings, .. } => {
                        readings.iter().map(|v| format!("{v}")).collect()
                    }
                    _ => unreachable!("complete"),
                }),
            )
            .map_err(|e| CliError::Failed(e.to_string()))?;
            write_new_file(out, "--out", &text)?;
            written = Some(out.display().to_string());
        }
    }
    let violated_text = |v: &[Margin]| -> String {
        v.iter()
            .map(|m| {
                let (g, u) = if is_angle(m) {
                    (m.margin.to_degrees(), "deg")
                } else {
                    (m.margin, unit)
                };
                format!("{} ({}, by {:.6} {u})", m.name(), m.kind, -g)
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    if global.json {
        let readings: Vec<Value> = outcomes
            .iter()
            .map(|o| match o {
                TargetOutcome::Compensated { readings, .. } => json!(readings),
                _ => Value::Null,
            })
            .collect();
        let targets_json: Vec<Value> = rows
            .iter()
            .zip(&outcomes)
            .map(|((line, _), o)| match o {
                TargetOutcome::Compensated {
                    readings,
                    uncompensated,
                    residual,
                } => json!({"row": format!("{file}:{line}"), "status": "compensated",
                    "readings": readings, "uncompensated_error": dev_json(uncompensated),
                    "residual": dev_json(residual)}),
                TargetOutcome::OutsideWorkspace { violated } => json!({
                    "row": format!("{file}:{line}"), "status": "outside_workspace",
                    "violated": violated.iter().map(|m| json!({"name": m.name(), "kind": m.kind,
                        "margin": if is_angle(m) { m.margin.to_degrees() } else { m.margin },
                        "unit": if is_angle(m) { "deg" } else { unit },
                        "relative": m.relative})).collect::<Vec<_>>()}),
                TargetOutcome::Failed { message } => json!({"row": format!("{file}:{line}"),
                    "status": "failed", "message": message}),
            })
            .collect();
        print_json(&json!({
            "command": "compensate",
            "platform": platform.name(),
            "units": unit,
            "model": format!("{:?}", args.model).to_lowercase(),
            "params": args.params.as_ref().map(|p| p.display().to_string()),
            "ok": complete,
            "estimate": estimate,
            "compensated": outcomes.iter().filter(|o| matches!(o, TargetOutcome::Compensated { .. })).count(),
            "outside_workspace": outside.len(),
            "failed": failed.len(),
            "readings": readings,
            "targets": targets_json,
            "out": written,
        }));
    } else {
        println!(
            "platform {} ({unit}), {} model{}: {} targets from {file}",
            platform.name(),
            format!("{:?}", args.model).to_lowercase(),
            args.params
                .as_ref()
                .map(|p| format!(", identified parameters {}", p.display()))
                .unwrap_or_default(),
            rows.len()
        );
        println!(
            "{:<24} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}  {:>12} {:>10}",
            "target", "l1", "l2", "l3", "l4", "l5", "l6", "err_uncomp", "rot_uncomp"
        );
        for ((line, _), o) in rows.iter().zip(&outcomes) {
            let row = format!("{file}:{line}");
            match o {
                TargetOutcome::Compensated {
                    readings,
                    uncompensated,
                    ..
                } => println!(
                    "{row:<24} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.6}  {:>12.3e} {:>10.3e}",
                    readings[0], readings[1], readings[2], readings[3], readings[4], readings[5],
                    uncompensated.position, uncompensated.rotation_deg
                ),
                TargetOutcome::OutsideWorkspace { violated } => {
                    println!("{row:<24} outside the workspace: {}", violated_text(violated))
                }
                TargetOutcome::Failed { message } => println!("{row:<24} failed: {message}"),
            }
        }
        println!("err_uncomp: position error ({unit}) and rotation error (deg) the nominal readings would leave, per the identified model");
        if let Some(w) = &written {
            println!("readings: {w}");
        }
    }
    if let Some((line, v)) = outside.first() {
        return Err(CliError::Input(format!(
            "{file}:{line}: target outside the workspace: {}{}; no readings written",
            violated_text(v),
            if outside.len() > 1 {
                format!(" (and {} more targets outside)", outside.len() - 1)
            } else {
                String::new()
            }
        )));
    }
    if let Some((line, m)) = failed.first() {
        return Err(CliError::Failed(format!(
            "{file}:{line}: compensation failed: {m}; no readings written"
        )));
    }
    Ok(())
}

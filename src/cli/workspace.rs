//! `stewart-opt workspace PROBLEM.toml`: workspace volume ± estimate, z-range,
//! boundary shares per constraint, and the report folder (section 2.2).

use super::progress::bar;
use super::{output_dir, print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::progress::Progress;
use stewart_opt::report::workspace::{write_workspace_report, WorkspaceRun};
use stewart_opt::workspace::problem::Problem;
use stewart_opt::workspace::{orientation_convergence, volume, OrientationSet, VolumeOptions};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem file (TOML) with a [workspace] section.
    pub problem: PathBuf,
    /// Report folder (default: reports/<problem name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let problem = Problem::from_file(&args.problem)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&problem.name));
    let out = output_dir(&out, global)?;
    let w = &problem.workspace;
    let set = OrientationSet::sampled_box(&w.rpy, w.samples, w.mode);
    let opts = VolumeOptions {
        azimuth: w.azimuth,
        tolerance: w.tolerance,
        ..Default::default()
    };
    let progress = bar(global.quiet, "workspace");
    progress.set_total(2 + w.convergence.len() as u64);
    let result =
        volume(&problem.platform, &set, &opts).map_err(|e| CliError::Failed(e.to_string()))?;
    progress.advance(1);
    let mut convergence = Vec::new();
    if !w.convergence.is_empty() {
        convergence =
            orientation_convergence(&problem.platform, &w.rpy, w.mode, &w.convergence, &opts)
                .map_err(|e| CliError::Failed(e.to_string()))?;
        progress.advance(w.convergence.len() as u64);
    }
    let run = WorkspaceRun {
        set: set.clone(),
        result: result.clone(),
        convergence,
    };
    out.create().map_err(|e| CliError::Failed(e.to_string()))?;
    let dir = write_workspace_report(&problem, &run, out.path())
        .map_err(|e| CliError::Failed(e.to_string()))?;
    progress.advance(1);
    progress.finish_and_clear();
    let u = problem.platform.units().as_str();
    if global.json {
        print_json(&json!({
            "command": "workspace",
            "problem": problem.name,
            "platform": problem.platform.name(),
            "units": u,
            "status": result.status,
            "volume": result.volume,
            "volume_error": result.volume_error,
            "z_min": result.z_min,
            "z_max": result.z_max,
            "boundary_share": result.boundary_share,
            "orientations": set.rotations.len(),
            "mode": w.mode,
            "resolution": { "azimuth": result.azimuth, "panels": result.panels, "rays": result.rays, "tolerance": w.tolerance },
            "centre": result.centre,
            "convergence": run.convergence,
            "report_dir": dir.display().to_string(),
        }));
        return Ok(());
    }
    let s = result.boundary_share;
    println!(
        "problem {} (platform {}), {} orientation(s)",
        problem.name,
        problem.platform.name(),
        set.rotations.len()
    );
    println!(
        "volume: {:.6} ± {:.2e} {u}^3 (relative {:.1e}; {} rays)",
        result.volume,
        result.volume_error,
        if result.volume > 0.0 {
            result.volume_error / result.volume
        } else {
            0.0
        },
        result.rays
    );
    println!("z range: {:.4} .. {:.4} {u}", result.z_min, result.z_max);
    println!(
        "boundary bound by: Lmax dome {:.1}%, base joint cones {:.1}%, plate joint cones {:.1}%, Lmin dome {:.1}%, interference {:.1}%",
        100.0 * s.leg_max,
        100.0 * s.base_joint,
        100.0 * s.plate_joint,
        100.0 * s.leg_min,
        100.0 * s.interference
    );
    for c in &run.convergence {
        println!(
            "  n = {:>2} ({:>5} orientations): V = {:.6} ± {:.1e}, change vs densest {:.1e}",
            c.n, c.orientations, c.volume, c.volume_error, c.relative_change
        );
    }
    println!("report: {}", dir.display());
    Ok(())
}

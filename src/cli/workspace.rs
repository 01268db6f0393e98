//! `stewart-opt workspace PROBLEM.toml`: workspace volume ± estimate, z-range,
//! boundary shares per constraint, and the report folder (section 2.2).

use super::progress::bar;
use super::{output_dir, print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::estimate::Estimate;
use stewart_opt::progress::{Progress, Stage};
use stewart_opt::report::workspace::{write_workspace_report, WorkspaceRun};
use stewart_opt::workspace::problem::Problem;
use stewart_opt::workspace::volume::ROWS_PER_PANEL;
use stewart_opt::workspace::{
    orientation_convergence_with_progress, volume_with_progress, OrientationSet, VolumeOptions,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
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
        line: stewart_opt::workspace::LineOptions {
            min_inverse_condition: w.min_inverse_condition,
            ..Default::default()
        },
        gci: w.min_inverse_condition > 0.0,
        ..Default::default()
    };
    // the work, estimated before it starts (one line on stderr)
    let mut estimate = Estimate::sum(
        "workspace",
        &[
            opts.line_solves(set.rotations.len()),
            stewart_opt::workspace::convergence_line_solves(&w.rpy, &w.convergence, &opts),
        ],
    );
    estimate.detail = if w.convergence.is_empty() {
        format!("over {} orientation(s)", set.rotations.len())
    } else {
        format!(
            "over {} orientation(s) and a convergence study of {} sampling(s)",
            set.rotations.len(),
            w.convergence.len()
        )
    };
    // priced by a pilot of the same work, timed now: one volume on the
    // initial rule (frozen) at the set's first orientation
    let pilot_set = OrientationSet {
        rotations: set.rotations[..1.min(set.rotations.len())].to_vec(),
        mode: set.mode,
    };
    let pilot_opts = VolumeOptions {
        max_panels: opts.initial_panels,
        ..opts
    };
    let pilot_units = pilot_opts.line_solves(1).units;
    let count = stewart_opt::work::Count::of(&estimate);
    let (estimate, _) = stewart_opt::work::timed(count, pilot_units, || {
        stewart_opt::workspace::volume(&problem.platform, &pilot_set, &pilot_opts)
    });
    super::announce(&estimate, global);
    // the bar counts quadrature rows (each `azimuth` rays through every
    // orientation): the volume's, then each sampling's of the convergence
    // study, growing as they refine, then one unit for the report
    let progress = bar(global.quiet, "workspace");
    let initial = opts.initial_panels as u64 * ROWS_PER_PANEL;
    let study_rows = initial * w.convergence.len() as u64;
    let stage = Stage::new(&progress, 0, study_rows + 1);
    let result = volume_with_progress(&problem.platform, &set, &opts, &stage)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let done = stage.total();
    let mut convergence = Vec::new();
    if !w.convergence.is_empty() {
        let stage = Stage::new(&progress, done, 1);
        convergence = orientation_convergence_with_progress(
            &problem.platform,
            &w.rpy,
            w.mode,
            &w.convergence,
            &opts,
            &stage,
        )
        .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    progress.message("report");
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
        let mut out = json!({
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
            "estimate": estimate,
        });
        // only with the conditioning bound, so other outputs are unchanged
        if let (Some(g), Some(e)) = (result.gci, result.gci_error) {
            out["min_inverse_condition"] = json!(w.min_inverse_condition);
            out["gci"] = json!(g);
            out["gci_error"] = json!(e);
        }
        print_json(&out);
        return Ok(());
    }
    let s = result.boundary_share;
    println!(
        "problem {} (platform {}), {} orientation(s)",
        problem.name,
        problem.platform.name(),
        set.rotations.len()
    );
    if result.status == stewart_opt::workspace::VolumeStatus::ToleranceNotMet {
        println!(
            "status: tolerance not met (relative error {} > tolerance {}; the panel budget ran out)",
            stewart_opt::input::show(result.volume_error / result.volume.max(f64::MIN_POSITIVE)),
            stewart_opt::input::show(opts.tolerance)
        );
    }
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
    if result.status == stewart_opt::workspace::VolumeStatus::ToleranceNotMet {
        println!(
            "tolerance not met: the stated error is above the requested relative {:.1e}",
            w.tolerance
        );
    }
    if let (Some(g), Some(e)) = (result.gci, result.gci_error) {
        println!(
            "well-conditioned workspace (inverse condition number >= {}): global conditioning index {g:.6} ± {e:.1e}",
            w.min_inverse_condition
        );
    }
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

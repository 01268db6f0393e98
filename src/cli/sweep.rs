//! `stewart-opt sweep PROBLEM.toml`: the parameter studies of section 2.3
//! defined in the problem file, each a figure plus its data.

use super::progress::bar;
use super::{output_dir, print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::progress::Progress;
use stewart_opt::report::workspace::write_sweep_report;
use stewart_opt::workspace::problem::Problem;
use stewart_opt::workspace::sweep::{run_sweep, sweep_points};

/// File stems the workspace report writes into the same folder, which a
/// sweep's name may not take (with the report's own `README`/`index`).
const WORKSPACE_FILE_STEMS: [&str; 8] = [
    "workspace",
    "slices_xy",
    "boundary_3d",
    "convergence",
    "README",
    "index",
    "section_xz",
    "section_yz",
];

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Problem file (TOML) with [[sweep]] sections.
    pub problem: PathBuf,
    /// Report folder (default: reports/<problem name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only the sweep with this name.
    #[arg(long, value_name = "NAME")]
    pub only: Option<String>,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let problem = Problem::from_file(&args.problem)?;
    // Sweep names become file names (`<name>.svg/.csv/.json`) beside the
    // workspace report's figures: checked, with no duplicates, before work.
    stewart_opt::input::distinct_file_names(
        |k| format!("sweep[{k}].name"),
        problem.sweeps.iter().map(|s| s.name.as_str()),
        &WORKSPACE_FILE_STEMS,
    )
    .map_err(|e| CliError::File(e.in_file(&args.problem)))?;
    if let Some((k, s)) = problem
        .sweeps
        .iter()
        .enumerate()
        .find(|(_, s)| s.name.to_ascii_lowercase().starts_with("slice_xy_"))
    {
        return Err(CliError::File(
            stewart_opt::input::FileError::invalid(
                format!("sweep[{k}].name"),
                format!(
                    "`{}`: names starting with `slice_xy_` are reserved for the workspace report's slice figures",
                    s.name
                ),
            )
            .in_file(&args.problem),
        ));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&problem.name));
    let out = output_dir(&out, global)?;
    let specs: Vec<_> = problem
        .sweeps
        .iter()
        .filter(|s| args.only.as_ref().is_none_or(|n| &s.name == n))
        .collect();
    if specs.is_empty() {
        return Err(CliError::Input(match &args.only {
            Some(n) => format!(
                "--only: {}: no sweep named `{n}` (have: {})",
                args.problem.display(),
                problem
                    .sweeps
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => format!(
                "{}: field `sweep`: the file defines no [[sweep]] section",
                args.problem.display()
            ),
        }));
    }
    let parts: Vec<_> = specs.iter().map(|s| s.line_solves()).collect();
    let mut estimate = stewart_opt::estimate::Estimate::sum("sweep", &parts);
    estimate.detail = format!(
        "over {} sweep(s), {} point(s)",
        specs.len(),
        specs.iter().map(|s| sweep_points(s)).sum::<u64>()
    );
    // priced by a pilot of the same work, timed now: one volume of the
    // platform on the first sweep's initial rule (frozen), zero rotation
    let pilot_opts = stewart_opt::workspace::VolumeOptions {
        azimuth: specs[0].azimuth,
        boundary: false,
        ..Default::default()
    };
    let pilot_opts = stewart_opt::workspace::VolumeOptions {
        max_panels: pilot_opts.initial_panels,
        ..pilot_opts
    };
    let count = stewart_opt::work::Count::of(&estimate);
    let (estimate, _) = stewart_opt::work::timed(count, pilot_opts.line_solves(1).units, || {
        stewart_opt::workspace::volume(
            &problem.platform,
            &stewart_opt::workspace::OrientationSet::identity(),
            &pilot_opts,
        )
    });
    super::announce(&estimate, global);
    let progress = bar(global.quiet, "sweep");
    progress.set_total(specs.iter().map(|s| sweep_points(s)).sum());
    let mut results = Vec::new();
    for s in &specs {
        results.push(
            run_sweep(&problem.platform, s, &progress)
                .map_err(|e| CliError::Failed(format!("sweep {}: {e}", s.name)))?,
        );
    }
    progress.finish_and_clear();
    out.create().map_err(|e| CliError::Failed(e.to_string()))?;
    let dir = write_sweep_report(&problem, &results, out.path())
        .map_err(|e| CliError::Failed(e.to_string()))?;
    if global.json {
        print_json(&json!({
            "command": "sweep",
            "problem": problem.name,
            "platform": problem.platform.name(),
            "units": problem.platform.units().as_str(),
            "sweeps": results,
            "report_dir": dir.display().to_string(),
            "estimate": estimate,
        }));
        return Ok(());
    }
    for r in &results {
        let kind = serde_json::to_value(r.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        println!("{} ({kind}):", r.name);
        for s in &r.series {
            let pts: Vec<String> = s
                .points
                .iter()
                .map(|p| format!("{}: {:.4}", p.x, p.y))
                .collect();
            println!("  {}: {}", s.name, pts.join(", "));
        }
        if let Some(f) = r.fit {
            println!("  fit: V = {:.4} * S^{:.3}", f.prefactor, f.exponent);
        }
        if let Some(v) = r.first_violation_deg {
            println!(
                "  first violation (deg): interference {}, leg length {}, joint angle {}",
                angle(v[0]),
                angle(v[1]),
                angle(v[2])
            );
        }
    }
    println!("report: {}", dir.display());
    Ok(())
}

/// An angle of first violation, or "none" when the sweep never violated it.
fn angle(v: Option<f64>) -> String {
    match v {
        Some(a) if a.is_finite() => format!("{a}"),
        _ => "none".into(),
    }
}

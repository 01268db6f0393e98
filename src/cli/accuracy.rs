//! `stewart-opt accuracy PROBLEM.toml`: pose accuracy under manufacturing
//! tolerances (section 4.2). Parses, calls `tolerance::monte_carlo` and
//! `tolerance::first_order`, has `report::accuracy` write the folder, and
//! prints the summary (text or `--json`). Exit code 1 if some error source
//! has no converged forward kinematics at all.

use super::progress::bar;
use super::{print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::report::accuracy::{error_unit, write_accuracy_report, AccuracyRun};
use stewart_opt::tolerance::montecarlo::{MAX_DRAWS, MAX_EVALUATIONS};

/// Draws of the pilot that prices the Monte Carlo at start-up.
const PILOT_DRAWS: usize = 8;
use stewart_opt::tolerance::{
    first_order, monte_carlo, AccuracyFindings, AccuracyOptions, ErrorSource, FirstOrder,
    ToleranceError, ToleranceProblem,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Tolerance problem file (TOML).
    pub problem: PathBuf,
    /// Number of Monte Carlo draws (default: the problem's `draws`; at most 10000000).
    #[arg(long)]
    pub draws: Option<usize>,
    /// RNG seed of the draws (default: the problem's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Report folder (default: reports/<platform name>/accuracy/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

fn failed(e: ToleranceError) -> CliError {
    match e {
        ToleranceError::File(_) => CliError::from(e),
        ToleranceError::Options(_) => CliError::Input(e.to_string()),
        other => CliError::Failed(other.to_string()),
    }
}

/// `x` with `d` decimals, or `—` when there is no value.
fn opt(x: Option<f64>, d: usize) -> String {
    x.map(|v| format!("{v:.d$}")).unwrap_or_else(|| "—".into())
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    // A file error keeps its file, line and field (the JSON error too).
    let problem = ToleranceProblem::from_file(&args.problem).map_err(CliError::from)?;
    let platform = &problem.platform;
    let unit = platform.units();
    let eu = error_unit(unit);
    let lf = unit.factor_to(eu);
    let draws = args.draws.unwrap_or(problem.draws);
    if !(1..=MAX_DRAWS).contains(&draws) {
        return Err(CliError::Input(format!(
            "--draws must be in 1..={MAX_DRAWS} (got {draws})"
        )));
    }
    let rng_seed = args.seed.unwrap_or(problem.rng_seed);
    let sets = problem.pose_sets();
    if sets.iter().all(|s| s.poses.is_empty()) {
        return Err(CliError::Input(format!(
            "{}: no commanded pose lies in the workspace",
            args.problem.display()
        )));
    }
    // The output folder is checked before any work (nothing is computed
    // for a report that could not be written).
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports")
            .join(platform.name())
            .join("accuracy")
    });
    let out = super::output_dir(&out, global)?;
    let model = AccurateModel::new(platform);
    let options = AccuracyOptions {
        draws,
        rng_seed,
        ..AccuracyOptions::default()
    };
    options.validate().map_err(failed)?;
    // The work by every factor, capped before any work and named as the
    // user set it: `--draws`, or the file's `draws` with its line.
    let poses: usize = sets.iter().map(|s| s.poses.len()).sum();
    stewart_opt::work::check_product(
        "forward kinematics solves",
        &[
            ("draws", draws as u64),
            ("commanded poses", poses as u64),
            ("", ErrorSource::EVERY.len() as u64),
        ],
        MAX_EVALUATIONS,
    )
    .map_err(|e| match args.draws {
        Some(_) => CliError::from(e),
        None => {
            let text = std::fs::read_to_string(&args.problem).unwrap_or_default();
            CliError::from(stewart_opt::work::located(e, &args.problem, &text))
        }
    })?;
    let estimate = stewart_opt::tolerance::accuracy_work(
        draws,
        sets.iter().map(|s| s.poses.len()).sum(),
        ErrorSource::EVERY.len(),
    );
    // beyond the cap the Monte Carlo refuses before any work (exit 2);
    // within it the count is priced by a pilot of the same work, timed now:
    // a few draws at the first pose, every error source
    let estimate = if estimate.units > MAX_EVALUATIONS {
        estimate
    } else {
        let first = sets.iter().find(|s| !s.poses.is_empty()).map(|s| {
            let mut one = s.clone();
            one.poses.truncate(1);
            one
        });
        let pilot_draws = draws.min(PILOT_DRAWS);
        let count = stewart_opt::work::Count::fixed(
            estimate.what.clone(),
            estimate.unit,
            estimate.units,
            estimate.detail.clone(),
        );
        let pilot_options = AccuracyOptions {
            draws: pilot_draws,
            ..options
        };
        let (estimate, _) = stewart_opt::work::timed(
            count,
            (pilot_draws * ErrorSource::EVERY.len()) as u64,
            || {
                first.map(|set| {
                    monte_carlo(
                        &model,
                        &problem.tolerances,
                        &[set],
                        &ErrorSource::EVERY,
                        &pilot_options,
                        &(),
                    )
                })
            },
        );
        super::announce(&estimate, global);
        estimate
    };
    let progress = bar(global.quiet, "accuracy");
    let mc = monte_carlo(
        &model,
        &problem.tolerances,
        &sets,
        &ErrorSource::EVERY,
        &options,
        &progress,
    )
    .map_err(failed)?;
    progress.finish_and_clear();
    let half_all = problem.tolerances.half_widths(ErrorSource::All);
    let first: Vec<Vec<FirstOrder>> = sets
        .iter()
        .map(|s| {
            s.poses
                .iter()
                .map(|p| first_order(&model, p, &half_all))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let findings = AccuracyFindings::new(platform, &sets, &mc, &first);

    let run = AccuracyRun {
        problem: &problem,
        sets: &sets,
        mc: &mc,
        first: &first,
        findings: &findings,
    };
    let dir = write_accuracy_report(&run, &out).map_err(|e| CliError::Failed(e.to_string()))?;

    let scaled = |m: &Option<[f64; 7]>, c: usize| {
        m.map(|m| if c < 4 { m[c] * lf } else { m[c].to_degrees() })
    };
    if global.json {
        let summary: Vec<_> = mc
            .sources
            .iter()
            .map(|s| {
                json!({
                    "source": s.source.name(),
                    "max_dl": scaled(&s.max_abs, 3),
                    "max_dx": scaled(&s.max_abs, 0), "max_dy": scaled(&s.max_abs, 1), "max_dz": scaled(&s.max_abs, 2),
                    "max_dR_deg": scaled(&s.max_abs, 4), "max_dP_deg": scaled(&s.max_abs, 5), "max_dY_deg": scaled(&s.max_abs, 6),
                    "evaluations": s.evaluations,
                    "failures": s.failures,
                    "failed_draws": s.failed_draws,
                    "empty_poses": s.empty_poses,
                    "first_failure": s.first_failure,
                })
            })
            .collect();
        print_json(&json!({
            "command": "accuracy",
            "platform": platform.name(),
            "units": unit.as_str(),
            "error_units": eu.as_str(),
            "draws": draws,
            "seed": rng_seed,
            "sets": sets.iter().map(|s| json!({"name": s.name, "kind": s.kind, "poses": s.poses.len(), "infeasible": s.infeasible})).collect::<Vec<_>>(),
            "sources": summary,
            "findings": findings,
            "report_dir": dir.display().to_string(),
            "estimate": estimate,
        }));
    } else {
        println!(
            "platform {} ({unit}), {draws} draws, seed {rng_seed}; poses: {}",
            platform.name(),
            sets.iter()
                .map(|s| format!("{} {} (+{} outside)", s.name, s.poses.len(), s.infeasible))
                .collect::<Vec<_>>()
                .join(", ")
        );
        println!(
            "{:<8} {:>12} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10} {:>8}",
            "source",
            "max dl",
            "max |dx|",
            "max |dy|",
            "max |dz|",
            "max |dR|",
            "max |dP|",
            "max |dY|",
            "failed"
        );
        for s in &mc.sources {
            let l = |c| format!("{:>9} {eu}", opt(scaled(&s.max_abs, c), 5));
            let a = |c| format!("{:>6} deg", opt(scaled(&s.max_abs, c), 4));
            println!(
                "{:<8} {} {} {} {} {} {} {} {:>8}",
                s.source.name(),
                l(3),
                l(0),
                l(1),
                l(2),
                a(4),
                a(5),
                a(6),
                format!("{}/{}", s.failures, s.evaluations)
            );
        }
        println!("report: {}", dir.display());
    }
    for s in mc.sources.iter().filter(|s| s.failures > 0) {
        eprintln!(
            "warning: {}: forward kinematics failed in {} of {} solves ({} of {draws} draws, {} poses without a converged draw); statistics are over the converged solves only{}",
            s.source.name(),
            s.failures,
            s.evaluations,
            s.failed_draws,
            s.empty_poses,
            s.first_failure
                .as_ref()
                .map(|f| format!("; first: draw {}, {} pose {}: {}", f.draw, f.set, f.pose, f.reason))
                .unwrap_or_default()
        );
    }
    if mc.some_source_empty() {
        let empty: Vec<&str> = mc
            .sources
            .iter()
            .filter(|s| !s.any_converged())
            .map(|s| s.source.name())
            .collect();
        return Err(CliError::Failed(format!(
            "no forward kinematics converged for source(s) {}: there is no statistic to report",
            empty.join(", ")
        )));
    }
    Ok(())
}

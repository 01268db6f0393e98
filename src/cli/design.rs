//! `stewart-opt design PROBLEM.toml`: the platform with the largest
//! workspace under the problem's bounds and constraints (issue 9), as a
//! platform file every command reads and a report for a design review.

mod task;

use super::progress::bar;
use super::{output_dir, print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::design::{
    check_sensitivity, optimise, platform_file_text, DesignProblem, DesignStatus, ScpOptions,
};
use stewart_opt::report::design::write_design_report;

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Design problem file (TOML).
    pub problem: PathBuf,
    /// Report folder (default: reports/<problem name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    // one file format per concept: a `[task]` table makes it a
    // prescribed-workspace synthesis problem
    let text = stewart_opt::input::read_text(&args.problem)?;
    if stewart_opt::design::is_task_file(&text) {
        return task::run(&args.problem, &args.out, global);
    }
    let problem = DesignProblem::from_toml_str(&text, &args.problem)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&problem.name));
    // Checked before any work: a bad path, or a folder with a user's files
    // (without --force), is refused here.
    let out = output_dir(&dir, global)?;
    let opts = ScpOptions::for_problem(&problem);
    let design_error = |e| match e {
        stewart_opt::design::DesignError::File(f) => CliError::File(f),
        stewart_opt::design::DesignError::EmptyStart { .. } => CliError::Input(format!(
            "{}: field `variables`: {e}",
            args.problem.display()
        )),
        other => CliError::Failed(other.to_string()),
    };
    // The work counted by every factor (starts × iterations × orientations
    // × rays) and capped, then estimated from a pilot of its first step.
    stewart_opt::design::check_design_work(&problem, &opts)
        .map_err(|c| stewart_opt::work::located(c.into(), &args.problem, &text))?;
    let estimate = stewart_opt::design::design_estimate(&problem, &opts).map_err(design_error)?;
    super::announce(&estimate, global);
    let progress = bar(global.quiet, "design (SCP iterations over all starts)");
    let result = optimise(&problem, &opts, 1e-3, &progress).map_err(design_error)?;
    progress.finish_and_clear();
    let mut result = result;
    if result.status != DesignStatus::Infeasible {
        // the largest multiplier checked by one re-solve with its bound relaxed
        result.sensitivity = check_sensitivity(&problem, &opts, result.optimum())
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    let text = platform_file_text(
        &result.platform,
        &format!("{}_design", problem.name),
        &format!(
            "Design optimum of {} (stewart-opt design), status {}.",
            args.problem.display(),
            result.status.as_str()
        ),
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    out.create().map_err(|e| CliError::Failed(e.to_string()))?;
    let design_file = dir.join("design.toml");
    // an infeasible result is no design: no platform file, a report that
    // says why, exit 1
    let infeasible = result.status == DesignStatus::Infeasible;
    if !infeasible {
        stewart_opt::report::write_atomic(&design_file, text.as_bytes())
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    write_design_report(
        &problem,
        &result,
        (!infeasible).then_some("design.toml"),
        &out,
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    // the trade-off front (`[objective] front`), every point with its own
    // status and design file, in the same report
    let front = match &problem.front {
        Some(_) => {
            let progress = bar(global.quiet, "trade-off front (one design per bound)");
            let f = stewart_opt::design::solve_front(&problem, &opts, 1e-3, &progress);
            progress.finish_and_clear();
            if let Some(f) = &f {
                stewart_opt::report::front::write_front_report(&problem, f, &out)
                    .map_err(|e| CliError::Failed(e.to_string()))?;
            }
            f
        }
        None => None,
    };
    let best = result.optimum();
    if infeasible {
        return Err(CliError::Failed(format!(
            "design {}: infeasible: no start ended with every constraint met (best: start {}, largest relative violation {:.3e}); no design file written; report: {}",
            problem.name,
            best.start_index,
            best.violation,
            dir.display()
        )));
    }
    let u = problem.platform.units().as_str();
    let values: serde_json::Map<String, serde_json::Value> = problem
        .variables
        .iter()
        .zip(&best.x)
        .map(|(v, x)| (v.var.name().to_string(), json!(x)))
        .collect();
    let gci = problem.kind == stewart_opt::design::ObjectiveKind::Gci;
    if global.json {
        let local: Vec<_> = result
            .local_optima
            .iter()
            .map(|l| {
                let vals: serde_json::Map<String, serde_json::Value> = problem
                    .variables
                    .iter()
                    .zip(&l.x)
                    .map(|(v, x)| (v.var.name().to_string(), json!(x)))
                    .collect();
                let mut j = json!({ "start": l.start_index, "variables": vals,
                        "volume": l.final_volume.volume, "volume_error": l.final_volume.volume_error,
                        "frozen_rule_volume": l.volume,
                        "stop": l.stop, "iterations": l.iterations, "violation": l.violation,
                        "dominated_by": l.dominated_by });
                if gci {
                    // the frozen rule's number is the objective's: the GCI
                    j["frozen_rule_volume"] = serde_json::Value::Null;
                    j["frozen_rule_gci"] = json!(l.volume);
                    j["gci"] = json!(l.final_volume.gci);
                    j["gci_error"] = json!(l.final_volume.gci_error);
                }
                j
            })
            .collect();
        let mut j = json!({
            "status": result.status,
            "units": u,
            "volume": result.volume.volume,
            "volume_error": result.volume.volume_error,
            "volume_status": result.volume.status,
            "start_volume": result.start_volume.volume,
            "variables": values,
            "iterations": best.iterations,
            "stop": best.stop,
            "active": best.active,
            "kkt": best.kkt,
            "stationarity": best.stationarity,
            "sensitivity": result.sensitivity,
            "local_optima": local,
            "design_file": (!infeasible).then(|| design_file.display().to_string()),
            "report_dir": dir.display().to_string(),
            "front": front.as_ref().map(|f| json!({
                "against": f.against,
                "points": f.points.iter().enumerate().map(|(k, p)| json!({
                    "value": p.value, "attained": p.attained, "status": p.status.as_str(),
                    "volume": p.volume, "volume_error": p.volume_error,
                    "dominated": p.dominated, "warm_start": p.warm,
                    "design_file": p.platform.as_ref().map(|_| dir.join(stewart_opt::report::front::front_design_file(k)).display().to_string()),
                })).collect::<Vec<_>>(),
            })),
            "estimate": estimate,
        });
        if gci {
            j["objective"] = json!(problem.kind);
            j["gci"] = json!(result.volume.gci);
            j["gci_error"] = json!(result.volume.gci_error);
            j["start_gci"] = json!(result.start_volume.gci);
            j["min_volume"] = json!(problem.min_volume);
        }
        print_json(&j);
        return Ok(());
    }
    println!(
        "design {}: status {} (stop {} after {} iterations)",
        problem.name,
        result.status.as_str(),
        best.stop.as_str(),
        best.iterations
    );
    println!(
        "volume: {:.6} ± {:.1e} {u}^3 (start {:.6} ± {:.1e} {u}^3)",
        result.volume.volume,
        result.volume.volume_error,
        result.start_volume.volume,
        result.start_volume.volume_error
    );
    if gci {
        let floor = problem.min_volume.unwrap_or(0.0);
        println!(
            "GCI: {:.6} ± {:.1e} (start {:.6}); volume floor {floor} {u}^3: {}",
            result.volume.gci.unwrap_or(0.0),
            result.volume.gci_error.unwrap_or(f64::INFINITY),
            result.start_volume.gci.unwrap_or(0.0),
            if result.volume.volume >= floor {
                "met"
            } else {
                "NOT met"
            }
        );
    }
    if result.volume.status != stewart_opt::workspace::VolumeStatus::Solved {
        println!(
            "volume status: {:?}: the volume's tolerance was not met (error {:.1e})",
            result.volume.status, result.volume.volume_error
        );
    }
    let (word, unit) = if gci {
        ("GCI", String::new())
    } else {
        ("volume", format!(" {u}^3"))
    };
    // What the status compares: the optimiser's objective (the frozen
    // rule) against the adaptive value of the same search at the result.
    let (adaptive, adaptive_error) = problem.kind.of(&best.final_volume);
    println!(
        "optimiser's frozen-rule {word} {:.6}{unit} ({} panels x {} azimuths) against the optimiser's adaptive {word} {:.6} ± {:.1e}{unit} at the result: difference {:.1e}{unit}, {} that stated error",
        best.volume,
        best.rule_panels,
        best.rule_azimuth,
        adaptive,
        adaptive_error,
        best.objective_error,
        if best.objective_error <= adaptive_error {
            "within"
        } else {
            "NOT within"
        }
    );
    println!(
        "nonsmooth stationarity: measure {:.1e} at epsilon {:.0e} (tolerance {:.0e}, {} samples)",
        best.stationarity.measure,
        best.stationarity.epsilon,
        best.stationarity.tolerance,
        best.stationarity.samples
    );
    for (v, x) in problem.variables.iter().zip(&best.x) {
        println!("  {:>8} = {x:.6}", v.var.name());
    }
    for a in &best.active {
        println!(
            "  binds: {} ({word} per unit relaxation {:.4})",
            a.name, a.multiplier
        );
    }
    if let Some(c) = &result.sensitivity {
        println!(
            "  check: {} relaxed by {:.4}: predicted {:+.4}, re-solve {:+.4} ± {:.1e}{unit} (warm re-solve: {} iterations, stop {})",
            c.name, c.relaxation, c.predicted, c.actual, c.actual_error, c.iterations, c.stop.as_str()
        );
    }
    let pruned = result
        .local_optima
        .iter()
        .filter(|l| l.dominated_by.is_some())
        .count();
    if pruned > 0 {
        println!(
            "local optima: {} ({pruned} stopped early: their checked {word} was clearly below another start's)",
            result.local_optima.len()
        );
    } else {
        println!("local optima: {}", result.local_optima.len());
    }
    if let Some(f) = &front {
        println!("trade-off front against {}:", f.against);
        for (k, p) in f.points.iter().enumerate() {
            println!(
                "  {:>2}. bound {}: {} volume {:.4} ± {:.1e} {u}^3{}{}",
                k + 1,
                p.value,
                p.status.as_str(),
                p.volume,
                p.volume_error,
                if p.dominated { " (dominated)" } else { "" },
                match &p.status {
                    stewart_opt::design::PointStatus::Failed(m) => format!(": {m}"),
                    _ => String::new(),
                }
            );
        }
    }
    println!("design file: {}", design_file.display());
    println!("report: {}", dir.display());
    Ok(())
}

//! `stewart-opt design TASK.toml` for a prescribed-workspace synthesis
//! problem (a design file with a `[task]` table): the smallest stroke or
//! base radius whose workspace holds the task region, as a platform file
//! every command reads and a report for a design review.
//!
//! Exit codes: 2 for a bad file (including a start design that does not
//! hold the task, and an optimum that only the lower bound decides), 1 when
//! no design in the variables' box reaches the task (a finding, proved by
//! the convex relaxation) or clarabel fails, 1 also when the result does
//! not pass its checks (status `verification_failed` / `interference`, with
//! the full report written).

use super::super::progress::bar;
use super::super::{output_dir, print_json, CliError, Global};
use serde_json::json;
use std::path::{Path, PathBuf};
use stewart_opt::design::{platform_file_text, synthesise, SynthesisError, TaskProblem};
use stewart_opt::design::{task::Minimise, SynthesisStatus};
use stewart_opt::report::task_box::write_task_box_report;

pub fn run(file: &Path, out: &Option<PathBuf>, global: Global) -> Result<(), CliError> {
    let problem = TaskProblem::from_file(file)?;
    let dir = out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&problem.name));
    let out = output_dir(&dir, global)?;
    // The work counted by every factor (iterations × task samples) and
    // capped, then estimated from a pilot iteration (issue 20).
    let text = stewart_opt::input::read_text(file)?;
    stewart_opt::design::synthesis::check_synthesis_work(&problem)
        .map_err(|c| stewart_opt::work::located(c.into(), file, &text))?;
    let estimate = stewart_opt::design::synthesis::synthesis_estimate(&problem);
    super::super::announce(&estimate, global);
    let progress = bar(global.quiet, "synthesis (convex-concave SOCP iterations)");
    let result = synthesise(&problem).map_err(|e| match e {
        SynthesisError::File(f) | SynthesisError::BadStart(f) | SynthesisError::Unbounded(f) => {
            CliError::File(f)
        }
        other => CliError::Failed(format!("{}: {other}", file.display())),
    })?;
    progress.finish_and_clear();
    let text = platform_file_text(
        &result.platform,
        &format!("{}_design", problem.name),
        &format!(
            "Prescribed-workspace synthesis of {} (stewart-opt design), status {}: {} = {}.",
            file.display(),
            result.status.as_str(),
            result.minimised,
            result.objective
        ),
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    out.create().map_err(|e| CliError::Failed(e.to_string()))?;
    let design_file = dir.join("design.toml");
    stewart_opt::report::write_atomic(&design_file, text.as_bytes())
        .map_err(|e| CliError::Failed(e.to_string()))?;
    write_task_box_report(&problem, &result, "design.toml", &out)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let u = problem.platform.units().as_str();
    let values: serde_json::Map<String, serde_json::Value> = result
        .names
        .iter()
        .zip(&result.values)
        .map(|(n, x)| (n.to_string(), json!(x)))
        .collect();
    let ok = matches!(
        result.status,
        SynthesisStatus::Solved | SynthesisStatus::NotConverged
    );
    if global.json {
        print_json(&json!({
            "status": result.status,
            "problem": "task_box",
            "estimate": estimate,
            "minimise": match problem.minimise { Minimise::Stroke => "S", Minimise::BaseRadius => "Rb" },
            "units": u,
            "objective": result.objective,
            "start_objective": result.start_objective,
            "variables": values,
            "iterations": result.iterations,
            "converged": result.converged,
            "all_iterates_feasible": result.all_iterates_feasible,
            "history": result.history,
            "binding": result.binding,
            "verification": { "task": result.task_check, "grid": result.verify_check },
            "design_file": design_file.display().to_string(),
            "report_dir": dir.display().to_string(),
        }));
    } else {
        println!(
            "synthesis {}: status {} after {} iteration(s){}",
            problem.name,
            result.status.as_str(),
            result.iterations,
            if result.converged {
                ""
            } else {
                " (not converged)"
            }
        );
        println!(
            "minimum {} = {:.6} {u} (start {:.6} {u})",
            result.minimised, result.objective, result.start_objective
        );
        for (n, x) in result.names.iter().zip(&result.values) {
            println!("  {n:>3} = {x:.6}");
        }
        for b in result.binding.iter().take(8) {
            println!(
                "  binds: {}{} (multiplier {:.4}, {})",
                b.name,
                b.at.as_ref()
                    .map(|a| format!(" at {a}"))
                    .unwrap_or_default(),
                b.multiplier,
                b.unit
            );
        }
        for (name, v) in [
            ("task samples", &result.task_check),
            ("finer grid", &result.verify_check),
        ] {
            println!(
                "verification ({name}): {} poses, {} failing, smallest relative margin {:.3e} ({})",
                v.poses, v.failing, v.min_relative_margin, v.worst
            );
        }
        if let Some(m) = result.task_check.min_interference_margin {
            println!(
                "interference at the task samples: {} failing, smallest relative margin {m:.4}",
                result.task_check.interference_failing
            );
        }
        println!("design file: {}", design_file.display());
        println!("report: {}", dir.display());
    }
    if !ok {
        return Err(CliError::Failed(format!(
            "{}: the result has status {}: see the report in {}",
            file.display(),
            result.status.as_str(),
            dir.display()
        )));
    }
    Ok(())
}

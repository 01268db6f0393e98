//! The trade-off front's part of a design report (issue 18 item 5): the
//! Pareto front as a figure (volume over the bound, stated errors as bars,
//! dominated points apart), its table as CSV and JSON, and one design file
//! per point (`design_front_<k>.toml`, readable by every command).

use super::svg::{Mark, Plot, Series};
use super::{OutputDir, Report, ReportError};
use crate::design::front::{Front, FrontAgainst};
use crate::design::{platform_file_text, DesignProblem};
use serde_json::json;
use std::path::PathBuf;

/// The design file of point `k` (0-based) of a front.
pub fn front_design_file(k: usize) -> String {
    format!("design_front_{}.toml", k + 1)
}

/// Write the front's section ("front") of the report in `out`.
pub fn write_front_report(
    problem: &DesignProblem,
    front: &Front,
    out: &OutputDir,
) -> Result<PathBuf, ReportError> {
    let u = problem.platform.units().as_str();
    let against = problem
        .front
        .as_ref()
        .map_or(FrontAgainst::MinInverseCondition, |f| f.against);
    let (quantity, axis) = match against {
        FrontAgainst::MinInverseCondition => (
            "the conditioning bound min_inverse_condition (κ⁻¹ ≥ ε at every pose counted)",
            "bound ε on κ⁻¹ (min_inverse_condition)".to_string(),
        ),
        FrontAgainst::Variable(v) => (
            if v.name() == "S" {
                "the stroke budget S ≤ ε"
            } else {
                "the footprint budget Rb ≤ ε"
            },
            format!("{} at the optimum ({u})", v.name()),
        ),
    };
    let mut rep = Report::in_dir(out, "front", "Trade-off front (ε-constraint family)")?;
    let mut t = format!(
        "**The trade-off front.** The design problem re-solved for each bound ε of {quantity}, in ascending order; \
         the first point by the problem's {} start(s), every later one warm-started from the previous point's optimum (one start). \
         Each point's volume is the adaptive volume of its optimum with its stated error; a point is **dominated** when another \
         is at least as good in the bound's quantity ({}) and has a larger volume beyond both stated errors.\n\n",
        problem.solver.starts,
        if against.larger_is_better() {
            "a larger ε"
        } else {
            "the budget actually used, no larger"
        }
    );
    t.push_str(&format!(
        "| k | ε | attained | status | volume ({u}³) | ± | dominated | start | design file |\n|---|---|---|---|---|---|---|---|---|\n"
    ));
    let mut rows = Vec::new();
    let mut json_points = Vec::new();
    for (k, p) in front.points.iter().enumerate() {
        let file = p.platform.as_ref().map(|_| front_design_file(k));
        if let Some(pl) = &p.platform {
            let text = platform_file_text(
                pl,
                &format!("{}_front_{}", problem.name, k + 1),
                &format!(
                    "Trade-off front point {} of {} (stewart-opt design): {} bound {}, status {}.",
                    k + 1,
                    problem.name,
                    front.against,
                    p.value,
                    p.status.as_str()
                ),
            )
            .map_err(|e| ReportError::Data(e.to_string()))?;
            rep.file(
                &front_design_file(k),
                text.as_bytes(),
                &format!("platform file of front point {} (ε = {})", k + 1, p.value),
            )?;
        }
        let status = match &p.status {
            crate::design::PointStatus::Failed(m) => format!("failed: {m}"),
            s => s.as_str().to_string(),
        };
        t.push_str(&format!(
            "| {} | {} | {:.6} | {} | {:.4} | {:.1e} | {} | {} | {} |\n",
            k + 1,
            p.value,
            p.attained,
            status,
            p.volume,
            p.volume_error,
            if p.dominated { "yes" } else { "no" },
            if p.warm { "warm" } else { "multistart" },
            file.clone().unwrap_or_else(|| "—".into())
        ));
        let mut row = vec![
            (k + 1).to_string(),
            format!("{}", p.value),
            format!("{}", p.attained),
            p.status.as_str().to_string(),
            format!("{}", p.volume),
            format!("{}", p.volume_error),
            p.dominated.to_string(),
            p.warm.to_string(),
            p.iterations.to_string(),
            file.clone().unwrap_or_default(),
        ];
        for j in 0..problem.variables.len() {
            row.push(p.x.get(j).map(|x| format!("{x}")).unwrap_or_default());
        }
        rows.push(row);
        let vars: serde_json::Map<String, serde_json::Value> = problem
            .variables
            .iter()
            .zip(&p.x)
            .map(|(v, x)| (v.var.name().to_string(), json!(x)))
            .collect();
        json_points.push(json!({
            "k": k + 1,
            "value": p.value,
            "attained": p.attained,
            "status": p.status.as_str(),
            "message": match &p.status { crate::design::PointStatus::Failed(m) => Some(m.clone()), _ => None },
            "volume": p.volume,
            "volume_error": p.volume_error,
            "dominated": p.dominated,
            "warm_start": p.warm,
            "iterations": p.iterations,
            "variables": vars,
            "design_file": file,
        }));
    }
    let failed = front
        .points
        .iter()
        .filter(|p| !p.status.has_design())
        .count();
    if failed > 0 {
        t.push_str(&format!(
            "\n{failed} of {} point(s) have no design (status above); they are left out of the figure.\n",
            front.points.len()
        ));
    }
    rep.text(&t);
    let mut header = vec![
        "k",
        "value",
        "attained",
        "status",
        "volume",
        "volume_error",
        "dominated",
        "warm_start",
        "iterations",
        "design_file",
    ];
    let names: Vec<&str> = problem.variables.iter().map(|v| v.var.name()).collect();
    header.extend(names.iter().copied());
    rep.csv(
        "front.csv",
        &header,
        rows,
        &format!("the front's table (volumes in {u}³, variables in file units)"),
    )?;
    rep.json(
        "front.json",
        &json!({ "against": front.against, "units": u, "points": json_points }),
        "the front's table as JSON",
    )?;
    let pick = |dominated: bool| -> (Vec<(f64, f64)>, Vec<f64>) {
        front
            .points
            .iter()
            .filter(|p| p.status.has_design() && p.dominated == dominated)
            .map(|p| ((p.attained, p.volume), p.volume_error))
            .unzip()
    };
    let (front_pts, front_err) = pick(false);
    let (dom_pts, dom_err) = pick(true);
    let mut plot = Plot::new(
        format!(
            "Trade-off front of {}: volume against {}",
            problem.name, front.against
        ),
        axis,
        format!("workspace volume ({u}³)"),
    )
    .linear_y();
    if !front_pts.is_empty() {
        plot = plot.with(
            Series::new("front (not dominated)", front_pts)
                .with_errors(front_err)
                .with_colour(0),
        );
    }
    if !dom_pts.is_empty() {
        plot = plot.with(
            Series::points("dominated", dom_pts)
                .with_errors(dom_err)
                .with_colour(3)
                .with_mark(Mark::Points),
        );
    }
    if !plot.series.is_empty() {
        rep.plot(
            "front.svg",
            &plot,
            "the Pareto front: each point's volume (bars: stated error) over the bound's quantity at its optimum",
        )?;
    }
    rep.finish(&format!("Design {}", problem.name), None)
}

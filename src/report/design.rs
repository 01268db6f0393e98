//! The design report (issue 9): the design table (start vs optimum), the
//! convergence of the SCP, XZ sections and XY slices of the start and of the
//! optimum overlaid, the multistart results, and a README written for a
//! design review.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::design::{scp::constraint_names, DesignProblem, DesignResult};
use crate::workspace::sections::{section, Plane};
use crate::workspace::{Design, LineOptions};
use std::path::PathBuf;

fn data<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Data(e.to_string())
}

/// Write the report of `result` into `out` (with `design.toml` beside it,
/// written by the caller).
pub fn write_design_report(
    problem: &DesignProblem,
    result: &DesignResult,
    design_file: &str,
    out: &super::OutputDir,
) -> Result<PathBuf, ReportError> {
    let u = problem.platform.units().as_str();
    let best = result.optimum();
    let mut rep = Report::in_dir(out, "design", "Design optimisation (stewart-opt design)")?;
    let start = Design::from_platform(&result.start_platform).map_err(data)?;
    let opt = Design::from_platform(&result.platform).map_err(data)?;
    let (v0, v1) = (&result.start_volume, &result.volume);
    let mut t = String::new();
    t.push_str(&format!(
        "**What was asked.** The largest workspace (mode `{}`, roll {:?}°, pitch {:?}°, yaw {:?}°, {} orientation(s)) of platform `{}` \
         over {} design variable(s) with {} linear constraint(s){}{}; {} start(s) of a trust-region SCP with clarabel subproblems.\n\n",
        serde_json::to_value(problem.objective.mode)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default(),
        problem.rpy.roll,
        problem.rpy.pitch,
        problem.rpy.yaw,
        problem.objective.rotations.len(),
        problem.platform.name(),
        problem.variables.len(),
        problem.linear.len(),
        problem.joint_gap.map(|g| format!(", joint gap ≥ {g} {u}")).unwrap_or_default(),
        problem
            .min_inverse_condition
            .map(|g| format!(", inverse condition number ≥ {g} over the conditioning sample"))
            .unwrap_or_default(),
        result.local_optima.len()
    ));
    t.push_str(&format!(
        "**What was found.** Status `{}` (stop: `{}` after {} iterations). Volume **{:.5} ± {:.1e} {u}³** \
         against {:.5} ± {:.1e} {u}³ at the start ({:+.1}%). The platform file is [{design_file}]({design_file}).\n\n",
        result.status.as_str(),
        best.stop.as_str(),
        best.iterations,
        v1.volume,
        v1.volume_error,
        v0.volume,
        v0.volume_error,
        if v0.volume > 0.0 { 100.0 * (v1.volume / v0.volume - 1.0) } else { 0.0 }
    ));
    if !best.stop.converged() {
        t.push_str(
            "**Not a certified optimum.** The trust region shrank until no step improved the merit: the volume has a kink \
             at this design (the binding constraint changes there; e.g. at zero rotation the base and plate cones of a leg \
             coincide when `tilt_b = tilt_p`), where the first-order conditions of a smooth problem do not apply. \
             The design is feasible and the best found; the stationarity residual below is large because of the kink.\n\n",
        );
    }
    t.push_str("| variable | min | max | start | optimum |\n|---|---|---|---|---|\n");
    for v in &problem.variables {
        t.push_str(&format!(
            "| {} | {} | {} | {:.4} | {:.4} |\n",
            v.var.name(),
            v.min,
            v.max,
            start.get(v.var),
            opt.get(v.var)
        ));
    }
    t.push_str("\n**What binds, and what a unit more of each budget is worth** (volume gained per unit relaxation of the bound, from the multipliers of the last subproblem):\n\n");
    if best.active.is_empty() {
        t.push_str("nothing binds: the optimum is interior.\n");
    } else {
        t.push_str(&format!(
            "| bound or constraint | d V / d bound ({u}³ per unit) |\n|---|---|\n"
        ));
        for a in &best.active {
            t.push_str(&format!("| {} | {:.4} |\n", a.name, a.multiplier));
        }
    }
    t.push_str(&format!(
        "\nFirst-order check at the optimum (scaled variables, relative volume): stationarity {:.1e}, complementarity {:.1e}, smallest multiplier {:.1e}.\n",
        best.kkt.stationarity, best.kkt.complementarity, best.kkt.min_multiplier
    ));
    t.push_str("\n**Multistart.** Every start's local optimum:\n\n| start | stop | iterations | fixed-rule volume | violation | values |\n|---|---|---|---|---|---|\n");
    for l in &result.local_optima {
        t.push_str(&format!(
            "| {} | {} | {} | {:.5} | {:.1e} | {} |\n",
            l.start_index,
            l.stop.as_str(),
            l.iterations,
            l.volume,
            l.violation,
            problem
                .variables
                .iter()
                .zip(&l.x)
                .map(|(v, x)| format!("{} = {x:.4}", v.var.name()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let names = constraint_names(problem);
    if !names.is_empty() {
        t.push_str(&format!("\nNonlinear constraints: {}.\n", names.join(", ")));
    }
    rep.text(&t);
    // convergence
    let h = &best.history;
    let pts = |f: &dyn Fn(&crate::design::Iteration) -> f64| {
        h.iter()
            .map(|i| (i.iteration as f64, f(i)))
            .collect::<Vec<_>>()
    };
    rep.plot(
        "convergence_volume.svg",
        &Plot::new(
            "SCP: fixed-rule volume per iteration (best start)",
            "iteration",
            format!("volume ({u}³)"),
        )
        .with(Series::new("volume", pts(&|i| i.volume))),
        "volume of the iterate per SCP iteration (best start)",
    )?;
    rep.plot(
        "convergence_radius.svg",
        &Plot::new("SCP: trust radius and constraint violation", "iteration", "scaled units")
            .with(Series::new("trust radius", pts(&|i| i.radius)))
            .with(Series::new("max relative violation", pts(&|i| i.violation))),
        "trust radius (scaled variables) and the largest relative constraint violation per iteration",
    )?;
    rep.csv(
        "convergence.csv",
        &[
            "iteration",
            "volume",
            "radius",
            "violation",
            "ratio",
            "accepted",
        ],
        h.iter().map(|i| {
            vec![
                i.iteration.to_string(),
                i.volume.to_string(),
                i.radius.to_string(),
                i.violation.to_string(),
                i.ratio.to_string(),
                i.accepted.to_string(),
            ]
        }),
        "the SCP history of the best start",
    )?;
    // sections of start and optimum overlaid
    let line = LineOptions::default();
    let zc = 0.5 * (v1.z_min + v1.z_max);
    for (file, plane, title, xl, yl) in [
        (
            "section_xz.svg",
            Plane::Xz(v1.centre[1]),
            "XZ section through the optimum's centre",
            "x",
            "z",
        ),
        (
            "slice_xy.svg",
            Plane::Xy(zc),
            "XY slice at the optimum's mid-height",
            "x",
            "y",
        ),
    ] {
        let mut plot = Plot::new(title, format!("{xl} ({u})"), format!("{yl} ({u})"));
        plot.equal_aspect = true;
        for (k, (name, p)) in [
            ("start", &result.start_platform),
            ("optimum", &result.platform),
        ]
        .into_iter()
        .enumerate()
        {
            let (pts, _) = section(p, &problem.objective, plane, 120, &line).map_err(data)?;
            plot = plot.with(
                Series::new(name, pts.iter().map(|q| (q.a, q.b)).collect())
                    .with_mark(Mark::Points)
                    .with_colour(k),
            );
        }
        rep.plot(
            file,
            &plot,
            &format!("{title}: boundary points of the start and of the optimum"),
        )?;
    }
    rep.json(
        "design.json",
        &serde_json::to_value(result).map_err(data)?,
        "the full result: every local optimum, multipliers, KKT residuals, volumes",
    )?;
    rep.finish(&format!("Design {}", problem.name), None)
}

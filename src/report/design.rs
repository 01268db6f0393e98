//! The design report (issue 9): the design table (start vs optimum), the
//! convergence of the SCP, XZ sections and XY slices of the start and of the
//! optimum overlaid, the multistart results, and a README written for a
//! design review.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::design::{scp::constraint_names, DesignProblem, DesignResult};
use crate::workspace::sections::{section, Plane};
use crate::workspace::{Design, DesignVar, LineOptions};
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
    let st = &best.stationarity;
    let weights_text = {
        let idx = |v: DesignVar| problem.variables.iter().position(|x| x.var == v);
        let side = |f: &dyn Fn(&Vec<f64>) -> bool| -> f64 {
            st.points
                .iter()
                .zip(&st.weights)
                .filter(|(x, _)| f(x))
                .map(|(_, w)| w)
                .sum()
        };
        let mut w: Vec<(f64, &Vec<f64>)> = st.weights.iter().copied().zip(&st.points).collect();
        w.sort_by(|a, b| b.0.total_cmp(&a.0));
        let top: Vec<String> = w
            .iter()
            .take(3)
            .map(|(w, x)| {
                format!(
                    "{w:.3} at ({})",
                    x.iter()
                        .map(|v| format!("{v:.5}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        let ridge = match (idx(DesignVar::TiltB), idx(DesignVar::TiltP)) {
            (Some(b), Some(p)) => format!(
                "total weight {:.2} on the points with `tilt_b > tilt_p` and {:.2} on those with `tilt_b < tilt_p` (both sides of the ridge); ",
                side(&|x| x[b] > x[p]),
                side(&|x| x[b] < x[p])
            ),
            _ => String::new(),
        };
        format!(
            "{ridge}{} of the {} gradients carry a weight ≥ 0.01; the largest: {}",
            w.iter().filter(|(w, _)| *w >= 0.01).count(),
            st.weights.len(),
            top.join("; ")
        )
    };
    let measure_text = format!(
        "the min-norm element of the convex hull of the volume gradients at the design and at {} further points of the ball of radius ε = {:.0e} about it (scaled variables; points sampled there and earlier bundle points inside it), plus the cone of the constraints and bounds active in that ball, has norm {:.1e} (tolerance {:.0e})",
        st.samples, st.epsilon, st.measure, st.tolerance
    );
    match best.stop {
        crate::design::StopReason::NonsmoothStationary => t.push_str(&format!(
            "**Certified by the nonsmooth first-order test (gradient sampling).** The volume has a kink at this design \
             (the binding constraint changes there; e.g. at zero rotation the base and plate cones of a leg coincide when \
             `tilt_b = tilt_p`), so the smooth trust region collapsed and the run continued with bundle steps on the \
             sampled gradients (the kink's pieces). It stopped on Clarke ε-stationarity: {measure_text}. \
             The convex weights: {weights_text}. The smooth stationarity residual below is large because \
             the gradient jumps across the kink; it does not apply here. The multipliers below are those of the \
             certificate's constraint cone.\n\n"
        )),
        crate::design::StopReason::FirstOrderStep | crate::design::StopReason::FirstOrderGain => t.push_str(&format!(
            "**Certified by the smooth first-order test** (KKT residuals below). The nonsmooth test agrees: {measure_text}.\n\n"
        )),
        _ => t.push_str(&format!(
            "**Not a certified optimum.** Neither first-order test passed: the smooth stationarity residual is {:.1e} \
             (below) and, by gradient sampling, {measure_text}. The design is the best found.\n\n",
            best.kkt.stationarity
        )),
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
    t.push_str(&format!(
        "\n**What binds, and what a unit more of each budget is worth** (volume gained per unit relaxation of the bound, from the multipliers of {}):\n\n",
        if best.stop == crate::design::StopReason::NonsmoothStationary {
            "the nonsmooth certificate's constraint cone"
        } else {
            "the last subproblem"
        }
    ));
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
    t.push_str("\n**Multistart.** Every start's local optimum (the nonsmooth measure at its ε):\n\n| start | stop | iterations | fixed-rule volume | violation | nonsmooth measure (ε) | values |\n|---|---|---|---|---|---|---|\n");
    for l in &result.local_optima {
        t.push_str(&format!(
            "| {} | {} | {} | {:.5} | {:.1e} | {:.1e} ({:.0e}) | {} |\n",
            l.start_index,
            l.stop.as_str(),
            l.iterations,
            l.volume,
            l.violation,
            l.stationarity.measure,
            l.stationarity.epsilon,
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
    // two quantities, two panels; both span decades: log axes (a zero
    // violation, i.e. feasible, is not drawn on the log axis)
    rep.panels(
        "convergence_radius.svg",
        "SCP: trust radius and constraint violation (best start)",
        &[
            Plot::new("trust radius", "iteration", "trust radius (scaled variables)")
                .log_y()
                .with(Series::new("trust radius", pts(&|i| i.radius))),
            Plot::new(
                "largest relative constraint violation (0 = feasible, not drawn)",
                "iteration",
                "violation (relative to the limit)",
            )
            .log_y()
            .with(Series::points("max relative violation", pts(&|i| i.violation))),
        ],
        "trust radius (scaled variables) and the largest relative constraint violation per iteration, each on its own log axis",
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
            "step",
            "epsilon",
            "measure",
        ],
        h.iter().map(|i| {
            vec![
                i.iteration.to_string(),
                i.volume.to_string(),
                i.radius.to_string(),
                i.violation.to_string(),
                i.ratio.to_string(),
                i.accepted.to_string(),
                i.step.as_str().to_string(),
                i.epsilon.to_string(),
                i.measure.map(|m| m.to_string()).unwrap_or_default(),
            ]
        }),
        "the SCP history of the best start (step: smooth, bundle, shrink_epsilon, certify; the nonsmooth measure where sampled)",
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
        "the full result: every local optimum, multipliers, KKT residuals, the nonsmooth stationarity certificate, volumes",
    )?;
    rep.finish(&format!("Design {}", problem.name), None)
}

//! The prescribed-workspace synthesis report (issue 9): what was asked (the
//! task region), what was found (the smallest stroke or base radius), which
//! constraints and poses bind with their multipliers, the convergence of the
//! convex–concave iteration, the dense verification, an XZ section of the
//! start's and the result's workspace with the task box, and the data.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::design::synthesis::SynthesisResult;
use crate::design::TaskProblem;
use crate::workspace::orientation::{OrientationSet, SetMode};
use crate::workspace::sections::{section, Plane};
use crate::workspace::LineOptions;
use std::path::PathBuf;

fn data<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Data(e.to_string())
}

fn check_line(name: &str, v: &crate::design::synthesis::Verification) -> String {
    format!(
        "| {name} | {} | {} | {:.3e} | {} |\n",
        v.poses, v.failing, v.min_relative_margin, v.worst
    )
}

/// Write the report of `result` into `out` (with `design.toml` beside it,
/// written by the caller).
pub fn write_task_box_report(
    problem: &TaskProblem,
    result: &SynthesisResult,
    design_file: &str,
    out: &super::OutputDir,
) -> Result<PathBuf, ReportError> {
    let u = problem.platform.units().as_str();
    let t = &problem.task;
    let mut rep = Report::in_dir(
        out,
        "task_box",
        "Prescribed-workspace synthesis (stewart-opt design)",
    )?;
    let mut s = String::new();
    let mounting = match problem.platform.mounting() {
        crate::platform::MountingKind::Normal => "normal to the plates (eq. 2.5)",
        crate::platform::MountingKind::Nominal => {
            "nominal (eq. 2.6) at the start design, frozen: they do not follow the radii"
        }
        crate::platform::MountingKind::Explicit => "explicit, as in the platform file",
    };
    s.push_str(&format!(
        "**What was asked.** The smallest **{}** such that every pose of the task region lies in the workspace of platform `{}`: \
         positions x ∈ {:?}, y ∈ {:?}, z ∈ {:?} {u} sampled {:?} per axis, times roll ∈ {:?}°, pitch ∈ {:?}°, yaw ∈ {:?}° sampled {} per axis \
         (**{} task samples**, every orientation required at every position). Free: {}; fixed: the joint angles, the joint-angle limits, D, \
         C = Lmin − S = {} {u} (eqs. 2.16–2.17) and the socket directions ({mounting}). {} linear constraint(s){}.\n\n",
        result.minimised,
        problem.platform.name(),
        t.ranges[0],
        t.ranges[1],
        t.ranges[2],
        t.points,
        t.rpy.roll,
        t.rpy.pitch,
        t.rpy.yaw,
        t.samples,
        result.task_check.poses,
        problem
            .variables
            .iter()
            .map(|v| format!("{} ∈ [{}, {}]", v.var.name(), v.min, v.max))
            .collect::<Vec<_>>()
            .join(", "),
        problem.start.constant(),
        problem.linear.len(),
        problem
            .joint_gap
            .map(|g| format!(", joint gap ≥ {g} {u}"))
            .unwrap_or_default()
    ));
    s.push_str(&format!(
        "**How.** For fixed sample poses the leg vectors are affine in the radii, so `Lmax` and the joint angles are second-order cones \
         and `Lmin` (not convex) is replaced by its supporting half-space at the current leg directions; the sequence of \
         clarabel SOCPs (convex–concave) keeps every iterate feasible. Interference is not convex and is checked on the result.\n\n\
         **What was found.** Status **`{}`** after {} iteration(s) ({}). {} = **{:.6} {u}** against {:.6} {u} at the start; every iterate \
         feasible at every sample: **{}**. The platform file is [{design_file}]({design_file}).\n\n",
        result.status.as_str(),
        result.iterations,
        if result.converged {
            "objective change below the tolerance"
        } else {
            "iteration limit, objective still moving"
        },
        result.minimised,
        result.objective,
        result.start_objective,
        if result.all_iterates_feasible {
            "yes"
        } else {
            "no"
        }
    ));
    s.push_str("| variable | min | max | start | result |\n|---|---|---|---|---|\n");
    for (k, v) in problem.variables.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} | {} | {:.6} | {:.6} |\n",
            v.var.name(),
            v.min,
            v.max,
            result.start_values[k],
            result.values[k]
        ));
    }
    let lim = &result.platform.limits();
    s.push_str(&format!(
        "\nResult limits: Lmin = {:.6} {u}, Lmax = {:.6} {u}.\n",
        lim.l_min, lim.l_max
    ));
    s.push_str(&format!(
        "\n**What binds** ({} constraint(s) with a multiplier above 1e-6 in the last subproblem; the multiplier is how much {} falls per unit relaxation):\n\n",
        result.binding.len(),
        result.minimised
    ));
    if result.binding.is_empty() {
        s.push_str("nothing binds.\n");
    } else {
        s.push_str("| constraint | task sample | multiplier | per |\n|---|---|---|---|\n");
        for b in result.binding.iter().take(20) {
            s.push_str(&format!(
                "| {} | {} | {:.5} | {} |\n",
                b.name,
                match (&b.pose, &b.at) {
                    (Some(k), Some(a)) => format!("{} {a}", k + 1),
                    _ => "–".into(),
                },
                b.multiplier,
                b.unit
            ));
        }
        if result.binding.len() > 20 {
            s.push_str(&format!(
                "\n(and {} more in `binding.csv`)\n",
                result.binding.len() - 20
            ));
        }
    }
    s.push_str(
        "\n**Verification** with the project's constraint checker (the one `check` uses), leg lengths and joint angles; \
         relative margins as in `check` (lengths per stroke, angles per limit):\n\n\
         | poses | checked | failing | smallest relative margin | where |\n|---|---|---|---|---|\n",
    );
    s.push_str(&check_line("task samples", &result.task_check));
    s.push_str(&check_line(
        &format!(
            "finer grid {:?} x {} per angle",
            problem.verify.points, problem.verify.samples
        ),
        &result.verify_check,
    ));
    match result.task_check.min_interference_margin {
        Some(m) => s.push_str(&format!(
            "\nInterference (eq. 2.7, leg–leg distance ≥ D = {} {u}) at the task samples: {} failing, smallest relative margin {m:.4}; \
             on the finer grid: {} failing.\n",
            lim.link_diameter,
            result.task_check.interference_failing,
            result.verify_check.interference_failing
        )),
        None => s.push_str("\nD = 0: no interference check.\n"),
    }
    if result.almost_solved > 0 {
        s.push_str(&format!(
            "\n{} subproblem(s) were solved by clarabel only to `AlmostSolved`.\n",
            result.almost_solved
        ));
    }
    rep.text(&s);
    // convergence
    let h = &result.history;
    let mut pts = vec![(0.0, result.start_objective)];
    pts.extend(h.iter().map(|i| (i.iteration as f64, i.objective)));
    rep.plot(
        "objective.svg",
        &Plot::new(
            format!("{} per convex-concave iteration", result.minimised),
            "iteration",
            format!("{} ({u})", result.minimised),
        )
        .with(Series::new(result.minimised, pts)),
        "the objective per iteration (0 = the start)",
    )?;
    let mut head = vec!["iteration".to_string(), "objective".into()];
    head.extend(result.names.iter().map(|n| n.to_string()));
    head.extend([
        "clarabel_status".into(),
        "clarabel_iterations".into(),
        "min_relative_margin".into(),
        "feasible".into(),
    ]);
    let head_ref: Vec<&str> = head.iter().map(String::as_str).collect();
    rep.csv(
        "iterations.csv",
        &head_ref,
        h.iter().map(|i| {
            let mut r = vec![i.iteration.to_string(), i.objective.to_string()];
            r.extend(i.values.iter().map(|x| x.to_string()));
            r.extend([
                i.clarabel_status.to_string(),
                i.clarabel_iterations.to_string(),
                i.min_relative_margin.to_string(),
                i.feasible.to_string(),
            ]);
            r
        }),
        "every iteration: objective, variables, clarabel status, smallest margin at the samples",
    )?;
    rep.csv(
        "binding.csv",
        &["constraint", "task_sample", "pose", "multiplier", "per"],
        result.binding.iter().map(|b| {
            vec![
                b.name.clone(),
                b.pose.map(|k| (k + 1).to_string()).unwrap_or_default(),
                b.at.clone().unwrap_or_default(),
                b.multiplier.to_string(),
                b.unit.clone(),
            ]
        }),
        "every constraint with a non-zero multiplier",
    )?;
    // XZ section through the task centre, with the task box
    let set = OrientationSet::sampled_box(&t.rpy, t.samples, SetMode::All);
    let y0 = 0.5 * (t.ranges[1][0] + t.ranges[1][1]);
    let line = LineOptions::default();
    let mut plot = Plot::new(
        format!("XZ section at y = {y0} (all task orientations)"),
        format!("x ({u})"),
        format!("z ({u})"),
    );
    plot.equal_aspect = true;
    for (k, (name, p)) in [
        ("start", &result.start_platform),
        ("result", &result.platform),
    ]
    .into_iter()
    .enumerate()
    {
        let (pts, _) = section(p, &set, Plane::Xz(y0), 120, &line).map_err(data)?;
        plot = plot.with(
            Series::new(
                format!("{name} workspace boundary"),
                pts.iter().map(|q| (q.a, q.b)).collect(),
            )
            .with_mark(Mark::Points)
            .with_colour(k),
        );
    }
    let [x, _, z] = t.ranges;
    plot = plot.with(
        Series::new(
            "task box",
            vec![
                (x[0], z[0]),
                (x[1], z[0]),
                (x[1], z[1]),
                (x[0], z[1]),
                (x[0], z[0]),
            ],
        )
        .with_mark(Mark::Line)
        .with_colour(3),
    );
    rep.plot(
        "section_xz.svg",
        &plot,
        "XZ section of the workspace (every task orientation) of the start and of the result, with the task box",
    )?;
    rep.json(
        "result.json",
        &serde_json::to_value(result).map_err(data)?,
        "the full result: history, binding constraints with multipliers, verification",
    )?;
    rep.finish(&format!("Synthesis {}", problem.name), None)
}

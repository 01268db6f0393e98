//! The design report (issues 9, 18): the design table (start vs optimum),
//! what binds (each constraint's margin at the optimum's own centre), the
//! convergence of the SCP on the same volume as the headline, XZ sections
//! and XY slices of the start and of the optimum overlaid, the joint layouts
//! and the inverse condition number over a slice (figures of
//! [`super::design_figures`]), the multistart results ranked by adaptive
//! volume, and a README written for a design review.

use super::design_figures::{condition_map, condition_plot, layout_plots};
use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::design::{scp::constraint_names, DesignProblem, DesignResult, ObjectiveKind};
use crate::workspace::sections::{section, Plane};
use crate::workspace::{volume, Design, DesignVar, VolumeOptions};
use std::path::PathBuf;

fn data<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Data(e.to_string())
}

/// Write the report of `result` into `out` (with the platform file
/// `design_file` beside it, written by the caller; `None` for an infeasible
/// result, which has none).
pub fn write_design_report(
    problem: &DesignProblem,
    result: &DesignResult,
    design_file: Option<&str>,
    out: &super::OutputDir,
) -> Result<PathBuf, ReportError> {
    let u = problem.platform.units().as_str();
    let best = result.optimum();
    let mut rep = Report::in_dir(out, "design", "Design optimisation (stewart-opt design)")?;
    let start = Design::from_platform(&result.start_platform).map_err(data)?;
    let opt = Design::from_platform(&result.platform).map_err(data)?;
    let (v0, v1) = (&result.start_volume, &result.volume);
    let gci = problem.kind == ObjectiveKind::Gci;
    // the objective's word in tables and figures: `volume` or `GCI`
    let obj_word = if gci { "GCI" } else { "volume" };
    let obj_unit = if gci {
        String::new()
    } else {
        format!(" {u}³")
    };
    let mut t = String::new();
    if gci {
        t.push_str(&format!(
            "**What was asked.** The largest **global conditioning index** (GCI, Gosselin–Angeles: the mean of 1/κ over the workspace, 1/κ as `ik` reports it) \
             with a volume floor: the workspace's volume at least `min_volume` = {} {u}³ (a nonlinear constraint with the volume's shape derivative as its gradient; \
             maximising the GCI alone would shrink the workspace toward its best-conditioned poses). The workspace is the one described next.\n\n",
            problem.min_volume.unwrap_or(0.0)
        ));
    }
    t.push_str(&format!(
        "{}(mode `{}`, roll {:?}°, pitch {:?}°, yaw {:?}°, {} orientation(s)) of platform `{}` \
         over {} design variable(s) with {} linear constraint(s){}{}; {} start(s) of a trust-region SCP with clarabel subproblems.\n\n",
        if gci {
            "**The workspace.** The workspace "
        } else {
            "**What was asked.** The largest workspace "
        },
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
            .map(|g| format!(", inverse condition number ≥ {g} at every pose counted (the volume is that of the **well-conditioned workspace**: the bound is found along every ray by a certified root search for every reported volume, by a cheaper sampled search inside the optimiser's iterations, and enters the shape-derivative gradient)"))
            .unwrap_or_default()
            + &problem
            .sample_inverse_condition
            .map(|g| format!(", inverse condition number ≥ {g} over the conditioning sample (the centre of the workspace and 14 points half-way to its boundary, per orientation; checked again about the result's own centre before a status is given)"))
            .unwrap_or_default(),
        result.local_optima.len()
    ));
    let file_text = match design_file {
        Some(f) => format!("The platform file is [{f}]({f})."),
        None => "**No start met every constraint: no platform file was written.**".to_string(),
    };
    t.push_str(&format!(
        "**What was found.** Status `{}` (stop: `{}` after {} iterations). Volume{} **{:.5} ± {:.1e} {u}³** (adaptive quadrature, `{}`) \
         against {:.5} ± {:.1e} {u}³ at the start ({:+.1}%). {file_text}\n\n",
        result.status.as_str(),
        best.stop.as_str(),
        best.iterations,
        problem
            .min_inverse_condition
            .map(|c| format!(" of the well-conditioned workspace (every pose counted has 1/κ ≥ {c})"))
            .unwrap_or_default(),
        v1.volume,
        v1.volume_error,
        serde_json::to_value(v1.status)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default(),
        v0.volume,
        v0.volume_error,
        if v0.volume > 0.0 { 100.0 * (v1.volume / v0.volume - 1.0) } else { 0.0 }
    ));
    let ((g1, e1), (g0, e0)) = (problem.kind.of(v1), problem.kind.of(v0));
    let frozen_gap = (best.volume - g1).abs();
    let agrees = frozen_gap <= e1;
    if gci {
        let floor = problem.min_volume.unwrap_or(0.0);
        t.push_str(&format!(
            "**The objective.** GCI **{g1:.5} ± {e1:.1e}** (adaptive quadrature, the same rays as the volume) against {g0:.5} ± {e0:.1e} at the start ({:+.1}%). \
             Volume floor {floor} {u}³: the reported volume {:.5} ± {:.1e} {u}³ {}.\n\n\
             **The optimised quantity is the reported one.** The SCP maximises the GCI on a frozen rule (fixed centre, uniform nodes; the volume floor on the same \
             rule, held with a margin of {} volume tolerances so that the adaptive volume meets it); before it accepts a first-order stop it computes the adaptive \
             GCI and volume of the design itself and refines the rule until both agree within their stated errors. At the optimum the frozen rule ({} panels × {} \
             azimuths, refined {} time(s)) gives GCI {:.5}: {} by {frozen_gap:.1e} (stated error {e1:.1e}). Starts are ranked by their adaptive GCIs.\n\n",
            if g0 > 0.0 { 100.0 * (g1 / g0 - 1.0) } else { 0.0 },
            v1.volume,
            v1.volume_error,
            if v1.volume >= floor { "meets it" } else { "**does not meet it**" },
            crate::design::objective::FLOOR_MARGIN_TOLERANCES,
            best.rule_panels,
            best.rule_azimuth,
            best.refinements,
            best.volume,
            if agrees { "it agrees with the headline" } else { "**it still differs from the headline** (the checks ran out)" },
        ));
    } else {
        t.push_str(&format!(
        "**The optimised quantity is the reported one.** The SCP maximises the volume on a frozen rule (fixed centre, uniform nodes); \
         before it accepts a first-order stop it computes the adaptive volume of the design itself and refines the rule (twice the panels \
         and azimuths) until the two agree within the adaptive volume's stated error (and, with a `sample_inverse_condition` sample, renews \
         that sample about the design's own centre). At the optimum the frozen rule ({} panels × {} azimuths, refined {} time(s)) gives {:.5} {u}³: {} by {:.1e} {u}³ \
         (stated error {:.1e} {u}³). Starts are ranked by their adaptive volumes.\n\n",
        best.rule_panels,
        best.rule_azimuth,
        best.refinements,
        best.volume,
        if agrees { "it agrees with the headline" } else { "**it still differs from the headline** (the checks ran out)" },
        frozen_gap,
        v1.volume_error
    ));
    }
    if let Some(sv) = &result.sampled_volume {
        let gap = (sv.volume - v1.volume).abs();
        t.push_str(&format!(
            "**The conditioning bound in the iterations, and in the headline.** The certified search for `κ⁻¹ ≥ c` along a line costs \
             10–100× a plain volume, too much for the optimiser's hundreds of evaluations, so its iterations (frozen-rule volumes, gradients \
             and adaptive checks) use an uncertified sampled search (the sign of `σ_min − cσ_max` on nodes `Lmin/16` apart, each sign change \
             closed in to the root tolerance; two crossings closer than a node spacing can be missed). Every reported volume (headline, \
             start, front, sections, maps, GCI) uses the certified search. At the optimum the sampled search's adaptive volume is {:.5} {u}³ \
             against the certified {:.5} {u}³: a difference of {:.1e} {u}³, {} the stated error {:.1e} {u}³.\n\n",
            sv.volume,
            v1.volume,
            gap,
            if gap <= v1.volume_error { "within" } else { "**beyond** (so the status is not `solved`)" },
            v1.volume_error
        ));
    }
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
        "the min-norm element of the convex hull of the {obj_word} gradients at the design and at {} further points of the ball of radius ε = {:.0e} about it (scaled variables; points sampled there and earlier bundle points inside it), plus the cone of the constraints and bounds active in that ball, has norm {:.1e} (tolerance {:.0e})",
        st.samples, st.epsilon, st.measure, st.tolerance
    );
    match best.stop {
        crate::design::StopReason::NonsmoothStationary => t.push_str(&format!(
            "**Certified by the nonsmooth first-order test (gradient sampling).** The {obj_word} has a kink at this design \
             (the binding constraint changes there; e.g. at zero rotation the base and plate cones of a leg coincide when \
             `tilt_b = tilt_p`), so the smooth trust region collapsed and the run continued with bundle steps on the \
             sampled gradients (the kink's pieces). It stopped on Clarke ε-stationarity: {measure_text}. \
             The convex weights: {weights_text}. The smooth stationarity residual below is large because \
             the gradient jumps across the kink; it does not apply here. The multipliers below are those of the \
             certificate's constraint cone. A `nonsmooth_stationary` stop counts as `solved`: it certifies that no direction \
             within ε of the design (inside the constraints and bounds active there) increases the {obj_word} by more than the tolerance \
             per unit step, the nonsmooth form of the first-order conditions; it does not certify a global optimum (the multistart \
             table below is the evidence for that).\n\n"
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
        "\n**What binds, and what a unit more of each budget is worth** ({obj_word} gained per unit relaxation of the bound, from the multipliers of {}):\n\n",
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
            "| bound or constraint | d {} / d bound ({}per unit) |\n|---|---|\n",
            if gci { "GCI" } else { "V" },
            if gci {
                String::new()
            } else {
                format!("{u}³ ")
            }
        ));
        for a in &best.active {
            t.push_str(&format!("| {} | {:.4} |\n", a.name, a.multiplier));
        }
    }
    if let Some(c) = &result.sensitivity {
        t.push_str(&format!(
            "\n**The largest predicted gain checked by a re-solve.** `{}` relaxed by {:.4} (1 % of its scale): the multiplier predicts {:+.4}{obj_unit}; \
             the SCP re-run from the optimum on the relaxed problem (stop `{}`, violation {:.1e}) gains {:+.4} ± {:.1e}{obj_unit} (adaptive {obj_word}s).\n",
            c.name,
            c.relaxation,
            c.predicted,
            c.stop.as_str(),
            c.violation,
            c.actual,
            c.actual_error
        ));
    }
    if !best.margins.is_empty() {
        let mut m: Vec<&crate::design::Margin> = best.margins.iter().collect();
        m.sort_by(|a, b| a.margin.total_cmp(&b.margin));
        // The conditioning sample is named only when there is one.
        let sample = if problem.sample_inverse_condition.is_some() {
            "conditioning sample about the optimum's own centre; "
        } else {
            ""
        };
        t.push_str(&format!(
            "\n**Nonlinear constraints at the optimum** (relative margin `value/bound − 1`, {sample}the five smallest, 0 where a constraint binds):\n\n| constraint | margin |\n|---|---|\n",
        ));
        for c in m.iter().take(5) {
            t.push_str(&format!("| {} | {:.2e} |\n", c.name, c.margin));
        }
    }
    t.push_str(&format!(
        "\nFirst-order check at the optimum (scaled variables, relative volume): stationarity {:.1e}, complementarity {:.1e}, smallest multiplier {:.1e}.\n",
        best.kkt.stationarity, best.kkt.complementarity, best.kkt.min_multiplier
    ));
    t.push_str(&format!("\n**Multistart.** Every start's local optimum, ranked by adaptive {obj_word} (the best is start {}; the nonsmooth measure at its ε):\n\n| start | stop | iterations | {} | frozen-rule {obj_word} | violation | nonsmooth measure (ε) | values |\n|---|---|---|---|---|---|---|---|\n", best.start_index, if gci { "GCI (adaptive)".to_string() } else { format!("volume ({u}³, adaptive)") }));
    let mut ranked: Vec<&crate::design::LocalOptimum> = result.local_optima.iter().collect();
    let objective = |l: &crate::design::LocalOptimum| problem.kind.of(&l.final_volume);
    ranked.sort_by(|a, b| objective(b).0.total_cmp(&objective(a).0));
    for l in ranked {
        t.push_str(&format!(
            "| {} | {} | {} | {:.5} ± {:.1e} | {:.5} | {:.1e} | {:.1e} ({:.0e}) | {} |\n",
            l.start_index,
            l.stop.as_str(),
            l.iterations,
            objective(l).0,
            objective(l).1,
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
    let last = h.last().map(|i| i.iteration as f64).unwrap_or(1.0);
    // the objective's own name for the convergence files: a volume
    // design's stay `volume` (its reports unchanged), a GCI design's
    // column and figure say `gci`
    let (obj_column, convergence_figure) = if gci {
        ("gci", "convergence_gci.svg")
    } else {
        ("volume", "convergence_volume.svg")
    };
    rep.plot(
        convergence_figure,
        &Plot::new(
            format!("SCP: {obj_word} per iteration (best start) and the headline"),
            "iteration",
            if gci { "GCI (dimensionless)".to_string() } else { format!("volume ({u}³)") },
        )
        .with(Series::new(format!("{obj_word} on the optimiser's frozen rule"), pts(&|i| i.volume)))
        .with(
            Series::new(
                "headline (adaptive) − error",
                vec![(1.0, g1 - e1), (last, g1 - e1)],
            )
            .with_mark(Mark::Line),
        )
        .with(
            Series::new(
                "headline (adaptive) + error",
                vec![(1.0, g1 + e1), (last, g1 + e1)],
            )
            .with_mark(Mark::Line),
        ),
        &format!("{obj_word} of the iterate per SCP iteration (best start) on the frozen rule in use (refined at the `refine` steps of convergence.csv), between the lines of the headline's adaptive {obj_word} ± its stated error at the end"),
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
            obj_column,
            "radius",
            "violation",
            "ratio",
            "accepted",
            "step",
            "epsilon",
            "measure",
            "panels",
            "azimuth",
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
                i.panels.to_string(),
                i.azimuth.to_string(),
            ]
        }),
        &format!(
            "the SCP history of the best start ({}step: smooth, bundle, shrink_epsilon, certify, refine; the nonsmooth measure where sampled; the frozen rule's panels and azimuths)",
            if gci { "`gci`: the GCI on the frozen rule in use; " } else { "" }
        ),
    )?;
    // sections of start and optimum overlaid (of the workspace the volume
    // counts: with a conditioning bound, the well-conditioned one)
    let line = problem.certified_line_options();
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
    // joint layouts
    let [top, side] = layout_plots(
        &[
            ("start", &result.start_platform),
            ("optimum", &result.platform),
        ],
        u,
    );
    rep.plot(
        "layout_top.svg",
        &top,
        "joint layout of the start and the optimum, top view: base joints with the legs drawn to the plate joints at mid-stroke (plate centred, no rotation), and the plate hexagon",
    )?;
    rep.plot(
        "layout_side.svg",
        &side,
        "the same layouts seen from the side (x–z)",
    )?;
    // the inverse condition number over the mid-height slice
    let workspace_bound = problem.min_inverse_condition;
    let bound = workspace_bound
        .or(problem.sample_inverse_condition)
        .unwrap_or(0.05);
    let counted_line = problem.certified_line_options();
    let mut map_rows = Vec::new();
    let mut map_text = String::new();
    for (name, p, v) in [
        ("start", &result.start_platform, v0),
        ("optimum", &result.platform, v1),
    ] {
        if v.volume <= 0.0 {
            continue;
        }
        let z = 0.5 * (v.z_min + v.z_max);
        let rb = p.base_joints().iter().map(|b| b.norm()).fold(0.0, f64::max);
        let half = 1.2 * rb.max(p.limits().l_max * 0.5);
        let map = condition_map(
            p,
            &problem.objective,
            (v.centre[0], v.centre[1], z),
            half,
            61,
            &counted_line,
        )
        .map_err(data)?;
        if map.is_empty() {
            continue;
        }
        let below = map.iter().filter(|m| m.inverse_condition < bound).count();
        let min = map
            .iter()
            .map(|m| m.inverse_condition)
            .fold(f64::INFINITY, f64::min);
        let counted: Vec<&_> = map.iter().filter(|m| m.counted).collect();
        let counted_min = counted
            .iter()
            .map(|m| m.inverse_condition)
            .fold(f64::INFINITY, f64::min);
        let counted_below = counted
            .iter()
            .filter(|m| m.inverse_condition < bound)
            .count();
        map_text.push_str(&match workspace_bound {
            Some(_) => format!(
                "- {name}: {} lattice points of the slice z = {z:.4} {u} meet the leg and joint constraints ({:.1}% of them have 1/κ below {bound}, smallest {min:.4}); {} are counted in the well-conditioned workspace, and of those {counted_below} have 1/κ below {bound} (smallest {}).\n",
                map.len(),
                100.0 * below as f64 / map.len() as f64,
                counted.len(),
                if counted.is_empty() { "none".to_string() } else { format!("{counted_min:.4}") },
            ),
            None => format!(
                "- {name}: {} lattice points of the slice z = {z:.4} {u} lie in the workspace; smallest 1/κ {min:.4}, {:.1}% below {bound}.\n",
                map.len(),
                100.0 * below as f64 / map.len() as f64
            ),
        });
        rep.plot(
            &format!("condition_{name}.svg"),
            &condition_plot(
                &format!("{name}: 1/κ over the slice z = {z:.3} {u}"),
                &map,
                bound,
                u,
            ),
            &format!("the inverse condition number (as `ik` reports it, smallest over the orientation set) of the {name} on a 61 × 61 lattice of its mid-height slice, in three classes about the bound {bound}"),
        )?;
        map_rows.extend(map.iter().map(|m| {
            vec![
                name.to_string(),
                m.x.to_string(),
                m.y.to_string(),
                z.to_string(),
                m.inverse_condition.to_string(),
                m.counted.to_string(),
            ]
        }));
    }
    if !map_rows.is_empty() {
        rep.csv(
            "condition_map.csv",
            &["design", "x", "y", "z", "inverse_condition", "counted"],
            map_rows,
            "the lattice points of the conditioning maps with their inverse condition numbers",
        )?;
        rep.text(&match workspace_bound {
            Some(c) => format!(
                "\n**Conditioning over the workspace.** `min_inverse_condition = {c}` is a property of the workspace: a pose is counted only where 1/κ ≥ {c} (the certified line search), so the optimised and reported volumes are those of the well-conditioned workspace. The maps of the mid-height slice (figures `condition_start.svg`, `condition_optimum.svg`; `counted` in `condition_map.csv`) check this independently with `ik`'s condition number at the lattice points:\n\n{map_text}"
            ),
            None => format!(
                "\n**Conditioning over the workspace, not only the sample.** The `sample_inverse_condition` constraint above (if any) holds on the conditioning sample; the inverse condition number over the mid-height slice of the whole workspace (figures `condition_start.svg`, `condition_optimum.svg`) shows where it does not hold between the sample's poses:\n\n{map_text}"
            ),
        });
    }
    if let Some(c) = problem.min_inverse_condition {
        // the global conditioning index (Gosselin–Angeles) of the counted
        // workspace: reported, not optimised
        let vo = VolumeOptions {
            gci: true,
            boundary: false,
            ..problem.certified_volume_options(1e-3)
        };
        let mut lines = String::new();
        for (name, p) in [
            ("start", &result.start_platform),
            ("optimum", &result.platform),
        ] {
            let r = volume(p, &problem.objective, &vo).map_err(data)?;
            if let (Some(g), Some(e)) = (r.gci, r.gci_error) {
                lines.push_str(&format!("- {name}: GCI {g:.5} ± {e:.1e}\n"));
            }
        }
        rep.text(&format!(
            "\n**Global conditioning index.** The mean of 1/κ over the well-conditioned workspace (1/κ ≥ {c}; Gosselin–Angeles), by the same quadrature at tolerance 1e-3 ({}):\n\n{lines}",
            if gci { "the optimised quantity, here recomputed at the report's tolerance" } else { "a reported quantity: the optimiser maximises the volume, not the GCI" }
        ));
    }
    rep.json(
        "design.json",
        &serde_json::to_value(result).map_err(data)?,
        "the full result: every local optimum, multipliers, KKT residuals, the nonsmooth stationarity certificate, volumes",
    )?;
    rep.finish(&format!("Design {}", problem.name), None)
}

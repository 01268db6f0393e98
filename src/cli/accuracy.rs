//! `stewart-opt accuracy PROBLEM.toml`: pose accuracy under manufacturing
//! tolerances (section 4.2). Monte Carlo over seeded draws for each error
//! source and all together, first-order propagation beside it, and the
//! report folder (figures like the seed's 4.2–4.4, a map of the error over
//! the workspace, data, and the comparison with the seed's conclusions).

use super::{print_json, CliError, Global};
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;
use stewart_opt::constraints::check;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::progress::bar;
use stewart_opt::report::svg::{Mark, Plot, Series};
use stewart_opt::report::Report;
use stewart_opt::tolerance::{
    first_order, monte_carlo, ErrorSource, FirstOrder, MonteCarloOptions, MonteCarloResult,
    PoseError, PoseSet, SourceResult, ToleranceProblem,
};
use stewart_opt::Unit;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Tolerance problem file (TOML).
    pub problem: PathBuf,
    /// Number of Monte Carlo draws (default: the problem's `draws`).
    #[arg(long)]
    pub draws: Option<usize>,
    /// Seed of the draws (default: the problem's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Report folder (default: reports/<platform name>/accuracy/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The unit errors are shown in: inches for inch/foot platforms (as the
/// seed), millimetres for metric ones.
fn error_unit(u: Unit) -> Unit {
    match u {
        Unit::Ft | Unit::In => Unit::In,
        Unit::Mm | Unit::M => Unit::Mm,
    }
}

/// Coordinate of a trajectory pose along its direction of travel.
fn along(set: &PoseSet, k: usize) -> f64 {
    let a = set.poses[0].position;
    let b = set.poses[set.poses.len() - 1].position;
    let d = b - a;
    let axis = (0..3)
        .max_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
        .unwrap_or(0);
    set.poses[k].position[axis]
}

fn axis_label(set: &PoseSet, unit: Unit) -> String {
    format!(
        "end-effector position along the {} trajectory [{unit}]",
        set.name
    )
}

fn sign_changes(v: &[f64]) -> usize {
    let s: Vec<f64> = v.iter().copied().filter(|x| x.abs() > 1e-12).collect();
    s.windows(2)
        .filter(|w| w[0].signum() != w[1].signum())
        .count()
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let problem =
        ToleranceProblem::from_file(&args.problem).map_err(|e| CliError::Input(e.to_string()))?;
    let platform = &problem.platform;
    let unit = platform.units;
    let eu = error_unit(unit);
    let lf = unit.factor_to(eu);
    let draws = args.draws.unwrap_or(problem.draws);
    if draws == 0 {
        return Err(CliError::Input("--draws must be at least 1".into()));
    }
    let seed = args.seed.unwrap_or(problem.seed);
    let sets = problem.pose_sets();
    if sets.iter().all(|s| s.poses.is_empty()) {
        return Err(CliError::Input(format!(
            "{}: no commanded pose lies in the workspace",
            args.problem.display()
        )));
    }
    let model = AccurateModel::new(platform);
    let options = MonteCarloOptions {
        draws,
        seed,
        ..MonteCarloOptions::default()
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
    .map_err(|e| CliError::Failed(e.to_string()))?;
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

    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports")
            .join(&platform.name)
            .join("accuracy")
    });
    let dir = write_report(&problem, &sets, &mc, &first, &out, eu, lf)
        .map_err(|e| CliError::Failed(e.to_string()))?;

    let summary: Vec<_> = mc
        .sources
        .iter()
        .map(|s| {
            json!({
                "source": s.source.name(),
                "max_dl": s.max_abs[3] * lf,
                "max_dx": s.max_abs[0] * lf, "max_dy": s.max_abs[1] * lf, "max_dz": s.max_abs[2] * lf,
                "max_dR_deg": s.max_abs[4].to_degrees(), "max_dP_deg": s.max_abs[5].to_degrees(), "max_dY_deg": s.max_abs[6].to_degrees(),
                "failures": s.failures,
            })
        })
        .collect();
    if global.json {
        print_json(&json!({
            "command": "accuracy",
            "platform": platform.name,
            "units": unit.as_str(),
            "error_units": eu.as_str(),
            "draws": draws,
            "seed": seed,
            "sets": sets.iter().map(|s| json!({"name": s.name, "poses": s.poses.len(), "infeasible": s.infeasible})).collect::<Vec<_>>(),
            "sources": summary,
            "report_dir": dir.display().to_string(),
        }));
        return Ok(());
    }
    println!(
        "platform {} ({unit}), {draws} draws, seed {seed}; poses: {}",
        platform.name,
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
        println!(
            "{:<8} {:>9.5} {eu} {:>9.5} {eu} {:>9.5} {eu} {:>9.5} {eu} {:>6.4} deg {:>6.4} deg {:>6.4} deg {:>8}",
            s.source.name(),
            s.max_abs[3] * lf,
            s.max_abs[0] * lf,
            s.max_abs[1] * lf,
            s.max_abs[2] * lf,
            s.max_abs[4].to_degrees(),
            s.max_abs[5].to_degrees(),
            s.max_abs[6].to_degrees(),
            s.failures
        );
    }
    println!("report: {}", dir.display());
    Ok(())
}

/// rms of `dl` at pose `k` of set `i` for `source`.
fn rms_dl(s: &SourceResult, i: usize, k: usize) -> f64 {
    s.sets[i].stats[k].rms[3]
}

fn write_report(
    problem: &ToleranceProblem,
    sets: &[PoseSet],
    mc: &MonteCarloResult,
    first: &[Vec<FirstOrder>],
    out: &std::path::Path,
    eu: Unit,
    lf: f64,
) -> Result<PathBuf, stewart_opt::report::ReportError> {
    let platform = &problem.platform;
    let unit = platform.units;
    let mut report = Report::new(
        out,
        "accuracy",
        "Accuracy under manufacturing tolerances (section 4.2)",
    )?;
    let src = |s: ErrorSource| mc.source(s).expect("every source was run");
    let trajectories: Vec<usize> = (0..sets.len())
        .filter(|&i| sets[i].name != "grid" && sets[i].poses.len() >= 2)
        .collect();
    let grid = sets
        .iter()
        .position(|s| s.name == "grid" && !s.poses.is_empty());

    // Figure 4.2: maximum position error over the draws, per source, along each trajectory.
    for &i in &trajectories {
        let set = &sets[i];
        let mut plot = Plot::new(
            format!(
                "max translation error dl over {} draws, per source ({} trajectory)",
                mc.draws, set.name
            ),
            axis_label(set, unit),
            format!("max dl [{eu}]"),
        );
        for s in &mc.sources {
            let pts = (0..set.poses.len())
                .map(|k| (along(set, k), s.sets[i].stats[k].max_abs[3] * lf))
                .collect();
            plot = plot.with(Series::new(s.source.name(), pts));
        }
        report.plot(
            &format!("fig4_2_sources_{}.svg", set.name),
            &plot,
            &format!("Like the seed's Fig. 4.2: largest translation error dl over the draws for each error source, along the {} trajectory.", set.name),
        )?;
    }
    // Figures 4.3 (base) and 4.4 (all): one realisation (draw 0) along each trajectory.
    for (fig, source) in [
        ("fig4_3_base", ErrorSource::Base),
        ("fig4_4_all", ErrorSource::All),
    ] {
        let s = src(source);
        for &i in &trajectories {
            let set = &sets[i];
            let ex = &s.sets[i].example;
            let comp = |f: &dyn Fn(&PoseError) -> f64| -> Vec<(f64, f64)> {
                (0..set.poses.len())
                    .filter_map(|k| ex[k].as_ref().map(|e| (along(set, k), f(e))))
                    .collect()
            };
            let t = Plot::new(
                format!(
                    "translation error, {} tolerances, draw 0 ({} trajectory)",
                    source.name(),
                    set.name
                ),
                axis_label(set, unit),
                format!("error [{eu}]"),
            )
            .with(Series::new("dx", comp(&|e| e.dx * lf)))
            .with(Series::new("dy", comp(&|e| e.dy * lf)))
            .with(Series::new("dz", comp(&|e| e.dz * lf)))
            .with(Series::new("dl", comp(&|e| e.dl * lf)));
            report.plot(
                &format!("{fig}_translation_{}.svg", set.name),
                &t,
                &format!("Like the seed's Fig. {}: dx, dy, dz, dl of one draw ({} tolerances) along the {} trajectory.", if source == ErrorSource::Base { "4.3" } else { "4.4" }, source.name(), set.name),
            )?;
            let r = Plot::new(
                format!(
                    "orientation error, {} tolerances, draw 0 ({} trajectory)",
                    source.name(),
                    set.name
                ),
                axis_label(set, unit),
                "error [deg]",
            )
            .with(Series::new(
                "dR (about Z)",
                comp(&|e| e.d_roll.to_degrees()),
            ))
            .with(Series::new(
                "dP (about Y)",
                comp(&|e| e.d_pitch.to_degrees()),
            ))
            .with(Series::new("dY (about X)", comp(&|e| e.d_yaw.to_degrees())));
            report.plot(
                &format!("{fig}_orientation_{}.svg", set.name),
                &r,
                &format!(
                    "Like the seed's Fig. {}: dR, dP, dY of the same draw along the {} trajectory.",
                    if source == ErrorSource::Base {
                        "4.3"
                    } else {
                        "4.4"
                    },
                    set.name
                ),
            )?;
        }
    }
    // Monte Carlo against first order along the trajectories (all sources).
    for &i in &trajectories {
        let set = &sets[i];
        let all = src(ErrorSource::All);
        let plot = Plot::new(
            format!(
                "rms dl: Monte Carlo vs first order, all sources ({} trajectory)",
                set.name
            ),
            axis_label(set, unit),
            format!("rms dl [{eu}]"),
        )
        .with(Series::new(
            format!("Monte Carlo ({} draws)", mc.draws),
            (0..set.poses.len())
                .map(|k| (along(set, k), rms_dl(all, i, k) * lf))
                .collect(),
        ))
        .with(
            Series::new(
                "first order",
                (0..set.poses.len())
                    .map(|k| (along(set, k), first[i][k].std[3] * lf))
                    .collect(),
            )
            .with_mark(Mark::Line),
        );
        report.plot(&format!("first_order_{}.svg", set.name), &plot, &format!("rms translation error over the draws against the first-order propagation J Σ Jᵀ, along the {} trajectory.", set.name))?;
    }
    // The map over the workspace slice, and error against the distance to the boundary.
    let mut boundary_text = String::new();
    if let Some(g) = grid {
        let set = &sets[g];
        let all = src(ErrorSource::All);
        let values: Vec<f64> = (0..set.poses.len())
            .map(|k| rms_dl(all, g, k) * lf)
            .collect();
        let vmax = values.iter().copied().fold(0.0, f64::max);
        let vmin = values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .min(vmax);
        let bins = 6;
        let mut map = Plot::new(
            format!(
                "rms dl over the workspace slice z = {:.3} {unit} (all sources)",
                set.poses.first().map(|p| p.position.z).unwrap_or(0.0)
            ),
            format!("x [{unit}]"),
            format!("y [{unit}]"),
        );
        map.equal_aspect = true;
        for b in 0..bins {
            let (lo, hi) = (
                vmin + (vmax - vmin) * b as f64 / bins as f64,
                vmin + (vmax - vmin) * (b + 1) as f64 / bins as f64,
            );
            let pts: Vec<(f64, f64)> = (0..set.poses.len())
                .filter(|&k| values[k] >= lo && (values[k] < hi || b == bins - 1))
                .map(|k| (set.poses[k].position.x, set.poses[k].position.y))
                .collect();
            if !pts.is_empty() {
                map = map.with(
                    Series::new(format!("rms dl {lo:.3}-{hi:.3} {eu}"), pts)
                        .with_mark(Mark::Points),
                );
            }
        }
        report.plot("map_rms_dl.svg", &map, "Map of the rms translation error (all sources) over the workspace slice of the grid, in six bands of equal width between its smallest and largest value (where it is largest: see the table above).")?;
        let margins: Vec<f64> = set
            .poses
            .iter()
            .map(|p| check(platform, p).binding.relative)
            .collect();
        let scatter = Plot::new(
            "rms dl against the relative margin of the binding constraint (grid)",
            "relative margin of the binding constraint (0 = workspace boundary)",
            format!("rms dl [{eu}]"),
        )
        .with(
            Series::new(
                "grid poses",
                margins
                    .iter()
                    .copied()
                    .zip(values.iter().copied())
                    .collect(),
            )
            .with_mark(Mark::Points),
        );
        report.plot("map_margin.svg", &scatter, "The same errors against the distance to the workspace boundary (relative margin of the binding constraint).")?;
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| margins[a].total_cmp(&margins[b]));
        let q = (values.len() / 5).max(1);
        let mean =
            |ix: &[usize]| ix.iter().map(|&k| values[k]).sum::<f64>() / ix.len().max(1) as f64;
        let near = mean(&order[..q.min(order.len())]);
        let far = mean(&order[order.len().saturating_sub(q)..]);
        let kmax = (0..values.len())
            .max_by(|&a, &b| values[a].total_cmp(&values[b]))
            .unwrap_or(0);
        let kmin = (0..values.len())
            .min_by(|&a, &b| values[a].total_cmp(&values[b]))
            .unwrap_or(0);
        let _ = writeln!(
            boundary_text,
            "| largest errors at the workspace boundary (conclusion 3) | \"always occur at the workspace boundary\" | grid of {} poses: mean rms dl {:.4} {eu} in the fifth nearest the boundary vs {:.4} {eu} in the fifth farthest from it; largest rms dl {:.4} {eu} at ({:.2}, {:.2}) {unit} (margin {:.3}), smallest {:.4} {eu} at ({:.2}, {:.2}) (margin {:.3}) |",
            values.len(),
            near,
            far,
            values[kmax],
            set.poses[kmax].position.x,
            set.poses[kmax].position.y,
            margins[kmax],
            values[kmin],
            set.poses[kmin].position.x,
            set.poses[kmin].position.y,
            margins[kmin],
        );
        report.csv(
            "grid.csv",
            &["x", "y", "z", "relative_margin", "rms_dl", "max_dl", "first_order_rms_dl", "max_abs_angle_deg"],
            (0..set.poses.len()).map(|k| {
                let st = &all.sets[g].stats[k];
                let p = set.poses[k].position;
                vec![
                    p.x.to_string(),
                    p.y.to_string(),
                    p.z.to_string(),
                    margins[k].to_string(),
                    (st.rms[3] * lf).to_string(),
                    (st.max_abs[3] * lf).to_string(),
                    (first[g][k].std[3] * lf).to_string(),
                    st.max_abs[4].max(st.max_abs[5]).max(st.max_abs[6]).to_degrees().to_string(),
                ]
            }),
            &format!("The grid map's data: pose, relative margin, rms / max dl ({eu}) over the draws, first-order rms dl, largest angle error (deg); all sources."),
        )?;
    }
    // Data of every source, set and pose.
    let mut rows = Vec::new();
    for s in &mc.sources {
        for (i, set) in sets.iter().enumerate() {
            for (k, pose) in set.poses.iter().enumerate() {
                let st = &s.sets[i].stats[k];
                let a = pose.to_array_deg();
                let mut r = vec![s.source.name().to_string(), set.name.clone(), k.to_string()];
                r.extend(a.iter().map(|v| v.to_string()));
                for c in 0..7 {
                    let f = if c < 4 { lf } else { 1f64.to_degrees() };
                    r.push((st.rms[c] * f).to_string());
                    r.push((st.max_abs[c] * f).to_string());
                }
                r.push(st.failures.to_string());
                rows.push(r);
            }
        }
    }
    let mut header = vec![
        "source",
        "set",
        "index",
        "x",
        "y",
        "z",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ];
    let names = ["dx", "dy", "dz", "dl", "dR_deg", "dP_deg", "dY_deg"];
    let cols: Vec<String> = names
        .iter()
        .flat_map(|n| [format!("rms_{n}"), format!("max_abs_{n}")])
        .collect();
    header.extend(cols.iter().map(|s| s.as_str()));
    header.push("failures");
    report.csv("errors.csv", &header, rows, &format!("Every source, pose set and pose: rms and largest |error| over the draws (lengths in {eu}, angles in degrees) and FK failures."))?;

    // Summary and comparison with the seed.
    let max_dl = |s: ErrorSource| src(s).max_abs[3] * lf;
    let max_ang = |s: ErrorSource| {
        src(s).max_abs[4..]
            .iter()
            .fold(0f64, |m, v| m.max(*v))
            .to_degrees()
    };
    let traj_only = |s: ErrorSource, f: &dyn Fn(&PoseError) -> f64| -> f64 {
        trajectories
            .iter()
            .flat_map(|&i| src(s).sets[i].example.iter().flatten().map(f))
            .fold(0.0, f64::max)
    };
    let on_trajectories = |s: ErrorSource, c: std::ops::Range<usize>| -> f64 {
        trajectories
            .iter()
            .flat_map(|&i| {
                src(s).sets[i]
                    .stats
                    .iter()
                    .flat_map(|st| st.max_abs[c.clone()].iter().copied())
                    .collect::<Vec<_>>()
            })
            .fold(0.0, f64::max)
    };
    let mut text = String::new();
    let t = &problem.tolerances;
    let _ = writeln!(
        text,
        "Platform `{}` ({unit}); {} draws, seed {}; tolerances (half-widths of uniform distributions): joint D-H lengths {:.4} {eu}, joint angles {:.3}°, plate joints {:.4} {eu}, base a0 {:.4} {eu}, d0 {:.4} {eu}, α0 {:.3}°, θ0 {:.3}°, offsets {:.4} {eu}.\n",
        platform.name,
        mc.draws,
        mc.seed,
        t.joint_length * lf,
        t.joint_angle.to_degrees(),
        t.plate * lf,
        t.base_a * lf,
        t.base_d * lf,
        t.base_alpha.to_degrees(),
        t.base_theta.to_degrees(),
        t.offset * lf
    );
    let _ = writeln!(
        text,
        "Commanded poses: {}. Readings come from the nominal inverse kinematics; the reached pose from the general forward kinematics with the drawn parameters (started at the commanded pose); the error is that of eqs. (5.5)–(5.7) in the plate frame of the commanded pose (dR, dP, dY about Z, Y, X).\n",
        sets.iter().map(|s| format!("{} ({} poses, {} outside the workspace left out)", s.name, s.poses.len(), s.infeasible)).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        text,
        "| source | max dl, all poses [{eu}] | max angle, all poses [deg] | max dl on trajectories [{eu}] | max angle on trajectories [deg] | draw 0: max dl on trajectories [{eu}] | draw 0: max angle on trajectories [deg] | FK failures |\n|---|---|---|---|---|---|---|---|"
    );
    for s in ErrorSource::EVERY {
        let _ = writeln!(
            text,
            "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
            s.name(),
            max_dl(s),
            max_ang(s),
            on_trajectories(s, 3..4) * lf,
            on_trajectories(s, 4..7).to_degrees(),
            traj_only(s, &|e| e.dl) * lf,
            traj_only(s, &|e| e.max_angle()).to_degrees(),
            src(s).failures
        );
    }
    let _ = writeln!(text, "\n\"all poses\" covers the trajectories and the grid over every draw; draw 0 is one realisation, as in each of the seed's figures.");
    let others = [
        ErrorSource::Joints,
        ErrorSource::Plate,
        ErrorSource::Offsets,
    ];
    let second = others.iter().map(|&s| max_dl(s)).fold(0.0, f64::max);
    let rocking: Vec<String> = trajectories
        .iter()
        .map(|&i| {
            let ex = &src(ErrorSource::Base).sets[i].example;
            let changes: usize = [0usize, 1, 2]
                .iter()
                .map(|&c| {
                    let v: Vec<f64> = ex
                        .iter()
                        .flatten()
                        .map(|e| [e.d_roll, e.d_pitch, e.d_yaw][c])
                        .collect();
                    sign_changes(&v)
                })
                .sum();
            format!("{} {changes}", sets[i].name)
        })
        .collect();
    let fo_ratio: Vec<f64> = trajectories
        .iter()
        .flat_map(|&i| (0..sets[i].poses.len()).map(move |k| (i, k)))
        .map(|(i, k)| rms_dl(src(ErrorSource::All), i, k) / first[i][k].std[3])
        .collect();
    let (rmin, rmax) = fo_ratio
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), r| (a.min(*r), b.max(*r)));
    let _ = writeln!(
        text,
        "\n### Against the seed's conclusions\n\n| finding | seed | this run |\n|---|---|---|"
    );
    let _ = writeln!(
        text,
        "| base tolerance dominates (Fig. 4.2) | base errors \"significantly larger\" than the other sources | max dl: base {:.4} {eu}; next largest source {:.4} {eu} (ratio {:.1}) |",
        max_dl(ErrorSource::Base),
        second,
        max_dl(ErrorSource::Base) / second.max(1e-300)
    );
    let _ = writeln!(
        text,
        "| translation error for the quarter-inch base tolerance (Fig. 4.3) | about 1 in (maximum) | draw 0 along the trajectories: {:.4} {eu}; every draw along the trajectories: {:.4} {eu}; every draw and pose (with the grid): {:.4} {eu} |",
        traj_only(ErrorSource::Base, &|e| e.dl) * lf,
        on_trajectories(ErrorSource::Base, 3..4) * lf,
        max_dl(ErrorSource::Base)
    );
    let _ = writeln!(
        text,
        "| orientation error for the base tolerance (Fig. 4.3) | about 5° (maximum) | draw 0 along the trajectories: {:.4}°; every draw along the trajectories: {:.4}°; every draw and pose (with the grid): {:.4}° |",
        traj_only(ErrorSource::Base, &|e| e.max_angle()).to_degrees(),
        on_trajectories(ErrorSource::Base, 4..7).to_degrees(),
        max_ang(ErrorSource::Base)
    );
    let _ = writeln!(
        text,
        "| orientation errors change sign along a trajectory (\"rocking\") | yes | sign changes of dR, dP, dY in draw 0 (base): {} |",
        rocking.join(", ")
    );
    let _ = writeln!(
        text,
        "| joint errors negligible (conclusion 4) | negligible against the other errors | max dl joints {:.5} {eu} = {:.1}% of base; max angle {:.5}° |",
        max_dl(ErrorSource::Joints),
        100.0 * max_dl(ErrorSource::Joints) / max_dl(ErrorSource::Base).max(1e-300),
        max_ang(ErrorSource::Joints)
    );
    let _ = writeln!(
        text,
        "| all sources together (Fig. 4.4) | of the order of the base errors | max dl all {:.4} {eu} ({:.2}× base), max angle {:.4}° |",
        max_dl(ErrorSource::All),
        max_dl(ErrorSource::All) / max_dl(ErrorSource::Base).max(1e-300),
        max_ang(ErrorSource::All)
    );
    text.push_str(&boundary_text);
    let _ = writeln!(
        text,
        "| first-order propagation (not in the seed) | — | rms dl Monte Carlo / first order along the trajectories: {rmin:.3} … {rmax:.3} |"
    );
    let _ = writeln!(
        text,
        "\nThe seed gives neither its trajectories nor its draw (nor the FAU platform's joint-angle limits; see the platform file), and each of its figures shows one draw. The comparison therefore gives one draw (draw 0) beside the extremes over all draws: a single draw is what the seed's \"about 1 inch\" and \"about 5°\" describe, the extremes bound what another draw could have shown."
    );
    report.text(&text);
    report.json(
        "summary.json",
        &json!({
            "draws": mc.draws, "seed": mc.seed, "error_units": eu.as_str(), "tolerances": mc.tolerances,
            "sources": mc.sources.iter().map(|s| json!({"source": s.source.name(), "max_abs": s.max_abs, "failures": s.failures})).collect::<Vec<_>>(),
        }),
        "Largest |dx|, |dy|, |dz|, dl (platform unit) and |dR|, |dP|, |dY| (radians) of each source over every pose and draw.",
    )?;
    report.finish(&format!("Platform {}", platform.name), None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_opt::Pose;

    #[test]
    fn sign_changes_ignore_zeros() {
        assert_eq!(sign_changes(&[1.0, 0.0, -1.0, -2.0, 3.0]), 2);
        assert_eq!(sign_changes(&[]), 0);
    }

    #[test]
    fn along_picks_the_axis_of_travel() {
        let set = PoseSet {
            name: "Y".into(),
            poses: vec![
                Pose::from_rpy_deg(0.1, -1.0, 5.0, 0.0, 0.0, 0.0),
                Pose::from_rpy_deg(0.1, 1.0, 5.0, 0.0, 0.0, 0.0),
            ],
            infeasible: 0,
        };
        assert_eq!(along(&set, 1), 1.0);
    }
}

//! `stewart-opt select-poses PLATFORM --count K`: choose K of N feasible
//! candidate poses that maximise an observability criterion of the scaled
//! identification Jacobian (issue 11; library: `calibration::select`).
//! Writes the poses CSV (`--out`, columns of `ik --poses`) and the report
//! folder (criterion against random sets, the poses in XY and XZ, criterion
//! against K).

use super::io::POSE_COLUMNS;
use super::progress::bar;
use super::select_args::{check_outputs, criteria_json, input, num, setup, Args, Method, Setup};
use super::{print_json, write_new_file, CliError, Global};
use serde_json::{json, Value};
use stewart_opt::calibration::select::{
    compare_with_random, criterion_against_k, exchange, relax_a_optimal, relax_d_optimal,
    round_and_polish, sample_candidates, scaled_blocks, Criterion, Relaxation, SelectOptions,
    Selection,
};
use stewart_opt::pose::Pose;
use stewart_opt::report::select::{pose_row, show, SelectView};
use stewart_opt::KinematicModel;

/// Random sets the selection is compared with.
const RANDOM_SETS: usize = 500;

/// `select-poses` without `--add` (with it: `select_add.rs`).
pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let Setup {
        platform,
        criterion,
        copts,
        model,
        free,
    } = setup(args)?;
    let names = model.parameter_names();
    let count = args.count.unwrap_or(0);
    let sopts = SelectOptions {
        count,
        criterion,
        ..SelectOptions::default()
    };
    // K against the parameters and N before any work
    sopts.validate(args.candidates, free.len()).map_err(input)?;
    let (report_dir, report_out) = check_outputs(args, &platform, global)?;

    // Work counted by every factor: candidates × selected poses, for the
    // selection and (with a report) the criterion-against-K figure's.
    let counts = stewart_opt::calibration::select::selection_counts(
        free.len(),
        sopts.count,
        copts.count,
        report_dir.is_some(),
    );
    let figure: u64 = counts[1..].iter().map(|&k| k as u64).sum();
    stewart_opt::work::check_sum(
        "candidate-pose pairs",
        &[
            &[
                ("candidates", copts.count as u64),
                ("count", sopts.count as u64),
            ],
            &[("candidates", copts.count as u64), ("", figure)],
        ],
        stewart_opt::work::MAX_SELECTION_PAIRS,
    )?;
    // The estimate from a pilot of the same work (draws and a selection).
    let estimate = stewart_opt::calibration::select::selection_estimate(
        &platform,
        &model,
        &free,
        platform.plate_radius(),
        &copts,
        &sopts,
        &counts,
    );
    super::announce(&estimate, global);
    let progress = bar(global.quiet, "candidates");
    let set = sample_candidates(&platform, &copts, &progress).map_err(input)?;
    progress.finish_and_clear();
    let poses: Vec<Pose> = set.candidates.iter().map(|c| c.pose).collect();
    let scale = platform.plate_radius();
    let blocks = scaled_blocks(&model, &poses, &free, scale).map_err(input)?;

    let (selection, relaxation, rounded): (Selection, Option<Relaxation>, Option<Selection>) =
        match args.method {
            Method::Exchange => (exchange(&blocks, &sopts).map_err(input)?, None, None),
            Method::Relax => {
                let r = if criterion == Criterion::D {
                    relax_d_optimal(&blocks, &sopts)
                } else {
                    relax_a_optimal(&blocks, &sopts)
                }
                .map_err(input)?;
                let (rounded, polished) = round_and_polish(&blocks, &r, &sopts);
                (polished, Some(r), Some(rounded))
            }
        };
    let random = compare_with_random(
        &blocks,
        count,
        criterion,
        RANDOM_SETS,
        args.seed,
        selection.value,
    );
    let (sorted, median, beaten) = (&random.sorted, random.median, random.beaten);
    let chosen: Vec<Pose> = selection.indices.iter().map(|&i| poses[i]).collect();

    let mut written = None;
    if let Some(out) = &args.out {
        let text = stewart_opt::report::csv_text(&POSE_COLUMNS, chosen.iter().map(pose_row))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        write_new_file(out, "--out", &text)?;
        written = Some(out.display().to_string());
    }
    let mut report_path = None;
    if let (Some(dir), Some(o)) = (&report_dir, &report_out) {
        o.create().map_err(CliError::from)?;
        let progress = bar(global.quiet, "criterion vs K");
        let k_rows = criterion_against_k(&blocks, &selection, &sopts, 100, args.seed, &progress)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        progress.finish_and_clear();
        let model_name = format!("{:?}", args.model.model).to_lowercase();
        let method = format!("{:?}", args.method);
        let view = SelectView {
            platform: platform.name(),
            unit: platform.units().as_str(),
            model: &model_name,
            method: &method,
            criterion,
            count,
            parameters: free.len(),
            margin: args.margin,
            max_angle_deg: args.max_angle,
            seed: args.seed,
            plate_radius: platform.plate_radius(),
            poses: &poses,
            selection: &selection,
            random: &random,
            k_rows: &k_rows,
        };
        let p = stewart_opt::report::select::write(dir, &view)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        report_path = Some(p.display().to_string());
    }

    let unit = platform.units().as_str();
    if global.json {
        let rows: Vec<Value> = selection
            .indices
            .iter()
            .map(|&i| {
                let a = poses[i].to_array_deg();
                json!({"candidate": i, "x": a[0], "y": a[1], "z": a[2], "roll_deg": a[3],
                       "pitch_deg": a[4], "yaw_deg": a[5], "margin": set.candidates[i].margin})
            })
            .collect();
        let relax = relaxation.as_ref().map(|r| {
            json!({"status": r.status, "iterations": r.iterations, "pool": r.pool.len(),
                   "bound_applies_to": "sets of K distinct poses of the pool (the first candidates); the polished set may use any candidate",
                   "bound": num(r.bound), "primal": num(r.primal), "gap": r.gap,
                   "residuals": r.residuals,
                   "rounded_value": num(rounded.as_ref().map(|s| s.value).unwrap_or(f64::NAN)),
                   "support": r.weights.iter().filter(|&&w| w > 1e-6).count()})
        });
        print_json(&json!({
            "command": "select-poses",
            "estimate": estimate,
            "platform": platform.name(),
            "units": unit,
            "model": format!("{:?}", args.model.model).to_lowercase(),
            "criterion": criterion.name(),
            "method": format!("{:?}", args.method).to_lowercase(),
            "count": count,
            "free_parameters": free.iter().map(|&k| names[k].clone()).collect::<Vec<_>>(),
            "scaling": {"length_scale": scale, "length_unit": unit, "angle_scale_rad": 1.0},
            "candidates": {"count": poses.len(), "attempts": set.attempts, "margin": args.margin,
                           "max_angle_deg": args.max_angle, "seed": args.seed},
            "value": num(selection.value),
            "criteria": criteria_json(&selection.criteria),
            "status": selection.status,
            "exchanges": selection.exchanges,
            "random_sets": {"count": RANDOM_SETS, "median": num(median),
                            "best": num(*sorted.last().unwrap_or(&f64::NAN)),
                            "worst": num(sorted[0]), "beaten": beaten},
            "relaxation": relax,
            "poses": rows,
            "out": written,
            "report_dir": report_path,
        }));
        return rank_status(&selection, free.len());
    }
    println!(
        "platform {} ({unit}), {} model, {} free parameters, criterion {} ({:?})",
        platform.name(),
        format!("{:?}", args.model.model).to_lowercase(),
        free.len(),
        criterion.name(),
        args.method
    );
    println!(
        "candidates: {} (relative margin >= {}, |angles| <= {} deg, seed {}, {} draws)",
        poses.len(),
        args.margin,
        args.max_angle,
        args.seed,
        set.attempts
    );
    println!(
        "selected {} poses: {} = {} ({:?}, {} exchanges); random sets of {}: median {}, best {}; beats {beaten} of {RANDOM_SETS}",
        count,
        criterion.name(),
        show(selection.value),
        selection.status,
        selection.exchanges,
        count,
        show(median),
        show(sorted.last().copied().unwrap_or(f64::NAN))
    );
    let c = &selection.criteria;
    println!(
        "criteria: O1 {}  O3 {}  O4 {}  D {}  A {}  E {}  rank {}/{}",
        show(c.o1),
        show(c.o3),
        show(c.o4),
        show(c.d),
        show(c.a),
        show(c.e),
        c.rank,
        free.len()
    );
    if let Some(r) = &relaxation {
        println!(
            "relaxation: {} in {} iterations on the first {} candidates; bound for K-sets of those {}, duality gap {:.1e}; rounded {}, polished over all candidates {}",
            r.status,
            r.iterations,
            r.pool.len(),
            show(r.bound),
            r.gap,
            show(rounded.as_ref().map(|s| s.value).unwrap_or(f64::NAN)),
            show(selection.value)
        );
    }
    println!(
        "{:>5} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10} {:>8}",
        "cand", "x", "y", "z", "roll", "pitch", "yaw", "margin"
    );
    for &i in &selection.indices {
        let a = poses[i].to_array_deg();
        println!(
            "{i:>5} {:>12.6} {:>12.6} {:>12.6} {:>10.4} {:>10.4} {:>10.4} {:>8.4}",
            a[0], a[1], a[2], a[3], a[4], a[5], set.candidates[i].margin
        );
    }
    if let Some(w) = written {
        println!("poses: {w}");
    }
    if let Some(r) = report_path {
        println!("report: {r}");
    }
    rank_status(&selection, free.len())
}

/// A rank-deficient selection is reported (exit code 1) after its output.
fn rank_status(selection: &Selection, free: usize) -> Result<(), CliError> {
    if selection.status == stewart_opt::calibration::select::SelectStatus::RankDeficient {
        return Err(CliError::Failed(format!(
            "the selected poses identify only {} of the {free} free parameters (rank {}): some free parameters cannot be told apart from pose measurements; fix some of them (narrow --free)",
            selection.criteria.rank, selection.criteria.rank
        )));
    }
    Ok(())
}

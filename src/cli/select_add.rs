//! `stewart-opt select-poses PLATFORM --add K --poses EXISTING.csv`: K more
//! poses for a set already measured (issue 17, item 4; library:
//! `calibration::select::augment`). `--out` gets the K poses to measure;
//! the report folder also holds the union (`all_poses.csv`, ready for
//! `observe --poses`).

use super::progress::bar;
use super::select_args::{check_outputs, criteria_json, input, num, setup, Args, Setup};
use super::{print_json, write_new_file, CliError, Global};
use serde_json::json;
use stewart_opt::calibration::select::{
    augment, criteria, information, random_set, sample_candidates, scaled_blocks, SelectOptions,
    SelectStatus,
};
use stewart_opt::pose::Pose;
use stewart_opt::poses::POSE_COLUMNS;
use stewart_opt::report::select::{pose_row, show};
use stewart_opt::report::svg::{Mark, Plot, Series};
use stewart_opt::report::Report;

/// Random additions the augmentation is compared with.
const RANDOM_ADDITIONS: usize = 200;

#[allow(clippy::too_many_arguments)]
pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let (Some(add), Some(existing)) = (args.add, args.poses.as_deref()) else {
        return Err(CliError::Arg {
            arg: "--add".into(),
            message: "needs --poses EXISTING.csv".into(),
        });
    };
    let Setup {
        platform,
        criterion,
        copts,
        model,
        free,
    } = setup(args)?;
    let (platform, model, free, copts) = (&platform, &model, &free[..], &copts);
    // The one pose reader and its range rules (as ik and check).
    let fixed: Vec<Pose> = super::io::read_pose_rows_for(existing, platform)?
        .into_iter()
        .map(|(_, a)| super::io::pose_from(a))
        .collect();
    let sopts = SelectOptions {
        count: add + fixed.len(),
        criterion,
        ..SelectOptions::default()
    };
    sopts
        .validate(args.candidates + fixed.len(), free.len())
        .map_err(input)?;
    if add == 0 || add > args.candidates {
        return Err(CliError::Arg {
            arg: "--add".into(),
            message: format!(
                "must be in 1..={} (the number of --candidates), got {add}",
                args.candidates
            ),
        });
    }
    let (report_dir, report_out) = check_outputs(args, platform, global)?;
    // Work counted by every factor: candidates × poses of the union.
    stewart_opt::work::check_product(
        "candidate-pose pairs",
        &[
            ("candidates", copts.count as u64),
            ("add", (add + fixed.len()) as u64),
        ],
        stewart_opt::work::MAX_SELECTION_PAIRS,
    )?;
    // The estimate from a pilot of the same work (draws and a selection).
    let estimate = stewart_opt::calibration::select::selection_estimate(
        platform,
        model,
        free,
        platform.plate_radius(),
        copts,
        &sopts,
        &[add + fixed.len()],
    );
    super::announce(&estimate, global);
    let progress = bar(global.quiet, "candidates");
    let set = sample_candidates(platform, copts, &progress).map_err(input)?;
    progress.finish_and_clear();
    let poses: Vec<Pose> = set.candidates.iter().map(|c| c.pose).collect();
    let scale = platform.plate_radius();
    let blocks = scaled_blocks(model, &poses, free, scale).map_err(input)?;
    let fixed_blocks = scaled_blocks(model, &fixed, free, scale)
        .map_err(|e| CliError::Input(format!("{}: {e}", existing.display())))?;
    let a = augment(&blocks, &fixed_blocks, add, &sopts).map_err(input)?;
    let s = &a.selection;
    // Random additions of the same size, for comparison.
    let mut all = blocks.clone();
    all.extend(fixed_blocks.iter().cloned());
    let n = blocks.len();
    let mut random: Vec<f64> = (0..RANDOM_ADDITIONS as u64)
        .map(|r| {
            let mut idx = random_set(n, add, args.seed, r);
            idx.extend(n..n + fixed.len());
            criteria(&information(&all, &idx), idx.len()).get(criterion)
        })
        .collect();
    random.sort_by(f64::total_cmp);
    let median = random[random.len() / 2];
    let beaten = random.iter().filter(|&&v| v < s.value).count();
    let added: Vec<Pose> = s.indices.iter().map(|&i| poses[i]).collect();
    let mut written = None;
    if let Some(out) = &args.out {
        let text = stewart_opt::report::csv_text(&POSE_COLUMNS, added.iter().map(pose_row))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        write_new_file(out, "--out", &text)?;
        written = Some(out.display().to_string());
    }
    let unit = platform.units().as_str();
    let name = criterion.name();
    let mut report_path = None;
    if let (Some(_), Some(o)) = (&report_dir, &report_out) {
        let fail = |e: stewart_opt::report::ReportError| CliError::Failed(e.to_string());
        let mut rep =
            Report::in_dir(o, "select_poses_add", "Poses added to a measured set").map_err(fail)?;
        rep.text(&format!(
            "{} poses of `{}` are kept; {add} of {} candidates (relative margin >= {}, |angles| <= {} deg, seed {}) are added to maximise criterion {name} of the union ({} free parameters, scaled identification Jacobian: lengths in units of the plate radius {scale} {unit}, angles in rad).\n\n{name}: {} before, **{}** after ({:?}, {} exchanges); random additions of {add}: median {}, best {}; beaten: {beaten} of {RANDOM_ADDITIONS}. Rank {} → {} of {}.\n\nMeasure the poses of `added_poses.csv`; `all_poses.csv` is the union, for `observe --poses`.\n",
            fixed.len(), existing.display(), poses.len(), args.margin, args.max_angle, args.seed,
            free.len(), show(a.before.get(criterion)), show(s.value), s.status, s.exchanges,
            show(median), show(random.last().copied().unwrap_or(f64::NAN)),
            a.before.rank, s.criteria.rank, free.len(),
        ));
        for (file, (ia, ib), (la, lb)) in [
            ("added_poses_xy.svg", (0usize, 1usize), ("x", "y")),
            ("added_poses_xz.svg", (0, 2), ("x", "z")),
        ] {
            let pt = |p: &Pose| (p.position[ia], p.position[ib]);
            let mut plot = Plot::new(
                format!("existing and added poses, {la}{lb} view"),
                format!("{la} [{unit}]"),
                format!("{lb} [{unit}]"),
            )
            .with(
                Series::new("candidates", poses.iter().map(pt).collect())
                    .with_mark(Mark::Points)
                    .with_colour(7),
            )
            .with(
                Series::new("existing (measured)", fixed.iter().map(pt).collect())
                    .with_mark(Mark::Points)
                    .with_colour(0),
            )
            .with(
                Series::new("added (to measure)", added.iter().map(pt).collect())
                    .with_mark(Mark::Points)
                    .with_colour(1),
            );
            plot.equal_aspect = true;
            rep.plot(
                file,
                &plot,
                &format!("existing poses (blue), the added ones (red) and the candidates (grey), {la}{lb} view"),
            )
            .map_err(fail)?;
        }
        rep.csv(
            "added_poses.csv",
            &POSE_COLUMNS,
            added.iter().map(pose_row),
            &format!("the {add} poses to measure ({unit}, degrees)"),
        )
        .map_err(fail)?;
        rep.csv(
            "all_poses.csv",
            &POSE_COLUMNS,
            fixed.iter().chain(&added).map(pose_row),
            "the existing poses followed by the added ones",
        )
        .map_err(fail)?;
        let p = rep
            .finish(&format!("Platform {}", platform.name()), None)
            .map_err(fail)?;
        report_path = Some(p.display().to_string());
    }
    if global.json {
        print_json(&json!({
            "command": "select-poses",
            "mode": "add",
            "estimate": estimate,
            "platform": platform.name(),
            "units": unit,
            "criterion": name,
            "existing": {"file": existing.display().to_string(), "poses": fixed.len(),
                          "criteria": criteria_json(&a.before)},
            "add": add,
            "value": num(s.value),
            "value_before": num(a.before.get(criterion)),
            "criteria": criteria_json(&s.criteria),
            "status": s.status,
            "exchanges": s.exchanges,
            "random_additions": {"count": RANDOM_ADDITIONS, "median": num(median),
                                  "best": num(*random.last().unwrap_or(&f64::NAN)), "beaten": beaten},
            "poses": added.iter().zip(&s.indices).map(|(p, i)| {
                let v = p.to_array_deg();
                json!({"candidate": i, "x": v[0], "y": v[1], "z": v[2], "roll_deg": v[3],
                       "pitch_deg": v[4], "yaw_deg": v[5], "margin": set.candidates[*i].margin})
            }).collect::<Vec<_>>(),
            "out": written,
            "report_dir": report_path,
        }));
    } else {
        println!(
            "kept {} poses of {}; added {add}: {name} {} -> {} ({:?}); random additions: median {}, beaten {beaten} of {RANDOM_ADDITIONS}; rank {} -> {} of {}",
            fixed.len(),
            existing.display(),
            show(a.before.get(criterion)),
            show(s.value),
            s.status,
            show(median),
            a.before.rank,
            s.criteria.rank,
            free.len()
        );
        for p in &added {
            let v = p.to_array_deg();
            println!(
                "{:>12.6} {:>12.6} {:>12.6} {:>10.4} {:>10.4} {:>10.4}",
                v[0], v[1], v[2], v[3], v[4], v[5]
            );
        }
        if let Some(w) = written {
            println!("poses: {w}");
        }
        if let Some(r) = report_path {
            println!("report: {r}");
        }
    }
    if s.status == SelectStatus::RankDeficient {
        return Err(CliError::Failed(format!(
            "the union identifies only {} of the {} free parameters; narrow --free",
            s.criteria.rank,
            free.len()
        )));
    }
    Ok(())
}

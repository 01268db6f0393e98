//! `stewart-opt observe`: observability of a parameter set from one or more
//! pose sets, at a measurement noise (issue 17). The library does the work
//! (`calibration::pose_set::assess`, `report::observe`); this file parses,
//! calls and prints.

use super::calibration_args::{
    free_set, null_space_json, parameter_scales, FreeArgs, INDEX_DEFINITIONS,
};
use super::noise_args::{describe, NoiseArgs};
use super::{build_model, load_platform, print_json, CliError, Global, ModelArgs};
use serde_json::{json, Map, Value};
use std::path::PathBuf;
use stewart_opt::calibration::pose_set::{assess, best_set, AssessOptions, Assessment, MAX_POSES};
use stewart_opt::calibration::precision::WeakCombination;
use stewart_opt::calibration::{Observability, ObservabilityOptions};
use stewart_opt::model::ParameterKind;
use stewart_opt::pose::Pose;
use stewart_opt::report::observe::{shown, ObserveView, SetView};
use stewart_opt::report::Report;
use stewart_opt::KinematicModel;

/// Largest number of pose files compared.
const MAX_SETS: usize = 16;

/// A pose with `|cos pitch|` below this is at the angles' roll/yaw
/// singularity for `observe` (the pose residual's Jacobian grows as
/// 1/|cos pitch|: beyond 1e3 times its size at pitch 0).
const ANGLE_SINGULARITY_MARGIN: f64 = 1e-3;

/// Poses of the pilot run that times the work at start-up.
const PILOT_POSES: usize = 8;

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// CSV file(s) of poses (x,y,z,roll_deg,pitch_deg,yaw_deg) at which the parameters would be identified; several files (`--poses a.csv --poses b.csv` or `--poses a.csv b.csv`) are compared side by side.
    #[arg(long, value_name = "FILE.csv", required = true, num_args = 1..)]
    pub poses: Vec<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub free: FreeArgs,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Add the tracker-to-{B} and target-to-{P} transforms (6 + 6 unknowns) and show the gauge freedom they bring.
    #[arg(long)]
    pub frames: bool,
    /// Relative rank threshold (σ_i > tol·σ_1).
    #[arg(long, default_value = "1e-9")]
    pub rank_tolerance: f64,
    /// Report folder (default: reports/<platform name>_calibration/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// A finite number or `null`.
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

fn combination_json(w: &WeakCombination) -> Value {
    let mut top = Map::new();
    for (n, v) in &w.top {
        top.insert(n.clone(), json!(v));
    }
    json!({
        "std_error_scaled": w.std_error,
        "top": Value::Object(top),
        "rest_count": w.rest_count,
        "rest_max": w.rest_max,
        "text": w.text(),
    })
}

/// The JSON object of one set (the keys of the Interface section).
fn set_json(a: &Assessment, kinds: &[ParameterKind], recommendation: &str) -> Value {
    let o = &a.observability;
    let p = &a.precision;
    let named = |f: &dyn Fn(usize) -> Value| -> Value {
        let mut m = Map::new();
        for (c, n) in a.names.iter().enumerate() {
            m.insert(n.clone(), f(c));
        }
        Value::Object(m)
    };
    let null_space = null_space_json(o);
    json!({
        "rank": o.rank,
        "effective_rank": p.effective_rank,
        "parameters": a.names.len(),
        "poses": p.poses,
        "singular_values": o.singular_values,
        "threshold": o.threshold,
        "whitened_singular_values": p.whitened_singular_values,
        "noise_floor": p.noise_floor,
        "condition_number": o.condition_number,
        "condition_number_determined": o.condition_number_determined,
        "indices": o.indices,
        "expected_std_errors": named(&|c| p.expected_std_errors[c].map(|s| num(shown(kinds[c], s))).unwrap_or(Value::Null)),
        "expected_std_error_ratios": named(&|c| p.ratios[c].map(num).unwrap_or(Value::Null)),
        "parameter_status": named(&|c| json!(p.status[c].name())),
        "base_set": p.base_set(),
        "held": p.held(),
        "base_set_std_errors": named(&|c| p.base_std_errors[c].map(|s| num(shown(kinds[c], s))).unwrap_or(Value::Null)),
        "numerical_base_set": o.base_set,
        "poorly_identifiable": p.poor_combinations.iter().map(combination_json).collect::<Vec<_>>(),
        "unidentifiable": p.null_combinations.iter().map(combination_json).collect::<Vec<_>>(),
        "null_space": null_space,
        "null_space_text": o.null_space.iter().map(Observability::combination_text).collect::<Vec<_>>(),
        "criterion_D": p.criterion,
        "pose_contributions": p.pose_contributions.iter().map(|c| json!({
            "row": c.row, "leverage": c.leverage, "criterion_loss": c.criterion_loss,
            "rank": c.rank, "redundant": c.redundant,
        })).collect::<Vec<_>>(),
        "redundant_poses": p.redundant(),
        "weak_direction_poses": p.weak_direction_poses,
        "recommendation": recommendation,
    })
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let observability = ObservabilityOptions {
        rank_tolerance: args.rank_tolerance,
        ..Default::default()
    };
    observability.validate()?;
    if args.poses.len() > MAX_SETS {
        return Err(CliError::Arg {
            arg: "--poses".into(),
            message: format!(
                "at most {MAX_SETS} files are compared, got {}",
                args.poses.len()
            ),
        });
    }
    let unit = platform.units();
    let (noise, defaulted) = args.noise.with_case2_defaults(&platform)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports").join(format!("{}_calibration", platform.name()))
    });
    let out_dir = super::output_dir(&out, global)?;
    let model = build_model(&platform, &args.model)?;
    let free = free_set(&model, &args.free, args.model.model)?;
    let scales = parameter_scales(&model, &args.free)?;
    // Every pose file is read and checked before any work, by the one pose
    // reader and its range rules (as ik and check).
    let mut sets: Vec<Vec<Pose>> = Vec::new();
    let mut singular: Vec<String> = Vec::new();
    for f in &args.poses {
        let rows = super::io::read_pose_rows_for(f, &platform)?;
        let poses: Vec<Pose> = rows.iter().map(|(_, a)| super::io::pose_from(*a)).collect();
        if poses.is_empty() || poses.len() > MAX_POSES {
            return Err(CliError::Input(format!(
                "{}: needs 1 to {MAX_POSES} poses, has {}",
                f.display(),
                poses.len()
            )));
        }
        // Poses at the roll/yaw singularity of the angles (pitch ±90°): the
        // pose residual is differentiated through the angles, so its Jacobian
        // there is unbounded and the singular values say nothing of the
        // parameters.
        singular.extend(
            rows.iter()
                .zip(&poses)
                .filter(|(_, p)| p.angle_singularity_margin() < ANGLE_SINGULARITY_MARGIN)
                .map(|((line, _), _)| format!("{}:{line}", f.display())),
        );
        sets.push(poses);
    }
    if !singular.is_empty() {
        super::warn(&format!(
            "{} pose(s) at the roll/yaw singularity of the angles (pitch ±90°, |cos pitch| < {}): {}{}; the pose residual's Jacobian is unbounded there, so the singular values, rank and indices are not meaningful",
            singular.len(),
            stewart_opt::input::show(ANGLE_SINGULARITY_MARGIN),
            singular.iter().take(5).cloned().collect::<Vec<_>>().join(", "),
            if singular.len() > 5 { ", …" } else { "" }
        ));
    }
    // The work counted as it is done (every factor): a Jacobian of 6 rows a
    // pose and a column a free parameter (12 more with --frames), per set.
    let columns = free.len() + if args.frames { 12 } else { 0 };
    let total_poses: usize = sets.iter().map(Vec::len).sum();
    // Memory: the Jacobian of every set's poses and the copies held.
    stewart_opt::work::check_product(
        "bytes of peak memory",
        &[
            ("poses", total_poses as u64),
            ("", 6),
            ("free", columns as u64),
            ("", 8 * stewart_opt::work::OBSERVE_JACOBIAN_COPIES),
        ],
        stewart_opt::work::MAX_MEMORY_BYTES,
    )?;
    let options = AssessOptions {
        frames: args.frames,
        observability,
        ..Default::default()
    };
    // The estimate from two pilots of the same work (the first poses, and
    // twice as many): a set's factorisations cost the same whatever its
    // poses, its Jacobian and leverages cost per pose.
    let k = sets[0].len().min(PILOT_POSES);
    let k2 = sets[0].len().min(2 * PILOT_POSES);
    let count = stewart_opt::work::Count::fixed(
        "observe",
        "poses",
        total_poses as u64,
        format!("({columns} columns, {} set(s))", sets.len()),
    );
    let (estimate, _) = stewart_opt::work::timed_affine(
        count,
        sets.len() as u64,
        (k as u64, || {
            assess(&model, &sets[0][..k], &free, &scales, &noise, &options).is_ok()
        }),
        (k2 as u64, || {
            assess(&model, &sets[0][..k2], &free, &scales, &noise, &options).is_ok()
        }),
    );
    super::announce(&estimate, global);
    let mut results = Vec::new();
    for (f, poses) in args.poses.iter().zip(&sets) {
        let a = assess(&model, poses, &free, &scales, &noise, &options)
            .map_err(|e| CliError::Failed(format!("{}: {e}", f.display())))?;
        results.push(a);
    }
    let kinds = results[0].kinds.clone();
    let noise_text = describe(&noise, unit, &defaulted);
    let recs: Vec<String> = args
        .poses
        .iter()
        .zip(&results)
        .map(|(f, a)| {
            let hint = format!(
                "`stewart-opt select-poses {} --add K --poses {}` chooses K poses that most improve this set",
                args.platform.display(),
                f.display()
            );
            let gauge = a.observability.null_space.len();
            if args.frames && gauge > 0 {
                a.precision
                    .gauge_recommendation(gauge, &a.scales, &noise_text, &hint)
            } else {
                a.precision.recommendation(&noise_text, &hint)
            }
        })
        .collect();
    let keys: Vec<String> = (1..=results.len()).map(|i| format!("set{i}")).collect();
    let several = results.len() > 1;
    let comparison = several.then(|| {
        let b = best_set(&results);
        let p = &results[b].precision;
        format!(
            "Of the {} pose sets, {} (`{}`, {} poses) determines the most: {} of {} parameters to better than their scale, effective rank {}.",
            results.len(),
            keys[b],
            args.poses[b].display(),
            p.poses,
            p.counts().0,
            p.names.len(),
            p.effective_rank
        )
    });
    let noise_json = json!({
        "position": noise.position,
        "rotation_deg": noise.rotation.map(f64::to_degrees),
        "reading": noise.reading,
        "defaulted": defaulted,
        "text": noise_text,
    });
    let mut doc = if several {
        let list: Vec<Value> = results
            .iter()
            .zip(&recs)
            .zip(&args.poses)
            .zip(&keys)
            .map(|(((a, r), f), k)| {
                let mut v = set_json(a, &kinds, r);
                v["file"] = json!(f.display().to_string());
                v["set"] = json!(k);
                v
            })
            .collect();
        json!({
            "sets": list,
            "best_set": keys[best_set(&results)],
            "recommendation": comparison.clone(),
        })
    } else {
        let mut v = set_json(&results[0], &kinds, &recs[0]);
        v["file"] = json!(args.poses[0].display().to_string());
        v
    };
    doc["angle_singular_poses"] = json!(singular);
    doc["estimate"] = json!(estimate);
    doc["command"] = json!("observe");
    doc["platform"] = json!(platform.name());
    doc["model"] = json!(model.model_name());
    doc["units"] = json!(unit.as_str());
    doc["angle_unit"] = json!("deg");
    doc["noise"] = noise_json;
    doc["rank_tolerance"] = json!(args.rank_tolerance);
    doc["frames"] = json!(args.frames);
    if args.frames {
        doc["gauge_dimension"] = json!(results[0].observability.null_space.len());
    }
    let fail = |e: stewart_opt::report::ReportError| CliError::Failed(e.to_string());
    let mut notes = String::new();
    if args.frames {
        notes.push_str(&format!("\nWith `--frames` the tracker-to-{{B}} (`tracker.*`) and target-to-{{P}} (`plate_target.*`) transforms are unknowns (at the identity). Rigid motions of all base joints (compensated by the tracker frame) and of all plate joints (compensated by the target frame) then change no measurement: a gauge freedom of up to 6 + 6 directions; here the null space has dimension {}. `identify --frames` fixes it itself, holding as many joint parameters as the gauge has directions (chosen by column-pivoted QR of the null space, listed in `gauge_fixed`): leave `--free` at its default (holding three base and three plate joints, 18 parameters, would hold more than the gauge needs).\n", results[0].observability.null_space.len()));
    }
    notes.push('\n');
    notes.push_str(INDEX_DEFINITIONS);
    let views: Vec<SetView> = results
        .iter()
        .zip(&sets)
        .zip(&recs)
        .zip(&args.poses)
        .zip(&keys)
        .map(|((((a, poses), r), f), k)| SetView {
            label: f.display().to_string(),
            key: k.clone(),
            poses,
            assessment: a,
            recommendation: r.clone(),
        })
        .collect();
    let view = ObserveView {
        model: model.model_name(),
        unit: unit.as_str(),
        kinds: &kinds,
        scales_from: match &args.free.tolerances {
            Some(t) => format!("the tolerances of `{}`", t.display()),
            None => {
                "the model's default scales (1e-3 of the characteristic length, 1e-3 rad)".into()
            }
        },
        noise: noise_text.clone(),
        sets: views,
        comparison: comparison.clone(),
        notes,
    };
    let mut rep = Report::in_dir(&out_dir, "observe", "Observability").map_err(fail)?;
    stewart_opt::report::observe::write(&mut rep, &view).map_err(fail)?;
    rep.json(
        "observe.json",
        &super::without_timing(&doc),
        "the JSON result of observe (without the timed work estimate, so the report is reproducible)",
    )
        .map_err(fail)?;
    let dir = rep
        .finish(&format!("stewart-opt reports: {}", platform.name()), None)
        .map_err(fail)?;
    if global.json {
        print_json(&doc);
        return Ok(());
    }
    if let Some(c) = &comparison {
        println!("{c}");
    }
    for ((a, r), k) in results.iter().zip(&recs).zip(&keys) {
        let o = &a.observability;
        let p = &a.precision;
        if several {
            println!("{k}:");
        }
        println!("{r}");
        println!(
            "rank {} of {} (threshold {:.3e}), effective rank {} (noise floor), condition number {}",
            o.rank,
            a.names.len(),
            o.threshold,
            p.effective_rank,
            o.condition_number
                .map(|c| format!("{c:.4e}"))
                .unwrap_or_else(|| "infinite".into())
        );
        println!(
            "O1 {:.4e}  O2 {:.4e}  O3 {:.4e}  O4 {:.4e}  O5 {:.4e}",
            o.indices.O1, o.indices.O2, o.indices.O3, o.indices.O4, o.indices.O5
        );
        println!("recommended set: {}", p.base_set().join(","));
    }
    println!("report: {}", dir.display());
    Ok(())
}

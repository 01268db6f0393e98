//! `stewart-opt identify`: parameter identification from measurements
//! (chapter 5), and the helpers `observe` shares with it.

use super::calibration_args::{free_set, null_space_json, parameter_scales, FreeArgs};
use super::noise_args::NoiseArgs;
use super::{build_model, check_new_file, load_platform, print_json, CliError, Global, ModelArgs};
use clap::ValueEnum;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};
use stewart_opt::calibration::campaign::Campaign;
use stewart_opt::calibration::identify::sanity;
use stewart_opt::calibration::measurements::declared_unit;
use stewart_opt::calibration::{
    identify, scales, validate, Identification, IdentifyOptions, Loss, MeasurementLimits,
    Measurements, Method, NoiseModel, Observability, Observation, PredictionErrors, Regularisation,
    ResidualKind, Validation,
};
use stewart_opt::model::{Model, ParameterKind};
use stewart_opt::report::identify::{noise_text, parameter_error, IdentifyView};
use stewart_opt::report::Report;
use stewart_opt::tolerance::ToleranceProblem;
use stewart_opt::{KinematicModel, Platform};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ResidualArg {
    /// Measured pose against forward kinematics of the readings (eqs. 5.3-5.12); right when the pose measurement is noisy.
    Pose,
    /// Readings against inverse kinematics of the measured pose; right when the readings are noisy.
    Inverse,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    GaussNewton,
    LevenbergMarquardt,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LossArg {
    /// Plain least squares.
    Linear,
    Huber,
    Cauchy,
    SoftL1,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RegulariseArg {
    None,
    /// Truncated-SVD Gauss-Newton (undetermined directions stay at their start values).
    Tsvd,
    /// Tikhonov toward nominal, the tolerances (or default scales) as prior widths.
    Tikhonov,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// Measurements CSV: x,y,z,roll_deg,pitch_deg,yaw_deg,l1..l6 (or qw,qx,qy,qz for the angles, or x,y,z of a target only).
    pub measurements: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub free: FreeArgs,
    /// Residual.
    #[arg(long, value_enum, default_value = "pose")]
    pub residual: ResidualArg,
    /// Least-squares solver.
    #[arg(long, value_enum, default_value = "levenberg-marquardt")]
    pub method: MethodArg,
    /// Regularisation for rank-deficient parameter sets.
    #[arg(long, value_enum, default_value = "none")]
    pub regularise: RegulariseArg,
    /// Tikhonov weight w (prior rows √w·(u − nominal)/scale, in the first channel's unit²); default: chosen by generalised cross-validation in whitened units (noise-aware).
    #[arg(long)]
    pub tikhonov_weight: Option<f64>,
    /// Relative singular value threshold of --regularise tsvd; default: noise-aware (keep the directions whose whitened singular value is above 1, i.e. above the noise).
    #[arg(long)]
    pub tsvd_tolerance: Option<f64>,
    /// Identify the tracker frame and the target's frame too (6 + 6 unknowns for full-pose rows, 6 + target offset for position-only rows), from a closed-form registration (any tracker pose); their gauge freedom is fixed by the program, which holds as many joint parameters at their start values (listed as gauge_fixed). Leave --free at its default.
    #[arg(long)]
    pub frames: bool,
    /// With --frames: a known start of the tracker frame, the pose of {B} in the tracker's frame: x,y,z,roll,pitch,yaw (platform unit, degrees).
    #[arg(long, value_name = "X,Y,Z,ROLL,PITCH,YAW")]
    pub tracker_frame: Option<String>,
    /// Start of the target's offset in {P}: x,y,z (platform unit).
    #[arg(long, value_name = "X,Y,Z")]
    pub target_offset: Option<String>,
    #[command(flatten)]
    pub noise: NoiseArgs,
    /// Campaign file (TOML): `[noise]` position, rotation_deg, reading (1σ, platform unit / degrees) and the measurement file's `units`; the --noise-* and --units flags override it.
    #[arg(long, value_name = "FILE.toml")]
    pub campaign: Option<PathBuf>,
    /// Robust loss (per measurement row, by iteratively reweighted least squares).
    #[arg(long, value_enum, default_value = "linear")]
    pub loss: LossArg,
    /// Scale of the robust loss, in σ of a row's standardised residual.
    #[arg(long, value_name = "K", default_value_t = 2.0)]
    pub loss_scale: f64,
    /// Unit of the measurement file's lengths (positions and readings), converted to the platform's; default: a `# units = mm` header comment, else the platform's unit.
    #[arg(long, value_name = "UNIT")]
    pub units: Option<String>,
    /// Held-out measurements (same format): predicted pose errors before and after identification.
    #[arg(long, value_name = "FILE.csv")]
    pub validate: Option<PathBuf>,
    /// Write no report folder (the JSON and text output only).
    #[arg(long)]
    pub no_report: bool,
    /// Iteration limit (1..=10000).
    #[arg(long, default_value_t = 50)]
    pub max_iterations: u64,
    /// True parameters (a parameter file) for simulated data: parameter errors before and after, per iteration.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Report folder (default: reports/<platform name>_calibration/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the identified parameters as a parameter file (never overwrites).
    #[arg(long, value_name = "FILE")]
    pub out_params: Option<PathBuf>,
}

/// Write `text` to the new file `path` given to `--out-params` (the one
/// race-free writer, [`super::write_new_file`]).
pub fn write_new(path: &Path, text: &str) -> Result<(), CliError> {
    super::write_new_file(path, "--out-params", text)
}

/// A value in file units: degrees for angles.
pub fn shown(kind: ParameterKind, v: f64) -> f64 {
    match kind {
        ParameterKind::Angle => v.to_degrees(),
        _ => v,
    }
}

/// The observability part of the JSON (keys of the issue).
pub fn observability_json(o: &Observability) -> Value {
    let combos = null_space_json(o);
    json!({
        "rank": o.rank,
        "parameters": o.names.len(),
        "singular_values": o.singular_values,
        "threshold": o.threshold,
        "condition_number": o.condition_number,
        "condition_number_determined": o.condition_number_determined,
        "indices": o.indices,
        "null_space": combos,
        "null_space_text": o.null_space.iter().map(Observability::combination_text).collect::<Vec<_>>(),
        "base_set": o.base_set,
    })
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let clock = stewart_opt::calibration::identify::driver::Profile::start();
    let platform = load_platform(&args.platform)?;
    // The noise flags by the one range of every command (and the campaign
    // file's).
    let flags = args.noise.given(&platform)?;
    let v = args.loss_scale;
    if !(v.is_finite() && v > 0.0 && v < 1e12) {
        return Err(CliError::Arg {
            arg: "--loss-scale".into(),
            message: format!("must be a positive number, got {v}"),
        });
    }
    let tracker_start = match &args.tracker_frame {
        Some(t) => {
            let v = numbers(t, 6, "--tracker-frame")?;
            Some(stewart_opt::Pose::from_rpy_deg(
                v[0], v[1], v[2], v[3], v[4], v[5],
            ))
        }
        None => None,
    };
    if tracker_start.is_some() && !args.frames {
        return Err(CliError::Arg {
            arg: "--tracker-frame".into(),
            message: "needs --frames".into(),
        });
    }
    let target_start = match &args.target_offset {
        Some(t) => {
            let v = numbers(t, 3, "--target-offset")?;
            nalgebra::Vector3::new(v[0], v[1], v[2])
        }
        None => nalgebra::Vector3::zeros(),
    };
    let campaign = match &args.campaign {
        Some(p) => Some(Campaign::from_file(p, &platform).map_err(CliError::File)?),
        None => None,
    };
    let file_unit = match &args.units {
        Some(u) => Some(parse_unit(u).ok_or_else(|| CliError::Arg {
            arg: "--units".into(),
            message: format!("unknown unit `{u}` (one of in, ft, mm, m)"),
        })?),
        None => campaign.and_then(|c| c.units),
    };
    // The noise: a flag overrides the campaign file, channel by channel.
    let from_file = campaign.map(|c| c.noise).unwrap_or_default();
    let noise = flags.or(&from_file);
    let noise_source = noise_sources(&flags, &from_file, args.campaign.as_deref());
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports").join(format!("{}_calibration", platform.name()))
    });
    let out_dir = if args.no_report {
        None
    } else {
        Some(super::output_dir(&out, global)?)
    };
    if let Some(p) = &args.out_params {
        check_new_file(p, "--out-params")?;
        check_new_file(
            &not_converged_name(p),
            "--out-params (its not-converged name)",
        )?;
    }
    let model = build_model(&platform, &args.model)?;
    let truth = match &args.truth {
        Some(p) => Some(super::load_model(
            &platform,
            args.model.model,
            Some(p),
            "--truth",
        )?),
        None => None,
    };
    let free = free_set(&model, &args.free, args.model.model)?;
    let scales = parameter_scales(&model, &args.free)?;
    // A zero tolerance is an exactly known parameter: the library holds it.
    let tolerances = match &args.free.tolerances {
        Some(p) => Some(scales::raw_tolerances(
            &model,
            &ToleranceProblem::from_file(p)?.tolerances,
        )),
        None => None,
    };
    let (lmin, lmax) = (platform.limits().l_min, platform.limits().l_max);
    let limits = MeasurementLimits::for_platform(&platform, model.characteristic_length());
    let units_of = |path: &Path| -> Result<stewart_opt::units::Unit, CliError> {
        if let Some(u) = file_unit {
            return Ok(u);
        }
        let text = stewart_opt::input::read_text(path).map_err(CliError::File)?;
        match declared_unit(&text) {
            None => Ok(platform.units()),
            Some(Ok(u)) => Ok(u),
            Some(Err((line, v))) => Err(CliError::Input(format!(
                "{}: line {line}: unknown unit `{v}` in the units comment (one of in, ft, mm, m)",
                path.display()
            ))),
        }
    };
    let typical = 0.5 * (lmin + lmax);
    let read = |path: &Path| -> Result<Measurements, CliError> {
        let unit = units_of(path)?;
        let factor = unit.factor_to(platform.units());
        // Read in the file's unit, then convert; the plausibility limits
        // apply after the conversion, and a failure hints at a unit slip.
        let raw_limits = MeasurementLimits {
            readings: None,
            max_coordinate: 1e12,
            ..limits
        };
        let mut d = Measurements::from_file(path, &raw_limits).map_err(CliError::File)?;
        d.scale_lengths(factor);
        for m in &d.rows {
            let c = match &m.observation {
                Observation::Pose(p) => p.position,
                Observation::Position(c) => *c,
            };
            if let Some(k) = (0..3).find(|&k| c[k].abs() > limits.max_coordinate) {
                let hint = sanity::unit_hint(&d, typical, platform.units())
                    .map(|h| format!("; {h}"))
                    .unwrap_or_default();
                return Err(CliError::Input(format!(
                    "{}: line {}: {}: {} {} is beyond ±{} {}{hint}",
                    path.display(),
                    m.line,
                    ["x", "y", "z"][k],
                    c[k],
                    platform.units().as_str(),
                    limits.max_coordinate,
                    platform.units().as_str(),
                )));
            }
        }
        if let Some((lo, hi)) = limits.readings {
            for m in &d.rows {
                if let Some(k) = (0..6).find(|&k| !(lo..=hi).contains(&m.readings[k])) {
                    let hint = sanity::unit_hint(&d, typical, platform.units())
                        .map(|h| format!("; {h}"))
                        .unwrap_or_default();
                    return Err(CliError::Input(format!(
                        "{}: line {}: l{}: reading {} {} outside the plausible range [{lo}, {hi}] {}{hint}",
                        path.display(),
                        m.line,
                        k + 1,
                        m.readings[k],
                        platform.units().as_str(),
                        platform.units().as_str(),
                    )));
                }
            }
        }
        Ok(d)
    };
    let hints = |d: &Measurements| -> String {
        let mut h = String::new();
        if let Some(u) = sanity::unit_hint(d, typical, platform.units()) {
            h.push_str(&format!("; hint: {u}"));
        }
        if !args.frames {
            if let Some((i, j)) = sanity::swapped_legs(&model, d) {
                h.push_str(&format!(
                    "; hint: the readings fit far better with columns l{i} and l{j} swapped (legs {i} and {j} swapped in the file?)"
                ));
            }
        }
        h
    };
    let options = IdentifyOptions {
        residual: match args.residual {
            ResidualArg::Pose => ResidualKind::Pose,
            ResidualArg::Inverse => ResidualKind::Inverse,
        },
        method: match args.method {
            MethodArg::GaussNewton => Method::GaussNewton,
            MethodArg::LevenbergMarquardt => Method::LevenbergMarquardt,
        },
        regularisation: match args.regularise {
            RegulariseArg::None => Regularisation::None,
            RegulariseArg::Tsvd => match args.tsvd_tolerance {
                Some(tolerance) => Regularisation::TruncatedSvd { tolerance },
                None => Regularisation::TruncatedSvdNoise,
            },
            RegulariseArg::Tikhonov => match args.tikhonov_weight {
                Some(weight) => Regularisation::Tikhonov { weight },
                None => Regularisation::TikhonovGcv,
            },
        },
        max_iterations: args.max_iterations,
        scales: Some(scales.clone()),
        tolerances,
        frames: args.frames,
        tracker_start,
        target_start,
        noise,
        loss: match args.loss {
            LossArg::Linear => Loss::Linear,
            LossArg::Huber => Loss::Huber,
            LossArg::Cauchy => Loss::Cauchy,
            LossArg::SoftL1 => Loss::SoftL1,
        },
        loss_scale: args.loss_scale,
        ..Default::default()
    };
    // Every option is checked (the library's one rule) before the data are read.
    options.validate()?;
    let data = read(&args.measurements)?;
    let validation_data = match &args.validate {
        Some(p) => Some(read(p)?),
        None => None,
    };
    // The work counted as it is done (every factor): a Jacobian of up to
    // 6 rows a measurement and a column an unknown (free parameters, the
    // 12 frame unknowns, a target point's 3), each iteration.
    let columns = free.len() + if args.frames { 12 } else { 0 } + 3;
    // Memory (rows × columns × the copies held) and time (entries ×
    // iterations) capped, then estimated from a pilot (issue 20).
    stewart_opt::calibration::identify::check_identify_work(
        data.rows.len(),
        columns,
        options.max_iterations,
    )
    .map_err(stewart_opt::Error::from)?;
    let estimate = stewart_opt::calibration::identify::identify_estimate(
        &model, &data, &free, &scales, &options, columns,
    );
    super::announce(&estimate, global);
    clock.mark("CLI: reading, checks, pilot estimate");
    // A library error keeps its kind (bad input 2, failed computation 1);
    // the unit-slip and swapped-leg hints are added to its message.
    let r = identify(&model, &data, &free, &options).map_err(|e| {
        let e = stewart_opt::Error::from(e);
        let h = hints(&data);
        if h.is_empty() {
            CliError::Lib(e)
        } else if e.exit_code() == 1 {
            CliError::Failed(format!("{}: {e}{h}", args.measurements.display()))
        } else {
            CliError::Input(format!("{}: {e}{h}", args.measurements.display()))
        }
    })?;
    clock.mark("CLI: identify() total");
    for w in &r.warnings {
        super::warn(w);
    }
    let hint_text = hints(&data);
    if r.status.is_success() && !hint_text.is_empty() {
        super::warn(hint_text.trim_start_matches("; "));
    }
    let validation = validation_data
        .as_ref()
        .map(|v| validation_json(&validate(&model, &r, v, &options.fk), v));
    let units = platform.units().as_str();
    let kinds = model.parameter_kinds();
    let kind_of = |c: usize| unknown_kind(&r, &kinds, c);
    let start = model.parameters();
    let mut params = Map::new();
    let mut errs = Map::new();
    for (c, name) in r.names.iter().enumerate() {
        params.insert(name.clone(), json!(shown(kind_of(c), r.values[c])));
        errs.insert(
            name.clone(),
            json!(r.std_errors[c].map(|s| shown(kind_of(c), s))),
        );
    }
    let truth_u = truth.as_ref().map(|t| t.parameters());
    let free_error = |vals: &[f64]| -> Option<f64> {
        truth_u
            .as_ref()
            .map(|t| parameter_error(t.as_slice(), scales.as_slice(), &r.free, vals))
    };
    let history: Vec<Value> = r
        .history
        .iter()
        .map(|h| json!({"iteration": h.iteration, "residual_rms": h.residual_rms, "parameter_error_scaled": free_error(&h.free_values)}))
        .collect();
    let determined = r.observability.base_set.clone();
    let undetermined = r.observability.undetermined();
    let doc = json!({
        "command": "identify",
        "platform": platform.name(),
        "units": units,
        "angle_unit": "deg",
        "model": model.model_name(),
        "measurements": args.measurements.display().to_string(),
        "poses": data.rows.len(),
        "residual": options.residual,
        "method": options.method,
        "regularisation": options.regularisation,
        "tikhonov_lambda": r.tikhonov_lambda,
        "status": r.status.name(),
        "estimate": estimate,
        "status_detail": r.status,
        "parameters": params,
        "std_errors": errs,
        "rank": r.rank,
        "condition_number": r.condition_number,
        "iterations": r.iterations,
        "residual_rms_before": r.residual_rms_before,
        "residual_rms_after": r.residual_rms_after,
        "final_step_scaled": r.final_step,
        "determined": determined,
        "frames": frames_json(&r, units),
        "noise": noise_json(&r, &noise_source),
        "loss": {"kind": r.loss.name(), "scale_sigma": options.loss_scale},
        "residuals": r.residuals,
        "outliers": r.outliers,
        "validation": validation,
        "warnings": r.warnings,
        "hint": (!hint_text.is_empty()).then(|| hint_text.trim_start_matches("; ").to_string()),
        "gauge_fixed": r.gauge_fixed,
        "undetermined": undetermined,
        "null_space": observability_json(&r.observability)["null_space"],
        "history": history,
        "out_params": args.out_params.as_ref().map(|p| p.display().to_string()),
    });
    clock.mark("CLI: validation, JSON document");
    // Report folder.
    let dir = match &out_dir {
        None => None,
        Some(out_dir) => {
            let fail = |e: stewart_opt::report::ReportError| CliError::Failed(e.to_string());
            let mut rep =
                Report::in_dir(out_dir, "identify", "Parameter identification").map_err(fail)?;
            let view = IdentifyView {
                result: &r,
                options: &options,
                model: model.model_name(),
                unit: units,
                measurements: args.measurements.display().to_string(),
                poses: data.rows.len(),
                frames: args.frames,
                start: start.as_slice(),
                truth: truth_u.as_ref().map(|t| t.as_slice()),
                scales: scales.as_slice(),
                noise_source: noise_source_text(&noise_source),
            };
            stewart_opt::report::identify::write(&mut rep, &view).map_err(fail)?;
            rep.json("identify.json", &super::without_timing(&doc), "the JSON result of identify (without the timed work estimate, so the report is reproducible)")
                .map_err(fail)?;
            Some(
                rep.finish(&format!("stewart-opt reports: {}", platform.name()), None)
                    .map_err(fail)?,
            )
        }
    };
    // Parameter file: under a name that says not-converged when it is not.
    let mut doc = doc;
    if let Some(p) = &args.out_params {
        let target = if r.status.is_success() {
            p.clone()
        } else {
            not_converged_name(p)
        };
        doc["out_params"] = json!(target.display().to_string());
        let text = r.model.to_params_toml(platform.units());
        write_new(&target, &text)?;
    }
    let failure = (!r.status.is_success()).then(|| {
        CliError::Failed(format!(
            "identification {} (rank {} of {}, final step {}){hint_text}",
            r.status.name(),
            r.rank,
            r.names.len(),
            stewart_opt::input::show(r.final_step)
        ))
    });
    clock.mark("CLI: report, parameter file");
    if global.json {
        match &failure {
            // The result beside the error: nothing is lost.
            Some(e) => {
                let mut err = e.to_json();
                err["result"] = doc;
                print_json(&err);
            }
            None => print_json(&doc),
        }
    } else {
        print_text(&r, &platform, &kinds, dir.as_deref());
        print_before_after(&doc, units);
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// `name.not-converged.ext` beside `path`: where the parameters of a run
/// that did not converge are written.
pub fn not_converged_name(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.not-converged{ext}"))
}

fn parse_unit(u: &str) -> Option<stewart_opt::units::Unit> {
    use stewart_opt::units::Unit;
    match u {
        "ft" => Some(Unit::Ft),
        "in" => Some(Unit::In),
        "mm" => Some(Unit::Mm),
        "m" => Some(Unit::M),
        _ => None,
    }
}

/// `k` comma-separated finite numbers of `flag`.
fn numbers(text: &str, k: usize, flag: &str) -> Result<Vec<f64>, CliError> {
    let bad = |m: String| CliError::Arg {
        arg: flag.into(),
        message: m,
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|c| {
            c.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && v.abs() < 1e9)
                .ok_or_else(|| bad(format!("`{}` is not a finite number", c.trim())))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != k {
        return Err(bad(format!(
            "needs {k} comma-separated numbers, got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// The identified frames with standard errors (translations in the
/// platform unit, roll/pitch/yaw and rotation vectors in degrees).
fn frames_json(r: &Identification<Model>, units: &str) -> Value {
    let Some(f) = &r.frames else {
        return Value::Null;
    };
    let se = |name: &str| -> Value {
        let c = r.names.iter().position(|n| n == name);
        // in the unknown's unit: degrees for the rotation vectors (the kinds
        // the identification carries, not guessed from the names)
        match c.and_then(|c| r.std_errors[c].map(|s| (c, s))) {
            Some((c, s)) => json!(shown(r.kinds[c], s)),
            None => Value::Null,
        }
    };
    let pose = |p: &stewart_opt::Pose, prefix: &str, rotation: bool| -> Value {
        let a = p.to_array_deg();
        let mut o = json!({
            "x": a[0], "y": a[1], "z": a[2],
            "std_errors": {
                "x": se(&format!("{prefix}.x")), "y": se(&format!("{prefix}.y")), "z": se(&format!("{prefix}.z")),
            },
        });
        if rotation {
            let v = stewart_opt::pose::log_so3(p.rotation.matrix());
            o["roll_deg"] = json!(a[3]);
            o["pitch_deg"] = json!(a[4]);
            o["yaw_deg"] = json!(a[5]);
            o["rotation_vector_deg"] =
                json!([v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()]);
            o["std_errors"]["rx_deg"] = se(&format!("{prefix}.rx"));
            o["std_errors"]["ry_deg"] = se(&format!("{prefix}.ry"));
            o["std_errors"]["rz_deg"] = se(&format!("{prefix}.rz"));
        }
        o
    };
    let point = r.target.is_some();
    let start = r.frames_start.map(|s| {
        let a = s.tracker.to_array_deg();
        json!({"x": a[0], "y": a[1], "z": a[2], "roll_deg": a[3], "pitch_deg": a[4], "yaw_deg": a[5]})
    });
    json!({
        "tracker": pose(&f.tracker, "tracker", true),
        "target": if point { pose(&f.target, "target", false) } else { pose(&f.target, "plate_target", true) },
        "tracker_start": start,
        "units": units,
        "meaning": "tracker: pose of {B} in the tracker frame (a measurement is tracker·X·target); target: the target frame (or point) in {P}",
    })
}

/// Where each channel's σ was given: `command line`, the campaign file,
/// or `None` (not given: estimated).
type NoiseSources = [Option<String>; 3];

fn noise_sources(flags: &NoiseModel, file: &NoiseModel, campaign: Option<&Path>) -> NoiseSources {
    let pick = |f: Option<f64>, c: Option<f64>| {
        if f.is_some() {
            Some("the command line".to_string())
        } else if c.is_some() {
            campaign.map(|p| format!("campaign file `{}`", p.display()))
        } else {
            None
        }
    };
    [
        pick(flags.position, file.position),
        pick(flags.rotation, file.rotation),
        pick(flags.reading, file.reading),
    ]
}

/// `position and rotation from the command line; reading from campaign
/// file `c.toml``, or `None` when nothing was given.
fn noise_source_text(s: &NoiseSources) -> Option<String> {
    let names = ["position", "rotation", "reading"];
    let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
    for (k, src) in s.iter().enumerate() {
        if let Some(src) = src {
            match groups.iter_mut().find(|(g, _)| g == src) {
                Some((_, v)) => v.push(names[k]),
                None => groups.push((src.clone(), vec![names[k]])),
            }
        }
    }
    (!groups.is_empty()).then(|| {
        groups
            .iter()
            .map(|(src, v)| format!("{} from {src}", v.join(" and ")))
            .collect::<Vec<_>>()
            .join("; ")
    })
}

/// The noise model used, per channel (given or estimated, and where given).
fn noise_json(r: &Identification<Model>, sources: &NoiseSources) -> Value {
    let n = &r.noise;
    let e = n.estimated;
    json!({
        "position": n.sigma.position,
        "rotation_deg": n.sigma.rotation.map(f64::to_degrees),
        "reading": n.sigma.reading,
        "estimated": {"position": e[0], "rotation": e[1], "reading": e[2]},
        "given_in": {"position": sources[0], "rotation": sources[1], "reading": sources[2]},
        "variance_factor": n.variance_factor.is_finite().then_some(n.variance_factor),
        "passes": n.passes,
    })
}

/// The `validation` object of the JSON: the held-out rows' predicted pose
/// errors before and after ([`stewart_opt::calibration::validate`]).
fn validation_json(v: &Validation, data: &Measurements) -> Value {
    let errors = |e: &PredictionErrors| {
        json!({
            "position_rms": e.position_rms,
            "rotation_rms_deg": e.rotation_rms.map(f64::to_degrees),
            "position_max": e.position_max,
            "rows": e.rows,
            "failed": e.failed,
        })
    };
    json!({
        "file": data.file.display().to_string(),
        "rows": v.rows,
        "before": errors(&v.before),
        "before_frames": v.before_frames.name(),
        "before_note": v.before_frames.note(),
        "after": errors(&v.after),
    })
}

/// Kind of unknown `c`, as the identification reports it
/// ([`Identification::kinds`]).
fn unknown_kind(r: &Identification<Model>, _kinds: &[ParameterKind], c: usize) -> ParameterKind {
    r.kinds[c]
}

fn print_text(
    r: &Identification<Model>,
    platform: &Platform,
    kinds: &[ParameterKind],
    dir: Option<&Path>,
) {
    let units = platform.units().as_str();
    println!(
        "status: {}  rank {} of {}  iterations {}",
        r.status.name(),
        r.rank,
        r.names.len(),
        r.iterations
    );
    println!(
        "residual RMS: {:.4e} -> {:.4e} {units}",
        r.residual_rms_before, r.residual_rms_after
    );
    println!(
        "{:<12} {:>18} {:>12}   ({units}, deg)",
        "parameter", "identified", "std error"
    );
    for (c, n) in r.names.iter().enumerate() {
        let k = unknown_kind(r, kinds, c);
        let se = r.std_errors[c]
            .map(|s| format!("{:.3e}", shown(k, s)))
            .unwrap_or_else(|| "-".into());
        println!("{n:<12} {:>18.10} {se:>12}", shown(k, r.values[c]));
    }
    for c in &r.observability.null_space {
        println!("undetermined: {}", Observability::combination_text(c));
    }
    if !r.gauge_fixed.is_empty() {
        println!("gauge fixed by holding: {}", r.gauge_fixed.join(", "));
    }
    println!("noise (1σ): {}", noise_text(r, units));
    for o in &r.outliers {
        println!(
            "outlier: row {} (line {}), standardised residual {:.1}",
            o.row, o.line, o.score
        );
    }
    if let Some(d) = dir {
        println!("report: {}", d.display());
    }
}

/// The before/after lines of the text output (the JSON has the same in
/// `history` and `validation`): the parameter error against `--truth`
/// (scaled by the parameters' scales) at the start and at the answer, and
/// the predicted pose errors on the `--validate` rows before and after.
fn print_before_after(doc: &Value, units: &str) {
    let h = doc["history"].as_array();
    let first = h
        .and_then(|h| h.first())
        .map(|e| &e["parameter_error_scaled"]);
    let last = h
        .and_then(|h| h.last())
        .map(|e| &e["parameter_error_scaled"]);
    if let (Some(a), Some(b)) = (first.and_then(Value::as_f64), last.and_then(Value::as_f64)) {
        println!("parameter error against --truth (scaled): {a:.4} -> {b:.4}");
    }
    let v = &doc["validation"];
    let (b, a) = (&v["before"], &v["after"]);
    if let (Some(pb), Some(pa)) = (b["position_rms"].as_f64(), a["position_rms"].as_f64()) {
        let rot = match (
            b["rotation_rms_deg"].as_f64(),
            a["rotation_rms_deg"].as_f64(),
        ) {
            (Some(rb), Some(ra)) => format!(", rotation RMS {rb:.4e} -> {ra:.4e} deg"),
            _ => String::new(),
        };
        println!(
            "validation ({} held-out rows of {}): position RMS {pb:.4e} -> {pa:.4e} {units}{rot}",
            v["rows"],
            v["file"].as_str().unwrap_or("")
        );
        if let Some(note) = v["before_note"].as_str() {
            println!("validation note: {note}");
        }
    }
}

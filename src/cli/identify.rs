//! `stewart-opt identify`: parameter identification from measurements
//! (chapter 5), and the helpers `observe` shares with it.

use super::calibration_args::{free_set, null_space_json, parameter_scales, FreeArgs};
use super::identify_output::{
    frames_json, noise_json, noise_source_text, noise_sources, print_before_after, print_text,
    shown, validation_json,
};
use super::noise_args::NoiseArgs;
use super::{build_model, check_new_file, load_platform, print_json, CliError, Global, ModelArgs};
use clap::ValueEnum;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};
use stewart_opt::calibration::campaign::Campaign;
use stewart_opt::calibration::identify::plan_identify;
use stewart_opt::calibration::reading::{self, MeasurementReader, ReadingError};
use stewart_opt::calibration::{
    identify, scales, validate, IdentifyOptions, Loss, Measurements, Method, Regularisation,
    ResidualKind,
};
use stewart_opt::report::identify::{parameter_error, IdentifyView};
use stewart_opt::report::Report;
use stewart_opt::tolerance::ToleranceProblem;
use stewart_opt::KinematicModel;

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
        Some(u) => Some(reading::parse_unit(u).ok_or_else(|| CliError::Arg {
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
    // The measurement files in their unit, converted, checked and hinted
    // at by the library's one reader.
    let reader = MeasurementReader::for_platform(&platform, file_unit);
    let read = |path: &Path| reader.read(path).map_err(reading_error);
    let hints = |d: &Measurements| reader.hints(&model, d, args.frames).suffix();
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
    clock.mark("CLI: reading, checks");
    // Memory and time capped, then estimated from a pilot (issue 20).
    let estimate =
        plan_identify(&model, &data, &free, &scales, &options).map_err(stewart_opt::Error::from)?;
    super::announce(&estimate, global);
    clock.mark("CLI: pilot estimate");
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
    let kind_of = |c: usize| r.kinds[c];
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
        "null_space": null_space_json(&r.observability),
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
        print_text(&r, &platform, dir.as_deref());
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

/// A measurement file's error as the command line prints it: a file's
/// own error with its file, line and column; a unit comment or an
/// implausible value as bad input, its message naming file and line.
fn reading_error(e: ReadingError) -> CliError {
    match e {
        ReadingError::File(f) => CliError::File(f),
        e => CliError::Input(e.to_string()),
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

//! `identify`'s output: the JSON objects of its result (frames, noise and
//! where it was given, validation) and its text lines. A helper of the one
//! command that prints an identification; the numbers come from the
//! library's [`Identification`].

use serde_json::{json, Value};
use std::path::Path;
use stewart_opt::calibration::{
    Identification, Measurements, NoiseModel, Observability, PredictionErrors, Validation,
};
use stewart_opt::model::{Model, ParameterKind};
use stewart_opt::report::identify::noise_text;
use stewart_opt::Platform;

/// A value in file units: degrees for angles.
pub fn shown(kind: ParameterKind, v: f64) -> f64 {
    match kind {
        ParameterKind::Angle => v.to_degrees(),
        _ => v,
    }
}

/// The identified frames with standard errors (translations in the
/// platform unit, roll/pitch/yaw and rotation vectors in degrees).
pub fn frames_json(r: &Identification<Model>, units: &str) -> Value {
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
pub type NoiseSources = [Option<String>; 3];

pub fn noise_sources(
    flags: &NoiseModel,
    file: &NoiseModel,
    campaign: Option<&Path>,
) -> NoiseSources {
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
pub fn noise_source_text(s: &NoiseSources) -> Option<String> {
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
pub fn noise_json(r: &Identification<Model>, sources: &NoiseSources) -> Value {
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
pub fn validation_json(v: &Validation, data: &Measurements) -> Value {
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

pub fn print_text(r: &Identification<Model>, platform: &Platform, dir: Option<&Path>) {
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
        let k = r.kinds[c];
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
pub fn print_before_after(doc: &Value, units: &str) {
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

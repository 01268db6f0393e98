//! One pose set assessed for identification: the work `observe` does per
//! pose file. Exact readings at the poses ([`super::simulate::measure`]),
//! the scaled identification Jacobian there (eq. 5.12, optionally with the
//! measurement frames), its numerical observability
//! ([`super::observability`]) and its precision at a noise model
//! ([`super::precision`]).

use super::noise::NoiseModel;
use super::observability::{analyse, Observability, ObservabilityOptions};
use super::precision::{precision, whiten, Precision, PrecisionOptions};
use super::{
    identification_jacobian, identification_jacobian_with_frames, simulate, CalibrationError,
    ResidualKind, FRAME_NAMES,
};
use crate::model::KinematicModel;
use crate::pose::Pose;
use crate::FkOptions;
use nalgebra::DVector;

/// Largest number of poses in one set.
pub const MAX_POSES: usize = 100_000;

/// What to assess (the defaults: no frames, default settings).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AssessOptions {
    /// Add the twelve measurement-frame unknowns ([`FRAME_NAMES`]).
    pub frames: bool,
    /// Numerical observability settings.
    pub observability: ObservabilityOptions,
    /// Precision settings (its rank tolerance is set from `observability`).
    pub precision: PrecisionOptions,
    /// Forward kinematics settings.
    pub fk: FkOptions,
}

/// The result of [`assess`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Names of the unknowns (free parameters, then the frames').
    pub names: Vec<String>,
    /// Scales of the unknowns (model units).
    pub scales: Vec<f64>,
    /// Numerical observability of `J·S`.
    pub observability: Observability,
    /// Precision at the noise model.
    pub precision: Precision,
}

/// Scale of a measurement-frame unknown (as
/// [`identification_jacobian_with_frames`] scales it): `1e-3·L` for
/// translations, `1e-3` rad for rotations.
fn frame_scale(name: &str, l: f64) -> f64 {
    if [".rx", ".ry", ".rz"].iter().any(|e| name.ends_with(e)) {
        1e-3
    } else {
        1e-3 * l
    }
}

/// The six offset parameters' indices (`off<i>` or `leg<i>.off`), whose
/// Jacobian columns are the pose residual's sensitivity to the readings.
fn offsets<M: KinematicModel + ?Sized>(model: &M) -> Option<Vec<usize>> {
    let names = model.parameter_names();
    (1..=6)
        .map(|i| {
            names
                .iter()
                .position(|n| *n == format!("off{i}") || *n == format!("leg{i}.off"))
        })
        .collect()
}

/// Assess `poses` for identifying `free` (model indices) of `model`, with
/// `scales` (all parameters, model order) and `noise` (position and
/// rotation σ given; the reading σ optional).
pub fn assess<M: KinematicModel + Clone>(
    model: &M,
    poses: &[Pose],
    free: &[usize],
    scales: &DVector<f64>,
    noise: &NoiseModel,
    options: &AssessOptions,
) -> Result<Assessment, CalibrationError> {
    if poses.is_empty() || poses.len() > MAX_POSES {
        return Err(CalibrationError::BadInput(format!(
            "needs 1 to {MAX_POSES} poses, has {}",
            poses.len()
        )));
    }
    let data = simulate::measure(model, poses, None, &Default::default(), 0)?;
    let l = model.characteristic_length();
    let j = if options.frames {
        identification_jacobian_with_frames(model, &data, free, scales, l, &options.fk)
    } else {
        identification_jacobian(
            model,
            &data,
            free,
            scales,
            ResidualKind::Pose,
            l,
            &options.fk,
        )
    }?;
    let all = model.parameter_names();
    let mut names: Vec<String> = free.iter().map(|&k| all[k].clone()).collect();
    let mut s: Vec<f64> = free.iter().map(|&k| scales[k]).collect();
    if options.frames {
        names.extend(FRAME_NAMES.iter().map(|n| n.to_string()));
        s.extend(FRAME_NAMES.iter().map(|n| frame_scale(n, l)));
    }
    let observability = analyse(&j, &names, poses.len(), &options.observability)?;
    let g = match (noise.reading, offsets(model)) {
        (Some(_), Some(off)) => {
            let ones = DVector::from_element(model.parameter_count(), 1.0);
            Some(identification_jacobian(
                model,
                &data,
                &off,
                &ones,
                ResidualKind::Pose,
                l,
                &options.fk,
            )?)
        }
        (Some(_), None) => {
            return Err(CalibrationError::BadInput(
                "reading noise needs the model's offset parameters".into(),
            ))
        }
        _ => None,
    };
    let jw = whiten(&j, g.as_ref(), noise, l)?;
    let popts = PrecisionOptions {
        rank_tolerance: options.observability.rank_tolerance,
        ..options.precision
    };
    let precision = precision(&jw, &names, &s, &popts)?;
    Ok(Assessment {
        names,
        scales: s,
        observability,
        precision,
    })
}

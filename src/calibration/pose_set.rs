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
use crate::model::{KinematicModel, ParameterKind};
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
    /// What each unknown measures (the free parameters' kinds; the frames'
    /// translations are lengths, their rotation vectors angles).
    pub kinds: Vec<ParameterKind>,
    /// Scales of the unknowns (model units).
    pub scales: Vec<f64>,
    /// Numerical observability of `J·S`.
    pub observability: Observability,
    /// Precision at the noise model.
    pub precision: Precision,
}

/// Kinds of the twelve measurement-frame unknowns, in the order of
/// [`FRAME_NAMES`]: each frame's translation, then its rotation vector.
const FRAME_KINDS: [ParameterKind; 12] = {
    use ParameterKind::{Angle, Length};
    [
        Length, Length, Length, Angle, Angle, Angle, Length, Length, Length, Angle, Angle, Angle,
    ]
};

/// Scale of a measurement-frame unknown of `kind` (as
/// [`identification_jacobian_with_frames`] scales it): `1e-3·L` for
/// translations, `1e-3` rad for rotations.
fn frame_scale(kind: ParameterKind, l: f64) -> f64 {
    match kind {
        ParameterKind::Angle => 1e-3,
        _ => 1e-3 * l,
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
    let model_kinds = model.parameter_kinds();
    let mut kinds: Vec<ParameterKind> = free.iter().map(|&k| model_kinds[k]).collect();
    if options.frames {
        names.extend(FRAME_NAMES.iter().map(|n| n.to_string()));
        s.extend(FRAME_KINDS.iter().map(|&k| frame_scale(k, l)));
        kinds.extend(FRAME_KINDS);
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
        kinds,
        scales: s,
        observability,
        precision,
    })
}

/// Which of several assessed pose sets is best (its index; 0 for none):
/// the most parameters determined at the noise, then the largest effective
/// rank, then the smallest mean `log10` expected-error ratio; on a full
/// tie the first.
pub fn best_set(sets: &[Assessment]) -> usize {
    let key = |a: &Assessment| {
        let p = &a.precision;
        let r: Vec<f64> = p.ratios.iter().flatten().map(|r| r.log10()).collect();
        let mean = r.iter().sum::<f64>() / r.len().max(1) as f64;
        (p.counts().0, p.effective_rank, -mean)
    };
    (0..sets.len())
        .max_by(|&a, &b| {
            let (ka, kb) = (key(&sets[a]), key(&sets[b]));
            ka.0.cmp(&kb.0)
                .then(ka.1.cmp(&kb.1))
                .then(ka.2.total_cmp(&kb.2))
                .then(b.cmp(&a))
        })
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ConventionalModel;
    use crate::Platform;

    fn fau() -> Platform {
        Platform::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/fau.toml"
        )))
        .unwrap()
    }

    #[test]
    fn the_best_set_determines_most_then_ranks_highest_then_errs_least() {
        let p = fau();
        let m = ConventionalModel::new(&p);
        let free: Vec<usize> = (0..m.parameter_count()).collect();
        let noise = NoiseModel::case2(p.units());
        let options = AssessOptions::default();
        let set = |n: usize| {
            let poses = simulate::spread_poses(n, 5.8, 1.2, 0.7, 12.0, 3);
            assess(&m, &poses, &free, &m.default_scales(), &noise, &options).unwrap()
        };
        let (few, some, many) = (set(4), set(12), set(40));
        let determined = |a: &Assessment| a.precision.counts().0;
        // 4 poses (24 equations) cannot determine 42 parameters
        assert!(determined(&few) < determined(&some), "{}", determined(&few));
        assert_eq!(best_set(&[few.clone(), some.clone()]), 1);
        assert_eq!(best_set(&[some.clone(), few.clone()]), 0);
        // with the same counts and rank, the smaller expected errors win:
        // 40 poses know every parameter better than 12
        let mean = |a: &Assessment| {
            let r: Vec<f64> = a
                .precision
                .ratios
                .iter()
                .flatten()
                .map(|r| r.log10())
                .collect();
            r.iter().sum::<f64>() / r.len() as f64
        };
        let ranked = |a: &Assessment| (determined(a), a.precision.effective_rank);
        if ranked(&some) == ranked(&many) {
            assert!(mean(&many) < mean(&some));
        }
        let b = best_set(&[some.clone(), many.clone(), few.clone()]);
        assert_eq!(b, 1, "{:?} {:?}", ranked(&some), ranked(&many));
        // a full tie: the first; no set: 0
        assert_eq!(best_set(&[many.clone(), many]), 0);
        assert_eq!(best_set(&[]), 0);
    }

    #[test]
    fn every_unknown_has_its_kind_and_the_frames_scale_by_it() {
        let p = fau();
        let m = ConventionalModel::new(&p);
        let poses: Vec<Pose> = (0..10)
            .map(|k| {
                let a = k as f64;
                Pose::from_rpy_deg(0.2 * a - 1.0, 0.1 * a, 5.0 + 0.1 * a, a, -a, 0.5 * a)
            })
            .collect();
        let free: Vec<usize> = (0..m.parameter_count()).collect();
        let noise = NoiseModel::case2(p.units());
        let options = AssessOptions {
            frames: true,
            ..Default::default()
        };
        let a = assess(&m, &poses, &free, &m.default_scales(), &noise, &options).unwrap();
        assert_eq!(a.kinds.len(), a.names.len());
        let all = m.parameter_kinds();
        let l = m.characteristic_length();
        for (c, n) in a.names.iter().enumerate() {
            let rotation = [".rx", ".ry", ".rz"].iter().any(|e| n.ends_with(e));
            if c < free.len() {
                assert_eq!(a.kinds[c], all[c], "{n}");
            } else if rotation {
                assert_eq!(
                    (a.kinds[c], a.scales[c]),
                    (ParameterKind::Angle, 1e-3),
                    "{n}"
                );
            } else {
                assert_eq!(
                    (a.kinds[c], a.scales[c]),
                    (ParameterKind::Length, 1e-3 * l),
                    "{n}"
                );
            }
        }
    }
}

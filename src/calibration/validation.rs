//! Held-out validation of an identification: how well the start model and
//! the identified model predict measurements that took no part in the fit
//! (section 5.3's check of a calibration on poses other than the measured
//! ones).
//!
//! Each held-out row's readings go through forward kinematics (eq. 4.1) of
//! the model, and the predicted plate pose (through the measurement frames,
//! `G·X·H`, or the target point `G·X·t`) is compared with the measured one.
//! With measurement frames, the identified model is seen through its
//! identified frames and the start model through the frames the
//! identification started from ([`Identification::frames_start`]: the
//! closed-form registration [`super::register`] of the start model on the
//! *fitted* rows, or the user's `--tracker-frame`), so that both models
//! are judged on rows neither saw. (Until issue 16's last round the start
//! model was registered on the held-out rows themselves: its frames were
//! fitted to the very rows it was judged on — twelve unknowns on ten rows
//! of the walkthrough — which absorbed its rotation error, so that the
//! "before" rotation RMS could come out below the "after" one.) Only when
//! no start frames are known are the held-out rows registered, and only
//! when that fails too the identity is used; [`Validation::before_frames`]
//! says which, and the CLI prints it.

use super::identify::{register, Frames, Identification};
use super::measurements::{Measurements, Observation};
use crate::model::KinematicModel;
use crate::FkOptions;
use nalgebra::Vector3;

/// Predicted pose errors of one model on the held-out rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionErrors {
    /// RMS distance between predicted and measured positions (or target
    /// points), over the rows whose forward kinematics converged (length
    /// unit).
    pub position_rms: f64,
    /// RMS rotation distance (radians) of the full-pose rows, when every
    /// row is a full pose; `None` when some rows are positions only.
    pub rotation_rms: Option<f64>,
    /// Largest position distance (length unit).
    pub position_max: f64,
    /// Rows whose forward kinematics converged (those counted).
    pub rows: usize,
    /// Rows whose forward kinematics failed (left out of the statistics).
    pub failed: usize,
}

/// Which frames the start model is seen through in [`Validation::before`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeforeFrames {
    /// No measurement frames (the rows are in {B}).
    None,
    /// The identification's start frames (registration on the fitted rows,
    /// or the user's start).
    Start,
    /// No start frames known: registered on the held-out rows themselves
    /// (the start model is then favoured: its frames are fitted to them).
    HeldOut,
    /// Registration failed: the identity (the errors then include the
    /// tracker's placement).
    Identity,
}

impl BeforeFrames {
    /// Name for the JSON (`none`, `start`, `held-out`, `identity`).
    pub fn name(self) -> &'static str {
        match self {
            BeforeFrames::None => "none",
            BeforeFrames::Start => "start",
            BeforeFrames::HeldOut => "held-out",
            BeforeFrames::Identity => "identity",
        }
    }

    /// A note for the output when the comparison is not the plain one
    /// (`None` for [`BeforeFrames::None`] and [`BeforeFrames::Start`]).
    pub fn note(self) -> Option<&'static str> {
        match self {
            BeforeFrames::HeldOut => Some("the start model is seen through frames registered on the held-out rows themselves (no start frames were known), which favours it"),
            BeforeFrames::Identity => Some("the registration of the start model failed: it is seen through the identity frames, so its errors include the tracker's placement"),
            _ => None,
        }
    }
}

/// The result of [`validate`]: the predicted pose errors before and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validation {
    /// Held-out rows.
    pub rows: usize,
    /// The start model's errors (through [`Validation::before_frames`]).
    pub before: PredictionErrors,
    /// The frames of [`Validation::before`].
    pub before_frames: BeforeFrames,
    /// The identified model's errors (through the identified frames).
    pub after: PredictionErrors,
}

/// Predicted pose errors on the held-out rows `data` of the start model
/// `start` and of the identified model of `r`.
pub fn validate<M: KinematicModel + Clone>(
    start: &M,
    r: &Identification<M>,
    data: &Measurements,
    fk: &FkOptions,
) -> Validation {
    let (frames, kind) = match (r.frames, r.frames_start) {
        (None, _) => (None, BeforeFrames::None),
        (Some(_), Some(f)) => (Some(f), BeforeFrames::Start),
        (Some(_), None) => match register(start, data, fk, r.target.unwrap_or_default()) {
            Ok(f) => (Some(f), BeforeFrames::HeldOut),
            Err(_) => (Some(Frames::default()), BeforeFrames::Identity),
        },
    };
    // Position-only rows: the target point of the start frames (the
    // registration's), else the origin of {P}.
    let before_target = frames.map(|f| f.target.position);
    Validation {
        rows: data.rows.len(),
        before: prediction_errors(
            start,
            data,
            fk,
            frames,
            before_target.or(Some(Vector3::zeros())),
        ),
        before_frames: kind,
        after: prediction_errors(&r.model, data, fk, r.frames, r.target),
    }
}

/// Predicted pose errors of `m` on `data` through `frames` (the identity
/// when `None`) and the target point `target` (the origin of {P} when
/// `None`) for position-only rows.
pub fn prediction_errors<M: KinematicModel>(
    m: &M,
    data: &Measurements,
    fk: &FkOptions,
    frames: Option<Frames>,
    target: Option<Vector3<f64>>,
) -> PredictionErrors {
    let (mut sp, mut sr, mut ok, mut worst) = (0.0, 0.0, 0usize, 0.0f64);
    for row in &data.rows {
        let Ok(x) = m.forward(&row.readings, Some(&m.default_start(&row.readings)), fk) else {
            continue;
        };
        let f = frames.unwrap_or_default();
        match row.observation {
            Observation::Pose(y) => {
                let p = f.measure(&x.pose);
                let e = p.position_distance(&y);
                sp += e * e;
                sr += p.rotation_distance(&y).powi(2);
                worst = worst.max(e);
            }
            Observation::Position(c) => {
                let t = target.unwrap_or_default();
                let q = f.tracker.position
                    + f.tracker.rotation * (x.pose.position + x.pose.rotation * t);
                let e = (q - c).norm();
                sp += e * e;
                worst = worst.max(e);
            }
        }
        ok += 1;
    }
    let n = ok.max(1) as f64;
    PredictionErrors {
        position_rms: (sp / n).sqrt(),
        rotation_rms: data.all_poses().then(|| (sr / n).sqrt()),
        position_max: worst,
        rows: ok,
        failed: data.rows.len() - ok,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::simulate;
    use crate::model::ConventionalModel;
    use crate::pose::Pose;
    use crate::Platform;

    fn platform() -> Platform {
        Platform::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/fau.toml"
        )))
        .unwrap()
    }

    fn poses() -> Vec<Pose> {
        (0..6)
            .map(|k| {
                let a = k as f64;
                Pose::from_rpy_deg(0.1 * a, -0.05 * a, 5.5 + 0.04 * a, 2.0 * a, -a, 1.5 * a)
            })
            .collect()
    }

    #[test]
    fn the_model_that_made_the_data_predicts_it_exactly() {
        let m = ConventionalModel::new(&platform());
        let data = simulate::measure(&m, &poses(), None, &Default::default(), 0).unwrap();
        let e = prediction_errors(&m, &data, &FkOptions::default(), None, None);
        assert_eq!((e.rows, e.failed), (6, 0));
        assert!(e.position_rms < 1e-9 && e.position_max < 1e-9, "{e:?}");
        assert!(e.rotation_rms.unwrap() < 1e-9, "{e:?}");
    }

    #[test]
    fn a_shifted_tracker_is_seen_as_its_shift() {
        // Every measured position moved by d: a model seen through the
        // identity frames is off by |d| at every row (a closed form); the
        // same frames shifted by d predict exactly.
        let m = ConventionalModel::new(&platform());
        let mut data = simulate::measure(&m, &poses(), None, &Default::default(), 0).unwrap();
        let d = Vector3::new(0.03, -0.04, 0.12);
        for row in &mut data.rows {
            if let Observation::Pose(p) = &mut row.observation {
                p.position += d;
            }
        }
        let fk = FkOptions::default();
        let e = prediction_errors(&m, &data, &fk, None, None);
        assert!((e.position_rms - d.norm()).abs() < 1e-9, "{e:?}");
        assert!((e.position_max - d.norm()).abs() < 1e-9, "{e:?}");
        let mut f = Frames::default();
        f.tracker.position = d;
        let e = prediction_errors(&m, &data, &fk, Some(f), None);
        assert!(e.position_rms < 1e-9, "{e:?}");
        // position-only rows through a target point t: G·X·t
        let t = Vector3::new(0.1, 0.0, -0.05);
        for row in &mut data.rows {
            if let Observation::Pose(p) = row.observation {
                row.observation = Observation::Position(p.position + p.rotation * t);
            }
        }
        let e = prediction_errors(&m, &data, &fk, Some(f), Some(t));
        assert!(e.position_rms < 1e-9 && e.rotation_rms.is_none(), "{e:?}");
        // without the target point the prediction is off by |R·t| = |t|
        let e = prediction_errors(&m, &data, &fk, Some(f), None);
        assert!((e.position_rms - t.norm()).abs() < 1e-9, "{e:?}");
    }
}

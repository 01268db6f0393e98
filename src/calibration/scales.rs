//! Parameter scales for identification: the size of a plausible error of
//! each parameter, from manufacturing tolerances when known, else the
//! model's default scales ([`crate::KinematicModel::default_scales`]).
//!
//! With tolerances (section 4.2, [`Tolerances`]) the conventional model's
//! `b_ix`, `b_iy` take `base_a`, `b_iz` takes `base_d`, `p_i*` take `plate`
//! and `off_i` takes `offset` (the seed's error magnitudes of section 5.3);
//! the accurate model takes [`Tolerances::half_widths`]. A zero tolerance
//! (the seed lists none for `θ0`) falls back to the default scale, so every
//! scale is positive.

use crate::model::KinematicModel;
use crate::tolerance::{ErrorSource, Tolerances};
use nalgebra::DVector;

/// The tolerance of every parameter of `model` (model order) as
/// `tolerances` gives it, zeros included (an exactly known parameter:
/// [`crate::calibration::IdentifyOptions::tolerances`] holds it).
pub fn raw_tolerances<M: KinematicModel + ?Sized>(
    model: &M,
    tolerances: &Tolerances,
) -> DVector<f64> {
    match model.model_name() {
        "accurate" => tolerances.half_widths(ErrorSource::All),
        _ => DVector::from_fn(model.parameter_count(), |k, _| match k {
            0..=17 => {
                if k % 3 == 2 {
                    tolerances.base_d
                } else {
                    tolerances.base_a
                }
            }
            18..=35 => tolerances.plate,
            _ => tolerances.offset,
        }),
    }
}

/// The scale of every parameter of `model` (model order) from `tolerances`
/// (lengths in the model's unit, angles in radians).
pub fn from_tolerances<M: KinematicModel + ?Sized>(
    model: &M,
    tolerances: &Tolerances,
) -> DVector<f64> {
    let default = model.default_scales();
    let t = raw_tolerances(model, tolerances);
    DVector::from_fn(default.len(), |k, _| {
        let v = t.get(k).copied().unwrap_or(0.0);
        if v > 0.0 && v.is_finite() {
            v
        } else {
            default[k]
        }
    })
}

//! Units and column sanity of a measurement file: hints for the two
//! commonest campaign slips, a file in another length unit than the
//! platform and two legs' reading columns swapped.

use crate::calibration::measurements::{Measurements, Observation};
use crate::model::KinematicModel;
use crate::units::Unit;

/// Median of `v` (empty: 0).
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    v[v.len() / 2]
}

/// When the readings' typical size is off from `expected` (a typical
/// reading in the platform's unit, e.g. mid-stroke) by the factor between
/// the platform's unit and another unit, the hint naming that unit.
pub fn unit_hint(data: &Measurements, expected: f64, platform: Unit) -> Option<String> {
    let m = median(
        data.rows
            .iter()
            .flat_map(|r| r.readings.iter().map(|v| v.abs()).collect::<Vec<_>>())
            .collect(),
    );
    if !(m > 0.0 && expected > 0.0) {
        return None;
    }
    let off = |f: f64| (m * f / expected).ln().abs();
    if off(1.0) < 0.7 {
        return None;
    }
    let best = Unit::NAMES
        .iter()
        .filter_map(|n| match *n {
            "ft" => Some(Unit::Ft),
            "in" => Some(Unit::In),
            "mm" => Some(Unit::Mm),
            "m" => Some(Unit::M),
            _ => None,
        })
        .filter(|u| *u != platform)
        .min_by(|a, b| {
            off(a.factor_to(platform))
                .partial_cmp(&off(b.factor_to(platform)))
                .unwrap_or(std::cmp::Ordering::Equal)
        })?;
    (off(best.factor_to(platform)) < 0.4).then(|| {
        format!(
            "the readings (median {m:.4}) look like {} rather than the platform's {} (typical reading {expected:.4} {}): declare the measurement file's unit as {} (the `units` option) or add a `# units = {}` header comment",
            best.as_str(),
            platform.as_str(),
            platform.as_str(),
            best.as_str(),
            best.as_str()
        )
    })
}

/// For full-pose rows in the platform's frame: two legs `(i, j)` (1-based)
/// whose reading columns, swapped, fit the model's inverse kinematics of
/// the measured poses at least 100 times better than as given.
pub fn swapped_legs<M: KinematicModel>(model: &M, data: &Measurements) -> Option<(usize, usize)> {
    let mut pairs = Vec::new();
    for m in &data.rows {
        let Observation::Pose(p) = &m.observation else {
            return None;
        };
        pairs.push((model.readings(p).ok()?, m.readings));
    }
    let ss = |i: usize, j: usize| -> f64 {
        pairs
            .iter()
            .map(|(r, d)| {
                let mut d = *d;
                d.swap_rows(i, j);
                (d - r).norm_squared()
            })
            .sum()
    };
    let s0 = ss(0, 0);
    let mut best = (f64::INFINITY, 0, 0);
    for i in 0..6 {
        for j in (i + 1)..6 {
            let s = ss(i, j);
            if s < best.0 {
                best = (s, i, j);
            }
        }
    }
    (best.0 < 1e-2 * s0).then_some((best.1 + 1, best.2 + 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::measurements::Measurement;
    use crate::{ConventionalModel, Platform, Pose};
    use std::path::Path;

    #[test]
    fn a_unit_slip_and_swapped_legs_are_named() {
        let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
        let model = ConventionalModel::new(&platform);
        let rows: Vec<Measurement> = (0..6)
            .map(|k| {
                let p = Pose::from_rpy_deg(0.1 * k as f64, -0.2, 5.8, 3.0 * k as f64, 2.0, -1.0);
                Measurement {
                    line: k + 2,
                    observation: Observation::Pose(p),
                    readings: model.readings(&p).unwrap(),
                }
            })
            .collect();
        let data = Measurements {
            file: Default::default(),
            rows,
        };
        let typical = model
            .readings(&Pose::from_rpy_deg(0.0, 0.0, 5.8, 0.0, 0.0, 0.0))
            .unwrap()[0];
        assert_eq!(unit_hint(&data, typical, Unit::Ft), None);
        assert_eq!(swapped_legs(&model, &data), None);
        let mut mm = data.clone();
        mm.scale_lengths(304.8);
        let h = unit_hint(&mm, typical, Unit::Ft).unwrap();
        assert!(h.contains("unit as mm"), "{h}");
        let mut sw = data.clone();
        for m in &mut sw.rows {
            m.readings.swap_rows(1, 4);
        }
        assert_eq!(swapped_legs(&model, &sw), Some((2, 5)));
    }
}

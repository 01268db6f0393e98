//! The data of the convex program: the frozen start-platform data, the rows
//! of `s = b − A z` (a nonnegative block, then 4-row second-order cones)
//! and which constraint each row is.

#[allow(unused_imports)]
use super::*;

/// Which row of the program a constraint is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Row {
    LegMin(usize, usize),
    LegMax(usize, usize),
    BaseJoint(usize, usize),
    PlateJoint(usize, usize),
    GapBase,
    GapPlate,
    Lower(usize),
    Upper(usize),
    Linear(usize),
}

/// The fixed data of a synthesis, taken once from the start platform (the
/// only contact with [`Platform`]'s data).
#[derive(Debug, Clone)]
pub(super) struct Frozen {
    pub(super) name: String,
    pub(super) units: crate::units::Unit,
    pub(super) alpha_b: f64,
    pub(super) alpha_p: f64,
    pub(super) limits: Limits,
    pub(super) constant: f64,
    pub(super) normal: bool,
    pub(super) nb: [Vector3<f64>; 6],
    pub(super) np: [Vector3<f64>; 6],
    pub(super) u: [Vector3<f64>; 6],
    pub(super) v: [Vector3<f64>; 6],
}

impl Frozen {
    pub(super) fn new(p: &Platform) -> Result<Self, SynthesisError> {
        let g = p.generator().ok_or_else(|| {
            SynthesisError::File(
                PlatformError::invalid("geometry", "a synthesis needs an eq. (2.1) platform")
                    .into(),
            )
        })?;
        let dir = |a: f64| Vector3::new(a.cos(), a.sin(), 0.0);
        Ok(Frozen {
            name: p.name().to_string(),
            units: p.units(),
            alpha_b: g.alpha_b,
            alpha_p: g.alpha_p,
            limits: p.limits(),
            constant: 2.0 * p.limits().l_min - p.limits().l_max,
            normal: p.mounting() == MountingKind::Normal,
            nb: *p.base_directions(),
            np: *p.plate_directions(),
            u: Generator::joint_angles(g.alpha_p).map(dir),
            v: Generator::joint_angles(g.alpha_b).map(dir),
        })
    }
}

/// Rows `s = b − A z` of the program: a nonnegative block, then 4-row
/// second-order cones.
#[derive(Default)]
pub(super) struct Program {
    pub(super) nonneg: Vec<(Coeffs, f64, Row)>,
    pub(super) soc: Vec<([Coeffs; 4], [f64; 4], Row)>,
}

/// Sparse coefficients `(column, value)` of one row of `A`.
pub(super) type Coeffs = Vec<(usize, f64)>;

//! The identity of the nonlinear constraints of a design problem (a leaf
//! type): which family (`joint_gap`, `sample_inverse_condition`), which joint
//! pair or sample pose, its name in reports and its bound. The optimiser
//! carries these ids with every constraint row, so nothing is recovered
//! from a name.

use super::conditioning::CONDITION_SAMPLE;
use super::problem::DesignProblem;
use serde::Serialize;

/// A pair of neighbouring joints of eq. (2.1) (the `joint_gap` rows), in the
/// order of [`crate::workspace::Design::joint_distances`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointPair {
    /// Base joints 1 and 2.
    Base12,
    /// Base joints 6 and 1.
    Base61,
    /// Plate joints 1 and 2.
    Plate12,
    /// Plate joints 6 and 1.
    Plate61,
}

impl JointPair {
    /// The four pairs in the order of `Design::joint_distances`.
    pub const ALL: [JointPair; 4] = [
        JointPair::Base12,
        JointPair::Base61,
        JointPair::Plate12,
        JointPair::Plate61,
    ];

    /// `base 1-2` etc.
    pub fn as_str(self) -> &'static str {
        match self {
            JointPair::Base12 => "base 1-2",
            JointPair::Base61 => "base 6-1",
            JointPair::Plate12 => "plate 1-2",
            JointPair::Plate61 => "plate 6-1",
        }
    }
}

/// A family of nonlinear constraints (one bound of the problem file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// `[constraints] joint_gap`.
    JointGap,
    /// `[constraints] sample_inverse_condition` (the sampled proxy; the
    /// workspace-side `min_inverse_condition` is part of the objective's
    /// volume, not a constraint row).
    SampleInverseCondition,
    /// `[constraints] min_volume`: the volume floor of the GCI objective
    /// ([`super::objective`]).
    MinVolume,
}

impl Family {
    /// The problem file's key.
    pub fn as_str(self) -> &'static str {
        match self {
            Family::JointGap => "joint_gap",
            Family::SampleInverseCondition => "sample_inverse_condition",
            Family::MinVolume => "min_volume",
        }
    }

    /// The family's bound in `problem` (1 where the problem has none).
    pub fn bound(self, problem: &DesignProblem) -> f64 {
        match self {
            Family::JointGap => problem.joint_gap,
            Family::SampleInverseCondition => problem.sample_inverse_condition,
            Family::MinVolume => problem.min_volume,
        }
        .unwrap_or(1.0)
    }
}

/// One nonlinear constraint `value/bound − 1 ≥ 0` of the design problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintId {
    /// The distance of a pair of neighbouring joints is at least `joint_gap`.
    JointGap(JointPair),
    /// The inverse condition number at pose `pose` (0-based, orientation
    /// major) of the conditioning sample is at least `sample_inverse_condition`.
    InverseCondition { pose: usize },
    /// The (well-conditioned) workspace volume is at least `min_volume`.
    MinVolume,
}

impl ConstraintId {
    /// The family of the constraint.
    pub fn family(self) -> Family {
        match self {
            ConstraintId::JointGap(_) => Family::JointGap,
            ConstraintId::InverseCondition { .. } => Family::SampleInverseCondition,
            ConstraintId::MinVolume => Family::MinVolume,
        }
    }

    /// The name in reports: `joint_gap (base 1-2)`,
    /// `sample_inverse_condition (pose 3)` (1-based).
    pub fn name(self) -> String {
        match self {
            ConstraintId::JointGap(p) => format!("joint_gap ({})", p.as_str()),
            ConstraintId::InverseCondition { pose } => {
                format!("sample_inverse_condition (pose {})", pose + 1)
            }
            ConstraintId::MinVolume => "min_volume".to_string(),
        }
    }
}

/// The nonlinear constraints of a problem, in the optimiser's order.
pub fn constraint_ids(p: &DesignProblem) -> Vec<ConstraintId> {
    let mut out = Vec::new();
    if p.joint_gap.is_some() {
        out.extend(JointPair::ALL.map(ConstraintId::JointGap));
    }
    if p.sample_inverse_condition.is_some() {
        for pose in 0..CONDITION_SAMPLE * p.objective.rotations.len() {
            out.push(ConstraintId::InverseCondition { pose });
        }
    }
    // last: evaluated with the objective on the frozen rule, not by the
    // central differences of the other rows (design/evaluation.rs)
    if p.min_volume.is_some() {
        out.push(ConstraintId::MinVolume);
    }
    out
}

/// Names of the nonlinear constraints of a problem, in order.
pub fn constraint_names(p: &DesignProblem) -> Vec<String> {
    constraint_ids(p)
        .into_iter()
        .map(ConstraintId::name)
        .collect()
}

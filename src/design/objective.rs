//! What a design maximises (issue 18 item 1): `[objective] kind`.
//!
//! - `"volume"` (the default): the workspace volume — with `[constraints]
//!   min_inverse_condition`, the volume of the well-conditioned workspace.
//! - `"gci"`: the global conditioning index of Gosselin and Angeles,
//!   `GCI = ∫_W κ⁻¹ dV / ∫_W dV`, the workspace mean of the inverse
//!   condition number as `ik` reports it (rotational columns scaled by the
//!   plate radius; averaged over the orientations of the objective's set),
//!   over the same workspace as the volume (constrained, and with
//!   `min_inverse_condition` well-conditioned). Its gradient on the frozen
//!   rule is [`crate::workspace::gradient::gci_gradient`].
//!
//! # The volume floor
//!
//! Maximising the GCI alone shrinks the workspace toward its best-conditioned
//! poses (a tiny workspace around the isotropic pose has the largest mean), so
//! `kind = "gci"` requires `[constraints] min_volume`: the nonlinear
//! constraint `V ≥ min_volume` (file unit cubed), with the volume's shape
//! derivative as its gradient, evaluated on the same frozen rule as the GCI
//! (one pass of rays gives both). Inside the optimiser the floor is held with
//! a margin of twice the volume tolerance, `V_frozen ≥ (1 + 2·tol)·min_volume`
//! ([`FLOOR_MARGIN_TOLERANCES`]), so that the final design's adaptive volume,
//! which differs from the frozen rule's by at most its stated error (about
//! `tol·V`, checked before a converged stop), meets the floor itself; the
//! final check and the status use the adaptive volume against `min_volume`.

use crate::workspace::VolumeResult;
use serde::Serialize;

/// The floor's margin inside the optimiser, in volume tolerances (module
/// docs).
pub const FLOOR_MARGIN_TOLERANCES: f64 = 2.0;

/// `[objective] kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// The (well-conditioned) workspace volume.
    #[default]
    Volume,
    /// The global conditioning index over that workspace.
    Gci,
}

impl ObjectiveKind {
    /// The name in problem files and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectiveKind::Volume => "volume",
            ObjectiveKind::Gci => "gci",
        }
    }

    /// The kind of a problem-file name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "volume" => Some(ObjectiveKind::Volume),
            "gci" => Some(ObjectiveKind::Gci),
            _ => None,
        }
    }

    /// Words for reports: `volume` / `global conditioning index (GCI)`.
    pub fn label(self) -> &'static str {
        match self {
            ObjectiveKind::Volume => "volume",
            ObjectiveKind::Gci => "global conditioning index (GCI)",
        }
    }

    /// The objective's value and its stated error in an adaptive volume
    /// result (computed with [`crate::workspace::VolumeOptions::gci`] for
    /// the GCI; a result without it, or of an empty workspace, gives the
    /// value 0 with an infinite error).
    pub fn of(self, r: &VolumeResult) -> (f64, f64) {
        match self {
            ObjectiveKind::Volume => (r.volume, r.volume_error),
            ObjectiveKind::Gci => match (r.gci, r.gci_error) {
                (Some(g), Some(e)) => (g, e),
                _ => (0.0, f64::INFINITY),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for k in [ObjectiveKind::Volume, ObjectiveKind::Gci] {
            assert_eq!(ObjectiveKind::from_name(k.as_str()), Some(k));
        }
        assert_eq!(ObjectiveKind::from_name("GCI"), None);
        assert_eq!(ObjectiveKind::default(), ObjectiveKind::Volume);
    }
}

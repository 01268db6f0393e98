//! Set operations on one line for an orientation set: the per-orientation
//! leg frames, their bounding box, and the feasible set along a line as the
//! intersection (mode All) or union (mode Any) of the per-orientation sets.

use super::conditioning::trace_conditioning;
use super::line::{feasible_on_line, IntervalSet, LegFrame, LineOptions};
use super::orientation::{OrientationSet, SetMode};
use super::WorkspaceError;
use crate::platform::Platform;
use nalgebra::Vector3;

/// The per-orientation frames of a set, numbered.
pub fn frames(platform: &Platform, set: &OrientationSet) -> Result<Vec<LegFrame>, WorkspaceError> {
    if set.rotations.is_empty() {
        return Err(WorkspaceError::NoOrientation);
    }
    Ok(set
        .rotations
        .iter()
        .enumerate()
        .map(|(k, r)| LegFrame::new(platform, r).numbered(k.min(u16::MAX as usize) as u16))
        .collect())
}

/// Box containing the workspace of the set: the intersection (mode All) or
/// the union (mode Any) of the per-orientation boxes. `None` if empty.
pub fn set_bounding_box(
    frames: &[LegFrame],
    mode: SetMode,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let mut acc: Option<(Vector3<f64>, Vector3<f64>)> = None;
    for f in frames {
        let b = f.bounding_box();
        acc = match (mode, acc, b) {
            (SetMode::All, _, None) => return None,
            (SetMode::All, None, Some(b)) => Some(b),
            (SetMode::All, Some((lo, hi)), Some((l2, h2))) => {
                let (lo, hi) = (lo.sup(&l2), hi.inf(&h2));
                if (0..3).any(|k| lo[k] >= hi[k]) {
                    return None;
                }
                Some((lo, hi))
            }
            (SetMode::Any, a, None) => a,
            (SetMode::Any, None, Some(b)) => Some(b),
            (SetMode::Any, Some((lo, hi)), Some((l2, h2))) => Some((lo.inf(&l2), hi.sup(&h2))),
        };
    }
    acc
}

/// Feasible set of one orientation along `o + t u`, `t ∈ [t0, t1]`: the
/// closed-form constraints ([`feasible_on_line`]) and then, when
/// [`LineOptions::min_inverse_condition`] is set, the conditioning bound
/// ([`trace_conditioning`]). `tmp` is scratch space.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn orientation_on_line(
    frame: &LegFrame,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    t0: f64,
    t1: f64,
    opts: &LineOptions,
    out: &mut IntervalSet,
    tmp: &mut IntervalSet,
) {
    feasible_on_line(frame, o, u, t0, t1, opts, out, tmp);
    let c = opts.min_inverse_condition;
    if c > 0.0 && !out.is_empty() {
        trace_conditioning(frame, o, u, out, tmp, c, opts.root_tolerance * frame.scale);
        *out = *tmp;
    }
}

/// Feasible set of the whole orientation set along `o + t u`, `t ∈ [t0, t1]`:
/// the intersection (All) or union (Any) of the per-orientation sets. For
/// All, later orientations are evaluated only on the hull of what is left.
#[allow(clippy::too_many_arguments)]
pub fn set_on_line(
    frames: &[LegFrame],
    mode: SetMode,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    t0: f64,
    t1: f64,
    opts: &LineOptions,
    out: &mut IntervalSet,
) {
    let mut tmp = IntervalSet::empty();
    if let [f] = frames {
        orientation_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
        return;
    }
    let mut one = IntervalSet::empty();
    let mut first = true;
    for f in frames {
        match mode {
            SetMode::All => {
                if first {
                    orientation_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
                    first = false;
                } else {
                    let (a, _) = out.get(0);
                    let (_, b) = out.get(out.len() - 1);
                    orientation_on_line(f, o, u, a.t, b.t, opts, &mut one, &mut tmp);
                    out.intersect_set_into(&one, &mut tmp);
                    *out = tmp;
                }
                if out.is_empty() {
                    return;
                }
            }
            SetMode::Any => {
                if first {
                    orientation_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
                    first = false;
                } else {
                    orientation_on_line(f, o, u, t0, t1, opts, &mut one, &mut tmp);
                    out.union_set_into(&one, &mut tmp);
                    *out = tmp;
                }
            }
        }
    }
}

//! Set operations on one line for an orientation set: the per-orientation
//! leg frames, their bounding box, and the feasible set along a line as the
//! intersection (mode All) or union (mode Any) of the per-orientation sets.

use super::condition_search::{trace_conditioning_seeded, trace_conditioning_with};
use super::line::{feasible_on_line, trace_interference, IntervalSet, LegFrame, LineOptions};
use super::orientation::{OrientationSet, SetMode};
use super::WorkspaceError;
use crate::platform::Platform;
use nalgebra::Vector3;
use std::cell::Cell;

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
/// ([`trace_conditioning_with`]). `tmp` is scratch space.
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
        trace_conditioning_with(
            frame,
            o,
            u,
            out,
            tmp,
            c,
            opts.root_tolerance * frame.scale,
            opts.conditioning_certificate,
        );
        *out = *tmp;
    }
}

/// Feasible set of the whole orientation set along `o + t u`, `t ∈ [t0, t1]`:
/// the intersection (All) or union (Any) of the per-orientation sets.
///
/// For All the work is shared between the orientations (issue 18: the
/// orientation box in seconds). The intersection is the same whatever the
/// order of its cuts, so the cheap closed-form conditions of every
/// orientation come first, each orientation's only on the hull of what the
/// previous ones left; then the interference search of every orientation,
/// only on what is left of the line; then the conditioning search (the
/// expensive one: singular values at every node), only there. The first
/// cut that empties the line ends the work.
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
    match mode {
        SetMode::All => {
            // `cur` holds the set so far, `nxt` receives the next cut; the
            // two are swapped as references (a set is ~1 KB), and the
            // result copied to `out` at the end if it sits in `tmp`
            let mut in_out = true;
            let (mut cur, mut nxt): (&mut IntervalSet, &mut IntervalSet) = (&mut *out, &mut tmp);
            'cuts: {
                let closed = LineOptions {
                    interference: false,
                    ..*opts
                };
                for (k, f) in frames.iter().enumerate() {
                    if k == 0 {
                        feasible_on_line(f, o, u, t0, t1, &closed, cur, &mut one);
                    } else {
                        let (a, _) = cur.get(0);
                        let (_, b) = cur.get(cur.len() - 1);
                        feasible_on_line(f, o, u, a.t, b.t, &closed, &mut one, nxt);
                        cur.intersect_set_into(&one, nxt);
                        std::mem::swap(&mut cur, &mut nxt);
                        in_out = !in_out;
                    }
                    if cur.is_empty() {
                        break 'cuts;
                    }
                }
                for f in frames {
                    let Some(tol) = f.interference_tolerance(opts) else {
                        continue;
                    };
                    for pair in 0..6 {
                        trace_interference(f, pair, o, u, cur, nxt, tol);
                        std::mem::swap(&mut cur, &mut nxt);
                        in_out = !in_out;
                        if cur.is_empty() {
                            break 'cuts;
                        }
                    }
                }
                let c = opts.min_inverse_condition;
                if c > 0.0 {
                    // each orientation's search starts from the vectors at
                    // the previous one's first point (a few degrees away)
                    let seed = Cell::new(None);
                    for f in frames {
                        trace_conditioning_seeded(
                            f,
                            o,
                            u,
                            cur,
                            nxt,
                            c,
                            opts.root_tolerance * f.scale,
                            opts.conditioning_certificate,
                            &seed,
                        );
                        std::mem::swap(&mut cur, &mut nxt);
                        in_out = !in_out;
                        if cur.is_empty() {
                            break 'cuts;
                        }
                    }
                }
            }
            if !in_out {
                *out = tmp;
            }
        }
        SetMode::Any => {
            for (k, f) in frames.iter().enumerate() {
                if k == 0 {
                    orientation_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
                } else {
                    orientation_on_line(f, o, u, t0, t1, opts, &mut one, &mut tmp);
                    out.union_set_into(&one, &mut tmp);
                    *out = tmp;
                }
            }
        }
    }
}

/// The conditioning bound traced along a line by [`orientation_on_line`]
/// (moved here from `conditioning.rs`: that file is below this one).
#[cfg(test)]
mod conditioning_tests {
    use crate::platform::Platform;
    use crate::pose::{rotation_from_rpy, Pose};
    use crate::workspace::conditioning::{ik_inverse_condition, inverse_condition};
    use crate::workspace::line::{Bound, IntervalSet, LegFrame, LineOptions};
    use crate::workspace::set::orientation_on_line;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The traced set against a dense evaluation of `ik`'s condition number
    /// on random lines, with a bound in the middle of the values met.
    #[test]
    fn traced_set_matches_dense_evaluation() {
        let p = Platform::standard();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let r = rotation_from_rpy(0.05, 0.1, -0.05);
        let frame = LegFrame::new(&p, &r);
        // a bound that cuts: the median of κ⁻¹ over feasible random points
        let mut ks = Vec::new();
        while ks.len() < 200 {
            let q = Vector3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(4.0..7.5),
            );
            if crate::constraints::is_feasible(&p, &Pose::new(q, r)) {
                ks.push(inverse_condition(&frame, &q));
            }
        }
        ks.sort_by(f64::total_cmp);
        let c = ks[100];
        let opts = LineOptions {
            min_inverse_condition: c,
            ..Default::default()
        };
        let (mut out, mut tmp, mut plain) = (
            IntervalSet::empty(),
            IntervalSet::empty(),
            IntervalSet::empty(),
        );
        let (mut cut, mut crossings) = (0, 0);
        for _ in 0..100 {
            let o = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(4.5..6.5),
            );
            let u = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            orientation_on_line(&frame, &o, &u, 0.0, 4.0, &opts, &mut out, &mut tmp);
            let plain_opts = LineOptions::default();
            orientation_on_line(&frame, &o, &u, 0.0, 4.0, &plain_opts, &mut plain, &mut tmp);
            crossings += out
                .iter()
                .flat_map(|(a, b)| [a, b])
                .filter(|e| matches!(e.bound, Bound::Conditioning { .. }))
                .count();
            for k in 0..400 {
                let t = 4.0 * (k as f64 + 0.5) / 400.0;
                let near = out
                    .iter()
                    .chain(plain.iter())
                    .any(|(a, b)| (a.t - t).abs() < 1e-7 || (b.t - t).abs() < 1e-7);
                if near {
                    continue;
                }
                let q = o + u * t;
                let expect = plain.contains(t) && ik_inverse_condition(&p, &q, &r) >= c;
                assert_eq!(out.contains(t), expect, "t = {t}, c = {c}");
                cut += (plain.contains(t) && !expect) as usize;
            }
            // every conditioning end is a root of κ⁻¹ − c
            for (a, b) in out.iter() {
                for e in [a, b] {
                    if let Bound::Conditioning { .. } = e.bound {
                        let k = ik_inverse_condition(&p, &(o + u * e.t), &r);
                        assert!((k - c).abs() < 1e-8, "{k} vs {c}");
                    }
                }
            }
        }
        assert!(
            cut > 1000 && crossings > 20,
            "{cut} points cut, {crossings} crossings"
        );
    }
}

/// The shared-work intersection of [`set_on_line`] against the plain one
/// (every orientation's whole feasible set, intersected).
#[cfg(test)]
mod shared_tests {
    use super::*;
    use crate::platform::Limits;
    use crate::workspace::orientation::RpyBox;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn plain_all(
        frames: &[LegFrame],
        o: &Vector3<f64>,
        u: &Vector3<f64>,
        t1: f64,
        opts: &LineOptions,
    ) -> IntervalSet {
        let (mut out, mut one, mut tmp) = (
            IntervalSet::domain(0.0, t1),
            IntervalSet::empty(),
            IntervalSet::empty(),
        );
        for f in frames {
            orientation_on_line(f, o, u, 0.0, t1, opts, &mut one, &mut tmp);
            out.intersect_set_into(&one, &mut tmp);
            out = tmp;
        }
        out
    }

    #[test]
    fn shared_intersection_equals_plain_intersection() {
        // thick links so that interference binds, a conditioning bound that
        // cuts, the [0, 10] degree box's vertices
        let p = Platform::standard();
        let p = p
            .with_limits(Limits {
                link_diameter: 0.15,
                ..p.limits()
            })
            .unwrap();
        let set = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 10.0), 2, SetMode::All);
        let fr = frames(&p, &set).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut cuts, mut kinds) = (0, [0usize; 3]);
        for c in [0.0, 0.07] {
            let opts = LineOptions {
                min_inverse_condition: c,
                ..Default::default()
            };
            let mut out = IntervalSet::empty();
            for _ in 0..150 {
                let o = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(4.5..6.5),
                );
                let u = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize();
                set_on_line(&fr, SetMode::All, &o, &u, 0.0, 4.0, &opts, &mut out);
                let want = plain_all(&fr, &o, &u, 4.0, &opts);
                assert!(
                    (out.measure() - want.measure()).abs() < 1e-8,
                    "{} vs {}",
                    out.measure(),
                    want.measure()
                );
                assert_eq!(out.len(), want.len());
                for ((a, b), (wa, wb)) in out.iter().zip(want.iter()) {
                    for (e, w) in [(a, wa), (b, wb)] {
                        assert!((e.t - w.t).abs() < 1e-8);
                        cuts += 1;
                        kinds[match e.bound {
                            super::super::line::Bound::Domain => 0,
                            super::super::line::Bound::Conditioning { .. } => 2,
                            _ => 1,
                        }] += 1;
                    }
                }
            }
        }
        assert!(
            cuts > 100 && kinds[1] > 50 && kinds[2] > 5,
            "{cuts} {kinds:?}"
        );
    }
}

//! Link interference, section 2.1.2.3 and Appendix A: the shortest distance
//! between two legs, each the segment from its base joint to its plate joint.

use nalgebra::Vector3;
use serde::Serialize;

/// Exact shortest distance between the segments `[b1, p1]` and `[b2, p2]`,
/// with the parameters `(s, t)` of the closest points
/// `b1 + s(p1 − b1)` and `b2 + t(p2 − b2)`, `s, t ∈ [0, 1]`.
///
/// This is the distance `D_i` of eq. (2.7) for every configuration at once:
/// it equals `Δ_i` of eq. (2.9) when both common-normal feet lie on the links
/// (case 1), the point-to-link distances (2.12)/(2.13) in case 2, and the
/// case-3 distances of section 2.1.2.3, and it also handles parallel legs,
/// for which eq. (2.8) is undefined. Closest points of two segments as in
/// Ericson, *Real-Time Collision Detection*, section 5.1.9.
#[inline]
pub fn segment_distance(
    b1: &Vector3<f64>,
    p1: &Vector3<f64>,
    b2: &Vector3<f64>,
    p2: &Vector3<f64>,
) -> (f64, f64, f64) {
    let d1 = p1 - b1;
    let d2 = p2 - b2;
    let r = b1 - b2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let tiny = 1e-300;
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-14 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let dist = (b1 + d1 * s - (b2 + d2 * t)).norm();
    (dist, s, t)
}

/// The case of the seed's analysis that applies (section 2.1.2.3, Fig. 2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedCase {
    /// Case 1: both feet `C_i`, `C_{i+1}` of the common normal on the links: `D = Δ`, eq. (2.9).
    BothOnLinks,
    /// Case 2, Fig. 2.4b1: `C_i` beyond `P_i`: `D` = distance from `P_i` to link `i+1`, eq. (2.12).
    FirstBeyond,
    /// Case 2, Fig. 2.4b2: `C_{i+1}` beyond `P_{i+1}`: distance from `P_{i+1}` to link `i`, eq. (2.13).
    SecondBeyond,
    /// Case 3, Fig. 2.4c1: both beyond, the foot `M_i` of `P_i` on link `i+1` lies on it: eq. (2.12).
    BothBeyondFootOfFirst,
    /// Case 3, Fig. 2.4c2: both beyond, the foot `M_{i+1}` of `P_{i+1}` on link `i` lies on it: eq. (2.13).
    BothBeyondFootOfSecond,
    /// Case 3, Fig. 2.4c3: both beyond, neither foot on a link: `D = |P_i − P_{i+1}|`.
    BothBeyondJoints,
    /// The legs are parallel: eq. (2.8) is undefined.
    Parallel,
}

/// The seed's distance between links `i` (`b1 → p1`) and `i+1` (`b2 → p2`)
/// by its case analysis, eqs. (2.8)–(2.13) and (A.1)–(A.7).
///
/// Reading of the text: the feet `C` are located by eq. (2.10)/(A.5)–(A.6),
/// whose absolute value makes the ratio non-negative, so a foot is "on the
/// link" when the ratio is at most 1 and "beyond P" otherwise (a foot below
/// the base joint is not distinguished; the seed's legs always point up).
/// In case 3 the text's roles of `M_i` and `M_{i+1}` are read so that the
/// distance used is that of the point whose foot lies on the other link
/// (`M_i`, the foot of `P_i`, lies on line `i+1`); when both feet lie on the
/// links the smaller of (2.12) and (2.13) is taken. The library uses
/// [`segment_distance`]; this function is the reference it is tested against.
pub fn seed_link_distance(
    b1: &Vector3<f64>,
    p1: &Vector3<f64>,
    b2: &Vector3<f64>,
    p2: &Vector3<f64>,
) -> (f64, SeedCase) {
    let l1 = p1 - b1;
    let l2 = p2 - b2;
    let cross = l1.cross(&l2);
    let cn = cross.norm();
    if cn <= 1e-12 * l1.norm() * l2.norm() {
        return ((b2 - b1).cross(&l1).norm() / l1.norm(), SeedCase::Parallel);
    }
    let n = cross / cn; // eq. (2.8)
    let delta = n.dot(&(b2 - b1)).abs(); // eq. (2.9)
    let m1 = n.cross(&l2); // eq. (2.11) / (A.1)
    let t1 = ((b2 - b1).dot(&m1) / l1.dot(&m1)).abs(); // eq. (2.10) / (A.5)
    let m2 = n.cross(&l1); // eq. (A.7)
    let t2 = ((b1 - b2).dot(&m2) / l2.dot(&m2)).abs(); // eq. (A.6)
    let on1 = t1 <= 1.0;
    let on2 = t2 <= 1.0;
    let d_first = (p1 - b2).cross(&l2).norm() / l2.norm(); // eq. (2.12)
    let d_second = (p2 - b1).cross(&l1).norm() / l1.norm(); // eq. (2.13)
    match (on1, on2) {
        (true, true) => (delta, SeedCase::BothOnLinks),
        (false, true) => (d_first, SeedCase::FirstBeyond),
        (true, false) => (d_second, SeedCase::SecondBeyond),
        (false, false) => {
            // M_i: foot of P_i on line i+1; M_{i+1}: foot of P_{i+1} on line i.
            let s_m1 = (p1 - b2).dot(&l2) / l2.dot(&l2);
            let s_m2 = (p2 - b1).dot(&l1) / l1.dot(&l1);
            let m1_on = (0.0..=1.0).contains(&s_m1);
            let m2_on = (0.0..=1.0).contains(&s_m2);
            match (m1_on, m2_on) {
                (true, false) => (d_first, SeedCase::BothBeyondFootOfFirst),
                (false, true) => (d_second, SeedCase::BothBeyondFootOfSecond),
                (true, true) => {
                    if d_first <= d_second {
                        (d_first, SeedCase::BothBeyondFootOfFirst)
                    } else {
                        (d_second, SeedCase::BothBeyondFootOfSecond)
                    }
                }
                (false, false) => ((p1 - p2).norm(), SeedCase::BothBeyondJoints),
            }
        }
    }
}

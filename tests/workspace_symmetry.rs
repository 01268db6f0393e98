//! Symmetry of the workspace (section 2.3.1, conclusion 2): at zero rotation
//! the standard platform's workspace is invariant under the 120° rotation
//! about Z and the mirror y → −y of eq. (2.1); for other orientations it is not.

use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stewart_opt::pose::rotation_from_rpy;
use stewart_opt::workspace::{feasible_on_line, IntervalSet, LegFrame, LineOptions};
use stewart_opt::Platform;

fn sets_along(frame: &LegFrame, o: &Vector3<f64>, u: &Vector3<f64>) -> Vec<(f64, f64)> {
    let (mut out, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
    feasible_on_line(
        frame,
        o,
        u,
        0.0,
        8.0,
        &LineOptions::default(),
        &mut out,
        &mut tmp,
    );
    out.iter().map(|(a, b)| (a.t, b.t)).collect()
}

fn same(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x.0 - y.0).abs() < 1e-9 && (x.1 - y.1).abs() < 1e-9)
}

/// Lines through the workspace region, each with its image under `map`;
/// returns (lines with a non-empty set, lines whose image set differs).
fn compare(
    frame: &LegFrame,
    map: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    seed: u64,
) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut nonempty, mut differ) = (0, 0);
    for _ in 0..400 {
        let o = Vector3::new(
            rng.random_range(-2.5..2.5),
            rng.random_range(-2.5..2.5),
            rng.random_range(3.0..8.0),
        );
        let u = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let a = sets_along(frame, &o, &u);
        let b = sets_along(frame, &map(&o), &map(&u));
        nonempty += !a.is_empty() as usize;
        differ += !same(&a, &b) as usize;
    }
    (nonempty, differ)
}

#[test]
fn zero_rotation_workspace_has_the_symmetry_of_eq_2_1() {
    let p = Platform::standard();
    let frame = LegFrame::new(&p, &Rotation3::identity());
    let r120 = Rotation3::from_axis_angle(&Vector3::z_axis(), 120f64.to_radians());
    let (n, d) = compare(&frame, |v| r120 * v, 1);
    assert!(n > 100 && d == 0, "120°: {d} of {n} lines differ");
    let (n, d) = compare(&frame, |v| Vector3::new(v.x, -v.y, v.z), 2);
    assert!(n > 100 && d == 0, "mirror: {d} of {n} lines differ");
}

#[test]
fn rotated_plate_breaks_the_symmetry() {
    let p = Platform::standard();
    let frame = LegFrame::new(&p, &rotation_from_rpy(0.0, 10f64.to_radians(), 0.0));
    let r120 = Rotation3::from_axis_angle(&Vector3::z_axis(), 120f64.to_radians());
    let (n, d) = compare(&frame, |v| r120 * v, 3);
    assert!(n > 100 && d > n / 2, "only {d} of {n} lines differ");
}

#[test]
fn zero_rotation_workspace_is_not_a_solid_of_revolution() {
    // The seed calls it "symmetrical about the Z axis"; it has the 3-fold
    // symmetry with mirrors, not full rotational symmetry: a 60° turn
    // changes the sets along lines.
    let p = Platform::standard();
    let frame = LegFrame::new(&p, &Rotation3::identity());
    let r60 = Rotation3::from_axis_angle(&Vector3::z_axis(), 60f64.to_radians());
    let (n, d) = compare(&frame, |v| r60 * v, 4);
    assert!(n > 100 && d > n / 2, "only {d} of {n} lines differ");
}

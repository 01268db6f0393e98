//! Shared helpers of the integration tests.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stewart_opt::constraints::is_feasible;
use stewart_opt::{Platform, Pose};

/// A pose drawn uniformly in x, y ∈ [−xy, xy], z ∈ z_range and each angle in
/// [−deg, deg].
pub fn random_pose(rng: &mut ChaCha8Rng, xy: f64, z_range: (f64, f64), deg: f64) -> Pose {
    let a = deg.to_radians();
    Pose::from_rpy(
        rng.random_range(-xy..xy),
        rng.random_range(-xy..xy),
        rng.random_range(z_range.0..z_range.1),
        rng.random_range(-a..a),
        rng.random_range(-a..a),
        rng.random_range(-a..a),
    )
}

/// `n` feasible poses of `platform` drawn as in [`random_pose`] with
/// x, y ∈ [−3, 3], z ∈ [3, 8] (rejection sampling, seeded).
#[allow(dead_code)]
pub fn feasible_poses(platform: &Platform, n: usize, deg: f64, seed: u64) -> Vec<Pose> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let pose = random_pose(&mut rng, 3.0, (3.0, 8.0), deg);
        if is_feasible(platform, &pose) {
            out.push(pose);
        }
    }
    out
}

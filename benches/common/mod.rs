//! Shared inputs of the benchmarks.

use stewart_opt::constraints::is_feasible;
use stewart_opt::{Platform, Pose};

/// 256 feasible poses on a deterministic low-discrepancy pattern: x, y within
/// ±`xy`, z within `z.0 ± z.1`, roll within ±15°, pitch and yaw within ±10°.
pub fn feasible_poses(platform: &Platform, xy: f64, z: (f64, f64)) -> Vec<Pose> {
    let mut out = Vec::new();
    let mut k = 0u32;
    while out.len() < 256 {
        k += 1;
        let f = |m: u32| ((k * m) % 997) as f64 / 997.0 * 2.0 - 1.0;
        let p = Pose::from_rpy_deg(
            xy * f(17),
            xy * f(31),
            z.0 + z.1 * f(47),
            15.0 * f(59),
            10.0 * f(71),
            10.0 * f(89),
        );
        if is_feasible(platform, &p) {
            out.push(p);
        }
    }
    out
}

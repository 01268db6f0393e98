//! The hot paths (IK, manipulator Jacobian, constraint checks, Newton FK) do
//! not touch the heap: counted with a global allocator.

use stewart_opt::constraints::{evaluate, is_feasible};
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn hot_paths_do_not_allocate() {
    let platform = Platform::standard();
    let model = ConventionalModel::new(&platform);
    let poses: Vec<Pose> = (0..50)
        .map(|k| {
            Pose::from_rpy_deg(
                0.02 * k as f64,
                -0.01 * k as f64,
                5.0 + 0.02 * k as f64,
                0.3 * k as f64,
                0.1,
                -0.2,
            )
        })
        .collect();
    let options = FkOptions::default();
    let (allocs, sink) = counting_alloc::allocations(|| {
        let mut sink = 0.0;
        for (k, p) in poses.iter().enumerate() {
            let r = model.readings(p).unwrap();
            let j = model.readings_jacobian(p).unwrap();
            let s = forward_kinematics(&model, &r, None, &options).unwrap();
            let w = forward_kinematics(&model, &r, Some(&poses[k.saturating_sub(1)]), &options)
                .unwrap();
            let v = evaluate(&platform, p);
            sink += r[0] + j[(0, 0)] + s.pose.position.z + w.residual + v.distances[0];
            sink += is_feasible(&platform, p) as u8 as f64;
        }
        sink
    });
    assert!(sink.is_finite());
    assert_eq!(allocs, 0, "heap allocations in the hot paths");
}

//! The per-line code of the workspace computation (closed-form feasible
//! intervals, interference search, orientation-set combination) does not
//! touch the heap: counted with a global allocator, on the test's own
//! thread only (the harness may allocate on others meanwhile).

use nalgebra::{Rotation3, Vector3};
use stewart_opt::pose::rotation_from_rpy;
use stewart_opt::workspace::{
    feasible_on_line, set_on_line, IntervalSet, LegFrame, LineOptions, SetMode,
};
use stewart_opt::Platform;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn line_code_does_not_allocate() {
    let p = Platform::standard();
    // an orientation set and a frame where interference binds (Fig. 2.14)
    let frames: Vec<LegFrame> = (0..8)
        .map(|k| {
            LegFrame::new(
                &p,
                &rotation_from_rpy(0.02 * k as f64, 0.01 * k as f64, -0.01 * k as f64),
            )
        })
        .collect();
    let twisted = LegFrame::new(
        &p,
        &Rotation3::from_axis_angle(&Vector3::z_axis(), 170f64.to_radians()),
    );
    let opts = LineOptions::default();
    let conditioned = LineOptions {
        min_inverse_condition: 0.085,
        ..Default::default()
    };
    let (mut out, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
    let (allocs, sink) = counting_alloc::allocations(|| {
        let mut sink = 0.0;
        for k in 0..200 {
            let a = k as f64 * 0.0314;
            let u = Vector3::new(a.cos() * 0.6, a.sin() * 0.6, 0.8).normalize();
            let o = Vector3::new(0.0, 0.0, 5.4);
            feasible_on_line(&frames[0], &o, &u, 0.0, 8.0, &opts, &mut out, &mut tmp);
            sink += out.moment(2);
            feasible_on_line(
                &twisted,
                &Vector3::new(-2.0, 0.0, 5.0),
                &Vector3::x(),
                0.0,
                4.0,
                &opts,
                &mut out,
                &mut tmp,
            );
            sink += out.measure();
            for mode in [SetMode::All, SetMode::Any] {
                set_on_line(&frames, mode, &o, &u, 0.0, 8.0, &opts, &mut out);
                sink += out.moment(2);
                // the certified conditioning search (issue 18) too
                set_on_line(&frames, mode, &o, &u, 0.0, 8.0, &conditioned, &mut out);
                sink += out.moment(2);
            }
        }
        sink
    });
    assert!(sink.is_finite() && sink > 0.0);
    assert_eq!(allocs, 0, "heap allocations in the per-line code");
}

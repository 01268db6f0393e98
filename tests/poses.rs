//! Pose sets (kinds, trajectories, grids, feasibility) and forward
//! kinematics along a track of readings (warm start, cold retry).

use nalgebra::Vector6;
use std::path::Path;
use stewart_opt::poses::{
    forward_track, Grid, PoseSet, PoseSetKind, TrackOptions, Trajectory, MAX_GRID_POSES,
};
use stewart_opt::tolerance::ToleranceProblem;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

fn dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn standard() -> Platform {
    Platform::from_file(&dir().join("problems/standard.toml")).unwrap()
}

#[test]
fn shipped_problem_gives_each_set_its_kind() {
    let p = ToleranceProblem::from_file(&dir().join("problems/tolerances.toml")).unwrap();
    let sets = p.pose_sets();
    let kinds: Vec<PoseSetKind> = sets.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [
            PoseSetKind::Trajectory,
            PoseSetKind::Trajectory,
            PoseSetKind::Trajectory,
            PoseSetKind::Grid
        ]
    );
    let g = p.grid.as_ref().unwrap();
    assert_eq!(sets[3].poses.len() + sets[3].infeasible, g.pose_count());
    // A trajectory named like the grid would be a different kind, not a
    // different name: the kind is what reports look at.
    assert_eq!(
        serde_json::to_value(PoseSetKind::Trajectory).unwrap(),
        "trajectory"
    );
}

#[test]
fn trajectory_runs_from_start_to_end_in_equal_steps() {
    let t = Trajectory {
        name: "d".into(),
        from: [-1.0, 0.5, 5.0, 0.0, -10.0, 4.0],
        to: [1.0, 0.5, 6.0, 20.0, 10.0, 4.0],
        points: 5,
    };
    let poses = t.poses();
    assert_eq!(poses.len(), 5);
    let a = poses[0].to_array_deg();
    let b = poses[4].to_array_deg();
    for k in 0..6 {
        assert!((a[k] - t.from[k]).abs() < 1e-12, "{k}");
        assert!((b[k] - t.to[k]).abs() < 1e-12, "{k}");
    }
    for w in poses.windows(2) {
        assert!((w[1].position.x - w[0].position.x - 0.5).abs() < 1e-12);
        assert!((w[1].position.z - w[0].position.z - 0.25).abs() < 1e-12);
    }
    let set = PoseSet::new("d", PoseSetKind::Trajectory, poses);
    // x travels 2, z travels 1: the abscissa is x.
    assert_eq!(set.travel_coordinate(4), Some(1.0));
    assert_eq!(set.travel_coordinate(5), None);
    assert_eq!(
        PoseSet::new("e", PoseSetKind::Listed, vec![]).travel_coordinate(0),
        None
    );
}

#[test]
fn grid_orders_x_fastest_and_counts_before_allocating() {
    let g = Grid {
        axes: [(-1.0, 1.0, 3), (0.0, 2.0, 2), (5.0, 5.0, 1)],
        rpy: [10.0, 0.0, 0.0],
    };
    assert_eq!(g.pose_count(), 6);
    let p = g.poses();
    assert_eq!(p.len(), 6);
    assert_eq!(p[1].position.x, 0.0);
    assert_eq!(p[1].position.y, 0.0);
    assert_eq!(p[3].position.x, -1.0);
    assert_eq!(p[3].position.y, 2.0);
    assert!((p[5].to_array_deg()[3] - 10.0).abs() < 1e-12);
    // An absurd grid saturates instead of overflowing, and exceeds the cap.
    let huge = Grid {
        axes: [(0.0, 1.0, usize::MAX), (0.0, 1.0, 3), (0.0, 1.0, 3)],
        rpy: [0.0; 3],
    };
    assert_eq!(huge.pose_count(), usize::MAX);
    assert!(huge.pose_count() > MAX_GRID_POSES);
}

#[test]
fn feasible_sets_count_what_they_leave_out() {
    let platform = standard();
    let inside = Pose::from_rpy_deg(0.0, 0.0, 6.0, 0.0, 0.0, 0.0);
    let outside = Pose::from_rpy_deg(0.0, 0.0, 60.0, 0.0, 0.0, 0.0);
    let s = PoseSet::feasible(
        "mixed",
        PoseSetKind::Listed,
        vec![inside, outside, inside],
        &platform,
    );
    assert_eq!((s.poses.len(), s.infeasible), (2, 1));
    assert_eq!(s.kind, PoseSetKind::Listed);
}

#[test]
fn track_follows_a_trajectory_and_survives_jumps_and_failures() {
    let platform = standard();
    let model = ConventionalModel::new(&platform);
    let poses = [
        Pose::from_rpy_deg(1.5, 0.0, 5.0, 0.0, 0.0, 0.0),
        Pose::from_rpy_deg(1.4, 0.1, 5.05, 1.0, 0.0, 0.0),
        // a jump: 30° about Z and 1 up, far from the warm start
        Pose::from_rpy_deg(0.0, 0.0, 6.0, 30.0, 0.0, 0.0),
    ];
    let mut readings: Vec<Vector6<f64>> =
        poses.iter().map(|p| model.readings(p).unwrap()).collect();
    // an impossible row in the middle, then the last pose again
    readings.insert(2, Vector6::new(40.0, 5.0, 5.0, 5.0, 5.0, 5.0));
    readings.push(readings[3]);
    let track = forward_track(&model, &readings, None, &TrackOptions::default()).unwrap();
    assert_eq!(track.len(), 5);
    assert!(track[2].result.is_err(), "40 against 5 has no pose");
    for (k, expect) in [(0, 0), (1, 1), (3, 2), (4, 2)] {
        let s = track[k].result.as_ref().unwrap();
        assert!(
            s.pose.position_distance(&poses[expect]) < 1e-9
                && s.pose.rotation_distance(&poses[expect]) < 1e-9,
            "row {k}"
        );
        assert!(s.residual.is_finite());
    }
    // the first row had no start to retry from
    assert!(!track[0].retried);
    // cold: every row from the default start, same answers
    let cold = forward_track(
        &model,
        &readings,
        None,
        &TrackOptions {
            cold: true,
            ..TrackOptions::default()
        },
    )
    .unwrap();
    assert!(cold.iter().all(|t| !t.retried));
    // Options are checked before any solve.
    let mut bad = TrackOptions::default();
    bad.fk.tolerance = f64::NAN;
    assert!(forward_track(&model, &readings, None, &bad).is_err());
    bad = TrackOptions::default();
    bad.fk.max_iterations = 0;
    assert!(forward_track(&model, &readings, None, &bad).is_err());
    let a = cold[3].result.as_ref().unwrap();
    assert!(a.pose.position_distance(&poses[2]) < 1e-9);
}

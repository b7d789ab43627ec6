//! Link collision shapes posed by FK, arm-vs-world and self-collision distances.

use std::path::Path;

use natmo::robot::collision::{ArmCollision, MeshMode, to_pose};
use natmo::robot::{self, LoadOptions, config};
use parry3d_f64::shape::SharedShape;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn rr_capsules_against_a_ball_match_the_analytic_distance() {
    let arm = robot::load(&root().join("robots/rr.urdf"), &LoadOptions::default()).unwrap();
    let col = ArmCollision::new(&arm, MeshMode::ConvexHull).unwrap();
    assert_eq!(col.parts.len(), 2);
    let ball = SharedShape::ball(0.1);
    let at = to_pose(&nalgebra::Isometry3::translation(1.3, 0.5, 0.0));
    for q in [[0.0, 0.0], [0.4, -1.0], [1.0, 2.0]] {
        let frames = arm.forward(&q);
        let poses = col.poses(&frames);
        let d = col.distance_to(&poses, &at, &ball);
        // Segment distances from (1.3, 0.5) to both links, minus the radii.
        let seg = |a: [f64; 2], b: [f64; 2]| {
            let (px, py) = (1.3 - a[0], 0.5 - a[1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let t = ((px * dx + py * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            ((px - t * dx).powi(2) + (py - t * dy).powi(2)).sqrt()
        };
        let e = [q[0].cos(), q[0].sin()];
        let w = [
            e[0] + 0.6 * (q[0] + q[1]).cos(),
            e[1] + 0.6 * (q[0] + q[1]).sin(),
        ];
        let want = (seg([0.0, 0.0], e).min(seg(e, w)) - 0.15).max(0.0);
        assert!((d - want).abs() < 1e-9, "q {q:?}: {d} vs {want}");
    }
}

#[test]
fn ur5_stl_meshes_pose_and_self_collide() {
    let urdf = root().join("robots/ur5.urdf");
    let (cfg, pkgs) = config::read_config(&urdf).unwrap().unwrap();
    let arm = robot::load(
        &urdf,
        &LoadOptions {
            package_paths: pkgs,
            ee: cfg.ee,
            ignore_ros_package_path: true,
            ..Default::default()
        },
    )
    .unwrap();
    for mode in [MeshMode::ConvexHull, MeshMode::TriMesh] {
        let col = ArmCollision::new(&arm, mode).unwrap();
        assert!(col.parts.len() >= 7);
        let home = cfg.home.clone().unwrap();
        let poses = col.poses(&arm.forward(&home));
        assert!(
            col.self_distance(&poses) > 0.0,
            "{mode:?}: home must be free"
        );
        // Folding the elbow fully brings the forearm onto the shoulder and upper arm.
        let folded = [0.0, -1.2, 3.1, -1.8, -1.57, 0.0];
        let poses = col.poses(&arm.forward(&folded));
        assert_eq!(col.self_distance(&poses), 0.0, "{mode:?}");
    }
}

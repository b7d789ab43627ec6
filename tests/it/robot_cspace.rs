//! C-space star worlds for the RR arm (issue 4, item 6): the fitted C-obstacles contain every
//! colliding configuration, the tuned star-world navigation function drives the arm's own
//! dynamics to the goal from random starts without a single parry-detected contact, and an
//! arrangement that cannot be split into disjoint star shapes is refused by name.

use std::path::Path;
use std::time::Instant;

use natmo::certify::{TuningOptions, tune};
use natmo::cspace::{self, CSpaceError, CSpaceOptions, Scene};
use natmo::nav::NavigationFunction;
use natmo::robot::{LoadOptions, load};
use natmo::sim::arm::ArmSimOptions;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

fn scene(obstacles: &str) -> Scene {
    let arm = load(Path::new("robots/rr.urdf"), &LoadOptions::default()).unwrap();
    Scene::new(arm, cspace::parse_obstacles(obstacles).unwrap()).unwrap()
}

/// A ball obstacle at distance `r` from the base, polar angle `ang`, in the arm's plane.
fn ball(name: &str, r: f64, ang: f64, radius: f64) -> String {
    format!(
        "[[obstacle]]\nname = \"{name}\"\nshape = \"ball\"\ncenter = [{}, {}, 0.0]\nradius = {radius}\n",
        r * ang.cos(),
        r * ang.sin()
    )
}

#[test]
fn rr_arm_reaches_goal_from_100_starts_without_contact() {
    let obs = ball("a", 1.35, 1.0, 0.1) + &ball("b", 1.35, -1.2, 0.1);
    let goal = [0.0, 1.5];
    let t = Instant::now();
    let cs = cspace::build(scene(&obs), goal, &CSpaceOptions::default()).unwrap();
    let t_fit = t.elapsed();
    assert_eq!(cs.world.obstacles.len(), 2);
    // Every lattice node of a finer, shifted lattice that collides lies inside a fitted
    // C-obstacle, at least the margin deep.
    let w = &cs.world;
    let mut colliding = 0;
    for i in 0..301 {
        for j in 0..301 {
            let q = [
                -3.1 + 6.2 * (i as f64 + 0.37) / 301.0,
                -3.1 + 6.2 * (j as f64 + 0.61) / 301.0,
            ];
            if (q[0] * q[0] + q[1] * q[1]).sqrt() >= std::f64::consts::PI {
                continue;
            }
            if cs.scene.clearance(&q) <= 0.0 {
                colliding += 1;
                assert!(
                    w.obstacles.iter().any(|o| o.implicit.beta(&q) < 0.0),
                    "colliding {q:?} outside every fitted C-obstacle"
                );
            }
        }
    }
    assert!(colliding > 100, "the obstacles must matter: {colliding}");

    let t = Instant::now();
    let tuned = tune(w, &TuningOptions::default(), &mut |_| {});
    let t_tune = t.elapsed();
    assert!(tuned.certified(), "{:?}", tuned.first_violation());

    let mut rng = StdRng::seed_from_u64(7);
    let mut starts = Vec::new();
    while starts.len() < 100 {
        let q = [rng.random_range(-3.1..3.1), rng.random_range(-3.1..3.1)];
        if tuned.nav.is_free(&q) && (q[0] - goal[0]).hypot(q[1] - goal[1]) > 0.1 {
            starts.push(q);
        }
    }
    let opts = ArmSimOptions {
        t_max: 300.0,
        tolerance: 1e-3,
        gravity: false,
        rtol: 1e-7,
        atol: 1e-9,
        sample_dt: 1.0,
    };
    let t = Instant::now();
    let runs: Vec<_> = starts
        .par_iter()
        .map(|s| cspace::drive(&cs, &tuned, *s, &opts))
        .collect();
    let t_sim = t.elapsed();
    let reached = runs.iter().filter(|r| r.reached).count();
    let collided = runs.iter().filter(|r| r.collided).count();
    let min_clear = runs
        .iter()
        .map(|r| r.min_clearance)
        .fold(f64::INFINITY, natmo::linalg::nan_min);
    let max_time = runs
        .iter()
        .map(|r| r.time_s)
        .fold(0.0, natmo::linalg::nan_max);
    eprintln!(
        "fit {t_fit:?} ({} queries, h {:.4}, L {:.3}, margin {:.4}); tune {t_tune:?}: k {} \
         lambda {:?} kp {:.3} kd {:.3}; sims {t_sim:?}: reached {reached}/100, collided \
         {collided}, min clearance {min_clear:.4} m, slowest {max_time:.1} s",
        cs.queries,
        cs.spacing,
        cs.lipschitz,
        cs.margin,
        tuned.nav.k(),
        tuned.nav.lambda(),
        tuned.kp,
        tuned.kd
    );
    for i in &cs.info {
        eprintln!("{i:?}");
    }
    assert_eq!(collided, 0);
    assert_eq!(
        reached,
        100,
        "{:?}",
        runs.iter()
            .filter(|r| !r.reached)
            .map(|r| (&r.start, &r.q))
            .collect::<Vec<_>>()
    );
}

#[test]
fn obstacle_within_the_first_link_is_refused() {
    // A post next to the shoulder blocks link 1 at every elbow angle: its C-obstacle is a
    // band across the whole joint range.
    let obs = ball("post", 0.5, 2.0, 0.1);
    let err = cspace::build(scene(&obs), [0.0, 1.5], &CSpaceOptions::default()).unwrap_err();
    assert!(matches!(err, CSpaceError::Boundary(_)), "{err}");
    assert!(err.to_string().contains("post"), "{err}");
}

#[test]
fn touching_c_obstacles_are_refused() {
    let obs = ball("a", 1.35, 1.0, 0.1) + &ball("b", 1.35, 1.6, 0.1);
    let err = cspace::build(scene(&obs), [-2.0, 1.5], &CSpaceOptions::default()).unwrap_err();
    eprintln!("{err}");
    assert!(matches!(err, CSpaceError::Touch(..)), "{err}");
    assert!(
        err.to_string()
            .contains("not separable into disjoint star shapes")
    );
}

#[test]
fn obstacle_file_errors_name_the_obstacle() {
    let e = cspace::parse_obstacles(
        "[[obstacle]]\nname = \"p\"\nshape = \"ball\"\ncenter = [0, 0, 0]\n",
    )
    .err()
    .unwrap();
    assert!(e.contains("\"p\"") && e.contains("radius"), "{e}");
    let e = cspace::parse_obstacles("[[obstacle]]\nshape = \"cone\"\ncenter = [0, 0, 0]\n")
        .err()
        .unwrap();
    assert!(e.contains("obstacle-0") && e.contains("cone"), "{e}");
    assert!(cspace::parse_obstacles("[[obstacle]]\nshape = 3\n").is_err());
    let ok = cspace::parse_obstacles(
        "[[obstacle]]\nshape = \"cuboid\"\ncenter = [1.3, 0, 0]\nhalf_extents = [0.05, 0.05, 0.2]\nrpy = [0, 0, 0.3]\n\
         [[obstacle]]\nshape = \"capsule\"\ncenter = [0, 1.3, 0]\nradius = 0.05\nhalf_height = 0.3\n",
    )
    .unwrap();
    assert_eq!(ok.len(), 2);
}

#[test]
fn goal_in_collision_and_three_joint_arm_are_refused() {
    let obs = ball("a", 1.35, 1.0, 0.1);
    let err = cspace::build(scene(&obs), [1.0, 0.0], &CSpaceOptions::default()).unwrap_err();
    assert!(matches!(err, CSpaceError::Goal(_)), "{err}");
    let arm = load(Path::new("robots/planar3.urdf"), &LoadOptions::default()).unwrap();
    if let Ok(s) = Scene::new(arm, cspace::parse_obstacles(&obs).unwrap()) {
        let err = cspace::build(s, [0.0, 0.0], &CSpaceOptions::default()).unwrap_err();
        assert!(matches!(err, CSpaceError::Input(_)), "{err}");
    }
}

#[test]
fn cli_runs_the_bundled_example() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_natmo"))
        .args([
            "cspace",
            "robots/rr.urdf",
            "--obstacles",
            "robots/rr.cspace.toml",
            "--goal",
            "0,1.5",
            "--starts",
            "20",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reached"], 20);
    assert_eq!(v["collided"], 0);
    assert_eq!(v["c_obstacles"].as_array().unwrap().len(), 2);
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_natmo"))
        .args([
            "cspace",
            "robots/rr.urdf",
            "--obstacles",
            "robots/rr.cspace.toml",
            "--goal",
            "1,0",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&bad.stderr);
    assert!(
        msg.lines().count() == 1 && msg.contains("inside C-obstacle"),
        "{msg}"
    );
}

#[test]
fn cuboid_and_capsule_obstacles_are_navigated_without_contact() {
    let obs = "[[obstacle]]\nname = \"box\"\nshape = \"cuboid\"\ncenter = [1.1, -0.8, 0.0]\n\
               half_extents = [0.06, 0.06, 0.3]\nrpy = [0, 0, 0.4]\n\
               [[obstacle]]\nname = \"pole\"\nshape = \"capsule\"\ncenter = [0.1, 1.4, 0.0]\n\
               radius = 0.06\nhalf_height = 0.5\n";
    let cs = cspace::build(scene(obs), [0.0, 2.0], &CSpaceOptions::default()).unwrap();
    assert_eq!(cs.info.len(), 2);
    let tuned = tune(&cs.world, &TuningOptions::default(), &mut |_| {});
    assert!(tuned.certified(), "{:?}", tuned.first_violation());
    let opts = ArmSimOptions {
        t_max: 300.0,
        gravity: false,
        sample_dt: 1.0,
        ..ArmSimOptions::default()
    };
    let mut rng = StdRng::seed_from_u64(11);
    let starts: Vec<[f64; 2]> =
        std::iter::repeat_with(|| [rng.random_range(-3.1..3.1), rng.random_range(-3.1..3.1)])
            .filter(|q| tuned.nav.is_free(q))
            .take(40)
            .collect();
    let runs: Vec<_> = starts
        .par_iter()
        .map(|s| cspace::drive(&cs, &tuned, *s, &opts))
        .collect();
    assert!(runs.iter().all(|r| r.reached && !r.collided));
}

fn planar3_scene(obstacles: &str) -> Scene {
    let arm = load(Path::new("robots/planar3.urdf"), &LoadOptions::default()).unwrap();
    Scene::new(arm, cspace::parse_obstacles(obstacles).unwrap()).unwrap()
}

#[test]
fn planar3_arm_reaches_goal_from_random_starts_without_contact() {
    let text = std::fs::read_to_string("robots/planar3.cspace.toml").unwrap();
    let goal = [1.6, 0.0, 0.0];
    let t = Instant::now();
    let cs = cspace::build3(planar3_scene(&text), goal, &CSpaceOptions::default()).unwrap();
    let t_fit = t.elapsed();
    for i in &cs.info {
        eprintln!("{i:?}");
    }
    assert_eq!(cs.world.obstacles.len(), 1);
    // A finer, shifted lattice: every colliding node inside a fitted C-obstacle.
    let w = &cs.world;
    let m = 81;
    let r = 2.6;
    let nodes: Vec<[f64; 3]> = (0..m * m * m)
        .map(|k| {
            let c = [k / (m * m), (k / m) % m, k % m];
            let off = [0.37, 0.61, 0.19];
            std::array::from_fn(|a| -r + 2.0 * r * (c[a] as f64 + off[a]) / m as f64)
        })
        .filter(|q: &[f64; 3]| (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() < r)
        .collect();
    let bad: Vec<[f64; 3]> = nodes
        .par_iter()
        .filter(|q| cs.scene.clearance(&q[..]) <= 0.0)
        .filter(|q| !w.obstacles.iter().any(|o| o.implicit.beta(q) < 0.0))
        .copied()
        .collect();
    let colliding = nodes
        .par_iter()
        .filter(|q| cs.scene.clearance(&q[..]) <= 0.0)
        .count();
    assert!(
        bad.is_empty(),
        "colliding outside every C-obstacle: {bad:?}"
    );
    assert!(colliding > 100, "the obstacles must matter: {colliding}");

    let t = Instant::now();
    let tuned = tune(w, &TuningOptions::default(), &mut |_| {});
    let t_tune = t.elapsed();
    assert!(tuned.certified(), "{:?}", tuned.first_violation());
    let mut rng = StdRng::seed_from_u64(3);
    let n_starts = 100;
    let mut starts = Vec::new();
    while starts.len() < n_starts {
        let q = [
            rng.random_range(-r..r),
            rng.random_range(-r..r),
            rng.random_range(-r..r),
        ];
        if tuned.nav.is_free(&q) && (q[0] - goal[0]).hypot(q[1].hypot(q[2])) > 0.1 {
            starts.push(q);
        }
    }
    let opts = ArmSimOptions {
        t_max: 300.0,
        tolerance: 1e-3,
        gravity: false,
        sample_dt: 1.0,
        ..ArmSimOptions::default()
    };
    let t = Instant::now();
    let runs: Vec<_> = starts
        .par_iter()
        .map(|s| cspace::drive_scene(&cs.scene, &tuned, *s, &opts))
        .collect();
    let t_sim = t.elapsed();
    let reached = runs.iter().filter(|r| r.reached).count();
    let collided = runs.iter().filter(|r| r.collided).count();
    let min_clear = runs
        .iter()
        .map(|r| r.min_clearance)
        .fold(f64::INFINITY, natmo::linalg::nan_min);
    eprintln!(
        "planar3: fit {t_fit:?} ({} queries, h {:.4}, L {:.3}, margin {:.4}; {colliding} \
         colliding of {} fine nodes); tune {t_tune:?}: k {} lambda {:?} kp {:.3} kd {:.3}; \
         sims {t_sim:?}: reached {reached}/{n_starts}, collided {collided}, min clearance \
         {min_clear:.4} m",
        cs.queries,
        cs.spacing,
        cs.lipschitz,
        cs.margin,
        nodes.len(),
        tuned.nav.k(),
        tuned.nav.lambda(),
        tuned.kp,
        tuned.kd
    );
    assert_eq!(collided, 0);
    assert_eq!(reached, n_starts);
}

#[test]
fn planar3_inseparable_c_obstacles_are_refused() {
    let post = |name: &str, r: f64, ang: f64, radius: f64| {
        format!(
            "[[obstacle]]\nname = \"{name}\"\nshape = \"ball\"\ncenter = [{}, {}, 0.0]\nradius = {radius}\n",
            r * ang.cos(),
            r * ang.sin()
        )
    };
    let opts = CSpaceOptions::default();
    // Two posts 0.5 rad apart: their C-obstacles overlap.
    let obs = post("a", 1.15, 0.0, 0.05) + &post("b", 1.15, 0.5, 0.05);
    let err = cspace::build3(planar3_scene(&obs), [-1.6, 0.0, 0.0], &opts).unwrap_err();
    assert!(matches!(err, CSpaceError::Touch(..)), "{err}");
    // A post nearer the base: link 3 reaches it from strongly bent arms too, and its
    // C-obstacle leaves the joint-limit ball.
    let obs = post("near", 1.09, -1.2, 0.06);
    let err = cspace::build3(planar3_scene(&obs), [1.6, 0.0, 0.0], &opts).unwrap_err();
    assert!(matches!(err, CSpaceError::Boundary(_)), "{err}");
    assert!(err.to_string().contains("near"), "{err}");
    // The goal in collision, and the wrong joint count.
    let obs = post("post", 1.15, 0.0, 0.05);
    let err = cspace::build3(planar3_scene(&obs), [0.0, 0.0, 0.0], &opts).unwrap_err();
    assert!(matches!(err, CSpaceError::Goal(_)), "{err}");
    let err = cspace::build3(scene(&obs), [0.0, 0.0, 0.0], &opts).unwrap_err();
    assert!(matches!(err, CSpaceError::Input(_)), "{err}");
}

#[test]
fn cli_runs_the_three_joint_example() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_natmo"))
        .args([
            "cspace",
            "robots/planar3.urdf",
            "--obstacles",
            "robots/planar3.cspace.toml",
            "--goal",
            "1.6,0,0",
            "--starts",
            "20",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reached"], 20);
    assert_eq!(v["collided"], 0);
    assert_eq!(v["goal"].as_array().unwrap().len(), 3);
    assert_eq!(v["c_obstacles"][0]["center"].as_array().unwrap().len(), 3);
}

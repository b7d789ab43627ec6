//! Navigation through the kinematics: Proposition 3 on the RR arm, bundled arms reaching
//! their targets, and every bundled test URDF loading or failing with a named reason.

use std::path::{Path, PathBuf};

use natmo::nav::kinematic::{self, KinCensusOptions, KinematicNav, Task};
use natmo::robot::{self, LoadOptions, config};
use natmo::sim::arm::{self as armsim, ArmGains, ArmSimOptions};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn rr_census_reproduces_proposition_3_on_a_grid_of_targets() {
    let arm = robot::load(&root().join("robots/rr.urdf"), &LoadOptions::default()).unwrap();
    let (l1, l2) = (1.0, 0.6);
    let opts = KinCensusOptions {
        starts: 200,
        ..Default::default()
    };
    let mut n = 0;
    for &r in &[0.45, 0.7, 1.0, 1.3, 1.55] {
        for k in 0..6 {
            let a = k as f64 * 1.05 - 2.9;
            let t = nalgebra::Vector3::new(r * a.cos(), r * a.sin(), 0.0);
            let nav = KinematicNav::new(&arm, Task::Hooke { target: t });
            let c = kinematic::census::<2>(&nav, &opts);
            let minima: Vec<_> = c.critical_points.iter().filter(|p| p.index == 0).collect();
            assert_eq!(minima.len(), 2, "target {t}: minima {minima:?}");
            for m in &minima {
                assert!(m.phi < 1e-20, "a minimum is not at the target: {m:?}");
                assert!(!m.singular);
            }
            // The two IK solutions: elbow up and elbow down.
            assert!((minima[0].q[1] + minima[1].q[1]).abs() < 1e-8);
            let others: Vec<_> = c.critical_points.iter().filter(|p| p.index > 0).collect();
            assert_eq!(others.len(), 4, "target {t}: {others:?}");
            for p in &others {
                assert!(p.singular && !p.degenerate, "{p:?}");
                let s = p.q[1].sin().abs();
                assert!(s < 1e-9, "not at q2 = 0 or pi: {p:?}");
            }
            assert_eq!(others.iter().filter(|p| p.index == 2).count(), 1);
            assert_eq!(c.morse_sum, 0, "Euler characteristic of the torus");
            assert_eq!(c.euler_characteristic, 0);
            assert_eq!(c.faces, 1, "continuous joints: no limits, no faces");
            assert_eq!(c.spurious_minima, 0);
            assert!(c.holds(), "{:?}", c.violations);
            assert!(r > (l1 - l2) && r < l1 + l2);
            n += 1;
        }
    }
    assert_eq!(n, 30);
}

fn rr_limited() -> robot::Arm {
    robot::load(
        &root().join("tests/data/urdf/natmo/rr_limited.urdf"),
        &LoadOptions::default(),
    )
    .unwrap()
}

#[test]
fn a_target_outside_the_joint_limits_is_unreachable_with_its_boundary_minimum() {
    // Shoulder in [-0.5, 0.5], elbow in [0.2, 2.0]: the target behind the arm is in the
    // annulus, but no configuration within the limits reaches it.
    let arm = rr_limited();
    let t = nalgebra::Vector3::new(-0.9, 0.7, 0.0);
    let nav = KinematicNav::new(&arm, Task::Hooke { target: t });
    let c = kinematic::census::<2>(&nav, &KinCensusOptions::default());
    assert!(!c.reachable_within_limits);
    assert!(!c.holds());
    assert_eq!(
        c.faces, 9,
        "the interior, four edges and four corners of the box"
    );
    assert_eq!(c.euler_characteristic, 1);
    assert_eq!(c.morse_sum, 1, "{:?}", c.critical_points);
    let b = c.boundary_minimum.as_ref().expect("a boundary minimum");
    assert_eq!(b.index, 0);
    assert!(!b.limits.is_empty(), "{b:?}");
    assert!(b.phi > 0.1, "{b:?}");
    // It is the lowest point of φ̂ on the box: no sample of the box does better.
    let mut best = f64::INFINITY;
    for i in 0..=100 {
        for j in 0..=100 {
            let q = [-0.5 + i as f64 * 0.01, 0.2 + j as f64 * 0.018];
            best = best.min(nav.value(&q));
        }
    }
    assert!(b.phi <= best + 1e-12, "{} > {best}", b.phi);
    // −∇φ̂ points out through every pinned limit.
    let (_, g, _) = nav.gradient(&b.q);
    for l in &b.limits {
        let (name, side) = l.split_once('=').unwrap();
        let i = arm.dofs.iter().position(|d| d.name == name).unwrap();
        match side {
            "upper" => assert!(g[i] < 0.0, "{l}: {}", g[i]),
            "lower" => assert!(g[i] > 0.0, "{l}: {}", g[i]),
            _ => panic!("{l}"),
        }
    }
    assert!(c.violations[0].contains("unreachable within the joint limits"));
}

#[test]
fn a_reachable_target_within_the_limits_passes_with_the_box_morse_relation() {
    let arm = rr_limited();
    for t in [[0.9, 0.7, 0.0], [1.2, 0.3, 0.0], [1.1158, 0.8736, 0.0]] {
        let nav = KinematicNav::new(
            &arm,
            Task::Hooke {
                target: nalgebra::Vector3::from(t),
            },
        );
        let c = kinematic::census::<2>(&nav, &KinCensusOptions::default());
        assert!(c.reachable_within_limits, "{t:?}");
        assert_eq!(
            c.ik_solutions, 1,
            "{t:?}: the elbow-down solution is outside the limits"
        );
        assert_eq!(
            c.morse_sum, c.euler_characteristic,
            "{t:?}: {:?}",
            c.critical_points
        );
        assert!(c.holds(), "{t:?}: {:?}", c.violations);
    }
}

#[test]
fn bundled_arms_reach_their_targets_within_10_s() {
    for name in ["rr", "planar3", "scara", "ur5", "panda"] {
        let urdf = root().join(format!("robots/{name}.urdf"));
        let (cfg, pkgs) = config::read_config(&urdf).unwrap().unwrap();
        let opts = LoadOptions {
            package_paths: pkgs,
            ee: cfg.ee.clone(),
            ignore_ros_package_path: true,
            ..Default::default()
        };
        let arm = robot::load(&urdf, &opts).unwrap();
        let target = cfg.target.unwrap();
        let nav = KinematicNav::new(
            &arm,
            Task::Hooke {
                target: target.into(),
            },
        );
        let gains = ArmGains {
            kp: cfg.kp.unwrap(),
            kd: cfg.kd.unwrap(),
        };
        let start = cfg.home.clone().unwrap();
        let run = armsim::simulate(&arm, &nav, gains, &start, &ArmSimOptions::default(), None);
        assert!(
            run.reached,
            "{name}: error {} after {} s",
            run.error, run.time_s
        );
        assert!(run.time_s <= 10.0);
    }
}

fn all_urdfs(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            all_urdfs(&p, out);
        } else if p.extension().is_some_and(|x| x == "urdf") {
            out.push(p);
        }
    }
}

#[test]
fn every_bundled_test_urdf_loads_or_fails_with_its_reason() {
    let dir = root().join("tests/data/urdf");
    let mut files = Vec::new();
    all_urdfs(&dir, &mut files);
    files.sort();
    assert!(files.len() >= 20, "{} URDFs", files.len());
    let mut loaded = 0;
    let mut several_leaves = 0;
    for f in &files {
        let opts = LoadOptions {
            ignore_ros_package_path: true,
            ..Default::default()
        };
        match robot::load(f, &opts) {
            Ok(a) => {
                loaded += 1;
                let q = a.home();
                let m = a.mass_matrix(&q);
                assert!(m.iter().all(|v| v.is_finite()), "{}", f.display());
                // No --ee needed: the default is a leaf, and when there are several the
                // choice is noted.
                let leaves = a.leaves();
                assert!(leaves.contains(&a.ee), "{}", f.display());
                if leaves.len() > 1 {
                    several_leaves += 1;
                    let ee = &a.links[a.ee].name;
                    assert!(
                        a.notes
                            .iter()
                            .any(|n| n.starts_with(&format!("end effector \"{ee}\""))),
                        "{}: {:?}",
                        f.display(),
                        a.notes
                    );
                }
            }
            Err(e) => {
                let s = e.to_string();
                assert!(!s.contains('\n'));
                let known = s.contains("not found")
                    || s.contains("roots")
                    || s.contains("not supported")
                    || s.contains("malformed URDF")
                    || s.contains("is not defined");
                eprintln!("{s}");
                assert!(known, "unexpected failure: {s}");
            }
        }
    }
    assert!(loaded >= 14, "only {loaded} of {} loaded", files.len());
    assert!(
        several_leaves >= 3,
        "{several_leaves} URDFs with several leaves"
    );
}

/// `ArmGains::along_motion` on drake's iiwa14 (no `.arm.toml`): the gains settle the run in a
/// few seconds from several starts and targets, every mode of the linearised loop is at least
/// critically damped, and asking for half the time doubles `√K_p` and `K_d` (the ratio is
/// scale-free).
#[test]
fn gains_from_the_motion_settle_the_iiwa_in_a_few_seconds() {
    let urdf = root()
        .join("tests/data/urdf/drake_models/iiwa_description/urdf/iiwa14_spheres_collision.urdf");
    let arm = robot::load(&urdf, &LoadOptions::default()).unwrap();
    let home = arm.home();
    let bent = vec![0.3, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0];
    for (start, target) in [
        (&home, [0.5, 0.2, 0.6]),
        (&home, [0.4, -0.3, 0.5]),
        (&bent, [-0.3, 0.4, 0.8]),
        (&bent, [0.6, 0.0, 0.3]),
    ] {
        let c = ArmGains::along_motion(&arm, start, target, 1e-3, 3.0).unwrap();
        assert!(c.zeta >= 1.0 - 1e-9, "{c:?}");
        let half = ArmGains::along_motion(&arm, start, target, 1e-3, 1.5).unwrap();
        assert!(
            (half.gains.kp / c.gains.kp - 4.0).abs() < 1e-9,
            "{half:?} {c:?}"
        );
        assert!(
            (half.gains.kd / c.gains.kd - 2.0).abs() < 1e-9,
            "{half:?} {c:?}"
        );
        let nav = KinematicNav::new(
            &arm,
            Task::Hooke {
                target: target.into(),
            },
        );
        let run = armsim::simulate(&arm, &nav, c.gains, start, &ArmSimOptions::default(), None);
        assert!(
            run.reached && run.time_s < 6.0,
            "{target:?} from {start:?}: reached {} in {} s, error {} ({})",
            run.reached,
            run.time_s,
            run.error,
            c.describe()
        );
    }
}

//! Navigation through the kinematics: Proposition 3 on the RR arm, bundled arms reaching
//! their targets, and every shared URDF loading or failing with a named reason.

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
            assert_eq!(c.spurious_minima, 0);
            assert!(r > (l1 - l2) && r < l1 + l2);
            n += 1;
        }
    }
    assert_eq!(n, 30);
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
fn every_shared_urdf_loads_or_fails_with_its_reason() {
    let dir = root().join("../shared/data/urdf");
    let mut files = Vec::new();
    all_urdfs(&dir, &mut files);
    files.sort();
    assert!(files.len() >= 20, "{} URDFs", files.len());
    let mut loaded = 0;
    for f in &files {
        let opts = LoadOptions {
            ignore_ros_package_path: true,
            ..Default::default()
        };
        let mut res = robot::load(f, &opts);
        if let Err(e) = &res {
            // Several leaves: name the first one as the end effector and load again.
            let s = e.to_string();
            if let Some(list) = s.split_once(" leaf links (").map(|(_, r)| r) {
                let first = list.split([',', ')']).next().unwrap().trim().to_string();
                let o = LoadOptions {
                    ee: Some(first),
                    ignore_ros_package_path: true,
                    ..Default::default()
                };
                res = robot::load(f, &o);
            }
        }
        match res {
            Ok(a) => {
                loaded += 1;
                let q = a.home();
                let m = a.mass_matrix(&q);
                assert!(m.iter().all(|v| v.is_finite()), "{}", f.display());
            }
            Err(e) => {
                let s = e.to_string();
                assert!(!s.contains('\n'));
                let known = s.contains("leaf links")
                    || s.contains("not found")
                    || s.contains("roots")
                    || s.contains("not supported")
                    || s.contains("malformed URDF")
                    || s.contains("is not defined");
                eprintln!("{s}");
                assert!(known, "unexpected failure: {s}");
            }
        }
    }
    assert!(loaded >= 12, "only {loaded} of {} loaded", files.len());
}

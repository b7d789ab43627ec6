//! Client simulators over the bus: the plant integrated here, the control asked of a real
//! service on loopback at every stage — the same trajectory as in process, to 1e-12 (in fact
//! to the last bit: the service computes the same expression and JSON carries `f64` exactly).

use crate::common::{blocking, bundled_catalog, client, natmo, serve, within};
use natmo::attitude::Start;
use natmo::attitude::track::{LocalAttitude, track};
use natmo::bus::{RemoteArm, RemoteAttitude, RemoteNav};
use natmo::linalg::nan_max;
use natmo::nav::kinematic::{KinematicNav, Task};
use natmo::service::nav::AnyService;
use natmo::sim::arm::{self as armsim, ArmSimOptions};
use natmo::sim::{NaturalMotion, SimOptions, simulate_with};

/// The largest coordinate difference of two trajectories; NaN if any sample of either is
/// NaN, so that `max_diff(..) <= tol` fails on a NaN trajectory.
fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "trajectory lengths");
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| {
            assert_eq!(p.len(), q.len(), "sample sizes");
            p.iter().zip(q).map(|(x, y)| (x - y).abs())
        })
        .fold(0.0, nan_max)
}

#[test]
fn the_trajectory_comparison_fails_on_a_nan_trajectory() {
    let good = vec![vec![0.0, 1.0], vec![0.5, 0.25]];
    let mut bad = good.clone();
    bad[1][0] = f64::NAN;
    assert_eq!(max_diff(&good, &good), 0.0);
    assert!((max_diff(&good, &[vec![0.0, 1.0], vec![0.5, 0.5]]) - 0.25).abs() < 1e-15);
    for (a, b) in [(&good, &bad), (&bad, &good), (&bad, &bad)] {
        let d = max_diff(a, b);
        assert!(d.is_nan(), "{d}");
        // The check the tests make: it must fail.
        let passes = d <= 1e-12;
        assert!(!passes);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn point_robots_in_a_sphere_and_a_star_world_follow_the_same_trajectory() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    blocking(300, move || {
        for (name, start) in [("me570", [-7.5, 1.5]), ("star_boxes", [-8.0, 1.0])] {
            let svc = catalog.world(name).unwrap();
            let AnyService::D2(s) = svc.as_ref() else {
                unreachable!()
            };
            let w = &s.world;
            let o = SimOptions {
                kp: s.tuned.kp,
                kd: s.tuned.kd,
                max_time_s: 120.0,
                ..Default::default()
            };
            let clearance = |q: &[f64; 2]| w.clearance(q).0;
            let local = NaturalMotion {
                nav: &s.tuned.nav,
                kp: o.kp,
                kd: o.kd,
            };
            let a = simulate_with(&local, w.destination, &clearance, &start, &o);
            let remote = RemoteNav {
                client: &c,
                world: name.into(),
                kp: None,
                kd: None,
            };
            let b = simulate_with(&remote, w.destination, &clearance, &start, &o);
            assert!(b.failure.is_none(), "{:?}", b.failure);
            assert!(a.reached && b.reached, "{name}");
            assert_eq!(a.steps, b.steps, "{name}");
            let d = max_diff(&a.trajectory, &b.trajectory);
            assert!(d <= 1e-12, "{name}: trajectories differ by {d}");
            assert!((a.time_s - b.time_s).abs() <= 1e-12);
            assert!(a.trajectory.len() > 50, "{name}: a real run");
        }
    })
    .await;
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_arm_and_a_satellite_follow_the_same_trajectory() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    blocking(300, move || {
        // The paper's RR arm under gravity compensation toward its .arm.toml target.
        let e = catalog.arm("rr").unwrap();
        let target = e.config.target.unwrap();
        let nav = KinematicNav::new(
            &e.arm,
            Task::Hooke {
                target: target.into(),
            },
        );
        let start = e.config.home.clone().unwrap();
        let opts = ArmSimOptions::default();
        let a = armsim::simulate(&e.arm, &nav, e.gains, &start, &opts, None);
        let ctl = RemoteArm {
            client: &c,
            robot: "rr".into(),
            target,
            gravity: opts.gravity,
            kp: None,
            kd: None,
        };
        let b = armsim::simulate_with(&e.arm, &ctl, &nav, &start, &opts, None);
        assert!(b.failure.is_none(), "{:?}", b.failure);
        assert!(a.reached && b.reached);
        assert_eq!(a.steps, b.steps);
        let d = max_diff(&a.trajectory, &b.trajectory);
        assert!(d <= 1e-12, "arm trajectories differ by {d}");

        // A satellite tracking a spinning reference from a far attitude.
        let sat = catalog.satellite("lee2010").unwrap();
        let start = Start {
            quat: [0.1, 0.7, -0.5, 0.5],
            omega: [0.2, -0.1, 0.3],
        };
        let q = start.quat;
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let start = Start {
            quat: q.map(|x| x / n),
            ..start
        };
        let reference = serde_json::json!({"kind": "spin", "omega": [0.3, -0.2, 0.5]});
        let a = track(
            &sat,
            &LocalAttitude { satellite: &sat },
            Some(&reference),
            &start,
            0.02,
            4.0,
        );
        let fb = RemoteAttitude {
            client: &c,
            satellite: "lee2010".into(),
        };
        let b = track(&sat, &fb, Some(&reference), &start, 0.02, 4.0);
        assert!(b.failure.is_none(), "{:?}", b.failure);
        assert_eq!(a.samples.len(), 200);
        assert_eq!(a.samples.len(), b.samples.len());
        let mut d: f64 = 0.0;
        for (x, y) in a.samples.iter().zip(&b.samples) {
            for i in 0..3 {
                d = nan_max(d, (x.omega[i] - y.omega[i]).abs());
                for j in 0..3 {
                    d = nan_max(d, (x.r[i][j] - y.r[i][j]).abs());
                }
            }
        }
        assert!(d <= 1e-12, "attitude trajectories differ by {d}");
        assert!(a.samples.last().unwrap().error_angle < a.samples[0].error_angle);
    })
    .await;
    within(30, server.close()).await.unwrap();
}

/// `natmo sim --remote`, `natmo arm-sim --remote` and `natmo attitude run --remote` print
/// the same runs as without it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_command_line_simulators_agree_with_and_without_remote() {
    let (server, endpoint) = serve(bundled_catalog(false)).await;
    blocking(600, move || {
        let run = |args: &[&str]| natmo(args).cached().json();
        let cases: Vec<Vec<&str>> = vec![
            vec![
                "sim",
                "worlds/star_ellipses.toml",
                "--starts",
                "2",
                "--seed",
                "3",
                "--json",
            ],
            vec![
                "sim",
                "worlds/spatial.toml",
                "--start",
                "0.5,0.5,4",
                "--json",
            ],
            vec!["arm-sim", "robots/planar3.urdf", "--json"],
            vec![
                "attitude",
                "run",
                "--satellite",
                "lee2010",
                "--reference",
                "sinusoid",
                "--duration",
                "6",
                "--json",
            ],
        ];
        for args in cases {
            let a = run(&args);
            let mut remote = args.clone();
            remote.extend(["--remote", endpoint.as_str()]);
            let b = run(&remote);
            if args[0] == "attitude" {
                assert_eq!(a["samples"], b["samples"], "{args:?}");
                assert!(a["samples"].as_array().unwrap().len() >= 100);
            } else {
                let ra = a["runs"].as_array().unwrap();
                let rb = b["runs"].as_array().unwrap();
                assert_eq!(ra.len(), rb.len(), "{args:?}");
                for (x, y) in ra.iter().zip(rb) {
                    assert_eq!(x["trajectory"], y["trajectory"], "{args:?}");
                    assert_eq!(x["reached"], true, "{args:?}");
                    assert!(x["trajectory"].as_array().unwrap().len() > 5);
                }
            }
        }
    })
    .await;
    within(30, server.close()).await.unwrap();
}

//! Every key of the interface over a real Zenoh session on loopback: replies equal the
//! in-process math, bad payloads get `reply_err` of the right kind and the service keeps
//! serving, batches, loads, liveliness, and many concurrent clients.

use crate::common::{blocking, bundled_catalog, client, serve, within};
use natmo::bus::{Client, ClientError};
use natmo::service::arm::{ArmRequest, RobotRequest};
use natmo::service::attitude::AttitudeRequest;
use natmo::service::nav::NavRequest;
use natmo::service::{Catalog, ErrorKind, Limits};
use serde_json::{Value, json};

/// The timeout of a request that tunes or certifies (a load, a new goal).
const LOAD_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(120);

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

fn nav_local(c: &Catalog, world: &str, r: &NavRequest) -> natmo::service::nav::NavReply {
    c.world(world).unwrap().nav(r, &Limits::default()).unwrap()
}

fn kind(r: Result<Vec<u8>, ClientError>) -> ErrorKind {
    match r {
        Err(ClientError::Service(e)) => {
            assert!(!e.error.contains('\n'), "{e:?}");
            e.kind
        }
        other => panic!("expected a service error, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_key_answers_like_the_in_process_math() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    let cat = catalog.clone();
    blocking(120, move || {
        // info
        let info = c.info().unwrap();
        assert_eq!(info.worlds.len(), 7);
        assert!(info.robots.contains(&"rr".to_string()));
        assert!(info.satellites.contains(&"mst2011".to_string()));
        assert!(info.instance.is_some());
        // world: the certification report, the same as `natmo check --json`
        for w in &info.worlds {
            let r = c.world(w).unwrap();
            assert_eq!(&r, cat.world(w).unwrap().report(), "{w}");
            assert!(r.certified);
            assert_eq!(r.name, *w);
        }
        // nav, in a sphere world, a star world and in 3-D
        for (w, q, dq) in [
            ("me570", vec![-7.0, 1.0], vec![0.1, 0.0]),
            ("star_boxes", vec![1.0, -8.0], vec![0.0, 0.3]),
            ("spatial", vec![0.5, 0.5, 4.0], vec![0.0, 0.0, 0.0]),
        ] {
            let req = NavRequest {
                q,
                dq: Some(dq),
                ..Default::default()
            };
            let got = c.nav(w, &req).unwrap();
            let want = nav_local(&cat, w, &req);
            assert!(close(&got.u, &want.u, 1e-12), "{w}: {got:?} vs {want:?}");
            assert!(close(&got.grad, &want.grad, 1e-12), "{w}");
            assert!((got.phi - want.phi).abs() <= 1e-12 && got.free);
            assert!((got.energy - want.energy).abs() <= 1e-12 * want.energy.abs().max(1.0));
        }
        // robot and arm
        let e = cat.arm("rr").unwrap();
        let rq = RobotRequest {
            q: Some(vec![0.3, -0.5]),
        };
        let got = c.robot("rr", &rq).unwrap();
        let want = natmo::service::arm::robot(&e, &rq, &Limits::default()).unwrap();
        assert_eq!(got, want);
        assert_eq!(got.jacobian.len(), 6);
        let ar = ArmRequest {
            q: vec![0.3, -0.5],
            dq: Some(vec![0.1, 0.2]),
            target: Some([0.9, 0.7, 0.0]),
            gravity: Some(true),
            ..Default::default()
        };
        let got = c.arm("rr", &ar).unwrap();
        let want = natmo::service::arm::arm(&e, &ar, None, &Limits::default()).unwrap();
        assert!(close(&got.tau, &want.tau, 1e-12) && close(&got.grad, &want.grad, 1e-12));
        // an arm whose task is a served world's navigation function: the end effector at
        // (-0.82, 1.36) is in me570's free space
        let aw = ArmRequest {
            q: vec![2.0, 0.3],
            world: Some("me570".into()),
            ..Default::default()
        };
        let got = c.arm("rr", &aw).unwrap();
        let task = match cat.world("me570").unwrap().as_ref() {
            natmo::service::nav::AnyService::D2(s) => {
                natmo::nav::kinematic::Task::World2(s.tuned.nav.clone())
            }
            _ => unreachable!(),
        };
        let want = natmo::service::arm::arm(&e, &aw, Some(task), &Limits::default()).unwrap();
        assert!(close(&got.tau, &want.tau, 1e-12), "{got:?} vs {want:?}");
        assert!(got.phi > 0.0 && got.phi < 1.0);
        // its end effector inside east_rock is a bad request naming the world
        let inside = ArmRequest {
            q: vec![0.3, 0.4],
            world: Some("me570".into()),
            ..Default::default()
        };
        assert_eq!(
            kind(c.request("natmo/arm/rr", &serde_json::to_vec(&inside).unwrap())),
            ErrorKind::BadRequest
        );
        // satellite and attitude
        let s = c.satellite("mst2011").unwrap();
        assert_eq!(s.potential[2][2], 3.0);
        let att = AttitudeRequest {
            quat: Some([0.5, 0.5, 0.5, 0.5]),
            omega: [0.1, -0.2, 0.05],
            t: Some(1.5),
            reference: Some(json!({"kind": "spin", "omega": [0.3, -0.2, 0.5]})),
            ..Default::default()
        };
        let got = c.attitude("mst2011", &att).unwrap();
        let want = natmo::service::attitude::attitude(
            &cat.satellite("mst2011").unwrap(),
            &serde_json::to_value(&att).unwrap(),
        )
        .unwrap();
        assert!(
            close(&got.torque, &want.torque, 1e-12),
            "{got:?} vs {want:?}"
        );
        assert!((got.phi - want.phi).abs() < 1e-12);
        // the instance that answered rides along
        let (_, from) = c.request_from("natmo/info", b"{}").unwrap();
        assert_eq!(from.as_deref(), info.instance.as_deref());
        // plan: a request without its start names the field
        assert_eq!(
            kind(c.request("natmo/plan/rrt_connect/me570", b"{}")),
            ErrorKind::BadRequest
        );
    })
    .await;
    // liveliness
    let c = client(&endpoint).await;
    let id = server.instance().to_string();
    let alive = blocking(30, move || c.alive().unwrap()).await;
    assert!(alive.contains(&id), "{alive:?} lacks {id}");
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_payloads_get_the_right_kind_and_the_service_keeps_serving() {
    let (server, endpoint) = serve(bundled_catalog(false)).await;
    let c = client(&endpoint).await;
    blocking(120, move || {
        let good = |c: &Client| {
            let r = c
                .nav(
                    "me570",
                    &NavRequest {
                        q: vec![-7.0, 1.0],
                        ..Default::default()
                    },
                )
                .unwrap();
            assert!(r.phi > 0.0 && r.phi < 1.0);
        };
        let big_q: Vec<f64> = vec![0.5; 100_000];
        let big_batch = json!({"batch": vec![json!({"q": [-7.0, 1.0]}); 10_001]});
        let cases: Vec<(&str, Vec<u8>, ErrorKind, &str)> = vec![
            (
                "natmo/nav/me570",
                vec![0xff, 0x00, 0x13],
                ErrorKind::BadRequest,
                "not JSON",
            ),
            (
                "natmo/nav/me570",
                b"[1, 2]".to_vec(),
                ErrorKind::BadRequest,
                "nav request",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": "x"}"#.to_vec(),
                ErrorKind::BadRequest,
                "q",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [NaN, 1]}"#.to_vec(),
                ErrorKind::BadRequest,
                "not JSON",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [1e999, 1]}"#.to_vec(),
                ErrorKind::BadRequest,
                "JSON",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [1, 2, 3]}"#.to_vec(),
                ErrorKind::BadRequest,
                "expected 2",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [3.75, 0.0]}"#.to_vec(),
                ErrorKind::BadRequest,
                "east_rock",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [-7, 1], "kp": -1}"#.to_vec(),
                ErrorKind::BadRequest,
                "kp",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [-7, 1], "bogus": 1}"#.to_vec(),
                ErrorKind::BadRequest,
                "bogus",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [-7, 1], "law": "speed"}"#.to_vec(),
                ErrorKind::BadRequest,
                "a law applies under limits",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [-7, 1], "a_max": 1, "law": "apriori"}"#.to_vec(),
                ErrorKind::BadRequest,
                "apriori",
            ),
            (
                "natmo/nav/me570",
                br#"{"q": [-7, 1], "a_max": 1, "law": "bang"}"#.to_vec(),
                ErrorKind::BadRequest,
                "unknown law",
            ),
            (
                "natmo/nav/me570",
                serde_json::to_vec(&json!({"q": big_q})).unwrap(),
                ErrorKind::BadRequest,
                "limit",
            ),
            (
                "natmo/nav/me570",
                serde_json::to_vec(&big_batch).unwrap(),
                ErrorKind::BadRequest,
                "limit of 10000",
            ),
            // the exact star centre of a box (where its radial envelope is 0/0)
            (
                "natmo/nav/star_boxes",
                br#"{"q": [-4.5, 4.5]}"#.to_vec(),
                ErrorKind::BadRequest,
                "crate",
            ),
            (
                "natmo/nav/atlantis",
                br#"{"q": [0, 0]}"#.to_vec(),
                ErrorKind::NotFound,
                "atlantis",
            ),
            (
                "natmo/world/atlantis",
                b"{}".to_vec(),
                ErrorKind::NotFound,
                "atlantis",
            ),
            (
                "natmo/arm/r2d2",
                b"{}".to_vec(),
                ErrorKind::NotFound,
                "r2d2",
            ),
            (
                "natmo/arm/rr",
                br#"{"q": [0.1]}"#.to_vec(),
                ErrorKind::BadRequest,
                "q",
            ),
            (
                "natmo/arm/rr",
                br#"{"q": [0.1, 0.2]}"#.to_vec(),
                ErrorKind::BadRequest,
                "target",
            ),
            (
                "natmo/arm/rr",
                br#"{"q": [0.1, 0.2], "target": [1, 0, 0], "world": "atlantis"}"#.to_vec(),
                ErrorKind::NotFound,
                "atlantis",
            ),
            (
                "natmo/robot/rr",
                br#"{"q": [0.1, 0.2, 0.3]}"#.to_vec(),
                ErrorKind::BadRequest,
                "expected 2",
            ),
            (
                "natmo/attitude/mst2011",
                br#"{"R": [[1, 0, 0], [0, 1, 0], [0, 0, 2]], "omega": [0, 0, 0]}"#.to_vec(),
                ErrorKind::BadRequest,
                "not a rotation",
            ),
            (
                "natmo/attitude/mst2011",
                br#"{"omega": [0, 0, 0]}"#.to_vec(),
                ErrorKind::BadRequest,
                "R",
            ),
            (
                "natmo/attitude/mst2011",
                br#"{"quat": [1, 0, 0, 0], "omega": [0, 0, 0], "bogus": 1}"#.to_vec(),
                ErrorKind::BadRequest,
                "bogus",
            ),
            (
                "natmo/attitude/hubble",
                br#"{"omega": [0, 0, 0]}"#.to_vec(),
                ErrorKind::NotFound,
                "hubble",
            ),
            (
                "natmo/satellite/hubble",
                b"{}".to_vec(),
                ErrorKind::NotFound,
                "hubble",
            ),
            (
                "natmo/load/world/x",
                b"dim = 2".to_vec(),
                ErrorKind::BadRequest,
                "--allow-load",
            ),
        ];
        for (key, payload, want, needle) in cases {
            match c.request(key, &payload) {
                Err(ClientError::Service(e)) => {
                    assert_eq!(
                        e.kind,
                        want,
                        "{key} {:?}: {e:?}",
                        String::from_utf8_lossy(&payload[..payload.len().min(60)])
                    );
                    assert!(
                        e.error.contains(needle),
                        "{key}: {:?} lacks {needle}",
                        e.error
                    );
                    assert!(!e.error.contains('\n'));
                }
                other => panic!("{key}: expected an error, got {other:?}"),
            }
            good(&c);
        }
    })
    .await;
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batches_answer_in_order_and_one_bad_item_fails_only_itself() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    blocking(120, move || {
        let reqs: Vec<NavRequest> = (0..200)
            .map(|i| NavRequest {
                q: if i == 7 {
                    vec![3.75, 0.0]
                } else {
                    vec![-7.0 + 0.01 * i as f64, 1.0]
                },
                ..Default::default()
            })
            .collect();
        let out = c.nav_batch("me570", &reqs).unwrap();
        assert_eq!(out.len(), 200);
        for (i, (r, q)) in out.iter().zip(&reqs).enumerate() {
            if i == 7 {
                let e = r.as_ref().unwrap_err();
                assert_eq!(e.kind, ErrorKind::BadRequest);
                assert!(e.error.starts_with("batch[7]: "), "{e:?}");
            } else {
                let want = nav_local(&catalog, "me570", q);
                assert_eq!(r.as_ref().unwrap(), &want, "item {i}");
            }
        }
        // arm and attitude batches
        let arms: Vec<ArmRequest> = (0..10)
            .map(|i| ArmRequest {
                q: vec![0.1 * i as f64, 0.5],
                target: Some([0.9, 0.7, 0.0]),
                ..Default::default()
            })
            .collect();
        let out: Vec<Result<natmo::service::arm::ArmReply, _>> =
            c.batch("natmo/arm/rr", &arms).unwrap();
        assert!(out.iter().all(|r| r.is_ok()));
        let att: Vec<Value> = vec![
            json!({"quat": [1, 0, 0, 0], "omega": [0.1, 0, 0]}),
            json!({"omega": [0, 0, 0]}),
        ];
        let out: Vec<Result<natmo::service::attitude::AttitudeReply, _>> =
            c.batch("natmo/attitude/lee2010", &att).unwrap();
        assert!(out[0].is_ok() && out[1].is_err());
    })
    .await;
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sixteen_clients_a_thousand_queries_each_none_lost_none_mismatched() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let mut handles = Vec::new();
    for k in 0..16u64 {
        let c = client(&endpoint).await;
        let cat = catalog.clone();
        handles.push(tokio::task::spawn_blocking(move || {
            let mut checked = 0;
            for i in 0..1000u64 {
                let x = -7.0 + ((k * 1000 + i) % 997) as f64 * 1e-3;
                match i % 4 {
                    0 | 1 => {
                        let w = if i % 4 == 0 { "me570" } else { "star_boxes" };
                        let q = if w == "me570" {
                            vec![x, 1.0]
                        } else {
                            vec![1.0, x]
                        };
                        let r = NavRequest {
                            q,
                            dq: Some(vec![0.01 * k as f64, 0.0]),
                            ..Default::default()
                        };
                        let got = c.nav(w, &r).unwrap();
                        assert_eq!(got, nav_local(&cat, w, &r), "client {k} query {i}");
                    }
                    2 => {
                        let r = ArmRequest {
                            q: vec![x, 0.5],
                            target: Some([0.9, 0.7, 0.0]),
                            ..Default::default()
                        };
                        let got = c.arm("rr", &r).unwrap();
                        let e = cat.arm("rr").unwrap();
                        let want =
                            natmo::service::arm::arm(&e, &r, None, &Limits::default()).unwrap();
                        assert_eq!(got, want, "client {k} query {i}");
                    }
                    _ => {
                        let r = AttitudeRequest {
                            quat: Some([1.0, 0.0, 0.0, 0.0]),
                            omega: [x * 0.01, 0.0, 0.0],
                            ..Default::default()
                        };
                        let got = c.attitude("lee2010", &r).unwrap();
                        let want = natmo::service::attitude::attitude(
                            &cat.satellite("lee2010").unwrap(),
                            &serde_json::to_value(&r).unwrap(),
                        )
                        .unwrap();
                        assert_eq!(got, want, "client {k} query {i}");
                    }
                }
                checked += 1;
            }
            checked
        }));
    }
    let mut total = 0;
    for h in handles {
        total += within(300, h).await.unwrap();
    }
    assert_eq!(total, 16_000);
    let stats = server.stats();
    assert!(stats.served >= 16_000, "{stats:?}");
    assert_eq!(stats.failed, 0);
    within(30, server.close()).await.unwrap();
}

const ONE_ROCK: &str = r#"
dim = 2
destination = [7.25, 0.0]
[workspace]
shape = "ball"
center = [0.0, 0.0]
radius = 10.0
[[obstacles]]
name = "rock"
shape = "ellipse"
center = [2.0, 1.0]
semi_axes = [2.0, 1.0]
angle = 0.4
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn loads_serve_only_certified_worlds_and_read_no_files() {
    let (server, endpoint) = serve(bundled_catalog(true)).await;
    // Loads certify, and the other tests share the cores: the README's load timeout.
    let c = client(&endpoint).await.with_timeout(LOAD_TIMEOUT);
    blocking(240, move || {
        // A new world: validated, certified, then served under the key's name.
        let r: Value = serde_json::from_slice(
            &c.request("natmo/load/world/one_rock", ONE_ROCK.as_bytes()).unwrap(),
        )
        .unwrap();
        assert_eq!(r["name"], "one_rock");
        assert_eq!(r["certified"], true);
        let n = c
            .nav("one_rock", &NavRequest {
                q: vec![-8.0, 0.5],
                ..Default::default()
            })
            .unwrap();
        assert!(n.u[0] > 0.0);
        assert!(c.info().unwrap().worlds.contains(&"one_rock".to_string()));
        // An uncertifiable one (k = 1 leaves a spurious minimum) is refused and changes
        // nothing: me570 keeps its certified function.
        let before = c.world("me570").unwrap();
        let bad = std::fs::read_to_string(crate::common::root().join("worlds/me570.toml")).unwrap()
            + "\n[tuning]\nk = 1\n";
        match c.request("natmo/load/world/me570", bad.as_bytes()) {
            Err(ClientError::Service(e)) => {
                assert_eq!(e.kind, ErrorKind::Infeasible, "{e:?}");
                assert!(e.error.contains("nothing changed"));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(c.world("me570").unwrap(), before);
        // Bad text, a mesh (a file), a bad name.
        for (key, body, want) in [
            ("natmo/load/world/x", "dim = 7", "dim"),
            (
                "natmo/load/world/m",
                "dim = 3\ndestination = [0,0,0]\n[workspace]\nshape = \"ball\"\ncenter = [0,0,0]\nradius = 5\n[[obstacles]]\nshape = \"mesh\"\nfile = \"/etc/passwd\"\n",
                "no file is read",
            ),
            ("natmo/load/world/a.b.c%", ONE_ROCK, "name"),
        ] {
            match c.request(key, body.as_bytes()) {
                Err(ClientError::Service(e)) => {
                    assert_eq!(e.kind, ErrorKind::BadRequest, "{key}: {e:?}");
                    assert!(e.error.contains(want), "{key}: {e:?}");
                }
                other => panic!("{key}: {other:?}"),
            }
        }
        // A robot from URDF text, primitives only.
        let urdf = std::fs::read_to_string(crate::common::root().join("robots/rr.urdf")).unwrap();
        let body = json!({"urdf": urdf, "arm": "ee = \"gripper\"\nkp = 20.0\nkd = 6.0\n"});
        // Under thirteen names, each asked at once: a loaded name answers as soon as its
        // load has (the reply waits for its keys).
        let again = (0..12).map(|k| format!("rr_again_{k}"));
        let names = std::iter::once("rr2".to_string()).chain(again);
        for name in names {
            let r: Value = serde_json::from_slice(
                &c.request(
                    &format!("natmo/load/robot/{name}"),
                    &serde_json::to_vec(&body).unwrap(),
                )
                .unwrap(),
            )
            .unwrap();
            assert_eq!(r["ee"], "gripper", "{name}");
            let a = c
                .arm(&name, &ArmRequest {
                    q: vec![0.3, 0.5],
                    target: Some([0.9, 0.7, 0.0]),
                    ..Default::default()
                })
                .unwrap_or_else(|e| panic!("{name}, right after its load: {e}"));
            assert_eq!(a.tau.len(), 2);
        }
        let mesh = r#"<robot name="m"><link name="a"><collision><geometry><mesh filename="/etc/passwd"/></geometry></collision></link><link name="b"/><joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
        match c.request(
            "natmo/load/robot/m",
            &serde_json::to_vec(&json!({"urdf": mesh})).unwrap(),
        ) {
            Err(ClientError::Service(e)) => {
                assert_eq!(e.kind, ErrorKind::BadRequest);
                assert!(e.error.contains("no file is read"), "{e:?}");
            }
            other => panic!("{other:?}"),
        }
    })
    .await;
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_goal_override_is_tuned_once_and_cached() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let mut handles = Vec::new();
    // Eight clients ask for the same new goal at once (and -0.0 is 0.0).
    for k in 0..8 {
        let c = client(&endpoint).await.with_timeout(LOAD_TIMEOUT);
        handles.push(tokio::task::spawn_blocking(move || {
            let g = if k % 2 == 0 { 0.0 } else { -0.0 };
            let t0 = std::time::Instant::now();
            let r = c
                .nav(
                    "me570",
                    &NavRequest {
                        q: vec![-7.0, 1.0],
                        goal: Some(vec![-7.5, g]),
                        ..Default::default()
                    },
                )
                .unwrap();
            (r, t0.elapsed())
        }));
    }
    let mut replies = Vec::new();
    for h in handles {
        replies.push(within(120, h).await.unwrap());
    }
    for (r, _) in &replies {
        assert_eq!(r, &replies[0].0);
    }
    let tunings = match catalog.world("me570").unwrap().as_ref() {
        natmo::service::nav::AnyService::D2(s) => s.goal_tunings(),
        _ => unreachable!(),
    };
    assert_eq!(tunings, 1, "eight requests for one goal tune it once");
    // The world's own function is unchanged and still served for other requests.
    let c = client(&endpoint).await;
    let cat = catalog.clone();
    blocking(60, move || {
        let r = NavRequest {
            q: vec![-7.0, 1.0],
            ..Default::default()
        };
        assert_eq!(c.nav("me570", &r).unwrap(), nav_local(&cat, "me570", &r));
        // A goal inside an obstacle is a bad request, not a tuning.
        match c.nav(
            "me570",
            &NavRequest {
                q: vec![-7.0, 1.0],
                goal: Some(vec![3.75, 0.0]),
                ..Default::default()
            },
        ) {
            Err(ClientError::Service(e)) => assert_eq!(e.kind, ErrorKind::BadRequest),
            other => panic!("{other:?}"),
        }
    })
    .await;
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_answer_like_the_planners_in_process() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    let cat = catalog.clone();
    blocking(120, move || {
        let info = c.info().unwrap();
        assert_eq!(info.planners, natmo::planner::all_names());
        let req = natmo::service::plan::PlanRequest {
            start: vec![-7.5, 1.5],
            seed: Some(3),
            // Compared with the in-process plan: neither may stop on the clock.
            time_limit_s: Some(60.0),
            ..Default::default()
        };
        let body = serde_json::to_vec(&req).unwrap();
        for p in natmo::planner::all_names() {
            let p = p.as_str();
            let got: natmo::service::plan::PlanReply = serde_json::from_slice(
                &c.request(&format!("natmo/plan/{p}/me570"), &body).unwrap(),
            )
            .unwrap();
            let want = cat
                .world("me570")
                .unwrap()
                .plan(p, &req, &Limits::default())
                .unwrap();
            assert_eq!(got.status, want.status, "{p}");
            assert_eq!(got.path, want.path, "{p}: the same seed, the same path");
            assert_eq!(got.path.first(), Some(&req.start), "{p}");
            if p != "apf" {
                assert_eq!(got.status, natmo::planner::Status::Exact, "{p}");
                assert_eq!(got.path.last(), Some(&vec![7.25, 0.0]), "{p}");
            }
        }
        // Statuses and errors: a start inside a rock, an unknown planner, a bad time limit,
        // a 3-D start in a planar world; then the service still plans.
        let inside = br#"{"start": [3.75, 0.0]}"#;
        let r: Value =
            serde_json::from_slice(&c.request("natmo/plan/rrt_connect/me570", inside).unwrap())
                .unwrap();
        assert_eq!(r["status"], "invalid_start");
        assert_eq!(
            kind(c.request("natmo/plan/prm9/me570", &body)),
            ErrorKind::NotFound
        );
        assert_eq!(
            kind(c.request(
                "natmo/plan/rrt_connect/me570",
                br#"{"start": [-7.5, 1.5], "time_limit_s": -1}"#
            )),
            ErrorKind::BadRequest
        );
        assert_eq!(
            kind(c.request("natmo/plan/astar/me570", br#"{"start": [1, 2, 3]}"#)),
            ErrorKind::BadRequest
        );
        assert_eq!(
            kind(c.request("natmo/plan/astar/nowhere", &body)),
            ErrorKind::NotFound
        );
        let r: Value =
            serde_json::from_slice(&c.request("natmo/plan/astar/me570", &body).unwrap()).unwrap();
        assert_eq!(r["status"], "exact");
        assert!(r["length"].as_f64().unwrap() > 14.75);
    })
    .await;
    within(10, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nav_under_limits_answers_within_them_with_each_law() {
    let catalog = bundled_catalog(false);
    let (server, endpoint) = serve(catalog.clone()).await;
    let c = client(&endpoint).await;
    let cat = catalog.clone();
    blocking(120, move || {
        for (w, q, dq) in [
            ("me570", vec![-7.0, 1.0], vec![0.3, -0.2]),
            ("star_boxes", vec![1.0, -8.0], vec![0.0, 0.3]),
            ("ompl_circles", vec![57.0, 33.0], vec![0.5, 0.0]),
        ] {
            let free = nav_local(
                &cat,
                w,
                &NavRequest {
                    q: q.clone(),
                    dq: Some(dq.clone()),
                    ..Default::default()
                },
            );
            for law in [None, Some("speed"), Some("energy"), Some("natural")] {
                let req = NavRequest {
                    q: q.clone(),
                    dq: Some(dq.clone()),
                    a_max: Some(0.7),
                    v_max: Some(0.6),
                    law: law.map(str::to_string),
                    ..Default::default()
                };
                let r = c.nav(w, &req).unwrap();
                // The same answer as in process, within the limits; φ and ∇φ unchanged.
                assert_eq!(r, nav_local(&cat, w, &req), "{w} {law:?}");
                let n = r.u.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!(n <= 0.7 * (1.0 + 1e-12), "{w} {law:?}: |u| = {n}");
                assert!(n > 0.0, "{w} {law:?}");
                assert_eq!((r.phi, &r.grad), (free.phi, &free.grad));
            }
        }
    })
    .await;
    within(10, server.close()).await.unwrap();
}

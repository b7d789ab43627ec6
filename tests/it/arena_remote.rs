//! `natmo/arena` and `natmo arena --remote`: a comparison asked of a running service, and an
//! arena spread over two `natmo serve` instances behind a router on loopback, whose
//! `results.csv` must equal the local run's (every column but the wall-clock ones), also
//! when one instance is SIGKILLed in the middle.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::common::cluster::{Scratch, Serve, bounded, tcp};
use crate::common::{Run, free_port, natmo, root, wait_until};
use natmo::bus::{Client, ClientError};
use natmo::service::arena::ArenaReply;

/// The columns that are wall-clock times: they differ from run to run.
const CLOCKS: [&str; 2] = ["time_s", "first_command_s"];

/// A scratch folder with `tests/data/worlds/gap.toml` and `worlds/ompl_circles.toml`.
fn worlds() -> Scratch {
    let s = Scratch::new("arena-worlds");
    for f in ["tests/data/worlds/gap.toml", "worlds/ompl_circles.toml"] {
        let from = root().join(f);
        let name = from.file_name().unwrap().to_owned();
        std::fs::copy(&from, s.path().join(name)).expect("copy a world");
    }
    s
}

/// `natmo arena ARGS` in the repository, bounded.
fn arena(args: &[String], limit: Duration) -> Run {
    natmo(["arena"]).args(args).cached().limit(limit).run()
}

/// `results.csv` without its wall-clock columns: one vector of cells per row.
fn rows_without_clocks(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).expect("results.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !CLOCKS.contains(&header[i]))
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

fn assert_same(local: &Path, remote: &Path) {
    let (a, b) = (rows_without_clocks(local), rows_without_clocks(remote));
    assert!(!a.is_empty(), "the local arena wrote no rows");
    assert_eq!(a.len(), b.len(), "row counts differ");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y, "a remote row differs from the local one");
    }
}

fn args(
    world: &str,
    planners: &str,
    trials: usize,
    out: &Path,
    remote: Option<u16>,
) -> Vec<String> {
    let mut v: Vec<String> = [
        "--worlds",
        world,
        "--planners",
        planners,
        "--trials",
        &trials.to_string(),
        "--seed",
        "11",
        // Rows are compared between runs: no trial may stop on a loaded machine's clock.
        "--time-limit",
        "60",
        "--out",
        &out.display().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some(p) = remote {
        v.push("--remote".into());
        v.push(tcp(p));
    }
    v
}

/// A router and two peers serving `w`, the peers logging each arena trial they answer.
fn cluster(w: &Scratch, empty: &Scratch) -> (u16, Serve, Serve, Serve) {
    let port = free_port();
    let router = Serve::router(port, empty);
    let log = [("NATMO_LOG", "warn,natmo=info,zenoh=off")];
    let peer = |name: &'static str| {
        Serve::start_env(
            name,
            root(),
            &[
                "--mode".into(),
                "peer".into(),
                "--connect".into(),
                tcp(port),
                "--listen".into(),
                tcp(free_port()),
                "--worlds".into(),
                w.arg(),
                "--robots".into(),
                empty.arg(),
            ],
            &log,
        )
    };
    let a = peer("peer-a");
    let b = peer("peer-b");
    (port, router, a, b)
}

/// Wait until both peers' liveliness tokens are seen through the router.
fn wait_alive(port: u16, n: usize) {
    let c = Client::connect(&tcp(port)).expect("connect");
    wait_until(&format!("{n} alive"), Duration::from_secs(20), || {
        let alive = c.alive().unwrap_or_default();
        (alive.len() >= n, alive)
    });
}

#[test]
fn remote_arena_equals_the_local_one_and_survives_a_killed_replica() {
    let w = worlds();
    let empty = Scratch::new("arena-empty");
    let out = Scratch::new("arena-out");
    let (port, _router, a, mut b) = cluster(&w, &empty);
    wait_alive(port, 2);

    // 1. The same arena here and over the two instances.
    let gap = root()
        .join("tests/data/worlds/gap.toml")
        .display()
        .to_string();
    let planners = "navfn,apf,rrt_connect,astar,prm";
    let (l, r) = (out.path().join("local"), out.path().join("remote"));
    arena(&args(&gap, planners, 8, &l, None), Duration::from_secs(300)).expect(0);
    let err = arena(
        &args(&gap, planners, 8, &r, Some(port)),
        Duration::from_secs(300),
    )
    .expect(0)
    .stderr;
    assert_same(&l, &r);
    // Both instances took trials.
    let per = err
        .lines()
        .find(|l| l.contains("trials per instance"))
        .unwrap_or_else(|| panic!("no per-instance line in: {err}"));
    for s in [&a, &b] {
        assert!(
            per.contains(&format!("{}: ", s.instance))
                && !per.contains(&format!("{}: 0", s.instance)),
            "{} answered no trial: {per}",
            s.name
        );
    }

    // 2. The same on the 70-circle world, with peer-b SIGKILLed as soon as it has answered
    // its first trial: its trials in flight go to peer-a, and the rows are still the local
    // ones.
    let circles = root()
        .join("worlds/ompl_circles.toml")
        .display()
        .to_string();
    let (l, r) = (out.path().join("local2"), out.path().join("remote2"));
    arena(
        &args(&circles, "navfn,rrt_connect", 16, &l, None),
        Duration::from_secs(600),
    )
    .expect(0);
    let remote_args = args(&circles, "navfn,rrt_connect", 16, &r, Some(port));
    let answered = |s: &Serve| s.log().matches("natmo/arena/").count();
    let before = answered(&b);
    let running = std::thread::spawn(move || arena(&remote_args, Duration::from_secs(600)));
    let t0 = Instant::now();
    while answered(&b) == before {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "peer-b answered no arena trial:\n{}",
            b.log()
        );
        assert!(
            !running.is_finished(),
            "the arena ended before peer-b answered"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    b.kill();
    let err = running.join().expect("the arena thread").expect(0).stderr;
    assert!(
        err.contains(&format!("instance {} lost", b.instance)),
        "no trial of peer-b was re-sent (did the arena finish before the kill?): {err}"
    );
    assert_same(&l, &r);
    drop(a);
}

#[test]
fn natmo_arena_key_replies_with_its_table_and_names_bad_fields() {
    let w = worlds();
    let empty = Scratch::new("arena-empty");
    let port = free_port();
    let serve = Serve::start(
        "serve",
        root(),
        &[
            "--listen".into(),
            tcp(port),
            "--worlds".into(),
            w.arg(),
            "--robots".into(),
            empty.arg(),
        ],
    );
    let c = Arc::new(
        Client::connect(&tcp(port))
            .expect("connect")
            .with_timeout(Duration::from_secs(120)),
    );
    let ask = |body: serde_json::Value| {
        let c = c.clone();
        bounded("natmo/arena", Duration::from_secs(150), move || {
            c.request("natmo/arena", body.to_string().as_bytes())
        })
    };
    let bytes = ask(serde_json::json!({"world": "gap", "trials": 4, "seed": 2}))
        .unwrap_or_else(|e| panic!("natmo/arena: {e}\n{}", serve.log()));
    let r: ArenaReply = serde_json::from_slice(&bytes).expect("an arena reply");
    assert_eq!(r.planners, ["navfn", "apf", "rrt_connect"]);
    assert_eq!(r.rows.len(), 12);
    assert_eq!(r.starts.len(), 4);
    assert_eq!(r.summary.len(), 3);
    let navfn = &r.summary[0];
    assert_eq!((navfn.planner.as_str(), navfn.trials), ("navfn", 4));
    assert_eq!(navfn.solved, 4, "navfn on gap: {navfn:?}");
    // The summary is the rows' own.
    for s in &r.summary {
        let solved = r
            .rows
            .iter()
            .filter(|t| t.planner == s.planner && t.solved)
            .count();
        assert_eq!(solved, s.solved, "{}", s.planner);
    }
    // One trial of the same arena is that arena's row, on the instance's own key.
    let one = ask(
        serde_json::json!({"world": "gap", "trials": 4, "seed": 2, "trial": 2,
                                     "planners": ["rrt_connect"]}),
    )
    .expect("one trial");
    let one: ArenaReply = serde_json::from_slice(&one).expect("an arena reply");
    assert_eq!(one.starts, vec![r.starts[2].clone()]);
    let from_all = r
        .rows
        .iter()
        .find(|t| t.trial == 2 && t.planner == "rrt_connect")
        .expect("trial 2");
    let mut mine = one.rows[0].clone();
    mine.time_s = from_all.time_s;
    mine.first_command_s = from_all.first_command_s;
    assert_eq!(&mine, from_all);
    let direct = {
        let c = c.clone();
        let key = format!("natmo/arena/{}", serve.instance);
        bounded(
            "natmo/arena/{instance}",
            Duration::from_secs(60),
            move || {
                c.request(
                    &key,
                    br#"{"world": "gap", "trials": 1, "planners": ["apf"]}"#,
                )
            },
        )
    };
    assert!(direct.is_ok(), "{direct:?}");

    // Bad requests: one line naming the field; the service keeps serving.
    for (body, field) in [
        (serde_json::json!({"world": "nowhere"}), "world"),
        (
            serde_json::json!({"world": "gap", "planners": ["dijkstra"]}),
            "planners",
        ),
        (
            serde_json::json!({"world": "gap", "planners": []}),
            "planners",
        ),
        (
            serde_json::json!({"world": "gap", "planners": ["navfn:warp"]}),
            "planners",
        ),
        (serde_json::json!({"world": "gap", "trials": 0}), "trials"),
        (
            serde_json::json!({"world": "gap", "trials": 1000}),
            "trials",
        ),
        (
            serde_json::json!({"world": "gap", "trials": 3, "trial": 3}),
            "trial",
        ),
        (
            serde_json::json!({"world": "gap", "time_limit_s": -1.0}),
            "time_limit_s",
        ),
        (serde_json::json!({"world": "gap", "a_max": 0.0}), "a_max"),
        (
            serde_json::json!({"world": "gap", "v_max": "fast"}),
            "v_max",
        ),
        (serde_json::json!({"world": "gap", "speed": 1.0}), "speed"),
    ] {
        match ask(body.clone()) {
            Err(ClientError::Service(e)) => {
                assert!(
                    e.error.contains(field) && !e.error.contains('\n'),
                    "{body}: {e:?}"
                );
            }
            other => panic!("{body}: expected a service error naming {field}, got {other:?}"),
        }
    }
    let again = ask(serde_json::json!({"world": "gap", "trials": 1, "planners": ["astar"]}));
    assert!(again.is_ok(), "the service stopped serving: {again:?}");
}

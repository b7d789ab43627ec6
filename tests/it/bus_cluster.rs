//! Several `natmo serve` processes on loopback, behind a Zenoh router: instances that own
//! different worlds, replicas of one world that fail over when one is SIGKILLed, and
//! user/password authentication (a config of the test's own, and the ones of
//! `examples/zenoh/`).
//!
//! Every child runs under a guard that kills it when dropped (also when a test panics), and
//! every wait is bounded.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use crate::common::cluster::{Scratch, Serve, bounded, query, tcp};
use crate::common::{free_port, root, wait_until};
use natmo::bus::{Client, ClientError};

/// The per-query timeout of the clients of these tests.
const CALL_TIMEOUT: Duration = Duration::from_secs(2);
/// A nav request valid in me570 and in star_boxes.
const NAV: &[u8] = br#"{"q":[-7.0,1.0]}"#;

/// A client of the router on `port`, with [`CALL_TIMEOUT`] per call.
fn client(port: u16) -> Client {
    let e = tcp(port);
    bounded("open a client", Duration::from_secs(15), move || {
        Client::connect(&e)
            .unwrap_or_else(|err| panic!("connect to {e}: {err}"))
            .with_timeout(CALL_TIMEOUT)
    })
}

/// One call, bounded: `Ok(instance)` or the error's text.
fn call(c: &Client, key: &str, payload: &'static [u8]) -> Result<(Vec<u8>, String), ClientError> {
    let (c, k) = (c.clone(), key.to_string());
    bounded(key, CALL_TIMEOUT + Duration::from_secs(5), move || {
        c.request_from(&k, payload)
            .map(|(b, from)| (b, from.unwrap_or_default()))
    })
}

/// The instances alive, bounded.
fn alive(c: &Client) -> Vec<String> {
    let c = c.clone();
    bounded("liveliness", Duration::from_secs(10), move || {
        c.alive().unwrap_or_else(|e| panic!("liveliness: {e}"))
    })
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

/// Wait until `key` is answered successfully, and return the instance that answered.
fn answered_by(c: &Client, key: &str) -> String {
    wait_until(
        &format!("{key} answered"),
        Duration::from_secs(10),
        || match call(c, key, NAV) {
            Ok((_, from)) => (true, from),
            Err(e) => (false, e.to_string()),
        },
    )
}

#[test]
fn instances_with_different_worlds_behind_a_router() {
    let empty = Scratch::new("empty");
    let (wa, wb) = (
        Scratch::worlds(&["me570"]),
        Scratch::worlds(&["star_boxes"]),
    );
    let p0 = free_port();
    let router = Serve::router(p0, &empty);
    let a = Serve::peer("A", p0, &wa, &empty);
    let b = Serve::peer("B", p0, &wb, &empty);
    let c = client(p0);

    let want = sorted(vec![
        router.instance.clone(),
        a.instance.clone(),
        b.instance.clone(),
    ]);
    wait_until("all three instances alive", Duration::from_secs(10), || {
        let v = alive(&c);
        (v == want, v)
    });

    // Each world from the instance that owns it (the declarations may still be travelling).
    assert_eq!(
        answered_by(&c, "natmo/nav/me570"),
        a.instance,
        "me570 is A's"
    );
    assert_eq!(
        answered_by(&c, "natmo/nav/star_boxes"),
        b.instance,
        "star_boxes is B's"
    );
    for _ in 0..5 {
        let (body, from) = call(&c, "natmo/nav/me570", NAV).expect("nav me570");
        assert_eq!(from, a.instance);
        let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert!(
            v["phi"].as_f64().is_some_and(|p| (0.0..1.0).contains(&p)),
            "{v}"
        );
        let (_, from) = call(&c, "natmo/nav/star_boxes", NAV).expect("nav star_boxes");
        assert_eq!(from, b.instance);
    }
    let (_, from) = call(&c, "natmo/world/me570", b"{}").expect("world me570");
    assert_eq!(from, a.instance);
    let (_, from) = call(&c, "natmo/world/star_boxes", b"{}").expect("world star_boxes");
    assert_eq!(from, b.instance);

    // A name nobody serves: not_found, at once (every instance's fallback answers).
    let t0 = Instant::now();
    match call(&c, "natmo/nav/nowhere", NAV) {
        Err(ClientError::Service(e)) => assert_eq!(e.kind.name(), "not_found", "{e:?}"),
        other => panic!("natmo/nav/nowhere: {other:?}"),
    }
    assert!(
        t0.elapsed() < CALL_TIMEOUT,
        "not_found took {:?}",
        t0.elapsed()
    );
}

/// Every reply to one query sent with Zenoh's defaults (target `BestMatching`), consolidation
/// off, in arrival order: what a client that takes the first reply sees. `Ok(instance)` or
/// `Err(kind)` (the service's error kind, else Zenoh's text); bounded.
fn replies(c: &Client, key: &str, payload: &'static [u8]) -> Vec<Result<String, String>> {
    use zenoh::Wait;
    let (session, k) = (c.session().clone(), key.to_string());
    bounded(key, CALL_TIMEOUT + Duration::from_secs(5), move || {
        let rx = session
            .get(&k)
            .payload(payload.to_vec())
            .consolidation(zenoh::query::ConsolidationMode::None)
            .timeout(CALL_TIMEOUT)
            .wait()
            .unwrap_or_else(|e| panic!("get {k}: {e}"));
        let mut out = Vec::new();
        while let Ok(r) = rx.recv() {
            out.push(match r.result() {
                Ok(sample) => Ok(sample
                    .attachment()
                    .and_then(|a| a.try_to_string().ok().map(|s| s.into_owned()))
                    .unwrap_or_default()),
                Err(e) => {
                    let bytes = e.payload().to_bytes();
                    Err(serde_json::from_slice::<serde_json::Value>(&bytes)
                        .ok()
                        .and_then(|v| v["kind"].as_str().map(str::to_string))
                        .unwrap_or_else(|| String::from_utf8_lossy(&bytes).into_owned()))
                }
            });
        }
        out
    })
}

#[test]
fn a_serve_router_leaves_its_replicas_names_to_them() {
    // `natmo serve --mode router` with empty folders in front of two replicas: its own
    // wildcards get every query (Zenoh routes its session as a region of its own), and must
    // not answer not_found for a name the replicas serve.
    let empty = Scratch::new("empty");
    let worlds = Scratch::worlds(&["me570"]);
    let p0 = free_port();
    let router = Serve::router(p0, &empty);
    let mut servers = [
        Serve::peer("A", p0, &worlds, &empty),
        Serve::peer("B", p0, &worlds, &empty),
    ];
    let c = client(p0);
    let ids: Vec<String> = servers.iter().map(|s| s.instance.clone()).collect();
    let want = sorted(vec![
        router.instance.clone(),
        ids[0].clone(),
        ids[1].clone(),
    ]);
    wait_until("both replicas alive", Duration::from_secs(10), || {
        let v = alive(&c);
        (v == want, v)
    });
    // Until both replicas' tokens have reached the router its wildcard may still answer
    // beside them: wait for one clean reply, then every query must be clean.
    wait_until(
        "natmo/nav/me570 answered by a replica alone",
        Duration::from_secs(15),
        || {
            let r = replies(&c, "natmo/nav/me570", NAV);
            (
                r.len() == 1 && r[0].as_ref().is_ok_and(|i| ids.contains(i)),
                r,
            )
        },
    );
    let mut seen: Vec<Vec<Result<String, String>>> = Vec::new();
    for _ in 0..40 {
        let r = replies(&c, "natmo/nav/me570", NAV);
        assert!(
            !r.is_empty() && r.iter().all(|x| x.as_ref().is_ok_and(|i| ids.contains(i))),
            "through the router, before any kill: {r:?}"
        );
        seen.push(r);
    }
    for key in ["natmo/world/me570", "natmo/plan/astar/me570"] {
        let payload: &'static [u8] = if key.contains("plan") {
            br#"{"start":[-7.0,1.0]}"#
        } else {
            b"{}"
        };
        let r = replies(&c, key, payload);
        assert!(
            !r.is_empty() && r.iter().all(|x| x.is_ok()),
            "{key} through the router: {r:?}"
        );
    }
    let answering = seen.last().unwrap()[0].clone().unwrap();
    let k = ids.iter().position(|i| *i == answering).unwrap();
    let survivor = ids[1 - k].clone();
    let t_kill = Instant::now();
    servers[k].kill();

    // After the SIGKILL: a few queries may find no route while the router notices, but none
    // is answered not_found, and the survivor takes over.
    let mut after: Vec<Vec<Result<String, String>>> = Vec::new();
    let resumed = wait_until("the survivor answers", Duration::from_secs(10), || {
        let r = replies(&c, "natmo/nav/me570", NAV);
        after.push(r.clone());
        (r.iter().any(|x| x.as_deref() == Ok(survivor.as_str())), r)
    });
    let t_resumed = t_kill.elapsed();
    for _ in 0..40 {
        let r = replies(&c, "natmo/nav/me570", NAV);
        assert!(
            !r.is_empty() && r.iter().all(|x| x.as_deref() == Ok(survivor.as_str())),
            "once the survivor answers: {r:?}"
        );
        after.push(r);
    }
    let not_found = after
        .iter()
        .flatten()
        .filter(|x| x.as_ref().is_err_and(|k| k == "not_found"))
        .count();
    assert_eq!(not_found, 0, "not_found after the kill: {after:?}");
    let empty_replies = after.iter().filter(|r| r.is_empty()).count();
    assert!(
        empty_replies <= 5,
        "{empty_replies} queries got no reply after the kill: {after:?}"
    );

    // A name nobody serves: still not_found, first.
    let r = replies(&c, "natmo/nav/nowhere", NAV);
    assert!(
        r.first()
            .is_some_and(|x| x.as_ref().is_err_and(|k| k == "not_found")),
        "natmo/nav/nowhere: {r:?}"
    );
    assert!(r.iter().all(|x| x.is_err()), "natmo/nav/nowhere: {r:?}");
    eprintln!(
        "serve --mode router: {} queries before the kill, {} after ({} with no reply, 0 \
         not_found); the survivor answered {:.0} ms after the kill ({resumed:?}); an unserved \
         name got {} not_found replies",
        seen.len(),
        after.len(),
        empty_replies,
        t_resumed.as_secs_f64() * 1e3,
        r.len()
    );
}

/// `t - t0` in milliseconds, negative when `t` is earlier.
fn ms(t: Instant, t0: Instant) -> f64 {
    if t >= t0 {
        (t - t0).as_secs_f64() * 1e3
    } else {
        -(t0 - t).as_secs_f64() * 1e3
    }
}

/// One query of the load.
#[derive(Debug, Clone)]
struct Shot {
    start: Instant,
    end: Instant,
    result: Result<String, String>,
}

#[test]
fn replicas_fail_over_when_one_is_killed() {
    let empty = Scratch::new("empty");
    let worlds = Scratch::worlds(&["me570"]);
    let p0 = free_port();
    let router = Serve::router(p0, &empty);
    let mut servers = [
        Serve::peer("A", p0, &worlds, &empty),
        Serve::peer("B", p0, &worlds, &empty),
    ];
    let c = client(p0);
    let ids: Vec<String> = servers.iter().map(|s| s.instance.clone()).collect();
    let want = sorted(vec![
        router.instance.clone(),
        ids[0].clone(),
        ids[1].clone(),
    ]);
    wait_until("both replicas alive", Duration::from_secs(10), || {
        let v = alive(&c);
        (v == want, v)
    });
    let first = answered_by(&c, "natmo/nav/me570");
    assert!(ids.contains(&first), "answered by {first}, not a replica");

    // Load: nav queries back to back, each with CALL_TIMEOUT.
    let shots = Arc::new(Mutex::new(Vec::<Shot>::new()));
    let stop = Arc::new(AtomicBool::new(false));
    let load = {
        let (c, shots, stop) = (c.clone(), shots.clone(), stop.clone());
        thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                let start = Instant::now();
                let result = c
                    .request_from("natmo/nav/me570", NAV)
                    .map(|(_, from)| from.unwrap_or_default())
                    .map_err(|e| e.to_string());
                let end = Instant::now();
                shots.lock().unwrap().push(Shot { start, end, result });
            }
        })
    };
    let count_ok = |since: Instant, from: &str| {
        shots
            .lock()
            .unwrap()
            .iter()
            .filter(|s| s.start >= since && s.result.as_deref() == Ok(from))
            .count()
    };
    let t_load = Instant::now();
    wait_until("30 answers under load", Duration::from_secs(15), || {
        let n = shots
            .lock()
            .unwrap()
            .iter()
            .filter(|s| s.result.is_ok())
            .count();
        (n >= 30, n)
    });
    // Who answers now: the last success.
    let answering = shots
        .lock()
        .unwrap()
        .iter()
        .rev()
        .find_map(|s| s.result.clone().ok())
        .unwrap();
    let before: Vec<Shot> = shots.lock().unwrap().clone();
    let k = ids
        .iter()
        .position(|i| *i == answering)
        .expect("a replica answers");
    let survivor = ids[1 - k].clone();

    // t_kill: just before the SIGKILL; t_dead: once the process is reaped.
    let t_kill = Instant::now();
    servers[k].kill();
    let t_dead = Instant::now();

    // Answers from the survivor, within a few seconds.
    let resumed = wait_until("answers from the survivor", Duration::from_secs(10), || {
        let first = shots
            .lock()
            .unwrap()
            .iter()
            .find(|s| s.start >= t_kill && s.result.as_deref() == Ok(survivor.as_str()))
            .map(|s| s.end);
        (first.is_some(), first)
    })
    .unwrap();
    wait_until(
        "20 more answers from the survivor",
        Duration::from_secs(10),
        || {
            let n = count_ok(resumed, &survivor);
            (n >= 20, n)
        },
    );
    stop.store(true, Ordering::Relaxed);
    bounded(
        "the load thread",
        CALL_TIMEOUT + Duration::from_secs(5),
        move || load.join().unwrap(),
    );

    // Liveliness: the killed instance's token goes, the survivor's stays.
    let t_live = Instant::now();
    let want = sorted(vec![router.instance.clone(), survivor.clone()]);
    wait_until("only the survivor alive", Duration::from_secs(10), || {
        let v = alive(&c);
        (v == want, v)
    });
    let live_after = t_live.duration_since(t_kill) + t_live.elapsed();

    let shots = shots.lock().unwrap().clone();
    let after: Vec<&Shot> = shots.iter().filter(|s| s.end >= t_kill).collect();
    let failed: Vec<&Shot> = after
        .iter()
        .copied()
        .filter(|s| s.result.is_err())
        .collect();
    let worst = shots.iter().map(|s| s.end - s.start).max().unwrap();
    let by_first_instance = before
        .iter()
        .filter(|s| s.result.as_deref() == Ok(first.as_str()))
        .count();
    eprintln!(
        "failover: {} queries before the kill ({} answered by {}, the first answerer), the \
         killed one answered {}; after the kill {} queries, {} failed {:?}; first answer from \
         the survivor {:.0} ms after the kill; liveliness showed only the survivor by {:.0} ms; \
         slowest query {:.0} ms; load ran {:.1} s",
        before.len(),
        by_first_instance,
        &first[..8],
        &answering[..8],
        after.len(),
        failed.len(),
        failed
            .iter()
            .map(|s| format!(
                "{:+.0} ms..{:+.0} ms: {}",
                ms(s.start, t_kill),
                ms(s.end, t_kill),
                s.result.as_ref().unwrap_err()
            ))
            .collect::<Vec<_>>(),
        resumed.duration_since(t_kill).as_secs_f64() * 1e3,
        live_after.as_secs_f64() * 1e3,
        worst.as_secs_f64() * 1e3,
        t_load.elapsed().as_secs_f64(),
    );

    // Nothing hangs beyond the timeout.
    assert!(
        worst < CALL_TIMEOUT + Duration::from_millis(1500),
        "a query took {worst:?} (timeout {CALL_TIMEOUT:?})"
    );
    // Before the kill, everything answered.
    assert!(
        before.iter().all(|s| s.result.is_ok()),
        "failures before the kill: {before:?}"
    );
    // After it: at most a few failures (the queries in flight while the router notices).
    assert!(
        failed.len() <= 5,
        "{} queries failed after the kill: {failed:?}",
        failed.len()
    );
    // Successes come from the survivor only, once the killed instance is gone.
    for s in &after {
        if let Ok(from) = &s.result
            && s.start >= t_dead
        {
            assert_eq!(
                *from, survivor,
                "answered by the killed instance after the kill"
            );
        }
    }
    assert!(
        resumed.duration_since(t_kill) < Duration::from_secs(5),
        "answers resumed {:?} after the kill",
        resumed.duration_since(t_kill)
    );
    // Once resumed, no more failures.
    let late_failures = after
        .iter()
        .filter(|s| s.start >= resumed && s.result.is_err())
        .count();
    assert_eq!(late_failures, 0, "failures after the answers resumed");

    // The killed replica, restarted, rejoins: its token shows, and once the survivor is
    // killed too, it answers alone.
    let t_restart = Instant::now();
    servers[k] = Serve::peer(
        if k == 0 { "A again" } else { "B again" },
        p0,
        &worlds,
        &empty,
    );
    let ready = t_restart.elapsed();
    let rejoined = servers[k].instance.clone();
    let want = sorted(vec![
        router.instance.clone(),
        survivor.clone(),
        rejoined.clone(),
    ]);
    wait_until(
        "the restarted replica alive",
        Duration::from_secs(10),
        || {
            let v = alive(&c);
            (v == want, v)
        },
    );
    let seen = t_restart.elapsed();
    let t_second_kill = Instant::now();
    servers[1 - k].kill();
    wait_until(
        "answers from the restarted replica",
        Duration::from_secs(10),
        || match call(&c, "natmo/nav/me570", NAV) {
            Ok((_, from)) => (from == rejoined, from),
            Err(e) => (false, e.to_string()),
        },
    );
    eprintln!(
        "replica restart: serving {:.0} ms after its start, its token seen by the client at {:.0} ms; \
         answering alone {:.0} ms after the survivor was killed in turn",
        ready.as_secs_f64() * 1e3,
        seen.as_secs_f64() * 1e3,
        t_second_kill.elapsed().as_secs_f64() * 1e3
    );
}

#[test]
fn clients_and_services_reconnect_when_the_router_restarts() {
    let empty = Scratch::new("empty");
    let worlds = Scratch::worlds(&["me570"]);
    let p0 = free_port();
    let mut router = Serve::router(p0, &empty);
    let server = Serve::peer("S", p0, &worlds, &empty);
    let c = client(p0);
    assert_eq!(answered_by(&c, "natmo/nav/me570"), server.instance);
    router.kill();
    let down = call(&c, "natmo/nav/me570", NAV);
    assert!(down.is_err(), "answered with no router: {down:?}");
    let t_restart = Instant::now();
    let _router = Serve::router(p0, &empty);
    // Neither the client nor the service is touched: both reconnect on their own.
    let from = wait_until(
        "answers after the router restarted",
        Duration::from_secs(30),
        || match call(&c, "natmo/nav/me570", NAV) {
            Ok((_, from)) => (true, from),
            Err(e) => (false, e.to_string()),
        },
    );
    assert_eq!(from, server.instance);
    eprintln!(
        "router restart: answers again {:.0} ms after the new router started",
        t_restart.elapsed().as_secs_f64() * 1e3
    );
}

/// The checks of the authentication tests: the right credentials get natmo/info, none and a
/// wrong password get nothing.
fn check_auth(cwd: &Path, endpoint: &str, good: &str, wrong: &str, server: &Serve) {
    let ok = query(
        cwd,
        &[
            "natmo/info",
            "--connect",
            endpoint,
            "--config",
            good,
            "--timeout",
            "60",
        ],
    );
    assert_eq!(ok.code, Some(0), "with the credentials: {ok:?}");
    let info: serde_json::Value = serde_json::from_str(ok.stdout.trim())
        .unwrap_or_else(|e| panic!("natmo/info is not JSON ({e}): {ok:?}"));
    assert_eq!(info["instance"], server.instance.as_str(), "{info}");
    assert_eq!(info["worlds"], serde_json::json!(["me570"]), "{info}");

    for (what, args) in [
        (
            "without credentials",
            vec!["natmo/info", "--connect", endpoint, "--timeout", "3"],
        ),
        (
            "with a wrong password",
            vec![
                "natmo/info",
                "--connect",
                endpoint,
                "--config",
                wrong,
                "--timeout",
                "3",
            ],
        ),
    ] {
        let r = query(cwd, &args);
        assert!(r.code.is_some_and(|c| c != 0), "{what}: {r:?}");
        assert!(r.stdout.trim().is_empty(), "{what}: printed a reply: {r:?}");
        assert!(
            r.stderr.contains("error"),
            "{what}: no error on stderr: {r:?}"
        );
    }
}

#[test]
fn user_password_authentication() {
    let dir = Scratch::new("usrpwd");
    let worlds = Scratch::worlds(&["me570"]);
    let empty = Scratch::new("empty");
    let endpoint = tcp(free_port());
    let d = dir.path();
    // Relative paths in a Zenoh config are resolved against the process's working folder:
    // the service runs in `dir`, where the dictionary is.
    std::fs::write(d.join("dict.txt"), "client:secret\n").unwrap();
    std::fs::write(
        d.join("server.json5"),
        format!(
            r#"{{
  listen: {{ endpoints: ["{endpoint}"] }},
  transport: {{ auth: {{ usrpwd: {{
    user: "server", password: "server-secret", dictionary_file: "dict.txt",
  }} }} }},
}}"#
        ),
    )
    .unwrap();
    let client_config = |pw: &str| {
        format!(
            r#"{{ transport: {{ auth: {{ usrpwd: {{ user: "client", password: "{pw}" }} }} }} }}"#
        )
    };
    std::fs::write(d.join("client.json5"), client_config("secret")).unwrap();
    std::fs::write(d.join("wrong.json5"), client_config("not-the-secret")).unwrap();

    let server = Serve::start(
        "usrpwd",
        d,
        &[
            "--config".into(),
            "server.json5".into(),
            "--worlds".into(),
            worlds.arg(),
            "--robots".into(),
            empty.arg(),
        ],
    );
    check_auth(d, &endpoint, "client.json5", "wrong.json5", &server);
}

#[test]
fn user_password_example_configs() {
    // examples/zenoh/ as documented: run from the repository's root (the dictionary path is
    // relative), on a free port instead of 7447.
    let worlds = Scratch::worlds(&["me570"]);
    let empty = Scratch::new("empty");
    let wrong = Scratch::new("wrong");
    let example = root().join("examples/zenoh/client-usrpwd.json5");
    let text = std::fs::read_to_string(&example).unwrap();
    assert!(
        text.contains("change-me-client"),
        "the example password changed: update this test"
    );
    let w = wrong.path().join("client-wrong.json5");
    std::fs::write(&w, text.replace("change-me-client", "not-the-password")).unwrap();
    let endpoint = tcp(free_port());
    let server = Serve::start(
        "example",
        root(),
        &[
            "--config".into(),
            "examples/zenoh/server-usrpwd.json5".into(),
            "--listen".into(),
            endpoint.clone(),
            "--worlds".into(),
            worlds.arg(),
            "--robots".into(),
            empty.arg(),
        ],
    );
    check_auth(
        root(),
        &endpoint,
        "examples/zenoh/client-usrpwd.json5",
        &w.display().to_string(),
        &server,
    );
}

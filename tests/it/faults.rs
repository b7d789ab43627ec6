//! Faults a running service must survive, on a real Zenoh session on loopback: a client
//! that floods (the per-client rate limit answers it with `bad_request` while another
//! client keeps being served), and a client that goes away in the middle of a slow query.
//! The process-level faults (a replica SIGKILLed and restarted, the router restarted) are
//! in `bus_cluster.rs`; a world file replaced by garbage in `reload.rs`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use natmo::bus::{Client, ClientError};
use natmo::certify::cache::CertCache;
use natmo::service::{Catalog, CatalogOptions};

use crate::common::cluster::Scratch;
use crate::common::{blocking, cache_dir, serve, within};

/// A catalog serving me570 (from the test cache) with this rate limit.
fn me570(rate_limit: f64) -> Arc<Catalog> {
    let worlds = Scratch::worlds(&["me570"]);
    let empty = Scratch::new("empty");
    let c = Catalog::new(CatalogOptions {
        cache: CertCache::new(Some(cache_dir())),
        rate_limit,
        ..Default::default()
    });
    let r = c.load_folders(worlds.path(), empty.path(), &|_| {});
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    Arc::new(c)
}

const NAV: &[u8] = br#"{"q":[-7.5,1.5],"dq":[0.1,0.0]}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_flooding_client_is_refused_by_name_while_another_is_served() {
    const RATE: f64 = 200.0;
    let (server, endpoint) = serve(me570(RATE)).await;
    // The steady client's latency alone, for the record (no timing is asserted).
    let e0 = endpoint.clone();
    let mut alone = blocking(60, move || {
        let c = Client::connect(&e0).unwrap().with_name("alone");
        let mut lat = Vec::new();
        for _ in 0..50 {
            let t = Instant::now();
            c.request("natmo/nav/me570", NAV).unwrap();
            lat.push(t.elapsed().as_secs_f64() * 1e6);
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = c.close();
        lat
    })
    .await;
    alone.sort_by(f64::total_cmp);
    let (e1, e2) = (endpoint.clone(), endpoint.clone());
    // Two threads flooding under one name: one budget between them.
    let flood = tokio::task::spawn_blocking(move || {
        let c = Client::connect(&e1).unwrap().with_name("flood");
        let t0 = Instant::now();
        // 1.5 s at least, and on a slow machine on until the first refusal (30 s at most).
        let seen = std::sync::atomic::AtomicBool::new(false);
        let go_on = || {
            let t = t0.elapsed();
            t < Duration::from_millis(1500)
                || (!seen.load(std::sync::atomic::Ordering::Relaxed) && t < Duration::from_secs(30))
        };
        let run = |c: &Client| {
            let (mut ok, mut refused, mut other) = (0u64, Vec::new(), Vec::new());
            while go_on() {
                match c.request("natmo/nav/me570", NAV) {
                    Ok(_) => ok += 1,
                    Err(ClientError::Service(e)) if e.error.contains("rate limit") => {
                        seen.store(true, std::sync::atomic::Ordering::Relaxed);
                        refused.push(e)
                    }
                    Err(e) => other.push(e.to_string()),
                }
            }
            (ok, refused, other)
        };
        let (a, b) = std::thread::scope(|s| {
            let h = s.spawn(|| run(&c));
            let b = run(&c);
            (h.join().unwrap(), b)
        });
        let _ = c.close();
        let mut refused = a.1;
        refused.extend(b.1);
        let mut other = a.2;
        other.extend(b.2);
        (a.0 + b.0, refused, other, t0.elapsed().as_secs_f64())
    });
    let steady = tokio::task::spawn_blocking(move || {
        let c = Client::connect(&e2).unwrap().with_name("steady");
        let mut lat = Vec::new();
        let mut failures = Vec::new();
        for _ in 0..100 {
            let t = Instant::now();
            match c.request("natmo/nav/me570", NAV) {
                Ok(_) => lat.push(t.elapsed().as_secs_f64() * 1e6),
                Err(e) => failures.push(e.to_string()),
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = c.close();
        (lat, failures)
    });
    let (ok, refused, other, secs) = within(60, flood).await.unwrap();
    let (mut lat, failures) = within(60, steady).await.unwrap();
    lat.sort_by(f64::total_cmp);
    eprintln!(
        "flood: {ok} answered, {} refused in {secs:.2} s; steady client: {} answered, p50 {:.0} µs, max {:.0} µs (alone: p50 {:.0} µs, max {:.0} µs)",
        refused.len(),
        lat.len(),
        lat[lat.len() / 2],
        lat[lat.len() - 1],
        alone[alone.len() / 2],
        alone[alone.len() - 1]
    );
    assert!(other.is_empty(), "flood: other failures: {other:?}");
    assert!(
        !refused.is_empty(),
        "the flood was never refused ({ok} answered)"
    );
    let e = &refused[0];
    assert_eq!(e.kind, natmo::service::ErrorKind::BadRequest);
    assert!(
        e.error.contains("\"flood\"") && e.error.contains("200 requests per second"),
        "{e:?}"
    );
    // At most the burst (one second's worth) plus the refill over the run.
    let budget = RATE * (1.0 + secs) + 50.0;
    assert!((ok as f64) <= budget, "{ok} answered, budget {budget}");
    assert!(
        failures.is_empty(),
        "the steady client failed: {failures:?}"
    );
    assert_eq!(lat.len(), 100);
    assert!(server.stats().limited > 0);
    within(30, server.close()).await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_client_gone_in_the_middle_of_a_query_changes_nothing() {
    let (server, endpoint) = serve(me570(0.0)).await;
    let before = server.stats().served;
    // A new goal: the service tunes it (hundreds of ms) while the client gives up after
    // 20 ms and closes its session.
    let goal = br#"{"q":[-7.5,1.5],"goal":[-4.5,-6.5]}"#;
    let e = endpoint.clone();
    let gave_up = blocking(60, move || {
        let c = Client::connect(&e)
            .unwrap()
            .with_timeout(Duration::from_millis(20));
        let r = c.request("natmo/nav/me570", goal);
        c.close().unwrap();
        r
    })
    .await;
    assert!(
        matches!(gave_up, Err(ClientError::Transport(_))),
        "{gave_up:?}"
    );
    // The service finishes the abandoned query (its reply goes nowhere) and goes on.
    let t0 = Instant::now();
    while server.stats().served == before {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the abandoned query never finished"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let e = endpoint.clone();
    let (plain, same_goal) = blocking(60, move || {
        let c = Client::connect(&e).unwrap();
        let a = c.request("natmo/nav/me570", NAV);
        let b = c.request("natmo/nav/me570", goal);
        c.close().unwrap();
        (a, b)
    })
    .await;
    assert!(plain.is_ok(), "{plain:?}");
    // The goal tuned for the client that left serves the next one.
    let v: serde_json::Value = serde_json::from_slice(&same_goal.unwrap()).unwrap();
    assert!(v["phi"].as_f64().is_some_and(|p| p > 0.0 && p < 1.0), "{v}");
    within(30, server.close()).await.unwrap();
}

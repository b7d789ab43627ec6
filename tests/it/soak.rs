//! `natmo bench soak`, short: 4 clients of mixed keys for 6 s against a real `natmo serve`
//! child, in three windows of 2 s. What a soak is for: no reply lost, mismatched or failed;
//! the service's resident memory does not grow across the windows beyond
//! [`RSS_GROWTH_MB`]; the last window's p99 latency stays within [`P99_FACTOR`] times the
//! first's. These are behavioural bounds (a leak, a latency that climbs as the service runs),
//! not a speed benchmark: the factor is generous because the machine is shared and noisy.
//! (The 16-client, 10-minute run is the benchmark.)

use crate::common::cluster::Scratch;
use crate::common::{cache_dir, natmo, root};

/// The most the service's RSS may grow from the first window to the last, MB. Measured on a
/// loaded 2-core machine: 0.01 to 0.4 MB over such runs at about 24 MB (`natmo bench soak
/// --clients 4 --seconds 6 --window 2 --json`); a leak of 320 bytes per request (25 000 of
/// them) would exceed it.
const RSS_GROWTH_MB: f64 = 8.0;

/// The most the last window's p99 may exceed the first's, as a factor. Measured: 0.5 to 2.1
/// between any two windows of such runs on the loaded machine.
const P99_FACTOR: f64 = 10.0;

#[test]
fn a_short_soak_loses_and_mismatches_nothing() {
    let worlds = Scratch::worlds(&["me570", "star_boxes"]);
    let robots = Scratch::new("robots");
    for f in ["rr.urdf", "rr.arm.toml", "mst2011.satellite.toml"] {
        std::fs::copy(root().join("robots").join(f), robots.path().join(f)).unwrap();
    }
    let v = natmo([
        "bench",
        "soak",
        "--clients",
        "4",
        "--seconds",
        "6",
        "--window",
        "2",
    ])
    .args(["--json", "--worlds"])
    .arg(worlds.path())
    .arg("--robots")
    .arg(robots.path())
    .arg("--cache")
    .arg(cache_dir())
    .json();
    assert_eq!(v["lost"], 0, "{v}");
    assert_eq!(v["mismatched"], 0, "{v}");
    assert_eq!(v["errors"], 0, "{v}");
    assert!(v["requests"].as_u64().unwrap() > 100, "{v}");
    let mix: Vec<&str> = v["mix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    for k in [
        "natmo/nav/me570",
        "natmo/nav/star_boxes",
        "natmo/arm/rr",
        "natmo/attitude/mst2011",
        "natmo/plan/astar/me570",
    ] {
        assert!(mix.contains(&k), "{k} not in the mix {mix:?}");
    }
    let windows = v["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 3, "{v}");
    for w in windows {
        assert!(w["replies"].as_u64().unwrap() > 0, "{w}");
    }
    let (first, last) = (&windows[0], &windows[windows.len() - 1]);
    let number = |w: &serde_json::Value, k: &str| {
        w[k].as_f64()
            .unwrap_or_else(|| panic!("window without {k} (not measured?): {w}"))
    };
    let growth = number(last, "rss_mb") - number(first, "rss_mb");
    assert!(
        growth <= RSS_GROWTH_MB,
        "RSS grew by {growth:.2} MB across the windows (bound {RSS_GROWTH_MB} MB): {v}"
    );
    let (p99_first, p99_last) = (number(first, "p99_us"), number(last, "p99_us"));
    assert!(
        p99_last <= P99_FACTOR * p99_first,
        "p99 of the last window {p99_last:.0} µs, of the first {p99_first:.0} µs (bound: \
         {P99_FACTOR}×): {v}"
    );
    eprintln!(
        "soak: {} requests; RSS {:.1} → {:.1} MB ({growth:+.2} MB); p99 {p99_first:.0} → \
         {p99_last:.0} µs",
        v["requests"],
        number(first, "rss_mb"),
        number(last, "rss_mb"),
    );
}

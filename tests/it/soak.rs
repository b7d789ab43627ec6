//! `natmo bench soak`, short: 4 clients of mixed keys for 6 s against a real `natmo serve`
//! child; no reply lost, mismatched or failed, and every window recorded with its latency
//! and the service's resident memory. (The 16-client, 10-minute run is the benchmark.)

use std::process::Command;

use crate::common::cluster::Scratch;
use crate::common::{cache_dir, root};

#[test]
fn a_short_soak_loses_and_mismatches_nothing() {
    let worlds = Scratch::worlds(&["me570", "star_boxes"]);
    let robots = Scratch::new("robots");
    for f in ["rr.urdf", "rr.arm.toml", "mst2011.satellite.toml"] {
        std::fs::copy(root().join("robots").join(f), robots.path().join(f)).unwrap();
    }
    let out = Command::new(env!("CARGO_BIN_EXE_natmo"))
        .args([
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
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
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
        assert!(
            w["p99_us"].as_f64().unwrap() >= w["p50_us"].as_f64().unwrap(),
            "{w}"
        );
        assert!(w["rss_mb"].as_f64().unwrap() > 1.0, "{w}");
    }
}

//! `natmo demo --rerun save=…` read back with Rerun's own tools from the pinned
//! `rerun-sdk==0.36.3`: `rerun rrd verify` passes on the recording and on the committed
//! dashboards, and `tests/python/check_rrd.py` (rerun.experimental.RrdReader) finds every
//! scene with sensible values. `natmo arena --rerun FILE.rrd` the same way, against its
//! results.csv (`tests/python/check_arena_rrd.py`). The committed dashboards: blueprints
//! alone, as their `.json` describes them (`tests/python/check_rbl.py`); and, opt-in with
//! `NATMO_VIEWER_TEST=1`, shown in Rerun's web viewer with a recording of their kind, every
//! view with data (`scripts/dashboard-shots.sh`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's interpreter (the test command creates it); a missing one fails the test.
fn python() -> PathBuf {
    let p = std::env::var_os("NATMO_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    assert!(
        p.exists(),
        "{} is missing: ./scripts/test-all.sh creates the venv with the pinned clients",
        p.display()
    );
    p
}

/// Run a command to completion within `secs`, killing it otherwise.
fn run(mut c: Command, secs: u64) -> std::process::Output {
    let mut child = c
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            panic!("{c:?} did not finish within {secs} s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn the_demo_recording_reads_back_with_rerun_tools() {
    let py = python();
    let bin = py.parent().unwrap();
    let dir = std::env::temp_dir().join(format!("natmo-viz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("demo.rrd");
    crate::common::warm_bundled_cache();
    let mut demo = Command::new(env!("CARGO_BIN_EXE_natmo"));
    demo.args(["demo", "--starts", "3", "--rerun"])
        .arg(format!("save={}", rrd.display()))
        .current_dir(root())
        .env("NATMO_CACHE_DIR", root().join("target/test-cache"));
    let o = run(demo, 600);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("rerun "));
    // rerun rrd verify: the recording and every committed dashboard.
    let mut verify = Command::new(bin.join("rerun"));
    verify
        .args(["rrd", "verify"])
        .arg(&rrd)
        .env("RERUN_ANALYTICS", "off");
    for k in natmo::viz::rr::dashboards::KINDS {
        verify.arg(root().join(format!("dashboards/{k}.rbl")));
    }
    let o = run(verify, 120);
    assert!(
        o.status.success(),
        "rerun rrd verify: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    // The scenes and their values.
    let mut check = Command::new(&py);
    check
        .arg(root().join("tests/python/check_rrd.py"))
        .arg(&rrd);
    let o = run(check, 300);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains(" 0 problems"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_arena_recording_reads_back_with_rerun_tools() {
    let py = python();
    let bin = py.parent().unwrap();
    let dir = std::env::temp_dir().join(format!("natmo-arena-rrd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("arena.rrd");
    let natmo = || {
        let mut c = Command::new(env!("CARGO_BIN_EXE_natmo"));
        c.current_dir(root())
            .env("NATMO_CACHE_DIR", root().join("target/test-cache"));
        c
    };
    // A planar and a 3-D world, three planners, three trials; a bare FILE.rrd is save=FILE.
    let mut arena = natmo();
    arena
        .args([
            "arena",
            "--worlds",
            "worlds/me570.toml",
            "worlds/spatial.toml",
        ])
        .args(["--planners", "navfn,apf,rrt_connect", "--trials", "3"])
        .args(["--time-limit", "2", "--out"])
        .arg(&dir)
        .arg("--rerun")
        .arg(&rrd);
    let o = run(arena, 600);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut verify = Command::new(bin.join("rerun"));
    verify
        .args(["rrd", "verify"])
        .arg(&rrd)
        .env("RERUN_ANALYTICS", "off");
    let o = run(verify, 120);
    assert!(
        o.status.success(),
        "rerun rrd verify: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let mut check = Command::new(&py);
    check
        .arg(root().join("tests/python/check_arena_rrd.py"))
        .arg(&rrd)
        .arg(dir.join("results.csv"));
    let o = run(check, 300);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains(" 0 problems"), "{out}");
    for w in ["me570", "spatial"] {
        for p in ["navfn", "apf", "rrt_connect"] {
            let line = format!("{w} {p}: 3 trials");
            assert!(out.contains(&line), "{line} not in {out}");
        }
    }
    // A bad sink: one line naming the flag, exit 2, before any work.
    let mut bad = natmo();
    bad.args([
        "arena",
        "--worlds",
        "worlds/me570.toml",
        "--rerun",
        "nowhere",
    ]);
    let o = run(bad, 60);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--rerun nowhere"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed dashboards read back with Rerun's own tools (`tests/python/check_rbl.py`):
/// each `.rbl` holds its blueprint alone (no recording store), for application
/// `natmo-{kind}`, with the tree of named containers and views its `.json` describes.
#[test]
fn the_committed_dashboards_are_blueprints_alone_as_described() {
    let py = python();
    let bin = py.parent().unwrap();
    let mut check = Command::new(&py);
    check
        .arg(root().join("tests/python/check_rbl.py"))
        .arg(bin.join("rerun"))
        .arg(root().join("dashboards"))
        .env("RERUN_ANALYTICS", "off");
    let o = run(check, 300);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let n = natmo::viz::rr::dashboards::KINDS.len();
    assert!(
        out.contains(&format!("{n} dashboards, 0 problems")),
        "{out}"
    );
}

/// Opt-in (`NATMO_VIEWER_TEST=1`; it needs node, npm and Debian's chromium, and takes
/// minutes): a recording of every scene kind, its own blueprint dropped, opened with the
/// committed `.rbl` in Rerun's web viewer in headless Chromium; every view on screen shows
/// data (`scripts/dashboard-shots.sh`, which leaves its screenshots in
/// `target/dashboard-shots/`).
#[test]
fn the_dashboards_show_data_in_the_web_viewer() {
    if std::env::var("NATMO_VIEWER_TEST").as_deref() != Ok("1") {
        eprintln!("not run: NATMO_VIEWER_TEST=1 runs the viewer test");
        return;
    }
    let out = root().join("target/dashboard-shots");
    let mut shots = Command::new("bash");
    shots
        .arg(root().join("scripts/dashboard-shots.sh"))
        .arg(&out)
        .env("NATMO_BIN", env!("CARGO_BIN_EXE_natmo"))
        .env("NATMO_PYTHON", python());
    let o = run(shots, 3600);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let n = natmo::viz::rr::dashboards::KINDS.len();
    assert!(
        text.contains(&format!("{n} dashboards, 0 problems")),
        "{text}"
    );
}

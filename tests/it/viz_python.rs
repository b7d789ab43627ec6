//! `natmo demo --rerun save=…` read back with Rerun's own tools from the pinned
//! `rerun-sdk==0.36.3`: `rerun rrd verify` passes on the recording and on the committed
//! dashboards, and `tests/python/check_rrd.py` (rerun.experimental.RrdReader) finds every
//! scene with sensible values. `natmo arena --rerun FILE.rrd` the same way, against its
//! results.csv (`tests/python/check_arena_rrd.py`). The committed dashboards: blueprints
//! alone, as their `.json` describes them (`tests/python/check_rbl.py`); and, opt-in with
//! `NATMO_VIEWER_TEST=1`, shown in Rerun's web viewer with a recording of their kind, every
//! view with data (`scripts/dashboard-shots.sh`).

use std::process::Command;
use std::time::Duration;

use crate::common::{natmo, python, root, run};

#[test]
fn the_demo_recording_reads_back_with_rerun_tools() {
    let py = python();
    let bin = py.parent().unwrap();
    let dir = std::env::temp_dir().join(format!("natmo-viz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("demo.rrd");
    crate::common::warm_bundled_cache();
    let o = natmo(["demo", "--starts", "3", "--rerun"])
        .arg(format!("save={}", rrd.display()))
        .cached()
        .limit(Duration::from_secs(600))
        .run()
        .expect(0);
    assert!(o.stdout.contains("rerun "), "{o}");
    // rerun rrd verify: the recording and every committed dashboard.
    let mut verify = Command::new(bin.join("rerun"));
    verify
        .args(["rrd", "verify"])
        .arg(&rrd)
        .env("RERUN_ANALYTICS", "off");
    for k in natmo::viz::rr::dashboards::KINDS {
        verify.arg(root().join(format!("dashboards/{k}.rbl")));
    }
    run(verify, "rerun rrd verify", Duration::from_secs(120)).expect(0);
    // The scenes and their values.
    let mut check = Command::new(&py);
    check
        .arg(root().join("tests/python/check_rrd.py"))
        .arg(&rrd);
    let out = run(check, "check_rrd.py", Duration::from_secs(300))
        .expect(0)
        .stdout;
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
    // A planar and a 3-D world, three planners, three trials; a bare FILE.rrd is save=FILE.
    natmo([
        "arena",
        "--worlds",
        "worlds/me570.toml",
        "worlds/spatial.toml",
    ])
    .args(["--planners", "navfn,apf,rrt_connect", "--trials", "3"])
    .args(["--time-limit", "2", "--out"])
    .arg(&dir)
    .arg("--rerun")
    .arg(&rrd)
    .cached()
    .limit(Duration::from_secs(600))
    .run()
    .expect(0);
    let mut verify = Command::new(bin.join("rerun"));
    verify
        .args(["rrd", "verify"])
        .arg(&rrd)
        .env("RERUN_ANALYTICS", "off");
    run(verify, "rerun rrd verify", Duration::from_secs(120)).expect(0);
    let mut check = Command::new(&py);
    check
        .arg(root().join("tests/python/check_arena_rrd.py"))
        .arg(&rrd)
        .arg(dir.join("results.csv"));
    let out = run(check, "check_arena_rrd.py", Duration::from_secs(300))
        .expect(0)
        .stdout;
    assert!(out.contains(" 0 problems"), "{out}");
    for w in ["me570", "spatial"] {
        for p in ["navfn", "apf", "rrt_connect"] {
            let line = format!("{w} {p}: 3 trials");
            assert!(out.contains(&line), "{line} not in {out}");
        }
    }
    // A bad sink: one line naming the flag, exit 2, before any work.
    let err = natmo([
        "arena",
        "--worlds",
        "worlds/me570.toml",
        "--rerun",
        "nowhere",
    ])
    .cached()
    .limit(Duration::from_secs(60))
    .error(2);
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
    let o = run(check, "check_rbl.py", Duration::from_secs(300));
    let out = &o.stdout;
    assert_eq!(o.code, Some(0), "{o}");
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
    let o = run(shots, "dashboard-shots.sh", Duration::from_secs(3600));
    let text = &o.stdout;
    assert_eq!(o.code, Some(0), "{o}");
    let n = natmo::viz::rr::dashboards::KINDS.len();
    assert!(
        text.contains(&format!("{n} dashboards, 0 problems")),
        "{text}"
    );
}

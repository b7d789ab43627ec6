//! The Python client package (`clients/python`, imported as installed) and the examples
//! against a real `natmo serve`: the contract checks of every key and typed reply
//! (`tests/python/check_client.py`), the point robot through `star_boxes`
//! (`examples/python/point_robot.py`), the MuJoCo arm (`examples/python/mujoco_arm.py`), and
//! the package itself (`tests/python/check_package.py`: what is installed, the defaults, the
//! protocol check, the retry through a `natmo router`).
//!
//! The interpreter is `$NATMO_PYTHON`, else `.venv/bin/python` of the repository, with
//! `tests/python/requirements.txt` and `./clients/python` installed (`./scripts/test-all.sh`
//! creates the venv). Without one the test fails: it never passes silently.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use crate::common::{Run, cache_dir, free_port, python, run};

/// How long the service may take to certify (or read from the cache) the bundled worlds.
const SERVE_TIMEOUT: Duration = Duration::from_secs(120);

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A running `natmo serve` (or `natmo router`), killed when dropped (also when a test
/// panics).
struct Server {
    child: Child,
    endpoint: String,
    stderr: Arc<Mutex<Vec<String>>>,
}

impl Server {
    /// `natmo serve --listen tcp/127.0.0.1:PORT EXTRA...`, once it says it serves.
    fn start(extra: &[&str]) -> Server {
        crate::common::warm_bundled_cache();
        Server::spawn("serve", extra, "natmo: serving on")
    }

    /// `natmo router --listen tcp/127.0.0.1:PORT`: a Zenoh router that serves no key.
    fn router() -> Server {
        Server::spawn("router", &[], "natmo: routing on")
    }

    fn spawn(command: &str, extra: &[&str], ready_line: &'static str) -> Server {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        let mut child = Command::new(env!("CARGO_BIN_EXE_natmo"))
            .args([command, "--listen", &endpoint])
            .args(extra)
            .env("NATMO_CACHE_DIR", cache_dir())
            .current_dir(repo())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn natmo serve");
        let err = child.stderr.take().expect("stderr is piped");
        let lines = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel::<()>();
        let keep = lines.clone();
        // Keep draining stderr for the whole life of the server, so that it never blocks on a
        // full pipe; the lines are shown when something fails.
        thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                let ready = line.starts_with(ready_line);
                keep.lock().unwrap().push(line);
                if ready {
                    let _ = tx.send(());
                }
            }
        });
        let mut server = Server {
            child,
            endpoint,
            stderr: lines,
        };
        let t0 = Instant::now();
        loop {
            match rx.recv_timeout(Duration::from_millis(200)) {
                Ok(()) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    let status = server.child.wait().ok();
                    panic!(
                        "natmo {command} ended before serving (status {status:?}):\n{}",
                        server.log()
                    );
                }
            }
            if let Ok(Some(status)) = server.child.try_wait() {
                panic!(
                    "natmo {command} exited before serving ({status}):\n{}",
                    server.log()
                );
            }
            assert!(
                t0.elapsed() < SERVE_TIMEOUT,
                "natmo {command} did not say \"{ready_line}\" within {SERVE_TIMEOUT:?}:\n{}",
                server.log()
            );
        }
        eprintln!(
            "natmo {command} on {} ready in {:.2} s",
            server.endpoint,
            t0.elapsed().as_secs_f64()
        );
        server
    }

    fn log(&self) -> String {
        self.stderr.lock().map(|l| l.join("\n")).unwrap_or_default()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Run `python script args...` from the repository root (`script` relative to it, or a
/// flag such as `-c`); kill it and fail after `limit`.
fn run_python(script: &str, args: &[&str], limit: Duration) -> Run {
    let mut cmd = Command::new(python());
    if script.starts_with('-') {
        cmd.arg(script);
    } else {
        cmd.arg(repo().join(script));
    }
    cmd.args(args)
        .current_dir(repo())
        .env("MUJOCO_GL", "disable")
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .env("PYTHONUNBUFFERED", "1");
    run(cmd, format!("python {script}"), limit)
}

/// The interpreter has the installed client package and what tests/python/requirements.txt
/// pins (a clear message if not).
fn python_has_the_client(py: &Path) {
    let deps = run_python(
        "-c",
        &["import sys, tomllib, zenoh, mujoco, numpy, natmo_client; \
           assert sys.version_info >= (3, 11)"],
        Duration::from_secs(60),
    );
    assert_eq!(
        deps.code,
        Some(0),
        "{} cannot import the client package or the tests' requirements: install them with \
         `{} -m pip install -r tests/python/requirements.txt ./clients/python` (or run \
         ./scripts/test-all.sh)\n{deps}",
        py.display(),
        py.display()
    );
}

#[test]
fn python_client_package_protocol_and_retry() {
    let py = python();
    python_has_the_client(&py);
    let server = Server::start(&[]);
    let router = Server::router();
    let cache = cache_dir();
    let run = run_python(
        "tests/python/check_package.py",
        &[
            "--connect",
            &server.endpoint,
            "--router",
            &router.endpoint,
            "--natmo",
            env!("CARGO_BIN_EXE_natmo"),
            "--cache",
            cache.to_str().expect("a UTF-8 cache path"),
        ],
        Duration::from_secs(150),
    );
    eprintln!("check_package.py: {:.2} s", run.elapsed.as_secs_f64());
    assert_eq!(
        run.code,
        Some(0),
        "check_package.py failed\n{run}\n--- natmo serve ---\n{}\n--- natmo router ---\n{}",
        server.log(),
        router.log()
    );
    let v = run.last_line_json();
    assert!(v["passed"].as_u64().unwrap_or(0) >= 8, "{run}");
    assert_eq!(v["failed"], serde_json::json!([]), "{run}");
    if let Some(notes) = v["notes"].as_array() {
        for n in notes {
            eprintln!("check_package.py note: {}", n.as_str().unwrap_or_default());
        }
    }
}

#[test]
fn python_client_and_examples_against_natmo_serve() {
    let py = python();
    python_has_the_client(&py);

    // The service records to Rerun as it serves: the named clients' tracks are checked last.
    let rrd = std::env::temp_dir().join(format!("natmo-serve-{}.rrd", std::process::id()));
    let save = format!("save={}", rrd.display());
    let mut server = Server::start(&["--rerun", &save]);
    let ep = server.endpoint.clone();

    // (a) The client module against the contract.
    let check = run_python(
        "tests/python/check_client.py",
        &["--connect", &ep],
        Duration::from_secs(60),
    );
    eprintln!("check_client.py: {:.2} s", check.elapsed.as_secs_f64());
    assert_eq!(
        check.code,
        Some(0),
        "check_client.py failed\n{check}\n--- natmo serve ---\n{}",
        server.log()
    );
    let v = check.last_line_json();
    assert!(v["passed"].as_u64().unwrap_or(0) > 10, "{check}");
    if let Some(notes) = v["notes"].as_array() {
        for n in notes {
            eprintln!("check_client.py note: {}", n.as_str().unwrap_or_default());
        }
    }

    // (b) A point robot integrated in Python through star_boxes.
    let point = run_python(
        "examples/python/point_robot.py",
        &["--connect", &ep, "--world", "star_boxes", "--json"],
        Duration::from_secs(60),
    );
    eprintln!("point_robot.py: {:.2} s", point.elapsed.as_secs_f64());
    let v = point.last_line_json();
    assert_eq!(point.code, Some(0), "point_robot.py did not reach\n{point}");
    assert_eq!(v["reached"], true, "{point}");
    assert_eq!(v["world"], "star_boxes");
    assert!(
        v["final_distance"].as_f64().unwrap_or(f64::NAN) < 1e-3,
        "{point}"
    );
    assert!(
        v["min_phi_margin"].as_f64().unwrap_or(f64::NAN) > 0.0,
        "{point}"
    );
    assert!(v["queries"].as_u64().unwrap_or(0) > 0, "{point}");
    eprintln!("point_robot.py summary: {v}");
    let point_final: Vec<f64> = v["final_q"]
        .as_array()
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    assert_eq!(point_final.len(), 2, "{point}");

    // (c) The MuJoCo arm: settles on the target by MuJoCo's own physics.
    let arm = run_python(
        "examples/python/mujoco_arm.py",
        &["--connect", &ep, "--json"],
        Duration::from_secs(90),
    );
    eprintln!("mujoco_arm.py: {:.2} s", arm.elapsed.as_secs_f64());
    let v = arm.last_line_json();
    assert_eq!(arm.code, Some(0), "mujoco_arm.py did not settle\n{arm}");
    assert_eq!(v["reached"], true, "{arm}");
    assert!(
        v["final_error_m"].as_f64().unwrap_or(f64::NAN) < 1e-3,
        "{arm}"
    );
    assert!(
        v["max_ee_mismatch_m"].as_f64().unwrap_or(f64::NAN) < 1e-9,
        "natmo's end effector differs from MuJoCo's\n{arm}"
    );
    assert!(
        v["gravity_mismatch_at_start"].as_f64().unwrap_or(f64::NAN) < 1e-9,
        "natmo's gravity torque differs from MuJoCo's\n{arm}"
    );
    eprintln!("mujoco_arm.py summary: {v}");

    // (d) natmo serve --rerun drew the point robot (named by point_robot.py's attachment)
    // where it ended: SIGTERM flushes the recording.
    let pid = server.child.id().to_string();
    let term = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    assert!(term.success());
    let t0 = Instant::now();
    while server.child.try_wait().unwrap().is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "natmo serve did not stop on SIGTERM\n{}",
            server.log()
        );
        thread::sleep(Duration::from_millis(50));
    }
    let tracks = run_python(
        "tests/python/client_tracks.py",
        &[rrd.to_str().unwrap()],
        Duration::from_secs(60),
    );
    assert_eq!(tracks.code, Some(0), "{tracks}");
    let t = tracks.last_line_json();
    let robot = &t["/clients/point-robot/star_boxes"];
    let last: Vec<f64> = robot["last"]
        .as_array()
        .unwrap_or_else(|| panic!("no point-robot track in the recording: {t}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let end = &point_final;
    let gap = (0..2)
        .map(|i| (last[i] - end[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        gap < 1e-4,
        "the drawn robot ends at {last:?}, the client at {end:?}"
    );
    assert!(robot["path_points"].as_u64().unwrap_or(0) > 10, "{t}");
    assert!(
        t.get("/clients/mujoco-arm/scara").is_none(),
        "arm queries are not point-robot tracks: {t}"
    );
    let _ = std::fs::remove_file(&rrd);
}

//! The service's command line as a user runs it: `natmo serve` starts, answers `natmo query`
//! and exits 0 on SIGTERM and SIGINT; `natmo query` exits 2 on an error reply; the Rust
//! examples run as documented.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::common::{cache_dir, free_port, root};

/// A child process, killed on drop.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start `exe args...` and wait (at most 120 s) for a stderr line starting with `ready`.
fn start(exe: &std::path::Path, args: &[&str], ready: &str) -> (Proc, String) {
    // `natmo serve` and the natmo_serve example both load the bundled folders.
    if args.first() == Some(&"serve") || exe.ends_with("natmo_serve") {
        crate::common::warm_bundled_cache();
    }
    let mut child = Command::new(exe)
        .args(args)
        .current_dir(root())
        .env("NATMO_CACHE_DIR", cache_dir())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let ready = ready.to_string();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if line.starts_with(&ready) {
                let _ = tx.send(line);
            }
        }
    });
    let line = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("the service did not get ready within 120 s");
    (Proc(child), line)
}

fn natmo() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_natmo"))
}

/// `cargo test` builds the examples next to the test binaries' folder.
fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe().unwrap();
    deps.parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join(name)
}

fn query(args: &[&str]) -> std::process::Output {
    let mut c = Command::new(natmo());
    c.arg("query").args(args).current_dir(root());
    // Bounded: a query times out by itself (--timeout); the process too.
    let mut child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "natmo query hung: {args:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn wait_exit(p: &mut Proc, secs: u64) -> Option<i32> {
    let t0 = Instant::now();
    loop {
        if let Some(s) = p.0.try_wait().unwrap() {
            return s.code();
        }
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "did not exit within {secs} s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn serve_answers_query_and_exits_0_on_sigterm_and_sigint() {
    for signal in ["-TERM", "-INT"] {
        let ep = format!("tcp/127.0.0.1:{}", free_port());
        let (mut serve, line) = start(&natmo(), &["serve", "--listen", &ep], "natmo: serving on");
        assert!(line.contains(&ep), "{line}");
        let o = query(&["natmo/info", "--connect", &ep, "--timeout", "5"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(info["worlds"].as_array().unwrap().len(), 7);
        let o = query(&["natmo/nav/me570", r#"{"q": [-7, 1]}"#, "--connect", &ep]);
        assert!(o.status.success());
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(r["phi"].as_f64().unwrap() > 0.0);
        // An error reply: exit 2, one line on stderr naming the field, nothing on stdout.
        let o = query(&["natmo/nav/me570", r#"{"q": [3.75, 0]}"#, "--connect", &ep]);
        assert_eq!(o.status.code(), Some(2));
        assert!(o.stdout.is_empty());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains("east_rock") && err.contains("bad_request"),
            "{err}"
        );
        // --all prints every reply.
        let o = query(&["natmo/info", "--all", "--connect", &ep]);
        assert!(o.status.success());
        assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 1);
        // Stop it.
        let pid = serve.0.id().to_string();
        let k = Command::new("kill").args([signal, &pid]).status().unwrap();
        assert!(k.success());
        assert_eq!(
            wait_exit(&mut serve, 20),
            Some(0),
            "exit code after kill {signal}"
        );
    }
    // Nothing listening: exit 2, one line.
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let o = query(&["natmo/info", "--connect", &ep, "--timeout", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
}

#[test]
fn serve_refuses_bad_flags_with_one_line() {
    for (args, needle) in [
        (vec!["serve", "--worlds", "no/such/dir"], "--worlds"),
        (vec!["serve", "--config", "no/such.json5"], "no/such.json5"),
        (vec!["serve", "--mode", "boss"], "--mode"),
    ] {
        let o = Command::new(natmo())
            .args(&args)
            .current_dir(root())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn serve_checks_endpoints_and_flags_before_loading_any_world() {
    // A world to load and a cold certificate cache: had natmo serve loaded the world before
    // refusing, it would have printed "natmo: 1 worlds ... ready" (and, at NATMO_LOG=info,
    // "world me570: certified") and written the certificate into the cache.
    let worlds = crate::common::cluster::Scratch::worlds(&["me570"]);
    let robots = crate::common::cluster::Scratch::new("robots");
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let busy_port = busy.local_addr().unwrap().port().to_string();
    let busy_ep = format!("tcp/127.0.0.1:{busy_port}");
    for (args, needle) in [
        (vec!["--listen", "bogus://x"], "bogus"),
        (vec!["--listen", busy_ep.as_str()], busy_port.as_str()),
        (vec!["--connect", "bogus://x"], "bogus"),
        (vec!["--config", "no/such.json5"], "no/such.json5"),
        (vec!["--rate-limit", "-1"], "--rate-limit"),
        (vec!["--watch-interval", "nan"], "--watch-interval"),
        (vec!["--census-starts", "0"], "--census-starts"),
    ] {
        let cache = crate::common::cluster::Scratch::new("cold-cache");
        let o = Command::new(natmo())
            .arg("serve")
            .args(&args)
            .arg("--worlds")
            .arg(worlds.path())
            .arg("--robots")
            .arg(robots.path())
            .arg("--cache")
            .arg(cache.path())
            .env("NATMO_LOG", "natmo=info")
            .current_dir(root())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
        let written = std::fs::read_dir(cache.path()).map_or(0, |d| d.count());
        assert_eq!(written, 0, "{args:?}: a certificate was written: {err}");
    }
    // natmo demo's in-process service likewise.
    let cache = crate::common::cluster::Scratch::new("cold-cache");
    let o = Command::new(natmo())
        .args([
            "demo",
            "--listen",
            "bogus://x",
            "--rerun",
            "off",
            "--worlds",
        ])
        .arg(worlds.path())
        .arg("--robots")
        .arg(robots.path())
        .env("NATMO_CACHE_DIR", cache.path())
        .env("NATMO_LOG", "natmo=info")
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "demo: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "demo: {err}");
    assert!(err.contains("bogus"), "demo: {err}");
    assert!(o.stdout.is_empty(), "demo printed its table: {err}");
    let written = std::fs::read_dir(cache.path()).map_or(0, |d| d.count());
    assert_eq!(written, 0, "demo: a certificate was written: {err}");
    drop(busy);
}

#[test]
fn the_rust_examples_run_as_documented() {
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let serve = example("natmo_serve");
    assert!(
        serve.exists(),
        "{} (cargo test builds the examples)",
        serve.display()
    );
    let (_serve, _) = start(&serve, &["--listen", &ep], "serving on");
    let mut nav = Command::new(example("natmo_nav"))
        .args(["--connect", &ep, "--world", "star_boxes"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = nav.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "natmo_nav hung");
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = nav.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(status.success(), "{text}");
    assert!(
        text.lines().last().unwrap().starts_with("reached true"),
        "{text}"
    );
}

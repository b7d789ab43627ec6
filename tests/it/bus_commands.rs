//! The service's command line as a user runs it: `natmo serve` starts, answers `natmo query`
//! and exits 0 on SIGTERM and SIGINT; `natmo query` exits 2 on an error reply; the Rust
//! examples run as documented.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use crate::common::{Run, cache_dir, free_port, natmo, root, run, wait_until};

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

/// `natmo query ARGS`. Bounded: a query times out by itself (--timeout); the process too.
fn query(args: &[&str]) -> Run {
    natmo(["query"])
        .args(args)
        .limit(Duration::from_secs(30))
        .run()
}

fn wait_exit(p: &mut Proc, secs: u64) -> Option<i32> {
    wait_until("the exit", Duration::from_secs(secs), || {
        match p.0.try_wait().unwrap() {
            Some(s) => (true, s.code()),
            None => (false, None),
        }
    })
}

#[test]
fn serve_answers_query_and_exits_0_on_sigterm_and_sigint() {
    for signal in ["-TERM", "-INT"] {
        let ep = format!("tcp/127.0.0.1:{}", free_port());
        let natmo = Path::new(env!("CARGO_BIN_EXE_natmo"));
        let (mut serve, line) = start(natmo, &["serve", "--listen", &ep], "natmo: serving on");
        assert!(line.contains(&ep), "{line}");
        let info = query(&["natmo/info", "--connect", &ep, "--timeout", "5"]).json();
        assert_eq!(info["worlds"].as_array().unwrap().len(), 7);
        let r = query(&["natmo/nav/me570", r#"{"q": [-7, 1]}"#, "--connect", &ep]).json();
        assert!(r["phi"].as_f64().unwrap() > 0.0);
        // An error reply: exit 2, one line on stderr naming the field, nothing on stdout.
        let o = query(&["natmo/nav/me570", r#"{"q": [3.75, 0]}"#, "--connect", &ep]);
        let err = o.error(2);
        assert!(o.stdout.is_empty());
        assert!(
            err.contains("east_rock") && err.contains("bad_request"),
            "{err}"
        );
        // --all prints every reply.
        let o = query(&["natmo/info", "--all", "--connect", &ep]).expect(0);
        assert_eq!(o.stdout.lines().count(), 1);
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
    query(&["natmo/info", "--connect", &ep, "--timeout", "2"]).error(2);
}

#[test]
fn serve_refuses_bad_flags_with_one_line() {
    for (args, needle) in [
        (vec!["serve", "--worlds", "no/such/dir"], "--worlds"),
        (vec!["serve", "--config", "no/such.json5"], "no/such.json5"),
        (vec!["serve", "--mode", "boss"], "--mode"),
    ] {
        let err = natmo(&args).error(2);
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
        let err = natmo(["serve"])
            .args(&args)
            .arg("--worlds")
            .arg(worlds.path())
            .arg("--robots")
            .arg(robots.path())
            .arg("--cache")
            .arg(cache.path())
            .env("NATMO_LOG", "natmo=info")
            .error(2);
        assert!(
            err.starts_with("error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
        let written = std::fs::read_dir(cache.path()).map_or(0, |d| d.count());
        assert_eq!(written, 0, "{args:?}: a certificate was written: {err}");
    }
    // natmo demo's in-process service likewise.
    let cache = crate::common::cluster::Scratch::new("cold-cache");
    let o = natmo([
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
    .run();
    let err = o.error(2);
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
    let mut nav = Command::new(example("natmo_nav"));
    nav.args(["--connect", &ep, "--world", "star_boxes"]);
    let text = run(nav, "natmo_nav", Duration::from_secs(120))
        .expect(0)
        .stdout;
    assert!(
        text.lines().last().unwrap().starts_with("reached true"),
        "{text}"
    );
}

//! Several `natmo serve` processes on loopback: scratch folders, a guard per child that
//! SIGKILLs it when dropped (showing its stderr when the test panics), bounded waits.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use super::{Run, cache_dir, free_port, natmo, root};

/// How long a `natmo serve` may take to say it serves (a cold certificate cache tunes the
/// worlds first; a warm one takes well under a second).
pub const SERVE_TIMEOUT: Duration = Duration::from_secs(120);

/// A folder under the system's temporary folder, removed when dropped.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(what: &str) -> Scratch {
        static N: AtomicUsize = AtomicUsize::new(0);
        let p = std::env::temp_dir().join(format!(
            "natmo-bus-cluster-{}-{}-{what}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create a scratch folder");
        Scratch(p)
    }

    /// A scratch folder holding copies of these bundled worlds.
    pub fn worlds(names: &[&str]) -> Scratch {
        let s = Scratch::new("worlds");
        for n in names {
            let f = format!("{n}.toml");
            std::fs::copy(root().join("worlds").join(&f), s.0.join(&f)).expect("copy a world");
        }
        s
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn arg(&self) -> String {
        self.0.display().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub fn tcp(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A running `natmo serve`, killed when dropped.
pub struct Serve {
    pub name: &'static str,
    pub child: Child,
    pub instance: String,
    pub log: Arc<Mutex<Vec<String>>>,
}

impl Serve {
    /// Start `natmo serve ARGS` in `cwd` (with the shared certificate cache) and wait until
    /// it says `natmo: serving on ...`.
    pub fn start(name: &'static str, cwd: &Path, args: &[String]) -> Serve {
        Serve::start_env(name, cwd, args, &[])
    }

    /// [`Serve::start`] with more environment variables (`NATMO_LOG`, ...).
    pub fn start_env(
        name: &'static str,
        cwd: &Path,
        args: &[String],
        env: &[(&str, &str)],
    ) -> Serve {
        let mut child = Command::new(env!("CARGO_BIN_EXE_natmo"))
            .envs(env.iter().copied())
            .arg("serve")
            .args(args)
            .arg("--cache")
            .arg(cache_dir())
            .current_dir(cwd)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn natmo serve");
        let err = child.stderr.take().expect("stderr is piped");
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel::<String>();
        let keep = log.clone();
        // Drain stderr for the whole life of the child, so that it never blocks on a full
        // pipe; the lines are shown when something fails.
        thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if line.starts_with("natmo: serving on") {
                    let _ = tx.send(line.clone());
                }
                keep.lock().unwrap().push(line);
            }
        });
        let mut s = Serve {
            name,
            child,
            instance: String::new(),
            log,
        };
        let t0 = Instant::now();
        let line = loop {
            match rx.recv_timeout(Duration::from_millis(100)) {
                Ok(l) => break l,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    let status = s.child.wait().ok();
                    panic!(
                        "{name}: natmo serve ended before serving ({status:?}):\n{}",
                        s.log()
                    );
                }
            }
            if let Ok(Some(status)) = s.child.try_wait() {
                panic!(
                    "{name}: natmo serve exited before serving ({status}):\n{}",
                    s.log()
                );
            }
            assert!(
                t0.elapsed() < SERVE_TIMEOUT,
                "{name}: natmo serve did not serve within {SERVE_TIMEOUT:?}:\n{}",
                s.log()
            );
        };
        s.instance = line
            .rsplit_once("(instance ")
            .and_then(|(_, r)| r.strip_suffix(')'))
            .unwrap_or_else(|| panic!("{name}: no instance id in {line:?}"))
            .to_string();
        eprintln!(
            "{name}: instance {} ready in {:.2} s",
            s.instance,
            t0.elapsed().as_secs_f64()
        );
        s
    }

    /// `--mode router --listen tcp/127.0.0.1:PORT`, with no worlds and no robots.
    pub fn router(port: u16, empty: &Scratch) -> Serve {
        Serve::start(
            "router",
            root(),
            &[
                "--mode".into(),
                "router".into(),
                "--listen".into(),
                tcp(port),
                "--worlds".into(),
                empty.arg(),
                "--robots".into(),
                empty.arg(),
            ],
        )
    }

    /// A peer connected to the router on `router`, listening on a port of its own, serving
    /// the worlds of `worlds`.
    pub fn peer(name: &'static str, router: u16, worlds: &Scratch, robots: &Scratch) -> Serve {
        Serve::start(
            name,
            root(),
            &[
                "--mode".into(),
                "peer".into(),
                "--connect".into(),
                tcp(router),
                "--listen".into(),
                tcp(free_port()),
                "--worlds".into(),
                worlds.arg(),
                "--robots".into(),
                robots.arg(),
            ],
        )
    }

    pub fn log(&self) -> String {
        self.log.lock().map(|l| l.join("\n")).unwrap_or_default()
    }

    /// The log as a value for [`wait_until`](super::wait_until) to show, read only then.
    pub fn said(&self) -> Said<'_> {
        Said(self)
    }

    /// SIGKILL (what `Child::kill` sends on Unix), then reap.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        self.kill();
        if thread::panicking() {
            eprintln!(
                "--- {} ({}) stderr ---\n{}",
                self.name,
                self.instance,
                self.log()
            );
        }
    }
}

/// What a [`Serve`] has said on stderr ([`Serve::said`]).
pub struct Said<'a>(&'a Serve);

impl std::fmt::Debug for Said<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "natmo serve said:\n{}", self.0.log())
    }
}

/// How long a `natmo query` may run before the test kills it.
pub const QUERY_TIMEOUT: Duration = Duration::from_secs(20);

/// `natmo query ARGS` in `cwd`, killed after [`QUERY_TIMEOUT`].
pub fn query(cwd: &Path, args: &[&str]) -> Run {
    natmo(["query"])
        .args(args)
        .cwd(cwd)
        .limit(QUERY_TIMEOUT)
        .run()
}

/// Run `f` on a thread of its own, failing the test after `limit`.
pub fn bounded<T: Send + 'static>(
    what: &str,
    limit: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what}: did not finish within {limit:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{what}: panicked"),
    }
}

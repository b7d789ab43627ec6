//! Running programs to completion, bounded: [`natmo`] (the binary as a user runs it),
//! [`python`] (the test interpreter) and [`run`] (any command). A [`Run`] checks the exit
//! code and reads the JSON on stdout or the one-line error on stderr.

use std::ffi::OsStr;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use serde_json::Value;

use super::{cache_dir, root};

/// How long a `natmo` run may take unless [`Natmo::limit`] says otherwise: generous, for a
/// loaded two-core machine; a run that takes longer is killed and fails its test.
pub const RUN_LIMIT: Duration = Duration::from_secs(900);

/// A `natmo` command line, in the repository's root folder, with stdin closed.
pub struct Natmo {
    cmd: Command,
    line: String,
    stdin: Option<String>,
    limit: Duration,
}

/// `natmo ARGS`.
pub fn natmo<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Natmo {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_natmo"));
    cmd.current_dir(root());
    Natmo {
        cmd,
        line: "natmo".into(),
        stdin: None,
        limit: RUN_LIMIT,
    }
    .args(args)
}

impl Natmo {
    pub fn arg(mut self, a: impl AsRef<OsStr>) -> Self {
        self.line.push(' ');
        self.line.push_str(&a.as_ref().to_string_lossy());
        self.cmd.arg(a);
        self
    }

    pub fn args<S: AsRef<OsStr>>(self, args: impl IntoIterator<Item = S>) -> Self {
        args.into_iter().fold(self, |n, a| n.arg(a))
    }

    /// Run in `dir` instead of the repository.
    pub fn cwd(mut self, dir: impl AsRef<Path>) -> Self {
        self.cmd.current_dir(dir);
        self
    }

    pub fn env(mut self, key: &str, value: impl AsRef<OsStr>) -> Self {
        self.cmd.env(key, value);
        self
    }

    pub fn env_remove(mut self, key: &str) -> Self {
        self.cmd.env_remove(key);
        self
    }

    /// With the tests' certificate cache (`NATMO_CACHE_DIR`), so that a world is tuned once
    /// per test run.
    pub fn cached(self) -> Self {
        self.env("NATMO_CACHE_DIR", cache_dir())
    }

    /// Write `text` to stdin, then close it.
    pub fn stdin(mut self, text: impl Into<String>) -> Self {
        self.stdin = Some(text.into());
        self
    }

    /// Kill the run, and fail, after `limit`.
    pub fn limit(mut self, limit: Duration) -> Self {
        self.limit = limit;
        self
    }

    /// [`run`] the command line.
    pub fn run(self) -> Run {
        run_with(self.cmd, self.line, self.limit, self.stdin)
    }

    /// [`Natmo::run`], then [`Run::json`].
    pub fn json(self) -> Value {
        self.run().json()
    }

    /// [`Natmo::run`], then [`Run::error`].
    pub fn error(self, code: i32) -> String {
        self.run().error(code)
    }
}

/// The Python interpreter of the tests: `$NATMO_PYTHON`, else the repository's `.venv`
/// (`./scripts/test-all.sh` creates it with `tests/python/requirements.txt` and
/// `./clients/python`). Without one the test fails, with how to get one: it never passes
/// silently.
pub fn python() -> PathBuf {
    let (p, from) = match std::env::var_os("NATMO_PYTHON") {
        Some(p) if !p.is_empty() => (PathBuf::from(p), "NATMO_PYTHON"),
        _ => (root().join(".venv/bin/python"), "the repository's .venv"),
    };
    assert!(
        p.is_file(),
        "no Python interpreter at {} (from {from}): run ./scripts/test-all.sh, which creates \
         the venv with tests/python/requirements.txt and ./clients/python, or set NATMO_PYTHON \
         to a Python 3.11+ that has them installed",
        p.display()
    );
    p
}

/// Run `cmd` to completion with stdin closed, reading stdout and stderr whole, in a process
/// group of its own: after `limit` the whole group (whatever the command started too) is
/// killed and the test fails. `what` names it in messages.
pub fn run(cmd: Command, what: impl Into<String>, limit: Duration) -> Run {
    run_with(cmd, what.into(), limit, None)
}

fn run_with(mut cmd: Command, what: String, limit: Duration, stdin: Option<String>) -> Run {
    cmd.stdin(if stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    })
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let t0 = Instant::now();
    let mut child = cmd
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    if let Some(text) = stdin {
        let mut w = child.stdin.take().expect("stdin is piped");
        thread::spawn(move || {
            let _ = w.write_all(text.as_bytes());
        });
    }
    let out = drain(child.stdout.take().expect("stdout is piped"));
    let err = drain(child.stderr.take().expect("stderr is piped"));
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for the child") {
            break Some(s);
        }
        if t0.elapsed() > limit {
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        thread::sleep(Duration::from_millis(20));
    };
    let run = Run {
        what,
        code: status.and_then(|s| s.code()),
        stdout: collect(&out),
        stderr: collect(&err),
        elapsed: t0.elapsed(),
    };
    assert!(
        status.is_some(),
        "{} did not finish within {limit:?}; killed\n{run}",
        run.what
    );
    run
}

/// Read a pipe to its end on a thread of its own.
fn drain(mut r: impl Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = r.read_to_end(&mut bytes);
        let _ = tx.send(String::from_utf8_lossy(&bytes).into_owned());
    });
    rx
}

/// What a pipe carried; a pipe still held open (by a process the child left behind) is not
/// waited for.
fn collect(rx: &mpsc::Receiver<String>) -> String {
    rx.recv_timeout(Duration::from_secs(5))
        .unwrap_or_else(|_| "<the pipe was not closed; output lost>".to_string())
}

/// What a finished command did.
#[derive(Debug)]
pub struct Run {
    /// The command, for messages.
    pub what: String,
    /// The exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

impl std::fmt::Display for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: exit {:?} after {:.2} s\n--- stdout ---\n{}\n--- stderr ---\n{}",
            self.what,
            self.code,
            self.elapsed.as_secs_f64(),
            self.stdout,
            self.stderr
        )
    }
}

impl Run {
    /// Fails the test unless the exit code is `code`; the run, for more checks.
    pub fn expect(self, code: i32) -> Self {
        assert_eq!(self.code, Some(code), "not exit {code}: {self}");
        self
    }

    /// Exit 0 and the JSON on stdout.
    pub fn json(&self) -> Value {
        assert_eq!(self.code, Some(0), "not exit 0: {self}");
        self.stdout_json()
    }

    /// The JSON on stdout, whatever the exit code.
    pub fn stdout_json(&self) -> Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {self}"))
    }

    /// The last line of stdout as JSON, whatever the exit code.
    pub fn last_line_json(&self) -> Value {
        let line = self.stdout.lines().rev().find(|l| !l.trim().is_empty());
        let line = line.unwrap_or_else(|| panic!("nothing on stdout: {self}"));
        serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("the last stdout line is not JSON ({e}): {self}"))
    }

    /// Exit `code` with exactly one line on stderr; that line.
    pub fn error(&self, code: i32) -> String {
        assert_eq!(self.code, Some(code), "not exit {code}: {self}");
        let err = self.stderr.trim_end();
        assert_eq!(err.lines().count(), 1, "not one line on stderr: {self}");
        err.to_string()
    }
}

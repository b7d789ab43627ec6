//! Live reload: `natmo serve` watches its `--worlds` (world files and folders of them) and
//! its `--robots` folder and serves what changes there, without a restart and without a
//! moment of serving something unchecked.
//!
//! Every `interval` the watcher reads the files (the world files given, the `*.toml` worlds
//! of the world folders; `*.urdf`, `*.arm.toml` and `*.satellite.toml` robots) and hashes
//! their bytes. A file whose hash
//! changed, and then stayed the same for one more interval (an editor's half-written save
//! is not taken), is reloaded on the watcher's own thread, while the service goes on
//! answering from what it served before:
//!
//! - a world is parsed, validated, fitted and certified (or found in the certificate
//!   cache); only once certified does it replace the served one, in one step
//!   ([`Catalog::certify_and_serve`]): a request is answered wholly by the old function or
//!   wholly by the new one;
//! - an arm (its URDF or its `.arm.toml` changed) or a satellite is loaded and replaces the
//!   served one the same way.
//!
//! A file that fails (unreadable, invalid, uncertified) changes nothing: the previous
//! version stays served, and one line naming the file and the reason is reported to the
//! callback and kept in `natmo/info`'s `reload_errors` until the file loads again. A new
//! file is served under its name like one found at start-up; a deleted file's world stays
//! served until the service restarts (a file's disappearance is reported, never acted on:
//! a rename in progress must not drop a world that clients are using).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use super::catalog::{Added, Catalog};

/// The content hashes of the watched files.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Snapshot(BTreeMap<PathBuf, u64>);

/// The kinds of file watched, by suffix, and the folder each is looked for in.
fn watched(name: &str, in_worlds: bool) -> bool {
    if in_worlds {
        name.ends_with(".toml")
    } else {
        name.ends_with(".urdf") || name.ends_with(".arm.toml") || name.ends_with(".satellite.toml")
    }
}

fn hash(bytes: &[u8]) -> u64 {
    // FNV-1a: stable across runs and cheap; a collision would only delay a reload.
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Snapshot {
    /// Hash every watched file: each of `worlds` that is a file, the world files of each
    /// that is a folder, and the robot files of `robots` (unreadable ones are left out).
    pub fn take(worlds: &[PathBuf], robots: &Path) -> Snapshot {
        let mut m = BTreeMap::new();
        for w in worlds.iter().filter(|w| w.is_file()) {
            if let Ok(b) = std::fs::read(w) {
                m.insert(w.clone(), hash(&b));
            }
        }
        let folders = worlds
            .iter()
            .filter(|w| w.is_dir())
            .map(|w| (w.as_path(), true));
        for (dir, in_worlds) in folders.chain([(robots, false)]) {
            let Ok(rd) = std::fs::read_dir(dir) else {
                continue;
            };
            for e in rd.flatten() {
                let p = e.path();
                let ok = p.is_file()
                    && p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| watched(n, in_worlds));
                if ok && let Ok(b) = std::fs::read(&p) {
                    m.insert(p, hash(&b));
                }
            }
        }
        Snapshot(m)
    }

    /// The files watched.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        self.0.keys().map(PathBuf::as_path)
    }
}

/// What one reload did.
#[derive(Clone, Debug, PartialEq)]
pub enum Reload {
    /// The file's new version is served (and these keys may be new).
    Served {
        /// The file.
        file: PathBuf,
        /// What it defines.
        added: Added,
        /// Seconds the reload took (certification included).
        seconds: f64,
    },
    /// The file's new version is not served; the previous one (if any) still is. One line.
    Rejected {
        /// The file.
        file: PathBuf,
        /// Why, naming the file.
        reason: String,
    },
    /// The file is gone; what it defined stays served until restart.
    Removed {
        /// The file.
        file: PathBuf,
    },
}

impl std::fmt::Display for Reload {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reload::Served {
                file,
                added,
                seconds,
            } => write!(
                f,
                "reloaded {}: serving {added} ({seconds:.2} s)",
                file.display()
            ),
            Reload::Rejected { reason, .. } => write!(f, "{reason}"),
            Reload::Removed { file } => write!(
                f,
                "{} was removed; what it defined stays served until natmo serve restarts",
                file.display()
            ),
        }
    }
}

/// A running watcher; dropping it (or [`Watcher::stop`]) ends its thread.
pub struct Watcher {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Watcher {
    /// Watch `worlds` (world files and folders) and `robots` every `interval`, starting
    /// from `initial` (the snapshot taken before the folders were loaded, so that an edit
    /// made while they loaded is seen). `report` gets every [`Reload`], on the watcher's
    /// thread.
    pub fn start(
        catalog: Arc<Catalog>,
        worlds: Vec<PathBuf>,
        robots: PathBuf,
        interval: Duration,
        initial: Snapshot,
        report: impl Fn(&Reload) + Send + 'static,
    ) -> std::io::Result<Watcher> {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::Builder::new()
            .name("natmo-watch".into())
            .spawn(move || {
                let mut served = initial;
                let mut last = served.clone();
                loop {
                    if sleep_unless_stopped(&s, interval) {
                        return;
                    }
                    let now = Snapshot::take(&worlds, &robots);
                    for (file, h) in &now.0 {
                        let stable = last.0.get(file) == Some(h);
                        if served.0.get(file) != Some(h) && stable {
                            let world = worlds.iter().any(|w| file.starts_with(w));
                            let r = catalog.reload_file(file, world);
                            served.0.insert(file.clone(), *h);
                            report(&r);
                        }
                    }
                    let gone: Vec<PathBuf> = served
                        .0
                        .keys()
                        .filter(|f| !now.0.contains_key(*f))
                        .cloned()
                        .collect();
                    for file in gone {
                        served.0.remove(&file);
                        report(&Reload::Removed { file });
                    }
                    last = now;
                }
            })?;
        Ok(Watcher {
            stop,
            thread: Some(thread),
        })
    }

    /// Stop watching (a reload under way finishes first).
    pub fn stop(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Watcher {
    fn drop(&mut self) {
        self.halt();
    }
}

/// Sleep `d` in short steps; true when asked to stop.
fn sleep_unless_stopped(stop: &AtomicBool, d: Duration) -> bool {
    let step = Duration::from_millis(50);
    let t0 = std::time::Instant::now();
    while t0.elapsed() < d {
        if stop.load(Ordering::Relaxed) {
            return true;
        }
        std::thread::sleep(step.min(d.saturating_sub(t0.elapsed())));
    }
    stop.load(Ordering::Relaxed)
}

//! The service in Rerun: every client's trajectory reconstructed from the `nav` queries it
//! sent (a client names itself in the query's Zenoh attachment), and the query rate and
//! latency as time series, on the `wall_time` timeline.
//!
//! | path | archetype |
//! | --- | --- |
//! | `clients/{client}/{world}/robot` | `Points3D`: the last position it asked about (at most 20 a second, and at shutdown) |
//! | `clients/{client}/{world}/path` | `LineStrips3D`: the positions it asked about so far (points 1e-3 apart, thinned past 5000; redrawn every 0.5 s and at shutdown) |
//! | `service/rate/{kind}` | `Scalars`: queries per second of that key kind, per 250 ms window |
//! | `service/latency_us/p50`, `service/latency_us/max` | `Scalars`: time from receipt to reply |
//! | `service/errors` | `Scalars`: error replies per window |
//!
//! Logging never slows the service down: the serving threads hand each event to a bounded
//! queue (dropping it, and counting the drop, when the logger falls behind) and one thread
//! of its own builds and sends the Rerun data.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant, SystemTime};

use super::{RecordingStream, log, log_static};
use crate::service::{Key, QueryEvent, QueryObserver};

/// The handle the service logs through.
pub struct ServiceLog {
    tx: std::sync::Mutex<Option<SyncSender<QueryEvent>>>,
    thread: std::sync::Mutex<Option<std::thread::JoinHandle<()>>>,
    dropped: std::sync::Arc<AtomicU64>,
}

/// Events queued before the logger drops new ones.
pub const QUEUE: usize = 65_536;

impl ServiceLog {
    /// Start the logger thread on `rec`.
    pub fn start(rec: RecordingStream) -> ServiceLog {
        let (tx, rx) = sync_channel(QUEUE);
        let dropped = std::sync::Arc::new(AtomicU64::new(0));
        let d = dropped.clone();
        let thread = std::thread::Builder::new()
            .name("natmo-rerun".into())
            .spawn(move || run(rec, rx, d))
            .ok();
        ServiceLog {
            tx: std::sync::Mutex::new(Some(tx)),
            thread: std::sync::Mutex::new(thread),
            dropped,
        }
    }

    /// Log what is queued, flush the recording and stop (later events are dropped).
    pub fn shutdown(&self) {
        if let Ok(mut tx) = self.tx.lock() {
            tx.take();
        }
        let t = self.thread.lock().ok().and_then(|mut t| t.take());
        if let Some(t) = t {
            let _ = t.join();
        }
    }

    /// Events dropped because the logger fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl QueryObserver for ServiceLog {
    /// Hand one event to the logger (never blocks).
    fn observe(&self, ev: QueryEvent) {
        let Ok(tx) = self.tx.lock() else { return };
        if let Some(tx) = tx.as_ref()
            && let Err(TrySendError::Full(_)) = tx.try_send(ev)
        {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

fn kind(key: &str) -> &'static str {
    match Key::parse(key) {
        Some(Key::Info) => "info",
        Some(Key::World(_)) => "world",
        Some(Key::Nav(_)) => "nav",
        Some(Key::Arm(_)) => "arm",
        Some(Key::Robot(_)) => "robot",
        Some(Key::Satellite(_)) => "satellite",
        Some(Key::Attitude(_)) => "attitude",
        Some(Key::Plan(..)) => "plan",
        Some(Key::Arena(_)) => "arena",
        Some(Key::LoadWorld(_)) | Some(Key::LoadRobot(_)) => "load",
        None => "other",
    }
}

/// One client's positions in one world.
struct Track {
    entity: String,
    /// Positions at least [`STEP`] apart (the latest always last), thinned to every other
    /// one when [`MAX_PATH`] is reached, so a long session keeps its whole shape.
    path: Vec<[f32; 3]>,
    /// Whether the last point of `path` is provisional (closer than `STEP` to the one before).
    provisional: bool,
    robot_logged: Option<Instant>,
    path_logged: Option<Instant>,
}

const WINDOW: Duration = Duration::from_millis(250);
const MAX_PATH: usize = 5000;
/// The smallest move that adds a point to a path (world units).
const STEP: f32 = 1e-3;
/// The robot is drawn at most this often, its path less often (it is the bigger row).
const ROBOT_EVERY: Duration = Duration::from_millis(50);
const PATH_EVERY: Duration = Duration::from_millis(500);

impl Track {
    fn new(client: &str, world: &str) -> Track {
        Track {
            entity: format!(
                "clients/{}/{}",
                super::world::entity_name(client),
                super::world::entity_name(world)
            ),
            path: Vec::new(),
            provisional: false,
            robot_logged: None,
            path_logged: None,
        }
    }

    fn push(&mut self, p: [f32; 3]) {
        if self.provisional {
            self.path.pop();
        }
        let far = self.path.last().is_none_or(|l| {
            let d2: f32 = (0..3).map(|i| (l[i] - p[i]) * (l[i] - p[i])).sum();
            d2 >= STEP * STEP
        });
        self.path.push(p);
        self.provisional = !far;
        if self.path.len() > MAX_PATH {
            let last = self.path.pop();
            let thinned: Vec<[f32; 3]> = self.path.iter().step_by(2).copied().collect();
            self.path = thinned;
            self.path.extend(last);
        }
    }

    /// Log the robot and the path when their throttle allows (always when `now`).
    fn log(&mut self, rec: &RecordingStream, now: bool) {
        let due =
            |t: Option<Instant>, every: Duration| now || t.is_none_or(|t| t.elapsed() >= every);
        let Some(&p) = self.path.last() else { return };
        if due(self.robot_logged, ROBOT_EVERY) {
            self.robot_logged = Some(Instant::now());
            rec.set_time("wall_time", SystemTime::now());
            log(
                rec,
                &format!("{}/robot", self.entity),
                &rerun::Points3D::new([p]).with_radii([0.08]),
            );
        }
        if due(self.path_logged, PATH_EVERY) {
            self.path_logged = Some(Instant::now());
            rec.set_time("wall_time", SystemTime::now());
            log(
                rec,
                &format!("{}/path", self.entity),
                &rerun::LineStrips3D::new([self.path.clone()]),
            );
        }
    }
}

fn run(rec: RecordingStream, rx: Receiver<QueryEvent>, dropped: std::sync::Arc<AtomicU64>) {
    for k in ["p50", "max"] {
        log_static(
            &rec,
            &format!("service/latency_us/{k}"),
            &rerun::SeriesLines::new().with_names([format!("latency {k} (µs)")]),
        );
    }
    let mut counts: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut lat: Vec<f64> = Vec::new();
    let mut errors = 0usize;
    let mut tracks: HashMap<(String, String), Track> = HashMap::new();
    let mut window_start = Instant::now();
    loop {
        let ev = rx.recv_timeout(WINDOW);
        let disconnected = matches!(ev, Err(std::sync::mpsc::RecvTimeoutError::Disconnected));
        if let Ok(ev) = ev {
            *counts.entry(kind(&ev.key)).or_default() += 1;
            lat.push(ev.latency_us);
            errors += ev.failed as usize;
            if let (Some(client), Some(Key::Nav(world))) = (&ev.client, Key::parse(&ev.key))
                && !ev.failed
                && let Ok(r) =
                    serde_json::from_slice::<crate::service::nav::NavRequest>(&ev.payload)
            {
                let p = [
                    r.q.first().copied().unwrap_or(0.0) as f32,
                    r.q.get(1).copied().unwrap_or(0.0) as f32,
                    r.q.get(2).copied().unwrap_or(0.0) as f32,
                ];
                let tr = tracks
                    .entry((client.clone(), world.to_string()))
                    .or_insert_with(|| Track::new(client, world));
                tr.push(p);
                tr.log(&rec, false);
            }
        }
        if window_start.elapsed() >= WINDOW || disconnected {
            let secs = window_start.elapsed().as_secs_f64();
            rec.set_time("wall_time", SystemTime::now());
            for (k, n) in &counts {
                log(
                    &rec,
                    &format!("service/rate/{k}"),
                    &rerun::Scalars::single(*n as f64 / secs),
                );
            }
            if !lat.is_empty() {
                lat.sort_by(f64::total_cmp);
                log(
                    &rec,
                    "service/latency_us/p50",
                    &rerun::Scalars::single(lat[lat.len() / 2]),
                );
                log(
                    &rec,
                    "service/latency_us/max",
                    &rerun::Scalars::single(lat[lat.len() - 1]),
                );
            }
            log(
                &rec,
                "service/errors",
                &rerun::Scalars::single(errors as f64),
            );
            log(
                &rec,
                "service/dropped",
                &rerun::Scalars::single(dropped.load(Ordering::Relaxed) as f64),
            );
            for v in counts.values_mut() {
                *v = 0;
            }
            lat.clear();
            errors = 0;
            window_start = Instant::now();
        }
        if disconnected {
            // Every client's last position and its whole path, whatever the throttle held back.
            rec.set_time("wall_time", SystemTime::now());
            for tr in tracks.values_mut() {
                tr.log(&rec, true);
            }
            let _ = rec.flush_blocking();
            return;
        }
    }
}

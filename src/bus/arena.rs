//! `natmo arena --connect`: an arena's trials spread over every `natmo serve` alive on the
//! bus, one query (`natmo/arena/{instance}` with `"trial": i`) per trial.
//!
//! Each instance runs trial `i` with the same code, the same seeded start and the same seed
//! as the local arena, so the rows are those of a local run (every column but the wall-clock
//! ones, `time_s` and `first_command_s`). The client checks that: each reply carries the
//! trial's start and the function's gains, and a reply that disagrees with the local world
//! stops the arena with an error naming the instance. A replica that dies mid-arena (its
//! liveliness token goes, or a query gets no answer) has its trial re-sent to the others.

use std::collections::{HashSet, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::sample::SampleKind;

use super::client::{ClientError, reply_error};
use super::{ALIVE, Client};
use crate::arena::{ArenaOptions, Trial};
use crate::service::ErrorKind;
use crate::service::arena::{ArenaReply, ArenaRequest};

/// How a remote arena spreads its trials.
#[derive(Clone, Debug)]
pub struct RemoteOptions {
    /// Queries in flight per instance (default 2).
    pub per_instance: usize,
    /// The longest a trial may take on an instance before it is re-sent (default: 60 s plus
    /// the planners' time limits, per planner).
    pub timeout: Option<Duration>,
}

impl Default for RemoteOptions {
    fn default() -> Self {
        RemoteOptions {
            per_instance: 2,
            timeout: None,
        }
    }
}

/// What the instances did: trials answered by each, and trials re-sent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RemoteStats {
    /// `(instance, trials answered)`, in the order the instances were found.
    pub answered: Vec<(String, usize)>,
    /// Trials sent again because an instance died or did not answer.
    pub resent: usize,
    /// Instances lost during the arena.
    pub lost: Vec<String>,
}

/// Why one query failed.
enum Failure {
    /// The instance is gone or did not answer: send the trial elsewhere.
    Lost(String),
    /// The instance does not serve the world: send the trial elsewhere, not there again.
    NotServed(String),
    /// The request itself is wrong, or an instance runs another function: stop.
    Fatal(String),
}

struct Shared {
    queue: VecDeque<usize>,
    done: Vec<Option<Vec<Trial>>>,
    fatal: Option<String>,
    /// Instances no longer used (dead, or not serving the world).
    out: HashSet<String>,
    stats: RemoteStats,
}

/// Run the arena `o` on the world `world` (its name on the bus) over every instance alive on
/// `client`'s bus. `starts[i]` is trial `i`'s start as computed here (see
/// [`crate::arena::starts`]); `progress` is called with the number of plans after each
/// trial. Returns the rows in the order of a local run.
pub fn run_remote<const D: usize>(
    client: &Client,
    world: &str,
    o: &ArenaOptions,
    starts: &[[f64; D]],
    gains: (f64, f64),
    ro: &RemoteOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Vec<Trial>, RemoteStats), String> {
    let instances = client.alive().map_err(|e| e.to_string())?;
    if instances.is_empty() {
        return Err(format!(
            "--connect: no natmo serve is alive on the bus (no {ALIVE}/* token answered)"
        ));
    }
    let n = starts.len();
    let shared = Arc::new(Mutex::new(Shared {
        queue: (0..n).collect(),
        done: vec![None; n],
        fatal: None,
        out: HashSet::new(),
        stats: RemoteStats {
            answered: instances.iter().map(|i| (i.clone(), 0)).collect(),
            ..Default::default()
        },
    }));
    // Instances whose liveliness token went away: their queries in flight are given up.
    let gone: Arc<Mutex<HashSet<String>>> = Arc::default();
    let watch = {
        let gone = gone.clone();
        client
            .session()
            .liveliness()
            .declare_subscriber(format!("{ALIVE}/*"))
            .callback(move |s| {
                if s.kind() == SampleKind::Delete
                    && let Some(id) = s.key_expr().as_str().rsplit('/').next()
                    && let Ok(mut g) = gone.lock()
                {
                    g.insert(id.to_string());
                }
            })
            .wait()
            .map_err(|e| format!("--connect: cannot watch the liveliness tokens: {e}"))?
    };
    let timeout = ro.timeout.unwrap_or_else(|| {
        Duration::from_secs_f64(o.planners.len() as f64 * (o.stop.time_s + 60.0))
    });
    let base = ArenaRequest {
        world: world.to_string(),
        planners: Some(o.planners.clone()),
        trials: Some(o.trials),
        seed: Some(o.seed),
        time_limit_s: Some(o.stop.time_s),
        a_max: o.limits.acceleration,
        v_max: o.limits.speed,
        trial: None,
        disturb: o.disturb.map(|d| d.to_string()),
        paths: Some(true),
    };
    std::thread::scope(|scope| {
        for inst in &instances {
            for _ in 0..ro.per_instance.max(1) {
                let (shared, gone, base) = (shared.clone(), gone.clone(), base.clone());
                scope.spawn(move || {
                    worker(
                        client, inst, &base, starts, gains, timeout, &shared, &gone, progress,
                    )
                });
            }
        }
    });
    let _ = watch.undeclare().wait();
    let mut s = shared
        .lock()
        .map_err(|_| "--connect: a worker panicked".to_string())?;
    if let Some(e) = s.fatal.take() {
        return Err(e);
    }
    let mut rows = Vec::new();
    for (i, d) in s.done.iter_mut().enumerate() {
        match d.take() {
            Some(r) => rows.extend(r),
            None => {
                return Err(format!(
                    "--connect: trial {i} of {world} was answered by no instance (instances lost: \
                     {})",
                    s.stats.lost.join(", ")
                ));
            }
        }
    }
    Ok((rows, s.stats.clone()))
}

#[allow(clippy::too_many_arguments)]
fn worker<const D: usize>(
    client: &Client,
    inst: &str,
    base: &ArenaRequest,
    starts: &[[f64; D]],
    gains: (f64, f64),
    timeout: Duration,
    shared: &Mutex<Shared>,
    gone: &Mutex<HashSet<String>>,
    progress: &(dyn Fn(usize) + Sync),
) {
    loop {
        let next = {
            let Ok(mut s) = shared.lock() else { return };
            if s.fatal.is_some() || s.out.contains(inst) {
                return;
            }
            if s.done.iter().all(Option::is_some) {
                return;
            }
            // Every instance is out: nobody can answer what is left.
            if s.stats.answered.iter().all(|(i, _)| s.out.contains(i)) {
                let why = format!(
                    "--connect: no instance left to run the trials of {} (lost: {})",
                    base.world,
                    if s.stats.lost.is_empty() {
                        "none; none of them serves it".to_string()
                    } else {
                        s.stats.lost.join(", ")
                    }
                );
                s.fatal.get_or_insert(why);
                return;
            }
            s.queue.pop_front()
        };
        let Some(i) = next else {
            // Trials are in flight elsewhere and may come back if their instance dies.
            std::thread::sleep(Duration::from_millis(20));
            continue;
        };
        let req = ArenaRequest {
            trial: Some(i),
            ..base.clone()
        };
        let got = ask(client, inst, &req, timeout, gone)
            .and_then(|r| check(r, inst, i, starts, gains, base.planners.as_deref()));
        let Ok(mut s) = shared.lock() else { return };
        match got {
            Ok(rows) => {
                let plans = rows.len();
                s.done[i] = Some(rows);
                if let Some(a) = s.stats.answered.iter_mut().find(|(n, _)| n == inst) {
                    a.1 += 1;
                }
                drop(s);
                progress(plans);
            }
            Err(Failure::Lost(why)) => {
                tracing::warn!("instance {inst} lost on trial {i} ({why}): re-sent");
                eprintln!("natmo arena: instance {inst} lost on trial {i} ({why}); re-sent");
                s.queue.push_back(i);
                s.stats.resent += 1;
                if s.out.insert(inst.to_string()) {
                    s.stats.lost.push(inst.to_string());
                }
                return;
            }
            Err(Failure::NotServed(why)) => {
                eprintln!("natmo arena: instance {inst}: {why}; its trials go to the others");
                s.queue.push_back(i);
                s.out.insert(inst.to_string());
                return;
            }
            Err(Failure::Fatal(why)) => {
                s.fatal.get_or_insert(why);
                return;
            }
        }
    }
}

/// One query to one instance, given up when its liveliness token goes.
fn ask(
    client: &Client,
    inst: &str,
    req: &ArenaRequest,
    timeout: Duration,
    gone: &Mutex<HashSet<String>>,
) -> Result<ArenaReply, Failure> {
    let key = format!("natmo/arena/{inst}");
    let body = serde_json::to_vec(req).map_err(|e| Failure::Fatal(format!("{key}: {e}")))?;
    let replies = client
        .session()
        .get(&key)
        .payload(body)
        .encoding(Encoding::APPLICATION_JSON)
        .timeout(timeout)
        .wait()
        .map_err(|e| Failure::Lost(format!("{key}: {e}")))?;
    let t0 = Instant::now();
    loop {
        match replies.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(r)) => {
                return match r.result() {
                    Ok(sample) => {
                        serde_json::from_slice::<ArenaReply>(&sample.payload().to_bytes())
                            .map_err(|e| Failure::Fatal(format!("{key}: unexpected reply: {e}")))
                    }
                    Err(e) => Err(match reply_error(&key, &e.payload().to_bytes()) {
                        ClientError::Service(se) if se.kind == ErrorKind::NotFound => {
                            Failure::NotServed(se.error)
                        }
                        ClientError::Service(se) => {
                            Failure::Fatal(format!("{key}: {}: {}", se.kind.name(), se.error))
                        }
                        // Zenoh's own error (a timeout): the instance did not answer.
                        e => Failure::Lost(e.to_string()),
                    }),
                };
            }
            Ok(None) => {
                if gone.lock().is_ok_and(|g| g.contains(inst)) {
                    return Err(Failure::Lost("its liveliness token went away".into()));
                }
                if t0.elapsed() > timeout + Duration::from_secs(5) {
                    return Err(Failure::Lost(format!("no answer within {timeout:?}")));
                }
            }
            Err(_) => return Err(Failure::Lost("no reply".into())),
        }
    }
}

/// A reply's rows, once it is shown to be trial `i` of the same arena.
fn check<const D: usize>(
    r: ArenaReply,
    inst: &str,
    i: usize,
    starts: &[[f64; D]],
    gains: (f64, f64),
    planners: Option<&[String]>,
) -> Result<Vec<Trial>, Failure> {
    let here = starts.get(i).map(|s| s.to_vec());
    if r.starts.first() != here.as_ref() {
        return Err(Failure::Fatal(format!(
            "--connect: instance {inst} starts trial {i} of {} at {:?}, this arena at {:?}: it \
             serves another world or tuning under that name (serve the same file with the same \
             tuning)",
            r.world,
            r.starts.first(),
            here
        )));
    }
    if (r.kp, r.kd) != gains {
        return Err(Failure::Fatal(format!(
            "--connect: instance {inst} tunes {} to K_p = {}, K_d = {}, this arena to K_p = {}, \
             K_d = {}: serve the same file with the same tuning",
            r.world, r.kp, r.kd, gains.0, gains.1
        )));
    }
    let want = planners.map_or(0, <[String]>::len);
    if r.rows.len() != want {
        return Err(Failure::Fatal(format!(
            "--connect: instance {inst} answered trial {i} with {} rows, not {want}",
            r.rows.len()
        )));
    }
    let mut rows = r.rows;
    if let Some(p) = r.paths {
        for (row, path) in rows.iter_mut().zip(p) {
            row.path = path;
        }
    }
    Ok(rows)
}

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
use crate::service::arena::{ArenaReply, ArenaRequest};
use crate::service::{ErrorKind, ServiceError};

/// Why a remote arena stops; one line, naming the instance when one is to blame.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RemoteArenaError {
    /// The instances alive cannot be listed.
    #[error(transparent)]
    Client(#[from] ClientError),
    /// No instance is alive.
    #[error("--connect: no natmo serve is alive on the bus (no {ALIVE}/* token answered)")]
    NoInstance,
    /// The liveliness tokens cannot be watched (Zenoh's reason).
    #[error("--connect: cannot watch the liveliness tokens: {0}")]
    Watch(String),
    /// A worker thread panicked.
    #[error("--connect: a worker panicked")]
    Panicked,
    /// Every instance is lost or does not serve the world.
    #[error(
        "--connect: no instance left to run the trials of {world} (lost: {})",
        if lost.is_empty() { "none; none of them serves it".to_string() } else { lost.join(", ") }
    )]
    NoneLeft {
        /// The world.
        world: String,
        /// The instances lost.
        lost: Vec<String>,
    },
    /// A trial no instance answered.
    #[error(
        "--connect: trial {trial} of {world} was answered by no instance (instances lost: {})",
        lost.join(", ")
    )]
    Unanswered {
        /// The trial.
        trial: usize,
        /// The world.
        world: String,
        /// The instances lost.
        lost: Vec<String>,
    },
    /// The request cannot be encoded.
    #[error("{key}: {error}")]
    Request {
        /// The key.
        key: String,
        /// serde's reason.
        error: String,
    },
    /// A reply that is not an arena reply.
    #[error("{key}: unexpected reply: {error}")]
    Reply {
        /// The key.
        key: String,
        /// serde's reason.
        error: String,
    },
    /// An instance refused the trial (other than by not serving the world).
    #[error("{key}: {}: {}", error.kind.name(), error.error)]
    Refused {
        /// The key.
        key: String,
        /// The instance's error.
        error: ServiceError,
    },
    /// An instance starts the trial elsewhere: another world or tuning under that name.
    #[error(
        "--connect: instance {instance} starts trial {trial} of {world} at {theirs:?}, this arena \
         at {ours:?}: it serves another world or tuning under that name (serve the same file \
         with the same tuning)"
    )]
    OtherStart {
        /// The instance.
        instance: String,
        /// The trial.
        trial: usize,
        /// The world, as the instance names it.
        world: String,
        /// The instance's start.
        theirs: Option<Vec<f64>>,
        /// This arena's.
        ours: Option<Vec<f64>>,
    },
    /// An instance tunes the world to other gains.
    #[error(
        "--connect: instance {instance} tunes {world} to K_p = {}, K_d = {}, this arena to K_p = \
         {}, K_d = {}: serve the same file with the same tuning",
        theirs.0, theirs.1, ours.0, ours.1
    )]
    OtherGains {
        /// The instance.
        instance: String,
        /// The world, as the instance names it.
        world: String,
        /// The instance's `(K_p, K_d)`.
        theirs: (f64, f64),
        /// This arena's.
        ours: (f64, f64),
    },
    /// An instance answered with another number of rows than planners.
    #[error("--connect: instance {instance} answered trial {trial} with {rows} rows, not {want}")]
    Rows {
        /// The instance.
        instance: String,
        /// The trial.
        trial: usize,
        /// Rows answered.
        rows: usize,
        /// Planners asked for.
        want: usize,
    },
}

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
    Fatal(RemoteArenaError),
}

struct Shared {
    queue: VecDeque<usize>,
    done: Vec<Option<Vec<Trial>>>,
    fatal: Option<RemoteArenaError>,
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
) -> Result<(Vec<Trial>, RemoteStats), RemoteArenaError> {
    let instances = client.alive()?;
    if instances.is_empty() {
        return Err(RemoteArenaError::NoInstance);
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
            .map_err(|e| RemoteArenaError::Watch(e.to_string()))?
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
    let mut s = shared.lock().map_err(|_| RemoteArenaError::Panicked)?;
    if let Some(e) = s.fatal.take() {
        return Err(e);
    }
    let mut rows = Vec::new();
    for (i, d) in s.done.iter_mut().enumerate() {
        match d.take() {
            Some(r) => rows.extend(r),
            None => {
                return Err(RemoteArenaError::Unanswered {
                    trial: i,
                    world: world.to_string(),
                    lost: s.stats.lost.clone(),
                });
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
                let why = RemoteArenaError::NoneLeft {
                    world: base.world.clone(),
                    lost: s.stats.lost.clone(),
                };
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
    let body = serde_json::to_vec(req).map_err(|e| {
        Failure::Fatal(RemoteArenaError::Request {
            key: key.clone(),
            error: e.to_string(),
        })
    })?;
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
                    Ok(sample) => serde_json::from_slice::<ArenaReply>(
                        &sample.payload().to_bytes(),
                    )
                    .map_err(|e| {
                        Failure::Fatal(RemoteArenaError::Reply {
                            key: key.clone(),
                            error: e.to_string(),
                        })
                    }),
                    Err(e) => Err(match reply_error(&key, &e.payload().to_bytes()) {
                        ClientError::Service(se) if se.kind == ErrorKind::NotFound => {
                            Failure::NotServed(se.error)
                        }
                        ClientError::Service(se) => Failure::Fatal(RemoteArenaError::Refused {
                            key: key.clone(),
                            error: se,
                        }),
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
        return Err(Failure::Fatal(RemoteArenaError::OtherStart {
            instance: inst.to_string(),
            trial: i,
            world: r.world,
            theirs: r.starts.first().cloned(),
            ours: here,
        }));
    }
    if (r.kp, r.kd) != gains {
        return Err(Failure::Fatal(RemoteArenaError::OtherGains {
            instance: inst.to_string(),
            world: r.world,
            theirs: (r.kp, r.kd),
            ours: gains,
        }));
    }
    let want = planners.map_or(0, <[String]>::len);
    if r.rows.len() != want {
        return Err(Failure::Fatal(RemoteArenaError::Rows {
            instance: inst.to_string(),
            trial: i,
            rows: r.rows.len(),
            want,
        }));
    }
    let mut rows = r.rows;
    if let Some(p) = r.paths {
        for (row, path) in rows.iter_mut().zip(p) {
            row.path = path;
        }
    }
    Ok(rows)
}

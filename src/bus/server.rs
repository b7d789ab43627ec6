//! `natmo serve`: a [`Catalog`] on Zenoh.
//!
//! Threads: a single evaluation (`nav`, `arm`, `attitude`; about a microsecond) is answered
//! in Zenoh's callback; batches, reports and everything else go to a worker pool, and the
//! requests that may take seconds (a new goal's tuning, a load) to threads of their own, so
//! that no callback ever waits.
//!
//! Every served name gets its own *complete* queryables (`natmo/nav/me570`,
//! `natmo/world/me570`, ...), so that with several instances behind a router a query reaches
//! exactly one instance that serves the name (Zenoh's default `BestMatching` target) and the
//! client gets one reply. Non-complete wildcard queryables (`natmo/nav/*`, ...) answer names
//! nobody serves with `not_found`, and take the loads, which therefore reach every instance:
//! replicas load the same world. The liveliness token `natmo/@alive/{instance}` says the
//! instance is up, and one token `natmo/@serves/{kind}/{name}/{instance}` per name says what
//! it serves.
//!
//! Zenoh routes a query region by region: a router's own session is a region of its own, so
//! a `natmo serve --mode router` gets every query for `natmo/nav/me570` in its wildcard even
//! while a peer behind it serves the name with a complete queryable. A wildcard therefore
//! answers `not_found` only for a name that no other instance's `natmo/@serves` token
//! names (it reads them with a liveliness subscriber); otherwise it stays silent, and the
//! instance that serves the name gives the one reply.

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::query::{Query, Queryable};
use zenoh::sample::{Sample, SampleKind};
use zenoh::session::Session;

use super::{ALIVE, BusError, SERVES, err};
use crate::service::{Added, Catalog, Key, QueryEvent, QueryObserver};

/// The key of the raw echo queryable declared for benchmarks (`natmo serve --echo`).
pub const ECHO: &str = "natmo/bench/echo";

type Job = Box<dyn FnOnce() + Send>;

/// Plain threads for the requests that may take seconds (tuning a new goal, loading a world).
/// Not rayon workers: such a request may wait on another one (two requests for the same new
/// goal wait for one tuning), and a rayon worker that waits can be handed, by work stealing,
/// the very job it waits for.
struct SlowPool {
    tx: Mutex<std::sync::mpsc::Sender<Job>>,
}

impl SlowPool {
    fn new(threads: usize) -> Result<SlowPool, BusError> {
        let (tx, rx) = std::sync::mpsc::channel::<Job>();
        let rx = Arc::new(Mutex::new(rx));
        for i in 0..threads {
            let rx = rx.clone();
            std::thread::Builder::new()
                .name(format!("natmo-slow-{i}"))
                .spawn(move || {
                    loop {
                        let job = match rx.lock() {
                            Ok(r) => r.recv(),
                            Err(_) => return,
                        };
                        match job {
                            Ok(j) => j(),
                            Err(_) => return,
                        }
                    }
                })
                .map_err(|e| err("cannot start a worker thread", e))?;
        }
        Ok(SlowPool { tx: Mutex::new(tx) })
    }

    fn spawn(&self, job: Job) {
        if let Ok(tx) = self.tx.lock() {
            let _ = tx.send(job);
        }
    }
}

struct Inner {
    catalog: Arc<Catalog>,
    session: Session,
    instance: String,
    /// Evaluations (`nav`, `arm`, `attitude`, ...): a pool of their own, so that tuning a
    /// new goal or loading a world never delays them.
    fast: rayon::ThreadPool,
    /// Tuning and loading (which run their own parallel loops on rayon's global pool).
    slow: SlowPool,
    declared: Mutex<HashSet<String>>,
    /// Keys whose own queryable is declared and routing (a subset of `declared`, filled once
    /// the declaration returns): the wildcards leave these keys to it.
    live: Mutex<HashSet<String>>,
    queryables: Mutex<Vec<Queryable<()>>>,
    /// The names this instance serves (`world/me570`, `robot/rr`, ...), each with its
    /// `natmo/@serves` token.
    mine: Mutex<HashSet<String>>,
    tokens: Mutex<Vec<LivelinessToken>>,
    /// The names other instances serve, from their `natmo/@serves` tokens: name → instances.
    elsewhere: Mutex<HashMap<String, HashSet<String>>>,
    served: AtomicU64,
    failed: AtomicU64,
    limited: AtomicU64,
    limiter: crate::service::limit::RateLimiter,
    observer: Option<Arc<dyn QueryObserver>>,
}

/// A running service; [`Server::close`] undeclares everything and closes the session.
pub struct Server {
    inner: Arc<Inner>,
    token: Option<LivelinessToken>,
    watch: Option<Subscriber<()>>,
}

/// The name a serving key is about, as its `natmo/@serves` token spells it: `world/{w}` for
/// the world, nav and plan keys, `robot/{r}` for robot and arm, `satellite/{s}` for satellite
/// and attitude; `None` for the keys every instance answers (info, arena, loads).
fn served_name(key: &Key) -> Option<String> {
    match *key {
        Key::World(w) | Key::Nav(w) | Key::Plan(_, w) => Some(format!("world/{w}")),
        Key::Robot(r) | Key::Arm(r) => Some(format!("robot/{r}")),
        Key::Satellite(s) | Key::Attitude(s) => Some(format!("satellite/{s}")),
        _ => None,
    }
}

/// Counters of a running service.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServerStats {
    /// Replies sent.
    pub served: u64,
    /// Of which errors.
    pub failed: u64,
    /// Of which refusals by the rate limit.
    pub limited: u64,
}

/// Replies carry the instance that answered as their attachment.
fn reply(
    query: &Query,
    result: &Result<Vec<u8>, crate::service::ServiceError>,
    instance: &str,
) -> bool {
    let ok = match result {
        Ok(bytes) => query
            .reply(query.key_expr().clone(), bytes.as_slice())
            .encoding(Encoding::APPLICATION_JSON)
            .attachment(instance.as_bytes())
            .wait()
            .is_ok(),
        Err(e) => query
            .reply_err(e.to_bytes())
            .encoding(Encoding::APPLICATION_JSON)
            .wait()
            .is_ok(),
    };
    if !ok {
        // The querier is gone (timed out, disconnected): nothing to do.
        tracing::debug!("reply to {} not delivered", query.key_expr());
    }
    ok
}

impl Inner {
    /// Answer a query; `fallback` for the wildcard queryables, which leave a key that has a
    /// queryable of its own to that one (Zenoh hands a query to every matching queryable of
    /// the session).
    fn handle(self: &Arc<Self>, query: Query, fallback: bool) {
        let t0 = std::time::Instant::now();
        let key = query.key_expr().as_str().to_string();
        let parsed = Key::parse(&key);
        if fallback {
            if self.live.lock().map(|d| d.contains(&key)).unwrap_or(false) {
                return;
            }
            // Dropping the query unanswered tells Zenoh this queryable is done with it; the
            // instance that serves the name answers.
            if let Some(name) = parsed.as_ref().and_then(served_name)
                && self.served_elsewhere(&name)
            {
                return;
            }
        }
        let client = query
            .attachment()
            .and_then(|a| a.try_to_string().ok().map(|s| s.into_owned()));
        if let Err(e) = self.limiter.admit(client.as_deref(), &key, t0) {
            self.served.fetch_add(1, Ordering::Relaxed);
            self.failed.fetch_add(1, Ordering::Relaxed);
            self.limited.fetch_add(1, Ordering::Relaxed);
            reply(&query, &Err(e), &self.instance);
            return;
        }
        let payload = query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .unwrap_or_default();
        let slow = parsed.is_some_and(|k| k.is_slow(&payload));
        let quick = parsed.is_some_and(|k| k.is_quick(&payload));
        let arena = matches!(parsed, Some(Key::Arena(_)));
        let me = self.clone();
        let job = move || {
            let h = me.catalog.handle(&key, &payload, Some(&me.instance));
            // A load's keys are declared before its reply goes out, so a client that reads
            // the reply finds them served (a query sent earlier is answered by a wildcard).
            if let Some(a) = &h.added
                && let Err(e) = me.declare_added(a)
            {
                tracing::warn!("{e}");
            }
            if h.reply.is_err() {
                me.failed.fetch_add(1, Ordering::Relaxed);
            }
            me.served.fetch_add(1, Ordering::Relaxed);
            reply(&query, &h.reply, &me.instance);
            if arena {
                // An arena's trials take seconds: say each one (NATMO_LOG=natmo=info).
                tracing::info!(
                    "{key}: answered in {:.3} s{}",
                    t0.elapsed().as_secs_f64(),
                    if h.reply.is_err() { " (error)" } else { "" }
                );
            }
            if let Some(o) = &me.observer {
                o.observe(QueryEvent {
                    client,
                    key,
                    payload,
                    failed: h.reply.is_err(),
                    latency_us: t0.elapsed().as_secs_f64() * 1e6,
                });
            }
            drop(query);
        };
        if quick {
            // A single evaluation costs about a microsecond; handing it to another thread
            // costs tens (measured by `natmo bench bus`): answer it here.
            job();
        } else if slow {
            self.slow.spawn(Box::new(job));
        } else {
            self.fast.spawn(job);
        }
    }

    /// Declare a queryable: `complete` for a name this instance serves; `fallback` for the
    /// wildcards.
    fn declare(
        self: &Arc<Self>,
        key: &str,
        complete: bool,
        fallback: bool,
    ) -> Result<(), BusError> {
        if !self
            .declared
            .lock()
            .map_err(|_| BusError("poisoned".into()))?
            .insert(key.to_string())
        {
            return Ok(());
        }
        let me = Arc::downgrade(self);
        let q = self
            .session
            .declare_queryable(key.to_string())
            .complete(complete)
            .callback(move |query: Query| {
                if let Some(me) = me.upgrade() {
                    me.handle(query, fallback);
                }
            })
            .wait()
            .map_err(|e| err(&format!("cannot declare {key}"), e))?;
        self.queryables
            .lock()
            .map_err(|_| BusError("poisoned".into()))?
            .push(q);
        // Only now may the wildcards step aside: until here a query for `key` reaches them
        // alone, and they answer it.
        self.live
            .lock()
            .map_err(|_| BusError("poisoned".into()))?
            .insert(key.to_string());
        Ok(())
    }

    /// Whether another instance's `natmo/@serves` token names `name` (`world/me570`) while
    /// this instance does not serve it.
    fn served_elsewhere(&self, name: &str) -> bool {
        if self.mine.lock().map(|m| m.contains(name)).unwrap_or(false) {
            return false;
        }
        self.elsewhere
            .lock()
            .map(|e| e.get(name).is_some_and(|i| !i.is_empty()))
            .unwrap_or(false)
    }

    /// A `natmo/@serves/{kind}/{name}/{instance}` token appeared or went.
    fn note_token(&self, sample: &Sample) {
        let Some((name, instance)) = sample
            .key_expr()
            .as_str()
            .strip_prefix(SERVES)
            .and_then(|r| r.strip_prefix('/'))
            .and_then(|r| r.rsplit_once('/'))
        else {
            return;
        };
        if instance == self.instance {
            return;
        }
        if let Ok(mut e) = self.elsewhere.lock() {
            match sample.kind() {
                SampleKind::Put => {
                    e.entry(name.to_string())
                        .or_default()
                        .insert(instance.to_string());
                }
                SampleKind::Delete => {
                    if let Some(i) = e.get_mut(name) {
                        i.remove(instance);
                        if i.is_empty() {
                            e.remove(name);
                        }
                    }
                }
            }
        }
    }

    /// Say on the bus that this instance serves `name` (`world/me570`): declared once its
    /// queryables are live, so that another instance's wildcard steps aside only for a name
    /// that is answered.
    fn declare_serves(self: &Arc<Self>, name: &str) -> Result<(), BusError> {
        if !self
            .mine
            .lock()
            .map_err(|_| BusError("poisoned".into()))?
            .insert(name.to_string())
        {
            return Ok(());
        }
        let key = format!("{SERVES}/{name}/{}", self.instance);
        let t = self
            .session
            .liveliness()
            .declare_token(key.clone())
            .wait()
            .map_err(|e| err(&format!("cannot declare the liveliness token {key}"), e))?;
        self.tokens
            .lock()
            .map_err(|_| BusError("poisoned".into()))?
            .push(t);
        Ok(())
    }

    fn declare_world(self: &Arc<Self>, name: &str) -> Result<(), BusError> {
        self.declare(&format!("natmo/world/{name}"), true, false)?;
        for p in crate::planner::all_names() {
            self.declare(&format!("natmo/plan/{p}/{name}"), true, false)?;
        }
        self.declare(&format!("natmo/nav/{name}"), true, false)?;
        self.declare_serves(&format!("world/{name}"))
    }

    fn declare_robot(self: &Arc<Self>, name: &str) -> Result<(), BusError> {
        self.declare(&format!("natmo/robot/{name}"), true, false)?;
        self.declare(&format!("natmo/arm/{name}"), true, false)?;
        self.declare_serves(&format!("robot/{name}"))
    }

    fn declare_satellite(self: &Arc<Self>, name: &str) -> Result<(), BusError> {
        self.declare(&format!("natmo/satellite/{name}"), true, false)?;
        self.declare(&format!("natmo/attitude/{name}"), true, false)?;
        self.declare_serves(&format!("satellite/{name}"))
    }

    fn declare_added(self: &Arc<Self>, a: &Added) -> Result<(), BusError> {
        match a {
            Added::World(n) => self.declare_world(n),
            Added::Robot(n) => self.declare_robot(n),
            Added::Satellite(n) => self.declare_satellite(n),
        }
    }
}

impl Server {
    /// Open a session with `config`, declare every key of the catalog (and, with `echo`, the
    /// raw echo of [`ECHO`]) and the liveliness token. Returns once everything is declared.
    pub async fn start(
        catalog: Arc<Catalog>,
        config: zenoh::Config,
        echo: bool,
    ) -> Result<Server, BusError> {
        Self::start_observed(catalog, config, echo, None).await
    }

    /// [`Server::start`], reporting every answered request to `observer`.
    pub async fn start_observed(
        catalog: Arc<Catalog>,
        config: zenoh::Config,
        echo: bool,
        observer: Option<Arc<dyn QueryObserver>>,
    ) -> Result<Server, BusError> {
        let session = Self::open(config).await?;
        Self::start_on(catalog, session, echo, observer).await
    }

    /// Open the Zenoh session of a service: binds the `listen` endpoints and starts the
    /// `connect` ones, so a bad endpoint (an unknown protocol, a port in use) is refused
    /// here, before anything is certified. The session declares nothing until
    /// [`Server::start_on`].
    pub async fn open(config: zenoh::Config) -> Result<Session, BusError> {
        zenoh::open(config)
            .await
            .map_err(|e| err("cannot open the Zenoh session", e))
    }

    /// [`Server::start_observed`] on a session opened by [`Server::open`]: declare every
    /// key of the catalog, the `natmo/@serves` tokens and the liveliness token.
    pub async fn start_on(
        catalog: Arc<Catalog>,
        session: Session,
        echo: bool,
        observer: Option<Arc<dyn QueryObserver>>,
    ) -> Result<Server, BusError> {
        let instance = session.zid().to_string();
        let threads = std::thread::available_parallelism()
            .map_or(2, |n| n.get())
            .max(2);
        let fast = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("natmo-serve-{i}"))
            .build()
            .map_err(|e| err("cannot start the worker pool", e))?;
        let inner = Arc::new(Inner {
            catalog: catalog.clone(),
            session: session.clone(),
            instance: instance.clone(),
            fast,
            slow: SlowPool::new(threads)?,
            declared: Mutex::new(HashSet::new()),
            live: Mutex::new(HashSet::new()),
            queryables: Mutex::new(Vec::new()),
            mine: Mutex::new(HashSet::new()),
            tokens: Mutex::new(Vec::new()),
            elsewhere: Mutex::new(HashMap::new()),
            served: AtomicU64::new(0),
            failed: AtomicU64::new(0),
            limited: AtomicU64::new(0),
            limiter: crate::service::limit::RateLimiter::new(catalog.options().rate_limit),
            observer,
        });
        // What the others serve, before the wildcards answer anything (with the tokens alive
        // now, then every change).
        let me = Arc::downgrade(&inner);
        let watch = session
            .liveliness()
            .declare_subscriber(format!("{SERVES}/**"))
            .history(true)
            .callback(move |s: Sample| {
                if let Some(me) = me.upgrade() {
                    me.note_token(&s);
                }
            })
            .await
            .map_err(|e| err("cannot watch the natmo/@serves tokens", e))?;
        let (worlds, robots, satellites) = catalog.names();
        for w in &worlds {
            inner.declare_world(w)?;
        }
        for r in &robots {
            inner.declare_robot(r)?;
        }
        for s in &satellites {
            inner.declare_satellite(s)?;
        }
        inner.declare("natmo/info", false, false)?;
        // One instance answers `natmo/arena`; `natmo/arena/{instance}` reaches this one.
        inner.declare("natmo/arena", true, false)?;
        inner.declare(&format!("natmo/arena/{instance}"), true, false)?;
        for k in [
            "natmo/world/*",
            "natmo/nav/*",
            "natmo/robot/*",
            "natmo/arm/*",
            "natmo/satellite/*",
            "natmo/attitude/*",
            "natmo/plan/*/*",
            "natmo/load/world/*",
            "natmo/load/robot/*",
        ] {
            inner.declare(k, false, true)?;
        }
        if echo {
            let q = session
                .declare_queryable(ECHO)
                .callback(|query: Query| {
                    let p = query
                        .payload()
                        .map(|p| p.to_bytes().into_owned())
                        .unwrap_or_default();
                    let _ = query
                        .reply(query.key_expr().clone(), p)
                        .encoding(Encoding::APPLICATION_JSON)
                        .wait();
                })
                .await
                .map_err(|e| err("cannot declare the echo", e))?;
            inner
                .queryables
                .lock()
                .map_err(|_| BusError("poisoned".into()))?
                .push(q);
        }
        let token = session
            .liveliness()
            .declare_token(format!("{ALIVE}/{instance}"))
            .await
            .map_err(|e| err("cannot declare the liveliness token", e))?;
        Ok(Server {
            inner,
            token: Some(token),
            watch: Some(watch),
        })
    }

    /// A function that declares the keys of something added to the catalog after start
    /// (a file of the watched folders, see [`crate::service::watch`]); it does nothing once
    /// the server is closed.
    pub fn declarer(&self) -> impl Fn(&Added) + Send + Sync + 'static {
        let me = Arc::downgrade(&self.inner);
        move |a: &Added| {
            if let Some(me) = me.upgrade()
                && let Err(e) = me.declare_added(a)
            {
                tracing::warn!("{e}");
            }
        }
    }

    /// This instance's id (the Zenoh session id).
    pub fn instance(&self) -> &str {
        &self.inner.instance
    }

    /// The Zenoh session (for declaring more, e.g. in examples).
    pub fn session(&self) -> &Session {
        &self.inner.session
    }

    /// The catalog served.
    pub fn catalog(&self) -> &Arc<Catalog> {
        &self.inner.catalog
    }

    /// Replies sent so far.
    pub fn stats(&self) -> ServerStats {
        ServerStats {
            served: self.inner.served.load(Ordering::Relaxed),
            failed: self.inner.failed.load(Ordering::Relaxed),
            limited: self.inner.limited.load(Ordering::Relaxed),
        }
    }

    /// Undeclare the tokens and every queryable, then close the session.
    pub async fn close(mut self) -> Result<(), BusError> {
        if let Some(t) = self.token.take() {
            t.undeclare()
                .await
                .map_err(|e| err("cannot undeclare the liveliness token", e))?;
        }
        let tokens: Vec<LivelinessToken> = self
            .inner
            .tokens
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default();
        for t in tokens {
            let _ = t.undeclare().await;
        }
        if let Some(w) = self.watch.take() {
            let _ = w.undeclare().await;
        }
        let qs: Vec<Queryable<()>> = self
            .inner
            .queryables
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default();
        for q in qs {
            let _ = q.undeclare().await;
        }
        self.inner
            .session
            .close()
            .await
            .map_err(|e| err("cannot close the Zenoh session", e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serving_keys_name_what_they_serve_and_the_others_name_nothing() {
        for (key, want) in [
            ("natmo/world/me570", Some("world/me570")),
            ("natmo/nav/me570", Some("world/me570")),
            ("natmo/plan/astar/me570", Some("world/me570")),
            ("natmo/plan/bogus/me570", Some("world/me570")),
            ("natmo/robot/rr", Some("robot/rr")),
            ("natmo/arm/rr", Some("robot/rr")),
            ("natmo/satellite/lee2010", Some("satellite/lee2010")),
            ("natmo/attitude/lee2010", Some("satellite/lee2010")),
            // Every instance answers these: a load reaches every replica.
            ("natmo/load/world/me570", None),
            ("natmo/load/robot/rr", None),
            ("natmo/info", None),
            ("natmo/arena", None),
        ] {
            let k = Key::parse(key).unwrap();
            assert_eq!(served_name(&k).as_deref(), want, "{key}");
        }
    }
}

//! Helpers shared by the tests: running the `natmo` binary ([`natmo`]), a real service on
//! loopback, real clients, timeouts on every step.
#![allow(dead_code)]

pub mod cluster;
pub mod run;

pub use run::{Run, natmo, python, run};

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use natmo::bus::{BusConfig, Client, Mode, Server};
use natmo::certify::cache::CertCache;
use natmo::certify::{Tuned, TuningOptions};
use natmo::service::{Catalog, CatalogOptions};
use natmo::world::World;

/// The repository.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A certificate cache shared by the tests (so a world is tuned once per test run).
pub fn cache_dir() -> PathBuf {
    root().join("target").join("test-cache")
}

/// A free TCP port on loopback ([`natmo::bus::free_port`]).
pub fn free_port() -> u16 {
    natmo::bus::free_port().expect("a free port on 127.0.0.1")
}

/// Poll `f` every 100 ms until it says `true`, and return the value it gave with it; fail
/// after `limit` with `what` and the last value.
pub fn wait_until<T: std::fmt::Debug>(
    what: &str,
    limit: Duration,
    mut f: impl FnMut() -> (bool, T),
) -> T {
    let t0 = Instant::now();
    loop {
        let (ok, v) = f();
        if ok {
            return v;
        }
        assert!(
            t0.elapsed() < limit,
            "{what}: not within {limit:?} (last: {v:?})"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `tune(w, &TuningOptions::default(), ..)` through the test cache, keyed by the world's full
/// description (its `Debug` form, transform included): the tests that need the same certified
/// world share one tuning per test run, and concurrent requests for it wait for the first.
pub fn tuned<const D: usize>(w: &World<D>) -> Tuned<D> {
    static LOCKS: OnceLock<Mutex<HashMap<String, Arc<Mutex<()>>>>> = OnceLock::new();
    let text = format!("{w:?}");
    let lock = LOCKS
        .get_or_init(Default::default)
        .lock()
        .unwrap()
        .entry(text.clone())
        .or_default()
        .clone();
    let _held = lock.lock().unwrap_or_else(|e| e.into_inner());
    let cache = CertCache::new(Some(cache_dir()));
    cache
        .tune(w, &text, &TuningOptions::default(), &mut |_| {})
        .0
}

/// The bundled worlds and robots, certified (or from the test cache). Calls are serialised,
/// so on a fresh clone the first one tunes and fills the cache and the others read it.
pub fn bundled_catalog(allow_load: bool) -> Arc<Catalog> {
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
    let _held = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let c = Catalog::new(CatalogOptions {
        allow_load,
        cache: CertCache::new(Some(cache_dir())),
        ..Default::default()
    });
    let r = c.load_folders(&root().join("worlds"), &root().join("robots"), &|_| {});
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    assert_eq!(r.worlds.len(), 7);
    Arc::new(c)
}

/// Certify the bundled worlds into the test cache before a `natmo serve` or `natmo demo`
/// process starts, so that processes started together read it instead of each tuning.
pub fn warm_bundled_cache() {
    bundled_catalog(false);
}

/// Run `f` on a blocking thread, failing the test after `secs`.
pub async fn blocking<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    tokio::time::timeout(Duration::from_secs(secs), tokio::task::spawn_blocking(f))
        .await
        .expect("step timed out")
        .expect("step panicked")
}

/// Await `f`, failing the test after `secs`.
pub async fn within<T>(secs: u64, f: impl std::future::Future<Output = T>) -> T {
    tokio::time::timeout(Duration::from_secs(secs), f)
        .await
        .expect("step timed out")
}

/// A service on a fresh loopback port.
pub async fn serve(catalog: Arc<Catalog>) -> (Server, String) {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let cfg = BusConfig {
        mode: Some(Mode::Peer),
        listen: vec![endpoint.clone()],
        ..Default::default()
    }
    .zenoh(&[])
    .unwrap();
    let server = within(30, Server::start(catalog, cfg, true)).await.unwrap();
    (server, endpoint)
}

/// A client of `endpoint`, opened on a blocking thread.
pub async fn client(endpoint: &str) -> Client {
    let e = endpoint.to_string();
    blocking(30, move || Client::connect(&e).unwrap()).await
}

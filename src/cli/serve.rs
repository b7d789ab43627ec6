//! `natmo serve` (the service) and `natmo query KEY [PAYLOAD]` (a command-line client).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use clap::{Args, ValueEnum};

use super::{CliError, TuneArgs};
use natmo::bus::{BusConfig, Client, ClientError, Mode, Server};
use natmo::certify::cache::{CertCache, Source};
use natmo::service::{Catalog, CatalogOptions};

/// Zenoh's session mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// A peer.
    Peer,
    /// A router that other sessions connect through.
    Router,
    /// A client of a router.
    Client,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::Peer => Mode::Peer,
            ModeArg::Router => Mode::Router,
            ModeArg::Client => Mode::Client,
        }
    }
}

/// Where the session listens and connects (shared by `serve` and the clients).
#[derive(Args, Debug, Clone)]
pub struct BusArgs {
    /// Listen on this Zenoh endpoint (repeatable; default tcp/127.0.0.1:7447 for `serve`).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Connect to this Zenoh endpoint (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Zenoh's mode (default: peer, or what --config says).
    #[arg(long, value_enum)]
    pub mode: Option<ModeArg>,
    /// A Zenoh JSON5 configuration (authentication, TLS, ACLs); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

impl BusArgs {
    fn bus(&self) -> BusConfig {
        BusConfig {
            mode: self.mode.map(Mode::from),
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            config_file: self.config.clone(),
        }
    }
}

/// Arguments of `natmo serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Session flags.
    #[command(flatten)]
    pub bus: BusArgs,
    /// World files or folders of them (`*.toml`), in any mix (repeatable, or several after
    /// one flag); a folder's new files are served as they appear.
    #[arg(long, num_args = 1.., value_name = "PATH", default_value = "worlds")]
    pub worlds: Vec<PathBuf>,
    /// Folder of robots (`*.urdf` with `.arm.toml`, `*.satellite.toml`).
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Accept `natmo/load/world/...` and `natmo/load/robot/...`.
    #[arg(long)]
    pub allow_load: bool,
    /// Folder of the certificate cache (default: $NATMO_CACHE_DIR, $XDG_CACHE_HOME/natmo or
    /// ~/.cache/natmo).
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Tune every world afresh and write no cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Serve only worlds (and goal overrides) whose certificate is "proved" (a world whose
    /// proof does not reach, or runs out of its budget, is not served). By default every
    /// world is proved where the proof reaches and served with a "sampled" certificate
    /// where it does not; a world whose proof finds a spurious minimum is never served.
    #[arg(long, conflicts_with = "sampled")]
    pub require_proof: bool,
    /// Requests per second each client may send (a client is the name it gives, see
    /// `Client::with_name`; unnamed clients share one budget per key); over it, requests are
    /// answered with a bad_request naming the limit. 0: no limit.
    #[arg(long, value_name = "N", default_value_t = natmo::service::limit::DEFAULT_RATE)]
    pub rate_limit: f64,
    /// Seconds between two looks at the --worlds files and folders and the --robots folder:
    /// an edited or new file is re-validated and re-certified in the background and served once it
    /// passes; a broken edit keeps the previous version served (0: do not watch).
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0)]
    pub watch_interval: f64,
    /// Also serve a raw Zenoh echo on natmo/bench/echo (for `natmo bench bus`).
    #[arg(long, hide = true)]
    pub echo: bool,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output: every named client's trajectory, query rate and latency.
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// The catalog options of the tuning flags.
pub fn catalog_options(
    tune: &TuneArgs,
    cache: CertCache,
    allow_load: bool,
) -> Result<CatalogOptions, CliError> {
    Ok(CatalogOptions {
        tuning2: tune.options(2)?,
        tuning3: tune.options(3)?,
        allow_load,
        cache,
        proof: tune.proof_policy(),
        ..Default::default()
    })
}

/// A multi-thread tokio runtime (Zenoh needs one).
pub fn runtime() -> Result<tokio::runtime::Runtime, CliError> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::usage(format!("cannot start the async runtime: {e}")))
}

fn shutdown_signal() -> Result<impl std::future::Future<Output = ()>, CliError> {
    use tokio::signal::unix::{SignalKind, signal};
    // Registered now, not when first awaited: a signal sent as soon as the service says it
    // serves is then caught, not the default action that kills the process.
    let register = |kind| {
        signal(kind).map_err(|e| CliError::usage(format!("cannot handle SIGTERM and SIGINT: {e}")))
    };
    let mut term = register(SignalKind::terminate())?;
    let mut int = register(SignalKind::interrupt())?;
    Ok(async move {
        tokio::select! {
            _ = term.recv() => {}
            _ = int.recv() => {}
        }
    })
}

/// Run `natmo serve`.
pub fn run(a: ServeArgs) -> Result<ExitCode, CliError> {
    // Checked now; read again after the session opens (a file added meanwhile is served).
    super::world_paths(&a.worlds, "--worlds")?;
    if !a.robots.is_dir() {
        return Err(CliError::usage(format!(
            "--robots {}: not a folder",
            a.robots.display()
        )));
    }
    if !(a.watch_interval.is_finite() && a.watch_interval >= 0.0) {
        return Err(CliError::usage(format!(
            "--watch-interval {}: must be a number of seconds >= 0",
            a.watch_interval
        )));
    }
    if !(a.rate_limit.is_finite() && a.rate_limit >= 0.0) {
        return Err(CliError::usage(format!(
            "--rate-limit {}: must be a number of requests per second >= 0 (0: no limit)",
            a.rate_limit
        )));
    }
    let cache = if a.no_cache {
        CertCache::new(None)
    } else {
        CertCache::new(a.cache.clone().or_else(CertCache::default_dir))
    };
    let (config, listen) = a
        .bus
        .bus()
        .resolve(&[natmo::bus::DEFAULT_ENDPOINT])
        .map_err(|e| CliError::usage(e.0))?;
    let mut opts = catalog_options(&a.tune, cache, a.allow_load)?;
    opts.rate_limit = a.rate_limit;
    opts.proof = if a.require_proof {
        natmo::certify::prove::ProofPolicy::Require
    } else {
        a.tune.proof_policy()
    };
    let catalog = Arc::new(Catalog::new(opts));
    // Everything that can be refused is tried before a world is certified (which may take
    // minutes on a cold cache): the Rerun sink, then the Zenoh session, which binds the
    // --listen endpoints (an unknown protocol, a port in use) and declares nothing yet.
    let log = a
        .rerun
        .open("service")?
        .map(|r| Arc::new(natmo::viz::rr::service::ServiceLog::start(r)));
    let observer = log
        .clone()
        .map(|l| l as Arc<dyn natmo::service::QueryObserver>);
    let rt = runtime()?;
    let session = rt
        .block_on(Server::open(config))
        .map_err(|e| CliError::usage(e.0))?;
    let t0 = std::time::Instant::now();
    // Before loading, so that an edit made while the folders load is seen.
    let snapshot = natmo::service::watch::Snapshot::take(&a.worlds, &a.robots);
    let files = super::world_paths(&a.worlds, "--worlds")?;
    let report = catalog.load_files(&files, &a.robots, &|l| tracing::info!("{l}"));
    for s in &report.skipped {
        eprintln!("natmo: skipped: {s}");
    }
    let cached = report
        .worlds
        .iter()
        .filter(|(_, s)| *s == Source::Cache)
        .count();
    note!(
        "natmo: {} worlds ({} from the certificate cache), {} robots, {} satellites ready in {:.2} s",
        report.worlds.len(),
        cached,
        report.robots.len(),
        report.satellites.len(),
        t0.elapsed().as_secs_f64()
    );
    let endpoints = if listen.is_empty() {
        "no endpoint (connected to the others)".to_string()
    } else {
        listen.join(", ")
    };
    rt.block_on(async move {
        let stop = shutdown_signal()?;
        let server = Server::start_on(catalog.clone(), session, a.echo, observer)
            .await
            .map_err(|e| CliError::usage(e.0))?;
        let watcher = if a.watch_interval > 0.0 {
            let declare = server.declarer();
            let w = natmo::service::watch::Watcher::start(
                catalog,
                a.worlds.clone(),
                a.robots.clone(),
                std::time::Duration::from_secs_f64(a.watch_interval),
                snapshot,
                move |r| {
                    // Declared first, so that whoever reads the line finds the keys served.
                    if let natmo::service::watch::Reload::Served { added, .. } = r {
                        declare(added);
                        note!("natmo: {r}");
                    } else {
                        eprintln!("natmo: {r}");
                    }
                },
            )
            .map_err(|e| CliError::usage(format!("cannot watch the folders: {e}")))?;
            Some(w)
        } else {
            None
        };
        eprintln!(
            "natmo: serving on {endpoints} (instance {})",
            server.instance()
        );
        stop.await;
        if let Some(w) = watcher {
            w.stop();
        }
        note!(
            "natmo: shutting down ({} replies sent)",
            server.stats().served
        );
        server.close().await.map_err(|e| CliError::usage(e.0))?;
        if let Some(l) = log {
            l.shutdown();
        }
        Ok(ExitCode::SUCCESS)
    })
}

/// Arguments of `natmo router`.
#[derive(Args, Debug)]
pub struct RouterArgs {
    /// Listen on this Zenoh endpoint (repeatable; default tcp/127.0.0.1:7447).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Connect to this Zenoh endpoint (repeatable: other routers).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A Zenoh JSON5 configuration (authentication, TLS, ACLs); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// Run `natmo router`: a Zenoh router that serves nothing itself, for `natmo serve`
/// instances (`--connect` to it) and their clients.
pub fn run_router(a: RouterArgs) -> Result<ExitCode, CliError> {
    let (config, listen) = BusConfig {
        mode: Some(Mode::Router),
        listen: a.listen,
        connect: a.connect,
        config_file: a.config,
    }
    .resolve(&[natmo::bus::DEFAULT_ENDPOINT])
    .map_err(|e| CliError::usage(e.0))?;
    let rt = runtime()?;
    rt.block_on(async move {
        let stop = shutdown_signal()?;
        let session = zenoh::open(config)
            .await
            .map_err(|e| CliError::usage(format!("cannot open the Zenoh router: {e}")))?;
        eprintln!("natmo: routing on {}", listen.join(", "));
        stop.await;
        let _ = session.close().await;
        Ok(ExitCode::SUCCESS)
    })
}

/// Arguments of `natmo query`.
#[derive(Args, Debug)]
pub struct QueryArgs {
    /// The key, e.g. natmo/info or natmo/nav/me570.
    pub key: String,
    /// The request: JSON (TOML text for natmo/load/world/...); `-` reads stdin; default `{}`.
    pub payload: Option<String>,
    /// The service's endpoint (default: the --config file's `connect`, else
    /// tcp/127.0.0.1:7447).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Print every reply (one JSON value per line: several instances behind a router each
    /// answer natmo/info), errors included.
    #[arg(long)]
    pub all: bool,
    /// A Zenoh JSON5 configuration for the client session (credentials, TLS).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Seconds to wait for the reply.
    #[arg(long, default_value_t = 10.0)]
    pub timeout: f64,
}

/// Open a client session for the command line.
pub fn client(connect: &str, config: Option<PathBuf>, timeout: f64) -> Result<Client, CliError> {
    open_client(Some(connect), config, timeout)
}

/// A client of `connect`, or of the config file's `connect` (else the default endpoint).
fn open_client(
    connect: Option<&str>,
    config: Option<PathBuf>,
    timeout: f64,
) -> Result<Client, CliError> {
    if !(timeout.is_finite() && timeout > 0.0) {
        return Err(CliError::usage(format!(
            "--timeout {timeout}: must be a number > 0"
        )));
    }
    let connect = match (connect, &config) {
        (Some(c), _) => vec![c.to_string()],
        (None, Some(_)) => Vec::new(),
        (None, None) => vec![natmo::bus::DEFAULT_ENDPOINT.to_string()],
    };
    let what = connect
        .first()
        .cloned()
        .unwrap_or_else(|| "the --config endpoints".into());
    let cfg = BusConfig {
        mode: Some(Mode::Client),
        connect,
        config_file: config,
        ..Default::default()
    };
    Client::open(&cfg)
        .map(|c| c.with_timeout(std::time::Duration::from_secs_f64(timeout)))
        .map_err(|e| CliError::usage(format!("--connect {what}: {}", e.0)))
}

/// Run `natmo query`: the reply as JSON on stdout; exit 2 with the error on stderr.
pub fn run_query(a: QueryArgs) -> Result<ExitCode, CliError> {
    let payload = match a.payload.as_deref() {
        None => b"{}".to_vec(),
        Some("-") => {
            let mut v = Vec::new();
            std::io::Read::read_to_end(&mut std::io::stdin(), &mut v)
                .map_err(|e| CliError::usage(format!("stdin: {e}")))?;
            v
        }
        Some(s) => s.as_bytes().to_vec(),
    };
    let c = open_client(a.connect.as_deref(), a.config, a.timeout)?;
    if a.all {
        let replies = c.request_all(&a.key, &payload);
        let _ = c.close();
        let replies = replies.map_err(|e| CliError::usage(e.to_string()))?;
        if replies.is_empty() {
            return Err(CliError::usage(format!("{}: no reply", a.key)));
        }
        for r in &replies {
            match r {
                Ok(b) => println!("{}", String::from_utf8_lossy(b)),
                Err(e) => println!("{}", e.to_json()),
            }
        }
        return Ok(if replies.iter().all(|r| r.is_ok()) {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(2)
        });
    }
    let result = c.request(&a.key, &payload);
    let _ = c.close();
    match result {
        Ok(bytes) => {
            println!("{}", String::from_utf8_lossy(&bytes));
            Ok(ExitCode::SUCCESS)
        }
        Err(ClientError::Service(e)) => Err(CliError::usage(format!(
            "{}: {} ({})",
            a.key,
            e.error,
            e.kind.name()
        ))),
        Err(ClientError::Transport(e)) => Err(CliError::usage(e)),
    }
}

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
    /// Folder of world files (`*.toml`).
    #[arg(long, default_value = "worlds")]
    pub worlds: PathBuf,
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
    /// Also serve a raw Zenoh echo on natmo/bench/echo (for `natmo bench bus`).
    #[arg(long, hide = true)]
    pub echo: bool,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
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

async fn shutdown_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term => {}
    }
}

/// Run `natmo serve`.
pub fn run(a: ServeArgs) -> Result<ExitCode, CliError> {
    for (dir, flag) in [(&a.worlds, "--worlds"), (&a.robots, "--robots")] {
        if !dir.is_dir() {
            return Err(CliError::usage(format!(
                "{flag} {}: not a folder",
                dir.display()
            )));
        }
    }
    let cache = if a.no_cache {
        CertCache::new(None)
    } else {
        CertCache::new(a.cache.clone().or_else(CertCache::default_dir))
    };
    let config = a
        .bus
        .bus()
        .zenoh(&[natmo::bus::DEFAULT_ENDPOINT])
        .map_err(|e| CliError::usage(e.0))?;
    let catalog = Arc::new(Catalog::new(catalog_options(&a.tune, cache, a.allow_load)?));
    let t0 = std::time::Instant::now();
    let report = catalog.load_folders(&a.worlds, &a.robots, &|l| tracing::info!("{l}"));
    for s in &report.skipped {
        eprintln!("natmo: skipped: {s}");
    }
    let cached = report
        .worlds
        .iter()
        .filter(|(_, s)| *s == Source::Cache)
        .count();
    eprintln!(
        "natmo: {} worlds ({} from the certificate cache), {} robots, {} satellites ready in {:.2} s",
        report.worlds.len(),
        cached,
        report.robots.len(),
        report.satellites.len(),
        t0.elapsed().as_secs_f64()
    );
    let endpoints = config
        .get_json("listen/endpoints")
        .unwrap_or_else(|_| "?".into());
    let rt = runtime()?;
    rt.block_on(async move {
        let server = Server::start(catalog, config, a.echo)
            .await
            .map_err(|e| CliError::usage(e.0))?;
        eprintln!(
            "natmo: serving on {} (instance {})",
            endpoints_text(&endpoints),
            server.instance()
        );
        shutdown_signal().await;
        eprintln!(
            "natmo: shutting down ({} replies sent)",
            server.stats().served
        );
        server.close().await.map_err(|e| CliError::usage(e.0))?;
        Ok(ExitCode::SUCCESS)
    })
}

/// `["tcp/127.0.0.1:7447"]` (or a mode map) as `tcp/127.0.0.1:7447`.
fn endpoints_text(json: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(json).unwrap_or_default();
    let mut out = Vec::new();
    let mut walk = |v: &serde_json::Value| {
        if let Some(a) = v.as_array() {
            out.extend(a.iter().filter_map(|x| x.as_str().map(str::to_string)));
        }
    };
    match &v {
        serde_json::Value::Object(m) => m.values().for_each(&mut walk),
        other => walk(other),
    }
    out.dedup();
    if out.is_empty() {
        json.to_string()
    } else {
        out.join(", ")
    }
}

/// Arguments of `natmo query`.
#[derive(Args, Debug)]
pub struct QueryArgs {
    /// The key, e.g. natmo/info or natmo/nav/me570.
    pub key: String,
    /// The request: JSON (TOML text for natmo/load/world/...); `-` reads stdin; default `{}`.
    pub payload: Option<String>,
    /// The service's endpoint.
    #[arg(long, value_name = "ENDPOINT", default_value = natmo::bus::DEFAULT_ENDPOINT)]
    pub connect: String,
    /// A Zenoh JSON5 configuration for the client session (credentials, TLS).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Seconds to wait for the reply.
    #[arg(long, default_value_t = 10.0)]
    pub timeout: f64,
}

/// Open a client session for the command line.
pub fn client(connect: &str, config: Option<PathBuf>, timeout: f64) -> Result<Client, CliError> {
    if !(timeout.is_finite() && timeout > 0.0) {
        return Err(CliError::usage(format!(
            "--timeout {timeout}: must be a number > 0"
        )));
    }
    let cfg = BusConfig {
        mode: Some(Mode::Client),
        connect: vec![connect.to_string()],
        config_file: config,
        ..Default::default()
    };
    Client::open(&cfg)
        .map(|c| c.with_timeout(std::time::Duration::from_secs_f64(timeout)))
        .map_err(|e| CliError::usage(format!("--connect {connect}: {}", e.0)))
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
    let c = client(&a.connect, a.config, a.timeout)?;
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

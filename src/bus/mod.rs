//! The Zenoh transport: [`Server`] serves a [`Catalog`](crate::service::Catalog) on the keys
//! of `docs/interface.md` ("Zenoh keys"); [`Client`] asks them, and [`remote`] turns the
//! replies into controllers for the simulations, so that a plant integrated here is driven by a
//! service elsewhere.
//!
//! This room knows Zenoh and nothing else: every answer is computed by [`crate::service`].
//! Zenoh callbacks answer single evaluations (about a microsecond) themselves and hand
//! everything else to a worker pool, or to a few threads of their own for what may take
//! seconds (tuning a new goal, loading a world), so no callback ever waits.
//!
//! Exposure by default: listen on `tcp/127.0.0.1:7447` (loopback only), multicast and gossip
//! scouting off. A `--config` file (Zenoh JSON5) can change both, and adds user/password
//! authentication and TLS (see the README, "Running natmo as a service").

pub mod arena;
pub mod client;
pub mod remote;
pub mod server;

pub use client::{Client, ClientError, ClientStats};
pub use remote::{RemoteArm, RemoteAttitude, RemoteError, RemoteNav};
pub use server::Server;

use std::path::PathBuf;

/// The default endpoint: loopback only.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// The key of the liveliness tokens: `natmo/@alive/{instance}`.
pub const ALIVE: &str = "natmo/@alive";

/// The prefix of the liveliness tokens that say what each instance serves:
/// `natmo/@serves/{kind}/{name}/{instance}`, `kind` one of `world`, `robot`, `satellite`.
/// A wildcard (fallback) queryable reads them and leaves a name that another instance serves
/// to that instance, instead of answering `not_found` beside it.
pub const SERVES: &str = "natmo/@serves";

/// Zenoh's session mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A peer (the default for `natmo serve`).
    Peer,
    /// A router other sessions connect through.
    Router,
    /// A client of a router or peer.
    Client,
}

impl Mode {
    /// The name in Zenoh's configuration.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Router => "router",
            Mode::Client => "client",
        }
    }
}

/// Where a session listens and connects.
#[derive(Clone, Debug, Default)]
pub struct BusConfig {
    /// Zenoh's mode (default: from the file, else `peer`).
    pub mode: Option<Mode>,
    /// Endpoints to listen on (default: from the file, else none for clients and
    /// [`DEFAULT_ENDPOINT`] for services).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// A Zenoh JSON5 configuration file.
    pub config_file: Option<PathBuf>,
}

/// A TCP port on loopback that is free now (the system picks it; it is released at once, so
/// a session listening on it soon after normally gets it).
pub fn free_port() -> std::io::Result<u16> {
    std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()
        .map(|a| a.port())
}

/// A bus failure (opening a session, declaring a key).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BusError(pub String);

fn err(what: &str, e: impl std::fmt::Display) -> BusError {
    let text = e.to_string();
    let one: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        // Zenoh's errors end with the source location they were raised at.
        .map(|l| l.split(" at /").next().unwrap_or(l).trim_end())
        .collect();
    BusError(format!("{what}: {}", one.join(" ")))
}

impl BusConfig {
    /// A client of `endpoint`.
    pub fn client(endpoint: &str) -> Self {
        BusConfig {
            mode: Some(Mode::Client),
            connect: vec![endpoint.to_string()],
            ..Default::default()
        }
    }

    /// The Zenoh configuration. The file (if any) is read first; flags given here override
    /// it; what neither sets gets natmo's defaults: mode `peer`, `listen` on
    /// `default_listen`, multicast and gossip scouting off.
    pub fn zenoh(&self, default_listen: &[&str]) -> Result<zenoh::Config, BusError> {
        self.resolve(default_listen).map(|(c, _)| c)
    }

    /// [`BusConfig::zenoh`] and the endpoints the session will listen on.
    pub fn resolve(
        &self,
        default_listen: &[&str],
    ) -> Result<(zenoh::Config, Vec<String>), BusError> {
        let (mut c, file) = match &self.config_file {
            Some(p) => {
                let what = |w: &str| format!("{}: {w}", p.display());
                let text = std::fs::read_to_string(p)
                    .map_err(|e| err(&what("cannot read the Zenoh config"), e))?;
                let c = zenoh::Config::from_json5(&text)
                    .map_err(|e| err(&what("not a valid Zenoh config"), e))?;
                let v: serde_json::Value =
                    json5::from_str(&text).map_err(|e| err(&what("not valid JSON5"), e))?;
                (c, v)
            }
            None => (zenoh::Config::default(), serde_json::Value::Null),
        };
        let set_in_file = |ptr: &str| file.pointer(ptr).is_some_and(|v| !v.is_null());
        let set = |c: &mut zenoh::Config, k: &str, v: String| {
            c.insert_json5(k, &v)
                .map_err(|e| err(&format!("Zenoh config key {k} = {v}"), e))
        };
        let mode = match self.mode {
            Some(m) => {
                set(&mut c, "mode", format!("\"{}\"", m.name()))?;
                m.name().to_string()
            }
            None if !set_in_file("/mode") => {
                set(&mut c, "mode", "\"peer\"".into())?;
                "peer".into()
            }
            None => file["mode"].as_str().unwrap_or("peer").to_string(),
        };
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        let listen: Vec<String> = if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", list(&self.listen))?;
            self.listen.clone()
        } else if set_in_file("/listen/endpoints") {
            // A list, or one per mode.
            let v = &file["listen"]["endpoints"];
            let pick = if v.is_object() { &v[mode.as_str()] } else { v };
            pick.as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_str().map(str::to_string))
                        .collect()
                })
                .unwrap_or_default()
        } else {
            let d: Vec<String> = if mode == "client" {
                Vec::new()
            } else {
                default_listen.iter().map(|s| s.to_string()).collect()
            };
            set(&mut c, "listen/endpoints", list(&d))?;
            d
        };
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", list(&self.connect))?;
        }
        if !set_in_file("/scouting/multicast/enabled") {
            set(&mut c, "scouting/multicast/enabled", "false".into())?;
        }
        if !set_in_file("/scouting/gossip/enabled") {
            set(&mut c, "scouting/gossip/enabled", "false".into())?;
        }
        Ok((c, listen))
    }
}

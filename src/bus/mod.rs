//! The Zenoh transport: [`Server`] serves a [`Catalog`](crate::service::Catalog) on the keys
//! of `docs/interface.md` ("Zenoh keys"); [`Client`] asks them, and [`remote`] turns the
//! replies into controllers for the simulations, so that a plant integrated here is driven by a
//! service elsewhere.
//!
//! This room knows Zenoh and nothing else: every answer is computed by [`crate::service`].
//! Zenoh callbacks only copy the query out and hand it to a worker pool (evaluations) or to
//! a few threads of their own (tuning a new goal, loading a world), so no callback ever
//! blocks.
//!
//! Exposure by default: listen on `tcp/127.0.0.1:7447` (loopback only), multicast and gossip
//! scouting off. A `--config` file (Zenoh JSON5) can change both, and adds user/password
//! authentication and TLS (see the README, "Running natmo as a service").

pub mod client;
pub mod remote;
pub mod server;

pub use client::{Client, ClientError};
pub use remote::{RemoteArm, RemoteAttitude, RemoteNav};
pub use server::Server;

use std::path::PathBuf;

/// The default endpoint: loopback only.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// The key of the liveliness tokens: `natmo/@alive/{instance}`.
pub const ALIVE: &str = "natmo/@alive";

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
    /// `default_listen`, multicast and gossip scouting off. (Whether the file sets a key is
    /// judged from its text: a file that mentions `listen`, `mode`, `multicast` or `gossip`
    /// keeps its own.)
    pub fn zenoh(&self, default_listen: &[&str]) -> Result<zenoh::Config, BusError> {
        let (mut c, text) = match &self.config_file {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    err(&format!("{}: cannot read the Zenoh config", p.display()), e)
                })?;
                let c = zenoh::Config::from_json5(&text)
                    .map_err(|e| err(&format!("{}: not a valid Zenoh config", p.display()), e))?;
                (c, text)
            }
            None => (zenoh::Config::default(), String::new()),
        };
        let mentions = |k: &str| text.contains(k);
        let set = |c: &mut zenoh::Config, k: &str, v: String| {
            c.insert_json5(k, &v)
                .map_err(|e| err(&format!("Zenoh config key {k} = {v}"), e))
        };
        match self.mode {
            Some(m) => set(&mut c, "mode", format!("\"{}\"", m.name()))?,
            None if !mentions("mode") => set(&mut c, "mode", "\"peer\"".into())?,
            None => {}
        }
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", list(&self.listen))?;
        } else if !mentions("listen") {
            let d: Vec<String> = if self.mode == Some(Mode::Client) {
                Vec::new()
            } else {
                default_listen.iter().map(|s| s.to_string()).collect()
            };
            set(&mut c, "listen/endpoints", list(&d))?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", list(&self.connect))?;
        }
        if !mentions("multicast") {
            set(&mut c, "scouting/multicast/enabled", "false".into())?;
        }
        if !mentions("gossip") {
            set(&mut c, "scouting/gossip/enabled", "false".into())?;
        }
        Ok(c)
    }
}

//! A blocking client of a natmo service: one call per key, typed requests and replies from
//! [`crate::service`], errors as the service sent them.
//!
//! ```no_run
//! use natmo::bus::Client;
//! use natmo::service::nav::NavRequest;
//!
//! let client = Client::connect("tcp/127.0.0.1:7447").unwrap();
//! let reply = client
//!     .nav("me570", &NavRequest { q: vec![-7.0, 1.0], ..Default::default() })
//!     .unwrap();
//! println!("phi {} u {:?}", reply.phi, reply.u);
//! ```
//!
//! Calls block the calling thread (they use Zenoh's synchronous API), so call them from
//! ordinary threads, not from inside an async task.

use std::time::Duration;

use serde::Serialize;
use serde::de::DeserializeOwned;
use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::session::Session;

use super::{ALIVE, BusConfig, BusError, err};
use crate::certify::CheckReport;
use crate::service::arm::{ArmReply, ArmRequest, RobotReply, RobotRequest};
use crate::service::attitude::{AttitudeReply, AttitudeRequest, SatelliteReply};
use crate::service::nav::{NavReply, NavRequest};
use crate::service::{InfoReply, ServiceError};

/// Why a call failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ClientError {
    /// The service answered with an error.
    #[error("{}: {}", .0.kind.name(), .0.error)]
    Service(ServiceError),
    /// No answer (no service serves the key, it timed out, the session is closed), or an
    /// answer that is not what the key promises.
    #[error("{0}")]
    Transport(String),
}

/// Default timeout of a call.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(10);

/// Round trips a client has measured (see [`Client::with_stats`]).
#[derive(Clone, Debug, Default)]
pub struct ClientStats {
    /// Calls that got a reply (success or error).
    pub calls: usize,
    /// Their round-trip times, µs, in call order.
    pub round_trips_us: Vec<f64>,
}

impl ClientStats {
    /// The `p`-quantile (`0 ≤ p ≤ 1`) of the round trips, µs.
    pub fn quantile_us(&self, p: f64) -> Option<f64> {
        let mut v = self.round_trips_us.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(crate::stats::quantile_nearest(&v, p))
    }
}

/// A client session.
#[derive(Clone)]
pub struct Client {
    session: Session,
    timeout: Duration,
    stats: Option<std::sync::Arc<std::sync::Mutex<ClientStats>>>,
    name: Option<String>,
}

impl Client {
    /// Connect to a service at `endpoint` (e.g. `tcp/127.0.0.1:7447`), as a Zenoh client
    /// with scouting off.
    pub fn connect(endpoint: &str) -> Result<Client, BusError> {
        Self::open(&BusConfig::client(endpoint))
    }

    /// Open a session with a configuration (`--config` files, credentials).
    pub fn open(cfg: &BusConfig) -> Result<Client, BusError> {
        let c = cfg.zenoh(&[])?;
        let session = zenoh::open(c)
            .wait()
            .map_err(|e| err("cannot open the Zenoh session", e))?;
        Ok(Client {
            session,
            timeout: DEFAULT_TIMEOUT,
            stats: None,
            name: None,
        })
    }

    /// A client on an open session.
    pub fn from_session(session: Session) -> Client {
        Client {
            session,
            timeout: DEFAULT_TIMEOUT,
            stats: None,
            name: None,
        }
    }

    /// The same client, naming itself to the service in every query (the Zenoh attachment):
    /// a service logging to Rerun draws each named client's trajectory.
    pub fn with_name(mut self, name: impl Into<String>) -> Client {
        self.name = Some(name.into());
        self
    }

    /// The same client, recording the round trip of every call (shared by its clones).
    pub fn with_stats(mut self) -> Client {
        self.stats = Some(Default::default());
        self
    }

    /// The round trips recorded so far (empty without [`Client::with_stats`]).
    pub fn stats(&self) -> ClientStats {
        self.stats
            .as_ref()
            .and_then(|s| s.lock().ok().map(|s| s.clone()))
            .unwrap_or_default()
    }

    /// The same client with another timeout per call.
    pub fn with_timeout(mut self, timeout: Duration) -> Client {
        self.timeout = timeout;
        self
    }

    /// The session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Send `payload` (JSON, or TOML text for `natmo/load/world/...`) to `key` and return
    /// the reply's payload. With several replies (replicas), the first success wins.
    pub fn request(&self, key: &str, payload: &[u8]) -> Result<Vec<u8>, ClientError> {
        self.request_from(key, payload).map(|(b, _)| b)
    }

    /// [`Client::request`], also returning the instance that answered (the reply's
    /// attachment).
    pub fn request_from(
        &self,
        key: &str,
        payload: &[u8],
    ) -> Result<(Vec<u8>, Option<String>), ClientError> {
        let t0 = std::time::Instant::now();
        let r = self.request_inner(key, payload);
        if let Some(s) = &self.stats
            && !matches!(r, Err(ClientError::Transport(_)))
            && let Ok(mut s) = s.lock()
        {
            s.calls += 1;
            s.round_trips_us.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        r
    }

    fn request_inner(
        &self,
        key: &str,
        payload: &[u8],
    ) -> Result<(Vec<u8>, Option<String>), ClientError> {
        let mut get = self
            .session
            .get(key)
            .payload(payload.to_vec())
            .encoding(Encoding::APPLICATION_JSON)
            .timeout(self.timeout);
        if let Some(n) = &self.name {
            get = get.attachment(n.as_bytes().to_vec());
        }
        let replies = get
            .wait()
            .map_err(|e| ClientError::Transport(format!("{key}: {e}")))?;
        let mut first_err = None;
        while let Ok(r) = replies.recv() {
            match r.result() {
                Ok(sample) => {
                    let from = sample
                        .attachment()
                        .and_then(|a| a.try_to_string().ok().map(|s| s.into_owned()));
                    return Ok((sample.payload().to_bytes().into_owned(), from));
                }
                Err(e) => {
                    if first_err.is_none() {
                        first_err = Some(reply_error(key, &e.payload().to_bytes()));
                    }
                }
            }
        }
        Err(first_err.unwrap_or_else(|| {
            ClientError::Transport(format!("{key}: no reply (is a natmo service serving it?)"))
        }))
    }

    /// Every reply to `key` (consolidation off): one per instance that answers, errors
    /// included, in arrival order.
    pub fn request_all(
        &self,
        key: &str,
        payload: &[u8],
    ) -> Result<Vec<Result<Vec<u8>, ServiceError>>, ClientError> {
        let replies = self
            .session
            .get(key)
            .payload(payload.to_vec())
            .encoding(Encoding::APPLICATION_JSON)
            .consolidation(zenoh::query::ConsolidationMode::None)
            .target(zenoh::query::QueryTarget::All)
            .timeout(self.timeout)
            .wait()
            .map_err(|e| ClientError::Transport(format!("{key}: {e}")))?;
        let mut out = Vec::new();
        while let Ok(r) = replies.recv() {
            out.push(match r.result() {
                Ok(s) => Ok(s.payload().to_bytes().into_owned()),
                Err(e) => {
                    let bytes = e.payload().to_bytes();
                    Err(
                        serde_json::from_slice::<ServiceError>(&bytes).unwrap_or_else(|_| {
                            ServiceError::internal(String::from_utf8_lossy(&bytes).into_owned())
                        }),
                    )
                }
            });
        }
        Ok(out)
    }

    /// [`Client::request`] with typed request and reply.
    pub fn call<Req: Serialize + ?Sized, Rep: DeserializeOwned>(
        &self,
        key: &str,
        req: &Req,
    ) -> Result<Rep, ClientError> {
        let body =
            serde_json::to_vec(req).map_err(|e| ClientError::Transport(format!("{key}: {e}")))?;
        let bytes = self.request(key, &body)?;
        serde_json::from_slice(&bytes)
            .map_err(|e| ClientError::Transport(format!("{key}: unexpected reply: {e}")))
    }

    /// `natmo/info`.
    pub fn info(&self) -> Result<InfoReply, ClientError> {
        self.call("natmo/info", &serde_json::json!({}))
    }

    /// `natmo/world/{world}`.
    pub fn world(&self, world: &str) -> Result<CheckReport, ClientError> {
        self.call(&format!("natmo/world/{world}"), &serde_json::json!({}))
    }

    /// `natmo/nav/{world}`.
    pub fn nav(&self, world: &str, req: &NavRequest) -> Result<NavReply, ClientError> {
        self.call(&format!("natmo/nav/{world}"), req)
    }

    /// `natmo/nav/{world}` with a batch: one reply (or error) per request, in order.
    pub fn nav_batch(
        &self,
        world: &str,
        reqs: &[NavRequest],
    ) -> Result<Vec<Result<NavReply, ServiceError>>, ClientError> {
        self.batch(&format!("natmo/nav/{world}"), reqs)
    }

    /// Any batch key.
    pub fn batch<Req: Serialize, Rep: DeserializeOwned>(
        &self,
        key: &str,
        reqs: &[Req],
    ) -> Result<Vec<Result<Rep, ServiceError>>, ClientError> {
        #[derive(serde::Deserialize)]
        struct Batch {
            batch: Vec<serde_json::Value>,
        }
        let b: Batch = self.call(key, &serde_json::json!({ "batch": reqs }))?;
        Ok(b.batch
            .into_iter()
            .map(|v| {
                if v.get("error").is_some() {
                    Err(serde_json::from_value(v).unwrap_or_else(|e| {
                        ServiceError::internal(format!("unreadable error item: {e}"))
                    }))
                } else {
                    serde_json::from_value(v)
                        .map_err(|e| ServiceError::internal(format!("unexpected reply item: {e}")))
                }
            })
            .collect())
    }

    /// `natmo/arm/{robot}`.
    pub fn arm(&self, robot: &str, req: &ArmRequest) -> Result<ArmReply, ClientError> {
        self.call(&format!("natmo/arm/{robot}"), req)
    }

    /// `natmo/robot/{robot}`.
    pub fn robot(&self, robot: &str, req: &RobotRequest) -> Result<RobotReply, ClientError> {
        self.call(&format!("natmo/robot/{robot}"), req)
    }

    /// `natmo/satellite/{satellite}`.
    pub fn satellite(&self, satellite: &str) -> Result<SatelliteReply, ClientError> {
        self.call(
            &format!("natmo/satellite/{satellite}"),
            &serde_json::json!({}),
        )
    }

    /// `natmo/attitude/{satellite}`.
    pub fn attitude(
        &self,
        satellite: &str,
        req: &AttitudeRequest,
    ) -> Result<AttitudeReply, ClientError> {
        self.call(&format!("natmo/attitude/{satellite}"), req)
    }

    /// The instances alive on the bus (their liveliness tokens).
    pub fn alive(&self) -> Result<Vec<String>, ClientError> {
        let replies = self
            .session
            .liveliness()
            .get(format!("{ALIVE}/*"))
            .timeout(self.timeout.min(Duration::from_secs(2)))
            .wait()
            .map_err(|e| ClientError::Transport(e.to_string()))?;
        let mut out = Vec::new();
        while let Ok(r) = replies.recv() {
            if let Ok(s) = r.result()
                && let Some(id) = s.key_expr().as_str().rsplit('/').next()
            {
                out.push(id.to_string());
            }
        }
        out.sort();
        Ok(out)
    }

    /// Close the session.
    pub fn close(self) -> Result<(), BusError> {
        self.session
            .close()
            .wait()
            .map_err(|e| err("cannot close the Zenoh session", e))
    }
}

/// The error an error reply to `key` carries: the service's [`ServiceError`] when it is
/// one, else Zenoh's own (a timeout, no route) as a transport error.
pub(crate) fn reply_error(key: &str, bytes: &[u8]) -> ClientError {
    match serde_json::from_slice::<ServiceError>(bytes) {
        Ok(se) => ClientError::Service(se),
        Err(_) => ClientError::Transport(format!("{key}: {}", String::from_utf8_lossy(bytes))),
    }
}

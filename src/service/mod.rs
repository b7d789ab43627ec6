//! The requests natmo answers, as pure functions: a request in, a reply or a
//! [`ServiceError`] out. The Zenoh service ([`crate::bus`]), the command line (`natmo nav`,
//! `natmo robot`) and the tests all call these; none of them knows a transport.
//!
//! One module per key of `docs/interface.md` ("Zenoh keys"): [`nav`] (`natmo/nav/{world}`),
//! [`arm`] (`natmo/arm/{robot}`, `natmo/robot/{robot}`), [`attitude`]
//! (`natmo/attitude/{satellite}`, `natmo/satellite/{satellite}`), and the [`Catalog`] of
//! everything served, which parses a key and its JSON payload, dispatches, handles batches,
//! `natmo/info`, `natmo/world/{world}` and the loads. Requests and replies are public serde
//! types, so a Rust client can build the one and read the other.

pub mod arena;
pub mod arm;
pub mod attitude;
pub mod catalog;
pub mod limit;
pub mod nav;
pub mod plan;
pub mod watch;

pub use catalog::{Added, Catalog, CatalogOptions, Handled, InfoReply, Key, LoadReport, PROTOCOL};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One answered request, as a transport reports it to a [`QueryObserver`].
#[derive(Clone, Debug)]
pub struct QueryEvent {
    /// The key.
    pub key: String,
    /// The client's name, if it gave one (the Zenoh attachment of its query).
    pub client: Option<String>,
    /// The request payload.
    pub payload: Vec<u8>,
    /// Whether the reply was an error.
    pub failed: bool,
    /// From receipt to reply, µs.
    pub latency_us: f64,
}

/// Watches the requests a service answers (the Rerun logger). Called on the serving
/// threads: it must return at once.
pub trait QueryObserver: Send + Sync {
    /// One more answered request.
    fn observe(&self, ev: QueryEvent);
}

/// What kind of failure a request met (the `kind` of a `reply_err`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// The request is malformed or asks for something impossible (a `q` in an obstacle).
    BadRequest,
    /// No such world, robot, satellite or planner.
    NotFound,
    /// The request is well formed but has no solution (an uncertifiable goal or world).
    Infeasible,
    /// A bug, or a non-finite result.
    Internal,
}

impl ErrorKind {
    /// The name on the wire.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::BadRequest => "bad_request",
            ErrorKind::NotFound => "not_found",
            ErrorKind::Infeasible => "infeasible",
            ErrorKind::Internal => "internal",
        }
    }
}

/// A failed request: a one-line reason naming the field and the object, and its kind. On
/// the wire `{"error": "<reason>", "kind": "<kind>"}`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("{error}")]
pub struct ServiceError {
    /// The reason, one line.
    pub error: String,
    /// The kind.
    pub kind: ErrorKind,
}

impl ServiceError {
    /// An error of this kind; the message is folded onto one line.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        let m: String = message.into();
        let error = if m.contains('\n') {
            m.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join(" ")
        } else {
            m
        };
        ServiceError { error, kind }
    }
    /// A `bad_request`.
    pub fn bad(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::BadRequest, message)
    }
    /// A `not_found`.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::NotFound, message)
    }
    /// An `infeasible`.
    pub fn infeasible(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Infeasible, message)
    }
    /// An `internal`.
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Internal, message)
    }
    /// The JSON payload.
    pub fn to_json(&self) -> Value {
        serde_json::json!({"error": self.error, "kind": self.kind.name()})
    }
    /// The JSON payload as bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(&self.to_json()).unwrap_or_else(|_| b"{\"error\":\"?\"}".to_vec())
    }
}

/// A bad `natmo/attitude/{satellite}` request: its kind, `bad_request`.
impl From<crate::attitude::FeedbackError> for ServiceError {
    fn from(e: crate::attitude::FeedbackError) -> Self {
        ServiceError::bad(e.to_string())
    }
}

/// A URDF a request carries that is not an arm: a `bad_request`.
impl From<crate::robot::RobotError> for ServiceError {
    fn from(e: crate::robot::RobotError) -> Self {
        ServiceError::bad(e.to_string())
    }
}

/// A world a request carries that does not load: a `bad_request`.
impl From<crate::world::WorldError> for ServiceError {
    fn from(e: crate::world::WorldError) -> Self {
        ServiceError::bad(e.to_string())
    }
}

/// A planner name, variant or disturbance a request gives that cannot be had: a
/// `bad_request`.
impl From<crate::planner::PlannerError> for ServiceError {
    fn from(e: crate::planner::PlannerError) -> Self {
        ServiceError::bad(e.to_string())
    }
}

/// An arena request's planners that cannot be had are a `bad_request`; a trial beyond the
/// starts drawn is `infeasible`; the rest (suites, plots) is never a request's doing:
/// `internal`.
impl From<crate::arena::ArenaError> for ServiceError {
    fn from(e: crate::arena::ArenaError) -> Self {
        use crate::arena::ArenaError as A;
        match e {
            A::Planner(p) => p.into(),
            e @ A::Trial { .. } => ServiceError::infeasible(e.to_string()),
            e => ServiceError::internal(e.to_string()),
        }
    }
}

/// Caps on what a request may carry; exceeding one is a `bad_request` naming it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Bytes of one request payload (every key but the loads).
    pub max_payload_bytes: usize,
    /// Bytes of a `natmo/load/...` payload.
    pub max_load_bytes: usize,
    /// Items in one `{"batch": [...]}`.
    pub max_batch: usize,
    /// Numbers in one vector field (`q`, `dq`, `goal`, ...).
    pub max_array: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_payload_bytes: 4 << 20,
            max_load_bytes: 8 << 20,
            max_batch: 10_000,
            max_array: 64,
        }
    }
}

/// Parse a JSON value into a request type, naming the field that fails
/// (`nav request: q[1]: invalid type: string "x", expected f64`).
pub fn from_value<T: DeserializeOwned>(v: Value, what: &str) -> Result<T, ServiceError> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        if path == "." || path.is_empty() {
            ServiceError::bad(format!("{what}: {inner}"))
        } else {
            ServiceError::bad(format!("{what}: field \"{path}\": {inner}"))
        }
    })
}

/// Parse a JSON payload into a value, with the size cap.
pub fn json_payload(bytes: &[u8], limits: &Limits) -> Result<Value, ServiceError> {
    if bytes.len() > limits.max_payload_bytes {
        return Err(ServiceError::bad(format!(
            "payload of {} bytes exceeds the limit of {} bytes",
            bytes.len(),
            limits.max_payload_bytes
        )));
    }
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Ok(Value::Object(Default::default()));
    }
    serde_json::from_slice(bytes)
        .map_err(|e| ServiceError::bad(format!("payload is not JSON: {e}")))
}

/// Check a vector field: finite numbers, at most `limits.max_array`, and (when `n` is given)
/// exactly `n` of them.
pub fn check_vector(
    v: &[f64],
    field: &str,
    n: Option<usize>,
    limits: &Limits,
) -> Result<(), ServiceError> {
    if v.len() > limits.max_array {
        return Err(ServiceError::bad(format!(
            "field \"{field}\": {} numbers exceed the limit of {}",
            v.len(),
            limits.max_array
        )));
    }
    if let Some(n) = n.filter(|n| *n != v.len()) {
        return Err(ServiceError::bad(format!(
            "field \"{field}\": expected {n} numbers, got {}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ServiceError::bad(format!(
            "field \"{field}\"[{i}]: not a finite number"
        )));
    }
    Ok(())
}

/// Check an optional scalar: finite and `>= 0`.
pub fn check_gain(v: Option<f64>, field: &str) -> Result<(), ServiceError> {
    match v {
        Some(x) if !(x.is_finite() && x >= 0.0) => Err(ServiceError::bad(format!(
            "field \"{field}\": must be a finite number >= 0, got {x}"
        ))),
        _ => Ok(()),
    }
}

/// Run `one` on a request, or on every item of `{"batch": [...]}`: the batch's reply is
/// `{"batch": [reply or {"error", "kind"}, ...]}` in the same order, one bad item failing
/// only itself.
pub fn one_or_batch<F>(v: Value, limits: &Limits, one: F) -> Result<Value, ServiceError>
where
    F: Fn(Value) -> Result<Value, ServiceError> + Sync,
{
    let is_batch = v.as_object().is_some_and(|o| o.contains_key("batch"));
    if !is_batch {
        return one(v);
    }
    let Value::Object(mut o) = v else {
        unreachable!("checked above")
    };
    if o.len() != 1 {
        let other: Vec<&String> = o.keys().filter(|k| *k != "batch").collect();
        return Err(ServiceError::bad(format!(
            "batch request: unknown field \"{}\" beside \"batch\"",
            other.first().map(|s| s.as_str()).unwrap_or("?")
        )));
    }
    let items = match o.remove("batch") {
        Some(Value::Array(a)) => a,
        _ => {
            return Err(ServiceError::bad(
                "field \"batch\": expected an array of requests",
            ));
        }
    };
    if items.len() > limits.max_batch {
        return Err(ServiceError::bad(format!(
            "field \"batch\": {} items exceed the limit of {}",
            items.len(),
            limits.max_batch
        )));
    }
    let out: Vec<Value> = items
        .into_iter()
        .enumerate()
        .map(|(i, item)| {
            one(item).unwrap_or_else(|e| {
                ServiceError::new(e.kind, format!("batch[{i}]: {}", e.error)).to_json()
            })
        })
        .collect();
    Ok(serde_json::json!({ "batch": out }))
}

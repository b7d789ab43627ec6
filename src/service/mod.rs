//! Request handling shared by the command line (`natmo nav`) and the bus: one tuned,
//! certified navigation function per world (and per overridden goal), answering the
//! docs/interface.md `nav` request `{"q", "dq"?, "goal"?, "kp"?, "kd"?}` with
//! `{"phi", "grad", "u", "energy", "free"}`.

use std::collections::HashMap;
use std::fmt;
use std::sync::{Arc, Mutex};

use serde::Deserialize;
use serde_json::{Value, json};

use crate::nav::NavigationFunction;
use crate::nav::tuning::{self, Tuned, TuningOptions};
use crate::world::{AnyWorld, World};

/// What kind of failure a request met (docs/interface.md `kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The request is malformed or asks for something impossible (a `q` in an obstacle).
    BadRequest,
    /// No such world, robot or planner.
    NotFound,
    /// The request is well formed but has no solution (an uncertifiable goal).
    Infeasible,
    /// A bug.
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

/// A failed request: a one-line reason and its kind.
#[derive(Clone, Debug, PartialEq)]
pub struct ServiceError {
    /// The kind.
    pub kind: ErrorKind,
    /// One line naming the field and the object.
    pub message: String,
}

impl ServiceError {
    /// A `bad_request`.
    pub fn bad(message: impl Into<String>) -> Self {
        ServiceError {
            kind: ErrorKind::BadRequest,
            message: message.into(),
        }
    }
    /// The JSON error payload.
    pub fn to_json(&self) -> Value {
        json!({"error": self.message, "kind": self.kind.name()})
    }
}

impl fmt::Display for ServiceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ServiceError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NavRequest {
    q: Value,
    #[serde(default)]
    dq: Option<Value>,
    #[serde(default)]
    goal: Option<Value>,
    #[serde(default)]
    kp: Option<Value>,
    #[serde(default)]
    kd: Option<Value>,
}

/// Parse a JSON array of `D` finite numbers.
pub fn vector<const D: usize>(v: &Value, field: &str) -> Result<[f64; D], ServiceError> {
    let arr = v.as_array().ok_or_else(|| {
        ServiceError::bad(format!(
            "field \"{field}\": expected an array of {D} numbers"
        ))
    })?;
    if arr.len() != D {
        return Err(ServiceError::bad(format!(
            "field \"{field}\": expected {D} numbers, got {}",
            arr.len()
        )));
    }
    let mut out = [0.0; D];
    for (i, x) in arr.iter().enumerate() {
        let f = x
            .as_f64()
            .ok_or_else(|| ServiceError::bad(format!("field \"{field}\"[{i}]: not a number")))?;
        if !f.is_finite() {
            return Err(ServiceError::bad(format!(
                "field \"{field}\"[{i}]: not finite"
            )));
        }
        out[i] = f;
    }
    Ok(out)
}

fn gain(v: &Option<Value>, field: &str, default: f64) -> Result<f64, ServiceError> {
    match v {
        None | Some(Value::Null) => Ok(default),
        Some(x) => match x.as_f64() {
            Some(f) if f.is_finite() && f >= 0.0 => Ok(f),
            _ => Err(ServiceError::bad(format!(
                "field \"{field}\": must be a finite number >= 0"
            ))),
        },
    }
}

/// A world being served: its tuned navigation function and those of overridden goals.
pub struct WorldService<const D: usize> {
    /// The world.
    pub world: World<D>,
    /// Its tuned function.
    pub tuned: Arc<Tuned<D>>,
    opts: TuningOptions,
    goals: Mutex<HashMap<[u64; D], Arc<Tuned<D>>>>,
}

impl<const D: usize> WorldService<D> {
    /// Tune the world (runs the census; seconds).
    pub fn new(world: World<D>, opts: TuningOptions, progress: &mut dyn FnMut(&str)) -> Self {
        let tuned = Arc::new(tuning::tune(&world, &opts, progress));
        WorldService {
            world,
            tuned,
            opts,
            goals: Mutex::new(HashMap::new()),
        }
    }

    /// The tuned function for a goal (the world's destination when `None`), tuning and
    /// caching it on first use.
    pub fn for_goal(&self, goal: Option<[f64; D]>) -> Result<Arc<Tuned<D>>, ServiceError> {
        let Some(g) = goal else {
            return Ok(self.tuned.clone());
        };
        if g == self.world.destination {
            return Ok(self.tuned.clone());
        }
        let key = g.map(f64::to_bits);
        if let Some(t) = self.goals.lock().map_err(poisoned)?.get(&key) {
            return Ok(t.clone());
        }
        if let Some(b) = self.tuned.nav.blocking(&g) {
            return Err(ServiceError::bad(format!(
                "field \"goal\": {} is not in free space: {}",
                crate::nav::census::fmt_point(&g),
                self.boundary_name(b)
            )));
        }
        let mut w = self.world.clone();
        w.destination = g;
        let t = Arc::new(tuning::tune(&w, &self.opts, &mut |_| {}));
        if !t.certified {
            return Err(ServiceError {
                kind: ErrorKind::Infeasible,
                message: format!(
                    "field \"goal\": no certified navigation function for goal {} in world \"{}\": {}",
                    crate::nav::census::fmt_point(&g),
                    self.world.name,
                    t.census.violations.first().cloned().unwrap_or_default()
                ),
            });
        }
        self.goals.lock().map_err(poisoned)?.insert(key, t.clone());
        Ok(t)
    }

    /// Name of a boundary as reported by [`NavigationFunction::blocking`].
    pub fn boundary_name(&self, b: Option<usize>) -> String {
        match b {
            None => "outside the workspace".to_string(),
            Some(i) => format!("inside obstacle \"{}\"", self.world.obstacles[i].name),
        }
    }

    /// Answer a `nav` request.
    pub fn nav(&self, req: &Value) -> Result<Value, ServiceError> {
        let r: NavRequest = serde_json::from_value(req.clone())
            .map_err(|e| ServiceError::bad(format!("nav request: {e}")))?;
        let q: [f64; D] = vector(&r.q, "q")?;
        let dq: [f64; D] = match &r.dq {
            None | Some(Value::Null) => [0.0; D],
            Some(v) => vector(v, "dq")?,
        };
        let goal = match &r.goal {
            None | Some(Value::Null) => None,
            Some(v) => Some(vector::<D>(v, "goal")?),
        };
        let t = self.for_goal(goal)?;
        let kp = gain(&r.kp, "kp", t.kp)?;
        let kd = gain(&r.kd, "kd", t.kd)?;
        if let Some(b) = t.nav.blocking(&q) {
            return Err(ServiceError::bad(format!(
                "field \"q\": {} is not in free space of world \"{}\": {}",
                crate::nav::census::fmt_point(&q),
                self.world.name,
                self.boundary_name(b)
            )));
        }
        let (phi, grad) = t.nav.gradient(&q);
        if !phi.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(ServiceError {
                kind: ErrorKind::Internal,
                message: format!(
                    "world \"{}\": navigation function not finite at {}",
                    self.world.name,
                    crate::nav::census::fmt_point(&q)
                ),
            });
        }
        let u: Vec<f64> = (0..D).map(|i| -kp * grad[i] - kd * dq[i]).collect();
        let v2: f64 = dq.iter().map(|v| v * v).sum();
        Ok(json!({
            "phi": phi,
            "grad": grad.to_vec(),
            "u": u,
            "energy": 0.5 * v2 + kp * phi,
            "free": true,
        }))
    }
}

fn poisoned<T>(_: T) -> ServiceError {
    ServiceError {
        kind: ErrorKind::Internal,
        message: "goal cache lock poisoned".into(),
    }
}

/// A served world of either dimension.
pub enum AnyService {
    /// Planar.
    D2(WorldService<2>),
    /// Spatial.
    D3(WorldService<3>),
}

impl AnyService {
    /// Tune a loaded world.
    pub fn new(world: AnyWorld, opts: TuningOptions, progress: &mut dyn FnMut(&str)) -> Self {
        match world {
            AnyWorld::D2(w) => AnyService::D2(WorldService::new(w, opts, progress)),
            AnyWorld::D3(w) => AnyService::D3(WorldService::new(w, opts, progress)),
        }
    }

    /// Answer a `nav` request.
    pub fn nav(&self, req: &Value) -> Result<Value, ServiceError> {
        match self {
            AnyService::D2(s) => s.nav(req),
            AnyService::D3(s) => s.nav(req),
        }
    }
}

//! Everything a service serves, by name, and the one entry point that answers a key with a
//! JSON payload ([`Catalog::handle`]).
//!
//! Worlds are certified before they are served: a world whose function does not certify is
//! reported and skipped at start-up, and refused (`infeasible`) when loaded over the bus,
//! leaving what is served unchanged. The maps are behind read-write locks, so a load replaces
//! a world atomically while requests keep reading the previous one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, RwLock};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::arm::{self, ArmEntry, ArmRequest, RobotRequest};
use super::nav::{AnyService, NavRequest, WorldService};
use super::{Limits, ServiceError, from_value, json_payload, one_or_batch};
use crate::attitude::SatelliteError;
use crate::certify::TuningOptions;
use crate::certify::cache::{CertCache, Source};
use crate::nav::kinematic::Task;
use crate::robot::{self, LoadOptions, RobotError};
use crate::world::{AnyWorld, WorldError};

/// Why a file of the served folders is not served ([`LoadReport::skipped`],
/// [`super::watch::Reload::Rejected`]); one line naming the file.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file cannot be read.
    #[error("{}: cannot read: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        error: String,
    },
    /// A world file that does not load.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A world whose navigation function is not certified.
    #[error("{}: world \"{world}\" is not certified, not served: {violation}", path.display())]
    NotCertified {
        /// The file.
        path: PathBuf,
        /// The world.
        world: String,
        /// The first violation of its check.
        violation: String,
    },
    /// A certified world the proof policy refuses.
    #[error("{}: world \"{world}\" is not served: {why}", path.display())]
    NotServed {
        /// The file.
        path: PathBuf,
        /// The world.
        world: String,
        /// Why (the policy's reason).
        why: String,
    },
    /// A world the catalog would not serve on reload.
    #[error("{}: {}", path.display(), error.error)]
    Refused {
        /// The file.
        path: PathBuf,
        /// The catalog's error.
        error: ServiceError,
    },
    /// A satellite file that does not load.
    #[error(transparent)]
    Satellite(#[from] SatelliteError),
    /// An `.arm.toml` without its URDF.
    #[error("{}: no {} beside it to load", file.display(), urdf.display())]
    NoUrdf {
        /// The `.arm.toml`.
        file: PathBuf,
        /// The URDF looked for.
        urdf: PathBuf,
    },
    /// A URDF (or its `.arm.toml`) that does not load.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

/// A key of `docs/interface.md` ("Zenoh keys"), parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key<'a> {
    /// `natmo/info`.
    Info,
    /// `natmo/world/{world}`.
    World(&'a str),
    /// `natmo/nav/{world}`.
    Nav(&'a str),
    /// `natmo/arm/{robot}`.
    Arm(&'a str),
    /// `natmo/robot/{robot}`.
    Robot(&'a str),
    /// `natmo/satellite/{satellite}`.
    Satellite(&'a str),
    /// `natmo/attitude/{satellite}`.
    Attitude(&'a str),
    /// `natmo/plan/{planner}/{world}`.
    Plan(&'a str, &'a str),
    /// `natmo/arena` (any instance) or `natmo/arena/{instance}` (that one).
    Arena(Option<&'a str>),
    /// `natmo/load/world/{world}`.
    LoadWorld(&'a str),
    /// `natmo/load/robot/{robot}`.
    LoadRobot(&'a str),
}

/// The key prefix.
pub const PREFIX: &str = "natmo";

impl<'a> Key<'a> {
    /// Parse a concrete key (no wildcards).
    pub fn parse(key: &'a str) -> Option<Key<'a>> {
        let rest = key.strip_prefix("natmo/")?;
        let parts: Vec<&str> = rest.split('/').collect();
        let ok = |s: &str| !s.is_empty() && !s.contains(['*', '$', '?', '#']);
        Some(match parts.as_slice() {
            ["info"] => Key::Info,
            ["world", w] if ok(w) => Key::World(w),
            ["nav", w] if ok(w) => Key::Nav(w),
            ["arm", r] if ok(r) => Key::Arm(r),
            ["robot", r] if ok(r) => Key::Robot(r),
            ["satellite", s] if ok(s) => Key::Satellite(s),
            ["attitude", s] if ok(s) => Key::Attitude(s),
            ["plan", p, w] if ok(p) && ok(w) => Key::Plan(p, w),
            ["arena"] => Key::Arena(None),
            ["arena", i] if ok(i) => Key::Arena(Some(i)),
            ["load", "world", w] if ok(w) => Key::LoadWorld(w),
            ["load", "robot", r] if ok(r) => Key::LoadRobot(r),
            _ => return None,
        })
    }

    /// Whether this is a single evaluation (`nav` without a goal, `arm`, `attitude`, at most
    /// 2 KiB, not a batch): answered in about a microsecond (`natmo bench bus`), less than
    /// handing it to another thread costs.
    pub fn is_quick(&self, payload: &[u8]) -> bool {
        let has = |needle: &[u8]| payload.windows(needle.len()).any(|w| w == needle);
        payload.len() <= 2048
            && matches!(self, Key::Nav(_) | Key::Arm(_) | Key::Attitude(_))
            && !has(b"\"batch\"")
            && !has(b"\"goal\"")
    }

    /// Whether answering may take seconds (tuning a new goal, loading): such requests run
    /// apart from the evaluations, so that they never delay them.
    pub fn is_slow(&self, payload: &[u8]) -> bool {
        match self {
            Key::LoadWorld(_) | Key::LoadRobot(_) => true,
            // A plan may search for seconds.
            Key::Plan(..) => true,
            // An arena runs plans and executions for seconds to minutes.
            Key::Arena(_) => true,
            // A goal override may need tuning on first use.
            Key::Nav(_) => payload.windows(6).any(|w| w == b"\"goal\""),
            _ => false,
        }
    }
}

/// The protocol number `natmo/info` sends: raised only by a change that breaks a client of
/// the previous number (`docs/interface.md`, "Protocol version").
pub const PROTOCOL: u32 = 1;

/// The `natmo/info` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InfoReply {
    /// natmo's version.
    pub version: String,
    /// The protocol number, [`PROTOCOL`] (0 when read from a service that predates it).
    #[serde(default)]
    pub protocol: u32,
    /// The worlds served (certified).
    pub worlds: Vec<String>,
    /// The arms served.
    pub robots: Vec<String>,
    /// The satellites served.
    pub satellites: Vec<String>,
    /// The planners served.
    pub planners: Vec<String>,
    /// This service's instance (its liveliness token is `natmo/@alive/{instance}`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// Files found at start-up that are not served, one line each.
    #[serde(default)]
    pub skipped: Vec<String>,
    /// Edits of the watched folders that are not served (the previous version of the file,
    /// if any, still is), one line each, until the file loads again.
    #[serde(default)]
    pub reload_errors: Vec<String>,
}

/// How a catalog tunes, caches and limits.
#[derive(Clone, Debug)]
pub struct CatalogOptions {
    /// Tuning of planar worlds.
    pub tuning2: TuningOptions,
    /// Tuning of spatial worlds.
    pub tuning3: TuningOptions,
    /// Request caps.
    pub limits: Limits,
    /// Accept `natmo/load/...`.
    pub allow_load: bool,
    /// The certificate cache.
    pub cache: CertCache,
    /// Whether worlds are proved before they are served (`--prove`, `--require-proof`).
    pub proof: crate::certify::prove::ProofPolicy,
    /// Requests per second per client the transport admits (`--rate-limit`; 0: no limit;
    /// see [`super::limit`]).
    pub rate_limit: f64,
}

impl Default for CatalogOptions {
    fn default() -> Self {
        let mut tuning3 = TuningOptions::default();
        tuning3.census.starts = 6000;
        CatalogOptions {
            tuning2: TuningOptions::default(),
            tuning3,
            limits: Limits::default(),
            allow_load: false,
            cache: CertCache::default(),
            proof: Default::default(),
            rate_limit: super::limit::DEFAULT_RATE,
        }
    }
}

/// What [`Catalog::load_folders`] found.
#[derive(Clone, Debug, Default)]
pub struct LoadReport {
    /// Worlds served, with where their certificate came from.
    pub worlds: Vec<(String, Source)>,
    /// Arms served.
    pub robots: Vec<String>,
    /// Satellites served.
    pub satellites: Vec<String>,
    /// Files not served, one line each (unreadable, invalid, uncertified).
    pub skipped: Vec<String>,
}

/// Something a load added (the transport declares its keys).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Added {
    /// A world.
    World(String),
    /// An arm.
    Robot(String),
    /// A satellite.
    Satellite(String),
}

impl std::fmt::Display for Added {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Added::World(n) => write!(f, "world \"{n}\""),
            Added::Robot(n) => write!(f, "robot \"{n}\""),
            Added::Satellite(n) => write!(f, "satellite \"{n}\""),
        }
    }
}

/// The answer to one request.
#[derive(Debug)]
pub struct Handled {
    /// The reply payload (JSON) or the error.
    pub reply: Result<Vec<u8>, ServiceError>,
    /// What a successful load added.
    pub added: Option<Added>,
}

/// Everything served (see the module docs).
pub struct Catalog {
    opts: CatalogOptions,
    worlds: RwLock<BTreeMap<String, Arc<AnyService>>>,
    arms: RwLock<BTreeMap<String, Arc<ArmEntry>>>,
    satellites: RwLock<BTreeMap<String, Arc<crate::attitude::Satellite>>>,
    skipped: RwLock<Vec<String>>,
    reload_errors: RwLock<BTreeMap<PathBuf, String>>,
    /// One load at a time: two loads of the same name never race.
    loading: Mutex<()>,
}

fn files(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.ends_with(suffix))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn stem(p: &Path, suffix: &str) -> String {
    p.file_name()
        .and_then(|n| n.to_str())
        .map(|n| n.strip_suffix(suffix).unwrap_or(n).to_string())
        .unwrap_or_default()
}

fn poisoned<T>(_: T) -> ServiceError {
    ServiceError::internal("a catalog lock was poisoned by a panic")
}

fn to_bytes<T: Serialize>(v: &T) -> Result<Vec<u8>, ServiceError> {
    serde_json::to_vec(v)
        .map_err(|e| ServiceError::internal(format!("cannot encode the reply: {e}")))
}

fn to_value<T: Serialize>(v: &T) -> Result<Value, ServiceError> {
    serde_json::to_value(v)
        .map_err(|e| ServiceError::internal(format!("cannot encode the reply: {e}")))
}

/// Names the bus accepts: letters, digits, `-`, `_` and `.`.
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 128
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

impl Catalog {
    /// An empty catalog.
    pub fn new(opts: CatalogOptions) -> Self {
        Catalog {
            opts,
            worlds: RwLock::default(),
            arms: RwLock::default(),
            satellites: RwLock::default(),
            skipped: RwLock::default(),
            reload_errors: RwLock::default(),
            loading: Mutex::new(()),
        }
    }

    /// The options.
    pub fn options(&self) -> &CatalogOptions {
        &self.opts
    }

    fn tuning(&self, dim: usize) -> &TuningOptions {
        if dim == 2 {
            &self.opts.tuning2
        } else {
            &self.opts.tuning3
        }
    }

    /// Load, certify (or read from the cache) and serve a world from its text.
    fn certify_world(&self, world: AnyWorld, text: &str) -> (AnyService, Source) {
        let t0 = std::time::Instant::now();
        match world {
            AnyWorld::D2(w) => {
                let o = self.tuning(2).clone();
                let (t, src) = self.opts.cache.tune(&w, text, &o, &mut |_| {});
                let mut s = WorldService::new(w, t, o, t0.elapsed().as_secs_f64());
                s.apply_proof(self.opts.proof);
                (AnyService::D2(s), src)
            }
            AnyWorld::D3(w) => {
                let o = self.tuning(3).clone();
                let (t, src) = self.opts.cache.tune(&w, text, &o, &mut |_| {});
                let mut s = WorldService::new(w, t, o, t0.elapsed().as_secs_f64());
                s.apply_proof(self.opts.proof);
                (AnyService::D3(s), src)
            }
        }
    }

    /// Load every `*.toml` world of `worlds` (certified in parallel) and every arm
    /// (`*.urdf`, with its `.arm.toml`) and satellite (`*.satellite.toml`) of `robots`. A file
    /// that fails is reported in [`LoadReport::skipped`] and not served; the rest are.
    /// `progress` gets one line per file.
    pub fn load_folders(
        &self,
        worlds: &Path,
        robots: &Path,
        progress: &(dyn Fn(&str) + Sync),
    ) -> LoadReport {
        self.load_files(&files(worlds, ".toml"), robots, progress)
    }

    /// [`Catalog::load_folders`] with the world files given one by one (`natmo serve
    /// --worlds` takes files and folders): the same report, the worlds in the order given.
    pub fn load_files(
        &self,
        world_files: &[PathBuf],
        robots: &Path,
        progress: &(dyn Fn(&str) + Sync),
    ) -> LoadReport {
        let mut report = LoadReport::default();
        let results: Vec<Result<(AnyService, Source), LoadError>> = world_files
            .par_iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).map_err(|e| LoadError::Read {
                    path: p.clone(),
                    error: e.to_string(),
                })?;
                let w = crate::world::parse(&text, p)?;
                let (svc, src) = self.certify_world(w, &text);
                if !svc.certified() {
                    return Err(LoadError::NotCertified {
                        path: p.clone(),
                        world: svc.name().to_string(),
                        violation: svc.report().violations.first().cloned().unwrap_or_default(),
                    });
                }
                if let Some(why) = svc.refusal() {
                    return Err(LoadError::NotServed {
                        path: p.clone(),
                        world: svc.name().to_string(),
                        why,
                    });
                }
                progress(&format!(
                    "world {}: certified{}{}",
                    svc.name(),
                    if svc.report().certificate == crate::certify::prove::Certificate::Proved {
                        " and proved"
                    } else {
                        ""
                    },
                    if src == Source::Cache { " (cache)" } else { "" }
                ));
                Ok((svc, src))
            })
            .collect();
        for r in results {
            match r {
                Ok((svc, src)) => {
                    let name = svc.name().to_string();
                    if let Ok(mut m) = self.worlds.write() {
                        if m.contains_key(&name) {
                            report.skipped.push(format!(
                                "world \"{name}\": defined twice; the first is served"
                            ));
                            continue;
                        }
                        m.insert(name.clone(), Arc::new(svc));
                    }
                    report.worlds.push((name, src));
                }
                Err(e) => report.skipped.push(e.to_string()),
            }
        }
        for p in files(robots, ".urdf") {
            let name = stem(&p, ".urdf");
            match load_arm(&p) {
                Ok(e) => {
                    progress(&format!("robot {name}: {} joints", e.arm.n()));
                    if let Ok(mut m) = self.arms.write() {
                        m.insert(name.clone(), Arc::new(e));
                    }
                    report.robots.push(name);
                }
                Err(e) => report.skipped.push(e.to_string()),
            }
        }
        for p in files(robots, ".satellite.toml") {
            match crate::attitude::load(&p) {
                Ok(s) => {
                    progress(&format!("satellite {}", s.name));
                    let name = s.name.clone();
                    if let Ok(mut m) = self.satellites.write() {
                        m.insert(name.clone(), Arc::new(s));
                    }
                    report.satellites.push(name);
                }
                Err(e) => report.skipped.push(e.to_string()),
            }
        }
        if let Ok(mut s) = self.skipped.write() {
            s.extend(report.skipped.iter().cloned());
        }
        report
    }

    /// Load one file of the watched folders again (`world`: a world file, else a robot
    /// folder's `.urdf`, `.arm.toml` or `.satellite.toml`) and serve it in place of its
    /// previous version, only if it loads (see [`super::watch`]).
    pub fn reload_file(&self, file: &Path, world: bool) -> super::watch::Reload {
        use super::watch::Reload;
        let t0 = std::time::Instant::now();
        let result: Result<Added, LoadError> = (|| {
            let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if world {
                let text = std::fs::read_to_string(file).map_err(|e| LoadError::Read {
                    path: file.to_path_buf(),
                    error: e.to_string(),
                })?;
                let w = crate::world::parse(&text, file)?;
                let svc = self
                    .certify_and_serve(w, &text)
                    .map_err(|error| LoadError::Refused {
                        path: file.to_path_buf(),
                        error,
                    })?;
                Ok(Added::World(svc.name().to_string()))
            } else if name.ends_with(".satellite.toml") {
                let s = crate::attitude::load(file)?;
                let n = s.name.clone();
                self.insert_satellite(s);
                Ok(Added::Satellite(n))
            } else {
                let urdf = if let Some(stem) = name.strip_suffix(".arm.toml") {
                    file.with_file_name(format!("{stem}.urdf"))
                } else {
                    file.to_path_buf()
                };
                if !urdf.is_file() {
                    return Err(LoadError::NoUrdf {
                        file: file.to_path_buf(),
                        urdf,
                    });
                }
                let e = load_arm(&urdf)?;
                let n = stem(&urdf, ".urdf");
                self.insert_arm(&n, e);
                Ok(Added::Robot(n))
            }
        })();
        match result {
            Ok(added) => {
                if let Ok(mut m) = self.reload_errors.write() {
                    m.remove(file);
                }
                let shown = file.display().to_string();
                if let Ok(mut s) = self.skipped.write() {
                    s.retain(|l| !l.starts_with(&shown));
                }
                Reload::Served {
                    file: file.to_path_buf(),
                    added,
                    seconds: t0.elapsed().as_secs_f64(),
                }
            }
            Err(why) => {
                let why = ServiceError::bad(why.to_string()).error;
                let reason = format!("{why} (the previous version, if any, stays served)");
                if let Ok(mut m) = self.reload_errors.write() {
                    m.insert(file.to_path_buf(), reason.clone());
                }
                Reload::Rejected {
                    file: file.to_path_buf(),
                    reason,
                }
            }
        }
    }

    /// Serve a world (replacing one of the same name).
    pub fn insert_world(&self, svc: AnyService) {
        if let Ok(mut m) = self.worlds.write() {
            m.insert(svc.name().to_string(), Arc::new(svc));
        }
    }

    /// Serve an arm under `name` (replacing one of the same name).
    pub fn insert_arm(&self, name: &str, e: ArmEntry) {
        if let Ok(mut m) = self.arms.write() {
            m.insert(name.to_string(), Arc::new(e));
        }
    }

    /// Serve a satellite under its name.
    pub fn insert_satellite(&self, s: crate::attitude::Satellite) {
        if let Ok(mut m) = self.satellites.write() {
            m.insert(s.name.clone(), Arc::new(s));
        }
    }

    /// A served world.
    pub fn world(&self, name: &str) -> Option<Arc<AnyService>> {
        self.worlds.read().ok()?.get(name).cloned()
    }

    /// A served arm.
    pub fn arm(&self, name: &str) -> Option<Arc<ArmEntry>> {
        self.arms.read().ok()?.get(name).cloned()
    }

    /// A served satellite.
    pub fn satellite(&self, name: &str) -> Option<Arc<crate::attitude::Satellite>> {
        self.satellites.read().ok()?.get(name).cloned()
    }

    /// Names of the served worlds, arms and satellites.
    pub fn names(&self) -> (Vec<String>, Vec<String>, Vec<String>) {
        let keys = |m: Option<Vec<String>>| m.unwrap_or_default();
        (
            keys(self.worlds.read().ok().map(|m| m.keys().cloned().collect())),
            keys(self.arms.read().ok().map(|m| m.keys().cloned().collect())),
            keys(
                self.satellites
                    .read()
                    .ok()
                    .map(|m| m.keys().cloned().collect()),
            ),
        )
    }

    /// The `natmo/info` reply.
    pub fn info(&self, instance: Option<&str>) -> InfoReply {
        let (worlds, robots, satellites) = self.names();
        InfoReply {
            version: env!("CARGO_PKG_VERSION").to_string(),
            protocol: PROTOCOL,
            worlds,
            robots,
            satellites,
            planners: crate::planner::all_names(),
            instance: instance.map(str::to_string),
            skipped: self.skipped.read().map(|s| s.clone()).unwrap_or_default(),
            reload_errors: self
                .reload_errors
                .read()
                .map(|m| m.values().cloned().collect())
                .unwrap_or_default(),
        }
    }

    fn find<T>(&self, what: &str, name: &str, v: Option<T>) -> Result<T, ServiceError> {
        v.ok_or_else(|| {
            let (w, r, s) = self.names();
            let known = match what {
                "world" => w,
                "satellite" => s,
                _ => r,
            };
            ServiceError::not_found(format!(
                "no {what} \"{name}\" is served (served: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ))
        })
    }

    /// Answer one request: `key` a concrete key, `payload` its JSON (TOML text for
    /// `natmo/load/world/...`). Never panics on any input.
    pub fn handle(&self, key: &str, payload: &[u8], instance: Option<&str>) -> Handled {
        let mut added = None;
        let reply = self.dispatch(key, payload, instance, &mut added);
        Handled { reply, added }
    }

    fn dispatch(
        &self,
        key: &str,
        payload: &[u8],
        instance: Option<&str>,
        added: &mut Option<Added>,
    ) -> Result<Vec<u8>, ServiceError> {
        let limits = &self.opts.limits;
        let k = Key::parse(key).ok_or_else(|| {
            ServiceError::not_found(format!("unknown key \"{key}\" (see natmo/info)"))
        })?;
        match k {
            Key::Info => to_bytes(&self.info(instance)),
            Key::World(w) => {
                let s = self.find("world", w, self.world(w))?;
                to_bytes(s.report())
            }
            Key::Nav(w) => {
                let s = self.find("world", w, self.world(w))?;
                // The common case, one well-formed request, without the detour through a
                // JSON value; anything else takes the path that names what is wrong.
                if payload.len() <= limits.max_payload_bytes
                    && let Ok(r) = serde_json::from_slice::<NavRequest>(payload)
                {
                    return to_bytes(&s.nav(&r, limits)?);
                }
                let v = json_payload(payload, limits)?;
                let out = one_or_batch(v, limits, |item| {
                    let r: NavRequest = from_value(item, "nav request")?;
                    to_value(&s.nav(&r, limits)?)
                })?;
                to_bytes(&out)
            }
            Key::Arm(r) => {
                let e = self.find("robot", r, self.arm(r))?;
                let v = json_payload(payload, limits)?;
                let out = one_or_batch(v, limits, |item| {
                    let req: ArmRequest = from_value(item, "arm request")?;
                    let task = match &req.world {
                        None => None,
                        Some(w) => Some(self.task(w)?),
                    };
                    to_value(&arm::arm(&e, &req, task, limits)?)
                })?;
                to_bytes(&out)
            }
            Key::Robot(r) => {
                let e = self.find("robot", r, self.arm(r))?;
                let req: RobotRequest =
                    from_value(json_payload(payload, limits)?, "robot request")?;
                to_bytes(&arm::robot(&e, &req, limits)?)
            }
            Key::Satellite(s) => {
                let sat = self.find("satellite", s, self.satellite(s))?;
                to_bytes(&super::attitude::satellite(&sat))
            }
            Key::Attitude(s) => {
                let sat = self.find("satellite", s, self.satellite(s))?;
                let v = json_payload(payload, limits)?;
                let out = one_or_batch(v, limits, |item| {
                    to_value(&super::attitude::attitude(&sat, &item)?)
                })?;
                to_bytes(&out)
            }
            Key::Plan(p, w) => {
                let s = self.find("world", w, self.world(w))?;
                let v = json_payload(payload, limits)?;
                let out = one_or_batch(v, limits, |item| {
                    let r: super::plan::PlanRequest = from_value(item, "plan request")?;
                    to_value(&s.plan(p, &r, limits)?)
                })?;
                to_bytes(&out)
            }
            Key::Arena(i) => {
                if let (Some(i), Some(me)) = (i, instance)
                    && i != me
                {
                    return Err(ServiceError::not_found(format!(
                        "natmo/arena/{i}: this is instance {me}"
                    )));
                }
                let r: super::arena::ArenaRequest =
                    from_value(json_payload(payload, limits)?, "arena request")?;
                let s = self
                    .find("world", &r.world, self.world(&r.world))
                    .map_err(|e| {
                        ServiceError::new(e.kind, format!("field \"world\": {}", e.error))
                    })?;
                to_bytes(&s.arena(&r)?)
            }
            Key::LoadWorld(name) => {
                let svc = self.load_world(name, payload)?;
                *added = Some(Added::World(name.to_string()));
                to_bytes(svc.report())
            }
            Key::LoadRobot(name) => {
                let e = self.load_robot(name, payload)?;
                *added = Some(Added::Robot(name.to_string()));
                to_bytes(&arm::robot_at(&e.arm, &vec![0.0; e.arm.n()]))
            }
        }
    }

    /// The task of an arm request naming a world.
    fn task(&self, w: &str) -> Result<Task, ServiceError> {
        let s = self
            .find("world", w, self.world(w))
            .map_err(|e| ServiceError::new(e.kind, format!("field \"world\": {}", e.error)))?;
        Ok(match s.as_ref() {
            AnyService::D2(s) => Task::World2(s.tuned.nav.clone()),
            AnyService::D3(s) => Task::World3(s.tuned.nav.clone()),
        })
    }

    fn check_load(&self, name: &str, payload: &[u8]) -> Result<(), ServiceError> {
        if !self.opts.allow_load {
            return Err(ServiceError::bad(
                "loading over the bus is off (start natmo serve with --allow-load)",
            ));
        }
        if !valid_name(name) {
            return Err(ServiceError::bad(format!(
                "name \"{name}\": use letters, digits, '-', '_' and '.' (at most 128)"
            )));
        }
        if payload.len() > self.opts.limits.max_load_bytes {
            return Err(ServiceError::bad(format!(
                "payload of {} bytes exceeds the load limit of {} bytes",
                payload.len(),
                self.opts.limits.max_load_bytes
            )));
        }
        Ok(())
    }

    /// `natmo/load/world/{name}`: validate and certify the TOML text; serve it under `name`
    /// only once certified.
    pub fn load_world(&self, name: &str, payload: &[u8]) -> Result<Arc<AnyService>, ServiceError> {
        self.check_load(name, payload)?;
        let text = std::str::from_utf8(payload).map_err(|e| {
            ServiceError::bad(format!(
                "world \"{name}\": the payload is not UTF-8 text: {e}"
            ))
        })?;
        let path = PathBuf::from(format!("bus:{name}"));
        let mut world = crate::world::parse_untrusted(text, &path)?;
        match &mut world {
            AnyWorld::D2(w) => w.name = name.to_string(),
            AnyWorld::D3(w) => w.name = name.to_string(),
        }
        self.certify_and_serve(world, text)
    }

    /// Certify a world (or read its certificate from the cache) and serve it under its name,
    /// replacing the one served under that name in a single step, only once it is certified
    /// (and proved, under `--require-proof`). An uncertified world is `infeasible` and
    /// nothing changes. `text` is the world file's text, the cache's key.
    pub fn certify_and_serve(
        &self,
        world: AnyWorld,
        text: &str,
    ) -> Result<Arc<AnyService>, ServiceError> {
        let name = world.name().to_string();
        let _one = self.loading.lock().map_err(poisoned)?;
        let (svc, _) = self.certify_world(world, text);
        if !svc.certified() {
            return Err(ServiceError::infeasible(format!(
                "world \"{name}\": not certified, nothing changed: {}",
                svc.report().violations.first().cloned().unwrap_or_default()
            )));
        }
        if let Some(why) = svc.refusal() {
            return Err(ServiceError::infeasible(format!(
                "world \"{name}\": not served, nothing changed: {why}"
            )));
        }
        let svc = Arc::new(svc);
        self.worlds
            .write()
            .map_err(poisoned)?
            .insert(name, svc.clone());
        Ok(svc)
    }

    /// `natmo/load/robot/{name}`: `{"urdf": "<xml>", "arm"?: "<.arm.toml text>"}`; no file
    /// is read (primitive collision shapes only).
    pub fn load_robot(&self, name: &str, payload: &[u8]) -> Result<Arc<ArmEntry>, ServiceError> {
        self.check_load(name, payload)?;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct LoadRobot {
            urdf: String,
            #[serde(default)]
            arm: Option<String>,
        }
        let v: Value = serde_json::from_slice(payload).map_err(|e| {
            ServiceError::bad(format!("robot \"{name}\": payload is not valid JSON: {e}"))
        })?;
        let r: LoadRobot = from_value(v, &format!("robot \"{name}\""))?;
        let config = match &r.arm {
            Some(t) => crate::robot::config::parse_config(t)
                .map_err(|e| ServiceError::bad(format!("robot \"{name}\": field \"arm\": {e}")))?,
            None => Default::default(),
        };
        if !config.package_paths.is_empty() {
            return Err(ServiceError::bad(format!(
                "robot \"{name}\": field \"arm\": package_paths: no file is read for a robot loaded over the bus"
            )));
        }
        let opts = LoadOptions {
            ee: config.ee.clone(),
            ignore_ros_package_path: true,
            no_files: true,
            ..Default::default()
        };
        let path = PathBuf::from(format!("bus:{name}"));
        let arm = robot::parse(&r.urdf, &path, Path::new(""), &opts)?;
        let e = Arc::new(ArmEntry::new(arm, config));
        let _one = self.loading.lock().map_err(poisoned)?;
        self.arms
            .write()
            .map_err(poisoned)?
            .insert(name.to_string(), e.clone());
        Ok(e)
    }
}

/// Load an arm file with its `.arm.toml`; one-line error.
pub fn load_arm(p: &Path) -> Result<ArmEntry, RobotError> {
    let (config, pkgs) = match crate::robot::config::read_config(p)? {
        Some((c, k)) => (c, k),
        None => Default::default(),
    };
    let opts = LoadOptions {
        package_paths: pkgs,
        ee: config.ee.clone(),
        ..Default::default()
    };
    let arm = robot::load(p, &opts)?;
    Ok(ArmEntry::new(arm, config))
}

//! `natmo/nav/{world}`: navigation-function feedback for a point robot of unit mass.
//!
//! Request `{"q", "dq"?, "goal"?, "kp"?, "kd"?, "a_max"?, "v_max"?}`, reply `{"phi", "grad",
//! "u", "energy", "free"}` (`docs/interface.md`): `phi` and `grad` are the world's
//! certified navigation function and its gradient at `q`, `u = −kp·grad − kd·dq` with the
//! world's tuned gains unless the request gives its own, `energy = ½|dq|² + kp·phi`. Under
//! actuation limits (the world's `[limits]`, or the request's `a_max`/`v_max`, which win)
//! `u` comes from a law that respects them (`law`: `speed` by default, `energy`, or `natural`
//! clipped; `natmo::control::limited` says what each guarantees). A `goal`
//! other than the world's destination is served by a function tuned and certified for that
//! goal on first use and cached (bounded, least recently used, one tuning per goal even under
//! concurrent requests, failures cached too).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{Limits, ServiceError, check_gain, check_vector};
use crate::certify::prove::{Certificate, ProofPolicy};
use crate::certify::{self, CheckReport, Tuned, TuningOptions};

/// Why a report's function may not be served under `policy`: refuted by its proof, or not
/// proved when proofs are required (`None`: it may be served).
pub fn refusal(report: &CheckReport, policy: ProofPolicy) -> Option<String> {
    if let Some(proof) = &report.proof
        && proof.refuted()
    {
        return Some(format!(
            "the interval proof refutes it: {}",
            proof.violations.first().cloned().unwrap_or_default()
        ));
    }
    if policy == ProofPolicy::Require && report.certificate != Certificate::Proved {
        let why = match &report.proof {
            Some(p) => p
                .violations
                .first()
                .or(p.unproved.first())
                .cloned()
                .unwrap_or_default(),
            None => "no proof ran".to_string(),
        };
        return Some(format!("--require-proof: not proved: {why}"));
    }
    None
}
use crate::control::limited::{Law, Limited, NO_BOUND};
use crate::nav::NavigationFunction;
use crate::nav::census::fmt_point;
use crate::world::{AnyWorld, World};

/// A `natmo/nav/{world}` request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavRequest {
    /// Position, in free space.
    pub q: Vec<f64>,
    /// Velocity (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dq: Option<Vec<f64>>,
    /// A destination other than the world's (tuned and cached on first use).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Vec<f64>>,
    /// Proportional gain (default: the world's tuned `kp`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// Damping gain (default: the world's tuned `kd`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// Acceleration bound: `|u| ≤ a_max` (m/s², unit mass).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_max: Option<f64>,
    /// Speed bound: at `|dq| ≥ v_max` the part of `u` that would speed the robot up is
    /// removed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
    /// The law under the limits: `speed` (default), `energy` or `natural` (plain
    /// saturation); see `natmo::control::limited`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<String>,
}

/// A `natmo/nav/{world}` reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NavReply {
    /// `φ(q)` in `[0, 1)`.
    pub phi: f64,
    /// `∇φ(q)`.
    pub grad: Vec<f64>,
    /// The control `−kp·∇φ − kd·dq` (within `a_max`/`v_max` when given).
    pub u: Vec<f64>,
    /// `½|dq|² + kp·φ`; below `kp` the motion never reaches a boundary.
    pub energy: f64,
    /// Always `true`: a `q` outside free space is a `bad_request`.
    pub free: bool,
}

pub use crate::control::point::{limit, natural_motion};

/// The cache key of a goal: `-0.0` and `0.0` are the same goal.
fn goal_key<const D: usize>(g: &[f64; D]) -> [u64; D] {
    g.map(|x| {
        if x == 0.0 {
            0f64.to_bits()
        } else {
            x.to_bits()
        }
    })
}

/// Goals cached per world.
pub const GOAL_CACHE_CAPACITY: u64 = 64;

/// A world being served: its certified function, its report, and the functions of
/// overridden goals.
pub struct WorldService<const D: usize> {
    /// The world.
    pub world: World<D>,
    /// Its tuned, certified function.
    pub tuned: Arc<Tuned<D>>,
    /// Its certification report (`natmo/world/{world}`).
    pub report: CheckReport,
    opts: TuningOptions,
    goals: moka::sync::Cache<[u64; D], Result<Arc<Tuned<D>>, ServiceError>>,
    goal_tunings: std::sync::atomic::AtomicUsize,
    /// Whether functions are proved before they are served (goal overrides included).
    policy: ProofPolicy,
}

impl<const D: usize> WorldService<D> {
    /// Serve a tuned world.
    pub fn new(world: World<D>, tuned: Tuned<D>, opts: TuningOptions, elapsed_s: f64) -> Self {
        let report = CheckReport::new(&world, &tuned, elapsed_s);
        WorldService {
            world,
            tuned: Arc::new(tuned),
            report,
            opts,
            goals: moka::sync::Cache::new(GOAL_CACHE_CAPACITY),
            goal_tunings: Default::default(),
            policy: ProofPolicy::default(),
        }
    }

    /// Serve under `policy`: what [`WorldService::refusal`] refuses, here and for goal
    /// overrides. The proof itself is part of the tuning (`TuningOptions::proof`), so the
    /// report already carries it and its `certificate`.
    pub fn apply_proof(&mut self, policy: ProofPolicy) {
        self.policy = policy;
    }

    /// Why the served function may not be served under its policy (`None`: it may).
    pub fn refusal(&self) -> Option<String> {
        refusal(&self.report, self.policy)
    }

    /// Tune and serve a world (runs the census; seconds).
    pub fn tune(world: World<D>, opts: TuningOptions, progress: &mut dyn FnMut(&str)) -> Self {
        let t0 = std::time::Instant::now();
        let tuned = certify::tune(&world, &opts, progress);
        Self::new(world, tuned, opts, t0.elapsed().as_secs_f64())
    }

    /// Name of a boundary as reported by [`NavigationFunction::blocking`].
    pub fn boundary_name(&self, b: Option<usize>) -> String {
        match b {
            None => "outside the workspace".to_string(),
            Some(i) => format!("inside obstacle \"{}\"", self.world.obstacles[i].name),
        }
    }

    /// The tuned function for a goal (the world's destination when `None`), tuning and
    /// caching it on first use; a goal that cannot be certified is `infeasible` (and cached
    /// as such).
    pub fn for_goal(&self, goal: Option<[f64; D]>) -> Result<Arc<Tuned<D>>, ServiceError> {
        let Some(g) = goal else {
            return Ok(self.tuned.clone());
        };
        if goal_key(&g) == goal_key(&self.world.destination) {
            return Ok(self.tuned.clone());
        }
        if let Some(b) = self.tuned.nav.blocking(&g) {
            return Err(ServiceError::bad(format!(
                "field \"goal\": {} is not in free space of world \"{}\": {}",
                fmt_point(&g),
                self.world.name,
                self.boundary_name(b)
            )));
        }
        // moka runs the closure once per key however many requests wait for it.
        self.goals.get_with(goal_key(&g), || {
            self.goal_tunings
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let mut w = self.world.clone();
            w.destination = g;
            let t = certify::tune(&w, &self.opts, &mut |_| {});
            let refused = if t.certified() {
                refusal(&CheckReport::new(&w, &t, 0.0), self.policy)
            } else {
                None
            };
            if let Some(why) = refused {
                Err(ServiceError::infeasible(format!(
                    "field \"goal\": goal {} in world \"{}\": {why}",
                    fmt_point(&g),
                    self.world.name
                )))
            } else if t.certified() {
                Ok(Arc::new(t))
            } else {
                Err(ServiceError::infeasible(format!(
                    "field \"goal\": no certified navigation function for goal {} in world \"{}\": {}",
                    fmt_point(&g),
                    self.world.name,
                    t.first_violation()
                )))
            }
        })
    }

    /// How many goal overrides have been tuned (each once, however many requests asked).
    pub fn goal_tunings(&self) -> usize {
        self.goal_tunings.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Answer a `nav` request.
    pub fn nav(&self, r: &NavRequest, limits: &Limits) -> Result<NavReply, ServiceError> {
        check_vector(&r.q, "q", Some(D), limits)?;
        if let Some(dq) = &r.dq {
            check_vector(dq, "dq", Some(D), limits)?;
        }
        if let Some(g) = &r.goal {
            check_vector(g, "goal", Some(D), limits)?;
        }
        check_gain(r.kp, "kp")?;
        check_gain(r.kd, "kd")?;
        for (v, f) in [(r.a_max, "a_max"), (r.v_max, "v_max")] {
            if let Some(x) = v.filter(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(ServiceError::bad(format!(
                    "field \"{f}\": must be a finite number > 0, got {x}"
                )));
            }
        }
        let q: [f64; D] = std::array::from_fn(|i| r.q[i]);
        let dq: [f64; D] = match &r.dq {
            Some(v) => std::array::from_fn(|i| v[i]),
            None => [0.0; D],
        };
        let goal = r.goal.as_ref().map(|g| std::array::from_fn(|i| g[i]));
        let t = self.for_goal(goal)?;
        let kp = r.kp.unwrap_or(t.kp);
        let kd = r.kd.unwrap_or(t.kd);
        if let Some(b) = t.nav.blocking(&q) {
            return Err(ServiceError::bad(format!(
                "field \"q\": {} is not in free space of world \"{}\": {}",
                fmt_point(&q),
                self.world.name,
                self.boundary_name(b)
            )));
        }
        let (phi, grad) = t.nav.gradient(&q);
        if !phi.is_finite() || grad.iter().any(|g| !g.is_finite()) {
            return Err(ServiceError::internal(format!(
                "world \"{}\": navigation function not finite at {}",
                self.world.name,
                fmt_point(&q)
            )));
        }
        let limits = self.world.limits.or(crate::world::Actuation {
            acceleration: r.a_max,
            speed: r.v_max,
        });
        let law = match r.law.as_deref() {
            None => Law::default(),
            Some(l) => {
                Law::parse(l).map_err(|e| ServiceError::bad(format!("field \"law\": {e}")))?
            }
        };
        let u = if !limits.is_limited() {
            if r.law.is_some() {
                return Err(ServiceError::bad(
                    "field \"law\": a law applies under limits: give a_max or v_max (the world has no [limits])",
                ));
            }
            natural_motion(kp, kd, &grad, &dq)
        } else {
            match law {
                Law::Natural => {
                    let mut u = natural_motion(kp, kd, &grad, &dq);
                    limits.apply(&mut u, &dq);
                    u
                }
                Law::Apriori => {
                    return Err(ServiceError::bad(
                        "field \"law\": \"apriori\" fits its gains to a run's start; a single query has none (use speed or energy)",
                    ));
                }
                Law::Governor => {
                    return Err(ServiceError::bad(
                        "field \"law\": \"governor\" moves a reference point from one instant to the next; a single query has none (use speed or energy, or natmo sim/arena --law governor)",
                    ));
                }
                Law::Speed | Law::Energy => {
                    // Neither uses the sampled G(c): both bound u at the state itself.
                    let bound = &NO_BOUND;
                    let clearance = |x: &[f64]| {
                        let a: [f64; D] = std::array::from_fn(|i| x[i]);
                        self.world.clearance(&a).0
                    };
                    let f = Limited::new(&t.nav, kp, kd, limits, law, bound, phi)
                        .with_clearance(&clearance);
                    match crate::sim::PointFeedback::feedback(&f, &q, &dq) {
                        Ok(Some(c)) => {
                            let mut u = c.u;
                            limits.apply(&mut u, &dq);
                            u
                        }
                        _ => {
                            return Err(ServiceError::internal(format!(
                                "world \"{}\": the {} law is not finite at {}",
                                self.world.name,
                                law.name(),
                                fmt_point(&q)
                            )));
                        }
                    }
                }
            }
        };
        let v2: f64 = dq.iter().map(|v| v * v).sum();
        let energy = 0.5 * v2 + kp * phi;
        // Finite inputs can overflow together (a velocity of 1e308): refuse, naming them.
        if u.iter().any(|x| !x.is_finite()) || !energy.is_finite() {
            return Err(ServiceError::bad(format!(
                "field \"dq\": the control or the energy overflows at dq = {} with kp = {kp}, kd = {kd} in world \"{}\" (a velocity or gain too large)",
                fmt_point(&dq),
                self.world.name
            )));
        }
        Ok(NavReply {
            phi,
            grad: grad.to_vec(),
            u: u.to_vec(),
            energy,
            free: true,
        })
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
    /// Tune and serve a loaded world.
    pub fn tune(world: AnyWorld, opts: TuningOptions, progress: &mut dyn FnMut(&str)) -> Self {
        match world {
            AnyWorld::D2(w) => AnyService::D2(WorldService::tune(w, opts, progress)),
            AnyWorld::D3(w) => AnyService::D3(WorldService::tune(w, opts, progress)),
        }
    }

    /// Answer a `nav` request.
    pub fn nav(&self, r: &NavRequest, limits: &Limits) -> Result<NavReply, ServiceError> {
        match self {
            AnyService::D2(s) => s.nav(r, limits),
            AnyService::D3(s) => s.nav(r, limits),
        }
    }

    /// The certification report.
    pub fn report(&self) -> &CheckReport {
        match self {
            AnyService::D2(s) => &s.report,
            AnyService::D3(s) => &s.report,
        }
    }

    /// Whether the world's function is certified.
    pub fn certified(&self) -> bool {
        self.report().certified
    }

    /// Prove the world's function under `policy` ([`WorldService::apply_proof`]).
    pub fn apply_proof(&mut self, policy: ProofPolicy) {
        match self {
            AnyService::D2(s) => s.apply_proof(policy),
            AnyService::D3(s) => s.apply_proof(policy),
        }
    }

    /// Why the world may not be served under its proof policy (`None`: it may).
    pub fn refusal(&self) -> Option<String> {
        match self {
            AnyService::D2(s) => s.refusal(),
            AnyService::D3(s) => s.refusal(),
        }
    }

    /// The world's name.
    pub fn name(&self) -> &str {
        &self.report().name
    }
}

//! `natmo/arena`: a small planner comparison run by the service on one of its worlds, the
//! same code as `natmo arena` ([`crate::arena`]); and one trial of a larger one, which is
//! how `natmo arena --connect` spreads an arena over several services.

use serde::{Deserialize, Serialize};

use super::ServiceError;
use super::nav::{AnyService, WorldService};
use crate::arena::{self, ArenaOptions, Summary, Trial};
use crate::control::limited::Law;
use crate::planner::disturb::Impulses;
use crate::planner::{Termination, all_names};
use crate::world::Actuation;

/// The planners of a request that names none.
pub const DEFAULT_PLANNERS: [&str; 3] = ["navfn", "apf", "rrt_connect"];
/// The trials of a request that gives none.
pub const DEFAULT_TRIALS: usize = 5;
/// At most this many plans (trials × planners) in one whole-arena request.
pub const MAX_PLANS: usize = 200;
/// At most this many trials in the arena a single-trial request belongs to.
pub const MAX_TRIALS: usize = 100_000;
/// The longest `time_limit_s` a request may ask for (the same as `natmo/plan`'s).
pub use super::plan::MAX_TIME_LIMIT_S;

/// A comparison request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaRequest {
    /// The world (one the service serves).
    pub world: String,
    /// Planner names (default `navfn`, `apf`, `rrt_connect`; `navfn:LAW` for another law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planners: Option<Vec<String>>,
    /// Trials, i.e. seeded random starts (default 5; at most 200 plans in all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trials: Option<usize>,
    /// Seed of the starts and of the planners (default 0; trial `i` uses `seed + i`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Each plan's wall-time limit, s (default 5, at most 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
    /// Acceleration limit of every execution (default: the world's `[limits]`, else
    /// 0.1 × the workspace radius), m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_max: Option<f64>,
    /// Speed limit of every execution, m/s (default as for `a_max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
    /// Run only this trial (0-based, below `trials`) of the arena the other fields describe:
    /// its rows are those of the whole arena's trial `trial`. What `natmo arena --connect`
    /// sends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trial: Option<usize>,
    /// Disturbed runs, `"N"` or `"N,MAG"` as `natmo arena --disturb`: N velocity kicks per
    /// execution of MAG × the speed limit (default 0.5); absent, undisturbed runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturb: Option<String>,
    /// Also return every row's path (the executed motion, sampled), for plots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paths: Option<bool>,
}

/// A comparison reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArenaReply {
    /// The world.
    pub world: String,
    /// The planners, in the order of the rows.
    pub planners: Vec<String>,
    /// Trials of the arena.
    pub trials: usize,
    /// Its seed.
    pub seed: u64,
    /// The navigation function's gains (a client checks it runs the same function).
    pub kp: f64,
    /// The damping gain.
    pub kd: f64,
    /// The start of each trial run, in the order of the rows.
    pub starts: Vec<Vec<f64>>,
    /// One row per trial and planner (the columns of `results.csv`).
    pub rows: Vec<Trial>,
    /// Per planner: success with its Wilson interval, medians and quartiles (the report's
    /// table).
    pub summary: Vec<Summary>,
    /// With `"paths": true`, each row's path, one point per waypoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paths: Option<Vec<Vec<Vec<f64>>>>,
    /// Wall time of the whole request, s.
    pub time_s: f64,
}

impl ArenaRequest {
    /// The arena options this request describes, validated (every error names its field).
    pub fn options(&self) -> Result<ArenaOptions, ServiceError> {
        let planners: Vec<String> = match &self.planners {
            Some(p) if p.is_empty() => {
                return Err(ServiceError::bad(
                    "field \"planners\": name at least one planner",
                ));
            }
            Some(p) => p.clone(),
            None => DEFAULT_PLANNERS.iter().map(|s| s.to_string()).collect(),
        };
        for p in &planners {
            let ok = match p.strip_prefix("navfn:") {
                Some(law) => Law::parse(law)
                    .map(|_| true)
                    .map_err(|e| ServiceError::bad(format!("field \"planners\": {p}: {e}")))?,
                None => all_names().iter().any(|n| n == p),
            };
            if !ok {
                return Err(ServiceError::bad(format!(
                    "field \"planners\": unknown planner \"{p}\" (planners: {})",
                    all_names().join(", ")
                )));
            }
        }
        let trials = self.trials.unwrap_or(DEFAULT_TRIALS);
        match self.trial {
            None if trials == 0 || trials * planners.len() > MAX_PLANS => {
                return Err(ServiceError::bad(format!(
                    "field \"trials\": {trials} trials of {} planner(s) is more than {MAX_PLANS} \
                     plans (or none); run a larger arena with natmo arena --connect",
                    planners.len()
                )));
            }
            Some(i) if trials == 0 || trials > MAX_TRIALS || i >= trials => {
                return Err(ServiceError::bad(format!(
                    "field \"trial\": {i} is not a trial of an arena of {trials} (trials: 1 to \
                     {MAX_TRIALS}, trial below trials)"
                )));
            }
            _ => {}
        }
        let time = super::plan::time_limit(self.time_limit_s)?;
        let limits = Actuation {
            acceleration: self.a_max,
            speed: self.v_max,
        };
        limits.check("").map_err(|e| {
            ServiceError::bad(
                e.replace("acceleration", "field \"a_max\"")
                    .replace("speed", "field \"v_max\""),
            )
        })?;
        let disturb = self
            .disturb
            .as_deref()
            .map(Impulses::parse)
            .transpose()
            .map_err(|e| ServiceError::bad(format!("field \"disturb\": {e}")))?;
        Ok(ArenaOptions {
            disturb,
            planners,
            trials,
            seed: self.seed.unwrap_or(0),
            stop: Termination {
                time_s: time,
                ..Default::default()
            },
            limits,
        })
    }
}

impl<const D: usize> WorldService<D> {
    /// Answer a comparison request on this world.
    pub fn arena(&self, r: &ArenaRequest) -> Result<ArenaReply, ServiceError> {
        let t0 = std::time::Instant::now();
        let o = r.options()?;
        let tuned = &self.tuned;
        let starts = arena::starts(&self.world, tuned, &o);
        let which: Vec<usize> = match r.trial {
            Some(i) => vec![i],
            None => (0..starts.len()).collect(),
        };
        let planners = arena::planners(tuned, &o).map_err(ServiceError::bad)?;
        let mut rows = Vec::new();
        for &i in &which {
            rows.extend(
                arena::run_trial(&self.world, &planners, &o, &starts, i, &mut || {})
                    .map_err(ServiceError::infeasible)?,
            );
        }
        let paths = r
            .paths
            .unwrap_or(false)
            .then(|| rows.iter().map(|t| t.path.clone()).collect());
        Ok(ArenaReply {
            world: self.world.name.clone(),
            planners: o.planners.clone(),
            trials: o.trials,
            seed: o.seed,
            kp: tuned.kp,
            kd: tuned.kd,
            starts: which
                .iter()
                .filter_map(|&i| starts.get(i).map(|s| s.to_vec()))
                .collect(),
            summary: arena::summarise(&rows),
            rows,
            paths,
            time_s: t0.elapsed().as_secs_f64(),
        })
    }
}

impl AnyService {
    /// [`WorldService::arena`] for either dimension.
    pub fn arena(&self, r: &ArenaRequest) -> Result<ArenaReply, ServiceError> {
        match self {
            AnyService::D2(s) => s.arena(r),
            AnyService::D3(s) => s.arena(r),
        }
    }
}

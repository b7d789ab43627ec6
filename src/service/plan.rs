//! `natmo/plan/{planner}/{world}`: one planning query, answered by the same planners and
//! checker as `natmo arena` (`natmo::planner`).

use serde::{Deserialize, Serialize};

use super::nav::{AnyService, WorldService};
use super::{Limits, ServiceError, check_vector};
use crate::planner::{Planner, Problem, Status, Termination, by_name, names};

/// The longest `time_limit_s` a request may ask for.
pub const MAX_TIME_LIMIT_S: f64 = 60.0;

/// A request's `time_limit_s` (5 s if absent), checked against [`MAX_TIME_LIMIT_S`].
pub fn time_limit(t: Option<f64>) -> Result<f64, ServiceError> {
    let time = t.unwrap_or(5.0);
    if !(time.is_finite() && time > 0.0 && time <= MAX_TIME_LIMIT_S) {
        return Err(ServiceError::bad(format!(
            "field \"time_limit_s\": must be a number of seconds in (0, {MAX_TIME_LIMIT_S}], got {time}"
        )));
    }
    Ok(time)
}

/// A planning request.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// The start, in free space.
    pub start: Vec<f64>,
    /// The goal (default: the world's destination; `navfn` tunes a function for another one
    /// on first use, as `natmo/nav` does with its `goal`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Vec<f64>>,
    /// Wall-clock limit, s (default 5, at most 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
    /// Seed of the planner's randomness (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// A planning reply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanReply {
    /// `exact`, `approximate`, `timeout`, `invalid_start`, `invalid_goal` or `infeasible`.
    pub status: Status,
    /// Waypoints from the start, joined by straight checked segments (empty without a path).
    pub path: Vec<Vec<f64>>,
    /// The path's length.
    pub length: f64,
    /// Planning wall time, s.
    pub time_s: f64,
    /// Iterations of the planner's main loop.
    pub iterations: usize,
}

impl<const D: usize> WorldService<D> {
    /// Answer a planning request with `planner`.
    pub fn plan(
        &self,
        planner: &str,
        r: &PlanRequest,
        limits: &Limits,
    ) -> Result<PlanReply, ServiceError> {
        let known = names::<D>();
        if !known.iter().any(|n| n == planner) {
            return Err(ServiceError::not_found(format!(
                "no planner \"{planner}\" (planners: {})",
                known.join(", ")
            )));
        }
        check_vector(&r.start, "start", Some(D), limits)?;
        if let Some(g) = &r.goal {
            check_vector(g, "goal", Some(D), limits)?;
        }
        let time = time_limit(r.time_limit_s)?;
        let start: [f64; D] = std::array::from_fn(|i| r.start[i]);
        let goal: [f64; D] = match &r.goal {
            Some(g) => std::array::from_fn(|i| g[i]),
            None => self.world.destination,
        };
        // navfn needs a function certified for the goal; the others only the world.
        let problem = Problem::new(&self.world, start, goal);
        let tuned = if planner == "navfn" && r.goal.is_some() {
            let c = crate::planner::Checker::new(&problem);
            if !c.is_valid(&goal) {
                return Ok(fail(Status::InvalidGoal));
            }
            self.for_goal(Some(goal))?
        } else {
            self.tuned.clone()
        };
        let p: Box<dyn Planner<D> + '_> = by_name::<D>(planner, Some(&tuned))?;
        let plan = p.solve(
            &problem,
            Termination {
                time_s: time,
                ..Default::default()
            },
            r.seed.unwrap_or(0),
        );
        Ok(PlanReply {
            status: plan.status,
            path: plan.path.iter().map(|q| q.to_vec()).collect(),
            length: plan.length,
            time_s: plan.time_s,
            iterations: plan.iterations,
        })
    }
}

fn fail(status: Status) -> PlanReply {
    PlanReply {
        status,
        path: Vec::new(),
        length: 0.0,
        time_s: 0.0,
        iterations: 0,
    }
}

impl AnyService {
    /// [`WorldService::plan`] for either dimension.
    pub fn plan(
        &self,
        planner: &str,
        r: &PlanRequest,
        limits: &Limits,
    ) -> Result<PlanReply, ServiceError> {
        match self {
            AnyService::D2(s) => s.plan(planner, r, limits),
            AnyService::D3(s) => s.plan(planner, r, limits),
        }
    }
}

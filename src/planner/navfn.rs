//! The certified navigation function as a planner: its "plan" is the motion of the
//! natural-motion closed loop `q̈ = −K_p ∇φ − K_d q̇` of a unit mass from rest at the start,
//! integrated (Dormand–Prince, the simulations' own integrator) with the certified gains, and
//! recorded as waypoints. There is no search: the function was built and certified once for
//! its destination, so planning time is integration time, and the goal must be that
//! destination (another goal is `invalid_goal`: the function would have to be tuned for it,
//! which the service's goal override does). A start outside the function's domain — in free
//! space but inside a fitted envelope — is `invalid_start`.

use crate::certify::Tuned;
use crate::nav::NavigationFunction;
use crate::sim::{SimOptions, simulate};

use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination, dist};

/// The navigation-function planner of one certified function.
pub struct NavFn<'a, const D: usize> {
    tuned: &'a Tuned<D>,
    /// Simulated seconds before the run counts as not arriving.
    pub max_time_s: f64,
}

impl<'a, const D: usize> NavFn<'a, D> {
    /// The planner of `tuned`, with its certified gains.
    pub fn new(tuned: &'a Tuned<D>) -> Self {
        NavFn {
            tuned,
            max_time_s: 300.0,
        }
    }
}

impl<const D: usize> Planner<D> for NavFn<'_, D> {
    fn name(&self) -> &'static str {
        "navfn"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            Param {
                name: "kp",
                value: self.tuned.kp,
                doc: "proportional gain (certified)",
            },
            Param {
                name: "kd",
                value: self.tuned.kd,
                doc: "damping gain (certified)",
            },
            Param {
                name: "max_time_s",
                value: self.max_time_s,
                doc: "simulated seconds before the run counts as not arriving",
            },
        ]
    }

    fn solve(&self, p: &Problem<D>, stop: Termination, _seed: u64) -> Plan<D> {
        let clock = Clock::start(stop);
        let c = Checker::new(p);
        let nav = &self.tuned.nav;
        if !c.is_valid(&p.start) || !nav.is_free(&p.start) {
            return Plan::fail(Status::InvalidStart, &clock);
        }
        if !c.is_valid(&p.goal) || dist(&p.goal, &nav.destination()) > p.tolerance {
            return Plan::fail(Status::InvalidGoal, &clock);
        }
        let o = SimOptions {
            kp: self.tuned.kp,
            kd: self.tuned.kd,
            tolerance: p.tolerance,
            max_time_s: self.max_time_s,
            record: true,
            ..Default::default()
        };
        let clearance = |q: &[f64; D]| p.world.clearance(q).0;
        let run = simulate(nav, &clearance, &p.start, &o);
        let mut path: Vec<[f64; D]> = run
            .trajectory
            .iter()
            .filter(|q| q.len() == D)
            .map(|q| std::array::from_fn(|i| q[i]))
            .collect();
        let mut clock = clock;
        clock.iterations = run.steps;
        if run.collided || path.is_empty() {
            return Plan::with_path(Status::Approximate, path, &clock);
        }
        if run.reached {
            if path.last().is_some_and(|l| *l != p.goal) {
                path.push(p.goal);
            }
            Plan::with_path(Status::Exact, path, &clock)
        } else if clock.elapsed() > stop.time_s {
            Plan::with_path(Status::Timeout, path, &clock)
        } else {
            Plan::with_path(Status::Approximate, path, &clock)
        }
    }
}

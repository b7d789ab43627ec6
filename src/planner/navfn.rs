//! The certified navigation function as a planner: its "plan" is the motion of a unit mass
//! from rest at the start under the function's feedback law on the shared plant, with the
//! problem's actuation limits (the speed-limited law on the normalised gradient by default; [`Law`] lists the
//! others and what each guarantees), recorded as waypoints. There is no search: the function was built and certified once for
//! its destination, so planning time is integration time, and the goal must be that
//! destination (another goal is `invalid_goal`: the function would have to be tuned for it,
//! which the service's goal override does). A start outside the function's domain — in free
//! space but inside a fitted envelope — is `invalid_start`.

use std::sync::OnceLock;

use crate::certify::Tuned;
use crate::control::limited::{GradientBound, Law, Limited, NO_BOUND};
use crate::nav::{Nav, NavigationFunction};
use crate::sim::governor::Governor;
use crate::sim::point_mass::Kick;
use crate::sim::{Run, SimOptions, simulate_observed};

use super::disturb::{Recovery, run_kicked};
use super::execute::{Execution, FeedbackLaw, Watch};
use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination, dist};

/// A run remembered: its start, its goal and its execution.
type LastRun<const D: usize> = ([f64; D], [f64; D], Execution<D>);

/// The navigation-function planner of one certified function.
pub struct NavFn<'a, const D: usize> {
    tuned: &'a Tuned<D>,
    /// Simulated seconds before the run counts as not arriving.
    pub max_time_s: f64,
    /// The law that respects the problem's actuation limits.
    pub law: Law,
    bound: OnceLock<GradientBound>,
    /// The last plan's execution (the plan is the execution), for `execute` to reuse.
    last: std::sync::Mutex<Option<LastRun<D>>>,
}

impl<'a, const D: usize> NavFn<'a, D> {
    /// The planner of `tuned`, with its certified gains and the default law (the
    /// speed-limited velocity loop on the normalised gradient field).
    pub fn new(tuned: &'a Tuned<D>) -> Self {
        Self::with_law(tuned, Law::default())
    }

    /// The planner of `tuned` under a given law.
    pub fn with_law(tuned: &'a Tuned<D>, law: Law) -> Self {
        NavFn {
            tuned,
            max_time_s: 1200.0,
            law,
            bound: OnceLock::new(),
            last: Default::default(),
        }
    }

    /// `G(c)` of the function, sampled once (20 000 free points of the census region, 25 %
    /// margin).
    pub fn bound(&self) -> &GradientBound {
        self.bound.get_or_init(|| {
            let r = &self.tuned.region;
            GradientBound::sample(&self.tuned.nav, r.lo, r.hi, 20_000, 0, 0.25)
        })
    }

    /// The (stateless) law under the problem's limits, fitted to its start.
    fn limited(&self, p: &Problem<D>) -> Limited<'_, Nav<D>> {
        let nav = &self.tuned.nav;
        Limited::new(
            nav,
            self.tuned.kp,
            self.tuned.kd,
            p.limits,
            self.law,
            // Only the a-priori law uses the sampled G(c).
            if self.law == Law::Apriori {
                self.bound()
            } else {
                &NO_BOUND
            },
            nav.value(&p.start),
        )
    }

    /// Run the law on the plant from rest at the problem's start, kicked by `kicks`.
    fn run(&self, p: &Problem<D>, w: &mut Watch<D>, kicks: &[Kick<D>]) -> (Run, Recovery) {
        let nav = &self.tuned.nav;
        let law = self.limited(p);
        let world_clearance = |q: &[f64]| {
            let a: [f64; D] = std::array::from_fn(|i| q[i]);
            p.world.clearance(&a).0
        };
        let law = law.with_clearance(&world_clearance);
        let o = SimOptions {
            kp: self.tuned.kp,
            kd: self.tuned.kd,
            tolerance: p.tolerance,
            max_time_s: self.max_time_s,
            limits: p.limits,
            record: false,
            ..Default::default()
        };
        let clearance = |q: &[f64; D]| p.world.clearance(q).0;
        if self.law.is_stateful() {
            let Some(g) = Governor::new(nav, &clearance, p.limits) else {
                let run = Run {
                    start: p.start.to_vec(),
                    failure: Some(
                        "the governor law needs both an acceleration and a speed limit".into(),
                    ),
                    ..Default::default()
                };
                return (run, Recovery::default());
            };
            let (run, kicked_at, last_contact) =
                g.run(&p.start, nav.destination(), &o, w, kicks, &mut |_, _| {});
            w.finish();
            let rec = if kicks.is_empty() {
                Recovery::default()
            } else {
                Recovery::of(&kicked_at, run.reached, last_contact)
            };
            return (run, rec);
        }
        if kicks.is_empty() {
            let run = simulate_observed(&law, nav.destination(), &clearance, &p.start, &o, w);
            w.finish();
            return (run, Recovery::default());
        }
        run_kicked(&law, nav.destination(), &clearance, &p.start, &o, w, kicks)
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
                doc: "proportional gain (certified; the law may lower it to meet the limits)",
            },
            Param {
                name: "kd",
                value: self.tuned.kd,
                doc: "damping gain (certified)",
            },
            Param {
                name: "law",
                value: Law::ALL.iter().position(|l| *l == self.law).unwrap_or(0) as f64,
                doc: "the law under the limits: 0 natural (clipped), 1 apriori, 2 energy, 3 speed, 4 governor",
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
        let mut w = Watch::new(0.05);
        let (run, _) = self.run(p, &mut w, &[]);
        if let Ok(mut l) = self.last.lock() {
            *l = Some((p.start, p.goal, Execution::from_run(&run, &w)));
        }
        let mut path = w.points;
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

    fn feedback_law(&self) -> Option<&dyn FeedbackLaw<D>> {
        Some(self)
    }
}

impl<const D: usize> FeedbackLaw<D> for NavFn<'_, D> {
    /// One evaluation of the law at the start (the median of five): the feedback needs no
    /// plan. The governor's first command is its reference's first safe level and move.
    fn first_command_s(&self, p: &Problem<D>) -> f64 {
        use crate::sim::PointFeedback;
        if self.law == Law::Apriori {
            let _ = self.bound();
        }
        let clearance = |q: &[f64; D]| p.world.clearance(q).0;
        let mut t: Vec<f64> = (0..5)
            .map(|_| {
                let t0 = std::time::Instant::now();
                if self.law.is_stateful() {
                    if let Some(g) = Governor::new(&self.tuned.nav, &clearance, p.limits) {
                        let v = (p.start, g.level(&p.start).1);
                        let _ = std::hint::black_box(g.next(&p.start, &[0.0; D], v, &p.goal));
                    }
                } else {
                    let law = self.limited(p);
                    let _ = std::hint::black_box(law.feedback(&p.start, &[0.0; D]));
                }
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[2]
    }

    /// A feedback law is executed by itself, not by a path tracker.
    fn execute(&self, p: &Problem<D>, plan: &Plan<D>) -> Execution<D> {
        if plan.path.is_empty() {
            return Execution::none();
        }
        // The plan is this law's motion from the same start: the same execution.
        if let Ok(mut l) = self.last.lock()
            && let Some((s, g, e)) = l.take()
            && s == p.start
            && g == p.goal
        {
            return e;
        }
        let mut w = Watch::new(0.05);
        let (run, _) = self.run(p, &mut w, &[]);
        Execution::from_run(&run, &w)
    }

    /// The law runs on through the kicks: no replanning.
    fn execute_disturbed(
        &self,
        p: &Problem<D>,
        plan: &Plan<D>,
        kicks: &[Kick<D>],
    ) -> (Execution<D>, Recovery) {
        if plan.path.is_empty() {
            return (Execution::none(), Recovery::default());
        }
        let mut w = Watch::new(0.05);
        let (run, rec) = self.run(p, &mut w, kicks);
        (Execution::from_run(&run, &w), rec)
    }
}

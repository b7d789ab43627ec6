//! Disturbed executions: seeded impulses (instant velocity kicks) hit the plant while a plan
//! is executed, and the executor must recover.
//!
//! [`Impulses`] draws, per run, `count` kicks of size `magnitude · v_max` in uniformly random
//! directions at uniformly random times in the first [`Impulses::window_s`] seconds: the
//! shortest time in which any motion under the limits can go from the start to the goal, so
//! that every planner's motion is still under way when it is kicked. The schedule depends on
//! the problem and the seed only, so every planner of one trial gets the same kicks.
//!
//! A feedback law (the navigation function's) just runs on through the kicks: its command is a
//! function of the state. A path is followed by the shared [`Tracker`] as in
//! [`super::execute::track`]; after a kick, as soon as the tracking error `|q − r(t)|` exceeds
//! [`replan_error`] (a quarter of the braking distance at the speed limit,
//! `v_max²/(8 a_max)`), the executor brakes the plant to rest (`u = −ω q̇`, clipped at
//! `a_max`, `ω = 4 a_max/v_max` as the tracker's), plans again from where it stopped with the
//! same planner, and tracks the new path from rest. A kick after which the error stays below
//! the threshold is left to the tracker's PD loop. Planning is instantaneous in simulated time
//! (the robot waits at rest while it plans); its wall time is counted apart ([`Recovery`]).

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::control::ControlError;
use crate::sim::point_mass::{Kick, Leg, Motion};
use crate::sim::{PointControl, PointFeedback, SimOptions};
use crate::world::Actuation;

use super::execute::{Execution, Tracker, Watch};
use super::{Plan, PlannerError, Problem, dist};

/// The seeded disturbance model (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impulses {
    /// Kicks per run.
    pub count: usize,
    /// Each kick's size, as a fraction of the execution's speed limit `v_max`.
    pub magnitude: f64,
}

/// Mixed into the trial's seed, so that the kicks are not drawn from the planner's stream.
const SALT: u64 = 0x6b69_636b_7300_0000;

/// `N,MAG`, what [`Impulses::parse`] reads back to the same value.
impl std::fmt::Display for Impulses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.count, self.magnitude)
    }
}

impl Impulses {
    /// The kick size when none is given: half the speed limit.
    pub const DEFAULT_MAGNITUDE: f64 = 0.5;
    /// The most kicks per run.
    pub const MAX_COUNT: usize = 1000;
    /// The largest kick, in units of `v_max`.
    pub const MAX_MAGNITUDE: f64 = 10.0;

    /// `N` or `N,MAG`: `N` kicks (1 to [`Impulses::MAX_COUNT`]) of `MAG` × `v_max` (a number in
    /// (0, [`Impulses::MAX_MAGNITUDE`]]; [`Impulses::DEFAULT_MAGNITUDE`] if omitted).
    pub fn parse(s: &str) -> Result<Impulses, PlannerError> {
        let (n, m) = match s.split_once(',') {
            Some((n, m)) => (n.trim(), Some(m.trim())),
            None => (s.trim(), None),
        };
        let count = n
            .parse::<usize>()
            .ok()
            .filter(|c| (1..=Self::MAX_COUNT).contains(c))
            .ok_or_else(|| PlannerError::Kicks(s.to_string()))?;
        let magnitude = match m {
            None => Self::DEFAULT_MAGNITUDE,
            Some(m) => m
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0 && *x <= Self::MAX_MAGNITUDE)
                .ok_or_else(|| PlannerError::KickSize(s.to_string()))?,
        };
        Ok(Impulses { count, magnitude })
    }

    /// The window of the kicks: the shortest time from rest at the start to rest at the goal
    /// under `|u| ≤ a_max`, `|q̇| ≤ v_max` (bang–coast–bang along the straight line), a lower
    /// bound on every planner's execution time.
    pub fn window_s<const D: usize>(p: &Problem<D>) -> f64 {
        let (a, v) = limits(p.limits);
        let d = dist(&p.start, &p.goal);
        if d >= v * v / a {
            d / v + v / a
        } else {
            2.0 * (d / a).sqrt()
        }
    }

    /// The kicks of one run of `p` with `seed`, in time order.
    pub fn schedule<const D: usize>(&self, p: &Problem<D>, seed: u64) -> Vec<Kick<D>> {
        let mut rng = StdRng::seed_from_u64(seed ^ SALT);
        let (_, v) = limits(p.limits);
        let window = Self::window_s(p);
        let size = self.magnitude * v;
        let mut kicks: Vec<Kick<D>> = (0..self.count)
            .map(|_| {
                let t = rng.random_range(0.0..1.0) * window;
                // A uniform direction: a point of the cube kept when inside the unit ball.
                let dir = loop {
                    let x: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                    let n = x.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if n > 1e-3 && n <= 1.0 {
                        break x.map(|c| c / n);
                    }
                };
                Kick {
                    t,
                    dv: dir.map(|c| c * size),
                }
            })
            .collect();
        kicks.sort_by(|a, b| a.t.total_cmp(&b.t));
        kicks
    }
}

/// `(a_max, v_max)` of resolved limits.
fn limits(l: Actuation) -> (f64, f64) {
    (l.acceleration.unwrap_or(1.0), l.speed.unwrap_or(1.0))
}

/// The tracking error beyond which a kicked path tracker stops and plans again:
/// `v_max²/(8 a_max)`, a quarter of the braking distance at the speed limit.
pub fn replan_error(l: Actuation) -> f64 {
    let (a, v) = limits(l);
    v * v / (8.0 * a)
}

/// What the disturbances did to one execution.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Recovery {
    /// Kicks applied (those before the motion ended).
    pub disturbances: usize,
    /// Kicks recovered from: kicks after which the motion came to the goal without touching a
    /// true shape (every kick when the motion arrives and touches nothing after the first;
    /// none when it does not arrive).
    pub recoveries: usize,
    /// Times the executor planned again.
    pub replans: usize,
    /// Wall time of those plans, s.
    pub replan_s: f64,
}

impl Recovery {
    /// The kicks at `kicked_at` (s) of a motion that did or did not reach the goal, whose last
    /// contact with a true shape was at `last_contact_s` (−∞ without contact).
    pub fn of(kicked_at: &[f64], reached: bool, last_contact_s: f64) -> Recovery {
        Recovery {
            disturbances: kicked_at.len(),
            recoveries: if reached {
                kicked_at.iter().filter(|&&t| t > last_contact_s).count()
            } else {
                0
            },
            ..Default::default()
        }
    }
}

/// A feedback law run from rest at `start` with the kicks applied; the run, the kick times,
/// and the time of its last contact.
pub fn run_kicked<const D: usize, F: PointFeedback<D> + ?Sized>(
    f: &F,
    goal: [f64; D],
    clearance: &dyn Fn(&[f64; D]) -> f64,
    start: &[f64; D],
    o: &SimOptions,
    w: &mut Watch<D>,
    kicks: &[Kick<D>],
) -> (crate::sim::Run, Recovery) {
    let mut m = match Motion::start(f, goal, clearance, start, o, w) {
        Ok(m) => m,
        Err(run) => return (*run, Recovery::default()),
    };
    let mut kicked_at = Vec::new();
    for k in kicks.iter().take_while(|k| k.t < o.max_time_s) {
        if m.advance(f, k.t, w, &mut |_| false) != Leg::Until {
            break;
        }
        m.kick(f, &k.dv, w);
        kicked_at.push(m.t);
    }
    m.advance(f, o.max_time_s, w, &mut |_| false);
    w.finish();
    let rec = Recovery::of(&kicked_at, m.reached(), m.last_contact_s);
    (m.finish(), rec)
}

/// A [`Tracker`] whose reference starts at time `t0`.
struct Shifted<const D: usize> {
    tr: Tracker<D>,
    t0: f64,
}

impl<const D: usize> PointFeedback<D> for Shifted<D> {
    fn feedback(
        &self,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        self.tr.feedback_at(0.0, q, dq)
    }

    fn feedback_at(
        &self,
        t: f64,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        self.tr.feedback_at(t - self.t0, q, dq)
    }
}

/// Braking to rest: `u = −ω q̇` (the plant clips it at `a_max`).
struct Brake {
    omega: f64,
}

impl<const D: usize> PointFeedback<D> for Brake {
    fn feedback(
        &self,
        _q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        Ok(Some(PointControl {
            u: dq.map(|v| -self.omega * v),
            phi: 0.0,
        }))
    }
}

/// Execute `plan`'s path with the [`Tracker`] while `kicks` hit the plant; `replan(problem,
/// k)` plans the `k`-th new path (k = 1, 2, ...) from where the plant came to rest (see the
/// module documentation). Without kicks, the same execution as [`super::execute::track`].
pub fn track_disturbed<const D: usize>(
    p: &Problem<D>,
    plan: &Plan<D>,
    kicks: &[Kick<D>],
    replan: &mut dyn FnMut(&Problem<D>, usize) -> Plan<D>,
) -> (Execution<D>, Recovery) {
    let Some(start) = plan.path.first() else {
        return (Execution::none(), Recovery::default());
    };
    let (a, v) = limits(p.limits);
    let mut tr = Shifted {
        tr: Tracker::new(&plan.path, p.limits),
        t0: 0.0,
    };
    let mut deadline = tr.t0 + tr.tr.duration + 10.0 * v / a + 5.0;
    let o = SimOptions {
        kp: 1.0,
        kd: 0.0,
        tolerance: p.tolerance,
        max_time_s: deadline,
        max_step_s: 0.05,
        limits: p.limits,
        record: false,
        ..Default::default()
    };
    let brake = Brake { omega: 4.0 * a / v };
    let e_max = replan_error(p.limits);
    let mut w = Watch::new(0.05);
    let clearance = |q: &[f64; D]| p.world.clearance(q).0;
    let mut m = match Motion::start(&tr, p.goal, &clearance, start, &o, &mut w) {
        Ok(m) => m,
        Err(run) => {
            w.finish();
            return (Execution::from_run(&run, &w), Recovery::default());
        }
    };
    let (mut next, mut kicked_at) = (0usize, Vec::new());
    let (mut armed, mut braking) = (false, false);
    let (mut replans, mut replan_s) = (0usize, 0.0);
    loop {
        let tk = kicks.get(next).map_or(f64::INFINITY, |k| k.t);
        let until = tk.min(deadline);
        let leg = if braking {
            m.advance(&brake, until, &mut w, &mut |s| {
                s.dq.iter().map(|x| x * x).sum::<f64>().sqrt() <= 1e-3 * v
            })
        } else {
            m.advance(&tr, until, &mut w, &mut |s| {
                armed && dist(&s.q, &tr.tr.reference(s.t - tr.t0).0) > e_max
            })
        };
        match leg {
            Leg::Reached | Leg::Ended => break,
            Leg::Until if tk <= deadline && next < kicks.len() => {
                let f: &dyn PointFeedback<D> = if braking { &brake } else { &tr };
                m.kick(f, &kicks[next].dv, &mut w);
                kicked_at.push(m.t);
                next += 1;
                armed = true;
            }
            Leg::Until => break,
            Leg::Event if !braking => {
                braking = true;
                deadline = deadline.max(m.t + 10.0 * v / a + 5.0);
            }
            Leg::Event => {
                replans += 1;
                let here = Problem { start: m.q, ..*p };
                let again = replan(&here, replans);
                replan_s += again.time_s;
                if again.path.is_empty() {
                    break;
                }
                tr = Shifted {
                    tr: Tracker::new(&again.path, p.limits),
                    t0: m.t,
                };
                deadline = tr.t0 + tr.tr.duration + 10.0 * v / a + 5.0;
                braking = false;
                armed = false;
            }
        }
    }
    w.finish();
    let mut rec = Recovery::of(&kicked_at, m.reached(), m.last_contact_s);
    rec.replans = replans;
    rec.replan_s = replan_s;
    let run = m.finish();
    (Execution::from_run(&run, &w), rec)
}

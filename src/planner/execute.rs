//! Executing plans on one plant: every planner's motion is run on the same unit mass, with
//! the same actuation limits ([`Actuation`]), the same integrator ([`crate::sim::ode`]) and
//! the same clearance checks, so that executed motions are compared, not only paths.
//!
//! A path is executed by the one [`Tracker`]: a reference moves along the polyline with a
//! trapezoidal speed profile (speed at most 80 % of `v_max`, tangential acceleration at most
//! half of `a_max`, slowed at every corner so that the turn needs at most half of `a_max`
//! sideways, at rest at both ends), and a PD loop with feedforward,
//! `u = r̈ + K_p (r − q) + K_d (ṙ − q̇)`, critically damped at `ω = 4 a_max / v_max`, follows it;
//! the plant clips what exceeds its limits. A feedback law (the navigation function's) is
//! executed by itself instead ([`FeedbackLaw`], found through
//! [`Planner::feedback_law`]). [`execute`],
//! [`execute_disturbed`] and [`first_command_s`] choose between the two for any planner.

use crate::control::ControlError;
use crate::sim::{Observer, PointControl, PointFeedback, Run, Sample, SimOptions};
use crate::world::Actuation;

use super::{Plan, Planner, Problem, Termination, dist};

/// A planner that is a feedback law (natmo's `navfn`): it is executed by running the law on
/// the plant, not by tracking its path, and its first command needs no plan.
pub trait FeedbackLaw<const D: usize>: Sync {
    /// Run the law from the problem's start (`plan` is its own motion from there).
    fn execute(&self, problem: &Problem<D>, plan: &Plan<D>) -> Execution<D>;
    /// Run the law while `kicks` hit the plant: it runs on through them, no replanning.
    fn execute_disturbed(
        &self,
        problem: &Problem<D>,
        plan: &Plan<D>,
        kicks: &[crate::sim::point_mass::Kick<D>],
    ) -> (Execution<D>, super::disturb::Recovery);
    /// Seconds from the query to the first command: one evaluation of the law.
    fn first_command_s(&self, problem: &Problem<D>) -> f64;
}

/// Execute `planner`'s plan on the unit-mass plant with the problem's limits: a feedback law
/// runs itself; any other plan is followed by the shared [`Tracker`].
pub fn execute<const D: usize>(
    planner: &dyn Planner<D>,
    problem: &Problem<D>,
    plan: &Plan<D>,
) -> Execution<D> {
    match planner.feedback_law() {
        Some(f) => f.execute(problem, plan),
        None => track_plan(problem, plan),
    }
}

/// Execute `planner`'s plan while `kicks` hit the plant ([`super::disturb`]): a feedback
/// law runs on through the kicks; otherwise the shared tracker follows the path and, when a
/// kick throws it farther than [`super::disturb::replan_error`] off its reference, brakes
/// to rest and asks `planner` again from there (the `k`-th new plan with seed `seed + k`,
/// under `stop`).
pub fn execute_disturbed<const D: usize>(
    planner: &dyn Planner<D>,
    problem: &Problem<D>,
    plan: &Plan<D>,
    kicks: &[crate::sim::point_mass::Kick<D>],
    stop: Termination,
    seed: u64,
) -> (Execution<D>, super::disturb::Recovery) {
    match planner.feedback_law() {
        Some(f) => f.execute_disturbed(problem, plan, kicks),
        None => super::disturb::track_disturbed(problem, plan, kicks, &mut |q, k| {
            planner.solve(q, stop, seed.wrapping_add(k as u64))
        }),
    }
}

/// Seconds from the query to the first command the robot can act on: a path must be planned
/// first (the plan's time); a feedback law answers at once.
pub fn first_command_s<const D: usize>(
    planner: &dyn Planner<D>,
    problem: &Problem<D>,
    plan: &Plan<D>,
) -> f64 {
    match planner.feedback_law() {
        Some(f) => f.first_command_s(problem),
        None => plan.time_s,
    }
}

/// How a plan's execution went.
#[derive(Clone, Debug, PartialEq)]
pub struct Execution<const D: usize> {
    /// Whether the motion came to the goal (within the problem's tolerance).
    pub reached: bool,
    /// Whether the motion touched a true shape (clearance ≤ 0 at some checked point).
    pub contact: bool,
    /// Simulated time until the goal (or until it gave up), s.
    pub time_s: f64,
    /// The length of the executed motion.
    pub length: f64,
    /// Smallest clearance along the motion.
    pub min_clearance: f64,
    /// Time-averaged clearance along the motion.
    pub mean_clearance: f64,
    /// Peak `|u|`, m/s².
    pub max_u: f64,
    /// `∫|u| dt`, m/s.
    pub effort: f64,
    /// `∫|u̇|² dt`, m²/s⁵.
    pub jerk: f64,
    /// Seconds during which the plant clipped the command.
    pub saturated_s: f64,
    /// Peak speed, m/s.
    pub max_speed: f64,
    /// The motion, sampled.
    pub trajectory: Vec<[f64; D]>,
}

impl<const D: usize> Execution<D> {
    /// No motion (a plan without a path).
    pub fn none() -> Self {
        Execution {
            reached: false,
            contact: false,
            time_s: 0.0,
            length: 0.0,
            min_clearance: f64::NAN,
            mean_clearance: f64::NAN,
            max_u: f64::NAN,
            effort: 0.0,
            jerk: 0.0,
            saturated_s: 0.0,
            max_speed: 0.0,
            trajectory: Vec::new(),
        }
    }

    /// The execution of a simulated run, with the statistics a [`Watch`] collected.
    pub fn from_run(run: &Run, w: &Watch<D>) -> Self {
        Execution {
            reached: run.reached,
            contact: !(run.min_clearance > 0.0),
            time_s: run.time_s,
            length: w.length,
            min_clearance: run.min_clearance,
            mean_clearance: if run.time_s > 0.0 {
                w.clearance_dt / run.time_s
            } else {
                run.min_clearance
            },
            max_u: run.max_u,
            effort: run.effort,
            jerk: run.jerk,
            saturated_s: run.saturated_s,
            max_speed: run.max_speed,
            trajectory: w.points.clone(),
        }
    }
}

/// An observer that measures the executed length and time-averaged clearance, and keeps the
/// motion sampled at most `every` seconds apart.
#[derive(Clone, Debug, Default)]
pub struct Watch<const D: usize> {
    /// Sampling interval of `points`, s.
    pub every: f64,
    /// Executed length so far.
    pub length: f64,
    /// `∫ clearance dt` so far.
    pub clearance_dt: f64,
    /// The motion, sampled.
    pub points: Vec<[f64; D]>,
    last: Option<Sample<D>>,
    last_kept: f64,
}

impl<const D: usize> Watch<D> {
    /// A watch keeping a point at least every `every` seconds.
    pub fn new(every: f64) -> Self {
        Watch {
            every,
            ..Default::default()
        }
    }

    /// Keep the final point too.
    pub fn finish(&mut self) {
        if let Some(l) = self.last
            && self.points.last() != Some(&l.q)
        {
            self.points.push(l.q);
        }
    }
}

impl<const D: usize> Observer<D> for Watch<D> {
    fn observe(&mut self, s: &Sample<D>) {
        match self.last {
            None => self.points.push(s.q),
            Some(l) => {
                self.length += dist(&l.q, &s.q);
                self.clearance_dt += 0.5 * (l.clearance + s.clearance) * (s.t - l.t);
                if s.t - self.last_kept >= self.every {
                    self.points.push(s.q);
                    self.last_kept = s.t;
                }
            }
        }
        self.last = Some(*s);
    }
}

/// The limits an execution uses: the problem's, or where it sets none, `0.1·R` m/s² and
/// `0.1·R` m/s with `R` the workspace's radius (about 20 s to cross the workspace).
pub fn resolve(limits: Actuation, radius: f64) -> Actuation {
    let d = 0.1 * radius.max(1e-9);
    Actuation {
        acceleration: Some(limits.acceleration.unwrap_or(d)),
        speed: Some(limits.speed.unwrap_or(d)),
    }
}

/// One phase of the reference's speed profile: from time `t0`, arc length `s0`, speed `v0`,
/// constant tangential acceleration `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Phase {
    t0: f64,
    s0: f64,
    v0: f64,
    a: f64,
}

/// The path-tracking controller of every planner's path (see the module documentation).
pub struct Tracker<const D: usize> {
    path: Vec<[f64; D]>,
    /// Arc length at each waypoint.
    cum: Vec<f64>,
    phases: Vec<Phase>,
    /// The reference's duration, s.
    pub duration: f64,
    kp: f64,
    kd: f64,
}

impl<const D: usize> Tracker<D> {
    /// A tracker of `path` (repeated waypoints are dropped) under `limits` (both set).
    pub fn new(path: &[[f64; D]], limits: Actuation) -> Self {
        let a_max = limits.acceleration.unwrap_or(1.0);
        let v_max = limits.speed.unwrap_or(1.0);
        let (at, alat, vc) = (0.5 * a_max, 0.5 * a_max, 0.8 * v_max);
        let mut pts: Vec<[f64; D]> = Vec::with_capacity(path.len());
        for p in path {
            if pts.last().is_none_or(|l| dist(l, p) > 0.0) {
                pts.push(*p);
            }
        }
        let n = pts.len();
        let seg: Vec<f64> = pts.windows(2).map(|w| dist(&w[0], &w[1])).collect();
        let mut cum = vec![0.0; n];
        for i in 1..n {
            cum[i] = cum[i - 1] + seg[i - 1];
        }
        // Speed caps at the waypoints: at rest at the ends, corners slowed.
        let mut w = vec![vc; n];
        if n > 0 {
            w[0] = 0.0;
            w[n - 1] = 0.0;
        }
        for i in 1..n.saturating_sub(1) {
            let (a, b) = (seg[i - 1], seg[i]);
            let dot: f64 = (0..D)
                .map(|k| (pts[i][k] - pts[i - 1][k]) * (pts[i + 1][k] - pts[i][k]))
                .sum::<f64>()
                / (a * b);
            let turn = dot.clamp(-1.0, 1.0).acos();
            let half = (0.5 * turn).tan();
            let r = if half > 1e-12 {
                0.5 * a.min(b) / half
            } else {
                f64::INFINITY
            };
            w[i] = w[i].min((alat * r).sqrt());
        }
        for i in 0..n.saturating_sub(1) {
            w[i + 1] = w[i + 1].min((w[i] * w[i] + 2.0 * at * seg[i]).sqrt());
        }
        for i in (0..n.saturating_sub(1)).rev() {
            w[i] = w[i].min((w[i + 1] * w[i + 1] + 2.0 * at * seg[i]).sqrt());
        }
        let mut phases = Vec::new();
        let mut t = 0.0;
        for i in 0..n.saturating_sub(1) {
            let (va, vb, l) = (w[i], w[i + 1], seg[i]);
            let vp = vc
                .min(((2.0 * at * l + va * va + vb * vb) / 2.0).sqrt())
                .max(va.max(vb));
            let d1 = ((vp * vp - va * va) / (2.0 * at)).max(0.0);
            let d3 = ((vp * vp - vb * vb) / (2.0 * at)).max(0.0);
            let d2 = (l - d1 - d3).max(0.0);
            let mut s = cum[i];
            for (dur, v0, a, len) in [
                ((vp - va) / at, va, at, d1),
                (if vp > 0.0 { d2 / vp } else { 0.0 }, vp, 0.0, d2),
                ((vp - vb) / at, vp, -at, d3),
            ] {
                if dur > 0.0 {
                    phases.push(Phase {
                        t0: t,
                        s0: s,
                        v0,
                        a,
                    });
                    t += dur;
                    s += len;
                }
            }
        }
        let omega = 4.0 * a_max / v_max;
        Tracker {
            path: pts,
            cum,
            phases,
            duration: t,
            kp: omega * omega,
            kd: 2.0 * omega,
        }
    }

    /// The reference at time `t`: position, velocity and acceleration.
    pub fn reference(&self, t: f64) -> ([f64; D], [f64; D], [f64; D]) {
        let total = self.cum.last().copied().unwrap_or(0.0);
        let (s, v, a) = if t >= self.duration || self.phases.is_empty() {
            (total, 0.0, 0.0)
        } else {
            let j = self.phases.partition_point(|p| p.t0 <= t).saturating_sub(1);
            let p = self.phases[j];
            let dt = (t - p.t0).max(0.0);
            (
                (p.s0 + p.v0 * dt + 0.5 * p.a * dt * dt).min(total),
                (p.v0 + p.a * dt).max(0.0),
                p.a,
            )
        };
        let Some(first) = self.path.first() else {
            return ([0.0; D], [0.0; D], [0.0; D]);
        };
        if self.path.len() < 2 {
            return (*first, [0.0; D], [0.0; D]);
        }
        let i = self
            .cum
            .partition_point(|&c| c <= s)
            .clamp(1, self.path.len() - 1);
        let (p0, p1) = (self.path[i - 1], self.path[i]);
        let len = self.cum[i] - self.cum[i - 1];
        let dir: [f64; D] = std::array::from_fn(|k| (p1[k] - p0[k]) / len);
        let f = (s - self.cum[i - 1]).clamp(0.0, len);
        (
            std::array::from_fn(|k| p0[k] + dir[k] * f),
            dir.map(|d| d * v),
            dir.map(|d| d * a),
        )
    }
}

impl<const D: usize> PointFeedback<D> for Tracker<D> {
    fn feedback(
        &self,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        self.feedback_at(0.0, q, dq)
    }

    fn feedback_at(
        &self,
        t: f64,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        let (r, dr, ddr) = self.reference(t);
        Ok(Some(PointControl {
            u: std::array::from_fn(|k| {
                ddr[k] + self.kp * (r[k] - q[k]) + self.kd * (dr[k] - dq[k])
            }),
            phi: 0.0,
        }))
    }
}

/// Execute `path` with the [`Tracker`] on the plant with `p.limits`, from rest at the path's
/// start; the run ends at the goal (within the tolerance) or a settling time after the
/// reference has stopped.
pub fn track<const D: usize>(p: &Problem<D>, path: &[[f64; D]]) -> Execution<D> {
    if path.is_empty() {
        return Execution::none();
    }
    let tr = Tracker::new(path, p.limits);
    let (a, v) = (
        p.limits.acceleration.unwrap_or(1.0),
        p.limits.speed.unwrap_or(1.0),
    );
    let o = SimOptions {
        kp: 1.0,
        kd: 0.0,
        tolerance: p.tolerance,
        max_time_s: tr.duration + 10.0 * v / a + 5.0,
        max_step_s: 0.05,
        limits: p.limits,
        record: false,
        ..Default::default()
    };
    let mut w = Watch::new(0.05);
    let clearance = |q: &[f64; D]| p.world.clearance(q).0;
    let run = crate::sim::simulate_observed(&tr, p.goal, &clearance, &path[0], &o, &mut w);
    w.finish();
    Execution::from_run(&run, &w)
}

/// The default execution of a plan: its path by the [`Tracker`].
pub fn track_plan<const D: usize>(p: &Problem<D>, plan: &Plan<D>) -> Execution<D> {
    track(p, &plan.path)
}

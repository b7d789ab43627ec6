//! A unit point mass under the natural-motion law `q̈ = −K_p ∇φ(q) − K_d q̇`.
//!
//! Integrated by the shared Dormand–Prince integrator ([`crate::sim::ode`]). A step is
//! rejected (and quartered) when any of its stages leaves the fitted free space, so the
//! integrator never steps through a boundary; the energy argument (`½|q̇|² + K_p φ < K_p`
//! from rest) says the exact motion never reaches one. Clearance is measured against the
//! *true* shapes at every accepted step and on the integrator's interpolant inside it.
//!
//! The plant can carry actuation limits ([`Actuation`]): the command is saturated to
//! `|u| ≤ a_max` and, at `|q̇| ≥ v_max`, the part of it that would speed the mass up is
//! removed. Whatever law drives it obeys them; the laws of [`crate::control::limited`] are built
//! so that the plant never has to clip.

use serde::{Deserialize, Serialize};

use super::ode::{End, Flow, OdeOptions, StageError, System, integrate_from};
use crate::control::point::{NaturalMotion, PointFeedback};
use crate::nav::NavigationFunction;
use crate::world::Actuation;

/// Simulation settings.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Proportional gain `K_p`.
    pub kp: f64,
    /// Damping gain `K_d`.
    pub kd: f64,
    /// `reached` when within this distance of the goal.
    pub tolerance: f64,
    /// Give up after this much simulated time, s.
    pub max_time_s: f64,
    /// Largest step, s (trajectory samples are at most twice this apart).
    pub max_step_s: f64,
    /// Relative error tolerance of the integrator.
    pub rtol: f64,
    /// Absolute error tolerance of the integrator (in units of the world).
    pub atol: f64,
    /// Keep the trajectory.
    pub record: bool,
    /// The plant's actuation limits (none by default).
    pub limits: Actuation,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            kp: 1.0,
            kd: 2.0,
            tolerance: 1e-3,
            max_time_s: 300.0,
            max_step_s: 0.05,
            rtol: 1e-7,
            atol: 1e-9,
            record: true,
            limits: Actuation::default(),
        }
    }
}

/// One simulated run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Where it started (at rest).
    pub start: Vec<f64>,
    /// Whether it came within the tolerance of the goal.
    pub reached: bool,
    /// Whether it touched a true obstacle or left the true workspace.
    pub collided: bool,
    /// Accepted integrator steps.
    pub steps: usize,
    /// Simulated time until reaching the goal (or giving up), s.
    pub time_s: f64,
    /// Smallest clearance to the true shapes along the way.
    pub min_clearance: f64,
    /// Final distance to the goal.
    pub final_distance: f64,
    /// Positions, at most `2 · max_step_s` apart in time (empty unless recorded).
    pub trajectory: Vec<Vec<f64>>,
    /// Largest energy `½|q̇|² + K_p φ` seen, divided by `K_p` (stays below 1).
    pub max_energy_ratio: f64,
    /// Largest `|u|` the plant applied at the accepted states, m/s² (the peak command).
    pub max_u: f64,
    /// Control effort `∫|u| dt`, m/s.
    #[serde(default)]
    pub effort: f64,
    /// `∫|u̇|² dt`, m²/s⁵ (`u̇` by differences between accepted steps): the jerk.
    #[serde(default)]
    pub jerk: f64,
    /// Seconds during which the plant clipped the command to its limits.
    #[serde(default)]
    pub saturated_s: f64,
    /// Largest speed `|q̇|`, m/s.
    #[serde(default)]
    pub max_speed: f64,
    /// Why the run stopped early, when its controller failed (a remote service that did not
    /// answer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// Why the integration ended before the goal and the time limit, when it did: the
    /// integrator gave up (its step fell below the smallest, or it ran out of steps), with
    /// where and how fast.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
}

/// Simulate from rest at `start` toward the navigation function's destination, under
/// [`NaturalMotion`] with `o.kp`, `o.kd`. `clearance` gives the signed distance to the
/// nearest true boundary (negative in collision).
pub fn simulate<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    clearance: &dyn Fn(&[f64; D]) -> f64,
    start: &[f64; D],
    o: &SimOptions,
) -> Run {
    let f = NaturalMotion {
        nav,
        kp: o.kp,
        kd: o.kd,
    };
    simulate_with(&f, nav.destination(), clearance, start, o)
}

/// One state of a run, at the start and after every accepted step: what an [`Observer`]
/// sees (a Rerun logger, a recorder, the arena's metrics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const D: usize> {
    /// Simulated time, s.
    pub t: f64,
    /// Accepted steps so far.
    pub step: usize,
    /// Position.
    pub q: [f64; D],
    /// Velocity.
    pub dq: [f64; D],
    /// `φ(q)`.
    pub phi: f64,
    /// The control at this state, m/s².
    pub u: [f64; D],
    /// Signed distance to the nearest true boundary.
    pub clearance: f64,
}

/// Watches a run as it goes: called with the start and with every accepted step.
pub trait Observer<const D: usize> {
    /// One more state.
    fn observe(&mut self, s: &Sample<D>);
}

/// An observer that keeps every sample.
impl<const D: usize> Observer<D> for Vec<Sample<D>> {
    fn observe(&mut self, s: &Sample<D>) {
        self.push(*s);
    }
}

/// Simulate from rest at `start` toward `goal` under any [`PointFeedback`] (`o.kp` scales the
/// energy ratio; the gains are the feedback's own).
pub fn simulate_with<const D: usize, F: PointFeedback<D> + ?Sized>(
    f: &F,
    goal: [f64; D],
    clearance: &dyn Fn(&[f64; D]) -> f64,
    start: &[f64; D],
    o: &SimOptions,
) -> Run {
    simulate_observed(f, goal, clearance, start, o, &mut NoObserver)
}

/// An observer that keeps nothing.
pub struct NoObserver;

impl<const D: usize> Observer<D> for NoObserver {
    fn observe(&mut self, _: &Sample<D>) {}
}

/// The unit-mass plant under a feedback, as a [`System`] for the shared integrator: state
/// `(q, q̇)`, `q̈` = the command after the plant's [`Actuation`] limits.
struct PointPlant<'a, F: ?Sized, const D: usize> {
    f: &'a F,
    limits: Actuation,
}

/// One evaluation of the plant: `φ`, the command, and what the plant applied.
#[derive(Clone, Copy, Debug)]
struct PlantStage<const D: usize> {
    phi: f64,
    u: [f64; D],
    clipped: bool,
}

impl<const D: usize, F: PointFeedback<D> + ?Sized> System for PointPlant<'_, F, D> {
    type Aux = PlantStage<D>;
    fn dim(&self) -> usize {
        2 * D
    }
    fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<PlantStage<D>, StageError> {
        let q: [f64; D] = std::array::from_fn(|i| y[i]);
        let dq: [f64; D] = std::array::from_fn(|i| y[D + i]);
        match self.f.feedback_at(t, &q, &dq) {
            Ok(Some(c)) => {
                let mut u = c.u;
                let clipped = self.limits.apply(&mut u, &dq);
                dy[..D].copy_from_slice(&dq);
                dy[D..].copy_from_slice(&u);
                Ok(PlantStage {
                    phi: c.phi,
                    u,
                    clipped,
                })
            }
            Ok(None) => Err(StageError::Outside),
            Err(e) => Err(StageError::Failed(e)),
        }
    }
}

use crate::linalg::norm;

/// [`simulate_with`], calling `obs` with the start and every accepted step.
///
/// The plant is the unit mass with `o.limits` (the command saturated, and speeding up past
/// the speed limit refused), integrated by [`crate::sim::ode`]. Each accepted step's
/// clearance to the true shapes is measured at its end and on the integrator's interpolant
/// at its middle, and at its quarters too when the step moves farther than that clearance.
pub fn simulate_observed<const D: usize, F: PointFeedback<D> + ?Sized>(
    f: &F,
    goal: [f64; D],
    clearance: &dyn Fn(&[f64; D]) -> f64,
    start: &[f64; D],
    o: &SimOptions,
    obs: &mut dyn Observer<D>,
) -> Run {
    let mut m = match Motion::start(f, goal, clearance, start, o, obs) {
        Ok(m) => m,
        Err(run) => return *run,
    };
    m.advance(f, o.max_time_s, obs, &mut |_| false);
    m.finish()
}

/// An instant change of velocity (an impulse on the unit mass): at time `t`, `q̇ += dv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kick<const D: usize> {
    /// When, s.
    pub t: f64,
    /// The velocity added, m/s.
    pub dv: [f64; D],
}

/// How a [`Motion::advance`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leg {
    /// Within the tolerance of the goal (the run is over).
    Reached,
    /// At the requested time.
    Until,
    /// The caller's condition held after a step.
    Event,
    /// The integration could not go on (a stage kept leaving the domain, too many steps, or
    /// the controller failed): the run is over.
    Ended,
}

/// One run of the plant in legs: the state, time and statistics carry over from one
/// [`Motion::advance`] to the next, the feedback may change between legs (a tracker that
/// replans), and [`Motion::kick`] changes the velocity between them. Each leg is a fresh
/// integration from the current state ([`crate::sim::ode::integrate_from`]), so a jump of
/// the state never reuses a stage computed before it. [`simulate_observed`] is one leg.
pub struct Motion<'a, const D: usize> {
    goal: [f64; D],
    clearance: &'a dyn Fn(&[f64; D]) -> f64,
    o: &'a SimOptions,
    start: [f64; D],
    /// Simulated time, s.
    pub t: f64,
    /// Position.
    pub q: [f64; D],
    /// Velocity.
    pub dq: [f64; D],
    min_clearance: f64,
    /// Time of the last step that touched a true shape (−∞ if none), s.
    pub last_contact_s: f64,
    traj: Vec<Vec<f64>>,
    stats: Effort,
    max_energy: f64,
    last_rec: f64,
    reached: bool,
    over: bool,
    steps: usize,
    failure: Option<String>,
    stopped: Option<String>,
}

impl<'a, const D: usize> Motion<'a, D> {
    /// A motion from rest at `start` under `f` (evaluated once at the start for the observer
    /// and the statistics); `Err` with the finished run when the start cannot be evaluated.
    pub fn start<F: PointFeedback<D> + ?Sized>(
        f: &F,
        goal: [f64; D],
        clearance: &'a dyn Fn(&[f64; D]) -> f64,
        start: &[f64; D],
        o: &'a SimOptions,
        obs: &mut dyn Observer<D>,
    ) -> Result<Self, Box<Run>> {
        let plant = PointPlant {
            f,
            limits: o.limits,
        };
        let dist = |q: &[f64; D]| (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        let mut y0 = vec![0.0; 2 * D];
        y0[..D].copy_from_slice(start);
        let min_clearance = clearance(start);
        let reached = dist(start) < o.tolerance;
        let first = {
            let mut dy = vec![0.0; 2 * D];
            plant.eval(0.0, &y0, &mut dy)
        };
        let first = match first {
            Ok(s) => s,
            Err(e) => {
                return Err(Box::new(Run {
                    start: start.to_vec(),
                    reached: false,
                    collided: min_clearance.is_nan() || min_clearance < 0.0,
                    steps: 0,
                    time_s: 0.0,
                    min_clearance,
                    final_distance: dist(start),
                    trajectory: vec![start.to_vec()],
                    max_energy_ratio: f64::NAN,
                    max_u: f64::NAN,
                    failure: match e {
                        StageError::Failed(s) => Some(s),
                        StageError::Outside => None,
                    },
                    ..Default::default()
                }));
            }
        };
        let mut stats = Effort::default();
        stats.start(&first.u, first.clipped);
        obs.observe(&Sample {
            t: 0.0,
            step: 0,
            q: *start,
            dq: [0.0; D],
            phi: first.phi,
            u: first.u,
            clearance: min_clearance,
        });
        Ok(Motion {
            goal,
            clearance,
            o,
            start: *start,
            t: 0.0,
            q: *start,
            dq: [0.0; D],
            min_clearance,
            last_contact_s: if min_clearance > 0.0 {
                f64::NEG_INFINITY
            } else {
                0.0
            },
            traj: vec![start.to_vec()],
            stats,
            max_energy: f64::NAN.max(first.phi),
            last_rec: 0.0,
            reached,
            over: false,
            steps: 0,
            failure: None,
            stopped: None,
        })
    }

    /// Whether the run is over (at the goal, or the integration ended).
    pub fn is_over(&self) -> bool {
        self.reached || self.over
    }

    /// Whether the run came within the tolerance of the goal.
    pub fn reached(&self) -> bool {
        self.reached
    }

    /// Integrate under `f` from the current state until time `until`, the goal, or a step
    /// after which `stop` holds.
    pub fn advance<F: PointFeedback<D> + ?Sized>(
        &mut self,
        f: &F,
        until: f64,
        obs: &mut dyn Observer<D>,
        stop: &mut dyn FnMut(&Sample<D>) -> bool,
    ) -> Leg {
        if self.reached {
            return Leg::Reached;
        }
        if self.over {
            return Leg::Ended;
        }
        let plant = PointPlant {
            f,
            limits: self.o.limits,
        };
        let goal = self.goal;
        let dist = |q: &[f64; D]| (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        let mut y0 = vec![0.0; 2 * D];
        y0[..D].copy_from_slice(&self.q);
        y0[D..].copy_from_slice(&self.dq);
        let ode = OdeOptions {
            rtol: self.o.rtol,
            atol: self.o.atol.max(1e-300),
            max_step: self.o.max_step_s,
            ..Default::default()
        };
        let (o, clearance) = (self.o, self.clearance);
        let mut mid = [0.0; D];
        let mut event = false;
        let out = integrate_from(&plant, self.t, &y0, until, &ode, &mut |s| {
            let q1: [f64; D] = std::array::from_fn(|i| s.y1[i]);
            let dq1: [f64; D] = std::array::from_fn(|i| s.y1[D + i]);
            let c_end = clearance(&q1);
            s.interpolate(0.5, &mut mid);
            let mut c = c_end.min(clearance(&mid));
            let travel = (0..D)
                .map(|i| (s.y1[i] - s.y0[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            if c < travel {
                for th in [0.25, 0.75] {
                    s.interpolate(th, &mut mid);
                    c = c.min(clearance(&mid));
                }
            }
            self.min_clearance = crate::linalg::nan_min(self.min_clearance, c);
            let t = s.t1();
            if !(c > 0.0) {
                self.last_contact_s = t;
            }
            let a = s.aux;
            self.max_energy = crate::linalg::nan_max(
                self.max_energy,
                (0.5 * norm(&dq1).powi(2) + o.kp * a.phi) / o.kp,
            );
            self.stats.step(&a.u, a.clipped, s.h, norm(&dq1));
            let sample = Sample {
                t,
                step: self.steps + s.count,
                q: q1,
                dq: dq1,
                phi: a.phi,
                u: a.u,
                clearance: c_end,
            };
            obs.observe(&sample);
            if o.record && t - self.last_rec >= o.max_step_s * 0.999 {
                self.traj.push(q1.to_vec());
                self.last_rec = t;
            }
            (self.q, self.dq) = (q1, dq1);
            self.reached = dist(&q1) < o.tolerance;
            if self.reached {
                return Flow::Stop;
            }
            event = stop(&sample);
            if event { Flow::Stop } else { Flow::Continue }
        });
        self.steps += out.steps;
        self.t = out.t;
        match out.end {
            _ if self.reached => Leg::Reached,
            End::Stopped if event => Leg::Event,
            End::FinalTime => Leg::Until,
            // The last step of the leg fell below the smallest step only because the leg's
            // end was that close.
            End::StepTooSmall if until - out.t <= 1e-9 * until.abs().max(1.0) => Leg::Until,
            e => {
                let speed = self.dq.iter().map(|v| v * v).sum::<f64>().sqrt();
                if let End::Failed(s) = e {
                    self.failure = Some(s);
                    self.over = true;
                    return Leg::Ended;
                }
                self.stopped = Some(match e {
                    End::StepTooSmall => format!(
                        "the integrator's step fell below its smallest at t = {:.6} s, q = {}, \
                         |dq| = {speed:.3e} m/s: the field varies there faster than the \
                         integrator resolves (a boundary layer of phi thinner than double \
                         precision, met at speed)",
                        out.t,
                        crate::nav::census::fmt_point(&self.q)
                    ),
                    End::TooManySteps => {
                        format!(
                            "the integrator took its largest number of steps by t = {:.3} s",
                            out.t
                        )
                    }
                    End::OutsideAtStart => "the start is outside the fitted free space".to_string(),
                    other => format!("the integration ended: {other:?}"),
                });
                self.over = true;
                Leg::Ended
            }
        }
    }

    /// Add `dv` to the velocity now (an impulse), and evaluate `f` at the new state so that
    /// the observer sees it and the command's jump is not counted as jerk.
    pub fn kick<F: PointFeedback<D> + ?Sized>(
        &mut self,
        f: &F,
        dv: &[f64; D],
        obs: &mut dyn Observer<D>,
    ) {
        for i in 0..D {
            self.dq[i] += dv[i];
        }
        let plant = PointPlant {
            f,
            limits: self.o.limits,
        };
        let mut y = vec![0.0; 2 * D];
        y[..D].copy_from_slice(&self.q);
        y[D..].copy_from_slice(&self.dq);
        let mut dy = vec![0.0; 2 * D];
        if let Ok(s) = plant.eval(self.t, &y, &mut dy) {
            self.stats.restart(&s.u, s.clipped);
            obs.observe(&Sample {
                t: self.t,
                step: self.steps,
                q: self.q,
                dq: self.dq,
                phi: s.phi,
                u: s.u,
                clearance: (self.clearance)(&self.q),
            });
        }
    }

    /// The run.
    pub fn finish(self) -> Run {
        let goal = self.goal;
        let dist = |q: &[f64; D]| (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        let mut traj = self.traj;
        if self.o.record && traj.last().map(|p| p.as_slice()) != Some(&self.q[..]) {
            traj.push(self.q.to_vec());
        }
        if !self.o.record {
            traj.clear();
        }
        Run {
            start: self.start.to_vec(),
            reached: self.reached,
            collided: self.min_clearance.is_nan() || self.min_clearance < 0.0,
            steps: self.steps,
            time_s: self.t,
            min_clearance: self.min_clearance,
            final_distance: dist(&self.q),
            trajectory: traj,
            max_energy_ratio: self.max_energy,
            max_u: self.stats.max_u,
            effort: self.stats.effort,
            jerk: self.stats.jerk,
            saturated_s: self.stats.saturated_s,
            max_speed: self.stats.max_speed,
            failure: self.failure,
            stopped: self.stopped,
        }
    }
}

/// Control effort and smoothness of a run, accumulated over accepted steps.
#[derive(Clone, Debug, Default)]
pub struct Effort {
    /// Largest `|u|`.
    pub max_u: f64,
    /// `∫|u| dt` (trapezoidal).
    pub effort: f64,
    /// `∫|u̇|² dt`, `u̇` by differences between accepted steps.
    pub jerk: f64,
    /// Time during which the plant clipped the command.
    pub saturated_s: f64,
    /// Largest `|q̇|`.
    pub max_speed: f64,
    last_u: Vec<f64>,
    last_clipped: bool,
}

impl Effort {
    /// The first command.
    pub fn start(&mut self, u: &[f64], clipped: bool) {
        self.max_u = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        self.last_u = u.to_vec();
        self.last_clipped = clipped;
    }

    /// A new command after the state jumped (an impulse): it becomes the reference of the
    /// next step's difference, so the jump itself is not counted as jerk.
    pub fn restart(&mut self, u: &[f64], clipped: bool) {
        let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        self.max_u = crate::linalg::nan_max(self.max_u, n);
        self.last_u.clear();
        self.last_u.extend_from_slice(u);
        self.last_clipped = clipped;
    }

    /// One accepted step of length `h`, ending with command `u` and speed `speed`.
    pub fn step(&mut self, u: &[f64], clipped: bool, h: f64, speed: f64) {
        let n1 = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        let n0 = self.last_u.iter().map(|x| x * x).sum::<f64>().sqrt();
        let du2: f64 = u
            .iter()
            .zip(&self.last_u)
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        self.max_u = crate::linalg::nan_max(self.max_u, n1);
        self.effort += 0.5 * (n0 + n1) * h;
        if h > 0.0 {
            self.jerk += du2 / h;
        }
        if clipped || self.last_clipped {
            self.saturated_s += h;
        }
        self.max_speed = crate::linalg::nan_max(self.max_speed, speed);
        self.last_u.clear();
        self.last_u.extend_from_slice(u);
        self.last_clipped = clipped;
    }
}

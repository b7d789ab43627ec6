//! A unit point mass under the natural-motion law `q̈ = −K_p ∇φ(q) − K_d q̇`.
//!
//! Integrated by the Dormand–Prince 5(4) pair with error control. A step is rejected (and
//! quartered) when any of its stages leaves the fitted free space, so the integrator never
//! steps through a boundary; the energy argument (`½|q̇|² + K_p φ < K_p` from rest) says the
//! exact motion never reaches one. Clearance is measured against the *true* shapes at every
//! accepted step and at the Euler predictor of its midpoint (`q + (h/2)·q̇`).

use serde::{Deserialize, Serialize};

use crate::nav::NavigationFunction;
use crate::service::nav::natural_motion;

/// The control of a unit point mass at one state, and `φ` there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointControl<const D: usize> {
    /// The acceleration command, m/s².
    pub u: [f64; D],
    /// The navigation function at the state.
    pub phi: f64,
}

/// Where the control of a point mass comes from: computed in process ([`NaturalMotion`]) or
/// asked of a service over the bus (`natmo::bus::RemoteNav`).
pub trait PointFeedback<const D: usize>: Sync {
    /// The control at `(q, dq)`: `Ok(None)` when `q` is outside free space (the
    /// integrator rejects the stage and shortens the step), `Err` when the controller cannot
    /// answer (the run stops with that error).
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String>;
}

/// The natural-motion law `u = −K_p ∇φ − K_d q̇` of a navigation function, in process: the
/// same expression as the `natmo/nav/{world}` service ([`natural_motion`]).
pub struct NaturalMotion<'a, N: ?Sized> {
    /// The navigation function.
    pub nav: &'a N,
    /// `K_p`.
    pub kp: f64,
    /// `K_d`.
    pub kd: f64,
}

impl<const D: usize, N: NavigationFunction<D> + ?Sized> PointFeedback<D> for NaturalMotion<'_, N> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        if !self.nav.is_free(q) {
            return Ok(None);
        }
        let (phi, g) = self.nav.gradient(q);
        if !phi.is_finite() || g.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        Ok(Some(PointControl {
            u: natural_motion(self.kp, self.kd, &g, dq),
            phi,
        }))
    }
}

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
        }
    }
}

/// One simulated run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Largest `|u|` at the accepted states, m/s² (the peak command).
    pub max_u: f64,
    /// Why the run stopped early, when its controller failed (a remote service that did not
    /// answer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

type State<const D: usize> = ([f64; D], [f64; D]);

/// A stage: the state derivative and `φ`, `None` outside free space.
type Stage<const D: usize> = Option<(State<D>, f64)>;

fn deriv<const D: usize, F: PointFeedback<D> + ?Sized>(
    f: &F,
    s: &State<D>,
    failure: &mut Option<String>,
) -> Stage<D> {
    match f.feedback(&s.0, &s.1) {
        Ok(Some(c)) => Some(((s.1, c.u), c.phi)),
        Ok(None) => None,
        Err(e) => {
            failure.get_or_insert(e);
            None
        }
    }
}

fn axpy<const D: usize>(s: &State<D>, terms: &[(f64, &State<D>)], h: f64) -> State<D> {
    let mut out = *s;
    for (c, k) in terms {
        for i in 0..D {
            out.0[i] += h * c * k.0[i];
            out.1[i] += h * c * k.1[i];
        }
    }
    out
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

struct NoObserver;

impl<const D: usize> Observer<D> for NoObserver {
    fn observe(&mut self, _: &Sample<D>) {}
}

/// [`simulate_with`], calling `obs` with the start and every accepted step.
pub fn simulate_observed<const D: usize, F: PointFeedback<D> + ?Sized>(
    f: &F,
    goal: [f64; D],
    clearance: &dyn Fn(&[f64; D]) -> f64,
    start: &[f64; D],
    o: &SimOptions,
    obs: &mut dyn Observer<D>,
) -> Run {
    let mut failure: Option<String> = None;
    let dist = |q: &[f64; D]| (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
    let mut s: State<D> = (*start, [0.0; D]);
    let mut t = 0.0;
    let mut h: f64 = 1e-3;
    let mut steps = 0;
    let mut min_clearance = clearance(start);
    let mut traj = vec![start.to_vec()];
    let mut last_rec = 0.0;
    let mut reached = dist(start) < o.tolerance;
    let scale = o.atol.max(1e-300);
    let Some((mut k1, phi0)) = deriv(f, &s, &mut failure) else {
        return Run {
            start: start.to_vec(),
            reached: false,
            collided: min_clearance < 0.0,
            steps: 0,
            time_s: 0.0,
            min_clearance,
            final_distance: dist(start),
            trajectory: traj,
            max_energy_ratio: f64::NAN,
            max_u: f64::NAN,
            failure,
        };
    };
    let mut max_energy: f64 = phi0;
    let norm = |v: &[f64; D]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut max_u: f64 = norm(&k1.1);
    obs.observe(&Sample {
        t: 0.0,
        step: 0,
        q: s.0,
        dq: s.1,
        phi: phi0,
        u: k1.1,
        clearance: min_clearance,
    });
    // Dormand–Prince coefficients.
    const A21: f64 = 1.0 / 5.0;
    const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    while !reached && t < o.max_time_s && failure.is_none() {
        h = h.min(o.max_step_s).min(o.max_time_s - t).max(1e-12);
        let stages = (|| {
            let k2 = deriv(f, &axpy(&s, &[(A21, &k1)], h), &mut failure)?.0;
            let k3 = deriv(f, &axpy(&s, &[(A3[0], &k1), (A3[1], &k2)], h), &mut failure)?.0;
            let k4 = deriv(
                f,
                &axpy(&s, &[(A4[0], &k1), (A4[1], &k2), (A4[2], &k3)], h),
                &mut failure,
            )?
            .0;
            let k5 = deriv(
                f,
                &axpy(
                    &s,
                    &[(A5[0], &k1), (A5[1], &k2), (A5[2], &k3), (A5[3], &k4)],
                    h,
                ),
                &mut failure,
            )?
            .0;
            let k6 = deriv(
                f,
                &axpy(
                    &s,
                    &[
                        (A6[0], &k1),
                        (A6[1], &k2),
                        (A6[2], &k3),
                        (A6[3], &k4),
                        (A6[4], &k5),
                    ],
                    h,
                ),
                &mut failure,
            )?
            .0;
            let next = axpy(
                &s,
                &[
                    (B[0], &k1),
                    (B[2], &k3),
                    (B[3], &k4),
                    (B[4], &k5),
                    (B[5], &k6),
                ],
                h,
            );
            let (k7, phi7) = deriv(f, &next, &mut failure)?;
            Some((next, [k2, k3, k4, k5, k6, k7], phi7))
        })();
        let Some((next, ks, phi)) = stages else {
            if failure.is_some() {
                break;
            }
            h *= 0.25;
            if h < 1e-12 {
                break;
            }
            continue;
        };
        // Error estimate.
        let all = [&k1, &ks[0], &ks[1], &ks[2], &ks[3], &ks[4], &ks[5]];
        let mut err: f64 = 0.0;
        for i in 0..D {
            let (mut e0, mut e1) = (0.0, 0.0);
            for (c, k) in E.iter().zip(all) {
                e0 += c * k.0[i];
                e1 += c * k.1[i];
            }
            let sc0 = scale + o.rtol * s.0[i].abs().max(next.0[i].abs());
            let sc1 = scale + o.rtol * s.1[i].abs().max(next.1[i].abs());
            err = err.max((h * e0 / sc0).abs()).max((h * e1 / sc1).abs());
        }
        if !err.is_finite() || err > 1.0 {
            h *= (0.9 * err.powf(-0.2)).clamp(0.1, 0.5);
            continue;
        }
        // Accept.
        let mid = axpy(&s, &[(0.5, &k1)], h).0;
        let c_next = clearance(&next.0);
        min_clearance = min_clearance.min(clearance(&mid)).min(c_next);
        s = next;
        k1 = ks[5];
        t += h;
        steps += 1;
        let v2: f64 = s.1.iter().map(|v| v * v).sum();
        max_energy = max_energy.max((0.5 * v2 + o.kp * phi) / o.kp);
        max_u = max_u.max(norm(&k1.1));
        obs.observe(&Sample {
            t,
            step: steps,
            q: s.0,
            dq: s.1,
            phi,
            u: k1.1,
            clearance: c_next,
        });
        if o.record && t - last_rec >= o.max_step_s * 0.999 {
            traj.push(s.0.to_vec());
            last_rec = t;
        }
        reached = dist(&s.0) < o.tolerance;
        h *= if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
    }
    if o.record && traj.last().map(|p| p.as_slice()) != Some(s.0.as_slice()) {
        traj.push(s.0.to_vec());
    }
    if !o.record {
        traj.clear();
    }
    Run {
        start: start.to_vec(),
        reached,
        collided: min_clearance < 0.0,
        steps,
        time_s: t,
        min_clearance,
        final_distance: dist(&s.0),
        trajectory: traj,
        max_energy_ratio: max_energy,
        max_u,
        failure,
    }
}

//! One closed-loop attitude run: a controller on a satellite's rigid body, tracking a
//! reference, integrated by RKMK4, with the measurements the census and compare report.
//!
//! Measurement noise (Mayhew–Sanfelice–Teel's model) perturbs the measured attitude's
//! quaternion: `q_m = normalise(q + m·ε)` with `m ~ U[0, noise]` and `ε` a uniformly random
//! unit 4-vector, drawn once per step and held for the step. Rates are measured exactly.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::attitude::AttitudeError;
use crate::attitude::satellite::Satellite;
use crate::control::{Controller, Memory, Reference};
use crate::sim::rigid_body::{BodyState, rkmk4_step};
use crate::so3::{Mat3, Vec3, angle, distance, quat_to_rotation, rotation_to_quat, vee};

/// A start: attitude as a unit quaternion (its sign starts the quaternion lift) and rate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Start {
    /// `[w, x, y, z]` of `R(0)`.
    pub quat: [f64; 4],
    /// `r(0)`, rad/s, body frame.
    pub omega: [f64; 3],
}

impl Start {
    /// A start from a rotation (the lift starts at `q_w ≥ 0`).
    pub fn from_rotation(r: &Mat3, omega: &Vec3) -> Self {
        Start {
            quat: rotation_to_quat(r),
            omega: [omega.x, omega.y, omega.z],
        }
    }
}

/// Integration and stopping settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RunOptions {
    /// Step, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Attitude measurement noise bound `m_max` (0: none).
    pub noise: f64,
    /// Stop early once settled (noise-free runs only): error angle and rate below
    /// `settle_angle` rad and `settle_rate` rad/s, on the identity's branch.
    pub stop_when_settled: bool,
    /// See `stop_when_settled`, rad.
    pub settle_angle: f64,
    /// See `stop_when_settled`, rad/s.
    pub settle_rate: f64,
    /// `identity` means an error angle below this at the end, rad.
    pub tolerance: f64,
}

impl RunOptions {
    /// Defaults for a satellite: `dt = min(0.02, 0.7/λ)` with λ its fastest closed-loop rate
    /// (RK4's error on that mode is then 0.2% per step, on a mode that halves every step;
    /// census medians move by less than one step between 0.005 s and this for `lee2010`).
    pub fn for_satellite(sat: &Satellite, duration: f64, noise: f64) -> Self {
        let lambda = sat.fastest_rate().max(1e-9);
        RunOptions {
            dt: (0.7 / lambda).min(0.02),
            duration,
            noise,
            stop_when_settled: true,
            settle_angle: 1e-3,
            settle_rate: 1e-3 * lambda.min(10.0),
            tolerance: 1f64.to_radians(),
        }
    }
}

/// Where a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum EndState {
    /// Within the tolerance of `E = I`.
    Identity,
    /// Within 2° of the half turn about P's `i`-th eigenvector (1, 2, 3 for `π₁ < π₂ < π₃`;
    /// Morse indices 3, 2, 1).
    Critical(u8),
    /// Within 2° of some other half turn (the plain trace's critical surface).
    HalfTurn,
    /// Anywhere else.
    Unsettled,
}

impl EndState {
    /// The key in `ended_at`.
    pub fn name(self) -> &'static str {
        match self {
            EndState::Identity => "identity",
            EndState::Critical(1) => "critical_1",
            EndState::Critical(2) => "critical_2",
            EndState::Critical(_) => "critical_3",
            EndState::HalfTurn => "half_turn",
            EndState::Unsettled => "unsettled",
        }
    }
}

/// What a run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// `ended_at` key ([`EndState::name`]).
    pub ended_at: &'static str,
    /// Ended at the identity.
    pub converged: bool,
    /// Time after which the error angle stayed within 1°, s (`None` if it did not).
    pub time_to_1deg_s: Option<f64>,
    /// Geodesic error angle at the start, rad.
    pub initial_angle_rad: f64,
    /// Length of the error path `∫|e| dt` on SO(3), rad.
    pub travelled_angle_rad: f64,
    /// `travelled − initial`: the angle beyond the geodesic (unwinding shows here), rad.
    pub extra_angle_rad: f64,
    /// Whether the error rotated net through a half turn: its continuous quaternion lift,
    /// started at `q_w ≥ 0`, ended with `q_w < 0` (the topological signature of unwinding).
    pub unwound: bool,
    /// Error angle at the end, rad.
    pub final_angle_rad: f64,
    /// `|e|` at the end, rad/s.
    pub final_rate: f64,
    /// Number of discrete switches (sign, member, or Euler chart jumps).
    pub switches: usize,
    /// Largest `|u|`, N·m.
    pub peak_torque: f64,
    /// `∫|u| dt`, N·m·s.
    pub torque_integral: f64,
    /// First time Lee's `Ψ = ½ tr(I − E)` fell below 1, s.
    pub time_psi_below_1_s: Option<f64>,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Integration steps.
    pub steps: usize,
}

/// The angle of a small rotation from its skew part, without a libm call when it is small.
#[inline]
fn step_angle(m: &Mat3) -> f64 {
    let s = vee(m).norm();
    if s < 0.1 && m.trace() > 1.0 {
        // asin(s) = s + s³/6 + 3s⁵/40 + …, relative error below 1e-7 for s < 0.1.
        let s2 = s * s;
        s * (1.0 + s2 * (1.0 / 6.0 + s2 * 3.0 / 40.0))
    } else {
        angle(m)
    }
}

fn align(q: [f64; 4], to: &[f64; 4]) -> [f64; 4] {
    let dot: f64 = q.iter().zip(to).map(|(a, b)| a * b).sum();
    if dot < 0.0 { q.map(|v| -v) } else { q }
}

fn noise_rotation(rng: &mut StdRng, bound: f64) -> Mat3 {
    if bound <= 0.0 {
        return Mat3::identity();
    }
    let m: f64 = rng.random_range(0.0..bound);
    let eps = loop {
        let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n2: f64 = v.iter().map(|x| x * x).sum();
        if n2 > 1e-6 && n2 <= 1.0 {
            break v.map(|x| x / n2.sqrt());
        }
    };
    // q ⊗ normalise(1 + m ε') has the law of normalise(q + m ε) for uniform ε, ε'.
    let q = [1.0 + m * eps[0], m * eps[1], m * eps[2], m * eps[3]];
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    quat_to_rotation(&q.map(|x| x / n))
}

/// Classify the end state `e_mat`.
pub fn classify(sat: &Satellite, e_mat: &Mat3, tolerance: f64) -> EndState {
    if angle(e_mat) < tolerance {
        return EndState::Identity;
    }
    let near = 2f64.to_radians();
    for i in 0..3 {
        if distance(e_mat, &sat.potential.half_turn(i)) < near {
            return EndState::Critical(i as u8 + 1);
        }
    }
    if angle(e_mat) > std::f64::consts::PI - near {
        return EndState::HalfTurn;
    }
    EndState::Unsettled
}

/// What drives the body in the attitude loop ([`integrate`]): a law asked for the torque at
/// every stage of every step, given what it measures.
pub trait AttitudeLaw {
    /// Once before each step, at its start time `t`, with the measured attitude: update any
    /// discrete state (a hybrid law's switches).
    fn begin_step(&mut self, _t: f64, _measured: &Mat3) {}
    /// The torque at a stage (time `t`, measured attitude, exact body rate), N·m; `Err` stops
    /// the loop before the step it was asked in.
    fn torque(&mut self, t: f64, measured: &Mat3, rate: &Vec3) -> Result<Vec3, AttitudeError>;
}

/// One accepted step of [`integrate`], handed to its observer.
pub struct Step<'a> {
    /// Time at the end of the step, s.
    pub t: f64,
    /// Steps taken so far (this one included).
    pub steps: usize,
    /// The state at the end of the step.
    pub state: &'a BodyState,
    /// The torque of the step's first stage, N·m.
    pub torque: Vec3,
}

/// The one attitude loop: RKMK4 on SO(3) at step `dt` for at most `n_steps` steps from
/// `state`, the law asked at every stage. `noise(step)` gives the measurement rotation held
/// over that step (`None`: the attitude is measured exactly); the observer sees every step
/// and may stop the loop. Returns the final state, its time and the law's error if it
/// failed.
pub fn integrate<L: AttitudeLaw + ?Sized>(
    sat: &Satellite,
    law: &mut L,
    mut state: BodyState,
    dt: f64,
    n_steps: usize,
    mut noise: impl FnMut(usize) -> Option<Mat3>,
    mut observe: impl FnMut(&mut L, Step<'_>) -> std::ops::ControlFlow<()>,
) -> (BodyState, f64, Option<AttitudeError>) {
    let mut t = 0.0;
    for k in 0..n_steps {
        let held = noise(k);
        let measure = |r: &Mat3| match &held {
            Some(n) => r * n,
            None => *r,
        };
        law.begin_step(t, &measure(&state.attitude));
        let mut u0: Option<Vec3> = None;
        let mut failure: Option<AttitudeError> = None;
        let next = rkmk4_step(&sat.body, &state, t, dt, |tt, st| {
            if failure.is_some() {
                return Vec3::zeros();
            }
            match law.torque(tt, &measure(&st.attitude), &st.rate) {
                Ok(u) => {
                    u0.get_or_insert(u);
                    u
                }
                Err(e) => {
                    failure = Some(e);
                    Vec3::zeros()
                }
            }
        });
        if failure.is_some() {
            return (state, t, failure);
        }
        state = next;
        t += dt;
        let step = Step {
            t,
            steps: k + 1,
            state: &state,
            torque: u0.expect("a step asks for at least one torque"),
        };
        if observe(law, step).is_break() {
            break;
        }
    }
    (state, t, None)
}

/// A [`Controller`] tracking a [`Reference`] as an [`AttitudeLaw`], counting its switches.
struct Tracking<'a> {
    controller: &'a Controller,
    reference: &'a Reference,
    mem: Memory,
    switches: usize,
}

impl AttitudeLaw for Tracking<'_> {
    fn begin_step(&mut self, t: f64, measured: &Mat3) {
        let d = self.reference.sample(t).attitude;
        let e_measured = if d == Mat3::identity() {
            *measured
        } else {
            d.transpose() * measured
        };
        if self.controller.update(&mut self.mem, &e_measured) {
            self.switches += 1;
        }
    }
    fn torque(&mut self, t: f64, measured: &Mat3, rate: &Vec3) -> Result<Vec3, AttitudeError> {
        Ok(self
            .controller
            .torque(&self.mem, measured, rate, &self.reference.sample(t)))
    }
}

/// Simulate `controller` on `sat` tracking `reference` from `start`; `seed` drives the noise.
pub fn run(
    sat: &Satellite,
    controller: &Controller,
    reference: &Reference,
    start: &Start,
    opts: &RunOptions,
    seed: u64,
) -> RunReport {
    let mut rng = StdRng::seed_from_u64(seed);
    let q0 = start.quat;
    let s = BodyState {
        attitude: quat_to_rotation(&q0),
        rate: Vec3::from(start.omega),
    };
    let d0 = reference.sample(0.0).attitude;
    let e0 = d0.transpose() * s.attitude;
    // The lift of E(0) continues the start's quaternion: q_E = q_D* ⊗ q_R.
    let qd = rotation_to_quat(&d0);
    let qe = crate::so3::quat_mul(&[qd[0], -qd[1], -qd[2], -qd[3]], &q0);
    let noise = noise_rotation(&mut rng, opts.noise);
    let mem = controller.init(&(d0.transpose() * s.attitude * noise), &qe);
    let initial_angle = angle(&e0);
    // Angle thresholds as trace thresholds: angle(E) > α ⇔ tr E < 1 + 2 cos α.
    let deg1 = 1f64.to_radians();
    let tr_1deg = 1.0 + 2.0 * deg1.cos();
    let tr_settle = 1.0 + 2.0 * opts.settle_angle.cos();
    let (mut travelled, mut peak, mut impulse) = (0.0, 0.0f64, 0.0);
    let mut last_outside = if initial_angle > deg1 {
        Some(0.0)
    } else {
        None
    };
    // Lee's Ψ = ½ tr(I − E) < 1 ⇔ tr E > 1.
    let mut psi_below = (e0.trace() > 1.0).then_some(0.0);
    let mut e_prev = e0;
    let mut lift = rotation_to_quat(&e0);
    let mut since_lift = 0.0;
    let n_steps = (opts.duration / opts.dt).ceil() as usize;
    let stop_early = opts.stop_when_settled && opts.noise <= 0.0;
    let noisy = opts.noise > 0.0;
    let mut law = Tracking {
        controller,
        reference,
        mem,
        switches: 0,
    };
    let mut steps = 0usize;
    let (end_state, t, _) = integrate(
        sat,
        &mut law,
        s,
        opts.dt,
        n_steps,
        |k| match (noisy, k) {
            (false, _) => None,
            (true, 0) => Some(noise),
            (true, _) => Some(noise_rotation(&mut rng, opts.noise)),
        },
        |law, step| {
            let (t, s) = (step.t, step.state);
            steps = step.steps;
            let sample = reference.sample(t);
            let e_mat = if sample.attitude == Mat3::identity() {
                s.attitude
            } else {
                sample.attitude.transpose() * s.attitude
            };
            let turn = step_angle(&(e_prev.transpose() * e_mat));
            travelled += turn;
            since_lift += turn;
            e_prev = e_mat;
            // The lift is re-read well before the error can turn by π between readings.
            if since_lift > 0.5 || step.steps % 4 == 0 {
                lift = align(rotation_to_quat(&e_mat), &lift);
                since_lift = 0.0;
            }
            let un = step.torque.norm();
            peak = crate::linalg::nan_max(peak, un);
            impulse += un * opts.dt;
            let tr = e_mat.trace();
            if tr < tr_1deg {
                last_outside = Some(t);
            }
            if psi_below.is_none() && tr > 1.0 {
                psi_below = Some(t);
            }
            if !(tr.is_finite() && s.rate.iter().all(|v| v.is_finite())) {
                return std::ops::ControlFlow::Break(());
            }
            if stop_early && tr > tr_settle {
                let e = s.rate - e_mat.transpose() * sample.rate;
                if e.norm() < opts.settle_rate && law.controller.on_goal_branch(&law.mem) {
                    return std::ops::ControlFlow::Break(());
                }
            }
            std::ops::ControlFlow::Continue(())
        },
    );
    let s = end_state;
    let switches = law.switches;
    lift = align(rotation_to_quat(&e_prev), &lift);
    let sample = reference.sample(t);
    let e_mat = sample.attitude.transpose() * s.attitude;
    let e = s.rate - e_mat.transpose() * sample.rate;
    let end = classify(sat, &e_mat, opts.tolerance);
    let final_angle = angle(&e_mat);
    RunReport {
        ended_at: end.name(),
        converged: end == EndState::Identity,
        time_to_1deg_s: if final_angle <= deg1 {
            Some(last_outside.map_or(0.0, |v| v))
        } else {
            None
        },
        initial_angle_rad: initial_angle,
        travelled_angle_rad: travelled,
        extra_angle_rad: (travelled - initial_angle).max(0.0),
        unwound: lift[0] < 0.0,
        final_angle_rad: final_angle,
        final_rate: e.norm(),
        switches,
        peak_torque: peak,
        torque_integral: impulse,
        time_psi_below_1_s: psi_below,
        simulated_s: t,
        steps,
    }
}

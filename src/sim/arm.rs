//! Arm dynamics under the natural-motion law `τ = −K_p ∇φ̂(q) − K_d q̇ + g(q)`.
//!
//! The plant is the arm's rigid-body dynamics `M(q) q̈ + c(q, q̇) + g(q) = τ` (gravity
//! `(0, 0, −9.81)` m/s² in the base frame), integrated from rest by the shared adaptive
//! Dormand–Prince 5(4) integrator ([`crate::sim::ode`]), the one the point mass uses. With gravity compensation the closed loop is
//! `M q̈ + c = −K_p ∇φ̂ − K_d q̇`, whose energy `½ q̇ᵀ M q̇ + K_p φ̂` never increases.

// Tree recursions index several per-link arrays by link.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DVector, Matrix6xX};
use serde::{Deserialize, Serialize};

use super::ode::{End, ErrorNorm, Flow, OdeOptions, StageError, System, integrate};
pub use crate::control::arm::{
    ArmController, ArmGains, GainChoice, JointPotential, NaturalMotionArm, ZETA_MIN,
};
use crate::nav::kinematic::KinematicNav;
use crate::robot::Arm;

/// Options of [`simulate`].
#[derive(Clone, Debug)]
pub struct ArmSimOptions {
    /// Longest simulated time, s.
    pub t_max: f64,
    /// Reached when [`JointPotential::error`] is below this and the joints have nearly
    /// stopped (`‖q̇‖ < 100·tolerance` per second).
    pub tolerance: f64,
    /// Whether the plant feels gravity (compensated by the law).
    pub gravity: bool,
    /// Relative and absolute error tolerance of the integrator.
    pub rtol: f64,
    /// Absolute error tolerance.
    pub atol: f64,
    /// Trajectory sample spacing, s.
    pub sample_dt: f64,
}

impl Default for ArmSimOptions {
    fn default() -> Self {
        ArmSimOptions {
            t_max: 10.0,
            tolerance: 1e-3,
            gravity: true,
            rtol: 1e-7,
            atol: 1e-9,
            sample_dt: 0.1,
        }
    }
}

/// One run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmRun {
    /// Start configuration.
    pub start: Vec<f64>,
    /// Whether it reached the goal within `t_max`.
    pub reached: bool,
    /// Whether `check` reported a collision at some accepted step.
    pub collided: bool,
    /// Accepted integrator steps.
    pub steps: usize,
    /// Simulated time at the end, s.
    pub time_s: f64,
    /// Final distance to the goal.
    pub error: f64,
    /// Smallest value of `check` along the way (`+∞` without a check).
    pub min_clearance: f64,
    /// Final configuration.
    pub q: Vec<f64>,
    /// Configurations every `sample_dt`.
    pub trajectory: Vec<Vec<f64>>,
    /// Why the run stopped early, when its controller failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The closed-loop vector field `(q̇, q̈)` of the plant `M q̈ + c + g = τ` under `ctl`, and
/// the torque `τ`.
pub fn closed_loop(
    arm: &Arm,
    ctl: &dyn ArmController,
    gravity: bool,
    y: &DVector<f64>,
) -> Result<(DVector<f64>, DVector<f64>), String> {
    let n = arm.n();
    let q = y.rows(0, n);
    let qd = y.rows(n, n);
    let (qs, qds): (Vec<f64>, Vec<f64>) =
        (q.iter().copied().collect(), qd.iter().copied().collect());
    let tau = DVector::from_vec(ctl.torque(&qs, &qds)?);
    if tau.len() != n {
        return Err(format!(
            "the controller gave {} torques for {n} joints",
            tau.len()
        ));
    }
    let g = if gravity {
        crate::robot::GRAVITY
    } else {
        [0.0; 3]
    };
    let zero = vec![0.0; n];
    // c + g of the plant.
    let cg = arm.inverse_dynamics(&qs, &qds, &zero, g);
    let m = arm.mass_matrix(&qs);
    let qdd = m
        .cholesky()
        .map(|c| c.solve(&(&tau - cg)))
        .unwrap_or_else(|| DVector::from_element(n, f64::NAN));
    let mut out = DVector::zeros(2 * n);
    out.rows_mut(0, n).copy_from(&qd);
    out.rows_mut(n, n).copy_from(&qdd);
    Ok((out, tau))
}

/// One state of an arm run, at the start and after every accepted step.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSample<'a> {
    /// Simulated time, s.
    pub t: f64,
    /// Accepted steps so far.
    pub step: usize,
    /// Joint configuration.
    pub q: &'a [f64],
    /// Joint velocities.
    pub dq: &'a [f64],
    /// The torques at this state.
    pub tau: &'a [f64],
}

/// Watches an arm run (the Rerun logger, a recorder).
pub trait ArmObserver {
    /// One more state.
    fn observe(&mut self, s: &ArmSample<'_>);
}

struct NoArmObserver;

impl ArmObserver for NoArmObserver {
    fn observe(&mut self, _: &ArmSample<'_>) {}
}

/// A clearance function of the configuration (negative: collision).
pub type Clearance<'a> = &'a dyn Fn(&[f64]) -> f64;

/// Simulate from rest at `start` under [`NaturalMotionArm`] (with gravity compensation when
/// the plant feels gravity). `check(q)` (optional) returns a clearance: negative means a
/// collision; it is evaluated at every accepted step.
pub fn simulate(
    arm: &Arm,
    pot: &dyn JointPotential,
    gains: ArmGains,
    start: &[f64],
    opts: &ArmSimOptions,
    check: Option<Clearance>,
) -> ArmRun {
    let ctl = NaturalMotionArm {
        arm,
        pot,
        gains,
        gravity: opts.gravity,
    };
    simulate_with(arm, &ctl, pot, start, opts, check)
}

/// Simulate from rest at `start` under any [`ArmController`]; `pot` measures the distance to
/// the goal.
pub fn simulate_with(
    arm: &Arm,
    ctl: &dyn ArmController,
    pot: &dyn JointPotential,
    start: &[f64],
    opts: &ArmSimOptions,
    check: Option<Clearance>,
) -> ArmRun {
    simulate_observed(arm, ctl, pot, start, opts, check, &mut NoArmObserver)
}

/// The arm under a controller as a [`System`] for the shared integrator: state `(q, q̇)`,
/// the torque as the stage's auxiliary value.
struct ArmPlant<'a> {
    arm: &'a Arm,
    ctl: &'a dyn ArmController,
    gravity: bool,
}

impl System for ArmPlant<'_> {
    type Aux = DVector<f64>;
    fn dim(&self) -> usize {
        2 * self.arm.n()
    }
    fn eval(&self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<DVector<f64>, StageError> {
        let (f, tau) = closed_loop(
            self.arm,
            self.ctl,
            self.gravity,
            &DVector::from_column_slice(y),
        )
        .map_err(StageError::Failed)?;
        if f.iter().any(|v| !v.is_finite()) {
            return Err(StageError::Outside);
        }
        dy.copy_from_slice(f.as_slice());
        Ok(tau)
    }
}

/// [`simulate_with`], calling `obs` with the start and every accepted step. The dynamics are
/// integrated by the shared integrator ([`crate::sim::ode`]); `check` is evaluated at the
/// end of every accepted step and on the integrator's interpolant at its middle.
pub fn simulate_observed(
    arm: &Arm,
    ctl: &dyn ArmController,
    pot: &dyn JointPotential,
    start: &[f64],
    opts: &ArmSimOptions,
    check: Option<Clearance>,
    obs: &mut dyn ArmObserver,
) -> ArmRun {
    let n = arm.n();
    let plant = ArmPlant {
        arm,
        ctl,
        gravity: opts.gravity,
    };
    let mut y0 = vec![0.0; 2 * n];
    y0[..n].copy_from_slice(start);
    let mut traj = vec![start.to_vec()];
    let mut next_sample = opts.sample_dt;
    let mut min_clear = check.map(|c| c(start)).unwrap_or(f64::INFINITY);
    let zero = vec![0.0; n];
    let tau0 = {
        let mut dy = vec![0.0; 2 * n];
        plant.eval(0.0, &y0, &mut dy)
    };
    let tau0 = match tau0 {
        Ok(t) => t,
        Err(e) => {
            return ArmRun {
                start: start.to_vec(),
                reached: false,
                collided: min_clear < 0.0,
                steps: 0,
                time_s: 0.0,
                error: pot.error(start),
                min_clearance: min_clear,
                q: start.to_vec(),
                trajectory: traj,
                failure: Some(match e {
                    StageError::Failed(s) => s,
                    StageError::Outside => "the dynamics are not finite at the start".into(),
                }),
            };
        }
    };
    obs.observe(&ArmSample {
        t: 0.0,
        step: 0,
        q: start,
        dq: &zero,
        tau: tau0.as_slice(),
    });
    let ode = OdeOptions {
        rtol: opts.rtol,
        atol: opts.atol,
        max_step: f64::INFINITY,
        min_step: 1e-10,
        norm: ErrorNorm::Rms,
        ..Default::default()
    };
    let mut reached = false;
    let mut q_end = start.to_vec();
    let mut mid = vec![0.0; n];
    let out = integrate(&plant, &y0, opts.t_max, &ode, &mut |s| {
        let q = &s.y1[..n];
        let dq = &s.y1[n..];
        obs.observe(&ArmSample {
            t: s.t1(),
            step: s.count,
            q,
            dq,
            tau: s.aux.as_slice(),
        });
        if let Some(c) = check {
            s.interpolate(0.5, &mut mid);
            min_clear = crate::linalg::nan_min(crate::linalg::nan_min(min_clear, c(q)), c(&mid));
        }
        while s.t1() >= next_sample - 1e-12 {
            traj.push(q.to_vec());
            next_sample += opts.sample_dt;
        }
        q_end.clear();
        q_end.extend_from_slice(q);
        let speed = dq.iter().map(|x| x * x).sum::<f64>().sqrt();
        if pot.error(q) < opts.tolerance && speed < 100.0 * opts.tolerance {
            reached = true;
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    let failure = match out.end {
        End::Failed(s) => Some(s),
        _ => None,
    };
    if traj.last() != Some(&q_end) {
        traj.push(q_end.clone());
    }
    ArmRun {
        start: start.to_vec(),
        reached,
        collided: min_clear < 0.0,
        steps: out.steps,
        time_s: out.t,
        error: pot.error(&q_end),
        min_clearance: min_clear,
        q: q_end,
        trajectory: traj,
        failure,
    }
}

/// Scratch-free φ̂ gradient for benches: FK, Jacobian and gradient into reused buffers.
pub fn gradient_into(
    nav: &KinematicNav,
    q: &[f64],
    frames: &mut Vec<nalgebra::Isometry3<f64>>,
    jac: &mut Matrix6xX<f64>,
    grad: &mut DVector<f64>,
) -> f64 {
    nav.gradient_with(q, frames, jac, grad).0
}

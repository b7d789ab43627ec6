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
use crate::nav::kinematic::KinematicNav;
use crate::robot::Arm;
use crate::service::arm::natural_motion_torque;

/// A potential in joint space and the distance to its goal.
pub trait JointPotential: Sync {
    /// `(φ(q), ∇φ(q))`.
    fn potential(&self, q: &[f64]) -> (f64, DVector<f64>);
    /// Distance to the goal (m in the workspace for a task, rad in joint space otherwise).
    fn error(&self, q: &[f64]) -> f64;
}

impl JointPotential for KinematicNav<'_> {
    fn potential(&self, q: &[f64]) -> (f64, DVector<f64>) {
        let (f, g, _) = self.gradient(q);
        (f, g)
    }
    fn error(&self, q: &[f64]) -> f64 {
        (self.arm.ee_position(q) - self.task.target()).norm()
    }
}

/// Gains of the law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmGains {
    /// `K_p` (N·m per unit gradient).
    pub kp: f64,
    /// `K_d` (N·m·s/rad, N·s/m for prismatic joints).
    pub kd: f64,
}

impl ArmGains {
    /// Default gains for a Hooke task: a closed-loop natural frequency of about `omega`
    /// rad/s at the home configuration (largest mass-matrix eigenvalue over the largest
    /// eigenvalue of `J_vᵀ J_v`), damping `1.2·omega` times the largest mass eigenvalue.
    pub fn hooke_default(arm: &Arm, omega: f64) -> Self {
        let q = arm.home();
        let m = arm.mass_matrix(&q);
        let mmax = m.symmetric_eigen().eigenvalues.max().max(1e-6);
        let (_, j) = arm.ee_jacobian(&q);
        let jv = j.rows(0, 3).into_owned();
        let k = (jv.transpose() * jv)
            .symmetric_eigen()
            .eigenvalues
            .max()
            .max(1e-6);
        ArmGains {
            kp: omega * omega * mmax / k,
            kd: 1.2 * omega * mmax,
        }
    }
}

/// The modes of the linearised Hooke loop at one configuration: `(λ, ν)` pairs, `λ` the
/// nonzero eigenvalues of `M⁻¹J_vᵀJ_v` (1/kg: a task stiffness `K_p` gives the mode
/// `ω² = K_pλ`), `ν = |v|²` of the `M`-normalised eigenvector `v` (`vᵀMv = 1`; a joint damping
/// `K_d` damps the mode at `K_dν`, the diagonal of the damping in modal coordinates).
/// Directions with `λ ≤ 10⁻⁹ λ_max` (a singular arm's) are left out.
fn hooke_modes(arm: &Arm, q: &[f64]) -> Vec<(f64, f64, nalgebra::Vector3<f64>)> {
    let m = arm.mass_matrix(q);
    let Some(l) = m.cholesky() else {
        return Vec::new();
    };
    let l = l.l();
    let (_, j) = arm.ee_jacobian(q);
    let jv = j.rows(0, 3).into_owned();
    // A = L⁻¹ JᵀJ L⁻ᵀ = Bᵀ B with B = J L⁻ᵀ, i.e. Bᵀ = L⁻¹ Jᵀ.
    let Some(bt) = l.solve_lower_triangular(&jv.transpose()) else {
        return Vec::new();
    };
    let a = &bt * bt.transpose();
    let e = a.symmetric_eigen();
    let lmax = e.eigenvalues.max();
    if !(lmax > 0.0 && lmax.is_finite()) {
        return Vec::new();
    }
    let lt = l.transpose();
    (0..e.eigenvalues.len())
        .filter(|&i| e.eigenvalues[i] > 1e-9 * lmax)
        .filter_map(|i| {
            let w = e.eigenvectors.column(i).into_owned();
            let v = lt.solve_upper_triangular(&w)?;
            let dir = (&jv * &v) / e.eigenvalues[i].sqrt();
            Some((
                e.eigenvalues[i],
                v.norm_squared(),
                nalgebra::Vector3::new(dir[0], dir[1], dir[2]),
            ))
        })
        .collect()
}

/// The decay rate of a mode `ẍ + 2ζω ẋ + ω²x = 0`, per unit `ω`: `ζ − √(ζ² − 1)` when
/// overdamped, `ζ` when underdamped (the envelope).
fn unit_rate(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        // ζ − √(ζ²−1) = 1/(ζ + √(ζ²−1)), without cancellation.
        1.0 / (zeta + (zeta * zeta - 1.0).sqrt())
    } else {
        zeta
    }
}

/// The least damping ratio [`ArmGains::along_motion`] gives any mode of the linearised loop
/// anywhere along the motion (no overshoot in that model).
pub const ZETA_MIN: f64 = 1.0;

/// How [`ArmGains::along_motion`] chose its gains.
#[derive(Clone, Debug, PartialEq)]
pub struct GainChoice {
    /// The gains.
    pub gains: ArmGains,
    /// Configurations of the path at which the inertia was taken.
    pub samples: usize,
    /// The range of the slowest mode's task-space mass `1/λ` over the path, kg.
    pub mass: (f64, f64),
    /// The smallest damping ratio of any mode over the path.
    pub zeta: f64,
    /// The settling time aimed at, s.
    pub settle_s: f64,
}

impl GainChoice {
    /// One line: the gains and why.
    pub fn describe(&self) -> String {
        format!(
            "default gains kp = {:.4}, kd = {:.4} (no .arm.toml gains, no --kp/--kd): along \
             the gradient path from the start to the target ({} configurations) the slowest \
             mode of the linearised loop has a task-space mass of {:.3} to {:.3} kg; \
             kd/sqrt(kp) = {:.4} keeps every mode's damping ratio at {:.2} or more, and kp \
             makes the error fall to the tolerance in {:.1} s at the rates of the modes that \
             carry it",
            self.gains.kp,
            self.gains.kd,
            self.samples,
            self.mass.0,
            self.mass.1,
            self.gains.kd / self.gains.kp.sqrt(),
            self.zeta,
            self.settle_s
        )
    }
}

impl ArmGains {
    /// Default gains for a Hooke task from `start` to `target` (base frame, m) that bring the
    /// end effector within `tolerance` (m) in about `settle_s` seconds, from the arm's inertia
    /// along the motion.
    ///
    /// The path is the joint-space gradient flow `q̇ = −∇φ̂(q)` from `start` by steepest
    /// descent (the law's path in the overdamped limit; it depends on no gain), up to 4 000
    /// steps of at most 0.02 per joint. At each point `q_j`, the gravity-compensated loop
    /// linearised there, `M q̈ = −K_p J_vᵀJ_v δq − K_d q̇`, has (at most three) task modes
    /// `ω² = K_pλ`, damped at `K_dν` (`hooke_modes`; their task directions are orthogonal
    /// and each carries the error along its own): damping ratio `ζ = K_dν/(2ω)` and decay rate
    /// `ω·ρ(ζ)`, `ρ(ζ) = ζ − √(ζ² − 1)` (overdamped) or `ζ` (underdamped). Scaling `K_p` by
    /// `α²` and `K_d` by `α` scales every rate by `α` and leaves every `ζ` unchanged, so:
    ///
    /// - the ratio `c = K_d/√K_p` is at least `2ζ_min√λ/ν` for every mode of every point
    ///   ([`ZETA_MIN`]), and within that minimises `S(c) = Σ_j Δ_j / r_j(c)`, where
    ///   `Δ_j = ln(|e_j|/|e_{j+1}|)` is the share of the log-error `ln(d₀/tolerance)` the path
    ///   removes at `q_j` and `r_j = Σ_i p_i·ω_iρ(ζ_i)/√K_p` the rate at which the linearised
    ///   loop makes `ln|e|` fall there, `p_i = (ê_i·e_j)²/|e_j|²` the error's share on mode
    ///   `i`'s task direction `ê_i` (error along no mode's direction, at a singular point,
    ///   does not fall) (a log-scale scan over four decades from the least `c`, refined);
    /// - then `√K_p = S(c)/settle_s`: removing each share at its point's rate takes
    ///   `settle_s`.
    ///
    /// The weighting makes the approach to the target count most, where the exponential tail
    /// is, and a near-singular start (a heavy mode, briefly) little. It is a linear model: the
    /// settling time is not promised, it is measured (`docs/arms.md`). `None` when no path
    /// point has a task mode (no joint moves the end effector) or the start is already within
    /// the tolerance.
    pub fn along_motion(
        arm: &Arm,
        start: &[f64],
        target: [f64; 3],
        tolerance: f64,
        settle_s: f64,
    ) -> Option<GainChoice> {
        let t = nalgebra::Vector3::from(target);
        let n = arm.n();
        // The gradient flow, by steepest descent: (q_j, e_j = g(q_j) − target).
        let mut q = start.to_vec();
        let mut path = vec![(q.clone(), arm.ee_position(&q) - t)];
        for _ in 0..4000 {
            let (p, j) = arm.ee_jacobian(&q);
            let e = p - t;
            if e.norm() < tolerance {
                break;
            }
            let g = j.rows(0, 3).transpose() * e;
            let gmax = g.amax();
            if !(gmax > 1e-12 * e.norm()) || !gmax.is_finite() {
                break;
            }
            // At most 0.02 per joint, and at most 1/(2‖J_v‖²_F) (a descent step of ½|e|²).
            let jf = j.rows(0, 3).norm_squared();
            let h = (0.02 / gmax).min(0.5 / jf);
            let q1: Vec<f64> = (0..n).map(|i| q[i] - h * g[i]).collect();
            let e1 = arm.ee_position(&q1) - t;
            // Stop where the flow stalls (a minimum of φ̂ out of reach of the target).
            if !(e1.norm() < e.norm()) {
                break;
            }
            q = q1;
            path.push((q.clone(), e1));
        }
        // (Δ_j, the error's share p_i = (ê_i·e_j)²/|e_j|² on each mode, the modes) along
        // the path.
        type Point = (f64, Vec<(f64, f64, f64)>);
        let pts: Vec<Point> = path
            .windows(2)
            .map(|w| {
                let (e0, e1) = (w[0].1.norm(), w[1].1.norm());
                let share = (e0.max(tolerance) / e1.max(tolerance)).ln();
                let modes = hooke_modes(arm, &w[0].0)
                    .into_iter()
                    .map(|(l, nu, d)| (l, nu, d.dot(&w[0].1).powi(2) / (e0 * e0)))
                    .collect();
                (share, modes)
            })
            .filter(|(share, m): &Point| *share > 0.0 && !m.is_empty())
            .collect();
        if pts.is_empty() {
            return None;
        }
        let all = || pts.iter().flat_map(|(_, m)| m.iter().copied());
        let c_min = all()
            .map(|(l, nu, _)| 2.0 * ZETA_MIN * l.sqrt() / nu)
            .fold(0.0, f64::max);
        let rate = |l: f64, nu: f64, c: f64| l.sqrt() * unit_rate(c * nu / (2.0 * l.sqrt()));
        // The linearised loop's rate of fall of ln|e| at a point, per unit √K_p, at the ratio
        // c: Σ_i p_i r_i (the error in no mode's direction does not fall).
        let fall = |m: &[(f64, f64, f64)], c: f64| -> f64 {
            m.iter().map(|&(l, nu, p)| p * rate(l, nu, c)).sum()
        };
        let cost = |c: f64| -> f64 { pts.iter().map(|(s, m)| s / fall(m, c)).sum() };
        // A scan over four decades from c_min, then golden-section search about the best.
        let grid: Vec<f64> = (0..=80)
            .map(|i| c_min * 10f64.powf(i as f64 / 20.0))
            .collect();
        let best = (0..grid.len())
            .min_by(|&a, &b| cost(grid[a]).total_cmp(&cost(grid[b])))
            .unwrap_or(0);
        let (mut lo, mut hi) = (
            grid[best.saturating_sub(1)].ln(),
            grid[(best + 1).min(grid.len() - 1)].ln(),
        );
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if cost(a.exp()) > cost(b.exp()) {
                lo = a;
            } else {
                hi = b;
            }
        }
        let c = (0.5 * (lo + hi)).exp().max(c_min);
        let sk = cost(c) / settle_s; // √K_p
        if !(sk > 0.0 && sk.is_finite() && c.is_finite()) {
            return None;
        }
        let gains = ArmGains {
            kp: sk * sk,
            kd: c * sk,
        };
        // The slowest mode's task-space mass at each point, and the least damping ratio.
        let heavy: Vec<f64> = pts
            .iter()
            .filter_map(|(_, m)| {
                m.iter()
                    .map(|&(l, nu, _)| (rate(l, nu, c), 1.0 / l))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|x| x.1)
            })
            .collect();
        let zeta = all()
            .map(|(l, nu, _)| c * nu / (2.0 * l.sqrt()))
            .fold(f64::INFINITY, f64::min);
        Some(GainChoice {
            gains,
            samples: pts.len(),
            mass: (
                heavy.iter().copied().fold(f64::INFINITY, f64::min),
                heavy.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
            zeta,
            settle_s,
        })
    }
}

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

/// Where an arm's joint torques come from: computed in process ([`NaturalMotionArm`]) or
/// asked of a service over the bus (`natmo::bus::RemoteArm`).
pub trait ArmController: Sync {
    /// The torques at `(q, q̇)`, N·m; `Err` when the controller cannot answer (the run stops
    /// with that error).
    fn torque(&self, q: &[f64], dq: &[f64]) -> Result<Vec<f64>, String>;
}

/// The natural-motion law `τ = −K_p ∇φ̂ − K_d q̇ (+ g(q))` in process: the same expression
/// as the `natmo/arm/{robot}` service ([`natural_motion_torque`]).
pub struct NaturalMotionArm<'a> {
    /// The arm.
    pub arm: &'a Arm,
    /// The potential in joint space.
    pub pot: &'a dyn JointPotential,
    /// The gains.
    pub gains: ArmGains,
    /// Add the gravity torque (compensation).
    pub gravity: bool,
}

impl ArmController for NaturalMotionArm<'_> {
    fn torque(&self, q: &[f64], dq: &[f64]) -> Result<Vec<f64>, String> {
        let (_, grad) = self.pot.potential(q);
        Ok(natural_motion_torque(
            self.arm,
            &grad,
            q,
            dq,
            self.gains,
            self.gravity,
        ))
    }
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

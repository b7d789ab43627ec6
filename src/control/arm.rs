//! The laws of an arm: the natural-motion torque `τ = −K_p ∇φ̂(q) − K_d q̇ (+ g(q))` through
//! the forward kinematics (the expression the arm simulator and the `natmo/arm/{robot}`
//! service share), the rule that chooses its gains, and the interface of an arm controller.

// Tree recursions index several per-link arrays by link.
#![allow(clippy::needless_range_loop)]

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::nav::kinematic::KinematicNav;
use crate::robot::Arm;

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

/// The natural-motion torque `τ = −kp·∇φ̂ − kd·q̇ (+ g(q))`: the expression the service and
/// the in-process arm simulation share.
pub fn natural_motion_torque(
    arm: &Arm,
    grad: &DVector<f64>,
    q: &[f64],
    dq: &[f64],
    gains: ArmGains,
    gravity: bool,
) -> Vec<f64> {
    let mut tau: Vec<f64> = (0..arm.n())
        .map(|i| -gains.kp * grad[i] - gains.kd * dq[i])
        .collect();
    if gravity {
        for (t, g) in tau.iter_mut().zip(arm.gravity(q).iter()) {
            *t += g;
        }
    }
    tau
}

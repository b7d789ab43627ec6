//! A free rigid body under body torques: `Ṙ = R J(r)`, `M ṙ = u − J(r) M r` (Euler's
//! equations), with `R` body-to-world, `r` the body angular velocity (rad/s), `M` the inertia
//! (kg·m², body frame) and `u` the body torque (N·m).
//!
//! [`rkmk4_step`] is the Runge–Kutta–Munthe-Kaas method of order 4 on SO(3) × R³: the
//! attitude only ever moves by `R ← R·exp(Θ)`, so it stays orthogonal to round-off
//! (‖RᵀR − I‖ about 1e-13 after a million steps; see `tests/it/attitude_integrator.rs`): each
//! step adds the increment `R·(exp(Θ) − I)`, so round-off stays relative to the step.
//! [`euler_step`] is the naive explicit Euler method on the 3×3 matrix, for comparison: its
//! attitude leaves SO(3) at a rate of order `dt·|r|²` per unit time.

use crate::so3::{Mat3, Vec3, dexp_inv, exp, exp_minus_identity, hat};

/// The inertia of a rigid body and its inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    inertia: Mat3,
    inertia_inv: Mat3,
}

/// Attitude and body angular velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// `R`, body to world.
    pub attitude: Mat3,
    /// `r`, rad/s, body frame.
    pub rate: Vec3,
}

impl RigidBody {
    /// A body of inertia `inertia`; `None` unless it is invertible.
    pub fn new(inertia: &Mat3) -> Option<Self> {
        let inertia_inv = inertia.try_inverse()?;
        inertia_inv
            .iter()
            .all(|v| v.is_finite())
            .then_some(RigidBody {
                inertia: *inertia,
                inertia_inv,
            })
    }

    /// `M`.
    pub fn inertia(&self) -> &Mat3 {
        &self.inertia
    }

    /// `M⁻¹`.
    pub fn inertia_inv(&self) -> &Mat3 {
        &self.inertia_inv
    }

    /// `ṙ = M⁻¹(u − r × M r)`.
    #[inline]
    pub fn acceleration(&self, rate: &Vec3, torque: &Vec3) -> Vec3 {
        self.inertia_inv * (torque - rate.cross(&(self.inertia * rate)))
    }

    /// Kinetic energy `½ rᵀ M r`, J.
    pub fn kinetic_energy(&self, s: &BodyState) -> f64 {
        0.5 * s.rate.dot(&(self.inertia * s.rate))
    }

    /// Angular momentum in the world frame, `R M r` (conserved without torque).
    pub fn momentum_world(&self, s: &BodyState) -> Vec3 {
        s.attitude * (self.inertia * s.rate)
    }
}

/// One RKMK4 step of length `dt` from `s` at time `t`; `torque(t, state)` is evaluated at
/// the four stages (so a feedback law is applied exactly, not sampled and held).
pub fn rkmk4_step<F>(body: &RigidBody, s: &BodyState, t: f64, dt: f64, mut torque: F) -> BodyState
where
    F: FnMut(f64, &BodyState) -> Vec3,
{
    let h2 = 0.5 * dt;
    let r0 = s.attitude;
    let w0 = s.rate;
    // Stage 1 (Θ = 0, where dexp⁻¹ is the identity).
    let k1 = w0;
    let a1 = body.acceleration(&w0, &torque(t, s));
    // Stage 2.
    let th2 = k1 * h2;
    let s2 = BodyState {
        attitude: r0 * exp(&th2),
        rate: w0 + a1 * h2,
    };
    let k2 = dexp_inv(&th2, &s2.rate);
    let a2 = body.acceleration(&s2.rate, &torque(t + h2, &s2));
    // Stage 3.
    let th3 = k2 * h2;
    let s3 = BodyState {
        attitude: r0 * exp(&th3),
        rate: w0 + a2 * h2,
    };
    let k3 = dexp_inv(&th3, &s3.rate);
    let a3 = body.acceleration(&s3.rate, &torque(t + h2, &s3));
    // Stage 4.
    let th4 = k3 * dt;
    let s4 = BodyState {
        attitude: r0 * exp(&th4),
        rate: w0 + a3 * dt,
    };
    let k4 = dexp_inv(&th4, &s4.rate);
    let a4 = body.acceleration(&s4.rate, &torque(t + dt, &s4));
    let sixth = dt / 6.0;
    BodyState {
        attitude: r0 + r0 * exp_minus_identity(&((k1 + (k2 + k3) * 2.0 + k4) * sixth)),
        rate: w0 + (a1 + (a2 + a3) * 2.0 + a4) * sixth,
    }
}

/// One naive explicit Euler step on the matrix: `R ← R + dt·R J(r)`, `r ← r + dt·ṙ`.
/// Not structure preserving; for comparison only.
pub fn euler_step<F>(body: &RigidBody, s: &BodyState, t: f64, dt: f64, mut torque: F) -> BodyState
where
    F: FnMut(f64, &BodyState) -> Vec3,
{
    let a = body.acceleration(&s.rate, &torque(t, s));
    BodyState {
        attitude: s.attitude + s.attitude * hat(&s.rate) * dt,
        rate: s.rate + a * dt,
    }
}

//! The §2.4 attitude tracking law, derived so that the error coordinates obey the closed
//! loop (2) exactly (`docs/theory.md`, "Satellite attitude on SO(3)"; the printed Coriolis term is garbled).
//!
//! Frames and units: `R` maps body to world; `r` is the body angular velocity (rad/s) with
//! `Ṙ = R J(r)`; the plant is `M ṙ = u − J(r) M r` with `M` the inertia (kg·m²) and `u` the
//! body torque (N·m). The reference `D(t)` has body rate `d`: `Ḋ = D J(d)`.
//!
//! Error coordinates `E = Dᵀ R`, `e = r − Eᵀ d` obey `Ė = E J(e)` and
//! `ė = ṙ + J(e) Eᵀ d − Eᵀ ḋ`. Asking for
//! `M ė = −J(e) M e − K₂ e − k_p dφ_T(E)` (eq. 2 with a stiffness `k_p`, 1 in the paper) and
//! solving for `u = M ṙ + J(r) M r` gives
//! `u = −K₂ e − k_p dφ_T(E) + u_ff`, where the feed-forward
//! `u_ff = M (Eᵀ ḋ − J(e) Eᵀ d) + J(r) M r − J(e) M e` is what [`feedforward`] returns. The
//! energy `½ eᵀ M e + k_p φ_T(E)` then decreases at the rate `eᵀ K₂ e`.

use crate::nav::so3::ModifiedTrace;
use crate::so3::{Mat3, Vec3, exp};

/// The reference at one instant: attitude `D`, body rate `d` and its derivative `ḋ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample {
    /// `D` (body to world).
    pub attitude: Mat3,
    /// `d`, rad/s, reference body frame.
    pub rate: Vec3,
    /// `ḋ`, rad/s².
    pub rate_dot: Vec3,
}

/// `D(t) = R₀ · exp(α(t) J(u)) · exp(β(t) J(v))` with `α = A_u sin(ω_u t)` and
/// `β = A_v sin(ω_v t)`: a smooth, bounded, genuinely three-dimensional time-varying
/// reference (for `u` not parallel to `v`) with closed-form rate and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// `R₀`.
    pub r0: Mat3,
    /// First axis `u` (unit).
    pub u: Vec3,
    /// Its amplitude `A_u`, rad.
    pub amp_u: f64,
    /// Its angular frequency `ω_u`, rad/s.
    pub freq_u: f64,
    /// Second axis `v` (unit).
    pub v: Vec3,
    /// Its amplitude `A_v`, rad.
    pub amp_v: f64,
    /// Its angular frequency `ω_v`, rad/s.
    pub freq_v: f64,
}

impl Default for Sinusoid {
    /// Roll about x by `0.8 sin t` then pitch about y by `0.6 sin(0.5 t)` from the identity.
    fn default() -> Self {
        Sinusoid {
            r0: Mat3::identity(),
            u: Vec3::x(),
            amp_u: 0.8,
            freq_u: 1.0,
            v: Vec3::y(),
            amp_v: 0.6,
            freq_v: 0.5,
        }
    }
}

/// A known, twice-differentiable reference attitude trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    /// `D(t) = D₀`.
    Constant(Mat3),
    /// `D(t) = R₀ · exp(t J(ω))`: constant body rate `ω`.
    Spin {
        /// `R₀`.
        r0: Mat3,
        /// Body rate, rad/s.
        omega: Vec3,
    },
    /// See [`Sinusoid`].
    Sinusoid(Sinusoid),
    /// The same sample at every instant (what a bus request carries).
    Sample(ReferenceSample),
}

impl Default for Reference {
    fn default() -> Self {
        Reference::Constant(Mat3::identity())
    }
}

impl Reference {
    /// `(D, d, ḋ)` at time `t` (s).
    pub fn sample(&self, t: f64) -> ReferenceSample {
        match *self {
            Reference::Constant(d) => ReferenceSample {
                attitude: d,
                rate: Vec3::zeros(),
                rate_dot: Vec3::zeros(),
            },
            Reference::Spin { r0, omega } => ReferenceSample {
                attitude: r0 * exp(&(omega * t)),
                rate: omega,
                rate_dot: Vec3::zeros(),
            },
            Reference::Sinusoid(s) => {
                let (su, cu) = (s.freq_u * t).sin_cos();
                let (sv, cv) = (s.freq_v * t).sin_cos();
                let (a, a1, a2) = (
                    s.amp_u * su,
                    s.amp_u * s.freq_u * cu,
                    -s.amp_u * s.freq_u * s.freq_u * su,
                );
                let (b, b1, b2) = (
                    s.amp_v * sv,
                    s.amp_v * s.freq_v * cv,
                    -s.amp_v * s.freq_v * s.freq_v * sv,
                );
                let bu = exp(&(s.u * a));
                let bv = exp(&(s.v * b));
                // d = α̇ Bᵀu + β̇ v, ḋ = α̈ Bᵀu − α̇β̇ v × Bᵀu + β̈ v with B = exp(β J(v)).
                let btu = bv.transpose() * s.u;
                ReferenceSample {
                    attitude: s.r0 * bu * bv,
                    rate: btu * a1 + s.v * b1,
                    rate_dot: btu * a2 - s.v.cross(&btu) * (a1 * b1) + s.v * b2,
                }
            }
            Reference::Sample(s) => s,
        }
    }
}

/// The error coordinates `(E, e) = (Dᵀ R, r − Eᵀ d)`.
#[inline]
pub fn error_coordinates(r: &Mat3, rate: &Vec3, reference: &ReferenceSample) -> (Mat3, Vec3) {
    if reference.rate == Vec3::zeros() && reference.attitude == Mat3::identity() {
        return (*r, *rate);
    }
    let e_mat = reference.attitude.transpose() * r;
    let e = rate - e_mat.transpose() * reference.rate;
    (e_mat, e)
}

/// The feed-forward `u_ff = M (Eᵀḋ − J(e) Eᵀd) + J(r) M r − J(e) M e`: with
/// `u = u_ff + τ` the plant's error obeys `M ė = −J(e) M e + τ` exactly.
#[inline]
pub fn feedforward(
    inertia: &Mat3,
    rate: &Vec3,
    e_mat: &Mat3,
    e: &Vec3,
    reference: &ReferenceSample,
) -> Vec3 {
    if reference.rate == Vec3::zeros() && reference.rate_dot == Vec3::zeros() && e == rate {
        // A constant reference: e = r, and the feed-forward below is exactly zero.
        return Vec3::zeros();
    }
    let gyro = rate.cross(&(inertia * rate)) - e.cross(&(inertia * e));
    let etd = e_mat.transpose() * reference.rate;
    let etdd = e_mat.transpose() * reference.rate_dot;
    inertia * (etdd - e.cross(&etd)) + gyro
}

/// The paper's tracking law on one potential: `k_p φ_T`, damping `K₂`.
#[derive(Clone, Debug)]
pub struct TrackingLaw {
    /// Inertia `M`, kg·m², body frame.
    pub inertia: Mat3,
    /// Damping `K₂`, N·m·s/rad (positive definite).
    pub damping: Mat3,
    /// Stiffness `k_p`, N·m (the energy of the potential's maximum).
    pub stiffness: f64,
    /// The potential `φ_T`.
    pub potential: ModifiedTrace,
}

/// What the law computes at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feedback {
    /// Body torque `u`, N·m.
    pub torque: Vec3,
    /// `φ_T(E)`.
    pub phi: f64,
    /// `E = Dᵀ R`.
    pub e_mat: Mat3,
    /// `e = r − Eᵀ d`, rad/s.
    pub e: Vec3,
}

impl TrackingLaw {
    /// `u` at attitude `r_mat`, body rate `rate` and reference sample `reference`.
    pub fn feedback(&self, r_mat: &Mat3, rate: &Vec3, reference: &ReferenceSample) -> Feedback {
        let (e_mat, e) = error_coordinates(r_mat, rate, reference);
        let (phi, dphi) = self.potential.value_and_differential(&e_mat);
        let torque = feedforward(&self.inertia, rate, &e_mat, &e, reference)
            - self.damping * e
            - dphi * self.stiffness;
        Feedback {
            torque,
            phi,
            e_mat,
            e,
        }
    }

    /// The energy `½ eᵀ M e + k_p φ_T(E)`, J.
    pub fn energy(&self, e_mat: &Mat3, e: &Vec3) -> f64 {
        0.5 * e.dot(&(self.inertia * e)) + self.stiffness * self.potential.value(e_mat)
    }

    /// The right-hand side of the closed loop (2): `ė = −M⁻¹(J(e) M e + K₂ e + k_p dφ_T(E))`.
    /// `None` when `M` is singular.
    pub fn error_dynamics(&self, e_mat: &Mat3, e: &Vec3) -> Option<Vec3> {
        let rhs = e.cross(&(self.inertia * e))
            + self.damping * e
            + self.potential.differential(e_mat) * self.stiffness;
        self.inertia.lu().solve(&(-rhs))
    }
}

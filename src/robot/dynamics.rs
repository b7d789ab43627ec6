//! Rigid-body dynamics of an arm: `M(q) q̈ + c(q, q̇) + g(q) = τ`.
//!
//! All spatial quantities are in base-frame coordinates about the base origin (Plücker
//! coordinates at a fixed point), so no per-link transforms of 6×6 matrices are needed:
//! a twist is `(ω, v₀)` with `v₀` the velocity of the body point at the base origin; a
//! wrench is `(n₀, f)` with `n₀` the moment about the base origin; a link's spatial inertia
//! is its mass `m`, first moment `h = m c` and rotational inertia about the origin `I₀`.
//!
//! - [`Arm::mass_matrix`]: the composite-rigid-body algorithm (symmetric positive definite
//!   when every degree of freedom moves some mass).
//! - [`Arm::inverse_dynamics`]: recursive Newton–Euler; [`Arm::bias`] is `c(q, q̇)` (the
//!   Coriolis and centrifugal torques) and [`Arm::gravity`] is `g(q)`, the torques that hold
//!   `q` still against gravity (`= ∂V/∂q` with `V` the potential energy).

// Tree recursions index several per-link arrays by link.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3};

use super::{Arm, JointKind};

/// A link's spatial inertia about the base origin, in base coordinates.
#[derive(Clone, Copy, Debug, Default)]
struct Body {
    m: f64,
    h: Vector3<f64>,
    i0: Matrix3<f64>,
}

impl Body {
    fn add(&mut self, o: &Body) {
        self.m += o.m;
        self.h += o.h;
        self.i0 += o.i0;
    }
    /// Momentum `(L₀, p)` of the twist `(ω, v₀)`.
    #[inline]
    fn apply(&self, w: &Vector3<f64>, v: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.i0 * w + self.h.cross(v), v * self.m - self.h.cross(w))
    }
}

/// `|c|² I − c cᵀ` (the parallel-axis term per unit mass).
#[inline]
fn shift(c: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal_element(c.norm_squared()) - c * c.transpose()
}

impl Arm {
    fn bodies(&self, frames: &[Isometry3<f64>]) -> Vec<Body> {
        self.links
            .iter()
            .zip(frames)
            .map(|(l, f)| match &l.inertial {
                None => Body::default(),
                Some(i) => {
                    let c = f * nalgebra::Point3::from(i.com);
                    let r = f.rotation.to_rotation_matrix();
                    let ic = r.matrix() * i.inertia * r.matrix().transpose();
                    Body {
                        m: i.mass,
                        h: c.coords * i.mass,
                        i0: ic + shift(&c.coords) * i.mass,
                    }
                }
            })
            .collect()
    }

    /// The unit twist `S` of link `k`'s joint (per unit `θ̇`), base coordinates.
    #[inline]
    fn motion(&self, frames: &[Isometry3<f64>], k: usize) -> (Vector3<f64>, Vector3<f64>) {
        let l = &self.links[k];
        let a = frames[k].rotation * l.axis.into_inner();
        match l.kind {
            JointKind::Prismatic => (Vector3::zeros(), a),
            _ => (a, frames[k].translation.vector.cross(&a)),
        }
    }

    /// The joint-space mass matrix `M(q)` (n×n, kg·m² / kg), by composite rigid bodies.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let frames = self.forward(q);
        let mut body = self.bodies(&frames);
        for k in (0..self.links.len()).rev() {
            if let Some(p) = self.links[k].parent {
                let b = body[k];
                body[p].add(&b);
            }
        }
        let n = self.n();
        let mut m = DMatrix::zeros(n, n);
        for i in 0..self.links.len() {
            let Some((di, gi)) = self.links[i].drive.gear() else {
                continue;
            };
            let (w, v) = self.motion(&frames, i);
            let (n0, f) = body[i].apply(&w, &v);
            let mut j = i;
            loop {
                if let Some((dj, gj)) = self.links[j].drive.gear() {
                    let (wj, vj) = self.motion(&frames, j);
                    let x = gi * gj * (wj.dot(&n0) + vj.dot(&f));
                    m[(di, dj)] += x;
                    if j != i {
                        m[(dj, di)] += x;
                    }
                }
                match self.links[j].parent {
                    Some(p) => j = p,
                    None => break,
                }
            }
        }
        m
    }

    /// Recursive Newton–Euler: the torques `τ = M q̈ + c(q, q̇) + g(q)` for gravity `gravity`
    /// (base frame, m/s²; pass [`super::GRAVITY`] or zero).
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: [f64; 3],
    ) -> DVector<f64> {
        let frames = self.forward(q);
        let body = self.bodies(&frames);
        let nl = self.links.len();
        let mut vel = vec![(Vector3::zeros(), Vector3::zeros()); nl];
        let mut force = vec![(Vector3::zeros(), Vector3::zeros()); nl];
        let mut acc = vec![(Vector3::zeros(), -Vector3::from(gravity)); nl];
        for k in 0..nl {
            let (mut w, mut v, mut aw, mut av) = match self.links[k].parent {
                Some(p) => (vel[p].0, vel[p].1, acc[p].0, acc[p].1),
                None => (
                    Vector3::zeros(),
                    Vector3::zeros(),
                    Vector3::zeros(),
                    -Vector3::from(gravity),
                ),
            };
            if let Some((d, g)) = self.links[k].drive.gear() {
                let (sw, sv) = self.motion(&frames, k);
                let (td, tdd) = (g * qd[d], g * qdd[d]);
                // Ṡ = V_parent × S.
                let (cw, cv) = (w.cross(&sw), w.cross(&sv) + v.cross(&sw));
                aw += cw * td + sw * tdd;
                av += cv * td + sv * tdd;
                w += sw * td;
                v += sv * td;
            }
            vel[k] = (w, v);
            acc[k] = (aw, av);
            let (pn, pf) = body[k].apply(&w, &v);
            let (an, af) = body[k].apply(&aw, &av);
            force[k] = (an + w.cross(&pn) + v.cross(&pf), af + w.cross(&pf));
        }
        let mut tau = DVector::zeros(self.n());
        for k in (0..nl).rev() {
            if let Some((d, g)) = self.links[k].drive.gear() {
                let (sw, sv) = self.motion(&frames, k);
                tau[d] += g * (sw.dot(&force[k].0) + sv.dot(&force[k].1));
            }
            if let Some(p) = self.links[k].parent {
                let f = force[k];
                force[p].0 += f.0;
                force[p].1 += f.1;
            }
        }
        tau
    }

    /// `c(q, q̇)`: Coriolis and centrifugal torques (no gravity).
    pub fn bias(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let z = vec![0.0; self.n()];
        self.inverse_dynamics(q, qd, &z, [0.0; 3])
    }

    /// `g(q)`: the torques that hold `q` still under [`super::GRAVITY`].
    pub fn gravity(&self, q: &[f64]) -> DVector<f64> {
        let z = vec![0.0; self.n()];
        self.inverse_dynamics(q, &z, &z, super::GRAVITY)
    }

    /// Kinetic energy `½ Σ Vᵀ I V` over the links, J.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let frames = self.forward(q);
        let body = self.bodies(&frames);
        let mut vel: Vec<(Vector3<f64>, Vector3<f64>)> = Vec::with_capacity(self.links.len());
        let mut e = 0.0;
        for k in 0..self.links.len() {
            let (mut w, mut v) = match self.links[k].parent {
                Some(p) => vel[p],
                None => (Vector3::zeros(), Vector3::zeros()),
            };
            if let Some((d, g)) = self.links[k].drive.gear() {
                let (sw, sv) = self.motion(&frames, k);
                w += sw * g * qd[d];
                v += sv * g * qd[d];
            }
            let (n0, f) = body[k].apply(&w, &v);
            e += 0.5 * (w.dot(&n0) + v.dot(&f));
            vel.push((w, v));
        }
        e
    }

    /// Potential energy under [`super::GRAVITY`], J (zero at the base origin's height).
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let frames = self.forward(q);
        let g = Vector3::from(super::GRAVITY);
        self.bodies(&frames).iter().map(|b| -g.dot(&b.h)).sum()
    }

    /// Forward dynamics: `q̈ = M⁻¹ (τ − c − g·[with_gravity])`. `None` when `M` is singular.
    pub fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &DVector<f64>,
        with_gravity: bool,
    ) -> Option<DVector<f64>> {
        let z = vec![0.0; self.n()];
        let g = if with_gravity {
            super::GRAVITY
        } else {
            [0.0; 3]
        };
        let rhs = tau - self.inverse_dynamics(q, qd, &z, g);
        let m = self.mass_matrix(q);
        m.cholesky().map(|c| c.solve(&rhs))
    }
}

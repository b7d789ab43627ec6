//! Koditschek–Rimon navigation functions on sphere worlds (the paper's eq. 3).
//!
//! With `γ = ‖q − q_d‖²`, `β₀ = ρ₀² − ‖q − q₀‖²`, `β_i = ‖q − q_i‖² − ρ_i²` and
//! `β = ∏ β_i`, everything is computed from `y = γ / β^{1/k}` (so `y^k = x = γ^k/β`):
//!
//! - `koditschek_rimon`: `φ = y (1 + y^k)^{-1/k}`, evaluated as `(1 + y^{-k})^{-1/k}`
//!   when `y ≥ 1`;
//! - `conditioned`: `φ = y/(1 + y)`.
//!
//! `β^{1/k}` is formed from `ln β = Σ ln β_i`, so neither `β` nor `γ^k` is ever formed and
//! nothing underflows; there is no `ln γ`, so the destination itself is a regular point.

use super::{Form, NavigationFunction};
use crate::scalar::{Jet1, Jet2, Scalar, vec};

/// A sphere world and its navigation function: a ball workspace `(q₀, ρ₀)` with ball
/// obstacles `(q_i, ρ_i)`, a destination and the tuning `k`, `form`.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereWorld<const D: usize> {
    /// The destination `q_d`.
    pub destination: [f64; D],
    /// Workspace centre `q₀`.
    pub workspace_center: [f64; D],
    /// Workspace radius `ρ₀`.
    pub workspace_radius: f64,
    /// Obstacle centres `q_i`.
    pub centers: Vec<[f64; D]>,
    /// Obstacle radii `ρ_i`.
    pub radii: Vec<f64>,
    /// The exponent `k` (≥ 2 for `koditschek_rimon`, ≥ 1 for `conditioned`).
    pub k: f64,
    /// The function served.
    pub form: Form,
}

/// `φ` as a function of `y` (see the module documentation), generic over jets.
#[inline]
pub(crate) fn phi_of_y<T: Scalar>(y: T, k: f64, form: Form) -> T {
    match form {
        Form::Conditioned => y / (y + 1.0),
        Form::KoditschekRimon => {
            if y.re() < 1.0 {
                y * (y.powf(k) + 1.0).powf(-1.0 / k)
            } else {
                (y.powf(-k) + 1.0).powf(-1.0 / k)
            }
        }
    }
}

/// `(φ(y), φ'(y))` for plain numbers.
#[inline]
pub(crate) fn phi_and_slope(y: f64, k: f64, form: Form) -> (f64, f64) {
    match form {
        Form::Conditioned => {
            let s = 1.0 / (1.0 + y);
            (y * s, s * s)
        }
        Form::KoditschekRimon => {
            if y < 1.0 {
                let s = 1.0 + y.powf(k);
                let p = s.powf(-1.0 / k);
                (y * p, p / s)
            } else {
                let t = y.powf(-k);
                let s = 1.0 + t;
                let p = s.powf(-1.0 / k);
                (p, p / s * t / y)
            }
        }
    }
}

impl<const D: usize> SphereWorld<D> {
    /// `γ = ‖q − q_d‖²` for generic scalars.
    #[inline]
    pub fn gamma<T: Scalar>(&self, q: &[T; D]) -> T {
        vec::norm2(&vec::sub_c(q, &self.destination))
    }

    /// `β_i` for generic scalars: `i = 0` is the workspace's `ρ₀² − ‖q − q₀‖²`, `i ≥ 1`
    /// obstacle `i − 1`'s `‖q − q_i‖² − ρ_i²`. Free space is where every `β_i > 0`.
    #[inline]
    pub fn beta<T: Scalar>(&self, i: usize, q: &[T; D]) -> T {
        if i == 0 {
            T::square_of(self.workspace_radius) - vec::norm2(&vec::sub_c(q, &self.workspace_center))
        } else {
            vec::norm2(&vec::sub_c(q, &self.centers[i - 1])) - T::square_of(self.radii[i - 1])
        }
    }

    /// `(γ, ln β)` for generic scalars; `None` when `q` is not in free space.
    #[inline]
    fn gamma_ln_beta<T: Scalar>(&self, q: &[T; D]) -> Option<(T, T)> {
        let gamma = self.gamma(q);
        let mut ln_beta = T::cst(0.0);
        for i in 0..=self.centers.len() {
            let bi = self.beta(i, q);
            if bi.re() <= 0.0 {
                return None;
            }
            ln_beta = if i == 0 { bi.ln() } else { ln_beta + bi.ln() };
        }
        Some((gamma, ln_beta))
    }

    /// `φ` for generic scalars (NaN outside free space).
    #[inline]
    pub fn eval<T: Scalar>(&self, q: &[T; D]) -> T {
        match self.gamma_ln_beta(q) {
            Some((gamma, ln_beta)) => {
                let y = gamma / (ln_beta / self.k).exp();
                phi_of_y(y, self.k, self.form)
            }
            None => T::cst(f64::NAN),
        }
    }

    /// The census function `k ln γ − ln β` for generic scalars (NaN outside free space).
    #[inline]
    pub fn census_eval<T: Scalar>(&self, q: &[T; D]) -> T {
        match self.gamma_ln_beta(q) {
            Some((gamma, ln_beta)) => gamma.ln() * self.k - ln_beta,
            None => T::cst(f64::NAN),
        }
    }

    /// The same world with another `k` or form.
    pub fn with_tuning(&self, k: f64, form: Form) -> Self {
        SphereWorld {
            k,
            form,
            ..self.clone()
        }
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.centers.len()
    }

    /// Whether the world has no obstacles.
    pub fn is_empty(&self) -> bool {
        self.centers.is_empty()
    }
}

impl<const D: usize> NavigationFunction<D> for SphereWorld<D> {
    fn destination(&self) -> [f64; D] {
        self.destination
    }

    fn form(&self) -> Form {
        self.form
    }

    fn k(&self) -> f64 {
        self.k
    }

    fn value(&self, q: &[f64; D]) -> f64 {
        self.eval(q)
    }

    /// Hand-written value and gradient: one pass over the obstacles, one logarithm.
    fn gradient(&self, q: &[f64; D]) -> (f64, [f64; D]) {
        let mut dq = [0.0; D];
        let mut gamma = 0.0;
        let mut d0 = [0.0; D];
        let mut n0 = 0.0;
        for i in 0..D {
            dq[i] = q[i] - self.destination[i];
            gamma += dq[i] * dq[i];
            d0[i] = q[i] - self.workspace_center[i];
            n0 += d0[i] * d0[i];
        }
        let b0 = self.workspace_radius * self.workspace_radius - n0;
        if b0.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return (f64::NAN, [f64::NAN; D]);
        }
        // ∇ln β = Σ ∇β_i/β_i; β accumulated as a product, renormalised through a logarithm
        // only when it drifts out of [1e-150, 1e150].
        let mut grad_ln_beta = [0.0; D];
        let inv0 = 1.0 / b0;
        for i in 0..D {
            grad_ln_beta[i] = -2.0 * d0[i] * inv0;
        }
        let mut prod = b0;
        let mut ln_acc = 0.0;
        for (c, r) in self.centers.iter().zip(&self.radii) {
            let mut d = [0.0; D];
            let mut n = 0.0;
            for i in 0..D {
                d[i] = q[i] - c[i];
                n += d[i] * d[i];
            }
            let bi = n - r * r;
            if bi.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return (f64::NAN, [f64::NAN; D]);
            }
            let inv = 2.0 / bi;
            for i in 0..D {
                grad_ln_beta[i] += d[i] * inv;
            }
            prod *= bi;
            if !(1e-150..=1e150).contains(&prod) {
                ln_acc += prod.ln();
                prod = 1.0;
            }
        }
        let ln_beta = ln_acc + prod.ln();
        let inv_b = (-ln_beta / self.k).exp(); // β^{-1/k}
        let y = gamma * inv_b;
        let (phi, slope) = phi_and_slope(y, self.k, self.form);
        let mut g = [0.0; D];
        let gk = gamma / self.k;
        for i in 0..D {
            // ∇y = β^{-1/k} (∇γ − γ ∇ln β / k)
            g[i] = slope * inv_b * (2.0 * dq[i] - gk * grad_ln_beta[i]);
        }
        (phi, g)
    }

    fn hessian(&self, q: &[f64; D]) -> Jet2<D> {
        self.eval(&Jet2::point(q))
    }

    /// Hand-written: `∇L = k∇γ/γ − Σ ∇β_i/β_i` and
    /// `∇²L = k(∇²γ/γ − ∇γ∇γᵀ/γ²) − Σ (∇²β_i/β_i − ∇β_i∇β_iᵀ/β_i²)`, no logarithm per
    /// obstacle (the value takes one, of the product).
    fn census_function(&self, q: &[f64; D]) -> Jet2<D> {
        let nan = Jet2 {
            re: f64::NAN,
            grad: [f64::NAN; D],
            hess: [[f64::NAN; D]; D],
        };
        let mut out = Jet2 {
            re: 0.0,
            grad: [0.0; D],
            hess: [[0.0; D]; D],
        };
        // term(c, sign, g, r2): adds w·ln(sign·(‖q−c‖² − r2)) with its derivatives, w = g.
        let mut prod = 1.0f64;
        let mut ln_acc = 0.0f64;
        let mut add = |c: &[f64; D], sign: f64, r2: f64, w: f64, out: &mut Jet2<D>| -> bool {
            let mut d = [0.0; D];
            let mut n = 0.0;
            for i in 0..D {
                d[i] = q[i] - c[i];
                n += d[i] * d[i];
            }
            let b = sign * (n - r2);
            if b.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return false;
            }
            let inv = 1.0 / b;
            // ∇b = 2 sign d, ∇²b = 2 sign I
            for i in 0..D {
                let gi = 2.0 * sign * d[i] * inv;
                out.grad[i] += w * gi;
                out.hess[i][i] += w * 2.0 * sign * inv;
                for j in 0..D {
                    out.hess[i][j] -= w * gi * 2.0 * sign * d[j] * inv;
                }
            }
            if w < 0.0 {
                prod *= b;
                if !(1e-150..=1e150).contains(&prod) {
                    ln_acc += prod.ln();
                    prod = 1.0;
                }
            }
            true
        };
        if !add(
            &self.workspace_center,
            -1.0,
            self.workspace_radius.powi(2),
            -1.0,
            &mut out,
        ) {
            return nan;
        }
        for (c, r) in self.centers.iter().zip(&self.radii) {
            if !add(c, 1.0, r * r, -1.0, &mut out) {
                return nan;
            }
        }
        // k ln γ, γ = ‖q − q_d‖² (−∞ at the destination).
        let gamma: f64 = (0..D).map(|i| (q[i] - self.destination[i]).powi(2)).sum();
        if gamma == 0.0 {
            return Jet2 {
                re: f64::NEG_INFINITY,
                ..nan
            };
        }
        add(&self.destination, 1.0, 0.0, self.k, &mut out);
        out.re = self.k * gamma.ln() - (ln_acc + prod.ln());
        out
    }

    fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        // `!(β > 0)`: a NaN coordinate is outside free space.
        if !(self.workspace_radius.powi(2) - vec::dist(q, &self.workspace_center).powi(2) > 0.0) {
            return Some(None);
        }
        for (i, (c, r)) in self.centers.iter().zip(&self.radii).enumerate() {
            if !(vec::dist(q, c).powi(2) - r * r > 0.0) {
                return Some(Some(i));
            }
        }
        None
    }
}

impl<const D: usize> SphereWorld<D> {
    /// `(φ, ∇φ)` through the generic path (used to cross-check the hand-written gradient).
    pub fn gradient_generic(&self, q: &[f64; D]) -> (f64, [f64; D]) {
        let j = self.eval(&Jet1::point(q));
        (j.re, j.grad)
    }
}

/// A random disk world for experiments and benchmarks: `n` disjoint disks (radii in
/// `[0.2, 0.6]·spacing`) in a workspace disk of radius `radius` at the origin, with at least
/// `gap` between any two boundaries, and a free destination. `None` if `n` disks do not fit
/// after many tries.
pub fn random_disk_world(n: usize, radius: f64, gap: f64, seed: u64) -> Option<SphereWorld<2>> {
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};
    let mut rng = StdRng::seed_from_u64(seed);
    let spacing = radius / (n as f64).sqrt().max(1.0);
    let mut centers: Vec<[f64; 2]> = Vec::new();
    let mut radii: Vec<f64> = Vec::new();
    let mut tries = 0;
    while centers.len() < n {
        tries += 1;
        if tries > 200_000 {
            return None;
        }
        let r = rng.random_range(0.2..0.6) * spacing * 0.5;
        let c = [
            rng.random_range(-radius..radius),
            rng.random_range(-radius..radius),
        ];
        if vec::dist(&c, &[0.0, 0.0]) + r + gap > radius {
            continue;
        }
        if centers
            .iter()
            .zip(&radii)
            .any(|(c2, r2)| vec::dist(&c, c2) < r + r2 + gap)
        {
            continue;
        }
        centers.push(c);
        radii.push(r);
    }
    loop {
        tries += 1;
        if tries > 400_000 {
            return None;
        }
        let d = [
            rng.random_range(-radius..radius),
            rng.random_range(-radius..radius),
        ];
        if vec::dist(&d, &[0.0, 0.0]) + gap > radius {
            continue;
        }
        if centers
            .iter()
            .zip(&radii)
            .all(|(c, r)| vec::dist(&d, c) > r + gap)
        {
            return Some(SphereWorld {
                destination: d,
                workspace_center: [0.0, 0.0],
                workspace_radius: radius,
                centers,
                radii,
                k: 2.0,
                form: Form::KoditschekRimon,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn me570() -> SphereWorld<2> {
        SphereWorld {
            destination: [7.25, 0.0],
            workspace_center: [0.0, 0.0],
            workspace_radius: 10.0,
            centers: vec![[3.75, 0.0], [0.0, -5.0], [-3.75, 3.75]],
            radii: vec![3.0, 1.5, 2.5],
            k: 4.0,
            form: Form::KoditschekRimon,
        }
    }

    #[test]
    fn paper_formula_and_log_space_agree() {
        for form in [Form::KoditschekRimon, Form::Conditioned] {
            let w = me570().with_tuning(4.0, form);
            let q = [-6.0, 1.0];
            let gamma: f64 = (q[0] - 7.25f64).powi(2) + q[1].powi(2);
            let beta = (100.0 - (q[0] * q[0] + q[1] * q[1]))
                * ((q[0] - 3.75f64).powi(2) + q[1].powi(2) - 9.0)
                * (q[0].powi(2) + (q[1] + 5.0f64).powi(2) - 2.25)
                * ((q[0] + 3.75f64).powi(2) + (q[1] - 3.75f64).powi(2) - 6.25);
            let direct = match form {
                Form::KoditschekRimon => gamma / (gamma.powi(4) + beta).powf(0.25),
                Form::Conditioned => gamma / (gamma + beta.powf(0.25)),
            };
            assert!((w.value(&q) - direct).abs() < 1e-14);
            let (p, g) = w.gradient(&q);
            let (p2, g2) = w.gradient_generic(&q);
            assert!((p - p2).abs() < 1e-15);
            for i in 0..2 {
                assert!((g[i] - g2[i]).abs() < 1e-13 * (1.0 + g[i].abs()));
            }
        }
    }

    #[test]
    fn hand_written_census_function_matches_jets() {
        let w = me570();
        for q in [[-6.0, 1.0], [1.0, 7.0], [5.0, -4.0]] {
            let a = w.census_function(&q);
            let b = w.census_eval(&Jet2::point(&q));
            assert!((a.re - b.re).abs() < 1e-12 * b.re.abs().max(1.0));
            for i in 0..2 {
                assert!((a.grad[i] - b.grad[i]).abs() < 1e-12 * (1.0 + b.grad[i].abs()));
                for j in 0..2 {
                    assert!(
                        (a.hess[i][j] - b.hess[i][j]).abs() < 1e-11 * (1.0 + b.hess[i][j].abs())
                    );
                }
            }
        }
    }

    #[test]
    fn destination_is_regular() {
        let w = me570();
        let j = w.hessian(&w.destination);
        assert_eq!(j.re, 0.0);
        assert_eq!(j.grad, [0.0, 0.0]);
        assert!(j.hess[0][0] > 0.0 && j.hess[1][1] > 0.0);
        assert!(j.hess[0][0].is_finite());
    }
}

//! The purging map `h_λ` from a star world onto its model sphere world (the paper's
//! eqs. 4–6, as written out in `docs/theory.md`, "Star worlds and the purging map").
//!
//! For each boundary `j` (the workspace `j = 0` and the obstacles) with star centre `c_j`,
//! implicit function `β_j` (positive in free space) and model ball `(c_j, ρ_j)`:
//!
//! ```text
//! T_j(q) = c_j + ρ_j (q − c_j) / r̂_j(u)              translated scaling
//! σ_j(q) = γ_d β̄_j / (γ_d β̄_j + λ β_j)                analytic switch, β̄_j = ∏_{i≠j} β_i
//! h_λ(q) = σ_d q + Σ_j σ_j T_j(q) = q + Σ_j σ_j (T_j(q) − q),   σ_d = 1 − Σ σ_j
//! ```
//!
//! On boundary `j`, `β_j = 0`, so `σ_j = 1`, every other switch vanishes and `h_λ = T_j`
//! lands on the model sphere `j`: boundaries map onto boundaries. The switches are
//! evaluated in log space: `σ_j` is the logistic function of
//! `ln γ_d + ln β − 2 ln β_j − ln λ`.

use super::{Form, SphereWorld};
use crate::geometry::Implicit;
use crate::scalar::{Jet1, Scalar, vec};

/// The purging map of a star world. See the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct PurgingMap<const D: usize> {
    /// The destination `q_d` (a fixed point of `h_λ`).
    pub destination: [f64; D],
    /// The switch parameter `λ > 0`.
    pub lambda: f64,
    /// The workspace boundary (its `β` is negated: positive inside).
    pub workspace: Implicit<D>,
    /// The model workspace radius `ρ₀`.
    pub workspace_rho: f64,
    /// The obstacles' implicit functions.
    pub obstacles: Vec<Implicit<D>>,
    /// The model ball radii `ρ_i`.
    pub rho: Vec<f64>,
}

impl<const D: usize> PurgingMap<D> {
    /// The model sphere world that `h_λ` maps onto, with the given tuning.
    pub fn model(&self, k: f64, form: Form) -> SphereWorld<D> {
        SphereWorld {
            destination: self.destination,
            workspace_center: self.workspace.center(),
            workspace_radius: self.workspace_rho,
            centers: self.obstacles.iter().map(|o| o.center()).collect(),
            radii: self.rho.clone(),
            k,
            form,
        }
    }

    /// The same map with another `λ`.
    pub fn with_lambda(&self, lambda: f64) -> Self {
        PurgingMap {
            lambda,
            ..self.clone()
        }
    }

    /// Boundary `j`'s implicit function and model radius (`j = 0` the workspace, `j = i + 1`
    /// obstacle `i`).
    #[inline]
    pub fn boundary(&self, j: usize) -> (&Implicit<D>, f64) {
        if j == 0 {
            (&self.workspace, self.workspace_rho)
        } else {
            (&self.obstacles[j - 1], self.rho[j - 1])
        }
    }

    /// The boundary function `β_j(q)` (`j = 0` the workspace, `j = i + 1` obstacle `i`),
    /// positive in free space.
    #[inline]
    pub fn beta<T: Scalar>(&self, j: usize, q: &[T; D]) -> T {
        if j == 0 {
            -self.workspace.beta(q)
        } else {
            self.obstacles[j - 1].beta(q)
        }
    }

    /// `None` when `q` is in free space; else the boundary violated (`Some(None)` for the
    /// workspace, `Some(Some(i))` for obstacle `i`).
    pub fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        if -self.workspace.beta(q) <= 0.0 {
            return Some(None);
        }
        // `!(β > 0)`, not `β <= 0`: at an obstacle's star centre β is 0/0, and the centre is
        // inside.
        self.obstacles
            .iter()
            .position(|o| !(o.beta(q) > 0.0))
            .map(Some)
    }

    /// `h_λ(q)` with whatever derivatives `T` carries; `None` outside free space.
    pub fn map<T: Scalar>(&self, q: &[T; D]) -> Option<[T; D]> {
        let m = self.obstacles.len() + 1;
        let mut ln_betas: Vec<T> = Vec::with_capacity(m);
        let mut ln_beta = T::cst(0.0);
        for j in 0..m {
            let b = self.beta(j, q);
            if b.re().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            let l = b.ln();
            ln_beta = ln_beta + l;
            ln_betas.push(l);
        }
        let gamma = vec::norm2(&vec::sub_c(q, &self.destination));
        let ln_lambda = self.lambda.ln();
        let mut h = *q;
        for (j, lb) in ln_betas.iter().enumerate() {
            let s = ln_beta - *lb * 2.0 - ln_lambda;
            let sigma = if s.re() < 300.0 {
                let t = gamma * s.exp();
                t / (t + 1.0)
            } else {
                (gamma.ln() + s).logistic()
            };
            if sigma.re() == 0.0 && gamma.re() > 0.0 {
                // An exactly vanishing switch contributes nothing (and its derivatives
                // underflowed with it).
                continue;
            }
            let (implicit, rho) = self.boundary(j);
            let c = implicit.center();
            let scale = implicit.inv_radius_at(q) * rho;
            for i in 0..D {
                // T_j(q) − q = (ρ_j/r̂_j(u) − 1)(q − c_j)
                let d = q[i] - c[i];
                h[i] = h[i] + sigma * (d * (scale - 1.0));
            }
        }
        Some(h)
    }

    /// The image of a point `q` of boundary `j` (`j = 0` the workspace): with `β_j = 0`
    /// the switch `σ_j` is exactly 1 and every other switch vanishes, so `h_λ(q) = T_j(q)`.
    /// `None` when `q` is not clear of every other boundary (then the boundaries touch and
    /// no switch is defined there).
    pub fn boundary_image(&self, j: usize, q: &[f64; D]) -> Option<[f64; D]> {
        for i in 0..=self.obstacles.len() {
            if i != j && self.beta(i, q) <= 0.0 {
                return None;
            }
        }
        let (implicit, rho) = self.boundary(j);
        let c = implicit.center();
        let scale = implicit.inv_radius_at(q) * rho;
        Some(std::array::from_fn(|i| c[i] + (q[i] - c[i]) * scale))
    }

    /// `h_λ(q)` and its Jacobian `Dh_λ(q)` (rows: components of `h`); `None` outside free
    /// space.
    pub fn jacobian(&self, q: &[f64; D]) -> Option<([f64; D], [[f64; D]; D])> {
        let h = self.map(&Jet1::point(q))?;
        Some((vec::re(&h), std::array::from_fn(|i| h[i].grad)))
    }
}

impl<const D: usize> PurgingMap<D> {
    /// Solve `h_λ(q) = p` for `q` by Newton's method from `p` (with a backtracking line
    /// search on `‖h_λ(q) − p‖`, staying in free space). `None` when it does not converge;
    /// unique when `h_λ` is a diffeomorphism.
    pub fn preimage(&self, p: &[f64; D]) -> Option<[f64; D]> {
        // Initial guesses: p itself, and the inverse radial scaling T_j^{-1}(p) of each
        // boundary (h_λ ≈ T_j near boundary j): same direction from c_j, distance
        // scaled by r̂_j(u)/ρ_j.
        let mut guesses = vec![*p];
        for j in 0..=self.obstacles.len() {
            let (imp, rho) = self.boundary(j);
            let c = imp.center();
            let d: [f64; D] = std::array::from_fn(|i| p[i] - c[i]);
            let n = crate::linalg::norm(&d);
            if n > 0.0 {
                let u = d.map(|v| v / n);
                let f = imp.radius(&u) / rho;
                guesses.push(std::array::from_fn(|i| c[i] + d[i] * f));
            }
        }
        guesses
            .into_iter()
            .filter(|q| self.blocking(q).is_none())
            .find_map(|q| self.preimage_from(p, q))
    }

    fn preimage_from(&self, p: &[f64; D], q0: [f64; D]) -> Option<[f64; D]> {
        let scale = self.workspace_rho;
        let mut q = q0;
        let resid =
            |h: &[f64; D]| crate::linalg::norm(&std::array::from_fn::<f64, D, _>(|i| h[i] - p[i]));
        let (mut h, mut dh) = self.jacobian(&q)?;
        let mut r = resid(&h);
        for _ in 0..200 {
            if r < 1e-13 * scale {
                return Some(q);
            }
            let rhs: [f64; D] = std::array::from_fn(|i| p[i] - h[i]);
            let step = crate::linalg::solve(dh, rhs)?;
            let mut alpha = 1.0;
            let mut moved = false;
            for _ in 0..50 {
                let cand: [f64; D] = std::array::from_fn(|i| q[i] + alpha * step[i]);
                if let Some((hc, dhc)) = self.jacobian(&cand) {
                    let rc = resid(&hc);
                    if rc < r {
                        q = cand;
                        h = hc;
                        dh = dhc;
                        r = rc;
                        moved = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !moved {
                return (r < 1e-9 * scale).then_some(q);
            }
        }
        (r < 1e-9 * scale).then_some(q)
    }
}

/// The determinant of a small square matrix (rows), by Gaussian elimination with partial
/// pivoting.
pub fn determinant<const D: usize>(mut a: [[f64; D]; D]) -> f64 {
    let mut det = 1.0;
    for col in 0..D {
        let mut piv = col;
        for r in col + 1..D {
            if a[r][col].abs() > a[piv][col].abs() {
                piv = r;
            }
        }
        if a[piv][col] == 0.0 {
            return 0.0;
        }
        if piv != col {
            a.swap(piv, col);
            det = -det;
        }
        det *= a[col][col];
        for r in col + 1..D {
            let f = a[r][col] / a[col][col];
            for c in col..D {
                a[r][c] -= f * a[col][c];
            }
        }
    }
    det
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> PurgingMap<2> {
        PurgingMap {
            destination: [8.0, 0.0],
            lambda: 100.0,
            workspace: Implicit::Ball {
                center: [0.0, 0.0],
                radius: 10.0,
            },
            workspace_rho: 10.0,
            obstacles: vec![Implicit::Quadric {
                center: [0.0, 0.0],
                a: [[1.0 / 9.0, 0.0], [0.0, 1.0]],
            }],
            rho: vec![1.0],
        }
    }

    #[test]
    fn boundaries_map_to_model_spheres() {
        let h = map();
        for t in 0..16 {
            let a = t as f64 * 0.39;
            // just outside the ellipse x²/9 + y² = 1
            let q = [3.0 * a.cos() * 1.000001, a.sin() * 1.000001];
            let p = h.map(&q).unwrap();
            let r = vec::dist(&p, &[0.0, 0.0]);
            assert!((r - 1.0).abs() < 1e-4, "{r}");
        }
        let p = h.map(&h.destination).unwrap();
        assert!(vec::dist(&p, &h.destination) < 1e-15);
    }

    #[test]
    fn determinant_of_known_matrices() {
        assert!((determinant([[2.0, 1.0], [1.0, 3.0]]) - 5.0).abs() < 1e-15);
        assert!(
            (determinant([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]) + 2.0).abs() < 1e-15
        );
    }
}

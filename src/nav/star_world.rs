//! Star-world navigation functions: `φ̃ = φ ∘ h`, the model sphere world's navigation
//! function pulled back through a star-to-sphere map `h` ([`PurgingMap`]: the paper's `h_λ`,
//! Proposition 2 with Theorem 3, or compact switches).
//!
//! Derivatives come from the chain rule carried by the jets:
//! `∇φ̃(q) = Dh(q)ᵀ ∇φ(h(q))`, and the Hessian adds `Σ_k ∂_kφ ∇²h_k`.

use super::{Form, NavigationFunction, PurgingMap, SphereWorld};
use crate::scalar::{Jet1, Jet2};

/// A navigation function on a star world. See the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct StarWorld<const D: usize> {
    /// The purging map onto the model world.
    pub map: PurgingMap<D>,
    /// The model sphere world's navigation function.
    pub model: SphereWorld<D>,
}

impl<const D: usize> StarWorld<D> {
    /// Build from a purging map and the model's tuning.
    pub fn new(map: PurgingMap<D>, k: f64, form: Form) -> Self {
        let model = map.model(k, form);
        StarWorld { map, model }
    }

    /// The switch parameter `λ` of analytic switches.
    pub fn lambda(&self) -> Option<f64> {
        self.map.lambda()
    }

    /// Which switches the map uses.
    pub fn transform(&self) -> super::purging::Transform {
        self.map.switches.transform()
    }
}

impl<const D: usize> NavigationFunction<D> for StarWorld<D> {
    fn destination(&self) -> [f64; D] {
        self.map.destination
    }

    fn form(&self) -> Form {
        self.model.form
    }

    fn k(&self) -> f64 {
        self.model.k
    }

    fn value(&self, q: &[f64; D]) -> f64 {
        match self.map.map(q) {
            Some(p) => self.model.eval(&p),
            None => f64::NAN,
        }
    }

    fn gradient(&self, q: &[f64; D]) -> (f64, [f64; D]) {
        match self.map.map(&Jet1::point(q)) {
            Some(p) => {
                let j = self.model.eval(&p);
                (j.re, j.grad)
            }
            None => (f64::NAN, [f64::NAN; D]),
        }
    }

    fn hessian(&self, q: &[f64; D]) -> Jet2<D> {
        match self.map.map(&Jet2::point(q)) {
            Some(p) => self.model.eval(&p),
            None => crate::scalar::Scalar::cst(f64::NAN),
        }
    }

    fn census_function(&self, q: &[f64; D]) -> Jet2<D> {
        match self.map.map(&Jet2::point(q)) {
            Some(p) => self.model.census_eval(&p),
            None => crate::scalar::Scalar::cst(f64::NAN),
        }
    }

    /// The model's Hessian at `h(q)`, which is congruent to the composite's only where `Dh`
    /// is invertible and orientation-preserving: NaN (so degenerate) where `det Dh ≤ 0`, is
    /// not finite, or `q` is not in free space.
    fn census_model_hessian(&self, q: &[f64; D]) -> [[f64; D]; D] {
        match self.map.jacobian(q) {
            Some((p, dh)) if crate::linalg::determinant(dh) > 0.0 => {
                self.model.census_eval(&Jet2::point(&p)).hess
            }
            _ => [[f64::NAN; D]; D],
        }
    }

    fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        self.map.blocking(q)
    }
}

//! [`Nav`]: a navigation function of either kind, sphere world or star world, behind one
//! type (what the tuner returns and the service serves).

use super::{Form, NavigationFunction, SphereWorld, StarWorld};
use crate::scalar::Jet2;

/// A navigation function of either kind.
#[derive(Clone, Debug)]
pub enum Nav<const D: usize> {
    /// A sphere world (no purging map).
    Sphere(SphereWorld<D>),
    /// A star world through `h_λ`.
    Star(StarWorld<D>),
}

macro_rules! delegate {
    ($self:ident, $n:ident => $e:expr) => {
        match $self {
            Nav::Sphere($n) => $e,
            Nav::Star($n) => $e,
        }
    };
}

impl<const D: usize> NavigationFunction<D> for Nav<D> {
    fn destination(&self) -> [f64; D] {
        delegate!(self, n => n.destination())
    }
    fn form(&self) -> Form {
        delegate!(self, n => n.form())
    }
    fn k(&self) -> f64 {
        delegate!(self, n => n.k())
    }
    fn value(&self, q: &[f64; D]) -> f64 {
        delegate!(self, n => n.value(q))
    }
    fn gradient(&self, q: &[f64; D]) -> (f64, [f64; D]) {
        delegate!(self, n => n.gradient(q))
    }
    fn hessian(&self, q: &[f64; D]) -> Jet2<D> {
        delegate!(self, n => n.hessian(q))
    }
    fn census_function(&self, q: &[f64; D]) -> Jet2<D> {
        delegate!(self, n => n.census_function(q))
    }
    fn census_model_hessian(&self, q: &[f64; D]) -> [[f64; D]; D] {
        delegate!(self, n => n.census_model_hessian(q))
    }
    fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        delegate!(self, n => n.blocking(q))
    }
}

impl<const D: usize> Nav<D> {
    /// `λ` for star worlds with the paper's analytic switches.
    pub fn lambda(&self) -> Option<f64> {
        match self {
            Nav::Sphere(_) => None,
            Nav::Star(s) => s.lambda(),
        }
    }
    /// The star-to-sphere map's switches (`None` for sphere worlds).
    pub fn transform(&self) -> Option<super::purging::Transform> {
        match self {
            Nav::Sphere(_) => None,
            Nav::Star(s) => Some(s.transform()),
        }
    }
    /// The same function with another `k` and form.
    pub fn retuned(&self, k: f64, form: Form) -> Self {
        match self {
            Nav::Sphere(s) => Nav::Sphere(s.with_tuning(k, form)),
            Nav::Star(s) => Nav::Star(StarWorld::new(s.map.clone(), k, form)),
        }
    }
}

//! [`Potential`]: what every potential-driven law needs of its potential — a value and a
//! gradient where they exist, and otherwise the boundary that blocks the point. A
//! [`NavigationFunction`] is one (through the blanket implementation here); so is an
//! artificial potential field (`crate::planner::apf::ApfField`), which has no Koditschek–Rimon
//! internals (`form`, `k`, census function) and cannot be certified. The natural-motion
//! feedback ([`crate::sim::NaturalMotion`]) runs on any of them.

use super::NavigationFunction;

/// Why a potential has no value at a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blocked {
    /// Outside the workspace.
    Workspace,
    /// Inside obstacle `i`.
    Obstacle(usize),
    /// In free space, but the value or gradient is not a finite number there.
    NotFinite,
}

/// A potential on a free space in `R^D`: a goal, and a fallible value with its gradient.
pub trait Potential<const D: usize>: Send + Sync {
    /// The goal (the potential's minimum).
    fn goal(&self) -> [f64; D];
    /// `(U(q), ∇U(q))` in one evaluation, or what blocks `q`.
    fn potential(&self, q: &[f64; D]) -> Result<(f64, [f64; D]), Blocked>;
}

/// Every navigation function is a potential. One evaluation of its gradient decides: a
/// finite value is served; otherwise (outside free space the gradient is NaN) the blocking
/// boundary is looked up, which costs a second evaluation only on that path.
impl<const D: usize, N: NavigationFunction<D> + ?Sized> Potential<D> for N {
    fn goal(&self) -> [f64; D] {
        self.destination()
    }

    fn potential(&self, q: &[f64; D]) -> Result<(f64, [f64; D]), Blocked> {
        let (phi, g) = self.gradient(q);
        if phi.is_finite() && g.iter().all(|v| v.is_finite()) {
            // The gradient of a sphere or star world is finite exactly in free space, but
            // an implementation may extend it: keep the contract of `blocking`.
            if phi < 1.0 || self.is_free(q) {
                return Ok((phi, g));
            }
        }
        Err(match self.blocking(q) {
            Some(None) => Blocked::Workspace,
            Some(Some(i)) => Blocked::Obstacle(i),
            None => Blocked::NotFinite,
        })
    }
}

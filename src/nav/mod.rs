//! Navigation functions and their certification.
//!
//! A navigation function on a free space `F` is a smooth `φ: F → [0, 1]` with a unique
//! minimum (`φ = 0`) at the destination, `φ = 1` on every boundary, and only non-degenerate
//! critical points (Morse). Driving a mechanical system with `u = −K_p ∇φ − K_d q̇` then
//! brings almost every start to the destination, and a start with energy below `K_p` never
//! touches a boundary.
//!
//! - [`SphereWorld`]: Koditschek–Rimon on a ball with ball-shaped holes (the paper's eq. 3).
//! - [`StarWorld`]: the same pulled back through a star-to-sphere map `h` ([`PurgingMap`]: the
//!   paper's `h_λ` or compact switches) from
//!   a world of star-shaped obstacles onto its model sphere world (eqs. 4–6).
//! - [`census`]: finds every critical point and checks the navigation-function properties.
//! - [`Nav`]: either kind behind one type.
//!
//! Tuning `k` and `λ` runs trial simulations, so it lives a layer above, in
//! [`crate::certify`].

mod any;
pub mod census;
pub mod contract;
pub mod kinematic;
pub mod potential;
pub mod purging;
pub mod so3;
pub mod sphere_world;
pub mod star_world;
pub mod tree;

pub use any::Nav;
pub use census::{Census, CensusOptions, CriticalPoint};
pub use potential::{Blocked, Potential};
pub use purging::{PurgingMap, Switches, Transform};
pub use sphere_world::SphereWorld;
pub use star_world::StarWorld;

use serde::{Deserialize, Serialize};

use crate::scalar::Jet2;

/// Which monotone function of `x = γ^k/β` is served (docs/interface.md `form`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// The paper's `φ = γ/(γ^k + β)^{1/k} = (x/(1+x))^{1/k}`: smooth up to the boundary,
    /// but flat far from the goal when `k` is large.
    KoditschekRimon,
    /// `φ = γ/(γ + β^{1/k}) = x^{1/k}/(1 + x^{1/k})`: the same critical points and indices,
    /// with gradients that stay usable at large `k`.
    Conditioned,
}

impl Form {
    /// The name on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Form::KoditschekRimon => "koditschek_rimon",
            Form::Conditioned => "conditioned",
        }
    }
}

/// A navigation function on a free space in `R^D`.
///
/// Every implementation passes the same contract suite (`tests/it/nav_contract.rs`).
/// All methods take a configuration `q` in free space; outside it the results are
/// unspecified (typically NaN) — use [`NavigationFunction::blocking`] first.
pub trait NavigationFunction<const D: usize>: Send + Sync {
    /// The destination `q_d` (`φ(q_d) = 0`).
    fn destination(&self) -> [f64; D];
    /// The function served.
    fn form(&self) -> Form;
    /// The exponent `k`.
    fn k(&self) -> f64;
    /// `φ(q)`.
    fn value(&self, q: &[f64; D]) -> f64;
    /// `(φ(q), ∇φ(q))`.
    fn gradient(&self, q: &[f64; D]) -> (f64, [f64; D]);
    /// `φ(q)` with its gradient and Hessian.
    fn hessian(&self, q: &[f64; D]) -> Jet2<D>;
    /// The census function `L(q) = ln(γ^k/β)` (pulled back through `h_λ` for star worlds),
    /// with gradient and Hessian. `φ` is a strictly increasing function of `L`, so away from
    /// the destination both have the same critical points with the same indices, and `L` is
    /// far better conditioned when `k` is large. `−∞` at the destination.
    fn census_function(&self, q: &[f64; D]) -> Jet2<D>;
    /// The Hessian of the census function in the coordinates of the model the function is
    /// built on: for a star world `∇²L_model(h(q))`, which at a critical point equals
    /// `Dh⁻ᵀ ∇²(L ∘ h) Dh⁻¹` (congruent: same index) and is undistorted by the map's
    /// stretching. The census judges degeneracy on it. Default: the census function's own
    /// Hessian.
    fn census_model_hessian(&self, q: &[f64; D]) -> [[f64; D]; D] {
        self.census_function(q).hess
    }
    /// `None` when `q` is in the (fitted) free space; otherwise the boundary it violates:
    /// `Some(None)` for the workspace, `Some(Some(i))` for obstacle `i`.
    fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>>;
    /// Whether `q` is in free space.
    fn is_free(&self, q: &[f64; D]) -> bool {
        self.blocking(q).is_none()
    }
}

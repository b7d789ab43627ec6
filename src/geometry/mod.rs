//! Geometry: the smooth implicit functions β that describe star-shaped boundaries, the true
//! shapes they were fitted to (parry), and the fitting itself.
//!
//! Every boundary in natmo, exact or fitted, is described the same way: a centre `c` and a
//! positive radial function `r̂(u)` on unit directions `u`, with
//!
//! ```text
//! β(q) = ‖q − c‖² / r̂(u)² − 1,   u = (q − c)/‖q − c‖,
//! ```
//!
//! negative inside, zero on the boundary, positive outside, and smooth away from `c`.
//! `1 + β` is homogeneous of degree 2 in `q − c`, which is what the purging map's scaling
//! `ν = ρ √(1+β) / ‖q − c‖ = ρ / r̂(u)` needs. Balls and ellipses/ellipsoids are exact
//! ([`Implicit::Ball`], [`Implicit::Quadric`]); everything else is a [`RadialFn`] fitted to
//! ray casts against the parry shape.

pub mod fit;
pub mod implicit;
pub mod junction;
pub mod kernel;
pub mod la;
pub(crate) mod lsq;
pub mod quadric;
pub mod shape2d;
pub mod shape3d;
pub mod shapes;
pub mod solid;
mod surface;

pub use implicit::{Implicit, RadialFn};

use std::fmt::Debug;

/// The true (unfitted) shape of a boundary, used for collision and clearance checks.
pub trait TrueShape<const D: usize>: Send + Sync + Debug {
    /// Signed Euclidean distance from `q` to the shape's boundary: negative inside the shape,
    /// positive outside.
    fn signed_distance(&self, q: &[f64; D]) -> f64;
    /// Whether `q` is inside the closed shape.
    fn contains(&self, q: &[f64; D]) -> bool {
        self.signed_distance(q) <= 0.0
    }
    /// The boundary as triangles, for pictures (3-D shapes; `None` where there is none).
    fn surface(&self) -> Option<Surface> {
        None
    }
}

/// A closed triangle surface in 3-D, outward oriented (for pictures, not for checks).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Surface {
    /// Vertices.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles, indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

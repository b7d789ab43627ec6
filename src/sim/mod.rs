//! Simulation of natural-motion closed loops.

pub mod arm;
pub mod governor;
pub mod ode;
pub mod point_mass;
pub mod rigid_body;

/// The point-mass laws under limits live with the other laws, in [`crate::control`].
pub use crate::control::limited;
pub use crate::control::point::{NaturalMotion, PointControl, PointFeedback};
pub use point_mass::{
    Observer, Run, Sample, SimOptions, simulate, simulate_observed, simulate_with,
};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::nav::NavigationFunction;
use crate::world::World;

/// `n` random starts, uniform in the box `[lo, hi]`, in the fitted free space of `nav`,
/// with positive clearance to the world's true shapes and farther than `tol` from the
/// destination. Fewer when free space is too small to find them in `1000 n` draws.
pub fn random_free_starts<const D: usize, N: NavigationFunction<D> + ?Sized>(
    w: &World<D>,
    nav: &N,
    lo: [f64; D],
    hi: [f64; D],
    n: usize,
    seed: u64,
    tol: f64,
) -> Vec<[f64; D]> {
    random_starts_where(w, lo, hi, n, seed, tol, &mut |q| Ok(nav.is_free(q))).unwrap_or_default()
}

/// [`random_free_starts`] with the free-space test given as a function (a remote service's
/// answer, say); the draws and so the starts are the same for the same test. An error of the
/// test stops the sampling with it.
pub fn random_starts_where<const D: usize>(
    w: &World<D>,
    lo: [f64; D],
    hi: [f64; D],
    n: usize,
    seed: u64,
    tol: f64,
    is_free: &mut dyn FnMut(&[f64; D]) -> Result<bool, String>,
) -> Result<Vec<[f64; D]>, String> {
    let mut rng = StdRng::seed_from_u64(seed);
    let goal = w.destination;
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < 1000 * n.max(1) {
        tries += 1;
        let q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
        let d: f64 = (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        if d > tol && w.clearance(&q).0 > 0.0 && is_free(&q)? {
            out.push(q);
        }
    }
    Ok(out)
}

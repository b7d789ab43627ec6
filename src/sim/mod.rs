//! Simulation of natural-motion closed loops.

pub mod arm;
pub mod point_mass;
pub mod rigid_body;

pub use point_mass::{Run, SimOptions, simulate};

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
    let mut rng = StdRng::seed_from_u64(seed);
    let goal = w.destination;
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < 1000 * n.max(1) {
        tries += 1;
        let q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
        let d: f64 = (0..D).map(|i| (q[i] - goal[i]).powi(2)).sum::<f64>().sqrt();
        if nav.is_free(&q) && w.clearance(&q).0 > 0.0 && d > tol {
            out.push(q);
        }
    }
    out
}

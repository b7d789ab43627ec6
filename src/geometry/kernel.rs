//! Kernel points of polygons and polyhedra.
//!
//! The kernel of a closed polygon or polyhedral surface (the points that see the whole
//! boundary) is the intersection of the inner sides of all its face planes: from a point
//! strictly inside every one of them, each face is crossed outwards by any ray, so a ray
//! crosses the boundary exactly once. The best star centre is the Chebyshev centre of that
//! intersection, the point maximising the smallest distance to the face planes,
//! `max_x min_i (b_i − n_i·x)`: a concave piecewise-linear maximisation, solved here by the
//! central-cut ellipsoid method (robust, a few hundred iterations in 2-D and 3-D).

// `!(a < b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::la;
use super::shapes::Plane;

/// The smallest inner margin `min_i (b_i − n_i·x)`: positive exactly in the open kernel.
pub fn kernel_margin<const D: usize>(planes: &[Plane<D>], x: &[f64; D]) -> f64 {
    planes
        .iter()
        .map(|p| p.inner_margin(x))
        .fold(f64::INFINITY, crate::linalg::nan_min)
}

/// The index of the plane with the smallest inner margin at `x`.
pub fn worst_plane<const D: usize>(planes: &[Plane<D>], x: &[f64; D]) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, p) in planes.iter().enumerate() {
        let m = p.inner_margin(x);
        if m < best.0 {
            best = (m, i);
        }
    }
    best.1
}

/// The Chebyshev centre of the planes' inner sides within the box `[lo, hi]` (which must
/// contain the kernel): the point maximising [`kernel_margin`], and that margin (≤ 0 when
/// the kernel is empty). `planes` must be non-empty.
pub fn chebyshev_center<const D: usize>(
    planes: &[Plane<D>],
    lo: &[f64; D],
    hi: &[f64; D],
) -> ([f64; D], f64) {
    let n = D as f64;
    let mut c: [f64; D] = std::array::from_fn(|i| 0.5 * (lo[i] + hi[i]));
    let r0 = 0.5 * la::dist(lo, hi) * 1.01 + 1e-300;
    // P: the ellipsoid's shape matrix, {x : (x − c)ᵀ P⁻¹ (x − c) ≤ 1}.
    let mut p: [[f64; D]; D] =
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { r0 * r0 } else { 0.0 }));
    let mut best = (c, kernel_margin(planes, &c));
    let iters = 250 * D * D;
    for _ in 0..iters {
        let j = worst_plane(planes, &c);
        let m = planes[j].inner_margin(&c);
        if m > best.1 {
            best = (c, m);
        }
        // The margin increases along −n_j: keep the half {x : n_j·(x − c) ≤ 0}.
        let a = planes[j].normal;
        let pa = la::mat_vec(&p, &a);
        let apa = la::dot(&a, &pa);
        if !(apa > (1e-15 * r0).powi(2)) {
            break;
        }
        let s = apa.sqrt();
        let b = la::scale(&pa, 1.0 / s);
        c = la::axpy(&c, -1.0 / (n + 1.0), &b);
        let f = n * n / (n * n - 1.0);
        for (r, row) in p.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = f * (*v - 2.0 / (n + 1.0) * b[r] * b[k]);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape2d::edge_planes;

    #[test]
    fn l_shape_kernel_is_the_corner_square() {
        // L shape: kernel is [0,1]², Chebyshev centre (0.5, 0.5), margin 0.5
        let l = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        let (c, m) = chebyshev_center(&edge_planes(&l), &[0.0, 0.0], &[3.0, 3.0]);
        assert!((m - 0.5).abs() < 1e-9, "{m}");
        assert!(la::dist(&c, &[0.5, 0.5]) < 1e-6, "{c:?}");
    }

    #[test]
    fn empty_kernel_has_negative_margin() {
        // a U shape: no point sees both arms' inner sides
        let u = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        let (_, m) = chebyshev_center(&edge_planes(&u), &[0.0, 0.0], &[3.0, 3.0]);
        assert!(m <= 0.0, "{m}");
    }
}

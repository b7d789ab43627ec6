//! What the loader and the fitter need from a true shape, beyond [`TrueShape`]: ray casts,
//! bounds, faces, and a boundary decomposition into patches for certified clearance checks.
//!
//! Certified clearance ([`certify_boundary`]): the boundary is covered by patches, each with a
//! centre point `x` and a radius `ρ` such that every boundary point of the patch lies within
//! `ρ` of `x`. For a 1-Lipschitz function `f` (a signed distance, or minus one), `f(x) − ρ`
//! is a lower bound of `f` on the patch. Patches are subdivided until every lower bound is
//! positive (certified), a point with `f ≤ 0` is found (violated), or patches become smaller
//! than a tolerance (unresolved: the sets touch to within that tolerance). This is exact up
//! to floating point, with no sampling gap.

use super::TrueShape;
use super::la;

/// A supporting plane of a face: `normal · x ≤ offset` on the inner side; `normal` is unit
/// and points out of the shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane<const D: usize> {
    /// Outward unit normal.
    pub normal: [f64; D],
    /// Offset: the face lies on `normal · x = offset`.
    pub offset: f64,
}

impl<const D: usize> Plane<D> {
    /// Signed distance of `x` to the plane, positive on the inner side.
    #[inline]
    pub fn inner_margin(&self, x: &[f64; D]) -> f64 {
        self.offset - la::dot(&self.normal, x)
    }
}

/// A piece of a boundary, for [`certify_boundary`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Patch<const D: usize> {
    /// A flat simplex: a segment (2-D, two vertices) or a triangle (3-D, three vertices).
    Flat([[f64; D]; D]),
    /// The rectangle `[lo, hi]` of the parameter domain of the shape's curved piece `map`
    /// (see [`Solid::param_point`]); in 2-D the second parameter is unused (`lo[1] = hi[1]`).
    Param {
        /// Which parametrised piece of the shape.
        map: u8,
        /// Lower parameter corner.
        lo: [f64; 2],
        /// Upper parameter corner.
        hi: [f64; 2],
    },
}

/// A true shape that can be fitted and checked (implemented for 2-D and 3-D shapes in
/// [`crate::geometry::shape2d`] and [`crate::geometry::shape3d`]). All coordinates are in
/// the world frame.
pub trait Solid<const D: usize>: TrueShape<D> + 'static {
    /// The parameter `t ∈ (0, max_t]` of the first boundary point on the ray
    /// `origin + t·dir` (`dir` unit), or `None`. From outside it is the entry point; from
    /// inside, the first exit.
    fn ray_boundary(&self, origin: &[f64; D], dir: &[f64; D], max_t: f64) -> Option<f64>;
    /// An axis-aligned box `(lo, hi)` containing the shape.
    fn aabb(&self) -> ([f64; D], [f64; D]);
    /// Whether the shape is convex.
    fn is_convex(&self) -> bool;
    /// The centroid (of the area or volume).
    fn centroid(&self) -> [f64; D];
    /// For polygons and polyhedra: the supporting planes of every face (their intersection
    /// of inner sides is the kernel). `None` for shapes with curved boundary (all convex).
    fn face_planes(&self) -> Option<Vec<Plane<D>>>;
    /// Corner points whose directions the radial fit must sample (may be empty).
    fn corners(&self) -> Vec<[f64; D]>;
    /// Patches covering the whole boundary.
    fn boundary_patches(&self) -> Vec<Patch<D>>;
    /// The boundary point at parameter `s` of the curved piece `map`.
    fn param_point(&self, map: u8, s: [f64; 2]) -> [f64; D];
    /// Bounds `[L0, L1]` on `‖∂x/∂s_0‖` and `‖∂x/∂s_1‖` over the piece `map`.
    fn param_lipschitz(&self, map: u8) -> [f64; 2];
    /// The exact Euclidean distance between the two shapes when a closed-form or convex
    /// query is available (0 when they intersect), else `None`.
    fn exact_distance(&self, other: &Self) -> Option<f64>;
}

/// The size of a shape: the diagonal of its bounding box.
pub fn size<const D: usize, S: Solid<D> + ?Sized>(s: &S) -> f64 {
    let (lo, hi) = s.aabb();
    la::dist(&lo, &hi)
}

/// Centre point and covering radius of a patch.
pub fn patch_ball<const D: usize, S: Solid<D> + ?Sized>(s: &S, p: &Patch<D>) -> ([f64; D], f64) {
    match p {
        Patch::Flat(v) => {
            let mut g = [0.0; D];
            for vi in v {
                g = la::add(&g, vi);
            }
            g = la::scale(&g, 1.0 / D as f64);
            let r = v.iter().map(|vi| la::dist(vi, &g)).fold(0.0, f64::max);
            (g, r)
        }
        Patch::Param { map, lo, hi } => {
            let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
            let l = s.param_lipschitz(*map);
            let r = l[0] * (hi[0] - lo[0]) / 2.0 + l[1] * (hi[1] - lo[1]) / 2.0;
            (s.param_point(*map, mid), r)
        }
    }
}

/// Split a patch into smaller ones covering it.
pub fn subdivide<const D: usize>(p: &Patch<D>) -> Vec<Patch<D>> {
    match p {
        Patch::Flat(v) => {
            if D == 2 {
                let m = la::scale(&la::add(&v[0], &v[1]), 0.5);
                let mut a = *v;
                let mut b = *v;
                a[1] = m;
                b[0] = m;
                vec![Patch::Flat(a), Patch::Flat(b)]
            } else {
                // D == 3: four triangles through the edge midpoints.
                let m = |i: usize, j: usize| la::scale(&la::add(&v[i], &v[j]), 0.5);
                let (m01, m12, m20) = (m(0, 1), m(1, 2), m(2, 0));
                let tri = |a: [f64; D], b: [f64; D], c: [f64; D]| {
                    let mut t = *v;
                    t[0] = a;
                    t[1] = b;
                    t[2] = c;
                    Patch::Flat(t)
                };
                vec![
                    tri(v[0], m01, m20),
                    tri(m01, v[1], m12),
                    tri(m20, m12, v[2]),
                    tri(m01, m12, m20),
                ]
            }
        }
        Patch::Param { map, lo, hi } => {
            let mut out = vec![(*lo, *hi)];
            for k in 0..2 {
                if hi[k] > lo[k] {
                    out = out
                        .into_iter()
                        .flat_map(|(l, h)| {
                            let m = (l[k] + h[k]) / 2.0;
                            let mut h1 = h;
                            h1[k] = m;
                            let mut l2 = l;
                            l2[k] = m;
                            [(l, h1), (l2, h)]
                        })
                        .collect();
                }
            }
            out.into_iter()
                .map(|(lo, hi)| Patch::Param { map: *map, lo, hi })
                .collect()
        }
    }
}

/// Split a parameter rectangle into an `n0 × n1` grid of patches.
pub fn param_grid<const D: usize>(
    map: u8,
    lo: [f64; 2],
    hi: [f64; 2],
    n0: usize,
    n1: usize,
) -> Vec<Patch<D>> {
    let mut out = Vec::with_capacity(n0 * n1);
    for i in 0..n0 {
        for j in 0..n1 {
            let s = |k: usize, n: usize, a: usize| lo[k] + (hi[k] - lo[k]) * a as f64 / n as f64;
            out.push(Patch::Param {
                map,
                lo: [s(0, n0, i), s(1, n1, j)],
                hi: [s(0, n0, i + 1), s(1, n1, j + 1)],
            });
        }
    }
    out
}

/// The outcome of [`certify_boundary`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clearance<const D: usize> {
    /// `f > 0` on the whole boundary; `lower` is a certified lower bound of its minimum.
    Certified {
        /// Lower bound of `min f` over the boundary (> 0).
        lower: f64,
    },
    /// A boundary point with `f ≤ 0`.
    Violated {
        /// The point.
        point: [f64; D],
        /// `f` there.
        value: f64,
    },
    /// Undecided down to the tolerance: `f` is below `tol` somewhere near `point`.
    Unresolved {
        /// The point.
        point: [f64; D],
        /// `f` there (positive, but not more than the tolerance).
        value: f64,
    },
}

/// Certify that the 1-Lipschitz function `f` is positive on the whole boundary of `shape`
/// (see the module documentation). `tol` is the smallest patch radius considered; `budget`
/// caps the number of evaluations of `f` (the outcome is `Unresolved` when exhausted).
pub fn certify_boundary<const D: usize, S: Solid<D> + ?Sized>(
    shape: &S,
    f: &dyn Fn(&[f64; D]) -> f64,
    tol: f64,
    budget: usize,
) -> Clearance<D> {
    let mut stack = shape.boundary_patches();
    let mut lower = f64::INFINITY;
    let mut evals = 0usize;
    let mut worst: Option<([f64; D], f64)> = None;
    while let Some(p) = stack.pop() {
        let (x, rho) = patch_ball(shape, &p);
        let v = f(&x);
        evals += 1;
        if !v.is_finite() || v <= 0.0 {
            return Clearance::Violated { point: x, value: v };
        }
        if v - rho > 0.0 {
            lower = lower.min(v - rho);
            continue;
        }
        if rho < tol || evals >= budget {
            if worst.is_none_or(|(_, w)| v < w) {
                worst = Some((x, v));
            }
            if evals >= budget {
                break;
            }
            continue;
        }
        stack.extend(subdivide(&p));
    }
    match worst {
        Some((point, value)) => Clearance::Unresolved { point, value },
        None => Clearance::Certified { lower },
    }
}

/// Winding-number test for a closed polygon (any orientation): whether `q` is strictly
/// inside (points on the boundary may go either way; callers use a signed distance for that).
pub fn polygon_contains(vertices: &[[f64; 2]], q: &[f64; 2]) -> bool {
    let n = vertices.len();
    let mut winding = 0i32;
    for i in 0..n {
        let a = vertices[i];
        let b = vertices[(i + 1) % n];
        let side = la::cross2(&la::sub(&b, &a), &la::sub(q, &a));
        if a[1] <= q[1] {
            if b[1] > q[1] && side > 0.0 {
                winding += 1;
            }
        } else if b[1] <= q[1] && side < 0.0 {
            winding -= 1;
        }
    }
    winding != 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winding_number_of_a_square() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(polygon_contains(&sq, &[0.5, 0.5]));
        assert!(!polygon_contains(&sq, &[1.5, 0.5]));
        assert!(!polygon_contains(&sq, &[0.5, -0.1]));
    }

    #[test]
    fn triangle_subdivision_covers() {
        let t: Patch<3> = Patch::Flat([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(subdivide(&t).len(), 4);
        let p: Patch<2> = Patch::Param {
            map: 0,
            lo: [0.0, 0.0],
            hi: [1.0, 0.0],
        };
        assert_eq!(subdivide(&p).len(), 2);
    }
}

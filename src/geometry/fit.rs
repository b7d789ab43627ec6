//! Star fitting: the star centre of a true shape, the star-shapedness check, and the smooth
//! radial fit `r̂(u)` that encloses an obstacle (or stays inside the workspace).
//!
//! Procedure (all lengths in the world's units, directions unit vectors in the world frame):
//!
//! 1. The true radial function `r(u)` is sampled by ray casts from outside inwards towards
//!    the centre (`r` = distance from the centre to the outermost boundary point along `u`)
//!    on a dense direction set (2-D: equally spaced angles; 3-D: a Fibonacci sphere), plus
//!    the directions of the shape's corners. The cast from the centre outwards must meet the
//!    boundary at the same point; otherwise the ray crosses the boundary more than once and
//!    the shape is not star-shaped about that centre.
//! 2. [`RadialFn`] least squares (normal equations solved by Cholesky, in the Fourier basis
//!    in 2-D and the column-scaled monomial basis in 3-D; see `geometry/lsq.rs`) for degrees
//!    `L` in a range; the smallest `L` whose largest error is below
//!    [`FitOptions::target_rel`] of the mean radius is taken, else the most accurate.
//! 3. Inflation: `δ = max_u (r(u) − r̂(u)) + safety`, added to the constant part expressed in
//!    the basis (`(u·u)^m`, which is 1 on the sphere). For the workspace the mirror: deflate
//!    by `max_u (r̂(u) − r(u)) + safety`.
//! 4. Verification on a second, denser, offset direction set; re-inflate if needed.
//!
//! What is exact: the containment `r̂ ≥ r` (obstacle) or `r̂ ≤ r` (workspace) holds on every
//! sampled direction, with the safety margin in between; between samples it relies on `r`
//! and `r̂` varying little over one sample spacing, which the safety margin covers for shapes
//! whose radial function is Lipschitz at the sampling scale (corners are sampled exactly).

// `!(a < b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::kernel::{chebyshev_center, kernel_margin, worst_plane};
use super::la;
use super::lsq::Design;
use super::shapes::{Solid, size};
use super::{Implicit, RadialFn};
use crate::linalg::{nan_max, nan_min};

/// Whether a boundary is an obstacle (the fit must contain the shape) or the workspace (the
/// fit must stay inside it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Free space is outside.
    Obstacle,
    /// Free space is inside.
    Workspace,
}

/// Knobs of the radial fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Number of fitting directions.
    pub n_fit: usize,
    /// Number of verification directions (offset from the fitting ones).
    pub n_verify: usize,
    /// Degrees `L` to try, in increasing order.
    pub degrees: Vec<usize>,
    /// Accept the first degree whose largest radial error is below this fraction of the
    /// mean radius.
    pub target_rel: f64,
    /// The safety added to the inflation, as a fraction of the mean radius.
    pub safety_rel: f64,
    /// Lawson reweighting steps towards the minimax fit (0: plain least squares).
    pub lawson_iters: usize,
}

impl FitOptions {
    /// Defaults for dimension `d` (2 or 3).
    pub fn for_dim(d: usize) -> Self {
        if d == 2 {
            FitOptions {
                n_fit: 720,
                n_verify: 2880,
                degrees: (6..=32).collect(),
                target_rel: 0.03,
                safety_rel: 1e-3,
                lawson_iters: 60,
            }
        } else {
            FitOptions {
                n_fit: 1200,
                n_verify: 8000,
                degrees: (4..=12).collect(),
                target_rel: 0.03,
                safety_rel: 1e-3,
                lawson_iters: 6,
            }
        }
    }
}

/// A fitted (or exact) boundary function with its quality figures.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit<const D: usize> {
    /// The implicit function.
    pub implicit: Implicit<D>,
    /// Whether it is exact (balls, ellipses, ellipsoids).
    pub exact: bool,
    /// Model ball radius: min `r̂` (obstacle) or max `r̂` (workspace) over all sampled
    /// directions, widened by the safety margin (smaller for obstacles, larger for the
    /// workspace) to cover the extremes between samples.
    pub rho: f64,
    /// Largest `|r − r̂|` of the least-squares fit before inflation.
    pub fit_error: f64,
    /// The inflation (obstacle) or deflation (workspace) `δ` added.
    pub margin: f64,
    /// The degree `L` of the radial fit (0 when exact).
    pub degree: usize,
}

/// `n` unit directions: equally spaced angles starting at `offset·2π/n` (2-D) or a
/// Fibonacci sphere rotated by `offset` turns about the z axis (3-D).
pub fn directions<const D: usize>(n: usize, offset: f64) -> Vec<[f64; D]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let mut u = [0.0; D];
            if D == 2 {
                let t = std::f64::consts::TAU * (k as f64 + offset) / n as f64;
                u[0] = t.cos();
                u[1] = t.sin();
            } else {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = golden * k as f64 + std::f64::consts::TAU * offset;
                u[0] = r * phi.cos();
                u[1] = r * phi.sin();
                u[2] = z;
            }
            u
        })
        .collect()
}

use crate::text::point as fmt_point;

/// The star centre of a shape when the file gives none: the centroid for convex shapes,
/// else the Chebyshev centre of the kernel (see [`crate::geometry::kernel`]).
pub fn default_center<const D: usize, S: Solid<D>>(shape: &S) -> Result<[f64; D], String> {
    if shape.is_convex() {
        return Ok(shape.centroid());
    }
    let Some(planes) = shape.face_planes() else {
        return Ok(shape.centroid());
    };
    let (lo, hi) = shape.aabb();
    let (c, m) = chebyshev_center(&planes, &lo, &hi);
    if m <= 1e-9 * size(shape) {
        return Err(
            "not star-shaped: no point sees the whole boundary (the kernel, the intersection of \
             the inner sides of all faces, is empty)"
                .into(),
        );
    }
    Ok(c)
}

/// Check that `center` is strictly inside the shape and, for polygons and polyhedra, strictly
/// on the inner side of every face plane (exact star-shapedness). Curved shapes are convex.
pub fn check_star_center<const D: usize, S: Solid<D>>(
    shape: &S,
    center: &[f64; D],
) -> Result<(), String> {
    let tol = 1e-9 * size(shape);
    let sd = shape.signed_distance(center);
    if !(sd < -tol) {
        return Err(format!(
            "the star centre {} is not inside the shape",
            fmt_point(center)
        ));
    }
    if let Some(planes) = shape.face_planes() {
        let m = kernel_margin(&planes, center);
        if !(m > tol) {
            let j = worst_plane(&planes, center);
            let what = if D == 2 { "edge" } else { "face" };
            return Err(format!(
                "not star-shaped about its centre {}: the centre is not strictly on the inner \
                 side of {what} {j} (give a `center` in the kernel, or omit it)",
                fmt_point(center)
            ));
        }
    }
    Ok(())
}

/// The true radial function at the directions `dirs`, checking star-shapedness per ray.
/// A direction whose two casts disagree or miss (rays grazing an edge or vertex exactly) is
/// retried with tiny perturbations before it counts against star-shapedness.
fn radial_samples<const D: usize, S: Solid<D>>(
    shape: &S,
    c: &[f64; D],
    dirs: &[[f64; D]],
) -> Result<Vec<f64>, String> {
    let (lo, hi) = shape.aabb();
    let mut reach = 0.0f64;
    for mask in 0..(1usize << D) {
        let corner: [f64; D] =
            std::array::from_fn(|i| if mask >> i & 1 == 1 { hi[i] } else { lo[i] });
        reach = reach.max(la::dist(&corner, c));
    }
    let far = 2.0 * reach + 1e-9;
    let tol = 1e-7 * size(shape);
    let cast = |u: &[f64; D]| -> Result<f64, (f64, f64)> {
        let origin = la::axpy(c, far, u);
        let back = la::scale(u, -1.0);
        let t_out = shape.ray_boundary(&origin, &back, far);
        let t_in = shape.ray_boundary(c, u, far);
        match (t_out, t_in) {
            (Some(t), Some(r_in)) if ((far - t) - r_in).abs() <= tol => Ok(far - t),
            (Some(t), Some(r_in)) => Err((r_in, far - t)),
            _ => Err((f64::NAN, f64::NAN)),
        }
    };
    dirs.iter()
        .map(|u| {
            let mut first = match cast(u) {
                Ok(r) => return Ok(r),
                Err(e) => e,
            };
            for k in 1..=4 {
                // perturb by ~1e-9 rad in a deterministic direction
                let w: [f64; D] =
                    std::array::from_fn(|i| ((i + 1) as f64 * 0.7 + k as f64 * 1.3).sin());
                let v = la::unit(&la::axpy(u, 1e-9 * k as f64, &w));
                match cast(&v) {
                    Ok(r) => return Ok(r),
                    Err(e) if first.0.is_nan() => first = e,
                    Err(_) => {}
                }
            }
            if first.0.is_nan() {
                Err(format!(
                    "the ray from the star centre {} in direction {} does not meet the boundary",
                    fmt_point(c),
                    fmt_point(u)
                ))
            } else {
                Err(format!(
                    "not star-shaped about its centre {}: the ray in direction {} crosses the \
                     boundary more than once (at {:.4} and {:.4})",
                    fmt_point(c),
                    fmt_point(u),
                    first.0,
                    first.1
                ))
            }
        })
        .collect()
}

/// Add the constant `delta` to `r̂` on the unit sphere, expressed in the basis:
/// `δ·(u·u)^k` with `2k` the even one of `L − 1`, `L`.
pub fn add_constant<const D: usize>(radial: &mut RadialFn<D>, delta: f64) {
    let l = radial.degree;
    let k = l / 2; // the even one of L − 1, L, halved
    // multinomial expansion of (Σ u_i²)^k = Σ_{|β|=k} k!/β! · u^{2β}
    let fact = |n: usize| (1..=n).map(|v| v as f64).product::<f64>();
    let betas: Vec<[u8; D]> = if k == 0 {
        vec![[0u8; D]]
    } else {
        RadialFn::<D>::basis(k)
            .into_iter()
            .filter(|b| b.iter().map(|&x| x as usize).sum::<usize>() == k)
            .collect()
    };
    for beta in betas {
        let alpha: [u8; D] = std::array::from_fn(|i| 2 * beta[i]);
        let coef = fact(k) / beta.iter().map(|&b| fact(b as usize)).product::<f64>();
        if let Some(idx) = radial.exponents.iter().position(|e| *e == alpha) {
            radial.coeffs[idx] += delta * coef;
        }
    }
}

/// Fit a smooth radial function to a star-shaped shape about `center` (which must have
/// passed [`check_star_center`]). Returns an [`Implicit::Radial`] that contains the shape
/// (obstacle) or lies inside it (workspace), on every sampled direction.
pub fn fit_radial<const D: usize, S: Solid<D>>(
    shape: &S,
    center: [f64; D],
    role: Role,
    opts: &FitOptions,
) -> Result<Fit<D>, String> {
    let mut fit_dirs = directions::<D>(opts.n_fit, 0.0);
    let mut verify_dirs = directions::<D>(opts.n_verify, 0.37);
    let mut r_fit = radial_samples(shape, &center, &fit_dirs)?;
    let mut r_ver = radial_samples(shape, &center, &verify_dirs)?;
    // Corners (vertices of polygons and polyhedra, and points on the creases of polyhedra,
    // whose faces all have the centre strictly on their inner side, see `check_star_center`):
    // the ray towards such a point crosses the boundary exactly there, so r is the distance,
    // with no ray cast. The radial function's ridges are there.
    // All of them are verified; at most `MAX_FIT_CORNERS` (the farthest) join the fit.
    const MAX_FIT_CORNERS: usize = 500;
    let mut corners: Vec<([f64; D], f64)> = shape
        .corners()
        .iter()
        .map(|p| la::sub(p, &center))
        .filter(|d| la::norm(d) > 0.0)
        .map(|d| (la::unit(&d), la::norm(&d)))
        .collect();
    corners.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (k, (u, r)) in corners.into_iter().enumerate() {
        if k < MAX_FIT_CORNERS {
            fit_dirs.push(u);
            r_fit.push(r);
        }
        verify_dirs.push(u);
        r_ver.push(r);
    }
    let mean = r_fit.iter().sum::<f64>() / r_fit.len() as f64;

    // Degree: the smallest whose least-squares error is below the target, else the highest
    // (the spaces are nested, so the error falls with the degree: try the highest first, then
    // bisect); then Lawson iterations at that degree.
    let lsq_error = |l: usize| -> Option<(Design, f64)> {
        let d = Design::new(&fit_dirs, l);
        let (_, e) = d.fit(&r_fit, 0)?;
        Some((d, e))
    };
    let target = opts.target_rel * mean;
    let degrees = &opts.degrees;
    let Some(mut chosen) = degrees.iter().rev().find_map(|&l| lsq_error(l)) else {
        return Err("the radial least-squares fit failed".into());
    };
    if chosen.1 < target {
        // smallest index whose error meets the target, by bisection over degrees[lo..hi]
        let (mut lo, mut hi) = (0usize, degrees.len() - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            match lsq_error(degrees[mid]) {
                Some(c) if c.1 < target => {
                    hi = mid;
                    chosen = c;
                }
                _ => lo = mid + 1,
            }
        }
    }
    let d = chosen.0;
    let Some((x, _)) = d.fit(&r_fit, opts.lawson_iters) else {
        return Err("the radial least-squares fit failed".into());
    };
    let mut radial: RadialFn<D> = d.radial(&x);

    // Every check below runs on the fitting and the verification directions together.
    let all_dirs: Vec<[f64; D]> = fit_dirs.iter().chain(&verify_dirs).copied().collect();
    let r_all: Vec<f64> = r_fit.iter().chain(&r_ver).copied().collect();
    let n_fit = fit_dirs.len();
    let eval_all = |f: &RadialFn<D>| -> Vec<f64> { all_dirs.iter().map(|u| f.eval(u)).collect() };
    let mut values = eval_all(&radial);
    let fit_error = values
        .iter()
        .zip(&r_all)
        .map(|(v, r)| (v - r).abs())
        .fold(0.0, nan_max);

    let safety = opts.safety_rel * mean;
    let sign = match role {
        Role::Obstacle => 1.0,
        Role::Workspace => -1.0,
    };
    // excess > 0 where the fit is on the wrong side of the true boundary
    let excess = |vals: &[f64], range: std::ops::Range<usize>| {
        range
            .map(|i| sign * (r_all[i] - vals[i]))
            .fold(f64::NEG_INFINITY, nan_max)
    };
    // inflate from the fitting directions, then verify on all (re-inflating if needed)
    let mut margin = nan_max(excess(&values, 0..n_fit), 0.0) + safety;
    add_constant(&mut radial, sign * margin);
    let mut contained = false;
    for _ in 0..4 {
        values = eval_all(&radial);
        // keep a cushion of half the safety on every sample, for the gaps between them
        let e = excess(&values, 0..r_all.len()) + 0.5 * safety;
        if e <= 0.0 {
            contained = true;
            break;
        }
        add_constant(&mut radial, sign * (e + 0.5 * safety));
        margin += e + 0.5 * safety;
    }
    if !contained {
        return Err(format!(
            "the radial fit could not be made to {} the shape",
            match role {
                Role::Obstacle => "contain",
                Role::Workspace => "stay inside",
            }
        ));
    }
    let rmin = values.iter().cloned().fold(f64::INFINITY, nan_min);
    let rmax = values.iter().cloned().fold(0.0, nan_max);
    if !(rmin > 0.05 * mean) {
        return Err(format!(
            "the fitted boundary degenerates (smallest fitted radius {rmin:.3e}); the shape is too \
             thin or too irregular about its star centre {}",
            fmt_point(&center)
        ));
    }
    Ok(Fit {
        degree: radial.degree,
        implicit: Implicit::Radial { center, radial },
        exact: false,
        // the extremes between samples: widen by the safety
        rho: match role {
            Role::Obstacle => rmin - safety,
            Role::Workspace => rmax + safety,
        },
        fit_error,
        margin,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_shift_is_constant_on_the_sphere() {
        for l in 1..8 {
            let mut f = RadialFn::<3>::new(l, vec![0.0; (l + 1) * (l + 1)]);
            add_constant(&mut f, 0.5);
            for u in directions::<3>(50, 0.1) {
                assert!((f.eval(&u) - 0.5).abs() < 1e-12, "L = {l}");
            }
            let mut g = RadialFn::<2>::new(l, vec![0.0; 2 * l + 1]);
            add_constant(&mut g, 2.0);
            for u in directions::<2>(50, 0.1) {
                assert!((g.eval(&u) - 2.0).abs() < 1e-12, "L = {l}");
            }
        }
    }
}

//! The stars of three-joint C-obstacles, spherical harmonics ([`Implicit::Radial`] of
//! [`RadialFn<3>`]): what [`super::build`] does differently on a cubic lattice. Written for
//! `[f64; D]` so that one body serves both joint counts; only `D = 3` reaches them.
//!
//! - **Sampling.** A `grid3³` lattice of the joint box, spacing `h`, half-diagonal
//!   `s = h·√3/2`; a node is labelled when some source is within `L_j·s` of the arm, with
//!   `L_j` that source's Lipschitz bound ([`super::source_lipschitz`]: self-collision
//!   ignores the joints that move both parts of a pair rigidly), so every colliding
//!   configuration is within `s` of a labelled node.
//! - **C-obstacles.** 6-connected components of labelled nodes. Centre: among the nodes at
//!   least half as deep as the deepest, at most [`CENTRE_CANDIDATES`] spread evenly and the
//!   one nearest their centroid, the one
//!   whose fitted star (lowest degree tried) encloses the least volume.
//! - **Envelope.** On a Fibonacci sphere of [`FIT_DIRS`] directions (fit) and
//!   [`VERIFY_DIRS`] directions (check), the largest `ρ + pad` of the nodes whose ball of
//!   radius `pad = s + margin` meets the direction's angular cap (the ball's half-angle
//!   `asin(pad/ρ)` widened by the covering radius of the direction set).
//! - **Fit.** Least squares (a few Lawson steps) per degree, then a constant is added until
//!   the star clears the envelope on every check direction and every labelled node is at
//!   least `margin` inside along its own ray; the star of least volume is kept.
//! - **Checks.** As in 2-D, on the check directions' boundary points: inside the ball,
//!   pairwise disjoint, goal free. A component for which no degree gives a positive star is
//!   refused as [`super::CSpaceError::Boundary`].

use rayon::prelude::*;

use super::lattice::{Component, border_and_deep, star_rays};
use super::{Star, dist};
use crate::geometry::fit::{add_constant, directions};
use crate::geometry::lsq::Design;
use crate::geometry::{Implicit, RadialFn};
use crate::linalg::{nan_max, nan_min};

/// Directions of the least-squares fit.
pub const FIT_DIRS: usize = 1500;
/// Directions of the containment and separability checks.
pub const VERIFY_DIRS: usize = 6000;
/// Centre candidates tried per component.
pub const CENTRE_CANDIDATES: usize = 24;

/// The direction sets of the fits and checks.
pub(super) struct Dirs<const D: usize> {
    /// The fit's ([`FIT_DIRS`]).
    pub fit: Vec<[f64; D]>,
    /// The checks' ([`VERIFY_DIRS`]).
    pub verify: Vec<[f64; D]>,
    /// The centre candidates' fits (a third of [`FIT_DIRS`]).
    pub coarse: Vec<[f64; D]>,
}

impl<const D: usize> Dirs<D> {
    pub fn new() -> Self {
        Dirs {
            fit: directions::<D>(FIT_DIRS, 0.0),
            verify: directions::<D>(VERIFY_DIRS, 0.37),
            coarse: directions::<D>(FIT_DIRS / 3, 0.0),
        }
    }
}

/// Covering radius of a Fibonacci sphere of `n` points: below `2·√(4π/n)/√3` (generous).
fn widen(n: usize) -> f64 {
    2.0 * (4.0 * std::f64::consts::PI / n as f64).sqrt() / 3f64.sqrt()
}

/// The star of component `comp`: the centre, the fit of least volume over `degrees`, and the
/// star check on the fit directions; `None` when no degree gives a positive star.
pub(super) fn harmonic_star<const D: usize>(
    comp: &Component<D>,
    pad: f64,
    margin: f64,
    degrees: &[usize],
    dirs: &Dirs<D>,
) -> Option<Star<D>> {
    let pts = comp.pts;
    let (border, deep) = border_and_deep(comp, dist);
    let step = deep.len().div_ceil(CENTRE_CANDIDATES).max(1);
    let low = [degrees[0]];
    let coarse = &dirs.coarse;
    // Candidates: evenly spread deep nodes, plus the deep node nearest the deep nodes'
    // centroid (the middle of an elongated component).
    let mean: [f64; D] =
        std::array::from_fn(|a| deep.iter().map(|&i| pts[i][a]).sum::<f64>() / deep.len() as f64);
    let middle = *deep
        .iter()
        .min_by(|&&i, &&j| dist(&pts[i], &mean).total_cmp(&dist(&pts[j], &mean)))
        .expect("non-empty component");
    let candidates: Vec<usize> = deep
        .iter()
        .copied()
        .step_by(step)
        .chain(std::iter::once(middle))
        .collect();
    let center = candidates
        .iter()
        .filter_map(|&i| {
            let c = pts[i];
            let req = envelope(&border, c, pad, coarse, widen(coarse.len()));
            fit_star(&req, coarse, &req, coarse, &[], c, margin, &low).map(|f| (f.volume, c))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(pts[deep[0]], |(_, c)| c);
    let req_fit = envelope(pts, center, pad, &dirs.fit, 0.0);
    let req_ver = envelope(pts, center, pad, &dirs.verify, widen(VERIFY_DIRS));
    let f = fit_star(
        &req_fit,
        &dirs.fit,
        &req_ver,
        &dirs.verify,
        pts,
        center,
        margin,
        degrees,
    )?;
    Some(Star {
        center,
        implicit: Implicit::Radial {
            center,
            radial: f.radial,
        },
        range: f.range,
        degree: f.degree,
        lsq_error: f.lsq_error,
        raise: f.raise,
        star_rays: star_rays(comp, center, &dirs.fit, &req_fit),
    })
}

/// `p − c` and its length.
fn offset<const D: usize>(p: &[f64; D], c: &[f64; D]) -> ([f64; D], f64) {
    let d: [f64; D] = std::array::from_fn(|a| p[a] - c[a]);
    let rho = (0..D).map(|a| d[a] * d[a]).sum::<f64>().sqrt();
    (d, rho)
}

/// The envelope on `dirs`: for each direction the largest `ρ + pad` over the nodes whose
/// padded ball's cap (widened by `widen` rad) contains it.
fn envelope<const D: usize>(
    pts: &[[f64; D]],
    c: [f64; D],
    pad: f64,
    dirs: &[[f64; D]],
    widen: f64,
) -> Vec<f64> {
    dirs.par_iter()
        .map(|u| {
            let mut req: f64 = 0.0;
            for p in pts {
                let (d, rho) = offset(p, &c);
                let r = rho + pad;
                if r <= req {
                    continue;
                }
                if rho <= pad {
                    req = r;
                    continue;
                }
                let half = (pad / rho).asin() + widen;
                let cos = (0..D).map(|a| d[a] * u[a]).sum::<f64>() / rho;
                if half >= std::f64::consts::PI || cos >= half.cos() {
                    req = r;
                }
            }
            req
        })
        .collect()
}

struct SphFit<const D: usize> {
    radial: RadialFn<D>,
    degree: usize,
    lsq_error: f64,
    raise: f64,
    range: [f64; 2],
    volume: f64,
}

/// Fit each degree to the envelope `req_fit` on `fit_dirs`, raise it to clear `req_ver` on
/// `ver_dirs` and every node `margin` deep along its ray; keep the least volume.
#[allow(clippy::too_many_arguments)]
fn fit_star<const D: usize>(
    req_fit: &[f64],
    fit_dirs: &[[f64; D]],
    req_ver: &[f64],
    ver_dirs: &[[f64; D]],
    pts: &[[f64; D]],
    c: [f64; D],
    margin: f64,
    degrees: &[usize],
) -> Option<SphFit<D>> {
    let mut best: Option<SphFit<D>> = None;
    for &l in degrees {
        let design = Design::new(fit_dirs, l);
        let Some((x, lsq_error)) = design.fit(req_fit, 8) else {
            continue;
        };
        let mut radial: RadialFn<D> = design.radial(&x);
        let mut raise: f64 = ver_dirs
            .iter()
            .zip(req_ver)
            .map(|(u, r)| r - radial.eval(u))
            .fold(0.0, nan_max);
        let node_gap = pts
            .par_iter()
            .map(|p| {
                let (d, rho) = offset(p, &c);
                if rho < 1e-12 {
                    return margin;
                }
                let u: [f64; D] = std::array::from_fn(|a| d[a] / rho);
                rho + margin - radial.eval(&u)
            })
            .reduce(|| 0.0, nan_max);
        raise = nan_max(raise, node_gap) + 1e-9;
        add_constant(&mut radial, raise);
        // Any raise the node check needed on top of the envelope is already in `raise`.
        let rs: Vec<f64> = ver_dirs.iter().map(|u| radial.eval(u)).collect();
        let lo = rs.iter().copied().fold(f64::INFINITY, nan_min);
        let hi = rs.iter().copied().fold(0.0, nan_max);
        if !(lo > 0.0) {
            continue;
        }
        let volume = rs.iter().map(|r| r * r * r).sum::<f64>() * 4.0 * std::f64::consts::PI
            / (3.0 * rs.len() as f64);
        if best.as_ref().is_none_or(|b| volume < b.volume) {
            best = Some(SphFit {
                radial,
                degree: l,
                lsq_error,
                raise,
                range: [lo, hi],
                volume,
            });
        }
    }
    best
}

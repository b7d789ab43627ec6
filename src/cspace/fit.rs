//! The stars of two-joint C-obstacles: the centre, the radial envelope on angular bins, the
//! trigonometric fit. Written for `[f64; D]` so that [`super::build`] serves both joint
//! counts with one body; only `D = 2` reaches them (three joints: [`super::three`]).

use super::lattice::{Component, border_and_deep, star_rays};
use super::{Star, dist};
use crate::geometry::Implicit;
use crate::linalg::{nan_max, nan_min};

/// Angular bins of the envelope.
pub(super) const BINS: usize = 1440;

/// The star of component `c`: the centre, the fit of the degree in `degrees` enclosing the
/// least area, and the star check on the bins' rays.
///
/// The centre: among the component's nodes at least half as deep as the deepest (depth:
/// distance to the component's border nodes), at most 64 of them spread evenly, the one whose
/// fitted star (degree 8) encloses the least area.
pub(super) fn trig_star<const D: usize>(c: &Component<D>, pad: f64, degrees: &[usize]) -> Star<D> {
    let pts = c.pts;
    let (_, deep) = border_and_deep(c, dist);
    let step = deep.len().div_ceil(64).max(1);
    let area = |c: &[f64; D]| fit(&envelope(pts, *c, pad), *c, &[8]).area;
    let center = deep
        .iter()
        .step_by(step)
        .map(|&i| (area(&pts[i]), pts[i]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
        .expect("non-empty component");
    let req = envelope(pts, center, pad);
    let f = fit(&req, center, degrees);
    let rays: Vec<[f64; D]> = (0..BINS)
        .map(|b| on_circle(bin_angle(b as f64 + 0.5)))
        .collect();
    Star {
        center,
        implicit: f.implicit,
        range: f.range,
        degree: f.degree,
        lsq_error: f.lsq_error,
        raise: f.raise,
        star_rays: star_rays(c, center, &rays, &req),
    }
}

/// The unit vector at angle `th` (`D = 2`).
pub(super) fn on_circle<const D: usize>(th: f64) -> [f64; D] {
    std::array::from_fn(|i| if i == 0 { th.cos() } else { th.sin() })
}

/// The directions of the separability check: 2880, two per bin.
pub(super) fn check_directions<const D: usize>() -> Vec<[f64; D]> {
    (0..BINS * 2)
        .map(|b| on_circle(bin_angle(b as f64 / 2.0)))
        .collect()
}

pub(super) fn bin_angle(b: f64) -> f64 {
    b * std::f64::consts::TAU / BINS as f64
}

/// The radial envelope per angular bin: the largest radius along any direction of the bin
/// at which a disc of radius `pad` about a node reaches.
pub(super) fn envelope<const D: usize>(pts: &[[f64; D]], c: [f64; D], pad: f64) -> Vec<f64> {
    let mut req = vec![0.0f64; BINS];
    let w = std::f64::consts::TAU / BINS as f64;
    for p in pts {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let rho = dx.hypot(dy);
        let r = rho + pad;
        if rho <= pad {
            req.iter_mut().for_each(|v| *v = nan_max(*v, r));
            continue;
        }
        let half = (pad / rho).asin();
        let th = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
        let (a, b) = (
            ((th - half) / w).floor() as isize,
            ((th + half) / w).floor() as isize,
        );
        for k in a..=b {
            let kk = k.rem_euclid(BINS as isize) as usize;
            req[kk] = nan_max(req[kk], r);
        }
    }
    req
}

/// A fitted C-obstacle boundary.
pub(super) struct TrigFit<const D: usize> {
    /// The star (an [`Implicit::Trig`]), containing the envelope.
    pub implicit: Implicit<D>,
    /// Smallest and largest `r̂`, rad.
    pub range: [f64; 2],
    /// The degree.
    pub degree: usize,
    /// Largest radial error of the least-squares fit, rad.
    pub lsq_error: f64,
    /// The constant added to clear the envelope, rad.
    pub raise: f64,
    /// The enclosed area, rad².
    pub area: f64,
}

pub(super) fn trig_eval(cos: &[f64], sin: &[f64], th: f64) -> f64 {
    (0..cos.len())
        .map(|k| cos[k] * (k as f64 * th).cos() + sin[k] * (k as f64 * th).sin())
        .sum()
}

/// Least-squares trigonometric fits of each degree to the envelope, raised to clear it on
/// every bin (checked at five points per bin, plus the derivative bound times the gap).
/// Returns the one of least enclosed area.
pub(super) fn fit<const D: usize>(req: &[f64], c: [f64; D], degrees: &[usize]) -> TrigFit<D> {
    let mut best: Option<(f64, TrigFit<D>)> = None;
    let w = std::f64::consts::TAU / BINS as f64;
    for &l in degrees {
        let m = 2 * l + 1;
        let mut ata = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut atb = nalgebra::DVector::<f64>::zeros(m);
        for (b, &r) in req.iter().enumerate() {
            let th = bin_angle(b as f64 + 0.5);
            let row: Vec<f64> = (0..m)
                .map(|i| match i {
                    0 => 1.0,
                    i if i % 2 == 1 => (i.div_ceil(2) as f64 * th).cos(),
                    i => ((i / 2) as f64 * th).sin(),
                })
                .collect();
            for i in 0..m {
                atb[i] += row[i] * r;
                for j in 0..m {
                    ata[(i, j)] += row[i] * row[j];
                }
            }
        }
        let Some(x) = ata.cholesky().map(|ch| ch.solve(&atb)) else {
            continue;
        };
        let mut cos = vec![0.0; l + 1];
        let mut sin = vec![0.0; l + 1];
        cos[0] = x[0];
        for k in 1..=l {
            cos[k] = x[2 * k - 1];
            sin[k] = x[2 * k];
        }
        let slope: f64 = (1..=l)
            .map(|k| k as f64 * (cos[k].abs() + sin[k].abs()))
            .sum();
        let mut raise: f64 = f64::NEG_INFINITY;
        let mut lsq_err: f64 = 0.0;
        for (b, &r) in req.iter().enumerate() {
            for t in 0..5 {
                let v = trig_eval(&cos, &sin, bin_angle(b as f64 + t as f64 / 4.0));
                raise = nan_max(raise, r - v);
                lsq_err = nan_max(lsq_err, (r - v).abs());
            }
        }
        let raise = nan_max(raise, 0.0) + slope * w / 8.0 + 1e-9;
        cos[0] += raise;
        let rs: Vec<f64> = (0..BINS * 2)
            .map(|b| trig_eval(&cos, &sin, bin_angle(b as f64 / 2.0)))
            .collect();
        let area: f64 = rs.iter().map(|r| r * r).sum();
        let lo_hi = [
            rs.iter().copied().fold(f64::INFINITY, nan_min),
            rs.iter().copied().fold(0.0, nan_max),
        ];
        let cand = TrigFit {
            implicit: Implicit::Trig {
                center: c,
                cos,
                sin,
            },
            range: lo_hi,
            degree: l,
            lsq_error: lsq_err,
            raise,
            area: area * std::f64::consts::PI / (2 * BINS) as f64,
        };
        if best.as_ref().is_none_or(|(a, _)| area < *a) {
            best = Some((area, cand));
        }
    }
    best.expect("some degree fits").1
}

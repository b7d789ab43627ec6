//! Fitting one C-obstacle: its centre, radial envelope, trigonometric fit and star check,
//! and the separability check of the fitted set.

use super::CSpaceError;
use crate::geometry::Implicit;
use crate::linalg::{nan_max, nan_min};
use crate::world::Boundary;

/// Angular bins of the envelope.
pub(super) const BINS: usize = 1440;

/// The star centre of a component: among its nodes at least half as deep as the deepest
/// (depth: distance to the component's border nodes), at most 64 of them spread evenly,
/// the one whose fitted star (degree 8) encloses the least area.
pub(super) fn best_center(
    members: &[usize],
    comp: &[usize],
    n0: usize,
    n1: usize,
    pts: &[[f64; 2]],
    pad: f64,
) -> [f64; 2] {
    let id = comp[members[0]];
    let inside = |i: isize, j: isize| {
        i >= 0
            && j >= 0
            && i < n0 as isize
            && j < n1 as isize
            && comp[i as usize * n1 + j as usize] == id
    };
    let border: Vec<[f64; 2]> = members
        .iter()
        .zip(pts)
        .filter(|(k, _)| {
            let (i, j) = ((**k / n1) as isize, (**k % n1) as isize);
            !(inside(i - 1, j) && inside(i + 1, j) && inside(i, j - 1) && inside(i, j + 1))
        })
        .map(|(_, p)| *p)
        .collect();
    let depth: Vec<f64> = pts
        .iter()
        .map(|p| {
            border
                .iter()
                .map(|b| (b[0] - p[0]).hypot(b[1] - p[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let deepest = depth.iter().copied().fold(0.0, f64::max);
    let deep: Vec<usize> = (0..pts.len())
        .filter(|&i| depth[i] >= 0.5 * deepest)
        .collect();
    let step = deep.len().div_ceil(64).max(1);
    let area = |c: &[f64; 2]| fit(&envelope(pts, *c, pad), *c, &[8]).area;
    deep.iter()
        .step_by(step)
        .map(|&i| (area(&pts[i]), pts[i]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
        .expect("non-empty component")
}

pub(super) fn bin_angle(b: f64) -> f64 {
    b * std::f64::consts::TAU / BINS as f64
}

/// The radial envelope per angular bin: the largest radius along any direction of the bin
/// at which a disc of radius `pad` about a node reaches.
pub(super) fn envelope(pts: &[[f64; 2]], c: [f64; 2], pad: f64) -> Vec<f64> {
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
pub(super) struct TrigFit {
    /// The star (an [`Implicit::Trig`]), containing the envelope.
    pub implicit: Implicit<2>,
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
pub(super) fn fit(req: &[f64], c: [f64; 2], degrees: &[usize]) -> TrigFit {
    let mut best: Option<(f64, TrigFit)> = None;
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

/// The fraction of bin rays from the centre that meet the component in one interval from
/// the centre (on the lattice, nearest-node lookup every half spacing): 1 when the sampled
/// component is star-shaped about the centre.
#[allow(clippy::too_many_arguments)]
pub(super) fn star_check(
    members: &[usize],
    comp: &[usize],
    c: [f64; 2],
    req: &[f64],
    n0: usize,
    n1: usize,
    h: f64,
    lo0: f64,
    lo1: f64,
) -> f64 {
    let id = comp[members[0]];
    let single = (0..BINS)
        .filter(|&b| {
            let th = bin_angle(b as f64 + 0.5);
            // Outside run length since the last inside sample; a re-entry after more than
            // two spacings outside breaks the interval (shorter gaps are lattice flicker
            // along a grazing ray).
            let mut out_run: Option<f64> = None;
            let mut t = 0.0;
            while t <= req[b] {
                let (x, y) = (c[0] + t * th.cos(), c[1] + t * th.sin());
                let (i, j) = (((x - lo0) / h).round(), ((y - lo1) / h).round());
                let inside = i >= 0.0
                    && j >= 0.0
                    && (i as usize) < n0
                    && (j as usize) < n1
                    && comp[i as usize * n1 + j as usize] == id;
                match (inside, out_run) {
                    (true, Some(r)) if r > 2.0 * h => return false,
                    (true, _) => out_run = Some(0.0),
                    (false, Some(r)) => out_run = Some(r + 0.5 * h),
                    (false, None) => out_run = Some(0.5 * h),
                }
                t += 0.5 * h;
            }
            true
        })
        .count();
    single as f64 / BINS as f64
}

/// Pairwise disjointness, containment in the ball and a free goal, on 2880 boundary points
/// of each fitted star.
pub(super) fn check_separable(
    obs: &[Boundary<2>],
    c0: [f64; 2],
    r0: f64,
    goal: [f64; 2],
) -> Result<(), CSpaceError> {
    let boundary = |o: &Boundary<2>| -> Vec<[f64; 2]> {
        let c = o.implicit.center();
        (0..BINS * 2)
            .map(|b| {
                let th = bin_angle(b as f64 / 2.0);
                let u = [th.cos(), th.sin()];
                let r = o.implicit.radius(&u);
                [c[0] + r * u[0], c[1] + r * u[1]]
            })
            .collect()
    };
    let pts: Vec<Vec<[f64; 2]>> = obs.iter().map(boundary).collect();
    for (i, o) in obs.iter().enumerate() {
        if pts[i]
            .iter()
            .any(|p| (p[0] - c0[0]).hypot(p[1] - c0[1]) >= r0)
        {
            return Err(CSpaceError::Boundary(o.name.clone()));
        }
        if o.implicit.beta(&goal) <= 0.0 {
            return Err(CSpaceError::Goal(o.name.clone()));
        }
        for (j, p) in obs.iter().enumerate().skip(i + 1) {
            let overlap = pts[i].iter().any(|q| p.implicit.beta(q) <= 0.0)
                || pts[j].iter().any(|q| o.implicit.beta(q) <= 0.0)
                || p.implicit.beta(&o.implicit.center()) <= 0.0;
            if overlap {
                return Err(CSpaceError::Touch(o.name.clone(), p.name.clone()));
            }
        }
    }
    Ok(())
}

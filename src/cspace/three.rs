//! The three-joint C-space star world: the 3-D analogue of [`super::build`] on a cubic
//! lattice, with spherical-harmonic stars ([`Implicit::Radial`] of [`RadialFn<3>`]).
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
//!   refused as [`CSpaceError::Boundary`].

use std::sync::Arc;

use rayon::prelude::*;

use super::{
    CObstacleInfo, CSpaceError, CSpaceOptions, CSpaceWorld, Scene, joint_box, lipschitz,
    source_lipschitz,
};
use crate::geometry::fit::{add_constant, directions};
use crate::geometry::lsq::Design;
use crate::geometry::{Implicit, RadialFn, TrueShape};
use crate::linalg::{nan_max, nan_min};
use crate::world::{Boundary, TuningSpec, World};

/// Directions of the least-squares fit.
pub const FIT_DIRS: usize = 1500;
/// Directions of the containment and separability checks.
pub const VERIFY_DIRS: usize = 6000;
/// Centre candidates tried per component.
pub const CENTRE_CANDIDATES: usize = 24;

/// One fitted three-joint C-obstacle's report.
pub type CObstacleInfo3 = CObstacleInfo<3>;

/// A three-joint C-space star world with its evidence.
pub type CSpaceWorld3 = CSpaceWorld<3>;

#[derive(Debug)]
struct BallTruth3 {
    center: [f64; 3],
    radius: f64,
}

impl TrueShape<3> for BallTruth3 {
    fn signed_distance(&self, q: &[f64; 3]) -> f64 {
        dist(q, &self.center) - self.radius
    }
}

#[derive(Debug)]
struct ArmTruth3 {
    scene: Arc<Scene>,
    sources: Vec<usize>,
}

impl TrueShape<3> for ArmTruth3 {
    fn signed_distance(&self, q: &[f64; 3]) -> f64 {
        let d = self.scene.distances(q);
        self.sources
            .iter()
            .map(|&j| d[j])
            .fold(f64::INFINITY, nan_min)
    }
}

use crate::linalg::dist;

/// The lattice: node `(i, j, k)` at `lo + (i, j, k)·h`, flattened as `(i·n1 + j)·n2 + k`.
struct Lattice {
    n: [usize; 3],
    lo: [f64; 3],
    h: f64,
}

impl Lattice {
    fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
    fn ijk(&self, k: usize) -> [usize; 3] {
        [
            k / (self.n[1] * self.n[2]),
            (k / self.n[2]) % self.n[1],
            k % self.n[2],
        ]
    }
    fn index(&self, c: [isize; 3]) -> Option<usize> {
        if (0..3).any(|a| c[a] < 0 || c[a] >= self.n[a] as isize) {
            return None;
        }
        Some((c[0] as usize * self.n[1] + c[1] as usize) * self.n[2] + c[2] as usize)
    }
    fn point(&self, k: usize) -> [f64; 3] {
        let c = self.ijk(k);
        std::array::from_fn(|a| self.lo[a] + c[a] as f64 * self.h)
    }
    fn nearest(&self, q: &[f64; 3]) -> Option<usize> {
        self.index(std::array::from_fn(|a| {
            ((q[a] - self.lo[a]) / self.h).round() as isize
        }))
    }
}

const NEIGHBOURS: [[isize; 3]; 6] = [
    [-1, 0, 0],
    [1, 0, 0],
    [0, -1, 0],
    [0, 1, 0],
    [0, 0, -1],
    [0, 0, 1],
];

/// The envelope on `dirs`: for each direction the largest `ρ + pad` over the nodes whose
/// padded ball's cap (widened by `widen` rad) contains it.
fn envelope(pts: &[[f64; 3]], c: [f64; 3], pad: f64, dirs: &[[f64; 3]], widen: f64) -> Vec<f64> {
    dirs.par_iter()
        .map(|u| {
            let mut req: f64 = 0.0;
            for p in pts {
                let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                let rho = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let r = rho + pad;
                if r <= req {
                    continue;
                }
                if rho <= pad {
                    req = r;
                    continue;
                }
                let half = (pad / rho).asin() + widen;
                let cos = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / rho;
                if half >= std::f64::consts::PI || cos >= half.cos() {
                    req = r;
                }
            }
            req
        })
        .collect()
}

struct SphFit {
    radial: RadialFn<3>,
    degree: usize,
    lsq_error: f64,
    raise: f64,
    range: [f64; 2],
    volume: f64,
}

/// Fit each degree to the envelope `req_fit` on `fit_dirs`, raise it to clear `req_ver` on
/// `ver_dirs` and every node `margin` deep along its ray; keep the least volume.
#[allow(clippy::too_many_arguments)]
fn fit_star(
    req_fit: &[f64],
    fit_dirs: &[[f64; 3]],
    req_ver: &[f64],
    ver_dirs: &[[f64; 3]],
    pts: &[[f64; 3]],
    c: [f64; 3],
    margin: f64,
    degrees: &[usize],
) -> Option<SphFit> {
    let mut best: Option<SphFit> = None;
    for &l in degrees {
        let design = Design::new(fit_dirs, l);
        let Some((x, lsq_error)) = design.fit(req_fit, 8) else {
            continue;
        };
        let mut radial: RadialFn<3> = design.radial(&x);
        let mut raise: f64 = ver_dirs
            .iter()
            .zip(req_ver)
            .map(|(u, r)| r - radial.eval(u))
            .fold(0.0, nan_max);
        let node_gap = pts
            .par_iter()
            .map(|p| {
                let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                let rho = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if rho < 1e-12 {
                    return margin;
                }
                let u = [d[0] / rho, d[1] / rho, d[2] / rho];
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

/// Sample, fit and check the C-space star world of a three-joint arm toward `goal` (see
/// the module documentation and [`super::build`] for the two-joint contract).
pub fn build3(
    scene: Scene,
    goal: [f64; 3],
    opts: &CSpaceOptions,
) -> Result<CSpaceWorld3, CSpaceError> {
    let arm = &scene.arm;
    if arm.n() != 3 {
        return Err(CSpaceError::Input(format!(
            "build3 needs an arm with 3 joints; \"{}\" has {}",
            arm.name,
            arm.n()
        )));
    }
    if !(8..=160).contains(&opts.grid3)
        || opts.degrees3.is_empty()
        || opts.degrees3.iter().any(|d| !(1..=12).contains(d))
    {
        return Err(CSpaceError::Input(
            "grid3 must be in 8..=160 and degrees3 in 1..=12".into(),
        ));
    }
    let bounds = joint_box(&scene, opts)?;
    let c0: [f64; 3] = std::array::from_fn(|a| 0.5 * (bounds[a].0 + bounds[a].1));
    let r0 = bounds
        .iter()
        .map(|b| 0.5 * (b.1 - b.0))
        .fold(f64::INFINITY, nan_min);
    if !(r0 > 0.0) || goal.iter().any(|v| !v.is_finite()) {
        return Err(CSpaceError::Input("degenerate joint box or goal".into()));
    }
    if dist(&goal, &c0) >= r0 {
        return Err(CSpaceError::Input(format!(
            "goal ({}, {}, {}) is outside the joint-space ball (centre ({}, {}, {}), radius \
             {r0:.4})",
            goal[0], goal[1], goal[2], c0[0], c0[1], c0[2]
        )));
    }
    let lip = lipschitz(&scene);
    let lips = source_lipschitz(&scene);
    let n = opts.grid3;
    let h = (0..3)
        .map(|a| (bounds[a].1 - bounds[a].0) / (n - 1) as f64)
        .fold(0.0, f64::max);
    let lat = Lattice {
        n: std::array::from_fn(|a| ((bounds[a].1 - bounds[a].0) / h).round() as usize + 1),
        lo: std::array::from_fn(|a| bounds[a].0),
        h,
    };
    let s = h * 3f64.sqrt() / 2.0;
    let margin = opts.margin.unwrap_or(2.0 * h);
    let pad = s + margin;
    let labels: Vec<u64> = (0..lat.len())
        .into_par_iter()
        .map(|k| {
            scene
                .distances(&lat.point(k))
                .iter()
                .enumerate()
                .filter(|(j, d)| **d <= lips[*j] * s)
                .fold(0u64, |m, (j, _)| m | (1u64 << j))
        })
        .collect();
    let queries = lat.len();
    // 6-connected components.
    let mut comp = vec![usize::MAX; lat.len()];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for start in 0..lat.len() {
        if labels[start] == 0 || comp[start] != usize::MAX {
            continue;
        }
        let id = comps.len();
        let mut members = vec![start];
        comp[start] = id;
        let mut head = 0;
        while head < members.len() {
            let c = lat.ijk(members[head]);
            head += 1;
            for d in NEIGHBOURS {
                let Some(kk) = lat.index(std::array::from_fn(|a| c[a] as isize + d[a])) else {
                    continue;
                };
                if labels[kk] != 0 && comp[kk] == usize::MAX {
                    comp[kk] = id;
                    members.push(kk);
                }
            }
        }
        comps.push(members);
    }
    let fit_dirs = directions::<3>(FIT_DIRS, 0.0);
    let ver_dirs = directions::<3>(VERIFY_DIRS, 0.37);
    // Covering radius of a Fibonacci sphere of N points: below 2·√(4π/N)/√3 (generous).
    let widen = |n: usize| 2.0 * (4.0 * std::f64::consts::PI / n as f64).sqrt() / 3f64.sqrt();
    let scene = Arc::new(scene);
    let mut obstacles = Vec::new();
    let mut info = Vec::new();
    for (id, members) in comps.iter().enumerate() {
        let pts: Vec<[f64; 3]> = members.iter().map(|&k| lat.point(k)).collect();
        // Irrelevant when no node is within `s` of the ball: every colliding configuration
        // in the ball has a labelled node within `s` (the margin is not needed beyond the
        // joint limits, which bound free space themselves).
        if pts.iter().all(|p| dist(p, &c0) > r0 + s) {
            continue;
        }
        let idx = obstacles.len();
        let mask = members.iter().fold(0u64, |m, &k| m | labels[k]);
        let sources: Vec<usize> = (0..scene.sources())
            .filter(|j| mask >> j & 1 == 1)
            .collect();
        let names: Vec<String> = sources
            .iter()
            .map(|&j| scene.source_name(j).to_string())
            .collect();
        let name = format!("c-obstacle-{idx} ({})", names.join(", "));
        // Centre.
        let is_in = |c: [usize; 3], d: [isize; 3]| {
            lat.index(std::array::from_fn(|a| c[a] as isize + d[a]))
                .is_some_and(|kk| comp[kk] == id)
        };
        let border: Vec<[f64; 3]> = members
            .iter()
            .zip(&pts)
            .filter(|(k, _)| {
                let c = lat.ijk(**k);
                !NEIGHBOURS.iter().all(|d| is_in(c, *d))
            })
            .map(|(_, p)| *p)
            .collect();
        let depth: Vec<f64> = pts
            .par_iter()
            .map(|p| {
                border
                    .iter()
                    .map(|b| dist(p, b))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let deepest = depth.iter().copied().fold(0.0, f64::max);
        let deep: Vec<usize> = (0..pts.len())
            .filter(|&i| depth[i] >= 0.5 * deepest)
            .collect();
        let step = deep.len().div_ceil(CENTRE_CANDIDATES).max(1);
        let low = [opts.degrees3[0]];
        let coarse = directions::<3>(FIT_DIRS / 3, 0.0);
        // Candidates: evenly spread deep nodes, plus the deep node nearest the deep nodes'
        // centroid (the middle of an elongated component).
        let mean: [f64; 3] = std::array::from_fn(|a| {
            deep.iter().map(|&i| pts[i][a]).sum::<f64>() / deep.len() as f64
        });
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
                let req = envelope(&border, c, pad, &coarse, widen(coarse.len()));
                fit_star(&req, &coarse, &req, &coarse, &[], c, margin, &low).map(|f| (f.volume, c))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(pts[deep[0]], |(_, c)| c);
        let req_fit = envelope(&pts, center, pad, &fit_dirs, 0.0);
        let req_ver = envelope(&pts, center, pad, &ver_dirs, widen(VERIFY_DIRS));
        let f = fit_star(
            &req_fit,
            &fit_dirs,
            &req_ver,
            &ver_dirs,
            &pts,
            center,
            margin,
            &opts.degrees3,
        )
        .ok_or_else(|| CSpaceError::Boundary(name.clone()))?;
        let star = star_rays(&lat, &comp, id, center, &fit_dirs, &req_fit);
        info.push(CObstacleInfo3 {
            name: name.clone(),
            sources: names.clone(),
            center,
            nodes: members.len(),
            star_shaped: star >= 1.0,
            star_rays: star,
            radius_range: f.range,
            degree: f.degree,
        });
        obstacles.push(Boundary {
            name,
            shape: "c-obstacle".into(),
            implicit: Implicit::Radial {
                center,
                radial: f.radial,
            },
            exact: false,
            rho: f.range[0],
            fit_error: f.lsq_error,
            margin: f.raise,
            truth: Arc::new(ArmTruth3 {
                scene: scene.clone(),
                sources,
            }),
            spec: serde_json::json!({ "center": center, "sources": names, "nodes": members.len() }),
            parent: None,
            junction: None,
        });
    }
    check_separable3(&obstacles, &ver_dirs, c0, r0, goal)?;
    let workspace = Boundary {
        name: "joint-limits".into(),
        shape: "ball".into(),
        implicit: Implicit::Ball {
            center: c0,
            radius: r0,
        },
        exact: true,
        rho: r0,
        fit_error: 0.0,
        margin: 0.0,
        truth: Arc::new(BallTruth3 {
            center: c0,
            radius: r0,
        }),
        spec: serde_json::json!({ "center": c0, "radius": r0 }),
        parent: None,
        junction: None,
    };
    let world = World {
        name: format!("{}-cspace", scene.arm.name),
        path: std::path::PathBuf::new(),
        destination: goal,
        workspace,
        obstacles,
        // The paper's analytic switches, not the compact default: a three-joint C-obstacle
        // is long and thin about its centre (the planar arm's post: radii 0.67–2.54 rad),
        // and a goal near it caps the compact collar at half its β there (ε = 0.13), so in
        // the far directions the collar squeezes the model's band twelvefold (det Dh ≈ 13)
        // and the model's saddle into a layer the speed-limited law cannot follow at the
        // arm's a_max (docs/theory.md, "Compact switches", what direction-dependent collars
        // would change). The analytic map certifies these worlds (sampled).
        tuning: TuningSpec {
            transform: Some(crate::nav::Transform::Analytic),
            ..TuningSpec::default()
        },
        limits: Default::default(),
    };
    Ok(CSpaceWorld3 {
        world,
        scene,
        info,
        spacing: h,
        lipschitz: lip,
        margin,
        queries,
    })
}

/// The fraction of `dirs` whose ray from `c` (up to `req`) meets component `id` in one
/// interval from the centre (gaps of at most two spacings are lattice flicker).
fn star_rays(
    lat: &Lattice,
    comp: &[usize],
    id: usize,
    c: [f64; 3],
    dirs: &[[f64; 3]],
    req: &[f64],
) -> f64 {
    let single = dirs
        .iter()
        .zip(req)
        .filter(|(u, r)| {
            let mut out_run: Option<f64> = None;
            let mut t = 0.0;
            while t <= **r {
                let q: [f64; 3] = std::array::from_fn(|a| c[a] + t * u[a]);
                let inside = lat.nearest(&q).is_some_and(|k| comp[k] == id);
                match (inside, out_run) {
                    (true, Some(run)) if run > 2.0 * lat.h => return false,
                    (true, _) => out_run = Some(0.0),
                    (false, Some(run)) => out_run = Some(run + 0.5 * lat.h),
                    (false, None) => out_run = Some(0.5 * lat.h),
                }
                t += 0.5 * lat.h;
            }
            true
        })
        .count();
    single as f64 / dirs.len() as f64
}

/// Containment in the ball, a free goal and pairwise disjointness, on the boundary points of
/// each fitted star along `dirs`.
fn check_separable3(
    obs: &[Boundary<3>],
    dirs: &[[f64; 3]],
    c0: [f64; 3],
    r0: f64,
    goal: [f64; 3],
) -> Result<(), CSpaceError> {
    let pts: Vec<Vec<[f64; 3]>> = obs
        .iter()
        .map(|o| {
            let c = o.implicit.center();
            dirs.iter()
                .map(|u| {
                    let r = o.implicit.radius(u);
                    std::array::from_fn(|a| c[a] + r * u[a])
                })
                .collect()
        })
        .collect();
    for (i, o) in obs.iter().enumerate() {
        if pts[i].iter().any(|p| dist(p, &c0) >= r0) {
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

//! The star-world stress suite: seeded random worlds of the kind real maps hold — crowds,
//! thin walls, non-convex polygons, meshes — built through [`crate::world::builder`] (so the
//! loader's validation runs on each) and certified one by one (`natmo bench stress`,
//! `tests/it/stress.rs`).
//!
//! - [`planar`]: [`PLANAR`] worlds in a radius-10 disk, `5 + i mod 16` obstacles (5–20)
//!   cycling through rotated boxes, ellipses, convex and non-convex star polygons; aspect
//!   ratios up to 10:1 in every other world (walls), up to 4:1 otherwise; clearance
//!   0.3, 0.5 or 0.8 between bounding circles (so at least that between the true shapes).
//! - [`spatial`]: [`SPATIAL`] worlds in a radius-6 ball, `4 + i mod 7` obstacles (4–10):
//!   rotated boxes, ellipsoids, capsules and the bundled star-shaped mesh, aspect up to 4:1,
//!   clearance 0.4 or 0.6.
//!
//! [`run`] certifies one world and reports the outcome, `k`, the transform's parameters, the
//! time and (certified worlds) a number of simulated runs from random starts with their
//! contacts with the true shapes.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::{CertifyError, TuningOptions, tune};
use crate::nav::{Nav, NavigationFunction, Switches, Transform};
use crate::world::World;
use crate::world::builder::WorldBuilder;
use crate::world::generate::{Star3Params, StarParams, star_world, star3_world};

/// Planar worlds in the suite.
pub const PLANAR: usize = 200;
/// Spatial worlds in the suite.
pub const SPATIAL: usize = 50;

/// Planar world `i` of the suite (seeded by `i`; a crowded draw that does not fit is redrawn
/// with the next seeds).
pub fn planar(i: usize) -> Result<WorldBuilder<2>, CertifyError> {
    let n = 5 + i % 16;
    let shrink = (10.0 / n as f64).sqrt().min(1.0);
    let p = StarParams {
        obstacles: n,
        size: (0.7 * shrink, 1.8 * shrink),
        aspect_max: if i.is_multiple_of(2) { 10.0 } else { 4.0 },
        clearance: [0.3, 0.5, 0.8][i % 3],
        workspace_radius: 10.0,
    };
    let name = format!("stress2_{i:03}");
    let mut last = String::new();
    for attempt in 0..20u64 {
        match star_world(&name, &p, i as u64 * 1000 + attempt) {
            Ok(b) => return Ok(b),
            Err(e) => last = e,
        }
    }
    Err(CertifyError::World(last))
}

/// Spatial world `i` of the suite; `mesh_dir` is the folder with `spiky_cube.obj` (without
/// it the fourth kind is a random convex polyhedron).
pub fn spatial(i: usize, mesh_dir: Option<&Path>) -> Result<WorldBuilder<3>, CertifyError> {
    let p = Star3Params {
        obstacles: 4 + i % 7,
        size: (0.6, 1.3),
        aspect_max: 4.0,
        clearance: [0.4, 0.6][i % 2],
        workspace_radius: 6.0,
        mesh_dir: mesh_dir.map(Path::to_path_buf),
    };
    let name = format!("stress3_{i:03}");
    let mut last = String::new();
    for attempt in 0..20u64 {
        match star3_world(&name, &p, 7_000_000 + i as u64 * 1000 + attempt) {
            Ok(b) => return Ok(b),
            Err(e) => last = e,
        }
    }
    Err(CertifyError::World(last))
}

/// One world's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// The world.
    pub name: String,
    /// 2 or 3.
    pub dim: usize,
    /// Number of obstacles.
    pub obstacles: usize,
    /// The transform used.
    pub transform: Transform,
    /// Whether it certified.
    pub certified: bool,
    /// Why not (empty when certified).
    pub reason: String,
    /// The tuned `k`.
    pub k: f64,
    /// Analytic switches: `λ`.
    pub lambda: Option<f64>,
    /// Compact switches: the narrowest and widest collar (in `β`).
    pub collars: Option<(f64, f64)>,
    /// Smallest `det Dh` over the check's samples.
    pub min_det: f64,
    /// Compact switches: the proved lower bound of `det Dh` over the samples.
    pub det_bound: Option<f64>,
    /// Wall time of tuning and certification, s.
    pub check_s: f64,
    /// Simulated runs from random starts (certified worlds only).
    pub runs: usize,
    /// Runs that reached the destination.
    pub reached: usize,
    /// Runs that touched a true shape.
    pub contacts: usize,
}

/// Certify `world` (with its transform, or `transform` instead) and, when certified,
/// simulate `runs` random starts with the tuned gains.
pub fn run<const D: usize>(
    world: &World<D>,
    transform: Option<Transform>,
    opts: &TuningOptions,
    runs: usize,
) -> Row {
    let mut w = world.clone();
    if let Some(t) = transform {
        w.tuning.transform = Some(t);
        if t == Transform::Compact {
            w.tuning.lambda = None;
        }
    }
    let t0 = Instant::now();
    let t = tune(&w, opts, &mut |_| {});
    let check_s = t0.elapsed().as_secs_f64();
    let certified = t.certified();
    let (transform, lambda, collars) = match &t.nav {
        Nav::Star(s) => match &s.map.switches {
            Switches::Analytic { lambda, .. } => (s.map.switches.transform(), Some(*lambda), None),
            Switches::Compact { eps } => {
                let active: Vec<f64> = eps.iter().copied().filter(|e| *e > 0.0).collect();
                let lo = active.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = active.iter().copied().fold(0.0, f64::max);
                (Transform::Compact, None, Some((lo, hi)))
            }
        },
        Nav::Sphere(_) => (Transform::Compact, None, None),
    };
    let (mut reached, mut contacts, mut n) = (0, 0, 0);
    if certified && runs > 0 {
        let starts = crate::sim::random_free_starts(
            &w,
            &t.nav,
            t.region.lo,
            t.region.hi,
            runs,
            0x57e55,
            1e-3,
        );
        let o = crate::sim::SimOptions {
            kp: t.kp,
            kd: t.kd,
            record: false,
            ..Default::default()
        };
        let clearance = |q: &[f64; D]| w.clearance(q).0;
        let results: Vec<_> = starts
            .par_iter()
            .map(|s| crate::sim::simulate(&t.nav, &clearance, s, &o))
            .collect();
        n = results.len();
        reached = results.iter().filter(|r| r.reached).count();
        contacts = results.iter().filter(|r| r.collided).count();
    }
    let d = t.diffeo.as_ref();
    Row {
        name: w.name.clone(),
        dim: D,
        obstacles: w.obstacles.len(),
        transform,
        certified,
        reason: t.first_violation(),
        k: t.nav.k(),
        lambda,
        collars,
        min_det: d.map_or(f64::NAN, |d| d.min_det),
        det_bound: d.and_then(|d| d.det_bound).filter(|b| b.is_finite()),
        check_s,
        runs: n,
        reached,
        contacts,
    }
}

//! Loading a world: parse, validate the true shapes, fit the star-shaped boundaries, and
//! validate the fitted world. Every failure is a [`WorldError`] naming the file and object.
//!
//! Checks on the true shapes (certified, see [`crate::geometry::shapes::certify_boundary`],
//! or exact parry distances for pairs of convex parry shapes): obstacles pairwise disjoint
//! (with a clearance above `1e-6` of their size), inside the workspace, the destination in
//! free space. Checks on the fitted world (by dense sampling of each fitted boundary
//! `c + r̂(u)u`): fitted obstacles pairwise disjoint and inside the fitted workspace, the
//! destination outside every fitted obstacle and inside the fitted workspace.

// `!(a < b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;

use super::build::{Build, Built, Exact, num, vecn};
use super::error::{Object, WorldError};
use super::file::{NamedShape, WorldFile, parse_file};
use super::{AnyWorld, Boundary, TuningSpec, World};
use crate::geometry::fit::{self, Fit, FitOptions, Role};
use crate::geometry::shape2d::Solid2;
use crate::geometry::shapes::{Clearance, certify_boundary, size};
use crate::geometry::{Implicit, la};

/// Read and load the world file at `path` (see docs/interface.md, "World files").
pub fn load(path: &Path) -> Result<AnyWorld, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        WorldError::new(
            path,
            Object::File,
            format!("cannot read the world file: {e}"),
        )
    })?;
    parse(&text, path)
}

/// Load a world from its text; `path` names it in errors, gives the default name (its stem)
/// and the folder that mesh files are relative to.
pub fn parse(text: &str, path: &Path) -> Result<AnyWorld, WorldError> {
    validate(&parse_file(text, path)?, path)
}

/// The one validation of a world, whether parsed from a file or assembled by
/// [`crate::world::builder::WorldBuilder`]: names, shapes, placement, fit, fitted placement.
pub(crate) fn validate(file: &WorldFile, path: &Path) -> Result<AnyWorld, WorldError> {
    check_names(file, path)?;
    match file.dim {
        2 => build_world::<2, Solid2>(file, path).map(AnyWorld::D2),
        3 => build_world::<3, crate::geometry::shape3d::Solid3>(file, path).map(AnyWorld::D3),
        d => Err(WorldError::new(
            path,
            Object::Key("dim".into()),
            format!("must be 2 or 3, not {d}"),
        )),
    }
}

/// The world's name and the obstacles' names: non-empty, the obstacles' distinct.
fn check_names(file: &WorldFile, path: &Path) -> Result<(), WorldError> {
    if file.name.trim().is_empty() {
        return Err(WorldError::new(
            path,
            Object::Key("name".into()),
            "must not be empty",
        ));
    }
    for (i, o) in file.obstacles.iter().enumerate() {
        if o.name.trim().is_empty() {
            return Err(WorldError::new(
                path,
                Object::Obstacle(format!("obstacle-{i}")),
                format!("`name` must be a non-empty string, not {:?}", o.name),
            ));
        }
        if file.obstacles[..i].iter().any(|p| p.name == o.name) {
            return Err(WorldError::new(
                path,
                Object::Obstacle(o.name.clone()),
                "another obstacle has the same name",
            ));
        }
    }
    Ok(())
}

/// [`parse`] for text received from a client: no file is read on its behalf, so a `mesh`
/// shape (which names a file) is refused.
pub fn parse_untrusted(text: &str, path: &Path) -> Result<AnyWorld, WorldError> {
    let file = parse_file(text, path)?;
    for (n, object) in std::iter::once((&file.workspace, Object::Workspace)).chain(
        file.obstacles
            .iter()
            .map(|o| (o, Object::Obstacle(o.name.clone()))),
    ) {
        if matches!(n.shape, crate::world::file::ShapeSpec::Mesh(_)) {
            return Err(WorldError::new(
                path,
                object,
                "shape \"mesh\": no file is read for a world loaded over the bus (use polyhedron, or the other shapes)".to_string(),
            ));
        }
    }
    validate(&file, path)
}

pub(crate) use crate::text::point as fmt_point;

struct Item<const D: usize, S> {
    name: String,
    object: Object,
    shape: &'static str,
    built: Built<D, S>,
    center: [f64; D],
    spec: serde_json::Value,
    parent: Option<usize>,
    junction: Option<[f64; D]>,
    /// A part of a compound obstacle (a leaf or a root with leaves).
    compound: bool,
}

fn item<const D: usize, S: Build<D>>(
    n: &NamedShape,
    object: Object,
    dir: &Path,
    path: &Path,
) -> Result<Item<D, S>, WorldError> {
    let err = |r: String| WorldError::new(path, object.clone(), r);
    let built = S::build(&n.shape, dir).map_err(err)?;
    let center = match built.center {
        Some(c) => c,
        None => fit::default_center(&built.solid).map_err(err)?,
    };
    fit::check_star_center(&built.solid, &center).map_err(err)?;
    Ok(Item {
        name: n.name.clone(),
        object: object.clone(),
        shape: n.shape.keyword(),
        built,
        center,
        spec: n.spec.clone(),
        parent: n.parent,
        junction: None,
        compound: false,
    })
}

const BUDGET: usize = 400_000;

fn build_world<const D: usize, S: Build<D>>(
    file: &WorldFile,
    path: &Path,
) -> Result<World<D>, WorldError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let dest = vecn::<D>("destination", &file.destination)
        .map_err(|r| WorldError::new(path, Object::Destination, r))?;
    let tuning = tuning(file, path)?;
    let limits = super::Actuation {
        acceleration: file.limits.acceleration,
        speed: file.limits.speed,
    };
    limits
        .check("")
        .map_err(|r| WorldError::new(path, Object::Key("limits".into()), r))?;

    let ws: Item<D, S> = item(&file.workspace, Object::Workspace, dir, path)?;
    let obs: Vec<Item<D, S>> = file
        .obstacles
        .iter()
        .map(|o| item(o, Object::Obstacle(o.name.clone()), dir, path))
        .collect::<Result<_, _>>()?;

    // True shapes: obstacles inside the workspace.
    for o in &obs {
        let err = |r: String| WorldError::new(path, o.object.clone(), r);
        let tol = 1e-6 * size(&o.built.solid).max(size(&ws.built.solid));
        let w = &ws.built.solid;
        match certify_boundary(&o.built.solid, &|x| -w.signed_distance(x), tol, BUDGET) {
            Clearance::Certified { .. } => {}
            Clearance::Violated { point, .. } => {
                return Err(err(format!(
                    "leaves the workspace (at {})",
                    fmt_point(&point)
                )));
            }
            Clearance::Unresolved { point, .. } => {
                return Err(err(format!(
                    "touches the workspace boundary (near {}); leave some space",
                    fmt_point(&point)
                )));
            }
        }
    }
    // True shapes: pairwise disjoint, but for a part and its parent, which overlap about
    // their junction centre.
    let mut obs = obs;
    let parents: Vec<Option<usize>> = obs.iter().map(|o| o.parent).collect();
    let root = |mut i: usize| {
        while let Some(p) = parents[i] {
            i = p;
        }
        i
    };
    for j in 0..obs.len() {
        if let Some(p) = parents[j] {
            obs[j].compound = true;
            obs[p].compound = true;
        }
    }
    for i in 0..obs.len() {
        for j in i + 1..obs.len() {
            if parents[j] == Some(i) {
                let c = junction_center(&obs[j], &obs[i], path)?;
                obs[j].junction = Some(c);
                // A fitted part is fitted about its junction centre, so that every ray from
                // it leaves the part's envelope once.
                obs[j].center = c;
                continue;
            }
            if root(i) == root(j) {
                check_disjoint(&obs[j], &obs[i], path).map_err(|e| {
                    WorldError::new(
                        path,
                        obs[j].object.clone(),
                        format!(
                            "{} (parts of one obstacle may overlap only their parent: give it `parent = {}` or move it)",
                            e.reason,
                            i - (0..=i).rev().find(|&k| parents[k].is_none()).unwrap_or(0)
                        ),
                    )
                })?;
                continue;
            }
            check_disjoint(&obs[i], &obs[j], path)?;
        }
    }
    // Destination in free space.
    let derr = |r: String| WorldError::new(path, Object::Destination, r);
    let sd_ws = ws.built.solid.signed_distance(&dest);
    if !(sd_ws < 0.0) {
        return Err(derr(format!(
            "{} is outside the workspace",
            fmt_point(&dest)
        )));
    }
    for o in &obs {
        if !(o.built.solid.signed_distance(&dest) > 0.0) {
            return Err(derr(format!(
                "{} is inside obstacle \"{}\"",
                fmt_point(&dest),
                o.name
            )));
        }
    }

    // Fit.
    let opts = FitOptions::for_dim(D);
    let workspace = boundary(ws, Role::Workspace, &opts, path)?;
    // obstacles in parallel; the first failure in file order is reported
    let fitted: Vec<Result<Boundary<D>, WorldError>> = obs
        .into_par_iter()
        .map(|o| boundary(o, Role::Obstacle, &opts, path))
        .collect();
    let obstacles: Vec<Boundary<D>> = fitted.into_iter().collect::<Result<_, _>>()?;

    check_fitted(&workspace, &obstacles, &dest, path)?;
    check_junctions(&obstacles, &dest, path)?;

    Ok(World {
        name: file.name.clone(),
        path: path.to_path_buf(),
        destination: dest,
        workspace,
        obstacles,
        tuning,
        limits,
    })
}

fn tuning(file: &WorldFile, path: &Path) -> Result<TuningSpec, WorldError> {
    let terr = |r: String| WorldError::new(path, Object::Tuning, r);
    let k = file
        .tuning
        .k
        .map(|k| num("k", k))
        .transpose()
        .map_err(terr)?;
    let lambda = match file.tuning.lambda {
        Some(l) if !l.is_finite() => {
            return Err(terr(format!("lambda must be a finite number (got {l})")));
        }
        Some(l) if l > super::LAMBDA_MAX => {
            return Err(terr(format!(
                "lambda is too large (got {l:e}; the tuner searches up to {:e})",
                super::LAMBDA_MAX
            )));
        }
        l => l,
    };
    let transform = match file.tuning.transform.as_deref() {
        None => None,
        Some(t) => Some(super::Transform::from_name(t).ok_or_else(|| {
            terr(format!(
                "transform must be \"compact\", \"normalized\" or \"analytic\" (got \"{t}\")"
            ))
        })?),
    };
    if transform == Some(super::Transform::Compact) && lambda.is_some() {
        return Err(terr(
            "lambda is a parameter of transform = \"analytic\" or \"normalized\", not of \"compact\"".into(),
        ));
    }
    if let Some(k) = k
        && k < 1.0
    {
        return Err(terr(format!("k must be >= 1 (got {k})")));
    }
    if let Some(l) = lambda
        && l <= 0.0
    {
        return Err(terr(format!("lambda must be > 0 (got {l})")));
    }
    Ok(TuningSpec {
        k,
        lambda,
        transform,
    })
}

fn check_disjoint<const D: usize, S: Build<D>>(
    a: &Item<D, S>,
    b: &Item<D, S>,
    path: &Path,
) -> Result<(), WorldError> {
    let err = |r: String| WorldError::new(path, a.object.clone(), r);
    let (sa, sb) = (&a.built.solid, &b.built.solid);
    let tol = 1e-6 * size(sa).max(size(sb));
    if let Some(d) = sa.exact_distance(sb) {
        if d <= 0.0 {
            return Err(err(format!("overlaps obstacle \"{}\"", b.name)));
        }
        if d <= tol {
            return Err(err(format!(
                "touches obstacle \"{}\" (clearance {d:.2e}); leave some space between them",
                b.name
            )));
        }
        return Ok(());
    }
    // ∂A ∩ B = ∅ and B's centre outside A ⇒ A ∩ B = ∅ (B is connected).
    match certify_boundary(sa, &|x| sb.signed_distance(x), tol, BUDGET) {
        Clearance::Certified { .. } => {
            if sa.signed_distance(&b.center) > 0.0 {
                Ok(())
            } else {
                Err(err(format!(
                    "overlaps obstacle \"{}\" (it contains it)",
                    b.name
                )))
            }
        }
        Clearance::Violated { point, .. } => Err(err(format!(
            "overlaps obstacle \"{}\" (at {})",
            b.name,
            fmt_point(&point)
        ))),
        Clearance::Unresolved { point, .. } => Err(err(format!(
            "touches obstacle \"{}\" (near {}); leave some space between them",
            b.name,
            fmt_point(&point)
        ))),
    }
}

fn boundary<const D: usize, S: Build<D>>(
    it: Item<D, S>,
    role: Role,
    opts: &FitOptions,
    path: &Path,
) -> Result<Boundary<D>, WorldError> {
    let f: Fit<D> = match &it.built.exact {
        Some(Exact::Ball { center, radius }) => Fit {
            implicit: Implicit::Ball {
                center: *center,
                radius: *radius,
            },
            exact: true,
            rho: *radius,
            fit_error: 0.0,
            margin: 0.0,
            degree: 0,
        },
        Some(Exact::Quadric {
            center,
            a,
            semi_axes,
        }) => Fit {
            implicit: Implicit::Quadric {
                center: *center,
                a: *a,
            },
            exact: true,
            rho: match role {
                Role::Obstacle => semi_axes.iter().cloned().fold(f64::INFINITY, f64::min),
                Role::Workspace => semi_axes.iter().cloned().fold(0.0, f64::max),
            },
            fit_error: 0.0,
            margin: 0.0,
            degree: 0,
        },
        None => match it.built.cuboid {
            Some(b) if it.compound => box_envelope(b.center, b.axes, b.half),
            Some(b) if role == Role::Workspace => room_envelope(b.center, b.axes, b.half),
            _ => fit::fit_radial(&it.built.solid, it.center, role, opts)
                .map_err(|r| WorldError::new(path, it.object.clone(), r))?,
        },
    };
    Ok(Boundary {
        name: match role {
            Role::Workspace => "workspace".into(),
            Role::Obstacle => it.name,
        },
        shape: it.shape.to_string(),
        implicit: f.implicit,
        exact: f.exact,
        rho: f.rho,
        fit_error: f.fit_error,
        margin: f.margin,
        truth: Arc::new(it.built.solid),
        spec: it.spec,
        parent: it.parent,
        junction: it.junction,
    })
}

/// Points on the fitted boundary `c + r̂(u)u`.
fn fitted_points<const D: usize>(b: &Boundary<D>, n: usize) -> Vec<[f64; D]> {
    let c = b.implicit.center();
    fit::directions::<D>(n, 0.61)
        .into_iter()
        .map(|u| la::axpy(&c, b.implicit.radius(&u), &u))
        .collect()
}

fn check_fitted<const D: usize>(
    ws: &Boundary<D>,
    obs: &[Boundary<D>],
    dest: &[f64; D],
    path: &Path,
) -> Result<(), WorldError> {
    let n = if D == 2 { 2880 } else { 12000 };
    let samples: Vec<Vec<[f64; D]>> = obs.iter().map(|o| fitted_points(o, n)).collect();
    let reach: Vec<f64> = obs
        .iter()
        .zip(&samples)
        .map(|(o, s)| {
            let c = o.implicit.center();
            s.iter()
                .map(|p| la::dist(p, &c))
                .fold(0.0, crate::linalg::nan_max)
        })
        .collect();
    for (i, o) in obs.iter().enumerate() {
        let err = |r: String| WorldError::new(path, Object::Obstacle(o.name.clone()), r);
        if let Some(p) = samples[i].iter().find(|p| !(ws.implicit.beta(p) < 0.0)) {
            let clearance = obs_ws_clearance(o, ws);
            return Err(err(format!(
                "its fitted envelope leaves the fitted workspace (at {}) although the true shape \
                 is inside (clearance {clearance:.3}); leave more space to the workspace boundary",
                fmt_point(p)
            )));
        }
        for (j, other) in obs.iter().enumerate() {
            if i == j || o.parent == Some(j) || other.parent == Some(i) {
                continue;
            }
            let (ci, cj) = (o.implicit.center(), other.implicit.center());
            if la::dist(&ci, &cj) > reach[i] + reach[j] {
                continue;
            }
            if let Some(p) = samples[i].iter().find(|p| !(other.implicit.beta(p) > 0.0)) {
                let (a, b) = if i < j { (o, other) } else { (other, o) };
                let clearance = pair_clearance(a, b);
                return Err(WorldError::new(
                    path,
                    Object::Obstacle(a.name.clone()),
                    format!(
                        "its fitted envelope overlaps the fitted envelope of obstacle \"{}\" (at {}) \
                         although the true shapes are disjoint (clearance {clearance:.3}); leave \
                         more space between them",
                        b.name,
                        fmt_point(p)
                    ),
                ));
            }
        }
        if !(o.implicit.beta(dest) > 0.0) {
            return Err(WorldError::new(
                path,
                Object::Destination,
                format!(
                    "{} is inside the fitted envelope of obstacle \"{}\" (margin {:.3}); move it \
                     further from the obstacle",
                    fmt_point(dest),
                    o.name,
                    o.margin + o.fit_error
                ),
            ));
        }
    }
    if !(ws.implicit.beta(dest) < 0.0) {
        return Err(WorldError::new(
            path,
            Object::Destination,
            format!(
                "{} is outside the fitted workspace (margin {:.3}); move it further from the \
                 workspace boundary",
                fmt_point(dest),
                ws.margin
            ),
        ));
    }
    Ok(())
}

/// Boundary points of a star-shaped true shape, by bisection of its signed distance along
/// rays from its centre (only for error messages).
fn true_boundary_points<const D: usize>(b: &Boundary<D>) -> Vec<[f64; D]> {
    let c = b.implicit.center();
    fit::directions::<D>(if D == 2 { 720 } else { 2000 }, 0.0)
        .into_iter()
        .filter_map(|u| {
            let at = |r: f64| la::axpy(&c, r, &u);
            let mut hi = 2.0 * b.implicit.radius(&u);
            if !(b.truth.signed_distance(&at(hi)) >= 0.0) {
                return None;
            }
            let mut lo = 0.0;
            for _ in 0..50 {
                let m = 0.5 * (lo + hi);
                if b.truth.signed_distance(&at(m)) < 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            Some(at(hi))
        })
        .collect()
}

/// The smallest true clearance between two obstacles, sampled on the first one's boundary.
fn pair_clearance<const D: usize>(a: &Boundary<D>, b: &Boundary<D>) -> f64 {
    true_boundary_points(a)
        .iter()
        .map(|p| b.truth.signed_distance(p))
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
}

/// The smallest true clearance between an obstacle and the workspace boundary.
fn obs_ws_clearance<const D: usize>(o: &Boundary<D>, ws: &Boundary<D>) -> f64 {
    true_boundary_points(o)
        .iter()
        .map(|p| -ws.truth.signed_distance(p))
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
}

/// The purge centre of a leaf part and its parent: the point of their overlap deepest inside
/// both true shapes (a grid search over the overlap of their bounding boxes, refined twice),
/// which must be strictly inside both and, for polygons and polyhedra, in both kernels.
fn junction_center<const D: usize, S: Build<D>>(
    leaf: &Item<D, S>,
    parent: &Item<D, S>,
    path: &Path,
) -> Result<[f64; D], WorldError> {
    let err = |r: String| WorldError::new(path, leaf.object.clone(), r);
    let (la, ha) = leaf.built.solid.aabb();
    let (lb, hb) = parent.built.solid.aabb();
    let mut lo: [f64; D] = std::array::from_fn(|i| la[i].max(lb[i]));
    let mut hi: [f64; D] = std::array::from_fn(|i| ha[i].min(hb[i]));
    if (0..D).any(|i| !(lo[i] < hi[i])) {
        return Err(err(format!(
            "does not overlap its parent part \"{}\" (a part must overlap the part it is attached to)",
            parent.name
        )));
    }
    // Deepest in both; ties (a flat maximum) go to the middle of the boxes' overlap.
    let mid: [f64; D] = std::array::from_fn(|i| 0.5 * (lo[i] + hi[i]));
    let scale = size(&leaf.built.solid).min(size(&parent.built.solid));
    let depth = |x: &[f64; D]| {
        (-leaf.built.solid.signed_distance(x)).min(-parent.built.solid.signed_distance(x))
            - 1e-4 * la::dist(x, &mid).min(scale)
    };
    let n: usize = if D == 2 { 41 } else { 15 };
    let mut best = (f64::NEG_INFINITY, lo);
    for _pass in 0..3 {
        let total = n.pow(D as u32);
        for idx in 0..total {
            let mut r = idx;
            let x: [f64; D] = std::array::from_fn(|i| {
                let k = r % n;
                r /= n;
                lo[i] + (hi[i] - lo[i]) * (k as f64 + 0.5) / n as f64
            });
            let d = depth(&x);
            if d > best.0 {
                best = (d, x);
            }
        }
        let c = best.1;
        let half: [f64; D] = std::array::from_fn(|i| 2.0 * (hi[i] - lo[i]) / n as f64);
        lo = std::array::from_fn(|i| c[i] - half[i]);
        hi = std::array::from_fn(|i| c[i] + half[i]);
    }
    let (d, c) = best;
    let tol = 1e-3 * size(&leaf.built.solid).min(size(&parent.built.solid));
    if !(d > tol) {
        return Err(err(format!(
            "does not overlap its parent part \"{}\" enough (the deepest common point is {:.2e} \
             inside both; a part must overlap the part it is attached to)",
            parent.name,
            d.max(0.0)
        )));
    }
    fit::check_star_center(&leaf.built.solid, &c)
        .and_then(|_| fit::check_star_center(&parent.built.solid, &c))
        .map_err(|r| err(format!("junction with \"{}\": {r}", parent.name)))?;
    Ok(c)
}

/// The fitted junctions: every leaf's purge centre inside both envelopes and in both kernels
/// ([`crate::geometry::junction::Junction::new`]); the destination outside the filled junction; the filled
/// junction clear of every other obstacle's envelope (its own tree's parts too, but for the
/// leaf, its parent and its children).
fn check_junctions<const D: usize>(
    obs: &[Boundary<D>],
    dest: &[f64; D],
    path: &Path,
) -> Result<(), WorldError> {
    for (i, o) in obs.iter().enumerate() {
        let (Some(p), Some(c)) = (o.parent, o.junction) else {
            continue;
        };
        let err = |r: String| WorldError::new(path, Object::Obstacle(o.name.clone()), r);
        let leaf =
            crate::geometry::junction::Junction::new(o.implicit.fast(), obs[p].implicit.fast(), c)
                .map_err(err)?;
        if !(leaf.beta(dest) > 0.0) {
            return Err(WorldError::new(
                path,
                Object::Destination,
                format!(
                    "{} is inside the filled junction of \"{}\" and \"{}\"; move it further \
                     from the corner",
                    fmt_point(dest),
                    o.name,
                    obs[p].name
                ),
            ));
        }
        let dirs = fit::directions::<D>(if D == 2 { 720 } else { 2000 }, 0.17);
        for u in &dirs {
            let Some(q) = leaf.boundary_point(u) else {
                continue;
            };
            for (j, x) in obs.iter().enumerate() {
                if j == i || j == p || x.parent == Some(i) {
                    continue;
                }
                if !(x.implicit.beta(&q) > 0.0) {
                    return Err(err(format!(
                        "its filled junction with \"{}\" reaches the envelope of obstacle \"{}\" \
                         (at {}); leave more space",
                        obs[p].name,
                        x.name,
                        fmt_point(&q)
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The exponent of the rounded-box envelope of boxes in compound obstacles.
pub const BOX_EXPONENT: u32 = 12;

/// The convex envelope of a box in a compound obstacle: an
/// [`Implicit::Superquadric`] with exponent [`BOX_EXPONENT`] through the box's corners,
/// widened by 1e-3 (every point inside a convex envelope sees its whole boundary, which the
/// purge of a leaf needs from its junction centre).
fn box_envelope<const D: usize>(center: [f64; D], axes: [[f64; D]; D], half: [f64; D]) -> Fit<D> {
    let p = BOX_EXPONENT;
    let grow = (D as f64).powf(1.0 / p as f64) * (1.0 + 1e-3);
    let semi = half.map(|h| h * grow);
    Fit {
        implicit: Implicit::Superquadric {
            center,
            axes,
            semi,
            p,
        },
        exact: false,
        rho: semi.iter().cloned().fold(f64::INFINITY, f64::min),
        fit_error: 0.0,
        margin: (0..D).map(|i| semi[i] - half[i]).fold(0.0, f64::max),
        degree: 0,
    }
}

/// The envelope of a box workspace (a room): the rounded box `(Σ (x_i/a_i)^p)^{2/p} ≤ 1`
/// touching the walls' middles, `a_i = h_i(1 − 10⁻³)`, exponent [`BOX_EXPONENT`]: inside the
/// box, convex and without the ripples of a fitted radial function along straight walls.
fn room_envelope<const D: usize>(center: [f64; D], axes: [[f64; D]; D], half: [f64; D]) -> Fit<D> {
    let p = BOX_EXPONENT;
    let semi = half.map(|h| h * (1.0 - 1e-3));
    let implicit = Implicit::Superquadric {
        center,
        axes,
        semi,
        p,
    };
    // ρ₀ ≥ max r̂: the corners' directions, sampled, widened like a fit's.
    let rmax = fit::directions::<D>(if D == 2 { 2880 } else { 12000 }, 0.0)
        .iter()
        .map(|u| implicit.radius(u))
        .fold(0.0, crate::linalg::nan_max);
    Fit {
        implicit,
        exact: false,
        rho: rmax * (1.0 + 1e-3),
        fit_error: 0.0,
        margin: (0..D).map(|i| half[i] - semi[i]).fold(0.0, f64::max).max(
            // at the corners the rounded box is inside by the corner's distance
            la::norm(&half) - rmax,
        ),
        degree: 0,
    }
}

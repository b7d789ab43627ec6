//! Seeded random planar worlds for the arena's `generated` suite: sphere worlds (disks in a
//! disk) and star worlds (rotated boxes, ellipses, convex and non-convex star polygons in a
//! disk). The same parameters and seed give the same world on any machine; each comes back
//! as a [`WorldBuilder`], so it is validated by the loader's own checks and can be written as
//! a world file (`natmo check FILE` reproduces it).
//!
//! Placement is by rejection: an obstacle is kept when its bounding circle stays `clearance`
//! from every other bounding circle and from the workspace boundary; the destination is a
//! random point `clearance` from every bounding circle and from the boundary. True clearances
//! are therefore at least `clearance`.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::builder::{WorldBuilder, shape};
use super::file::{MeshSpec, Scale, ShapeSpec};
use crate::linalg::dist;

/// Random sphere worlds: `obstacles` disks with radii in `radius` inside a disk workspace of
/// radius `workspace_radius` about the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereParams {
    /// Number of disks.
    pub obstacles: usize,
    /// Smallest and largest radius.
    pub radius: (f64, f64),
    /// Smallest gap between two disks, a disk and the boundary, and around the destination.
    pub clearance: f64,
    /// The workspace disk's radius.
    pub workspace_radius: f64,
}

impl Default for SphereParams {
    fn default() -> Self {
        SphereParams {
            obstacles: 6,
            radius: (0.6, 1.6),
            clearance: 1.0,
            workspace_radius: 10.0,
        }
    }
}

/// Random star worlds: `obstacles` shapes of bounding radius in `size`, aspect ratio (longest
/// to shortest axis) up to `aspect_max`, cycling through rotated boxes, ellipses, convex
/// polygons and non-convex star polygons, inside a disk workspace of radius
/// `workspace_radius`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StarParams {
    /// Number of obstacles.
    pub obstacles: usize,
    /// Smallest and largest bounding radius.
    pub size: (f64, f64),
    /// The largest aspect ratio (≥ 1).
    pub aspect_max: f64,
    /// Smallest gap between bounding circles, to the boundary, and around the destination.
    pub clearance: f64,
    /// The workspace disk's radius.
    pub workspace_radius: f64,
}

impl Default for StarParams {
    fn default() -> Self {
        StarParams {
            obstacles: 4,
            size: (0.8, 1.6),
            aspect_max: 3.0,
            clearance: 1.5,
            workspace_radius: 10.0,
        }
    }
}

/// The star shapes, in the order the generator cycles through them.
pub const STAR_KINDS: [&str; 4] = ["box", "ellipse", "convex_polygon", "star_polygon"];

const ATTEMPTS: usize = 20_000;

fn check(n: usize, lo: f64, hi: f64, clearance: f64, r: f64) -> Result<(), String> {
    if n > 200 {
        return Err(format!("at most 200 obstacles (asked for {n})"));
    }
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return Err(format!(
            "sizes must satisfy 0 < min <= max (got {lo}, {hi})"
        ));
    }
    if !(clearance > 0.0 && clearance.is_finite()) {
        return Err(format!("clearance must be > 0 (got {clearance})"));
    }
    if !(r.is_finite() && r > hi + clearance) {
        return Err(format!(
            "the workspace radius must exceed the largest size plus the clearance (got {r})"
        ));
    }
    Ok(())
}

/// A point uniform in the disk of radius `r` about the origin.
fn in_disk(rng: &mut StdRng, r: f64) -> [f64; 2] {
    let rho = r * rng.random_range(0.0..1.0f64).sqrt();
    let t = rng.random_range(0.0..std::f64::consts::TAU);
    [rho * t.cos(), rho * t.sin()]
}

/// What did not fit.
enum Full {
    /// An obstacle.
    Obstacles,
    /// The destination.
    Destination,
}

/// Place balls of the given radii, with centres drawn by `sample` (uniform in the ball of
/// the given radius about the origin), then a destination.
fn place<const D: usize>(
    rng: &mut StdRng,
    radii: &[f64],
    clearance: f64,
    r_ws: f64,
    sample: fn(&mut StdRng, f64) -> [f64; D],
) -> Result<(Vec<[f64; D]>, [f64; D]), Full> {
    let mut centers: Vec<[f64; D]> = Vec::new();
    for &r in radii {
        let c = (0..ATTEMPTS)
            .map(|_| sample(rng, r_ws - r - clearance))
            .find(|c| {
                centers
                    .iter()
                    .zip(radii)
                    .all(|(o, ro)| dist(o, c) >= r + ro + clearance)
            })
            .ok_or(Full::Obstacles)?;
        centers.push(c);
    }
    let dest = (0..ATTEMPTS)
        .map(|_| sample(rng, r_ws - clearance))
        .find(|d| {
            centers
                .iter()
                .zip(radii)
                .all(|(o, ro)| dist(o, d) >= ro + clearance)
        })
        .ok_or(Full::Destination)?;
    Ok((centers, dest))
}

/// Round to 1e-4 (short, readable world files; the file reproduces the world exactly).
fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

/// A random sphere world named `name`.
pub fn sphere_world(name: &str, p: &SphereParams, seed: u64) -> Result<WorldBuilder<2>, String> {
    check(
        p.obstacles,
        p.radius.0,
        p.radius.1,
        p.clearance,
        p.workspace_radius,
    )?;
    let mut rng = StdRng::seed_from_u64(seed);
    let radii: Vec<f64> = (0..p.obstacles)
        .map(|_| r4(rng.random_range(p.radius.0..=p.radius.1)))
        .collect();
    let Ok((centers, dest)) = place(&mut rng, &radii, p.clearance, p.workspace_radius, in_disk)
    else {
        return Err(format!(
            "{} disks of radius up to {} with clearance {} do not fit in a disk of radius {}",
            p.obstacles, p.radius.1, p.clearance, p.workspace_radius
        ));
    };
    let mut b = WorldBuilder::<2>::new(name)
        .workspace(shape::ball(&[0.0, 0.0], p.workspace_radius))
        .destination(dest.map(r4));
    for (i, (c, r)) in centers.iter().zip(&radii).enumerate() {
        // Rounding the centre moves it by at most 1e-4·√2/2; the clearance absorbs it.
        b = b.obstacle(&format!("disk_{i}"), shape::ball(&c.map(r4), *r));
    }
    Ok(b)
}

/// A random star world of either dimension. The checks, the sizes, the placement (`sample`
/// draws the centres), the workspace ball and the destination are common; obstacle `i` is of
/// kind `kinds[i % 4]`, and `shape` draws its rotation and makes it from its kind, rounded
/// centre, bounding radius and aspect ratio. `full` says what did not fit.
fn star<const D: usize>(
    name: &str,
    p: &StarParams,
    seed: u64,
    kinds: &[&str; 4],
    sample: fn(&mut StdRng, f64) -> [f64; D],
    full: impl Fn(Full) -> String,
    mut shape: impl FnMut(&mut StdRng, &str, [f64; D], f64, f64) -> ShapeSpec,
) -> Result<WorldBuilder<D>, String> {
    check(
        p.obstacles,
        p.size.0,
        p.size.1,
        p.clearance,
        p.workspace_radius,
    )?;
    if !(p.aspect_max >= 1.0 && p.aspect_max.is_finite()) {
        return Err(format!("aspect_max must be >= 1 (got {})", p.aspect_max));
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let sizes: Vec<f64> = (0..p.obstacles)
        .map(|_| rng.random_range(p.size.0..=p.size.1))
        .collect();
    let (centers, dest) =
        place(&mut rng, &sizes, p.clearance, p.workspace_radius, sample).map_err(full)?;
    let mut b = WorldBuilder::<D>::new(name)
        .workspace(shape::ball(&[0.0; D], p.workspace_radius))
        .destination(dest.map(r4));
    for (i, (c, s)) in centers.iter().zip(&sizes).enumerate() {
        let kind = kinds[i % kinds.len()];
        let aspect = rng.random_range(1.0..=p.aspect_max);
        let spec = shape(&mut rng, kind, c.map(r4), *s, aspect);
        b = b.obstacle(&format!("{kind}_{i}"), spec);
    }
    Ok(b)
}

/// A random star world named `name`; obstacle `i` is of kind `STAR_KINDS[i % 4]`.
pub fn star_world(name: &str, p: &StarParams, seed: u64) -> Result<WorldBuilder<2>, String> {
    let full = |_| {
        format!(
            "{} shapes of size up to {} with clearance {} do not fit in a disk of radius {}",
            p.obstacles, p.size.1, p.clearance, p.workspace_radius
        )
    };
    star(
        name,
        p,
        seed,
        &STAR_KINDS,
        in_disk,
        full,
        |rng, kind, c, s, aspect| {
            let angle = r4(rng.random_range(0.0..std::f64::consts::PI));
            // The shape's own axes: `a` along x, `a / aspect` along y, inside the circle of
            // radius `s` about `c`, then rotated by `angle`.
            let (ca, sa) = (angle.cos(), angle.sin());
            let place = |x: f64, y: f64| [r4(c[0] + ca * x - sa * y), r4(c[1] + sa * x + ca * y)];
            match kind {
                "box" => {
                    let a = s / (1.0 + 1.0 / (aspect * aspect)).sqrt();
                    shape::cuboid2(&c, &[r4(a), r4(a / aspect)], angle)
                }
                "ellipse" => shape::ellipse(&c, &[r4(s), r4(s / aspect)], angle),
                "convex_polygon" => {
                    // Points of an ellipse in angular order are convex.
                    let m = rng.random_range(5..=8usize);
                    let step = std::f64::consts::TAU / m as f64;
                    let v: Vec<[f64; 2]> = (0..m)
                        .map(|k| {
                            let t = step * (k as f64 + rng.random_range(-0.3..0.3));
                            place(s * t.cos(), s / aspect * t.sin())
                        })
                        .collect();
                    shape::polygon(&v, None)
                }
                _ => {
                    // Alternating outer and inner radii: star-shaped about the centre, and a
                    // linear image of a star-shaped set is star-shaped about the image centre.
                    let m = rng.random_range(4..=6usize);
                    let inner = rng.random_range(0.5..0.7);
                    let step = std::f64::consts::PI / m as f64;
                    let v: Vec<[f64; 2]> = (0..2 * m)
                        .map(|k| {
                            let t = step * k as f64;
                            let r = if k % 2 == 0 { s } else { inner * s };
                            place(r * t.cos(), r / aspect * t.sin())
                        })
                        .collect();
                    shape::polygon(&v, Some(c))
                }
            }
        },
    )
}

/// Random spatial star worlds: `obstacles` shapes of bounding radius in `size`, aspect ratio
/// up to `aspect_max`, cycling through rotated boxes, ellipsoids, capsules and either the
/// bundled star-shaped mesh `spiky_cube.obj` (when `mesh_dir` holds it) or the convex hull of
/// random points, inside a ball workspace of radius `workspace_radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Star3Params {
    /// Number of obstacles.
    pub obstacles: usize,
    /// Smallest and largest bounding radius.
    pub size: (f64, f64),
    /// The largest aspect ratio (≥ 1).
    pub aspect_max: f64,
    /// Smallest gap between bounding spheres, to the boundary, and around the destination.
    pub clearance: f64,
    /// The workspace ball's radius.
    pub workspace_radius: f64,
    /// A folder with `spiky_cube.obj` (the repository's `worlds/meshes`); the world's path is
    /// set beside it so the mesh resolves.
    pub mesh_dir: Option<std::path::PathBuf>,
}

impl Default for Star3Params {
    fn default() -> Self {
        Star3Params {
            obstacles: 6,
            size: (0.6, 1.2),
            aspect_max: 3.0,
            clearance: 0.5,
            workspace_radius: 6.0,
            mesh_dir: None,
        }
    }
}

/// The spatial shapes, in the order the generator cycles through them (`mesh` is a
/// `polyhedron` when no mesh folder is given).
pub const STAR3_KINDS: [&str; 4] = ["box", "ellipsoid", "capsule", "mesh"];

/// A point uniform in the ball of radius `r` about the origin.
fn in_ball(rng: &mut StdRng, r: f64) -> [f64; 3] {
    loop {
        let p: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n2 = p.iter().map(|x| x * x).sum::<f64>();
        if n2 <= 1.0 {
            return p.map(|x| x * r);
        }
    }
}

/// A random spatial star world named `name`; obstacle `i` is of kind `STAR3_KINDS[i % 4]`.
pub fn star3_world(name: &str, p: &Star3Params, seed: u64) -> Result<WorldBuilder<3>, String> {
    let common = StarParams {
        obstacles: p.obstacles,
        size: p.size,
        aspect_max: p.aspect_max,
        clearance: p.clearance,
        workspace_radius: p.workspace_radius,
    };
    let full = |f| match f {
        Full::Obstacles => format!(
            "{} shapes of size up to {} with clearance {} do not fit in a ball of radius {}",
            p.obstacles, p.size.1, p.clearance, p.workspace_radius
        ),
        Full::Destination => "no room for the destination".to_string(),
    };
    let b = star(
        name,
        &common,
        seed,
        &STAR3_KINDS,
        in_ball,
        full,
        |rng, kind, c, s, aspect| {
            let rpy = [
                r4(rng.random_range(-3.0..3.0)),
                r4(rng.random_range(-1.5..1.5)),
                r4(rng.random_range(-3.0..3.0)),
            ];
            match kind {
                "box" => {
                    // Half extents a, a/aspect, a/√aspect: the bounding radius is s.
                    let f = (1.0 + 1.0 / (aspect * aspect) + 1.0 / aspect).sqrt();
                    let a = s / f;
                    shape::cuboid3(&c, &[r4(a), r4(a / aspect), r4(a / aspect.sqrt())], rpy)
                }
                "ellipsoid" => {
                    shape::ellipsoid(&c, &[r4(s), r4(s / aspect), r4(s / aspect.sqrt())], rpy)
                }
                "capsule" => {
                    let radius = s / (1.0 + aspect.max(1.5));
                    shape::capsule3(&c, r4(s - radius), r4(radius), rpy)
                }
                _ => match &p.mesh_dir {
                    // spiky_cube.obj reaches 1 from its centre.
                    Some(_) => ShapeSpec::Mesh(MeshSpec {
                        file: "spiky_cube.obj".into(),
                        scale: Some(Scale::Uniform(r4(s))),
                        center: Some(c.to_vec()),
                        translation: Some(c.to_vec()),
                        rpy: Some(rpy.to_vec()),
                        quat: None,
                    }),
                    None => {
                        let pts: Vec<[f64; 3]> = (0..12)
                            .map(|_| {
                                let mut u: [f64; 3] =
                                    std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                                let n = u.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-6);
                                u = u.map(|x| x / n);
                                [
                                    r4(c[0] + s * u[0]),
                                    r4(c[1] + s / aspect * u[1]),
                                    r4(c[2] + s * u[2] / aspect.sqrt()),
                                ]
                            })
                            .collect();
                        shape::polyhedron(&pts, None)
                    }
                },
            }
        },
    )?;
    Ok(match &p.mesh_dir {
        Some(d) => b.path(d.join(format!("{name}.toml"))),
        None => b,
    })
}

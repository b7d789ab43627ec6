//! From a parsed [`ShapeSpec`] to a validated true shape of the world's dimension: vector
//! lengths, finiteness, rotations, shapes allowed in the dimension.

// `!(a < b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;

use super::file::{EllipsoidSpec, MeshSpec, Scale, ShapeSpec};
use crate::geometry::la;
use crate::geometry::shape2d::Solid2;
use crate::geometry::shape3d::Solid3;
use crate::geometry::shapes::Solid;
use crate::geometry::solid::{Dim, Shape, Space};

/// The exact implicit description of a shape, when there is one.
#[derive(Clone, Debug, PartialEq)]
pub enum Exact<const D: usize> {
    /// A ball.
    Ball {
        /// Centre.
        center: [f64; D],
        /// Radius.
        radius: f64,
    },
    /// An ellipse or ellipsoid `(q − c)ᵀA(q − c) ≤ 1`.
    Quadric {
        /// Centre.
        center: [f64; D],
        /// `A`.
        a: [[f64; D]; D],
        /// Semi-axes (for `rho`).
        semi_axes: [f64; D],
    },
}

/// A box's centre, axes (rows, orthonormal) and half extents along them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPose<const D: usize> {
    /// Centre.
    pub center: [f64; D],
    /// The box's axes in the world frame (rows).
    pub axes: [[f64; D]; D],
    /// Half extents along the axes.
    pub half: [f64; D],
}

/// A validated shape: the true shape, the star centre given in the file (if any), and its
/// exact implicit function (if any).
#[derive(Clone, Debug)]
pub struct Built<const D: usize, S> {
    /// The true shape.
    pub solid: S,
    /// The star centre given in the file.
    pub center: Option<[f64; D]>,
    /// The exact implicit function.
    pub exact: Option<Exact<D>>,
    /// For a box: its pose and size (the envelope of a box in a compound obstacle, or of a
    /// box workspace, is built from them).
    pub cuboid: Option<BoxPose<D>>,
}

/// Shapes of one dimension that world files can describe. [`Build::build`] is written once
/// for both dimensions; each gives its rotations, its constructors, and the shapes only it
/// has (polygons; polyhedra and meshes).
pub trait Build<const D: usize>: Solid<D> + Sized {
    /// A rotation as the dimension's constructors take it: an angle in 2-D, a matrix in 3-D.
    type Rotation: Copy;
    /// A shape's rotation from its `angle`, `rpy` and `quat` ([`angle2`], [`rot3`]).
    fn rotation(
        angle: Option<f64>,
        rpy: &Option<Vec<f64>>,
        quat: &Option<Vec<f64>>,
    ) -> Result<Self::Rotation, String>;
    /// The rotated axes (rows).
    fn axes(r: Self::Rotation) -> [[f64; D]; D];
    /// A ball.
    fn ball(center: [f64; D], radius: f64) -> Result<Self, String>;
    /// A box.
    fn cuboid(center: [f64; D], half: [f64; D], r: Self::Rotation) -> Result<Self, String>;
    /// A capsule.
    fn capsule(
        center: [f64; D],
        half_height: f64,
        radius: f64,
        r: Self::Rotation,
    ) -> Result<Self, String>;
    /// An ellipse or ellipsoid, and its matrix `A`.
    fn quadric(
        center: [f64; D],
        semi_axes: [f64; D],
        r: Self::Rotation,
    ) -> Result<(Self, [[f64; D]; D]), String>;
    /// The shapes [`Build::build`] leaves to the dimension: its own, and the refusal of the
    /// other dimension's.
    fn own(spec: &ShapeSpec, dir: &Path) -> Result<Built<D, Self>, String>;

    /// Validate and build one shape; `dir` is the world file's folder (for mesh files).
    /// The error is a one-line reason (the caller adds file and object).
    fn build(spec: &ShapeSpec, dir: &Path) -> Result<Built<D, Self>, String> {
        let plain = |solid: Self| Built {
            solid,
            center: None,
            exact: None,
            cuboid: None,
        };
        match spec {
            ShapeSpec::Ball(b) => {
                let center = vecn::<D>("center", &b.center)?;
                let radius = num("radius", b.radius)?;
                Ok(Built {
                    exact: Some(Exact::Ball { center, radius }),
                    ..plain(Self::ball(center, radius)?)
                })
            }
            ShapeSpec::Cuboid(c) => {
                let center = vecn::<D>("center", &c.center)?;
                let half = vecn::<D>("half_extents", &c.half_extents)?;
                let r = Self::rotation(c.angle, &c.rpy, &c.quat)?;
                Ok(Built {
                    cuboid: Some(BoxPose {
                        center,
                        axes: Self::axes(r),
                        half,
                    }),
                    ..plain(Self::cuboid(center, half, r)?)
                })
            }
            ShapeSpec::Capsule(c) => {
                let center = vecn::<D>("center", &c.center)?;
                let r = Self::rotation(c.angle, &c.rpy, &c.quat)?;
                let solid = Self::capsule(
                    center,
                    num("half_height", c.half_height)?,
                    num("radius", c.radius)?,
                    r,
                )?;
                Ok(plain(solid))
            }
            ShapeSpec::Ellipse(e) if D == 2 => quadric(e),
            ShapeSpec::Ellipsoid(e) if D == 3 => quadric(e),
            _ => Self::own(spec, dir),
        }
    }
}

/// An ellipse or ellipsoid with its exact implicit function.
fn quadric<const D: usize, S: Build<D>>(e: &EllipsoidSpec) -> Result<Built<D, S>, String> {
    let center = vecn::<D>("center", &e.center)?;
    let semi_axes = vecn::<D>("semi_axes", &e.semi_axes)?;
    let r = S::rotation(e.angle, &e.rpy, &e.quat)?;
    let (solid, a) = S::quadric(center, semi_axes, r)?;
    Ok(Built {
        solid,
        center: None,
        exact: Some(Exact::Quadric {
            center,
            a,
            semi_axes,
        }),
        cuboid: None,
    })
}

/// Points, and a star centre if the file gives one.
type Points<const D: usize> = (Vec<[f64; D]>, Option<[f64; D]>);

/// The points of a polygon or polyhedron, and its star centre if the file gives one.
fn points<const D: usize>(
    field: &str,
    points: &[Vec<f64>],
    center: &Option<Vec<f64>>,
) -> Result<Points<D>, String> {
    let points = points
        .iter()
        .enumerate()
        .map(|(i, v)| vecn::<D>(&format!("{field}[{i}]"), v))
        .collect::<Result<Vec<_>, _>>()?;
    let center = center
        .as_ref()
        .map(|c| vecn::<D>("center", c))
        .transpose()?;
    Ok((points, center))
}

/// The rows of `m`'s transpose: the columns of a rotation, its axes.
fn columns<const D: usize>(m: [[f64; D]; D]) -> [[f64; D]; D] {
    std::array::from_fn(|i| std::array::from_fn(|k| m[k][i]))
}

/// The quadric's matrix of a shape built as one.
fn with_matrix<const D: usize>(
    solid: Shape<D>,
    what: &str,
) -> Result<(Shape<D>, [[f64; D]; D]), String>
where
    Dim<D>: Space<D>,
{
    match solid.quadric() {
        Some((_, a)) => Ok((solid, a)),
        None => Err(format!("internal: an {what} without its quadric")),
    }
}

/// The largest magnitude of any number in a world file (coordinates, sizes): beyond it,
/// squared distances lose all precision.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// A finite number of magnitude at most [`MAX_MAGNITUDE`].
pub fn num(field: &str, v: f64) -> Result<f64, String> {
    if !v.is_finite() {
        Err(format!("{field} must be a finite number (got {v})"))
    } else if v.abs() > MAX_MAGNITUDE {
        Err(format!(
            "{field} is too large (|{v:e}| > {MAX_MAGNITUDE:e})"
        ))
    } else {
        Ok(v)
    }
}

/// A vector of exactly `D` finite numbers.
pub fn vecn<const D: usize>(field: &str, v: &[f64]) -> Result<[f64; D], String> {
    if v.len() != D {
        return Err(format!(
            "{field} must have {D} numbers in a {D}-D world (got {})",
            v.len()
        ));
    }
    for (i, x) in v.iter().enumerate() {
        num(&format!("{field}[{i}]"), *x)?;
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// The rotation angle of a 2-D shape (`rpy`/`quat` are 3-D only).
pub fn angle2(
    angle: Option<f64>,
    rpy: &Option<Vec<f64>>,
    quat: &Option<Vec<f64>>,
) -> Result<f64, String> {
    if rpy.is_some() || quat.is_some() {
        return Err("`rpy` and `quat` are for 3-D worlds; use `angle` (radians) in 2-D".into());
    }
    num("angle", angle.unwrap_or(0.0))
}

/// The rotation matrix of a 3-D shape from `rpy` or `quat` (identity when neither).
pub fn rot3(
    angle: Option<f64>,
    rpy: &Option<Vec<f64>>,
    quat: &Option<Vec<f64>>,
) -> Result<[[f64; 3]; 3], String> {
    if angle.is_some() {
        return Err("`angle` is for 2-D worlds; use `rpy` or `quat` in 3-D".into());
    }
    match (rpy, quat) {
        (Some(_), Some(_)) => Err("give either `rpy` or `quat`, not both".into()),
        (Some(r), None) => {
            let r = vecn::<3>("rpy", r)?;
            Ok(la::rpy_matrix(r[0], r[1], r[2]))
        }
        (None, Some(q)) => {
            if q.len() != 4 {
                return Err(format!(
                    "quat must have 4 numbers [w, x, y, z] (got {})",
                    q.len()
                ));
            }
            let q = vecn::<4>("quat", q)?;
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (n - 1.0).abs() > 1e-3 {
                return Err(format!(
                    "quat must be a unit quaternion [w, x, y, z] (its norm is {n})"
                ));
            }
            Ok(la::quat_matrix(q.map(|v| v / n)))
        }
        (None, None) => Ok(la::identity()),
    }
}

fn dim_only(shape: &str, dim: usize, alt: &str) -> String {
    format!("shape \"{shape}\" is only for {dim}-D worlds{alt}")
}

impl Build<2> for Solid2 {
    type Rotation = f64;

    fn rotation(
        angle: Option<f64>,
        rpy: &Option<Vec<f64>>,
        quat: &Option<Vec<f64>>,
    ) -> Result<f64, String> {
        angle2(angle, rpy, quat)
    }

    fn axes(angle: f64) -> [[f64; 2]; 2] {
        columns(la::rot2(angle))
    }

    fn ball(center: [f64; 2], radius: f64) -> Result<Self, String> {
        Solid2::ball(center, radius)
    }

    fn cuboid(center: [f64; 2], half: [f64; 2], angle: f64) -> Result<Self, String> {
        Solid2::cuboid(center, half, angle)
    }

    fn capsule(
        center: [f64; 2],
        half_height: f64,
        radius: f64,
        angle: f64,
    ) -> Result<Self, String> {
        Solid2::capsule(center, half_height, radius, angle)
    }

    fn quadric(
        center: [f64; 2],
        semi_axes: [f64; 2],
        angle: f64,
    ) -> Result<(Self, [[f64; 2]; 2]), String> {
        with_matrix(Solid2::ellipse(center, semi_axes, angle)?, "ellipse")
    }

    fn own(spec: &ShapeSpec, _dir: &Path) -> Result<Built<2, Self>, String> {
        match spec {
            ShapeSpec::Polygon(p) => {
                let (vertices, center) = points::<2>("vertices", &p.vertices, &p.center)?;
                Ok(Built {
                    solid: Solid2::polygon(vertices)?,
                    center,
                    exact: None,
                    cuboid: None,
                })
            }
            ShapeSpec::Ellipsoid(_) => Err(dim_only("ellipsoid", 3, "; use \"ellipse\" in 2-D")),
            ShapeSpec::Polyhedron(_) => Err(dim_only("polyhedron", 3, "; use \"polygon\" in 2-D")),
            ShapeSpec::Mesh(_) => Err(dim_only("mesh", 3, "; use \"polygon\" in 2-D")),
            other => Err(format!("internal: shape \"{}\" not built", other.keyword())),
        }
    }
}

impl Build<3> for Solid3 {
    type Rotation = [[f64; 3]; 3];

    fn rotation(
        angle: Option<f64>,
        rpy: &Option<Vec<f64>>,
        quat: &Option<Vec<f64>>,
    ) -> Result<[[f64; 3]; 3], String> {
        rot3(angle, rpy, quat)
    }

    fn axes(rot: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
        columns(rot)
    }

    fn ball(center: [f64; 3], radius: f64) -> Result<Self, String> {
        Solid3::ball(center, radius)
    }

    fn cuboid(center: [f64; 3], half: [f64; 3], rot: [[f64; 3]; 3]) -> Result<Self, String> {
        Solid3::cuboid(center, half, rot)
    }

    fn capsule(
        center: [f64; 3],
        half_height: f64,
        radius: f64,
        rot: [[f64; 3]; 3],
    ) -> Result<Self, String> {
        Solid3::capsule(center, half_height, radius, rot)
    }

    fn quadric(
        center: [f64; 3],
        semi_axes: [f64; 3],
        rot: [[f64; 3]; 3],
    ) -> Result<(Self, [[f64; 3]; 3]), String> {
        with_matrix(Solid3::ellipsoid(center, semi_axes, rot)?, "ellipsoid")
    }

    fn own(spec: &ShapeSpec, dir: &Path) -> Result<Built<3, Self>, String> {
        match spec {
            ShapeSpec::Polyhedron(p) => {
                let (points, center) = points::<3>("points", &p.points, &p.center)?;
                Ok(Built {
                    solid: Solid3::polyhedron(&points)?,
                    center,
                    exact: None,
                    cuboid: None,
                })
            }
            ShapeSpec::Mesh(m) => mesh(m, dir),
            ShapeSpec::Polygon(_) => Err(dim_only(
                "polygon",
                2,
                "; use \"polyhedron\" or \"mesh\" in 3-D",
            )),
            ShapeSpec::Ellipse(_) => Err(dim_only("ellipse", 2, "; use \"ellipsoid\" in 3-D")),
            other => Err(format!("internal: shape \"{}\" not built", other.keyword())),
        }
    }
}

fn mesh(m: &MeshSpec, dir: &Path) -> Result<Built<3, Solid3>, String> {
    let scale = match &m.scale {
        None => [1.0; 3],
        Some(Scale::Uniform(s)) => [num("scale", *s)?; 3],
        Some(Scale::PerAxis(v)) => vecn::<3>("scale", v)?,
    };
    for s in scale {
        if !(s > 0.0) {
            return Err(format!("scale must be > 0 (got {s})"));
        }
    }
    let translation = m
        .translation
        .as_ref()
        .map(|t| vecn::<3>("translation", t))
        .transpose()?
        .unwrap_or([0.0; 3]);
    let rot = rot3(None, &m.rpy, &m.quat)?;
    let center = m
        .center
        .as_ref()
        .map(|c| vecn::<3>("center", c))
        .transpose()?;
    let file = dir.join(&m.file);
    let ext = file
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "obj" && ext != "stl" {
        return Err(format!(
            "mesh file {} must be an .obj or .stl file",
            file.display()
        ));
    }
    let bytes = std::fs::read(&file).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            format!("mesh file {} not found", file.display())
        } else {
            format!("cannot read mesh file {}: {e}", file.display())
        }
    })?;
    let (vertices, triangles) = mesh_triangles(&bytes, &file, &|p: &Path| {
        Ok(std::fs::read(p).unwrap_or_default())
    })?;
    let vertices: Vec<[f64; 3]> = vertices
        .iter()
        .map(|v| {
            let local = [0, 1, 2].map(|k| v[k] * scale[k]);
            la::add(&la::mat_vec(&rot, &local), &translation)
        })
        .collect();
    let solid = Solid3::mesh(&vertices, &triangles)
        .map_err(|e| format!("mesh file {}: {e}", file.display()))?;
    Ok(Built {
        solid,
        center,
        exact: None,
        cuboid: None,
    })
}

/// A triangle mesh: vertices, and triangles as indices into them.
pub type Triangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The vertices and triangles of a mesh file's bytes (OBJ or STL, by `file`'s extension;
/// `read` fetches the files an OBJ refers to, e.g. its `.mtl`). Every part of the file, in
/// its own coordinates. A malformed file is an error naming `file`, never a panic (the
/// parser is run under `catch_unwind`: mesh-loader is not ours).
pub fn mesh_triangles(
    bytes: &[u8],
    file: &Path,
    read: &(dyn Fn(&Path) -> std::io::Result<Vec<u8>> + std::panic::RefUnwindSafe),
) -> Result<Triangles, String> {
    let loaded = std::panic::catch_unwind(|| {
        mesh_loader::Loader::default().load_from_slice_with_reader(bytes, file, read)
    });
    let scene = match loaded {
        Ok(Ok(scene)) => scene,
        Ok(Err(e)) => return Err(format!("cannot parse mesh file {}: {e}", file.display())),
        Err(_) => return Err(format!("cannot parse mesh file {}", file.display())),
    };
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for part in &scene.meshes {
        let base = vertices.len() as u32;
        vertices.extend(part.vertices.iter().map(|v| v.map(f64::from)));
        triangles.extend(part.faces.iter().map(|f| f.map(|i| i.saturating_add(base))));
    }
    if let Some(i) = vertices
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(format!(
            "mesh file {}: vertex {i} is not finite",
            file.display()
        ));
    }
    if let Some(t) = triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= vertices.len()))
    {
        return Err(format!(
            "mesh file {}: triangle {t} refers to a vertex that does not exist",
            file.display()
        ));
    }
    if triangles.is_empty() {
        return Err(format!("mesh file {} has no triangles", file.display()));
    }
    Ok((vertices, triangles))
}

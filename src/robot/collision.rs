//! Link collision shapes (parry3d-f64), posed by forward kinematics, and distance queries
//! between the arm and world shapes and between the arm's own links.
//!
//! Frames: a part's pose is `base_from_link · link_from_geom`, base frame, metres. URDF
//! cylinders and capsules run along the geometry frame's z axis (parry's along y: a fixed
//! quarter turn about x is folded in). Meshes become their convex hull or a triangle mesh.
//! Self-collision skips pairs of parts on the same link or on a parent and its child.

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;

use super::{Arm, Geometry};

/// How meshes become shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshMode {
    /// The convex hull of the vertices (fast, conservative).
    ConvexHull,
    /// The triangle mesh itself.
    TriMesh,
}

/// Why a link's collision shape cannot be built; one line naming the mesh file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// The mesh file cannot be read.
    #[error("cannot read mesh {}: {error}", path.display())]
    Read {
        /// The mesh file.
        path: PathBuf,
        /// The operating system's reason.
        error: String,
    },
    /// The mesh file cannot be parsed (the world files' mesh reader's message, which names
    /// the file).
    #[error("{0}")]
    Mesh(String),
    /// The scaled vertices are not finite.
    #[error("mesh {} has no usable triangles", path.display())]
    NoTriangles {
        /// The mesh file.
        path: PathBuf,
    },
    /// The vertices span no volume.
    #[error("mesh {}: degenerate convex hull", path.display())]
    DegenerateHull {
        /// The mesh file.
        path: PathBuf,
    },
    /// parry refuses the triangles as a triangle mesh.
    #[error("mesh {}: {reason}", path.display())]
    TriMesh {
        /// The mesh file.
        path: PathBuf,
        /// parry's reason.
        reason: String,
    },
    /// One of the link's meshes failed ([`ArmCollision::new`]).
    #[error("link \"{link}\": {error}")]
    Link {
        /// The link's name.
        link: String,
        /// Why its mesh failed.
        error: Box<CollisionError>,
    },
}

/// One collision part.
#[derive(Clone)]
pub struct Part {
    /// The link it belongs to.
    pub link: usize,
    /// The shape's pose in the link frame (parry's axis convention folded in).
    pub link_from_shape: Isometry3<f64>,
    /// The shape.
    pub shape: SharedShape,
}

/// The arm's collision model.
#[derive(Clone)]
pub struct ArmCollision {
    /// Every part.
    pub parts: Vec<Part>,
    /// Pairs of parts checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
}

/// nalgebra isometry → parry pose.
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

fn load_mesh(path: &Path, scale: [f64; 3], mode: MeshMode) -> Result<SharedShape, CollisionError> {
    let bytes = std::fs::read(path).map_err(|e| CollisionError::Read {
        path: path.to_path_buf(),
        error: e.to_string(),
    })?;
    mesh_shape(&bytes, path, scale, mode)
}

/// A link's collision shape from a mesh file's bytes (`path` names it and gives the format
/// by its extension): its convex hull or its triangles, scaled.
pub fn mesh_shape(
    bytes: &[u8],
    path: &Path,
    scale: [f64; 3],
    mode: MeshMode,
) -> Result<SharedShape, CollisionError> {
    let (vertices, tri) =
        crate::world::build::mesh_triangles(bytes, path, &|p: &Path| std::fs::read(p))
            .map_err(CollisionError::Mesh)?;
    let v: Vec<Vector> = vertices
        .iter()
        .map(|p| Vector::new(p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]))
        .collect();
    let path = path.to_path_buf();
    if v.iter().any(|p| !p.is_finite()) {
        return Err(CollisionError::NoTriangles { path });
    }
    match mode {
        MeshMode::ConvexHull => {
            SharedShape::convex_hull(&v).ok_or(CollisionError::DegenerateHull { path })
        }
        MeshMode::TriMesh => SharedShape::trimesh(v, tri).map_err(|e| CollisionError::TriMesh {
            path,
            reason: format!("{e:?}"),
        }),
    }
}

impl ArmCollision {
    /// Build the parts of every link (meshes loaded now).
    pub fn new(arm: &Arm, mode: MeshMode) -> Result<Self, CollisionError> {
        let quarter = Isometry3::rotation(nalgebra::Vector3::x() * std::f64::consts::FRAC_PI_2);
        let mut parts = Vec::new();
        for (li, l) in arm.links.iter().enumerate() {
            for g in &l.collision {
                let (shape, fix) = match &g.geometry {
                    Geometry::Cuboid { half_extents: h } => {
                        (SharedShape::cuboid(h.x, h.y, h.z), false)
                    }
                    Geometry::Sphere { radius } => (SharedShape::ball(*radius), false),
                    Geometry::Cylinder { radius, length } => {
                        (SharedShape::cylinder(0.5 * length, *radius), true)
                    }
                    Geometry::Capsule { radius, length } => {
                        (SharedShape::capsule_z(0.5 * length, *radius), false)
                    }
                    Geometry::Mesh { path, scale } => (
                        load_mesh(path, [scale.x, scale.y, scale.z], mode).map_err(|e| {
                            CollisionError::Link {
                                link: l.name.clone(),
                                error: Box::new(e),
                            }
                        })?,
                        false,
                    ),
                };
                let link_from_shape = if fix {
                    g.link_from_geom * quarter
                } else {
                    g.link_from_geom
                };
                parts.push(Part {
                    link: li,
                    link_from_shape,
                    shape,
                });
            }
        }
        let adjacent = |a: usize, b: usize| {
            a == b || arm.links[a].parent == Some(b) || arm.links[b].parent == Some(a)
        };
        let mut self_pairs = Vec::new();
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                if !adjacent(parts[i].link, parts[j].link) {
                    self_pairs.push((i, j));
                }
            }
        }
        Ok(ArmCollision { parts, self_pairs })
    }

    /// The base-frame pose of every part, from [`Arm::forward`]'s frames.
    pub fn poses(&self, frames: &[Isometry3<f64>]) -> Vec<Pose> {
        self.parts
            .iter()
            .map(|p| to_pose(&(frames[p.link] * p.link_from_shape)))
            .collect()
    }

    /// Smallest distance from the arm to a shape at `pose` (base frame), m; `0` when they
    /// touch or overlap. `+∞` for an arm without collision geometry.
    pub fn distance_to(&self, poses: &[Pose], pose: &Pose, shape: &SharedShape) -> f64 {
        self.parts
            .iter()
            .zip(poses)
            .map(|(p, q)| {
                query::distance(q, p.shape.as_ref(), pose, shape.as_ref())
                    .map(|d| d.distance)
                    .unwrap_or(f64::NAN)
            })
            .fold(f64::INFINITY, crate::linalg::nan_min)
    }

    /// Smallest distance between non-adjacent links, m (`+∞` without pairs).
    pub fn self_distance(&self, poses: &[Pose]) -> f64 {
        self.self_pairs
            .iter()
            .map(|&(i, j)| {
                query::distance(
                    &poses[i],
                    self.parts[i].shape.as_ref(),
                    &poses[j],
                    self.parts[j].shape.as_ref(),
                )
                .map(|d| d.distance)
                .unwrap_or(f64::NAN)
            })
            .fold(f64::INFINITY, crate::linalg::nan_min)
    }
}

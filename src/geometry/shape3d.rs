//! Spatial true shapes: [`Solid3`], the [`Shape`] of parry3d shapes (ball, cuboid, capsule,
//! convex polyhedron, closed triangle mesh) and the analytic ellipsoid, with its
//! constructors, parry3d's side of the queries and its pictures.
//!
//! Signed distances are exact Euclidean distances: parry's projection with `solid = false`
//! for convex shapes; for meshes parry's projection on the (consistently outward-oriented,
//! closed) triangle mesh with its pseudo-normal inside test; the closed-form closest point
//! for ellipsoids.

// `!(a < b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{
    Ball, Capsule, ConvexPolyhedron, Cuboid, SharedShape, TriMesh, TriMeshFlags,
};

use super::Surface;
use super::la;
use super::shapes::{Patch, Plane, Solid as _, param_grid};
use super::solid::{Dim, Faceted, Kind, Round, Shape, Space, positive};
use super::surface::{ClosedSurface, closed_surface, crease_points, surface_props};

/// A spatial true shape in the world frame. Build one with the constructors, which validate
/// their input and explain what is wrong in a one-line `Err`.
pub type Solid3 = Shape<3>;

/// parry3d's side of a spatial shape.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per shape, never in bulk
pub enum Parry3 {
    /// A convex parry shape and its pose.
    Convex(Pose, SharedShape),
    /// A closed, outward-oriented triangle mesh, signed by parry's pseudo-normal test.
    Mesh(TriMesh),
}

fn v3(p: &[f64; 3]) -> Vector {
    Vector::new(p[0], p[1], p[2])
}

fn pose(center: &[f64; 3], rot: &[[f64; 3]; 3]) -> Pose {
    let q = la::matrix_quat(rot);
    Pose::from_parts(v3(center), Rotation::from_xyzw(q[1], q[2], q[3], q[0]))
}

/// A closed triangle surface as a faceted shape.
fn faceted(
    tris: Vec<[[f64; 3]; 3]>,
    planes: Vec<Plane<3>>,
    vertices: Vec<[f64; 3]>,
    centroid: [f64; 3],
    convex: bool,
) -> Faceted<3> {
    Faceted {
        creases: crease_points(&tris),
        facets: tris,
        planes,
        vertices,
        centroid,
        convex,
    }
}

impl Shape<3> {
    /// A box with half side lengths `half` (> 0) along the columns of `rot`.
    pub fn cuboid(center: [f64; 3], half: [f64; 3], rot: [[f64; 3]; 3]) -> Result<Self, String> {
        for (k, h) in half.iter().enumerate() {
            positive(&format!("half_extents[{k}]"), *h)?;
        }
        let corner = |s: [f64; 3]| {
            la::add(
                &center,
                &la::mat_vec(&rot, &[s[0] * half[0], s[1] * half[1], s[2] * half[2]]),
            )
        };
        let mut tris = Vec::with_capacity(12);
        // each face: fixed axis k at sign s; the other two axes in right-handed order
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            for s in [-1.0, 1.0] {
                let p = |a: f64, b: f64| {
                    let mut v = [0.0; 3];
                    v[k] = s;
                    v[i] = a;
                    v[j] = b;
                    corner(v)
                };
                let (p00, p10, p11, p01) = (p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0));
                if s > 0.0 {
                    tris.push([p00, p10, p11]);
                    tris.push([p00, p11, p01]);
                } else {
                    tris.push([p00, p11, p10]);
                    tris.push([p00, p01, p11]);
                }
            }
        }
        let vertices = (0..8)
            .map(|m| corner([0, 1, 2].map(|b| if m >> b & 1 == 1 { 1.0 } else { -1.0 })))
            .collect();
        let (planes, _, _) = surface_props(&tris);
        Ok(Shape {
            kind: Kind::Faceted(faceted(tris, planes, vertices, center, true)),
            parry: Some(Parry3::Convex(
                pose(&center, &rot),
                SharedShape::new(Cuboid::new(v3(&half))),
            )),
        })
    }

    /// A capsule: the points within `radius` (> 0) of the segment `±half_height` (≥ 0) along
    /// the local y axis (the second column of `rot`).
    pub fn capsule(
        center: [f64; 3],
        half_height: f64,
        radius: f64,
        rot: [[f64; 3]; 3],
    ) -> Result<Self, String> {
        Shape::capsule_with(center, half_height, radius, rot, || {
            Parry3::Convex(
                pose(&center, &rot),
                SharedShape::new(Capsule::new_y(half_height, radius)),
            )
        })
    }

    /// The convex hull of `points` (at least 4, not coplanar).
    pub fn polyhedron(points: &[[f64; 3]]) -> Result<Self, String> {
        if points.len() < 4 {
            return Err(format!(
                "a polyhedron needs at least 4 points (got {})",
                points.len()
            ));
        }
        // degeneracy: farthest point, line, plane
        let p0 = points[0];
        let far = |f: &dyn Fn(&[f64; 3]) -> f64| {
            points
                .iter()
                .copied()
                .map(|p| (f(&p), p))
                .fold((-1.0, p0), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (d1, p1) = far(&|p| la::dist(p, &p0));
        if d1 <= 0.0 {
            return Err("degenerate: all points coincide".into());
        }
        let axis = la::unit(&la::sub(&p1, &p0));
        let (d2, p2) = far(&|p| la::norm(&la::cross3(&axis, &la::sub(p, &p0))));
        if d2 <= 1e-9 * d1 {
            return Err("degenerate: the points are collinear".into());
        }
        let n = la::unit(&la::cross3(&la::sub(&p1, &p0), &la::sub(&p2, &p0)));
        let (d3, _) = far(&|p| la::dot(&n, &la::sub(p, &p0)).abs());
        if d3 <= 1e-9 * d1 {
            return Err("degenerate: the points are coplanar (zero volume)".into());
        }
        let pts: Vec<Vector> = points.iter().map(v3).collect();
        // parry's hull is trusted only behind a panic guard (degenerate inputs are screened
        // above; this keeps any other surprise an error, never a crash)
        let (verts, idx) =
            std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&pts))
                .map_err(|_| "degenerate: no convex hull".to_string())?
                .map_err(|e| format!("degenerate: no convex hull ({e:?})"))?;
        let verts3: Vec<[f64; 3]> = verts.iter().map(|v| [v.x, v.y, v.z]).collect();
        let mut tris: Vec<[[f64; 3]; 3]> = idx
            .iter()
            .map(|t| {
                [
                    verts3[t[0] as usize],
                    verts3[t[1] as usize],
                    verts3[t[2] as usize],
                ]
            })
            .collect();
        let (_, _, vol) = surface_props(&tris);
        if vol < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
        }
        let (planes, centroid, _) = surface_props(&tris);
        let hull = std::panic::catch_unwind(|| ConvexPolyhedron::from_convex_mesh(verts, &idx))
            .ok()
            .flatten()
            .ok_or_else(|| "degenerate: parry rejects the convex hull".to_string())?;
        Ok(Shape {
            kind: Kind::Faceted(faceted(tris, planes, verts3, centroid, true)),
            parry: Some(Parry3::Convex(Pose::IDENTITY, SharedShape::new(hull))),
        })
    }

    /// A closed triangle mesh (world-frame vertices and triangle indices). It must be a
    /// closed, consistently oriented surface with non-zero volume; inside-out meshes are
    /// flipped. Exactly coincident vertices are merged first (STL files repeat them).
    pub fn mesh(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Self, String> {
        let ClosedSurface {
            verts,
            idx,
            tris,
            planes,
            centroid,
            convex,
        } = closed_surface(vertices, triangles)?;
        let pv: Vec<Vector> = verts.iter().map(v3).collect();
        let mesh =
            std::panic::catch_unwind(move || TriMesh::with_flags(pv, idx, TriMeshFlags::ORIENTED))
                .map_err(|_| "parry rejects the mesh".to_string())?
                .map_err(|e| format!("parry rejects the mesh: {e:?}"))?;
        Ok(Shape {
            kind: Kind::Faceted(faceted(tris, planes, verts, centroid, convex)),
            parry: Some(Parry3::Mesh(mesh)),
        })
    }
}

impl Space<3> for Dim<3> {
    type Parry = Parry3;

    fn ball(center: &[f64; 3], radius: f64) -> Parry3 {
        Parry3::Convex(
            pose(center, &la::identity()),
            SharedShape::new(Ball::new(radius)),
        )
    }

    fn signed_distance(p: &Parry3, q: &[f64; 3]) -> f64 {
        match p {
            Parry3::Convex(pose, shape) => shape.distance_to_point(pose, v3(q), false),
            Parry3::Mesh(m) => {
                let proj = m.project_local_point(v3(q), false);
                let d = (proj.point - v3(q)).length();
                if proj.is_inside { -d } else { d }
            }
        }
    }

    fn ray_boundary(p: &Parry3, origin: &[f64; 3], dir: &[f64; 3], max_t: f64) -> Option<f64> {
        let ray = Ray::new(v3(origin), v3(dir));
        match p {
            Parry3::Convex(pose, shape) => shape.cast_ray(pose, &ray, max_t, false),
            Parry3::Mesh(m) => m.cast_local_ray(&ray, max_t, false),
        }
    }

    fn distance(a: &Parry3, b: &Parry3) -> Option<f64> {
        let (Parry3::Convex(p1, s1), Parry3::Convex(p2, s2)) = (a, b) else {
            return None;
        };
        parry3d_f64::query::distance(p1, &*s1.0, p2, &*s2.0)
            .ok()
            .map(|d| d.distance)
    }

    /// Balls and ellipsoids: one piece, `s = (θ, φ)`. Capsules: the cylinder (piece 0,
    /// `s = (φ, y)`) and the two caps (pieces 1 and 2, `s = (θ, φ)` about the local y axis).
    fn round_patches(r: &Round<3>) -> Vec<Patch<3>> {
        use std::f64::consts::{FRAC_PI_2, PI, TAU};
        match r {
            Round::Ball { .. } | Round::Ellipsoid(_) => param_grid(0, [0.0, 0.0], [PI, TAU], 8, 16),
            Round::Capsule { half_height, .. } => {
                let mut out = param_grid(1, [0.0, 0.0], [FRAC_PI_2, TAU], 4, 16);
                out.extend(param_grid(2, [FRAC_PI_2, 0.0], [PI, TAU], 4, 16));
                if *half_height > 0.0 {
                    out.extend(param_grid(
                        0,
                        [0.0, -half_height],
                        [TAU, *half_height],
                        16,
                        4,
                    ));
                }
                out
            }
        }
    }

    fn round_point(r: &Round<3>, map: u8, s: [f64; 2]) -> [f64; 3] {
        let (st, ct) = s[0].sin_cos();
        let (sp, cp) = s[1].sin_cos();
        match r {
            Round::Ball { center, radius } => la::axpy(center, *radius, &[st * cp, st * sp, ct]),
            Round::Ellipsoid(e) => {
                let a = e.semi_axes;
                e.to_world(&[a[0] * st * cp, a[1] * st * sp, a[2] * ct])
            }
            Round::Capsule {
                center,
                rot,
                half_height,
                radius,
            } => {
                let local = match map {
                    // cylinder: s = (φ, y)
                    0 => [radius * ct, s[1], radius * st],
                    // caps about the local y axis: s = (θ, φ)
                    1 => [
                        radius * st * cp,
                        half_height + radius * ct,
                        radius * st * sp,
                    ],
                    _ => [
                        radius * st * cp,
                        -half_height + radius * ct,
                        radius * st * sp,
                    ],
                };
                la::add(center, &la::mat_vec(rot, &local))
            }
        }
    }

    fn round_lipschitz(r: &Round<3>, map: u8) -> [f64; 2] {
        match r {
            Round::Ball { radius, .. } => [*radius, *radius],
            Round::Ellipsoid(e) => {
                let m = e.semi_axes.iter().cloned().fold(0.0, f64::max);
                [m, m]
            }
            Round::Capsule { radius, .. } => {
                if map == 0 {
                    [*radius, 1.0]
                } else {
                    [*radius, *radius]
                }
            }
        }
    }

    /// Faceted shapes give their own triangles; curved ones a latitude–longitude grid of
    /// 24 × 48 boundary points cast from the centroid (they are convex).
    fn surface(shape: &Solid3) -> Option<Surface> {
        if let Kind::Faceted(f) = &shape.kind {
            let vertices: Vec<[f64; 3]> = f.facets.iter().flatten().copied().collect();
            let triangles = (0..f.facets.len() as u32)
                .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
                .collect();
            return Some(Surface {
                vertices,
                triangles,
            });
        }
        let c = shape.centroid();
        let (lo, hi) = shape.aabb();
        let reach = la::norm(&la::sub(&hi, &lo)) * 2.0;
        let (nt, np) = (24usize, 48usize);
        let mut vertices = Vec::with_capacity((nt + 1) * np);
        for i in 0..=nt {
            let th = std::f64::consts::PI * i as f64 / nt as f64;
            for j in 0..np {
                let ph = std::f64::consts::TAU * j as f64 / np as f64;
                let u = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                let t = shape.ray_boundary(&c, &u, reach)?;
                vertices.push(la::add(&c, &la::scale(&u, t)));
            }
        }
        let mut triangles = Vec::with_capacity(2 * nt * np);
        let at = |i: usize, j: usize| (i * np + j % np) as u32;
        for i in 0..nt {
            for j in 0..np {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        Some(Surface {
            vertices,
            triangles,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TrueShape;

    fn octahedron(r: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v = vec![
            [r, 0.0, 0.0],
            [-r, 0.0, 0.0],
            [0.0, r, 0.0],
            [0.0, -r, 0.0],
            [0.0, 0.0, r],
            [0.0, 0.0, -r],
        ];
        let t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        (v, t)
    }

    #[test]
    fn mesh_signed_distance_and_rays() {
        let (v, t) = octahedron(1.0);
        let m = Solid3::mesh(&v, &t).unwrap();
        assert!(m.is_convex());
        let s = 1.0 / 3f64.sqrt();
        assert!((m.signed_distance(&[0.0; 3]) + s).abs() < 1e-12);
        assert!((m.signed_distance(&[2.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        let tt = m.ray_boundary(&[0.0; 3], &[1.0, 0.0, 0.0], 10.0).unwrap();
        assert!((tt - 1.0).abs() < 1e-12);
        // inside-out input is flipped
        let flipped: Vec<[u32; 3]> = t.iter().map(|x| [x[0], x[2], x[1]]).collect();
        let m2 = Solid3::mesh(&v, &flipped).unwrap();
        assert!(m2.signed_distance(&[0.1, 0.1, 0.1]) < 0.0);
        // open mesh
        assert!(
            Solid3::mesh(&v, &t[..7])
                .unwrap_err()
                .contains("not closed")
        );
    }

    #[test]
    fn convex_shapes_signed_distance() {
        let b = Solid3::cuboid(
            [1.0, 0.0, 0.0],
            [1.0, 2.0, 3.0],
            la::rpy_matrix(0.0, 0.0, 0.5),
        )
        .unwrap();
        assert!((b.signed_distance(&[1.0, 0.0, 0.0]) + 1.0).abs() < 1e-12);
        let c = Solid3::capsule([0.0; 3], 1.0, 0.5, la::identity()).unwrap();
        assert!((c.signed_distance(&[0.0, 2.0, 0.0]) - 0.5).abs() < 1e-12);
        assert!((c.signed_distance(&[0.0, 0.0, 0.0]) + 0.5).abs() < 1e-12);
        let p = Solid3::polyhedron(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            .unwrap();
        assert!(p.signed_distance(&[0.1, 0.1, 0.1]) < 0.0);
        assert!(
            Solid3::polyhedron(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
                .unwrap_err()
                .contains("coplanar")
        );
    }
}

//! Planar true shapes: parry2d shapes (ball, cuboid, capsule, convex polygon, closed
//! polyline for non-convex polygons) and the analytic ellipse, as one [`Solid2`].
//!
//! Signed distances are exact Euclidean distances: parry's projection with `solid = false`
//! for convex shapes (negative inside), parry's polyline distance with a winding-number sign
//! for non-convex polygons, and the closed-form closest point for ellipses.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Ball, Capsule, ConvexPolygon, Cuboid, Polyline, SharedShape};

use super::TrueShape;
use super::la;
use super::quadric::Ellipsoid;
use super::shapes::{Patch, Plane, Solid, param_grid, polygon_contains};

/// A planar true shape in the world frame. Build one with the constructors, which validate
/// their input and explain what is wrong in a one-line `Err`.
#[derive(Clone, Debug)]
pub struct Solid2 {
    kind: Kind,
    /// The parry shape and its pose, for convex shapes parry handles.
    parry: Option<(Pose, SharedShape)>,
}

#[derive(Clone, Debug)]
enum Kind {
    Ball {
        center: [f64; 2],
        radius: f64,
    },
    Cuboid {
        center: [f64; 2],
        corners: [[f64; 2]; 4],
    },
    Capsule {
        center: [f64; 2],
        rot: [[f64; 2]; 2],
        half_height: f64,
        radius: f64,
    },
    Polygon {
        vertices: Vec<[f64; 2]>,
        convex: bool,
        line: Polyline,
    },
    Ellipse(Ellipsoid<2>),
}

/// The largest polygon accepted (the self-intersection test is quadratic).
pub const MAX_POLYGON_VERTICES: usize = 4096;

fn v2(p: &[f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} must be > 0 (got {v})"))
    }
}

impl Solid2 {
    /// A disk. `radius > 0`.
    pub fn ball(center: [f64; 2], radius: f64) -> Result<Self, String> {
        positive("radius", radius)?;
        Ok(Solid2 {
            kind: Kind::Ball { center, radius },
            parry: Some((
                Pose::new(v2(&center), 0.0),
                SharedShape::new(Ball::new(radius)),
            )),
        })
    }

    /// A rectangle with half side lengths `half` (> 0), rotated by `angle` (CCW, radians).
    pub fn cuboid(center: [f64; 2], half: [f64; 2], angle: f64) -> Result<Self, String> {
        positive("half_extents[0]", half[0])?;
        positive("half_extents[1]", half[1])?;
        let rot = la::rot2(angle);
        let corners = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]].map(|s: [f64; 2]| {
            la::add(
                &center,
                &la::mat_vec(&rot, &[s[0] * half[0], s[1] * half[1]]),
            )
        });
        // counter-clockwise: (+,+) → (−,+) → (−,−) → (+,−)
        Ok(Solid2 {
            kind: Kind::Cuboid { center, corners },
            parry: Some((
                Pose::new(v2(&center), angle),
                SharedShape::new(Cuboid::new(v2(&half))),
            )),
        })
    }

    /// A capsule: the points within `radius` (> 0) of the segment `±half_height` (≥ 0) along
    /// the local y axis, rotated by `angle`.
    pub fn capsule(
        center: [f64; 2],
        half_height: f64,
        radius: f64,
        angle: f64,
    ) -> Result<Self, String> {
        positive("radius", radius)?;
        if half_height < 0.0 {
            return Err(format!("half_height must be >= 0 (got {half_height})"));
        }
        Ok(Solid2 {
            kind: Kind::Capsule {
                center,
                rot: la::rot2(angle),
                half_height,
                radius,
            },
            parry: Some((
                Pose::new(v2(&center), angle),
                SharedShape::new(Capsule::new_y(half_height, radius)),
            )),
        })
    }

    /// An ellipse with semi-axes `semi_axes` (> 0) rotated by `angle`.
    pub fn ellipse(center: [f64; 2], semi_axes: [f64; 2], angle: f64) -> Result<Self, String> {
        positive("semi_axes[0]", semi_axes[0])?;
        positive("semi_axes[1]", semi_axes[1])?;
        Ok(Solid2 {
            kind: Kind::Ellipse(Ellipsoid {
                center,
                rot: la::rot2(angle),
                semi_axes,
            }),
            parry: None,
        })
    }

    /// A simple polygon with counter-clockwise `vertices` (at least 3, no repeated points,
    /// non-zero area, no self-intersection).
    pub fn polygon(vertices: Vec<[f64; 2]>) -> Result<Self, String> {
        let n = vertices.len();
        if n < 3 {
            return Err(format!("a polygon needs at least 3 vertices (got {n})"));
        }
        if n > MAX_POLYGON_VERTICES {
            return Err(format!(
                "a polygon may have at most {MAX_POLYGON_VERTICES} vertices (got {n})"
            ));
        }
        let scale = vertices
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(1e-300);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for v in &vertices {
            for k in 0..2 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let diam = la::dist(&lo, &hi);
        for i in 0..n {
            let j = (i + 1) % n;
            if la::dist(&vertices[i], &vertices[j]) <= 1e-12 * scale {
                return Err(format!("degenerate: vertices {i} and {j} coincide"));
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                let (c, d) = (vertices[j], vertices[(j + 1) % n]);
                if segments_intersect(&a, &b, &c, &d) {
                    return Err(format!("self-intersecting: edges {i} and {j} cross"));
                }
            }
        }
        let area = signed_area(&vertices);
        if area.abs() <= 1e-12 * diam * diam {
            return Err("degenerate: the polygon has zero area (collinear vertices)".into());
        }
        // Adjacent edges folding back onto each other also self-intersect.
        for i in 0..n {
            let a = vertices[(i + n - 1) % n];
            let b = vertices[i];
            let c = vertices[(i + 1) % n];
            let (u, w) = (la::sub(&a, &b), la::sub(&c, &b));
            if la::cross2(&u, &w).abs() <= 1e-14 * la::norm(&u) * la::norm(&w)
                && la::dot(&u, &w) > 0.0
            {
                return Err(format!(
                    "self-intersecting: the edges at vertex {i} fold back"
                ));
            }
        }
        if area < 0.0 {
            return Err("vertices are listed clockwise; list them counter-clockwise".into());
        }
        let convex = (0..n).all(|i| {
            let a = vertices[i];
            let b = vertices[(i + 1) % n];
            let c = vertices[(i + 2) % n];
            la::cross2(&la::sub(&b, &a), &la::sub(&c, &b)) >= -1e-14 * diam * diam
        });
        let pts: Vec<Vector> = vertices.iter().map(v2).collect();
        let idx: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
        let line = Polyline::new(pts.clone(), Some(idx));
        let parry: Option<(Pose, SharedShape)> = if convex {
            // parry behind a panic guard; without it the polyline path below is used
            std::panic::catch_unwind(|| ConvexPolygon::from_convex_polyline(pts))
                .ok()
                .flatten()
                .map(|p| (Pose::IDENTITY, SharedShape::new(p)))
        } else {
            None
        };
        Ok(Solid2 {
            kind: Kind::Polygon {
                vertices,
                convex,
                line,
            },
            parry,
        })
    }

    /// The matrix of `β = (q − c)ᵀA(q − c) − 1` for an ellipse, `None` for other shapes.
    pub fn quadric(&self) -> Option<([f64; 2], [[f64; 2]; 2])> {
        match &self.kind {
            Kind::Ellipse(e) => Some((e.center, e.matrix())),
            _ => None,
        }
    }
}

/// The signed area of a polygon (positive for counter-clockwise vertices).
pub fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| la::cross2(&v[i], &v[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

fn orient(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2]) -> f64 {
    la::cross2(&la::sub(b, a), &la::sub(c, a))
}

/// Whether the closed segments `ab` and `cd` share a point.
fn segments_intersect(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2], d: &[f64; 2]) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: &[f64; 2], q: &[f64; 2], r: &[f64; 2], o: f64| {
        o == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

impl TrueShape<2> for Solid2 {
    fn signed_distance(&self, q: &[f64; 2]) -> f64 {
        if !q.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        match &self.kind {
            Kind::Ellipse(e) => e.signed_distance(q),
            Kind::Polygon { vertices, line, .. } if self.parry.is_none() => {
                let proj = line.project_local_point(v2(q), false);
                let d = (proj.point - v2(q)).length();
                if polygon_contains(vertices, q) { -d } else { d }
            }
            _ => {
                let Some((pose, shape)) = self.parry.as_ref() else {
                    return f64::NAN; // unreachable: the other kinds carry a parry shape
                };
                shape.distance_to_point(pose, v2(q), false)
            }
        }
    }
}

impl Solid<2> for Solid2 {
    fn ray_boundary(&self, origin: &[f64; 2], dir: &[f64; 2], max_t: f64) -> Option<f64> {
        let ray = Ray::new(v2(origin), v2(dir));
        match &self.kind {
            Kind::Ellipse(e) => e.ray_params(origin, dir).into_iter().find(|&t| t <= max_t),
            Kind::Polygon { line, .. } if self.parry.is_none() => {
                line.cast_local_ray(&ray, max_t, false)
            }
            _ => {
                let (pose, shape) = self.parry.as_ref()?;
                shape.cast_ray(pose, &ray, max_t, false)
            }
        }
    }

    fn aabb(&self) -> ([f64; 2], [f64; 2]) {
        let from_points = |pts: &[[f64; 2]], pad: f64| {
            let mut lo = [f64::INFINITY; 2];
            let mut hi = [f64::NEG_INFINITY; 2];
            for p in pts {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k] - pad);
                    hi[k] = hi[k].max(p[k] + pad);
                }
            }
            (lo, hi)
        };
        match &self.kind {
            Kind::Ball { center, radius } => from_points(&[*center], *radius),
            Kind::Cuboid { corners, .. } => from_points(corners, 0.0),
            Kind::Capsule {
                center,
                rot,
                half_height,
                radius,
            } => {
                let a = la::add(center, &la::mat_vec(rot, &[0.0, *half_height]));
                let b = la::sub(center, &la::mat_vec(rot, &[0.0, *half_height]));
                from_points(&[a, b], *radius)
            }
            Kind::Polygon { vertices, .. } => from_points(vertices, 0.0),
            Kind::Ellipse(e) => {
                let ext: [f64; 2] = std::array::from_fn(|i| {
                    (0..2)
                        .map(|k| (e.rot[i][k] * e.semi_axes[k]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                });
                (la::sub(&e.center, &ext), la::add(&e.center, &ext))
            }
        }
    }

    fn is_convex(&self) -> bool {
        match &self.kind {
            Kind::Polygon { convex, .. } => *convex,
            _ => true,
        }
    }

    fn centroid(&self) -> [f64; 2] {
        match &self.kind {
            Kind::Ball { center, .. }
            | Kind::Cuboid { center, .. }
            | Kind::Capsule { center, .. } => *center,
            Kind::Ellipse(e) => e.center,
            Kind::Polygon { vertices: v, .. } => {
                let n = v.len();
                let a = signed_area(v);
                let mut c = [0.0; 2];
                for i in 0..n {
                    let (p, q) = (v[i], v[(i + 1) % n]);
                    let w = la::cross2(&p, &q);
                    c[0] += (p[0] + q[0]) * w;
                    c[1] += (p[1] + q[1]) * w;
                }
                la::scale(&c, 1.0 / (6.0 * a))
            }
        }
    }

    fn face_planes(&self) -> Option<Vec<Plane<2>>> {
        let edges = |v: &[[f64; 2]]| {
            let n = v.len();
            (0..n)
                .map(|i| {
                    let d = la::sub(&v[(i + 1) % n], &v[i]);
                    let normal = la::unit(&[d[1], -d[0]]);
                    Plane {
                        normal,
                        offset: la::dot(&normal, &v[i]),
                    }
                })
                .collect()
        };
        match &self.kind {
            Kind::Cuboid { corners, .. } => Some(edges(corners)),
            Kind::Polygon { vertices, .. } => Some(edges(vertices)),
            _ => None,
        }
    }

    fn corners(&self) -> Vec<[f64; 2]> {
        match &self.kind {
            Kind::Cuboid { corners, .. } => corners.to_vec(),
            Kind::Polygon { vertices, .. } => vertices.clone(),
            _ => vec![],
        }
    }

    fn boundary_patches(&self) -> Vec<Patch<2>> {
        use std::f64::consts::{PI, TAU};
        let segs = |v: &[[f64; 2]]| {
            let n = v.len();
            (0..n)
                .map(|i| Patch::Flat([v[i], v[(i + 1) % n]]))
                .collect::<Vec<_>>()
        };
        match &self.kind {
            Kind::Ball { .. } | Kind::Ellipse(_) => param_grid(0, [0.0, 0.0], [TAU, 0.0], 32, 1),
            Kind::Cuboid { corners, .. } => segs(corners),
            Kind::Polygon { vertices, .. } => segs(vertices),
            Kind::Capsule {
                center,
                rot,
                half_height,
                radius,
            } => {
                let mut out = param_grid(0, [0.0, 0.0], [PI, 0.0], 16, 1);
                out.extend(param_grid(1, [PI, 0.0], [TAU, 0.0], 16, 1));
                if *half_height > 0.0 {
                    let p = |x: f64, y: f64| la::add(center, &la::mat_vec(rot, &[x, y]));
                    let (h, r) = (*half_height, *radius);
                    out.push(Patch::Flat([p(r, -h), p(r, h)]));
                    out.push(Patch::Flat([p(-r, h), p(-r, -h)]));
                }
                out
            }
        }
    }

    fn param_point(&self, map: u8, s: [f64; 2]) -> [f64; 2] {
        let (sn, cs) = s[0].sin_cos();
        match &self.kind {
            Kind::Ball { center, radius } => la::axpy(center, *radius, &[cs, sn]),
            Kind::Ellipse(e) => e.to_world(&[e.semi_axes[0] * cs, e.semi_axes[1] * sn]),
            Kind::Capsule {
                center,
                rot,
                half_height,
                radius,
            } => {
                let y = if map == 0 {
                    *half_height
                } else {
                    -*half_height
                };
                la::add(center, &la::mat_vec(rot, &[radius * cs, y + radius * sn]))
            }
            _ => [f64::NAN; 2],
        }
    }

    fn param_lipschitz(&self, _map: u8) -> [f64; 2] {
        match &self.kind {
            Kind::Ball { radius, .. } | Kind::Capsule { radius, .. } => [*radius, 0.0],
            Kind::Ellipse(e) => [e.semi_axes[0].max(e.semi_axes[1]), 0.0],
            _ => [0.0, 0.0],
        }
    }

    fn exact_distance(&self, other: &Self) -> Option<f64> {
        let (p1, s1) = self.parry.as_ref()?;
        let (p2, s2) = other.parry.as_ref()?;
        parry2d_f64::query::distance(p1, &*s1.0, p2, &*s2.0)
            .ok()
            .map(|d| d.distance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distances_are_euclidean() {
        let b = Solid2::cuboid([1.0, 0.0], [2.0, 1.0], 0.0).unwrap();
        assert!((b.signed_distance(&[1.0, 0.0]) + 1.0).abs() < 1e-12);
        assert!((b.signed_distance(&[4.0, 0.0]) - 1.0).abs() < 1e-12);
        let sq = Solid2::polygon(vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]).unwrap();
        assert!(sq.is_convex());
        assert!((sq.signed_distance(&[1.0, 0.5]) + 0.5).abs() < 1e-12);
        let l = Solid2::polygon(vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ])
        .unwrap();
        assert!(!l.is_convex());
        assert!((l.signed_distance(&[0.5, 0.5]) + 0.5).abs() < 1e-12);
        assert!((l.signed_distance(&[1.5, 1.5]) - 0.5).abs() < 1e-12);
        let t = l.ray_boundary(&[0.5, 0.5], &[1.0, 0.0], 10.0).unwrap();
        assert!((t - 1.5).abs() < 1e-12);
    }

    #[test]
    fn bad_polygons_are_named() {
        let cw = Solid2::polygon(vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        assert!(cw.unwrap_err().contains("counter-clockwise"));
        let flat = Solid2::polygon(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]);
        assert!(flat.unwrap_err().contains("zero area"));
        let bow = Solid2::polygon(vec![[0.0, 0.0], [3.0, 2.0], [3.0, 0.0], [0.0, 1.0]]);
        assert!(bow.unwrap_err().contains("self-intersecting"));
    }
}

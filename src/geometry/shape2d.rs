//! Planar true shapes: [`Solid2`], the [`Shape`] of parry2d shapes (ball, cuboid, capsule,
//! convex polygon, closed polyline for non-convex polygons) and the analytic ellipse, with
//! its constructors and parry2d's side of the queries.
//!
//! Signed distances are exact Euclidean distances: parry's projection with `solid = false`
//! for convex shapes (negative inside), parry's polyline distance with a winding-number sign
//! for non-convex polygons, and the closed-form closest point for ellipses.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Ball, Capsule, ConvexPolygon, Cuboid, Polyline, SharedShape};

use super::la;
use super::shapes::{Patch, Plane, param_grid, polygon_contains};
use super::solid::{Dim, Faceted, Kind, Round, Shape, Space, bounds, positive};

/// A planar true shape in the world frame. Build one with the constructors, which validate
/// their input and explain what is wrong in a one-line `Err`.
pub type Solid2 = Shape<2>;

/// parry2d's side of a planar shape.
#[derive(Clone, Debug)]
pub enum Parry2 {
    /// A convex parry shape and its pose.
    Convex(Pose, SharedShape),
    /// A polygon parry does not hold as convex: its closed polyline, and its vertices for
    /// the winding-number sign.
    Polyline(Polyline, Vec<[f64; 2]>),
}

/// The largest polygon accepted (the self-intersection test is quadratic).
pub const MAX_POLYGON_VERTICES: usize = 4096;

fn v2(p: &[f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

/// The edges of a closed polygon, `v[i] → v[i+1]`.
fn edges(v: &[[f64; 2]]) -> Vec<[[f64; 2]; 2]> {
    let n = v.len();
    (0..n).map(|i| [v[i], v[(i + 1) % n]]).collect()
}

/// The supporting line of every edge of a counter-clockwise polygon, normals outward.
pub(crate) fn edge_planes(v: &[[f64; 2]]) -> Vec<Plane<2>> {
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
}

/// A polygon (counter-clockwise `vertices`) as a faceted shape.
fn faceted(vertices: Vec<[f64; 2]>, centroid: [f64; 2], convex: bool) -> Faceted<2> {
    Faceted {
        facets: edges(&vertices),
        planes: edge_planes(&vertices),
        vertices,
        creases: vec![],
        centroid,
        convex,
    }
}

impl Shape<2> {
    /// A rectangle with half side lengths `half` (> 0), rotated by `angle` (CCW, radians).
    pub fn cuboid(center: [f64; 2], half: [f64; 2], angle: f64) -> Result<Self, String> {
        for (k, h) in half.iter().enumerate() {
            positive(&format!("half_extents[{k}]"), *h)?;
        }
        let rot = la::rot2(angle);
        // counter-clockwise: (+,+) → (−,+) → (−,−) → (+,−)
        let corners = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]].map(|s: [f64; 2]| {
            la::add(
                &center,
                &la::mat_vec(&rot, &[s[0] * half[0], s[1] * half[1]]),
            )
        });
        Ok(Shape {
            kind: Kind::Faceted(faceted(corners.to_vec(), center, true)),
            parry: Some(Parry2::Convex(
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
        Shape::capsule_with(center, half_height, radius, la::rot2(angle), || {
            Parry2::Convex(
                Pose::new(v2(&center), angle),
                SharedShape::new(Capsule::new_y(half_height, radius)),
            )
        })
    }

    /// An ellipse with semi-axes `semi_axes` (> 0) rotated by `angle`.
    pub fn ellipse(center: [f64; 2], semi_axes: [f64; 2], angle: f64) -> Result<Self, String> {
        Shape::ellipsoid(center, semi_axes, la::rot2(angle))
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
        let (lo, hi) = bounds(&vertices, 0.0);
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
        let convex_hull = if convex {
            // parry behind a panic guard; without it the polyline below is used
            std::panic::catch_unwind(|| ConvexPolygon::from_convex_polyline(pts.clone()))
                .ok()
                .flatten()
        } else {
            None
        };
        let parry = match convex_hull {
            Some(p) => Parry2::Convex(Pose::IDENTITY, SharedShape::new(p)),
            None => {
                let idx: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
                Parry2::Polyline(Polyline::new(pts, Some(idx)), vertices.clone())
            }
        };
        let centroid = polygon_centroid(&vertices);
        Ok(Shape {
            kind: Kind::Faceted(faceted(vertices, centroid, convex)),
            parry: Some(parry),
        })
    }
}

/// The area centroid of a polygon with non-zero area.
fn polygon_centroid(v: &[[f64; 2]]) -> [f64; 2] {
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

impl Space<2> for Dim<2> {
    type Parry = Parry2;

    fn ball(center: &[f64; 2], radius: f64) -> Parry2 {
        Parry2::Convex(
            Pose::new(v2(center), 0.0),
            SharedShape::new(Ball::new(radius)),
        )
    }

    fn signed_distance(p: &Parry2, q: &[f64; 2]) -> f64 {
        match p {
            Parry2::Convex(pose, shape) => shape.distance_to_point(pose, v2(q), false),
            Parry2::Polyline(line, vertices) => {
                let proj = line.project_local_point(v2(q), false);
                let d = (proj.point - v2(q)).length();
                if polygon_contains(vertices, q) { -d } else { d }
            }
        }
    }

    fn ray_boundary(p: &Parry2, origin: &[f64; 2], dir: &[f64; 2], max_t: f64) -> Option<f64> {
        let ray = Ray::new(v2(origin), v2(dir));
        match p {
            Parry2::Convex(pose, shape) => shape.cast_ray(pose, &ray, max_t, false),
            Parry2::Polyline(line, _) => line.cast_local_ray(&ray, max_t, false),
        }
    }

    fn distance(a: &Parry2, b: &Parry2) -> Option<f64> {
        let (Parry2::Convex(p1, s1), Parry2::Convex(p2, s2)) = (a, b) else {
            return None;
        };
        parry2d_f64::query::distance(p1, &*s1.0, p2, &*s2.0)
            .ok()
            .map(|d| d.distance)
    }

    /// Circles and ellipses: one piece, the angle. Capsules: the two half circles (pieces 0
    /// and 1), and the two sides as segments.
    fn round_patches(r: &Round<2>) -> Vec<Patch<2>> {
        use std::f64::consts::{PI, TAU};
        match r {
            Round::Ball { .. } | Round::Ellipsoid(_) => {
                param_grid(0, [0.0, 0.0], [TAU, 0.0], 32, 1)
            }
            Round::Capsule {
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

    fn round_point(r: &Round<2>, map: u8, s: [f64; 2]) -> [f64; 2] {
        let (sn, cs) = s[0].sin_cos();
        match r {
            Round::Ball { center, radius } => la::axpy(center, *radius, &[cs, sn]),
            Round::Ellipsoid(e) => e.to_world(&[e.semi_axes[0] * cs, e.semi_axes[1] * sn]),
            Round::Capsule {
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
        }
    }

    fn round_lipschitz(r: &Round<2>, _map: u8) -> [f64; 2] {
        match r {
            Round::Ball { radius, .. } | Round::Capsule { radius, .. } => [*radius, 0.0],
            Round::Ellipsoid(e) => [e.semi_axes[0].max(e.semi_axes[1]), 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TrueShape;
    use crate::geometry::shapes::Solid;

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

//! Closed triangle surfaces: validation (closed, consistently oriented, non-flat), outward
//! orientation, supporting planes, centroid, convexity and creases.

// `!(a > b)` is deliberate throughout: a NaN must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::collections::HashMap;

use super::la;
use super::shapes::Plane;

/// Supporting planes, centroid and volume of a closed triangle surface (any orientation;
/// the volume is signed, positive for outward orientation).
pub(crate) fn surface_props(tris: &[[[f64; 3]; 3]]) -> (Vec<Plane<3>>, [f64; 3], f64) {
    let mut vol = 0.0;
    let mut c = [0.0; 3];
    let mut planes = Vec::with_capacity(tris.len());
    for t in tris {
        let n = la::cross3(&la::sub(&t[1], &t[0]), &la::sub(&t[2], &t[0]));
        let v6 = la::dot(&t[0], &la::cross3(&t[1], &t[2]));
        vol += v6 / 6.0;
        for k in 0..3 {
            c[k] += v6 / 6.0 * (t[0][k] + t[1][k] + t[2][k]) / 4.0;
        }
        let len = la::norm(&n);
        if len > 0.0 {
            let normal = la::scale(&n, 1.0 / len);
            planes.push(Plane {
                normal,
                offset: la::dot(&normal, &t[0]),
            });
        }
    }
    (planes, la::scale(&c, 1.0 / vol), vol)
}

/// Interior points along every crease of a triangle surface (an edge whose two triangles are
/// not coplanar), a few per edge depending on its length.
pub(crate) fn crease_points(tris: &[[[f64; 3]; 3]]) -> Vec<[f64; 3]> {
    let key = |p: &[f64; 3]| p.map(|x| (x + 0.0).to_bits());
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in tris {
        for p in t {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let step = la::dist(&lo, &hi) / 100.0;
    type Edge = ([u64; 3], [u64; 3]);
    type Seen = ([f64; 3], [f64; 3], [f64; 3]); // normal and endpoints of the first triangle
    let mut normals: HashMap<Edge, Seen> = HashMap::new();
    let mut out = Vec::new();
    for t in tris {
        let n = la::cross3(&la::sub(&t[1], &t[0]), &la::sub(&t[2], &t[0]));
        let len = la::norm(&n);
        if !(len > 0.0) {
            continue;
        }
        let n = la::scale(&n, 1.0 / len);
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let (ka, kb) = (key(&a), key(&b));
            let k = if ka <= kb { (ka, kb) } else { (kb, ka) };
            match normals.remove(&k) {
                None => {
                    normals.insert(k, (n, a, b));
                }
                Some((m, a, b)) => {
                    if la::dot(&n, &m) < 1.0 - 1e-12 {
                        let parts = ((la::dist(&a, &b) / step).ceil() as usize).clamp(2, 32);
                        for i in 1..parts {
                            let s = i as f64 / parts as f64;
                            out.push(std::array::from_fn(|k| a[k] + s * (b[k] - a[k])));
                        }
                    }
                }
            }
        }
    }
    out
}

/// A validated closed surface, oriented outwards.
pub(crate) struct ClosedSurface {
    /// Vertices, exact duplicates merged.
    pub verts: Vec<[f64; 3]>,
    /// Triangles as indices into `verts`, outward (counter-clockwise seen from outside).
    pub idx: Vec<[u32; 3]>,
    /// Triangles as points.
    pub tris: Vec<[[f64; 3]; 3]>,
    /// Supporting planes of the non-degenerate triangles.
    pub planes: Vec<Plane<3>>,
    /// Volume centroid.
    pub centroid: [f64; 3],
    /// Whether every edge is convex.
    pub convex: bool,
}

/// Validate a triangle mesh as a closed, consistently oriented surface with non-zero volume;
/// inside-out input is flipped. Exactly coincident vertices are merged first (STL files
/// repeat them) and collapsed triangles dropped.
pub(crate) fn closed_surface(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> Result<ClosedSurface, String> {
    if triangles.len() < 4 {
        return Err(format!(
            "a closed mesh needs at least 4 triangles (got {})",
            triangles.len()
        ));
    }
    let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut remap = Vec::with_capacity(vertices.len());
    for v in vertices {
        if !v.iter().all(|x| x.is_finite() && x.abs() <= 1e9) {
            return Err("the mesh has a non-finite vertex or one beyond 1e9".into());
        }
        let key = v.map(|x| (x + 0.0).to_bits());
        let id = *ids.entry(key).or_insert_with(|| {
            verts.push(*v);
            verts.len() as u32 - 1
        });
        remap.push(id);
    }
    let mut idx = Vec::with_capacity(triangles.len());
    for (k, t) in triangles.iter().enumerate() {
        if t.iter().any(|&i| i as usize >= remap.len()) {
            return Err(format!("triangle {k} refers to a missing vertex"));
        }
        let t = t.map(|i| remap[i as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue; // collapsed triangle: no area, not part of the surface
        }
        idx.push(t);
    }
    // closed and consistently oriented: every directed edge once, with its reverse
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &idx {
        for e in 0..3 {
            *edges.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        if count > 1 {
            return Err(format!(
                "the mesh is not a consistently oriented closed surface (edge {a}-{b} is used \
                     {count} times in the same direction)"
            ));
        }
        if !edges.contains_key(&(b, a)) {
            return Err(format!(
                "the mesh is not closed (the edge between vertices {a} and {b} has one triangle)"
            ));
        }
    }
    let mut tris: Vec<[[f64; 3]; 3]> = idx.iter().map(|t| t.map(|i| verts[i as usize])).collect();
    let (_, _, vol) = surface_props(&tris);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in &verts {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let diam = la::dist(&lo, &hi);
    if !(vol.abs() > 1e-9 * diam.powi(3)) {
        return Err("degenerate: the mesh is flat (zero volume)".into());
    }
    if vol < 0.0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
        for t in &mut idx {
            t.swap(1, 2);
        }
    }
    let (planes, centroid, _) = surface_props(&tris);
    let tol = 1e-9 * diam;
    // A closed surface is convex when every edge is: the far vertex of each neighbouring
    // triangle lies on the inner side of the triangle's plane (O(F), not O(F·V)).
    let mut opposite: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * idx.len());
    for t in &idx {
        for e in 0..3 {
            opposite.insert((t[e], t[(e + 1) % 3]), t[(e + 2) % 3]);
        }
    }
    let convex = idx.iter().all(|t| {
        let [a, b, c] = t.map(|i| verts[i as usize]);
        let n = la::cross3(&la::sub(&b, &a), &la::sub(&c, &a));
        let len = la::norm(&n);
        if !(len > 0.0) {
            return true;
        }
        (0..3).all(|e| match opposite.get(&(t[(e + 1) % 3], t[e])) {
            Some(&o) => la::dot(&n, &la::sub(&verts[o as usize], &a)) / len <= tol,
            None => true,
        })
    });
    Ok(ClosedSurface {
        verts,
        idx,
        tris,
        planes,
        centroid,
        convex,
    })
}

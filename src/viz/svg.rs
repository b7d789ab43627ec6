//! A planar world as an SVG picture: level sets of φ, the true obstacle boundaries, the
//! fitted star envelopes (dashed), the critical points found by the census, and simulated
//! trajectories.
//!
//! Every curve is a level set computed by marching squares on a grid, so the picture shows
//! exactly what the functions say: the true boundaries are the zero set of the true shapes'
//! signed distance, the envelopes the zero sets of their `β`.

use std::fmt::Write;

use crate::certify::Tuned;
use crate::nav::NavigationFunction;
use crate::world::World;

/// What to draw besides the world and φ.
#[derive(Clone, Debug, Default)]
pub struct Picture {
    /// Trajectories (positions) to draw.
    pub trajectories: Vec<Vec<[f64; 2]>>,
    /// Grid resolution per side for the level sets.
    pub grid: usize,
    /// Picture side in pixels.
    pub size: f64,
}

/// Marching squares: the segments of `{f = level}` on a regular grid of values `v[j][i]` at
/// `x = x0 + i·dx`, `y = y0 + j·dy`. Values that are NaN leave their cells out.
pub fn level_segments(
    v: &[Vec<f64>],
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    level: f64,
) -> Vec<([f64; 2], [f64; 2])> {
    let mut out = Vec::new();
    let ny = v.len();
    if ny < 2 {
        return out;
    }
    let nx = v[0].len();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            // corners counter-clockwise from bottom-left
            let c = [
                (x0 + i as f64 * dx, y0 + j as f64 * dy, v[j][i] - level),
                (
                    x0 + (i + 1) as f64 * dx,
                    y0 + j as f64 * dy,
                    v[j][i + 1] - level,
                ),
                (
                    x0 + (i + 1) as f64 * dx,
                    y0 + (j + 1) as f64 * dy,
                    v[j + 1][i + 1] - level,
                ),
                (
                    x0 + i as f64 * dx,
                    y0 + (j + 1) as f64 * dy,
                    v[j + 1][i] - level,
                ),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            let mut pts = Vec::with_capacity(4);
            for e in 0..4 {
                let (a, b) = (c[e], c[(e + 1) % 4]);
                if (a.2 < 0.0) != (b.2 < 0.0) {
                    let t = a.2 / (a.2 - b.2);
                    pts.push([a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)]);
                }
            }
            match pts.len() {
                2 => out.push((pts[0], pts[1])),
                4 => {
                    out.push((pts[0], pts[1]));
                    out.push((pts[2], pts[3]));
                }
                _ => {}
            }
        }
    }
    out
}

fn color(level: f64) -> String {
    // from deep blue (goal) to warm red (boundaries)
    let t = level.clamp(0.0, 1.0);
    let r = (40.0 + 200.0 * t) as u8;
    let g = (90.0 + 80.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8;
    let b = (220.0 - 180.0 * t) as u8;
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Render a planar world and its tuned navigation function as SVG.
pub fn world_svg(w: &World<2>, t: &Tuned<2>, pic: &Picture) -> String {
    let grid = pic.grid.max(40);
    let size = if pic.size > 0.0 { pic.size } else { 800.0 };
    let (lo, hi) = (t.region.lo, t.region.hi);
    let pad = 0.03 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let (x0, y0) = (lo[0] - pad, lo[1] - pad);
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 2.0 * pad;
    let scale = size / span;
    let px = |p: [f64; 2]| ((p[0] - x0) * scale, size - (p[1] - y0) * scale);
    let d = span / (grid - 1) as f64;
    let sample = |f: &dyn Fn([f64; 2]) -> f64| -> Vec<Vec<f64>> {
        (0..grid)
            .map(|j| {
                (0..grid)
                    .map(|i| f([x0 + i as f64 * d, y0 + j as f64 * d]))
                    .collect()
            })
            .collect()
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{h}" viewBox="0 0 {size} {h}" font-family="sans-serif">"#,
        h = size + 66.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#fbfbf8"/>"##);
    let path = |s: &mut String, segs: &[([f64; 2], [f64; 2])], style: &str| {
        if segs.is_empty() {
            return;
        }
        let mut dstr = String::with_capacity(segs.len() * 28);
        for (a, b) in segs {
            let (ax, ay) = px(*a);
            let (bx, by) = px(*b);
            let _ = write!(dstr, "M{ax:.1} {ay:.1}L{bx:.1} {by:.1}");
        }
        let _ = writeln!(s, r#"<path d="{dstr}" {style}/>"#);
    };
    // Level sets of φ.
    let phi = sample(&|q| {
        if t.nav.is_free(&q) {
            t.nav.value(&q)
        } else {
            f64::NAN
        }
    });
    let levels = [
        0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99,
    ];
    for l in levels {
        let segs = level_segments(&phi, x0, y0, d, d, l);
        path(
            &mut s,
            &segs,
            &format!(r#"stroke="{}" stroke-width="1.1" fill="none""#, color(l)),
        );
    }
    // Fitted envelopes (dashed) and true boundaries (solid).
    for b in std::iter::once(&w.workspace).chain(&w.obstacles) {
        let env = sample(&|q| b.implicit.beta(&q));
        let segs = level_segments(&env, x0, y0, d, d, 0.0);
        path(
            &mut s,
            &segs,
            r##"stroke="#555" stroke-width="1" stroke-dasharray="4 3" fill="none""##,
        );
        let tru = sample(&|q| b.truth.signed_distance(&q));
        let segs = level_segments(&tru, x0, y0, d, d, 0.0);
        path(
            &mut s,
            &segs,
            r##"stroke="#111" stroke-width="2.2" fill="none""##,
        );
    }
    // Trajectories.
    for tr in &pic.trajectories {
        if tr.len() < 2 {
            continue;
        }
        let mut dstr = String::new();
        for (i, p) in tr.iter().enumerate() {
            let (x, y) = px(*p);
            let _ = write!(dstr, "{}{x:.1} {y:.1}", if i == 0 { "M" } else { "L" });
        }
        let _ = writeln!(
            s,
            r##"<path d="{dstr}" stroke="#0a8f5a" stroke-width="1.3" fill="none" opacity="0.8"/>"##
        );
        let (x, y) = px(tr[0]);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="#0a8f5a"/>"##
        );
    }
    // Critical points.
    for p in &t.census.critical_points {
        let (x, y) = px(p.q);
        if p.destination {
            let _ = writeln!(
                s,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="7" fill="#1f4fd1" stroke="white" stroke-width="2"/>"##
            );
        } else {
            let fill = match p.index {
                0 => "#d11f1f",
                1 => "#f0a500",
                _ => "#8a2be2",
            };
            let _ = writeln!(
                s,
                r##"<rect x="{:.1}" y="{:.1}" width="9" height="9" fill="{fill}" stroke="white" stroke-width="1.5" transform="rotate(45 {x:.1} {y:.1})"/>"##,
                x - 4.5,
                y - 4.5
            );
        }
    }
    let counts = t.census.counts();
    let _ = writeln!(
        s,
        r##"<text x="12" y="{:.0}" font-size="14" fill="#222">{}: {} form, k = {}{}, {}; critical points by index {:?}</text><text x="12" y="{:.0}" font-size="12" fill="#222">gains kp = {:.3e}, kd = {:.3}</text>"##,
        size + 20.0,
        w.name,
        t.nav.form().name(),
        t.nav.k(),
        t.nav
            .lambda()
            .map(|l| format!(", λ = {l:.0e}"))
            .unwrap_or_default(),
        if t.certified() {
            "certified"
        } else {
            "NOT certified"
        },
        counts,
        size + 38.0,
        t.kp,
        t.kd
    );
    let _ = writeln!(
        s,
        r##"<text x="12" y="{:.0}" font-size="11" fill="#555">solid: true shapes · dashed: fitted envelopes · thin lines: level sets of φ (blue 0.02 … red 0.99) · ● destination · ◆ saddles · green: runs from rest</text>"##,
        size + 56.0
    );
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marching_squares_finds_a_circle() {
        let n = 101;
        let v: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                (0..n)
                    .map(|i| {
                        let (x, y) = (-1.0 + 0.02 * i as f64, -1.0 + 0.02 * j as f64);
                        x * x + y * y
                    })
                    .collect()
            })
            .collect();
        let segs = level_segments(&v, -1.0, -1.0, 0.02, 0.02, 0.25);
        assert!(segs.len() > 50);
        for (a, b) in segs {
            for p in [a, b] {
                let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                assert!((r - 0.5).abs() < 2e-3, "{r}");
            }
        }
    }
}

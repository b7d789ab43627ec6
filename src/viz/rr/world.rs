//! A world and its certified navigation function in Rerun.
//!
//! Entities (under a root: none for a recording of one world, `{name}/` in the demo's). A
//! planar world is logged with 2-D archetypes, for a top-down 2-D view, and its subtrees
//! `world`, `runs` and `model` carry a static `Transform3D` mirroring `y`
//! ([`north_up`]) so that its north is up there; a 3-D world with 3-D
//! archetypes, `world` and `model` with `ViewCoordinates` (right-handed, `z` up):
//!
//! | path | archetype | what |
//! | --- | --- | --- |
//! | `world/workspace/true`, `world/obstacles/{name}/true` | `LineStrips2D` (2-D), `Mesh3D` (3-D obstacles) | the true shapes |
//! | `world/workspace/envelope`, `world/obstacles/{name}/envelope` | `LineStrips2D` (2-D), `LineStrips3D` (3-D) | the fitted star envelopes |
//! | `world/destination` | `Points2D` (2-D), `Points3D` (3-D) | the goal |
//! | `world/critical_points` | `Points2D` (2-D), `Points3D` (3-D) | the census's critical points, coloured by Morse index, labelled with φ |
//! | `phi3d/height` | `Mesh3D` | 2-D: φ as a colour-mapped height field (its own 3-D view) |
//! | `world/gradient` | `Arrows2D` | 2-D: the direction of `−∇φ` on a grid |
//! | `world/phi/slice` | `Mesh3D` | 3-D: φ on a horizontal plane, one height per step of the `slice` timeline |
//! | `world/report` | `TextDocument` | the certificate in words |
//! | `images/phi` | `Image` | 2-D: φ as an image, north up |
//! | `model/balls/{ball}`, `model/destination`, `model/critical_points` | as above | star worlds: the model sphere world `h_λ` maps onto |

use super::{
    RecordingStream, arrows, colormap, index_color, log_static, north_up, p3, points, strips,
};
use crate::certify::{CheckReport, Tuned};
use crate::nav::{Nav, NavigationFunction};
use crate::viz::svg::level_segments;
use crate::world::World;

/// How finely to draw a world.
#[derive(Clone, Copy, Debug)]
pub struct WorldScene {
    /// Grid points per side of the φ field (2-D) and of each slice (3-D).
    pub grid: usize,
    /// Arrows per side of the gradient field (2-D).
    pub arrows: usize,
    /// Slices of a 3-D world's φ.
    pub slices: usize,
    /// Height of φ = 1 in the height field, as a fraction of the world's size.
    pub height: f64,
}

impl Default for WorldScene {
    fn default() -> Self {
        WorldScene {
            grid: 120,
            arrows: 24,
            slices: 16,
            height: 0.25,
        }
    }
}

fn strip2(points: &[[f64; 2]]) -> Vec<[f32; 3]> {
    points
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, 0.0])
        .collect()
}

/// Marching squares of `f` on a `n × n` grid over `[lo, hi]`, as 2-point strips.
fn outline(
    f: &dyn Fn([f64; 2]) -> f64,
    lo: [f64; 2],
    hi: [f64; 2],
    n: usize,
) -> Vec<Vec<[f32; 3]>> {
    let (dx, dy) = (
        (hi[0] - lo[0]) / (n - 1) as f64,
        (hi[1] - lo[1]) / (n - 1) as f64,
    );
    let v: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| f([lo[0] + i as f64 * dx, lo[1] + j as f64 * dy]))
                .collect()
        })
        .collect();
    level_segments(&v, lo[0], lo[1], dx, dy, 0.0)
        .into_iter()
        .map(|(a, b)| strip2(&[a, b]))
        .collect()
}

/// Directions on the unit circle or a latitude–longitude net of the sphere.
fn envelope_strips<const D: usize>(
    c: [f64; D],
    r: &dyn Fn(&[f64; D]) -> f64,
) -> Vec<Vec<[f32; 3]>> {
    let point = |u: [f64; D]| {
        let rr = r(&u);
        p3(&std::array::from_fn::<f64, D, _>(|i| c[i] + rr * u[i]))
    };
    if D == 2 {
        let n = 240;
        let s: Vec<[f32; 3]> = (0..=n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                point(std::array::from_fn(
                    |i| if i == 0 { a.cos() } else { a.sin() },
                ))
            })
            .collect();
        return vec![s];
    }
    let mut out = Vec::new();
    let dir = |th: f64, ph: f64| -> [f64; D] {
        let v = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
        std::array::from_fn(|i| v[i])
    };
    for k in 1..12 {
        let th = std::f64::consts::PI * k as f64 / 12.0;
        out.push(
            (0..=96)
                .map(|j| point(dir(th, std::f64::consts::TAU * j as f64 / 96.0)))
                .collect(),
        );
    }
    for j in 0..12 {
        let ph = std::f64::consts::TAU * j as f64 / 12.0;
        out.push(
            (0..=48)
                .map(|k| point(dir(std::f64::consts::PI * k as f64 / 48.0, ph)))
                .collect(),
        );
    }
    out
}

fn gray(a: u8) -> rerun::datatypes::Rgba32 {
    rerun::datatypes::Rgba32::from_unmultiplied_rgba(90, 90, 90, a)
}

/// Log a world and its tuned function (see the module docs) under `root` (`""` for a
/// recording of one world, `"me570/"` for one of several).
pub fn log_world<const D: usize>(
    rec: &RecordingStream,
    root: &str,
    w: &World<D>,
    t: &Tuned<D>,
    scene: &WorldScene,
) {
    let prefix = &format!("{root}world");
    let size = log_shapes(rec, root, w, scene);
    log_critical_points(rec, prefix, &t.census.critical_points, size);
    let report = CheckReport::new(w, t, 0.0);
    log_static(
        rec,
        &format!("{prefix}/report"),
        &rerun::TextDocument::from_markdown(report_markdown(&report)),
    );
    if D == 2 {
        log_field_2d(rec, root, t, scene, size);
    } else {
        log_slices_3d(rec, prefix, t, scene);
    }
    if let Nav::Star(s) = &t.nav {
        log_model(rec, root, s, t, size);
    }
}

/// Log a world's true shapes, fitted envelopes and destination only (what a client knows
/// without the tuned function), 2-D archetypes for a planar world (see the module docs);
/// returns the world's size.
pub fn log_shapes<const D: usize>(
    rec: &RecordingStream,
    root: &str,
    w: &World<D>,
    scene: &WorldScene,
) -> f64 {
    let flat = D == 2;
    let prefix = &format!("{root}world");
    let region = crate::certify::region(w);
    if flat {
        north_up(rec, prefix);
    } else {
        log_static(rec, prefix, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP());
    }
    let (lo, hi) = (region.lo, region.hi);
    let size = (0..D).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    // Boundaries: the true shapes and the fitted envelopes.
    for (k, b) in std::iter::once(&w.workspace)
        .chain(&w.obstacles)
        .enumerate()
    {
        let base = if k == 0 {
            format!("{prefix}/workspace")
        } else {
            format!("{prefix}/obstacles/{}", entity_name(&b.name))
        };
        let c = b.implicit.center();
        let env = envelope_strips(c, &|u| b.implicit.radius(u));
        log_static(
            rec,
            &format!("{base}/envelope"),
            &strips(flat, env)
                .with_colors([rerun::Color::from_rgb(60, 110, 200)])
                .with_radius(rerun::components::Radius::new_ui_points(1.0)),
        );
        if D == 2 {
            let truth = &b.truth;
            let f = |q: [f64; 2]| truth.signed_distance(&std::array::from_fn(|i| q[i]));
            let (olo, ohi) = if k == 0 {
                (
                    [lo[0] - 0.02 * size, lo[1] - 0.02 * size],
                    [hi[0] + 0.02 * size, hi[1] + 0.02 * size],
                )
            } else {
                let r = (0..64)
                    .map(|j| {
                        let a = std::f64::consts::TAU * j as f64 / 64.0;
                        let u: [f64; D] =
                            std::array::from_fn(|i| if i == 0 { a.cos() } else { a.sin() });
                        b.implicit.radius(&u)
                    })
                    .fold(0.0, f64::max)
                    * 1.3;
                ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r])
            };
            let n = if k == 0 { 2 * scene.grid } else { scene.grid };
            log_static(
                rec,
                &format!("{base}/true"),
                &strips(flat, outline(&f, olo, ohi, n.max(16)))
                    .with_colors([rerun::Color::from_rgb(30, 30, 30)])
                    .with_radius(rerun::components::Radius::new_ui_points(1.5)),
            );
        } else if k > 0
            && let Some(s) = b.truth.surface()
        {
            let v: Vec<[f32; 3]> = s.vertices.iter().map(p3).collect();
            log_static(
                rec,
                &format!("{base}/true"),
                &rerun::Mesh3D::new(v)
                    .with_triangle_indices(s.triangles.clone())
                    .with_albedo_factor(gray(230)),
            );
        }
    }
    let (blue, r) = (rerun::Color::from_rgb(20, 60, 230), (0.012 * size) as f32);
    log_static(
        rec,
        &format!("{prefix}/destination"),
        &points(flat, [p3(&w.destination)])
            .with_colors([blue])
            .with_radius(r)
            .with_labels(["destination".to_string()], true),
    );
    size
}

/// A name usable as one entity-path part.
pub fn entity_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn log_critical_points<const D: usize>(
    rec: &RecordingStream,
    prefix: &str,
    cps: &[crate::nav::CriticalPoint<D>],
    size: f64,
) {
    if cps.is_empty() {
        return;
    }
    log_static(
        rec,
        &format!("{prefix}/critical_points"),
        &points(D == 2, cps.iter().map(|p| p3(&p.q)))
            .with_colors(cps.iter().map(|p| index_color(p.index)))
            .with_radius((0.01 * size) as f32)
            .with_labels(
                cps.iter().map(|p| {
                    if p.destination {
                        "minimum (destination)".to_string()
                    } else {
                        format!("index {}, φ = {:.4}", p.index, p.phi)
                    }
                }),
                false,
            ),
    );
}

/// The certificate as a short text.
pub fn report_markdown(r: &CheckReport) -> String {
    let mut s = format!(
        "# {}\n\n{}-D, {} obstacles: **{}**\n\n- form `{}`, k = {}, λ = {}\n- gains kp = {:.4}, kd = {:.4}\n- critical points by Morse index {:?}; Morse sum {} (χ = {})\n",
        r.name,
        r.dim,
        r.obstacles.len(),
        if r.certified {
            "certified navigation function"
        } else {
            "NOT certified"
        },
        r.form.name(),
        r.k,
        r.lambda.map_or("-".into(), |l| format!("{l:.0e}")),
        r.kp,
        r.kd,
        r.counts(),
        r.morse_sum,
        r.euler_characteristic
    );
    for v in &r.violations {
        s += &format!("- violation: {v}\n");
    }
    s
}

fn log_field_2d<const D: usize>(
    rec: &RecordingStream,
    root: &str,
    t: &Tuned<D>,
    scene: &WorldScene,
    size: f64,
) {
    let prefix = &format!("{root}world");
    let n = scene.grid.max(8);
    let (lo, hi) = (t.region.lo, t.region.hi);
    let at = |i: usize, j: usize| -> [f64; D] {
        std::array::from_fn(|k| {
            let s = if k == 0 { i } else { j } as f64 / (n - 1) as f64;
            lo[k] + s * (hi[k] - lo[k])
        })
    };
    let phi: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| {
                    let q = at(i, j);
                    if t.nav.is_free(&q) {
                        t.nav.value(&q)
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    // The height field: a vertex per grid point, two triangles per cell whose corners are
    // all free.
    let h = scene.height * size;
    let mut v = Vec::with_capacity(n * n);
    let mut colors = Vec::with_capacity(n * n);
    for (j, row) in phi.iter().enumerate() {
        for (i, &f) in row.iter().enumerate() {
            let q = at(i, j);
            let z = if f.is_finite() { f * h } else { h };
            v.push([q[0] as f32, q[1] as f32, z as f32]);
            let c = colormap(f);
            colors.push(rerun::Color::from_rgb(c[0], c[1], c[2]));
        }
    }
    let mut tris = Vec::new();
    let idx = |i: usize, j: usize| (j * n + i) as u32;
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let ok = [phi[j][i], phi[j][i + 1], phi[j + 1][i], phi[j + 1][i + 1]]
                .iter()
                .all(|f| f.is_finite());
            if ok {
                tris.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                tris.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
            }
        }
    }
    log_static(
        rec,
        &format!("{root}phi3d"),
        &rerun::ViewCoordinates::RIGHT_HAND_Z_UP(),
    );
    log_static(
        rec,
        &format!("{root}phi3d/height"),
        &rerun::Mesh3D::new(v)
            .with_triangle_indices(tris)
            .with_vertex_colors(colors),
    );
    // The same values as an image, north up.
    let mut px = Vec::with_capacity(n * n * 3);
    for row in phi.iter().rev() {
        for &f in row {
            let c = if f.is_finite() {
                colormap(f)
            } else {
                [55, 55, 55]
            };
            px.extend_from_slice(&c);
        }
    }
    log_static(
        rec,
        &format!("{root}images/phi"),
        &rerun::Image::from_rgb24(px, [n as u32, n as u32]),
    );
    // The gradient field: where the law pushes a robot at rest.
    let m = scene.arrows.max(4);
    let mut origins = Vec::new();
    let mut vecs = Vec::new();
    let mut acolors = Vec::new();
    let cell = size / m as f64;
    for j in 0..m {
        for i in 0..m {
            let q: [f64; D] = std::array::from_fn(|k| {
                let s = (if k == 0 { i } else { j } as f64 + 0.5) / m as f64;
                lo[k] + s * (hi[k] - lo[k])
            });
            if !t.nav.is_free(&q) {
                continue;
            }
            let (f, g) = t.nav.gradient(&q);
            let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(gn > 0.0 && gn.is_finite()) {
                continue;
            }
            origins.push(p3(&q));
            vecs.push([
                (-g[0] / gn * 0.7 * cell) as f32,
                (-g[1] / gn * 0.7 * cell) as f32,
                0.0,
            ]);
            let c = colormap(f);
            acolors.push(rerun::Color::from_rgb(c[0], c[1], c[2]));
        }
    }
    log_static(
        rec,
        &format!("{prefix}/gradient"),
        &arrows(true, origins, vecs)
            .with_colors(acolors)
            .with_radius((0.002 * size) as f32),
    );
}

fn log_slices_3d<const D: usize>(
    rec: &RecordingStream,
    prefix: &str,
    t: &Tuned<D>,
    scene: &WorldScene,
) {
    let n = (scene.grid / 2).max(8);
    let (lo, hi) = (t.region.lo, t.region.hi);
    let k = scene.slices.max(1);
    for s in 0..k {
        let z = lo[2] + (s as f64 + 0.5) / k as f64 * (hi[2] - lo[2]);
        let mut v = Vec::with_capacity(n * n);
        let mut colors = Vec::with_capacity(n * n);
        let mut free = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let q: [f64; D] = std::array::from_fn(|d| match d {
                    0 => lo[0] + i as f64 / (n - 1) as f64 * (hi[0] - lo[0]),
                    1 => lo[1] + j as f64 / (n - 1) as f64 * (hi[1] - lo[1]),
                    _ => z,
                });
                let ok = t.nav.is_free(&q);
                let f = if ok { t.nav.value(&q) } else { f64::NAN };
                free.push(ok);
                v.push(p3(&q));
                let c = colormap(f);
                colors.push(rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], 220));
            }
        }
        let idx = |i: usize, j: usize| (j * n + i) as u32;
        let mut tris = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                if [idx(i, j), idx(i + 1, j), idx(i, j + 1), idx(i + 1, j + 1)]
                    .iter()
                    .all(|&x| free[x as usize])
                {
                    tris.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                    tris.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
                }
            }
        }
        rec.set_time_sequence("slice", s as i64);
        super::log(
            rec,
            &format!("{prefix}/phi/slice"),
            &rerun::Mesh3D::new(v)
                .with_triangle_indices(tris)
                .with_vertex_colors(colors),
        );
    }
    rec.disable_timeline("slice");
}

/// The model sphere world of a star world, beside it: its balls, destination and the model
/// census's critical points.
fn log_model<const D: usize>(
    rec: &RecordingStream,
    root: &str,
    s: &crate::nav::StarWorld<D>,
    t: &Tuned<D>,
    size: f64,
) {
    let m = &s.model;
    let model = &format!("{root}model");
    let flat = D == 2;
    if flat {
        north_up(rec, model);
    } else {
        log_static(rec, model, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP());
    }
    let balls = std::iter::once((
        m.workspace_center,
        m.workspace_radius,
        "workspace".to_string(),
    ))
    .chain(
        m.centers
            .iter()
            .zip(&m.radii)
            .enumerate()
            .map(|(i, (c, r))| (*c, *r, format!("ball-{i}"))),
    );
    for (c, r, name) in balls {
        let ring = envelope_strips(c, &|_| r);
        log_static(
            rec,
            &format!("{model}/balls/{name}"),
            &strips(flat, ring).with_colors([rerun::Color::from_rgb(60, 60, 60)]),
        );
    }
    log_static(
        rec,
        &format!("{model}/destination"),
        &points(flat, [p3(&m.destination)])
            .with_colors([rerun::Color::from_rgb(20, 60, 230)])
            .with_radius((0.012 * size) as f32),
    );
    if let Some(mc) = &t.model_census {
        log_critical_points(rec, model, &mc.critical_points, size);
    }
}

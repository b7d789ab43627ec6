//! The arena's PNG plots, drawn with `plotters` (bitmap backend, the bundled DejaVu Sans):
//!
//! - [`success_png`]: the success rate of every planner in every world, with its Wilson 95 %
//!   interval as an error bar;
//! - [`time_png`]: box plots of the planning time of solved trials (log scale), one panel per
//!   world;
//! - [`map_png`]: one world (a 3-D world seen from above) with every trial's path, one colour
//!   per planner.
//!
//! Every function returns the PNG file's bytes.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{ArenaError, Trial, median_iqr, wilson};
use crate::world::World;

const FONT: &str = "sans-serif";

fn font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (assets/fonts/README.md); a failure would only
        // leave text undrawn, which the plots' tests would see.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../../assets/fonts/DejaVuSans.ttf"),
        );
    });
}

/// A planner's colour: the same in every plot.
pub fn colour(planner: &str, index: usize) -> RGBColor {
    match planner {
        "navfn" => RGBColor(31, 119, 180),
        "apf" => RGBColor(255, 127, 14),
        "rrt_connect" => RGBColor(44, 160, 44),
        "astar" => RGBColor(214, 39, 40),
        "prm" => RGBColor(148, 103, 189),
        _ => [
            RGBColor(140, 86, 75),
            RGBColor(227, 119, 194),
            RGBColor(127, 127, 127),
            RGBColor(188, 189, 34),
        ][index % 4],
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn err<E: std::fmt::Debug>(e: E) -> ArenaError {
    ArenaError::Drawing(format!("{e:?}"))
}

/// Draw into a `w` × `h` RGB image and encode it as PNG.
fn png(
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area) -> Result<(), ArenaError>,
) -> Result<Vec<u8>, ArenaError> {
    font();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(err)?;
        wr.write_image_data(&buf).map_err(err)?;
        wr.finish().map_err(err)?;
    }
    Ok(out)
}

fn distinct<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for x in it {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

/// A row of coloured swatches and names, centred at height `y` (in a smaller font when the
/// names would not fit the width).
fn legend(root: &Area, planners: &[&str], y: i32) -> Result<(), ArenaError> {
    let room = root.dim_in_pixel().0 as i32 - 16;
    let measure = |size: f64| {
        let style = TextStyle::from((FONT, size).into_font()).color(&BLACK);
        let widths: Vec<i32> = planners
            .iter()
            .map(|p| {
                root.estimate_text_size(p, &style)
                    .map_or((size / 2.0) as i32 * p.len() as i32, |(w, _)| w as i32)
            })
            .collect();
        (style, widths)
    };
    let mut size = 16.0;
    let (mut style, mut widths) = measure(size);
    while size > 9.0 && widths.iter().map(|w| w + 44).sum::<i32>() > room {
        size -= 1.0;
        (style, widths) = measure(size);
    }
    let total: i32 = widths.iter().map(|w| w + 44).sum();
    let mut x = ((root.dim_in_pixel().0 as i32 - total) / 2).max(0);
    for (i, p) in planners.iter().enumerate() {
        let c = colour(p, i);
        root.draw(&Rectangle::new([(x, y - 7), (x + 18, y + 7)], c.filled()))
            .map_err(err)?;
        root.draw(&Text::new(
            p.to_string(),
            (x + 24, y),
            style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
        x += widths[i] + 44;
    }
    Ok(())
}

fn title(root: &Area, text: &str) -> Result<(), ArenaError> {
    let style = TextStyle::from((FONT, 20).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(
        text.to_string(),
        (root.dim_in_pixel().0 as i32 / 2, 8),
        style,
    ))
    .map_err(err)
}

/// The success rate (solved / trials) of every planner in every world, grouped by world, with
/// Wilson's 95 % interval as the error bar.
pub fn success_png(rows: &[Trial]) -> Result<Vec<u8>, ArenaError> {
    let worlds = distinct(rows.iter().map(|r| r.world.as_str()));
    let planners = distinct(rows.iter().map(|r| r.planner.as_str()));
    let (nw, np) = (worlds.len().max(1), planners.len().max(1));
    let w = (140 * nw as u32 + 160).clamp(640, 1400);
    png(w, 520, |root| {
        title(
            root,
            "Success rate per planner and world (Wilson 95 % interval)",
        )?;
        legend(root, &planners, 46)?;
        let (_, body) = root.split_vertically(66);
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .margin_bottom(40)
            .x_label_area_size(10)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5f64..nw as f64 - 0.5, 0f64..1.05f64)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
            .x_labels(0)
            .y_labels(6)
            .y_desc("solved / trials")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let slot = 0.8 / np as f64;
        for (wi, wn) in worlds.iter().enumerate() {
            for (pi, pn) in planners.iter().enumerate() {
                let mine: Vec<&Trial> = rows
                    .iter()
                    .filter(|r| r.world == *wn && r.planner == *pn)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let k = mine.iter().filter(|r| r.solved).count();
                let n = mine.len();
                let rate = k as f64 / n as f64;
                let (lo, hi) = wilson(k, n);
                let x0 = wi as f64 - 0.4 + slot * pi as f64;
                let (a, b) = (x0 + 0.1 * slot, x0 + 0.9 * slot);
                let c = colour(pn, pi);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, 0.0), (b, rate)],
                        c.mix(0.85).filled(),
                    )))
                    .map_err(err)?;
                let xm = 0.5 * (a + b);
                let cap = 0.2 * slot;
                let bar = BLACK.stroke_width(2);
                chart
                    .draw_series([
                        PathElement::new(vec![(xm, lo), (xm, hi)], bar),
                        PathElement::new(vec![(xm - cap, lo), (xm + cap, lo)], bar),
                        PathElement::new(vec![(xm - cap, hi), (xm + cap, hi)], bar),
                    ])
                    .map_err(err)?;
            }
            // The world's name under its group.
            let (px, py) = chart.backend_coord(&(wi as f64, 0.0));
            let style = TextStyle::from((FONT, 15).into_font())
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            // backend_coord is in the image's pixels: draw on the root.
            root.draw(&Text::new(wn.to_string(), (px, py + 8), style))
                .map_err(err)?;
        }
        Ok(())
    })
}

/// Tukey's box: quartiles, whiskers to the most extreme values within 1.5 IQR, and the
/// values beyond them.
fn tukey(v: &[f64]) -> Option<([f64; 5], Vec<f64>)> {
    let (m, q1, q3) = median_iqr(v);
    if !m.is_finite() {
        return None;
    }
    let iqr = q3 - q1;
    let (lf, uf) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside = || {
        v.iter()
            .copied()
            .filter(|x| x.is_finite() && *x >= lf && *x <= uf)
    };
    let lo = inside().fold(f64::INFINITY, f64::min);
    let hi = inside().fold(f64::NEG_INFINITY, f64::max);
    let out = v
        .iter()
        .copied()
        .filter(|x| x.is_finite() && (*x < lf || *x > uf))
        .collect();
    Some(([lo, q1, m, q3, hi], out))
}

/// Box plots of the planning time of solved trials, one panel per world, planners side by
/// side in their colours, on one logarithmic time axis.
pub fn time_png(rows: &[Trial]) -> Result<Vec<u8>, ArenaError> {
    let worlds = distinct(rows.iter().map(|r| r.world.as_str()));
    let planners = distinct(rows.iter().map(|r| r.planner.as_str()));
    let times: Vec<f64> = rows
        .iter()
        .filter(|r| r.solved && r.time_s > 0.0 && r.time_s.is_finite())
        .map(|r| r.time_s)
        .collect();
    let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (
            10f64.powf(lo.log10().floor()),
            10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0)),
        )
    } else {
        (1e-4, 1.0)
    };
    let cols = worlds.len().clamp(1, 3);
    let nrows = worlds.len().div_ceil(cols).max(1);
    let (pw, ph) = (420u32, 330u32);
    png(pw * cols as u32, 70 + ph * nrows as u32, |root| {
        title(
            root,
            "Planning time of solved trials, s (log scale; box: quartiles, whiskers: 1.5 IQR)",
        )?;
        legend(root, &planners, 46)?;
        let (_, body) = root.split_vertically(70);
        let panels = body.split_evenly((nrows, cols));
        for (wn, area) in worlds.iter().zip(panels.iter()) {
            let mut chart = ChartBuilder::on(area)
                .caption(wn, (FONT, 17))
                .margin(10)
                .x_label_area_size(24)
                .y_label_area_size(52)
                .build_cartesian_2d(-0.5f64..planners.len() as f64 - 0.5, (lo..hi).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style((FONT, 13))
                .draw()
                .map_err(err)?;
            for (pi, pn) in planners.iter().enumerate() {
                let mine: Vec<&Trial> = rows
                    .iter()
                    .filter(|r| r.world == *wn && r.planner == *pn)
                    .collect();
                let v: Vec<f64> = mine
                    .iter()
                    .filter(|r| r.solved && r.time_s > 0.0)
                    .map(|r| r.time_s)
                    .collect();
                let c = colour(pn, pi);
                let x = pi as f64;
                let Some(([w0, q1, m, q3, w1], out)) = tukey(&v) else {
                    if !mine.is_empty() {
                        let (px, py) = chart.backend_coord(&(x, lo));
                        let style = TextStyle::from((FONT, 13).into_font())
                            .color(&c)
                            .pos(Pos::new(HPos::Center, VPos::Bottom));
                        root.draw(&Text::new("0 solved", (px, py - 4), style))
                            .map_err(err)?;
                    }
                    continue;
                };
                let h = 0.3;
                let line = c.stroke_width(2);
                chart
                    .draw_series([
                        Rectangle::new([(x - h, q1), (x + h, q3)], c.mix(0.3).filled()),
                        Rectangle::new([(x - h, q1), (x + h, q3)], line),
                    ])
                    .map_err(err)?;
                chart
                    .draw_series([
                        PathElement::new(vec![(x - h, m), (x + h, m)], BLACK.stroke_width(3)),
                        PathElement::new(vec![(x, q3), (x, w1)], line),
                        PathElement::new(vec![(x, q1), (x, w0)], line),
                        PathElement::new(vec![(x - h / 2.0, w1), (x + h / 2.0, w1)], line),
                        PathElement::new(vec![(x - h / 2.0, w0), (x + h / 2.0, w0)], line),
                    ])
                    .map_err(err)?;
                chart
                    .draw_series(
                        out.iter()
                            .map(|&y| Circle::new((x, y), 3, c.stroke_width(1))),
                    )
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// A world's outline for [`map_png`]: the workspace's and every obstacle's true boundary,
/// sampled in the x–y plane through each shape's centre.
#[derive(Clone, Debug)]
pub struct Outline {
    /// The world's name.
    pub name: String,
    /// Its dimension.
    pub dim: usize,
    /// The workspace boundary.
    pub workspace: Vec<(f64, f64)>,
    /// Every obstacle's boundary.
    pub obstacles: Vec<Vec<(f64, f64)>>,
    /// The destination (x, y).
    pub goal: (f64, f64),
}

/// Sample `world`'s true boundaries: along 360 rays in the x–y plane from each shape's star
/// centre, the boundary point found by sphere tracing on the true shape's signed distance
/// (from outside inwards for an obstacle, from the centre outwards for the workspace; every
/// shape is star-shaped about its centre, so each ray meets its boundary once).
pub fn outline<const D: usize>(world: &World<D>) -> Outline {
    let n = 360;
    let ws = &world.workspace;
    let scale = ws.rho.max(1e-9);
    let eps = 1e-5 * scale;
    let ray = |k: usize| -> [f64; D] {
        let t = std::f64::consts::TAU * k as f64 / n as f64;
        let mut u = [0.0; D];
        u[0] = t.cos();
        u[1] = t.sin();
        u
    };
    let at = |c: &[f64; D], u: &[f64; D], r: f64| -> [f64; D] {
        std::array::from_fn(|i| c[i] + r * u[i])
    };
    let wc = ws.implicit.center();
    let workspace = (0..n)
        .map(|k| {
            let u = ray(k);
            let mut r = 0.0;
            for _ in 0..400 {
                let d = -ws.truth.signed_distance(&at(&wc, &u, r));
                if d < eps {
                    break;
                }
                r += d;
            }
            let q = at(&wc, &u, r);
            (q[0], q[1])
        })
        .collect();
    // Any point this far from an obstacle's centre is outside the workspace, so outside it.
    let far = 4.0 * scale + (0..D).map(|i| wc[i].abs()).fold(0.0, f64::max);
    let obstacles = world
        .obstacles
        .iter()
        .map(|o| {
            let c = o.implicit.center();
            let far = far + (0..D).map(|i| c[i].abs()).fold(0.0, f64::max);
            (0..n)
                .map(|k| {
                    let u = ray(k);
                    let mut r = far;
                    for _ in 0..400 {
                        let d = o.truth.signed_distance(&at(&c, &u, r));
                        if d < eps || r <= 0.0 {
                            break;
                        }
                        r = (r - d).max(0.0);
                    }
                    let q = at(&c, &u, r);
                    (q[0], q[1])
                })
                .collect()
        })
        .collect();
    Outline {
        name: world.name.clone(),
        dim: D,
        workspace,
        obstacles,
        goal: (world.destination[0], world.destination[1]),
    }
}

/// One world with every trial's path (x–y), one colour per planner: solid for solved trials,
/// dashed and ending in a cross for the others; black dots are the starts, the ringed dot the
/// goal. Free space is white, obstacles grey.
pub fn map_png(o: &Outline, rows: &[Trial]) -> Result<Vec<u8>, ArenaError> {
    let mine: Vec<&Trial> = rows.iter().filter(|r| r.world == o.name).collect();
    let planners = distinct(mine.iter().map(|r| r.planner.as_str()));
    let all = o.workspace.iter().chain(o.obstacles.iter().flatten());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !(x1 > x0 && y1 > y0) {
        return Err(ArenaError::NoOutline {
            world: o.name.clone(),
        });
    }
    let pad = 0.03 * (x1 - x0).max(y1 - y0);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    // Equal scales: the plotting area's sides in the ratio of the extents.
    let side = 720.0;
    let k = side / (x1 - x0).max(y1 - y0);
    let (aw, ah) = (((x1 - x0) * k) as u32, ((y1 - y0) * k) as u32);
    let (left, bottom, top, right) = (64u32, 56u32, 74u32, 20u32);
    png(aw + left + right, ah + bottom + top, |root| {
        let t = if o.dim == 3 {
            format!(
                "{}: paths seen from above (x–y; obstacles cut at their centres)",
                o.name
            )
        } else {
            format!("{}: every trial's path", o.name)
        };
        title(root, &t)?;
        legend(root, &planners, 48)?;
        let mut chart = ChartBuilder::on(root)
            .margin_top(top)
            .margin_right(right)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .plotting_area()
            .fill(&RGBColor(200, 200, 200))
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FONT, 13))
            .x_desc("x, m")
            .y_desc("y, m")
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(err)?;
        chart
            .draw_series([Polygon::new(o.workspace.clone(), WHITE.filled())])
            .map_err(err)?;
        let edge = RGBColor(60, 60, 60);
        let closed = |v: &Vec<(f64, f64)>| {
            let mut v = v.clone();
            if let Some(&f) = v.first() {
                v.push(f);
            }
            v
        };
        chart
            .draw_series(
                o.obstacles
                    .iter()
                    .map(|p| Polygon::new(p.clone(), RGBColor(170, 170, 170).filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                std::iter::once(&o.workspace)
                    .chain(o.obstacles.iter())
                    .map(|p| PathElement::new(closed(p), edge.stroke_width(2))),
            )
            .map_err(err)?;
        for (pi, pn) in planners.iter().enumerate() {
            let c = colour(pn, pi);
            for r in mine.iter().filter(|r| r.planner == *pn && r.path.len() > 1) {
                let pts: Vec<(f64, f64)> = r.path.iter().map(|q| (q[0], q[1])).collect();
                if r.solved {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            pts,
                            c.mix(0.7).stroke_width(2),
                        )))
                        .map_err(err)?;
                } else {
                    let end = *pts.last().unwrap_or(&(0.0, 0.0));
                    chart
                        .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                            pts,
                            6,
                            4,
                            c.mix(0.8).stroke_width(2),
                        )))
                        .map_err(err)?;
                    chart
                        .draw_series(std::iter::once(Cross::new(end, 6, c.stroke_width(3))))
                        .map_err(err)?;
                }
            }
        }
        let starts: Vec<(f64, f64)> = distinct_starts(&mine);
        chart
            .draw_series(starts.iter().map(|&s| Circle::new(s, 3, BLACK.filled())))
            .map_err(err)?;
        chart
            .draw_series([
                Circle::new(o.goal, 8, WHITE.filled()),
                Circle::new(o.goal, 8, BLACK.stroke_width(2)),
                Circle::new(o.goal, 4, BLACK.filled()),
            ])
            .map_err(err)?;
        Ok(())
    })
}

/// A tick label with no needless decimals.
fn tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) {
        format!("{:.0}", v.round() + 0.0)
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn distinct_starts(rows: &[&Trial]) -> Vec<(f64, f64)> {
    let mut v: Vec<(usize, (f64, f64))> = Vec::new();
    for r in rows {
        if let Some(q) = r.path.first()
            && !v.iter().any(|(t, _)| *t == r.trial)
        {
            v.push((r.trial, (q[0], q[1])));
        }
    }
    v.into_iter().map(|(_, p)| p).collect()
}

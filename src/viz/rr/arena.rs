//! The planner arena in Rerun (`natmo arena --rerun SINK`): every world's shapes and goal,
//! and every trial's executed motion, one colour per planner (the colours of the arena's PNG
//! maps, [`crate::arena::plot::colour`]).
//!
//! Entities, per world (`{world}` and `{planner}` as entity-path parts, [`entity_name`]):
//!
//! | path | archetype | what |
//! | --- | --- | --- |
//! | `arena/{world}/world/...` | as [`super::world::log_shapes`] | the true shapes, the fitted envelopes, the destination (the goal of every trial) |
//! | `arena/{world}/starts` | `Points2D` (2-D), `Points3D` (3-D) | the trials' starts, labelled `trial {i}` |
//! | `arena/{world}/{planner}/trial_{i}` | `LineStrips2D` (2-D), `LineStrips3D` (3-D) | trial `i`'s executed motion (its plan when nothing was executed): thick when solved, thin and faded when not |
//! | `arena/{world}/summary` | `TextDocument` | per planner: colour, solved trials |
//!
//! Every planner is its own entity subtree, so the viewer's blueprint panel shows or hides
//! each one. All static (the arena has no timeline). A planar world's subtrees (`world`,
//! `starts`, each planner's) carry the north-up `Transform3D` of [`super::north_up`].

use super::world::{WorldScene, entity_name, log_shapes};
use super::{RecordingStream, dashboards, log_static, north_up};
use crate::arena::Trial;
use crate::arena::plot::colour;
use crate::world::World;

/// The root of a world's entities.
pub fn world_root(world: &str) -> String {
    format!("arena/{}", entity_name(world))
}

/// A planner's colour, with alpha.
fn rgba(planner: &str, index: usize, alpha: u8) -> rerun::Color {
    let c = colour(planner, index);
    rerun::Color::from_unmultiplied_rgba(c.0, c.1, c.2, alpha)
}

/// The English name of a planner's colour (the palette of [`colour`]), for the legends.
fn colour_name(planner: &str, index: usize) -> &'static str {
    let c = colour(planner, index);
    match (c.0, c.1, c.2) {
        (31, 119, 180) => "blue",
        (255, 127, 14) => "orange",
        (44, 160, 44) => "green",
        (214, 39, 40) => "red",
        (148, 103, 189) => "purple",
        (140, 86, 75) => "brown",
        (227, 119, 194) => "pink",
        (127, 127, 127) => "grey",
        (188, 189, 34) => "olive",
        _ => "another colour",
    }
}

/// One world's part of the recording: its shapes, its trials' starts, and every row's
/// motion under `arena/{world}/{planner}/trial_{i}`. `planners` fixes the colours (a
/// planner's index in it, as in the PNG maps).
pub fn log_world<const D: usize>(
    rec: &RecordingStream,
    w: &World<D>,
    rows: &[Trial],
    planners: &[String],
) {
    let root = world_root(&w.name);
    let scene = WorldScene {
        grid: 160,
        ..WorldScene::default()
    };
    let size = log_shapes(rec, &format!("{root}/"), w, &scene);
    if D == 2 {
        north_up(rec, &format!("{root}/starts"));
        for p in planners {
            north_up(rec, &format!("{root}/{}", entity_name(p)));
        }
    }
    let line =
        |solved: bool| rerun::components::Radius::new_ui_points(if solved { 2.0 } else { 1.0 });
    let mut starts: Vec<(usize, [f32; 3])> = Vec::new();
    for r in rows.iter().filter(|r| r.world == w.name) {
        let Some(pi) = planners.iter().position(|p| *p == r.planner) else {
            continue;
        };
        let pts: Vec<[f32; 3]> = r
            .path
            .iter()
            .map(|q| std::array::from_fn(|i| q.get(i).map_or(0.0, |&x| x as f32)))
            .collect();
        if let Some(s) = pts.first()
            && !starts.iter().any(|(t, _)| *t == r.trial)
        {
            starts.push((r.trial, *s));
        }
        if pts.len() < 2 {
            continue;
        }
        let path = format!("{root}/{}/trial_{}", entity_name(&r.planner), r.trial);
        let color = rgba(&r.planner, pi, if r.solved { 255 } else { 120 });
        let label = format!(
            "{} trial {}: {}{}",
            r.planner,
            r.trial,
            r.status.name(),
            if r.solved { ", solved" } else { ", not solved" }
        );
        if D == 2 {
            let p2: Vec<[f32; 2]> = pts.iter().map(|p| [p[0], p[1]]).collect();
            log_static(
                rec,
                &path,
                &rerun::LineStrips2D::new([p2])
                    .with_colors([color])
                    .with_radii([line(r.solved)])
                    .with_labels([label])
                    .with_show_labels(false),
            );
        } else {
            log_static(
                rec,
                &path,
                &rerun::LineStrips3D::new([pts])
                    .with_colors([color])
                    .with_radii([line(r.solved)])
                    .with_labels([label])
                    .with_show_labels(false),
            );
        }
    }
    starts.sort_by_key(|s| s.0);
    let labels: Vec<String> = starts.iter().map(|s| format!("trial {}", s.0)).collect();
    let black = rerun::Color::from_rgb(0, 0, 0);
    let radius = (0.008 * size) as f32;
    if D == 2 {
        log_static(
            rec,
            &format!("{root}/starts"),
            &rerun::Points2D::new(starts.iter().map(|s| [s.1[0], s.1[1]]))
                .with_colors([black])
                .with_radii([radius])
                .with_labels(labels)
                .with_show_labels(false),
        );
    } else {
        log_static(
            rec,
            &format!("{root}/starts"),
            &rerun::Points3D::new(starts.iter().map(|s| s.1))
                .with_colors([black])
                .with_radii([radius])
                .with_labels(labels)
                .with_show_labels(false),
        );
    }
    log_static(
        rec,
        &format!("{root}/summary"),
        &rerun::TextDocument::from_markdown(summary(&w.name, D, rows, planners)),
    );
}

fn summary(world: &str, dim: usize, rows: &[Trial], planners: &[String]) -> String {
    let mut s = format!(
        "# {world}\n\n{dim}-D. Each trial's executed motion from its start (black dot) to \
         the destination (blue dot); thick lines were solved, thin faded ones not.\n\n\
         | planner | colour | solved |\n| --- | --- | --- |\n"
    );
    for (i, p) in planners.iter().enumerate() {
        let mine: Vec<&Trial> = rows
            .iter()
            .filter(|r| r.world == world && r.planner == *p)
            .collect();
        let solved = mine.iter().filter(|r| r.solved).count();
        s.push_str(&format!(
            "| `{p}` | {} | {solved}/{} |\n",
            colour_name(p, i),
            mine.len()
        ));
    }
    s
}

/// The arena's dashboard: per world (`(name, dimension)`), a 2-D view (3-D for a 3-D world)
/// of its shapes and every planner's trajectories, titled with the planners' colours, above
/// its summary; side by side for up to three worlds, tabs beyond.
pub fn dashboard(worlds: &[(String, usize)], planners: &[String]) -> dashboards::Dashboard {
    use dashboards::{Layout, ViewClass, column, row, tabs};
    let legend: Vec<String> = planners
        .iter()
        .enumerate()
        .map(|(i, p)| format!("{p} {}", colour_name(p, i)))
        .collect();
    let per_world: Vec<Layout> = worlds
        .iter()
        .map(|(w, dim)| {
            let root = world_root(w);
            column(
                format!("{w}: trajectories and solved counts"),
                vec![
                    Layout::View {
                        class: dashboards::spatial(*dim),
                        name: format!("{w}: {}", legend.join(", ")),
                        origin: format!("/{root}"),
                        contents: Vec::new(),
                    },
                    Layout::View {
                        class: ViewClass::Text,
                        name: format!("{w}: solved"),
                        origin: format!("/{root}/summary"),
                        contents: Vec::new(),
                    },
                ],
                vec![4.0, 1.0],
            )
        })
        .collect();
    let layout = if per_world.len() <= 3 {
        row("Planner arena", per_world, Vec::new())
    } else {
        tabs("Planner arena", per_world)
    };
    dashboards::Dashboard {
        kind: "arena".into(),
        timeline: "log_time".into(),
        layout,
    }
}

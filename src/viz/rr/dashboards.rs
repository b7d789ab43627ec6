//! One Rerun blueprint per kind of scene, sent with every recording and written as `.rbl`
//! files by `natmo dashboards --out dashboards/` (so that `rerun natmo-demo.rrd
//! dashboards/arm.rbl` opens a recording in that layout).

use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};

/// The blueprint of a layout: the views take the window (side panels collapsed), the time
/// panel on `timeline`.
fn layout(root: impl Into<ContainerLike>, timeline: &str) -> Blueprint {
    Blueprint::new(root)
        .with_blueprint_panel(
            BlueprintPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_selection_panel(
            SelectionPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_time_panel(TimePanel::new().with_timeline(timeline))
}

/// The scene kinds.
pub const KINDS: [&str; 7] = [
    "world",
    "star_world",
    "arm",
    "cspace",
    "satellite",
    "service",
    "demo",
];

/// The time series of the runs under `root`, one view per quantity.
fn run_plots(root: &str) -> ContainerLike {
    Tabs::new([
        TimeSeriesView::new("φ")
            .with_origin(format!("/{root}plots/phi"))
            .into(),
        TimeSeriesView::new("Energy ½|q̇|² + K_p φ, under K_p")
            .with_origin(format!("/{root}plots/energy"))
            .into(),
        TimeSeriesView::new("Speed |q̇| (m/s)")
            .with_origin(format!("/{root}plots/speed"))
            .into(),
        TimeSeriesView::new("Clearance to the true obstacles (m)")
            .with_origin(format!("/{root}plots/clearance"))
            .into(),
    ])
    .into()
}

/// The views of a world (or star world, with its model beside) under `root`.
pub fn world_views(root: &str, star: bool, title: &str) -> ContainerLike {
    let world: ContainerLike = Spatial3DView::new(format!(
        "{title}: true shapes, envelopes, gradient field, critical points, runs"
    ))
    .with_origin(format!("/{root}"))
    .with_contents([format!("/{root}world/**"), format!("/{root}runs/**")])
    .into();
    let phi = || -> ContainerLike {
        Tabs::new([
            Spatial2DView::new("φ (north up)")
                .with_origin(format!("/{root}images"))
                .into(),
            Spatial3DView::new("φ as a height field")
                .with_origin(format!("/{root}phi3d"))
                .into(),
            TextDocumentView::new("Certificate")
                .with_origin(format!("/{root}world/report"))
                .into(),
        ])
        .into()
    };
    let top: ContainerLike = if star {
        Horizontal::new([
            world,
            Spatial3DView::new("Model sphere world: the runs through h_λ")
                .with_origin(format!("/{root}model"))
                .into(),
        ])
        .into()
    } else {
        Horizontal::new([world, phi()])
            .with_column_shares([3.0, 2.0])
            .into()
    };
    let bottom: ContainerLike = if star {
        Horizontal::new([run_plots(root), phi()]).into()
    } else {
        run_plots(root)
    };
    Vertical::new([top, bottom])
        .with_row_shares([3.0, 2.0])
        .into()
}

/// The views of an arm under `root`.
pub fn arm_views(root: &str, title: &str) -> ContainerLike {
    Horizontal::new([
        Spatial3DView::new(format!(
            "{title}: links posed by FK, target, end-effector path"
        ))
        .with_origin(format!("/{root}arm"))
        .into(),
        Vertical::new([
            TimeSeriesView::new("Joint angles")
                .with_origin(format!("/{root}plots/arm/q"))
                .into(),
            TimeSeriesView::new("Joint torques")
                .with_origin(format!("/{root}plots/arm/tau"))
                .into(),
        ])
        .into(),
    ])
    .with_column_shares([3.0, 2.0])
    .into()
}

/// The views of a satellite under `root`.
pub fn satellite_views(root: &str, title: &str) -> ContainerLike {
    Horizontal::new([
        Vertical::new([
            Spatial3DView::new(format!("{title} (solid) and its reference (blue)"))
                .with_origin(format!("/{root}satellite"))
                .into(),
            Spatial3DView::new("Census: starts in the axis-angle ball, coloured by their end")
                .with_origin("/census")
                .into(),
        ])
        .into(),
        Vertical::new([
            TimeSeriesView::new("φ_T")
                .with_origin(format!("/{root}plots/satellite/phi"))
                .into(),
            TimeSeriesView::new("Error angle (°)")
                .with_origin(format!("/{root}plots/satellite/error_deg"))
                .into(),
            TimeSeriesView::new("Torque (N·m)")
                .with_origin(format!("/{root}plots/satellite/torque"))
                .into(),
            TimeSeriesView::new("Drift ‖R^T R − I‖")
                .with_origin(format!("/{root}plots/satellite/drift"))
                .into(),
        ])
        .into(),
    ])
    .into()
}

/// The views of the service.
pub fn service_views() -> ContainerLike {
    Horizontal::new([
        Spatial3DView::new("Clients (reconstructed from their queries)")
            .with_origin("/clients")
            .into(),
        Vertical::new([
            TimeSeriesView::new("Queries per second")
                .with_origin("/service/rate")
                .into(),
            TimeSeriesView::new("Service latency (µs)")
                .with_origin("/service/latency_us")
                .into(),
        ])
        .into(),
    ])
    .into()
}

/// The tabs of `natmo demo`'s recording: each world (`(name, is a star world)`), each arm,
/// the satellite and the service.
pub fn demo(worlds: &[(String, bool)], arms: &[String], satellite: &str) -> Blueprint {
    let mut tabs: Vec<ContainerLike> = worlds
        .iter()
        .map(|(w, star)| world_views(&format!("{w}/"), *star, w))
        .collect();
    tabs.extend(arms.iter().map(|a| arm_views(&format!("{a}/"), a)));
    tabs.push(satellite_views(&format!("{satellite}/"), satellite));
    tabs.push(service_views());
    layout(Tabs::new(tabs), "sim_time")
}

/// The blueprint of a scene kind (one of [`KINDS`]) in a recording of one scene (paths
/// without a root). `demo` is the layout of `natmo demo`'s recording with the bundled
/// scenarios.
pub fn blueprint(kind: &str) -> Option<Blueprint> {
    let root: ContainerLike = match kind {
        "world" => world_views("", false, "World"),
        "star_world" => world_views("", true, "Star world"),
        "arm" => arm_views("", "Arm"),
        "cspace" => Horizontal::new([
            Spatial3DView::new("C-space star world: star C-obstacles, φ, the run")
                .with_origin("/cspace")
                .into(),
            arm_views("", "The arm in its workspace"),
        ])
        .into(),
        "satellite" => satellite_views("", "Satellite"),
        "service" => service_views(),
        "demo" => {
            return Some(demo(
                &[
                    ("me570".into(), false),
                    ("star_boxes".into(), true),
                    ("spatial".into(), true),
                ],
                &["rr".into(), "planar3".into(), "scara".into()],
                "lee2010",
            ));
        }
        _ => return None,
    };
    let timeline = if kind == "service" {
        "wall_time"
    } else {
        "sim_time"
    };
    Some(layout(root, timeline))
}

/// Write the blueprint of `kind` to `path` (a `.rbl` file), under application `app`.
pub fn save(kind: &str, app: &str, path: &std::path::Path) -> Result<(), super::VizError> {
    let bp = blueprint(kind).ok_or_else(|| super::VizError(format!("no dashboard \"{kind}\"")))?;
    let rec = rerun::RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(app))
        .recording_id(format!("natmo-dashboard-{kind}"))
        .save(path)
        .map_err(|e| super::VizError(format!("{}: {e}", path.display())))?;
    bp.send(&rec, rerun::blueprint::BlueprintActivation::default())
        .map_err(|e| super::VizError(format!("{}: {e}", path.display())))?;
    rec.flush_blocking()
        .map_err(|e| super::VizError(format!("{}: {e}", path.display())))?;
    Ok(())
}

//! One Rerun layout per kind of scene, sent with every recording and written by
//! `natmo dashboards --out dashboards/` as `.rbl` files (so that `rerun natmo-demo.rrd
//! dashboards/demo.rbl` opens a recording in that layout) with a JSON description of each
//! beside it (`.json`: the tree of containers and views with their names, origins and
//! contents — what the `.rbl` holds, in a form that compares: Rerun gives every view a random
//! id, so two `.rbl` files of the same layout differ byte for byte).

use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use serde::Serialize;

/// The scene kinds with a dashboard of their own.
pub const KINDS: [&str; 7] = [
    "world",
    "star_world",
    "arm",
    "cspace",
    "satellite",
    "service",
    "demo",
];

/// A view's class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewClass {
    /// 3-D spatial.
    Spatial3d,
    /// 2-D spatial (images).
    Spatial2d,
    /// Time series.
    TimeSeries,
    /// A text document.
    Text,
}

/// A layout: containers of views.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// Side by side, with column shares.
    Horizontal(Vec<Layout>, Vec<f32>),
    /// Stacked, with row shares.
    Vertical(Vec<Layout>, Vec<f32>),
    /// Tabs.
    Tabs(Vec<Layout>),
    /// A view.
    View {
        /// Its class.
        class: ViewClass,
        /// Its title.
        name: String,
        /// Its origin.
        origin: String,
        /// Its content queries (empty: everything under the origin).
        contents: Vec<String>,
    },
}

fn view(class: ViewClass, name: impl Into<String>, origin: impl Into<String>) -> Layout {
    Layout::View {
        class,
        name: name.into(),
        origin: origin.into(),
        contents: Vec::new(),
    }
}

impl Layout {
    /// Rerun's container or view.
    pub fn to_rerun(&self) -> ContainerLike {
        let kids =
            |v: &[Layout]| -> Vec<ContainerLike> { v.iter().map(Layout::to_rerun).collect() };
        match self {
            Layout::Horizontal(v, s) => {
                let h = Horizontal::new(kids(v));
                if s.is_empty() {
                    h.into()
                } else {
                    h.with_column_shares(s.clone()).into()
                }
            }
            Layout::Vertical(v, s) => {
                let c = Vertical::new(kids(v));
                if s.is_empty() {
                    c.into()
                } else {
                    c.with_row_shares(s.clone()).into()
                }
            }
            Layout::Tabs(v) => Tabs::new(kids(v)).into(),
            Layout::View {
                class,
                name,
                origin,
                contents,
            } => {
                let o = origin.clone();
                match class {
                    ViewClass::Spatial3d => {
                        let mut x = Spatial3DView::new(name.clone()).with_origin(o);
                        if !contents.is_empty() {
                            x = x.with_contents(contents.clone());
                        }
                        x.into()
                    }
                    ViewClass::Spatial2d => Spatial2DView::new(name.clone()).with_origin(o).into(),
                    ViewClass::TimeSeries => {
                        TimeSeriesView::new(name.clone()).with_origin(o).into()
                    }
                    ViewClass::Text => TextDocumentView::new(name.clone()).with_origin(o).into(),
                }
            }
        }
    }
}

/// A dashboard: its layout and the timeline its time panel shows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dashboard {
    /// The scene kind.
    pub kind: String,
    /// The timeline of the time panel.
    pub timeline: String,
    /// The views.
    pub layout: Layout,
}

impl Dashboard {
    /// Rerun's blueprint: the views take the window (side panels collapsed), the time panel
    /// on the dashboard's timeline.
    pub fn blueprint(&self) -> Blueprint {
        use rerun::blueprint::components::PanelState;
        Blueprint::new(self.layout.to_rerun())
            .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
            .with_time_panel(TimePanel::new().with_timeline(self.timeline.clone()))
    }
}

/// The time series of the runs under `root`, one view per quantity.
fn run_plots(root: &str) -> Layout {
    Layout::Tabs(vec![
        view(ViewClass::TimeSeries, "φ", format!("/{root}plots/phi")),
        view(
            ViewClass::TimeSeries,
            "Energy ½|q̇|² + K_p φ, under K_p",
            format!("/{root}plots/energy"),
        ),
        view(
            ViewClass::TimeSeries,
            "Speed |q̇| (m/s)",
            format!("/{root}plots/speed"),
        ),
        view(
            ViewClass::TimeSeries,
            "Clearance to the true obstacles (m)",
            format!("/{root}plots/clearance"),
        ),
    ])
}

fn phi_views(root: &str) -> Layout {
    Layout::Tabs(vec![
        view(
            ViewClass::Spatial2d,
            "φ (north up)",
            format!("/{root}images"),
        ),
        view(
            ViewClass::Spatial3d,
            "φ as a height field",
            format!("/{root}phi3d"),
        ),
        view(
            ViewClass::Text,
            "Certificate",
            format!("/{root}world/report"),
        ),
    ])
}

/// The views of a world (or star world, with its model beside) under `root`.
pub fn world_views(root: &str, star: bool, title: &str) -> Layout {
    let world = Layout::View {
        class: ViewClass::Spatial3d,
        name: format!("{title}: true shapes, envelopes, gradient field, critical points, runs"),
        origin: format!("/{root}"),
        contents: vec![format!("/{root}world/**"), format!("/{root}runs/**")],
    };
    if star {
        let model = view(
            ViewClass::Spatial3d,
            "Model sphere world: the runs through h_λ",
            format!("/{root}model"),
        );
        Layout::Vertical(
            vec![
                Layout::Horizontal(vec![world, model], vec![]),
                Layout::Horizontal(vec![run_plots(root), phi_views(root)], vec![]),
            ],
            vec![3.0, 2.0],
        )
    } else {
        Layout::Vertical(
            vec![
                Layout::Horizontal(vec![world, phi_views(root)], vec![3.0, 2.0]),
                run_plots(root),
            ],
            vec![3.0, 2.0],
        )
    }
}

/// The views of an arm under `root`.
pub fn arm_views(root: &str, title: &str) -> Layout {
    Layout::Horizontal(
        vec![
            view(
                ViewClass::Spatial3d,
                format!("{title}: links posed by FK, target, end-effector path"),
                format!("/{root}arm"),
            ),
            Layout::Vertical(
                vec![
                    view(
                        ViewClass::TimeSeries,
                        "Joint angles",
                        format!("/{root}plots/arm/q"),
                    ),
                    view(
                        ViewClass::TimeSeries,
                        "Joint torques",
                        format!("/{root}plots/arm/tau"),
                    ),
                ],
                vec![],
            ),
        ],
        vec![3.0, 2.0],
    )
}

/// The views of a satellite under `root`.
pub fn satellite_views(root: &str, title: &str) -> Layout {
    let ts = |name: &str, k: &str| {
        view(
            ViewClass::TimeSeries,
            name,
            format!("/{root}plots/satellite/{k}"),
        )
    };
    Layout::Horizontal(
        vec![
            Layout::Vertical(
                vec![
                    view(
                        ViewClass::Spatial3d,
                        format!("{title} (solid) and its reference (blue)"),
                        format!("/{root}satellite"),
                    ),
                    view(
                        ViewClass::Spatial3d,
                        "Census: starts in the axis-angle ball, coloured by their end",
                        "/census",
                    ),
                ],
                vec![],
            ),
            Layout::Vertical(
                vec![
                    ts("φ_T", "phi"),
                    ts("Error angle (°)", "error_deg"),
                    ts("Torque (N·m)", "torque"),
                    ts("Drift ‖R^T R − I‖", "drift"),
                ],
                vec![],
            ),
        ],
        vec![],
    )
}

/// The views of the service.
pub fn service_views() -> Layout {
    Layout::Horizontal(
        vec![
            view(
                ViewClass::Spatial3d,
                "Clients (reconstructed from their queries)",
                "/clients",
            ),
            Layout::Vertical(
                vec![
                    view(ViewClass::TimeSeries, "Queries per second", "/service/rate"),
                    view(
                        ViewClass::TimeSeries,
                        "Service latency (µs)",
                        "/service/latency_us",
                    ),
                ],
                vec![],
            ),
        ],
        vec![],
    )
}

/// The dashboard of `natmo demo`'s recording: a tab per world (`(name, is a star world)`),
/// per arm, the satellite and the service.
pub fn demo(worlds: &[(String, bool)], arms: &[String], satellite: &str) -> Dashboard {
    let mut tabs: Vec<Layout> = worlds
        .iter()
        .map(|(w, star)| world_views(&format!("{w}/"), *star, w))
        .collect();
    tabs.extend(arms.iter().map(|a| arm_views(&format!("{a}/"), a)));
    tabs.push(satellite_views(&format!("{satellite}/"), satellite));
    tabs.push(service_views());
    Dashboard {
        kind: "demo".into(),
        timeline: "sim_time".into(),
        layout: Layout::Tabs(tabs),
    }
}

/// The dashboard of a scene kind (one of [`KINDS`]) for a recording of one scene (paths
/// without a root); `demo` is the layout of `natmo demo`'s recording of the bundled
/// scenarios.
pub fn dashboard(kind: &str) -> Option<Dashboard> {
    let layout = match kind {
        "world" => world_views("", false, "World"),
        "star_world" => world_views("", true, "Star world"),
        "arm" => arm_views("", "Arm"),
        "cspace" => Layout::Horizontal(
            vec![
                view(
                    ViewClass::Spatial3d,
                    "C-space star world: star C-obstacles, φ, the run",
                    "/cspace",
                ),
                arm_views("", "The arm in its workspace"),
            ],
            vec![],
        ),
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
    Some(Dashboard {
        kind: kind.to_string(),
        timeline: if kind == "service" {
            "wall_time"
        } else {
            "sim_time"
        }
        .to_string(),
        layout,
    })
}

/// The blueprint of a scene kind.
pub fn blueprint(kind: &str) -> Option<Blueprint> {
    dashboard(kind).map(|d| d.blueprint())
}

/// Write the dashboard of `kind` to `dir/{kind}.rbl` (application `natmo-{kind}`) and its
/// description to `dir/{kind}.json`.
pub fn save(kind: &str, dir: &std::path::Path) -> Result<(), super::VizError> {
    use super::VizError;
    let d = dashboard(kind).ok_or_else(|| VizError::NoDashboard(kind.to_string()))?;
    let rbl = dir.join(format!("{kind}.rbl"));
    let fail = |e: &dyn std::fmt::Display| VizError::Write {
        path: rbl.clone(),
        error: e.to_string(),
    };
    let rec = rerun::RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(format!(
        "natmo-{kind}"
    )))
    .recording_id(format!("natmo-dashboard-{kind}"))
    .save(&rbl)
    .map_err(|e| fail(&e))?;
    d.blueprint()
        .send(&rec, rerun::blueprint::BlueprintActivation::default())
        .map_err(|e| fail(&e))?;
    rec.flush_blocking().map_err(|e| fail(&e))?;
    let json = serde_json::to_string_pretty(&d).map_err(|e| fail(&e))? + "\n";
    let jp = dir.join(format!("{kind}.json"));
    std::fs::write(&jp, json).map_err(|e| VizError::Write {
        path: jp.clone(),
        error: e.to_string(),
    })
}

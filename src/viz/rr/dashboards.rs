//! One Rerun layout per kind of scene, sent with every recording and written by
//! `natmo dashboards --out dashboards/` as `.rbl` files with a JSON description of each beside
//! it (`.json`: the tree of named containers and views with their classes, names, origins and
//! contents — what the `.rbl` holds, in a form that compares: Rerun gives every container and
//! view a random id, so two `.rbl` files of the same layout differ byte for byte).
//!
//! A `.rbl` holds the blueprint store alone, of application `natmo-{kind}`, the application of
//! that kind's recordings, to which Rerun applies it (`rerun natmo-demo.rrd
//! dashboards/demo.rbl`). Every container has a name. A planar world (logged in 2-D
//! archetypes, north up: [`super::north_up`]) is shown in top-down 2-D views, a 3-D world in
//! 3-D views; so the world kinds come in two, `world` and `world_3d` ([`world_kind`]).

use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use serde::Serialize;

/// The scene kinds with a dashboard of their own.
pub const KINDS: [&str; 10] = [
    "world",
    "world_3d",
    "star_world",
    "star_world_3d",
    "arm",
    "cspace",
    "cspace_3d",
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
    /// 2-D spatial: planar worlds seen from above (north up), images.
    Spatial2d,
    /// Time series.
    TimeSeries,
    /// A text document.
    Text,
}

/// A layout: named containers of views. Every container has a name (the viewer shows it in
/// the blueprint panel and on its tab).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// Side by side.
    Horizontal {
        /// Its name.
        name: String,
        /// Its columns, left to right.
        items: Vec<Layout>,
        /// Their shares of the width (empty: equal).
        shares: Vec<f32>,
    },
    /// Stacked.
    Vertical {
        /// Its name.
        name: String,
        /// Its rows, top to bottom.
        items: Vec<Layout>,
        /// Their shares of the height (empty: equal).
        shares: Vec<f32>,
    },
    /// Tabs (the first one shown).
    Tabs {
        /// Its name.
        name: String,
        /// Its tabs.
        items: Vec<Layout>,
    },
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

/// A view of everything under `origin`.
pub fn view(class: ViewClass, name: impl Into<String>, origin: impl Into<String>) -> Layout {
    Layout::View {
        class,
        name: name.into(),
        origin: origin.into(),
        contents: Vec::new(),
    }
}

/// Containers side by side (`shares` of the width; empty: equal).
pub fn row(name: impl Into<String>, items: Vec<Layout>, shares: Vec<f32>) -> Layout {
    Layout::Horizontal {
        name: name.into(),
        items,
        shares,
    }
}

/// Containers stacked (`shares` of the height; empty: equal).
pub fn column(name: impl Into<String>, items: Vec<Layout>, shares: Vec<f32>) -> Layout {
    Layout::Vertical {
        name: name.into(),
        items,
        shares,
    }
}

/// Tabs.
pub fn tabs(name: impl Into<String>, items: Vec<Layout>) -> Layout {
    Layout::Tabs {
        name: name.into(),
        items,
    }
}

impl Layout {
    /// Its name (a container's or a view's title).
    pub fn name(&self) -> &str {
        match self {
            Layout::Horizontal { name, .. }
            | Layout::Vertical { name, .. }
            | Layout::Tabs { name, .. }
            | Layout::View { name, .. } => name,
        }
    }

    /// Its children (none for a view).
    pub fn items(&self) -> &[Layout] {
        match self {
            Layout::Horizontal { items, .. }
            | Layout::Vertical { items, .. }
            | Layout::Tabs { items, .. } => items,
            Layout::View { .. } => &[],
        }
    }

    /// It and everything inside it, depth first.
    pub fn nodes(&self) -> Vec<&Layout> {
        let mut out = vec![self];
        for i in self.items() {
            out.extend(i.nodes());
        }
        out
    }

    /// Rerun's container or view.
    pub fn to_rerun(&self) -> ContainerLike {
        let kids =
            |v: &[Layout]| -> Vec<ContainerLike> { v.iter().map(Layout::to_rerun).collect() };
        match self {
            Layout::Horizontal {
                name,
                items,
                shares,
            } => {
                let h = Horizontal::new(kids(items)).with_name(name.clone());
                if shares.is_empty() {
                    h.into()
                } else {
                    h.with_column_shares(shares.clone()).into()
                }
            }
            Layout::Vertical {
                name,
                items,
                shares,
            } => {
                let c = Vertical::new(kids(items)).with_name(name.clone());
                if shares.is_empty() {
                    c.into()
                } else {
                    c.with_row_shares(shares.clone()).into()
                }
            }
            Layout::Tabs { name, items } => Tabs::new(kids(items)).with_name(name.clone()).into(),
            Layout::View {
                class,
                name,
                origin,
                contents,
            } => {
                let (n, o) = (name.clone(), origin.clone());
                // Each class's builder: origin, then the contents when given.
                macro_rules! built {
                    ($v:expr) => {{
                        let v = $v.with_origin(o);
                        if contents.is_empty() {
                            v.into()
                        } else {
                            v.with_contents(contents.clone()).into()
                        }
                    }};
                }
                match class {
                    ViewClass::Spatial3d => built!(Spatial3DView::new(n)),
                    ViewClass::Spatial2d => built!(Spatial2DView::new(n)),
                    ViewClass::TimeSeries => built!(TimeSeriesView::new(n)),
                    ViewClass::Text => built!(TextDocumentView::new(n)),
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

/// A view origin for a root (`""` or `"me570/"`): `/`, `/me570`.
fn origin(root: &str) -> String {
    format!("/{}", root.trim_end_matches('/'))
}

/// The class of the view of a `dim`-dimensional scene: top-down 2-D for a planar one (its
/// entities are 2-D archetypes, north up), 3-D otherwise.
pub fn spatial(dim: usize) -> ViewClass {
    if dim == 2 {
        ViewClass::Spatial2d
    } else {
        ViewClass::Spatial3d
    }
}

/// The time series of the runs under `root`, one view per quantity.
fn run_plots(root: &str, title: &str) -> Layout {
    tabs(
        format!("{title}: the runs over time"),
        vec![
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
        ],
    )
}

/// φ beside a world: for a planar world as an image (north up) and as a height field, with
/// the certificate; for a 3-D world (whose φ is on the slices of the world view) the
/// certificate alone.
fn phi_views(root: &str, dim: usize, title: &str) -> Layout {
    let certificate = view(
        ViewClass::Text,
        "Certificate",
        format!("/{root}world/report"),
    );
    if dim != 2 {
        return certificate;
    }
    tabs(
        format!("{title}: φ and the certificate"),
        vec![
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
            certificate,
        ],
    )
}

/// The views of a `dim`-dimensional world (or star world, with its model beside) under
/// `root`: top-down 2-D views of a planar world, 3-D views of a 3-D one.
pub fn world_views(root: &str, star: bool, dim: usize, title: &str) -> Layout {
    let world = Layout::View {
        class: spatial(dim),
        name: if dim == 2 {
            format!("{title}: true shapes, envelopes, gradient field, critical points, runs")
        } else {
            format!("{title}: true shapes, envelopes, φ on a slice, critical points, runs")
        },
        origin: origin(root),
        contents: vec![format!("/{root}world/**"), format!("/{root}runs/**")],
    };
    let phi_share = if dim == 2 { 2.0 } else { 1.0 };
    if star {
        let name = "Model sphere world: the runs through h_λ";
        let model = if dim == 2 {
            // The model's own subtree under the world's origin: its north-up flip is on
            // `model`, which a view with origin `model` would not apply.
            Layout::View {
                class: ViewClass::Spatial2d,
                name: name.into(),
                origin: origin(root),
                contents: vec![format!("/{root}model/**")],
            }
        } else {
            view(ViewClass::Spatial3d, name, format!("/{root}model"))
        };
        column(
            title,
            vec![
                row(
                    format!("{title}: the star world and its model"),
                    vec![world, model],
                    vec![],
                ),
                row(
                    format!("{title}: the runs and φ"),
                    vec![run_plots(root, title), phi_views(root, dim, title)],
                    vec![3.0, phi_share],
                ),
            ],
            vec![3.0, 2.0],
        )
    } else {
        column(
            title,
            vec![
                row(
                    format!("{title}: the world and φ"),
                    vec![world, phi_views(root, dim, title)],
                    vec![3.0, phi_share],
                ),
                run_plots(root, title),
            ],
            vec![3.0, 2.0],
        )
    }
}

/// The views of an arm under `root`.
pub fn arm_views(root: &str, title: &str) -> Layout {
    row(
        title,
        vec![
            view(
                ViewClass::Spatial3d,
                format!("{title}: links posed by FK, target, end-effector path"),
                format!("/{root}arm"),
            ),
            column(
                format!("{title}: joint angles and torques"),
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

/// The views of `natmo cspace`'s recording: the `dim`-dimensional C-space star world (2-D
/// for two joints) beside the arm.
pub fn cspace_views(dim: usize) -> Layout {
    row(
        "C-space",
        vec![
            Layout::View {
                class: spatial(dim),
                name: "C-space star world: star C-obstacles, φ, the run".into(),
                origin: "/cspace".into(),
                contents: vec!["/cspace/world/**".into(), "/cspace/runs/**".into()],
            },
            arm_views("", "The arm in its workspace"),
        ],
        vec![],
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
    row(
        title,
        vec![
            column(
                format!("{title}: attitude and census"),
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
            column(
                format!("{title}: φ_T, error, torque, drift"),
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

/// The views of the service (3-D: its clients' worlds may be planar or not).
pub fn service_views() -> Layout {
    row(
        "Service",
        vec![
            view(
                ViewClass::Spatial3d,
                "Clients (reconstructed from their queries)",
                "/clients",
            ),
            column(
                "Service: query rate and latency",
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

/// A world of the demo's recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DemoWorld {
    /// Its name (the root of its entities).
    pub name: String,
    /// Whether it is a star world (with a model sphere world beside).
    pub star: bool,
    /// Its dimension.
    pub dim: usize,
}

impl DemoWorld {
    fn new(name: &str, star: bool, dim: usize) -> DemoWorld {
        DemoWorld {
            name: name.into(),
            star,
            dim,
        }
    }
}

/// The dashboard of `natmo demo`'s recording: a tab per world, per arm, the satellite and
/// the service.
pub fn demo(worlds: &[DemoWorld], arms: &[String], satellite: &str) -> Dashboard {
    let mut items: Vec<Layout> = worlds
        .iter()
        .map(|w| world_views(&format!("{}/", w.name), w.star, w.dim, &w.name))
        .collect();
    items.extend(arms.iter().map(|a| arm_views(&format!("{a}/"), a)));
    items.push(satellite_views(&format!("{satellite}/"), satellite));
    items.push(service_views());
    Dashboard {
        kind: "demo".into(),
        timeline: "sim_time".into(),
        layout: tabs("natmo demo", items),
    }
}

/// The dimension of a scene kind's world, if it has one (`world` and `world_3d`...).
pub fn kind_dim(kind: &str) -> Option<usize> {
    match kind {
        "world" | "star_world" | "cspace" => Some(2),
        "world_3d" | "star_world_3d" | "cspace_3d" => Some(3),
        _ => None,
    }
}

/// The scene kind of a recording of one world: `world` or `star_world`, with `_3d` for a
/// 3-D world.
pub fn world_kind(star: bool, dim: usize) -> &'static str {
    match (star, dim == 2) {
        (false, true) => "world",
        (false, false) => "world_3d",
        (true, true) => "star_world",
        (true, false) => "star_world_3d",
    }
}

/// The dashboard of a scene kind (one of [`KINDS`]) for a recording of one scene (paths
/// without a root); `demo` is the layout of `natmo demo`'s recording of the bundled
/// scenarios.
pub fn dashboard(kind: &str) -> Option<Dashboard> {
    let layout = match kind {
        "world" => world_views("", false, 2, "World"),
        "world_3d" => world_views("", false, 3, "World (3-D)"),
        "star_world" => world_views("", true, 2, "Star world"),
        "star_world_3d" => world_views("", true, 3, "Star world (3-D)"),
        "arm" => arm_views("", "Arm"),
        "cspace" => cspace_views(2),
        "cspace_3d" => cspace_views(3),
        "satellite" => satellite_views("", "Satellite"),
        "service" => service_views(),
        "demo" => {
            return Some(demo(
                &[
                    DemoWorld::new("me570", false, 2),
                    DemoWorld::new("star_boxes", true, 2),
                    DemoWorld::new("office", true, 2),
                    DemoWorld::new("spatial", true, 3),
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

/// The messages of a dashboard's blueprint for application `natmo-{kind}`: the blueprint
/// store's alone (its store info, its rows, its activation), no recording.
pub fn blueprint_messages(d: &Dashboard) -> Result<Vec<rerun::log::LogMsg>, super::VizError> {
    let fail = |e: &dyn std::fmt::Display| super::VizError::Blueprint {
        kind: d.kind.to_string(),
        error: e.to_string(),
    };
    let (rec, storage) = rerun::RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(
        format!("natmo-{}", d.kind),
    ))
    .send_properties(false)
    .memory()
    .map_err(|e| fail(&e))?;
    d.blueprint()
        .send(&rec, rerun::blueprint::BlueprintActivation::default())
        .map_err(|e| fail(&e))?;
    rec.flush_blocking().map_err(|e| fail(&e))?;
    // The memory sink holds the recording's store info too, and the blueprint's twice (the
    // SDK announces a store where it opens it and again as it sends it): one of each store
    // kept, the blueprint's.
    let mut announced = false;
    Ok(storage
        .take()
        .into_iter()
        .filter(|m| m.store_id().kind() == rerun::StoreKind::Blueprint)
        .filter(|m| {
            let info = matches!(m, rerun::log::LogMsg::SetStoreInfo(_));
            let keep = !(info && announced);
            announced |= info;
            keep
        })
        .collect())
}

/// Write the dashboard of `kind` to `dir/{kind}.rbl` (its blueprint alone, for application
/// `natmo-{kind}`) and its description to `dir/{kind}.json`.
pub fn save(kind: &str, dir: &std::path::Path) -> Result<(), super::VizError> {
    let d = dashboard(kind).ok_or_else(|| super::VizError::NoDashboard(kind.to_string()))?;
    let rbl = dir.join(format!("{kind}.rbl"));
    let fail = |e: &dyn std::fmt::Display| super::VizError::Write {
        path: rbl.clone(),
        error: e.to_string(),
    };
    let msgs = blueprint_messages(&d)?;
    let sink = rerun::sink::FileSink::new(&rbl).map_err(|e| fail(&e))?;
    for m in msgs {
        sink.send(m);
    }
    sink.flush_blocking(std::time::Duration::from_secs(30))
        .map_err(|e| fail(&e))?;
    // Dropping the sink writes the footer and closes the file.
    drop(sink);
    let json = serde_json::to_string_pretty(&d).map_err(|e| fail(&e))? + "\n";
    let jp = dir.join(format!("{kind}.json"));
    std::fs::write(&jp, json).map_err(|e| super::VizError::Write {
        path: jp.clone(),
        error: e.to_string(),
    })
}

//! Everything natmo computes, in the Rerun viewer: worlds and their navigation functions
//! ([`world`]), runs as they go ([`run`]), arms ([`arm`]), satellites ([`satellite`]), the
//! service's clients and load ([`service`]), the planner arena's trajectories ([`arena`]),
//! and one blueprint per kind of scene ([`dashboards`]).
//!
//! The math never imports this room: simulations call an [`Observer`](crate::sim::Observer)
//! they are handed, the service a [`service::ServiceLog`]. Timelines: `sim_time` (seconds of
//! simulated time) and `step` for simulations, wall-clock time (`log_time`, Rerun's own) for
//! the service. Entity paths are part of the interface: `docs/interface.md` ("Rerun
//! recordings") lists them, and `tests/it/viz_rerun.rs` snapshots them.

pub mod arena;
pub mod arm;
pub mod dashboards;
pub mod run;
pub mod satellite;
pub mod service;
pub mod world;

use std::path::PathBuf;

pub use rerun::RecordingStream;

/// Where a recording goes (`--rerun save=FILE | FILE.rrd | connect[=URL] | spawn`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file.
    Save(PathBuf),
    /// A running viewer (`rerun`), at its gRPC URL (default
    /// `rerun+http://127.0.0.1:9876/proxy`).
    Connect(Option<String>),
    /// Start a viewer (the `rerun` binary on `PATH`) and stream to it.
    Spawn,
}

impl std::str::FromStr for Sink {
    type Err = VizError;
    fn from_str(s: &str) -> Result<Sink, VizError> {
        match s.split_once('=') {
            Some(("save", f)) if !f.is_empty() => Ok(Sink::Save(PathBuf::from(f))),
            Some(("connect", u)) if !u.is_empty() => Ok(Sink::Connect(Some(u.to_string()))),
            None if s == "connect" => Ok(Sink::Connect(None)),
            None if s == "spawn" => Ok(Sink::Spawn),
            // A bare recording file name is `save=` it.
            None if s.len() > 4 && s.ends_with(".rrd") => Ok(Sink::Save(PathBuf::from(s))),
            _ => Err(VizError::Sink(s.to_string())),
        }
    }
}

/// A `--rerun` value that names no sink, or a recording or dashboard that cannot be opened
/// or written; one line naming the sink or the file.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// Not one of the sinks' forms (the text given).
    #[error("--rerun {0}: expected save=FILE, FILE.rrd, connect, connect=URL or spawn")]
    Sink(String),
    /// The `.rrd` file cannot be written.
    #[error("--rerun save={}: {error}", path.display())]
    Save {
        /// The file.
        path: PathBuf,
        /// Rerun's reason.
        error: String,
    },
    /// No viewer at the default URL.
    #[error("--rerun: {error}")]
    Connect {
        /// Rerun's reason.
        error: String,
    },
    /// No viewer at the URL given.
    #[error("--rerun connect={url}: {error}")]
    ConnectUrl {
        /// The URL.
        url: String,
        /// Rerun's reason.
        error: String,
    },
    /// The viewer cannot be started.
    #[error("--rerun spawn: {error} (the viewer comes with `pip install rerun-sdk==0.36.3`)")]
    Spawn {
        /// Rerun's reason.
        error: String,
    },
    /// A dashboard's blueprint cannot be encoded.
    #[error("dashboard {kind}: {error}")]
    Blueprint {
        /// The dashboard's kind.
        kind: String,
        /// Rerun's reason.
        error: String,
    },
    /// [`dashboards::save`]: no dashboard of that kind.
    #[error("no dashboard \"{0}\"")]
    NoDashboard(String),
    /// [`dashboards::save`]: a file cannot be written.
    #[error("{}: {error}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        error: String,
    },
}

/// Open a recording of application `app` into `sink`, with `blueprint` as its layout.
pub fn open(
    app: &str,
    sink: &Sink,
    blueprint: Option<rerun::blueprint::Blueprint>,
) -> Result<RecordingStream, VizError> {
    let mut b = rerun::RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(app));
    if let Some(bp) = blueprint {
        b = b.with_blueprint(bp);
    }
    match sink {
        Sink::Save(p) => b.save(p).map_err(|e| VizError::Save {
            path: p.clone(),
            error: e.to_string(),
        }),
        Sink::Connect(None) => b.connect_grpc().map_err(|e| VizError::Connect {
            error: e.to_string(),
        }),
        Sink::Connect(Some(u)) => {
            b.connect_grpc_opts(u.clone())
                .map_err(|e| VizError::ConnectUrl {
                    url: u.clone(),
                    error: e.to_string(),
                })
        }
        Sink::Spawn => b.spawn().map_err(|e| VizError::Spawn {
            error: e.to_string(),
        }),
    }
}

/// Log, ignoring a failure (a viewer that went away must not stop a simulation); the first
/// failure is reported once on stderr.
pub(crate) fn log<A: rerun::AsComponents + ?Sized>(rec: &RecordingStream, path: &str, a: &A) {
    if let Err(e) = rec.log(path, a) {
        warn_once(&e);
    }
}

/// [`log`] for static data (no timeline).
pub(crate) fn log_static<A: rerun::AsComponents + ?Sized>(
    rec: &RecordingStream,
    path: &str,
    a: &A,
) {
    if let Err(e) = rec.log_static(path, a) {
        warn_once(&e);
    }
}

fn warn_once(e: &dyn std::fmt::Display) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| tracing::warn!("rerun: {e}"));
}

/// The colour of a value in `[0, 1]`: from deep blue (the goal) to warm red (the boundaries),
/// the same scale as the SVG pictures.
pub fn colormap(v: f64) -> [u8; 3] {
    let t = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        1.0
    };
    [
        (40.0 + 200.0 * t) as u8,
        (90.0 + 80.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (220.0 - 180.0 * t) as u8,
    ]
}

/// The colour of a Morse index (0 green, 1 orange, 2 red, 3 purple).
pub fn index_color(index: usize) -> rerun::Color {
    match index {
        0 => rerun::Color::from_rgb(40, 170, 80),
        1 => rerun::Color::from_rgb(240, 140, 20),
        2 => rerun::Color::from_rgb(210, 40, 40),
        _ => rerun::Color::from_rgb(140, 60, 200),
    }
}

/// A point of a `D`-dimensional world in the 3-D scene (`z = 0` for planar worlds).
pub fn p3<const D: usize>(q: &[f64; D]) -> [f32; 3] {
    std::array::from_fn(|i| if i < D { q[i] as f32 } else { 0.0 })
}

/// A 2-D or a 3-D archetype: a planar world's entities are 2-D archetypes, seen from above
/// in a 2-D view (north up, [`north_up`]); a 3-D world's are 3-D ones.
pub enum Flat<A, B> {
    /// A planar scene's (`z` dropped).
    Planar(A),
    /// A 3-D scene's.
    Spatial(B),
}

impl<A: rerun::AsComponents, B: rerun::AsComponents> rerun::AsComponents for Flat<A, B> {
    fn as_serialized_batches(&self) -> Vec<rerun::SerializedComponentBatch> {
        match self {
            Flat::Planar(a) => a.as_serialized_batches(),
            Flat::Spatial(b) => b.as_serialized_batches(),
        }
    }
}

/// Points: `Points2D` when `flat`, else `Points3D`.
pub type Points = Flat<rerun::Points2D, rerun::Points3D>;
/// Line strips: `LineStrips2D` when `flat`, else `LineStrips3D`.
pub type Strips = Flat<rerun::LineStrips2D, rerun::LineStrips3D>;
/// Arrows: `Arrows2D` when `flat`, else `Arrows3D`.
pub type Arrows = Flat<rerun::Arrows2D, rerun::Arrows3D>;

fn xy(p: [f32; 3]) -> [f32; 2] {
    [p[0], p[1]]
}

/// Points of a planar (`flat`) or a 3-D scene.
pub fn points(flat: bool, p: impl IntoIterator<Item = [f32; 3]>) -> Points {
    if flat {
        Flat::Planar(rerun::Points2D::new(p.into_iter().map(xy)))
    } else {
        Flat::Spatial(rerun::Points3D::new(p))
    }
}

/// Line strips of a planar (`flat`) or a 3-D scene.
pub fn strips(flat: bool, s: impl IntoIterator<Item = Vec<[f32; 3]>>) -> Strips {
    if flat {
        Flat::Planar(rerun::LineStrips2D::new(
            s.into_iter()
                .map(|v| v.into_iter().map(xy).collect::<Vec<_>>()),
        ))
    } else {
        Flat::Spatial(rerun::LineStrips3D::new(s))
    }
}

/// Arrows of a planar (`flat`) or a 3-D scene, from their origins.
pub fn arrows(flat: bool, origins: Vec<[f32; 3]>, vectors: Vec<[f32; 3]>) -> Arrows {
    if flat {
        Flat::Planar(
            rerun::Arrows2D::from_vectors(vectors.into_iter().map(xy))
                .with_origins(origins.into_iter().map(xy)),
        )
    } else {
        Flat::Spatial(rerun::Arrows3D::from_vectors(vectors).with_origins(origins))
    }
}

/// The builder methods the 2-D and 3-D archetypes share, on either.
macro_rules! flat_builders {
    ($($t:ty),*) => {$(
        impl $t {
            /// Colours.
            pub fn with_colors(self, c: impl IntoIterator<Item = rerun::Color>) -> Self {
                let c: Vec<rerun::Color> = c.into_iter().collect();
                match self {
                    Flat::Planar(a) => Flat::Planar(a.with_colors(c)),
                    Flat::Spatial(b) => Flat::Spatial(b.with_colors(c)),
                }
            }
            /// One radius for all (scene units, or UI points).
            pub fn with_radius(self, r: impl Into<rerun::components::Radius>) -> Self {
                let r = r.into();
                match self {
                    Flat::Planar(a) => Flat::Planar(a.with_radii([r])),
                    Flat::Spatial(b) => Flat::Spatial(b.with_radii([r])),
                }
            }
            /// Labels, shown or only on hover.
            pub fn with_labels(self, l: impl IntoIterator<Item = String>, show: bool) -> Self {
                let l: Vec<String> = l.into_iter().collect();
                match self {
                    Flat::Planar(a) => Flat::Planar(a.with_labels(l).with_show_labels(show)),
                    Flat::Spatial(b) => Flat::Spatial(b.with_labels(l).with_show_labels(show)),
                }
            }
        }
    )*};
}
flat_builders!(Points, Strips, Arrows);

/// Turn a planar scene's subtree at `path` north up: Rerun's 2-D views draw `y` downwards
/// (image rows), so the subtree is mirrored in `y` (a static `Transform3D` of scale
/// `(1, −1, 1)`; the logged coordinates stay the world's).
pub fn north_up(rec: &RecordingStream, path: &str) {
    log_static(rec, path, &rerun::Transform3D::from_scale([1.0, -1.0, 1.0]));
}

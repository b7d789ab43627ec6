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

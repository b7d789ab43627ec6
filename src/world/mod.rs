//! Obstacle worlds: the file format (docs/interface.md), validation with named errors, and the
//! fitted world that the navigation functions are built on.
//!
//! [`load`] reads a world file, [`parse`] takes its text, [`builder::WorldBuilder`] assembles
//! one in code (and [`generate`] makes seeded random ones). All three run the same validation
//! and fail with a [`WorldError`] (the builder with its text) whose `Display` is one line,
//! `<path>: obstacle "<name>": <reason>` (or `workspace:`, `destination:`, `tuning:`, a
//! top-level key, or nothing for file-level problems). All coordinates are in the world frame,
//! SI units, angles in radians.
//!
//! Loading validates each shape (sizes, degeneracy, orientation, star-shapedness about the
//! given or computed centre), the true placement (obstacles pairwise disjoint and inside the
//! workspace, the destination in free space), fits every boundary (exact for balls,
//! ellipses and ellipsoids; an inflated [`crate::geometry::RadialFn`] otherwise, see
//! [`crate::geometry::fit`]) and validates the fitted world the same way.

pub mod build;
pub mod builder;
pub mod error;
pub mod file;
pub mod generate;
mod load;

pub use error::{Object, WorldError};
pub use load::{load, parse, parse_untrusted};

use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::geometry::{Implicit, TrueShape};

/// One boundary component of free space: the workspace or an obstacle, with its true shape
/// and its smooth star-shaped fit.
#[derive(Clone, Debug)]
pub struct Boundary<const D: usize> {
    /// The name from the file (`obstacle-<index>` by default; `workspace` for the workspace).
    pub name: String,
    /// The shape keyword from the file: `ball`, `cuboid`, `polygon`, `ellipse`, ...
    pub shape: String,
    /// The smooth implicit function fitted to (or exactly describing) the shape. For an
    /// obstacle it encloses the true shape; for the workspace it is enclosed by it.
    pub implicit: Implicit<D>,
    /// Whether `implicit` describes the shape exactly (balls, ellipses, ellipsoids).
    pub exact: bool,
    /// The model ball radius: for an obstacle the minimum of `r̂` (the largest ball about the
    /// centre inside the fitted shape); for the workspace the maximum of `r̂`.
    pub rho: f64,
    /// The largest radial error of the least-squares fit before inflation (0 when exact).
    pub fit_error: f64,
    /// The radial inflation added to make the fit contain (obstacle) or stay inside
    /// (workspace) the true shape (0 when exact).
    pub margin: f64,
    /// The true shape, for collision and clearance checks.
    pub truth: Arc<dyn TrueShape<D>>,
    /// The shape's parameters as given in the file (centre, radius, vertices, ...), echoed on
    /// `natmo/world/{world}`.
    pub spec: serde_json::Value,
    /// For a part of a compound obstacle: the index (in [`World::obstacles`]) of the part it
    /// is attached to (`None` for simple obstacles, roots and the workspace).
    pub parent: Option<usize>,
    /// For such a part: the purge centre, inside both it and its parent and in both
    /// envelopes' kernels ([`crate::geometry::junction`]).
    pub junction: Option<[f64; D]>,
}

/// The largest `λ` the tuner tries and a world file's `[tuning] lambda` may give.
pub const LAMBDA_MAX: f64 = 1e40;

/// Which switches a star world's purging map (`crate::nav::PurgingMap`) uses, by name
/// (`transform` in `natmo check` and on the
/// bus; `[tuning] transform` in a world file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Transform {
    /// The paper's analytic switches with parameter `λ`, on the obstacle functions `β_i`.
    Analytic,
    /// The paper's analytic switches on the normalised `β̃_i = β_i/(1 + β_i) ∈ (0, 1)`:
    /// `λ` need not outgrow a product of `M` large factors.
    Normalized,
    /// Compact-support switches on disjoint collars (`[tuning] transform = "compact"`).
    Compact,
}

impl Transform {
    /// The name on the wire and in world files.
    pub fn name(self) -> &'static str {
        match self {
            Transform::Analytic => "analytic",
            Transform::Normalized => "normalized",
            Transform::Compact => "compact",
        }
    }

    /// Parse a name.
    pub fn from_name(s: &str) -> Option<Transform> {
        match s {
            "analytic" => Some(Transform::Analytic),
            "normalized" => Some(Transform::Normalized),
            "compact" => Some(Transform::Compact),
            _ => None,
        }
    }
}

/// Optional fixed tuning from the world file's `[tuning]` table (checked, not trusted).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TuningSpec {
    /// The exponent `k` (≥ 1).
    pub k: Option<f64>,
    /// The purging map's `λ` (> 0, at most [`LAMBDA_MAX`]; star worlds
    /// only; implies the analytic transform).
    pub lambda: Option<f64>,
    /// The star-to-sphere map (star worlds only). `None`: compact switches, unless a `λ` is
    /// given (the paper's analytic switches); the tuner falls back to the others when the
    /// default does not certify ([`TuningSpec::transform_given`] is then false).
    pub transform: Option<Transform>,
}

impl TuningSpec {
    /// The transform a star world with this tuning uses first: the file's, else analytic
    /// switches when the file gives `λ`, else compact switches.
    pub fn transform(&self) -> Transform {
        match (self.transform, self.lambda) {
            (Some(t), _) => t,
            (None, Some(_)) => Transform::Analytic,
            (None, None) => Transform::Compact,
        }
    }

    /// Whether the file fixes the transform (by `transform` or `lambda`): then the tuner
    /// tries that one only.
    pub fn transform_given(&self) -> bool {
        self.transform.is_some() || self.lambda.is_some()
    }
}

/// The actuation limits of a unit-mass robot (the world file's `[limits]`, the
/// `a_max`/`v_max` of a request, `--a-max`/`--v-max`): `None` is unlimited.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Actuation {
    /// `|u| ≤ acceleration`, m/s².
    pub acceleration: Option<f64>,
    /// `|q̇| ≤ speed`, m/s: at that speed no command may speed the robot up.
    pub speed: Option<f64>,
}

impl Actuation {
    /// No limits.
    pub const NONE: Actuation = Actuation {
        acceleration: None,
        speed: None,
    };

    /// Whether either limit is set.
    pub fn is_limited(&self) -> bool {
        self.acceleration.is_some() || self.speed.is_some()
    }

    /// These limits, each replaced by `other`'s where `other` sets it.
    pub fn or(self, other: Actuation) -> Actuation {
        Actuation {
            acceleration: other.acceleration.or(self.acceleration),
            speed: other.speed.or(self.speed),
        }
    }

    /// What the plant does to a command `u` at velocity `dq`: at `|dq| ≥ speed` the part of
    /// `u` along `dq` that would speed it up is removed, then `u` is scaled into
    /// `|u| ≤ acceleration`. Returns whether `u` changed.
    pub fn apply(&self, u: &mut [f64], dq: &[f64]) -> bool {
        let mut changed = false;
        if let Some(v) = self.speed {
            let s2: f64 = dq.iter().map(|x| x * x).sum();
            let along: f64 = u.iter().zip(dq).map(|(a, b)| a * b).sum();
            if s2 > 0.0 && s2 >= v * v && along > 0.0 {
                for (x, d) in u.iter_mut().zip(dq) {
                    *x -= along / s2 * d;
                }
                changed = true;
            }
        }
        if let Some(a) = self.acceleration {
            let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > a && n > 0.0 {
                for x in u.iter_mut() {
                    *x *= a / n;
                }
                changed = true;
            }
        }
        changed
    }

    /// Check both limits: finite and positive; `what` names where they came from.
    pub fn check(&self, what: &str) -> Result<(), String> {
        for (name, v) in [("acceleration", self.acceleration), ("speed", self.speed)] {
            if let Some(x) = v
                && !(x.is_finite() && x > 0.0)
            {
                return Err(format!(
                    "{what}{name}: must be a finite number > 0, got {x}"
                ));
            }
        }
        Ok(())
    }
}

/// A validated, fitted world of dimension `D`.
#[derive(Clone, Debug)]
pub struct World<const D: usize> {
    /// The world's name on the bus (the file's `name`, or its stem).
    pub name: String,
    /// Where it was loaded from.
    pub path: PathBuf,
    /// The destination `q_d`, in free space.
    pub destination: [f64; D],
    /// The outer boundary (free space is inside it).
    pub workspace: Boundary<D>,
    /// The obstacles, pairwise disjoint and inside the workspace.
    pub obstacles: Vec<Boundary<D>>,
    /// `[tuning]` from the file.
    pub tuning: TuningSpec,
    /// `[limits]` from the file: the robot's actuation limits.
    pub limits: Actuation,
}

/// A world of either dimension, as loaded from a file.
#[derive(Clone, Debug)]
pub enum AnyWorld {
    /// A planar world.
    D2(World<2>),
    /// A spatial world.
    D3(World<3>),
}

impl<const D: usize> World<D> {
    /// Whether the workspace and every obstacle is a ball: a Koditschek–Rimon sphere world,
    /// served without the purging map.
    pub fn is_sphere_world(&self) -> bool {
        self.obstacles.iter().all(|o| o.parent.is_none())
            && matches!(self.workspace.implicit, Implicit::Ball { .. })
            && self
                .obstacles
                .iter()
                .all(|o| matches!(o.implicit, Implicit::Ball { .. }))
    }

    /// The number of obstacles counting a compound one once: the roots and simple ones.
    pub fn compounds(&self) -> usize {
        self.obstacles.iter().filter(|o| o.parent.is_none()).count()
    }

    /// The root part of obstacle `i`'s tree (`i` itself for simple obstacles and roots).
    pub fn root_of(&self, mut i: usize) -> usize {
        while let Some(p) = self.obstacles[i].parent {
            i = p;
        }
        i
    }

    /// Depth of obstacle `i` in its tree: 0 for simple obstacles and roots.
    pub fn depth_of(&self, mut i: usize) -> usize {
        let mut d = 0;
        while let Some(p) = self.obstacles[i].parent {
            i = p;
            d += 1;
        }
        d
    }

    /// The clearance of `q` against the true shapes: the distance to the nearest boundary
    /// (negative when `q` is inside an obstacle or outside the workspace) and which boundary
    /// it is (`None` for the workspace, `Some(i)` for obstacle `i`).
    pub fn clearance(&self, q: &[f64; D]) -> (f64, Option<usize>) {
        let mut best = (-self.workspace.truth.signed_distance(q), None);
        for (i, o) in self.obstacles.iter().enumerate() {
            let d = o.truth.signed_distance(q);
            if d < best.0 {
                best = (d, Some(i));
            }
        }
        best
    }
}

impl AnyWorld {
    /// The world's name.
    pub fn name(&self) -> &str {
        match self {
            AnyWorld::D2(w) => &w.name,
            AnyWorld::D3(w) => &w.name,
        }
    }

    /// The dimension, 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            AnyWorld::D2(_) => 2,
            AnyWorld::D3(_) => 3,
        }
    }
}

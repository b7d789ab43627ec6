//! Worlds assembled in code rather than read from a file, validated exactly as a world file
//! is (one validation path: [`WorldBuilder::build`] and [`crate::world::parse`] both end in
//! the loader's checks), and written back as a world file ([`WorldBuilder::to_toml`]) that
//! `natmo check` reads to the same world.
//!
//! ```
//! use natmo::world::builder::{WorldBuilder, shape};
//! let w = WorldBuilder::<2>::new("two_rocks")
//!     .workspace(shape::ball(&[0.0, 0.0], 10.0))
//!     .obstacle("rock", shape::ball(&[3.0, 0.0], 1.0))
//!     .obstacle("slab", shape::cuboid2(&[-3.0, 2.0], &[1.5, 0.5], 0.4))
//!     .destination([0.0, -5.0])
//!     .build()
//!     .unwrap();
//! assert_eq!(w.obstacles.len(), 2);
//! // What the loader refuses, the builder refuses, with the loader's one-line message.
//! let e = WorldBuilder::<2>::new("bad")
//!     .workspace(shape::ball(&[0.0, 0.0], 10.0))
//!     .obstacle("rock", shape::ball(&[3.0, 0.0], 1.0))
//!     .destination([3.0, 0.0])
//!     .build()
//!     .unwrap_err();
//! assert_eq!(e, "bad.toml: destination: [3, 0] is inside obstacle \"rock\"");
//! ```

use std::path::{Path, PathBuf};

use super::file::{LimitsTable, NamedShape, ShapeSpec, TuningTable, WorldFile};
use super::load::validate;
use super::{AnyWorld, World};

/// Constructors of every shape a world file has (the `[[obstacles]]` and `[workspace]`
/// tables of docs/interface.md, "World files"). Sizes are not checked here: the builder's
/// [`WorldBuilder::build`] checks them as the loader does.
pub mod shape {
    use super::super::file::{
        BallSpec, CapsuleSpec, CuboidSpec, EllipsoidSpec, MeshSpec, PolygonSpec, PolyhedronSpec,
        ShapeSpec,
    };

    /// `ball`: a disk (2-D) or ball (3-D).
    pub fn ball(center: &[f64], radius: f64) -> ShapeSpec {
        ShapeSpec::Ball(BallSpec {
            center: center.to_vec(),
            radius,
        })
    }

    /// A planar `cuboid` (a box) rotated by `angle` radians.
    pub fn cuboid2(center: &[f64], half_extents: &[f64], angle: f64) -> ShapeSpec {
        ShapeSpec::Cuboid(CuboidSpec {
            center: center.to_vec(),
            half_extents: half_extents.to_vec(),
            angle: Some(angle),
            rpy: None,
            quat: None,
        })
    }

    /// A spatial `cuboid` rotated by roll, pitch, yaw.
    pub fn cuboid3(center: &[f64], half_extents: &[f64], rpy: [f64; 3]) -> ShapeSpec {
        ShapeSpec::Cuboid(CuboidSpec {
            center: center.to_vec(),
            half_extents: half_extents.to_vec(),
            angle: None,
            rpy: Some(rpy.to_vec()),
            quat: None,
        })
    }

    /// A planar `capsule` rotated by `angle`.
    pub fn capsule2(center: &[f64], half_height: f64, radius: f64, angle: f64) -> ShapeSpec {
        ShapeSpec::Capsule(CapsuleSpec {
            center: center.to_vec(),
            half_height,
            radius,
            angle: Some(angle),
            rpy: None,
            quat: None,
        })
    }

    /// A spatial `capsule` rotated by roll, pitch, yaw.
    pub fn capsule3(center: &[f64], half_height: f64, radius: f64, rpy: [f64; 3]) -> ShapeSpec {
        ShapeSpec::Capsule(CapsuleSpec {
            center: center.to_vec(),
            half_height,
            radius,
            angle: None,
            rpy: Some(rpy.to_vec()),
            quat: None,
        })
    }

    /// A `polygon` (2-D): counter-clockwise vertices, an optional star centre.
    pub fn polygon(vertices: &[[f64; 2]], center: Option<[f64; 2]>) -> ShapeSpec {
        ShapeSpec::Polygon(PolygonSpec {
            vertices: vertices.iter().map(|v| v.to_vec()).collect(),
            center: center.map(|c| c.to_vec()),
        })
    }

    /// An `ellipse` (2-D) rotated by `angle`.
    pub fn ellipse(center: &[f64], semi_axes: &[f64], angle: f64) -> ShapeSpec {
        ShapeSpec::Ellipse(EllipsoidSpec {
            center: center.to_vec(),
            semi_axes: semi_axes.to_vec(),
            angle: Some(angle),
            rpy: None,
            quat: None,
        })
    }

    /// An `ellipsoid` (3-D) rotated by roll, pitch, yaw.
    pub fn ellipsoid(center: &[f64], semi_axes: &[f64], rpy: [f64; 3]) -> ShapeSpec {
        ShapeSpec::Ellipsoid(EllipsoidSpec {
            center: center.to_vec(),
            semi_axes: semi_axes.to_vec(),
            angle: None,
            rpy: Some(rpy.to_vec()),
            quat: None,
        })
    }

    /// A `polyhedron` (3-D): the convex hull of `points`, an optional star centre.
    pub fn polyhedron(points: &[[f64; 3]], center: Option<[f64; 3]>) -> ShapeSpec {
        ShapeSpec::Polyhedron(PolyhedronSpec {
            points: points.iter().map(|v| v.to_vec()).collect(),
            center: center.map(|c| c.to_vec()),
        })
    }

    /// A `mesh` (3-D): an OBJ or STL file relative to the world's folder (see
    /// [`super::WorldBuilder::path`]), scaled, then placed by `rpy` and `translation`.
    pub fn mesh(file: &str, scale: f64, translation: [f64; 3], rpy: [f64; 3]) -> ShapeSpec {
        ShapeSpec::Mesh(MeshSpec {
            file: file.to_string(),
            scale: Some(super::super::file::Scale::Uniform(scale)),
            center: None,
            translation: Some(translation.to_vec()),
            rpy: Some(rpy.to_vec()),
            quat: None,
        })
    }
}

/// A world of dimension `D` under construction.
#[derive(Clone, Debug)]
pub struct WorldBuilder<const D: usize> {
    name: String,
    path: Option<PathBuf>,
    destination: Option<[f64; D]>,
    workspace: Option<ShapeSpec>,
    obstacles: Vec<(String, ShapeSpec)>,
    tuning: TuningTable,
    limits: LimitsTable,
}

fn spec_json(s: &ShapeSpec) -> serde_json::Value {
    // As the loader keeps it: the table as a file would hold it (without `name`).
    toml::Value::try_from(s)
        .ok()
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or(serde_json::Value::Null)
}

impl<const D: usize> WorldBuilder<D> {
    /// A world named `name` (its name on the bus), with no workspace yet.
    pub fn new(name: &str) -> Self {
        WorldBuilder {
            name: name.to_string(),
            path: None,
            destination: None,
            workspace: None,
            obstacles: Vec::new(),
            tuning: TuningTable::default(),
            limits: LimitsTable::default(),
        }
    }

    /// The path errors name and meshes are relative to (default `<name>.toml` in the current
    /// folder).
    pub fn path(mut self, p: impl Into<PathBuf>) -> Self {
        self.path = Some(p.into());
        self
    }

    /// The workspace (free space is inside it).
    pub fn workspace(mut self, s: ShapeSpec) -> Self {
        self.workspace = Some(s);
        self
    }

    /// Add an obstacle.
    pub fn obstacle(mut self, name: &str, s: ShapeSpec) -> Self {
        self.obstacles.push((name.to_string(), s));
        self
    }

    /// The destination.
    pub fn destination(mut self, q: [f64; D]) -> Self {
        self.destination = Some(q);
        self
    }

    /// The optional `[tuning]`: the exponent `k` and the purging map's `λ` (which selects
    /// the analytic transform).
    pub fn tuning(mut self, k: Option<f64>, lambda: Option<f64>) -> Self {
        self.tuning.k = k;
        self.tuning.lambda = lambda;
        self
    }

    /// `[tuning] transform`: the star-to-sphere map (compact switches when not given, or the
    /// analytic ones when a `λ` is).
    pub fn transform(mut self, transform: super::Transform) -> Self {
        self.tuning.transform = Some(transform.name().to_string());
        self
    }

    /// The optional `[limits]`: the robot's acceleration (m/s²) and speed (m/s) limits.
    pub fn limits(mut self, acceleration: Option<f64>, speed: Option<f64>) -> Self {
        self.limits = LimitsTable {
            acceleration,
            speed,
        };
        self
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The obstacles so far, by name.
    pub fn obstacles(&self) -> &[(String, ShapeSpec)] {
        &self.obstacles
    }

    /// The path errors name.
    pub fn error_path(&self) -> PathBuf {
        self.path
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{}.toml", self.name)))
    }

    /// The world as the loader's parsed file; a missing workspace or destination is an error
    /// worded as the loader's.
    fn file(&self) -> Result<WorldFile, String> {
        let path = self.error_path();
        let Some(ws) = &self.workspace else {
            return Err(format!("{}: missing table `[workspace]`", path.display()));
        };
        let Some(dest) = self.destination else {
            return Err(format!("{}: missing key `destination`", path.display()));
        };
        Ok(WorldFile {
            name: self.name.clone(),
            dim: D,
            destination: dest.to_vec(),
            workspace: NamedShape {
                name: "workspace".into(),
                shape: ws.clone(),
                spec: spec_json(ws),
                parent: None,
            },
            obstacles: self
                .obstacles
                .iter()
                .map(|(n, s)| NamedShape {
                    name: n.clone(),
                    shape: s.clone(),
                    spec: spec_json(s),
                    parent: None,
                })
                .collect(),
            tuning: self.tuning.clone(),
            limits: self.limits.clone(),
        })
    }

    /// Validate and fit, exactly as loading the file [`WorldBuilder::to_toml`] writes would.
    pub fn build_any(&self) -> Result<AnyWorld, String> {
        let path = self.error_path();
        validate(&self.file()?, &path).map_err(|e| e.to_string())
    }

    /// The world file (TOML) describing this world: `natmo check` on it loads the same world.
    pub fn to_toml(&self) -> String {
        let mut t = toml::Table::new();
        t.insert("name".into(), toml::Value::String(self.name.clone()));
        t.insert("dim".into(), toml::Value::Integer(D as i64));
        if let Some(d) = self.destination {
            t.insert("destination".into(), floats(&d));
        }
        if let Some(ws) = &self.workspace
            && let Ok(v) = toml::Value::try_from(ws)
        {
            t.insert("workspace".into(), v);
        }
        let obs: Vec<toml::Value> = self
            .obstacles
            .iter()
            .filter_map(|(n, s)| {
                let mut v = toml::Value::try_from(s).ok()?;
                if let toml::Value::Table(tab) = &mut v {
                    tab.insert("name".into(), toml::Value::String(n.clone()));
                }
                Some(v)
            })
            .collect();
        if !obs.is_empty() {
            t.insert("obstacles".into(), toml::Value::Array(obs));
        }
        if self.tuning != TuningTable::default()
            && let Ok(v) = toml::Value::try_from(&self.tuning)
        {
            t.insert("tuning".into(), v);
        }
        if self.limits != LimitsTable::default()
            && let Ok(v) = toml::Value::try_from(&self.limits)
        {
            t.insert("limits".into(), v);
        }
        toml::to_string(&t).unwrap_or_default()
    }

    /// Write [`WorldBuilder::to_toml`] to `path`, with a leading comment.
    pub fn write(&self, path: &Path, comment: &str) -> std::io::Result<()> {
        let head: String = comment
            .lines()
            .map(|l| format!("# {l}\n"))
            .collect::<String>();
        std::fs::write(path, format!("{head}{}", self.to_toml()))
    }
}

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

impl WorldBuilder<2> {
    /// Validate and fit the planar world (the loader's checks and messages).
    pub fn build(&self) -> Result<World<2>, String> {
        match self.build_any()? {
            AnyWorld::D2(w) => Ok(w),
            AnyWorld::D3(_) => Err("internal: a planar builder built a spatial world".into()),
        }
    }
}

impl WorldBuilder<3> {
    /// Validate and fit the spatial world (the loader's checks and messages).
    pub fn build(&self) -> Result<World<3>, String> {
        match self.build_any()? {
            AnyWorld::D3(w) => Ok(w),
            AnyWorld::D2(_) => Err("internal: a spatial builder built a planar world".into()),
        }
    }
}

//! The world file format of docs/interface.md ("World files"), as serde structures, and the first
//! parsing stage: TOML syntax, known keys, types. Each table is deserialized on its own so that
//! every error names the object it is about.
//!
//! Geometry (lengths of vectors, finiteness, positivity, shape validity) is checked later by
//! [`crate::world::load`], which knows the dimension.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{Object, WorldError};

/// `scale` of a mesh: one factor or one per axis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Scale {
    /// The same factor on every axis.
    Uniform(f64),
    /// `[sx, sy, sz]`.
    PerAxis(Vec<f64>),
}

/// `shape = "ball"`: `center`, `radius`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BallSpec {
    /// Centre.
    pub center: Vec<f64>,
    /// Radius (> 0).
    pub radius: f64,
}

/// `shape = "cuboid"`: a box with `half_extents` about `center`, rotated by `angle` (2-D) or
/// `rpy`/`quat` (3-D).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CuboidSpec {
    /// Centre.
    pub center: Vec<f64>,
    /// Half side lengths along the box's own axes (> 0).
    pub half_extents: Vec<f64>,
    /// 2-D rotation, radians counter-clockwise.
    pub angle: Option<f64>,
    /// 3-D rotation `[roll, pitch, yaw]`, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub rpy: Option<Vec<f64>>,
    /// 3-D rotation as a unit quaternion `[w, x, y, z]`.
    pub quat: Option<Vec<f64>>,
}

/// `shape = "polygon"` (2-D): counter-clockwise `vertices`, optional star `center`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PolygonSpec {
    /// Vertices, counter-clockwise, without repeating the first.
    pub vertices: Vec<Vec<f64>>,
    /// The star centre; computed (centroid or kernel point) when absent.
    pub center: Option<Vec<f64>>,
}

/// `shape = "ellipse"` (2-D) or `"ellipsoid"` (3-D).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EllipsoidSpec {
    /// Centre.
    pub center: Vec<f64>,
    /// Semi-axes along the shape's own axes (> 0).
    pub semi_axes: Vec<f64>,
    /// 2-D rotation, radians counter-clockwise.
    pub angle: Option<f64>,
    /// 3-D rotation `[roll, pitch, yaw]`.
    pub rpy: Option<Vec<f64>>,
    /// 3-D rotation `[w, x, y, z]`.
    pub quat: Option<Vec<f64>>,
}

/// `shape = "capsule"`: the points within `radius` of the segment from `-half_height` to
/// `+half_height` along the local y axis, placed at `center` and rotated.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CapsuleSpec {
    /// Centre.
    pub center: Vec<f64>,
    /// Half length of the core segment (≥ 0; 0 makes a ball).
    pub half_height: f64,
    /// Radius (> 0).
    pub radius: f64,
    /// 2-D rotation, radians counter-clockwise.
    pub angle: Option<f64>,
    /// 3-D rotation `[roll, pitch, yaw]`.
    pub rpy: Option<Vec<f64>>,
    /// 3-D rotation `[w, x, y, z]`.
    pub quat: Option<Vec<f64>>,
}

/// `shape = "polyhedron"` (3-D): the convex hull of `points`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PolyhedronSpec {
    /// The points whose convex hull is the obstacle.
    pub points: Vec<Vec<f64>>,
    /// The star centre; the hull's centroid when absent.
    pub center: Option<Vec<f64>>,
}

/// `shape = "mesh"` (3-D): a closed triangle mesh from an OBJ or STL file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// The mesh file, relative to the world file's folder.
    pub file: String,
    /// Scale applied to the file's coordinates before the pose (default 1).
    pub scale: Option<Scale>,
    /// The star centre in the world frame; computed when absent.
    pub center: Option<Vec<f64>>,
    /// Translation of the pose (default 0).
    pub translation: Option<Vec<f64>>,
    /// Rotation of the pose `[roll, pitch, yaw]`.
    pub rpy: Option<Vec<f64>>,
    /// Rotation of the pose `[w, x, y, z]`.
    pub quat: Option<Vec<f64>>,
}

/// One shape of a world file, tagged by its `shape` key. Mesh vertices map to the world as
/// `x_world = R·(scale ∘ x_file) + translation`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum ShapeSpec {
    /// A ball (disk in 2-D).
    Ball(BallSpec),
    /// A box.
    Cuboid(CuboidSpec),
    /// A simple polygon (2-D).
    Polygon(PolygonSpec),
    /// An ellipse (2-D).
    Ellipse(EllipsoidSpec),
    /// An ellipsoid (3-D).
    Ellipsoid(EllipsoidSpec),
    /// A capsule.
    Capsule(CapsuleSpec),
    /// A convex polyhedron (3-D).
    Polyhedron(PolyhedronSpec),
    /// A triangle mesh file (3-D).
    Mesh(MeshSpec),
}

impl ShapeSpec {
    /// The `shape` keyword.
    pub fn keyword(&self) -> &'static str {
        match self {
            ShapeSpec::Ball(_) => "ball",
            ShapeSpec::Cuboid(_) => "cuboid",
            ShapeSpec::Polygon(_) => "polygon",
            ShapeSpec::Ellipse(_) => "ellipse",
            ShapeSpec::Ellipsoid(_) => "ellipsoid",
            ShapeSpec::Capsule(_) => "capsule",
            ShapeSpec::Polyhedron(_) => "polyhedron",
            ShapeSpec::Mesh(_) => "mesh",
        }
    }
}

/// `[tuning]`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TuningTable {
    /// The exponent `k` (≥ 1).
    pub k: Option<f64>,
    /// The purging map's `λ` (> 0; analytic or normalised switches).
    pub lambda: Option<f64>,
    /// The star-to-sphere map: `"analytic"` (the paper's `h_λ`, the default), `"normalized"` (`h_λ` on `β/(1+β)`)
    /// or `"compact"`.
    pub transform: Option<String>,
}

/// `[limits]`: the robot's actuation limits (unit mass).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimitsTable {
    /// `|u| ≤ acceleration`, m/s².
    pub acceleration: Option<f64>,
    /// `|q̇| ≤ speed`, m/s.
    pub speed: Option<f64>,
}

/// A shape from the file together with its name and its parameters as JSON.
#[derive(Clone, Debug)]
pub struct NamedShape {
    /// The obstacle's name (`obstacle-<index>` by default), `workspace` for the workspace.
    pub name: String,
    /// The parsed shape.
    pub shape: ShapeSpec,
    /// The table as written (without `name`), as JSON.
    pub spec: serde_json::Value,
    /// For a part of a compound obstacle (`parts = [...]`): the index (among the file's
    /// obstacles, every part counted) of the part it is attached to; `None` for a simple
    /// obstacle, a compound's root part and the workspace.
    pub parent: Option<usize>,
}

/// A world file after the first parsing stage (syntax and types checked).
#[derive(Clone, Debug)]
pub struct WorldFile {
    /// `name`, or the file stem.
    pub name: String,
    /// `dim`: 2 or 3.
    pub dim: usize,
    /// `destination` (length unchecked).
    pub destination: Vec<f64>,
    /// `[workspace]`.
    pub workspace: NamedShape,
    /// `[[obstacles]]`, in file order.
    pub obstacles: Vec<NamedShape>,
    /// `[tuning]`.
    pub tuning: TuningTable,
    /// `[limits]`.
    pub limits: LimitsTable,
}

const TOP_KEYS: [&str; 7] = [
    "name",
    "dim",
    "destination",
    "workspace",
    "obstacles",
    "tuning",
    "limits",
];

/// A TOML error as one line: the message and, when known, `line L, column C`.
fn toml_message(err: &toml::de::Error, text: &str) -> String {
    let msg = err.message().trim().to_string();
    match err.span() {
        Some(span) if span.start <= text.len() => {
            let before = &text[..span.start];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {col}: {msg}")
        }
        _ => msg,
    }
}

/// A serde message for a table deserialized on its own (no spans): tidy it to one line.
fn value_message(err: &toml::de::Error) -> String {
    err.message().trim().to_string()
}

/// Parse the text of a world file (syntax, keys and types; not geometry).
pub fn parse_file(text: &str, path: &Path) -> Result<WorldFile, WorldError> {
    let file_err = |reason: String| WorldError::new(path, Object::File, reason);
    let table: toml::Table = toml::from_str(text)
        .map_err(|e| file_err(format!("not a valid TOML file: {}", toml_message(&e, text))))?;

    for key in table.keys() {
        if !TOP_KEYS.contains(&key.as_str()) {
            return Err(file_err(format!(
                "unknown key `{key}` (expected one of: {})",
                TOP_KEYS.join(", ")
            )));
        }
    }

    let name = match table.get("name") {
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "world".to_string()),
        // Emptiness is checked with the geometry (super::load::validate), for built worlds too.
        Some(toml::Value::String(s)) => s.clone(),
        Some(v) => {
            return Err(WorldError::new(
                path,
                Object::Key("name".into()),
                format!("must be a string, not {}", v.type_str()),
            ));
        }
    };

    let dim_err = |r: String| WorldError::new(path, Object::Key("dim".into()), r);
    let dim = match table.get("dim") {
        None => return Err(file_err("missing key `dim` (2 or 3)".into())),
        Some(toml::Value::Integer(2)) => 2,
        Some(toml::Value::Integer(3)) => 3,
        Some(toml::Value::Integer(d)) => return Err(dim_err(format!("must be 2 or 3, not {d}"))),
        Some(v) => {
            return Err(dim_err(format!(
                "must be the integer 2 or 3, not {}",
                v.type_str()
            )));
        }
    };

    let destination = match table.get("destination") {
        None => return Err(file_err("missing key `destination`".into())),
        Some(v) => v.clone().try_into::<Vec<f64>>().map_err(|e| {
            WorldError::new(
                path,
                Object::Destination,
                format!("must be an array of {dim} numbers ({})", value_message(&e)),
            )
        })?,
    };

    let workspace = match table.get("workspace") {
        None => return Err(file_err("missing table `[workspace]`".into())),
        Some(toml::Value::Table(t)) => {
            if t.contains_key("name") {
                return Err(WorldError::new(
                    path,
                    Object::Workspace,
                    "unknown key `name` (the workspace has no name)",
                ));
            }
            parse_shape(t, "workspace".into(), path, Object::Workspace)?
        }
        Some(v) => {
            return Err(WorldError::new(
                path,
                Object::Workspace,
                format!("must be a table, not {}", v.type_str()),
            ));
        }
    };

    let mut obstacles = Vec::new();
    match table.get("obstacles") {
        None => {}
        Some(toml::Value::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                let default = format!("obstacle-{i}");
                let toml::Value::Table(t) = item else {
                    return Err(WorldError::new(
                        path,
                        Object::Obstacle(default),
                        format!("must be a table, not {}", item.type_str()),
                    ));
                };
                let mut t = t.clone();
                let name = match t.remove("name") {
                    None => default,
                    Some(toml::Value::String(s)) => s,
                    Some(v) => {
                        return Err(WorldError::new(
                            path,
                            Object::Obstacle(default),
                            format!("`name` must be a non-empty string, not {v}"),
                        ));
                    }
                };
                if let Some(parts) = t.remove("parts") {
                    parse_parts(parts, &t, &name, path, &mut obstacles)?;
                    continue;
                }
                let obj = Object::Obstacle(name.clone());
                obstacles.push(parse_shape(&t, name, path, obj)?);
            }
        }
        Some(v) => {
            return Err(WorldError::new(
                path,
                Object::Key("obstacles".into()),
                format!(
                    "must be an array of tables ([[obstacles]]), not {}",
                    v.type_str()
                ),
            ));
        }
    }

    let tuning = match table.get("tuning") {
        None => TuningTable::default(),
        Some(v @ toml::Value::Table(_)) => v
            .clone()
            .try_into::<TuningTable>()
            .map_err(|e| WorldError::new(path, Object::Tuning, value_message(&e)))?,
        Some(v) => {
            return Err(WorldError::new(
                path,
                Object::Tuning,
                format!("must be a table, not {}", v.type_str()),
            ));
        }
    };

    let limits = match table.get("limits") {
        None => LimitsTable::default(),
        Some(v @ toml::Value::Table(_)) => v
            .clone()
            .try_into::<LimitsTable>()
            .map_err(|e| WorldError::new(path, Object::Key("limits".into()), value_message(&e)))?,
        Some(v) => {
            return Err(WorldError::new(
                path,
                Object::Key("limits".into()),
                format!("must be a table, not {}", v.type_str()),
            ));
        }
    };

    Ok(WorldFile {
        name,
        dim,
        destination,
        workspace,
        obstacles,
        tuning,
        limits,
    })
}

fn parse_shape(
    t: &toml::Table,
    name: String,
    path: &Path,
    object: Object,
) -> Result<NamedShape, WorldError> {
    if !t.contains_key("shape") {
        return Err(WorldError::new(
            path,
            object,
            "missing key `shape` (ball, cuboid, polygon, ellipse, ellipsoid, capsule, polyhedron or mesh)",
        ));
    }
    let shape = toml::Value::Table(t.clone())
        .try_into::<ShapeSpec>()
        .map_err(|e| WorldError::new(path, object.clone(), value_message(&e)))?;
    let spec = serde_json::to_value(t).unwrap_or(serde_json::Value::Null);
    Ok(NamedShape {
        name,
        shape,
        spec,
        parent: None,
    })
}

/// `parts = [...]` of a compound obstacle `name`: each part a shape table with an optional
/// `parent` (the index of an earlier part; the root, part 0, has none; later parts default to
/// 0). Part `k` is named `<name>/<k>`.
fn parse_parts(
    parts: toml::Value,
    rest: &toml::Table,
    name: &str,
    path: &Path,
    obstacles: &mut Vec<NamedShape>,
) -> Result<(), WorldError> {
    let err = |r: String| WorldError::new(path, Object::Obstacle(name.to_string()), r);
    let stray = if rest.contains_key("shape") {
        Some("shape")
    } else {
        rest.keys().next().map(|k| k.as_str())
    };
    if let Some(k) = stray {
        return Err(err(format!(
            "unknown key `{k}` beside `parts` (a compound obstacle has only `name` and \
             `parts`; each part has its own `shape`)"
        )));
    }
    let toml::Value::Array(items) = parts else {
        return Err(err(format!(
            "`parts` must be an array of shape tables, not {}",
            parts.type_str()
        )));
    };
    if items.is_empty() {
        return Err(err("`parts` is empty (give at least one shape)".into()));
    }
    let base = obstacles.len();
    for (k, item) in items.iter().enumerate() {
        let part = format!("{name}/{k}");
        let perr = |r: String| WorldError::new(path, Object::Obstacle(part.clone()), r);
        let toml::Value::Table(t) = item else {
            return Err(perr(format!("must be a table, not {}", item.type_str())));
        };
        let mut t = t.clone();
        if t.contains_key("name") {
            return Err(perr(format!(
                "unknown key `name` (parts are named by their index: this one is \"{part}\")"
            )));
        }
        let parent = match (k, t.remove("parent")) {
            (0, None) => None,
            (0, Some(_)) => {
                return Err(perr(
                    "`parent`: part 0 is the root of the tree and has no parent".into(),
                ));
            }
            (_, None) => Some(0),
            (_, Some(toml::Value::Integer(p))) if p >= 0 && (p as usize) < k => Some(p as usize),
            (_, Some(v)) => {
                return Err(perr(format!(
                    "`parent` must be the index of an earlier part (0 to {}), not {v}",
                    k - 1
                )));
            }
        };
        let mut shape = parse_shape(&t, part.clone(), path, Object::Obstacle(part.clone()))?;
        shape.parent = parent.map(|p| base + p);
        obstacles.push(shape);
    }
    Ok(())
}

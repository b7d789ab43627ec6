//! The arm and its surroundings: the workspace-obstacle file, parry distances as functions
//! of the configuration, and their Lipschitz bound.

use nalgebra::Isometry3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;
use serde::Deserialize;

use crate::linalg::{nan_max, nan_min};
use crate::robot::Arm;
use crate::robot::collision::{ArmCollision, MeshMode, to_pose};

/// A shape around the arm, base frame, metres.
#[derive(Clone)]
pub struct WorkspaceObstacle {
    /// Its name (from the file).
    pub name: String,
    /// The shape.
    pub shape: SharedShape,
    /// Its pose in the base frame.
    pub pose: Pose,
}

/// `[[obstacles]]`, as in world files, or the older `[[obstacle]]` (one or the other).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    obstacles: Option<Vec<ObstacleSpec>>,
    obstacle: Option<Vec<ObstacleSpec>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleSpec {
    name: Option<String>,
    shape: String,
    center: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
    radius: Option<f64>,
    half_extents: Option<[f64; 3]>,
    half_height: Option<f64>,
}

/// Parse a workspace-obstacle file (TOML): `[[obstacles]]` tables (as in world files; the
/// older spelling `[[obstacle]]` is read too, but not both in one file) with `name`, `shape`
/// (`ball` with `radius`; `cuboid` with `half_extents`; `capsule` along its z axis with
/// `radius` and `half_height`), `center` `[x, y, z]` and optional `rpy` (rad). The error is
/// one line naming the obstacle.
pub fn parse_obstacles(text: &str) -> Result<Vec<WorkspaceObstacle>, String> {
    let file: ObstacleFile = toml::from_str(text).map_err(|e| e.message().to_string())?;
    let specs = match (file.obstacles, file.obstacle) {
        (Some(_), Some(_)) => {
            return Err(
                "both [[obstacles]] and [[obstacle]] tables: write every obstacle as \
                 [[obstacles]] (the older [[obstacle]] is read only alone)"
                    .to_string(),
            );
        }
        (Some(v), None) | (None, Some(v)) => v,
        (None, None) => Vec::new(),
    };
    let mut out = Vec::new();
    for (i, o) in specs.into_iter().enumerate() {
        let name = o.name.unwrap_or_else(|| format!("obstacle-{i}"));
        let bad = |why: &str| format!("obstacle \"{name}\": {why}");
        let pos = |v: Option<f64>, key: &str| match v {
            Some(x) if x.is_finite() && x > 0.0 => Ok(x),
            Some(_) => Err(bad(&format!("{key} must be a finite number > 0"))),
            None => Err(bad(&format!("{} needs {key}", o.shape))),
        };
        if o.center.iter().chain(&o.rpy).any(|v| !v.is_finite()) {
            return Err(bad("center and rpy must be finite"));
        }
        let shape = match o.shape.as_str() {
            "ball" => SharedShape::ball(pos(o.radius, "radius")?),
            "cuboid" => {
                let h = o
                    .half_extents
                    .ok_or_else(|| bad("cuboid needs half_extents"))?;
                if h.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(bad("half_extents must be finite numbers > 0"));
                }
                SharedShape::cuboid(h[0], h[1], h[2])
            }
            "capsule" => {
                SharedShape::capsule_z(pos(o.half_height, "half_height")?, pos(o.radius, "radius")?)
            }
            s => {
                return Err(bad(&format!(
                    "unknown shape \"{s}\" (ball, cuboid, capsule)"
                )));
            }
        };
        let iso = Isometry3::from_parts(
            nalgebra::Translation3::new(o.center[0], o.center[1], o.center[2]),
            nalgebra::UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
        );
        out.push(WorkspaceObstacle {
            name,
            shape,
            pose: to_pose(&iso),
        });
    }
    Ok(out)
}

/// Read and parse a workspace-obstacle file (see [`parse_obstacles`]).
pub fn load_obstacles(path: &std::path::Path) -> Result<Vec<WorkspaceObstacle>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_obstacles(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The arm and its surroundings: parry distances as functions of `q`.
#[derive(Clone)]
pub struct Scene {
    /// The arm.
    pub arm: Arm,
    /// Its collision model.
    pub collision: ArmCollision,
    /// The workspace obstacles.
    pub obstacles: Vec<WorkspaceObstacle>,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Scene({}, {} obstacles)",
            self.arm.name,
            self.obstacles.len()
        )
    }
}

impl Scene {
    /// Build the collision model (meshes as convex hulls).
    pub fn new(arm: Arm, obstacles: Vec<WorkspaceObstacle>) -> Result<Self, String> {
        let collision = ArmCollision::new(&arm, MeshMode::ConvexHull).map_err(|e| e.to_string())?;
        if collision.parts.is_empty() {
            return Err(format!("arm \"{}\" has no collision geometry", arm.name));
        }
        Ok(Scene {
            arm,
            collision,
            obstacles,
        })
    }

    /// The number of distance sources: the workspace obstacles, then self-collision when the
    /// arm has non-adjacent link pairs.
    pub fn sources(&self) -> usize {
        self.obstacles.len() + usize::from(!self.collision.self_pairs.is_empty())
    }

    /// The name of source `j`.
    pub fn source_name(&self, j: usize) -> &str {
        self.obstacles.get(j).map_or("self", |o| o.name.as_str())
    }

    /// Parry distance of the arm at `q` to every source, m (`0` in contact).
    pub fn distances(&self, q: &[f64]) -> Vec<f64> {
        let poses = self.collision.poses(&self.arm.forward(q));
        let mut d: Vec<f64> = self
            .obstacles
            .iter()
            .map(|o| self.collision.distance_to(&poses, &o.pose, &o.shape))
            .collect();
        if !self.collision.self_pairs.is_empty() {
            d.push(self.collision.self_distance(&poses));
        }
        d
    }

    /// The smallest distance to any source, m: the collision check on the true link shapes.
    pub fn clearance(&self, q: &[f64]) -> f64 {
        self.distances(q).into_iter().fold(f64::INFINITY, nan_min)
    }
}

/// A Lipschitz bound `L` of every arm–shape distance in `q` (m per rad, Euclidean norm on
/// `q`): `√Σ L_i²`, with `L_i` the gear ratio times, for a rotary joint, the farthest any
/// collision part beyond it can be from its axis (chain offsets plus the part's bounding
/// sphere), and 1 for a prismatic joint.
pub fn lipschitz(scene: &Scene) -> f64 {
    let arm = &scene.arm;
    let mut per_dof = vec![0.0f64; arm.n()];
    for (li, link) in arm.links.iter().enumerate() {
        let Some((dof, gear)) = link.drive.gear() else {
            continue;
        };
        let reach = if link.kind.is_rotary() {
            (0..scene.collision.parts.len())
                .map(|p| part_reach(scene, li, p))
                .fold(0.0, nan_max)
        } else {
            1.0
        };
        per_dof[dof] += gear.abs() * reach;
    }
    per_dof.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// How far part `p` can move per radian (or metre) of link `li`'s joint: 0 when the joint
/// does not move it, 1 for a prismatic joint, else the farthest the part can be from the
/// joint axis (chain offsets plus the part's bounding sphere).
fn part_reach(scene: &Scene, li: usize, p: usize) -> f64 {
    let arm = &scene.arm;
    let part = &scene.collision.parts[p];
    if !arm.is_ancestor(li, part.link) {
        return 0.0;
    }
    if !arm.links[li].kind.is_rotary() {
        return 1.0;
    }
    let mut r = 0.0;
    let mut l = part.link;
    while l != li {
        r += arm.links[l].parent_from_joint.translation.vector.norm();
        l = arm.links[l].parent.unwrap_or(li);
    }
    let bs = part.shape.compute_local_bounding_sphere();
    let c = bs.center();
    r + part.link_from_shape.translation.vector.norm()
        + (c.x * c.x + c.y * c.y + c.z * c.z).sqrt()
        + bs.radius()
}

/// A Lipschitz bound of every source's distance, in the order of [`Scene::distances`]:
/// [`lipschitz`] for the workspace obstacles; for self-collision the largest over the
/// checked part pairs of `√Σ L_i²`, where a joint moving both parts of a pair (a rigid
/// motion of the pair) contributes nothing and one moving one part contributes its reach.
pub fn source_lipschitz(scene: &Scene) -> Vec<f64> {
    let arm = &scene.arm;
    let mut out = vec![lipschitz(scene); scene.obstacles.len()];
    if !scene.collision.self_pairs.is_empty() {
        let pair_bound = |&(a, b): &(usize, usize)| {
            let mut per_dof = vec![0.0f64; arm.n()];
            for (li, link) in arm.links.iter().enumerate() {
                let Some((dof, gear)) = link.drive.gear() else {
                    continue;
                };
                let (ra, rb) = (part_reach(scene, li, a), part_reach(scene, li, b));
                if ra > 0.0 && rb > 0.0 {
                    continue;
                }
                per_dof[dof] += gear.abs() * nan_max(ra, rb);
            }
            per_dof.iter().map(|v| v * v).sum::<f64>().sqrt()
        };
        out.push(
            scene
                .collision
                .self_pairs
                .iter()
                .map(pair_bound)
                .fold(0.0, nan_max),
        );
    }
    out
}

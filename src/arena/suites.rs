//! The arena's suites of worlds besides the bundled ones: `generated`, a fixed seeded set of
//! random sphere and star worlds ([`generated`]), `traps`, world files under
//! `suites/traps/` where potential fields are known to stall, and `arms`, the joint-space
//! C-space star worlds of the RR and 3-joint arms ([`ARMS`], [`arm_world`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cspace::{self, CSpaceError, CSpaceOptions, CSpaceWorld, Scene};
use crate::geometry::{Surface, TrueShape};
use crate::robot::{LoadOptions, load};
use crate::world::World;
use crate::world::builder::WorldBuilder;
use crate::world::generate::{SphereParams, StarParams, sphere_world, star_world};

/// The seed of the `generated` suite.
pub const GENERATED_SEED: u64 = 2026;

/// The folder of the `traps` suite, relative to the repository.
pub const TRAPS_DIR: &str = "suites/traps";

/// The `generated` suite: three random sphere worlds (4, 6 and 8 disks) and three random star
/// worlds (3, 4 and 5 obstacles, aspect ratio up to 3), each with the parameters that made it
/// (a one-line description, for the world file's header). Fixed seeds: the same worlds on
/// every run.
pub fn generated() -> Result<Vec<(WorldBuilder<2>, String)>, String> {
    let mut out = Vec::new();
    for (i, n) in [4usize, 6, 8].into_iter().enumerate() {
        let p = SphereParams {
            obstacles: n,
            ..SphereParams::default()
        };
        let seed = GENERATED_SEED + i as u64;
        let name = format!("gen_sphere_{n}");
        out.push((
            sphere_world(&name, &p, seed)?,
            format!("natmo::world::generate::sphere_world(\"{name}\", {p:?}, seed {seed})"),
        ));
    }
    for (i, n) in [3usize, 4, 5].into_iter().enumerate() {
        let p = StarParams {
            obstacles: n,
            ..StarParams::default()
        };
        let seed = GENERATED_SEED + 10 + i as u64;
        let name = format!("gen_star_{n}");
        out.push((
            star_world(&name, &p, seed)?,
            format!("natmo::world::generate::star_world(\"{name}\", {p:?}, seed {seed})"),
        ));
    }
    Ok(out)
}

/// One problem of the `arms` suite: an arm, its workspace obstacles and the goal
/// configuration, as `natmo cspace URDF --obstacles FILE --goal ...` takes them (paths
/// relative to the repository).
#[derive(Clone, Copy, Debug)]
pub struct ArmProblem {
    /// The URDF file.
    pub urdf: &'static str,
    /// The workspace obstacles (TOML, `[[obstacles]]`).
    pub obstacles: &'static str,
    /// The goal configuration, rad, one angle per joint.
    pub goal: &'static [f64],
}

/// The `arms` suite: the RR arm among two posts (a 2-D C-space world) and the planar
/// 3-joint arm beside one post (3-D), with the goals of docs/arms.md.
pub const ARMS: [ArmProblem; 2] = [
    ArmProblem {
        urdf: "robots/rr.urdf",
        obstacles: "robots/rr.cspace.toml",
        goal: &[0.0, 1.5],
    },
    ArmProblem {
        urdf: "robots/planar3.urdf",
        obstacles: "robots/planar3.cspace.toml",
        goal: &[1.6, 0.0, 0.0],
    },
];

/// A C-obstacle's true shape in joint-space units: the arm's parry distance to the
/// C-obstacle's sources (m) divided by `L` (m/rad), the Lipschitz bound of that distance in
/// `q`. Since the distance changes by at most `L·|Δq|`, a configuration with value `c > 0`
/// has no contact within `c` rad: the ball of that radius is free, which is what the
/// planners' [`Checker`](crate::planner::Checker) assumes when it advances along a segment
/// in steps of the clearance. Same sign as the parry distance, so contact is unchanged.
#[derive(Debug)]
struct JointClearance<const D: usize> {
    arm: Arc<dyn TrueShape<D>>,
    per_rad: f64,
}

impl<const D: usize> TrueShape<D> for JointClearance<D> {
    fn signed_distance(&self, q: &[f64; D]) -> f64 {
        self.arm.signed_distance(q) / self.per_rad
    }
    fn surface(&self) -> Option<Surface> {
        self.arm.surface()
    }
}

/// An `arms` world, ready for the arena.
#[derive(Debug)]
pub struct ArmWorld<const D: usize> {
    /// The C-space star world (named `<arm>-cspace`; its `path` is the URDF), with every
    /// C-obstacle's true shape in rad (the parry distance divided by `lipschitz`).
    pub world: World<D>,
    /// What the world is made from (the URDF's and the obstacle file's text, the goal, the
    /// options): the certificate cache's key text.
    pub key: String,
    /// The URDF, its obstacle file and the goal, in words.
    pub source: String,
    /// The arm's Lipschitz bound `L`, m/rad.
    pub lipschitz: f64,
}

/// Build the C-space star world of `p` (paths relative to `root`) with `natmo cspace`'s
/// default options, its C-obstacles' true shapes rescaled to rad. `D` must be the arm's
/// number of joints (2 or 3). Errors are one line, naming the file.
pub fn arm_world<const D: usize>(root: &Path, p: &ArmProblem) -> Result<ArmWorld<D>, String> {
    let urdf = root.join(p.urdf);
    let obstacles = root.join(p.obstacles);
    let read = |f: &Path| std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()));
    let (urdf_text, obstacle_text) = (read(&urdf)?, read(&obstacles)?);
    let arm = load(&urdf, &LoadOptions::default()).map_err(|e| e.to_string())?;
    if arm.n() != D || p.goal.len() != D {
        return Err(format!(
            "{}: {} joints and a goal of {} angles, expected {D}",
            urdf.display(),
            arm.n(),
            p.goal.len()
        ));
    }
    let ws = cspace::load_obstacles(&obstacles)?;
    let scene = Scene::new(arm, ws).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let lipschitz = cspace::lipschitz(&scene);
    let goal: [f64; D] = std::array::from_fn(|i| p.goal[i]);
    let opts = CSpaceOptions::default();
    let built =
        build_any::<D>(scene, goal, &opts).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let mut world = built.world;
    if !(lipschitz.is_finite() && lipschitz > 0.0) {
        return Err(format!(
            "{}: the arm's Lipschitz bound is {lipschitz}",
            urdf.display()
        ));
    }
    for o in &mut world.obstacles {
        o.truth = Arc::new(JointClearance {
            arm: o.truth.clone(),
            per_rad: lipschitz,
        });
    }
    world.path = PathBuf::from(p.urdf);
    let goal_words: Vec<String> = p.goal.iter().map(|g| format!("{g}")).collect();
    Ok(ArmWorld {
        key: format!(
            "natmo arena --suite arms\n{}\n{urdf_text}\n{}\n{obstacle_text}\ngoal {:?}\n{opts:?}\n\
             true shapes: parry distance / {lipschitz:e} m/rad\n",
            p.urdf, p.obstacles, p.goal
        ),
        source: format!(
            "`{}` among `{}`, goal ({})",
            p.urdf,
            p.obstacles,
            goal_words.join(", ")
        ),
        lipschitz,
        world,
    })
}

/// `cspace::build` (2 joints) or `cspace::build3` (3 joints) as one generic call.
fn build_any<const D: usize>(
    scene: Scene,
    goal: [f64; D],
    opts: &CSpaceOptions,
) -> Result<CSpaceWorld<D>, CSpaceError> {
    let any: Box<dyn std::any::Any> = match D {
        2 => Box::new(cspace::build(
            scene,
            std::array::from_fn(|i| goal[i]),
            opts,
        )?),
        3 => Box::new(cspace::build3(
            scene,
            std::array::from_fn(|i| goal[i]),
            opts,
        )?),
        _ => {
            return Err(CSpaceError::Input(format!(
                "C-space worlds have 2 or 3 joints, not {D}"
            )));
        }
    };
    any.downcast::<CSpaceWorld<D>>()
        .map(|b| *b)
        .map_err(|_| CSpaceError::Input("C-space world of the wrong dimension".into()))
}

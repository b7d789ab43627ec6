//! C-space star worlds for arms with two or three joints: the configurations in which the
//! arm touches its surroundings, sampled with parry, wrapped in smooth star-shaped
//! C-obstacles, and turned into a [`World<2>`] or [`World<3>`] in joint space that the
//! star-world tuner ([`crate::certify::tune`]) certifies like any other world. One
//! [`build`] serves both joint counts; the stars differ (trigonometric polynomials for two
//! joints, `src/cspace/fit.rs`; spherical harmonics for three, `src/cspace/three.rs`, whose
//! documentation also says what else differs in 3-D).
//!
//! Contract of [`build`] for two joints:
//!
//! - **Joint space used.** The joint box is the URDF limits, with `±limit` (default π) for an
//!   unbounded joint. The configuration space served is the ball inscribed in that box
//!   (centre the box centre, radius its smallest half-width): free space is inside it.
//! - **Sampling.** A `grid × grid` lattice of the box, spacing `h`, half-diagonal
//!   `s = h/√2`. A node is *labelled* when the arm's parry distance to some source (a
//!   workspace obstacle, or the arm itself for self-collision) is at most `L·s`, with `L` a
//!   Lipschitz bound of that distance in `q` ([`lipschitz`]). Every colliding
//!   configuration is then within `s` of a labelled node.
//! - **C-obstacles.** Labelled nodes are grouped into 8-connected components. Each component
//!   gets a centre (a deep node whose envelope is smallest) and a radial envelope: for every labelled node `p`,
//!   the disc of radius `s + margin` about `p` lies inside the fitted star. The fit is a
//!   trigonometric polynomial (least squares, then raised by a constant until it clears the
//!   envelope on every direction, with a derivative bound between checked directions), so
//!   every colliding configuration is at least `margin` inside a fitted C-obstacle.
//! - **Separability.** The fitted stars must be pairwise disjoint, inside the ball, and
//!   must leave the goal free; otherwise [`CSpaceError`] says which ones and why.
//! - **Truth.** C-obstacle `i`'s [`TrueShape`] is the arm's parry distance (m, in the
//!   workspace) to the sources in its component: positive when free, `0` in contact.
//!   Only its sign is a joint-space statement.

mod drive;
mod fit;
mod lattice;
mod scene;
mod three;

pub use drive::{NavPotential, arm_gains, drive, drive_scene, drive_scene_observed};
pub use scene::{
    Scene, WorkspaceObstacle, lipschitz, load_obstacles, parse_obstacles, source_lipschitz,
};

use std::sync::Arc;

use rayon::prelude::*;

use crate::geometry::{Implicit, TrueShape};
use crate::linalg::nan_min;
use crate::world::{Boundary, TuningSpec, World};
use lattice::{Component, Lattice, all_neighbours, axis_neighbours, components};

/// Options of [`build`].
#[derive(Clone, Debug)]
pub struct CSpaceOptions {
    /// Lattice nodes per joint.
    pub grid: usize,
    /// Extra joint-space margin around every labelled node, rad (`None`: two lattice
    /// spacings).
    pub margin: Option<f64>,
    /// Half-width used for an unbounded joint, rad.
    pub unbounded_limit: f64,
    /// Degrees of the trigonometric fit tried (the one enclosing the least area is kept).
    pub degrees: Vec<usize>,
    /// Lattice nodes per joint of a three-joint arm ([`build3`]).
    pub grid3: usize,
    /// Spherical-harmonic degrees tried by [`build3`] (the first also picks the centre).
    pub degrees3: Vec<usize>,
}

impl Default for CSpaceOptions {
    fn default() -> Self {
        CSpaceOptions {
            grid: 200,
            margin: None,
            unbounded_limit: std::f64::consts::PI,
            degrees: vec![4, 6, 8, 10, 12],
            grid3: 64,
            degrees3: vec![4, 6, 8, 10, 12],
        }
    }
}

/// Why no C-space star world could be built.
#[derive(Clone, Debug, PartialEq)]
pub enum CSpaceError {
    /// Bad input (arm, goal, options).
    Input(String),
    /// Two fitted C-obstacles overlap.
    Touch(String, String),
    /// A fitted C-obstacle leaves the joint-space ball.
    Boundary(String),
    /// The goal is inside (or within the margin of) a C-obstacle.
    Goal(String),
}

impl std::fmt::Display for CSpaceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CSpaceError::Input(s) => write!(f, "{s}"),
            CSpaceError::Touch(a, b) => write!(
                f,
                "C-obstacles {a} and {b} touch in joint space: not separable into disjoint \
                 star shapes"
            ),
            CSpaceError::Boundary(a) => write!(
                f,
                "C-obstacle {a} reaches the joint limits (the joint-space ball): not \
                 separable into star shapes inside it"
            ),
            CSpaceError::Goal(a) => {
                write!(f, "the goal configuration is inside C-obstacle {a}")
            }
        }
    }
}

impl std::error::Error for CSpaceError {}

/// One fitted C-obstacle's report (`D` joints).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CObstacleInfo<const D: usize = 2> {
    /// `c-obstacle-<i> (<sources>)`.
    pub name: String,
    /// The sources (workspace obstacles, `self`) that collide in it.
    pub sources: Vec<String>,
    /// The star centre, rad.
    #[serde(serialize_with = "crate::nav::census::arr::serialize")]
    pub center: [f64; D],
    /// Labelled lattice nodes.
    pub nodes: usize,
    /// Whether every checked ray from the centre meets the labelled set in one interval
    /// from the centre (the sampled component itself is star-shaped about the centre). When
    /// it is not, the fitted star is a star-shaped hull of it: still safe, but it blocks
    /// more free space than the component.
    pub star_shaped: bool,
    /// The fraction of rays from the centre (1440 in 2-D; the fit directions in 3-D) that
    /// meet the component in one interval.
    pub star_rays: f64,
    /// Smallest and largest fitted radius (on the check directions in 3-D), rad.
    pub radius_range: [f64; 2],
    /// The degree kept (trigonometric in 2-D, spherical harmonics in 3-D).
    pub degree: usize,
}

/// A C-space star world with its evidence (`D` joints).
#[derive(Clone, Debug)]
pub struct CSpaceWorld<const D: usize = 2> {
    /// The world in joint space (workspace: the joint ball; obstacles: the C-obstacles).
    pub world: World<D>,
    /// The arm and its surroundings.
    pub scene: Arc<Scene>,
    /// One report per C-obstacle, in the order of `world.obstacles`.
    pub info: Vec<CObstacleInfo<D>>,
    /// Lattice spacing `h`, rad.
    pub spacing: f64,
    /// The Lipschitz bound used, m/rad.
    pub lipschitz: f64,
    /// The margin used, rad.
    pub margin: f64,
    /// Parry queries made.
    pub queries: usize,
}

/// One fitted three-joint C-obstacle's report.
pub type CObstacleInfo3 = CObstacleInfo<3>;

/// A three-joint C-space star world with its evidence.
pub type CSpaceWorld3 = CSpaceWorld<3>;

/// The joint-space ball, as a true shape.
#[derive(Debug)]
struct BallTruth<const D: usize> {
    center: [f64; D],
    radius: f64,
}

impl<const D: usize> TrueShape<D> for BallTruth<D> {
    fn signed_distance(&self, q: &[f64; D]) -> f64 {
        crate::linalg::dist(q, &self.center) - self.radius
    }
}

/// The true C-obstacle: the arm's distance to the sources of one component.
#[derive(Debug)]
struct ArmTruth {
    scene: Arc<Scene>,
    sources: Vec<usize>,
}

impl<const D: usize> TrueShape<D> for ArmTruth {
    fn signed_distance(&self, q: &[f64; D]) -> f64 {
        let d = self.scene.distances(q);
        self.sources
            .iter()
            .map(|&j| d[j])
            .fold(f64::INFINITY, nan_min)
    }
}

/// A fitted C-obstacle boundary.
struct Star<const D: usize> {
    center: [f64; D],
    implicit: Implicit<D>,
    /// Smallest and largest `r̂`, rad.
    range: [f64; 2],
    degree: usize,
    /// Largest radial error of the least-squares fit, rad.
    lsq_error: f64,
    /// The constant added to clear the envelope, rad.
    raise: f64,
    /// [`CObstacleInfo::star_rays`].
    star_rays: f64,
}

/// The distance between joint-space points: `hypot` for two joints (as their construction
/// has always measured it), the Euclidean norm of the difference otherwise.
fn dist<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    if D == 2 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    } else {
        crate::linalg::dist(a, b)
    }
}

/// Sample, fit and check the C-space star world of an arm with `D` joints (2 or 3) toward
/// `goal` (see the module documentation; for three joints, `src/cspace/three.rs`).
pub fn build<const D: usize>(
    scene: Scene,
    goal: [f64; D],
    opts: &CSpaceOptions,
) -> Result<CSpaceWorld<D>, CSpaceError> {
    if D != 2 && D != 3 {
        return Err(CSpaceError::Input(format!(
            "C-space worlds have 2 or 3 joints, not {D}"
        )));
    }
    let arm = &scene.arm;
    if arm.n() != D {
        let (name, n) = (&arm.name, arm.n());
        return Err(CSpaceError::Input(if D == 2 {
            format!("build needs an arm with 2 joints (build3 takes 3); \"{name}\" has {n}")
        } else {
            format!("build3 needs an arm with 3 joints; \"{name}\" has {n}")
        }));
    }
    let (grid, degrees) = if D == 2 {
        (opts.grid, &opts.degrees)
    } else {
        (opts.grid3, &opts.degrees3)
    };
    let (max_grid, max_degree) = if D == 2 { (4000, 32) } else { (160, 12) };
    if !(8..=max_grid).contains(&grid)
        || degrees.is_empty()
        || degrees.iter().any(|d| !(1..=max_degree).contains(d))
    {
        return Err(CSpaceError::Input(if D == 2 {
            "grid must be in 8..=4000 and the degrees in 1..=32".into()
        } else {
            "grid3 must be in 8..=160 and degrees3 in 1..=12".into()
        }));
    }
    let bounds = joint_box(&scene, opts)?;
    let c0: [f64; D] = std::array::from_fn(|a| 0.5 * (bounds[a].0 + bounds[a].1));
    let r0 = bounds
        .iter()
        .map(|b| 0.5 * (b.1 - b.0))
        .fold(f64::INFINITY, nan_min);
    if !(r0 > 0.0) || goal.iter().any(|v| !v.is_finite()) {
        return Err(CSpaceError::Input("degenerate joint box or goal".into()));
    }
    if dist(&goal, &c0) >= r0 {
        let list = |p: &[f64; D]| p.map(|v| v.to_string()).join(", ");
        return Err(CSpaceError::Input(format!(
            "goal ({}) is outside the joint-space ball (centre ({}), radius {r0:.4})",
            list(&goal),
            list(&c0)
        )));
    }
    let lip = lipschitz(&scene);
    // Two joints: one bound for every source; three: per source (self-collision ignores the
    // joints that move both parts of a pair rigidly).
    let lips = if D == 2 {
        vec![lip; scene.sources()]
    } else {
        source_lipschitz(&scene)
    };
    let n = grid;
    let h = (0..D)
        .map(|a| (bounds[a].1 - bounds[a].0) / (n - 1) as f64)
        .fold(0.0, f64::max);
    let lat = Lattice {
        n: std::array::from_fn(|a| ((bounds[a].1 - bounds[a].0) / h).round() as usize + 1),
        lo: std::array::from_fn(|a| bounds[a].0),
        h,
    };
    // The half-diagonal of a lattice cell.
    let s = if D == 2 {
        h * std::f64::consts::FRAC_1_SQRT_2
    } else {
        h * 3f64.sqrt() / 2.0
    };
    let margin = opts.margin.unwrap_or(2.0 * h);
    let pad = s + margin;
    // Labels: a bit mask of the sources within L·s of the node.
    let labels: Vec<u64> = (0..lat.len())
        .into_par_iter()
        .map(|k| {
            scene
                .distances(&lat.point(k))
                .iter()
                .enumerate()
                .filter(|(j, d)| **d <= lips[*j] * s)
                .fold(0u64, |m, (j, _)| m | (1u64 << j))
        })
        .collect();
    let queries = lat.len();
    // 8-connected components in 2-D, 6-connected in 3-D.
    let links = if D == 2 {
        all_neighbours::<D>()
    } else {
        axis_neighbours::<D>()
    };
    let (comp, comps) = components(&lat, &labels, &links);
    let dirs = (D == 3).then(three::Dirs::<D>::new);
    let scene = Arc::new(scene);
    let mut obstacles = Vec::new();
    let mut info = Vec::new();
    for (id, members) in comps.iter().enumerate() {
        let pts: Vec<[f64; D]> = members.iter().map(|&k| lat.point(k)).collect();
        // Irrelevant when every padded node lies outside the ball (2-D), or when no node is
        // within `s` of it (3-D: every colliding configuration in the ball has a labelled
        // node within `s`; the margin is not needed beyond the joint limits, which bound
        // free space themselves).
        let reach = if D == 2 { pad } else { s };
        if pts.iter().all(|p| dist(p, &c0) > r0 + reach) {
            continue;
        }
        let idx = obstacles.len();
        let mask = members.iter().fold(0u64, |m, &k| m | labels[k]);
        let sources: Vec<usize> = (0..scene.sources())
            .filter(|j| mask >> j & 1 == 1)
            .collect();
        let names: Vec<String> = sources
            .iter()
            .map(|&j| scene.source_name(j).to_string())
            .collect();
        let name = format!("c-obstacle-{idx} ({})", names.join(", "));
        let component = Component {
            lat: &lat,
            comp: &comp,
            id,
            members,
            pts: &pts,
        };
        let star = match &dirs {
            None => fit::trig_star(&component, pad, degrees),
            Some(d) => three::harmonic_star(&component, pad, margin, degrees, d)
                .ok_or_else(|| CSpaceError::Boundary(name.clone()))?,
        };
        let center = star.center;
        let truth: Arc<dyn TrueShape<D>> = Arc::new(ArmTruth {
            scene: scene.clone(),
            sources,
        });
        info.push(CObstacleInfo {
            name: name.clone(),
            sources: names.clone(),
            center,
            nodes: members.len(),
            star_shaped: star.star_rays >= 1.0,
            star_rays: star.star_rays,
            radius_range: star.range,
            degree: star.degree,
        });
        obstacles.push(Boundary {
            name,
            shape: "c-obstacle".into(),
            implicit: star.implicit,
            exact: false,
            rho: star.range[0],
            fit_error: star.lsq_error,
            margin: star.raise,
            truth,
            spec: serde_json::json!({ "center": center.to_vec(), "sources": names, "nodes": members.len() }),
            parent: None,
            junction: None,
        });
    }
    let check_dirs = match dirs {
        None => fit::check_directions::<D>(),
        Some(d) => d.verify,
    };
    check_separable(&obstacles, &check_dirs, c0, r0, goal)?;
    let workspace = Boundary {
        name: "joint-limits".into(),
        shape: "ball".into(),
        implicit: Implicit::Ball {
            center: c0,
            radius: r0,
        },
        exact: true,
        rho: r0,
        fit_error: 0.0,
        margin: 0.0,
        truth: Arc::new(BallTruth {
            center: c0,
            radius: r0,
        }),
        spec: serde_json::json!({ "center": c0.to_vec(), "radius": r0 }),
        parent: None,
        junction: None,
    };
    // Three joints: the paper's analytic switches, not the compact default. A three-joint
    // C-obstacle is long and thin about its centre (the planar arm's post: radii 0.67–2.54
    // rad), and a goal near it caps the compact collar at half its β there (ε = 0.13), so in
    // the far directions the collar squeezes the model's band twelvefold (det Dh ≈ 13) and
    // the model's saddle into a layer the speed-limited law cannot follow at the arm's a_max
    // (docs/theory.md, "Compact switches", what direction-dependent collars would change).
    // The analytic map certifies these worlds (sampled).
    let tuning = if D == 2 {
        TuningSpec::default()
    } else {
        TuningSpec {
            transform: Some(crate::nav::Transform::Analytic),
            ..TuningSpec::default()
        }
    };
    let world = World {
        name: format!("{}-cspace", scene.arm.name),
        path: std::path::PathBuf::new(),
        destination: goal,
        workspace,
        obstacles,
        tuning,
        limits: Default::default(),
    };
    Ok(CSpaceWorld {
        world,
        scene,
        info,
        spacing: h,
        lipschitz: lip,
        margin,
        queries,
    })
}

/// [`build`] for three joints (the name it had before `build` served both).
pub fn build3(
    scene: Scene,
    goal: [f64; 3],
    opts: &CSpaceOptions,
) -> Result<CSpaceWorld3, CSpaceError> {
    build(scene, goal, opts)
}

/// Containment in the ball, a free goal and pairwise disjointness, on the boundary points of
/// each fitted star along `dirs`.
fn check_separable<const D: usize>(
    obs: &[Boundary<D>],
    dirs: &[[f64; D]],
    c0: [f64; D],
    r0: f64,
    goal: [f64; D],
) -> Result<(), CSpaceError> {
    let pts: Vec<Vec<[f64; D]>> = obs
        .iter()
        .map(|o| {
            let c = o.implicit.center();
            dirs.iter()
                .map(|u| {
                    let r = o.implicit.radius(u);
                    std::array::from_fn(|a| c[a] + r * u[a])
                })
                .collect()
        })
        .collect();
    for (i, o) in obs.iter().enumerate() {
        if pts[i].iter().any(|p| dist(p, &c0) >= r0) {
            return Err(CSpaceError::Boundary(o.name.clone()));
        }
        if o.implicit.beta(&goal) <= 0.0 {
            return Err(CSpaceError::Goal(o.name.clone()));
        }
        for (j, p) in obs.iter().enumerate().skip(i + 1) {
            let overlap = pts[i].iter().any(|q| p.implicit.beta(q) <= 0.0)
                || pts[j].iter().any(|q| o.implicit.beta(q) <= 0.0)
                || p.implicit.beta(&o.implicit.center()) <= 0.0;
            if overlap {
                return Err(CSpaceError::Touch(o.name.clone(), p.name.clone()));
            }
        }
    }
    Ok(())
}

/// The checks of [`build`] for both joint counts (margin, number of collision sources), and the joint
/// box: each joint's limits, an unbounded side clipped to `±opts.unbounded_limit`.
pub(crate) fn joint_box(
    scene: &Scene,
    opts: &CSpaceOptions,
) -> Result<Vec<(f64, f64)>, CSpaceError> {
    if opts.margin.is_some_and(|m| !(m.is_finite() && m >= 0.0)) {
        return Err(CSpaceError::Input(
            "margin must be a finite number ≥ 0".into(),
        ));
    }
    if scene.sources() > 64 {
        return Err(CSpaceError::Input(format!(
            "{} collision sources (workspace obstacles and self-collision): at most 64",
            scene.sources()
        )));
    }
    let bounds: Vec<(f64, f64)> = scene
        .arm
        .dofs
        .iter()
        .map(|d| {
            let lo = if d.lower.is_finite() {
                d.lower
            } else {
                -opts.unbounded_limit
            };
            let hi = if d.upper.is_finite() {
                d.upper
            } else {
                opts.unbounded_limit
            };
            (lo, hi)
        })
        .collect();
    Ok(bounds)
}

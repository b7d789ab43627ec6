//! C-space star worlds for planar-chart arms with two joints: the configurations in which the
//! arm touches its surroundings, sampled with parry, wrapped in smooth star-shaped
//! C-obstacles, and turned into a [`World<2>`] in joint space that the star-world tuner
//! ([`crate::certify::tune`]) certifies like any other world. Three-joint arms get the
//! same construction in 3-D from [`build3`] (a [`World<3>`] of spherical-harmonic stars).
//!
//! Contract of [`build`]:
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
mod scene;
mod three;

pub use drive::{NavPotential, arm_gains, drive, drive_scene, drive_scene_observed};
pub use scene::{
    Scene, WorkspaceObstacle, lipschitz, load_obstacles, parse_obstacles, source_lipschitz,
};
pub use three::{CObstacleInfo3, CSpaceWorld3, build3};

use std::sync::Arc;

use rayon::prelude::*;

use crate::geometry::{Implicit, TrueShape};
use crate::linalg::nan_min;
use crate::world::{Boundary, TuningSpec, World};
use fit::{best_center, check_separable, envelope, star_check};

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

#[derive(Debug)]
struct BallTruth {
    center: [f64; 2],
    radius: f64,
}

impl TrueShape<2> for BallTruth {
    fn signed_distance(&self, q: &[f64; 2]) -> f64 {
        ((q[0] - self.center[0]).powi(2) + (q[1] - self.center[1]).powi(2)).sqrt() - self.radius
    }
}

/// The true C-obstacle: the arm's distance to the sources of one component.
#[derive(Debug)]
struct ArmTruth {
    scene: Arc<Scene>,
    sources: Vec<usize>,
}

impl TrueShape<2> for ArmTruth {
    fn signed_distance(&self, q: &[f64; 2]) -> f64 {
        let d = self.scene.distances(q);
        self.sources
            .iter()
            .map(|&j| d[j])
            .fold(f64::INFINITY, nan_min)
    }
}

/// Sample, fit and check the C-space star world of a two-joint arm toward `goal`.
pub fn build(
    scene: Scene,
    goal: [f64; 2],
    opts: &CSpaceOptions,
) -> Result<CSpaceWorld, CSpaceError> {
    let arm = &scene.arm;
    if arm.n() != 2 {
        return Err(CSpaceError::Input(format!(
            "build needs an arm with 2 joints (build3 takes 3); \"{}\" has {}",
            arm.name,
            arm.n()
        )));
    }
    if !(8..=4000).contains(&opts.grid)
        || opts.degrees.is_empty()
        || opts.degrees.iter().any(|d| !(1..=32).contains(d))
    {
        return Err(CSpaceError::Input(
            "grid must be in 8..=4000 and the degrees in 1..=32".into(),
        ));
    }
    let bounds = joint_box(&scene, opts)?;
    let c0 = [
        0.5 * (bounds[0].0 + bounds[0].1),
        0.5 * (bounds[1].0 + bounds[1].1),
    ];
    let r0 = bounds
        .iter()
        .map(|b| 0.5 * (b.1 - b.0))
        .fold(f64::INFINITY, nan_min);
    if !(r0 > 0.0) || goal.iter().any(|v| !v.is_finite()) {
        return Err(CSpaceError::Input("degenerate joint box or goal".into()));
    }
    if (goal[0] - c0[0]).hypot(goal[1] - c0[1]) >= r0 {
        return Err(CSpaceError::Input(format!(
            "goal ({}, {}) is outside the joint-space ball (centre ({}, {}), radius {r0:.4})",
            goal[0], goal[1], c0[0], c0[1]
        )));
    }
    let lip = lipschitz(&scene);
    let n = opts.grid;
    let h = (0..2)
        .map(|i| (bounds[i].1 - bounds[i].0) / (n - 1) as f64)
        .fold(0.0, f64::max);
    let node = |i: usize, j: usize| [bounds[0].0 + i as f64 * h, bounds[1].0 + j as f64 * h];
    let (n0, n1) = (
        ((bounds[0].1 - bounds[0].0) / h).round() as usize + 1,
        ((bounds[1].1 - bounds[1].0) / h).round() as usize + 1,
    );
    let s = h * std::f64::consts::FRAC_1_SQRT_2;
    let margin = opts.margin.unwrap_or(2.0 * h);
    let pad = s + margin;
    // Labels: a bit mask of the sources within L·s of the node.
    let labels: Vec<u64> = (0..n0 * n1)
        .into_par_iter()
        .map(|k| {
            let q = node(k / n1, k % n1);
            scene
                .distances(&q)
                .iter()
                .enumerate()
                .filter(|(_, d)| **d <= lip * s)
                .fold(0u64, |m, (j, _)| m | (1u64 << j))
        })
        .collect();
    let queries = n0 * n1;
    // 8-connected components.
    let mut comp = vec![usize::MAX; n0 * n1];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for start in 0..n0 * n1 {
        if labels[start] == 0 || comp[start] != usize::MAX {
            continue;
        }
        let id = comps.len();
        let mut members = vec![start];
        comp[start] = id;
        let mut head = 0;
        while head < members.len() {
            let k = members[head];
            head += 1;
            let (i, j) = ((k / n1) as isize, (k % n1) as isize);
            for (di, dj) in [
                (-1, -1),
                (-1, 0),
                (-1, 1),
                (0, -1),
                (0, 1),
                (1, -1),
                (1, 0),
                (1, 1),
            ] {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= n0 as isize || b >= n1 as isize {
                    continue;
                }
                let kk = a as usize * n1 + b as usize;
                if labels[kk] != 0 && comp[kk] == usize::MAX {
                    comp[kk] = id;
                    members.push(kk);
                }
            }
        }
        comps.push(members);
    }
    let scene = Arc::new(scene);
    let mut obstacles = Vec::new();
    let mut info = Vec::new();
    for members in &comps {
        let pts: Vec<[f64; 2]> = members.iter().map(|&k| node(k / n1, k % n1)).collect();
        // Irrelevant when every padded node lies outside the ball.
        if pts
            .iter()
            .all(|p| (p[0] - c0[0]).hypot(p[1] - c0[1]) > r0 + pad)
        {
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
        let center = best_center(members, &comp, n0, n1, &pts, pad);
        let envelope = envelope(&pts, center, pad);
        let f = fit::fit(&envelope, center, &opts.degrees);
        let lo_hi = f.range;
        let star = star_check(
            members,
            &comp,
            center,
            &envelope,
            n0,
            n1,
            h,
            bounds[0].0,
            bounds[1].0,
        );
        let truth: Arc<dyn TrueShape<2>> = Arc::new(ArmTruth {
            scene: scene.clone(),
            sources,
        });
        info.push(CObstacleInfo {
            name: name.clone(),
            sources: names.clone(),
            center,
            nodes: members.len(),
            star_shaped: star >= 1.0,
            star_rays: star,
            radius_range: lo_hi,
            degree: f.degree,
        });
        obstacles.push(Boundary {
            name,
            shape: "c-obstacle".into(),
            implicit: f.implicit,
            exact: false,
            rho: lo_hi[0],
            fit_error: f.lsq_error,
            margin: f.raise,
            truth,
            spec: serde_json::json!({ "center": center, "sources": names, "nodes": members.len() }),
            parent: None,
            junction: None,
        });
    }
    check_separable(&obstacles, c0, r0, goal)?;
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
        spec: serde_json::json!({ "center": c0, "radius": r0 }),
        parent: None,
        junction: None,
    };
    let world = World {
        name: format!("{}-cspace", scene.arm.name),
        path: std::path::PathBuf::new(),
        destination: goal,
        workspace,
        obstacles,
        tuning: TuningSpec::default(),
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

/// The checks `build` and `build3` share (margin, number of collision sources), and the joint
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

//! Motion planners behind one interface, in the mould of OMPL's: a [`Problem`] (a world, a
//! start, a goal), a [`Termination`] condition (wall time and iterations), a [`Plan`] with its
//! [`Status`], declared [`Param`]eters with defaults, and seeded randomness (the same seed
//! gives the same plan, whatever the machine's thread count: planners are single-threaded).
//!
//! Every planner checks motions with the same [`Checker`]: parry's signed distance to the true
//! shapes of the world, with conservative advancement along segments (a ball of radius the
//! clearance around a free point is free, so a segment is walked in steps of the clearance;
//! no resolution can step over a thin obstacle; in a sphere world, the segment's exact distance
//! to each ball in closed form). Planners never know they are compared: the
//! arena (`natmo arena`) and the service (`natmo/plan/{planner}/{world}`) call them alike.
//!
//! | planner | what it is |
//! | --- | --- |
//! | [`navfn`] | the certified navigation function, its integral curve from the natural-motion closed loop |
//! | [`apf`] | Khatib's artificial potential field: quadratic attraction, repulsion within an influence distance, gradient descent |
//! | [`rrt_connect`] | Kuffner–LaValle RRT-Connect with random shortcutting |
//! | [`prm`] | the probabilistic roadmap, lazy (edges checked only on candidate paths), k-nearest, A* over the roadmap, random shortcutting |
//! | [`astar`] | A* on an 8-connected (2-D) or 26-connected (3-D) occupancy grid, through the `pathfinding` crate |

pub mod apf;
pub mod astar;
pub mod disturb;
pub mod execute;
pub mod navfn;
pub mod prm;
pub mod registry;
pub mod rrt_connect;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::world::{Actuation, World};

/// How a planning query ended (OMPL's planner statuses, and the service's `status`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// A path from the start to the goal.
    Exact,
    /// A path from the start that ends short of the goal (the closest point reached).
    Approximate,
    /// The termination condition came first, with no path.
    Timeout,
    /// The start is not in free space.
    InvalidStart,
    /// The goal is not in free space.
    InvalidGoal,
    /// The planner established that there is no path (e.g. a grid search exhausted).
    Infeasible,
}

impl Status {
    /// The name on the wire and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Status::Exact => "exact",
            Status::Approximate => "approximate",
            Status::Timeout => "timeout",
            Status::InvalidStart => "invalid_start",
            Status::InvalidGoal => "invalid_goal",
            Status::Infeasible => "infeasible",
        }
    }
}

/// When a planner must stop: whichever comes first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Termination {
    /// Wall-clock seconds.
    pub time_s: f64,
    /// Iterations of the planner's main loop (samples, expansions, descent steps).
    pub iterations: usize,
}

impl Default for Termination {
    fn default() -> Self {
        Termination {
            time_s: 5.0,
            iterations: 1_000_000,
        }
    }
}

/// A running [`Termination`].
#[derive(Clone, Copy, Debug)]
pub struct Clock {
    t0: Instant,
    limit: Termination,
    /// Iterations counted so far.
    pub iterations: usize,
}

impl Clock {
    /// Start counting.
    pub fn start(limit: Termination) -> Clock {
        Clock {
            t0: Instant::now(),
            limit,
            iterations: 0,
        }
    }

    /// Count one iteration; `true` when the planner must stop.
    pub fn tick(&mut self) -> bool {
        self.iterations += 1;
        self.iterations > self.limit.iterations
            || (self.iterations.is_multiple_of(64) && self.elapsed() > self.limit.time_s)
    }

    /// Seconds since the start.
    pub fn elapsed(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }
}

/// A planning problem: reach `goal` from `start` in `world`, inside the box `[lo, hi]`.
#[derive(Clone, Copy, Debug)]
pub struct Problem<'a, const D: usize> {
    /// The world (its true shapes are the obstacles).
    pub world: &'a World<D>,
    /// The start.
    pub start: [f64; D],
    /// The goal.
    pub goal: [f64; D],
    /// Sampling box, lower corner.
    pub lo: [f64; D],
    /// Sampling box, upper corner.
    pub hi: [f64; D],
    /// A path ending within this distance of the goal is exact.
    pub tolerance: f64,
    /// The robot's actuation limits, the same for every planner's execution (both set).
    pub limits: Actuation,
}

impl<'a, const D: usize> Problem<'a, D> {
    /// A problem in `world` with the workspace's bounding box and a tolerance of 1e-3 of its
    /// size.
    pub fn new(world: &'a World<D>, start: [f64; D], goal: [f64; D]) -> Self {
        // The census region's box and scale, without its seeds (this runs per query).
        let (c0, r0) = (world.workspace.implicit.center(), world.workspace.rho);
        Problem {
            world,
            start,
            goal,
            lo: c0.map(|c| c - r0),
            hi: c0.map(|c| c + r0),
            tolerance: 1e-3 * r0.max(1e-9),
            limits: execute::resolve(world.limits, r0),
        }
    }

    /// The same problem with other actuation limits (unset ones keep the problem's).
    pub fn with_limits(mut self, l: Actuation) -> Self {
        self.limits = self.limits.or(l);
        self
    }

    /// The box's diagonal.
    pub fn extent(&self) -> f64 {
        dist(&self.lo, &self.hi)
    }

    /// The status a planner returns before planning, when the start or goal is not free.
    pub fn check_endpoints(&self, c: &Checker<D>) -> Option<Status> {
        if !c.is_valid(&self.start) {
            Some(Status::InvalidStart)
        } else if !c.is_valid(&self.goal) {
            Some(Status::InvalidGoal)
        } else {
            None
        }
    }
}

/// What a planner returns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan<const D: usize> {
    /// How it ended.
    pub status: Status,
    /// Waypoints from the start (empty without a path); consecutive waypoints are joined by
    /// straight, checked segments.
    #[serde(serialize_with = "ser_path")]
    pub path: Vec<[f64; D]>,
    /// The path's length.
    pub length: f64,
    /// Wall-clock seconds spent planning.
    pub time_s: f64,
    /// Iterations of the main loop.
    pub iterations: usize,
}

fn ser_path<S: serde::Serializer, const D: usize>(p: &[[f64; D]], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(p.len()))?;
    for q in p {
        seq.serialize_element(&q[..])?;
    }
    seq.end()
}

impl<const D: usize> Plan<D> {
    /// A plan with no path.
    pub fn fail(status: Status, clock: &Clock) -> Self {
        Plan {
            status,
            path: Vec::new(),
            length: 0.0,
            time_s: clock.elapsed(),
            iterations: clock.iterations,
        }
    }

    /// A plan along `path`.
    pub fn with_path(status: Status, path: Vec<[f64; D]>, clock: &Clock) -> Self {
        Plan {
            status,
            length: path_length(&path),
            path,
            time_s: clock.elapsed(),
            iterations: clock.iterations,
        }
    }
}

/// A declared parameter: name, default, meaning.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Param {
    /// Its name (as in `natmo arena --param` and `natmo/plan` requests).
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it means.
    pub doc: &'static str,
}

/// A motion planner.
pub trait Planner<const D: usize>: Send + Sync {
    /// Its name: `navfn`, `apf`, `rrt_connect`, `astar`, `prm`.
    fn name(&self) -> &'static str;
    /// Its parameters, with the values it uses.
    fn params(&self) -> Vec<Param>;
    /// Plan. The same problem, termination and seed give the same plan (timeouts aside).
    fn solve(&self, problem: &Problem<D>, stop: Termination, seed: u64) -> Plan<D>;
    /// The planner as a feedback law, when it is one: then [`execute::execute`] runs the law
    /// itself instead of tracking its path (`None`, the default: a path planner).
    fn feedback_law(&self) -> Option<&dyn execute::FeedbackLaw<D>> {
        None
    }
}

/// The one validity checker every planner uses: a point is valid when its clearance to the
/// world's true shapes exceeds `margin` and it lies in the problem's box.
///
/// In a sphere world (a ball workspace and ball obstacles, all exact) the checks are closed
/// form: a point's clearance is its distance to each centre less the radius, and a segment is
/// free when the closest point of the segment to every obstacle centre is (the same distances
/// parry computes for balls, without the shape dispatch; for the workspace the endpoints
/// decide, the distance to a ball's boundary from inside being concave along a segment). Other
/// worlds use parry and conservative advancement.
#[derive(Clone, Debug)]
pub struct Checker<'a, const D: usize> {
    world: &'a World<D>,
    lo: [f64; D],
    hi: [f64; D],
    /// Required clearance (a robot's radius; 0 for a point).
    pub margin: f64,
    /// Smallest advancement step along a segment; a clearance below it counts as contact.
    pub min_step: f64,
    /// The balls of a sphere world, for the closed-form checks.
    balls: Option<std::sync::Arc<Balls<D>>>,
}

/// A sphere world's boundaries as plain numbers.
#[derive(Debug)]
struct Balls<const D: usize> {
    /// The workspace's centre and radius.
    workspace: ([f64; D], f64),
    /// Obstacle centres.
    centers: Vec<[f64; D]>,
    /// Obstacle radii.
    radii: Vec<f64>,
}

impl<const D: usize> Balls<D> {
    fn of(w: &World<D>) -> Option<Self> {
        let ball = |b: &crate::world::Boundary<D>| match b.implicit {
            crate::geometry::Implicit::Ball { center, radius } if b.exact => Some((center, radius)),
            _ => None,
        };
        let workspace = ball(&w.workspace)?;
        let mut centers = Vec::with_capacity(w.obstacles.len());
        let mut radii = Vec::with_capacity(w.obstacles.len());
        for o in &w.obstacles {
            let (c, r) = ball(o)?;
            centers.push(c);
            radii.push(r);
        }
        Some(Balls {
            workspace,
            centers,
            radii,
        })
    }

    /// The clearance of `q` (as [`World::clearance`]'s distance).
    fn clearance(&self, q: &[f64; D]) -> f64 {
        let (wc, wr) = self.workspace;
        let mut best = wr - dist(q, &wc);
        for (c, &r) in self.centers.iter().zip(&self.radii) {
            // Only a ball whose centre is nearer than best + r can be nearer (no square root
            // for the others).
            let d2: f64 = (0..D).map(|i| (q[i] - c[i]).powi(2)).sum();
            let reach = best + r;
            if reach <= 0.0 || d2 >= reach * reach {
                continue;
            }
            best = best.min(d2.sqrt() - r);
        }
        best
    }

    /// Whether every obstacle is farther than `s` (beyond its radius) from `q`, and the
    /// workspace boundary too.
    fn clear(&self, q: &[f64; D], s: f64) -> bool {
        self.inside_workspace(q, s)
            && self.centers.iter().zip(&self.radii).all(|(c, &r)| {
                let d2: f64 = (0..D).map(|i| (q[i] - c[i]).powi(2)).sum();
                let t = r + s;
                t < 0.0 || d2 > t * t
            })
    }

    /// Whether `q` is farther than `s` inside the workspace boundary.
    fn inside_workspace(&self, q: &[f64; D], s: f64) -> bool {
        let (wc, wr) = self.workspace;
        wr - dist(q, &wc) > s
    }

    /// Whether every point of the closed segment `ab` is farther than `s` from every
    /// obstacle (the workspace is the endpoints' business).
    fn segment_clear(&self, a: &[f64; D], b: &[f64; D], s: f64) -> bool {
        let u: [f64; D] = std::array::from_fn(|i| b[i] - a[i]);
        let uu: f64 = u.iter().map(|x| x * x).sum();
        // The segment's box, for a cheap rejection of the balls far from it.
        let lo: [f64; D] = std::array::from_fn(|i| a[i].min(b[i]));
        let hi: [f64; D] = std::array::from_fn(|i| a[i].max(b[i]));
        self.centers.iter().zip(&self.radii).all(|(c, &r)| {
            let t = r + s;
            if t < 0.0 {
                return true;
            }
            if (0..D).any(|i| c[i] < lo[i] - t || c[i] > hi[i] + t) {
                return true;
            }
            let ac: [f64; D] = std::array::from_fn(|i| c[i] - a[i]);
            let k = if uu > 0.0 {
                ((0..D).map(|i| ac[i] * u[i]).sum::<f64>() / uu).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d2: f64 = (0..D).map(|i| (ac[i] - k * u[i]).powi(2)).sum();
            d2 > t * t
        })
    }
}

impl<'a, const D: usize> Checker<'a, D> {
    /// The checker of a problem.
    pub fn new(p: &Problem<'a, D>) -> Self {
        Checker {
            world: p.world,
            lo: p.lo,
            hi: p.hi,
            margin: 0.0,
            min_step: 1e-6 * p.extent().max(1e-9),
            balls: Balls::of(p.world).map(std::sync::Arc::new),
        }
    }

    /// The distance to the nearest boundary (negative inside an obstacle), as
    /// [`World::clearance`].
    fn world_clearance(&self, q: &[f64; D]) -> f64 {
        match &self.balls {
            Some(b) => b.clearance(q),
            None => self.world.clearance(q).0,
        }
    }

    /// Clearance beyond the margin (positive: free).
    pub fn clearance(&self, q: &[f64; D]) -> f64 {
        self.world_clearance(q) - self.margin
    }

    /// Whether `q` is finite and in the box.
    fn in_box(&self, q: &[f64; D]) -> bool {
        q.iter().all(|x| x.is_finite()) && (0..D).all(|i| q[i] >= self.lo[i] && q[i] <= self.hi[i])
    }

    /// Whether `q` is free and in the box.
    pub fn is_valid(&self, q: &[f64; D]) -> bool {
        self.in_box(q)
            && match &self.balls {
                Some(b) => b.clear(q, self.margin + self.min_step),
                None => self.clearance(q) > self.min_step,
            }
    }

    /// Whether the straight segment from `a` to `b` is free: in a sphere world in closed form
    /// (every point of it clears every ball by more than `margin + min_step`), otherwise by
    /// conservative advancement from both ends. Exact up to `min_step`: it never steps over an
    /// obstacle.
    pub fn segment_valid(&self, a: &[f64; D], b: &[f64; D]) -> bool {
        if let Some(balls) = &self.balls {
            // The segment test covers the endpoints' obstacle checks.
            let s = self.margin + self.min_step;
            return self.in_box(a)
                && self.in_box(b)
                && balls.inside_workspace(a, s)
                && balls.inside_workspace(b, s)
                && balls.segment_clear(a, b, s);
        }
        if !self.is_valid(a) || !self.is_valid(b) {
            return false;
        }
        let len = dist(a, b);
        if len == 0.0 {
            return true;
        }
        // Walk from a forward and from b backward until the two fronts meet.
        let (mut s, mut e) = (0.0, len);
        let at = |t: f64| -> [f64; D] { std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t / len) };
        while s < e {
            let cs = self.clearance(&at(s));
            if cs <= self.min_step {
                return false;
            }
            s += cs;
            if s >= e {
                break;
            }
            let ce = self.clearance(&at(e));
            if ce <= self.min_step {
                return false;
            }
            e -= ce;
        }
        true
    }

    /// The smallest clearance along a path (sampled at steps of the clearance itself, so exact
    /// in the sense of [`Checker::segment_valid`]; negative when it touches).
    pub fn path_clearance(&self, path: &[[f64; D]]) -> f64 {
        let mut best = f64::INFINITY;
        for w in path.windows(2) {
            let len = dist(&w[0], &w[1]);
            let mut s = 0.0;
            loop {
                let t = if len > 0.0 { (s / len).min(1.0) } else { 1.0 };
                let q: [f64; D] = std::array::from_fn(|i| w[0][i] + (w[1][i] - w[0][i]) * t);
                let c = self.world_clearance(&q);
                best = best.min(c);
                if t >= 1.0 || c <= self.min_step {
                    break;
                }
                s += c.max(self.min_step).min(0.25 * len.max(self.min_step));
            }
        }
        if path.len() == 1 {
            best = self.world_clearance(&path[0]);
        }
        best
    }
}

/// Euclidean distance.
pub use crate::linalg::dist;

/// The sum of a polyline's segment lengths.
pub fn path_length<const D: usize>(p: &[[f64; D]]) -> f64 {
    p.windows(2).map(|w| dist(&w[0], &w[1])).sum()
}

/// Random shortcutting: `rounds` times, join two random points of the path by a straight
/// segment when the checker allows it. Deterministic for a seeded `rng`.
pub fn shortcut<const D: usize>(
    path: &mut Vec<[f64; D]>,
    c: &Checker<D>,
    rounds: usize,
    rng: &mut rand::rngs::StdRng,
) {
    use rand::RngExt;
    for _ in 0..rounds {
        if path.len() < 3 {
            return;
        }
        let n = path.len();
        let i = rng.random_range(0..n - 2);
        let j = rng.random_range(i + 2..n);
        if c.segment_valid(&path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
}

pub use registry::{Factory, all_names, by_name, names, register};

/// Why a planner cannot be had or set up: a name the registry does not know or refuses, a
/// variant it does not take, a `--disturb` that does not read.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// No planner of that name for this dimension.
    #[error("unknown planner \"{name}\" (planners: {})", planners.join(", "))]
    Unknown {
        /// The name asked for (with its variant, if any).
        name: String,
        /// The names there are.
        planners: Vec<String>,
    },
    /// A variant (`name:variant`) of a planner that takes none.
    #[error("planner \"{planner}\" has no variants (got \"{variant}\")")]
    NoVariants {
        /// The planner.
        planner: String,
        /// The variant given.
        variant: String,
    },
    /// The variant of `navfn` is not a law.
    #[error(transparent)]
    Law(#[from] crate::control::ControlError),
    /// A planner that needs the world's certified function, asked without one.
    #[error("{planner} needs a certified navigation function")]
    Uncertified {
        /// The planner.
        planner: String,
    },
    /// [`register`]: a name with other characters than letters, digits, `_` and `-`.
    #[error("planner name \"{0}\": use letters, digits, '_' and '-'")]
    BadName(String),
    /// [`register`]: a name already taken.
    #[error("planner name \"{0}\" is taken")]
    Taken(String),
    /// [`disturb::Impulses::parse`]: `N` is not a whole number from 1 to
    /// [`disturb::Impulses::MAX_COUNT`] (the text given).
    #[error(
        "\"{0}\": N (kicks per run) must be a whole number from 1 to {max}",
        max = disturb::Impulses::MAX_COUNT
    )]
    Kicks(String),
    /// [`disturb::Impulses::parse`]: `MAG` is not a number in
    /// (0, [`disturb::Impulses::MAX_MAGNITUDE`]] (the text given).
    #[error(
        "\"{0}\": MAG (kick size, a fraction of v_max) must be a number in (0, {max}]",
        max = disturb::Impulses::MAX_MAGNITUDE
    )]
    KickSize(String),
}

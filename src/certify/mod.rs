//! Certified tuning: the smallest `k` (and a `λ`) for which the census certifies a
//! navigation function, the form to serve, and natural-motion gains
//! (`docs/theory.md`, "Tuning k, λ, the form and the gains").
//!
//! 1. `k` is searched on the model sphere world (cheap), with a quick census (a tenth of
//!    the starts, at least 200) at each candidate: up the ladder `2, 3, 4, 6, 8, 12, 16,
//!    24, …, 384` ([`K_LADDER`]) to the first that passes, then by bisection over the
//!    integers between it and the last that failed.
//!    Every census of the search is seeded with the critical points found at the `k`s tried
//!    before (continuation in `k`), so a point found once is tracked as `k` moves and the
//!    answer does not hang on the number of random starts.
//! 2. For a star world, the star-to-sphere map `h`: with compact switches (`[tuning]
//!    transform = "compact"`) the
//!    collars are fitted once ([`PurgingMap::fit_collars`]) and there is no parameter; with the
//!    paper's analytic switches `λ` runs over the powers of ten `1, 10, …, 10^40`
//!    ([`LAMBDA_MAX`]). `h` must be a diffeomorphism on samples ([`check_diffeo`]: `det Dh > 0`
//!    at every free and near-boundary sample, and at least the proved bound for compact
//!    switches; free space lands in the model free space; `h` evaluated beside every boundary
//!    sample lands on its model sphere) and the full census of `φ ∘ h` ([`certify`]) pass.
//! 3. Both forms share the census function, so the certificate covers both. The form served
//!    is chosen from 16 trial runs from random starts at `ω = 1`: `conditioned` unless the
//!    paper's `koditschek_rimon` brings its slowest trial to the goal sooner.
//! 4. Gains: `K_p = ω²/μ` with `μ` the smallest eigenvalue of `φ`'s Hessian at the
//!    destination, `K_d = 2ω` (critical damping of the slowest mode there). A run's time to
//!    the goal scales exactly as `1/ω`, so `ω ≥ 1` is picked to bring the slowest trial
//!    run to the goal in about [`TuningOptions::target_time_s`] (30 s), unless given.
//!
//! Explicit `[tuning]` values from the world file are checked, not trusted: a given `k` is
//! used after one quick census of the model world, a given `λ` is the only one tried, and
//! both are then certified (or not) by the same full census and diffeomorphism check, whose
//! verdict `certified` reports.
//! What the census checks, and what it cannot see, is in `docs/theory.md` ("The
//! critical-point census").

pub mod cache;
pub mod prove;
pub mod report;
pub mod stress;

pub use report::CheckReport;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::linalg::determinant;
use crate::linalg::{norm, symmetric_eigenvalues};
use crate::nav::census::{self, Census, CensusOptions, Region, Violation};
use crate::nav::{
    Form, Nav, NavigationFunction, PurgingMap, SphereWorld, StarWorld, Switches, Transform,
};
use crate::world::World;
use prove::{Certificate, Proof, ProofOptions};

/// Run the census of a navigation function. For a star world the model sphere world's
/// critical points are found first (full multi-start census) and pulled back through `h_λ`
/// as starting points: if `h_λ` is a diffeomorphism they are exactly the critical points of
/// `φ ∘ h_λ`. The census of `φ ∘ h_λ` itself then starts from them and from a fifth as many
/// random points, and classifies whatever it finds on the composite.
pub fn certify<const D: usize>(
    nav: &Nav<D>,
    region: &Region<D>,
    opts: &CensusOptions,
) -> Census<D> {
    certify_with_model(nav, region, opts).0
}

/// [`certify`], also returning the model sphere world's census for star worlds.
pub fn certify_with_model<const D: usize>(
    nav: &Nav<D>,
    region: &Region<D>,
    opts: &CensusOptions,
) -> (Census<D>, Option<Census<D>>) {
    match nav {
        Nav::Sphere(_) => (census::run(nav, region, opts), None),
        Nav::Star(s) => {
            let model = census::run(&s.model, region, opts);
            let mut r = region.clone();
            for p in model.critical_points.iter().filter(|p| !p.destination) {
                if let Some(q) = s.map.preimage(&p.q) {
                    r.seeds.push(q);
                }
            }
            // The composite is several times dearer to evaluate than the model: its random
            // starts are a safety net beside the pulled-back seeds, a fifth as many.
            let composite = CensusOptions {
                starts: (opts.starts / 5).max(200),
                ..opts.clone()
            };
            (census::run(nav, &r, &composite), Some(model))
        }
    }
}

/// The critical points a complete proof located, as census seeds (the middles of their
/// enclosures; the destination left out).
fn proved_seeds<const D: usize>(p: &Proof) -> Vec<[f64; D]> {
    p.critical_points
        .iter()
        .filter(|cp| !cp.destination && cp.lo.len() == D)
        .map(|cp| std::array::from_fn(|i| 0.5 * (cp.lo[i] + cp.hi[i])))
        .collect()
}

/// The final census of a sphere world: the full multi-start census, or, when `proof` is
/// complete, Newton from the proved critical points alone. The proof is the certificate then;
/// the census only locates and classifies the points it proved (and its report lists them), so
/// its random starts would be spent on nothing.
fn final_census<const D: usize>(
    nav: &Nav<D>,
    region: &Region<D>,
    opts: &CensusOptions,
    proof: Option<&Proof>,
) -> Census<D> {
    match proof.filter(|p| p.proved()) {
        Some(p) => {
            let r = Region {
                seeds: proved_seeds(p),
                ..region.clone()
            };
            census::run(
                nav,
                &r,
                &CensusOptions {
                    starts: 0,
                    ..opts.clone()
                },
            )
        }
        None => census::run(nav, region, opts),
    }
}

/// [`final_census`] for a star world ([`certify_with_model`]): with a complete proof (model
/// and map), the model census from the proved points and the composite's from their
/// preimages, which are exactly its critical points.
fn final_star_census<const D: usize>(
    nav: &Nav<D>,
    region: &Region<D>,
    opts: &CensusOptions,
    proof: Option<&Proof>,
) -> (Census<D>, Option<Census<D>>) {
    match (nav, proof.filter(|p| p.proved())) {
        (Nav::Star(s), Some(p)) => {
            let zero = CensusOptions {
                starts: 0,
                ..opts.clone()
            };
            let r = Region {
                seeds: proved_seeds(p),
                ..region.clone()
            };
            let model = census::run(&s.model, &r, &zero);
            let pulled: Vec<[f64; D]> = model
                .critical_points
                .iter()
                .filter(|c| !c.destination)
                .filter_map(|c| s.map.preimage(&c.q))
                .collect();
            let r = Region {
                seeds: pulled,
                ..region.clone()
            };
            (census::run(nav, &r, &zero), Some(model))
        }
        _ => certify_with_model(nav, region, opts),
    }
}

pub use crate::world::LAMBDA_MAX;

/// Options of the tuner.
#[derive(Clone, Debug)]
pub struct TuningOptions {
    /// Census settings for the final certification.
    pub census: CensusOptions,
    /// Largest `k` tried.
    pub k_max: f64,
    /// Largest `log10 λ` tried.
    pub log10_lambda_max: i32,
    /// Free-space samples for the diffeomorphism check.
    pub diffeo_samples: usize,
    /// Natural frequency `ω` of the slowest mode at the destination, rad/s; `None` picks
    /// `ω ≥ 1` so that the slowest of the trial runs reaches the goal in about
    /// [`TuningOptions::target_time_s`].
    pub omega: Option<f64>,
    /// Target time to the goal for the automatic `ω`, s.
    pub target_time_s: f64,
    /// Force a form instead of choosing.
    pub form: Option<Form>,
    /// The interval proof ([`prove`]): `None` certifies by the census alone (`--sampled`).
    /// Its `time_limit_s` is the budget of every proof of one tuning together (the search
    /// over `k` and the final map); what runs out falls back to the census.
    pub proof: Option<ProofOptions>,
}

/// The default budget of the proofs of one tuning, s (`--proof-time-limit` sets it; with
/// `--prove` it is [`ProofOptions::default`]'s 600 s).
pub const DEFAULT_PROOF_BUDGET_S: f64 = 20.0;

impl Default for TuningOptions {
    fn default() -> Self {
        TuningOptions {
            census: CensusOptions::default(),
            k_max: 384.0,
            log10_lambda_max: LAMBDA_MAX.log10() as i32,
            diffeo_samples: 4000,
            omega: None,
            target_time_s: 30.0,
            form: None,
            proof: Some(ProofOptions {
                time_limit_s: DEFAULT_PROOF_BUDGET_S,
                ..Default::default()
            }),
        }
    }
}

impl TuningOptions {
    /// These options without the proof: the census alone certifies (`--sampled`).
    pub fn sampled(mut self) -> Self {
        self.proof = None;
        self
    }
}

/// The proofs' budget through one tuning: the wall time spent in proofs (not in the
/// censuses between them); each proof gets what is left.
struct Budget {
    opts: Option<ProofOptions>,
    spent_s: std::cell::Cell<f64>,
}

impl Budget {
    fn new(opts: &Option<ProofOptions>) -> Self {
        Budget {
            opts: opts.clone(),
            spent_s: std::cell::Cell::new(0.0),
        }
    }

    /// The options of the next proof, `None` when proofs are off or the budget is spent.
    fn next(&self, stop_at_refutation: bool) -> Option<ProofOptions> {
        let o = self.opts.as_ref()?;
        let left = o.time_limit_s - self.spent_s.get();
        (left > 0.0).then(|| ProofOptions {
            time_limit_s: left,
            stop_at_refutation,
            ..o.clone()
        })
    }

    /// Run a proof with the budget's options (`None` when there is none), and book its time.
    fn prove(
        &self,
        stop_at_refutation: bool,
        f: impl FnOnce(&ProofOptions) -> Proof,
    ) -> Option<Proof> {
        let o = self.next(stop_at_refutation)?;
        let t0 = std::time::Instant::now();
        let p = f(&o);
        self.spent_s
            .set(self.spent_s.get() + t0.elapsed().as_secs_f64());
        Some(p)
    }
}

/// Result of the diffeomorphism check of `h` on samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiffeoCheck {
    /// Free-space samples checked (random and near-boundary).
    pub samples: usize,
    /// Samples with `det Dh ≤ 0` (folds).
    pub folds: usize,
    /// Samples mapped outside the model free space.
    pub escaped: usize,
    /// Largest distance from its model sphere of `h` evaluated beside a boundary sample
    /// (`β_j ≈ 2·10⁻¹²`), relative to the sphere's radius; a sample touched by another
    /// boundary counts as infinite error.
    #[serde(deserialize_with = "report::nan_if_null")]
    pub boundary_error: f64,
    /// Smallest `det Dh` seen.
    #[serde(deserialize_with = "report::nan_if_null")]
    pub min_det: f64,
    /// Compact switches: samples where `det Dh` fell below its proved lower bound
    /// `(ρ_j/r̂_j(u))^D` (a sign that the collars overlap).
    #[serde(default)]
    pub below_bound: usize,
    /// Compact switches: the smallest proved lower bound of `det Dh` over the samples (`None`
    /// for analytic switches, which have no such bound).
    #[serde(default)]
    pub det_bound: Option<f64>,
}

impl DiffeoCheck {
    /// Whether the check passed.
    pub fn passed(&self) -> bool {
        self.folds == 0 && self.escaped == 0 && self.boundary_error < 1e-6 && self.below_bound == 0
    }

    /// Why it failed, in words (empty when it passed).
    pub fn reason(&self) -> String {
        if self.passed() {
            return String::new();
        }
        let mut r = format!(
            "h not a diffeomorphism: {} folds, {} escaped of {} samples, boundary error {:.1e}",
            self.folds, self.escaped, self.samples, self.boundary_error
        );
        if self.below_bound > 0 {
            r += &format!(
                ", {} samples below the determinant bound (overlapping collars)",
                self.below_bound
            );
        }
        r
    }
}

/// One step of the search, for the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneStep {
    /// `k` tried.
    pub k: f64,
    /// `λ` tried (star worlds).
    pub lambda: Option<f64>,
    /// What happened.
    pub outcome: String,
}

/// A tuned (and, if `certified`, certified) navigation function with its evidence.
#[derive(Clone, Debug)]
pub struct Tuned<const D: usize> {
    /// The function.
    pub nav: Nav<D>,
    /// The census of `nav` itself.
    pub census: Census<D>,
    /// The diffeomorphism check (star worlds).
    pub diffeo: Option<DiffeoCheck>,
    /// Proportional gain.
    pub kp: f64,
    /// Damping gain.
    pub kd: f64,
    /// The natural frequency of the gains at the destination, rad/s.
    pub omega: f64,
    /// Median `‖∇φ‖` at the trial starts for each form, at the chosen `k`.
    pub median_gradient: [(Form, f64); 2],
    /// Slowest trial run's time to the goal at `ω = 1` for each form, s.
    pub trial_time_s: [(Form, f64); 2],
    /// For a star world, the census of the model sphere world whose critical points seeded
    /// the census of `φ ∘ h_λ`.
    pub model_census: Option<Census<D>>,
    /// The search log.
    pub steps: Vec<TuneStep>,
    /// The sampling region used by the census.
    pub region: Region<D>,
    /// The interval proof of the function served (`None` under `--sampled`, or when the
    /// budget was spent before it could start).
    pub proof: Option<Proof>,
}

impl<const D: usize> Tuned<D> {
    /// Whether the function is certified, derived from the evidence, never stored beside it:
    /// a complete proof certifies and a proof that refutes does not, whatever the census
    /// says; otherwise (no proof, or an incomplete one) the census and, for a star world,
    /// the sample check of `h` decide.
    pub fn certified(&self) -> bool {
        match &self.proof {
            Some(p) if p.proved() => true,
            Some(p) if p.refuted() => false,
            _ => self.sampled_certified(),
        }
    }

    /// What the sampled evidence alone says (census and check of `h`).
    pub fn sampled_certified(&self) -> bool {
        self.census.certified() && self.diffeo.as_ref().is_none_or(|d| d.passed())
    }

    /// How the certificate was obtained.
    pub fn certificate(&self) -> Certificate {
        match &self.proof {
            Some(p) if p.proved() => Certificate::Proved,
            _ => Certificate::Sampled,
        }
    }

    /// The first reason it is not certified (empty when it is).
    pub fn first_violation(&self) -> String {
        if self.certified() {
            return String::new();
        }
        match (&self.proof, &self.diffeo) {
            (Some(p), _) if p.refuted() => {
                format!(
                    "proof: {}",
                    p.violations.first().cloned().unwrap_or_default()
                )
            }
            (_, Some(d)) if !d.passed() => d.reason(),
            _ => self.census.first_violation(),
        }
    }
}

/// The census region of a world: its workspace's bounding box and seeds where critical
/// points live ([`seeds`]).
pub fn region<const D: usize>(world: &World<D>) -> Region<D> {
    let c0 = world.workspace.implicit.center();
    let r0 = world.workspace.rho;
    let lo = c0.map(|c| c - r0);
    let hi = c0.map(|c| c + r0);
    Region {
        lo,
        hi,
        scale: r0,
        seeds: seeds(world),
        euler_characteristic: census::euler_characteristic(D, world.compounds()),
    }
}

/// How many nearest neighbours of each obstacle [`seeds`] looks at across a gap.
pub const GAP_NEIGHBOURS: usize = 3;

/// The census's seeds: where the critical points of a navigation function sit, so that no
/// random draw needs to land there (`docs/theory.md`, "The critical-point census").
///
/// - **Behind** every obstacle as seen from the destination (the saddle every hole has):
///   `c + r̂(u)u(1 + s)`, `u = (c − q_d)/‖c − q_d‖`, `s ∈ {1e-4, …, 0.6}`.
/// - **Across gaps**: for each obstacle and its [`GAP_NEIGHBOURS`] nearest neighbours (by the
///   gap along the line of centres; parts of one compound obstacle excepted), and the
///   workspace wall beside it, points at a quarter, a half and three quarters of the way
///   across the gap and two beside its middle: where two boundaries nearly meet, a saddle
///   sits in the gap.
/// - **Pockets**: for every three obstacles that are pairwise such neighbours, the centroid of
///   their three gap middles and the points half way from it to each: three boundaries
///   round a small region make a pocket, where a spurious minimum and its saddle are born.
pub fn seeds<const D: usize>(world: &World<D>) -> Vec<[f64; D]> {
    let dest = world.destination;
    let mut seeds = Vec::new();
    let sub = |a: &[f64; D], b: &[f64; D]| -> [f64; D] { std::array::from_fn(|i| a[i] - b[i]) };
    for o in &world.obstacles {
        let c = o.implicit.center();
        let d = sub(&c, &dest);
        let n = norm(&d);
        if n == 0.0 {
            continue;
        }
        let u = d.map(|v| v / n);
        let r = o.implicit.radius(&u);
        for s in [1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6] {
            seeds.push(std::array::from_fn(|i| c[i] + u[i] * r * (1.0 + s)));
        }
    }
    // The gap between obstacles i and j along the line of centres: its two ends.
    let m = world.obstacles.len();
    let gap = |i: usize, j: usize| -> Option<(f64, [f64; D], [f64; D])> {
        let (a, b) = (&world.obstacles[i].implicit, &world.obstacles[j].implicit);
        let (ca, cb) = (a.center(), b.center());
        let d = sub(&cb, &ca);
        let n = norm(&d);
        if !(n > 0.0) {
            return None;
        }
        let u = d.map(|v| v / n);
        let ra = a.radius(&u);
        let rb = b.radius(&u.map(|v| -v));
        let g = n - ra - rb;
        (g > 0.0 && g.is_finite()).then(|| {
            (
                g,
                std::array::from_fn(|k| ca[k] + u[k] * ra),
                std::array::from_fn(|k| cb[k] - u[k] * rb),
            )
        })
    };
    let across = |p: &[f64; D], q: &[f64; D], seeds: &mut Vec<[f64; D]>| {
        let d = sub(q, p);
        let g = norm(&d);
        for t in [0.25, 0.5, 0.75] {
            seeds.push(std::array::from_fn(|k| p[k] + t * d[k]));
        }
        // Beside the middle: along a direction perpendicular to the gap.
        if g > 0.0 {
            let u = d.map(|v| v / g);
            let axis = (0..D)
                .min_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs()))
                .unwrap_or(0);
            let mut w = [0.0; D];
            w[axis] = 1.0;
            let dot: f64 = (0..D).map(|k| w[k] * u[k]).sum();
            let w: [f64; D] = std::array::from_fn(|k| w[k] - dot * u[k]);
            let wn = norm(&w);
            if wn > 0.0 {
                for s in [-0.5, 0.5] {
                    seeds.push(std::array::from_fn(|k| {
                        p[k] + 0.5 * d[k] + s * g * w[k] / wn
                    }));
                }
            }
        }
    };
    let mut neighbours: Vec<Vec<(usize, [f64; D])>> = vec![Vec::new(); m];
    for i in 0..m {
        let mut near: Vec<(f64, usize, [f64; D])> = (0..m)
            .filter(|&j| j != i && world.root_of(i) != world.root_of(j))
            .filter_map(|j| {
                gap(i, j).map(|(g, p, q)| (g, j, std::array::from_fn(|k| 0.5 * (p[k] + q[k]))))
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.truncate(GAP_NEIGHBOURS);
        for &(_, j, _) in &near {
            if (i < j || !neighbours[j].iter().any(|(n, _)| *n == i))
                && let Some((_, p, q)) = gap(i, j)
            {
                across(&p, &q, &mut seeds);
            }
        }
        neighbours[i] = near.into_iter().map(|(_, j, mid)| (j, mid)).collect();
        // The workspace wall beside obstacle i, along the ray from the workspace's centre.
        let ws = &world.workspace.implicit;
        let c0 = ws.center();
        let c = world.obstacles[i].implicit.center();
        let d = sub(&c, &c0);
        let n = norm(&d);
        if n > 0.0 {
            let u = d.map(|v| v / n);
            let p: [f64; D] =
                std::array::from_fn(|k| c[k] + u[k] * world.obstacles[i].implicit.radius(&u));
            let q: [f64; D] = std::array::from_fn(|k| c0[k] + u[k] * ws.radius(&u));
            if norm(&sub(&q, &c0)) > norm(&sub(&p, &c0)) {
                across(&p, &q, &mut seeds);
            }
        }
    }
    // Pockets: three pairwise neighbouring obstacles.
    let mid = |i: usize, j: usize| {
        neighbours[i]
            .iter()
            .find(|(n, _)| *n == j)
            .or_else(|| neighbours[j].iter().find(|(n, _)| *n == i))
            .map(|(_, m)| *m)
    };
    for i in 0..m {
        for a in 0..neighbours[i].len() {
            for b in a + 1..neighbours[i].len() {
                let (j, k) = (neighbours[i][a].0, neighbours[i][b].0);
                if !(i < j && i < k) {
                    continue;
                }
                let (Some(mij), Some(mik), Some(mjk)) = (mid(i, j), mid(i, k), mid(j, k)) else {
                    continue;
                };
                let centre: [f64; D] = std::array::from_fn(|x| (mij[x] + mik[x] + mjk[x]) / 3.0);
                seeds.push(centre);
                for mm in [mij, mik, mjk] {
                    seeds.push(std::array::from_fn(|x| 0.5 * (centre[x] + mm[x])));
                }
            }
        }
    }
    seeds
}

/// The untuned function of a world (`k = 2`; a star world's map with the world's transform:
/// its fitted collars, or analytic switches at the file's `λ` or 1).
pub fn base<const D: usize>(world: &World<D>) -> Nav<D> {
    base_with(world, world.tuning.transform())
}

/// [`base`] with a given transform for a star world (ignored for a sphere world).
pub fn base_with<const D: usize>(world: &World<D>, transform: Transform) -> Nav<D> {
    if world.is_sphere_world() {
        let ball = |b: &crate::geometry::Implicit<D>| match b {
            crate::geometry::Implicit::Ball { center, radius } => (*center, *radius),
            _ => unreachable!("sphere worlds have ball boundaries"),
        };
        let (c0, r0) = ball(&world.workspace.implicit);
        let (centers, radii) = world.obstacles.iter().map(|o| ball(&o.implicit)).unzip();
        Nav::Sphere(SphereWorld {
            destination: world.destination,
            workspace_center: c0,
            workspace_radius: r0,
            centers,
            radii,
            k: 2.0,
            form: Form::KoditschekRimon,
        })
    } else {
        let ids: Vec<usize> = (0..world.obstacles.len())
            .filter(|&i| world.obstacles[i].parent.is_none())
            .collect();
        let mut leaves: Vec<crate::nav::tree::Leaf<D>> = world
            .obstacles
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                let (p, c) = (o.parent?, o.junction?);
                let root = world.root_of(i);
                let leaf = crate::nav::tree::Leaf::new(
                    i,
                    ids.iter().position(|&r| r == root)?,
                    world.depth_of(i),
                    o.implicit.fast(),
                    world.obstacles[p].implicit.fast(),
                    c,
                );
                // The loader ran the same construction; a world built otherwise is refused
                // there, not here.
                leaf.map_err(|e| tracing::error!("{}: {}: {e}", world.name, o.name))
                    .ok()
            })
            .collect();
        leaves.sort_by(|a, b| b.depth.cmp(&a.depth).then(a.id.cmp(&b.id)));
        let mut map = PurgingMap {
            destination: world.destination,
            switches: Switches::Analytic {
                lambda: world.tuning.lambda.unwrap_or(1.0),
                normalized: transform == Transform::Normalized,
            },
            workspace: world.workspace.implicit.fast(),
            workspace_rho: world.workspace.rho,
            obstacles: ids
                .iter()
                .map(|&i| world.obstacles[i].implicit.fast())
                .collect(),
            rho: ids.iter().map(|&i| world.obstacles[i].rho).collect(),
            ids,
            leaves,
        };
        map.fit_leaf_collars();
        let map = match transform {
            Transform::Analytic | Transform::Normalized => map,
            Transform::Compact => {
                let eps = map.fit_collars();
                map.with_switches(Switches::Compact { eps })
            }
        };
        Nav::Star(StarWorld::new(map, 2.0, Form::KoditschekRimon))
    }
}

/// The world's function at a given `k`, `λ` (star worlds: `Some` selects the analytic map,
/// `None` the world's transform) and form, without tuning or certifying: what a cached or
/// given tuning serves.
pub fn rebuild<const D: usize>(
    world: &World<D>,
    k: f64,
    lambda: Option<f64>,
    form: Form,
) -> Nav<D> {
    let t = match lambda {
        Some(_) if world.tuning.transform() == Transform::Compact => Transform::Analytic,
        _ => world.tuning.transform(),
    };
    rebuild_with(world, t, k, lambda, form)
}

/// [`rebuild`] with the star world's transform given (the one the tuner served, which need
/// not be the world's default); `lambda` is that of analytic or normalised switches.
pub fn rebuild_with<const D: usize>(
    world: &World<D>,
    transform: Transform,
    k: f64,
    lambda: Option<f64>,
    form: Form,
) -> Nav<D> {
    match base_with(world, transform) {
        Nav::Sphere(s) => Nav::Sphere(s.with_tuning(k, form)),
        Nav::Star(s) => {
            let map = match lambda {
                Some(l) => s.map.with_lambda(l),
                None => s.map,
            };
            Nav::Star(StarWorld::new(map, k, form))
        }
    }
}

fn free_samples<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    region: &Region<D>,
    n: usize,
    seed: u64,
) -> Vec<[f64; D]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < n * 200 {
        tries += 1;
        let q: [f64; D] = std::array::from_fn(|i| rng.random_range(region.lo[i]..region.hi[i]));
        if nav.is_free(&q) {
            out.push(q);
        }
    }
    out
}

/// A star-to-sphere map as a function: `h(q)` and `Dh(q)` (rows), `None` outside free space.
pub type MapFn<'a, const D: usize> =
    dyn Fn(&[f64; D]) -> Option<([f64; D], [[f64; D]; D])> + Sync + 'a;

/// Check that `h` is a diffeomorphism onto the model world, on samples.
pub fn check_diffeo<const D: usize>(
    map: &PurgingMap<D>,
    samples: &[[f64; D]],
    boundary: &[(usize, [f64; D])],
) -> DiffeoCheck {
    check_diffeo_with(map, &|q| map.jacobian(q), samples, boundary)
}

/// [`check_diffeo`] of a map `h` given as a function (`h(q)` and `Dh(q)`, `None` outside free
/// space), with `map`'s boundaries, model world and (compact switches) determinant bound.
/// Samples: the free samples given plus, for every boundary, [`SHELL_SAMPLES`] points next
/// to it at `β_j` log-uniform in `[1e-6, 1]·w_j` (`w_j` the collar width, or 1), where a fold
/// would hide; every boundary sample is checked through `h` itself, evaluated beside it.
pub fn check_diffeo_with<const D: usize>(
    map: &PurgingMap<D>,
    h: &MapFn<'_, D>,
    samples: &[[f64; D]],
    boundary: &[(usize, [f64; D])],
) -> DiffeoCheck {
    let model = map.model(2.0, Form::KoditschekRimon);
    let mut all: Vec<[f64; D]> = samples.to_vec();
    all.extend(shell_samples(map, SHELL_SAMPLES, 0x5e11));
    let compact = matches!(map.switches, Switches::Compact { .. });
    let per: Vec<(bool, bool, f64, bool, f64)> = all
        .par_iter()
        .map(|q| match h(q) {
            Some((p, dh)) => {
                let det = determinant(dh);
                let bound = if compact { map.det_bound(q) } else { f64::NAN };
                let below = compact && !(det >= bound * (1.0 - 1e-9));
                (
                    !(det > 0.0),
                    model.blocking(&p).is_some(),
                    det,
                    below,
                    bound,
                )
            }
            None => (false, true, f64::NAN, false, f64::NAN),
        })
        .collect();
    let folds = per.iter().filter(|r| r.0).count();
    let escaped = per.iter().filter(|r| r.1).count();
    let min_det = per
        .iter()
        .map(|r| r.2)
        .filter(|d| !d.is_nan())
        .fold(f64::INFINITY, f64::min);
    let below_bound = per.iter().filter(|r| r.3).count();
    let det_bound = compact.then(|| {
        per.iter()
            .map(|r| r.4)
            .filter(|d| !d.is_nan())
            .fold(f64::INFINITY, f64::min)
    });
    let m = map.boundaries();
    let boundary_error = boundary
        .par_iter()
        .map(|(j, q)| {
            // Boundaries j < m are the workspace and the obstacles (roots of compound ones);
            // j ≥ m the effective boundary of leaf j − m.
            let (beside, target) = if *j < m {
                (map.beside_boundary(*j, q, 1e-12), *j)
            } else {
                let l = &map.leaves[*j - m];
                (l.beside(q, 1e-12), l.root + 1)
            };
            let (imp, rho) = map.boundary(target);
            let c = imp.center();
            for i in 0..m {
                if i != target && !(map.beta(i, &beside) > 0.0) {
                    return f64::INFINITY;
                }
            }
            if let Some(b) = map.blocking(&beside) {
                // Covered by a part of the same compound obstacle: not a boundary of free
                // space. Anything else is an overlap.
                let same = |id: usize| {
                    map.leaves
                        .iter()
                        .any(|l| l.id == id && l.root + 1 == target)
                        || (target > 0 && map.ids[target - 1] == id)
                };
                return match b {
                    Some(id) if same(id) => 0.0,
                    _ => f64::INFINITY,
                };
            }
            match h(&beside) {
                Some((p, _)) => {
                    ((norm(&std::array::from_fn::<f64, D, _>(|i| p[i] - c[i])) - rho) / rho).abs()
                }
                None => f64::INFINITY,
            }
        })
        // A NaN error (h not finite beside a boundary) must fail the check, not vanish.
        .reduce(|| 0.0, crate::linalg::nan_max);
    DiffeoCheck {
        samples: all.len(),
        folds,
        escaped,
        boundary_error,
        min_det,
        below_bound,
        det_bound,
    }
}

/// Near-boundary samples per boundary in [`check_diffeo_with`].
pub const SHELL_SAMPLES: usize = 400;

/// Points of free space next to every boundary, at `β_j` log-uniform in `[1e-6, 1]·w_j`.
fn shell_samples<const D: usize>(map: &PurgingMap<D>, per: usize, seed: u64) -> Vec<[f64; D]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for j in 0..map.boundaries() {
        if map.is_fixed(j) {
            continue;
        }
        let w = match &map.switches {
            Switches::Compact { eps } => eps[j],
            Switches::Analytic { .. } => 1.0,
        };
        let (imp, _) = map.boundary(j);
        let c = imp.center();
        for _ in 0..per {
            let Some(u) = random_direction(&mut rng) else {
                continue;
            };
            let b = w * 10f64.powf(-6.0 * rng.random_range(0.0..1.0));
            let s = if j == 0 {
                (1.0 - b).max(0.0).sqrt()
            } else {
                (1.0 + b).sqrt()
            };
            let q: [f64; D] = std::array::from_fn(|i| c[i] + u[i] * imp.radius(&u) * s);
            if map.blocking(&q).is_none() {
                out.push(q);
            }
        }
    }
    for l in &map.leaves {
        let w = l.eps.max(crate::nav::purging::MIN_COLLAR);
        for _ in 0..per {
            let Some(u) = random_direction(&mut rng) else {
                continue;
            };
            let b = w * 10f64.powf(-6.0 * rng.random_range(0.0..1.0));
            let Some(p) = l.boundary_point(&u) else {
                continue;
            };
            let f = (1.0 + b).sqrt();
            let q: [f64; D] = std::array::from_fn(|i| l.center[i] + (p[i] - l.center[i]) * f);
            if map.blocking(&q).is_none() {
                out.push(q);
            }
        }
    }
    out
}

/// A random unit direction (a uniform draw in the cube, normalised); `None` for a draw too
/// close to the origin to normalise well.
fn random_direction<const D: usize>(rng: &mut StdRng) -> Option<[f64; D]> {
    let u: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
    let n = norm(&u);
    (n >= 1e-3).then(|| u.map(|v| v / n))
}

/// Points on every fitted boundary, `c + r̂(u)·u` for random directions `u` (`j = 0` the
/// workspace).
fn boundary_samples<const D: usize>(
    map: &PurgingMap<D>,
    per: usize,
    seed: u64,
) -> Vec<(usize, [f64; D])> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for j in 0..=map.obstacles.len() {
        let (imp, _) = map.boundary(j);
        let c = imp.center();
        for _ in 0..per {
            let Some(u) = random_direction(&mut rng) else {
                continue;
            };
            let r = imp.radius(&u);
            out.push((j, std::array::from_fn(|i| c[i] + u[i] * r)));
        }
    }
    let m = map.boundaries();
    for (k, l) in map.leaves.iter().enumerate() {
        for _ in 0..per {
            let Some(u) = random_direction(&mut rng) else {
                continue;
            };
            if let Some(p) = l.boundary_point(&u) {
                out.push((m + k, p));
            }
        }
    }
    out
}

use crate::stats::upper_median as median;

/// The ladder of `k` values tried before bisection.
pub const K_LADDER: [f64; 16] = [
    2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0, 96.0, 128.0, 192.0, 256.0, 384.0,
];

/// The `k` search of [`tune`] (step 1), on the world's model sphere world: the `k` chosen,
/// the search log and every critical point found along the way (the continuation's seeds).
pub fn search_k<const D: usize>(
    world: &World<D>,
    opts: &TuningOptions,
    progress: &mut dyn FnMut(&str),
) -> (f64, Vec<TuneStep>, Vec<[f64; D]>) {
    let region = region(world);
    let model = match base(world) {
        Nav::Sphere(s) => s,
        Nav::Star(s) => s.model,
    };
    let budget = Budget::new(&opts.proof);
    let s = search_k_on(&model, world.tuning.k, &region, opts, &budget, progress);
    (s.k, s.steps, s.tracked)
}

/// What the search over `k` found.
struct KSearch<const D: usize> {
    k: f64,
    steps: Vec<TuneStep>,
    tracked: Vec<[f64; D]>,
    /// The model sphere world's proof at `k`, when one ran.
    proof: Option<Proof>,
}

/// A census violation that is a located critical point of a forbidden index (accepted by the
/// Kantorovich test, non-degenerate): what a proof at the same `k` would confirm.
fn located_violation(v: &Violation) -> bool {
    matches!(
        v,
        Violation::SpuriousMinimum { .. }
            | Violation::InteriorMaximum { .. }
            | Violation::DestinationNotMinimum { .. }
    )
}

fn search_k_on<const D: usize>(
    model: &SphereWorld<D>,
    given: Option<f64>,
    region: &Region<D>,
    opts: &TuningOptions,
    budget: &Budget,
    progress: &mut dyn FnMut(&str),
) -> KSearch<D> {
    let mut steps = Vec::new();
    let quick = CensusOptions {
        starts: (opts.census.starts / 10).max(200),
        ..opts.census.clone()
    };
    // Continuation in k: every census starts from the region's seeds plus every critical
    // point found at the ks tried before (a point moves continuously with k until it meets
    // its partner; seeded from a neighbouring k, it is found again without luck).
    let mut tracked: Vec<[f64; D]> = Vec::new();
    let mut proofs: Vec<(f64, Proof)> = Vec::new();
    let track = |tracked: &mut Vec<[f64; D]>, q: [f64; D]| {
        let near = |t: &[f64; D]| {
            norm(&std::array::from_fn::<f64, D, _>(|i| t[i] - q[i])) < 1e-9 * region.scale
        };
        if tracked.len() < 20_000 && !tracked.iter().any(near) {
            tracked.push(q);
        }
    };
    // One k: the quick census first. A located critical point of a forbidden index fails k
    // (a proof would only confirm it). Otherwise the proof decides where it completes, and
    // the census where it does not (or is off): with proofs the k chosen does not depend on
    // how many starts the census has, as long as its located points are real.
    let mut try_k = |kc: f64, steps: &mut Vec<TuneStep>| -> bool {
        let m = model.with_tuning(kc, Form::Conditioned);
        let mut model_region = region.clone();
        model_region.seeds.extend(tracked.iter().copied());
        let c = census::run(&m, &model_region, &quick);
        for p in c.critical_points.iter().filter(|p| !p.destination) {
            track(&mut tracked, p.q);
        }
        let violations = c.violations();
        let (pass, outcome) = if let Some(v) = violations.iter().find(|v| located_violation(v)) {
            (false, format!("census: {v}"))
        } else if let Some(p) =
            budget.prove(true, |po| prove::prove_sphere_world(&m, po, &|_, _| {}))
        {
            for cp in p.critical_points.iter().filter(|cp| !cp.destination) {
                track(
                    &mut tracked,
                    std::array::from_fn(|i| 0.5 * (cp.lo[i] + cp.hi[i])),
                );
            }
            let r = if p.proved() {
                (
                    true,
                    format!(
                        "model sphere world proved ({} boxes, {:.2} s)",
                        p.boxes, p.elapsed_s
                    ),
                )
            } else if p.refuted() {
                (
                    false,
                    format!(
                        "proof: {}",
                        p.violations.first().cloned().unwrap_or_default()
                    ),
                )
            } else {
                let why = p.violations.first().cloned().unwrap_or_default();
                if c.certified() {
                    (
                        true,
                        format!(
                            "proof incomplete ({why}); model sphere world certified by the census"
                        ),
                    )
                } else {
                    (
                        false,
                        format!("proof incomplete ({why}); census: {}", c.first_violation()),
                    )
                }
            };
            proofs.push((kc, p));
            r
        } else if c.certified() {
            (
                true,
                "model sphere world certified by the census".to_string(),
            )
        } else {
            (false, format!("census: {}", c.first_violation()))
        };
        progress(&format!("k = {kc}: {outcome}"));
        steps.push(TuneStep {
            k: kc,
            lambda: None,
            outcome,
        });
        pass
    };
    let k = match given {
        Some(k) => {
            try_k(k, &mut steps);
            k
        }
        None => {
            // Up the ladder to the first pass, then bisect the integers below it.
            let ladder: Vec<f64> = K_LADDER
                .iter()
                .copied()
                .filter(|k| *k <= opts.k_max)
                .collect();
            let mut lo = None;
            let mut hi = None;
            for &kc in &ladder {
                if try_k(kc, &mut steps) {
                    hi = Some(kc);
                    break;
                }
                lo = Some(kc);
            }
            match (lo, hi) {
                (Some(mut lo), Some(mut hi)) => {
                    // To the integer below 16, to a sixteenth of k above: each passing k
                    // costs a whole proof, and k = 129 or 136 makes no difference that
                    // matters.
                    while hi - lo > (hi / 16.0).floor().max(1.0) {
                        let mid = ((lo + hi) / 2.0).round();
                        if try_k(mid, &mut steps) {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    hi
                }
                (None, Some(hi)) => hi,
                _ => ladder.last().copied().unwrap_or(2.0),
            }
        }
    };
    // The proof at the chosen k, complete (a proof stopped at its first refutation is not
    // the whole story of the function served: run it again without stopping, if budget
    // remains).
    let proof = match proofs.into_iter().rev().find(|(kc, _)| *kc == k) {
        Some((_, p)) if p.proved() || !p.refuted() => Some(p),
        _ => budget.prove(false, |po| {
            prove::prove_sphere_world(&model.with_tuning(k, Form::Conditioned), po, &|_, _| {})
        }),
    };
    KSearch {
        k,
        steps,
        tracked,
        proof,
    }
}

/// A star world's proof when the budget is spent before its map's: the model's, with the map
/// named unproved.
fn out_of_budget<const D: usize>(model: &Proof, map: &PurgingMap<D>) -> Proof {
    match &map.switches {
        Switches::Compact { .. } if map.leaves.is_empty() => {
            let mut p = model.clone();
            p.subject = "model_sphere_world".into();
            p.unproved.push(
                "the star-to-sphere map h: the proof budget was spent before its proof".into(),
            );
            p
        }
        // Nothing to run: the map is named unproved at once.
        _ => prove::prove_map(model.clone(), map, &ProofOptions::default()),
    }
}

/// Tune and certify a world's navigation function. `progress` receives one line per step.
pub fn tune<const D: usize>(
    world: &World<D>,
    opts: &TuningOptions,
    progress: &mut dyn FnMut(&str),
) -> Tuned<D> {
    let region = region(world);
    let base = base(world);
    let budget = Budget::new(&opts.proof);

    // 1. k on the model sphere world.
    let model = match &base {
        Nav::Sphere(s) => s.clone(),
        Nav::Star(s) => s.model.clone(),
    };
    let KSearch {
        k,
        mut steps,
        tracked,
        proof: model_proof,
    } = search_k_on(&model, world.tuning.k, &region, opts, &budget, progress);

    let mut final_region = region.clone();
    final_region.seeds.extend(tracked.iter().copied());
    // 2. The star-to-sphere map for star worlds (its collars, or λ), then the census of the
    //    function (form-independent: both forms share the census function). The final census
    //    is also seeded with the model's critical points tracked through the k search.
    let form0 = Form::Conditioned;
    let mut model_census = None;
    let (nav, diffeo, census, proof) = match &base {
        Nav::Sphere(s) => {
            let nav = Nav::Sphere(s.with_tuning(k, form0));
            let c = final_census(&nav, &final_region, &opts.census, model_proof.as_ref());
            (nav, None, c, model_proof)
        }
        Nav::Star(_) => {
            let dsamples = free_samples(
                &base,
                &region,
                opts.diffeo_samples,
                opts.census.seed ^ 0xd1ff,
            );
            // The transforms to try: the file's, else compact switches (provable), then the
            // paper's analytic and the normalised switches.
            let transforms = if world.tuning.transform_given() {
                vec![world.tuning.transform()]
            } else {
                vec![
                    Transform::Compact,
                    Transform::Analytic,
                    Transform::Normalized,
                ]
            };
            // Without a certifying map: the last one whose check of h passed, with its census
            // (else the last one tried).
            let mut last = None;
            type Passed<const D: usize> = (
                Nav<D>,
                DiffeoCheck,
                Census<D>,
                Option<Census<D>>,
                Option<Proof>,
            );
            // Without a certifying map, what is reported is the first transform's (the
            // default's: compact switches unless the file names one), not the last tried.
            let mut last_passed: Option<(Transform, Passed<D>)> = None;
            let mut found = None;
            let single = transforms.len() == 1;
            'transforms: for t in &transforms {
                let Nav::Star(s) = base_with(world, *t) else {
                    unreachable!("a star world's base is a star world")
                };
                let bsamples = boundary_samples(&s.map, 64, opts.census.seed ^ 0xb0);
                let maps: Vec<PurgingMap<D>> = match (&s.map.switches, world.tuning.lambda) {
                    (Switches::Compact { .. }, _) => vec![s.map.clone()],
                    (Switches::Analytic { .. }, Some(l)) => vec![s.map.with_lambda(l)],
                    (Switches::Analytic { .. }, None) => (0..=opts.log10_lambda_max)
                        .map(|e| s.map.with_lambda(10f64.powi(e)))
                        .collect(),
                };
                let given = single && maps.len() == 1;
                for map in maps {
                    let label = match map.lambda() {
                        Some(l) => format!("{} lambda = {l:.0e}", t.name()),
                        None => {
                            let Switches::Compact { eps } = &map.switches else {
                                unreachable!()
                            };
                            let active: Vec<f64> =
                                eps.iter().copied().filter(|e| *e > 0.0).collect();
                            format!(
                                "compact switches (collars {:.2e}..{:.2e})",
                                active.iter().copied().fold(f64::INFINITY, f64::min),
                                active.iter().copied().fold(0.0, f64::max)
                            )
                        }
                    };
                    let lam = map.lambda();
                    let dc = check_diffeo(&map, &dsamples, &bsamples);
                    if !dc.passed() {
                        let outcome = dc.reason();
                        progress(&format!("{label}: {outcome}"));
                        steps.push(TuneStep {
                            k,
                            lambda: lam,
                            outcome,
                        });
                        if single || last.is_none() || *t == transforms[0] {
                            last = Some((Nav::Star(StarWorld::new(map, k, form0)), dc));
                        }
                        continue;
                    }
                    let star = StarWorld::new(map, k, form0);
                    let proof = model_proof.as_ref().map(|mp| {
                        budget
                            .prove(false, |po| prove::prove_map(mp.clone(), &star.map, po))
                            .unwrap_or_else(|| out_of_budget(mp, &star.map))
                    });
                    let nav = Nav::Star(star);
                    let (c, mc) =
                        final_star_census(&nav, &final_region, &opts.census, proof.as_ref());
                    model_census = mc;
                    let ok = match &proof {
                        Some(p) if p.proved() => true,
                        Some(p) if p.refuted() => false,
                        _ => c.certified(),
                    };
                    let outcome = match &proof {
                        Some(p) if p.proved() => "proved".to_string(),
                        _ if c.certified() => "certified by the census".to_string(),
                        _ => c.first_violation(),
                    };
                    progress(&format!("{label}: diffeomorphism on samples; {outcome}"));
                    steps.push(TuneStep {
                        k,
                        lambda: lam,
                        outcome,
                    });
                    if ok || given {
                        found = Some((nav, Some(dc), c, proof));
                        break 'transforms;
                    }
                    if last_passed.as_ref().is_none_or(|(lt, _)| lt == t) {
                        last_passed = Some((*t, (nav, dc, c, model_census.take(), proof)));
                    }
                }
                if transforms.len() > 1 {
                    progress(&format!(
                        "transform {} did not certify; trying the next",
                        t.name()
                    ));
                }
            }
            match (found, last_passed) {
                (Some(f), _) => f,
                (None, Some((_, (nav, dc, c, mc, p)))) => {
                    model_census = mc;
                    (nav, Some(dc), c, p)
                }
                (None, None) => {
                    let (nav, dc) = last.expect("at least one map is tried");
                    let (c, mc) = certify_with_model(&nav, &final_region, &opts.census);
                    model_census = mc;
                    let p = match (&nav, &model_proof) {
                        (Nav::Star(s), Some(mp)) => Some(
                            budget
                                .prove(false, |po| prove::prove_map(mp.clone(), &s.map, po))
                                .unwrap_or_else(|| out_of_budget(mp, &s.map)),
                        ),
                        _ => None,
                    };
                    (nav, Some(dc), c, p)
                }
            }
        }
    };

    // 3. The form and the gains, from trial runs. With K_p = ω²/μ (μ the smallest
    //    eigenvalue of φ's Hessian at the destination, the same for both forms) and
    //    K_d = 2ω, the closed loop q̈ = −K_p∇φ − K_d q̇ is the ω = 1 loop in the time
    //    t' = ωt, so a run's time to the goal is exactly T(1)/ω. Simulate a few random
    //    starts at ω = 1 for each form, keep the faster form, and pick ω so that the
    //    slowest trial run takes about `target_time_s`.
    let mu = symmetric_eigenvalues(nav.hessian(&world.destination).hess)[0];
    let mu = if mu > 0.0 && mu.is_finite() { mu } else { 1.0 };
    let trial_starts = trial_starts(world, &nav, &region, 16, opts.census.seed ^ 0x7a1);
    // Trials run at ω₀ = 100 (times scale back exactly), which keeps the step count of a
    // very slow run bounded.
    const OMEGA0: f64 = 100.0;
    let trial = |f: Form, cap_s: f64| -> (f64, f64) {
        let n = nav.retuned(k, f);
        let o = crate::sim::SimOptions {
            kp: OMEGA0 * OMEGA0 / mu,
            kd: 2.0 * OMEGA0,
            max_time_s: cap_s.min(2e5) / OMEGA0,
            max_step_s: 0.5,
            record: false,
            ..Default::default()
        };
        let clearance = |q: &[f64; D]| world.clearance(q).0;
        let mut times: Vec<f64> = trial_starts
            .par_iter()
            .map(|s| {
                let r = crate::sim::simulate(&n, &clearance, s, &o);
                if r.reached {
                    r.time_s * OMEGA0
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let med = median(samples_gradient(&n, &trial_starts));
        (times.last().copied().unwrap_or(f64::INFINITY), med)
    };
    // The conditioned form first; the paper's form only needs to beat it.
    let (t_cond, g_cond) = trial(Form::Conditioned, f64::INFINITY);
    let (t_kr, g_kr) = trial(Form::KoditschekRimon, t_cond * 1.01);
    let form = opts.form.unwrap_or(if t_kr < t_cond {
        Form::KoditschekRimon
    } else {
        Form::Conditioned
    });
    let t1 = if form == Form::KoditschekRimon {
        t_kr
    } else {
        t_cond
    };
    let omega = opts.omega.unwrap_or_else(|| {
        if t1.is_finite() {
            (t1 / opts.target_time_s).clamp(1.0, 1e5)
        } else {
            OMEGA0
        }
    });
    progress(&format!(
        "form: {} (slowest of {} trial runs at omega = 1: koditschek_rimon {t_kr:.1} s, conditioned {t_cond:.1} s); omega = {omega:.3}",
        form.name(),
        trial_starts.len()
    ));
    let nav = nav.retuned(k, form);
    let mut census = census;
    for p in &mut census.critical_points {
        p.phi = nav.value(&p.q);
    }
    Tuned {
        nav,
        census,
        diffeo,
        kp: omega * omega / mu,
        kd: 2.0 * omega,
        omega,
        median_gradient: [(Form::KoditschekRimon, g_kr), (Form::Conditioned, g_cond)],
        trial_time_s: [(Form::KoditschekRimon, t_kr), (Form::Conditioned, t_cond)],
        model_census,
        steps,
        region,
        proof,
    }
}

fn samples_gradient<const D: usize>(n: &Nav<D>, pts: &[[f64; D]]) -> Vec<f64> {
    pts.iter()
        .map(|q| norm(&n.gradient(q).1))
        .filter(|g| g.is_finite())
        .collect()
}

/// Random free starts with positive true clearance, away from the destination.
fn trial_starts<const D: usize>(
    world: &World<D>,
    nav: &Nav<D>,
    region: &Region<D>,
    n: usize,
    seed: u64,
) -> Vec<[f64; D]> {
    let dest = world.destination;
    free_samples(nav, region, n * 4, seed)
        .into_iter()
        .filter(|q| {
            world.clearance(q).0 > 0.0
                && norm(&std::array::from_fn::<f64, D, _>(|i| q[i] - dest[i])) > 1e-2 * region.scale
        })
        .take(n)
        .collect()
}

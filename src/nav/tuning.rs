//! Certified tuning: the smallest `k` (and `λ`) for which the census certifies a
//! navigation function, the form to serve, and natural-motion gains.
//!
//! 1. `k` is searched on the model sphere world (cheap): `2, 3, 4, 5, 6, 8, 10, …` with a
//!    quick census at each, then a full census at the first that passes.
//! 2. For a star world, `λ` runs over powers of ten until `h_λ` is a diffeomorphism on
//!    samples: `det Dh_λ > 0` everywhere sampled, free space lands in the model free space,
//!    and boundary samples land on the model spheres. Then the census is run on `φ ∘ h_λ`
//!    itself; if it fails, `λ` grows further.
//! 3. The form: `koditschek_rimon` unless its gradient is numerically flat (median
//!    `‖∇φ‖·scale < 1e-4` over free space), in which case `conditioned`.
//! 4. Gains: `K_p = ω²/μ` with `μ` the smallest eigenvalue of `φ`'s Hessian at the
//!    destination, `K_d = 2ω` (critical damping of the slowest mode there).
//!
//! Explicit `[tuning]` values from the world file are checked the same way, not trusted.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use super::census::{self, Census, CensusOptions, Region};
use super::purging::determinant;
use super::{Form, NavigationFunction, PurgingMap, SphereWorld, StarWorld};
use crate::linalg::{norm, symmetric_eigenvalues};
use crate::scalar::Jet2;
use crate::world::World;

/// A navigation function of either kind.
#[derive(Clone, Debug)]
pub enum Nav<const D: usize> {
    /// A sphere world (no purging map).
    Sphere(SphereWorld<D>),
    /// A star world through `h_λ`.
    Star(StarWorld<D>),
}

macro_rules! delegate {
    ($self:ident, $n:ident => $e:expr) => {
        match $self {
            Nav::Sphere($n) => $e,
            Nav::Star($n) => $e,
        }
    };
}

impl<const D: usize> NavigationFunction<D> for Nav<D> {
    fn destination(&self) -> [f64; D] {
        delegate!(self, n => n.destination())
    }
    fn form(&self) -> Form {
        delegate!(self, n => n.form())
    }
    fn k(&self) -> f64 {
        delegate!(self, n => n.k())
    }
    fn value(&self, q: &[f64; D]) -> f64 {
        delegate!(self, n => n.value(q))
    }
    fn gradient(&self, q: &[f64; D]) -> (f64, [f64; D]) {
        delegate!(self, n => n.gradient(q))
    }
    fn hessian(&self, q: &[f64; D]) -> Jet2<D> {
        delegate!(self, n => n.hessian(q))
    }
    fn census_function(&self, q: &[f64; D]) -> Jet2<D> {
        delegate!(self, n => n.census_function(q))
    }
    fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        delegate!(self, n => n.blocking(q))
    }
}

impl<const D: usize> Nav<D> {
    /// `λ` for star worlds.
    pub fn lambda(&self) -> Option<f64> {
        match self {
            Nav::Sphere(_) => None,
            Nav::Star(s) => Some(s.lambda()),
        }
    }
    /// The same function with another `k` and form.
    pub fn retuned(&self, k: f64, form: Form) -> Self {
        match self {
            Nav::Sphere(s) => Nav::Sphere(s.with_tuning(k, form)),
            Nav::Star(s) => Nav::Star(StarWorld::new(s.map.clone(), k, form)),
        }
    }
}

/// Run the census of a navigation function. For a star world the model sphere world's
/// critical points are found first and pulled back through `h_λ` as extra starting points
/// (if `h_λ` is a diffeomorphism they are exactly the critical points of `φ ∘ h_λ`; the
/// census then verifies them, and everything else it finds, on `φ ∘ h_λ` itself).
pub fn certify<const D: usize>(nav: &Nav<D>, region: &Region<D>, opts: &CensusOptions) -> Census<D> {
    match nav {
        Nav::Sphere(_) => census::run(nav, region, opts),
        Nav::Star(s) => {
            let model = census::run(&s.model, region, opts);
            let mut r = region.clone();
            for p in model.critical_points.iter().filter(|p| !p.destination) {
                if let Some(q) = s.map.preimage(&p.q) {
                    r.seeds.push(q);
                }
            }
            census::run(nav, &r, opts)
        }
    }
}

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
    /// Natural frequency `ω` of the slowest mode at the destination, rad/s.
    pub omega: f64,
    /// Force a form instead of choosing.
    pub form: Option<Form>,
}

impl Default for TuningOptions {
    fn default() -> Self {
        TuningOptions {
            census: CensusOptions::default(),
            k_max: 256.0,
            log10_lambda_max: 40,
            diffeo_samples: 4000,
            omega: 1.0,
            form: None,
        }
    }
}

/// Result of the diffeomorphism check of `h_λ` on samples.
#[derive(Clone, Debug, Serialize)]
pub struct DiffeoCheck {
    /// Free-space samples checked.
    pub samples: usize,
    /// Samples with `det Dh_λ ≤ 0` (folds).
    pub folds: usize,
    /// Samples mapped outside the model free space.
    pub escaped: usize,
    /// Largest distance of a mapped boundary sample from its model sphere, relative to the
    /// sphere's radius.
    pub boundary_error: f64,
    /// Smallest `det Dh_λ` seen.
    pub min_det: f64,
}

impl DiffeoCheck {
    /// Whether the check passed.
    pub fn passed(&self) -> bool {
        self.folds == 0 && self.escaped == 0 && self.boundary_error < 1e-6
    }
}

/// One step of the search, for the report.
#[derive(Clone, Debug, Serialize)]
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
    /// Whether the census (and the diffeomorphism check) certified it.
    pub certified: bool,
    /// The diffeomorphism check (star worlds).
    pub diffeo: Option<DiffeoCheck>,
    /// Proportional gain.
    pub kp: f64,
    /// Damping gain.
    pub kd: f64,
    /// Median `‖∇φ‖` over free-space samples for each form, at the chosen `k`.
    pub median_gradient: [(Form, f64); 2],
    /// The search log.
    pub steps: Vec<TuneStep>,
    /// The sampling region used by the census.
    pub region: Region<D>,
}

/// The census region of a world: its workspace's bounding box and seeds just behind every
/// obstacle as seen from the destination.
pub fn region<const D: usize>(world: &World<D>) -> Region<D> {
    let c0 = world.workspace.implicit.center();
    let r0 = world.workspace.rho;
    let lo = c0.map(|c| c - r0);
    let hi = c0.map(|c| c + r0);
    let dest = world.destination;
    let mut seeds = Vec::new();
    for o in &world.obstacles {
        let c = o.implicit.center();
        let d: [f64; D] = std::array::from_fn(|i| c[i] - dest[i]);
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
    Region {
        lo,
        hi,
        scale: r0,
        seeds,
        euler_characteristic: census::euler_characteristic(D, world.obstacles.len()),
    }
}

/// The untuned function of a world (`k = 2`, `λ = 1`).
pub fn base<const D: usize>(world: &World<D>) -> Nav<D> {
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
        let map = PurgingMap {
            destination: world.destination,
            lambda: 1.0,
            workspace: world.workspace.implicit.clone(),
            workspace_rho: world.workspace.rho,
            obstacles: world.obstacles.iter().map(|o| o.implicit.clone()).collect(),
            rho: world.obstacles.iter().map(|o| o.rho).collect(),
        };
        Nav::Star(StarWorld::new(map, 2.0, Form::KoditschekRimon))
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

/// Check that `h_λ` is a diffeomorphism onto the model world, on samples.
pub fn check_diffeo<const D: usize>(
    map: &PurgingMap<D>,
    samples: &[[f64; D]],
    boundary: &[(usize, [f64; D])],
) -> DiffeoCheck {
    let model = map.model(2.0, Form::KoditschekRimon);
    let mut folds = 0;
    let mut escaped = 0;
    let mut min_det = f64::INFINITY;
    for q in samples {
        match map.jacobian(q) {
            Some((h, dh)) => {
                let det = determinant(dh);
                min_det = min_det.min(det);
                if !(det > 0.0) {
                    folds += 1;
                }
                if model.blocking(&h).is_some() {
                    escaped += 1;
                }
            }
            None => escaped += 1,
        }
    }
    let mut boundary_error: f64 = 0.0;
    for (j, q) in boundary {
        let (c, rho) = if *j == 0 {
            (map.workspace.center(), map.workspace_rho)
        } else {
            (map.obstacles[j - 1].center(), map.rho[j - 1])
        };
        let err = match map.map(q) {
            Some(h) => ((norm(&std::array::from_fn::<f64, D, _>(|i| h[i] - c[i])) - rho) / rho).abs(),
            None => f64::INFINITY,
        };
        boundary_error = boundary_error.max(err);
    }
    DiffeoCheck {
        samples: samples.len(),
        folds,
        escaped,
        boundary_error,
        min_det,
    }
}

/// Points just inside free space next to every fitted boundary (`j = 0` the workspace).
fn boundary_samples<const D: usize>(map: &PurgingMap<D>, per: usize, seed: u64) -> Vec<(usize, [f64; D])> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    for j in 0..=map.obstacles.len() {
        let imp = if j == 0 { &map.workspace } else { &map.obstacles[j - 1] };
        let c = imp.center();
        for _ in 0..per {
            let mut u: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = norm(&u);
            if n < 1e-3 {
                continue;
            }
            u = u.map(|v| v / n);
            let r = imp.radius(&u);
            let f = if j == 0 { 1.0 - 1e-9 } else { 1.0 + 1e-9 };
            let q: [f64; D] = std::array::from_fn(|i| c[i] + u[i] * r * f);
            if map.blocking(&q).is_none() {
                out.push((j, q));
            }
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

const K_LADDER: [f64; 24] = [
    2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0, 20.0, 24.0, 28.0, 32.0, 40.0, 48.0,
    56.0, 64.0, 80.0, 96.0, 128.0, 192.0, 256.0,
];

/// Tune and certify a world's navigation function. `progress` receives one line per step.
pub fn tune<const D: usize>(
    world: &World<D>,
    opts: &TuningOptions,
    progress: &mut dyn FnMut(&str),
) -> Tuned<D> {
    let region = region(world);
    let base = base(world);
    let mut steps = Vec::new();
    let quick = CensusOptions {
        starts: (opts.census.starts / 4).max(200),
        ..opts.census.clone()
    };

    // 1. k on the model sphere world.
    let model = match &base {
        Nav::Sphere(s) => s.clone(),
        Nav::Star(s) => s.model.clone(),
    };
    let model_region = Region {
        seeds: region.seeds.clone(),
        ..region.clone()
    };
    let ks: Vec<f64> = match world.tuning.k {
        Some(k) => vec![k],
        None => K_LADDER.iter().copied().filter(|k| *k <= opts.k_max).collect(),
    };
    let mut k = ks[ks.len() - 1];
    for &kc in &ks {
        let m = model.with_tuning(kc, Form::Conditioned);
        let c = census::run(&m, &model_region, &quick);
        let outcome = if c.certified() {
            "model sphere world certified".to_string()
        } else {
            c.violations[0].clone()
        };
        progress(&format!("k = {kc}: {outcome}"));
        steps.push(TuneStep {
            k: kc,
            lambda: None,
            outcome,
        });
        k = kc;
        if c.certified() {
            break;
        }
    }

    // 2. The form, from the gradients of both at this k.
    let samples = free_samples(&base, &region, opts.diffeo_samples.min(2000), opts.census.seed ^ 0x5eed);
    let grad_median = |f: Form| {
        let n = base.retuned(k, f);
        median(samples.iter().map(|q| norm(&n.gradient(q).1)).filter(|g| g.is_finite()).collect())
    };
    let kr = grad_median(Form::KoditschekRimon);
    let cond = grad_median(Form::Conditioned);
    let form = opts.form.unwrap_or(if kr * region.scale >= 1e-4 {
        Form::KoditschekRimon
    } else {
        Form::Conditioned
    });
    progress(&format!(
        "form: {} (median |grad phi|: koditschek_rimon {kr:.3e}, conditioned {cond:.3e})",
        form.name()
    ));

    // 3. λ for star worlds, then the census of the function served.
    let (nav, diffeo, census) = match &base {
        Nav::Sphere(s) => {
            let nav = Nav::Sphere(s.with_tuning(k, form));
            let c = census::run(&nav, &region, &opts.census);
            (nav, None, c)
        }
        Nav::Star(s) => {
            let dsamples = free_samples(&base, &region, opts.diffeo_samples, opts.census.seed ^ 0xd1ff);
            let bsamples = boundary_samples(&s.map, 64, opts.census.seed ^ 0xb0);
            let lambdas: Vec<f64> = match world.tuning.lambda {
                Some(l) => vec![l],
                None => (0..=opts.log10_lambda_max).map(|e| 10f64.powi(e)).collect(),
            };
            let mut last = None;
            for lam in lambdas {
                let map = s.map.with_lambda(lam);
                let dc = check_diffeo(&map, &dsamples, &bsamples);
                if !dc.passed() {
                    let outcome = format!(
                        "h_lambda not a diffeomorphism: {} folds, {} escaped of {} samples, boundary error {:.1e}",
                        dc.folds, dc.escaped, dc.samples, dc.boundary_error
                    );
                    progress(&format!("lambda = {lam:.0e}: {outcome}"));
                    steps.push(TuneStep {
                        k,
                        lambda: Some(lam),
                        outcome,
                    });
                    last = Some((Nav::Star(StarWorld::new(map, k, form)), dc));
                    continue;
                }
                let nav = Nav::Star(StarWorld::new(map, k, form));
                let c = certify(&nav, &region, &opts.census);
                let outcome = if c.certified() {
                    "certified".to_string()
                } else {
                    c.violations[0].clone()
                };
                progress(&format!("lambda = {lam:.0e}: diffeomorphism on samples; census: {outcome}"));
                steps.push(TuneStep {
                    k,
                    lambda: Some(lam),
                    outcome,
                });
                let done = c.certified();
                last = Some((nav.clone(), dc.clone()));
                if done || world.tuning.lambda.is_some() {
                    return finish(world, nav, c, Some(dc), steps, region, opts, [kr, cond]);
                }
            }
            let (nav, dc) = last.expect("at least one lambda is tried");
            let c = certify(&nav, &region, &opts.census);
            (nav, Some(dc), c)
        }
    };
    finish(world, nav, census, diffeo, steps, region, opts, [kr, cond])
}

#[allow(clippy::too_many_arguments)]
fn finish<const D: usize>(
    _world: &World<D>,
    nav: Nav<D>,
    census: Census<D>,
    diffeo: Option<DiffeoCheck>,
    steps: Vec<TuneStep>,
    region: Region<D>,
    opts: &TuningOptions,
    medians: [f64; 2],
) -> Tuned<D> {
    let h = nav.hessian(&nav.destination());
    let mu = symmetric_eigenvalues(h.hess)[0];
    let (kp, kd) = if mu > 0.0 && mu.is_finite() {
        (opts.omega * opts.omega / mu, 2.0 * opts.omega)
    } else {
        (1.0, 2.0)
    };
    let certified = census.certified() && diffeo.as_ref().is_none_or(|d| d.passed());
    Tuned {
        nav,
        census,
        certified,
        diffeo,
        kp,
        kd,
        median_gradient: [
            (Form::KoditschekRimon, medians[0]),
            (Form::Conditioned, medians[1]),
        ],
        steps,
        region,
    }
}

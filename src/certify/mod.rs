//! Certified tuning: the smallest `k` (and a `λ`) for which the census certifies a
//! navigation function, the form to serve, and natural-motion gains
//! (`docs/theory.md`, "Tuning k, λ, the form and the gains").
//!
//! 1. `k` is searched on the model sphere world (cheap), with a quick census (a tenth of
//!    the starts, at least 200) at each candidate: up the ladder `2, 3, 4, 6, 8, 12, 16,
//!    24, …, 384` ([`K_LADDER`]) to the first that passes, then by bisection over the
//!    integers between it and the last that failed.
//! 2. For a star world, `λ` runs over the powers of ten `1, 10, …, 10^40` until `h_λ` is a
//!    diffeomorphism on samples ([`check_diffeo`]: `det Dh_λ > 0` at every free sample, free
//!    space lands in the model free space, boundary samples land on the model spheres) and
//!    the full census of `φ ∘ h_λ` ([`certify`]) passes.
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
pub mod report;

pub use report::CheckReport;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::linalg::{norm, symmetric_eigenvalues};
use crate::nav::census::{self, Census, CensusOptions, Region};
use crate::nav::purging::determinant;
use crate::nav::{Form, Nav, NavigationFunction, PurgingMap, SphereWorld, StarWorld};
use crate::world::World;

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
}

impl Default for TuningOptions {
    fn default() -> Self {
        TuningOptions {
            census: CensusOptions::default(),
            k_max: 384.0,
            log10_lambda_max: 40,
            diffeo_samples: 4000,
            omega: None,
            target_time_s: 30.0,
            form: None,
        }
    }
}

/// Result of the diffeomorphism check of `h_λ` on samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiffeoCheck {
    /// Free-space samples checked.
    pub samples: usize,
    /// Samples with `det Dh_λ ≤ 0` (folds).
    pub folds: usize,
    /// Samples mapped outside the model free space.
    pub escaped: usize,
    /// Largest distance of a mapped boundary sample from its model sphere, relative to the
    /// sphere's radius (on boundary `j`, `h_λ = T_j` exactly; this checks the scaling and
    /// that no other boundary touches it: a touching sample counts as infinite error).
    #[serde(deserialize_with = "report::nan_if_null")]
    pub boundary_error: f64,
    /// Smallest `det Dh_λ` seen.
    #[serde(deserialize_with = "report::nan_if_null")]
    pub min_det: f64,
}

impl DiffeoCheck {
    /// Whether the check passed.
    pub fn passed(&self) -> bool {
        self.folds == 0 && self.escaped == 0 && self.boundary_error < 1e-6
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
    /// Whether the census (and the diffeomorphism check) certified it.
    pub certified: bool,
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
            workspace: world.workspace.implicit.fast(),
            workspace_rho: world.workspace.rho,
            obstacles: world.obstacles.iter().map(|o| o.implicit.fast()).collect(),
            rho: world.obstacles.iter().map(|o| o.rho).collect(),
        };
        Nav::Star(StarWorld::new(map, 2.0, Form::KoditschekRimon))
    }
}

/// The world's function at a given `k`, `λ` (star worlds) and form, without tuning or
/// certifying: what a cached or given tuning serves.
pub fn rebuild<const D: usize>(
    world: &World<D>,
    k: f64,
    lambda: Option<f64>,
    form: Form,
) -> Nav<D> {
    match base(world) {
        Nav::Sphere(s) => Nav::Sphere(s.with_tuning(k, form)),
        Nav::Star(s) => Nav::Star(StarWorld::new(
            s.map.with_lambda(lambda.unwrap_or(1.0)),
            k,
            form,
        )),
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
        let (imp, rho) = map.boundary(*j);
        let c = imp.center();
        let err = match map.boundary_image(*j, q) {
            Some(h) => {
                ((norm(&std::array::from_fn::<f64, D, _>(|i| h[i] - c[i])) - rho) / rho).abs()
            }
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
            let mut u: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = norm(&u);
            if n < 1e-3 {
                continue;
            }
            u = u.map(|v| v / n);
            let r = imp.radius(&u);
            out.push((j, std::array::from_fn(|i| c[i] + u[i] * r)));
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

/// The ladder of `k` values tried before bisection.
pub const K_LADDER: [f64; 16] = [
    2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0, 96.0, 128.0, 192.0, 256.0, 384.0,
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
        starts: (opts.census.starts / 10).max(200),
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
    let mut try_k = |kc: f64, steps: &mut Vec<TuneStep>| -> bool {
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
        c.certified()
    };
    let k = match world.tuning.k {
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
                    while hi - lo > 1.0 {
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

    // 2. λ for star worlds, then the census of the function (form-independent: both forms
    //    share the census function).
    let form0 = Form::Conditioned;
    let mut model_census = None;
    let (nav, diffeo, census) = match &base {
        Nav::Sphere(s) => {
            let nav = Nav::Sphere(s.with_tuning(k, form0));
            let c = census::run(&nav, &region, &opts.census);
            (nav, None, c)
        }
        Nav::Star(s) => {
            let dsamples = free_samples(
                &base,
                &region,
                opts.diffeo_samples,
                opts.census.seed ^ 0xd1ff,
            );
            let bsamples = boundary_samples(&s.map, 64, opts.census.seed ^ 0xb0);
            let lambdas: Vec<f64> = match world.tuning.lambda {
                Some(l) => vec![l],
                None => (0..=opts.log10_lambda_max).map(|e| 10f64.powi(e)).collect(),
            };
            let mut last = None;
            let mut found = None;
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
                    last = Some((Nav::Star(StarWorld::new(map, k, form0)), dc));
                    continue;
                }
                let nav = Nav::Star(StarWorld::new(map, k, form0));
                let (c, mc) = certify_with_model(&nav, &region, &opts.census);
                model_census = mc;
                let outcome = if c.certified() {
                    "certified".to_string()
                } else {
                    c.violations[0].clone()
                };
                progress(&format!(
                    "lambda = {lam:.0e}: diffeomorphism on samples; census: {outcome}"
                ));
                steps.push(TuneStep {
                    k,
                    lambda: Some(lam),
                    outcome,
                });
                if c.certified() || world.tuning.lambda.is_some() {
                    found = Some((nav, Some(dc), c));
                    break;
                }
                last = Some((nav, dc));
            }
            match found {
                Some(f) => f,
                None => {
                    let (nav, dc) = last.expect("at least one lambda is tried");
                    let (c, mc) = certify_with_model(&nav, &region, &opts.census);
                    model_census = mc;
                    (nav, Some(dc), c)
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
    let certified = census.certified() && diffeo.as_ref().is_none_or(|d| d.passed());
    Tuned {
        nav,
        census,
        certified,
        diffeo,
        kp: omega * omega / mu,
        kd: 2.0 * omega,
        omega,
        median_gradient: [(Form::KoditschekRimon, g_kr), (Form::Conditioned, g_cond)],
        trial_time_s: [(Form::KoditschekRimon, t_kr), (Form::Conditioned, t_cond)],
        model_census,
        steps,
        region,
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

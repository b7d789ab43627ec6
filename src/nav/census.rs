//! The critical-point census: find every critical point of a navigation function in free
//! space, classify it, and check the navigation-function properties.
//!
//! Away from the destination the critical points of `φ` are those of the census function
//! `L = ln(γ^k/β)` with the same indices ([`NavigationFunction::census_function`]), so the
//! census runs Newton's method on `∇L = 0` from a dense sample of free space (plus seeds
//! just behind every obstacle, where the saddles live), with a backtracking line search on
//! `‖∇L‖²` (Newton's direction is a descent direction for it at every non-degenerate point,
//! whatever the index). Converged points are deduplicated and classified by the signs of the
//! Hessian's eigenvalues. The destination is added after checking that `φ`'s Hessian is
//! positive definite there.
//!
//! Where the Newton step becomes short, the endpoint is judged. It is *rejected* when its
//! residual `‖∇L‖` is not small (the iteration stalled at a point that is not critical). It
//! is *accepted* when the residual is small and a Kantorovich-style test passes (a zero of
//! `∇L` lies within a small ball of it, given the sampled Lipschitz constant of `∇²L`). An
//! endpoint with a small residual that fails the Kantorovich test is *unresolved*: it is kept,
//! because that is what a critical point near a fold looks like (a spurious minimum and a
//! saddle about to merge, where `h = βKη` tends to ½ from above and the Hessian is nearly
//! singular). Unresolved endpoints are clustered like accepted ones; a cluster not within the
//! de-duplication distance of an accepted point is a [`Violation::Unresolved`] candidate, which
//! blocks certification: a fold can never pass silently as "nothing there".
//!
//! Degeneracy is judged on the Hessian in the model world's coordinates
//! ([`NavigationFunction::census_model_hessian`]), which a diffeomorphism `h` does not distort;
//! an implementation returns NaN there where that Hessian says nothing (for a star world: where
//! `det Dh ≤ 0`), which makes the point degenerate. Critical points near the destination are
//! kept and classified.
//!
//! A navigation function is certified ([`Census::certified`]) when the census finds exactly
//! one minimum, at the destination; no degenerate critical point; no unresolved candidate; no
//! interior maximum; and the Morse relation `Σ (−1)^index = χ(F)` holds, with
//! `χ = 1 + (−1)^{D−1} M` for a ball with `M` star-shaped holes. What fails is a list of
//! [`Violation`]s derived from the points found.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::NavigationFunction;
use crate::linalg::{nan_max, nan_min, norm, solve, symmetric_eigenvalues};

/// How hard the census looks.
#[derive(Clone, Debug)]
pub struct CensusOptions {
    /// Random starts in free space (in addition to the seeds).
    pub starts: usize,
    /// Seed of the sampler.
    pub seed: u64,
    /// Newton iterations per start.
    pub max_iter: usize,
    /// A Hessian whose smallest |eigenvalue| is below this fraction of the largest is
    /// degenerate.
    pub degenerate_ratio: f64,
}

impl Default for CensusOptions {
    fn default() -> Self {
        CensusOptions {
            starts: 3000,
            seed: 1,
            max_iter: 50,
            degenerate_ratio: 1e-9,
        }
    }
}

/// One critical point.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CriticalPoint<const D: usize> {
    /// Where it is.
    #[serde(with = "crate::nav::census::arr")]
    pub q: [f64; D],
    /// Morse index: the number of negative Hessian eigenvalues.
    pub index: usize,
    /// `φ(q)`.
    pub phi: f64,
    /// Eigenvalues of the census function's Hessian (of `φ`'s at the destination), ascending.
    #[serde(with = "crate::nav::census::arr")]
    pub eigenvalues: [f64; D],
    /// Whether the Hessian is (numerically) singular.
    pub degenerate: bool,
    /// Whether this is the destination.
    pub destination: bool,
    /// How many starts converged here.
    pub hits: usize,
}

/// serde for fixed arrays of any length (`#[serde(with = "crate::nav::census::arr")]`).
pub mod arr {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};
    /// Serialize as a sequence.
    pub fn serialize<S: Serializer, const D: usize>(a: &[f64; D], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(a.iter())
    }
    /// Deserialize a sequence of exactly `D` numbers.
    pub fn deserialize<'de, De: Deserializer<'de>, const D: usize>(
        d: De,
    ) -> Result<[f64; D], De::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let n = v.len();
        v.try_into()
            .map_err(|_| De::Error::custom(format!("expected {D} numbers, got {n}")))
    }
}

/// What keeps a census from certifying.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Violation {
    /// The destination is not a non-degenerate minimum of `φ`.
    DestinationNotMinimum {
        /// `φ`'s Hessian eigenvalues there, ascending.
        eigenvalues: Vec<f64>,
    },
    /// A critical point whose Hessian is (numerically) singular.
    Degenerate {
        /// Where.
        q: Vec<f64>,
        /// The Hessian's eigenvalues (model coordinates), ascending.
        eigenvalues: Vec<f64>,
    },
    /// Newton endpoints with a small residual that the Kantorovich test could not resolve
    /// into a critical point, none near an accepted one: a critical point may sit there,
    /// degenerate or about to merge with a partner (a fold).
    Unresolved {
        /// Where (the first endpoint of the cluster).
        q: Vec<f64>,
        /// The Kantorovich quantity `h = βKη` there (∞ where it could not be evaluated);
        /// acceptance needs `h ≤ ½`.
        kantorovich: f64,
        /// How many starts ended in the cluster.
        hits: usize,
    },
    /// A minimum other than the destination.
    SpuriousMinimum {
        /// Where.
        q: Vec<f64>,
        /// `φ` there.
        phi: f64,
    },
    /// A maximum inside free space.
    InteriorMaximum {
        /// Where.
        q: Vec<f64>,
        /// `φ` there.
        phi: f64,
    },
    /// `Σ (−1)^index ≠ χ(F)`: a critical point was missed (or found twice).
    MorseRelation {
        /// The sum over the points found.
        morse_sum: i64,
        /// `χ(F)`.
        euler_characteristic: i64,
        /// How many points were found.
        points: usize,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = |q: &[f64]| {
            let parts: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
            format!("({})", parts.join(", "))
        };
        match self {
            Violation::DestinationNotMinimum { eigenvalues } => write!(
                f,
                "the destination is not a non-degenerate minimum (Hessian eigenvalues {eigenvalues:?})"
            ),
            Violation::Degenerate { q, eigenvalues } => write!(
                f,
                "degenerate critical point at {} (eigenvalues {eigenvalues:?})",
                at(q)
            ),
            Violation::Unresolved {
                q,
                kantorovich,
                hits,
            } => write!(
                f,
                "unresolved critical-point candidate at {} ({hits} start(s) ended there with a \
                 small gradient, but {}: a degenerate point or a fold)",
                at(q),
                if kantorovich.is_finite() {
                    format!("the Kantorovich test fails (h = {kantorovich:.6} > 0.5)")
                } else {
                    "the Kantorovich test cannot be evaluated (singular Hessian)".to_string()
                }
            ),
            Violation::SpuriousMinimum { q, phi } => {
                write!(f, "spurious minimum at {} (phi = {phi:.6})", at(q))
            }
            Violation::InteriorMaximum { q, phi } => {
                write!(f, "interior maximum at {} (phi = {phi:.6})", at(q))
            }
            Violation::MorseRelation {
                morse_sum,
                euler_characteristic,
                points,
            } => write!(
                f,
                "Morse relation fails: sum of (-1)^index over {points} critical points is \
                 {morse_sum}, but the free space has Euler characteristic {euler_characteristic}"
            ),
        }
    }
}

/// The census result.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Census<const D: usize> {
    /// Every critical point found, destination first.
    pub critical_points: Vec<CriticalPoint<D>>,
    /// `χ(F)` of the free space.
    pub euler_characteristic: i64,
    /// `Σ (−1)^index` over the critical points found.
    pub morse_sum: i64,
    /// Starts tried (random and seeded).
    pub starts: usize,
    /// How many of the starts were seeds (points behind obstacles, pulled-back model
    /// critical points) rather than random draws.
    pub seeds: usize,
    /// Starts whose Newton iteration converged (to a point that passed the residual and
    /// Kantorovich tests): the accepted endpoints.
    pub converged: usize,
    /// Starts whose iteration stopped on a short step at a point that failed the residual
    /// test (not a critical point).
    #[serde(default)]
    pub rejected: usize,
    /// Starts whose iteration stopped at a point with a small residual that failed the
    /// Kantorovich test (clustered; see [`Census::unresolved_points`]).
    #[serde(default)]
    pub unresolved: usize,
    /// The clusters of unresolved endpoints not within the de-duplication distance of an
    /// accepted critical point: each is a [`Violation::Unresolved`].
    #[serde(default)]
    pub unresolved_points: Vec<Unresolved<D>>,
}

/// A cluster of unresolved Newton endpoints (see the module documentation).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Unresolved<const D: usize> {
    /// The cluster's first endpoint.
    #[serde(with = "crate::nav::census::arr")]
    pub q: [f64; D],
    /// The largest Kantorovich quantity `h` among its endpoints (∞ where it could not be
    /// evaluated; `null` in JSON).
    #[serde(with = "crate::nav::census::inf_as_null")]
    pub kantorovich: f64,
    /// How many starts ended in it.
    pub hits: usize,
}

/// serde for a number that may be infinite: `null` in JSON, read back as `+∞`.
pub mod inf_as_null {
    use serde::{Deserialize, Deserializer, Serializer};
    /// Serialize a finite number as itself, anything else as `null`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }
    /// Deserialize a number, `null` as `+∞`.
    pub fn deserialize<'de, De: Deserializer<'de>>(d: De) -> Result<f64, De::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

impl<const D: usize> Census<D> {
    /// What keeps the census from certifying, derived from the points found: empty when it
    /// certifies.
    pub fn violations(&self) -> Vec<Violation> {
        let mut out = Vec::new();
        for p in &self.critical_points {
            if p.destination {
                if p.degenerate || p.index != 0 {
                    out.push(Violation::DestinationNotMinimum {
                        eigenvalues: p.eigenvalues.to_vec(),
                    });
                }
                continue;
            }
            let q = p.q.to_vec();
            if p.degenerate {
                out.push(Violation::Degenerate {
                    q,
                    eigenvalues: p.eigenvalues.to_vec(),
                });
            } else if p.index == 0 {
                out.push(Violation::SpuriousMinimum { q, phi: p.phi });
            } else if p.index == D {
                out.push(Violation::InteriorMaximum { q, phi: p.phi });
            }
        }
        for u in &self.unresolved_points {
            out.push(Violation::Unresolved {
                q: u.q.to_vec(),
                kantorovich: u.kantorovich,
                hits: u.hits,
            });
        }
        if self.morse_sum != self.euler_characteristic {
            out.push(Violation::MorseRelation {
                morse_sum: self.morse_sum,
                euler_characteristic: self.euler_characteristic,
                points: self.critical_points.len(),
            });
        }
        out
    }

    /// Whether the census certifies a navigation function: no [`Census::violations`].
    pub fn certified(&self) -> bool {
        self.violations().is_empty()
    }

    /// The first violation in words (empty when certified).
    pub fn first_violation(&self) -> String {
        self.violations()
            .first()
            .map(|v| v.to_string())
            .unwrap_or_default()
    }

    /// Every violation in words.
    pub fn violation_texts(&self) -> Vec<String> {
        self.violations().iter().map(|v| v.to_string()).collect()
    }

    /// Number of critical points of each index `0..=D`.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; D + 1];
        for p in &self.critical_points {
            c[p.index] += 1;
        }
        c
    }
}

/// The region the census samples: an axis-aligned box around the workspace, a length scale
/// and seeds (points where critical points are expected).
#[derive(Clone, Debug)]
pub struct Region<const D: usize> {
    /// Lower corner.
    pub lo: [f64; D],
    /// Upper corner.
    pub hi: [f64; D],
    /// A length scale of the world (the workspace radius).
    pub scale: f64,
    /// Extra starting points.
    pub seeds: Vec<[f64; D]>,
    /// `χ` of the free space.
    pub euler_characteristic: i64,
}

/// `χ` of a ball in `R^D` with `m` disjoint star-shaped holes.
pub fn euler_characteristic(dim: usize, m: usize) -> i64 {
    let s = if dim.is_multiple_of(2) { -1 } else { 1 };
    1 + s * m as i64
}

/// Run the census. See the module documentation.
pub fn run<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    region: &Region<D>,
    opts: &CensusOptions,
) -> Census<D> {
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let mut starts: Vec<[f64; D]> = region
        .seeds
        .iter()
        .copied()
        .filter(|q| nav.is_free(q))
        .collect();
    let seeds = starts.len();
    let mut attempts = 0usize;
    let mut drawn = 0usize;
    while drawn < opts.starts && attempts < opts.starts * 200 {
        attempts += 1;
        let q: [f64; D] = std::array::from_fn(|i| rng.random_range(region.lo[i]..region.hi[i]));
        if nav.is_free(&q) {
            starts.push(q);
            drawn += 1;
        }
    }
    let outcomes: Vec<Newton<D>> = starts
        .par_iter()
        .map(|q0| newton(nav, q0, region.scale, opts.max_iter))
        .collect();
    let mut rejected = 0usize;
    let mut found: Vec<[f64; D]> = Vec::new();
    let mut unresolved_ends: Vec<([f64; D], f64)> = Vec::new();
    for o in outcomes {
        match o {
            Newton::Converged(q) => found.push(q),
            Newton::Unresolved(q, h) => unresolved_ends.push((q, h)),
            Newton::Rejected => rejected += 1,
            Newton::Lost => {}
        }
    }
    let converged = found.len();
    let unresolved = unresolved_ends.len();

    // Deduplicate. Points near the destination are kept: L has no critical point there
    // (its gradient grows like 2k/‖q − q_d‖), so one that converged is a real one.
    let tol = 1e-6 * region.scale;
    let mut clusters: Vec<([f64; D], usize)> = Vec::new();
    for q in found {
        match clusters.iter_mut().find(|(c, _)| norm(&sub(c, &q)) < tol) {
            Some((_, n)) => *n += 1,
            None => clusters.push((q, 1)),
        }
    }
    // Unresolved endpoints: those within the de-duplication distance of an accepted point
    // are that point (its Kantorovich test failed only for that start's stopping point);
    // the others are clustered the same way and kept as candidates.
    let mut unresolved_points: Vec<Unresolved<D>> = Vec::new();
    for (q, h) in unresolved_ends {
        if let Some((_, n)) = clusters.iter_mut().find(|(c, _)| norm(&sub(c, &q)) < tol) {
            *n += 1;
            continue;
        }
        match unresolved_points
            .iter_mut()
            .find(|u| norm(&sub(&u.q, &q)) < tol)
        {
            Some(u) => {
                u.hits += 1;
                u.kantorovich = nan_max(u.kantorovich, h);
            }
            None => unresolved_points.push(Unresolved {
                q,
                kantorovich: h,
                hits: 1,
            }),
        }
    }

    let mut points = Vec::new();
    // The destination.
    let dest = nav.destination();
    let hd = nav.hessian(&dest);
    let evd = symmetric_eigenvalues(hd.hess);
    let dest_ok = evd[0] > opts.degenerate_ratio * evd[D - 1].abs() && evd[0] > 0.0;
    points.push(CriticalPoint {
        q: dest,
        index: evd.iter().filter(|e| **e < 0.0).count(),
        phi: hd.re,
        eigenvalues: evd,
        degenerate: !dest_ok,
        destination: true,
        hits: 0,
    });
    for (q, hits) in clusters {
        // Classified on the Hessian in model coordinates (congruent to the composite's at a
        // critical point, so the index is the same; undistorted by the map, so degeneracy
        // is judged relative to the model's own scale). A disagreement of the two indices
        // means the composite's Hessian is numerically unreliable: degenerate.
        let ev = symmetric_eigenvalues(nav.census_model_hessian(&q));
        let ev_composite = symmetric_eigenvalues(nav.census_function(&q).hess);
        // NaN eigenvalues (a model-side Hessian that says nothing) make the point degenerate.
        let big = ev.iter().fold(0.0f64, |m, e| nan_max(m, e.abs()));
        let small = ev.iter().fold(f64::INFINITY, |m, e| nan_min(m, e.abs()));
        let index = ev.iter().filter(|e| **e < 0.0).count();
        let index_composite = ev_composite.iter().filter(|e| **e < 0.0).count();
        let degenerate = !(small > opts.degenerate_ratio * big) || index != index_composite;
        points.push(CriticalPoint {
            q,
            index,
            phi: nav.value(&q),
            eigenvalues: ev,
            degenerate,
            destination: false,
            hits,
        });
    }
    points[1..].sort_by(|a, b| a.index.cmp(&b.index).then(a.phi.total_cmp(&b.phi)));
    let morse_sum: i64 = points
        .iter()
        .map(|p| if p.index.is_multiple_of(2) { 1 } else { -1 })
        .sum();
    Census {
        critical_points: points,
        euler_characteristic: region.euler_characteristic,
        morse_sum,
        starts: starts.len(),
        seeds,
        converged,
        rejected,
        unresolved,
        unresolved_points,
    }
}

fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| a[i] - b[i])
}

/// A point as `(x, y[, z])` with four decimals, for messages.
pub use crate::text::point4 as fmt_point;

/// How one start ended.
enum Newton<const D: usize> {
    /// At a critical point that passed the residual and Kantorovich tests.
    Converged([f64; D]),
    /// At a point with a small residual that failed the Kantorovich test, with its `h`
    /// (∞ where the test could not be evaluated).
    Unresolved([f64; D], f64),
    /// On a short step at a point that failed the residual test.
    Rejected,
    /// Diverged, left free space, or ran out of iterations.
    Lost,
}

/// Judge a point where Newton's step became short (see the module documentation). The
/// residual test: `‖∇L‖ ≤ 1e-7 ρ₀ ‖∇²L‖` (`‖∇²L‖` the largest |eigenvalue|); failing it, the
/// point is [`Newton::Rejected`]. The Kantorovich-style test: with `β = ‖(∇²L)⁻¹‖`, `η` the
/// Newton step's length and `K` the largest `‖∇²L(x) − ∇²L(q)‖_F / ‖x − q‖` sampled at `2D`
/// points at distance `r = max(4η, 1e-9 ρ₀)`, `h = βKη ≤ ½` — then (were `K` a true Lipschitz
/// bound on that ball) a zero of `∇L` lies within `2η` of `q`, and it is the only one within
/// `1/(βK)`. Failing it (or where it cannot be evaluated: a singular Hessian, a sample point
/// outside free space) the point is [`Newton::Unresolved`].
fn judge<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    q: &[f64; D],
    scale: f64,
) -> Newton<D> {
    let j = nav.census_function(q);
    let g = j.grad;
    let gn = norm(&g);
    let ev = symmetric_eigenvalues(j.hess);
    let big = ev.iter().fold(0.0f64, |m, e| nan_max(m, e.abs()));
    let small = ev.iter().fold(f64::INFINITY, |m, e| nan_min(m, e.abs()));
    if !(gn.is_finite() && big.is_finite() && gn <= 1e-7 * scale * big) {
        return Newton::Rejected;
    }
    let unresolved = Newton::Unresolved(*q, f64::INFINITY);
    if !(small > 0.0) {
        return unresolved;
    }
    let Some(step) = solve(j.hess, g) else {
        return unresolved;
    };
    let eta = norm(&step);
    let beta = 1.0 / small;
    let r = (4.0 * eta).max(1e-9 * scale);
    let mut k_lip = 0.0f64;
    for i in 0..D {
        for sign in [-1.0, 1.0] {
            let mut x = *q;
            x[i] += sign * r;
            if !nav.is_free(&x) {
                return unresolved;
            }
            let hx = nav.census_function(&x).hess;
            let mut d2 = 0.0;
            for a in 0..D {
                for b in 0..D {
                    d2 += (hx[a][b] - j.hess[a][b]).powi(2);
                }
            }
            k_lip = nan_max(k_lip, d2.sqrt() / r);
        }
    }
    let h = beta * k_lip * eta;
    if h <= 0.5 {
        Newton::Converged(*q)
    } else if h.is_finite() {
        Newton::Unresolved(*q, h)
    } else {
        unresolved
    }
}

/// Newton's method on `∇L = 0` with a backtracking line search on `‖∇L‖²`, staying in
/// free space; a point where the step becomes short is judged by [`judge`].
fn newton<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    q0: &[f64; D],
    scale: f64,
    max_iter: usize,
) -> Newton<D> {
    let end = |q: [f64; D]| judge(nav, &q, scale);
    let mut q = *q0;
    let mut j = nav.census_function(&q);
    if !j.re.is_finite() {
        return Newton::Lost;
    }
    let max_step = 0.25 * scale;
    for _ in 0..max_iter {
        let g = j.grad;
        let gn = norm(&g);
        if !gn.is_finite() {
            return Newton::Lost;
        }
        let step = match solve(j.hess, g.map(|v| -v)) {
            Some(s) => s,
            None => {
                // Singular Hessian: steepest descent on ‖∇L‖², direction −H∇L.
                let hg = crate::linalg::mat_vec(&j.hess, &g);
                let n = norm(&hg);
                if n == 0.0 {
                    return Newton::Lost;
                }
                hg.map(|v| -v * gn / n * 1e-3 * scale)
            }
        };
        let mut sn = norm(&step);
        let mut step = step;
        if sn > max_step {
            step = step.map(|v| v * max_step / sn);
            sn = max_step;
        }
        if sn < 1e-12 * scale {
            return end(q);
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let cand: [f64; D] = std::array::from_fn(|i| q[i] + alpha * step[i]);
            if nav.is_free(&cand) {
                let jc = nav.census_function(&cand);
                let gc = norm(&jc.grad);
                if jc.re.is_finite() && gc.is_finite() && gc < gn * (1.0 - 1e-4 * alpha) {
                    q = cand;
                    j = jc;
                    accepted = true;
                    break;
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            // No decrease possible: round-off stops it at a critical point, and near a
            // degenerate one (where Newton converges only linearly and the step stays long)
            // the iteration stalls with a small residual. Either way the judgement decides:
            // a small residual is kept (accepted or unresolved), never dropped.
            return end(q);
        }
    }
    // Out of iterations: a slow (linear) approach to a degenerate point ends here too.
    end(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::Form;
    use crate::scalar::Jet2;

    /// The fold toy: `L = x³/3 + s·x⁴ + y²/2` on the disk of radius 0.2 about the origin,
    /// whose only critical point there is the degenerate one at the origin (a fold: a minimum
    /// and a saddle merged), where Newton converges linearly and the Kantorovich quantity
    /// tends to ½ from above. `φ` is a plain bowl about the destination (0.15, 0): the census
    /// only asks it for the destination's Hessian.
    struct Fold {
        s: f64,
    }

    impl NavigationFunction<2> for Fold {
        fn destination(&self) -> [f64; 2] {
            [0.15, 0.0]
        }
        fn form(&self) -> Form {
            Form::Conditioned
        }
        fn k(&self) -> f64 {
            2.0
        }
        fn value(&self, q: &[f64; 2]) -> f64 {
            self.hessian(q).re
        }
        fn gradient(&self, q: &[f64; 2]) -> (f64, [f64; 2]) {
            let j = self.hessian(q);
            (j.re, j.grad)
        }
        fn hessian(&self, q: &[f64; 2]) -> Jet2<2> {
            let (x, y) = (q[0] - 0.15, q[1]);
            Jet2 {
                re: x * x + y * y,
                grad: [2.0 * x, 2.0 * y],
                hess: [[2.0, 0.0], [0.0, 2.0]],
            }
        }
        fn census_function(&self, q: &[f64; 2]) -> Jet2<2> {
            let (x, y, s) = (q[0], q[1], self.s);
            Jet2 {
                re: x * x * x / 3.0 + s * x.powi(4) + y * y / 2.0,
                grad: [x * x + 4.0 * s * x * x * x, y],
                hess: [[2.0 * x + 12.0 * s * x * x, 0.0], [0.0, 1.0]],
            }
        }
        fn blocking(&self, q: &[f64; 2]) -> Option<Option<usize>> {
            (q[0] * q[0] + q[1] * q[1] >= 0.04).then_some(None)
        }
    }

    fn region() -> Region<2> {
        Region {
            lo: [-0.2, -0.2],
            hi: [0.2, 0.2],
            scale: 0.2,
            seeds: Vec::new(),
            euler_characteristic: 1,
        }
    }

    /// Every start ends at the fold, none passes the Kantorovich test, and the census keeps
    /// them: an unresolved candidate that blocks certification (the Morse relation alone,
    /// destination only, would hold).
    #[test]
    fn a_fold_is_never_certified() {
        for s in [1.0, -1.0] {
            let c = run(
                &Fold { s },
                &region(),
                &CensusOptions {
                    starts: 200,
                    ..Default::default()
                },
            );
            assert!(!c.certified(), "s = {s}: {c:?}");
            assert_eq!(c.morse_sum, c.euler_characteristic, "s = {s}");
            assert!(c.unresolved > 0, "s = {s}: {c:?}");
            let v = c.violations();
            assert!(
                v.iter().any(|v| matches!(v, Violation::Unresolved { q, .. }
                    if q[0].abs() < 1e-3 && q[1].abs() < 1e-6)),
                "s = {s}: {v:?}"
            );
            assert_eq!(
                c.converged, 0,
                "s = {s}: no endpoint is a resolved critical point"
            );
        }
    }

    /// A non-degenerate saddle of `L = (x + 0.05)²/2 − y²/2` on the same disk is accepted and
    /// classified: the judgement is not "never accept".
    #[test]
    fn a_plain_minimum_is_accepted() {
        struct Bowl;
        impl NavigationFunction<2> for Bowl {
            fn destination(&self) -> [f64; 2] {
                [0.15, 0.0]
            }
            fn form(&self) -> Form {
                Form::Conditioned
            }
            fn k(&self) -> f64 {
                2.0
            }
            fn value(&self, q: &[f64; 2]) -> f64 {
                Fold { s: 1.0 }.value(q)
            }
            fn gradient(&self, q: &[f64; 2]) -> (f64, [f64; 2]) {
                Fold { s: 1.0 }.gradient(q)
            }
            fn hessian(&self, q: &[f64; 2]) -> Jet2<2> {
                Fold { s: 1.0 }.hessian(q)
            }
            fn census_function(&self, q: &[f64; 2]) -> Jet2<2> {
                let (x, y) = (q[0] + 0.05, q[1]);
                Jet2 {
                    re: x * x / 2.0 - y * y / 2.0,
                    grad: [x, -y],
                    hess: [[1.0, 0.0], [0.0, -1.0]],
                }
            }
            fn blocking(&self, q: &[f64; 2]) -> Option<Option<usize>> {
                Fold { s: 1.0 }.blocking(q)
            }
        }
        let c = run(&Bowl, &region(), &CensusOptions::default());
        assert_eq!(c.unresolved, 0, "{c:?}");
        assert!(c.converged > 0);
        // The saddle at (−0.05, 0), found and classified: index 1, not degenerate.
        let p = &c.critical_points[1];
        assert_eq!((p.index, p.degenerate), (1, false), "{p:?}");
        assert!((p.q[0] + 0.05).abs() < 1e-9 && p.q[1].abs() < 1e-9);
    }
}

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
//! A converged point counts only if its residual `‖∇L‖` is small and a Kantorovich-style test
//! at it passes (a zero of `∇L` provably lies within a small ball of it, given the sampled
//! Lipschitz constant of `∇²L`). Degeneracy is judged on the Hessian in the model world's
//! coordinates ([`NavigationFunction::census_model_hessian`]), which a diffeomorphism
//! `h` does not distort. Critical points near the destination are kept and classified.
//!
//! A navigation function is certified ([`Census::certified`]) when the census finds exactly
//! one minimum, at the destination; no degenerate critical point; no interior maximum; and the
//! Morse relation `Σ (−1)^index = χ(F)` holds, with `χ = 1 + (−1)^{D−1} M` for a ball with `M`
//! star-shaped holes. What fails is a list of [`Violation`]s derived from the points found.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::NavigationFunction;
use crate::linalg::{norm, solve, symmetric_eigenvalues};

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
    /// Kantorovich tests).
    pub converged: usize,
    /// Starts whose iteration stopped on a short step at a point that failed the residual or
    /// Kantorovich test (not counted as critical points).
    #[serde(default)]
    pub rejected: usize,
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
    let rejected = outcomes
        .iter()
        .filter(|o| matches!(o, Newton::Rejected))
        .count();
    let found: Vec<[f64; D]> = outcomes
        .into_iter()
        .filter_map(|o| match o {
            Newton::Converged(q) => Some(q),
            _ => None,
        })
        .collect();
    let converged = found.len();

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
        let big = ev.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let small = ev.iter().fold(f64::INFINITY, |m, e| m.min(e.abs()));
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
    }
}

fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| a[i] - b[i])
}

/// A point as `(x, y[, z])` with four decimals, for messages.
pub fn fmt_point<const D: usize>(q: &[f64; D]) -> String {
    let parts: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
    format!("({})", parts.join(", "))
}

/// How one start ended.
enum Newton<const D: usize> {
    /// At a critical point that passed the residual and Kantorovich tests.
    Converged([f64; D]),
    /// On a short step at a point that failed them.
    Rejected,
    /// Diverged, left free space, or ran out of iterations.
    Lost,
}

/// Whether a point where Newton's step became short is a critical point: the residual is
/// small against the curvature (`‖∇L‖ ≤ 1e-7 ρ₀ ‖∇²L‖`), and a Kantorovich-style test
/// holds: with `β = ‖(∇²L)⁻¹‖`, `η` the Newton step's length and `K` the largest
/// `‖∇²L(x) − ∇²L(q)‖_F / ‖x − q‖` sampled at `2D` points at distance `r = max(4η, 1e-9 ρ₀)`,
/// `h = βKη ≤ ½` — then (were `K` a true Lipschitz bound on that ball) a zero of `∇L` lies
/// within `2η` of `q`, and it is the only one within `1/(βK)`.
fn accept<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    q: &[f64; D],
    scale: f64,
) -> bool {
    let j = nav.census_function(q);
    let g = j.grad;
    let gn = norm(&g);
    let ev = symmetric_eigenvalues(j.hess);
    let big = ev.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let small = ev.iter().fold(f64::INFINITY, |m, e| m.min(e.abs()));
    if !(gn.is_finite() && big.is_finite() && gn <= 1e-7 * scale * big) {
        return false;
    }
    if !(small > 0.0) {
        return false;
    }
    let Some(step) = solve(j.hess, g) else {
        return false;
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
                return false;
            }
            let hx = nav.census_function(&x).hess;
            let mut d2 = 0.0;
            for a in 0..D {
                for b in 0..D {
                    d2 += (hx[a][b] - j.hess[a][b]).powi(2);
                }
            }
            k_lip = k_lip.max(d2.sqrt() / r);
        }
    }
    k_lip.is_finite() && beta * k_lip * eta <= 0.5
}

/// Newton's method on `∇L = 0` with a backtracking line search on `‖∇L‖²`, staying in
/// free space; a point where the step becomes short is judged by [`accept`].
fn newton<const D: usize, N: NavigationFunction<D> + ?Sized>(
    nav: &N,
    q0: &[f64; D],
    scale: f64,
    max_iter: usize,
) -> Newton<D> {
    let judge = |q: [f64; D]| {
        if accept(nav, &q, scale) {
            Newton::Converged(q)
        } else {
            Newton::Rejected
        }
    };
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
            return judge(q);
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
            // No decrease possible: converged only if the full Newton step is already tiny
            // (round-off stops the decrease), otherwise stuck.
            return if sn < 1e-9 * scale {
                judge(q)
            } else {
                Newton::Lost
            };
        }
    }
    Newton::Lost
}

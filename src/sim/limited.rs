//! Navigation-function laws for a unit mass with actuation limits `|u| ≤ a_max`,
//! `|q̇| ≤ v_max` ([`Actuation`]), and what each one guarantees.
//!
//! Plain saturation of the natural-motion law `u = −K_p∇φ − K_d q̇` breaks the energy
//! argument exactly where braking is needed: the plant cannot brake as hard as the law asks,
//! and `W = φ + |q̇|²/(2K_p)` may rise. The laws here keep an argument:
//!
//! | [`Law`] | command | guarantee under the limits |
//! | --- | --- | --- |
//! | `natural` | `−K_p∇φ − K_d q̇`, clipped by the plant | none once the plant clips (the baseline) |
//! | `apriori` | the same law with gains `s·K_p`, `√s·K_d` fitted once from the start | from rest `|q̇| ≤ √(2sK_pφ₀)` and `‖∇φ‖ ≤ G(φ₀)` along the motion, so `|u| ≤ s(K_p G(φ₀) + K_d√(2K_pφ₀)) ≤ a_max` and `|q̇| ≤ v_max`: the plant never clips and the unlimited guarantees hold (safety, convergence from almost every start) |
//! | `energy` | gains `s(x)·K_p`, `√s(x)·K_d` scheduled on the state | `|u| ≤ a_max`, `|q̇| ≤ v_max` at every state by construction; `W` non-increasing (hence safety) as long as `K̇_p ≥ −2K_dK_p`, checked along every run |
//! | `speed` (default) | a velocity loop `K_d(v_ref − q̇) + (Dv_ref) q̇` on `v_ref = −(K_p/K_d)∇φ` capped at `0.9·v_max` and at the speed `√(a_max‖∇φ‖/(2‖∇²φ‖))` at which following the field's curvature takes half of `a_max`, and, given the clearance `d` to the true shapes, at `√(a_max d/2)` (room to brake at a quarter of `a_max`) (the feedforward from the analytic Hessian), scaled into `a_max` | `|u| ≤ a_max` by construction; the reference field has the integral curves of `−∇φ` (no spurious attractor, never reaches a boundary); unclipped, the velocity error obeys `ė = −K_d e`, and the motion decreases `φ` (`φ̇ = ∇φ·q̇ < 0`) whenever `|e| < |v_ref|`; from rest `|e(0)| = |v_ref|`, and where the acceleration limit binds the decay is slower: measured, not proved |
//!
//! | `governor` | a critically damped spring `−k(q − v) − 2√k q̇` to a reference `v` that a governor moves down `−∇φ` only while the state stays in the reference's safe level ([`crate::sim::governor`]) | `|u| ≤ a_max`, `|q̇| ≤ v_max` and no contact with the true shapes at every instant, by an invariant level set (no sampled bound, nothing clipped); `φ(v)` decreases at every move; arrival time measured |
//!
//! `G(c)` is the largest `‖∇φ‖` on the sublevel set `{φ ≤ c}` ([`GradientBound`]). Here it
//! is *sampled* (many random free points) and enlarged by a margin, not proved: the laws
//! that use it are as safe as that estimate, and the plant reports when it clipped
//! (`saturated_s` of a run), which is how an estimate that fell short would show.
//!
//! The energy schedule: with `W = φ + |q̇|²/(2K_p)` and the law `q̈ = −K_p∇φ − K_d q̇`,
//! `Ẇ = ∇φ·q̇ + q̇·q̈/K_p − K̇_p|q̇|²/(2K_p²) = −(|q̇|²/K_p)(K_d + K̇_p/(2K_p))`, so `Ẇ ≤ 0`
//! whenever `K̇_p ≥ −2K_dK_p`: the gain may rise freely, and fall at most exponentially. The
//! schedule picks the largest `s ∈ (0, 1]` with `s(K_p G(W_s) + K_d√(2K_pW_s)) ≤ a_max` and
//! `2sK_pW_s ≤ v_max²`, `W_s = φ + |q̇|²/(2sK_p)`; since `|∇φ(q)| ≤ G(φ(q)) ≤ G(W_s)` and
//! `|q̇| ≤ √(2sK_pW_s)` hold at every state, the bound on `|u|` needs no dynamics. As `W`
//! falls, `G(W)` falls and the gain rises back toward the certified one.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::{PointControl, PointFeedback};
use crate::nav::NavigationFunction;
use crate::service::nav::natural_motion;
use crate::world::Actuation;

/// A navigation-function law under actuation limits (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Law {
    /// The natural-motion law, clipped by the plant.
    Natural,
    /// Gains fitted a priori from the start's `φ₀`.
    Apriori,
    /// Gains scheduled on the energy `W`.
    Energy,
    /// A speed-limited velocity loop on the normalised gradient field.
    #[default]
    Speed,
    /// A spring to a reference point that a governor moves down the function
    /// ([`crate::sim::governor`]): stateful, so a run's law, not a single query's.
    Governor,
}

impl Law {
    /// Every law.
    pub const ALL: [Law; 5] = [
        Law::Natural,
        Law::Apriori,
        Law::Energy,
        Law::Speed,
        Law::Governor,
    ];

    /// Its name (`--law`, the `law` field of `natmo/nav`).
    pub fn name(self) -> &'static str {
        match self {
            Law::Natural => "natural",
            Law::Apriori => "apriori",
            Law::Energy => "energy",
            Law::Speed => "speed",
            Law::Governor => "governor",
        }
    }

    /// The law of a name.
    pub fn parse(s: &str) -> Result<Law, String> {
        Law::ALL.into_iter().find(|l| l.name() == s).ok_or_else(|| {
            format!(
                "unknown law \"{s}\" (laws: {})",
                Law::ALL.map(Law::name).join(", ")
            )
        })
    }

    /// Whether the law needs the start (fitted once per run).
    pub fn needs_start(self) -> bool {
        self == Law::Apriori
    }

    /// Whether the law carries state from one instant to the next (it is run by
    /// [`crate::sim::governor::Governor::run`], not as a [`PointFeedback`]).
    pub fn is_stateful(self) -> bool {
        self == Law::Governor
    }
}

/// `G(c)`: an estimate of the largest `‖∇φ‖` on `{φ ≤ c}`, from random free samples, as a
/// continuous non-decreasing piecewise-linear function of `c` that lies above the running
/// maximum of the samples, times `1 + margin`.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientBound {
    /// Knot levels `c_j`, increasing.
    levels: Vec<f64>,
    /// Values at the knots (already shifted up one knot, and with the margin).
    values: Vec<f64>,
    /// Samples that went into it.
    pub samples: usize,
    /// The relative margin applied.
    pub margin: f64,
}

impl GradientBound {
    /// Sample `n` uniform points of the box `[lo, hi]` in the fitted free space of `nav`
    /// (seeded), and build the bound with relative `margin`.
    pub fn sample<const D: usize, N: NavigationFunction<D> + ?Sized>(
        nav: &N,
        lo: [f64; D],
        hi: [f64; D],
        n: usize,
        seed: u64,
        margin: f64,
    ) -> Self {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut pts: Vec<(f64, f64)> = Vec::with_capacity(n);
        let mut tries = 0;
        while pts.len() < n && tries < 20 * n.max(1) {
            tries += 1;
            let q: [f64; D] = std::array::from_fn(|i| rng.random_range(lo[i]..hi[i]));
            let (phi, g) = nav.gradient(&q);
            let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            if phi.is_finite() && gn.is_finite() {
                pts.push((phi, gn));
            }
        }
        Self::from_samples(pts, margin)
    }

    /// The bound of given `(φ, ‖∇φ‖)` samples.
    pub fn from_samples(mut pts: Vec<(f64, f64)>, margin: f64) -> Self {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let samples = pts.len();
        // Running maximum, then knots at up to 256 quantiles (and the last sample).
        let mut run = Vec::with_capacity(pts.len());
        let mut m: f64 = 0.0;
        for p in &pts {
            m = m.max(p.1);
            run.push((p.0, m));
        }
        let step = (run.len() / 256).max(1);
        let mut knots: Vec<(f64, f64)> = run.iter().step_by(step).copied().collect();
        if let Some(l) = run.last()
            && knots.last() != Some(l)
        {
            knots.push(*l);
        }
        // On [c_j, c_{j+1}] every sample has ‖∇φ‖ ≤ run(c_{j+1}): give knot j the value of
        // knot j + 1, so the linear interpolant stays above the running maximum.
        let levels: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let values: Vec<f64> = (0..knots.len())
            .map(|j| knots[(j + 1).min(knots.len() - 1)].1 * (1.0 + margin))
            .collect();
        GradientBound {
            levels,
            values,
            samples,
            margin,
        }
    }

    /// `G(c)`: the bound on `‖∇φ‖` over `{φ ≤ c}` (the largest value beyond the samples).
    pub fn at(&self, c: f64) -> f64 {
        let (l, v) = (&self.levels, &self.values);
        if l.is_empty() {
            return f64::INFINITY;
        }
        if !(c > l[0]) {
            return v[0];
        }
        match l.partition_point(|&x| x < c) {
            j if j >= l.len() => *v.last().unwrap_or(&f64::INFINITY),
            j => {
                let (c0, c1) = (l[j - 1], l[j]);
                let w = if c1 > c0 { (c - c0) / (c1 - c0) } else { 1.0 };
                v[j - 1] + w * (v[j] - v[j - 1])
            }
        }
    }
}

/// The clearance of a point to the true shapes.
pub type Clearance<'a> = dyn Fn(&[f64]) -> f64 + Sync + 'a;

/// A navigation function's law under actuation limits, as a [`PointFeedback`].
pub struct Limited<'a, N: ?Sized> {
    /// The navigation function.
    pub nav: &'a N,
    /// The certified `K_p` (the gains never exceed the certified ones).
    pub kp: f64,
    /// The certified `K_d`.
    pub kd: f64,
    /// The limits.
    pub limits: Actuation,
    /// The law.
    pub law: Law,
    /// `G(c)`.
    pub bound: &'a GradientBound,
    /// For [`Law::Apriori`]: the scale `s` fitted from the start.
    s0: f64,
    /// The clearance to the true shapes, for the speed law's braking cap.
    pub clearance: Option<&'a Clearance<'a>>,
}

impl<'a, N: ?Sized> Limited<'a, N> {
    /// The law from a start at rest with `φ(start) = phi0` (used by [`Law::Apriori`] only).
    pub fn new(
        nav: &'a N,
        kp: f64,
        kd: f64,
        limits: Actuation,
        law: Law,
        bound: &'a GradientBound,
        phi0: f64,
    ) -> Self {
        let mut l = Limited {
            nav,
            kp,
            kd,
            limits,
            law,
            bound,
            s0: 1.0,
            clearance: None,
        };
        if law == Law::Apriori {
            l.s0 = l.scale(phi0.max(0.0), 0.0);
        }
        l
    }

    /// The same law, braking (speed law) within `clearance`, the signed distance to the true
    /// shapes.
    pub fn with_clearance(mut self, clearance: &'a Clearance<'a>) -> Self {
        self.clearance = Some(clearance);
        self
    }

    /// Whether the scale `s` meets both limits at `φ`, speed² `v2`.
    fn fits(&self, s: f64, phi: f64, v2: f64) -> bool {
        let k = s * self.kp;
        let w = phi + v2 / (2.0 * k);
        let kw = k * phi + 0.5 * v2; // k·W
        if let Some(v) = self.limits.speed
            && 2.0 * kw > v * v
        {
            return false;
        }
        if let Some(a) = self.limits.acceleration
            && k * self.bound.at(w) + s.sqrt() * self.kd * (2.0 * kw).sqrt() > a
        {
            return false;
        }
        true
    }

    /// The largest `s ∈ [1e-9, 1]` that meets the limits at `φ`, `|q̇|² = v2`. The set of
    /// such `s` need not be an interval (a small `s` makes `W_s` large and `G(W_s)` saturate),
    /// so it is scanned from the top, ten points per decade, and the first feasible point
    /// refined by bisection against the infeasible one above it.
    fn scale(&self, phi: f64, v2: f64) -> f64 {
        if !self.limits.is_limited() || self.fits(1.0, phi, v2) {
            return 1.0;
        }
        let mut hi = 1.0f64;
        let mut lo = None;
        for i in 1..=90 {
            let s = 10f64.powf(-(i as f64) / 10.0);
            if self.fits(s, phi, v2) {
                lo = Some(s);
                break;
            }
            hi = s;
        }
        let Some(mut lo) = lo else {
            return 1e-9;
        };
        for _ in 0..30 {
            let m = (lo * hi).sqrt();
            if self.fits(m, phi, v2) {
                lo = m;
            } else {
                hi = m;
            }
        }
        lo
    }

    /// The gains `(K_p, K_d)` the law uses at a state with `φ` and velocity `dq` (the speed
    /// law's are the certified ones).
    pub fn gains(&self, phi: f64, dq: &[f64]) -> (f64, f64) {
        let s = match self.law {
            Law::Natural | Law::Speed | Law::Governor => 1.0,
            Law::Apriori => self.s0,
            Law::Energy => self.scale(phi, dq.iter().map(|x| x * x).sum()),
        };
        (s * self.kp, s.sqrt() * self.kd)
    }
}

impl<const D: usize, N: NavigationFunction<D> + ?Sized> PointFeedback<D> for Limited<'_, N> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        let (phi, g) = self.nav.gradient(q);
        if !phi.is_finite() || g.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        let u = match self.law {
            Law::Governor => {
                return Err("the governor law carries a reference point: run it with \
                     natmo::sim::governor::Governor::run"
                    .into());
            }
            Law::Speed => {
                // v_ref = −c∇φ·σ, σ = min(1, V/(c|∇φ|)); its derivative along the motion
                // (from the analytic Hessian) is fed forward, so that the velocity error
                // obeys ė = −K_d e until the acceleration limit binds.
                let (kd, c) = (self.kd, self.kp / self.kd);
                let j = self.nav.hessian(q);
                let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
                let hq: [f64; D] =
                    std::array::from_fn(|i| (0..D).map(|k| j.hess[i][k] * dq[k]).sum());
                // The speed cap: 90 % of v_max, and slow enough that following the field's
                // curvature (radius about |∇φ|/‖∇²φ‖) needs at most half of a_max.
                let hn = j.hess.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
                // And slow enough to stop, braking at a quarter of a_max, within the clearance
                // to the true shapes (when the law is given it).
                let turn = match self.limits.acceleration {
                    Some(a) if hn > 0.0 => (0.5 * a * gn / hn).sqrt(),
                    _ => f64::INFINITY,
                };
                let brake = match (self.limits.acceleration, self.clearance) {
                    (Some(a), Some(c)) => (0.5 * a * c(&q[..]).max(0.0)).sqrt(),
                    _ => f64::INFINITY,
                };
                let cap = self
                    .limits
                    .speed
                    .map_or(f64::INFINITY, |v| 0.9 * v)
                    .min(turn)
                    .min(brake);
                let (vref, dv): ([f64; D], [f64; D]) = if c * gn <= cap || gn == 0.0 {
                    (g.map(|x| -c * x), hq.map(|x| -c * x))
                } else {
                    // v_ref = −V ĝ: Dv_ref·q̇ = −V (I − ĝĝᵀ) H q̇ / |∇φ|.
                    let gh: [f64; D] = g.map(|x| x / gn);
                    let along: f64 = (0..D).map(|i| gh[i] * hq[i]).sum();
                    (
                        gh.map(|x| -cap * x),
                        std::array::from_fn(|i| -cap * (hq[i] - along * gh[i]) / gn),
                    )
                };
                let mut u: [f64; D] = std::array::from_fn(|i| kd * (vref[i] - dq[i]) + dv[i]);
                if !u.iter().all(|x| x.is_finite()) {
                    return Ok(None);
                }
                if let Some(a) = self.limits.acceleration {
                    let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n > a {
                        u = u.map(|x| x * a / n);
                    }
                }
                u
            }
            _ => {
                let (kp, kd) = self.gains(phi, dq);
                natural_motion(kp, kd, &g, dq)
            }
        };
        Ok(Some(PointControl { u, phi }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_lies_above_every_sample_and_grows() {
        let mut rng = StdRng::seed_from_u64(3);
        let pts: Vec<(f64, f64)> = (0..5000)
            .map(|_| {
                let phi: f64 = rng.random_range(0.0..1.0);
                (phi, phi * phi * 10.0 + rng.random_range(0.0..1.0))
            })
            .collect();
        let b = GradientBound::from_samples(pts.clone(), 0.0);
        for &(phi, g) in &pts {
            assert!(b.at(phi) >= g, "G({phi}) = {} < {g}", b.at(phi));
        }
        let mut last = 0.0;
        for i in 0..=100 {
            let c = i as f64 / 100.0;
            assert!(b.at(c) >= last);
            last = b.at(c);
        }
        assert!(b.at(2.0).is_finite());
    }

    #[test]
    fn laws_parse_by_name() {
        for l in Law::ALL {
            assert_eq!(Law::parse(l.name()), Ok(l));
        }
        assert!(Law::parse("bang").unwrap_err().contains("laws: natural"));
    }
}

//! Navigation-function laws for a unit mass with actuation limits `|u| ≤ a_max`,
//! `|q̇| ≤ v_max` ([`Actuation`]), and what each one guarantees.
//!
//! Plain saturation of the natural-motion law `u = −K_p∇φ − K_d q̇` breaks the energy
//! argument exactly where braking is needed: the plant cannot brake as hard as the law asks,
//! and `W = φ + |q̇|²/(2K_p)` may rise. The laws here keep what they can of the argument:
//!
//! | [`Law`] | command | guarantee under the limits (exact loop, see *Assumptions*) |
//! | --- | --- | --- |
//! | `natural` | `−K_p∇φ − K_d q̇`, clipped by the plant | none once the plant clips (the baseline) |
//! | `apriori` | the same law with constant gains `s₀·K_p`, `√s₀·K_d`, `s₀ = min(1, a_max/(K_p G(φ₀) + K_d√(2K_pφ₀)), v_max²/(2K_pφ₀))` fitted once from the start at rest | **sampled**: with constant gains `W` never rises, so `φ ≤ φ₀` and `|q̇| ≤ √(2s₀K_pφ₀) ≤ v_max`; then `|u| ≤ s₀(K_p‖∇φ‖ + K_d√(2K_pφ₀)) ≤ a_max` *if* `G(φ₀)` bounds `‖∇φ‖` on `{φ ≤ φ₀}` — a sampled estimate, so the limit (and with it the unlimited guarantees: safety, convergence from almost every start) is as good as that estimate; the plant reports a shortfall as `saturated_s` |
//! | `energy` | gains `s·K_p`, `√s·K_d` with `s(q, q̇)` the largest scale in `(0, 1]` that meets both limits *at the current state* | `|u| ≤ a_max` at every state and `|q̇| < v_max` from every start with `|q̇| < v_max`, with no sampled bound; `W` never rises except where the acceleration bound binds and the gradient steepens along the motion faster than the condition below allows: where it does, `W` may rise and safety is measured, not proved |
//! | `speed` (default) | a velocity loop `K_d(v_ref − q̇) + (Dv_ref) q̇` on `v_ref = −(K_p/K_d)∇φ` capped at `0.9·v_max` and at the speed `√(a_max‖∇φ‖/(2‖∇²φ‖))` at which following the field's curvature takes half of `a_max`, and, given the clearance `d` to the true shapes, at `√(a_max d/2)` (room to brake at a quarter of `a_max`) (the feedforward from the analytic Hessian), scaled into `a_max` | `|u| ≤ a_max` by construction; the reference field has the integral curves of `−∇φ` (no spurious attractor, never reaches a boundary); unclipped, the velocity error obeys `ė = −K_d e`, and the motion decreases `φ` (`φ̇ = ∇φ·q̇ < 0`) whenever `|e| < |v_ref|`; from rest `|e(0)| = |v_ref|`, and where the acceleration limit binds the decay is slower: measured, not proved |
//! | `governor` | a critically damped spring `−k(q − v) − 2√k q̇` to a reference `v` that a governor moves down `−∇φ` only while the state stays in the reference's safe level (`crate::sim::governor`) | `|u| ≤ a_max`, `|q̇| ≤ v_max` and no contact with the true shapes at every instant, by an invariant level set (no sampled bound, nothing clipped); `φ(v)` decreases at every move; arrival time measured |
//!
//! **Assumptions.** Every guarantee above is about the exact closed loop: a unit mass
//! `q̈ = u` with no model error, `u` evaluated continuously at the current state (no delay,
//! no sample-and-hold), and `∇φ`, `∇²φ` as computed. The simulator integrates that loop
//! (adaptive Dormand–Prince, every stage evaluates the law at its own state), so its runs
//! approach it to the integrator's tolerance. A client that asks `natmo/nav` at a fixed
//! period `Δt` and holds the answer is a different loop: each command it receives is a value
//! of the law at a real state, so under `energy` (and `speed`) `|u| ≤ a_max` still holds for
//! every command — the bound is pointwise in the state — but between queries the state
//! drifts from where the command was computed, so the speed bound and the monotonicity of
//! `W` are not kept exactly (their errors are of order `Δt`), and `apriori`'s chain
//! `φ ≤ φ₀ ⇒ ‖∇φ‖ ≤ G(φ₀)` loses its first link.
//!
//! **The energy schedule.** With state-dependent gains `k = sK_p`, `d = √s K_d` and
//! `W = φ + |q̇|²/(2k)`, along `q̈ = −k∇φ − d q̇`:
//! `Ẇ = ∇φ·q̇ + q̇·q̈/k − k̇|q̇|²/(2k²) = −(|q̇|²/k)(d + k̇/(2k))`, so `Ẇ ≤ 0` exactly when
//! `k̇ ≥ −2dk`, i.e. `ṡ ≥ −2K_d s^{3/2}`: the scale may rise freely and fall at most that
//! fast. At the state `(q, q̇)` write `g = ‖∇φ(q)‖`, `v = |q̇|`. The conditions on `s` are
//!
//! - acceleration: `s·K_p g + √s·K_d v ≤ a_max`, which bounds `|u| ≤ k g + d v` directly;
//!   its left side is strictly increasing in `s` (unless `g = v = 0`), so it holds on
//!   `(0, s_a]`, `√s_a = 2a_max/(K_d v + √((K_d v)² + 4K_p g a_max))`;
//! - speed: `2sK_pφ + v² ≤ v_max²`, linear in `s`: `(0, s_v]`, `s_v = (v_max² − v²)/(2K_pφ)`.
//!
//! The feasible set is the intersection of these intervals with `(0, 1]`, itself the interval
//! `(0, s*]`, `s* = min(1, s_a, s_v)`, and the law takes `s*` (times `1 − 10⁻¹²`, so that
//! rounding never lifts `|u|` over `a_max`). `s*` is continuous and locally Lipschitz in the
//! state where `v < v_max` (a minimum of such functions), so the gains never jump and the
//! closed loop is an ordinary ODE. Where `s_v` is the minimum, `2sK_pφ + v²` is held at
//! `v_max²` and `ṡ = √s K_d v²/(K_pφ) ≥ 0`; so `v` never reaches `v_max` (it approaches it at
//! most exponentially) and `W` does not rise. Where 1 is the minimum, `ṡ = 0`. Where `s_a`
//! is the minimum, differentiating `sK_p g + √sK_d v = a_max` along the motion gives
//! `ṡ ≥ −2K_d s^{3/2}` exactly when
//!
//! `γ ≤ √s·K_d·(2g + ∇φ·q̇/v) + 2(K_d²/K_p)·v`,  `γ = d‖∇φ‖/dt = ∇φᵀ∇²φ q̇ / g`
//!
//! (at a kink, where two bounds are equal, the right derivative of `s` is the smaller of
//! their rates; [`Limited::energy_rate`] reports the rate of the one it picked). The right
//! side is
//! positive (`2g + ∇φ·q̇/v ≥ g`), and `γ ≤ ‖∇²φ‖v`, so `‖∇²φ‖ ≤ 2K_d²/K_p` is sufficient; but
//! near a boundary the gradient steepens without bound, and no quantity known at the start
//! bounds how fast: this is what remains of the monotonicity condition, a local condition on
//! the curvature along the motion. [`Limited::energy_rate`] evaluates `W`, `ṡ` and `Ẇ` at a
//! state (analytic, from the Hessian) so that a run can be checked against it. Measured
//! (`tests/it/limits.rs`, six 30 s runs per bundled world, a = v = 1): the condition holds at
//! every step in `me570`, `ompl_circles`, `spatial` and `star_ellipses` under compact or
//! normalised switches, and fails at 0.4 % of the steps in `star_ellipses` (analytic) and
//! `office`, 1.6 % in `star_boxes` and 6 % in `warehouse`, where `W` rose up to 36-fold in a
//! step (a collapsing `s` inflates `|q̇|²/(2sK_p)`) — with no contact in any run. The sampled
//! `G` plays no part in this law: it bounds gradients, not their growth, so it could not
//! supply the condition either.
//!
//! Outside the domain (`|q̇| ≥ v_max`, only after a kick or from a moving start) no `s > 0`
//! meets the speed condition; the law then keeps `|u| ≤ a_max` with `s = min(1, s_a)`, the
//! plant removes what would speed it up, and the argument resumes once the damping has
//! brought `|q̇|` below `v_max`.
//!
//! `G(c)` is the largest `‖∇φ‖` on the sublevel set `{φ ≤ c}` ([`GradientBound`]). Here it
//! is *sampled* (many random free points) and enlarged by a margin, not proved; only
//! `apriori` uses it, and the plant reports when it clipped (`saturated_s` of a run), which is
//! how an estimate that fell short would show.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::ControlError;
use super::point::{PointControl, PointFeedback, natural_motion};
use crate::nav::NavigationFunction;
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
    /// (`crate::sim::governor`): stateful, so a run's law, not a single query's.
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
    pub fn parse(s: &str) -> Result<Law, ControlError> {
        Law::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| ControlError::UnknownLaw(s.to_string()))
    }

    /// Whether the law needs the start (fitted once per run).
    pub fn needs_start(self) -> bool {
        self == Law::Apriori
    }

    /// Whether the law carries state from one instant to the next (it is run by
    /// `crate::sim::governor::Governor::run`, not as a [`PointFeedback`]).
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
            m = crate::linalg::nan_max(m, p.1);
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

/// The energy law's bookkeeping at one state ([`Limited::energy_rate`]): the scale, `W`, and
/// their rates along the exact closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyRate {
    /// The scale `s` of the gains (`s·K_p`, `√s·K_d`).
    pub s: f64,
    /// `ṡ` (the right derivative where two bounds meet).
    pub s_dot: f64,
    /// `W = φ + |q̇|²/(2sK_p)`.
    pub w: f64,
    /// `Ẇ = −(|q̇|²/(sK_p))(√sK_d + ṡ/(2s))`.
    pub w_dot: f64,
    /// Whether the law claims `Ẇ ≤ 0` here: `ṡ ≥ −2K_d s^{3/2}` (always where the speed bound
    /// or none binds; where the acceleration bound binds, the curvature condition of the
    /// module documentation). Inside the domain (`|q̇| < v_max`) only.
    pub claimed: bool,
    /// The bound that sets `s`.
    pub binding: Binding,
}

/// Which bound sets the energy law's scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    /// Neither: `s = 1`.
    None,
    /// The acceleration bound `sK_p g + √sK_d v ≤ a_max`.
    Acceleration,
    /// The speed bound `2sK_pφ + v² ≤ v_max²`.
    Speed,
}

/// The factor that keeps rounding from lifting `|u|` over `a_max` or `|q̇|` over `v_max`
/// (module documentation).
const ROUND: f64 = 1.0 - 1e-12;

/// A bound for the laws that use none (every law but [`Law::Apriori`]): `G(c) = ∞`.
pub static NO_BOUND: GradientBound = GradientBound {
    levels: Vec::new(),
    values: Vec::new(),
    samples: 0,
    margin: 0.0,
};

impl<'a, N: ?Sized> Limited<'a, N> {
    /// The law from a start at rest with `φ(start) = phi0` (used by [`Law::Apriori`] only;
    /// `bound` too: the other laws may be given [`NO_BOUND`]).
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
            l.s0 = l.apriori_scale(phi0.max(0.0));
        }
        l
    }

    /// The same law, braking (speed law) within `clearance`, the signed distance to the true
    /// shapes.
    pub fn with_clearance(mut self, clearance: &'a Clearance<'a>) -> Self {
        self.clearance = Some(clearance);
        self
    }

    /// The a-priori scale from rest at `φ₀`: the largest `s ∈ (0, 1]` with
    /// `s(K_p G(φ₀) + K_d√(2K_pφ₀)) ≤ a_max` and `2sK_pφ₀ ≤ v_max²` (both linear in `s`).
    fn apriori_scale(&self, phi0: f64) -> f64 {
        let mut s = 1.0f64;
        if let Some(a) = self.limits.acceleration {
            let need = self.kp * self.bound.at(phi0) + self.kd * (2.0 * self.kp * phi0).sqrt();
            if need > 0.0 {
                s = s.min(ROUND * a / need);
            }
        }
        if let Some(v) = self.limits.speed
            && self.kp * phi0 > 0.0
        {
            s = s.min(v * v / (2.0 * self.kp * phi0));
        }
        // G(φ₀) = ∞ (no samples) leaves no motion: the smallest positive scale instead of 0.
        s.max(f64::MIN_POSITIVE)
    }

    /// Whether the scale `s` meets both limits at a state with `φ`, `‖∇φ‖ = gn` and
    /// `|q̇|² = v2`: `sK_p gn + √sK_d|q̇| ≤ a_max` and `2sK_pφ + |q̇|² ≤ v_max²`.
    pub fn fits(&self, s: f64, phi: f64, gn: f64, v2: f64) -> bool {
        if let Some(v) = self.limits.speed
            && 2.0 * s * self.kp * phi + v2 > v * v
        {
            return false;
        }
        if let Some(a) = self.limits.acceleration
            && s * self.kp * gn + s.sqrt() * self.kd * v2.sqrt() > a
        {
            return false;
        }
        true
    }

    /// The energy law's scale at a state with `φ`, `‖∇φ‖ = gn`, `|q̇|² = v2`, and the bound
    /// that sets it: `min(1, s_a, s_v)`, the largest point of the feasible interval (module
    /// documentation), or `min(1, s_a)` outside the domain (`|q̇| ≥ v_max`).
    fn energy_scale(&self, phi: f64, gn: f64, v2: f64) -> (f64, Binding) {
        let mut s = 1.0f64;
        let mut by = Binding::None;
        if let Some(v) = self.limits.speed
            && v2 < v * v
            && self.kp * phi > 0.0
        {
            let sv = ROUND * (v * v - v2) / (2.0 * self.kp * phi);
            if sv < s {
                (s, by) = (sv, Binding::Speed);
            }
        }
        if let Some(a) = self.limits.acceleration {
            let (aa, bb) = (self.kp * gn, self.kd * v2.sqrt());
            let t = 2.0 * a / (bb + (bb * bb + 4.0 * aa * a).sqrt());
            let sa = ROUND * t * t;
            if sa < s {
                (s, by) = (sa, Binding::Acceleration);
            }
        }
        // Rounding never lifts the chosen scale out of the feasible set: step down by a
        // growing relative margin until the conditions hold in floating point.
        // (Outside the domain only the acceleration condition.)
        let inside = self.limits.speed.is_none_or(|v| v2 < v * v);
        let ok = |s: f64| {
            if inside {
                self.fits(s, phi, gn, v2)
            } else {
                self.limits
                    .acceleration
                    .is_none_or(|a| s * self.kp * gn + s.sqrt() * self.kd * v2.sqrt() <= a)
            }
        };
        let (s0, mut m) = (s, 1e-12);
        while by != Binding::None && !ok(s) && m < 1.0 {
            s = s0 * (1.0 - m);
            m *= 4.0;
        }
        (s, by)
    }

    /// The gains `(K_p, K_d)` the law uses at a state with `φ`, `‖∇φ‖ = gn` and velocity `dq`
    /// (the speed and governor laws' are the certified ones).
    pub fn gains(&self, phi: f64, gn: f64, dq: &[f64]) -> (f64, f64) {
        let s = match self.law {
            Law::Natural | Law::Speed | Law::Governor => 1.0,
            Law::Apriori => self.s0,
            Law::Energy if self.limits.is_limited() => {
                self.energy_scale(phi, gn, dq.iter().map(|x| x * x).sum()).0
            }
            Law::Energy => 1.0,
        };
        (s * self.kp, s.sqrt() * self.kd)
    }

    /// The scale the law uses at that state (`K_p·s` is its `K_p`).
    pub fn scale(&self, phi: f64, gn: f64, dq: &[f64]) -> f64 {
        self.gains(phi, gn, dq).0 / self.kp
    }
}

impl<'a, N: ?Sized> Limited<'a, N> {
    /// The energy law's `s`, `ṡ`, `W` and `Ẇ` at `(q, q̇)` along the exact closed loop
    /// (analytic, from `∇²φ`; the derivation is the module documentation's). `None` outside
    /// free space, for another law, or outside the domain `|q̇| < v_max`.
    pub fn energy_rate<const D: usize>(&self, q: &[f64; D], dq: &[f64; D]) -> Option<EnergyRate>
    where
        N: NavigationFunction<D>,
    {
        if self.law != Law::Energy {
            return None;
        }
        let j = self.nav.hessian(q);
        let (phi, g) = (j.re, j.grad);
        if !phi.is_finite()
            || g.iter()
                .chain(j.hess.iter().flatten())
                .any(|x| !x.is_finite())
        {
            return None;
        }
        let dot = |a: &[f64; D], b: &[f64; D]| (0..D).map(|i| a[i] * b[i]).sum::<f64>();
        let gn = dot(&g, &g).sqrt();
        let v2 = dot(dq, dq);
        let v = v2.sqrt();
        if let Some(vm) = self.limits.speed
            && v >= vm
        {
            return None;
        }
        let (s, by) = if self.limits.is_limited() {
            self.energy_scale(phi, gn, v2)
        } else {
            (1.0, Binding::None)
        };
        let (k, d) = (s * self.kp, s.sqrt() * self.kd);
        let u: [f64; D] = std::array::from_fn(|i| -k * g[i] - d * dq[i]);
        let gq = dot(&g, dq);
        let s_dot = match by {
            Binding::None => 0.0,
            Binding::Speed => {
                // s = (V² − v²)/(2K_pφ): ṡ = −(2q̇·u)/(2K_pφ) − s ∇φ·q̇/φ.
                -dot(dq, &u) / (self.kp * phi) - s * gq / phi
            }
            Binding::Acceleration => {
                // s = ROUND·t², t² A + t B = a_max, A = K_p g, B = K_d v:
                // ṫ (2tA + B) = −(t² Ȧ + t Ḃ).
                let hq: [f64; D] = std::array::from_fn(|i| dot(&j.hess[i], dq));
                let gamma = if gn > 0.0 { dot(&g, &hq) / gn } else { 0.0 };
                // v̇ = q̂̇·u, and |u| from rest (v = 0: the right derivative).
                let v_dot = if v > 0.0 {
                    dot(dq, &u) / v
                } else {
                    dot(&u, &u).sqrt()
                };
                let (aa, bb) = (self.kp * gn, self.kd * v);
                let (a_dot, b_dot) = (self.kp * gamma, self.kd * v_dot);
                let t = (s / ROUND).sqrt();
                let t_dot = -(t * t * a_dot + t * b_dot) / (2.0 * t * aa + bb);
                2.0 * ROUND * t * t_dot
            }
        };
        let w = phi + v2 / (2.0 * k);
        let w_dot = gq + dot(dq, &u) / k - self.kp * s_dot * v2 / (2.0 * k * k);
        Some(EnergyRate {
            s,
            s_dot,
            w,
            w_dot,
            claimed: s_dot >= -2.0 * self.kd * s * s.sqrt(),
            binding: by,
        })
    }
}

impl<const D: usize, N: NavigationFunction<D> + ?Sized> PointFeedback<D> for Limited<'_, N> {
    fn feedback(
        &self,
        q: &[f64; D],
        dq: &[f64; D],
    ) -> Result<Option<PointControl<D>>, ControlError> {
        let (phi, g) = self.nav.gradient(q);
        if !phi.is_finite() || g.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        let u = match self.law {
            Law::Governor => {
                return Err(ControlError::Stateful);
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
                let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
                let (kp, kd) = self.gains(phi, gn, dq);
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

    use proptest::prelude::*;

    fn law(kp: f64, kd: f64, a: Option<f64>, v: Option<f64>, l: Law) -> Limited<'static, ()> {
        let limits = Actuation {
            acceleration: a,
            speed: v,
        };
        Limited::new(&(), kp, kd, limits, l, &NO_BOUND, 0.0)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The energy law's scale at a random state meets both limits, is the largest that
        /// does (the feasible set is the interval below it), and moves continuously with the
        /// state.
        #[test]
        fn the_energy_scale_is_the_top_of_its_feasible_interval(
            lkp in -2.0f64..3.0, lkd in -2.0f64..2.0,
            a in 0.05f64..20.0, v in 0.05f64..20.0,
            which in 0usize..3,
            phi in 0.0f64..1.0, lgn in -6.0f64..8.0, frac in 0.0f64..0.999,
            below in 0.0f64..1.0,
        ) {
            let (kp, kd) = (10f64.powf(lkp), 10f64.powf(lkd));
            let (am, vm) = match which {
                0 => (Some(a), Some(v)),
                1 => (Some(a), None),
                _ => (None, Some(v)),
            };
            let f = law(kp, kd, am, vm, Law::Energy);
            let gn = 10f64.powf(lgn);
            let v2 = (frac * v).powi(2);
            let (s, by) = f.energy_scale(phi, gn, v2);
            prop_assert!(s > 0.0 && s <= 1.0, "s = {s}");
            prop_assert!(f.fits(s, phi, gn, v2), "s = {s} ({by:?}) does not fit");
            // Every smaller scale fits too, and nothing above it (unless it is 1).
            prop_assert!(f.fits(s * below, phi, gn, v2));
            if s < 1.0 {
                prop_assert!(!f.fits(s * (1.0 + 1e-9), phi, gn, v2), "s = {s} ({by:?}) is not the largest");
            } else {
                prop_assert_eq!(by, Binding::None);
            }
            // The command it gives is within a_max after rounding.
            if let Some(a) = am {
                let (k, d) = f.gains(phi, gn, &[frac * v]);
                prop_assert!(k * gn + d * frac * v <= a, "{} > {a}", k * gn + d * frac * v);
            }
            // Continuity: a relative change of 1e-9 in the state moves s by about as much.
            let (s1, _) = f.energy_scale(phi * (1.0 + 1e-9), gn * (1.0 + 1e-9), v2 * (1.0 + 1e-9));
            prop_assert!((s1 - s).abs() <= 1e-6 * s, "s jumps from {s} to {s1}");
        }

        /// The a-priori scale from rest meets its bound: `s(K_p G(φ₀) + K_d√(2K_pφ₀)) ≤ a_max`
        /// and `2sK_pφ₀ ≤ v_max²`, and is the largest such (or 1).
        #[test]
        fn the_apriori_scale_fits_its_bound(
            lkp in -2.0f64..3.0, lkd in -2.0f64..2.0,
            a in 0.05f64..20.0, v in 0.05f64..20.0, phi0 in 0.0f64..1.0, lg in -3.0f64..4.0,
        ) {
            let (kp, kd) = (10f64.powf(lkp), 10f64.powf(lkd));
            let g = 10f64.powf(lg);
            let b = GradientBound::from_samples(vec![(0.0, g), (1.0, g)], 0.0);
            let limits = Actuation { acceleration: Some(a), speed: Some(v) };
            let f = Limited::new(&(), kp, kd, limits, Law::Apriori, &b, phi0);
            let (k, d) = f.gains(phi0, 0.0, &[0.0]);
            let s = k / kp;
            prop_assert!(s > 0.0 && s <= 1.0);
            let need = k * b.at(phi0) + d * (2.0 * k * phi0).sqrt();
            prop_assert!(need <= a, "{need} > {a}");
            prop_assert!(2.0 * k * phi0 <= v * v * (1.0 + 1e-12));
            let tight = (need - a).abs() <= 1e-9 * a
                || (2.0 * k * phi0 - v * v).abs() <= 1e-9 * v * v
                || s == 1.0;
            prop_assert!(tight, "s = {s} is not the largest: {need} < {a}");
        }
    }

    #[test]
    fn without_a_bound_nothing_scales() {
        let f = law(3.0, 2.0, None, None, Law::Energy);
        assert_eq!(f.gains(0.5, 100.0, &[5.0]), (3.0, 2.0));
        // Outside the domain (|q̇| ≥ v_max) the acceleration bound alone.
        let f = law(3.0, 2.0, Some(1.0), Some(1.0), Law::Energy);
        let (s, by) = f.energy_scale(0.5, 0.1, 4.0);
        assert_eq!(by, Binding::Acceleration);
        assert!(s > 0.0 && s * 3.0 * 0.1 + s.sqrt() * 2.0 * 2.0 <= 1.0);
        assert!(
            !f.fits(s, 0.5, 0.1, 4.0),
            "no scale meets the speed bound there"
        );
    }

    #[test]
    fn laws_parse_by_name() {
        for l in Law::ALL {
            assert_eq!(Law::parse(l.name()).ok(), Some(l));
        }
        assert!(
            Law::parse("bang")
                .unwrap_err()
                .to_string()
                .contains("laws: natural")
        );
    }
}

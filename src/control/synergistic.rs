//! A synergistic family of warped modified-trace potentials, for hybrid (hysteresis)
//! switching in the manner of Mayhew–Teel: robustly global attitude stabilisation that no
//! smooth feedback on SO(3) can give.
//!
//! Member 0 is `φ_T` itself. Member `q = 1, 2, 3` is `V_q(R) = φ_T(Γ_q(R))` with the angular
//! warp `Γ_q(R) = R·exp(k·φ_T(R)·J(a_q))` about P's `q`-th eigenvector `a_q`. Facts used:
//! - `Γ_q` fixes `I` and, when `k·max|dφ_T| < 1`, is a diffeomorphism, so the critical points
//!   of `V_q` are `Γ_q⁻¹` of those of `φ_T`, with the same values: `I` stays the only minimum
//!   and the others move to `C_l·exp(−θ J(a_q))`, `θ = k·φ_T` there (a contraction's fixed
//!   point, computed exactly below).
//! - The differential along `R·exp(sJ(η))`: with `Q = exp(kφ_T(R)J(a))` and `g = dφ_T(Γ(R))`,
//!   `dV_q(R) = Q·g + k (g·a)·dφ_T(R)`.
//! - The synergy gap `μ = min over members q and their non-identity critical points R* of
//!   V_q(R*) − min_p V_p(R*)` is positive for the bundled choices; a hysteresis `δ < μ` then
//!   makes the switch `q ← argmin_p V_p` (taken when `V_q − min_p V_p > δ`) impossible to
//!   chatter and certain to leave every undesired critical point.

use crate::nav::so3::ModifiedTrace;
use crate::so3::{Mat3, Vec3, exp};

/// Why a family cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FamilyError {
    /// The warp gain makes `Γ` fold over (`k·max|dφ_T| ≥ 1`) or is not finite/positive.
    #[error("warp gain k = {k} must be in (0, {limit:.4}) so that the warp is a diffeomorphism")]
    WarpGain {
        /// The gain asked for.
        k: f64,
        /// `1 / max|dφ_T|`.
        limit: f64,
    },
    /// The potential is not Morse (the plain trace cannot be warped into a synergistic family).
    #[error("the potential is not a Morse function")]
    NotMorse,
    /// Between 1 and `MAX_MEMBERS − 1` warp axes are needed.
    #[error("a family needs 1 to {max} warp axes, got {0}", max = MAX_MEMBERS - 1)]
    Axes(usize),
    /// The members are not synergistic.
    #[error("no synergy: the family's gap {0:.3e} is not positive")]
    NoSynergy(f64),
}

/// The family `{φ_T, V_1, V_2, V_3}` with its synergy gap.
#[derive(Clone, Debug)]
pub struct SynergisticFamily {
    base: ModifiedTrace,
    k: f64,
    axes: Vec<Vec3>,
    gap: f64,
}

/// The largest family size.
pub const MAX_MEMBERS: usize = 7;

/// The default warp gain, as a fraction of its limit `1/max|dφ_T|` (radians of warp per
/// unit of `φ_T`).
pub const DEFAULT_WARP_FRACTION: f64 = 0.8;

/// The default warp gain of a potential: [`DEFAULT_WARP_FRACTION`] of its limit.
pub fn default_warp(base: &ModifiedTrace) -> f64 {
    DEFAULT_WARP_FRACTION / base.differential_bound()
}

impl SynergisticFamily {
    /// Build the family of `base` with warp gain `k` about P's eigenvectors; fails unless it
    /// is synergistic.
    pub fn new(base: &ModifiedTrace, k: f64) -> Result<Self, FamilyError> {
        let axes = (0..3).map(|i| base.axes().column(i).into()).collect();
        Self::with_axes(base, k, axes)
    }

    /// Build the family `{φ_T} ∪ {V_a : a in axes}` (unit axes, at most
    /// `MAX_MEMBERS − 1`); fails unless synergistic. (Warps about P's eigenvectors, as in
    /// [`SynergisticFamily::new`], gave the largest gaps of the sets tried: adding the
    /// opposite axes or using tetrahedral axes did not help.)
    pub fn with_axes(base: &ModifiedTrace, k: f64, axes: Vec<Vec3>) -> Result<Self, FamilyError> {
        if axes.is_empty() || axes.len() >= MAX_MEMBERS {
            return Err(FamilyError::Axes(axes.len()));
        }
        if !base.is_morse() {
            return Err(FamilyError::NotMorse);
        }
        let limit = 1.0 / base.differential_bound();
        if !(k > 0.0 && k < limit) {
            return Err(FamilyError::WarpGain { k, limit });
        }
        let mut f = SynergisticFamily {
            base: base.clone(),
            k,
            axes,
            gap: 0.0,
        };
        f.gap = f.compute_gap();
        if !(f.gap > 0.0) {
            return Err(FamilyError::NoSynergy(f.gap));
        }
        Ok(f)
    }

    /// Number of members (1 + the number of warp axes; 4 for [`SynergisticFamily::new`]).
    pub fn len(&self) -> usize {
        1 + self.axes.len()
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The synergy gap `μ`.
    pub fn gap(&self) -> f64 {
        self.gap
    }

    /// The warp gain `k`.
    pub fn warp(&self) -> f64 {
        self.k
    }

    /// The unwarped potential (member 0).
    pub fn base(&self) -> &ModifiedTrace {
        &self.base
    }

    /// `V_q(R)`.
    pub fn value(&self, q: usize, r: &Mat3) -> f64 {
        if q == 0 {
            return self.base.value(r);
        }
        let a = self.axes[q - 1];
        let w = exp(&(a * (self.k * self.base.value(r))));
        self.base.value(&(r * w))
    }

    /// `(V_q(R), dV_q(R))`, the differential along `R·exp(sJ(η))` (body-frame covector).
    pub fn value_and_differential(&self, q: usize, r: &Mat3) -> (f64, Vec3) {
        let (phi, dphi) = self.base.value_and_differential(r);
        if q == 0 {
            return (phi, dphi);
        }
        let a = self.axes[q - 1];
        let w = exp(&(a * (self.k * phi)));
        let (v, g) = self.base.value_and_differential(&(r * w));
        (v, w * g + dphi * (self.k * g.dot(&a)))
    }

    /// The values `V_p(R)` of all members (`values[0] = φ_T(R)`), padded with `+∞` up to
    /// [`MAX_MEMBERS`].
    pub fn values(&self, r: &Mat3) -> [f64; MAX_MEMBERS] {
        let phi = self.base.value(r);
        let mut v = [f64::INFINITY; MAX_MEMBERS];
        v[0] = phi;
        for (p, a) in self.axes.iter().enumerate() {
            v[p + 1] = self.base.value(&(r * exp(&(a * (self.k * phi)))));
        }
        v
    }

    /// The member to switch to from `q` under hysteresis `delta`: `argmin_p V_p(R)` when
    /// `V_q(R) − min_p V_p(R) > delta`, else `q`.
    pub fn switch(&self, q: usize, r: &Mat3, delta: f64) -> usize {
        // Every V_p ≥ 0, so no switch is possible while V_q ≤ δ (most of the time, near I).
        if q < self.len() && self.value(q, r) <= delta {
            return q;
        }
        let v = self.values(r);
        let (best, vmin) = v
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((q, v[q]));
        if v[q] - vmin > delta { best } else { q }
    }

    /// The non-identity critical points of member `q`: the solutions of
    /// `R = C_l·exp(−k φ_T(R) J(a_q))`, `l = 1, 2, 3` (fixed-point iteration on the angle, a
    /// contraction because `k·max|dφ_T| < 1`).
    pub fn critical_points(&self, q: usize) -> [Mat3; 3] {
        std::array::from_fn(|l| {
            let c = self.base.half_turn(l);
            if q == 0 {
                return c;
            }
            let a = self.axes[q - 1];
            let mut theta = self.k * self.base.value(&c);
            for _ in 0..200 {
                let next = self.k * self.base.value(&(c * exp(&(-a * theta))));
                let done = (next - theta).abs() < 1e-15;
                theta = next;
                if done {
                    break;
                }
            }
            c * exp(&(-a * theta))
        })
    }

    fn compute_gap(&self) -> f64 {
        let mut gap = f64::INFINITY;
        for q in 0..self.len() {
            for r in self.critical_points(q) {
                let v = self.values(&r);
                let vmin = v
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, crate::linalg::nan_min);
                gap = crate::linalg::nan_min(gap, v[q] - vmin);
            }
        }
        gap
    }
}

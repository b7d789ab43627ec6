//! Maps from a star world onto its model sphere world: the paper's purging map `h_λ` with
//! analytic switches (eqs. 4–6) and the same map with compact-support switches on disjoint
//! collars (`docs/theory.md`, "Star worlds and the purging map" and "Compact switches").
//!
//! For each boundary `j` (the workspace `j = 0` and the obstacles) with star centre `c_j`,
//! implicit function `β_j` (positive in free space) and model ball `(c_j, ρ_j)`:
//!
//! ```text
//! T_j(q) = c_j + ρ_j (q − c_j) / r̂_j(u)              translated scaling
//! h(q)   = q + Σ_j σ_j(q) (T_j(q) − q)
//! ```
//!
//! with one of two families of switches ([`Switches`]):
//!
//! - **analytic** (the paper's): `σ_j = γ_d β̄_j / (γ_d β̄_j + λ β_j)`, `β̄_j = ∏_{i≠j} β_i`,
//!   evaluated in log space. `λ` must outgrow `γ_d β̄_j`, a product of `M` factors of order
//!   `‖q − c_i‖²`: about two decades per obstacle.
//! - **normalized**: the same switches on `β̃_i = β_i/(1 + β_i) ∈ (0, 1)`, which vanishes
//!   exactly where `β_i` does with `dβ̃_i/dβ_i = 1` there (so it is an obstacle function too):
//!   `β̄_j ≤ 1`, and `λ` of order `max γ_d` suffices away from the obstacles whatever `M`.
//! - **compact**: `σ_j = ζ(β_j/ε_j)` with `ζ` a smooth step from 1 at 0 to 0 at 1 ([`zeta`]),
//!   non-zero only on the collar `0 ≤ β_j < ε_j`. The collars are disjoint and avoid the
//!   destination ([`PurgingMap::fit_collars`]), so at most one switch is active anywhere in free space; each
//!   ray from `c_j` is mapped monotonically onto itself and `det Dh ≥ (ρ_j/r̂_j(u))^D`.
//!
//! Either way, on boundary `j` the switch `σ_j` is 1 and the others vanish, so `h = T_j`
//! lands on the model sphere `j`: boundaries map onto boundaries.

use super::{Form, SphereWorld};
use crate::geometry::Implicit;
use crate::scalar::{Jet1, Scalar, vec};

pub use crate::world::Transform;

/// The switches of a [`PurgingMap`]. See the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub enum Switches {
    /// The paper's analytic switches, `λ > 0`.
    Analytic {
        /// The switch parameter `λ`.
        lambda: f64,
        /// On the normalised `β̃_i = β_i/(1 + β_i)` instead of `β_i`.
        normalized: bool,
    },
    /// Compact-support switches: collar widths `ε_j` in `β_j` (`j = 0` the workspace, `0`
    /// when the workspace needs no switch because `T₀` is the identity).
    Compact {
        /// `ε_j`, one per boundary.
        eps: Vec<f64>,
    },
}

impl Switches {
    /// The family's name.
    pub fn transform(&self) -> Transform {
        match self {
            Switches::Analytic {
                normalized: false, ..
            } => Transform::Analytic,
            Switches::Analytic {
                normalized: true, ..
            } => Transform::Normalized,
            Switches::Compact { .. } => Transform::Compact,
        }
    }
}

/// The smooth step `ζ(x)`: 1 for `x ≤ 0`, 0 for `x ≥ 1`, and between them
/// `f(1−x)/(f(1−x) + f(x))` with `f(x) = e^{−1/x}`, i.e. the logistic function of
/// `w = 1/x − 1/(1−x)`. `C^∞`, non-increasing, `ζ(1−x) = 1 − ζ(x)`, steepest at `x = ½` where
/// `ζ′ = −2`. Returns `(ζ, ζ′, ζ″)`.
#[inline]
pub fn zeta(x: f64) -> (f64, f64, f64) {
    if !(x > 0.0) {
        return (1.0, 0.0, 0.0);
    }
    if x >= 1.0 {
        return (0.0, 0.0, 0.0);
    }
    let y = 1.0 - x;
    let w = 1.0 / x - 1.0 / y;
    // Beyond |w| = 700 the logistic and its derivatives are below 1e-300: flat.
    if w > 700.0 {
        return (1.0, 0.0, 0.0);
    }
    if w < -700.0 {
        return (0.0, 0.0, 0.0);
    }
    let l = crate::scalar::logistic(w);
    let l1 = l * (1.0 - l);
    let l2 = l1 * (1.0 - 2.0 * l);
    let w1 = -1.0 / (x * x) - 1.0 / (y * y);
    let w2 = 2.0 / (x * x * x) - 2.0 / (y * y * y);
    (l, l1 * w1, l2 * w1 * w1 + l1 * w2)
}

/// The purging map of a star world. See the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct PurgingMap<const D: usize> {
    /// The destination `q_d` (a fixed point of `h`).
    pub destination: [f64; D],
    /// The switches.
    pub switches: Switches,
    /// The workspace boundary (its `β` is negated: positive inside).
    pub workspace: Implicit<D>,
    /// The model workspace radius `ρ₀`.
    pub workspace_rho: f64,
    /// The obstacles' implicit functions.
    pub obstacles: Vec<Implicit<D>>,
    /// The model ball radii `ρ_i`.
    pub rho: Vec<f64>,
    /// Each obstacle's index among the world's obstacles (`blocking` reports these): the
    /// obstacles here are the roots of compound obstacles and the simple ones.
    pub ids: Vec<usize>,
    /// The leaf parts of compound obstacles, deepest first: purged into their parents
    /// before the star-to-sphere map ([`super::tree`]).
    pub leaves: Vec<super::tree::Leaf<D>>,
}

/// The widest collar of an obstacle, in `β`: out to twice its radius.
pub const EPS_MAX_OBSTACLE: f64 = 3.0;
/// The widest collar of the workspace, in `β`: in to half its radius.
pub const EPS_MAX_WORKSPACE: f64 = 0.75;
/// Collars are not shrunk below this width (the fitted boundaries nearly touch; the check of
/// the map reports it).
pub const MIN_COLLAR: f64 = 1e-9;
/// Directions sampled per boundary when fitting collars (2-D, 3-D).
pub const COLLAR_DIRECTIONS: [usize; 2] = [720, 2000];

impl<const D: usize> PurgingMap<D> {
    /// The model sphere world that `h` maps onto, with the given tuning.
    pub fn model(&self, k: f64, form: Form) -> SphereWorld<D> {
        SphereWorld {
            destination: self.destination,
            workspace_center: self.workspace.center(),
            workspace_radius: self.workspace_rho,
            centers: self.obstacles.iter().map(|o| o.center()).collect(),
            radii: self.rho.clone(),
            k,
            form,
        }
    }

    /// The same map with the paper's analytic switches at `λ` (normalised when the map's
    /// switches are; the paper's `β` otherwise).
    pub fn with_lambda(&self, lambda: f64) -> Self {
        let normalized = self.switches.transform() == Transform::Normalized;
        PurgingMap {
            switches: Switches::Analytic { lambda, normalized },
            ..self.clone()
        }
    }

    /// The same map with other switches.
    pub fn with_switches(&self, switches: Switches) -> Self {
        PurgingMap {
            switches,
            ..self.clone()
        }
    }

    /// `λ` of analytic switches.
    pub fn lambda(&self) -> Option<f64> {
        match &self.switches {
            Switches::Analytic { lambda, .. } => Some(*lambda),
            Switches::Compact { .. } => None,
        }
    }

    /// Number of boundaries, the workspace included.
    pub fn boundaries(&self) -> usize {
        self.obstacles.len() + 1
    }

    /// Whether `T_j` is the identity (a ball workspace whose model radius is its radius):
    /// such a boundary needs no switch.
    pub fn is_fixed(&self, j: usize) -> bool {
        let (imp, rho) = self.boundary(j);
        matches!(imp, Implicit::Ball { radius, .. } if *radius == rho)
    }

    /// Boundary `j`'s implicit function and model radius (`j = 0` the workspace, `j = i + 1`
    /// obstacle `i`).
    #[inline]
    pub fn boundary(&self, j: usize) -> (&Implicit<D>, f64) {
        if j == 0 {
            (&self.workspace, self.workspace_rho)
        } else {
            (&self.obstacles[j - 1], self.rho[j - 1])
        }
    }

    /// The boundary function `β_j(q)` (`j = 0` the workspace, `j = i + 1` obstacle `i`),
    /// positive in free space.
    #[inline]
    pub fn beta<T: Scalar>(&self, j: usize, q: &[T; D]) -> T {
        if j == 0 {
            -self.workspace.beta(q)
        } else {
            self.obstacles[j - 1].beta(q)
        }
    }

    /// `None` when `q` is in free space; else the boundary violated (`Some(None)` for the
    /// workspace, `Some(Some(i))` for the world's obstacle `i`, a part of a compound one
    /// included).
    pub fn blocking(&self, q: &[f64; D]) -> Option<Option<usize>> {
        if -self.workspace.beta(q) <= 0.0 {
            return Some(None);
        }
        // `!(β > 0)`, not `β <= 0`: at an obstacle's star centre β is 0/0, and the centre is
        // inside.
        if let Some(i) = self.obstacles.iter().position(|o| !(o.beta(q) > 0.0)) {
            return Some(Some(self.ids[i]));
        }
        if let Some(l) = self.leaves.iter().find(|l| !(l.part.beta(q) > 0.0)) {
            return Some(Some(l.id));
        }
        // The filled junctions, stage by stage.
        let mut p = *q;
        for l in &self.leaves {
            if !(l.beta(&p) > 0.0) {
                return Some(Some(l.id));
            }
            p = l.apply(&p)?;
        }
        None
    }

    /// `h(q)` with whatever derivatives `T` carries; `None` outside free space.
    pub fn map<T: Scalar>(&self, q: &[T; D]) -> Option<[T; D]> {
        let p = self.purge(q)?;
        match &self.switches {
            Switches::Analytic { lambda, normalized } => {
                self.map_analytic(&p, *lambda, *normalized)
            }
            Switches::Compact { eps } => self.map_compact(&p, eps),
        }
    }

    /// The leaves' purge alone (the identity without compound obstacles): `q` in the world
    /// whose compound obstacles are their roots.
    pub fn purge_leaves(&self, q: &[f64; D]) -> Option<[f64; D]> {
        self.purge(q)
    }

    /// The leaves' purge stages, deepest first, with whatever derivatives `T` carries.
    fn purge<T: Scalar>(&self, q: &[T; D]) -> Option<[T; D]> {
        let mut p = *q;
        for l in &self.leaves {
            p = l.apply(&p)?;
        }
        Some(p)
    }

    /// `q + σ (T_j(q) − q) = q + σ (ρ_j/r̂_j(u) − 1)(q − c_j)` added to `h`.
    #[inline]
    fn add_switched<T: Scalar>(&self, h: &mut [T; D], q: &[T; D], j: usize, sigma: T) {
        let (implicit, rho) = self.boundary(j);
        let c = implicit.center();
        let scale = implicit.inv_radius_at(q) * rho;
        for i in 0..D {
            let d = q[i] - c[i];
            h[i] = h[i] + sigma * (d * (scale - 1.0));
        }
    }

    fn map_analytic<T: Scalar>(&self, q: &[T; D], lambda: f64, normalized: bool) -> Option<[T; D]> {
        let m = self.boundaries();
        let mut ln_betas: Vec<T> = Vec::with_capacity(m);
        let mut ln_beta = T::cst(0.0);
        for j in 0..m {
            let b = self.beta(j, q);
            if b.re().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            // Normalised: ln β̃_j = ln β_j − ln(1 + β_j).
            let l = if normalized {
                b.ln() - (b + 1.0).ln()
            } else {
                b.ln()
            };
            ln_beta = ln_beta + l;
            ln_betas.push(l);
        }
        let gamma = vec::norm2(&vec::sub_c(q, &self.destination));
        let ln_lambda = lambda.ln();
        let mut h = *q;
        for (j, lb) in ln_betas.iter().enumerate() {
            if self.is_fixed(j) {
                continue;
            }
            let s = ln_beta - *lb * 2.0 - ln_lambda;
            let sigma = if s.re() < 300.0 {
                let t = gamma * s.exp();
                t / (t + 1.0)
            } else {
                (gamma.ln() + s).logistic()
            };
            if sigma.re() == 0.0 && gamma.re() > 0.0 {
                // An exactly vanishing switch contributes nothing (and its derivatives
                // underflowed with it).
                continue;
            }
            self.add_switched(&mut h, q, j, sigma);
        }
        Some(h)
    }

    fn map_compact<T: Scalar>(&self, q: &[T; D], eps: &[f64]) -> Option<[T; D]> {
        let qr = vec::re(q);
        let mut h = *q;
        for (j, &e) in eps.iter().enumerate() {
            // The collars are found on plain numbers; only an active switch carries
            // derivatives.
            let b = self.beta(j, &qr);
            if !(b > 0.0) {
                return None;
            }
            if b < e {
                let (z, z1, z2) = zeta(b / e);
                if z > 0.0 {
                    let sigma = self.beta(j, q).chain(z, z1 / e, z2 / (e * e));
                    self.add_switched(&mut h, q, j, sigma);
                }
            }
        }
        Some(h)
    }

    /// A point of free space next to boundary point `q` of boundary `j` (`j = 0` the
    /// workspace): `q` moved a relative `η` away from `c_j` (towards it for the workspace),
    /// where `β_j ≈ 2η`. `h` there is within `O(η‖Dh‖)` of its boundary value.
    pub fn beside_boundary(&self, j: usize, q: &[f64; D], eta: f64) -> [f64; D] {
        let c = self.boundary(j).0.center();
        let f = if j == 0 { 1.0 - eta } else { 1.0 + eta };
        std::array::from_fn(|i| c[i] + (q[i] - c[i]) * f)
    }

    /// Collar widths for compact switches: the largest `ε_j` (at most [`EPS_MAX_OBSTACLE`],
    /// [`EPS_MAX_WORKSPACE`] for the workspace) such that, on samples, every collar
    /// `0 ≤ β_j < ε_j` stays clear of every other collar with a buffer — each sampled point of
    /// collar `j` has `β_i > 2ε_i` for every other boundary `i` (`β_i > 0` where `i` has no
    /// collar) — and the destination is outside the buffered collar (`β_j(q_d) ≥ 2ε_j`).
    /// Samples: [`COLLAR_DIRECTIONS`] directions per boundary, five layers
    /// `β_j ∈ {0, ¼, ½, ¾, 1}·ε_j`; a violation shrinks the two widths involved by 0.8 and the
    /// check repeats until none is left. `0` for a boundary whose `T_j` is the identity.
    pub fn fit_collars(&self) -> Vec<f64> {
        let m = self.boundaries();
        let dirs = crate::geometry::fit::directions::<D>(COLLAR_DIRECTIONS[D - 2], 0.37);
        let radii: Vec<Vec<f64>> = (0..m)
            .map(|j| dirs.iter().map(|u| self.boundary(j).0.radius(u)).collect())
            .collect();
        let r_max: Vec<f64> = radii
            .iter()
            .map(|r| r.iter().copied().fold(0.0, crate::linalg::nan_max))
            .collect();
        let r_min: Vec<f64> = radii
            .iter()
            .map(|r| {
                r.iter()
                    .copied()
                    .fold(f64::INFINITY, crate::linalg::nan_min)
            })
            .collect();
        let centers: Vec<[f64; D]> = (0..m).map(|j| self.boundary(j).0.center()).collect();
        let mut eps: Vec<f64> = (0..m)
            .map(|j| {
                if self.is_fixed(j) {
                    return 0.0;
                }
                let e = if j == 0 {
                    EPS_MAX_WORKSPACE
                } else {
                    EPS_MAX_OBSTACLE
                };
                e.min(0.5 * self.beta(j, &self.destination))
            })
            .collect();
        // Distance from c_j within which collar j (with its layers) lies, and (workspace) the
        // radius inside which the workspace's buffered collar does not reach.
        let reach = |j: usize, e: f64| {
            if j == 0 {
                r_max[0]
            } else {
                (1.0 + e).sqrt() * r_max[j]
            }
        };
        const LAYERS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
        for _ in 0..400 {
            let mut changed = false;
            for j in 0..m {
                if eps[j] < MIN_COLLAR {
                    continue;
                }
                for i in 0..m {
                    if i == j {
                        continue;
                    }
                    let d = vec::dist(&centers[i], &centers[j]);
                    let far = if i == 0 {
                        // Workspace buffer starts at sqrt(1 − 2ε₀) r̂₀.
                        d + reach(j, eps[j]) < (1.0 - 2.0 * eps[0]).max(0.0).sqrt() * r_min[0]
                    } else if j == 0 {
                        false
                    } else {
                        d > reach(j, eps[j]) + reach(i, 2.0 * eps[i])
                    };
                    if far {
                        continue;
                    }
                    let need = 2.0 * eps[i];
                    let hit = 'search: {
                        for (u, r) in dirs.iter().zip(&radii[j]) {
                            for (l, t) in LAYERS.iter().enumerate() {
                                let b = t * eps[j];
                                let s = if j == 0 {
                                    (1.0 - b).sqrt()
                                } else {
                                    (1.0 + b).sqrt()
                                };
                                let p: [f64; D] =
                                    std::array::from_fn(|k| centers[j][k] + s * r * u[k]);
                                if !(self.beta(i, &p) > need) {
                                    break 'search Some(l);
                                }
                            }
                        }
                        None
                    };
                    if let Some(layer) = hit {
                        if layer > 0 {
                            eps[j] *= 0.8;
                        }
                        eps[i] *= 0.8;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        eps
    }

    /// The lower bound of `det Dh` that compact switches guarantee at `q`: the product of
    /// `t(u)^D` of an active leaf collar at each purge stage ([`super::tree`]) and
    /// `(ρ_j/r̂_j(u))^D` of an active collar `j` of the star-to-sphere map (1 outside every
    /// collar and for the workspace; `docs/theory.md`, "Compact switches"). 0 for analytic
    /// switches, which have no such bound.
    pub fn det_bound(&self, q: &[f64; D]) -> f64 {
        let Switches::Compact { eps } = &self.switches else {
            return 0.0;
        };
        let mut bound = 1.0f64;
        let mut p = *q;
        for l in &self.leaves {
            bound *= l.det_bound(&p);
            match l.apply(&p) {
                Some(x) => p = x,
                None => return 0.0,
            }
        }
        let mut star = 1.0f64;
        for (j, &e) in eps.iter().enumerate().skip(1) {
            let b = self.beta(j, &p);
            if b >= 0.0 && b < e {
                let (imp, rho) = self.boundary(j);
                star = star.min((rho * imp.inv_radius_at(&p)).powi(D as i32));
            }
        }
        bound * star
    }

    /// Collar widths of the leaves ([`super::tree::Leaf::eps`]), each the largest `ε` (at
    /// most [`super::tree::EPS_MAX_LEAF`], at most half of `β̃` at the destination) such that,
    /// on samples ([`COLLAR_DIRECTIONS`] directions from the purge centre where the leaf
    /// sticks out, five layers `β̃ ∈ {0, ¼, ½, ¾, 1}·ε`), the collar is clear of what exists at
    /// its stage: inside the workspace, outside every other part no deeper than the leaf (its
    /// parent excepted) and every such leaf's filled junction, and outside the buffered active
    /// collar (`β̃ < 2ε` where that leaf sticks out) of every leaf of the same depth. A
    /// violation shrinks the widths involved by 0.8 until none is left.
    pub fn fit_leaf_collars(&mut self) {
        let n = self.leaves.len();
        if n == 0 {
            return;
        }
        let dirs = crate::geometry::fit::directions::<D>(COLLAR_DIRECTIONS[D - 2], 0.53);
        // Per leaf: the sticking-out directions with r̃.
        let rays: Vec<Vec<([f64; D], f64)>> = self
            .leaves
            .iter()
            .map(|l| {
                dirs.iter()
                    .filter_map(|u| match l.radii(u) {
                        Some((_, rp, rt)) if rt > rp => Some((*u, rt)),
                        _ => None,
                    })
                    .collect()
            })
            .collect();
        for l in self.leaves.iter_mut() {
            l.eps = super::tree::EPS_MAX_LEAF.min(0.5 * l.beta(&self.destination));
        }
        const LAYERS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
        for _ in 0..200 {
            let mut changed = false;
            for a in 0..n {
                if self.leaves[a].eps < MIN_COLLAR {
                    continue;
                }
                let la = &self.leaves[a];
                let mut hit: Option<Option<usize>> = None;
                'search: for (u, rt) in &rays[a] {
                    for t in LAYERS {
                        let s = (1.0 + t * la.eps).sqrt() * rt;
                        let p: [f64; D] = std::array::from_fn(|k| la.center[k] + s * u[k]);
                        if !(-self.workspace.beta(&p) > 0.0) {
                            hit = Some(None);
                            break 'search;
                        }
                        if self
                            .obstacles
                            .iter()
                            .any(|o| *o != la.parent && !(o.beta(&p) > 0.0))
                        {
                            hit = Some(None);
                            break 'search;
                        }
                        for (b, lb) in self.leaves.iter().enumerate() {
                            if b == a || lb.depth > la.depth {
                                continue;
                            }
                            let far = crate::scalar::vec::dist(&p, &lb.center)
                                > lb.reach * (1.0 + 2.0 * lb.eps).sqrt();
                            if far {
                                continue;
                            }
                            let clash = (lb.part != la.parent && !(lb.part.beta(&p) > 0.0))
                                || !(lb.beta(&p) > 0.0)
                                // (β̃ is finite only where that leaf's purge acts.)
                                || (lb.depth == la.depth && lb.beta(&p) < 2.0 * lb.eps);
                            if clash {
                                hit = Some((lb.depth == la.depth).then_some(b));
                                break 'search;
                            }
                        }
                    }
                }
                if let Some(other) = hit {
                    self.leaves[a].eps *= 0.8;
                    if let Some(b) = other {
                        self.leaves[b].eps *= 0.8;
                    }
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// `h(q)` and its Jacobian `Dh(q)` (rows: components of `h`); `None` outside free
    /// space.
    pub fn jacobian(&self, q: &[f64; D]) -> Option<([f64; D], [[f64; D]; D])> {
        let h = self.map(&Jet1::point(q))?;
        Some((vec::re(&h), std::array::from_fn(|i| h[i].grad)))
    }
}

impl<const D: usize> PurgingMap<D> {
    /// Solve `h(q) = p` for `q` by Newton's method from `p` (with a backtracking line
    /// search on `‖h(q) − p‖`, staying in free space). `None` when it does not converge;
    /// unique when `h` is a diffeomorphism.
    pub fn preimage(&self, p: &[f64; D]) -> Option<[f64; D]> {
        // Initial guesses: p itself, and the inverse radial scaling T_j^{-1}(p) of each
        // boundary (h ≈ T_j near boundary j): same direction from c_j, distance
        // scaled by r̂_j(u)/ρ_j.
        let mut guesses = vec![*p];
        for j in 0..=self.obstacles.len() {
            let (imp, rho) = self.boundary(j);
            let c = imp.center();
            let d: [f64; D] = std::array::from_fn(|i| p[i] - c[i]);
            let n = crate::linalg::norm(&d);
            if n > 0.0 {
                let u = d.map(|v| v / n);
                let f = imp.radius(&u) / rho;
                guesses.push(std::array::from_fn(|i| c[i] + d[i] * f));
            }
        }
        guesses
            .into_iter()
            .filter(|q| self.blocking(q).is_none())
            .find_map(|q| self.preimage_from(p, q))
    }

    fn preimage_from(&self, p: &[f64; D], q0: [f64; D]) -> Option<[f64; D]> {
        let scale = self.workspace_rho;
        let mut q = q0;
        let resid =
            |h: &[f64; D]| crate::linalg::norm(&std::array::from_fn::<f64, D, _>(|i| h[i] - p[i]));
        let (mut h, mut dh) = self.jacobian(&q)?;
        let mut r = resid(&h);
        for _ in 0..200 {
            if r < 1e-13 * scale {
                return Some(q);
            }
            let rhs: [f64; D] = std::array::from_fn(|i| p[i] - h[i]);
            let step = crate::linalg::solve(dh, rhs)?;
            let mut alpha = 1.0;
            let mut moved = false;
            for _ in 0..50 {
                let cand: [f64; D] = std::array::from_fn(|i| q[i] + alpha * step[i]);
                if let Some((hc, dhc)) = self.jacobian(&cand) {
                    let rc = resid(&hc);
                    if rc < r {
                        q = cand;
                        h = hc;
                        dh = dhc;
                        r = rc;
                        moved = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !moved {
                return (r < 1e-9 * scale).then_some(q);
            }
        }
        (r < 1e-9 * scale).then_some(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::determinant;

    fn map() -> PurgingMap<2> {
        PurgingMap {
            destination: [8.0, 0.0],
            switches: Switches::Analytic {
                lambda: 100.0,
                normalized: false,
            },
            workspace: Implicit::Ball {
                center: [0.0, 0.0],
                radius: 10.0,
            },
            workspace_rho: 10.0,
            obstacles: vec![Implicit::Quadric {
                center: [0.0, 0.0],
                a: [[1.0 / 9.0, 0.0], [0.0, 1.0]],
            }],
            rho: vec![1.0],
            ids: vec![0],
            leaves: vec![],
        }
    }

    #[test]
    fn boundaries_map_to_model_spheres() {
        let h = map();
        for t in 0..16 {
            let a = t as f64 * 0.39;
            // just outside the ellipse x²/9 + y² = 1
            let q = [3.0 * a.cos() * 1.000001, a.sin() * 1.000001];
            let p = h.map(&q).unwrap();
            let r = vec::dist(&p, &[0.0, 0.0]);
            assert!((r - 1.0).abs() < 1e-4, "{r}");
        }
        let p = h.map(&h.destination).unwrap();
        assert!(vec::dist(&p, &h.destination) < 1e-15);
    }

    #[test]
    fn zeta_is_a_smooth_step_with_its_derivatives() {
        assert_eq!(zeta(0.0), (1.0, 0.0, 0.0));
        assert_eq!(zeta(1.0), (0.0, 0.0, 0.0));
        let (z, z1, _) = zeta(0.5);
        assert!(
            (z - 0.5).abs() < 1e-15 && (z1 + 2.0).abs() < 1e-12,
            "{z} {z1}"
        );
        for i in 1..100 {
            let x = i as f64 / 100.0;
            let (z, z1, z2) = zeta(x);
            assert!((z + zeta(1.0 - x).0 - 1.0).abs() < 1e-14);
            assert!((-2.0 - 1e-12..=0.0).contains(&z1), "{x}: {z1}");
            let h = 1e-6;
            let fd1 = (zeta(x + h).0 - zeta(x - h).0) / (2.0 * h);
            let fd2 = (zeta(x + h).1 - zeta(x - h).1) / (2.0 * h);
            assert!(
                (fd1 - z1).abs() < 1e-6 * (1.0 + z1.abs()),
                "{x}: {fd1} vs {z1}"
            );
            assert!(
                (fd2 - z2).abs() < 1e-5 * (1.0 + z2.abs()),
                "{x}: {fd2} vs {z2}"
            );
        }
    }

    #[test]
    fn compact_switches_fix_the_outside_and_bound_the_determinant() {
        let mut h = map();
        let eps = h.fit_collars();
        assert_eq!(
            eps[0], 0.0,
            "a ball workspace with rho0 = radius needs no switch"
        );
        assert!(eps[1] > 0.1, "{eps:?}");
        h.switches = Switches::Compact { eps: eps.clone() };
        // Outside the collar h is the identity.
        let far = [7.0, 5.0];
        assert!(h.obstacles[0].beta(&far) > eps[1]);
        assert_eq!(h.map(&far).unwrap(), far);
        // Beside the boundary h lands on the model circle; det Dh >= (rho/r̂)^2 in the collar.
        for t in 0..64 {
            let a = t as f64 * 0.0982;
            let q = [3.0 * a.cos(), a.sin()];
            let p = h.map(&h.beside_boundary(1, &q, 1e-12)).unwrap();
            assert!((vec::dist(&p, &[0.0, 0.0]) - 1.0).abs() < 1e-9);
            for l in 1..20 {
                let s = (1.0 + eps[1] * l as f64 / 20.0).sqrt();
                let x = [q[0] * s, q[1] * s];
                let (_, dh) = h.jacobian(&x).unwrap();
                let det = determinant(dh);
                assert!(det >= h.det_bound(&x) * (1.0 - 1e-12), "{x:?}: {det}");
                assert!(h.det_bound(&x) >= 1.0 / 9.0 - 1e-12);
            }
        }
    }
}

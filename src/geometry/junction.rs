//! The filled junction of two overlapping star-shaped envelopes (a compound obstacle's part
//! and its parent), seen from a centre inside both and in both kernels. Along the ray from
//! the centre `c` in direction `u` the two envelopes end at `r_L(u)` and `r_P(u)` (the roots
//! of `β(c + s u) = 0`, derivatives by implicit differentiation), and
//!
//! ```text
//! r̃(u) = r_P + b_δ(r_L − r_P) ≥ max(r_L, r_P)     (b_δ a C³ blend of max(x, 0), width δ)
//! β̃(q) = ‖q − c‖² / r̃(u)² − 1
//! ```
//!
//! is the union with its concave corners filled to a depth of at most `δ`. The world loader
//! checks junctions with it; the trees of stars (`crate::nav::tree`) purge leaves along it.

use super::Implicit;
use crate::scalar::{Jet1, Jet2, Scalar, vec};

/// Directions on which a junction's centre is checked (planar, spatial).
pub const JUNCTION_DIRECTIONS: [usize; 2] = [720, 2000];

use crate::text::point4 as fmt_point;
/// The junction blend's width `δ` as a fraction of the smallest of `r_L`, `r_P` seen from the
/// purge centre.
pub const DELTA_REL: f64 = 0.1;
/// The widest leaf collar, in `β̃`.
pub const EPS_MAX_LEAF: f64 = 1.0;

/// Two overlapping star-shaped envelopes, a part and its parent, seen from a common centre
/// inside both and in both kernels, with the concave corners of their union filled. See the
/// module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Junction<const D: usize> {
    /// The part's envelope.
    pub part: Implicit<D>,
    /// The parent part's envelope.
    pub parent: Implicit<D>,
    /// The centre `c`, inside both envelopes and in both kernels.
    pub center: [f64; D],
    /// The junction blend's width `δ`.
    pub delta: f64,
    /// A distance from the centre beyond which nothing of the junction lies within the widest
    /// collar ([`EPS_MAX_LEAF`]).
    pub reach: f64,
    /// Upper bounds of the exit distances from `c` of the part and of the parent.
    pub bounds: [f64; 2],
}

/// The C³ blend `b_δ(x)` of `max(x, 0)` with its first two derivatives: 0 for `x ≤ −δ`, `x`
/// for `x ≥ δ`, and between them `2δ(τ⁶ − 3τ⁵ + 5τ⁴/2)`, `τ = (x + δ)/(2δ)`, so that
/// `b′ = 6τ⁵ − 15τ⁴ + 10τ³ ∈ [0, 1]` rises with zero first and second derivatives at both ends
/// (the Hessians of the maps built on it are C¹). Convex, so `b_δ(x) ≥ max(x, 0)`.
pub fn blend(x: f64, delta: f64) -> (f64, f64, f64) {
    if x <= -delta {
        return (0.0, 0.0, 0.0);
    }
    if x >= delta {
        return (x, 1.0, 0.0);
    }
    let t = (x + delta) / (2.0 * delta);
    let t2 = t * t;
    let t3 = t2 * t;
    (
        2.0 * delta * t2 * t2 * (t2 - 3.0 * t + 2.5),
        t3 * (6.0 * t2 - 15.0 * t + 10.0),
        30.0 * t2 * (1.0 - t) * (1.0 - t) / (2.0 * delta),
    )
}

/// The distance `s` from `c` along the unit direction `u` at which `β(c + s u) = 0`, found
/// by safeguarded Newton in `[0, hi]` (`β(c) < 0 < β(c + hi·u)`); `None` when the bracket
/// fails.
pub fn exit_plain<const D: usize>(
    imp: &Implicit<D>,
    c: &[f64; D],
    u: &[f64; D],
    hi: f64,
) -> Option<f64> {
    if imp.center() == *c {
        return Some(imp.radius(u));
    }
    let at = |s: f64| -> [f64; D] { std::array::from_fn(|i| c[i] + s * u[i]) };
    let mut hi = hi;
    let mut grow = 0;
    while !(imp.beta(&at(hi)) > 0.0) {
        hi *= 2.0;
        grow += 1;
        if grow > 40 {
            return None;
        }
    }
    let mut lo = 0.0;
    let mut s = 0.5 * hi;
    for _ in 0..200 {
        // Newton on ψ − 1, ψ = √(1 + β) (the envelope's gauge about its centre: convex along
        // the ray for a convex envelope, nearly linear for any).
        let j = imp.beta(&Jet1::point(&at(s)));
        let psi = (1.0 + j.re).max(0.0).sqrt();
        let f = psi - 1.0;
        if f < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let fs: f64 = (0..D).map(|i| j.grad[i] * u[i]).sum::<f64>() / (2.0 * psi);
        let mut next = s - f / fs;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - s).abs() <= 4.0 * f64::EPSILON * s || hi - lo <= 4.0 * f64::EPSILON * hi {
            return Some(next);
        }
        s = next;
    }
    Some(s)
}

/// [`exit_plain`] as a function of the direction jets `u`: the value by root finding, its
/// first and second derivatives in `u` by implicit differentiation of `F(s, u) = β(c + s u)`.
pub fn exit<T: Scalar, const D: usize>(
    imp: &Implicit<D>,
    c: &[f64; D],
    u: &[T; D],
    hi: f64,
) -> Option<T> {
    let u0 = vec::re(u);
    if imp.center() == *c {
        // r̂(u) itself: 1/r̂ = √(1 + β)/‖q − c‖ at q = c + u.
        let q: [T; D] = std::array::from_fn(|i| u[i] + c[i]);
        return Some(imp.inv_radius_at(&q).recip());
    }
    let s = exit_plain(imp, c, &u0, hi)?;
    if T::ORDER == 0 {
        return Some(T::cst(s));
    }
    let x: [f64; D] = std::array::from_fn(|i| c[i] + s * u0[i]);
    let j = imp.beta(&Jet2::point(&x));
    let g = j.grad;
    let hm = j.hess;
    let fs: f64 = (0..D).map(|i| g[i] * u0[i]).sum();
    if !(fs > 0.0) {
        return None;
    }
    // s_u = −F_u / F_s with F_u = s g.
    let su: [f64; D] = std::array::from_fn(|i| -s * g[i] / fs);
    let mut suu = [[0.0; D]; D];
    if T::ORDER >= 2 {
        // F_ss = uᵀHu, F_su = g + s H u, F_uu = s² H;
        // s_uu = −(F_uu + F_su s_uᵀ + s_u F_suᵀ + F_ss s_u s_uᵀ) / F_s.
        let hu: [f64; D] = std::array::from_fn(|i| (0..D).map(|k| hm[i][k] * u0[k]).sum());
        let fss: f64 = (0..D).map(|i| u0[i] * hu[i]).sum();
        let fsu: [f64; D] = std::array::from_fn(|i| g[i] + s * hu[i]);
        for a in 0..D {
            for b in 0..D {
                suu[a][b] =
                    -(s * s * hm[a][b] + fsu[a] * su[b] + su[a] * fsu[b] + fss * su[a] * su[b])
                        / fs;
            }
        }
    }
    Some(T::compose(u, s, &su, &suu))
}

impl<const D: usize> Junction<D> {
    /// The junction of `part` and `parent` about `center`, checking on
    /// [`JUNCTION_DIRECTIONS`] directions that `center` is inside both envelopes and that
    /// every ray from it leaves each envelope once, transversally (`center` is in both
    /// kernels).
    pub fn new(
        part: Implicit<D>,
        parent: Implicit<D>,
        center: [f64; D],
    ) -> Result<Junction<D>, String> {
        for (what, imp) in [("its own", &part), ("its parent's", &parent)] {
            // (β is 0/0 at its own star centre, which is inside.)
            if !(imp.beta(&center) < 0.0 || imp.center() == center) {
                return Err(format!(
                    "the junction centre {} is not inside {what} fitted envelope",
                    fmt_point(&center)
                ));
            }
        }
        let dirs = super::fit::directions::<D>(JUNCTION_DIRECTIONS[D - 2], 0.29);
        let mut bounds = [0.0f64; 2];
        for (k, imp) in [&part, &parent].into_iter().enumerate() {
            let c0 = imp.center();
            let rmax = dirs
                .iter()
                .map(|u| imp.radius(u))
                .fold(0.0, crate::linalg::nan_max);
            bounds[k] = 1.1 * (vec::dist(&c0, &center) + rmax);
        }
        let mut leaf = Junction {
            part,
            parent,
            center,
            delta: 0.0,
            reach: 0.0,
            bounds,
        };
        let at =
            |r: f64, u: &[f64; D]| -> [f64; D] { std::array::from_fn(|d| center[d] + r * u[d]) };
        let mut radii = Vec::with_capacity(dirs.len());
        for u in &dirs {
            let mut r = [0.0; 2];
            for (k, imp) in [&leaf.part, &leaf.parent].into_iter().enumerate() {
                let what = if k == 0 { "its own" } else { "its parent's" };
                r[k] = exit_plain(imp, &center, u, bounds[k]).ok_or_else(|| {
                    format!(
                        "the ray from the junction centre {} in direction {} does not leave {what} envelope",
                        fmt_point(&center),
                        fmt_point(u)
                    )
                })?;
            }
            radii.push(r);
        }
        let rmin = radii
            .iter()
            .map(|r| crate::linalg::nan_min(r[0], r[1]))
            .fold(f64::INFINITY, crate::linalg::nan_min);
        leaf.delta = DELTA_REL * rmin;
        // The part must leave its own envelope once along every ray; the parent only where
        // the part sticks out or the junction is blended (elsewhere the purge is the
        // identity and the parent's own boundary function stands).
        for (u, r) in dirs.iter().zip(&radii) {
            for (k, imp) in [&leaf.part, &leaf.parent].into_iter().enumerate() {
                if k == 1 && r[0] <= r[1] - leaf.delta {
                    continue;
                }
                let s = r[k];
                let once = (1..64).all(|i| {
                    let f = i as f64 / 64.0;
                    (k == 1 || imp.beta(&at(f * s, u)) < 0.0)
                        && imp.beta(&at(s + f * (bounds[k] - s), u)) > 0.0
                });
                if !once {
                    let what = if k == 0 { "its own" } else { "its parent's" };
                    return Err(format!(
                        "the junction centre {} does not see all of {what} envelope where it \
                         sticks out (the ray in direction {} crosses its boundary more than \
                         once): make the parts overlap more",
                        fmt_point(&center),
                        fmt_point(u)
                    ));
                }
            }
        }
        // Where the purge acts, r_L > r_P − δ, so r̃ ≤ max(r_L, r_P) + δ < r_L + 2δ: the
        // collars lie within √(1 + ε) (max r_L + 2δ) of the centre.
        let rmax = radii.iter().map(|r| r[0]).fold(0.0, crate::linalg::nan_max);
        leaf.reach = 1.05 * (1.0 + EPS_MAX_LEAF).sqrt() * (rmax + 2.0 * leaf.delta);
        Ok(leaf)
    }

    /// `(r_L, r_P, r̃)` along the unit direction `u` from the purge centre.
    pub fn radii(&self, u: &[f64; D]) -> Option<(f64, f64, f64)> {
        let rl = exit_plain(&self.part, &self.center, u, self.bounds[0])?;
        let rp = exit_plain(&self.parent, &self.center, u, self.bounds[1])?;
        Some((rl, rp, rp + blend(rl - rp, self.delta).0))
    }

    /// `r̃` where the purge acts (the part sticks out of its parent or the junction is
    /// blended: `r_L > r_P − δ`), `None` elsewhere (there it is the identity).
    pub fn active_radii(&self, u: &[f64; D]) -> Option<(f64, f64, f64)> {
        self.radii(u).filter(|(rl, rp, _)| *rl > *rp - self.delta)
    }

    /// `β̃(q)` where the purge acts: negative inside the effective obstacle (the parts'
    /// union with its junction corners filled), positive outside; `+∞` in the directions
    /// where the part stays `δ` inside its parent (the parent's own `β` stands there) and
    /// `-1` at the centre.
    pub fn beta(&self, q: &[f64; D]) -> f64 {
        let d = vec::sub_c(q, &self.center);
        let s2 = vec::norm2(&d);
        if s2 == 0.0 {
            return -1.0;
        }
        let s = s2.sqrt();
        if s > self.reach {
            return f64::INFINITY;
        }
        let u = d.map(|v| v / s);
        match self.active_radii(&u) {
            Some((_, _, rt)) => s2 / (rt * rt) - 1.0,
            None => f64::INFINITY,
        }
    }

    /// The point of the effective boundary in direction `u` from the centre where the purge
    /// acts (the leaf sticks out or the junction is blended, so `r̃ > r_P`: the boundary is the
    /// leaf's or the filled junction's); `None` elsewhere.
    pub fn boundary_point(&self, u: &[f64; D]) -> Option<[f64; D]> {
        let (_, _, rt) = self.active_radii(u)?;
        Some(std::array::from_fn(|i| self.center[i] + rt * u[i]))
    }

    /// The point `q` moved a relative `η` away from the centre.
    pub fn beside(&self, q: &[f64; D], eta: f64) -> [f64; D] {
        std::array::from_fn(|i| self.center[i] + (q[i] - self.center[i]) * (1.0 + eta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_c3_and_above_max() {
        let d = 0.3;
        for i in -100..=100 {
            let x = i as f64 * 0.005;
            let (v, v1, v2) = blend(x, d);
            assert!(v >= x.max(0.0) - 1e-15, "{x}: {v}");
            let h = 1e-6;
            let fd1 = (blend(x + h, d).0 - blend(x - h, d).0) / (2.0 * h);
            let fd2 = (blend(x + h, d).1 - blend(x - h, d).1) / (2.0 * h);
            assert!((fd1 - v1).abs() < 1e-6, "{x}: {fd1} {v1}");
            assert!((fd2 - v2).abs() < 1e-4, "{x}: {fd2} {v2}");
        }
        // Continuous second (and third) derivative at the ends.
        assert!(blend(-d + 1e-6, d).2 < 1e-6 && blend(d - 1e-6, d).2 < 1e-6);
        assert!((blend(d, d).0 - d).abs() < 1e-15 && blend(-d, d).0 == 0.0);
    }

    #[test]
    fn exits_of_an_ellipse_and_their_derivatives() {
        let imp = Implicit::Quadric {
            center: [1.0, 0.0],
            a: [[1.0 / 4.0, 0.0], [0.0, 1.0]],
        };
        let c = [0.5, 0.2];
        let f = |th: f64| exit_plain(&imp, &c, &[th.cos(), th.sin()], 10.0).unwrap();
        for k in 0..12 {
            let th = k as f64 * 0.52 + 0.1;
            let s = f(th);
            let x = [c[0] + s * th.cos(), c[1] + s * th.sin()];
            assert!(imp.beta(&x).abs() < 1e-12);
            // d s/dθ through the jets of u(θ) = (cos θ, sin θ).
            let u = [
                Jet2::<1> {
                    re: th.cos(),
                    grad: [-th.sin()],
                    hess: [[-th.cos()]],
                },
                Jet2::<1> {
                    re: th.sin(),
                    grad: [th.cos()],
                    hess: [[-th.sin()]],
                },
            ];
            let j = exit(&imp, &c, &u, 10.0).unwrap();
            let h = 1e-5;
            let d1 = (f(th + h) - f(th - h)) / (2.0 * h);
            let d2 = (f(th + h) - 2.0 * s + f(th - h)) / (h * h);
            assert!(
                (j.grad[0] - d1).abs() < 1e-7 * (1.0 + d1.abs()),
                "{} {d1}",
                j.grad[0]
            );
            assert!(
                (j.hess[0][0] - d2).abs() < 1e-4 * (1.0 + d2.abs()),
                "{} {d2}",
                j.hess[0][0]
            );
        }
    }
}

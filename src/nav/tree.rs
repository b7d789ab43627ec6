//! Trees of stars: compound obstacles made of overlapping star-shaped parts, purged leaf by
//! leaf into their parents before the star-to-sphere map (`docs/theory.md`, "Trees of stars").
//!
//! A leaf part `L` with parent `P` overlaps it; its purge centre `c` lies inside both
//! envelopes and sees both boundaries once along every ray (it is in both kernels). Along the
//! ray from `c` in direction `u` the two envelopes end at `r_L(u)` and `r_P(u)`, found by
//! solving `β(c + s u) = 0` (derivatives by implicit differentiation). Their union is the
//! star `s ≤ max(r_L, r_P)` about `c`; natmo works with
//!
//! ```text
//! r̃(u) = r_P + b_δ(r_L − r_P) ≥ max(r_L, r_P)     (b_δ a C³ blend of max(x, 0), width δ)
//! t(u) = r_P(u) / r̃(u) ≤ 1
//! β̃(q) = ‖q − c‖² / r̃(u)² − 1
//! h_L(q) = q + ζ(β̃/ε) (t(u) − 1)(q − c)
//! ```
//!
//! The effective obstacle `β̃ ≤ 0` is the union with its concave junction corners filled to a
//! depth of at most `δ`. `h_L` maps each ray from `c` onto itself, monotonically: the
//! union's boundary `s = r̃` onto the parent's `s = r_P`, the outside of the collar
//! `β̃ ≥ ε` fixed, and `t = 1` (the identity) in every direction where the leaf stays
//! `δ` inside its parent. Its Jacobian determinant is at least `t(u)^D`, as for compact
//! switches (the same ray-wise argument). After every leaf is purged, a compound obstacle is
//! its root part, an ordinary star.

use crate::geometry::Implicit;
use crate::geometry::junction::exit;
pub use crate::geometry::junction::{DELTA_REL, EPS_MAX_LEAF, Junction, blend};
use crate::scalar::{Scalar, vec};

use super::purging::zeta;

/// One leaf part of a compound obstacle and how it is purged into its parent: its
/// [`Junction`] (read through it: `leaf.part`, `leaf.center`, `leaf.beta(q)`) and the
/// collar width. See the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf<const D: usize> {
    /// This part's index among the world's obstacles (`World::obstacles`).
    pub id: usize,
    /// The compound's root, as an index into [`super::PurgingMap::obstacles`].
    pub root: usize,
    /// Depth in the tree: 1 for a child of the root.
    pub depth: usize,
    /// The part, its parent and the filled junction of the two.
    pub junction: Junction<D>,
    /// The collar width `ε` in `β̃` (0 until fitted: then the map is the identity).
    pub eps: f64,
}

impl<const D: usize> std::ops::Deref for Leaf<D> {
    type Target = Junction<D>;
    fn deref(&self) -> &Junction<D> {
        &self.junction
    }
}

impl<const D: usize> Leaf<D> {
    /// Set up the purge of `part` into `parent` about `center` ([`Junction::new`] checks the
    /// centre). The collar width is 0 until [`super::PurgingMap::fit_leaf_collars`].
    pub fn new(
        id: usize,
        root: usize,
        depth: usize,
        part: Implicit<D>,
        parent: Implicit<D>,
        center: [f64; D],
    ) -> Result<Leaf<D>, String> {
        Ok(Leaf {
            id,
            root,
            depth,
            junction: Junction::new(part, parent, center)?,
            eps: 0.0,
        })
    }

    /// `t(u)^D` at a point of the active collar, 1 elsewhere: the lower bound of the purge's
    /// `det Dh` at `q`.
    pub fn det_bound(&self, q: &[f64; D]) -> f64 {
        self.ratio(q).powi(D as i32)
    }

    /// `t(u)` when `q` is in the collar (`0 ≤ β̃ < ε`), else 1.
    fn ratio(&self, q: &[f64; D]) -> f64 {
        let d = vec::sub_c(q, &self.center);
        let s = vec::norm2(&d).sqrt();
        if s == 0.0 || s > self.reach {
            return 1.0;
        }
        let u = d.map(|v| v / s);
        match self.active_radii(&u) {
            Some((_, rp, rt)) => {
                let b = s * s / (rt * rt) - 1.0;
                if b >= 0.0 && b < self.eps {
                    rp / rt
                } else {
                    1.0
                }
            }
            None => 1.0,
        }
    }

    /// `h_L(q)` with whatever derivatives `T` carries; `None` inside the effective obstacle.
    pub fn apply<T: Scalar>(&self, q: &[T; D]) -> Option<[T; D]> {
        let qr = vec::re(q);
        let d0 = vec::sub_c(&qr, &self.center);
        let s2 = vec::norm2(&d0);
        if s2 > self.reach * self.reach {
            return Some(*q);
        }
        if s2 == 0.0 {
            return None;
        }
        let s = s2.sqrt();
        let u0 = d0.map(|v| v / s);
        let (rl, rp, rt) = self.radii(&u0)?;
        if rl <= rp - self.delta {
            return Some(*q);
        }
        let b = s2 / (rt * rt) - 1.0;
        if !(b > 0.0) {
            return None;
        }
        if b >= self.eps {
            return Some(*q);
        }
        let (z, z1, z2) = zeta(b / self.eps);
        if z == 0.0 {
            return Some(*q);
        }
        let d = vec::sub_c(q, &self.center);
        let n2 = vec::norm2(&d);
        let inv = n2.sqrt().recip();
        let u: [T; D] = std::array::from_fn(|i| d[i] * inv);
        let rl = exit(&self.part, &self.center, &u, self.junction.bounds[0])?;
        let rp = exit(&self.parent, &self.center, &u, self.junction.bounds[1])?;
        let (bv, b1, b2) = blend(rl.re() - rp.re(), self.delta);
        let rt = rp + (rl - rp).chain(bv, b1, b2);
        let bt = n2 / (rt * rt) - 1.0;
        let e = self.eps;
        let sigma = bt.chain(z, z1 / e, z2 / (e * e));
        let f = sigma * (rp / rt - 1.0);
        Some(std::array::from_fn(|i| q[i] + f * d[i]))
    }
}

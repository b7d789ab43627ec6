//! Implicit functions of star-shaped boundaries (see the module documentation of
//! [`crate::geometry`]).

use crate::interval::Interval;
use crate::scalar::{Jet1, Scalar, vec};

/// A smooth positive function on unit directions, `r̂(u) = Σ_α c_α u^α`, summed over the
/// monomials `u^α = u_0^{α_0} ⋯ u_{D-1}^{α_{D-1}}` of total degree `L − 1` and `L`.
///
/// Restricted to the unit circle (D = 2) these `2L + 1` monomials span exactly the
/// trigonometric polynomials of degree ≤ L (a truncated Fourier series); on the unit sphere
/// (D = 3) the `(L + 1)²` monomials span exactly the spherical harmonics of degree ≤ L.
/// Neither basis is redundant, so a least-squares fit is well posed.
#[derive(Clone, Debug, PartialEq)]
pub struct RadialFn<const D: usize> {
    /// The degree `L` (≥ 1).
    pub degree: usize,
    /// Exponents `α` of each basis monomial, in the order of `coeffs`.
    pub exponents: Vec<[u8; D]>,
    /// The coefficients `c_α`.
    pub coeffs: Vec<f64>,
}

impl<const D: usize> RadialFn<D> {
    /// The basis monomials' exponents for degree `L`: total degree `L − 1` and `L`.
    pub fn basis(degree: usize) -> Vec<[u8; D]> {
        assert!(degree >= 1, "radial degree must be at least 1");
        let mut out = Vec::new();
        for total in [degree - 1, degree] {
            let mut alpha = [0u8; D];
            push_compositions(total, 0, &mut alpha, &mut out);
        }
        out
    }

    /// A radial function with the given degree and coefficients (in the order of
    /// [`RadialFn::basis`]).
    pub fn new(degree: usize, coeffs: Vec<f64>) -> Self {
        let exponents = Self::basis(degree);
        assert_eq!(exponents.len(), coeffs.len(), "coefficient count");
        RadialFn {
            degree,
            exponents,
            coeffs,
        }
    }

    /// The values of every basis monomial at the unit direction `u`.
    pub fn basis_values(&self, u: &[f64; D]) -> Vec<f64> {
        self.exponents
            .iter()
            .map(|a| (0..D).map(|i| u[i].powi(a[i] as i32)).product())
            .collect()
    }

    /// `r̂(u)` for a direction `u` given as scalars (need not be exactly unit for jets).
    ///
    /// The polynomial and its derivatives with respect to `u` are evaluated in plain
    /// arithmetic, then composed with `u`'s jets once ([`Scalar::compose`]): far cheaper than
    /// multiplying jets monomial by monomial.
    #[inline]
    pub fn eval<T: Scalar>(&self, u: &[T; D]) -> T {
        let l = self.degree;
        debug_assert!(l <= 32);
        let uv: [f64; D] = std::array::from_fn(|i| u[i].re());
        // powers[i][p] = u_i^p
        let mut powers = [[1.0f64; 34]; D];
        for i in 0..D {
            for p in 1..=l + 1 {
                powers[i][p] = powers[i][p - 1] * uv[i];
            }
        }
        let pw = |i: usize, e: i32| -> f64 { if e < 0 { 0.0 } else { powers[i][e as usize] } };
        let mut val = 0.0;
        let mut g = [0.0; D];
        let mut h = [[0.0; D]; D];
        for (a, &c) in self.exponents.iter().zip(&self.coeffs) {
            let e: [i32; D] = std::array::from_fn(|i| a[i] as i32);
            let mut m = c;
            for i in 0..D {
                m *= pw(i, e[i]);
            }
            val += m;
            if T::ORDER == 0 {
                continue;
            }
            for i in 0..D {
                if e[i] == 0 {
                    continue;
                }
                // ∂_i: e_i u_i^{e_i − 1} ∏_{j≠i} u_j^{e_j}
                let mut d = c * e[i] as f64 * pw(i, e[i] - 1);
                for j in 0..D {
                    if j != i {
                        d *= pw(j, e[j]);
                    }
                }
                g[i] += d;
                if T::ORDER < 2 {
                    continue;
                }
                for k in i..D {
                    let mut d2 = c * e[i] as f64;
                    if k == i {
                        d2 *= (e[i] - 1) as f64 * pw(i, e[i] - 2);
                    } else {
                        if e[k] == 0 {
                            continue;
                        }
                        d2 *= pw(i, e[i] - 1) * e[k] as f64 * pw(k, e[k] - 1);
                    }
                    for j in 0..D {
                        if j != i && j != k {
                            d2 *= pw(j, e[j]);
                        }
                    }
                    h[i][k] += d2;
                    if k != i {
                        h[k][i] += d2;
                    }
                }
            }
        }
        T::compose(u, val, &g, &h)
    }

    /// `r̂(u)` by multiplying jets monomial by monomial (the reference for [`RadialFn::eval`]).
    pub fn eval_reference<T: Scalar>(&self, u: &[T; D]) -> T {
        let l = self.degree;
        let mut powers = [[T::cst(1.0); 33]; D];
        for i in 0..D {
            for p in 1..=l {
                powers[i][p] = powers[i][p - 1] * u[i];
            }
        }
        let mut sum = T::cst(0.0);
        for (a, &c) in self.exponents.iter().zip(&self.coeffs) {
            let mut m = powers[0][a[0] as usize];
            for i in 1..D {
                m = m * powers[i][a[i] as usize];
            }
            sum = sum + m * c;
        }
        sum
    }
}

impl<const D: usize> RadialFn<D> {
    /// The polynomial `r̂` enclosed over the box `u` (of `R^D`: the polynomial is defined off
    /// the unit sphere too, so a box of directions stands for itself). The direct evaluation
    /// monomial by monomial, intersected with the mean-value form
    /// `r̂(m) + ∇r̂(U)·(U − m)` about the box's midpoint `m` (for `v ∈ U`,
    /// `r̂(v) = r̂(m) + ∇r̂(ξ)·(v − m)` with `ξ` on the segment, inside the convex box): its
    /// overestimate shrinks like the square of the box's width, where the direct one only
    /// shrinks like the width and is large when the coefficients cancel.
    pub fn enclose(&self, u: &[Interval; D]) -> Interval {
        let j = self.eval_reference(&Jet1::<D, Interval>::seeded_point(u));
        let m: [f64; D] = std::array::from_fn(|i| u[i].mid());
        let mut mean_value = self.eval_reference(&m.map(Interval::point));
        for i in 0..D {
            mean_value = mean_value + j.grad[i] * (u[i] - m[i]);
        }
        // Both hold the range; an empty intersection cannot happen in exact arithmetic.
        j.re.intersect(mean_value).unwrap_or(j.re)
    }
}

fn push_compositions<const D: usize>(
    remaining: usize,
    i: usize,
    alpha: &mut [u8; D],
    out: &mut Vec<[u8; D]>,
) {
    if i == D - 1 {
        alpha[i] = remaining as u8;
        out.push(*alpha);
        return;
    }
    for p in (0..=remaining).rev() {
        alpha[i] = p as u8;
        push_compositions(remaining - p, i + 1, alpha, out);
    }
}

/// The implicit function `β` of one star-shaped boundary: negative inside, zero on the
/// boundary, positive outside, `1 + β = ‖q − c‖² / r̂(u)²`.
#[derive(Clone, Debug, PartialEq)]
pub enum Implicit<const D: usize> {
    /// `β = ‖q − c‖²/r² − 1`.
    Ball {
        /// Centre `c`.
        center: [f64; D],
        /// Radius `r > 0`.
        radius: f64,
    },
    /// `β = (q − c)ᵀ A (q − c) − 1`, `A` symmetric positive definite (ellipse, ellipsoid):
    /// `r̂(u) = (uᵀ A u)^{-1/2}`.
    Quadric {
        /// Centre `c`.
        center: [f64; D],
        /// The matrix `A` (rows).
        a: [[f64; D]; D],
    },
    /// Planar only: `β = ‖q − c‖²/r̂(θ)² − 1` with `r̂` a trigonometric polynomial of the
    /// polar angle `θ` of `q − c`, `r̂ = a₀ + Σ_{n≥1} aₙ cos nθ + bₙ sin nθ`. The same
    /// function as a planar [`Implicit::Radial`] of degree `L` ([`Implicit::fast`]), several
    /// times cheaper to evaluate with derivatives.
    Trig {
        /// Centre `c`.
        center: [f64; D],
        /// `a₀, a₁, …, a_L`.
        cos: Vec<f64>,
        /// `b₀ (unused, 0), b₁, …, b_L`.
        sin: Vec<f64>,
    },
    /// A rounded box: `β = (Σ_i (x_i/a_i)^p)^{2/p} − 1` with `x_i = e_i·(q − c)` the
    /// coordinates along the box's axes `e_i` and `p` even, so `r̂(u) = (Σ_i (e_i·u/a_i)^p)^{−1/p}`.
    /// Convex and smooth; with `a_i = h_i·D^{1/p}` it contains the box of half extents `h_i`
    /// and touches it at the corners. The envelope of boxes in compound obstacles, where
    /// every point inside must see the whole boundary.
    Superquadric {
        /// Centre `c`.
        center: [f64; D],
        /// The box's axes `e_i` (rows, orthonormal).
        axes: [[f64; D]; D],
        /// The semi-axes `a_i`.
        semi: [f64; D],
        /// The even exponent `p`.
        p: u32,
    },
    /// `β = ‖q − c‖²/r̂(u)² − 1` with a fitted [`RadialFn`].
    Radial {
        /// Centre `c` (a point of the shape's kernel).
        center: [f64; D],
        /// The fitted radial function, already inflated to contain the true shape.
        radial: RadialFn<D>,
    },
}

impl<const D: usize> Implicit<D> {
    /// The star centre `c`.
    pub fn center(&self) -> [f64; D] {
        match self {
            Implicit::Ball { center, .. }
            | Implicit::Quadric { center, .. }
            | Implicit::Superquadric { center, .. }
            | Implicit::Trig { center, .. }
            | Implicit::Radial { center, .. } => *center,
        }
    }

    /// `β(q)`, with whatever derivatives `T` carries. Undefined at the centre for
    /// [`Implicit::Radial`] (which lies inside the obstacle, never in free space).
    #[inline]
    pub fn beta<T: Scalar>(&self, q: &[T; D]) -> T {
        match self {
            Implicit::Ball { center, radius } => {
                let d = vec::sub_c(q, center);
                vec::norm2(&d) / (radius * radius) - 1.0
            }
            Implicit::Quadric { center, a } => {
                let d = vec::sub_c(q, center);
                let mut s = T::cst(0.0);
                for i in 0..D {
                    let mut row = d[0] * a[i][0];
                    for (j, dj) in d.iter().enumerate().skip(1) {
                        row = row + *dj * a[i][j];
                    }
                    s = s + d[i] * row;
                }
                s - 1.0
            }
            Implicit::Superquadric {
                center,
                axes,
                semi,
                p,
            } => {
                // Integer powers by the chain rule (one `powf` per call: the outer root).
                let d = vec::sub_c(q, center);
                let pi = *p as i32;
                let mut sum = T::cst(0.0);
                for i in 0..D {
                    let mut x = d[0] * (axes[i][0] / semi[i]);
                    for (k, dk) in d.iter().enumerate().skip(1) {
                        x = x + *dk * (axes[i][k] / semi[i]);
                    }
                    let xr = x.re();
                    let x2 = xr.powi(pi - 2);
                    sum = sum
                        + x.chain(
                            x2 * xr * xr,
                            pi as f64 * x2 * xr,
                            (pi * (pi - 1)) as f64 * x2,
                        );
                }
                let sr = sum.re();
                let e = 2.0 / *p as f64;
                let v = sr.powf(e);
                sum.chain(v, e * v / sr, e * (e - 1.0) * v / (sr * sr)) - 1.0
            }
            Implicit::Trig { center, cos, sin } => {
                let d = vec::sub_c(q, center);
                let n2 = vec::norm2(&d);
                let r = trig_radius(&d, cos, sin);
                n2 / (r * r) - 1.0
            }
            Implicit::Radial { center, radial } => {
                let d = vec::sub_c(q, center);
                let n2 = vec::norm2(&d);
                let inv = n2.sqrt().recip();
                let u: [T; D] = std::array::from_fn(|i| d[i] * inv);
                let r = radial.eval(&u);
                n2 / (r * r) - 1.0
            }
        }
    }

    /// The same function in the representation fastest to evaluate: a planar
    /// [`Implicit::Radial`] becomes an [`Implicit::Trig`] (its Fourier coefficients computed
    /// exactly from `4L + 4` samples); everything else is returned unchanged.
    pub fn fast(&self) -> Self {
        match self {
            Implicit::Radial { center, radial } if D == 2 => {
                let l = radial.degree;
                let n = 4 * l + 4;
                let mut cos = vec![0.0; l + 1];
                let mut sin = vec![0.0; l + 1];
                for j in 0..n {
                    let th = j as f64 * std::f64::consts::TAU / n as f64;
                    let u: [f64; D] =
                        std::array::from_fn(|i| if i == 0 { th.cos() } else { th.sin() });
                    let r = radial.eval(&u);
                    for k in 0..=l {
                        let w = if k == 0 { 1.0 } else { 2.0 } / n as f64;
                        cos[k] += w * r * (k as f64 * th).cos();
                        sin[k] += w * r * (k as f64 * th).sin();
                    }
                }
                sin[0] = 0.0;
                Implicit::Trig {
                    center: *center,
                    cos,
                    sin,
                }
            }
            other => other.clone(),
        }
    }

    /// `√(1 + β(q)) / ‖q − c‖ = 1/r̂(u)`: the factor of the purging map's radial scaling,
    /// smooth away from the centre.
    #[inline]
    pub fn inv_radius_at<T: Scalar>(&self, q: &[T; D]) -> T {
        match self {
            Implicit::Ball { radius, .. } => T::cst(1.0 / radius),
            Implicit::Trig { center, cos, sin } => {
                trig_radius(&vec::sub_c(q, center), cos, sin).recip()
            }
            Implicit::Quadric { center, .. }
            | Implicit::Superquadric { center, .. }
            | Implicit::Radial { center, .. } => {
                let d = vec::sub_c(q, center);
                let n2 = vec::norm2(&d);
                ((self.beta(q) + 1.0) / n2).sqrt()
            }
        }
    }

    /// `β` enclosed over the box `x` (values only, no derivatives): the interval evaluation
    /// behind the proof of the star-to-sphere map ([`crate::certify::prove`]). Every variant
    /// is of the form `‖q − c‖²/r̂(u)² − 1`; the ball's `r²` is enclosed rather than rounded.
    /// A box holding the centre gives the whole line (the direction is undefined there).
    pub fn beta_enclosure(&self, x: &[Interval; D]) -> Interval {
        let d: [Interval; D] = std::array::from_fn(|i| x[i] - self.center()[i]);
        let n2 = vec::norm2(&d);
        match self {
            Implicit::Ball { radius, .. } => n2 / Interval::point(*radius).sqr() - 1.0,
            // Arithmetic only: the generic evaluation is an enclosure.
            Implicit::Quadric { .. } => self.beta(x),
            _ => n2 / self.radius_enclosure(&d).sqr() - 1.0,
        }
    }

    /// `r̂` enclosed over every direction of the offsets in the box `d` (which need not be
    /// unit vectors: each offset stands for its direction). A box holding 0 gives the whole
    /// line, except for a ball.
    pub fn radius_enclosure(&self, d: &[Interval; D]) -> Interval {
        let n2 = vec::norm2(d);
        match self {
            Implicit::Ball { radius, .. } => Interval::point(*radius),
            Implicit::Quadric { a, .. } => {
                // r̂(u) = (uᵀAu)^{−1/2} = (‖d‖² / dᵀAd)^{1/2}
                let mut s = Interval::ZERO;
                for i in 0..D {
                    for j in 0..D {
                        s = s + d[i] * d[j] * a[i][j];
                    }
                }
                (n2 / s).sqrt()
            }
            Implicit::Superquadric { axes, semi, p, .. } => {
                // r̂(u) = (Σ (e_i·u/a_i)^p)^{−1/p}, homogeneous of degree −1 in u.
                let mut sum = Interval::ZERO;
                for i in 0..D {
                    let mut x = Interval::ZERO;
                    for k in 0..D {
                        x = x + d[k] * (Interval::point(axes[i][k]) / semi[i]);
                    }
                    sum = sum + x.powf(*p as f64);
                }
                // The exponent −1/p enclosed (binary64 cannot hold 1/12).
                let e = -(Interval::ONE / Interval::point(*p as f64));
                n2.sqrt() * sum.pow(e)
            }
            Implicit::Trig { cos, sin, .. } => {
                // Mean-value form in the polar angle: r̂(Θ) ⊂ r̂(θ_m) + r̂′(Θ)(Θ − θ_m), with
                // Θ the angles of the box (spanned by its corners when it misses the origin).
                let Some(theta) = Interval::polar_angle(d[0], d[1]) else {
                    return Interval::ENTIRE;
                };
                let series = |t: Interval, derivative: bool| {
                    let mut f = if derivative {
                        Interval::ZERO
                    } else {
                        Interval::point(cos[0])
                    };
                    for n in 1..cos.len() {
                        let nt = t * n as f64;
                        let (c, s) = (nt.cos(), nt.sin());
                        f = if derivative {
                            f + (s * -cos[n] + c * sin[n]) * n as f64
                        } else {
                            f + c * cos[n] + s * sin[n]
                        };
                    }
                    f
                };
                let m = Interval::point(theta.mid());
                let direct = series(theta, false);
                let mean_value = series(m, false) + series(theta, true) * (theta - m);
                direct.intersect(mean_value).unwrap_or(direct)
            }
            Implicit::Radial { radial, .. } => {
                let inv = n2.sqrt().recip();
                let u: [Interval; D] = std::array::from_fn(|i| d[i] * inv);
                radial.enclose(&u)
            }
        }
    }

    /// `r̂(u)` for a unit direction `u`: the distance from the centre to the boundary along `u`.
    pub fn radius(&self, u: &[f64; D]) -> f64 {
        match self {
            Implicit::Ball { radius, .. } => *radius,
            Implicit::Quadric { a, .. } => {
                let mut s = 0.0;
                for i in 0..D {
                    for j in 0..D {
                        s += u[i] * a[i][j] * u[j];
                    }
                }
                1.0 / s.sqrt()
            }
            Implicit::Superquadric { axes, semi, p, .. } => {
                let mut sum = 0.0;
                for i in 0..D {
                    let x: f64 = (0..D).map(|k| axes[i][k] * u[k]).sum::<f64>() / semi[i];
                    sum += x.powi(*p as i32);
                }
                sum.powf(-1.0 / *p as f64)
            }
            Implicit::Trig { cos, sin, .. } => trig_radius(u, cos, sin),
            Implicit::Radial { radial, .. } => radial.eval(u),
        }
    }
}

/// `r̂(θ(d))` for the planar offset `d` (only `d[0]`, `d[1]` are read), with derivatives:
/// the series and its θ-derivatives in plain arithmetic (`cos nθ + i sin nθ` by complex
/// powers of `d/|d|`), then the chain rule through `θ = atan2(d₁, d₀)`.
#[inline]
fn trig_radius<T: Scalar, const D: usize>(d: &[T; D], cos: &[f64], sin: &[f64]) -> T {
    let (x, y) = (d[0].re(), d[1].re());
    let r2 = x * x + y * y;
    let inv = 1.0 / r2.sqrt();
    let (ux, uy) = (x * inv, y * inv);
    let (mut cr, mut ci) = (1.0, 0.0); // cos nθ, sin nθ
    let mut f = cos[0];
    let mut f1 = 0.0;
    let mut f2 = 0.0;
    for n in 1..cos.len() {
        let nr = cr * ux - ci * uy;
        ci = cr * uy + ci * ux;
        cr = nr;
        let (a, b) = (cos[n], sin[n]);
        let nf = n as f64;
        f += a * cr + b * ci;
        f1 += nf * (b * cr - a * ci);
        f2 -= nf * nf * (a * cr + b * ci);
    }
    if T::ORDER == 0 {
        return T::cst(f);
    }
    // θ = atan2(y, x): ∇θ = (−y, x)/r², ∇²θ = [[2xy, y²−x²], [y²−x², −2xy]]/r⁴.
    let g = [-y / r2, x / r2];
    let r4 = r2 * r2;
    let h = [
        [2.0 * x * y / r4, (y * y - x * x) / r4],
        [(y * y - x * x) / r4, -2.0 * x * y / r4],
    ];
    let df = [f1 * g[0], f1 * g[1]];
    let d2f = [
        [
            f2 * g[0] * g[0] + f1 * h[0][0],
            f2 * g[0] * g[1] + f1 * h[0][1],
        ],
        [
            f2 * g[1] * g[0] + f1 * h[1][0],
            f2 * g[1] * g[1] + f1 * h[1][1],
        ],
    ];
    T::compose(&[d[0], d[1]], f, &df, &d2f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// `RadialFn::enclose` (direct evaluation ∩ mean-value form) holds the polynomial's
        /// value at random points of random boxes, for random degrees and coefficients (large
        /// ones included, whose cancellations the direct evaluation overestimates), and so does
        /// `radius_enclosure` along random directions of a direction box; the mean-value form is
        /// never wider than the direct one's hull for small boxes.
        #[test]
        fn radial_enclosures_hold_the_point_values(
            degree in 1usize..9,
            seed in proptest::collection::vec(-1.0f64..1.0, 81),
            scale in prop_oneof![0.1f64..1.0, 1.0f64..300.0],
            c in proptest::array::uniform3(-1.2f64..1.2),
            half in prop_oneof![1e-9f64..1e-4, 1e-4f64..0.6],
            t in proptest::collection::vec(0.0f64..=1.0, 12),
        ) {
            let n = RadialFn::<3>::basis(degree).len();
            let coeffs: Vec<f64> = (0..n).map(|i| seed[i % seed.len()] * scale).collect();
            let radial = RadialFn::<3>::new(degree, coeffs);
            let u: [Interval; 3] = std::array::from_fn(|i| Interval::new(c[i] - half, c[i] + half));
            let r = radial.enclose(&u);
            let direct = radial.eval_reference(&u);
            prop_assert!(r.lo >= direct.lo && r.hi <= direct.hi);
            for k in 0..4 {
                let v: [f64; 3] = std::array::from_fn(|i| u[i].lo + (u[i].hi - u[i].lo) * t[3 * k + i]);
                let pv = radial.eval(&v);
                // The point value is rounded too: allow its own rounding error.
                let tol = 1e-13 * (1.0 + radial.coeffs.iter().map(|x| x.abs()).sum::<f64>());
                prop_assert!(r.lo - tol <= pv && pv <= r.hi + tol, "{r:?} misses {pv} at {v:?}");
            }
            let imp = Implicit::Radial { center: [0.3, -0.2, 0.1], radial };
            let rr = imp.radius_enclosure(&u);
            let nv = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            if !u.iter().all(|x| x.contains(0.0)) && nv > 1e-3 {
                let dir: [f64; 3] = std::array::from_fn(|i| c[i] / nv);
                let pv = imp.radius(&dir);
                let tol = 1e-13 * (1.0 + scale * 81.0);
                prop_assert!(rr.lo - tol <= pv && pv <= rr.hi + tol, "{rr:?} misses {pv}");
            }
        }

        /// A 3-D superquadric's `r̂` (exponent −1/p enclosed, p = 12 as for rooms) along random
        /// directions of random direction boxes.
        #[test]
        fn superquadric_radius_enclosure_holds_the_point_values(
            c in proptest::array::uniform3(-1.0f64..1.0),
            half in 1e-6f64..0.3,
            semi in proptest::array::uniform3(0.2f64..3.0),
            p in prop_oneof![Just(2u32), Just(4), Just(6), Just(12)],
            t in proptest::array::uniform3(0.0f64..=1.0),
        ) {
            let imp = Implicit::Superquadric {
                center: [0.0; 3],
                axes: [[0.6, 0.8, 0.0], [-0.8, 0.6, 0.0], [0.0, 0.0, 1.0]],
                semi,
                p,
            };
            let u: [Interval; 3] = std::array::from_fn(|i| Interval::new(c[i] - half, c[i] + half));
            let v: [f64; 3] = std::array::from_fn(|i| u[i].lo + (u[i].hi - u[i].lo) * t[i]);
            let nv = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            prop_assume!(nv > 1e-3);
            let dir = v.map(|x| x / nv);
            let r = imp.radius_enclosure(&u);
            let pv = imp.radius(&dir);
            prop_assert!(r.lo - 1e-14 * pv <= pv && pv <= r.hi + 1e-14 * pv, "{r:?} misses {pv}");
        }
    }

    #[test]
    fn basis_sizes_match_fourier_and_harmonics() {
        for l in 1..8 {
            assert_eq!(RadialFn::<2>::basis(l).len(), 2 * l + 1);
            assert_eq!(RadialFn::<3>::basis(l).len(), (l + 1) * (l + 1));
        }
    }

    #[test]
    fn fast_radial_eval_matches_jet_products() {
        use crate::scalar::Jet2;
        let basis = RadialFn::<3>::basis(5);
        let coeffs: Vec<f64> = (0..basis.len())
            .map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.1)
            .collect();
        let r = RadialFn::new(5, coeffs);
        let q = [0.3, -0.7, 0.2];
        let u = Jet2::<3>::point(&q);
        let a = r.eval(&u);
        let b = r.eval_reference(&u);
        assert!((a.re - b.re).abs() < 1e-13);
        for j in 0..3 {
            assert!((a.grad[j] - b.grad[j]).abs() < 1e-12);
            for k in 0..3 {
                assert!((a.hess[j][k] - b.hess[j][k]).abs() < 1e-11, "{j}{k}");
            }
        }
        assert!((r.eval(&q) - b.re).abs() < 1e-13);
    }

    #[test]
    fn trig_form_is_the_same_function() {
        use crate::scalar::Jet2;
        let basis = RadialFn::<2>::basis(7);
        let coeffs: Vec<f64> = (0..basis.len())
            .map(|i| ((i * 13 % 7) as f64 - 3.0) * 0.05)
            .collect();
        let mut coeffs = coeffs;
        // make it positive: add 2 (u·u)^3 to the degree-6 part
        let radial = {
            let mut r = RadialFn::new(7, coeffs.clone());
            for (i, a) in r.exponents.iter().enumerate() {
                let (p, q) = (a[0] as u64, a[1] as u64);
                if p + q == 6 && p % 2 == 0 {
                    let binom = [1.0, 3.0, 3.0, 1.0][(p / 2) as usize];
                    coeffs[i] += 2.0 * binom;
                }
            }
            r.coeffs = coeffs;
            r
        };
        let slow = Implicit::Radial {
            center: [0.5, -1.0],
            radial,
        };
        let fast = slow.fast();
        assert!(matches!(fast, Implicit::Trig { .. }));
        for q in [[3.0, 1.0], [-2.0, 0.5], [0.5, 2.0], [0.4, -3.5]] {
            let a = slow.beta(&Jet2::<2>::point(&q));
            let b = fast.beta(&Jet2::<2>::point(&q));
            assert!((a.re - b.re).abs() < 1e-12, "{} {}", a.re, b.re);
            for j in 0..2 {
                assert!((a.grad[j] - b.grad[j]).abs() < 1e-11);
                for k in 0..2 {
                    assert!((a.hess[j][k] - b.hess[j][k]).abs() < 1e-10);
                }
            }
            let ia = slow.inv_radius_at(&Jet2::<2>::point(&q));
            let ib = fast.inv_radius_at(&Jet2::<2>::point(&q));
            assert!((ia.re - ib.re).abs() < 1e-12 && (ia.grad[0] - ib.grad[0]).abs() < 1e-11);
        }
    }

    #[test]
    fn quadric_and_ball_agree_on_circles() {
        let c = [1.0, -2.0];
        let ball = Implicit::Ball {
            center: c,
            radius: 2.0,
        };
        let quad = Implicit::Quadric {
            center: c,
            a: [[0.25, 0.0], [0.0, 0.25]],
        };
        for q in [[0.0, 0.0], [3.0, 1.0], [1.5, -2.5]] {
            assert!((ball.beta(&q) - quad.beta(&q)).abs() < 1e-14);
            assert!((ball.inv_radius_at(&q) - quad.inv_radius_at(&q)).abs() < 1e-14);
        }
    }
}

//! Implicit functions of star-shaped boundaries (see the module documentation of
//! [`crate::geometry`]).

use crate::interval::Interval;
use crate::scalar::{Scalar, vec};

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

/// Exact ranges of the powers `x^0 … x^n` of one interval variable, each enclosed with outward
/// rounding: odd powers are increasing, even ones are functions of `|x|`, so each range is
/// spanned by powers of the ends (thin chains of products).
fn power_ranges(x: Interval, n: usize, out: &mut [Interval]) {
    let (mut a, mut b) = (Interval::ONE, Interval::ONE);
    let (pa, pb) = (Interval::point(x.lo), Interval::point(x.hi));
    let straddles = x.lo < 0.0 && x.hi > 0.0;
    out[0] = Interval::ONE;
    for k in 1..=n {
        a = a * pa;
        b = b * pb;
        out[k] = if k % 2 == 1 {
            Interval::new(a.lo, b.hi)
        } else if straddles {
            Interval::new(0.0, a.hi.max(b.hi))
        } else {
            a.hull(b)
        };
    }
}

/// `k·x` for an exact `k > 0`, rounded outwards (cheaper than the general product).
#[inline]
fn times(x: Interval, k: f64) -> Interval {
    Interval::new((x.lo * k).next_down(), (x.hi * k).next_up())
}

/// A value, gradient and Hessian, enclosed.
type Derivs<const D: usize> = (Interval, [Interval; D], [[Interval; D]; D]);

impl<const D: usize> RadialFn<D> {
    /// The value, gradient and (when `hessian`; else zero) Hessian of the polynomial `r̂`,
    /// each enclosed over the box `u` of `R^D`. Every monomial's range is exact up to rounding
    /// (a product of ranges of powers of independent variables); the overestimate is only the
    /// sum's, which ignores cancellation between monomials.
    fn derivs(&self, u: &[Interval; D], hessian: bool) -> Derivs<D> {
        if D == 3 {
            let (v, g, h) = self.derivs3(&std::array::from_fn(|i| u[i]), hessian);
            return (
                v,
                std::array::from_fn(|i| g[i]),
                std::array::from_fn(|i| std::array::from_fn(|k| h[i][k])),
            );
        }
        self.derivs_generic(u, hessian)
    }

    /// [`RadialFn::derivs`] for any `D`, monomial by monomial.
    fn derivs_generic(&self, u: &[Interval; D], hessian: bool) -> Derivs<D> {
        let l = self.degree;
        let mut pw = [[Interval::ZERO; 34]; D];
        for i in 0..D {
            power_ranges(u[i], l, &mut pw[i]);
        }
        // The product of the powers of every variable but those in `skip`.
        let rest = |e: &[usize; D], skip: &[usize]| -> Interval {
            let mut r = Interval::ONE;
            for (j, &ej) in e.iter().enumerate() {
                if !skip.contains(&j) && ej > 0 {
                    r = r * pw[j][ej];
                }
            }
            r
        };
        let mut val = Interval::ZERO;
        let mut g = [Interval::ZERO; D];
        let mut h = [[Interval::ZERO; D]; D];
        for (a, &c) in self.exponents.iter().zip(&self.coeffs) {
            let e: [usize; D] = std::array::from_fn(|i| a[i] as usize);
            let c = Interval::point(c);
            val = val + c * rest(&e, &[]);
            for i in 0..D {
                if e[i] == 0 {
                    continue;
                }
                let ci = c * e[i] as f64;
                g[i] = g[i] + ci * pw[i][e[i] - 1] * rest(&e, &[i]);
                if !hessian {
                    continue;
                }
                if e[i] >= 2 {
                    let cii = ci * (e[i] - 1) as f64;
                    h[i][i] = h[i][i] + cii * pw[i][e[i] - 2] * rest(&e, &[i]);
                }
                for k in i + 1..D {
                    if e[k] > 0 {
                        let cik = ci * e[k] as f64;
                        h[i][k] =
                            h[i][k] + cik * pw[i][e[i] - 1] * pw[k][e[k] - 1] * rest(&e, &[i, k]);
                    }
                }
            }
        }
        for i in 0..D {
            for k in 0..i {
                h[i][k] = h[k][i];
            }
        }
        (val, g, h)
    }

    /// [`RadialFn::derivs`] in 3-D, nested by variable (`Σ_a u₀^a Σ_b u₁^b Σ_c c_abc u₂^c`, and
    /// likewise for each derivative): by subdistributivity `x(y + z) ⊆ xy + xz` no wider than
    /// the monomial sums, and several times cheaper (each coefficient is touched once, the
    /// partial sums shared by the derivatives).
    fn derivs3(&self, u: &[Interval; 3], hessian: bool) -> Derivs<3> {
        let l = self.degree;
        let mut pw = [[Interval::ZERO; 34]; 3];
        for i in 0..3 {
            power_ranges(u[i], l, &mut pw[i]);
        }
        let z = Interval::ZERO;
        // t[a][b][r] = Σ_c c_abc ∂^r(u₂^c) for r = 0, 1, 2.
        let mut t = [[[z; 3]; 33]; 33];
        for (e, &c) in self.exponents.iter().zip(&self.coeffs) {
            let (a, b, k) = (e[0] as usize, e[1] as usize, e[2] as usize);
            let c = Interval::point(c);
            let cell = &mut t[a][b];
            cell[0] = cell[0] + c * pw[2][k];
            if k >= 1 {
                cell[1] = cell[1] + times(c * pw[2][k - 1], k as f64);
            }
            if hessian && k >= 2 {
                cell[2] = cell[2] + times(c * pw[2][k - 2], (k * (k - 1)) as f64);
            }
        }
        // r[a][q] = Σ_b (u₁^b, b u₁^{b−1}, b(b−1) u₁^{b−2}) × t[a][b][·]: the six partial sums
        // q = (0: t₀), (1: ∂₁ t₀), (2: t₁), (3: ∂₁₁ t₀), (4: t₂), (5: ∂₁ t₁).
        let mut val = z;
        let mut g = [z; 3];
        let mut h = [[z; 3]; 3];
        for a in 0..=l {
            let mut r = [z; 6];
            for b in 0..=l - a {
                let cell = t[a][b];
                r[0] = r[0] + pw[1][b] * cell[0];
                r[2] = r[2] + pw[1][b] * cell[1];
                if b >= 1 {
                    let d1 = times(pw[1][b - 1], b as f64);
                    r[1] = r[1] + d1 * cell[0];
                    if hessian {
                        r[5] = r[5] + d1 * cell[1];
                    }
                }
                if hessian {
                    r[4] = r[4] + pw[1][b] * cell[2];
                    if b >= 2 {
                        r[3] = r[3] + times(pw[1][b - 2], (b * (b - 1)) as f64) * cell[0];
                    }
                }
            }
            let p0 = pw[0][a];
            val = val + p0 * r[0];
            g[1] = g[1] + p0 * r[1];
            g[2] = g[2] + p0 * r[2];
            if a >= 1 {
                let d1 = times(pw[0][a - 1], a as f64);
                g[0] = g[0] + d1 * r[0];
                if hessian {
                    h[0][1] = h[0][1] + d1 * r[1];
                    h[0][2] = h[0][2] + d1 * r[2];
                }
            }
            if hessian {
                h[1][1] = h[1][1] + p0 * r[3];
                h[2][2] = h[2][2] + p0 * r[4];
                h[1][2] = h[1][2] + p0 * r[5];
                if a >= 2 {
                    h[0][0] = h[0][0] + times(pw[0][a - 2], (a * (a - 1)) as f64) * r[0];
                }
            }
        }
        h[1][0] = h[0][1];
        h[2][0] = h[0][2];
        h[2][1] = h[1][2];
        (val, g, h)
    }

    /// `r̂` enclosed over the directions `d/‖d‖` of the offsets `d` in the box `d` (the whole
    /// line when the box holds 0): the direct evaluation over the box of directions
    /// `U = d/‖d‖` (in interval arithmetic), intersected with a second-order Taylor form of
    /// the direction's radius `G(d) = r̂(d/‖d‖)` about the box's midpoint `m`,
    /// `G(d) ∈ G(m) + ∇G(m)·(d − m) + ½ (d − m)ᵀ ∇²G(X)(d − m)` (Taylor's theorem with the
    /// Lagrange remainder on the segment from `m` to `d`, inside the convex box `X`, where `G`
    /// is smooth: `0 ∉ X`).
    ///
    /// `G` is constant along rays, so the Taylor form sees only the variation of `r̂` over the
    /// directions. A polynomial evaluated over a box `U` of `R^D` also sees its variation off
    /// the unit sphere, twenty to thirty times larger for a fit of degree 12: on the bundled
    /// `spatial` world, boxes 0.01 wide give `r̂` over `U` to ±0.2 at best (the exact range),
    /// the Taylor form to ±0.007 (the directions' true range ±0.003).
    ///
    /// With `u = d/n`, `n = ‖d‖`: `∂u_a/∂d_i = (δ_ai − u_a u_i)/n`,
    /// `∂²u_a/∂d_i∂d_j = (3u_a u_i u_j − δ_ai u_j − δ_aj u_i − δ_ij u_a)/n²`, and
    /// `∇²G = Jᵀ ∇²r̂(u) J + Σ_a ∂_a r̂(u) ∇²u_a`, each factor enclosed over `X`.
    pub fn enclose_directions(&self, x: &[Interval; D]) -> Interval {
        match self.direction_forms(x) {
            // Both hold the range; an empty intersection cannot happen in exact arithmetic.
            Some((direct, taylor)) => direct.intersect(taylor).unwrap_or(direct),
            None => Interval::ENTIRE,
        }
    }

    /// The two enclosures [`RadialFn::enclose_directions`] intersects, `(direct, Taylor)`;
    /// `None` when the box holds 0.
    fn direction_forms(&self, x: &[Interval; D]) -> Option<(Interval, Interval)> {
        let n2 = vec::norm2(x);
        // (Degrees above 32 are not fitted; the power tables stop there.)
        if !(n2.lo > 0.0) || self.degree > 32 {
            return None;
        }
        let n = n2.sqrt();
        let inv = n.recip();
        let u: [Interval; D] = std::array::from_fn(|i| x[i] * inv);
        let (direct, gp, hp) = self.derivs(&u, true);
        // At the midpoint: G(m) and ∇G(m) = (∇r̂ − u (u·∇r̂))/‖m‖, u = m/‖m‖ (thin intervals).
        let m: [f64; D] = std::array::from_fn(|i| x[i].mid());
        let mi = m.map(Interval::point);
        let nm = vec::norm2(&mi).sqrt();
        let um: [Interval; D] = std::array::from_fn(|i| mi[i] / nm);
        let (gm, dm, _) = self.derivs(&um, false);
        let mut radial = Interval::ZERO;
        for a in 0..D {
            radial = radial + um[a] * dm[a];
        }
        let hx: [Interval; D] = std::array::from_fn(|i| x[i] - m[i]);
        let mut taylor = gm;
        for i in 0..D {
            taylor = taylor + (dm[i] - um[i] * radial) / nm * hx[i];
        }
        // ∇²G over X.
        let n2i = inv.sqr();
        let jac = |a: usize, i: usize| -> Interval {
            let d = if a == i {
                Interval::ONE
            } else {
                Interval::ZERO
            };
            (d - u[a] * u[i]) * inv
        };
        let j: [[Interval; D]; D] = std::array::from_fn(|a| std::array::from_fn(|i| jac(a, i)));
        let mut quad = Interval::ZERO;
        for i in 0..D {
            for k in i..D {
                let mut hik = Interval::ZERO;
                for a in 0..D {
                    for b in 0..D {
                        hik = hik + hp[a][b] * j[a][i] * j[b][k];
                    }
                    // ∂²u_a/∂d_i∂d_k
                    let mut s = u[a] * u[i] * u[k] * 3.0;
                    if a == i {
                        s = s - u[k];
                    }
                    if a == k {
                        s = s - u[i];
                    }
                    if i == k {
                        s = s - u[a];
                    }
                    hik = hik + gp[a] * s * n2i;
                }
                let hh = if i == k {
                    hx[i].sqr()
                } else {
                    hx[i] * hx[k] * 2.0
                };
                quad = quad + hik * hh;
            }
        }
        taylor = taylor + quad * 0.5;
        Some((direct, taylor))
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
            Implicit::Radial { radial, .. } => radial.enclose_directions(d),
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
        /// `RadialFn::enclose_directions` (direct evaluation ∩ second-order Taylor form in the
        /// offsets) holds `r̂` along the directions of random points of random boxes (small
        /// and large, near the unit sphere or far from it), for random degrees and
        /// coefficients (large ones included, whose cancellations the direct evaluation
        /// overestimates); `radius_enclosure` of a fitted 3-D shape is the same enclosure.
        #[test]
        fn radial_enclosures_hold_the_point_values(
            degree in 1usize..13,
            seed in proptest::collection::vec(-1.0f64..1.0, 97),
            scale in prop_oneof![0.1f64..1.0, 1.0f64..300.0],
            c in proptest::array::uniform3(-3.0f64..3.0),
            half in prop_oneof![1e-9f64..1e-4, 1e-4f64..0.05, 0.05f64..0.8],
            t in proptest::collection::vec(0.0f64..=1.0, 12),
        ) {
            let n = RadialFn::<3>::basis(degree).len();
            let coeffs: Vec<f64> = (0..n).map(|i| seed[i % seed.len()] * scale + 0.5).collect();
            let radial = RadialFn::<3>::new(degree, coeffs);
            let x: [Interval; 3] = std::array::from_fn(|i| Interval::new(c[i] - half, c[i] + half));
            let r = radial.enclose_directions(&x);
            if x.iter().all(|v| v.contains(0.0)) {
                prop_assert_eq!(r, Interval::ENTIRE);
                return Ok(());
            }
            // The point value is rounded too: allow its own rounding error.
            let tol = 1e-13 * (1.0 + radial.coeffs.iter().map(|x| x.abs()).sum::<f64>());
            for k in 0..4 {
                let v: [f64; 3] = std::array::from_fn(|i| x[i].lo + (x[i].hi - x[i].lo) * t[3 * k + i]);
                let nv = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if !(nv > 0.0) {
                    continue;
                }
                let pv = radial.eval(&v.map(|a| a / nv));
                prop_assert!(r.lo - tol <= pv && pv <= r.hi + tol, "{r:?} misses {pv} at {v:?}");
            }
            // Each of the two forms holds the values on its own (the intersection cannot hide
            // a wrong one), and the 3-D nested derivatives hold the point jets.
            let (direct, taylor) = radial.direction_forms(&x).unwrap();
            let u0: [Interval; 3] = std::array::from_fn(|i| Interval::new(c[i] - half, c[i] + half));
            let (v3, g3, h3) = radial.derivs(&u0, true);
            for k in 0..4 {
                let v: [f64; 3] = std::array::from_fn(|i| x[i].lo + (x[i].hi - x[i].lo) * t[3 * k + i]);
                let nv = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if nv > 0.0 {
                    let pv = radial.eval(&v.map(|a| a / nv));
                    prop_assert!(direct.lo - tol <= pv && pv <= direct.hi + tol, "direct {direct:?} misses {pv}");
                    prop_assert!(taylor.lo - tol <= pv && pv <= taylor.hi + tol, "Taylor {taylor:?} misses {pv}");
                }
                let j = radial.eval(&crate::scalar::Jet2::<3>::point(&v));
                let tol2 = tol * 1e3;
                prop_assert!(v3.lo - tol <= j.re && j.re <= v3.hi + tol);
                for a in 0..3 {
                    prop_assert!(g3[a].lo - tol2 <= j.grad[a] && j.grad[a] <= g3[a].hi + tol2, "grad {a}");
                    for b in 0..3 {
                        prop_assert!(h3[a][b].lo - tol2 <= j.hess[a][b] && j.hess[a][b] <= h3[a][b].hi + tol2, "hess {a}{b}");
                    }
                }
            }
            // The generic derivatives (any D) agree with the nested 3-D ones: both hold the
            // point values, so they overlap.
            // At the corners the linear part of the Taylor form is at its extremes and only a
            // correct remainder holds the value.
            for corner in 0..8 {
                let v: [f64; 3] = std::array::from_fn(|i| if corner >> i & 1 == 1 { x[i].hi } else { x[i].lo });
                let nv = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                let pv = radial.eval(&v.map(|a| a / nv));
                prop_assert!(taylor.lo - tol <= pv && pv <= taylor.hi + tol, "Taylor {taylor:?} misses {pv} at corner {v:?}");
            }
            let (vg, gg, hg) = radial.derivs_generic(&u0, true);
            prop_assert!(vg.intersect(v3).is_some());
            for a in 0..3 {
                prop_assert!(gg[a].intersect(g3[a]).is_some());
                for b in 0..3 {
                    prop_assert!(hg[a][b].intersect(h3[a][b]).is_some());
                }
            }
            let imp = Implicit::Radial { center: [0.3, -0.2, 0.1], radial };
            prop_assert_eq!(imp.radius_enclosure(&x), r);
        }

        /// The same in the plane, through the generic (any `D`) derivatives.
        #[test]
        fn planar_radial_enclosures_hold_the_point_values(
            degree in 1usize..16,
            seed in proptest::collection::vec(-1.0f64..1.0, 33),
            c in proptest::array::uniform2(-3.0f64..3.0),
            half in prop_oneof![1e-6f64..0.05, 0.05f64..0.8],
            t in proptest::collection::vec(0.0f64..=1.0, 8),
        ) {
            let n = RadialFn::<2>::basis(degree).len();
            let coeffs: Vec<f64> = (0..n).map(|i| seed[i % seed.len()] * 3.0 + 0.5).collect();
            let radial = RadialFn::<2>::new(degree, coeffs);
            let x: [Interval; 2] = std::array::from_fn(|i| Interval::new(c[i] - half, c[i] + half));
            let Some((direct, taylor)) = radial.direction_forms(&x) else {
                prop_assert!(x.iter().all(|v| v.contains(0.0)) || vec::norm2(&x).lo <= 0.0);
                return Ok(());
            };
            let tol = 1e-13 * (1.0 + radial.coeffs.iter().map(|x| x.abs()).sum::<f64>());
            for k in 0..4 {
                let v: [f64; 2] = std::array::from_fn(|i| x[i].lo + (x[i].hi - x[i].lo) * t[2 * k + i]);
                let nv = v[0].hypot(v[1]);
                let pv = radial.eval(&v.map(|a| a / nv));
                prop_assert!(direct.lo - tol <= pv && pv <= direct.hi + tol);
                prop_assert!(taylor.lo - tol <= pv && pv <= taylor.hi + tol, "{taylor:?} misses {pv}");
            }
            for corner in 0..4 {
                let v: [f64; 2] = std::array::from_fn(|i| if corner >> i & 1 == 1 { x[i].hi } else { x[i].lo });
                let nv = v[0].hypot(v[1]);
                let pv = radial.eval(&v.map(|a| a / nv));
                prop_assert!(taylor.lo - tol <= pv && pv <= taylor.hi + tol, "{taylor:?} misses {pv} at {v:?}");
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

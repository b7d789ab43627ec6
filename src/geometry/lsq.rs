//! Weighted least squares for radial fits, and Lawson's iteration towards the minimax fit.
//!
//! Two representations of the same function space (see [`RadialFn`]):
//! - 3-D: the monomial basis itself, column-scaled, by the normal equations;
//! - 2-D: the Fourier basis `1, cos kθ, sin kθ (k ≤ L)`, whose weighted normal matrix is
//!   assembled from the weighted sums `Σ w_i cos pθ_i`, `Σ w_i sin pθ_i` (`p ≤ 2L`) by the
//!   product formulas, in `O(nL + L²)` instead of `O(nL²)`; the result is converted exactly to
//!   monomials (`cos kθ + i sin kθ = (u_x + i u_y)^k`, lifted to degree `L − 1` or `L` by
//!   powers of `u_x² + u_y² = 1`).
//!
//! Plain loops on flat slices: this is the hot part of loading a world and must stay quick in
//! unoptimised builds too.

// `!(a > b)` is deliberate: a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::RadialFn;
use crate::linalg::{nan_max, nan_min};

/// A design for one degree `L`, in the basis that suits the dimension.
pub(crate) enum Design {
    Monomial(Monomial),
    Fourier(Fourier),
}

impl Design {
    /// The design of degree `l` at the unit directions `dirs`.
    pub(crate) fn new<const D: usize>(dirs: &[[f64; D]], l: usize) -> Self {
        if D == 2 {
            Design::Fourier(Fourier::new(dirs, l))
        } else {
            Design::Monomial(Monomial::new(dirs, l))
        }
    }

    fn solve(&self, r: &[f64], w: &[f64]) -> Option<Vec<f64>> {
        match self {
            Design::Monomial(d) => d.solve(r, w),
            Design::Fourier(d) => d.solve(r, w),
        }
    }

    fn residual(&self, x: &[f64], r: &[f64]) -> Vec<f64> {
        match self {
            Design::Monomial(d) => d.residual(x, r),
            Design::Fourier(d) => d.residual(x, r),
        }
    }

    /// The radial function of the coefficients `x`.
    pub(crate) fn radial<const D: usize>(&self, x: &[f64]) -> RadialFn<D> {
        match self {
            Design::Monomial(d) => RadialFn::new(
                d.l,
                x.iter().zip(&d.col_scale).map(|(v, s)| v * s).collect(),
            ),
            Design::Fourier(d) => fourier_to_monomials(d.l, x),
        }
    }

    /// Least squares, then `iters` steps of Lawson's reweighting (`w_i ← w_i |e_i|`) towards
    /// the minimax fit, which minimises the spread of the error and so the looseness of the
    /// inflated envelope. Returns the coefficients with the smallest spread and their
    /// largest absolute error.
    pub(crate) fn fit(&self, r: &[f64], iters: usize) -> Option<(Vec<f64>, f64)> {
        let n = r.len();
        let mut w = vec![1.0 / n as f64; n];
        let mut best: Option<(Vec<f64>, f64, f64)> = None;
        for _ in 0..=iters {
            let x = self.solve(r, &w)?;
            let e = self.residual(&x, r);
            let lo = e.iter().cloned().fold(f64::INFINITY, nan_min);
            let hi = e.iter().cloned().fold(f64::NEG_INFINITY, nan_max);
            if best.as_ref().is_none_or(|b| hi - lo < b.1) {
                best = Some((x, hi - lo, nan_max(hi, -lo)));
            }
            let mut total = 0.0;
            for (wi, ei) in w.iter_mut().zip(&e) {
                *wi *= ei.abs();
                total += *wi;
            }
            if !(total > 0.0) {
                break;
            }
            for wi in w.iter_mut() {
                *wi = (*wi / total).max(1e-14 / n as f64);
            }
        }
        best.map(|(x, _, amax)| (x, amax))
    }
}

/// Solve `N x = rhs` for the symmetric positive definite `N` given by its upper triangle
/// (row-major `m × m`), after adding a ridge of `1e-13` of its mean diagonal.
fn cholesky_solve(mut nm: Vec<f64>, rhs: Vec<f64>, m: usize) -> Option<Vec<f64>> {
    let trace: f64 = (0..m).map(|k| nm[k * m + k]).sum();
    let ridge = 1e-13 * trace / m as f64;
    for k in 0..m {
        nm[k * m + k] += ridge;
    }
    for j in 0..m {
        let mut d = nm[j * m + j];
        for k in 0..j {
            d -= nm[k * m + j] * nm[k * m + j];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        nm[j * m + j] = d;
        for c in j + 1..m {
            let mut s = nm[j * m + c];
            for k in 0..j {
                s -= nm[k * m + j] * nm[k * m + c];
            }
            nm[j * m + c] = s / d;
        }
    }
    let mut y = rhs;
    for j in 0..m {
        let mut s = y[j];
        for k in 0..j {
            s -= nm[k * m + j] * y[k];
        }
        y[j] = s / nm[j * m + j];
    }
    for j in (0..m).rev() {
        let mut s = y[j];
        for k in j + 1..m {
            s -= nm[j * m + k] * y[k];
        }
        y[j] = s / nm[j * m + j];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// The monomials of degree `L − 1` and `L` at the directions (row-major `n × m`), columns
/// scaled to unit norm.
pub(crate) struct Monomial {
    l: usize,
    m: usize,
    a: Vec<f64>,
    col_scale: Vec<f64>,
}

impl Monomial {
    fn new<const D: usize>(dirs: &[[f64; D]], l: usize) -> Self {
        let proto = RadialFn::<D>::new(l, vec![0.0; RadialFn::<D>::basis(l).len()]);
        let m = proto.exponents.len();
        let mut a = Vec::with_capacity(dirs.len() * m);
        for u in dirs {
            a.extend(proto.basis_values(u));
        }
        let mut col_scale = vec![0.0; m];
        for row in a.chunks_exact(m) {
            for (s, v) in col_scale.iter_mut().zip(row) {
                *s += v * v;
            }
        }
        for s in col_scale.iter_mut() {
            *s = if *s > 0.0 { 1.0 / s.sqrt() } else { 1.0 };
        }
        for row in a.chunks_exact_mut(m) {
            for (v, s) in row.iter_mut().zip(&col_scale) {
                *v *= s;
            }
        }
        Monomial { l, m, a, col_scale }
    }

    fn solve(&self, r: &[f64], w: &[f64]) -> Option<Vec<f64>> {
        let m = self.m;
        let mut nm = vec![0.0; m * m];
        let mut rhs = vec![0.0; m];
        // `while` on slices: iterators and ranges are not inlined in unoptimised builds,
        // and this loop is most of the cost of a 3-D fit
        let a: &[f64] = &self.a;
        let nms: &mut [f64] = &mut nm;
        let mut i = 0;
        while i < w.len() {
            let row = &a[i * m..(i + 1) * m];
            let wi = w[i];
            let ri = r[i];
            let mut j = 0;
            while j < m {
                let v = wi * row[j];
                rhs[j] += v * ri;
                let dst = &mut nms[j * m..(j + 1) * m];
                let mut k = j;
                while k < m {
                    dst[k] += v * row[k];
                    k += 1;
                }
                j += 1;
            }
            i += 1;
        }
        cholesky_solve(nm, rhs, m)
    }

    fn residual(&self, x: &[f64], r: &[f64]) -> Vec<f64> {
        let m = self.m;
        (0..r.len())
            .map(|i| {
                let row = &self.a[i * m..(i + 1) * m];
                let mut s = -r[i];
                for k in 0..m {
                    s += row[k] * x[k];
                }
                s
            })
            .collect()
    }
}

/// Fourier design: coefficients `[a_0, a_1, b_1, …, a_L, b_L]` of
/// `a_0 + Σ a_k cos kθ + b_k sin kθ`; tables of `cos pθ_i`, `sin pθ_i` for `p ≤ 2L`.
pub(crate) struct Fourier {
    l: usize,
    cs: Vec<f64>,
    sn: Vec<f64>,
}

impl Fourier {
    fn new<const D: usize>(dirs: &[[f64; D]], l: usize) -> Self {
        let p = 2 * l + 1;
        let mut cs = Vec::with_capacity(dirs.len() * p);
        let mut sn = Vec::with_capacity(dirs.len() * p);
        for u in dirs {
            let t = u[1].atan2(u[0]);
            for k in 0..p {
                let (s, c) = (k as f64 * t).sin_cos();
                cs.push(c);
                sn.push(s);
            }
        }
        Fourier { l, cs, sn }
    }

    fn solve(&self, r: &[f64], w: &[f64]) -> Option<Vec<f64>> {
        let l = self.l;
        let p = 2 * l + 1;
        let m = 2 * l + 1;
        // weighted moments C_q, S_q (q ≤ 2L) and the right-hand side
        let mut cq = vec![0.0; p];
        let mut sq = vec![0.0; p];
        let mut rc = vec![0.0; l + 1];
        let mut rs = vec![0.0; l + 1];
        for (i, (&wi, &ri)) in w.iter().zip(r).enumerate() {
            let (c, s) = (&self.cs[i * p..(i + 1) * p], &self.sn[i * p..(i + 1) * p]);
            for q in 0..p {
                cq[q] += wi * c[q];
                sq[q] += wi * s[q];
            }
            for k in 0..=l {
                rc[k] += wi * ri * c[k];
                rs[k] += wi * ri * s[k];
            }
        }
        // index of cos k: 0 for k = 0, 2k − 1; of sin k: 2k
        let ci = |k: usize| if k == 0 { 0 } else { 2 * k - 1 };
        let si = |k: usize| 2 * k;
        let mut nm = vec![0.0; m * m];
        let mut set = |a: usize, b: usize, v: f64| {
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            nm[a * m + b] = v;
        };
        for j in 0..=l {
            for k in j..=l {
                let (dif, sum) = (k - j, j + k);
                // cos j cos k, sin j sin k, cos j sin k, sin j cos k
                set(ci(j), ci(k), 0.5 * (cq[dif] + cq[sum]));
                if j > 0 {
                    set(si(j), si(k), 0.5 * (cq[dif] - cq[sum]));
                    // sin j cos k = ½[sin(j+k) + sin(j−k)] = ½[S_sum − S_dif]
                    set(si(j), ci(k), 0.5 * (sq[sum] - sq[dif]));
                }
                if k > 0 {
                    // cos j sin k = ½[sin(k+j) + sin(k−j)] = ½[S_sum + S_dif]
                    set(ci(j), si(k), 0.5 * (sq[sum] + sq[dif]));
                }
            }
        }
        let mut rhs = vec![0.0; m];
        for k in 0..=l {
            rhs[ci(k)] = rc[k];
            if k > 0 {
                rhs[si(k)] = rs[k];
            }
        }
        cholesky_solve(nm, rhs, m)
    }

    fn residual(&self, x: &[f64], r: &[f64]) -> Vec<f64> {
        let p = 2 * self.l + 1;
        r.iter()
            .enumerate()
            .map(|(i, ri)| {
                let (c, s) = (&self.cs[i * p..(i + 1) * p], &self.sn[i * p..(i + 1) * p]);
                let mut v = x[0];
                for k in 1..=self.l {
                    v += x[2 * k - 1] * c[k] + x[2 * k] * s[k];
                }
                v - ri
            })
            .collect()
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The Fourier series `[a_0, a_1, b_1, …]` of degree `l` as a [`RadialFn`] on the circle.
pub(crate) fn fourier_to_monomials<const D: usize>(l: usize, x: &[f64]) -> RadialFn<D> {
    let mut out = RadialFn::<D>::new(l, vec![0.0; RadialFn::<D>::basis(l).len()]);
    for k in 0..=l {
        // Re and Im of (x + iy)^k, homogeneous of degree k, indexed by the power of x
        let mut re = vec![0.0; k + 1];
        let mut im = vec![0.0; k + 1];
        for j in 0..=k {
            let c = binomial(k, j);
            let sign = if (j / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if j % 2 == 0 {
                re[k - j] += sign * c;
            } else {
                im[k - j] += sign * c;
            }
        }
        let (ak, bk) = if k == 0 {
            (x[0], 0.0)
        } else {
            (x[2 * k - 1], x[2 * k])
        };
        let mut poly: Vec<f64> = re.iter().zip(&im).map(|(r, i)| ak * r + bk * i).collect();
        // lift to degree d (L or L − 1, the one with the parity of k) by (x² + y²)
        let d = if (l - k).is_multiple_of(2) { l } else { l - 1 };
        let mut deg = k;
        while deg < d {
            let mut next = vec![0.0; deg + 3];
            for (a, v) in poly.iter().enumerate() {
                next[a + 2] += v; // x² · x^a y^(deg−a)
                next[a] += v; // y² · x^a y^(deg−a)
            }
            poly = next;
            deg += 2;
        }
        for (a, v) in poly.iter().enumerate() {
            let alpha: [u8; D] =
                std::array::from_fn(|i| if i == 0 { a as u8 } else { (d - a) as u8 });
            if let Some(idx) = out.exponents.iter().position(|e| *e == alpha) {
                out.coeffs[idx] += v;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourier_conversion_is_exact() {
        let l = 7;
        let x: Vec<f64> = (0..2 * l + 1)
            .map(|i| ((i * 7 + 3) % 11) as f64 / 11.0 - 0.4)
            .collect();
        let f = fourier_to_monomials::<2>(l, &x);
        for i in 0..50 {
            let t = i as f64 * 0.137;
            let mut want = x[0];
            for k in 1..=l {
                want += x[2 * k - 1] * (k as f64 * t).cos() + x[2 * k] * (k as f64 * t).sin();
            }
            assert!((f.eval(&[t.cos(), t.sin()]) - want).abs() < 1e-12);
        }
    }

    #[test]
    fn fourier_and_monomial_least_squares_agree() {
        let dirs: Vec<[f64; 2]> = (0..100)
            .map(|i| {
                let t = i as f64 * 0.0711 + 0.02 * (i as f64).sin();
                [t.cos(), t.sin()]
            })
            .collect();
        let r: Vec<f64> = dirs
            .iter()
            .map(|u| 1.0 + 0.3 * u[0].abs() + 0.1 * u[1])
            .collect();
        let w: Vec<f64> = (0..100).map(|i| 1.0 + (i % 3) as f64).collect();
        let f = Fourier::new(&dirs, 5);
        let m = Monomial::new(&dirs, 5);
        let xf = f.solve(&r, &w).unwrap();
        let xm = m.solve(&r, &w).unwrap();
        let (ef, em) = (f.residual(&xf, &r), m.residual(&xm, &r));
        for (a, b) in ef.iter().zip(&em) {
            assert!((a - b).abs() < 1e-8, "{a} vs {b}");
        }
    }
}

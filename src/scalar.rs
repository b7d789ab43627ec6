//! Scalars that carry their own derivatives.
//!
//! Every smooth function in natmo (obstacle functions β_i, the purging map h_λ, the
//! navigation functions themselves) is written once, generically over [`Scalar`], and
//! evaluated with one of three scalar types:
//!
//! - `f64`: the value only;
//! - [`Jet1<D>`]: the value and the exact gradient with respect to `D` seeded variables;
//! - [`Jet2<D>`]: the value, gradient and Hessian.
//!
//! This is forward-mode automatic differentiation: each arithmetic operation applies the
//! chain rule exactly, so the derivatives are analytic (no finite differences, no step
//! size). Property tests compare them against central differences anyway.
//!
//! ```
//! use natmo::scalar::{Jet2, Scalar};
//! // f(x, y) = x² y + exp(y)
//! let x = Jet2::<2>::variable(1.5, 0);
//! let y = Jet2::<2>::variable(-0.5, 1);
//! let f = x * x * y + y.exp();
//! assert!((f.grad[0] - 2.0 * 1.5 * -0.5).abs() < 1e-15);
//! assert!((f.hess[0][1] - 2.0 * 1.5).abs() < 1e-15);
//! ```

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number, possibly carrying derivatives. See the module documentation.
pub trait Scalar:
    Copy
    + Debug
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (all derivatives zero). `NaN` (a function's value outside its domain) gives
    /// NaN, or the whole line for intervals, as the value, and derivatives that say nothing:
    /// the whole line for interval jets ([`Base::NAN_DERIVATIVE`]).
    fn cst(v: f64) -> Self;
    /// The value, dropping the derivatives.
    fn re(self) -> f64;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm; the value must be positive for finite derivatives.
    fn ln(self) -> Self;
    /// Square root; the value must be positive for finite derivatives.
    fn sqrt(self) -> Self;
    /// `self^p` for a real exponent; the value must be positive unless `p` is a
    /// non-negative integer.
    fn powf(self, p: f64) -> Self;
    /// `1/self`.
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
    /// `self²` (for intervals tighter than `self * self`, whose factors are independent).
    fn sqr(self) -> Self {
        self * self
    }
    /// The constant `v²`: `v * v` rounded for plain numbers, an enclosure of the exact square
    /// for intervals (so a world's `ρ²` is the exact one in a proof).
    fn square_of(v: f64) -> Self {
        Self::cst(v * v)
    }
    /// The logistic function `1/(1+e^{-x})`, evaluated without overflow.
    fn logistic(self) -> Self {
        let x = self.re();
        let s = logistic(x);
        // d/dx σ = σ(1-σ), d²/dx² σ = σ(1-σ)(1-2σ)
        self.chain(s, s * (1.0 - s), s * (1.0 - s) * (1.0 - 2.0 * s))
    }
    /// `ln(1 + e^x)`, evaluated without overflow.
    fn softplus(self) -> Self {
        let x = self.re();
        let s = logistic(x);
        self.chain(softplus(x), s, s * (1.0 - s))
    }
    /// Apply a scalar function given its value `f`, first derivative `d1` and second
    /// derivative `d2` at `self.re()`.
    fn chain(self, f: f64, d1: f64, d2: f64) -> Self;
    /// How many orders of derivatives the type carries (0, 1 or 2): functions may skip
    /// computing what will be dropped.
    const ORDER: u8;
    /// Apply a function `f: R^N → R` to `inner`, given its value `f`, gradient `df` and
    /// Hessian `d2f` at the values of `inner` (the multivariate chain rule).
    fn compose<const N: usize>(
        inner: &[Self; N],
        f: f64,
        df: &[f64; N],
        d2f: &[[f64; N]; N],
    ) -> Self;
}

/// `1/(1+e^{-x})` without overflow.
#[inline]
pub fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// `ln(1+e^x)` without overflow.
#[inline]
pub fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// `ln(e^a + e^b)` without overflow; `-inf` arguments are allowed.
#[inline]
pub fn log_add_exp(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    hi + (lo - hi).exp().ln_1p()
}

impl Scalar for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    #[inline]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline]
    fn logistic(self) -> Self {
        logistic(self)
    }
    #[inline]
    fn softplus(self) -> Self {
        softplus(self)
    }
    #[inline]
    fn chain(self, f: f64, _d1: f64, _d2: f64) -> Self {
        f
    }
    const ORDER: u8 = 0;
    #[inline]
    fn compose<const N: usize>(
        _inner: &[Self; N],
        f: f64,
        _df: &[f64; N],
        _d2f: &[[f64; N]; N],
    ) -> Self {
        f
    }
}

/// The number type a jet's value and derivatives are made of: `f64` at a point, or an
/// [`Interval`](crate::interval::Interval) for enclosures over a box. Jets are written once
/// over `Base`, so the product rule, quotient rule and chain rule are the same code for both.
pub trait Base:
    Copy
    + Debug
    + Send
    + Sync
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The derivatives of a NaN constant ([`Scalar::cst`]`(NaN)`, the value of a function
    /// outside its domain): the whole line for an interval, which must enclose anything; 0 for
    /// `f64`, whose NaN value already marks the jet (callers read derivatives only where the
    /// value is a number, and a zero slope keeps a sampled descent inert there).
    const NAN_DERIVATIVE: Self;
    /// The exact number `v`.
    fn from_f64(v: f64) -> Self;
    /// A number that [`Scalar::chain`] or [`Scalar::compose`] computed at the value's
    /// representative point only: itself for `f64`, the whole line for an interval (it says
    /// nothing about the rest of a box).
    fn uncertain(v: f64) -> Self;
    /// A representative plain number (the value itself, or an interval's midpoint).
    fn mid(self) -> f64;
    /// `e^x`.
    fn exp(self) -> Self;
    /// `ln x`.
    fn ln(self) -> Self;
    /// `√x`.
    fn sqrt(self) -> Self;
    /// `x^p`.
    fn powf(self, p: f64) -> Self;
    /// `x^(p − s)` for the exact real exponent `p − s` (an interval encloses it where binary64
    /// cannot hold it; `f64` rounds it).
    fn pow_minus(self, p: f64, s: f64) -> Self;
    /// `x²`.
    fn sqr(self) -> Self;
    /// `1/(1+e^{-x})`.
    fn logistic(self) -> Self;
    /// `ln(1+e^x)`.
    fn softplus(self) -> Self;
}

impl Base for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAN_DERIVATIVE: Self = 0.0;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn uncertain(v: f64) -> Self {
        v
    }
    #[inline]
    fn mid(self) -> f64 {
        self
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    #[inline]
    fn pow_minus(self, p: f64, s: f64) -> Self {
        f64::powf(self, p - s)
    }
    #[inline]
    fn sqr(self) -> Self {
        self * self
    }
    #[inline]
    fn logistic(self) -> Self {
        logistic(self)
    }
    #[inline]
    fn softplus(self) -> Self {
        softplus(self)
    }
}

/// A value with its gradient with respect to `D` variables, in numbers of type `B` (plain
/// `f64` unless said).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet1<const D: usize, B = f64> {
    /// The value.
    pub re: B,
    /// ∂/∂x_j of the value.
    pub grad: [B; D],
}

impl<const D: usize> Jet1<D> {
    /// The `i`-th coordinate variable at value `v` (gradient `e_i`).
    #[inline]
    pub fn variable(v: f64, i: usize) -> Self {
        Self::seeded(v, i)
    }
    /// The point `q` as a vector of seeded variables.
    #[inline]
    pub fn point(q: &[f64; D]) -> [Self; D] {
        std::array::from_fn(|i| Self::variable(q[i], i))
    }
}

impl<const D: usize, B: Base> Jet1<D, B> {
    /// The value of a function outside its domain ([`Scalar::cst`]`(NaN)`): the value
    /// `B::from_f64(NaN)` (NaN, or the whole line for an interval) and every derivative
    /// [`Base::NAN_DERIVATIVE`].
    #[inline]
    pub fn undefined() -> Self {
        Jet1 {
            re: B::from_f64(f64::NAN),
            grad: [B::NAN_DERIVATIVE; D],
        }
    }
    /// The constant `v` (all derivatives zero).
    #[inline]
    pub fn constant(v: B) -> Self {
        Jet1 {
            re: v,
            grad: [B::ZERO; D],
        }
    }
    /// The `i`-th coordinate variable with value `v` (gradient `e_i`).
    #[inline]
    pub fn seeded(v: B, i: usize) -> Self {
        let mut grad = [B::ZERO; D];
        grad[i] = B::ONE;
        Jet1 { re: v, grad }
    }
    /// The box or point `q` as a vector of seeded variables.
    #[inline]
    pub fn seeded_point(q: &[B; D]) -> [Self; D] {
        std::array::from_fn(|i| Self::seeded(q[i], i))
    }
    /// Multiply the value and every derivative by `c`.
    #[inline]
    fn scale(mut self, c: B) -> Self {
        self.re = self.re * c;
        for g in &mut self.grad {
            *g = *g * c;
        }
        self
    }
    /// `g ∘ self` for a scalar function `g` with value `f` and derivative `d1` at the value
    /// (the second derivative is not needed at first order).
    #[inline]
    pub fn lift(mut self, f: B, d1: B, _d2: B) -> Self {
        self.re = f;
        for g in &mut self.grad {
            *g = d1 * *g;
        }
        self
    }
    /// `g(inner)` for `g: R^N → R` with value `f` and gradient `df` at the values of `inner`.
    #[inline]
    pub fn compose_with<const N: usize>(
        inner: &[Self; N],
        f: B,
        df: &[B; N],
        _d2f: &[[B; N]; N],
    ) -> Self {
        let mut grad = [B::ZERO; D];
        for (x, d) in inner.iter().zip(df) {
            for j in 0..D {
                grad[j] = grad[j] + *d * x.grad[j];
            }
        }
        Jet1 { re: f, grad }
    }
}

/// A value with its gradient and Hessian with respect to `D` variables, in numbers of type
/// `B` (plain `f64` unless said).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet2<const D: usize, B = f64> {
    /// The value.
    pub re: B,
    /// ∂/∂x_j of the value.
    pub grad: [B; D],
    /// ∂²/∂x_j∂x_k of the value (symmetric).
    pub hess: [[B; D]; D],
}

impl<const D: usize> Jet2<D> {
    /// The `i`-th coordinate variable at value `v` (gradient `e_i`, Hessian 0).
    #[inline]
    pub fn variable(v: f64, i: usize) -> Self {
        Self::seeded(v, i)
    }
    /// The point `q` as a vector of seeded variables.
    #[inline]
    pub fn point(q: &[f64; D]) -> [Self; D] {
        std::array::from_fn(|i| Self::variable(q[i], i))
    }
}

impl<const D: usize, B: Base> Jet2<D, B> {
    /// The value of a function outside its domain (NaN): as [`Jet1::undefined`], with the
    /// Hessian [`Base::NAN_DERIVATIVE`]-filled too.
    #[inline]
    pub fn undefined() -> Self {
        Jet2 {
            re: B::from_f64(f64::NAN),
            grad: [B::NAN_DERIVATIVE; D],
            hess: [[B::NAN_DERIVATIVE; D]; D],
        }
    }
    /// The constant `v` (all derivatives zero).
    #[inline]
    pub fn constant(v: B) -> Self {
        Jet2 {
            re: v,
            grad: [B::ZERO; D],
            hess: [[B::ZERO; D]; D],
        }
    }
    /// The `i`-th coordinate variable with value `v` (gradient `e_i`, Hessian 0).
    #[inline]
    pub fn seeded(v: B, i: usize) -> Self {
        let mut grad = [B::ZERO; D];
        grad[i] = B::ONE;
        Jet2 {
            re: v,
            grad,
            hess: [[B::ZERO; D]; D],
        }
    }
    /// The box or point `q` as a vector of seeded variables.
    #[inline]
    pub fn seeded_point(q: &[B; D]) -> [Self; D] {
        std::array::from_fn(|i| Self::seeded(q[i], i))
    }
    /// Multiply the value and every derivative by `c`.
    #[inline]
    fn scale(mut self, c: B) -> Self {
        self.re = self.re * c;
        for j in 0..D {
            self.grad[j] = self.grad[j] * c;
            for k in 0..D {
                self.hess[j][k] = self.hess[j][k] * c;
            }
        }
        self
    }
    /// `g ∘ self` for a scalar function `g` with value `f`, first derivative `d1` and second
    /// derivative `d2` at the value.
    #[inline]
    pub fn lift(self, f: B, d1: B, d2: B) -> Self {
        let mut out = Jet2 {
            re: f,
            grad: [B::ZERO; D],
            hess: [[B::ZERO; D]; D],
        };
        for j in 0..D {
            out.grad[j] = d1 * self.grad[j];
            for k in 0..D {
                out.hess[j][k] = d1 * self.hess[j][k] + d2 * self.grad[j] * self.grad[k];
            }
        }
        out
    }
    /// `g(inner)` for `g: R^N → R` with value `f`, gradient `df` and Hessian `d2f` at the
    /// values of `inner` (the multivariate chain rule).
    #[inline]
    pub fn compose_with<const N: usize>(
        inner: &[Self; N],
        f: B,
        df: &[B; N],
        d2f: &[[B; N]; N],
    ) -> Self {
        let mut out = Jet2 {
            re: f,
            grad: [B::ZERO; D],
            hess: [[B::ZERO; D]; D],
        };
        for a in 0..N {
            let x = &inner[a];
            for j in 0..D {
                out.grad[j] = out.grad[j] + df[a] * x.grad[j];
                for k in 0..D {
                    out.hess[j][k] = out.hess[j][k] + df[a] * x.hess[j][k];
                }
            }
            for b in 0..N {
                let c = d2f[a][b];
                if c == B::ZERO {
                    continue;
                }
                let y = &inner[b];
                for j in 0..D {
                    for k in 0..D {
                        out.hess[j][k] = out.hess[j][k] + c * x.grad[j] * y.grad[k];
                    }
                }
            }
        }
        out
    }
}

macro_rules! jet_ops {
    ($t:ident) => {
        impl<const D: usize, B: Base> Add<f64> for $t<D, B> {
            type Output = Self;
            #[inline]
            fn add(mut self, rhs: f64) -> Self {
                self.re = self.re + rhs;
                self
            }
        }
        impl<const D: usize, B: Base> Sub<f64> for $t<D, B> {
            type Output = Self;
            #[inline]
            fn sub(mut self, rhs: f64) -> Self {
                self.re = self.re - rhs;
                self
            }
        }
        impl<const D: usize, B: Base> Mul<f64> for $t<D, B> {
            type Output = Self;
            #[inline]
            fn mul(self, rhs: f64) -> Self {
                self.scale(B::from_f64(rhs))
            }
        }
        impl<const D: usize, B: Base> Div<f64> for $t<D, B> {
            type Output = Self;
            #[inline]
            fn div(self, rhs: f64) -> Self {
                // The derivatives scale by 1/rhs; the value is the plain quotient, so a jet's
                // value is bit-for-bit what the same expression gives on f64.
                let re = self.re / rhs;
                let mut out = self.scale(B::ONE / rhs);
                out.re = re;
                out
            }
        }
        impl<const D: usize, B: Base> Div for $t<D, B> {
            type Output = Self;
            #[inline]
            #[allow(clippy::suspicious_arithmetic_impl)]
            fn div(self, rhs: Self) -> Self {
                // Quotient rule through the reciprocal; the value is the plain quotient (see
                // `Div<f64>`).
                let re = self.re / rhs.re;
                let mut out = self * rhs.recip();
                out.re = re;
                out
            }
        }
        impl<const D: usize, B: Base> Sub for $t<D, B> {
            type Output = Self;
            #[inline]
            fn sub(self, rhs: Self) -> Self {
                self + (-rhs)
            }
        }
        impl<const D: usize, B: Base> Neg for $t<D, B> {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                self.scale(-B::ONE)
            }
        }
        impl<const D: usize, B: Base> Scalar for $t<D, B> {
            #[inline]
            fn cst(v: f64) -> Self {
                if v.is_nan() {
                    return Self::undefined();
                }
                Self::constant(B::from_f64(v))
            }
            #[inline]
            fn re(self) -> f64 {
                self.re.mid()
            }
            #[inline]
            fn square_of(v: f64) -> Self {
                if v.is_nan() {
                    return Self::undefined();
                }
                Self::constant(B::from_f64(v).sqr())
            }
            #[inline]
            fn exp(self) -> Self {
                let e = self.re.exp();
                self.lift(e, e, e)
            }
            #[inline]
            fn ln(self) -> Self {
                let r = B::ONE / self.re;
                self.lift(self.re.ln(), r, -r * r)
            }
            #[inline]
            fn sqrt(self) -> Self {
                let s = self.re.sqrt();
                self.lift(s, (B::ONE / s) * 0.5, -(B::ONE / (s * self.re)) * 0.25)
            }
            #[inline]
            fn powf(self, p: f64) -> Self {
                // The exponents p − 1, p − 2 and the factor p(p − 1) are exact reals: enclosed,
                // not rounded, when `B` is an interval (the same numbers as before for `f64`).
                let f = self.re.powf(p);
                let d1 = self.re.pow_minus(p, 1.0) * p;
                let d2 = if Self::ORDER >= 2 {
                    let pb = B::from_f64(p);
                    self.re.pow_minus(p, 2.0) * (pb * (pb - 1.0))
                } else {
                    B::ZERO
                };
                self.lift(f, d1, d2)
            }
            #[inline]
            fn recip(self) -> Self {
                let r = B::ONE / self.re;
                self.lift(r, -r * r, r * r * r * 2.0)
            }
            #[inline]
            fn sqr(self) -> Self {
                self.lift(self.re.sqr(), self.re * 2.0, B::from_f64(2.0))
            }
            #[inline]
            fn logistic(self) -> Self {
                let s = self.re.logistic();
                let d1 = s * (-s + 1.0);
                self.lift(s, d1, d1 * (-(s * 2.0) + 1.0))
            }
            #[inline]
            fn softplus(self) -> Self {
                let s = self.re.logistic();
                self.lift(self.re.softplus(), s, s * (-s + 1.0))
            }
            #[inline]
            fn chain(self, f: f64, d1: f64, d2: f64) -> Self {
                self.lift(B::uncertain(f), B::uncertain(d1), B::uncertain(d2))
            }
            const ORDER: u8 = jet_order!($t);
            #[inline]
            fn compose<const N: usize>(
                inner: &[Self; N],
                f: f64,
                df: &[f64; N],
                d2f: &[[f64; N]; N],
            ) -> Self {
                Self::compose_with(
                    inner,
                    B::uncertain(f),
                    &df.map(B::uncertain),
                    &d2f.map(|r| r.map(B::uncertain)),
                )
            }
        }
    };
}

macro_rules! jet_order {
    (Jet1) => {
        1
    };
    (Jet2) => {
        2
    };
}

jet_ops!(Jet1);
jet_ops!(Jet2);

impl<const D: usize, B: Base> Add for Jet1<D, B> {
    type Output = Self;
    #[inline]
    fn add(mut self, rhs: Self) -> Self {
        self.re = self.re + rhs.re;
        for j in 0..D {
            self.grad[j] = self.grad[j] + rhs.grad[j];
        }
        self
    }
}

impl<const D: usize, B: Base> Mul for Jet1<D, B> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut grad = [B::ZERO; D];
        for (j, g) in grad.iter_mut().enumerate() {
            *g = self.grad[j] * rhs.re + self.re * rhs.grad[j];
        }
        Jet1 {
            re: self.re * rhs.re,
            grad,
        }
    }
}

impl<const D: usize, B: Base> Add for Jet2<D, B> {
    type Output = Self;
    #[inline]
    fn add(mut self, rhs: Self) -> Self {
        self.re = self.re + rhs.re;
        for j in 0..D {
            self.grad[j] = self.grad[j] + rhs.grad[j];
            for k in 0..D {
                self.hess[j][k] = self.hess[j][k] + rhs.hess[j][k];
            }
        }
        self
    }
}

impl<const D: usize, B: Base> Mul for Jet2<D, B> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut out = Jet2 {
            re: self.re * rhs.re,
            grad: [B::ZERO; D],
            hess: [[B::ZERO; D]; D],
        };
        for j in 0..D {
            out.grad[j] = self.grad[j] * rhs.re + self.re * rhs.grad[j];
            for k in 0..D {
                out.hess[j][k] = self.hess[j][k] * rhs.re
                    + self.re * rhs.hess[j][k]
                    + self.grad[j] * rhs.grad[k]
                    + self.grad[k] * rhs.grad[j];
            }
        }
        out
    }
}

/// Vector helpers on `[T; D]` points.
pub mod vec {
    use super::Scalar;

    /// `a - b` with `b` constant.
    #[inline]
    pub fn sub_c<T: Scalar, const D: usize>(a: &[T; D], b: &[f64; D]) -> [T; D] {
        std::array::from_fn(|i| a[i] - b[i])
    }

    /// `‖a‖²`.
    #[inline]
    pub fn norm2<T: Scalar, const D: usize>(a: &[T; D]) -> T {
        let mut s = a[0].sqr();
        for x in a.iter().skip(1) {
            s = s + x.sqr();
        }
        s
    }

    /// The values of a point of scalars.
    #[inline]
    pub fn re<T: Scalar, const D: usize>(a: &[T; D]) -> [f64; D] {
        std::array::from_fn(|i| a[i].re())
    }

    /// `‖a − b‖` for plain points.
    pub use crate::linalg::dist;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<T: Scalar>(x: T, y: T) -> T {
        (x * y + x.exp()).ln() + (x * x + y * y + 1.0).sqrt() / (y + 3.0) + (x - y).logistic()
            - (x * 2.0).softplus()
            + (y * y + 0.5).powf(1.7)
    }

    #[test]
    fn jets_match_central_differences() {
        let (x0, y0) = (0.7, -0.4);
        let j = f(Jet2::<2>::variable(x0, 0), Jet2::<2>::variable(y0, 1));
        let j1 = f(Jet1::<2>::variable(x0, 0), Jet1::<2>::variable(y0, 1));
        let h = 1e-5;
        let fx = (f(x0 + h, y0) - f(x0 - h, y0)) / (2.0 * h);
        let fy = (f(x0, y0 + h) - f(x0, y0 - h)) / (2.0 * h);
        assert!((j.re - f(x0, y0)).abs() < 1e-14);
        assert!((j.grad[0] - fx).abs() < 1e-8, "{} {}", j.grad[0], fx);
        assert!((j.grad[1] - fy).abs() < 1e-8);
        assert_eq!(j1.grad, j.grad);
        let h2 = 1e-4;
        let fxy = (f(x0 + h2, y0 + h2) - f(x0 + h2, y0 - h2) - f(x0 - h2, y0 + h2)
            + f(x0 - h2, y0 - h2))
            / (4.0 * h2 * h2);
        let fxx = (f(x0 + h2, y0) - 2.0 * f(x0, y0) + f(x0 - h2, y0)) / (h2 * h2);
        assert!(
            (j.hess[0][1] - fxy).abs() < 1e-5,
            "{} {}",
            j.hess[0][1],
            fxy
        );
        assert!((j.hess[1][0] - fxy).abs() < 1e-5);
        assert!((j.hess[0][0] - fxx).abs() < 1e-5);
    }

    #[test]
    fn compose_is_the_chain_rule() {
        // f(a, b) = a² b composed with a = x + y², b = x y, against direct jets.
        let x = Jet2::<2>::variable(0.3, 0);
        let y = Jet2::<2>::variable(-1.2, 1);
        let a = x + y * y;
        let b = x * y;
        let direct = a * a * b;
        let (av, bv) = (a.re, b.re);
        let c = Jet2::compose(
            &[a, b],
            av * av * bv,
            &[2.0 * av * bv, av * av],
            &[[2.0 * bv, 2.0 * av], [2.0 * av, 0.0]],
        );
        assert!((c.re - direct.re).abs() < 1e-15);
        for j in 0..2 {
            assert!((c.grad[j] - direct.grad[j]).abs() < 1e-14);
            for k in 0..2 {
                assert!((c.hess[j][k] - direct.hess[j][k]).abs() < 1e-13);
            }
        }
        let c1 = Jet1::compose(
            &[Jet1::<2>::variable(1.0, 0), Jet1::variable(2.0, 1)],
            5.0,
            &[1.0, 3.0],
            &[[0.0; 2]; 2],
        );
        assert_eq!(c1.grad, [1.0, 3.0]);
    }

    #[test]
    fn jet_values_equal_plain_values() {
        // Division must not round differently from f64: a value computed through jets is the
        // value computed on plain numbers.
        for (x0, y0) in [(0.7, -0.4), (3.1, 0.3), (-1.7, 2.9), (1e-3, 7.0)] {
            let plain = f(x0, y0);
            let j1 = f(Jet1::<2>::variable(x0, 0), Jet1::<2>::variable(y0, 1));
            let j2 = f(Jet2::<2>::variable(x0, 0), Jet2::<2>::variable(y0, 1));
            assert_eq!(j1.re.to_bits(), plain.to_bits());
            assert_eq!(j2.re.to_bits(), plain.to_bits());
            assert_eq!((Jet1::<2>::variable(x0, 0) / 3.0).re, x0 / 3.0);
        }
    }

    #[test]
    fn stable_special_functions() {
        assert_eq!(logistic(-1000.0), 0.0);
        assert_eq!(logistic(1000.0), 1.0);
        assert!((softplus(1000.0) - 1000.0).abs() < 1e-12);
        assert!(softplus(-1000.0) >= 0.0);
        assert_eq!(log_add_exp(f64::NEG_INFINITY, 2.0), 2.0);
        assert!((log_add_exp(1.0, 1.0) - (1.0 + 2f64.ln())).abs() < 1e-15);
    }
}

//! Interval arithmetic with outward rounding: enclosures of a function's value, gradient and
//! Hessian over a whole box, for the proved certificate ([`crate::certify::prove`]).
//!
//! An [`Interval`] `[lo, hi]` stands for every real number between its ends. Each operation
//! returns an interval that contains the exact result of the operation applied to every pair
//! of numbers in its arguments (the *inclusion property*); the ends are rounded outwards so
//! that floating-point rounding never makes an enclosure too small:
//!
//! - `+ − × ÷` and `sqrt` are correctly rounded in IEEE 754 (within half an ulp of the exact
//!   result), so moving each end one ulp outwards (`next_down`/`next_up`) encloses it;
//! - `exp`, `ln` and `powf` come from the platform's libm, which is not correctly rounded; glibc
//!   documents errors below one ulp for all three on x86-64 (its `libm-test-ulps`), and natmo
//!   moves each end [`LIBM_ULPS`] = 2 ulps outwards, twice that bound. This is the one
//!   assumption the enclosures rest on besides IEEE arithmetic (`docs/theory.md`, "The proved
//!   certificate").
//!
//! Division by an interval that contains 0 gives the whole line, and so do NaN results: an
//! enclosure may be useless, never wrong. A function undefined on part of an interval (`ln`
//! of an interval reaching below 0) is enclosed over the part where it is defined.
//!
//! [`Interval`] implements [`Base`], so [`Jet1`](crate::scalar::Jet1) and
//! [`Jet2`](crate::scalar::Jet2) carry interval values, gradients and Hessians: the same
//! generic code that evaluates `φ` and its derivatives at a point encloses them over a box.
//! As a plain [`Scalar`], an interval's [`Scalar::chain`] and [`Scalar::compose`] (which take
//! derivatives computed at one point) return the whole line, so code built on them proves
//! nothing until it is written with interval-aware functions.
//!
//! ```
//! use natmo::interval::Interval;
//! use natmo::scalar::{Jet2, Scalar};
//! // f(x, y) = x² + x y over the box [1, 2] × [−1, 0]
//! let x = Jet2::<2, Interval>::seeded(Interval::new(1.0, 2.0), 0);
//! let y = Jet2::<2, Interval>::seeded(Interval::new(-1.0, 0.0), 1);
//! let f = x.sqr() + x * y;
//! assert!(f.re.contains(1.0 * 1.0 + 1.0 * -0.5) && f.re.contains(4.0));
//! // ∂f/∂x = 2x + y ∈ [1, 4]: positive over the whole box, so no critical point in it.
//! assert!(f.grad[0].lo > 0.0);
//! ```

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::scalar::{Base, Scalar};

/// How many ulps `exp`, `ln` and `powf` results are widened by (see the module docs).
pub const LIBM_ULPS: u32 = 2;

/// A closed interval `[lo, hi]` of reals (`lo ≤ hi`; the ends may be infinite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

#[inline]
fn down(x: f64, ulps: u32) -> f64 {
    let mut y = x;
    for _ in 0..ulps {
        y = y.next_down();
    }
    y
}

#[inline]
fn up(x: f64, ulps: u32) -> f64 {
    let mut y = x;
    for _ in 0..ulps {
        y = y.next_up();
    }
    y
}

/// `x·y` with `0·∞ = 0` (the limit the interval product needs).
#[inline]
fn mul0(x: f64, y: f64) -> f64 {
    if x == 0.0 || y == 0.0 { 0.0 } else { x * y }
}

impl Interval {
    /// The whole real line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    /// `[0, 0]`.
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };
    /// `[1, 1]`.
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };

    /// `[lo, hi]`; NaN ends or `lo > hi` give the whole line (an enclosure of anything).
    #[inline]
    pub fn new(lo: f64, hi: f64) -> Self {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            Self::ENTIRE
        } else {
            Interval { lo, hi }
        }
    }

    /// The single number `x` (NaN gives the whole line).
    #[inline]
    pub fn point(x: f64) -> Self {
        Self::new(x, x)
    }

    /// `[lo, hi]` with each end moved `ulps` outwards.
    #[inline]
    fn out(lo: f64, hi: f64, ulps: u32) -> Self {
        Self::new(down(lo, ulps), up(hi, ulps))
    }

    /// Whether `x` lies in the interval.
    #[inline]
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether every number of `other` lies in the interior of `self`.
    #[inline]
    pub fn interior_contains(self, other: Interval) -> bool {
        self.lo < other.lo && other.hi < self.hi
    }

    /// `hi − lo` (rounded up).
    #[inline]
    pub fn width(self) -> f64 {
        up(self.hi - self.lo, 1)
    }

    /// The midpoint (a finite number inside the interval, 0 for the whole line).
    #[inline]
    pub fn mid(self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let m = 0.5 * self.lo + 0.5 * self.hi;
                m.clamp(self.lo, self.hi)
            }
            (true, false) => self.lo.max(0.0),
            (false, true) => self.hi.min(0.0),
            (false, false) => 0.0,
        }
    }

    /// `max(|lo|, |hi|)`: the largest magnitude in the interval.
    #[inline]
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The intersection, `None` when empty.
    #[inline]
    pub fn intersect(self, other: Interval) -> Option<Interval> {
        let (lo, hi) = (self.lo.max(other.lo), self.hi.min(other.hi));
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// The smallest interval holding both.
    #[inline]
    pub fn hull(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// `x²` over the interval: tighter than `x · x`, which treats the factors as independent.
    #[inline]
    pub fn sqr(self) -> Self {
        let (a, b) = (self.lo.abs(), self.hi.abs());
        let (lo, hi) = if self.lo >= 0.0 || self.hi <= 0.0 {
            (a.min(b), a.max(b))
        } else {
            (0.0, a.max(b))
        };
        let r = Self::out(lo * lo, hi * hi, 1);
        Interval {
            lo: r.lo.max(0.0),
            hi: r.hi,
        }
    }

    /// `e^x`.
    #[inline]
    pub fn exp(self) -> Self {
        let r = Self::out(self.lo.exp(), self.hi.exp(), LIBM_ULPS);
        Interval {
            lo: r.lo.max(0.0),
            hi: r.hi,
        }
    }

    /// `ln x` over the positive part of the interval (the whole line if it has none).
    #[inline]
    pub fn ln(self) -> Self {
        if !(self.hi > 0.0) {
            return Self::ENTIRE;
        }
        let lo = if self.lo > 0.0 {
            down(self.lo.ln(), LIBM_ULPS)
        } else {
            f64::NEG_INFINITY
        };
        Self::new(lo, up(self.hi.ln(), LIBM_ULPS))
    }

    /// `√x` over the non-negative part of the interval (the whole line if it has none).
    #[inline]
    pub fn sqrt(self) -> Self {
        if self.hi < 0.0 {
            return Self::ENTIRE;
        }
        let lo = self.lo.max(0.0).sqrt();
        Self::new(down(lo, 1).max(0.0), up(self.hi.sqrt(), 1))
    }

    /// `x^p`: over the non-negative part of the interval for a fractional `p`, everywhere for
    /// an integer `p` (the whole line when a negative `p` meets 0).
    pub fn powf(self, p: f64) -> Self {
        if p == 0.0 {
            return Self::ONE;
        }
        if p == 1.0 {
            return self;
        }
        if p == 2.0 {
            return self.sqr();
        }
        let integer = p.fract() == 0.0 && p.abs() < 9.007_199_254_740_992e15;
        let x = if integer {
            self
        } else if self.hi < 0.0 {
            return Self::ENTIRE;
        } else {
            Interval {
                lo: self.lo.max(0.0),
                hi: self.hi,
            }
        };
        let odd = integer && (p % 2.0).abs() == 1.0;
        let crosses_zero = x.lo < 0.0 && x.hi > 0.0;
        if p < 0.0 && x.contains(0.0) {
            return Self::ENTIRE;
        }
        let (lo, hi) = if x.lo >= 0.0 {
            // x ≥ 0: increasing for p > 0, decreasing for p < 0.
            if p > 0.0 {
                (x.lo.powf(p), x.hi.powf(p))
            } else {
                (x.hi.powf(p), x.lo.powf(p))
            }
        } else if odd {
            // Odd integer powers are monotone on each side of 0: increasing for p > 0; for
            // p < 0 (so 0 ∉ x) decreasing.
            if p > 0.0 {
                (x.lo.powf(p), x.hi.powf(p))
            } else {
                (x.hi.powf(p), x.lo.powf(p))
            }
        } else {
            // Even integer powers are functions of |x|.
            let m = if crosses_zero {
                0.0
            } else {
                x.lo.abs().min(x.hi.abs())
            };
            let big = x.mag();
            if p > 0.0 {
                (m.powf(p), big.powf(p))
            } else {
                (big.powf(p), m.powf(p))
            }
        };
        let r = Self::out(lo, hi, LIBM_ULPS);
        if !odd && (x.lo >= 0.0 || integer) {
            Interval {
                lo: r.lo.max(0.0),
                hi: r.hi,
            }
        } else {
            r
        }
    }

    /// `1/x` (the whole line when 0 lies in the interval).
    #[inline]
    pub fn recip(self) -> Self {
        Self::ONE / self
    }

    /// `cos x`: the ends' values, widened by [`LIBM_ULPS`], and ±1 wherever an extremum
    /// `kπ` may lie in the interval (decided with a margin, so an extremum is never missed).
    pub fn cos(self) -> Self {
        self.trig(0.0, f64::cos)
    }

    /// `sin x`, as [`Interval::cos`] with the extrema at `π/2 + kπ`.
    pub fn sin(self) -> Self {
        self.trig(std::f64::consts::FRAC_PI_2, f64::sin)
    }

    /// A cosine-like function `f` with maxima at `shift + 2kπ` and minima at
    /// `shift + π + 2kπ`.
    fn trig(self, shift: f64, f: fn(f64) -> f64) -> Self {
        use std::f64::consts::{PI, TAU};
        if !(self.lo.is_finite() && self.hi.is_finite()) || self.hi - self.lo >= TAU {
            return Interval::new(-1.0, 1.0);
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = down(a.min(b), LIBM_ULPS);
        let mut hi = up(a.max(b), LIBM_ULPS);
        // Extremum positions relative to the interval, with a margin for π's rounding.
        let margin = 1e-9;
        let hit = |centre: f64| {
            let k0 = ((self.lo - centre) / TAU - margin).ceil();
            let k1 = ((self.hi - centre) / TAU + margin).floor();
            k0 <= k1
        };
        if hit(shift) {
            hi = 1.0;
        }
        if hit(shift + PI) {
            lo = -1.0;
        }
        Interval::new(lo.max(-1.0), hi.min(1.0))
    }
}

impl Add for Interval {
    type Output = Self;
    #[inline]
    fn add(self, rhs: Self) -> Self {
        Self::out(self.lo + rhs.lo, self.hi + rhs.hi, 1)
    }
}

impl Sub for Interval {
    type Output = Self;
    #[inline]
    fn sub(self, rhs: Self) -> Self {
        Self::out(self.lo - rhs.hi, self.hi - rhs.lo, 1)
    }
}

impl Neg for Interval {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Mul for Interval {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let p = [
            mul0(self.lo, rhs.lo),
            mul0(self.lo, rhs.hi),
            mul0(self.hi, rhs.lo),
            mul0(self.hi, rhs.hi),
        ];
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self::out(lo, hi, 1)
    }
}

impl Div for Interval {
    type Output = Self;
    #[inline]
    fn div(self, rhs: Self) -> Self {
        if rhs.lo <= 0.0 && rhs.hi >= 0.0 {
            return Self::ENTIRE;
        }
        let q = [
            self.lo / rhs.lo,
            self.lo / rhs.hi,
            self.hi / rhs.lo,
            self.hi / rhs.hi,
        ];
        if q.iter().any(|v| v.is_nan()) {
            return Self::ENTIRE;
        }
        let lo = q.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self::out(lo, hi, 1)
    }
}

macro_rules! with_f64 {
    ($tr:ident, $f:ident) => {
        impl $tr<f64> for Interval {
            type Output = Self;
            #[inline]
            fn $f(self, rhs: f64) -> Self {
                self.$f(Interval::point(rhs))
            }
        }
    };
}
with_f64!(Add, add);
with_f64!(Sub, sub);
with_f64!(Mul, mul);
with_f64!(Div, div);

impl Base for Interval {
    const ZERO: Self = Interval::ZERO;
    const ONE: Self = Interval::ONE;
    #[inline]
    fn from_f64(v: f64) -> Self {
        Interval::point(v)
    }
    #[inline]
    fn uncertain(_v: f64) -> Self {
        // A value computed at one point says nothing about the rest of a box.
        Interval::ENTIRE
    }
    #[inline]
    fn mid(self) -> f64 {
        Interval::mid(self)
    }
    #[inline]
    fn exp(self) -> Self {
        Interval::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        Interval::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        Interval::sqrt(self)
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        Interval::powf(self, p)
    }
    #[inline]
    fn sqr(self) -> Self {
        Interval::sqr(self)
    }
    #[inline]
    fn logistic(self) -> Self {
        // Increasing: 1/(1 + e^{−x}) at the ends, each through interval operations.
        let at = |x: f64| Interval::ONE / (Interval::point(-x).exp() + 1.0);
        let r = at(self.lo).hull(at(self.hi));
        Interval {
            lo: r.lo.max(0.0),
            hi: r.hi.min(1.0),
        }
    }
    #[inline]
    fn softplus(self) -> Self {
        // Increasing: ln(1 + e^x) = max(x, 0) + ln(1 + e^{−|x|}) at the ends.
        let at = |x: f64| Interval::point(-x.abs()).exp().add(1.0).ln() + x.max(0.0);
        let r = at(self.lo).hull(at(self.hi));
        Interval {
            lo: r.lo.max(0.0),
            hi: r.hi,
        }
    }
}

impl Scalar for Interval {
    #[inline]
    fn cst(v: f64) -> Self {
        Interval::point(v)
    }
    #[inline]
    fn re(self) -> f64 {
        Interval::mid(self)
    }
    #[inline]
    fn square_of(v: f64) -> Self {
        Interval::point(v).sqr()
    }
    #[inline]
    fn exp(self) -> Self {
        Interval::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        Interval::ln(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        Interval::sqrt(self)
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        Interval::powf(self, p)
    }
    #[inline]
    fn recip(self) -> Self {
        Interval::recip(self)
    }
    #[inline]
    fn sqr(self) -> Self {
        Interval::sqr(self)
    }
    #[inline]
    fn logistic(self) -> Self {
        Base::logistic(self)
    }
    #[inline]
    fn softplus(self) -> Self {
        Base::softplus(self)
    }
    #[inline]
    fn chain(self, _f: f64, _d1: f64, _d2: f64) -> Self {
        Interval::ENTIRE
    }
    const ORDER: u8 = 0;
    #[inline]
    fn compose<const N: usize>(
        _inner: &[Self; N],
        _f: f64,
        _df: &[f64; N],
        _d2f: &[[f64; N]; N],
    ) -> Self {
        Interval::ENTIRE
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn iv() -> impl Strategy<Value = Interval> {
        (-50.0f64..50.0, 0.0f64..20.0).prop_map(|(a, w)| Interval::new(a, a + w))
    }

    fn inside(x: Interval, t: f64) -> f64 {
        x.lo + (x.hi - x.lo) * t
    }

    proptest! {
        #[test]
        fn arithmetic_encloses_point_results(
            a in iv(), b in iv(), s in 0.0f64..=1.0, t in 0.0f64..=1.0
        ) {
            let (x, y) = (inside(a, s), inside(b, t));
            prop_assert!((a + b).contains(x + y));
            prop_assert!((a - b).contains(x - y));
            prop_assert!((a * b).contains(x * y));
            prop_assert!(a.sqr().contains(x * x));
            prop_assert!((-a).contains(-x));
            if !b.contains(0.0) {
                prop_assert!((a / b).contains(x / y));
            }
            prop_assert!((a * 0.3).contains(x * 0.3));
        }

        #[test]
        fn elementary_functions_enclose_point_results(
            a in iv(), s in 0.0f64..=1.0, p in -4.0f64..4.0, n in -3i32..=5
        ) {
            let x = inside(a, s);
            prop_assert!((a * 0.1).exp().contains((x * 0.1).exp()));
            if x > 0.0 {
                prop_assert!(a.ln().contains(x.ln()));
                prop_assert!(a.sqrt().contains(x.sqrt()));
                prop_assert!(a.powf(p).contains(x.powf(p)), "{a:?}^{p} at {x}");
            }
            if !(n < 0 && a.contains(0.0)) {
                prop_assert!(a.powf(n as f64).contains(x.powf(n as f64)), "{a:?}^{n} at {x}");
            }
            prop_assert!(Base::logistic(a).contains(crate::scalar::logistic(x)));
            prop_assert!(a.cos().contains(x.cos()), "cos {a:?} at {x}");
            prop_assert!(a.sin().contains(x.sin()), "sin {a:?} at {x}");
            prop_assert!(Base::softplus(a).contains(crate::scalar::softplus(x)));
        }
    }

    #[test]
    fn degenerate_cases_give_the_whole_line_not_a_wrong_answer() {
        let z = Interval::new(-1.0, 1.0);
        assert_eq!(Interval::ONE / z, Interval::ENTIRE);
        assert_eq!(Interval::new(-2.0, -1.0).ln(), Interval::ENTIRE);
        assert_eq!(Interval::new(f64::NAN, 1.0), Interval::ENTIRE);
        let zero = Interval::ENTIRE * Interval::ZERO;
        assert!(zero.contains(0.0) && zero.width() < 1e-300);
        assert!(Interval::new(0.0, 4.0).ln().lo == f64::NEG_INFINITY);
        assert_eq!(z.chain(1.0, 2.0, 3.0), Interval::ENTIRE);
        // Rounding goes outwards: 0.1 + 0.2 is not representable.
        let s = Interval::point(0.1) + Interval::point(0.2);
        assert!(s.lo < 0.1 + 0.2 && s.hi > 0.1 + 0.2);
    }
}

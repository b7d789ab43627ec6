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
//! - `exp`, `ln`, `powf`, `sin`, `cos` and `atan2` come from the platform's libm, which is not
//!   correctly rounded; glibc documents errors below one ulp for all six on x86-64 (its
//!   `libm-test-ulps`), and natmo moves each end [`LIBM_ULPS`] = 2 ulps outwards, twice that
//!   bound. This is the one assumption the enclosures rest on besides IEEE arithmetic
//!   (`docs/theory.md`, "The proved certificate"), and [`libm_self_test`] checks it at run time
//!   against reference values: a proof refuses itself on a machine where it fails.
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
use std::sync::OnceLock;

use crate::scalar::{Base, Scalar};

/// How many ulps the results of libm's `exp`, `ln`, `powf`, `sin`, `cos` and `atan2` are
/// widened by (see the module docs).
pub const LIBM_ULPS: u32 = 2;

/// Beyond this magnitude (`2^40 ≈ 1.1e12`) [`Interval::cos`] and [`Interval::sin`] return
/// `[−1, 1]`: below it the test for an extremum inside the interval is exact (see
/// [`Interval::cos`]).
pub const TRIG_ARG_BOUND: f64 = 1_099_511_627_776.0;

/// An interval holding `2π` (`TAU` is the binary64 number just below it).
const TAU_IV: Interval = Interval {
    lo: std::f64::consts::TAU,
    hi: 6.283_185_307_179_587,
};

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
    /// `kπ` may lie in the interval; `[−1, 1]` for an interval wider than `2π` or reaching past
    /// [`TRIG_ARG_BOUND`] in magnitude.
    ///
    /// **The extremum test.** An extremum `c + 2πk` (`c = 0` or `π` here, `π/2` or `3π/2` for
    /// [`Interval::sin`]) lies in `[lo, hi]` exactly when some integer `k` has
    /// `Q(lo) ≤ k ≤ Q(hi)`, `Q(x) = (x − c)/2π`. The code computes `q(x) = (x ⊖ c̃) ⊘ τ̃` in
    /// binary64 (`c̃`, `τ̃` the rounded `c` and `2π`, `|c̃ − c| ≤ 6.2e-16`, `|τ̃/2π − 1| < u`,
    /// `u = 2^−53`): `|q(x) − Q(x)| ≤ (|x| + 4.72)·3.01u/2π + 1.3e-16 < 5.3e-17|x| + 3.8e-16`,
    /// below the margin `m(x) = 10^−15 (1 + |x|)` (evaluated with two roundings, still above
    /// `0.99·10^−15 (1 + |x|)`). It reports an extremum when
    /// `⌈q(lo) ⊖ m(lo)⌉ ≤ ⌊q(hi) ⊕ m(hi)⌋`. If `Q(lo) ≤ k`, then `q(lo) − m(lo) < k`, and
    /// rounding is monotone and `k` representable (`|k| < 2^38` below the argument bound), so
    /// `q(lo) ⊖ m(lo) ≤ k` and its ceiling is `≤ k`; likewise at `hi`. So a real extremum is
    /// never missed (a spurious one only widens the result).
    pub fn cos(self) -> Self {
        self.trig(0.0, f64::cos)
    }

    /// `sin x`, as [`Interval::cos`] with the extrema at `π/2 + kπ`.
    pub fn sin(self) -> Self {
        self.trig(std::f64::consts::FRAC_PI_2, f64::sin)
    }

    /// A cosine-like function `f` with maxima at `shift + 2kπ` and minima at
    /// `shift + π + 2kπ` (see [`Interval::cos`] for the extremum test).
    fn trig(self, shift: f64, f: fn(f64) -> f64) -> Self {
        use std::f64::consts::{PI, TAU};
        if !(self.lo.is_finite() && self.hi.is_finite())
            || self.hi - self.lo >= TAU
            || self.mag() > TRIG_ARG_BOUND
        {
            return Interval::new(-1.0, 1.0);
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = down(a.min(b), LIBM_ULPS);
        let mut hi = up(a.max(b), LIBM_ULPS);
        let margin = |x: f64| 1e-15 * (1.0 + x.abs());
        let hit = |centre: f64| {
            let k0 = ((self.lo - centre) / TAU - margin(self.lo)).ceil();
            let k1 = ((self.hi - centre) / TAU + margin(self.hi)).floor();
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

    /// `x^e` for every `x` in the interval and every real exponent `e` in `e` (an interval, so
    /// that an exponent like `p − 1` or `−1/p` that binary64 cannot hold is enclosed, not
    /// rounded). A single exponent is [`Interval::powf`]; otherwise over the non-negative part
    /// of the interval (the whole line if it has none): `x^e` is monotone in `x` for each `e`
    /// and in `e` for each `x ≥ 0`, so its extremes are at the four corners, each enclosed by
    /// [`Interval::powf`].
    pub fn pow(self, e: Interval) -> Self {
        if e.lo == e.hi {
            return self.powf(e.lo);
        }
        if self.hi < 0.0 || !(e.lo.is_finite() && e.hi.is_finite()) {
            return Self::ENTIRE;
        }
        let (a, b) = (self.lo.max(0.0), self.hi);
        let r = [(a, e.lo), (a, e.hi), (b, e.lo), (b, e.hi)]
            .iter()
            .map(|&(x, p)| Interval::point(x).powf(p))
            .fold(
                Interval {
                    lo: f64::INFINITY,
                    hi: f64::NEG_INFINITY,
                },
                Interval::hull,
            );
        Interval {
            lo: r.lo.max(0.0),
            hi: r.hi,
        }
    }

    /// `x^(p − s)` with the exponent the exact real `p − s`: [`Interval::powf`] when binary64
    /// holds `p − s` (checked with the error-free sum), else [`Interval::pow`] over an
    /// enclosure of the exponent.
    pub fn pow_minus(self, p: f64, s: f64) -> Self {
        let e = p - s;
        // Knuth's TwoSum of p and −s: `err` is the exact rounding error of `e`.
        let bb = e - p;
        let err = (p - (e - bb)) + (-s - bb);
        if err == 0.0 && e.is_finite() {
            self.powf(e)
        } else {
            self.pow(Interval::point(p) - s)
        }
    }

    /// The polar angles of the points of the box `x × y`: an interval `Θ` such that every
    /// point `(a, b) ≠ 0` of the box is `‖(a, b)‖(cos θ, sin θ)` for some `θ ∈ Θ`. `Θ` lies in
    /// `[−π, π]`, or in `[π/2, 3π/2]` for a box crossing the negative x-axis (measured from 0
    /// to 2π there, so that it is one interval); `None` when the box holds the origin.
    ///
    /// A box that misses the origin sees its points under angles between those of two of its
    /// corners (the supporting rays of a convex polygon pass through vertices), so `Θ` is the
    /// hull of the corners' `atan2`, each widened by [`LIBM_ULPS`] (libm's `atan2`), shifted
    /// by an interval holding `2π` where the branch needs it.
    pub fn polar_angle(x: Interval, y: Interval) -> Option<Interval> {
        if x.contains(0.0) && y.contains(0.0) {
            return None;
        }
        // `+ 0.0` turns −0 into +0, so `atan2` sees one zero (angle π, not −π, on the left).
        let (x, y) = (
            Interval::new(x.lo + 0.0, x.hi + 0.0),
            Interval::new(y.lo + 0.0, y.hi + 0.0),
        );
        let wrap = x.hi < 0.0 && y.lo < 0.0 && y.hi >= 0.0;
        let mut range: Option<Interval> = None;
        for (a, b) in [(x.lo, y.lo), (x.lo, y.hi), (x.hi, y.lo), (x.hi, y.hi)] {
            let t = b.atan2(a);
            let mut iv = Interval::out(t, t, LIBM_ULPS);
            if wrap && t < 0.0 {
                iv = iv + TAU_IV;
            }
            range = Some(range.map_or(iv, |r| r.hull(iv)));
        }
        range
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
    // An undefined constant's derivatives are unknown: they must enclose anything.
    const NAN_DERIVATIVE: Self = Interval::ENTIRE;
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
    fn pow_minus(self, p: f64, s: f64) -> Self {
        Interval::pow_minus(self, p, s)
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

/// A libm function the enclosures call (see [`libm_self_test`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LibmFn {
    /// `e^x` (`f64::exp`).
    Exp,
    /// `ln x` (`f64::ln`, libm's `log`).
    Ln,
    /// `x^y` (`f64::powf`, libm's `pow`).
    Pow,
    /// `sin x`.
    Sin,
    /// `cos x`.
    Cos,
    /// `atan2(y, x)` (arguments in that order).
    Atan2,
}

impl LibmFn {
    /// The function's name as libm spells it.
    pub fn name(self) -> &'static str {
        match self {
            LibmFn::Exp => "exp",
            LibmFn::Ln => "log",
            LibmFn::Pow => "pow",
            LibmFn::Sin => "sin",
            LibmFn::Cos => "cos",
            LibmFn::Atan2 => "atan2",
        }
    }

    /// The platform's value at `(a, b)` (`b` unused by the one-argument functions), through the
    /// same `f64` methods the enclosures call; the arguments pass through
    /// [`std::hint::black_box`], so the compiler cannot fold the call with its own arithmetic.
    pub fn eval(self, a: f64, b: f64) -> f64 {
        let (a, b) = std::hint::black_box((a, b));
        match self {
            LibmFn::Exp => a.exp(),
            LibmFn::Ln => a.ln(),
            LibmFn::Pow => a.powf(b),
            LibmFn::Sin => a.sin(),
            LibmFn::Cos => a.cos(),
            LibmFn::Atan2 => a.atan2(b),
        }
    }
}

/// One reference value of the libm self-test: `f(args)` for exact binary64 arguments, as a
/// decimal of 30 significant digits of the true value (computed with mpmath at 60 digits:
/// `scripts/libm_reference.py`), from which Rust's correctly rounded parser recovers the
/// binary64 number nearest to the true value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LibmCase {
    /// The function.
    pub f: LibmFn,
    /// Its arguments (the second is unused by one-argument functions).
    pub args: [f64; 2],
    /// The true value, 30 significant digits.
    pub expected: &'static str,
}

const fn case(f: LibmFn, a: f64, b: f64, expected: &'static str) -> LibmCase {
    LibmCase {
        f,
        args: [a, b],
        expected,
    }
}

use LibmFn::{Atan2, Cos, Exp, Ln, Pow, Sin};

/// The self-test's table: every libm function the enclosures call, at ordinary arguments and
/// at hard ones: `sin`/`cos` up to [`TRIG_ARG_BOUND`] (beyond it the enclosures call neither),
/// at numerators of continued-fraction convergents of `π` such as `21053343141`, whose sines
/// are tiny and need an accurate argument reduction; `atan2` on every quadrant and the
/// negative axis; `pow` with fractional, negative and large exponents. Arguments such as `π`
/// and `ln 10` rounded to binary64 are there on purpose. (glibc 2.36's `cos` is 8 ulps off at
/// `6381956970095103·2^797`, the hardest reduction in binary64: far past the bound, so not
/// in the table.)
#[allow(clippy::approx_constant)]
pub const LIBM_CASES: &[LibmCase] = &[
    case(Exp, 1.0, 0.0, "2.71828182845904523536028747135"),
    case(Exp, -1.0, 0.0, "3.67879441171442321595523770161e-1"),
    case(Exp, 0.5, 0.0, "1.64872127070012814684865078781"),
    case(Exp, 0.1, 0.0, "1.10517091807564763094663882346"),
    case(Exp, 10.0, 0.0, "2.20264657948067165169579006453e+4"),
    case(Exp, -20.5, 0.0, "1.25015286638674262893755311923e-9"),
    case(
        Exp,
        2.302585092994046,
        0.0,
        "1.00000000000000021707562233822e+1",
    ),
    case(Exp, 88.7, 0.0, "3.32598698025057903859532452336e+38"),
    case(Exp, 700.0, 0.0, "1.01423205473500450945532959523e+304"),
    case(Exp, -700.0, 0.0, "9.85967654375977085670537294785e-305"),
    case(Exp, 1e-10, 0.0, "1.00000000010000000000500000364"),
    case(Ln, 2.0, 0.0, "6.93147180559945309417232121458e-1"),
    case(Ln, 0.5, 0.0, "-6.93147180559945309417232121458e-1"),
    case(Ln, 10.0, 0.0, "2.30258509299404568401799145468"),
    case(Ln, 3.0, 0.0, "1.09861228866810969139524523692"),
    case(Ln, 1e-300, 0.0, "-6.90775527898213705180338344570e+2"),
    case(Ln, 1e+300, 0.0, "6.90775527898213705257902196661e+2"),
    case(Ln, 1.0000001, 0.0, "9.99999950583870451775160996835e-8"),
    case(Ln, 0.999, 0.0, "-1.00050033358353438921046944138e-3"),
    case(Ln, 1e-05, 0.0, "-1.15129254649702283382869033594e+1"),
    case(
        Ln,
        7.389056098930651,
        0.0,
        "2.00000000000000014452317053501",
    ),
    case(Pow, 2.0, 0.5, "1.41421356237309504880168872421"),
    case(Pow, 10.0, -0.2, "6.30957344480193233304673930885e-1"),
    case(Pow, 0.3, 1.7, "1.29153486074980266005840000344e-1"),
    case(
        Pow,
        7.0,
        0.3333333333333333,
        "1.91293118277238903232102466526",
    ),
    case(Pow, 1.0001, 10000.0, "2.71814592682492553335006200856"),
    case(Pow, 123.456, -2.5, "5.90499447945816787136032130128e-6"),
    case(Pow, 0.5, 60.0, "8.67361737988403547205962240696e-19"),
    case(Pow, 3.0, 6.0, "7.29000000000000000000000000000e+2"),
    case(Pow, 2.5, -4.0, "2.56000000000000000000000000000e-2"),
    case(
        Pow,
        0.9,
        0.16666666666666666,
        "9.82593193852689866921964666640e-1",
    ),
    case(
        Pow,
        0.001,
        -0.8333333333333334,
        "3.16227766016838008554140147085e+2",
    ),
    case(Sin, 0.5, 0.0, "4.79425538604203000273287935216e-1"),
    case(Sin, 1.0, 0.0, "8.41470984807896506652502321630e-1"),
    case(Sin, -2.0, 0.0, "-9.09297426825681695396019865912e-1"),
    case(Sin, 3.0, 0.0, "1.41120008059867222100744802808e-1"),
    case(Sin, 100.0, 0.0, "-5.06365641109758793656557610460e-1"),
    case(Sin, 1000000.0, 0.0, "-3.49993502171292952117652486781e-1"),
    case(
        Sin,
        12521366171.764736,
        0.0,
        "3.51436714183556323866833838210e-7",
    ),
    case(Sin, 355.0, 0.0, "-3.01443533594884492143302800087e-5"),
    case(
        Sin,
        1.5707963267948966,
        0.0,
        "1.00000000000000000000000000000",
    ),
    case(
        Sin,
        3.141592653589793,
        0.0,
        "1.22464679914735317722606593227e-16",
    ),
    case(
        Sin,
        -7000000000.0,
        0.0,
        "7.83435872604930833133109631333e-1",
    ),
    case(
        Sin,
        6167950454.0,
        0.0,
        "1.49734291441463973756793619623e-10",
    ),
    case(
        Sin,
        14885392687.0,
        0.0,
        "1.47980910933221759455729872286e-10",
    ),
    case(
        Sin,
        21053343141.0,
        0.0,
        "1.75338050824221430108317287854e-12",
    ),
    case(
        Sin,
        1099511627776.0,
        0.0,
        "-4.05705011532828719820648302575e-1",
    ),
    case(
        Sin,
        -1000000000000.0,
        0.0,
        "6.11238702376889498192020415325e-1",
    ),
    case(Cos, 0.5, 0.0, "8.77582561890372716116281582604e-1"),
    case(Cos, 1.0, 0.0, "5.40302305868139717400936607443e-1"),
    case(Cos, -2.0, 0.0, "-4.16146836547142386997568229501e-1"),
    case(Cos, 3.0, 0.0, "-9.89992496600445457271572794731e-1"),
    case(Cos, 100.0, 0.0, "8.62318872287683934101938513951e-1"),
    case(Cos, 1000000.0, 0.0, "9.36752127533144786938532535075e-1"),
    case(
        Cos,
        12521366171.764736,
        0.0,
        "-9.99999999999938246117961930764e-1",
    ),
    case(Cos, 355.0, 0.0, "-9.99999999545658980165935841693e-1"),
    case(
        Cos,
        1.5707963267948966,
        0.0,
        "6.12323399573676588613032966138e-17",
    ),
    case(
        Cos,
        3.141592653589793,
        0.0,
        "-1.00000000000000000000000000000",
    ),
    case(
        Cos,
        -7000000000.0,
        0.0,
        "-6.21472632958001285892219105124e-1",
    ),
    case(
        Cos,
        6167950454.0,
        0.0,
        "-9.99999999999999999988789820983e-1",
    ),
    case(
        Cos,
        14885392687.0,
        0.0,
        "9.99999999999999999989050825000e-1",
    ),
    case(
        Cos,
        21053343141.0,
        0.0,
        "-9.99999999999999999999998462828e-1",
    ),
    case(
        Cos,
        1099511627776.0,
        0.0,
        "-9.14004071991557002299721809050e-1",
    ),
    case(
        Cos,
        -1000000000000.0,
        0.0,
        "7.91446301852890270053766214114e-1",
    ),
    case(Atan2, 1.0, 1.0, "7.85398163397448309615660845820e-1"),
    case(Atan2, 1.0, -1.0, "2.35619449019234492884698253746"),
    case(Atan2, -1.0, -1.0, "-2.35619449019234492884698253746"),
    case(Atan2, 0.5, -2.0, "2.89661399046292908429056090207"),
    case(Atan2, -3.0, 0.1, "-1.53747533091664942022685588160"),
    case(Atan2, 2.0, 3.0, "5.88002603547567551245611080625e-1"),
    case(Atan2, 0.0, -1.0, "3.14159265358979323846264338328"),
    case(
        Atan2,
        10000000000.0,
        1e-10,
        "1.57079632679489661922132169164",
    ),
    case(Atan2, 0.1, 0.7, "1.41897054604163939466196986480e-1"),
    case(Atan2, -1e-05, -4.0, "-3.14159015358979324367077220896"),
    case(Atan2, 7.0, -7.000000001, "2.35619449026377350618047842431"),
];

/// How many binary64 numbers lie between `a` and `b` plus one (`0` when equal; `u64::MAX`
/// unless both are finite).
fn ulps_apart(a: f64, b: f64) -> u64 {
    if !(a.is_finite() && b.is_finite()) {
        return u64::MAX;
    }
    // Map the bits to a scale that is monotone across 0 (−0 and +0 both to 0).
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 { -(i & i64::MAX) } else { i }
    };
    key(a).abs_diff(key(b))
}

/// Check libm against `cases`: one line per value further than one ulp from the binary64
/// number nearest the true value (the bound [`LIBM_ULPS`] doubles), naming the function, its
/// arguments, the platform's value and the reference. Empty when every case passes.
pub fn check_libm(cases: &[LibmCase]) -> Vec<String> {
    let mut out = Vec::new();
    for c in cases {
        let args = match c.f {
            LibmFn::Pow | LibmFn::Atan2 => format!("{:e}, {:e}", c.args[0], c.args[1]),
            _ => format!("{:e}", c.args[0]),
        };
        let Ok(want) = c.expected.parse::<f64>() else {
            out.push(format!(
                "{}({args}): the reference {:?} is not a number",
                c.f.name(),
                c.expected
            ));
            continue;
        };
        let got = c.f.eval(c.args[0], c.args[1]);
        if ulps_apart(got, want) > 1 {
            out.push(format!(
                "{}({args}) = {got:e}, more than 1 ulp from the true value {}",
                c.f.name(),
                c.expected
            ));
        }
    }
    out
}

/// The libm self-test ([`check_libm`] over [`LIBM_CASES`]), run once per process: the lines
/// that failed, empty when libm meets the bound the enclosures assume. The proofs
/// ([`crate::certify::prove`]) refuse themselves when it is not empty.
pub fn libm_self_test() -> &'static [String] {
    static RESULT: OnceLock<Vec<String>> = OnceLock::new();
    RESULT.get_or_init(|| check_libm(LIBM_CASES))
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

    /// An extremum of cos or sin: its position `c` modulo 2π, the function, its derivative
    /// (through libm), its value, and whether it is a maximum.
    type Extremum = (f64, fn(Interval) -> Interval, fn(f64) -> f64, f64, bool);

    /// The binary64 numbers just below and above the extremum near `approx`, where `slope`
    /// changes sign (from positive before a maximum, negative before a minimum): `(a, b)`
    /// with the extremum in `(a, b]`. `None` if no sign change is found within a few thousand
    /// ulps.
    fn straddle(approx: f64, slope: fn(f64) -> f64, maximum: bool) -> Option<(f64, f64)> {
        let before = |x: f64| {
            if maximum {
                slope(x) > 0.0
            } else {
                slope(x) < 0.0
            }
        };
        let mut a = approx;
        for _ in 0..4000 {
            if before(a) {
                break;
            }
            a = a.next_down();
        }
        for _ in 0..8000 {
            let b = a.next_up();
            if before(a) && !before(b) {
                return Some((a, b));
            }
            a = b;
        }
        None
    }

    /// Magnitudes from 1e-3 to 2^40 (the trig argument bound) and a little beyond.
    fn big() -> impl Strategy<Value = f64> {
        (-3.0f64..12.5, any::<bool>())
            .prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) })
    }

    proptest! {
        /// cos and sin of random intervals, small or huge (up to ~3e12, past
        /// [`TRIG_ARG_BOUND`]), hold libm's values at random points inside.
        #[test]
        fn trig_encloses_point_values_at_any_magnitude(
            c in big(), w in prop_oneof![0.0f64..1e-6, 0.0f64..3.0, 0.0f64..7.0],
            s in proptest::collection::vec(0.0f64..=1.0, 8)
        ) {
            let a = Interval::new(c, c + w);
            for &t in &s {
                let x = inside(a, t);
                prop_assert!(a.cos().contains(x.cos()), "cos {a:?} at {x}: {:?}", a.cos());
                prop_assert!(a.sin().contains(x.sin()), "sin {a:?} at {x}: {:?}", a.sin());
            }
        }

        /// An interval whose end lies one ulp from an extremum of cos or sin (found by the sign
        /// change of the derivative, at arguments up to 1e11) holds the extremum's value ±1.
        /// The old absolute margin missed these beyond ~1e7.
        #[test]
        fn trig_never_misses_an_extremum_next_to_an_end(
            k in 1.0f64..1.5e10, w in 1e-9f64..3.0, which in 0usize..4
        ) {
            use std::f64::consts::{FRAC_PI_2, PI, TAU};
            let k = k.floor();
            let (c, f, d, v, maximum): Extremum = match which {
                    0 => (0.0, Interval::cos, |x| -x.sin(), 1.0, true),
                    1 => (PI, Interval::cos, |x| -x.sin(), -1.0, false),
                    2 => (FRAC_PI_2, Interval::sin, f64::cos, 1.0, true),
                    _ => (FRAC_PI_2 + PI, Interval::sin, f64::cos, -1.0, false),
                };
            let approx = c + TAU * k;
            let (a, b) = straddle(approx, d, maximum).expect("no sign change near the extremum");
            // (a + w may round back to a: the interval must reach b.)
            let (l, r) = (Interval::new(a, (a + w).max(b)), Interval::new((b - w).min(a), b));
            prop_assert!(f(l).contains(v), "{l:?} misses {v}: {:?}", f(l));
            prop_assert!(f(r).contains(v), "{r:?} misses {v}: {:?}", f(r));
        }

        /// The polar angles of a box (small or huge coordinates, any quadrant, across the
        /// negative x-axis) hold `atan2` of random points of it, and their cos/sin hold the
        /// points' directions.
        #[test]
        fn polar_angles_hold_every_direction_of_the_box(
            x0 in big(), y0 in big(), wx in 0.0f64..2.0, wy in 0.0f64..2.0, scale in -3i32..10,
            t in proptest::array::uniform2(0.0f64..=1.0)
        ) {
            let sc = 10f64.powi(scale);
            let (x, y) = (Interval::new(x0, x0 + wx * sc), Interval::new(y0, y0 + wy * sc));
            let Some(th) = Interval::polar_angle(x, y) else {
                prop_assert!(x.contains(0.0) && y.contains(0.0));
                return Ok(());
            };
            prop_assert!(th.lo >= -3.15 && th.hi <= 4.72 && th.hi - th.lo <= 3.15, "{th:?}");
            let (a, b) = (inside(x, t[0]), inside(y, t[1]));
            let ang = b.atan2(a);
            prop_assert!(
                th.contains(ang) || th.contains(ang + std::f64::consts::TAU),
                "{x:?} × {y:?} at ({a}, {b}): {ang} not in {th:?}"
            );
            // The direction, rounded (a few ulps of 1).
            let n = a.hypot(b);
            let near = |r: Interval, v: f64| r.lo - 1e-15 <= v && v <= r.hi + 1e-15;
            prop_assert!(near(th.cos(), a / n) && near(th.sin(), b / n), "{th:?} at ({a}, {b})");
        }

        /// `p − s` and `−1/p` enclosed as exponents hold the exact reals (checked without
        /// rounding: the error-free sum for `p − s`, a fused multiply-add for `p·e + 1`), and
        /// `x^E` holds `x^e` at both ends and the middle of the exponent interval.
        #[test]
        fn exponent_intervals_hold_the_exact_value(
            p in prop_oneof![-8.0f64..8.0, (1u32..40).prop_map(|n| n as f64)],
            x in 1e-3f64..50.0, s in 1u32..3
        ) {
            let s = s as f64;
            let e = Interval::point(p) - s;
            let r = p - s;
            let bb = r - p;
            let err = (p - (r - bb)) + (-s - bb);
            // exact p − s = r + err; e.lo − r and e.hi − r are exact (Sterbenz).
            prop_assert!(e.lo - r <= err && err <= e.hi - r, "{p} − {s}: {e:?}");
            let inv = -(Interval::ONE / Interval::point(p));
            if p != 0.0 {
                // −1/p ∈ [lo, hi] ⟺ lo·p + 1 ≤ 0 ≤ hi·p + 1 (p > 0), reversed for p < 0.
                let (l, h) = (inv.lo.mul_add(p, 1.0), inv.hi.mul_add(p, 1.0));
                if p > 0.0 {
                    prop_assert!(l <= 0.0 && h >= 0.0, "−1/{p}: {inv:?}");
                } else {
                    prop_assert!(l >= 0.0 && h <= 0.0, "−1/{p}: {inv:?}");
                }
                let xp = Interval::point(x).pow(inv);
                for ev in [inv.lo, inv.hi, inv.mid()] {
                    prop_assert!(xp.contains(x.powf(ev)), "{x}^{inv:?} misses {}", x.powf(ev));
                }
            }
            let xm = Interval::point(x).pow_minus(p, s);
            prop_assert!(xm.contains(x.powf(p - s)), "{x}^({p} − {s}): {xm:?}");
        }

        /// A NaN constant, alone or through jet arithmetic, has whole-line derivatives in
        /// interval jets (and stays NaN with zero derivatives in `f64` jets).
        #[test]
        fn nan_constants_give_whole_line_derivatives(
            a in iv(), c in prop_oneof![-3.0f64..-0.5, 0.5f64..3.0]
        ) {
            use crate::scalar::{Jet1, Jet2};
            let x = Jet2::<2, Interval>::seeded(a, 0);
            for j in [
                Jet2::<2, Interval>::cst(f64::NAN),
                Jet2::<2, Interval>::square_of(f64::NAN),
                Jet2::<2, Interval>::cst(f64::NAN) + x,
                Jet2::<2, Interval>::cst(f64::NAN) * c + x.sqr(),
            ] {
                prop_assert_eq!(j.re, Interval::ENTIRE);
                prop_assert!(j.grad.iter().all(|g| *g == Interval::ENTIRE), "{j:?}");
                prop_assert!(j.hess.iter().flatten().all(|h| *h == Interval::ENTIRE), "{j:?}");
            }
            let j1 = Jet1::<3, Interval>::cst(f64::NAN);
            prop_assert!(j1.grad.iter().all(|g| *g == Interval::ENTIRE));
            let plain = Jet1::<3>::cst(f64::NAN);
            prop_assert!(plain.re.is_nan() && plain.grad == [0.0; 3]);
            prop_assert_eq!(Jet1::<3, Interval>::cst(c).grad, [Interval::ZERO; 3]);
        }
    }

    #[test]
    fn cos_of_the_reported_interval_reaches_minus_one() {
        // cos reaches −1 at 12521366171.764736527 (mpmath), 3.5e-7 inside the left end.
        let a = Interval::new(12521366171.764736, 12521366172.264736);
        assert_eq!(a.cos().lo, -1.0, "{:?}", a.cos());
        assert_eq!(
            Interval::new(-2e12, -2e12 + 1e-3).cos(),
            Interval::new(-1.0, 1.0)
        );
    }

    #[test]
    fn libm_self_test_passes_here_and_fails_on_a_wrong_entry() {
        assert!(libm_self_test().is_empty(), "{:?}", libm_self_test());
        assert!(check_libm(LIBM_CASES).is_empty());
        // Every function the enclosures call is in the table.
        for f in [
            LibmFn::Exp,
            LibmFn::Ln,
            LibmFn::Pow,
            LibmFn::Sin,
            LibmFn::Cos,
            LibmFn::Atan2,
        ] {
            assert!(
                LIBM_CASES.iter().filter(|c| c.f == f).count() >= 10,
                "{f:?}"
            );
        }
        // One entry wrong by two ulps of the platform's value: cos(21053343141).
        let mut cases = LIBM_CASES.to_vec();
        let i = cases
            .iter()
            .position(|c| c.f == LibmFn::Cos && c.args[0] == 21053343141.0)
            .unwrap();
        let got = LibmFn::Cos.eval(21053343141.0, 0.0);
        let wrong = format!("{:e}", got.next_up().next_up());
        cases[i].expected = Box::leak(wrong.clone().into_boxed_str());
        let fails = check_libm(&cases);
        assert_eq!(fails.len(), 1, "{fails:?}");
        assert!(
            fails[0].starts_with("cos(2.1053343141e10) = ") && fails[0].contains(&wrong),
            "{fails:?}"
        );
        // One ulp is within the bound (the reference may round either way of the truth).
        cases[i].expected = Box::leak(format!("{:e}", got.next_up()).into_boxed_str());
        assert!(check_libm(&cases).is_empty());
        cases[i].expected = "not a number";
        assert!(check_libm(&cases)[0].contains("is not a number"));
    }

    #[test]
    fn ulps_apart_counts_across_zero() {
        assert_eq!(ulps_apart(1.0, 1.0), 0);
        assert_eq!(ulps_apart(1.0, 1f64.next_up()), 1);
        assert_eq!(ulps_apart(-0.0, 0.0), 0);
        assert_eq!(
            ulps_apart(-f64::MIN_POSITIVE / 4.0, f64::MIN_POSITIVE / 4.0),
            1 << 51
        );
        assert_eq!(ulps_apart(f64::NAN, 1.0), u64::MAX);
    }
}

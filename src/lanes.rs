//! One number or [`W`] of them: the laws are written once over [`Real`] and run on `f64` (one
//! pair) or on [`F8`] (eight pairs side by side, which LLVM compiles to SIMD registers).
//!
//! Every operation of [`F8`] is the `f64` operation lane by lane: IEEE-754 rounds `+ − × ÷ √`
//! exactly, Rust never contracts `a·b + c` into a fused multiply-add, so a lane of [`F8`]
//! computes the same bits as the scalar code, on any instruction set. Branches of the laws
//! become [`Real::select`]s over [`Real::Mask`]s; a law may guard work with [`Real::any`]
//! (taken for a scalar exactly when the scalar branch is).

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Lanes of [`F8`].
pub const W: usize = 8;

/// A number type the laws run on: `f64` or [`F8`].
pub trait Real:
    Copy
    + Default
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Lane-wise booleans (`bool` for `f64`).
    type Mask: Copy
        + Default
        + Debug
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// √x, correctly rounded.
    fn sqrt(self) -> Self;
    /// `f64::max` lane-wise.
    fn max(self, o: Self) -> Self;
    /// self < o
    fn lt(self, o: Self) -> Self::Mask;
    /// self > o
    fn gt(self, o: Self) -> Self::Mask;
    /// self ≥ o
    fn ge(self, o: Self) -> Self::Mask;
    /// self ≠ o (true for NaN)
    fn ne(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Mask `a` where `m`, else `b`.
    fn select_mask(m: Self::Mask, a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Some lane set.
    fn any(m: Self::Mask) -> bool;
    /// Every lane `b`.
    fn mask(b: bool) -> Self::Mask;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn select_mask(m: bool, a: bool, b: bool) -> bool {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn mask(b: bool) -> bool {
        b
    }
}

/// [`W`] `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct F8(pub [f64; W]);

/// [`W`] lane booleans, all bits set or clear (the form SIMD compares produce).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct M8(pub [u64; W]);

impl F8 {
    /// Lane l is f(l).
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F8(std::array::from_fn(f))
    }
    #[inline(always)]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F8(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> M8 {
        M8(std::array::from_fn(|l| {
            if f(self.0[l], o.0[l]) {
                u64::MAX
            } else {
                0
            }
        }))
    }
}

impl M8 {
    /// Lane l is set.
    #[inline(always)]
    pub fn get(&self, l: usize) -> bool {
        self.0[l] != 0
    }
    /// Lane l is f(l).
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        M8(std::array::from_fn(|l| if f(l) { u64::MAX } else { 0 }))
    }
}

macro_rules! lane_op {
    ($t:ident, $tr:ident, $f:ident, $op:tt) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
lane_op!(F8, Add, add, +);
lane_op!(F8, Sub, sub, -);
lane_op!(F8, Mul, mul, *);
lane_op!(F8, Div, div, /);
lane_op!(M8, BitAnd, bitand, &);
lane_op!(M8, BitOr, bitor, |);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(self.0.map(|x| -x))
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(self.0.map(|x| !x))
    }
}

impl Real for F8 {
    type Mask = M8;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F8([x; W])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F8(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.map2(o, f64::max)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M8 {
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M8 {
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M8 {
        self.cmp(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> M8 {
        self.cmp(o, |a, b| a != b)
    }
    #[inline(always)]
    fn select(m: M8, a: Self, b: Self) -> Self {
        F8(std::array::from_fn(|l| {
            f64::from_bits((a.0[l].to_bits() & m.0[l]) | (b.0[l].to_bits() & !m.0[l]))
        }))
    }
    #[inline(always)]
    fn select_mask(m: M8, a: M8, b: M8) -> M8 {
        (m & a) | (!m & b)
    }
    #[inline(always)]
    fn any(m: M8) -> bool {
        m.0.iter().fold(0, |a, &x| a | x) != 0
    }
    #[inline(always)]
    fn mask(b: bool) -> M8 {
        M8([if b { u64::MAX } else { 0 }; W])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_the_scalar_bits() {
        let xs: [f64; W] = [1.5, -0.0, 3e-300, f64::INFINITY, 7.0, -2.25, 1e300, 0.1];
        let ys: [f64; W] = [0.3, 2.0, -3e-300, 1.0, 7.0, f64::NAN, -1e-300, 0.7];
        let (x, y) = (F8(xs), F8(ys));
        for l in 0..W {
            let (a, b) = (xs[l], ys[l]);
            for (v, s) in [
                ((x + y).0[l], a + b),
                ((x - y).0[l], a - b),
                ((x * y).0[l], a * b),
                ((x / y).0[l], a / b),
                ((-x).0[l], -a),
                (x.sqrt().0[l], a.sqrt()),
                (x.max(y).0[l], a.max(b)),
                (F8::select(x.lt(y), x, y).0[l], if a < b { a } else { b }),
                (F8::select(x.ge(y), x, y).0[l], if a >= b { a } else { b }),
            ] {
                assert_eq!(v.to_bits(), s.to_bits(), "lane {l}: {v} vs {s}");
            }
            assert_eq!(x.gt(y).get(l), a > b);
            assert_eq!(x.ne(y).get(l), a != b);
        }
        assert!(F8::any(x.gt(F8::splat(6.0))) && !F8::any(x.gt(F8::splat(f64::INFINITY))));
    }
}

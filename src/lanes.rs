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

/// [`W`] lanes held in the registers of some instruction set, loaded from and stored to the
/// [`F8`] form that link data is kept in.
pub trait Lanes: Real {
    /// Lane l is f(l).
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// From memory.
    fn load(x: &F8) -> Self;
    /// To memory.
    fn store(self) -> F8;
    /// Lane l set where bit l is.
    fn mask_of(bits: u8) -> Self::Mask;
    /// Bit l set where lane l is.
    fn bits(m: Self::Mask) -> u8;
}

impl Lanes for F8 {
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F8(std::array::from_fn(f))
    }
    #[inline(always)]
    fn load(x: &F8) -> Self {
        *x
    }
    #[inline(always)]
    fn store(self) -> F8 {
        self
    }
    #[inline(always)]
    fn mask_of(bits: u8) -> M8 {
        M8::from_fn(|l| bits >> l & 1 != 0)
    }
    #[inline(always)]
    fn bits(m: M8) -> u8 {
        (0..W).fold(0, |b, l| b | (m.get(l) as u8) << l)
    }
}

/// [`F8`] in two AVX registers, with the operations written as AVX intrinsics (what LLVM
/// makes of [`F8`]'s arrays shuffles lanes and spills more).
///
/// Only for code compiled with AVX2 enabled and run after detecting it: its operations are
/// AVX instructions. The comparisons are the ordered, quiet ones of `<`, `>`, `≥` and the
/// unordered one of `≠`, so every lane gives the scalar bits; `max` returns the other operand
/// for a NaN as `f64::max` does (for +0 against −0 either may come back, as for `f64::max`).
#[cfg(target_arch = "x86_64")]
pub mod avx {
    use super::{Lanes, Real, F8, W};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Eight f64 lanes.
    #[derive(Clone, Copy, Debug)]
    pub struct A8(pub [__m256d; 2]);

    /// Eight lane masks (all bits set or clear).
    #[derive(Clone, Copy, Debug)]
    pub struct AM8(pub [__m256d; 2]);

    fn as_f8(x: [__m256d; 2]) -> [f64; W] {
        // SAFETY: two __m256d are eight f64, a plain value
        unsafe { std::mem::transmute(x) }
    }

    macro_rules! each {
        ($a:expr, $b:expr, $f:ident) => {
            // SAFETY: see A8: compiled with and run on AVX2
            unsafe { [$f($a[0], $b[0]), $f($a[1], $b[1])] }
        };
    }

    impl Default for A8 {
        fn default() -> Self {
            A8::splat(0.0)
        }
    }
    impl Default for AM8 {
        fn default() -> Self {
            A8::mask(false)
        }
    }
    impl PartialEq for A8 {
        fn eq(&self, o: &Self) -> bool {
            as_f8(self.0) == as_f8(o.0)
        }
    }
    impl PartialEq for AM8 {
        fn eq(&self, o: &Self) -> bool {
            as_f8(self.0).map(f64::to_bits) == as_f8(o.0).map(f64::to_bits)
        }
    }

    macro_rules! op {
        ($t:ident, $tr:ident, $f:ident, $intr:ident) => {
            impl $tr for $t {
                type Output = $t;
                #[inline(always)]
                fn $f(self, o: $t) -> $t {
                    $t(each!(self.0, o.0, $intr))
                }
            }
        };
    }
    op!(A8, Add, add, _mm256_add_pd);
    op!(A8, Sub, sub, _mm256_sub_pd);
    op!(A8, Mul, mul, _mm256_mul_pd);
    op!(A8, Div, div, _mm256_div_pd);
    op!(AM8, BitAnd, bitand, _mm256_and_pd);
    op!(AM8, BitOr, bitor, _mm256_or_pd);

    #[inline(always)]
    fn ones() -> __m256d {
        unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) }
    }

    impl Neg for A8 {
        type Output = A8;
        #[inline(always)]
        fn neg(self) -> A8 {
            let s = unsafe { _mm256_set1_pd(-0.0) };
            A8(each!(self.0, [s, s], _mm256_xor_pd))
        }
    }
    impl Not for AM8 {
        type Output = AM8;
        #[inline(always)]
        fn not(self) -> AM8 {
            AM8(each!(self.0, [ones(), ones()], _mm256_xor_pd))
        }
    }

    #[inline(always)]
    fn cmp<const C: i32>(a: A8, b: A8) -> AM8 {
        unsafe {
            AM8([
                _mm256_cmp_pd::<C>(a.0[0], b.0[0]),
                _mm256_cmp_pd::<C>(a.0[1], b.0[1]),
            ])
        }
    }

    #[inline(always)]
    fn blend(m: [__m256d; 2], a: [__m256d; 2], b: [__m256d; 2]) -> [__m256d; 2] {
        unsafe {
            [
                _mm256_blendv_pd(b[0], a[0], m[0]),
                _mm256_blendv_pd(b[1], a[1], m[1]),
            ]
        }
    }

    impl Real for A8 {
        type Mask = AM8;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            let v = unsafe { _mm256_set1_pd(x) };
            A8([v, v])
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            unsafe { A8([_mm256_sqrt_pd(self.0[0]), _mm256_sqrt_pd(self.0[1])]) }
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // _mm256_max_pd returns its second operand when either is NaN: put `self` back
            // where `o` is NaN
            let m = A8(each!(self.0, o.0, _mm256_max_pd));
            A8::select(cmp::<_CMP_UNORD_Q>(o, o), self, m)
        }
        #[inline(always)]
        fn lt(self, o: Self) -> AM8 {
            cmp::<_CMP_LT_OQ>(self, o)
        }
        #[inline(always)]
        fn gt(self, o: Self) -> AM8 {
            cmp::<_CMP_GT_OQ>(self, o)
        }
        #[inline(always)]
        fn ge(self, o: Self) -> AM8 {
            cmp::<_CMP_GE_OQ>(self, o)
        }
        #[inline(always)]
        fn ne(self, o: Self) -> AM8 {
            cmp::<_CMP_NEQ_UQ>(self, o)
        }
        #[inline(always)]
        fn select(m: AM8, a: Self, b: Self) -> Self {
            A8(blend(m.0, a.0, b.0))
        }
        #[inline(always)]
        fn select_mask(m: AM8, a: AM8, b: AM8) -> AM8 {
            AM8(blend(m.0, a.0, b.0))
        }
        #[inline(always)]
        fn any(m: AM8) -> bool {
            A8::bits(m) != 0
        }
        #[inline(always)]
        fn mask(b: bool) -> AM8 {
            let v = if b {
                ones()
            } else {
                unsafe { _mm256_setzero_pd() }
            };
            AM8([v, v])
        }
    }

    impl Lanes for A8 {
        #[inline(always)]
        fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
            let x = [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)];
            unsafe {
                A8([
                    _mm256_set_pd(x[3], x[2], x[1], x[0]),
                    _mm256_set_pd(x[7], x[6], x[5], x[4]),
                ])
            }
        }
        #[inline(always)]
        fn load(x: &F8) -> Self {
            let p = x.0.as_ptr();
            // SAFETY: eight f64 from p
            unsafe { A8([_mm256_loadu_pd(p), _mm256_loadu_pd(p.add(4))]) }
        }
        #[inline(always)]
        fn store(self) -> F8 {
            F8(as_f8(self.0))
        }
        #[inline(always)]
        fn mask_of(bits: u8) -> AM8 {
            unsafe {
                let v = _mm256_set1_epi64x(bits as i64);
                let half = |sel: __m256i| {
                    _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(v, sel), sel))
                };
                AM8([
                    half(_mm256_set_epi64x(8, 4, 2, 1)),
                    half(_mm256_set_epi64x(128, 64, 32, 16)),
                ])
            }
        }
        #[inline(always)]
        fn bits(m: AM8) -> u8 {
            unsafe { (_mm256_movemask_pd(m.0[0]) | _mm256_movemask_pd(m.0[1]) << 4) as u8 }
        }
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

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_lanes_compute_the_portable_bits() {
        use super::avx::A8;
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let xs = F8([
            1.5,
            -0.0,
            3e-300,
            f64::INFINITY,
            7.0,
            -2.25,
            1e300,
            f64::NAN,
        ]);
        let ys = F8([0.3, 2.0, -3e-300, 1.0, 7.0, f64::NAN, -1e-300, 0.7]);
        let (x, y) = (A8::load(&xs), A8::load(&ys));
        let bits = |v: F8| v.0.map(f64::to_bits);
        for (v, s) in [
            ((x + y).store(), xs + ys),
            ((x - y).store(), xs - ys),
            ((x * y).store(), xs * ys),
            ((x / y).store(), xs / ys),
            ((-x).store(), -xs),
            (x.sqrt().store(), xs.sqrt()),
            (x.max(y).store(), xs.max(ys)),
            (
                A8::select(x.lt(y), x, y).store(),
                F8::select(xs.lt(ys), xs, ys),
            ),
            (
                A8::select(x.ge(y), x, y).store(),
                F8::select(xs.ge(ys), xs, ys),
            ),
            (
                A8::from_fn(|l| xs.0[l] * 2.0).store(),
                F8::from_fn(|l| xs.0[l] * 2.0),
            ),
        ] {
            assert_eq!(bits(v), bits(s));
        }
        for (m, n) in [
            (x.gt(y), xs.gt(ys)),
            (x.ne(y), xs.ne(ys)),
            (
                !x.lt(y) & x.ge(y) | x.gt(y),
                !xs.lt(ys) & xs.ge(ys) | xs.gt(ys),
            ),
        ] {
            assert_eq!(A8::bits(m), F8::bits(n));
        }
        for b in [0u8, 1, 0x81, 0x5a, 0xff] {
            assert_eq!(A8::bits(A8::mask_of(b)), b);
            assert_eq!(F8::bits(F8::mask_of(b)), b);
        }
        assert!(A8::any(A8::mask(true)) && !A8::any(A8::mask(false)));
    }
}

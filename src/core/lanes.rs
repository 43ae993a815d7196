//! One number or [`W`] of them: the laws are written once over [`Real`] and run on `f64` (one
//! pair), on [`F8`] (eight pairs side by side, which LLVM compiles to SIMD registers) or on
//! [`avx`] registers (four or eight pairs).
//!
//! Every operation of [`F8`] is the `f64` operation lane by lane: IEEE-754 rounds `+ − × ÷ √`
//! exactly, Rust never contracts `a·b + c` into a fused multiply-add, so a lane of [`F8`]
//! computes the same bits as the scalar code, on any instruction set. Branches of the laws
//! become [`Real::select`]s over [`Real::Mask`]s; a law may guard work with [`Real::any`]
//! (taken for a scalar exactly when the scalar branch is).

use crate::core::vec3::V3;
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

/// [`Lanes::N`] lanes held in the registers of some instruction set, loaded from and stored to
/// lanes `at..at + N` of the [`F8`] form that link data is kept in (N divides [`W`]).
pub trait Lanes: Real {
    /// Lanes per value.
    const N: usize;
    /// Lane l is f(l).
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// From lanes `at..at + N` of x.
    fn load(x: &F8, at: usize) -> Self;
    /// Into lanes `at..at + N` of x.
    fn store(self, x: &mut F8, at: usize);
    /// Lane l set where bit l is.
    fn mask_of(bits: u8) -> Self::Mask;
    /// Bit l set where lane l is.
    fn bits(m: Self::Mask) -> u8;
    /// Hands row l = (lane l of v[0], v[1], v[2], v[3]) to `put(l, row)`, for every lane: the
    /// transpose that writes lanes into per-item records of four numbers.
    fn rows(v: [Self; 4], put: impl FnMut(usize, [f64; 4]));
    /// Component c of `x[l]` in lane l of value c, for l < x.len() ≤ N (the lanes past repeat
    /// the last): the transpose that reads consecutive 3-vectors.
    #[inline(always)]
    fn load3(x: &[V3]) -> [Self; 3] {
        let m = x.len() - 1;
        let c = |k: usize| Self::from_fn(|l| x[l.min(m)][k]);
        [c(0), c(1), c(2)]
    }
    /// Lane l of the three values into `x[l]`, for l < x.len() ≤ N: the transpose that writes
    /// consecutive 3-vectors.
    #[inline(always)]
    fn store3(v: [Self; 3], x: &mut [V3]) {
        Self::rows([v[0], v[1], v[2], v[2]], |l, r| {
            if l < x.len() {
                x[l] = [r[0], r[1], r[2]];
            }
        })
    }
}

impl Lanes for F8 {
    const N: usize = W;
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F8(std::array::from_fn(f))
    }
    #[inline(always)]
    fn load(x: &F8, at: usize) -> Self {
        debug_assert_eq!(at, 0);
        *x
    }
    #[inline(always)]
    fn store(self, x: &mut F8, at: usize) {
        debug_assert_eq!(at, 0);
        *x = self;
    }
    #[inline(always)]
    fn mask_of(bits: u8) -> M8 {
        M8::from_fn(|l| bits >> l & 1 != 0)
    }
    #[inline(always)]
    fn bits(m: M8) -> u8 {
        (0..W).fold(0, |b, l| b | (m.get(l) as u8) << l)
    }
    #[inline(always)]
    fn rows(v: [F8; 4], mut put: impl FnMut(usize, [f64; 4])) {
        for l in 0..W {
            put(l, v.map(|x| x.0[l]));
        }
    }
}

/// Components of x[rows[l]] in lane l (lanes past [`Lanes::N`] ignored).
#[inline(always)]
pub fn gather3<T: Lanes>(x: &[V3], rows: &[usize; W]) -> [T; 3] {
    [
        T::from_fn(|l| x[rows[l]][0]),
        T::from_fn(|l| x[rows[l]][1]),
        T::from_fn(|l| x[rows[l]][2]),
    ]
}

/// Lane l of a vector of lanes.
#[inline(always)]
pub fn lane(x: &[F8; 3], l: usize) -> V3 {
    [x[0].0[l], x[1].0[l], x[2].0[l]]
}

/// Asks for the cache lines of `*b` (a hint: no effect on results).
#[inline(always)]
pub fn prefetch<B>(b: *const B) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = b as *const i8;
        for line in 0..std::mem::size_of::<B>().div_ceil(64) {
            // SAFETY: a prefetch never faults
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = b;
}

/// Lanes in AVX registers, with the operations written as AVX intrinsics (what LLVM makes of
/// [`F8`]'s arrays shuffles lanes and spills more): [`avx::A4`] in one register, [`avx::A8`] in
/// two.
///
/// Only for code compiled with AVX2 enabled and run after detecting it: its operations are
/// AVX instructions. The comparisons are the ordered, quiet ones of `<`, `>`, `≥` and the
/// unordered one of `≠`, so every lane gives the scalar bits; `max` returns the other operand
/// for a NaN as `f64::max` does (for +0 against −0 either may come back, as for `f64::max`).
#[cfg(target_arch = "x86_64")]
pub mod avx {
    use super::{Lanes, Real, F8, V3};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// 4·R f64 lanes in R registers.
    #[derive(Clone, Copy, Debug)]
    pub struct Av<const R: usize>(pub [__m256d; R]);

    /// 4·R lane masks (all bits set or clear).
    #[derive(Clone, Copy, Debug)]
    pub struct Am<const R: usize>(pub [__m256d; R]);

    /// Four lanes.
    pub type A4 = Av<1>;
    /// Eight lanes.
    pub type A8 = Av<2>;

    /// The lanes as numbers, in order (lane 4·r + q is element q of register r).
    fn lanes<const R: usize>(x: [__m256d; R]) -> Vec<f64> {
        let mut v = Vec::with_capacity(4 * R);
        for r in x {
            let mut a = [0.0; 4];
            // SAFETY: four f64 into a
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), r) };
            v.extend_from_slice(&a);
        }
        v
    }

    // The registers of a value, `$e` for each `$r` in 0..R: a loop in the caller's body, no
    // closure, so that the intrinsics inline into the AVX2 function that inlines the operation
    // (a closure does not inherit its target features: its intrinsics would be calls).
    macro_rules! regs {
        (|$r:ident| $e:expr) => {{
            // SAFETY: see Av: compiled with and run on AVX2
            let mut out = [unsafe { _mm256_setzero_pd() }; R];
            for $r in 0..R {
                out[$r] = $e;
            }
            out
        }};
    }

    macro_rules! each {
        ($a:expr, $b:expr, $f:ident) => {{
            let (a, b) = ($a, $b);
            // SAFETY: see Av: compiled with and run on AVX2
            regs!(|r| unsafe { $f(a[r], b[r]) })
        }};
    }

    impl<const R: usize> Default for Av<R> {
        fn default() -> Self {
            Av::splat(0.0)
        }
    }
    impl<const R: usize> Default for Am<R> {
        fn default() -> Self {
            Av::<R>::mask(false)
        }
    }
    impl<const R: usize> PartialEq for Av<R> {
        fn eq(&self, o: &Self) -> bool {
            lanes(self.0) == lanes(o.0)
        }
    }
    impl<const R: usize> PartialEq for Am<R> {
        fn eq(&self, o: &Self) -> bool {
            let bits = |x: [__m256d; R]| lanes(x).into_iter().map(f64::to_bits).collect::<Vec<_>>();
            bits(self.0) == bits(o.0)
        }
    }

    macro_rules! op {
        ($t:ident, $tr:ident, $f:ident, $intr:ident) => {
            impl<const R: usize> $tr for $t<R> {
                type Output = $t<R>;
                #[inline(always)]
                fn $f(self, o: $t<R>) -> $t<R> {
                    $t(each!(self.0, o.0, $intr))
                }
            }
        };
    }
    op!(Av, Add, add, _mm256_add_pd);
    op!(Av, Sub, sub, _mm256_sub_pd);
    op!(Av, Mul, mul, _mm256_mul_pd);
    op!(Av, Div, div, _mm256_div_pd);
    op!(Am, BitAnd, bitand, _mm256_and_pd);
    op!(Am, BitOr, bitor, _mm256_or_pd);

    #[inline(always)]
    fn ones<const R: usize>() -> [__m256d; R] {
        [unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(-1)) }; R]
    }

    impl<const R: usize> Neg for Av<R> {
        type Output = Av<R>;
        #[inline(always)]
        fn neg(self) -> Av<R> {
            let s = [unsafe { _mm256_set1_pd(-0.0) }; R];
            Av(each!(self.0, s, _mm256_xor_pd))
        }
    }
    impl<const R: usize> Not for Am<R> {
        type Output = Am<R>;
        #[inline(always)]
        fn not(self) -> Am<R> {
            Am(each!(self.0, ones::<R>(), _mm256_xor_pd))
        }
    }

    #[inline(always)]
    fn cmp<const C: i32, const R: usize>(a: Av<R>, b: Av<R>) -> Am<R> {
        Am(regs!(|r| unsafe { _mm256_cmp_pd::<C>(a.0[r], b.0[r]) }))
    }

    #[inline(always)]
    fn blend<const R: usize>(m: [__m256d; R], a: [__m256d; R], b: [__m256d; R]) -> [__m256d; R] {
        regs!(|r| unsafe { _mm256_blendv_pd(b[r], a[r], m[r]) })
    }

    impl<const R: usize> Real for Av<R> {
        type Mask = Am<R>;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Av([unsafe { _mm256_set1_pd(x) }; R])
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            let x = self.0;
            Av(regs!(|r| unsafe { _mm256_sqrt_pd(x[r]) }))
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // _mm256_max_pd returns its second operand when either is NaN: put `self` back
            // where `o` is NaN
            let m = Av(each!(self.0, o.0, _mm256_max_pd));
            Av::select(cmp::<_CMP_UNORD_Q, R>(o, o), self, m)
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Am<R> {
            cmp::<_CMP_LT_OQ, R>(self, o)
        }
        #[inline(always)]
        fn gt(self, o: Self) -> Am<R> {
            cmp::<_CMP_GT_OQ, R>(self, o)
        }
        #[inline(always)]
        fn ge(self, o: Self) -> Am<R> {
            cmp::<_CMP_GE_OQ, R>(self, o)
        }
        #[inline(always)]
        fn ne(self, o: Self) -> Am<R> {
            cmp::<_CMP_NEQ_UQ, R>(self, o)
        }
        #[inline(always)]
        fn select(m: Am<R>, a: Self, b: Self) -> Self {
            Av(blend(m.0, a.0, b.0))
        }
        #[inline(always)]
        fn select_mask(m: Am<R>, a: Am<R>, b: Am<R>) -> Am<R> {
            Am(blend(m.0, a.0, b.0))
        }
        #[inline(always)]
        fn any(m: Am<R>) -> bool {
            Av::<R>::bits(m) != 0
        }
        #[inline(always)]
        fn mask(b: bool) -> Am<R> {
            Am(if b {
                ones::<R>()
            } else {
                [unsafe { _mm256_setzero_pd() }; R]
            })
        }
    }

    impl<const R: usize> Lanes for Av<R> {
        const N: usize = 4 * R;
        #[inline(always)]
        fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
            Av(regs!(|r| {
                let x = [f(4 * r), f(4 * r + 1), f(4 * r + 2), f(4 * r + 3)];
                unsafe { _mm256_set_pd(x[3], x[2], x[1], x[0]) }
            }))
        }
        #[inline(always)]
        fn load(x: &F8, at: usize) -> Self {
            let p = x.0[at..at + 4 * R].as_ptr();
            // SAFETY: 4·R f64 from p (the slice above)
            Av(regs!(|r| unsafe { _mm256_loadu_pd(p.add(4 * r)) }))
        }
        #[inline(always)]
        fn store(self, x: &mut F8, at: usize) {
            let p = x.0[at..at + 4 * R].as_mut_ptr();
            for (r, v) in self.0.into_iter().enumerate() {
                // SAFETY: 4·R f64 to p (the slice above)
                unsafe { _mm256_storeu_pd(p.add(4 * r), v) };
            }
        }
        #[inline(always)]
        fn mask_of(bits: u8) -> Am<R> {
            unsafe {
                let v = _mm256_set1_epi64x(bits as i64);
                Am(std::array::from_fn(|r| {
                    let q = 4 * r as i64;
                    let sel = _mm256_set_epi64x(8 << q, 4 << q, 2 << q, 1 << q);
                    _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(v, sel), sel))
                }))
            }
        }
        #[inline(always)]
        fn bits(m: Am<R>) -> u8 {
            let mut b = 0;
            for r in 0..R {
                b |= (unsafe { _mm256_movemask_pd(m.0[r]) } << (4 * r)) as u8;
            }
            b
        }
        #[inline(always)]
        fn load3(x: &[V3]) -> [Self; 3] {
            if x.len() < 4 * R {
                let m = x.len() - 1;
                let c = |k: usize| Self::from_fn(|l| x[l.min(m)][k]);
                return [c(0), c(1), c(2)];
            }
            let zero = unsafe { _mm256_setzero_pd() };
            let (mut xs, mut ys, mut zs) = ([zero; R], [zero; R], [zero; R]);
            let parts = xs.iter_mut().zip(&mut ys).zip(&mut zs);
            for (rows, ((vx, vy), vz)) in x[..4 * R].chunks_exact(4).zip(parts) {
                // SAFETY: see Av; the 12 numbers of the four rows: [x0 y0 | x2 y2],
                // [z0 x1 | z2 x3], [y1 z1 | y3 z3], then a shuffle each
                unsafe {
                    let q = rows.as_ptr() as *const f64;
                    macro_rules! half {
                        ($a:expr, $b:expr) => {
                            _mm256_insertf128_pd::<1>(
                                _mm256_castpd128_pd256(_mm_loadu_pd(q.add($a))),
                                _mm_loadu_pd(q.add($b)),
                            )
                        };
                    }
                    let (r0, r1, r2) = (half!(0, 6), half!(2, 8), half!(4, 10));
                    *vx = _mm256_shuffle_pd::<0b1010>(r0, r1);
                    *vy = _mm256_shuffle_pd::<0b0101>(r0, r2);
                    *vz = _mm256_shuffle_pd::<0b1010>(r1, r2);
                }
            }
            [Av(xs), Av(ys), Av(zs)]
        }
        #[inline(always)]
        fn store3(v: [Self; 3], x: &mut [V3]) {
            if x.len() < 4 * R {
                return Self::rows([v[0], v[1], v[2], v[2]], |l, r| {
                    if l < x.len() {
                        x[l] = [r[0], r[1], r[2]];
                    }
                });
            }
            for (r, rows) in x[..4 * R].chunks_exact_mut(4).enumerate() {
                // SAFETY: see Av; the inverse of load3, into the four rows
                unsafe {
                    let q = rows.as_mut_ptr() as *mut f64;
                    let [a, b, c] = [v[0].0[r], v[1].0[r], v[2].0[r]];
                    let r0 = _mm256_shuffle_pd::<0b0000>(a, b);
                    let r1 = _mm256_shuffle_pd::<0b1010>(c, a);
                    let r2 = _mm256_shuffle_pd::<0b1111>(b, c);
                    for (x, at) in [(r0, 0), (r1, 2), (r2, 4)] {
                        _mm_storeu_pd(q.add(at), _mm256_castpd256_pd128(x));
                        _mm_storeu_pd(q.add(at + 6), _mm256_extractf128_pd::<1>(x));
                    }
                }
            }
        }
        #[inline(always)]
        fn rows(v: [Self; 4], mut put: impl FnMut(usize, [f64; 4])) {
            for r in 0..R {
                // SAFETY: see Av; a 4 × 4 transpose of register r of the four values
                unsafe {
                    let [a, b, c, d] = v.map(|x| x.0[r]);
                    let (ab0, ab1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
                    let (cd0, cd1) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
                    let t = [
                        _mm256_permute2f128_pd::<0x20>(ab0, cd0),
                        _mm256_permute2f128_pd::<0x20>(ab1, cd1),
                        _mm256_permute2f128_pd::<0x31>(ab0, cd0),
                        _mm256_permute2f128_pd::<0x31>(ab1, cd1),
                    ];
                    for (q, x) in t.into_iter().enumerate() {
                        let mut row = [0.0; 4];
                        _mm256_storeu_pd(row.as_mut_ptr(), x);
                        put(4 * r + q, row);
                    }
                }
            }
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
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        avx_lanes::<avx::A8>();
        avx_lanes::<avx::A4>();
    }

    /// The operations of `A` on lanes 0..W, [`Lanes::N`] at a time, against [`F8`]'s.
    #[cfg(target_arch = "x86_64")]
    fn avx_lanes<A: Lanes>() {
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
        let bits = |v: F8| v.0.map(f64::to_bits);
        let n = A::N;
        let part = |b: u8, at: usize| ((b as u16 >> at) & ((1 << n) - 1)) as u8;
        // each operation on every part of the lanes, into one F8
        let on = |f: &dyn Fn(A, A) -> A| {
            let mut out = F8::default();
            for at in (0..W).step_by(n) {
                f(A::load(&xs, at), A::load(&ys, at)).store(&mut out, at);
            }
            out
        };
        let masks = |f: &dyn Fn(A, A) -> A::Mask| {
            (0..W).step_by(n).fold(0u8, |b, at| {
                b | A::bits(f(A::load(&xs, at), A::load(&ys, at))) << at
            })
        };
        for (v, s) in [
            (on(&|x, y| x + y), xs + ys),
            (on(&|x, y| x - y), xs - ys),
            (on(&|x, y| x * y), xs * ys),
            (on(&|x, y| x / y), xs / ys),
            (on(&|x, _| -x), -xs),
            (on(&|x, _| x.sqrt()), xs.sqrt()),
            (on(&|x, y| x.max(y)), xs.max(ys)),
            (
                on(&|x, y| A::select(x.lt(y), x, y)),
                F8::select(xs.lt(ys), xs, ys),
            ),
            (
                on(&|x, y| A::select(x.ge(y), x, y)),
                F8::select(xs.ge(ys), xs, ys),
            ),
        ] {
            assert_eq!(bits(v), bits(s));
        }
        let mut built = F8::default();
        for at in (0..W).step_by(n) {
            A::from_fn(|l| xs.0[at + l] * 2.0).store(&mut built, at);
        }
        assert_eq!(bits(built), bits(F8::from_fn(|l| xs.0[l] * 2.0)));
        for (m, s) in [
            (masks(&|x, y| x.gt(y)), xs.gt(ys)),
            (masks(&|x, y| x.ne(y)), xs.ne(ys)),
            (
                masks(&|x, y| !x.lt(y) & x.ge(y) | x.gt(y)),
                !xs.lt(ys) & xs.ge(ys) | xs.gt(ys),
            ),
        ] {
            assert_eq!(m, F8::bits(s));
        }
        for b in [0u8, 1, 0x81, 0x5a, 0xff] {
            for at in (0..W).step_by(n) {
                assert_eq!(A::bits(A::mask_of(part(b, at))), part(b, at));
            }
            assert_eq!(F8::bits(F8::mask_of(b)), b);
        }
        assert!(A::any(A::mask(true)) && !A::any(A::mask(false)));
        let (mut got, mut want) = (vec![[0.0; 4]; W], vec![[0.0; 4]; W]);
        let v4 = |x: F8, s: f64| F8::from_fn(|l| x.0[l] * s);
        let vs = [v4(xs, 1.0), v4(ys, 2.0), v4(xs, -3.0), v4(ys, 0.5)];
        for at in (0..W).step_by(n) {
            A::rows(vs.map(|x| A::load(&x, at)), |l, r| got[at + l] = r);
        }
        F8::rows(vs, |l, r| want[l] = r);
        let rb = |v: &Vec<[f64; 4]>| {
            v.iter()
                .flat_map(|r| r.map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(rb(&got), rb(&want));
        assert_eq!(want[2], [3e-300, -6e-300, -9e-300, -1.5e-300]);
        // consecutive 3-vectors, whole parts and a short one
        let rows3: Vec<V3> = (0..W).map(|l| [xs.0[l], ys.0[l], xs.0[l] * -2.0]).collect();
        for len in [n, n - 1, 1] {
            let (got, want) = (A::load3(&rows3[..len]), F8::load3(&rows3[..len]));
            for c in 0..3 {
                let mut g = F8::default();
                got[c].store(&mut g, 0);
                assert_eq!(bits(g)[..n], bits(want[c])[..n], "load3 of {len}");
            }
            let (mut a, mut b) = (vec![[7.0; 3]; n], vec![[7.0; 3]; n]);
            A::store3(got, &mut a[..len]);
            F8::store3(want, &mut b[..len]);
            let rb3 = |v: &Vec<V3>| {
                v.iter()
                    .flat_map(|r| r.map(f64::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(rb3(&a), rb3(&b), "store3 of {len}");
            assert_eq!(rb3(&a)[..3 * len], rb3(&rows3[..len].to_vec())[..]);
        }
    }
}

//! Minimal 3-vector arithmetic on `[f64; 3]`, the storage type of every per-DE field, and on
//! `[F8; 3]`, eight 3-vectors side by side (any [`Real`]). Written out component by component
//! so the hot loops compile to straight-line code and the operation order (hence the bits) is
//! fixed.

use crate::core::lanes::Real;

/// A 3-vector.
pub type V3 = [f64; 3];

/// a + b
#[inline(always)]
pub fn add<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// a − b
#[inline(always)]
pub fn sub<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// s·a
#[inline(always)]
pub fn scale<T: Real>(a: [T; 3], s: T) -> [T; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// a·b
#[inline(always)]
pub fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// a × b
#[inline(always)]
pub fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// |a|²
#[inline(always)]
pub fn norm2<T: Real>(a: [T; 3]) -> T {
    dot(a, a)
}
/// `a` where `m`, else `b`.
#[inline(always)]
pub fn select<T: Real>(m: T::Mask, a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        T::select(m, a[0], b[0]),
        T::select(m, a[1], b[1]),
        T::select(m, a[2], b[2]),
    ]
}
/// Every component finite.
#[inline(always)]
pub fn is_finite(a: V3) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[2].is_finite()
}

//! Small dense matrices and rotations for the kernels that need them (the critical time step,
//! FE element kernels, coupling operators): nalgebra's fixed-size types, and the conversions
//! from and to the `[f64; 3]` of the field-per-array stores. The DE pair kernels keep
//! [`super::vec3`] and [`super::lanes`], whose operation order (hence bits) is tested lane by
//! lane.

use super::vec3::V3;

/// A column 3-vector.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 matrix.
pub type Mat3 = nalgebra::Matrix3<f64>;
/// A fixed-size R×C matrix.
pub type Mat<const R: usize, const C: usize> = nalgebra::SMatrix<f64, R, C>;

/// `[f64; 3]` as a column vector.
#[inline(always)]
pub fn vec3(a: V3) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// The cross-product matrix [a]×, with [a]×·b = a × b.
#[inline(always)]
pub fn skew(a: Vec3) -> Mat3 {
    a.cross_matrix()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_is_the_cross_product() {
        let (a, b) = (vec3([1.0, -2.0, 0.5]), vec3([0.3, 4.0, -1.0]));
        assert_eq!(skew(a) * b, a.cross(&b));
    }
}

//! Helpers shared by the unit tests of this layer.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};

use crate::angle::wrap_angle;

/// Central-difference Jacobian of `f` at `x` (`N` inputs, `M` outputs), with `diff` giving
/// the output difference (to wrap angles).
pub(crate) fn fd_jacobian<const N: usize, const M: usize>(
    x: &SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    diff: impl Fn(&SVector<f64, M>, &SVector<f64, M>) -> SVector<f64, M>,
) -> SMatrix<f64, M, N> {
    let h = 1e-6;
    let mut j = SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let mut plus = *x;
        let mut minus = *x;
        plus[k] += h;
        minus[k] -= h;
        j.set_column(k, &(diff(&f(&plus), &f(&minus)) / (2.0 * h)));
    }
    j
}

/// Pose difference with the heading wrapped.
pub(crate) fn pose_difference(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let d = a - b;
    Vector3::new(d.x, d.y, wrap_angle(d.z))
}

/// Range-bearing difference with the bearing wrapped.
pub(crate) fn measurement_difference(a: &Vector2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let d = a - b;
    Vector2::new(d.x, wrap_angle(d.y))
}

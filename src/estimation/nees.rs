//! Normalised estimation error squared (NEES), the standard consistency statistic of a filter.

use nalgebra::{Matrix2, Matrix3, Point2, Vector3};

use crate::angle::wrap_angle;
use crate::error::{Error, Result, ensure_finite};

/// The pose error $\hat x - x$ with the heading difference wrapped to $(-\pi, \pi]$.
pub fn pose_error(estimate: &Vector3<f64>, truth: &Vector3<f64>) -> Vector3<f64> {
    let e = estimate - truth;
    Vector3::new(e.x, e.y, wrap_angle(e.z))
}

/// The pose NEES $e^\top P^{-1} e$ with $e$ = [`pose_error`]. For a consistent filter it is
/// distributed as $\chi^2_3$ (mean 3).
///
/// ```
/// use coverage_control::estimation::pose_nees;
/// use nalgebra::{Matrix3, Vector3};
///
/// let nees = pose_nees(&Vector3::new(0.1, 0.0, 0.0), &Matrix3::from_diagonal_element(0.01), &Vector3::zeros())?;
/// assert!((nees - 1.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositiveDefinite`] if `covariance` is not positive definite;
/// [`Error::NonFinite`] if the NEES is not finite (a NaN or overflowing error).
pub fn pose_nees(
    estimate: &Vector3<f64>,
    covariance: &Matrix3<f64>,
    truth: &Vector3<f64>,
) -> Result<f64> {
    let e = pose_error(estimate, truth);
    let chol = covariance
        .cholesky()
        .ok_or_else(|| Error::NotPositiveDefinite {
            what: "pose covariance".into(),
        })?;
    // A NaN or overflowing error is an error, not a statistic.
    ensure_finite("pose NEES", e.dot(&chol.solve(&e)))
}

/// The position NEES $e^\top \Sigma^{-1} e$, $e = \hat p - p$; $\chi^2_2$ for a consistent
/// filter.
///
/// # Errors
/// [`Error::NotPositiveDefinite`] if `covariance` is not positive definite;
/// [`Error::NonFinite`] if the NEES is not finite.
pub fn position_nees(
    estimate: &Point2<f64>,
    covariance: &Matrix2<f64>,
    truth: &Point2<f64>,
) -> Result<f64> {
    let e = estimate - truth;
    let chol = covariance
        .cholesky()
        .ok_or_else(|| Error::NotPositiveDefinite {
            what: "position covariance".into(),
        })?;
    ensure_finite("position NEES", e.dot(&chol.solve(&e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nees_closed_forms() {
        let p = Matrix3::new(0.04, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0025);
        let truth = Vector3::new(1.0, 2.0, 3.1);
        // Heading error across the branch cut: 3.1 vs -3.13 is 0.0532 apart.
        let est = Vector3::new(1.2, 1.9, -3.13);
        let dth = wrap_angle(-3.13 - 3.1);
        let expect = 0.04 / 0.04 + 0.01 / 0.01 + dth * dth / 0.0025;
        assert!((pose_nees(&est, &p, &truth).unwrap() - expect).abs() < 1e-9);
        assert!(pose_nees(&est, &Matrix3::zeros(), &truth).is_err());
        let s = Matrix2::new(2.0, 1.0, 1.0, 2.0);
        let e = Point2::new(1.0, 1.0);
        // eᵀ S⁻¹ e with S⁻¹ = [[2,-1],[-1,2]]/3: (2 - 2 + 2)/3.
        assert!((position_nees(&e, &s, &Point2::origin()).unwrap() - 2.0 / 3.0).abs() < 1e-12);
    }
}

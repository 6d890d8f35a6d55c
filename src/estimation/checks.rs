//! Crate-private validation of the small covariance matrices the models are given.

use nalgebra::{Matrix2, Matrix3, SMatrix};

use crate::error::{Error, Result};

/// Relative asymmetry tolerated in a caller's covariance before it is rejected.
const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// The largest covariance entry accepted. No meaningful variance is near it (a standard
/// deviation of 10¹⁵ units), and beyond it the filter's products overflow or lose every digit
/// to cancellation (negative variances).
pub(crate) const MAX_COVARIANCE_ENTRY: f64 = 1e30;

/// Checks that `m` is finite and symmetric (to a relative tolerance) and returns its exact
/// symmetrisation.
fn symmetric<const D: usize>(what: &str, m: &SMatrix<f64, D, D>) -> Result<SMatrix<f64, D, D>> {
    for (k, v) in m.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                what: format!("{what} entry {k}"),
                value: *v,
            });
        }
    }
    let scale = m.amax().max(f64::MIN_POSITIVE);
    if scale > MAX_COVARIANCE_ENTRY {
        return Err(Error::InvalidParameter {
            name: what.into(),
            reason: format!(
                "an entry of magnitude {scale:e} exceeds {MAX_COVARIANCE_ENTRY:e}: no meaningful \
                 variance is that large"
            ),
        });
    }
    if (m - m.transpose()).amax() > SYMMETRY_TOLERANCE * scale {
        return Err(Error::NotPositiveDefinite { what: what.into() });
    }
    Ok((m + m.transpose()) * 0.5)
}

/// A finite, symmetric, positive definite 2×2 matrix (symmetrised), or
/// [`Error::NotPositiveDefinite`].
pub(crate) fn positive_definite2(what: &str, m: &Matrix2<f64>) -> Result<Matrix2<f64>> {
    let s = symmetric(what, m)?;
    if s.cholesky().is_none() {
        return Err(Error::NotPositiveDefinite { what: what.into() });
    }
    Ok(s)
}

/// A finite, symmetric, positive semi-definite 2×2 matrix (symmetrised).
pub(crate) fn positive_semidefinite2(what: &str, m: &Matrix2<f64>) -> Result<Matrix2<f64>> {
    let s = symmetric(what, m)?;
    // Sylvester's criterion for semi-definiteness of a 2×2 matrix.
    if s.m11 < 0.0 || s.m22 < 0.0 || s.m11 * s.m22 - s.m12 * s.m12 < -1e-12 * s.amax().powi(2) {
        return Err(Error::NotPositiveDefinite { what: what.into() });
    }
    Ok(s)
}

/// A finite, symmetric, positive semi-definite 3×3 matrix (symmetrised).
pub(crate) fn positive_semidefinite3(what: &str, m: &Matrix3<f64>) -> Result<Matrix3<f64>> {
    let s = symmetric(what, m)?;
    let eig = s.symmetric_eigenvalues();
    if eig.min() < -1e-12 * s.amax() {
        return Err(Error::NotPositiveDefinite { what: what.into() });
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_and_rejects() {
        assert!(positive_definite2("r", &Matrix2::new(1.0, 0.2, 0.2, 1.0)).is_ok());
        assert!(positive_definite2("r", &Matrix2::new(1.0, 0.0, 0.0, 0.0)).is_err());
        assert!(positive_definite2("r", &Matrix2::new(1.0, 0.5, 0.0, 1.0)).is_err());
        assert!(positive_semidefinite2("q", &Matrix2::zeros()).is_ok());
        assert!(positive_semidefinite2("q", &Matrix2::new(1.0, 2.0, 2.0, 1.0)).is_err());
        assert!(positive_semidefinite2("q", &Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)).is_err());
        assert!(positive_semidefinite3("p", &Matrix3::zeros()).is_ok());
        assert!(positive_semidefinite3("p", &Matrix3::from_diagonal_element(-1.0)).is_err());
        // Finite but meaningless: refused before it can overflow the filter.
        assert!(positive_semidefinite3("p", &Matrix3::from_diagonal_element(1e300)).is_err());
        assert!(positive_semidefinite2("q", &Matrix2::from_diagonal_element(1e31)).is_err());
        assert!(positive_semidefinite3("p", &Matrix3::from_diagonal_element(1e29)).is_ok());
    }
}

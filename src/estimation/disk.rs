//! From a position covariance to an uncertainty disk.

use nalgebra::Matrix2;

use super::checks::positive_semidefinite2;
use crate::error::{Error, Result};

/// The quantile of the $\chi^2$ distribution with 2 degrees of freedom at probability `p`,
/// $\chi^2_2(p) = -2\ln(1 - p)$ (closed form: that distribution is exponential with mean 2).
///
/// ```
/// use coverage_control::estimation::chi_squared_2_quantile;
///
/// assert!((chi_squared_2_quantile(0.99)? - 9.2103).abs() < 1e-4);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] unless $0 < p < 1$.
pub fn chi_squared_2_quantile(p: f64) -> Result<f64> {
    if !(p > 0.0 && p < 1.0) {
        return Err(Error::InvalidParameter {
            name: "probability".into(),
            reason: format!("must lie in (0, 1), got {p}"),
        });
    }
    Ok(-2.0 * (-p).ln_1p())
}

/// The largest eigenvalue of a symmetric 2×2 matrix, in closed form.
pub(crate) fn largest_eigenvalue2(m: &Matrix2<f64>) -> f64 {
    let half_trace = 0.5 * (m.m11 + m.m22);
    let half_gap = 0.5 * (m.m11 - m.m22);
    half_trace + half_gap.hypot(m.m12)
}

/// The radius of the disk about the mean position that holds the true position with
/// probability at least `confidence` under a Gaussian belief with covariance
/// `position_covariance`: $r = \sqrt{\chi^2_2(p)\thinspace \lambda_{\max}(\Sigma)}$.
///
/// The confidence ellipse $\lbrace e : e^\top\Sigma^{-1}e \le \chi^2_2(p)\rbrace $ has semi-major axis
/// $r$, so the disk contains it.
///
/// ```
/// use coverage_control::estimation::uncertainty_radius;
/// use nalgebra::Matrix2;
///
/// let r = uncertainty_radius(&Matrix2::new(0.04, 0.0, 0.0, 0.01), 0.99)?;
/// assert!((r - (9.2103f64 * 0.04).sqrt()).abs() < 1e-4);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a confidence outside $(0, 1)$;
/// [`Error::NonFinite`] or [`Error::NotPositiveDefinite`] for a matrix that is not finite,
/// symmetric and positive semi-definite.
pub fn uncertainty_radius(position_covariance: &Matrix2<f64>, confidence: f64) -> Result<f64> {
    let quantile = chi_squared_2_quantile(confidence)?;
    let cov = positive_semidefinite2("position covariance", position_covariance)?;
    Ok((quantile * largest_eigenvalue2(&cov).max(0.0)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use statrs::distribution::{ChiSquared, ContinuousCDF};

    use crate::estimation::noise::{sample_with_sqrt, sqrt_psd2};

    #[test]
    fn quantile_matches_statrs() {
        let chi2 = ChiSquared::new(2.0).unwrap();
        for p in [1e-9, 0.1, 0.5, 0.9, 0.99, 0.999_999] {
            let q = chi_squared_2_quantile(p).unwrap();
            assert!((chi2.cdf(q) - p).abs() < 1e-12, "{p}");
        }
        for p in [0.0, 1.0, -0.1, f64::NAN] {
            assert!(chi_squared_2_quantile(p).is_err());
        }
    }

    #[test]
    fn eigenvalue_matches_nalgebra() {
        let m = Matrix2::new(2.0, 0.7, 0.7, 0.3);
        let e = m.symmetric_eigenvalues();
        assert!((largest_eigenvalue2(&m) - e.max()).abs() < 1e-14);
    }

    #[test]
    fn disk_holds_at_least_the_confidence() {
        let cov = Matrix2::new(0.5, 0.3, 0.3, 0.4);
        let p = 0.9;
        let r = uncertainty_radius(&cov, p).unwrap();
        let l = sqrt_psd2(&cov);
        let mut rng = StdRng::seed_from_u64(3);
        let n = 100_000;
        let inside = (0..n)
            .filter(|_| sample_with_sqrt(&l, &mut rng).norm() <= r)
            .count();
        // At least p, up to three standard errors of sampling.
        assert!(inside as f64 / f64::from(n) > p - 3.0 * (p * (1.0 - p) / f64::from(n)).sqrt());
        // An isotropic covariance makes the bound exact.
        let iso = uncertainty_radius(&Matrix2::from_diagonal_element(0.25), p).unwrap();
        assert!((iso - 0.5 * chi_squared_2_quantile(p).unwrap().sqrt()).abs() < 1e-15);
        assert!(uncertainty_radius(&Matrix2::new(1.0, 2.0, 2.0, 1.0), p).is_err());
    }
}

//! The coverage cost H(P, W) and its expectation under Gaussian beliefs about the positions.

use nalgebra::{Matrix2, Point2, Vector2};

use super::density::Density;
use super::integrate::moments;
use super::moments::Moments;
use super::region::StarShaped;
use crate::error::{Error, Result, ensure_finite, ensure_finite_point};

fn check_len(what: &str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what: what.into(),
            expected,
            got,
        })
    }
}

/// Checks that Σ is finite, symmetric and positive semi-definite.
fn check_covariance(index: usize, s: &Matrix2<f64>) -> Result<()> {
    // The message is only formatted for a bad entry: this runs once per robot and step.
    if let Some((k, v)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        ensure_finite(format!("covariance {index} entry {k}"), *v)?;
    }
    let scale = s.abs().max();
    let tol = 1e-12 * scale;
    let psd = (s[(0, 1)] - s[(1, 0)]).abs() <= tol
        && s[(0, 0)] >= -tol
        && s[(1, 1)] >= -tol
        && s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)] >= -tol * scale;
    if psd {
        Ok(())
    } else {
        Err(Error::NotPositiveDefinite {
            what: format!("covariance {index}"),
        })
    }
}

/// One cell's expected cost $\int_W |q-\mu|^2\varphi + \operatorname{tr}(\Sigma)\thinspace m_W$ from its
/// precomputed moments: the expectation of $\int_W|q-p|^2\varphi$ over p ~ N(μ, Σ), since
/// $\mathbb E|q-p|^2 = |q-\mu|^2 + \operatorname{tr}\Sigma$.
///
/// Fails with [`Error::NonFinite`] for a non-finite mean or covariance entry or a cost that
/// overflows, and [`Error::NotPositiveDefinite`] for a covariance that is not symmetric
/// positive semi-definite.
pub fn expected_cell_cost(
    moments: &Moments,
    mean: &Point2<f64>,
    covariance: &Matrix2<f64>,
) -> Result<f64> {
    ensure_finite_point("mean", mean)?;
    check_covariance(0, covariance)?;
    let cost = moments.cost_about(mean) + covariance.trace() * moments.mass();
    // Finite inputs can still overflow (a mean 1e200 away): an error, not an infinite cost.
    crate::error::ensure_finite("expected cell cost", cost)
}

/// One cell's gradient of the expected cost with respect to the mean,
/// $2 m_W(\mu - c_W)$, from its precomputed moments (zero for a massless cell).
pub fn expected_cost_gradient_from_moments(moments: &Moments, mean: &Point2<f64>) -> Vector2<f64> {
    match moments.centroid() {
        Some(c) => (mean - c) * (2.0 * moments.mass()),
        None => Vector2::zeros(),
    }
}

/// The coverage cost $\mathcal H(P, W) = \sum_i \int_{W_i} |q - p_i|^2\varphi(q)\thinspace dq$ of cells
/// `cells[i]` served from `points[i]`.
///
/// Fails with [`Error::DimensionMismatch`] when the slices differ in length,
/// [`Error::NonFinite`] for a non-finite point, and as [`moments`] otherwise.
///
/// ```
/// use coverage_control::coverage::{Uniform, coverage_cost};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let left = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
/// let right = ConvexPolygon::rectangle(Point2::new(1.0, 0.0), Point2::new(2.0, 1.0))?;
/// let h = coverage_cost(&[left, right], &[Point2::new(0.5, 0.5), Point2::new(1.5, 0.5)],
///                       &Uniform::new())?;
/// // Each unit square about its centre: (1 + 1)/12.
/// assert!((h - 2.0 * 2.0 / 12.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn coverage_cost<R, D>(cells: &[R], points: &[Point2<f64>], density: &D) -> Result<f64>
where
    R: StarShaped,
    D: Density + ?Sized,
{
    check_len("points", cells.len(), points.len())?;
    let mut total = 0.0;
    for (i, (cell, p)) in cells.iter().zip(points).enumerate() {
        ensure_finite_point(format!("point {i}"), p)?;
        total += moments(cell, density)?.cost_about(p);
    }
    Ok(total)
}

/// The expected coverage cost under Gaussian beliefs pᵢ ~ N(μᵢ, Σᵢ) over guaranteed cells:
/// $\mathcal H(b) = \sum_i \big[\int_{gV_i} |q - \mu_i|^2\varphi + \operatorname{tr}(\Sigma_i)\thinspace  m_{gV_i}\big]$.
///
/// Fails with [`Error::DimensionMismatch`] when the slices differ in length, as
/// [`expected_cell_cost`] for a bad mean or covariance, and as [`moments`] otherwise.
///
/// ```
/// use coverage_control::coverage::{Uniform, expected_cost};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::{Matrix2, Point2};
///
/// let cell = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
/// let h = expected_cost(&[cell], &[Point2::new(0.5, 0.5)], &[Matrix2::identity() * 0.01],
///                       &Uniform::new())?;
/// assert!((h - (2.0 / 12.0 + 0.02)).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn expected_cost<R, D>(
    gv_cells: &[R],
    means: &[Point2<f64>],
    covariances: &[Matrix2<f64>],
    density: &D,
) -> Result<f64>
where
    R: StarShaped,
    D: Density + ?Sized,
{
    check_len("means", gv_cells.len(), means.len())?;
    check_len("covariances", gv_cells.len(), covariances.len())?;
    for (i, (mean, cov)) in means.iter().zip(covariances).enumerate() {
        ensure_finite_point(format!("mean {i}"), mean)?;
        check_covariance(i, cov)?;
    }
    let mut total = 0.0;
    for ((cell, mean), cov) in gv_cells.iter().zip(means).zip(covariances) {
        let m = moments(cell, density)?;
        total += m.cost_about(mean) + cov.trace() * m.mass();
    }
    Ok(total)
}

/// The gradient of [`expected_cost`] with respect to each mean: $2 m_{gV_i}(\mu_i - c_{gV_i})$
/// (zero for a massless cell). The covariances do not enter.
///
/// Fails with [`Error::DimensionMismatch`] when the slices differ in length,
/// [`Error::NonFinite`] for a non-finite mean, and as [`moments`] otherwise.
pub fn expected_cost_gradient<R, D>(
    gv_cells: &[R],
    means: &[Point2<f64>],
    density: &D,
) -> Result<Vec<Vector2<f64>>>
where
    R: StarShaped,
    D: Density + ?Sized,
{
    check_len("means", gv_cells.len(), means.len())?;
    for (i, mean) in means.iter().enumerate() {
        ensure_finite_point(format!("mean {i}"), mean)?;
    }
    gv_cells
        .iter()
        .zip(means)
        .map(|(cell, mean)| {
            Ok(expected_cost_gradient_from_moments(
                &moments(cell, density)?,
                mean,
            ))
        })
        .collect()
}

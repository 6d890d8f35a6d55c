//! The [`Density`] trait: a coverage weight φ ≥ 0 over the plane.

use nalgebra::Point2;

use super::cubature;
use super::moments::{FanAccumulator, Moments};
use crate::error::{Error, Result};

/// A triangle given by its three vertices, in either orientation.
pub type Triangle = [Point2<f64>; 3];

/// A coverage density: a non-negative importance weight φ(q) over the plane.
///
/// Densities are weights, not probability densities: they need not integrate to 1.
///
/// Only [`value`](Density::value) is required. Integrals over cells are built from
/// [`triangle_moments`](Density::triangle_moments), whose default is adaptive cubature of
/// `value` over the triangle (see the [module docs](super) for its error control); an
/// implementor that knows an exact or faster integral overrides it, as [`Uniform`](super::Uniform),
/// [`Gaussian`](super::Gaussian), [`GaussianMixture`](super::GaussianMixture) and
/// [`GridDensity`](super::GridDensity) do.
///
/// ```
/// use coverage_control::coverage::{Density, Gaussian};
/// use nalgebra::Point2;
///
/// // The paper's density exp(−|q − (2, 2)|²/25).
/// let phi = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
/// assert!((phi.value(&Point2::new(5.0, 6.0)) - (-1.0_f64).exp()).abs() < 1e-15);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub trait Density {
    /// φ(q). Must be finite and non-negative; integration fails with
    /// [`Error::InvalidDensity`] on any value that is not.
    fn value(&self, q: &Point2<f64>) -> f64;

    /// Moments of φ over one triangle (of either orientation; a degenerate one has zero
    /// moments), each to an estimated error of at most `rel_tol` times the integral of the
    /// absolute value of its integrand (for the mass: `rel_tol` × the mass).
    ///
    /// Because those bounds are relative to non-negative integrals, errors summed over the
    /// triangles of a fan stay within `rel_tol` of the whole cell's integrals.
    ///
    /// The default runs [adaptive triangle cubature](super) on [`value`](Density::value):
    /// [`Error::InvalidDensity`] for a negative or non-finite value met on the way,
    /// [`Error::NoConvergence`] if the tolerance is not reached within its subdivision budget.
    fn triangle_moments(&self, triangle: &Triangle, rel_tol: f64) -> Result<Moments> {
        cubature::triangle_moments(self, triangle, rel_tol)
    }

    /// Moments of φ over the polygon with counter-clockwise vertices `boundary`, star-shaped
    /// about `center`, to the accuracy [`moments_with_tolerance`](super::moments_with_tolerance)
    /// documents. Called by [`moments`](super::moments) with checked, finite input.
    ///
    /// The default fans the polygon into the triangles (centre, vₖ, vₖ₊₁) and sums their
    /// [`triangle_moments`](Density::triangle_moments) with their orientation's sign. An
    /// implementor that can integrate a whole polygon faster overrides it, as
    /// [`Gaussian`](super::Gaussian) does (one pass over the edges by Green's theorem).
    fn polygon_moments(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<Moments> {
        fan_moments(self, center, boundary, rel_tol)
    }

    /// The mass $\int_P \varphi$ alone over the same polygon, to a relative `rel_tol`. Called
    /// by [`mass`](super::mass) with checked, finite input.
    ///
    /// The default is the mass of [`polygon_moments`](Density::polygon_moments); an implementor
    /// that gets the mass cheaper than all moments overrides it, as
    /// [`Gaussian`](super::Gaussian) does.
    fn polygon_mass(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<f64> {
        Ok(self.polygon_moments(center, boundary, rel_tol)?.mass())
    }
}

/// The triangle fan of [`Density::polygon_moments`]: signed sum of the triangles
/// (centre, vₖ, vₖ₊₁), degenerate ones skipped.
pub(crate) fn fan_moments<D: Density + ?Sized>(
    density: &D,
    center: &Point2<f64>,
    boundary: &[Point2<f64>],
    rel_tol: f64,
) -> Result<Moments> {
    let n = boundary.len();
    if n < 3 {
        return Ok(Moments::zero());
    }
    let mut acc = FanAccumulator::new(*center);
    for k in 0..n {
        let tri: Triangle = [*center, boundary[k], boundary[(k + 1) % n]];
        let area2 = signed_area2(&tri);
        if area2 == 0.0 {
            continue;
        }
        let piece = density.triangle_moments(&tri, rel_tol)?;
        acc.add(&piece, area2.signum());
    }
    Ok(acc.finish())
}

/// Forwards every hook of [`Density`] through a pointer type, so an override on the pointee
/// (a faster polygon integral, say) is not lost behind the default.
macro_rules! forward_density {
    ($($pointer:ty),*) => {$(
        impl<D: Density + ?Sized> Density for $pointer {
            fn value(&self, q: &Point2<f64>) -> f64 {
                (**self).value(q)
            }

            fn triangle_moments(&self, triangle: &Triangle, rel_tol: f64) -> Result<Moments> {
                (**self).triangle_moments(triangle, rel_tol)
            }

            fn polygon_moments(
                &self,
                center: &Point2<f64>,
                boundary: &[Point2<f64>],
                rel_tol: f64,
            ) -> Result<Moments> {
                (**self).polygon_moments(center, boundary, rel_tol)
            }

            fn polygon_mass(
                &self,
                center: &Point2<f64>,
                boundary: &[Point2<f64>],
                rel_tol: f64,
            ) -> Result<f64> {
                (**self).polygon_mass(center, boundary, rel_tol)
            }
        }
    )*};
}

forward_density!(&D, Box<D>);

/// φ(q), checked: [`Error::InvalidDensity`] unless finite and non-negative.
pub(crate) fn checked_value<D: Density + ?Sized>(density: &D, q: &Point2<f64>) -> Result<f64> {
    let value = density.value(q);
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidDensity {
            x: q.x,
            y: q.y,
            value,
        })
    }
}

/// Twice the signed area of a triangle.
pub(crate) fn signed_area2(t: &Triangle) -> f64 {
    let (u, v) = (t[1] - t[0], t[2] - t[0]);
    u.x * v.y - u.y * v.x
}

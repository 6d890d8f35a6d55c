//! Moments of a density over a star-shaped region, by fanning it into triangles.

use nalgebra::Point2;

use super::density::Density;
use super::moments::Moments;
use super::region::StarShaped;
use crate::error::{Result, ensure_finite_point, ensure_positive};

/// The relative tolerance [`moments`] uses.
pub const DEFAULT_REL_TOL: f64 = 1e-10;

/// Moments of `density` over `region` (a [`Cell`](crate::Cell) or a
/// [`ConvexPolygon`](crate::ConvexPolygon)), to the default relative tolerance
/// [`DEFAULT_REL_TOL`].
///
/// An empty region (fewer than three vertices) has zero moments. Errors as
/// [`moments_with_tolerance`].
///
/// ```
/// use coverage_control::coverage::{Gaussian, moments};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let phi = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
/// let m = moments(&region, &phi)?;
/// let c = m.centroid().expect("positive mass");
/// assert!(region.contains(&c));
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn moments<R, D>(region: &R, density: &D) -> Result<Moments>
where
    R: StarShaped + ?Sized,
    D: Density + ?Sized,
{
    moments_with_tolerance(region, density, DEFAULT_REL_TOL)
}

/// Moments of `density` over `region` with relative tolerance `rel_tol`.
///
/// The region is fanned into the triangles (centre, vₖ, vₖ₊₁) about its
/// [`star_center`](StarShaped::star_center); each triangle's moments come from
/// [`Density::triangle_moments`] with the same `rel_tol`, and the pieces are summed with their
/// orientation's sign. The error of the mass is then at most about `rel_tol` × mass, and that
/// of the first and second moments `rel_tol` × the integral of |q − o|·φ and |q − o|²·φ, o a
/// point of the triangle, before shifting to the origin (see the [module docs](super)).
///
/// Fails with [`Error::NonPositive`](crate::Error::NonPositive) for a tolerance that is not
/// positive, [`Error::NonFinite`](crate::Error::NonFinite) for a non-finite vertex, and passes
/// on the density's errors ([`Error::InvalidDensity`](crate::Error::InvalidDensity),
/// [`Error::NoConvergence`](crate::Error::NoConvergence)).
pub fn moments_with_tolerance<R, D>(region: &R, density: &D, rel_tol: f64) -> Result<Moments>
where
    R: StarShaped + ?Sized,
    D: Density + ?Sized,
{
    match checked(region, rel_tol)? {
        Some((center, v)) => density.polygon_moments(&center, v, rel_tol),
        None => Ok(Moments::zero()),
    }
}

/// The mass $\int_R \varphi$ of `density` over `region`, to the default relative tolerance
/// [`DEFAULT_REL_TOL`]: what [`moments`] gives as [`Moments::mass`], often cheaper (the
/// [`Gaussian`](super::Gaussian) skips the first and second moments). Errors as
/// [`moments_with_tolerance`].
///
/// ```
/// use coverage_control::coverage::{Gaussian, mass, moments};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let cell = ConvexPolygon::rectangle(Point2::new(1.0, 1.0), Point2::new(2.0, 1.5))?;
/// let phi = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
/// let m = mass(&cell, &phi)?;
/// assert!((m - moments(&cell, &phi)?.mass()).abs() <= 1e-10 * m);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn mass<R, D>(region: &R, density: &D) -> Result<f64>
where
    R: StarShaped + ?Sized,
    D: Density + ?Sized,
{
    mass_with_tolerance(region, density, DEFAULT_REL_TOL)
}

/// The mass of `density` over `region` with relative tolerance `rel_tol` (error at most
/// about `rel_tol` × the mass), through [`Density::polygon_mass`]. Errors as
/// [`moments_with_tolerance`].
pub fn mass_with_tolerance<R, D>(region: &R, density: &D, rel_tol: f64) -> Result<f64>
where
    R: StarShaped + ?Sized,
    D: Density + ?Sized,
{
    match checked(region, rel_tol)? {
        Some((center, v)) => density.polygon_mass(&center, v, rel_tol),
        None => Ok(0.0),
    }
}

/// A region's star centre and boundary, checked.
type Checked<'a> = (Point2<f64>, &'a [Point2<f64>]);

/// The checks both entry points share: a positive tolerance, a finite star centre and finite
/// vertices. `None` for a region with fewer than three vertices.
fn checked<R: StarShaped + ?Sized>(region: &R, rel_tol: f64) -> Result<Option<Checked<'_>>> {
    if !(rel_tol.is_finite() && rel_tol > 0.0) {
        ensure_positive("relative tolerance", rel_tol)?;
    }
    let v = region.boundary();
    let n = v.len();
    if n < 3 {
        return Ok(None);
    }
    let center = region.star_center();
    if !(center.x.is_finite() && center.y.is_finite()) {
        ensure_finite_point("star centre", &center)?;
    }
    // Format an error message only on failure: this loop is on the hot path.
    if let Some((k, p)) = v
        .iter()
        .enumerate()
        .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
    {
        ensure_finite_point(format!("vertex {k}"), p)?;
    }
    Ok(Some((center, v)))
}

#[cfg(test)]
mod tests {
    use nalgebra::Point2;

    use super::*;
    use crate::coverage::{FnDensity, Gaussian, Uniform};
    use crate::geometry::{Cell, CellKind};

    fn l_shape(kernel: Point2<f64>) -> Cell {
        let v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ];
        Cell::from_star_polygon(CellKind::DualGuaranteed, kernel, v)
    }

    #[test]
    fn star_shaped_cell_moments_match_its_squares() {
        // The L is three unit squares; star-shaped about (0.5, 0.5), and about the corner
        // (0, 0), where two fan triangles are degenerate.
        for kernel in [Point2::new(0.5, 0.5), Point2::new(0.0, 0.0)] {
            let cell = l_shape(kernel);
            let m = moments(&cell, &Uniform::new()).unwrap();
            assert!((m.mass() - 3.0).abs() < 1e-14);
            let c = m.centroid().unwrap();
            assert!((c - Point2::new(5.0 / 6.0, 5.0 / 6.0)).norm() < 1e-14);
            let g = Gaussian::isotropic(Point2::new(1.5, 0.2), 0.4).unwrap();
            let generic = FnDensity::new(|q: &Point2<f64>| g.value(q));
            let a = moments(&cell, &g).unwrap();
            let b = moments_with_tolerance(&cell, &generic, 1e-12).unwrap();
            assert!((a.mass() - b.mass()).abs() < 1e-10 * b.mass());
            assert!((a.first_moment() - b.first_moment()).norm() < 1e-10 * b.mass());
        }
        let empty = Cell::empty(CellKind::Guaranteed, Point2::origin());
        assert_eq!(moments(&empty, &Uniform::new()).unwrap(), Moments::zero());
    }
}

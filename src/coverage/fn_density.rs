//! A density given by a closure.

use nalgebra::Point2;

use super::density::Density;

/// Adapts a closure `Fn(&Point2<f64>) -> f64` into a [`Density`], integrated by the default
/// adaptive triangle cubature. Values met during integration are checked: a negative or
/// non-finite one fails with [`Error::InvalidDensity`](crate::Error::InvalidDensity).
///
/// ```
/// use coverage_control::coverage::{FnDensity, moments};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let ramp = FnDensity::new(|q: &Point2<f64>| q.x);
/// let square = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
/// let m = moments(&square, &ramp)?;
/// assert!((m.mass() - 0.5).abs() < 1e-12);
/// let c = m.centroid().expect("positive mass");
/// assert!((c.x - 2.0 / 3.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FnDensity<F> {
    f: F,
}

impl<F: Fn(&Point2<f64>) -> f64> FnDensity<F> {
    /// Wraps `f`.
    pub fn new(f: F) -> Self {
        Self { f }
    }
}

/// Shorthand for [`FnDensity::new`].
pub fn from_fn<F: Fn(&Point2<f64>) -> f64>(f: F) -> FnDensity<F> {
    FnDensity::new(f)
}

impl<F: Fn(&Point2<f64>) -> f64> Density for FnDensity<F> {
    fn value(&self, q: &Point2<f64>) -> f64 {
        (self.f)(q)
    }
}

//! The one place where parry2d-f64's glam types meet the crate's nalgebra types (tests only:
//! the library's own geometry no longer goes through parry).

use nalgebra::Point2;
use parry2d_f64::math::Vector as DVec2;

/// nalgebra point to parry vector.
pub(crate) fn to_parry(p: &Point2<f64>) -> DVec2 {
    DVec2::from(*p)
}

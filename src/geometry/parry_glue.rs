//! The one place where parry2d-f64's glam types meet the crate's nalgebra types.

use nalgebra::Point2;
use parry2d_f64::math::Vector as DVec2;

/// nalgebra point to parry vector.
pub(crate) fn to_parry(p: &Point2<f64>) -> DVec2 {
    DVec2::from(*p)
}

/// parry vector to nalgebra point.
pub(crate) fn from_parry(v: DVec2) -> Point2<f64> {
    Point2::from(v)
}

/// A parry convex polygon with the given counter-clockwise vertices, taken as they are.
pub(crate) fn parry_polygon(vertices: &[Point2<f64>]) -> Option<parry2d_f64::shape::ConvexPolygon> {
    parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(
        vertices.iter().map(to_parry).collect(),
    )
}

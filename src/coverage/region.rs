//! [`StarShaped`]: the regions moments can be taken over.

use nalgebra::Point2;

use crate::geometry::{Cell, ConvexPolygon};

/// A polygon star-shaped about a known point, so that it fans into triangles
/// (centre, vₖ, vₖ₊₁) that cover it once.
///
/// Implemented for every [`Cell`] (convex V and gV cells, star-shaped dgV cells, fanned from
/// their [`kernel`](Cell::kernel)) and for [`ConvexPolygon`] (fanned from its vertex average).
/// Implement it for your own polygon type to take its moments.
pub trait StarShaped {
    /// A point from which every boundary point is visible.
    fn star_center(&self) -> Point2<f64>;

    /// The boundary vertices, counter-clockwise; fewer than three means an empty region.
    fn boundary(&self) -> &[Point2<f64>];

    /// The diameter: the largest distance between two boundary vertices, which is the diameter
    /// of the region's convex hull (0 when empty).
    fn diameter(&self) -> f64 {
        crate::geometry::point_set_diameter(self.boundary())
    }
}

impl StarShaped for Cell {
    fn star_center(&self) -> Point2<f64> {
        self.kernel()
    }

    fn boundary(&self) -> &[Point2<f64>] {
        self.vertices()
    }

    fn diameter(&self) -> f64 {
        Cell::diameter(self)
    }
}

impl StarShaped for ConvexPolygon {
    fn star_center(&self) -> Point2<f64> {
        let v = self.vertices();
        let sum = v
            .iter()
            .fold(nalgebra::Vector2::zeros(), |s, p| s + p.coords);
        Point2::from(sum / v.len().max(1) as f64)
    }

    fn boundary(&self) -> &[Point2<f64>] {
        self.vertices()
    }
}

impl<R: StarShaped + ?Sized> StarShaped for &R {
    fn star_center(&self) -> Point2<f64> {
        (**self).star_center()
    }

    fn boundary(&self) -> &[Point2<f64>] {
        (**self).boundary()
    }

    fn diameter(&self) -> f64 {
        (**self).diameter()
    }
}

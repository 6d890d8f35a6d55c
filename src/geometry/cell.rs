//! Cells of a partition: Voronoi, guaranteed and dual-guaranteed.

use nalgebra::Point2;

use super::polygon::{cross, point_set_diameter, signed_area2};

/// Which partition a [`Cell`] belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellKind {
    /// Ordinary Voronoi cell Vᵢ of a point site.
    Voronoi,
    /// Guaranteed Voronoi cell gVᵢ: points surely closer to robot i than to any other.
    Guaranteed,
    /// Dual-guaranteed Voronoi cell dgVᵢ: points possibly closer to robot i.
    DualGuaranteed,
}

/// One robot's cell: a simple polygon, star-shaped about its [`kernel`](Cell::kernel) point.
///
/// Voronoi and guaranteed cells are convex; dual-guaranteed cells are in general not convex,
/// but every ray from the kernel point (the robot's disk centre) leaves them once, so the
/// polygon can be fanned into triangles from that point. An empty cell (a guaranteed cell of
/// overlapping disks) has no vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    kind: CellKind,
    kernel: Point2<f64>,
    vertices: Vec<Point2<f64>>,
}

impl Cell {
    /// Builds a cell from counter-clockwise vertices star-shaped about `kernel`.
    pub(crate) fn from_star_polygon(
        kind: CellKind,
        kernel: Point2<f64>,
        vertices: Vec<Point2<f64>>,
    ) -> Self {
        Self {
            kind,
            kernel,
            vertices,
        }
    }

    /// An empty cell.
    pub(crate) fn empty(kind: CellKind, kernel: Point2<f64>) -> Self {
        Self::from_star_polygon(kind, kernel, Vec::new())
    }

    /// Empties the cell, gives it a new kind and kernel, and hands out its vertex storage to
    /// be refilled counter-clockwise (reusing the allocation).
    pub(crate) fn reset(&mut self, kind: CellKind, kernel: Point2<f64>) -> &mut Vec<Point2<f64>> {
        self.kind = kind;
        self.kernel = kernel;
        self.vertices.clear();
        &mut self.vertices
    }

    /// The partition this cell belongs to.
    pub fn kind(&self) -> CellKind {
        self.kind
    }

    /// A point from which the whole cell is visible: the robot's (possibly projected) centre.
    ///
    /// Integrals over the cell fan into triangles (kernel, vₖ, vₖ₊₁).
    pub fn kernel(&self) -> Point2<f64> {
        self.kernel
    }

    /// The boundary, counter-clockwise; empty for an empty cell.
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// Whether the cell has no interior.
    pub fn is_empty(&self) -> bool {
        self.vertices.len() < 3 || self.area() <= 0.0
    }

    /// The area, by the shoelace formula.
    pub fn area(&self) -> f64 {
        if self.vertices.len() < 3 {
            return 0.0;
        }
        signed_area2(self.vertices.iter().copied()) / 2.0
    }

    /// The diameter: the largest distance between two points of the cell (0 when empty).
    ///
    /// For a polygon this is the largest distance between two vertices, which is also the
    /// diameter of its convex hull.
    pub fn diameter(&self) -> f64 {
        point_set_diameter(&self.vertices)
    }

    /// Whether `p` lies in the closed cell, by the winding number of the boundary about `p`.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let n = self.vertices.len();
        if n < 3 {
            return false;
        }
        let mut winding = 0i32;
        for k in 0..n {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % n];
            let side = cross(&(b - a), &(p - a));
            let len = (b - a).norm();
            // On the boundary counts as inside.
            if side.abs() <= 1e-12 * len.max(1.0)
                && (p - a).dot(&(b - a)) >= 0.0
                && (p - b).dot(&(a - b)) >= 0.0
            {
                return true;
            }
            if a.y <= p.y {
                if b.y > p.y && side > 0.0 {
                    winding += 1;
                }
            } else if b.y <= p.y && side < 0.0 {
                winding -= 1;
            }
        }
        winding != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_shaped_cell_area_and_containment() {
        // An L-shape, star-shaped about (0.5, 0.5).
        let v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ];
        let c = Cell::from_star_polygon(CellKind::DualGuaranteed, Point2::new(0.5, 0.5), v);
        assert!((c.area() - 3.0).abs() < 1e-12);
        assert!(c.contains(&Point2::new(1.5, 0.5)));
        assert!(c.contains(&Point2::new(1.0, 1.5)));
        assert!(!c.contains(&Point2::new(1.5, 1.5)));
        assert!(!c.is_empty());
        assert!((c.diameter() - 8.0_f64.sqrt()).abs() < 1e-12);
        assert!(Cell::empty(CellKind::Guaranteed, Point2::origin()).is_empty());
    }
}

//! Cells of a partition: Voronoi, guaranteed and dual-guaranteed.

use nalgebra::Point2;

use super::diameter::star_diameter;
use super::polygon::{cross, signed_area2};

/// Makes room for `n` vertices in a cell's (cleared) storage: storage that is too small
/// is regrown to twice `n` (at most twice the largest count it has held, as `Vec`'s own
/// doubling gives), so that a cell reused from call to call whose count creeps up regrows
/// rarely; untouched spare capacity costs no memory traffic.
pub(crate) fn reserve_vertices(vertices: &mut Vec<Point2<f64>>, n: usize) {
    if vertices.capacity() < n {
        vertices.reserve(2 * n - vertices.len());
    }
}

/// Which partition a [`Cell`] belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CellKind {
    /// Ordinary Voronoi cell Vᵢ of a point site.
    Voronoi,
    /// Guaranteed Voronoi cell gVᵢ: points surely closer to robot i than to any other.
    Guaranteed,
    /// Dual-guaranteed Voronoi cell dgVᵢ: points possibly closer to robot i.
    DualGuaranteed,
    /// Power (Laguerre) cell of a weighted site, convex
    /// ([`power_cells`](crate::geometry::power_cells)).
    Power,
}

/// One robot's cell: a simple polygon, star-shaped about its [`kernel`](Cell::kernel) point.
///
/// Voronoi and guaranteed cells are convex; dual-guaranteed cells are in general not convex,
/// but every ray from the kernel point (the robot's disk centre) leaves them once, so the
/// polygon can be fanned into triangles from that point. An empty cell (a guaranteed cell of
/// overlapping disks) has no vertices.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "serde_repr::CellData", into = "serde_repr::CellData")
)]
pub struct Cell {
    kind: CellKind,
    kernel: Point2<f64>,
    vertices: Vec<Point2<f64>>,
    /// The diameter, where whoever built the cell knew it cheaply (see
    /// [`set_diameter`](Self::set_diameter)).
    known_diameter: KnownDiameter,
}

/// A cell's diameter as its builder found it, or `None`: not part of the cell's value (two
/// equal outlines are equal cells whether or not either knows it), so it always compares
/// equal and is not written out.
#[derive(Debug, Clone, Copy, Default)]
struct KnownDiameter(Option<f64>);

impl PartialEq for KnownDiameter {
    fn eq(&self, _: &Self) -> bool {
        true
    }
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
            known_diameter: KnownDiameter(None),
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
        self.known_diameter = KnownDiameter(None);
        &mut self.vertices
    }

    /// Records the cell's diameter, found by its builder from fewer points than the outline
    /// has (the partition's dgV cells: their chord points are never hull vertices), so that
    /// [`diameter`](Self::diameter) returns it instead of scanning the outline.
    pub(crate) fn set_diameter(&mut self, diameter: f64) {
        self.known_diameter = KnownDiameter(Some(diameter));
    }

    /// Makes this cell a copy of `src` in this cell's own vertex storage (grown as
    /// [`reserve_vertices`] grows it).
    pub(crate) fn copy_from(&mut self, src: &Cell) {
        let vertices = self.reset(src.kind, src.kernel);
        reserve_vertices(vertices, src.vertices.len());
        vertices.extend_from_slice(&src.vertices);
        self.known_diameter = src.known_diameter;
    }

    /// Checks what every cell of this crate satisfies, for a cell read from outside: finite
    /// coordinates, and an outline that a ray from the kernel leaves once (each fan triangle
    /// (kernel, vₖ, vₖ₊₁) turns counter-clockwise, up to a relative $10^{-9}$, and the fan
    /// winds at most once).
    #[cfg(feature = "serde")]
    pub(crate) fn check_star(&self) -> crate::Result<()> {
        crate::error::ensure_finite_point("cell kernel", &self.kernel)?;
        for (k, v) in self.vertices.iter().enumerate() {
            crate::error::ensure_finite_point(format!("cell vertex {k}"), v)?;
        }
        let n = self.vertices.len();
        if n < 3 {
            return Ok(());
        }
        let bad = |reason: String| crate::Error::InvalidParameter {
            name: "cell".into(),
            reason,
        };
        let reach = self
            .vertices
            .iter()
            .map(|v| (v - self.kernel).amax())
            .fold(0.0, f64::max);
        let eps = 1e-9 * reach * reach;
        let mut winding = 0.0;
        for k in 0..n {
            let a = self.vertices[k] - self.kernel;
            let b = self.vertices[(k + 1) % n] - self.kernel;
            let turn = cross(&a, &b);
            if turn < -eps {
                return Err(bad(format!(
                    "edge {k} turns clockwise about the kernel: the outline is not star-shaped about it, counter-clockwise"
                )));
            }
            winding += turn.atan2(a.dot(&b));
        }
        if winding > 2.0 * std::f64::consts::PI * (1.0 + 1e-9) {
            return Err(bad(format!(
                "the outline winds {:.3} times about the kernel",
                winding / std::f64::consts::TAU
            )));
        }
        Ok(())
    }

    /// Moves the kernel (to a point from which the whole cell is visible).
    pub(crate) fn set_kernel(&mut self, kernel: Point2<f64>) {
        self.kernel = kernel;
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
        self.known_diameter
            .0
            .unwrap_or_else(|| star_diameter(&self.vertices, &self.kernel))
    }

    /// Whether `p` lies in the closed cell, by the winding number of the boundary about `p`.
    ///
    /// Points within a relative $10^{-12}$ of the cell's size (plus the rounding of its
    /// coordinates) of the boundary count as inside. Repeated vertices (edges of zero length)
    /// and collinear runs of vertices are harmless: a zero-length edge neither crosses the ray
    /// nor has points of its own, and the crossing rule counts half-open edges, so a vertex on
    /// the ray is counted once.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let n = self.vertices.len();
        if n < 3 || !(p.x.is_finite() && p.y.is_finite()) {
            return false;
        }
        let first = self.vertices[0];
        let (lo, hi) = self
            .vertices
            .iter()
            .fold((first, first), |(lo, hi), v| (lo.inf(v), hi.sup(v)));
        let size = (hi - lo).amax();
        let magnitude = lo.coords.amax().max(hi.coords.amax());
        let eps = 1e-12 * size + 8.0 * f64::EPSILON * magnitude;
        // Far outside the bounding box: outside, without further arithmetic.
        if p.x < lo.x - eps || p.x > hi.x + eps || p.y < lo.y - eps || p.y > hi.y + eps {
            return false;
        }
        let mut winding = 0i32;
        for k in 0..n {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % n];
            let e = b - a;
            let len2 = e.norm_squared();
            if len2 == 0.0 {
                continue;
            }
            let w = p - a;
            let side = cross(&e, &w);
            // On the boundary (within eps of the segment) counts as inside.
            let t = w.dot(&e);
            if side.abs() <= eps * len2.sqrt()
                && t >= -eps * len2.sqrt()
                && t <= len2 * (1.0 + 1e-15) + eps * len2.sqrt()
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

/// The plain form a [`Cell`] is written in, read back through [`Cell::check_star`].
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Point2;

    use super::CellKind;

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct CellData {
        kind: CellKind,
        kernel: Point2<f64>,
        vertices: Vec<Point2<f64>>,
    }

    impl From<super::Cell> for CellData {
        fn from(c: super::Cell) -> Self {
            Self {
                kind: c.kind,
                kernel: c.kernel,
                vertices: c.vertices,
            }
        }
    }

    impl TryFrom<CellData> for super::Cell {
        type Error = crate::Error;

        fn try_from(c: CellData) -> crate::Result<Self> {
            let cell = Self::from_star_polygon(c.kind, c.kernel, c.vertices);
            cell.check_star()?;
            Ok(cell)
        }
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

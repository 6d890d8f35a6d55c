//! Inward offsets of convex cells: the points at least a distance deep inside.
//!
//! For a convex polygon $C = \bigcap_k \lbrace q : (q - a_k)\cdot u_k \ge 0\rbrace$ (edge $k$
//! from $a_k$, unit inward normal $u_k$), the erosion by a disk of radius $r$,
//! $C \ominus r = \lbrace q : B(q, r) \subseteq C\rbrace$, is
//! $\bigcap_k \lbrace q : (q - a_k)\cdot u_k \ge r\rbrace$: a disk lies in a half-plane exactly
//! when its centre is $r$ deep in it. So the erosion is the polygon clipped by its own edge
//! lines moved inward by $r$, and the depth of a point in $C$ is its smallest distance to an
//! edge line.

use nalgebra::{Point2, Vector2};

use super::cell::{Cell, CellKind};
use super::delaunay_voronoi::clip_half_plane;
use crate::error::{Error, Result, ensure_non_negative};

/// The edges of a counter-clockwise polygon that have a length, as (start, unit inward
/// normal).
fn inward_edges(
    vertices: &[Point2<f64>],
) -> impl Iterator<Item = (Point2<f64>, Vector2<f64>)> + '_ {
    let n = vertices.len();
    (0..n).filter_map(move |k| {
        let (a, b) = (vertices[k], vertices[(k + 1) % n]);
        let e = b - a;
        let len = e.norm();
        (len > 0.0).then(|| (a, Vector2::new(-e.y, e.x) / len))
    })
}

/// The convex cell `cell` shrunk by `radius`: every point whose disk of that radius lies in
/// the cell ($C \ominus r$, see the module). The result has the cell's kind; its kernel is
/// the cell's when that is still inside, else the vertex average. It is empty when no disk of
/// that radius fits.
///
/// Errors: [`Error::NonFinite`] / [`Error::Negative`] for the radius;
/// [`Error::InvalidParameter`] for a dual-guaranteed cell (not convex).
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, shrink_convex, voronoi_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 2.0))?;
/// let cells = voronoi_cells(&region, &[Point2::new(1.0, 1.0), Point2::new(3.0, 1.0)])?;
/// // The 2 × 2 left cell, 0.5 in from every side: a 1 × 1 square.
/// let inner = shrink_convex(&cells[0], 0.5)?;
/// assert!((inner.area() - 1.0).abs() < 1e-12);
/// assert!(shrink_convex(&cells[0], 1.5)?.is_empty());
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn shrink_convex(cell: &Cell, radius: f64) -> Result<Cell> {
    ensure_non_negative("shrink radius", radius)?;
    if cell.kind() == CellKind::DualGuaranteed {
        return Err(Error::InvalidParameter {
            name: "cell".into(),
            reason: "a dual-guaranteed cell is not convex; only convex cells can be shrunk".into(),
        });
    }
    let source = cell.vertices();
    let mut vertices = source.to_vec();
    let mut other = Vec::with_capacity(source.len());
    if !cell.is_empty() {
        for (a, u) in inward_edges(source) {
            clip_half_plane(&vertices, &mut other, &(a + u * radius), &(-u));
            std::mem::swap(&mut vertices, &mut other);
            if vertices.len() < 3 {
                break;
            }
        }
    }
    let mut out = Cell::from_star_polygon(cell.kind(), cell.kernel(), vertices);
    if out.is_empty() {
        return Ok(Cell::empty(cell.kind(), cell.kernel()));
    }
    if !out.contains(&cell.kernel()) {
        let v = out.vertices();
        let sum = v.iter().fold(Vector2::zeros(), |acc, p| acc + p.coords);
        out.set_kernel(Point2::from(sum / v.len() as f64));
    }
    Ok(out)
}

/// How deep `point` lies in the convex cell `cell`: the smallest signed distance to an edge
/// line, positive inside, negative outside (then it is not the distance to the cell). `None`
/// for an empty cell.
///
/// For a point inside, this is the radius of the largest disk about it within the cell: the
/// point lies in [`shrink_convex`]`(cell, r)` exactly when the depth is at least $r$.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, convex_depth, voronoi_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 2.0))?;
/// let cells = voronoi_cells(&region, &[Point2::new(1.0, 1.0), Point2::new(3.0, 1.0)])?;
/// assert_eq!(convex_depth(&cells[0], &Point2::new(1.5, 1.0)), Some(0.5));
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn convex_depth(cell: &Cell, point: &Point2<f64>) -> Option<f64> {
    if cell.is_empty() {
        return None;
    }
    let depth = inward_edges(cell.vertices())
        .map(|(a, u)| (point - a).dot(&u))
        .fold(f64::INFINITY, f64::min);
    depth.is_finite().then_some(depth)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ConvexPolygon, Disk, guaranteed_cells, voronoi_cells};
    use rand::{RngExt, SeedableRng};

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn a_square_shrinks_to_the_closed_form_square() {
        let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(3.0, 3.0)).unwrap();
        let cell = voronoi_cells(&region, &[p(1.5, 1.5)]).unwrap().remove(0);
        for r in [0.0, 0.25, 1.0, 1.4999] {
            let inner = shrink_convex(&cell, r).unwrap();
            let side = 3.0 - 2.0 * r;
            assert!(
                (inner.area() - side * side).abs() < 1e-9,
                "r {r}: {}",
                inner.area()
            );
        }
        assert!(shrink_convex(&cell, 1.5001).unwrap().is_empty());
        assert!(shrink_convex(&cell, -1.0).is_err());
        assert!(shrink_convex(&cell, f64::NAN).is_err());
    }

    #[test]
    fn a_triangle_shrinks_by_its_inradius() {
        // A 3-4-5 triangle: inradius (3 + 4 − 5)/2 = 1, incentre (1, 1).
        let region = ConvexPolygon::new(vec![p(0.0, 0.0), p(4.0, 0.0), p(0.0, 3.0)]).unwrap();
        let cell = voronoi_cells(&region, &[p(1.0, 1.0)]).unwrap().remove(0);
        assert!((convex_depth(&cell, &p(1.0, 1.0)).unwrap() - 1.0).abs() < 1e-12);
        // Shrunk by r the triangle is similar, scaled by (1 − r/ρ) about the incentre.
        let inner = shrink_convex(&cell, 0.5).unwrap();
        assert!((inner.area() - 6.0 * 0.25).abs() < 1e-9, "{}", inner.area());
        assert!(shrink_convex(&cell, 1.0 + 1e-9).unwrap().is_empty());
    }

    #[test]
    fn random_points_are_in_the_shrunk_cell_iff_their_disk_is_in_the_cell() {
        let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(10.0, 10.0)).unwrap();
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let disks: Vec<Disk> = [(2.0, 2.0), (7.0, 3.0), (5.0, 8.0), (8.0, 8.5)]
            .iter()
            .map(|&(x, y)| Disk::new(p(x, y), 0.3).unwrap())
            .collect();
        let cells = guaranteed_cells(&region, &disks, 1e-3).unwrap();
        for cell in &cells {
            let r = 0.7;
            let inner = shrink_convex(cell, r).unwrap();
            assert!(!inner.is_empty());
            for _ in 0..400 {
                let q = p(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0));
                let depth = convex_depth(cell, &q).unwrap();
                // Brute force: the disk's boundary, sampled, inside the cell.
                let ring_inside = (0..64).all(|k| {
                    let t = k as f64 * std::f64::consts::TAU / 64.0;
                    cell.contains(&(q + Vector2::new(t.cos(), t.sin()) * r))
                });
                if depth > r + 1e-9 {
                    assert!(inner.contains(&q) && ring_inside && cell.contains(&q));
                } else if depth < r - 1e-9 {
                    assert!(!inner.contains(&q), "{q} depth {depth}");
                }
            }
        }
    }

    #[test]
    fn empty_and_dual_cells() {
        let empty = Cell::empty(CellKind::Guaranteed, p(0.0, 0.0));
        assert!(shrink_convex(&empty, 0.1).unwrap().is_empty());
        assert_eq!(convex_depth(&empty, &p(0.0, 0.0)), None);
        let dual = Cell::empty(CellKind::DualGuaranteed, p(0.0, 0.0));
        assert!(matches!(
            shrink_convex(&dual, 0.1),
            Err(Error::InvalidParameter { .. })
        ));
    }
}

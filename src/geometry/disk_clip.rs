//! A convex cell limited to a disk: the part of a cell that a bound on its extent certifies.

use nalgebra::{Point2, Vector2};

use super::cell::{Cell, CellKind};
use super::delaunay_voronoi::clip_half_plane;
use super::disk::Disk;
use crate::error::{Error, Result, ensure_positive};

/// The largest number of sides of the polygon that stands in for the disk.
const MAX_SIDES: usize = 4096;

/// The part of a convex `cell` (Voronoi or guaranteed) inside `disk`, as the cell clipped by a
/// regular polygon inscribed in the disk, with as many sides as it takes for its edges to lie
/// within `tolerance` of the circle: $k \ge \pi / \arccos(1 - \text{tol}/r)$, at most 4096. The
/// result lies inside both the cell and the disk, and within `tolerance` of their exact
/// intersection. The kernel is kept; a disk that misses the cell gives an empty cell.
///
/// ```
/// use coverage_control::geometry::{clip_to_disk, Disk, voronoi_cells, ConvexPolygon};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let cells = voronoi_cells(&region, &[Point2::new(2.0, 5.0), Point2::new(8.0, 5.0)])?;
/// let limited = clip_to_disk(&cells[0], &Disk::new(Point2::new(2.0, 5.0), 1.0)?, 1e-3)?;
/// assert!((limited.area() - std::f64::consts::PI).abs() < 0.01);
/// assert!(limited.vertices().iter().all(|v| (v - Point2::new(2.0, 5.0)).norm() <= 1.0 + 1e-12));
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a dual-guaranteed cell (not convex);
/// [`Error::NonPositive`] / [`Error::NonFinite`] for a bad tolerance.
pub fn clip_to_disk(cell: &Cell, disk: &Disk, tolerance: f64) -> Result<Cell> {
    if cell.kind() == CellKind::DualGuaranteed {
        return Err(Error::InvalidParameter {
            name: "cell".into(),
            reason: "only convex cells (Voronoi, guaranteed) can be clipped to a disk".into(),
        });
    }
    ensure_positive("disk clip tolerance", tolerance)?;
    let (c, r) = (disk.center(), disk.radius());
    if cell.is_empty() || r == 0.0 {
        return Ok(Cell::from_star_polygon(
            cell.kind(),
            cell.kernel(),
            Vec::new(),
        ));
    }
    let sides = if tolerance >= r {
        3
    } else {
        let half_angle = (1.0 - tolerance / r).acos();
        ((std::f64::consts::PI / half_angle).ceil() as usize).clamp(3, MAX_SIDES)
    };
    let mut poly = cell.vertices().to_vec();
    let mut scratch = Vec::with_capacity(poly.len() + sides);
    let step = std::f64::consts::TAU / sides as f64;
    for k in 0..sides {
        // The side from corner k to corner k + 1 of the inscribed polygon, kept on the
        // centre's side.
        let (a0, a1) = (step * k as f64, step * (k + 1) as f64);
        let p0 = c + Vector2::new(a0.cos(), a0.sin()) * r;
        let p1 = c + Vector2::new(a1.cos(), a1.sin()) * r;
        let mid = Point2::from((p0.coords + p1.coords) * 0.5);
        let normal = mid - c;
        clip_half_plane(&poly, &mut scratch, &mid, &normal);
        std::mem::swap(&mut poly, &mut scratch);
        if poly.is_empty() {
            break;
        }
    }
    Ok(Cell::from_star_polygon(cell.kind(), cell.kernel(), poly))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ConvexPolygon, guaranteed_cells, voronoi_cells};

    #[test]
    fn inside_both_and_close_to_the_exact_intersection() {
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0)).unwrap();
        let sites = [Point2::new(1.0, 2.0), Point2::new(3.0, 2.0)];
        let cells = voronoi_cells(&region, &sites).unwrap();
        // A disk of radius 1.5 about (1, 2) cut by the bisector x = 2 and the wall x = 0: two
        // circular segments removed, each r²acos(d/r) − d√(r² − d²) with d = 1.
        let (r, d) = (1.5f64, 1.0f64);
        let segment = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
        let exact = std::f64::consts::PI * r * r - 2.0 * segment;
        for tol in [1e-2, 1e-4] {
            let disk = Disk::new(sites[0], r).unwrap();
            let clipped = clip_to_disk(&cells[0], &disk, tol).unwrap();
            assert!(clipped.area() <= exact);
            // Each of the k sides gives up at most its segment's sagitta times its length.
            assert!(
                exact - clipped.area() < tol * std::f64::consts::TAU * r,
                "{tol}"
            );
            for v in clipped.vertices() {
                assert!(disk.contains(v) || (v - sites[0]).norm() <= r * (1.0 + 1e-12));
                assert!(v.x <= 2.0 + 1e-12 && v.x >= -1e-12);
            }
        }
        // A disk that misses the cell, a zero radius, a dgV cell, a bad tolerance.
        let far = Disk::new(Point2::new(3.5, 2.0), 0.2).unwrap();
        assert!(clip_to_disk(&cells[0], &far, 1e-3).unwrap().is_empty());
        assert!(
            clip_to_disk(&cells[0], &Disk::new(sites[0], 0.0).unwrap(), 1e-3)
                .unwrap()
                .is_empty()
        );
        let disks = [
            Disk::new(sites[0], 0.1).unwrap(),
            Disk::new(sites[1], 0.1).unwrap(),
        ];
        let gv = guaranteed_cells(&region, &disks, 1e-3).unwrap();
        assert!(clip_to_disk(&gv[0], &disks[0], 1e-3).is_ok());
        let dgv = crate::geometry::dual_guaranteed_cells(&region, &disks, 1e-3).unwrap();
        assert!(clip_to_disk(&dgv[0], &disks[0], 1e-3).is_err());
        assert!(clip_to_disk(&cells[0], &disks[0], 0.0).is_err());
        // A huge disk leaves the cell as it was.
        let huge = clip_to_disk(&cells[0], &Disk::new(sites[0], 100.0).unwrap(), 1e-3).unwrap();
        assert!((huge.area() - cells[0].area()).abs() < 1e-9);
    }
}

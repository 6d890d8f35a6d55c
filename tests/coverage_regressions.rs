//! Cases that once broke the moment integration, kept so they stay fixed.

use coverage_control::coverage::{Gaussian, moments};
use coverage_control::geometry::{ConvexPolygon, Disk, guaranteed_cells, voronoi_cells};
use nalgebra::Point2;

/// A cell whose envelope polygon has two vertices 1e-14 apart in x: the fan triangle through
/// them has a sliver piece too thin for an error estimate. Its moments must still converge
/// and agree with the same cell computed without the sliver.
#[test]
fn sliver_fan_triangle_converges() {
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap();
    let phi = Gaussian::isotropic(Point2::new(0.6627340249880372, 0.0), 0.8).unwrap();
    let sites = [
        Point2::new(8.914927464210026, 0.5),
        Point2::new(0.5, 8.985469250247366),
    ];
    let disks = sites.map(|c| Disk::new(c, 0.0).unwrap());
    let envelope = guaranteed_cells(&region, &disks, 1e-3).unwrap();
    let clipped = voronoi_cells(&region, &sites).unwrap();
    for (a, b) in envelope.iter().zip(&clipped) {
        let (ma, mb) = (moments(a, &phi).unwrap(), moments(b, &phi).unwrap());
        assert!((ma.mass() - mb.mass()).abs() <= 1e-10 * mb.mass());
        let (ca, cb) = (ma.centroid().unwrap(), mb.centroid().unwrap());
        assert!((ca - cb).norm() < 1e-9, "{ca} vs {cb}");
    }
}

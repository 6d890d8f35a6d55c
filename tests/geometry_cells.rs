//! Hand-checked partitions and input errors.

use coverage_control::Error;
use coverage_control::geometry::{
    Cell, CellKind, ConvexPolygon, Disk, Partitioner, dual_guaranteed_cell, dual_guaranteed_cells,
    guaranteed_cell, guaranteed_cells, voronoi_cell, voronoi_cells,
};
use nalgebra::{Point2, Vector2};

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

fn square(side: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(p(0.0, 0.0), p(side, side)).unwrap()
}

/// Distance from `q` to the closed polygon boundary.
fn boundary_distance(vertices: &[Point2<f64>], q: &Point2<f64>) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|k| {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            let t = ((q - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - q).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn two_robots_split_along_the_bisector() {
    let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(4.0, 2.0)).unwrap();
    let sites = [p(1.0, 0.5), p(2.0, 1.5)];
    let cells = voronoi_cells(&region, &sites).unwrap();
    // Bisector: x + y = 2.5, cutting the rectangle's bottom at x = 2.5 and top at x = 0.5.
    let left = 0.5 * (2.5 + 0.5) * 2.0;
    assert!((cells[0].area() - left).abs() < 1e-12);
    assert!((cells[1].area() - (8.0 - left)).abs() < 1e-12);
    for v in cells[0].vertices() {
        assert!(v.x + v.y <= 2.5 + 1e-12);
    }
    assert!(cells[0].contains(&p(0.5, 1.99)) && !cells[0].contains(&p(0.6, 1.99)));
    assert_eq!(cells[0].kind(), CellKind::Voronoi);
    assert_eq!(cells[1].kernel(), sites[1]);
}

#[test]
fn three_robots_in_a_square() {
    // Sites at (1,1), (3,1), (2,3) in [0,4]²: edges x = 2, y = 1.5 ± (x−1)/2 … checked by area.
    let region = square(4.0);
    let sites = [p(1.0, 1.0), p(3.0, 1.0), p(2.0, 3.0)];
    let cells = voronoi_cells(&region, &sites).unwrap();
    // Bisector of (1,1),(2,3): x + 2y = 5.5; of (3,1),(2,3): −x + 2y = 1.5; they meet at (2, 1.75).
    // Cell 0 = polygon (0,0), (2,0), (2,1.75), (0,2.75).
    let a0 = 0.5 * ((0.0 * 0.0 - 2.0 * 0.0) + (2.0 * 1.75 - 2.0 * 0.0) + (2.0 * 2.75 - 0.0 * 1.75));
    assert!((cells[0].area() - a0).abs() < 1e-12, "{}", cells[0].area());
    assert!((cells[1].area() - a0).abs() < 1e-12);
    assert!((cells[2].area() - (16.0 - 2.0 * a0)).abs() < 1e-12);
}

#[test]
fn two_disks_follow_the_hyperbola() {
    let region = square(6.0);
    let (ci, cj, ri, rj) = (p(2.0, 2.5), p(4.0, 3.5), 0.2, 0.3);
    let disks = [Disk::new(ci, ri).unwrap(), Disk::new(cj, rj).unwrap()];
    let tol = 1e-4;
    let gv = guaranteed_cells(&region, &disks, tol).unwrap();
    let dgv = dual_guaranteed_cells(&region, &disks, tol).unwrap();
    // Points of |q − cj| − |q − ci| = ri + rj, parametrised in the foci frame.
    let (d, a) = ((cj - ci).norm(), 0.5 * (ri + rj));
    let b = (0.25 * d * d - a * a).sqrt();
    let u = (cj - ci) / d;
    let w = Vector2::new(-u.y, u.x);
    let mid = nalgebra::center(&ci, &cj);
    let mut checked = 0;
    for k in -20..=20 {
        let t = k as f64 * 0.1;
        let near_i = mid - u * (a * t.cosh()) + w * (b * t.sinh());
        let near_j = mid + u * (a * t.cosh()) + w * (b * t.sinh());
        if region.contains(&near_i) {
            assert!(boundary_distance(gv[0].vertices(), &near_i) <= tol + 1e-9);
            // By symmetry of roles, this is also on robot j's dgV boundary.
            assert!(boundary_distance(dgv[1].vertices(), &near_i) <= tol + 1e-9);
            checked += 1;
        }
        if region.contains(&near_j) {
            assert!(boundary_distance(gv[1].vertices(), &near_j) <= tol + 1e-9);
            assert!(boundary_distance(dgv[0].vertices(), &near_j) <= tol + 1e-9);
        }
    }
    assert!(checked > 10);
    // Vertices are exact boundary points: in the closed exact cells.
    for v in gv[0].vertices() {
        assert!((v - cj).norm() - (v - ci).norm() >= ri + rj - 1e-9);
    }
    for v in dgv[0].vertices() {
        assert!((v - ci).norm() - (v - cj).norm() <= ri + rj + 1e-9);
    }
    // Chords of the curved dgV boundary lie in the excluded set: their midpoints are outside.
    let dv = dgv[0].vertices();
    let curved = |q: &Point2<f64>| ((q - ci).norm() - (q - cj).norm() - (ri + rj)).abs() < 1e-9;
    for k in 0..dv.len() {
        let (a, b) = (dv[k], dv[(k + 1) % dv.len()]);
        if curved(&a) && curved(&b) {
            let m = nalgebra::center(&a, &b);
            assert!((m - ci).norm() - (m - cj).norm() >= ri + rj - 1e-12);
        }
    }
}

#[test]
fn zero_radii_give_the_voronoi_cells() {
    let region = square(5.0);
    let sites = [p(1.0, 1.0), p(4.0, 1.5), p(2.5, 4.0), p(2.6, 2.2)];
    let disks: Vec<_> = sites.iter().map(|&c| Disk::new(c, 0.0).unwrap()).collect();
    let v = voronoi_cells(&region, &sites).unwrap();
    let gv = guaranteed_cells(&region, &disks, 1e-3).unwrap();
    let dgv = dual_guaranteed_cells(&region, &disks, 1e-3).unwrap();
    for i in 0..sites.len() {
        assert!((v[i].area() - gv[i].area()).abs() < 1e-10);
        assert!((v[i].area() - dgv[i].area()).abs() < 1e-10);
        for q in v[i].vertices() {
            assert!(boundary_distance(gv[i].vertices(), q) < 1e-9);
            assert!(boundary_distance(dgv[i].vertices(), q) < 1e-9);
        }
        let one = voronoi_cell(i, &region, &sites).unwrap();
        assert!((one.area() - v[i].area()).abs() < 1e-10);
    }
}

#[test]
fn overlapping_disks_have_empty_guaranteed_cells() {
    let region = square(4.0);
    let disks = [
        Disk::new(p(1.0, 1.0), 0.6).unwrap(),
        Disk::new(p(2.0, 1.0), 0.5).unwrap(),
        Disk::new(p(3.0, 3.0), 0.1).unwrap(),
    ];
    let gv = guaranteed_cells(&region, &disks, 1e-3).unwrap();
    assert!(gv[0].is_empty() && gv[1].is_empty() && !gv[2].is_empty());
    assert!(gv[0].vertices().is_empty());
    let dgv = dual_guaranteed_cells(&region, &disks, 1e-3).unwrap();
    assert!(dgv.iter().all(|c| !c.is_empty()));
    // Robots 0 and 1 do not bound each other's dgV.
    assert!(dgv[0].contains(&p(2.0, 1.0)));
}

#[test]
fn centres_on_the_boundary_are_handled() {
    let region = square(4.0);
    let disks = [
        Disk::new(p(0.0, 2.0), 0.1).unwrap(),
        Disk::new(p(4.0, 4.0), 0.1).unwrap(),
        Disk::new(p(2.0, 2.0), 0.1).unwrap(),
    ];
    let mut partitioner = Partitioner::new();
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    partitioner
        .guaranteed_and_dual_cells_into(&region, &disks, 1e-3, &mut gv, &mut dgv)
        .unwrap();
    for (g, d) in gv.iter().zip(&dgv) {
        assert!(g.area() > 0.0 && d.area() > g.area());
        assert!(g.contains(&g.kernel()));
    }
    let total: f64 = voronoi_cells(&region, &disks.map(|d| d.center()))
        .unwrap()
        .iter()
        .map(|c| c.area())
        .sum();
    assert!((total - 16.0).abs() < 1e-10);
}

#[test]
fn bad_input_is_an_error() {
    let region = square(4.0);
    let ok = Disk::new(p(1.0, 1.0), 0.1).unwrap();
    assert!(matches!(
        Disk::new(p(1.0, 1.0), -0.1),
        Err(Error::Negative { .. })
    ));
    assert!(matches!(
        Disk::new(p(f64::NAN, 1.0), 0.1),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        Disk::new(p(1.0, 1.0), f64::INFINITY),
        Err(Error::NonFinite { .. })
    ));
    assert_eq!(voronoi_cells(&region, &[]), Err(Error::EmptyTeam));
    assert_eq!(guaranteed_cells(&region, &[], 1e-3), Err(Error::EmptyTeam));
    assert!(matches!(
        voronoi_cells(&region, &[p(1.0, 1.0), p(f64::NAN, 2.0)]),
        Err(Error::NonFinite { .. })
    ));
    let twins = [ok, Disk::new(p(3.0, 3.0), 0.2).unwrap(), ok];
    assert!(matches!(
        guaranteed_cells(&region, &twins, 1e-3),
        Err(Error::CoincidentRobots {
            first: 0,
            second: 2,
            ..
        })
    ));
    assert!(matches!(
        voronoi_cells(&region, &[p(1.0, 1.0), p(1.0, 1.0)]),
        Err(Error::CoincidentRobots {
            first: 0,
            second: 1,
            ..
        })
    ));
    let outside = [ok, Disk::new(p(5.0, 1.0), 0.1).unwrap()];
    assert!(matches!(
        dual_guaranteed_cells(&region, &outside, 1e-3),
        Err(Error::OutsideRegion { index: 1, .. })
    ));
    for tol in [0.0, -1.0] {
        assert!(matches!(
            guaranteed_cells(&region, &[ok], tol),
            Err(Error::NonPositive { .. })
        ));
    }
    assert!(matches!(
        dual_guaranteed_cells(&region, &[ok], f64::NAN),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        guaranteed_cell(3, &region, &[ok], 1e-3),
        Err(Error::IndexOutOfRange {
            index: 3,
            len: 1,
            ..
        })
    ));
    assert!(matches!(
        dual_guaranteed_cell(1, &region, &[ok], 1e-3),
        Err(Error::IndexOutOfRange { .. })
    ));
    assert!(matches!(
        voronoi_cell(2, &region, &[p(1.0, 1.0)]),
        Err(Error::IndexOutOfRange { .. })
    ));
    // Errors leave the caller's buffers untouched.
    let mut partitioner = Partitioner::new();
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    partitioner
        .guaranteed_and_dual_cells_into(&region, &[ok], 1e-3, &mut gv, &mut dgv)
        .unwrap();
    let before = (gv.clone(), dgv.clone());
    assert!(
        partitioner
            .guaranteed_and_dual_cells_into(&region, &outside, 1e-3, &mut gv, &mut dgv)
            .is_err()
    );
    assert_eq!((gv, dgv), before);
}

#[test]
fn a_single_robot_owns_the_region() {
    let region = square(2.0);
    let d = [Disk::new(p(0.5, 1.5), 0.3).unwrap()];
    assert!((guaranteed_cells(&region, &d, 1e-3).unwrap()[0].area() - 4.0).abs() < 1e-12);
    assert!((dual_guaranteed_cells(&region, &d, 1e-3).unwrap()[0].area() - 4.0).abs() < 1e-12);
    assert!((voronoi_cells(&region, &[p(0.5, 1.5)]).unwrap()[0].area() - 4.0).abs() < 1e-12);
}

#[test]
fn polygon_queries() {
    let hull = ConvexPolygon::from_convex_hull(&[
        p(0.0, 0.0),
        p(3.0, 0.0),
        p(1.0, 1.0),
        p(3.0, 2.0),
        p(0.0, 2.0),
        p(2.0, 1.5),
    ])
    .unwrap();
    assert_eq!(hull.vertices().len(), 4);
    assert!((hull.centroid() - p(1.5, 1.0)).norm() < 1e-12);
    assert!((hull.diameter() - 13f64.sqrt()).abs() < 1e-12);
    assert_eq!(hull.bounding_box(), (p(0.0, 0.0), p(3.0, 2.0)));
    let q = hull.project(&p(4.0, 3.0)).unwrap();
    assert!((q - p(3.0, 2.0)).norm() < 1e-9 && hull.contains(&q));
    let q = hull.project(&p(1.0, -0.5)).unwrap();
    assert!((q - p(1.0, 0.0)).norm() < 1e-9 && hull.contains(&q));
    assert_eq!(hull.project(&p(1.0, 1.0)).unwrap(), p(1.0, 1.0));
    let t = hull
        .ray_exit_distance(&p(1.0, 1.0), &Vector2::new(0.0, -2.0))
        .unwrap();
    assert!((t - 1.0).abs() < 1e-12);
    assert!(
        hull.ray_exit_distance(&p(5.0, 1.0), &Vector2::new(1.0, 0.0))
            .is_err()
    );
    assert!(
        hull.ray_exit_distance(&p(1.0, 1.0), &Vector2::zeros())
            .is_err()
    );
    assert!(ConvexPolygon::from_convex_hull(&[p(0.0, 0.0), p(1.0, 1.0)]).is_err());
}

/// Interior cells of the team Voronoi come straight from Delaunay circumcentres; they must
/// equal the envelope's cells, also for cocircular sites (a grid) where circumcentres repeat.
#[test]
fn team_voronoi_interior_cells_match_the_envelope() {
    let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(10.0, 10.0)).unwrap();
    let grid: Vec<_> = (0..49)
        .map(|k| p(1.0 + (k % 7) as f64 * 1.3, 1.0 + (k / 7) as f64 * 1.3))
        .collect();
    // A fixed scatter (a low-discrepancy sequence), no two sites close.
    let scatter: Vec<_> = (1..=80)
        .map(|k| {
            let k = k as f64;
            p(
                (k * 0.618_033_988_749_895).fract() * 10.0,
                (k * 0.754_877_666_246_693).fract() * 10.0,
            )
        })
        .collect();
    for sites in [grid, scatter] {
        let cells = voronoi_cells(&region, &sites).unwrap();
        let total: f64 = cells.iter().map(|c| c.area()).sum();
        assert!((total - 100.0).abs() < 1e-9);
        for (i, c) in cells.iter().enumerate() {
            let one = voronoi_cell(i, &region, &sites).unwrap();
            assert!(
                (one.area() - c.area()).abs() < 1e-9,
                "site {i}: {} vs {}",
                one.area(),
                c.area()
            );
            for v in c.vertices() {
                let near = one.vertices().iter().any(|w| (w - v).norm() < 1e-9);
                assert!(
                    near || one.contains(v),
                    "site {i}: vertex {v} outside the envelope cell"
                );
            }
        }
    }
}

/// Largest distance from a vertex of `a` to the boundary of `b`.
fn off_boundary(a: &[Point2<f64>], b: &[Point2<f64>]) -> f64 {
    a.iter()
        .map(|q| boundary_distance(b, q))
        .fold(0.0, f64::max)
}

/// The team Voronoi (Delaunay route) against the per-robot envelope, cell by cell.
fn assert_team_voronoi_matches_envelope(region: &ConvexPolygon, sites: &[Point2<f64>]) {
    let cells = voronoi_cells(region, sites).unwrap();
    let total: f64 = cells.iter().map(|c| c.area()).sum();
    assert!((total - region.area()).abs() < 1e-9 * region.area());
    for (i, c) in cells.iter().enumerate() {
        let one = voronoi_cell(i, region, sites).unwrap();
        assert!((one.area() - c.area()).abs() < 1e-9, "site {i}");
        let (a, b) = (c.vertices(), one.vertices());
        assert!(
            off_boundary(a, b) < 1e-9 && off_boundary(b, a) < 1e-9,
            "site {i}: {a:?} vs {b:?}"
        );
        assert!(
            a.len() >= 3 && c.area() > 0.0,
            "site {i} not counter-clockwise"
        );
    }
}

fn scattered(n: usize, side: f64, seed: u64) -> Vec<Point2<f64>> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| p(rng.random_range(0.0..side), rng.random_range(0.0..side)))
        .collect()
}

#[test]
fn team_voronoi_matches_the_envelope_on_lattices_rings_and_random_sites() {
    let region = square(10.0);
    // 10 × 10 lattice: every Voronoi vertex is shared by four sites.
    let lattice: Vec<_> = (0..100)
        .map(|k| p(0.5 + (k % 10) as f64, 0.5 + (k / 10) as f64))
        .collect();
    assert_team_voronoi_matches_envelope(&region, &lattice);
    // Hull-heavy: a cocircular ring with a few sites inside, and sites on the boundary.
    let mut ring: Vec<_> = (0..24)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 24.0;
            p(5.0 + 4.0 * t.cos(), 5.0 + 4.0 * t.sin())
        })
        .collect();
    ring.extend([
        p(5.0, 5.0),
        p(5.5, 4.0),
        p(0.0, 0.0),
        p(10.0, 3.0),
        p(6.0, 10.0),
    ]);
    assert_team_voronoi_matches_envelope(&region, &ring);
    assert_team_voronoi_matches_envelope(&region, &scattered(300, 10.0, 21));
}

#[test]
fn collinear_sites_get_exact_cells() {
    let region = square(10.0);
    let diagonal: Vec<_> = (0..7)
        .map(|k| p(1.0 + k as f64 * 1.3, 1.2 + k as f64 * 1.2))
        .collect();
    assert_team_voronoi_matches_envelope(&region, &diagonal);
    // Sites on a vertical line split the square into horizontal strips.
    let column = [p(5.0, 1.0), p(5.0, 3.0), p(5.0, 7.0)];
    let cells = voronoi_cells(&region, &column).unwrap();
    for (c, want) in cells.iter().zip([20.0, 30.0, 50.0]) {
        assert!((c.area() - want).abs() < 1e-12, "{} vs {want}", c.area());
    }
}

/// Sites a relative 1e-15 apart (a few ulps) are one point by the coincidence rule; sites a
/// relative 1e-11 apart, which the triangulation may drop or mishandle, still get cells
/// that tile the region, the pair together owning what one site alone would.
#[test]
fn nearly_coincident_sites_still_tile_the_region() {
    let region = square(10.0);
    let base = scattered(60, 10.0, 8);
    for k in [0, 7, 33] {
        let b = base[k];
        // Within a relative 1e-12 of the region: one point by the crate's coincidence rule,
        // refused alike by the team and the per-robot routes.
        let mut sites = base.clone();
        sites.push(p(b.x * (1.0 + 1e-15), b.y * (1.0 - 1e-15)));
        assert_ne!(sites[k], sites[60]);
        assert!(matches!(
            voronoi_cells(&region, &sites),
            Err(Error::CoincidentRobots { second: 60, .. })
        ));
        assert!(matches!(
            voronoi_cell(60, &region, &sites),
            Err(Error::CoincidentRobots { second: 60, .. })
        ));
        // Just beyond it: distinct, and exact.
        sites[60] = b + nalgebra::Vector2::new(1e-10, -1e-10);
        let cells = voronoi_cells(&region, &sites).unwrap();
        let total: f64 = cells.iter().map(|c| c.area()).sum();
        assert!((total - 100.0).abs() < 1e-9, "{total}");
        let alone = voronoi_cells(&region, &base).unwrap();
        assert!((cells[k].area() + cells[60].area() - alone[k].area()).abs() < 1e-9);
        for (i, c) in alone.iter().enumerate().filter(|&(i, _)| i != k) {
            assert!((c.area() - cells[i].area()).abs() < 1e-9, "site {i}");
        }
        // The per-robot cell agrees, for the close pair too.
        for i in [k, 60, (k + 1) % 60] {
            let own = voronoi_cell(i, &region, &sites).unwrap();
            assert!((own.area() - cells[i].area()).abs() < 1e-9, "site {i}");
        }
    }
}

#[test]
fn repeated_sites_are_coincident_robots_and_leave_the_cells_alone() {
    let region = square(10.0);
    let mut sites = scattered(50, 10.0, 4);
    sites.push(sites[12]);
    let mut partitioner = Partitioner::new();
    let mut cells = partitioner.voronoi_cells(&region, &sites[..50]).unwrap();
    let before = cells.clone();
    let err = partitioner.voronoi_cells_into(&region, &sites, &mut cells);
    assert!(matches!(
        err,
        Err(Error::CoincidentRobots {
            first: 12,
            second: 50,
            ..
        })
    ));
    assert_eq!(cells, before);
}

#[test]
fn voronoi_cells_into_a_reused_buffer_equals_voronoi_cells() {
    let region = square(10.0);
    let mut partitioner = Partitioner::new();
    let disks: Vec<_> = scattered(80, 10.0, 2)
        .into_iter()
        .map(|c| Disk::new(c, 0.05).unwrap())
        .collect();
    // Start from cells of another kind and length; then shrink, grow, and fall back.
    let mut cells = partitioner.guaranteed_cells(&region, &disks, 1e-3).unwrap();
    let column: Vec<_> = (0..5).map(|k| p(2.0, 1.0 + k as f64 * 2.0)).collect();
    for sites in [
        scattered(30, 10.0, 6),
        scattered(120, 10.0, 7),
        column,
        scattered(3, 10.0, 1),
    ] {
        partitioner
            .voronoi_cells_into(&region, &sites, &mut cells)
            .unwrap();
        assert_eq!(cells, voronoi_cells(&region, &sites).unwrap());
    }
}

/// Robots on the region's boundary, at a corner and within rounding of an edge (inside and
/// just outside): gV and dgV computed together from one search are the cells computed
/// alone, to the bit. Both envelopes of a robot start from the region seen from the point
/// the centre is taken at (moved onto the boundary when it is that close).
#[test]
fn cells_from_one_search_equal_cells_alone_at_the_boundary() {
    let region = square(4.0);
    let disks = [
        Disk::new(p(0.0, 1.3), 0.1).unwrap(),
        Disk::new(p(4.0, 4.0), 0.05).unwrap(),
        Disk::new(p(2.1, 4.0 - 1e-14), 0.1).unwrap(),
        Disk::new(p(4.0 + 1e-14, 1.7), 0.1).unwrap(),
        Disk::new(p(1e-15, 3.1), 0.1).unwrap(),
        Disk::new(p(2.0, 2.0), 0.2).unwrap(),
        Disk::new(p(1.2, 0.0), 0.1).unwrap(),
    ];
    let mut partitioner = Partitioner::new();
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    partitioner
        .guaranteed_and_dual_cells_into(&region, &disks, 1e-4, &mut gv, &mut dgv)
        .unwrap();
    let gv_alone = Partitioner::new()
        .guaranteed_cells(&region, &disks, 1e-4)
        .unwrap();
    let dgv_alone = Partitioner::new()
        .dual_guaranteed_cells(&region, &disks, 1e-4)
        .unwrap();
    let bits = |c: &Cell| {
        let v = c.vertices().iter().map(|q| (q.x.to_bits(), q.y.to_bits()));
        (
            v.collect::<Vec<_>>(),
            c.kernel().x.to_bits(),
            c.kernel().y.to_bits(),
        )
    };
    for i in 0..disks.len() {
        assert!(!dgv[i].vertices().is_empty(), "robot {i}");
        assert_eq!(bits(&gv[i]), bits(&gv_alone[i]), "gV of robot {i}");
        assert_eq!(bits(&dgv[i]), bits(&dgv_alone[i]), "dgV of robot {i}");
    }
}

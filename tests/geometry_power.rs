//! Power cells against closed forms, brute force and the Voronoi cells.

use coverage_control::Error;
use coverage_control::geometry::{
    CellKind, ConvexPolygon, power_cell, power_cells, power_cells_into, voronoi_cells,
};
use nalgebra::Point2;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

fn square(side: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(p(0.0, 0.0), p(side, side)).unwrap()
}

fn power(q: &Point2<f64>, s: &Point2<f64>, w: f64) -> f64 {
    (q - s).norm_squared() - w
}

fn random_team(n: usize, side: f64, spread: f64, seed: u64) -> (Vec<Point2<f64>>, Vec<f64>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let sites = (0..n)
        .map(|_| p(rng.random_range(0.0..side), rng.random_range(0.0..side)))
        .collect();
    let weights = (0..n).map(|_| -rng.random_range(0.0..spread)).collect();
    (sites, weights)
}

/// Every random point lies in the cell of a site of least power (up to ties), and in no
/// other cell's interior; the areas sum to the region's.
fn check_partition(region: &ConvexPolygon, sites: &[Point2<f64>], weights: &[f64], seed: u64) {
    let cells = power_cells(region, sites, weights).unwrap();
    let total: f64 = cells.iter().map(|c| c.area()).sum();
    assert!(
        (total - region.area()).abs() < 1e-9 * region.area(),
        "{total} vs {}",
        region.area()
    );
    let (lo, hi) = region.bounding_box();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for _ in 0..500 {
        let q = p(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
        if !region.contains(&q) {
            continue;
        }
        let pw: Vec<f64> = sites
            .iter()
            .zip(weights)
            .map(|(s, &w)| power(&q, s, w))
            .collect();
        let best = pw.iter().cloned().fold(f64::INFINITY, f64::min);
        let tie = 1e-9 * (1.0 + best.abs());
        for (i, c) in cells.iter().enumerate() {
            if pw[i] > best + tie {
                // Strictly worse: not in this cell (the boundary tolerance aside).
                assert!(!c.contains(&q) || pw[i] - best < 1e-6, "{q} in cell {i}");
            }
        }
        let owner = (0..sites.len()).find(|&i| pw[i] <= best).unwrap();
        assert!(cells[owner].contains(&q), "{q} not in its cell {owner}");
    }
}

#[test]
fn two_sites_split_at_the_shifted_bisector() {
    // π_0 = π_1 on the axis: (x − 1)² − w0 = (x − 3)² − w1, so x = 2 + (w0 − w1)/4.
    let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(4.0, 1.0)).unwrap();
    let sites = [p(1.0, 0.5), p(3.0, 0.5)];
    for (w0, w1) in [(0.0, 0.0), (1.0, 0.0), (-0.3, 0.5), (0.0, -2.0)] {
        let cells = power_cells(&region, &sites, &[w0, w1]).unwrap();
        let x = 2.0 + (w0 - w1) / 4.0;
        assert!((cells[0].area() - x).abs() < 1e-12, "{w0} {w1}");
        assert!((cells[1].area() - (4.0 - x)).abs() < 1e-12);
        assert!(cells.iter().all(|c| c.kind() == CellKind::Power));
    }
}

#[test]
fn a_site_can_lose_its_own_point_and_its_whole_cell() {
    let region = ConvexPolygon::rectangle(p(0.0, 0.0), p(4.0, 1.0)).unwrap();
    let sites = [p(1.0, 0.5), p(3.0, 0.5)];
    // Boundary at x = 2 + (0 − 6)/4 = 0.5: left of site 0, which keeps [0, 0.5].
    let cells = power_cells(&region, &sites, &[0.0, 6.0]).unwrap();
    assert!((cells[0].area() - 0.5).abs() < 1e-12);
    assert!(!cells[0].contains(&sites[0]));
    assert!(cells[0].contains(&cells[0].kernel()));
    // Boundary at x = −1: site 0's cell is empty, site 1 has the region.
    let cells = power_cells(&region, &sites, &[0.0, 12.0]).unwrap();
    assert!(cells[0].is_empty() && cells[0].vertices().is_empty());
    assert!((cells[1].area() - 4.0).abs() < 1e-12);
    assert_eq!(cells[0].kernel(), sites[0]);
}

#[test]
fn huge_weight_gaps_give_one_site_the_region_and_no_nan() {
    let region = square(1.0);
    let sites = [p(0.2, 0.2), p(0.2 + 1e-9, 0.2), p(0.8, 0.8)];
    let cells = power_cells(&region, &sites, &[1e300, -1e300, 0.0]).unwrap();
    assert!((cells[0].area() - 1.0).abs() < 1e-12);
    assert!(cells[1].is_empty() && cells[2].is_empty());
    assert!(
        cells
            .iter()
            .all(|c| c.kernel().x.is_finite() && c.kernel().y.is_finite())
    );
}

#[test]
fn equal_weights_give_the_voronoi_cells() {
    for (n, seed) in [(5, 1), (40, 2), (300, 3)] {
        let (sites, _) = random_team(n, 10.0, 1.0, seed);
        let region = square(10.0);
        for w in [0.0, -0.7] {
            let cells = power_cells(&region, &sites, &vec![w; n]).unwrap();
            let voronoi = voronoi_cells(&region, &sites).unwrap();
            for (a, b) in cells.iter().zip(&voronoi) {
                assert!(
                    (a.area() - b.area()).abs() < 1e-9,
                    "{} vs {}",
                    a.area(),
                    b.area()
                );
                // Every vertex of one is (to rounding) on the other's boundary: same polygon.
                for v in a.vertices() {
                    let d = b
                        .vertices()
                        .iter()
                        .map(|u| (u - v).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(d < 1e-9, "vertex {v} off by {d}");
                }
            }
        }
    }
}

#[test]
fn random_weighted_teams_partition_the_region() {
    for (n, spread, seed) in [(3, 0.5, 1), (12, 4.0, 2), (60, 2.0, 3), (200, 10.0, 4)] {
        let (sites, weights) = random_team(n, 10.0, spread, seed);
        check_partition(&square(10.0), &sites, &weights, seed);
    }
    // A triangle, some empty cells (large weight spread in a small region).
    let region = ConvexPolygon::new(vec![p(0.0, 0.0), p(3.0, 0.0), p(0.5, 2.0)]).unwrap();
    let sites = [
        p(0.5, 0.5),
        p(1.0, 0.6),
        p(1.5, 0.4),
        p(0.7, 1.2),
        p(2.0, 0.3),
    ];
    let weights = [3.0, 0.0, -1.0, 0.2, -5.0];
    let cells = power_cells(&region, &sites, &weights).unwrap();
    assert!(cells.iter().any(|c| c.is_empty()));
    check_partition(&region, &sites, &weights, 9);
}

#[test]
fn one_cell_equals_the_team_cell() {
    let (sites, weights) = random_team(80, 10.0, 3.0, 11);
    let region = square(10.0);
    let cells = power_cells(&region, &sites, &weights).unwrap();
    for (i, c) in cells.iter().enumerate() {
        assert_eq!(&power_cell(i, &region, &sites, &weights).unwrap(), c);
    }
}

#[test]
fn bad_input_is_refused_and_leaves_the_buffer() {
    let region = square(1.0);
    let sites = [p(0.2, 0.2), p(0.8, 0.8)];
    let mut out = power_cells(&region, &sites, &[0.0, 0.0]).unwrap();
    let before = out.clone();
    let cases: [(&[Point2<f64>], &[f64]); 5] = [
        (&sites, &[0.0]),
        (&sites, &[0.0, f64::NAN]),
        (&[p(0.2, 0.2), p(1.5, 0.5)], &[0.0, 0.0]),
        (&[p(0.2, 0.2), p(0.2, 0.2)], &[0.0, 1.0]),
        (&[], &[]),
    ];
    for (s, w) in cases {
        assert!(power_cells_into(&region, s, w, &mut out).is_err());
        assert_eq!(out, before);
    }
    assert!(matches!(
        power_cells(&region, &sites, &[0.0]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        power_cell(2, &region, &sites, &[0.0, 0.0]),
        Err(Error::IndexOutOfRange { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn power_cells_are_a_partition_by_least_power(
        team in prop::collection::vec((0.0..10.0f64, 0.0..10.0f64, 0.0..3.0f64), 1..25),
        seed in any::<u64>(),
    ) {
        let sites: Vec<_> = team.iter().map(|&(x, y, _)| p(x, y)).collect();
        let weights: Vec<_> = team.iter().map(|&(_, _, w)| -w).collect();
        let region = square(10.0);
        match power_cells(&region, &sites, &weights) {
            Ok(cells) => {
                prop_assert!(cells.iter().all(|c| c.vertices().iter().all(|v| v.x.is_finite() && v.y.is_finite())));
                check_partition(&region, &sites, &weights, seed);
            }
            Err(e) => prop_assert!(matches!(e, Error::CoincidentRobots { .. }), "{e}"),
        }
    }
}

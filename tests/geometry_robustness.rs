//! Issue 12, geometry: no caller input makes the geometry panic, abort or answer wrongly in
//! silence. One test per class the audit found, each with the audit's own examples.

use coverage_control::Error;
use coverage_control::geometry::{
    Cell, ConvexPolygon, Disk, Partitioner, dual_guaranteed_cell, dual_guaranteed_cells,
    guaranteed_cell, guaranteed_cells, voronoi_cell, voronoi_cells,
};
use nalgebra::{Point2, Vector2};

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

fn square_at(offset: Point2<f64>, side: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(offset, offset + Vector2::new(side, side)).expect("a square")
}

fn disks(centres: &[Point2<f64>], r: f64) -> Vec<Disk> {
    centres
        .iter()
        .map(|&c| Disk::new(c, r).expect("a disk"))
        .collect()
}

// ---- 1. Hulls: validated first, computed exactly, never a panic ----------------------------

#[test]
fn convex_hull_of_degenerate_or_extreme_points_is_an_error_not_a_panic() {
    let max = f64::MAX;
    let cases: Vec<Vec<Point2<f64>>> = vec![
        vec![],
        vec![p(0.0, 0.0)],
        vec![p(0.0, 0.0), p(0.0, 0.0)],
        vec![p(0.0, 0.0); 7],
        vec![p(-1.8655081350166567e-305, 0.0), p(0.0, 0.0)],
        vec![
            p(-1.8655081350166567e-305, 0.0),
            p(0.0, 0.0),
            p(0.0, 5e-324),
        ],
        vec![p(5e-324, 5e-324), p(0.0, 0.0), p(-5e-324, 5e-324)],
        vec![p(max, 0.0), p(-max, 0.0), p(0.0, max)],
        vec![p(max, max), p(-max, -max), p(max, -max), p(-max, max)],
        vec![p(1e300, 1.0), p(-1e300, 2.0), p(0.0, 3.0)],
        // Exactly collinear, and collinear to within rounding.
        vec![p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0), p(0.5, 0.5)],
        vec![p(0.1, 0.3), p(0.2, 0.6), p(0.3, 0.9000000000000001)],
        vec![p(0.0, 0.0), p(f64::NAN, 1.0), p(1.0, 0.0)],
        vec![p(0.0, 0.0), p(f64::INFINITY, 1.0), p(1.0, 0.0)],
    ];
    for pts in cases {
        let r = std::panic::catch_unwind(|| ConvexPolygon::from_convex_hull(&pts));
        let r = r.unwrap_or_else(|_| panic!("hull of {pts:?} panicked"));
        assert!(r.is_err(), "hull of {pts:?} accepted: {r:?}");
        // The same points as a polygon: an error too.
        let r = std::panic::catch_unwind(|| ConvexPolygon::new(pts.clone()));
        assert!(r.is_ok_and(|r| r.is_err()), "polygon {pts:?}");
    }
    // Valid clouds, far from the origin, tiny and huge: hulls as expected.
    for (offset, side) in [
        (0.0, 1.0),
        (1e6, 1.0),
        (4e6, 10.0),
        (0.0, 1e-80),
        (1e90, 1e89),
    ] {
        let o = p(offset, -offset);
        let pts: Vec<_> = [
            (0.0, 0.0),
            (1.0, 0.0),
            (0.5, 0.5),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.2, 0.3),
        ]
        .iter()
        .map(|&(x, y)| o + Vector2::new(x, y) * side)
        .collect();
        let hull = ConvexPolygon::from_convex_hull(&pts).expect("a square's hull");
        assert_eq!(hull.vertices().len(), 4, "{offset} {side}");
        assert!(
            (hull.area() / (side * side) - 1.0).abs() < 1e-9,
            "{offset} {side}"
        );
    }
}

// ---- 2. Work bounded by the input's scale ---------------------------------------------------

#[test]
fn tiny_tolerances_huge_regions_and_tiny_disks_take_bounded_work() {
    let region = square_at(p(0.0, 0.0), 10.0);
    let team = disks(&[p(2.0, 3.0), p(7.0, 4.0), p(5.0, 8.0)], 0.3);
    for tol in [1e-15, 1e-300, f64::MIN_POSITIVE, 5e-324] {
        let t = std::time::Instant::now();
        let gv = guaranteed_cells(&region, &team, tol).expect("gV");
        let dgv = dual_guaranteed_cells(&region, &team, tol).expect("dgV");
        let total: usize = gv.iter().chain(&dgv).map(|c| c.vertices().len()).sum();
        assert!(total < 2_000_000, "{tol}: {total} vertices");
        assert!(t.elapsed().as_secs_f64() < 5.0, "{tol}: {:?}", t.elapsed());
        // Still the cells: gV inside dgV, areas sensible.
        for (g, d) in gv.iter().zip(&dgv) {
            assert!(g.area() > 0.0 && g.area() < d.area());
        }
    }
    // Beyond ±1e100 a region is refused by name, not computed with overflowing squares.
    assert!(matches!(
        ConvexPolygon::rectangle(p(0.0, 0.0), p(1e150, 1e150)),
        Err(Error::InvalidParameter { .. })
    ));
    // A huge region at an ordinary tolerance: the floor (relative to the region) applies.
    let huge = square_at(p(-5e89, -5e89), 1e90);
    let team_huge: Vec<Disk> = team
        .iter()
        .map(|d| {
            Disk::new(
                p(d.center().x * 1e89 - 5e89, d.center().y * 1e89 - 5e89),
                3e88,
            )
            .unwrap()
        })
        .collect();
    for tol in [1e-3, 1.0] {
        let gv = guaranteed_cells(&huge, &team_huge, tol).expect("gV");
        let dgv = dual_guaranteed_cells(&huge, &team_huge, tol).expect("dgV");
        let total: usize = gv.iter().chain(&dgv).map(|c| c.vertices().len()).sum();
        assert!(total < 2_000_000, "{total}");
        let sum: f64 = voronoi_cells(
            &huge,
            &team_huge.iter().map(Disk::center).collect::<Vec<_>>(),
        )
        .unwrap()
        .iter()
        .map(Cell::area)
        .sum();
        assert!((sum / huge.area() - 1.0).abs() < 1e-9);
    }
    // Disks of radius 1e-51 next to ordinary ones.
    let mut tiny = team.clone();
    tiny.push(Disk::new(p(2.5, 3.0), 1e-51).unwrap());
    tiny.push(Disk::new(p(2.5, 3.5), 1e-300).unwrap());
    for tol in [1e-3, 1e-9, 1e-15] {
        let gv = guaranteed_cells(&region, &tiny, tol).expect("gV");
        let dgv = dual_guaranteed_cells(&region, &tiny, tol).expect("dgV");
        let total: usize = gv.iter().chain(&dgv).map(|c| c.vertices().len()).sum();
        assert!(total < 2_000_000, "{tol}: {total}");
    }
}

// ---- 3. Silent wrong answers ------------------------------------------------------------------

#[test]
fn projections_of_far_points_land_in_the_region() {
    for region in [
        square_at(p(0.0, 0.0), 1.0),
        square_at(p(5e5, 4e6), 10.0),
        ConvexPolygon::new(vec![p(0.0, 0.0), p(3.0, -1.0), p(5.0, 2.0), p(1.0, 4.0)]).unwrap(),
    ] {
        for q in [
            p(1e154, 3e154),
            p(-1e155, 2.0),
            p(1e200, -1e200),
            p(-1e300, 1e300),
            p(f64::MAX, f64::MAX),
            p(-f64::MAX, f64::MAX),
            p(f64::MAX, 0.5),
            p(0.5, -f64::MAX),
            p(2.0, 0.5),
        ] {
            let r = region.project(&q).expect("a projection");
            assert!(region.contains(&r), "{q:?} -> {r:?}");
        }
    }
    // The nearest point, not just some point: a far point straight right of the square
    // projects onto its right edge at the same height.
    let sq = square_at(p(0.0, 0.0), 1.0);
    let r = sq.project(&p(1e200, 0.25)).unwrap();
    assert!((r - p(1.0, 0.25)).norm() < 1e-12, "{r:?}");
    let r = sq.project(&p(1e200, 1e200)).unwrap();
    assert_eq!(r, p(1.0, 1.0));
}

#[test]
fn ray_exit_distance_is_finite_and_accepts_any_nonzero_direction() {
    let sq = square_at(p(0.0, 0.0), 1.0);
    let o = p(0.25, 0.5);
    for (d, want) in [
        (Vector2::new(1e-320, 0.0), 0.75),
        (Vector2::new(5e-324, 5e-324), 0.5 * 2f64.sqrt()),
        (Vector2::new(1e300, 0.0), 0.75),
        (Vector2::new(f64::MAX, f64::MAX), 0.5 * 2f64.sqrt()),
        (Vector2::new(-f64::MAX, 0.0), 0.25),
    ] {
        let t = sq.ray_exit_distance(&o, &d).expect("a direction");
        assert!((t - want).abs() < 1e-12, "{d:?}: {t}");
    }
    assert!(matches!(
        sq.ray_exit_distance(&o, &Vector2::zeros()),
        Err(Error::InvalidParameter { .. })
    ));
    // From the boundary, pointing out: zero; never infinite.
    let t = sq
        .ray_exit_distance(&p(1.0, 0.5), &Vector2::new(1.0, 0.0))
        .unwrap();
    assert_eq!(t, 0.0);
    // An origin at a UTM offset, on the boundary up to rounding, is accepted.
    let utm = square_at(p(512_345.6, 4_012_345.7), 10.0);
    let b = p(512_345.6 + 10.0, 4_012_345.7 + 3.3);
    let t = utm
        .ray_exit_distance(&b, &Vector2::new(-1.0, 0.0))
        .expect("on the boundary");
    assert!((t - 10.0).abs() < 1e-6, "{t}");
}

/// Counts, over a grid of sample points and far points, the cells claiming each point.
fn assert_cells_partition(region: &ConvexPolygon, cells: &[Cell], what: &str) {
    let (lo, hi) = region.bounding_box();
    let size = (hi - lo).norm();
    for c in cells {
        for far in [
            p(hi.x + size, hi.y + size),
            p(lo.x - 3.0 * size, lo.y),
            p(lo.x, hi.y + 0.5 * size),
            p(hi.x + 1e-3 * size, 0.5 * (lo.y + hi.y)),
        ] {
            assert!(!c.contains(&far), "{what}: far point {far:?} in a cell");
        }
    }
    let k = 37;
    for a in 0..k {
        for b in 0..k {
            let q = p(
                lo.x + (hi.x - lo.x) * (a as f64 + 0.5) / k as f64,
                lo.y + (hi.y - lo.y) * (b as f64 + 0.5) / k as f64,
            );
            if !region.contains(&q) {
                continue;
            }
            let owners = cells.iter().filter(|c| c.contains(&q)).count();
            assert!((1..=4).contains(&owners), "{what}: {q:?} in {owners} cells");
        }
    }
}

#[test]
fn containment_is_robust_to_repeated_and_collinear_vertices_on_lattices() {
    for (n, offset, turn) in [
        (4, 0.0, 0.0),
        (5, 0.0, 0.0),
        (6, 1e6, 0.0),
        (7, 0.0, 0.3),
        (3, 4e6, 0.0),
    ] {
        let side = n as f64;
        let region = square_at(p(offset, offset), side);
        let mut sites = Vec::new();
        for a in 0..n {
            for b in 0..n {
                let (x, y) = (a as f64 + 0.5 - 0.5 * side, b as f64 + 0.5 - 0.5 * side);
                let (s, c) = f64::sin_cos(turn);
                let q = p(
                    offset + 0.5 * side + c * x - s * y,
                    offset + 0.5 * side + s * x + c * y,
                );
                if region.contains(&q) {
                    sites.push(q);
                }
            }
        }
        let cells = voronoi_cells(&region, &sites).expect("V");
        assert_cells_partition(&region, &cells, "V");
        let team = disks(&sites, 0.0);
        let gv = guaranteed_cells(&region, &team, 1e-3).expect("gV");
        assert_cells_partition(&region, &gv, "gV r=0");
    }
}

#[test]
fn team_and_per_robot_routes_use_one_coincidence_rule() {
    let region = square_at(p(-5.0, -5.0), 10.0);
    for gap in [3e-237, 1e-300, 1e-20, 1e-13] {
        let sites = [p(0.0, 0.0), p(gap, 0.0), p(3.0, 2.0)];
        let team = disks(&sites, 0.0);
        let coincident = |r: Result<_, Error>| {
            matches!(
                r,
                Err(Error::CoincidentRobots {
                    first: 0,
                    second: 1,
                    ..
                })
            )
        };
        assert!(
            coincident(voronoi_cells(&region, &sites).map(drop)),
            "{gap}"
        );
        assert!(
            coincident(guaranteed_cells(&region, &team, 1e-3).map(drop)),
            "{gap}"
        );
        assert!(
            coincident(dual_guaranteed_cells(&region, &team, 1e-3).map(drop)),
            "{gap}"
        );
        for i in 0..3 {
            assert!(
                coincident(voronoi_cell(i, &region, &sites).map(drop)),
                "{gap} {i}"
            );
            assert!(
                coincident(guaranteed_cell(i, &region, &team, 1e-3).map(drop)),
                "{gap} {i}"
            );
            assert!(
                coincident(dual_guaranteed_cell(i, &region, &team, 1e-3).map(drop)),
                "{gap} {i}"
            );
        }
    }
    // Just above the rule: every route accepts, and the two sites split the space.
    let sites = [p(0.0, 0.0), p(1e-10, 0.0), p(3.0, 2.0)];
    let v = voronoi_cells(&region, &sites).expect("distinct");
    let total: f64 = v.iter().map(Cell::area).sum();
    assert!((total - 100.0).abs() < 1e-9);
    for (i, cell) in v.iter().enumerate() {
        let one = voronoi_cell(i, &region, &sites).unwrap();
        assert!((one.area() - cell.area()).abs() < 1e-12 * 100.0);
    }
}

#[test]
fn a_centre_just_outside_the_region_gets_cells_of_positive_area_or_is_refused() {
    for (offset, side, out) in [
        (0.0, 1.0, 1e-13),
        (0.0, 1e-5, 1e-18),
        (0.0, 1e-5, 5e-13),
        (0.0, 1e-5, 9e-13),
        (5e5, 10.0, 1e-12),
        (5e5, 10.0, 4e-7),
        (4e6, 10.0, 3e-6),
    ] {
        let region = square_at(p(offset, offset), side);
        let centres = [
            p(offset - out, offset + 0.5 * side),
            p(offset + 0.7 * side, offset + 0.5 * side),
            p(offset + 0.5 * side, offset + side + out),
            p(offset - out, offset - out),
        ];
        let what = format!("{offset} {side} {out}");
        for r in [0.0, 0.01 * side] {
            let team = disks(&centres, r);
            let (gv, dgv) = match (
                guaranteed_cells(&region, &team, 1e-4 * side),
                dual_guaranteed_cells(&region, &team, 1e-4 * side),
            ) {
                (Ok(g), Ok(d)) => (g, d),
                (Err(Error::OutsideRegion { .. }), Err(Error::OutsideRegion { .. })) => continue,
                other => panic!("{what}: {other:?}"),
            };
            for (i, (g, d)) in gv.iter().zip(&dgv).enumerate() {
                assert!(g.area() > 0.0 && d.area() >= g.area(), "{what} {r} {i}");
                assert!(region.contains(&g.kernel()), "{what}");
            }
        }
        match voronoi_cells(&region, &centres) {
            Ok(v) => {
                let total: f64 = v.iter().map(Cell::area).sum();
                assert!(v.iter().all(|c| c.area() > 0.0), "{what}");
                assert!((total / region.area() - 1.0).abs() < 1e-9, "{what}");
            }
            Err(Error::OutsideRegion { .. }) => {}
            Err(e) => panic!("{what}: {e}"),
        }
        // Farther out: refused.
        let far = [p(offset - 1e-6 * side, offset + 0.5 * side), centres[1]];
        assert!(matches!(
            voronoi_cells(&region, &far),
            Err(Error::OutsideRegion { index: 0, .. })
        ));
    }
}

// ---- 4. dgV ⊇ V for nearly coincident sites ---------------------------------------------------

/// Whether some cell of `dgv` holds each point of the true V cells of `sites`, on a grid.
fn assert_dual_covers_voronoi(region: &ConvexPolygon, sites: &[Point2<f64>], r: f64, what: &str) {
    let team = disks(sites, r);
    let dgv = match dual_guaranteed_cells(region, &team, 1e-6 * region.diameter()) {
        Ok(d) => d,
        Err(Error::CoincidentRobots { .. }) => {
            // Refused: then V and gV refuse too.
            assert!(matches!(
                voronoi_cells(region, sites),
                Err(Error::CoincidentRobots { .. })
            ));
            assert!(matches!(
                guaranteed_cells(region, &team, 1e-3),
                Err(Error::CoincidentRobots { .. })
            ));
            return;
        }
        Err(e) => panic!("{what}: {e}"),
    };
    let gv = guaranteed_cells(region, &team, 1e-6 * region.diameter()).expect("gV");
    let v = voronoi_cells(region, sites).expect("V");
    let (lo, hi) = region.bounding_box();
    let k = 61;
    for a in 0..=k {
        for b in 0..=k {
            let q = p(
                lo.x + (hi.x - lo.x) * a as f64 / k as f64,
                lo.y + (hi.y - lo.y) * b as f64 / k as f64,
            );
            // The true V owner(s), by brute force.
            let d: Vec<f64> = sites.iter().map(|s| (q - s).norm()).collect();
            let best = d.iter().copied().fold(f64::INFINITY, f64::min);
            for i in 0..sites.len() {
                if d[i] == best {
                    assert!(dgv[i].contains(&q), "{what}: {q:?} of V_{i} not in dgV_{i}");
                    assert!(
                        v[i].contains(&q),
                        "{what}: {q:?} of V_{i} not in the computed V_{i}"
                    );
                }
                if gv[i].contains(&q) {
                    assert!(d[i] == best, "{what}: {q:?} in gV_{i} but not in V_{i}");
                }
            }
        }
    }
}

#[test]
fn nearly_coincident_sites_keep_the_dual_cells_around_the_voronoi_cells() {
    let region = square_at(p(0.0, 0.0), 10.0);
    let base = [
        p(1.3, 2.2),
        p(7.9, 1.4),
        p(5.5, 8.1),
        p(2.2, 7.7),
        p(8.8, 8.2),
    ];
    for gap in [6.5e-11, 1e-9, 3e-8, 1e-6, 2e-11, 1.5e-11] {
        for dir in [0.0f64, 0.7, 1.9] {
            let mut sites: Vec<_> = base.to_vec();
            let c = p(4.4, 4.9);
            sites.push(c);
            sites.push(c + Vector2::new(dir.cos(), dir.sin()) * gap);
            for r in [0.0, 0.2 * gap, 0.45 * gap] {
                assert_dual_covers_voronoi(&region, &sites, r, &format!("10x10 gap {gap} r {r}"));
            }
        }
    }
    // Just above the near-coincidence guard (1.2e-7 apart in the unit square): the bisector,
    // seen almost along itself from either site, once moved its end on the region's edge by
    // ε R²/d along itself, and a sliver of V₁ next to the edge x = 1 was in no dgV cell.
    let unit = square_at(p(0.0, 0.0), 1.0);
    let sites = [
        p(0.0, 0.0),
        p(0.0, 0.9618092920773491),
        p(5.7202058384722955e-9, 0.9618093919136113),
    ];
    let dgv = dual_guaranteed_cells(&unit, &disks(&sites, 0.0), 1e-4).unwrap();
    assert!(dgv[1].contains(&p(1.0, 0.5294117647058824)));
    assert_dual_covers_voronoi(&unit, &sites, 0.0, "unit square, gap 1.2e-7");
    // Sites 1e-12 apart in a region 1e-5 across, and the same at a UTM offset.
    for offset in [0.0, 1e-3, 5e5] {
        let side = 1e-5;
        let region = square_at(p(offset, offset), side);
        let o = Vector2::new(offset, offset);
        let sites: Vec<_> = [(0.2, 0.3), (0.8, 0.25), (0.5, 0.7), (0.5, 0.7 + 1e-7)]
            .iter()
            .map(|&(x, y)| p(x, y) * side + o)
            .collect();
        assert_dual_covers_voronoi(&region, &sites, 0.0, &format!("1e-5 at {offset}"));
    }
}

// ---- 5. Real-world coordinates ------------------------------------------------------------------

#[test]
fn regions_far_from_the_origin_are_accepted_and_tile_exactly() {
    for (offset, side) in [
        (1e6, 1.0),
        (1e8, 10.0),
        (4e6, 10.0),
        (1e7, 100.0),
        (-1e7, 1.0),
    ] {
        let region = square_at(p(offset, offset * 0.5), side);
        assert!(
            (region.area() / (side * side) - 1.0).abs() < 1e-9,
            "{offset} {side}"
        );
        let c = region.centroid();
        assert!(
            (c - p(offset + 0.5 * side, offset * 0.5 + 0.5 * side)).norm() < 1e-9 * side.max(1.0)
        );
        let sites: Vec<_> = [
            (0.2, 0.3),
            (0.8, 0.25),
            (0.5, 0.7),
            (0.1, 0.9),
            (0.9, 0.9),
            (0.45, 0.5),
        ]
        .iter()
        .map(|&(x, y)| p(offset + x * side, offset * 0.5 + y * side))
        .collect();
        let v = voronoi_cells(&region, &sites).expect("V");
        let total: f64 = v.iter().map(Cell::area).sum();
        assert!(
            (total / region.area() - 1.0).abs() < 1e-9,
            "{offset}: {total}"
        );
        // Against the same configuration at the origin.
        let here = square_at(p(0.0, 0.0), side);
        let local: Vec<_> = sites
            .iter()
            .map(|s| p(s.x - offset, s.y - offset * 0.5))
            .collect();
        let v0 = voronoi_cells(&here, &local).unwrap();
        for (a, b) in v.iter().zip(&v0) {
            assert!((a.area() - b.area()).abs() < 1e-7 * side * side, "{offset}");
        }
        let team = disks(&sites, 0.02 * side);
        let team0 = disks(&local, 0.02 * side);
        let mut part = Partitioner::new();
        let (mut gv, mut dgv, mut gv0, mut dgv0) = (vec![], vec![], vec![], vec![]);
        part.guaranteed_and_dual_cells_into(&region, &team, 1e-4 * side, &mut gv, &mut dgv)
            .expect("gV, dgV");
        part.guaranteed_and_dual_cells_into(&here, &team0, 1e-4 * side, &mut gv0, &mut dgv0)
            .unwrap();
        for i in 0..sites.len() {
            assert!(
                (gv[i].area() - gv0[i].area()).abs() < 1e-6 * side * side,
                "{offset} gV {i}"
            );
            assert!(
                (dgv[i].area() - dgv0[i].area()).abs() < 1e-6 * side * side,
                "{offset} dgV {i}"
            );
        }
    }
}

#[test]
fn failed_team_calls_leave_the_cells_alone() {
    let region = square_at(p(0.0, 0.0), 10.0);
    let team = disks(&[p(2.0, 3.0), p(7.0, 4.0), p(5.0, 8.0)], 0.3);
    let mut part = Partitioner::new();
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    part.guaranteed_and_dual_cells_into(&region, &team, 1e-3, &mut gv, &mut dgv)
        .unwrap();
    let before = (gv.clone(), dgv.clone());
    let bad = disks(&[p(2.0, 3.0), p(2.0, 3.0)], 0.1);
    assert!(
        part.guaranteed_and_dual_cells_into(&region, &bad, 1e-3, &mut gv, &mut dgv)
            .is_err()
    );
    assert_eq!((gv.clone(), dgv.clone()), before);
    // And a good call after it gives the same cells as the first.
    part.guaranteed_and_dual_cells_into(&region, &team, 1e-3, &mut gv, &mut dgv)
        .unwrap();
    assert_eq!((gv, dgv), before);
}

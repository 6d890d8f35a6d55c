//! Property tests of the partitions: tiling, the gV ⊆ V(p) ⊆ dgV sandwich, disjointness,
//! the side of the exact boundary each approximation lies on, convergence in the tolerance,
//! and per-robot = team-level.

use coverage_control::geometry::{
    Cell, ConvexPolygon, Disk, Partitioner, dual_guaranteed_cell, dual_guaranteed_cells,
    guaranteed_cell, guaranteed_cells, voronoi_cell, voronoi_cells,
};
use nalgebra::{Point2, Vector2};
use proptest::prelude::*;

const SIDE: f64 = 10.0;

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(SIDE, SIDE)).unwrap()
}

/// 2–12 robots with distinct centres in the square and radii up to 0.4.
fn team() -> impl Strategy<Value = Vec<Disk>> {
    prop::collection::vec((0.0..SIDE, 0.0..SIDE, 0.0..0.4f64), 2..12).prop_filter_map(
        "distinct centres",
        |v| {
            let disks: Vec<_> = v
                .iter()
                .map(|&(x, y, r)| Disk::new(Point2::new(x, y), r).unwrap())
                .collect();
            for (i, a) in disks.iter().enumerate() {
                for b in &disks[i + 1..] {
                    if (a.center() - b.center()).norm() < 1e-3 {
                        return None;
                    }
                }
            }
            Some(disks)
        },
    )
}

/// A grid of sample points over the square (offset so none falls on a cell edge by design).
fn samples(n: usize) -> impl Iterator<Item = Point2<f64>> {
    (0..n * n).map(move |k| {
        let (i, j) = (k % n, k / n);
        Point2::new(
            (i as f64 + 0.37) * SIDE / n as f64,
            (j as f64 + 0.61) * SIDE / n as f64,
        )
    })
}

/// Distance from `q` to the polygon boundary of `c`.
fn boundary_distance(c: &Cell, q: &Point2<f64>) -> f64 {
    let v = c.vertices();
    let n = v.len();
    (0..n)
        .map(|k| {
            let (a, b) = (v[k], v[(k + 1) % n]);
            let t = ((q - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - q).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

fn in_exact_gv(disks: &[Disk], i: usize, q: &Point2<f64>, slack: f64) -> bool {
    let (ci, ri) = (disks[i].center(), disks[i].radius());
    disks.iter().enumerate().all(|(j, d)| {
        j == i || (q - d.center()).norm() - (q - ci).norm() >= ri + d.radius() - slack
    })
}

fn in_exact_dgv(disks: &[Disk], i: usize, q: &Point2<f64>, slack: f64) -> bool {
    let (ci, ri) = (disks[i].center(), disks[i].radius());
    disks.iter().enumerate().all(|(j, d)| {
        j == i || (q - ci).norm() - (q - d.center()).norm() <= ri + d.radius() + slack
    })
}

/// True positions inside the disks (and the region), one (radial share, angle) per disk.
fn true_positions(disks: &[Disk], offsets: &[(f64, f64)]) -> Vec<Point2<f64>> {
    disks
        .iter()
        .zip(offsets)
        .map(|(d, &(s, a))| {
            let p = d.center() + Vector2::new(a.cos(), a.sin()) * (s * d.radius());
            region().project(&p).unwrap()
        })
        .collect()
}

/// At sample point `q`, with robots truly at `truth`: gV ⊆ V(truth) (up to the boundary),
/// V(truth) ⊆ dgV, and at most one gV cell holds `q`.
fn sandwich_at(
    gv: &[Cell],
    dgv: &[Cell],
    truth: &[Point2<f64>],
    q: &Point2<f64>,
) -> Result<(), TestCaseError> {
    let nearest = (0..truth.len())
        .min_by(|&a, &b| (q - truth[a]).norm().total_cmp(&(q - truth[b]).norm()))
        .unwrap();
    for i in 0..gv.len() {
        let in_v = i == nearest;
        if gv[i].contains(q) {
            prop_assert!(in_v || boundary_distance(&gv[i], q) < 1e-9, "gV {i} ⊄ V");
        }
        if in_v {
            prop_assert!(dgv[i].contains(q), "V {i} ⊄ dgV");
        }
    }
    // gV cells are pairwise disjoint.
    prop_assert!(gv.iter().filter(|c| c.contains(q)).count() <= 1);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn voronoi_cells_tile_the_region(disks in team()) {
        let sites: Vec<_> = disks.iter().map(Disk::center).collect();
        let cells = voronoi_cells(&region(), &sites).unwrap();
        let total: f64 = cells.iter().map(Cell::area).sum();
        prop_assert!((total - SIDE * SIDE).abs() < 1e-9 * SIDE * SIDE);
        for q in samples(25) {
            let owners = cells.iter().filter(|c| c.contains(&q)).count();
            let on_edge = cells.iter().any(|c| boundary_distance(c, &q) < 1e-9);
            prop_assert!(owners == 1 || on_edge, "{q} in {owners} cells");
        }
        // Per-robot and envelope routes agree with the Delaunay route.
        for (i, c) in cells.iter().enumerate() {
            let one = voronoi_cell(i, &region(), &sites).unwrap();
            prop_assert!((one.area() - c.area()).abs() < 1e-9);
        }
    }

    #[test]
    fn guaranteed_within_true_voronoi_within_dual(
        disks in team(),
        offsets in prop::collection::vec((0.0..1.0f64, 0.0..std::f64::consts::TAU), 12),
    ) {
        let tol = 1e-3;
        let gv = guaranteed_cells(&region(), &disks, tol).unwrap();
        let dgv = dual_guaranteed_cells(&region(), &disks, tol).unwrap();
        let truth = true_positions(&disks, &offsets);
        prop_assume!(truth.iter().enumerate().all(|(i, a)| truth[i + 1..].iter().all(|b| (a - b).norm() > 1e-9)));
        for q in samples(30) {
            sandwich_at(&gv, &dgv, &truth, &q)?;
        }
    }

    #[test]
    fn approximations_lie_on_the_safe_side(disks in team()) {
        let tol = 2e-3;
        let gv = guaranteed_cells(&region(), &disks, tol).unwrap();
        let dgv = dual_guaranteed_cells(&region(), &disks, tol).unwrap();
        for i in 0..disks.len() {
            // Computed gV vertices are on or inside the exact gV; computed dgV vertices on or
            // outside the exact dgV's interior.
            for v in gv[i].vertices() {
                prop_assert!(in_exact_gv(&disks, i, v, 1e-9));
            }
            // Exact-cell samples: inside the computed dgV; computed-gV samples inside exact gV.
            for q in samples(30) {
                if in_exact_dgv(&disks, i, &q, -1e-9) {
                    prop_assert!(dgv[i].contains(&q), "exact dgV point {q} outside computed dgV {i}");
                }
                if gv[i].contains(&q) {
                    prop_assert!(in_exact_gv(&disks, i, &q, 1e-9));
                }
                // Within the tolerance: exact gV points are within tol of the computed gV.
                if in_exact_gv(&disks, i, &q, -1e-9) && !gv[i].contains(&q) {
                    prop_assert!(boundary_distance(&gv[i], &q) <= tol + 1e-9);
                }
                if dgv[i].contains(&q) && !in_exact_dgv(&disks, i, &q, 1e-9) {
                    prop_assert!(boundary_distance(&dgv[i], &q) <= tol + 1e-9);
                }
            }
        }
    }

    #[test]
    fn area_error_shrinks_with_the_tolerance(disks in team()) {
        let fine = 1e-7;
        let gv_ref = guaranteed_cells(&region(), &disks, fine).unwrap();
        let dgv_ref = dual_guaranteed_cells(&region(), &disks, fine).unwrap();
        let mut last = (f64::INFINITY, f64::INFINITY);
        for tol in [1e-1, 1e-2, 1e-3, 1e-4] {
            let gv = guaranteed_cells(&region(), &disks, tol).unwrap();
            let dgv = dual_guaranteed_cells(&region(), &disks, tol).unwrap();
            let mut err = (0.0, 0.0);
            for i in 0..disks.len() {
                // Inner approximations grow, outer ones shrink, towards the exact area.
                prop_assert!(gv[i].area() <= gv_ref[i].area() + 1e-9);
                prop_assert!(dgv[i].area() >= dgv_ref[i].area() - 1e-9);
                err.0 += gv_ref[i].area() - gv[i].area();
                err.1 += dgv[i].area() - dgv_ref[i].area();
            }
            let perimeter_bound = 4.0 * SIDE * disks.len() as f64 * 4.0;
            prop_assert!(err.0 <= tol * perimeter_bound && err.1 <= tol * perimeter_bound);
            prop_assert!(err.0 <= last.0 + 1e-12 && err.1 <= last.1 + 1e-12);
            last = err;
        }
    }

    #[test]
    fn per_robot_cells_equal_team_cells(disks in team()) {
        let tol = 1e-3;
        let mut partitioner = Partitioner::new();
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        partitioner
            .guaranteed_and_dual_cells_into(&region(), &disks, tol, &mut gv, &mut dgv)
            .unwrap();
        let gv_team = guaranteed_cells(&region(), &disks, tol).unwrap();
        let dgv_team = dual_guaranteed_cells(&region(), &disks, tol).unwrap();
        for i in 0..disks.len() {
            let g = guaranteed_cell(i, &region(), &disks, tol).unwrap();
            let d = dual_guaranteed_cell(i, &region(), &disks, tol).unwrap();
            prop_assert!((g.area() - gv[i].area()).abs() < 1e-9);
            prop_assert!((d.area() - dgv[i].area()).abs() < 1e-9);
            prop_assert!((gv_team[i].area() - gv[i].area()).abs() < 1e-9);
            prop_assert!((dgv_team[i].area() - dgv[i].area()).abs() < 1e-9);
            prop_assert_eq!(g.kernel(), disks[i].center());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// At the fine tolerance of issue 15 (1e-6, hundreds of vertices per cell): the computed
    /// gV vertices lie in the exact gV, the computed gV and dgV are on their safe sides of
    /// the exact cells and within the tolerance of them, gV ⊆ V(p) ⊆ dgV for true positions
    /// in the disks, and the gV cells are disjoint while the dgV cells cover the region.
    #[test]
    fn fine_tolerance_keeps_the_sandwich_and_the_sides(
        disks in team(),
        offsets in prop::collection::vec((0.0..1.0f64, 0.0..std::f64::consts::TAU), 12),
    ) {
        let tol = 1e-6;
        let gv = guaranteed_cells(&region(), &disks, tol).unwrap();
        let dgv = dual_guaranteed_cells(&region(), &disks, tol).unwrap();
        let truth = true_positions(&disks, &offsets);
        for (i, cell) in gv.iter().enumerate() {
            for v in cell.vertices() {
                prop_assert!(in_exact_gv(&disks, i, v, 1e-9));
            }
        }
        let gv_total: f64 = gv.iter().map(Cell::area).sum();
        let dgv_total: f64 = dgv.iter().map(Cell::area).sum();
        prop_assert!(gv_total <= SIDE * SIDE * (1.0 + 1e-12));
        prop_assert!(dgv_total >= SIDE * SIDE * (1.0 - 1e-12));
        for q in samples(30) {
            sandwich_at(&gv, &dgv, &truth, &q)?;
            for i in 0..disks.len() {
                if gv[i].contains(&q) {
                    prop_assert!(in_exact_gv(&disks, i, &q, 1e-9));
                }
                if in_exact_dgv(&disks, i, &q, -1e-9) {
                    prop_assert!(dgv[i].contains(&q), "exact dgV point {q} outside computed dgV {i}");
                }
                if in_exact_gv(&disks, i, &q, -1e-9) && !gv[i].contains(&q) {
                    prop_assert!(boundary_distance(&gv[i], &q) <= tol + 1e-9);
                }
                if dgv[i].contains(&q) && !in_exact_dgv(&disks, i, &q, 1e-9) {
                    prop_assert!(boundary_distance(&dgv[i], &q) <= tol + 1e-9);
                }
            }
        }
    }
}

/// Whether every fan triangle (kernel, vₖ, vₖ₊₁) of `cell` turns counter-clockwise (to a
/// relative 1e-9 of its reach squared) and the fan winds at most once: the outline is
/// star-shaped about the kernel, as every cell of the crate is (and as a cell read back
/// through serde must be).
fn star_shaped_about_kernel(cell: &Cell) -> Result<(), String> {
    let (k, v) = (cell.kernel(), cell.vertices());
    let reach = v.iter().map(|p| (p - k).norm()).fold(0.0, f64::max);
    let mut winding = 0.0;
    for j in 0..v.len() {
        let (a, b) = (v[j] - k, v[(j + 1) % v.len()] - k);
        let turn = a.x * b.y - a.y * b.x;
        if turn < -1e-9 * reach * reach {
            return Err(format!(
                "edge {j} of {} turns clockwise ({turn:e})",
                v.len()
            ));
        }
        winding += turn.atan2(a.dot(&b));
    }
    if winding > std::f64::consts::TAU * (1.0 + 1e-9) {
        return Err(format!("winds {} times", winding / std::f64::consts::TAU));
    }
    Ok(())
}

proptest! {
    /// A neighbour whose disk nearly touches the robot's brings the gV boundary closer to the
    /// robot's centre than a coarse tolerance: the sampled arc hugs the centre and spans
    /// most of a turn about it. Every gV and dgV cell stays star-shaped about its kernel
    /// (once a chord went the long way round and passed on the far side of the centre).
    #[test]
    fn cells_stay_star_shaped_when_disks_nearly_touch(
        (x, y) in (2.0..8.0f64, 2.0..8.0f64),
        (r0, r1) in (0.0..0.4f64, 0.0..0.4f64),
        angle in 0.0..std::f64::consts::TAU,
        log_gap in -7.0..-1.0f64,
        log_tol in -4.0..-1.0f64,
        others in proptest::collection::vec((0.5..9.5f64, 0.5..9.5f64, 0.0..0.3f64), 0..4),
    ) {
        let d = r0 + r1 + 10f64.powf(log_gap);
        let c0 = Point2::new(x, y);
        let c1 = c0 + Vector2::new(angle.cos(), angle.sin()) * d;
        prop_assume!(region().contains(&c1));
        let mut disks = vec![Disk::new(c0, r0).unwrap(), Disk::new(c1, r1).unwrap()];
        disks.extend(others.iter().map(|&(x, y, r)| Disk::new(Point2::new(x, y), r).unwrap()));
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        let tol = 10f64.powf(log_tol);
        match Partitioner::new().guaranteed_and_dual_cells_into(&region(), &disks, tol, &mut gv, &mut dgv) {
            Ok(()) => {}
            // Random extra robots may coincide or overlap: nothing to check then.
            Err(_) => return Ok(()),
        }
        for (i, cell) in gv.iter().chain(&dgv).enumerate() {
            if let Err(e) = star_shaped_about_kernel(cell) {
                prop_assert!(false, "cell {i} ({:?}) at tolerance {tol:e}: {e}", cell.kind());
            }
        }
    }
}

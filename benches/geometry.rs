//! Partition timings: V (fresh and into reused cells), gV, dgV (and gV+dgV from one search)
//! for N = 10 … 10,000 robots at unit mean spacing (a √N × √N square), radii 5–15 % of the
//! spacing, tolerance 10⁻³; and our bounded Voronoi against geo's Voronoi clipped to the same
//! square; and the planner's step (gV + dgV of the whole team, reused buffers) for 8 … 1,000
//! robots in a 10 × 10 square with radii 0.1–0.3; the same gV and dgV at tolerances 10⁻⁶
//! (`partition_1e-6`) and 1 (`partition_envelopes`: no arc sampled, the envelopes alone).

use std::hint::black_box;

use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner, power_cells_into};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use geo::{Voronoi, VoronoiClip, VoronoiParams};
use nalgebra::Point2;
use rand::{RngExt, SeedableRng};

const SIZES: [usize; 4] = [10, 100, 1_000, 10_000];
const TOLERANCE: f64 = 1e-3;

fn scenario(n: usize) -> (ConvexPolygon, Vec<Disk>) {
    let side = (n as f64).sqrt();
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(side, side))
        .expect("valid square");
    let mut rng = rand::rngs::StdRng::seed_from_u64(n as u64);
    let disks = (0..n)
        .map(|_| {
            let c = Point2::new(rng.random_range(0.0..side), rng.random_range(0.0..side));
            Disk::new(c, rng.random_range(0.05..0.15)).expect("valid disk")
        })
        .collect();
    (region, disks)
}

/// gV + dgV from one search per robot into reused cells, as the planner calls it.
fn bench_gv_and_dgv(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    n: usize,
    region: &ConvexPolygon,
    disks: &[Disk],
) {
    let mut p = Partitioner::new();
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    group.bench_with_input(BenchmarkId::new("gv_and_dgv_reused", n), &n, |b, _| {
        b.iter(|| {
            p.guaranteed_and_dual_cells_into(region, disks, TOLERANCE, &mut gv, &mut dgv)
                .expect("ok");
            black_box((&gv, &dgv));
        })
    });
}

/// The planner's case: `n` robots in a fixed 10 × 10 square, uncertainty radii 0.1–0.3.
fn planner_scenario(n: usize) -> (ConvexPolygon, Vec<Disk>) {
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))
        .expect("valid square");
    let mut rng = rand::rngs::StdRng::seed_from_u64(1_000 + n as u64);
    let disks = (0..n)
        .map(|_| {
            let c = Point2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0));
            Disk::new(c, rng.random_range(0.1..0.3)).expect("valid disk")
        })
        .collect();
    (region, disks)
}

fn planner_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("planner_step");
    group.sample_size(10);
    for n in [8, 100, 1_000] {
        let (region, disks) = planner_scenario(n);
        bench_gv_and_dgv(&mut group, n, &region, &disks);
    }
    group.finish();
}

fn partitions(c: &mut Criterion) {
    let mut group = c.benchmark_group("partition");
    group.sample_size(10);
    for n in SIZES {
        let (region, disks) = scenario(n);
        let sites: Vec<_> = disks.iter().map(Disk::center).collect();
        let mut p = Partitioner::new();
        // A new partitioner each time: a new triangulation (the kept one is only repaired,
        // see `lloyd_step` in benches/coverage.rs for a moving team).
        group.bench_with_input(BenchmarkId::new("voronoi", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    Partitioner::new()
                        .voronoi_cells(&region, &sites)
                        .expect("ok"),
                )
            })
        });
        // As a planner calls it every step: into the previous step's cells, here for sites
        // that stayed put (the kept triangulation needs no flip).
        let mut cells = Vec::new();
        group.bench_with_input(BenchmarkId::new("voronoi_into", n), &n, |b, _| {
            b.iter(|| {
                p.voronoi_cells_into(&region, &sites, &mut cells)
                    .expect("ok");
                black_box(&cells);
            })
        });
        group.bench_with_input(BenchmarkId::new("guaranteed", n), &n, |b, _| {
            b.iter(|| black_box(p.guaranteed_cells(&region, &disks, TOLERANCE).expect("ok")))
        });
        group.bench_with_input(BenchmarkId::new("dual_guaranteed", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    p.dual_guaranteed_cells(&region, &disks, TOLERANCE)
                        .expect("ok"),
                )
            })
        });
        bench_gv_and_dgv(&mut group, n, &region, &disks);
    }
    group.finish();
}

fn against_geo(c: &mut Criterion) {
    let mut group = c.benchmark_group("bounded_voronoi");
    group.sample_size(10);
    for n in SIZES {
        let (region, disks) = scenario(n);
        let sites: Vec<_> = disks.iter().map(Disk::center).collect();
        let (lo, hi) = region.bounding_box();
        let clip = geo::Rect::new(
            geo::coord! {x: lo.x, y: lo.y},
            geo::coord! {x: hi.x, y: hi.y},
        )
        .to_polygon();
        let points = geo::MultiPoint::from(
            sites
                .iter()
                .map(|p| geo::Point::new(p.x, p.y))
                .collect::<Vec<_>>(),
        );
        let mut p = Partitioner::new();
        group.bench_with_input(BenchmarkId::new("ours", n), &n, |b, _| {
            b.iter(|| black_box(p.voronoi_cells(&region, &sites).expect("ok")))
        });
        group.bench_with_input(BenchmarkId::new("geo_clipped", n), &n, |b, _| {
            b.iter(|| {
                black_box(
                    points
                        .voronoi_cells_with_params(
                            VoronoiParams::new().clip(VoronoiClip::Polygon(&clip)),
                        )
                        .expect("ok"),
                )
            })
        });
    }
    group.finish();
}

/// Power cells into reused cells at 100 and 1,000 sites: the Voronoi scenario with weights
/// $-r^2$ (the radii squared, a spread like the planner's $-\operatorname{tr}\Sigma$), and the
/// team Voronoi of the same sites for comparison.
fn power(c: &mut Criterion) {
    let mut group = c.benchmark_group("power");
    group.sample_size(10);
    for n in [100, 1_000] {
        let (region, disks) = scenario(n);
        let sites: Vec<Point2<f64>> = disks.iter().map(Disk::center).collect();
        let weights: Vec<f64> = disks.iter().map(|d| -d.radius() * d.radius()).collect();
        let mut cells = Vec::new();
        group.bench_with_input(BenchmarkId::new("power_into", n), &n, |b, _| {
            b.iter(|| {
                power_cells_into(&region, &sites, &weights, &mut cells).expect("ok");
                black_box(&cells);
            })
        });
        let mut p = Partitioner::new();
        let mut voronoi = Vec::new();
        group.bench_with_input(BenchmarkId::new("voronoi_into", n), &n, |b, _| {
            b.iter(|| {
                p.voronoi_cells_into(&region, &sites, &mut voronoi)
                    .expect("ok");
                black_box(&voronoi);
            })
        });
    }
    group.finish();
}

/// gV and dgV at the issue-15 tolerance, 10⁻⁶ (the scenario of [`partitions`]): fresh cells,
/// and into reused cells.
fn fine_tolerance(c: &mut Criterion) {
    const FINE: f64 = 1e-6;
    let mut group = c.benchmark_group("partition_1e-6");
    group.sample_size(10);
    for n in [100, 1_000, 10_000] {
        let (region, disks) = scenario(n);
        let mut p = Partitioner::new();
        group.bench_with_input(BenchmarkId::new("guaranteed", n), &n, |b, _| {
            b.iter(|| black_box(p.guaranteed_cells(&region, &disks, FINE).expect("ok")))
        });
        group.bench_with_input(BenchmarkId::new("dual_guaranteed", n), &n, |b, _| {
            b.iter(|| black_box(p.dual_guaranteed_cells(&region, &disks, FINE).expect("ok")))
        });
        // Into reused cells, as a planner partitions every step: no fresh pages to fault in.
        let mut cells = Vec::new();
        group.bench_with_input(BenchmarkId::new("guaranteed_into", n), &n, |b, _| {
            b.iter(|| {
                p.guaranteed_cells_into(&region, &disks, FINE, &mut cells)
                    .expect("ok");
                black_box(&cells);
            })
        });
        group.bench_with_input(BenchmarkId::new("dual_guaranteed_into", n), &n, |b, _| {
            b.iter(|| {
                p.dual_guaranteed_cells_into(&region, &disks, FINE, &mut cells)
                    .expect("ok");
                black_box(&cells);
            })
        });
        // Every dgV cell's diameter (the centroid error bound's), hundreds of vertices each.
        if n <= 1_000 {
            let dual = p.dual_guaranteed_cells(&region, &disks, FINE).expect("ok");
            group.bench_with_input(BenchmarkId::new("dual_diameters", n), &n, |b, _| {
                b.iter(|| black_box(&dual).iter().map(|c| c.diameter()).sum::<f64>())
            });
        }
    }
    group.finish();
}

/// The envelopes alone: gV and dgV at a tolerance so coarse that no arc takes more than a
/// chord or two, into reused cells. What remains is the neighbour search and the envelope
/// construction, the floor under any tolerance, and under any cell representation that
/// would keep the arcs exact instead of sampling them.
fn envelopes_only(c: &mut Criterion) {
    const COARSE: f64 = 1.0;
    let mut group = c.benchmark_group("partition_envelopes");
    group.sample_size(10);
    for n in [100, 1_000, 10_000] {
        let (region, disks) = scenario(n);
        let mut p = Partitioner::new();
        let mut cells = Vec::new();
        group.bench_with_input(BenchmarkId::new("guaranteed_into", n), &n, |b, _| {
            b.iter(|| {
                p.guaranteed_cells_into(&region, &disks, COARSE, &mut cells)
                    .expect("ok");
                black_box(&cells);
            })
        });
        group.bench_with_input(BenchmarkId::new("dual_guaranteed_into", n), &n, |b, _| {
            b.iter(|| {
                p.dual_guaranteed_cells_into(&region, &disks, COARSE, &mut cells)
                    .expect("ok");
                black_box(&cells);
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    partitions,
    against_geo,
    planner_step,
    power,
    fine_tolerance,
    envelopes_only
);
criterion_main!(benches);

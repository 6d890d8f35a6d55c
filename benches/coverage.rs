//! Moments of one cell and of a 1,000-cell partition under each kind of density, and the
//! Lloyd step's geometry and moments: the bounded Voronoi partition of N random sites plus
//! every cell's moments under the paper's Gaussian scaled to the region, at the default
//! tolerance.

use std::hint::black_box;

use coverage_control::coverage::{Density, Gaussian, GridDensity, Moments, Uniform, moments};
use coverage_control::geometry::{Cell, ConvexPolygon, Partitioner};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Point2, Vector2};
use rand::{RngExt, SeedableRng};

/// A hexagon of radius ~1.5 around (5, 5): a typical cell of the 10×10 paper region.
fn one_cell() -> ConvexPolygon {
    let v = (0..6)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 6.0 + 0.3;
            Point2::new(5.0 + 1.5 * t.cos(), 5.0 + 1.4 * t.sin())
        })
        .collect();
    ConvexPolygon::new(v).expect("a hexagon")
}

/// 1,000 cells tiling the 100×100 square: a 40 × 25 grid of slightly sheared quadrilaterals.
fn partition() -> Vec<ConvexPolygon> {
    let (nx, ny) = (40, 25);
    let (w, h) = (100.0 / nx as f64, 100.0 / ny as f64);
    let corner = |i: usize, j: usize| {
        let shift = if (i + j).is_multiple_of(2) { 0.3 } else { -0.3 };
        let interior = i > 0 && i < nx && j > 0 && j < ny;
        Point2::new(
            i as f64 * w + if interior { shift } else { 0.0 },
            j as f64 * h,
        )
    };
    let mut cells = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let quad = vec![
                corner(i, j),
                corner(i + 1, j),
                corner(i + 1, j + 1),
                corner(i, j + 1),
            ];
            cells.push(ConvexPolygon::new(quad).expect("a convex quadrilateral"));
        }
    }
    cells
}

fn bench(c: &mut Criterion) {
    let paper = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt()).expect("valid");
    let small = GridDensity::sample(
        Point2::new(0.0, 0.0),
        Vector2::new(0.1, 0.1),
        101,
        101,
        |q| paper.value(q),
    )
    .expect("valid grid");
    let wide_gauss = Gaussian::isotropic(Point2::new(30.0, 60.0), 25.0).expect("valid");
    let wide_grid = GridDensity::sample(
        Point2::new(0.0, 0.0),
        Vector2::new(1.0, 1.0),
        101,
        101,
        |q| wide_gauss.value(q),
    )
    .expect("valid grid");

    let cell = one_cell();
    let mut one = c.benchmark_group("one_cell");
    one.bench_function("uniform", |b| {
        b.iter(|| moments(black_box(&cell), &Uniform::new()))
    });
    one.bench_function("gaussian", |b| b.iter(|| moments(black_box(&cell), &paper)));
    one.bench_function("grid_0.1", |b| b.iter(|| moments(black_box(&cell), &small)));
    one.finish();

    let cells = partition();
    let mut all = c.benchmark_group("partition_1000");
    all.sample_size(20);
    let run = |d: &dyn Density| {
        cells
            .iter()
            .map(|cell| moments(cell, d).map(|m| m.mass()))
            .sum::<Result<f64, _>>()
    };
    all.bench_function("uniform", |b| b.iter(|| run(&Uniform::new())));
    all.bench_function("gaussian", |b| b.iter(|| run(&wide_gauss)));
    all.bench_function("grid_1.0", |b| b.iter(|| run(&wide_grid)));
    all.finish();
}

/// `n` uniform random sites in a √n × √n square (unit mean spacing, as in the geometry
/// bench) and the paper's Gaussian scaled to it: centre at 0.2·side, σ = √12.5·side/10.
fn lloyd_scenario(n: usize) -> (ConvexPolygon, Vec<Point2<f64>>, Gaussian) {
    let side = (n as f64).sqrt();
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(side, side))
        .expect("valid square");
    let sites = random_sites(n, side, n as u64);
    let density = Gaussian::isotropic(
        Point2::new(0.2 * side, 0.2 * side),
        12.5_f64.sqrt() * side / 10.0,
    )
    .expect("valid");
    (region, sites, density)
}

/// `n` uniform random points in the square [0, side]², from `seed`.
fn random_sites(n: usize, side: f64, seed: u64) -> Vec<Point2<f64>> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| Point2::new(rng.random_range(0.0..side), rng.random_range(0.0..side)))
        .collect()
}

/// The sites after `steps` Lloyd iterations from `sites` (each to its cell's centroid under
/// `density`), and after one more: a team's positions on consecutive steps.
fn lloyd_iterates(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    density: &Gaussian,
    steps: usize,
) -> (Vec<Point2<f64>>, Vec<Point2<f64>>) {
    let mut p = Partitioner::new();
    let mut cells: Vec<Cell> = Vec::new();
    let mut now = sites.to_vec();
    let mut next = now.clone();
    for _ in 0..=steps {
        now.clone_from(&next);
        p.voronoi_cells_into(region, &now, &mut cells).expect("ok");
        for (q, cell) in next.iter_mut().zip(&cells) {
            if let Some(c) = moments(cell, density).expect("ok").centroid() {
                *q = c;
            }
        }
    }
    (now, next)
}

/// One Lloyd step's geometry and moments: V into reused cells, then every cell's moments.
///
/// `voronoi_and_moments`: the sites of Lloyd's 30th and 31st iterations in turn, as a team's
/// consecutive steps (the partitioner repairs the last triangulation); `_fresh`: two
/// unrelated random sets in turn, so every call triangulates anew.
fn lloyd_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("lloyd_step");
    group.sample_size(20);
    for n in [100, 1_000, 10_000] {
        let (region, random, density) = lloyd_scenario(n);
        let (a, b) = lloyd_iterates(&region, &random, &density, 30);
        let other = random_sites(n, (n as f64).sqrt(), n as u64 + 1);
        let mut p = Partitioner::new();
        let mut cells: Vec<Cell> = Vec::new();
        let mut out: Vec<Moments> = Vec::with_capacity(n);
        let mut step = |sites: &[Point2<f64>], p: &mut Partitioner, cells: &mut Vec<Cell>| {
            p.voronoi_cells_into(&region, sites, cells).expect("ok");
            out.clear();
            for cell in cells.iter() {
                out.push(moments(cell, &density).expect("ok"));
            }
            black_box(&out);
        };
        for (id, pair) in [
            ("voronoi_and_moments", [&a, &b]),
            ("voronoi_and_moments_fresh", [&random, &other]),
        ] {
            let mut turn = 0;
            group.bench_with_input(BenchmarkId::new(id, n), &n, |bench, _| {
                bench.iter(|| {
                    turn ^= 1;
                    step(pair[turn], &mut p, &mut cells);
                })
            });
        }
        p.voronoi_cells_into(&region, &random, &mut cells)
            .expect("ok");
        group.bench_with_input(BenchmarkId::new("moments_only", n), &n, |bench, _| {
            bench.iter(|| {
                out.clear();
                for cell in &cells {
                    out.push(moments(black_box(cell), &density).expect("ok"));
                }
                black_box(&out);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench, lloyd_step);
criterion_main!(benches);

//! Moments of one cell and of a 1,000-cell partition under each kind of density.

use std::hint::black_box;

use coverage_control::coverage::{Density, Gaussian, GridDensity, Uniform, moments};
use coverage_control::geometry::ConvexPolygon;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point2, Vector2};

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

criterion_group!(benches, bench);
criterion_main!(benches);

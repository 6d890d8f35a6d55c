//! The simulator's contact count (`sim::count_contacts`, an R-tree) for 100 to 10,000 robots
//! at the paper's robot density (a square of side 10 m · √(N/8)) with bodies of 0.15 m, against
//! comparing every pair.

use std::hint::black_box;

use coverage_control::sim::count_contacts;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Point2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const BODY_RADIUS: f64 = 0.15;

/// `n` positions uniform in the square of the paper's density, seeded.
fn positions(n: usize) -> Vec<Point2<f64>> {
    let side = 10.0 * (n as f64 / 8.0).sqrt();
    let mut rng = StdRng::seed_from_u64(7);
    (0..n)
        .map(|_| Point2::new(rng.random_range(0.0..side), rng.random_range(0.0..side)))
        .collect()
}

/// Every pair compared.
fn brute_force(p: &[Point2<f64>], r: &[f64]) -> usize {
    let mut n = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = (p[i] - p[j]).norm();
            n += usize::from(d < r[i] + r[j] || d == 0.0);
        }
    }
    n
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("contacts");
    for n in [100, 300, 1_000, 10_000] {
        let p = positions(n);
        let r = vec![BODY_RADIUS; n];
        group.bench_with_input(BenchmarkId::new("count_contacts", n), &n, |b, _| {
            b.iter(|| black_box(count_contacts(black_box(&p), &r).expect("valid radii")))
        });
        if n <= 1_000 {
            group.bench_with_input(BenchmarkId::new("all_pairs", n), &n, |b, _| {
                b.iter(|| black_box(brute_force(black_box(&p), &r)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

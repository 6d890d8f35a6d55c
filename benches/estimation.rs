//! EKF-SLAM costs: predict and update against the map size, and the two scenarios.

use std::hint::black_box;

use coverage_control::estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const DT: f64 = 0.1;

fn models() -> (Unicycle, RangeBearing) {
    let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.0025))).unwrap();
    let sensor = RangeBearing::new(
        Matrix2::from_diagonal(&Vector2::new(0.0025, 1e-5)),
        f64::INFINITY,
        std::f64::consts::TAU,
    )
    .unwrap();
    (motion, sensor)
}

/// `count` landmarks on a jittered grid over a 40 m square about the robot, spaced so that
/// nearest-neighbour association can tell them apart.
fn landmarks(count: usize, rng: &mut StdRng) -> Vec<Point2<f64>> {
    let side = (count as f64).sqrt().ceil() as usize;
    let spacing = 40.0 / side as f64;
    (0..count)
        .map(|k| {
            let (i, j) = ((k % side) as f64, (k / side) as f64);
            Point2::new(
                -20.0 + spacing * (i + 0.5 + rng.random_range(-0.2..0.2)),
                -20.0 + spacing * (j + 0.5 + rng.random_range(-0.2..0.2)),
            )
        })
        .collect()
}

/// Noisy measurements of the landmarks `ids` from the filter's current pose, with their ids.
fn observations(
    slam: &EkfSlam,
    map: &[Point2<f64>],
    ids: &[usize],
    rng: &mut StdRng,
) -> Vec<Observation> {
    let pose = slam.pose();
    ids.iter()
        .map(|&id| {
            Observation::from_measurement(&slam.sensor().sample(&pose, &map[id], rng), Some(id))
        })
        .collect()
}

/// A filter that has mapped every landmark and run a few steps, so P is dense.
fn mapped_filter(map: &[Point2<f64>], options: SlamOptions, rng: &mut StdRng) -> EkfSlam {
    let (motion, sensor) = models();
    let p0 = Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 1e-5));
    let mut slam = EkfSlam::new(Vector3::zeros(), p0, motion, sensor, options).unwrap();
    let all: Vec<usize> = (0..map.len()).collect();
    for _ in 0..3 {
        slam.predict(&Vector2::new(0.5, 0.1), DT).unwrap();
        let obs = observations(&slam, map, &all, rng);
        slam.update(&obs).unwrap();
    }
    assert_eq!(slam.landmark_count(), map.len(), "mapping with {options:?}");
    slam
}

fn by_map_size(c: &mut Criterion) {
    let mut group = c.benchmark_group("ekf_slam");
    for m in [10, 50, 200, 500] {
        let mut rng = StdRng::seed_from_u64(1);
        let map = landmarks(m, &mut rng);
        let slam = mapped_filter(&map, SlamOptions::default(), &mut rng);
        let u = Vector2::new(0.5, 0.1);
        group.bench_with_input(BenchmarkId::new("predict", m), &slam, |b, slam| {
            let mut s = slam.clone();
            b.iter(|| s.predict(black_box(&u), DT).unwrap());
        });
        let one = observations(&slam, &map, &[m / 2], &mut rng);
        group.bench_with_input(
            BenchmarkId::new("update_one_observation", m),
            &slam,
            |b, slam| {
                b.iter_batched(
                    || slam.clone(),
                    // Return the filter so that freeing it stays outside the timing.
                    |mut s| {
                        s.update(black_box(&one)).unwrap();
                        s
                    },
                    BatchSize::LargeInput,
                );
            },
        );
        let all: Vec<usize> = (0..m).collect();
        let every = observations(&slam, &map, &all, &mut rng);
        group.bench_with_input(
            BenchmarkId::new("update_all_landmarks", m),
            &slam,
            |b, slam| {
                b.iter_batched(
                    || slam.clone(),
                    |mut s| {
                        s.update(black_box(&every)).unwrap();
                        s
                    },
                    BatchSize::LargeInput,
                );
            },
        );
    }
    group.finish();
}

/// One predict + update step with `in_view` of `map_size` landmarks observed.
fn step(c: &mut Criterion, name: &str, map_size: usize, in_view: usize) {
    let mut group = c.benchmark_group(name);
    for (label, options) in [
        ("known_ids", SlamOptions::default()),
        ("nearest_neighbour", SlamOptions::nearest_neighbour()),
    ] {
        let mut rng = StdRng::seed_from_u64(2);
        let map = landmarks(map_size, &mut rng);
        // Nearest-neighbour association maps in its own mode, from ids it ignores.
        let slam = mapped_filter(&map, options, &mut rng);
        let u = Vector2::new(0.5, 0.1);
        let mut predicted = slam.clone();
        predicted.predict(&u, DT).unwrap();
        let ids: Vec<usize> = (0..in_view).map(|k| k * map_size / in_view).collect();
        let obs = observations(&predicted, &map, &ids, &mut rng);
        group.bench_function(label, |b| {
            b.iter_batched(
                || slam.clone(),
                |mut s| {
                    s.predict(black_box(&u), DT).unwrap();
                    s.update(black_box(&obs)).unwrap();
                    s
                },
                BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

fn scenarios(c: &mut Criterion) {
    step(c, "step_200_landmarks_200_in_view", 200, 200);
    step(c, "step_50_landmarks_10_in_view", 50, 10);
}

criterion_group!(benches, by_map_size, scenarios);
criterion_main!(benches);

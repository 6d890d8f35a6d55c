//! One planner step (EKF-SLAM, gV/dgV partition, moments, control) for 10 to 1,000 robots
//! with 50 landmarks, for the paper's method and the Lloyd baseline.
//!
//! The paper's scenario is scaled with the team: the square region's side grows as √N from
//! 10 m for 8 robots, so the robots are as dense as in the paper, and the density
//! exp(−|q − 0.2·(L, L)|²/(2(0.354 L)²)) scales with it (the paper's φ on its 10 × 10 region).
//! The 50 landmarks sit in a jittered grid and the sensor range is 1.2 grid spacings, so each
//! robot sees a few. A short closed-loop warm-up lets the filters take in their landmarks;
//! the bench then repeats one step with the same observations and zero odometry, so the
//! state stays that of a running team.

use std::hint::black_box;

use coverage_control::planner::{Planner, RobotInput, StepInput};
use coverage_control::sim::{DensitySpec, Scenario, run};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

const LANDMARKS: usize = 50;
const WARM_UP_STEPS: usize = 5;

/// The paper's scenario scaled to `robots` robots.
pub fn scaled_scenario(robots: usize) -> Scenario {
    let paper = Scenario::paper();
    let side = 10.0 * (robots as f64 / paper.robots.count as f64).sqrt();
    let mut s = Scenario {
        name: format!("paper scaled to {robots} robots"),
        steps: WARM_UP_STEPS,
        ..paper
    };
    s.region.max = [side, side];
    s.density = DensitySpec::Gaussian {
        center: [0.2 * side, 0.2 * side],
        sigma: 12.5_f64.sqrt() * side / 10.0,
        weight: 1.0,
    };
    s.robots.count = robots;
    s.landmarks.count = LANDMARKS;
    s.sensor.max_range = 1.2 * side / (LANDMARKS as f64).sqrt();
    s
}

/// A warmed-up planner and the step input it is benched on.
fn warmed<P: Planner>(s: &Scenario, mut planner: P) -> (P, StepInput) {
    let mut world = s.world().expect("a valid world");
    let density = s.density().expect("a valid density");
    run(&mut world, &mut planner, &density, s.steps, s.dt).expect("warm-up runs");
    let input = StepInput {
        dt: s.dt,
        robots: planner
            .robot_ids()
            .into_iter()
            .zip(world.sense())
            .map(|(id, observations)| RobotInput {
                observations,
                ..RobotInput::new(id, Vector2::zeros())
            })
            .collect(),
    };
    (planner, input)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("planner_step");
    group.sample_size(10);
    for robots in [10, 32, 100, 1000] {
        let s = scaled_scenario(robots);
        let (mut ours, input) = warmed(&s, s.guaranteed_planner().expect("planner"));
        group.bench_with_input(
            BenchmarkId::new("guaranteed", robots),
            &input,
            |b, input| b.iter(|| black_box(ours.step(input).expect("step"))),
        );
        let (mut lloyd, input) = warmed(&s, s.lloyd_planner().expect("planner"));
        group.bench_with_input(BenchmarkId::new("lloyd", robots), &input, |b, input| {
            b.iter(|| black_box(lloyd.step(input).expect("step")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

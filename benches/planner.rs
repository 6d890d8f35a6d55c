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
//!
//! `agent_step`: one on-board [`Agent`] step with 6 and 20 neighbours.
//!
//! `message/encode`, `message/decode` (feature `serde`): one [`DiskMessage`] to and from its
//! wire bytes.

use std::hint::black_box;

use coverage_control::planner::{
    Agent, AgentInput, AgentOptions, DiskMessage, Localization, LocalizationInput, Planner,
    StepOutput,
};
use coverage_control::sim::Scenario;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

#[path = "../tests/common/warmed.rs"]
mod warmed;
use warmed::{scaled_scenario, warmed};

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
        // The same step into one output reused from step to step (no allocation once warm).
        let mut out = StepOutput::default();
        group.bench_with_input(
            BenchmarkId::new("guaranteed_into", robots),
            &input,
            |b, input| b.iter(|| ours.step_into(input, black_box(&mut out)).expect("step")),
        );
        let (mut lloyd, input) = warmed(&s, s.lloyd_planner().expect("planner"));
        group.bench_with_input(BenchmarkId::new("lloyd", robots), &input, |b, input| {
            b.iter(|| black_box(lloyd.step(input).expect("step")))
        });
        group.bench_with_input(
            BenchmarkId::new("lloyd_into", robots),
            &input,
            |b, input| b.iter(|| lloyd.step_into(input, black_box(&mut out)).expect("step")),
        );
    }
    group.finish();
}

/// One on-board agent among `neighbours` robots on a ring (and an outer ring beyond 6) in the
/// paper's region and density: external localisation, so the figure is the planner's own
/// work (messages, cells, law, command).
fn agent_among(
    neighbours: usize,
) -> (Agent<coverage_control::sim::BoxedDensity>, Vec<DiskMessage>) {
    let s = Scenario::paper();
    let centre = Point2::new(5.0, 5.0);
    let messages = (0..neighbours)
        .map(|k| {
            let (ring, slot, count) = if k < 6 {
                (1.6, k, 6)
            } else {
                (3.2, k - 6, neighbours - 6)
            };
            let a = std::f64::consts::TAU * slot as f64 / count as f64 + 0.1 * ring;
            DiskMessage {
                robot: k as u32 + 1,
                sequence: 1,
                stamp: 0.95,
                center: centre + Vector2::new(a.cos(), a.sin()) * ring,
                radius: 0.2,
                confidence: 0.99,
                position_covariance: Matrix2::identity() * (0.04 / 9.21),
                max_speed: 0.5,
            }
        })
        .collect();
    let agent = Agent::new(
        0,
        s.region().expect("region"),
        s.density().expect("density"),
        Localization::External {
            pose: Vector3::new(centre.x, centre.y, 0.3),
            covariance: Matrix3::identity() * (0.04 / 9.21),
        },
        AgentOptions::default(),
    )
    .expect("agent");
    (agent, messages)
}

fn bench_agent(c: &mut Criterion) {
    let mut group = c.benchmark_group("agent_step");
    for neighbours in [6, 20] {
        let (mut agent, messages) = agent_among(neighbours);
        let input = AgentInput {
            now: 1.0,
            dt: 0.1,
            localization: LocalizationInput::External {
                pose: Vector3::new(5.0, 5.0, 0.3),
                covariance: Matrix3::identity() * (0.04 / 9.21),
            },
            messages: &messages,
            departed: &[],
        };
        group.bench_with_input(
            BenchmarkId::new("external", neighbours),
            &input,
            |b, input| b.iter(|| black_box(agent.step(input).expect("step"))),
        );
    }
    group.finish();
}

/// A typical broadcast: robot id and sequence below 128, so 75 bytes on the wire.
#[cfg(feature = "serde")]
fn sample_message() -> DiskMessage {
    DiskMessage {
        robot: 3,
        sequence: 17,
        stamp: 12.5,
        center: Point2::new(4.2, 6.1),
        radius: 0.21,
        confidence: 0.99,
        position_covariance: Matrix2::new(0.0048, 0.0003, 0.0003, 0.0041),
        max_speed: 0.5,
    }
}

/// `DiskMessage::to_bytes` and `from_bytes` (which validates the decoded message).
#[cfg(feature = "serde")]
fn bench_message(c: &mut Criterion) {
    let message = sample_message();
    let bytes = message.to_bytes();
    let mut group = c.benchmark_group("message");
    group.bench_function("encode", |b| {
        b.iter(|| black_box(black_box(&message).to_bytes()))
    });
    group.bench_function("decode", |b| {
        b.iter(|| black_box(DiskMessage::from_bytes(black_box(&bytes)).expect("decodes")))
    });
    group.finish();
}

#[cfg(feature = "serde")]
criterion_group!(benches, bench, bench_agent, bench_message);
#[cfg(not(feature = "serde"))]
criterion_group!(benches, bench, bench_agent);
criterion_main!(benches);

//! The planner bench's scenario and a planner warmed up on it, shared by the planner bench
//! and tests/allocation.rs (each includes this file with `#[path]`).

use coverage_control::planner::{Planner, StepInput};
use coverage_control::sim::{DensitySpec, Scenario, run};
use nalgebra::Vector2;

/// Landmarks of [`scaled_scenario`].
const LANDMARKS: usize = 50;

/// The paper's scenario scaled to `robots` robots: the square region's side grows as √N from
/// 10 m for 8 robots (as dense as in the paper), the density's peak and spread with it;
/// [`LANDMARKS`] landmarks in a jittered grid, seen from 1.2 grid spacings (each robot sees
/// a few); five steps of closed-loop warm-up for [`warmed`].
pub fn scaled_scenario(robots: usize) -> Scenario {
    let paper = Scenario::paper();
    let side = 10.0 * (robots as f64 / paper.robots.count as f64).sqrt();
    let mut s = Scenario {
        name: format!("paper scaled to {robots} robots"),
        steps: 5,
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

/// `planner` after `s.steps` closed-loop steps of scenario `s`, and the input of a further
/// step: the same observations again with zero odometry, so that repeating it keeps the
/// state that of a running team.
pub fn warmed<P: Planner>(s: &Scenario, mut planner: P) -> (P, StepInput) {
    let mut world = s.world().expect("a valid world");
    let density = s.density().expect("a valid density");
    run(&mut world, &mut planner, &density, s.steps, s.dt).expect("warm-up runs");
    // `run` checked that the planner's robots are the world's, in the same order.
    let odometry = vec![Vector2::zeros(); planner.robot_ids().len()];
    let input = world
        .sensed_input(s.dt, &odometry)
        .expect("one odometry per robot");
    (planner, input)
}

//! A planner warmed up on a scenario, shared by the planner bench and tests/allocation.rs
//! (each includes this file with `#[path]`).

use coverage_control::planner::{Planner, RobotInput, StepInput};
use coverage_control::sim::{Scenario, run};
use nalgebra::Vector2;

/// `planner` after `s.steps` closed-loop steps of scenario `s`, and the input of a further
/// step: the same observations again with zero odometry, so that repeating it keeps the
/// state that of a running team.
pub fn warmed<P: Planner>(s: &Scenario, mut planner: P) -> (P, StepInput) {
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

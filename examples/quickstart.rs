//! The smallest loop to copy into your own robot code: build the planner, add the robots,
//! and every control period hand it each robot's odometry and landmark sightings, then send
//! out the commands it returns.
//!
//! `cargo run --release --example quickstart [-- --steps N]` (default 300 steps).
//!
//! Only the two blocks marked "FAKE" stand in for real hardware: they move three simulated
//! robots exactly as commanded and measure range and bearing to landmarks within 3 m.

use std::f64::consts::TAU;

use coverage_control::Result;
use coverage_control::coverage::Gaussian;
use coverage_control::estimation::{Observation, RangeBearing, Unicycle, wrap_angle};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::{
    GuaranteedCoverage, GuaranteedCoverageOptions, Planner, RobotInput, StepInput, StepOutput,
};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

/// The quickstart loop on three simulated robots.
#[derive(clap::Parser)]
struct Args {
    /// Control periods to run.
    #[arg(long, default_value_t = 300)]
    steps: usize,
}

/// Control period, s.
const DT: f64 = 0.1;

/// Runs the loop for `steps` periods; returns the team's expected cost per step and the
/// planner's last output.
pub fn run(steps: usize) -> Result<(Vec<f64>, StepOutput)> {
    // The workspace, what to cover, and your robots' noise figures.
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
    let density = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
    // Odometry noise: variances of the executed (v, ω).
    let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
        0.05_f64.powi(2),
        0.05_f64.powi(2),
    )))?;
    // Range-bearing sensor: variances of (range, bearing), maximum range, field of view.
    let sensor = RangeBearing::new(
        Matrix2::from_diagonal(&Vector2::new(0.05_f64.powi(2), 0.02_f64.powi(2))),
        3.0,
        TAU,
    )?;
    let mut planner = GuaranteedCoverage::new(
        region,
        density,
        motion,
        sensor,
        GuaranteedCoverageOptions::default(),
    )?;

    // Each robot joins with its initial pose belief (mean, covariance).
    let start = [
        Vector3::new(8.0, 8.5, 0.0),
        Vector3::new(6.0, 9.0, 3.0),
        Vector3::new(9.0, 5.5, -1.5),
    ];
    let initial_covariance = Matrix3::from_diagonal(&Vector3::new(
        0.05_f64.powi(2),
        0.05_f64.powi(2),
        0.02_f64.powi(2),
    ));
    for (id, pose) in start.iter().enumerate() {
        planner.add_robot(id as u32, *pose, initial_covariance)?;
    }

    // FAKE: the true world, which a real robot does not know.
    let landmarks = [
        (2.0, 2.0),
        (5.0, 2.5),
        (8.0, 2.0),
        (2.5, 6.0),
        (5.5, 5.5),
        (8.5, 7.0),
        (4.0, 8.5),
    ];
    let mut truth = start.to_vec();

    let mut odometry = vec![Vector2::zeros(); start.len()];
    let mut costs = Vec::with_capacity(steps);
    let mut last = StepOutput::default();
    for _ in 0..steps {
        // Each robot's data for the period that just ended: the (v, ω) it executed and what it
        // saw. Without landmark ids, use `Observation::anonymous` and set
        // `slam: SlamOptions::nearest_neighbour()` in the options so the filters associate.
        let robots = (0..start.len())
            .map(|i| RobotInput {
                id: i as u32,
                odometry: odometry[i],
                // FAKE sensor: exact range and bearing to every landmark within 3 m.
                observations: landmarks
                    .iter()
                    .enumerate()
                    .filter_map(|(k, &(lx, ly))| {
                        let (dx, dy) = (lx - truth[i].x, ly - truth[i].y);
                        let range = dx.hypot(dy);
                        (range <= 3.0).then(|| {
                            Observation::new(range, wrap_angle(dy.atan2(dx) - truth[i].z), k)
                        })
                    })
                    .collect(),
            })
            .collect();
        let out = planner.step(&StepInput { dt: DT, robots })?;

        for command in &out.commands {
            let i = command.id as usize;
            // Send (command.linear, command.angular) to robot i's motors here.
            // FAKE motion: the robot executes the command exactly.
            let p = &mut truth[i];
            p.x += command.linear * DT * p.z.cos();
            p.y += command.linear * DT * p.z.sin();
            p.z = wrap_angle(p.z + command.angular * DT);
            odometry[i] = command.control();
        }
        costs.push(out.expected_cost);
        last = out;
    }
    Ok((costs, last))
}

fn main() -> Result<()> {
    let steps = <Args as clap::Parser>::parse().steps;
    let (costs, last) = run(steps)?;
    println!(
        "expected coverage cost: {:.2} at the start, {:.2} after {steps} steps",
        costs.first().copied().unwrap_or(f64::NAN),
        costs.last().copied().unwrap_or(f64::NAN)
    );
    println!("robot  estimate (x, y, θ)      disk r   gV area  Prop. 1 bound  command (v, ω)");
    for (r, c) in last.reports.iter().zip(&last.commands) {
        println!(
            "{:>5}  ({:5.2}, {:5.2}, {:5.2})  {:7.3}  {:8.2}  {:13.3}  ({:5.2}, {:5.2})",
            r.id,
            r.pose.x,
            r.pose.y,
            r.pose.z,
            r.disk.radius(),
            r.cell.area(),
            r.centroid_error_bound,
            c.linear,
            c.angular
        );
    }
    Ok(())
}

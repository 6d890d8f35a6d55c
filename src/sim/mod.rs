//! A world to run planners in (the paper's §V simulations): ground truth, noisy motion and
//! sensing, and a record of each run. Only needed for experiments and tests; real robots drive a
//! [`Planner`] with their own data.
//!
//! [`run`] feeds any planner through the [`Planner`] trait alone: each step the world senses,
//! the planner plans from odometry and observations, the world records the truth (the true
//! coverage cost on the true Voronoi partition, whether each robot lay in its disk) and moves
//! the robots.

mod body;
mod collision;
mod history;
#[cfg(feature = "scenario")]
mod scenario;
mod truth;
mod world;

pub use body::RobotBody;
pub use collision::count_contacts;
pub use history::{History, StepRecord};
#[cfg(feature = "scenario")]
#[cfg_attr(docsrs, doc(cfg(feature = "scenario")))]
pub use scenario::{
    BoxedDensity, DensitySpec, GaussianSpec, GroupNoiseSpec, GroupSensorSpec, GroupSpec,
    LandmarksSpec, NoiseSpec, PlannerSpec, RegionSpec, RobotsSpec, Scenario, SensorSpec,
};
pub use truth::TrueVoronoi;
pub use world::World;

use nalgebra::{Matrix3, Vector2};

use crate::coverage::Density;
use crate::error::{Error, Result};
use crate::planner::Planner;

/// Runs `planner` in `world` for `steps` control periods of `dt` seconds.
///
/// The planner's team must be the world's (same ids); the planner sees odometry and
/// observations only. The true cost uses `density`, normally the planner's own.
///
/// ```
/// use coverage_control::coverage::Uniform;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{Lloyd, LloydOptions, Planner};
/// use coverage_control::sim::{World, run};
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0))?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
/// let mut world = World::new(region.clone(), vec![Point2::new(2.0, 2.0)], motion.clone(), sensor.clone(), 1)?;
/// let mut planner = Lloyd::new(region, Uniform::new(), motion, sensor, LloydOptions::default())?;
/// for (id, (x, y)) in [(0, (0.5, 0.5)), (1, (0.6, 3.0))] {
///     world.add_robot(id, Vector3::new(x, y, 0.0))?;
///     planner.add_robot(id, Vector3::new(x, y, 0.0), Matrix3::zeros())?;
/// }
/// let history = run(&mut world, &mut planner, &Uniform::new(), 100, 0.1)?;
/// let costs = history.true_costs();
/// assert!(costs.last().unwrap() < &costs[0]);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn run<P, D>(
    world: &mut World,
    planner: &mut P,
    density: &D,
    steps: usize,
    dt: f64,
) -> Result<History>
where
    P: Planner + ?Sized,
    D: Density + ?Sized,
{
    run_fed(world, planner, density, steps, dt, Feed::Sensors)
}

/// Runs `planner` in `world` as [`run`] does, but with perfect localisation: the oracle.
///
/// At the start of every step each robot's belief is re-seated on its true pose with zero
/// covariance ([`Planner::relocalize`]), and the step's input carries zero odometry and no
/// observations, so the filter's prediction leaves the estimate on the truth: the planner
/// plans from the exact poses (its estimates' position error is zero) and its filters'
/// covariance is one step's prediction noise at zero speed. The world still moves the robots
/// with their motion noise. With [`Lloyd`](crate::planner::Lloyd) this is the certainty
/// baseline of the comparison: what Lloyd would do if localisation were solved. Fails as
/// [`run`] does, or if the planner cannot relocalize.
///
/// ```
/// use coverage_control::sim::{Scenario, run_on_truth};
///
/// let s = Scenario::from_toml_str("steps = 10\n[robots]\ncount = 3\n")?;
/// let mut lloyd = s.lloyd_planner()?;
/// let history = run_on_truth(&mut s.world()?, &mut lloyd, &s.density()?, s.steps, s.dt)?;
/// assert!(history.steps.iter().all(|step| step.mean_position_error() == 0.0));
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn run_on_truth<P, D>(
    world: &mut World,
    planner: &mut P,
    density: &D,
    steps: usize,
    dt: f64,
) -> Result<History>
where
    P: Planner + ?Sized,
    D: Density + ?Sized,
{
    run_fed(world, planner, density, steps, dt, Feed::Truth)
}

/// What the planner is fed each step.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Feed {
    /// The robots' odometry and observations.
    Sensors,
    /// The true poses (see [`run_on_truth`]).
    Truth,
}

fn run_fed<P, D>(
    world: &mut World,
    planner: &mut P,
    density: &D,
    steps: usize,
    dt: f64,
    feed: Feed,
) -> Result<History>
where
    P: Planner + ?Sized,
    D: Density + ?Sized,
{
    let ids = world.robot_ids().to_vec();
    if planner.robot_ids() != ids {
        return Err(Error::InvalidParameter {
            name: "planner".into(),
            reason: "the planner's robots differ from the world's".into(),
        });
    }
    let mut truth = TrueVoronoi::new();
    let mut odometry = vec![Vector2::zeros(); ids.len()];
    let mut history = History {
        planner: planner.name().to_owned(),
        dt,
        steps: Vec::with_capacity(steps),
        final_reports: Vec::new(),
    };
    for _ in 0..steps {
        let mut input = world.sensed_input(dt, &odometry)?;
        if feed == Feed::Truth {
            for (&id, pose) in ids.iter().zip(world.poses()) {
                planner.relocalize(id, *pose, Matrix3::zeros())?;
            }
            // The world's noise stream advances as in `run`; the planner sees none of it.
            for robot in &mut input.robots {
                robot.observations.clear();
                robot.odometry = Vector2::zeros();
            }
        }
        let out = planner.step(&input)?;
        let true_cost = truth.measure(world, density)?;
        history.steps.push(StepRecord::new(
            world,
            &out.reports,
            true_cost,
            out.expected_cost,
        )?);
        odometry = world.advance(&out.commands, dt)?;
        history.final_reports = out.reports;
    }
    Ok(history)
}

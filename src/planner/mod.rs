//! The [`Planner`] trait, which composes estimation, geometry, coverage and control into one
//! step per control period, and its two implementations: [`GuaranteedCoverage`] (the paper's
//! two-layer method, §IV: EKF-SLAM inside, momentum descent on the guaranteed-cell objective
//! of eqs. (8), (16)–(18) outside) and [`Lloyd`] (the Cortés et al. 2004 baseline the paper
//! compares against in §V, Fig. 2).
//!
//! A user drives a planner with the robots' own data only — odometry, range-bearing
//! observations and the period length — and gets back a command and a report per robot. No
//! ground truth is involved: the same loop runs on real robots and in
//! [`sim`](crate::sim).
//!
//! A team planner holds every robot's filter in one process. A real team runs one computer
//! per robot: there each robot runs an [`Agent`], its own planner, on its own odometry and
//! observations (or an external localisation) and the [`DiskMessage`]s its neighbours
//! broadcast, late or not at all. The paper's law exists once: the agent and
//! [`GuaranteedCoverage`] run the same per-robot code, and with every message delivered at
//! once N agents give the team planner's commands (tested, bit for bit). A silent neighbour's
//! disk is grown by its speed bound times its age, so the cells keep their guarantee; with a
//! communication range the cell is limited to what the neighbours heard can certify.
//! [`transport`](crate::transport) moves the messages (an in-memory bus, or Zenoh).
//!
//! A team planner survives a robot missing from a step's input: its filter predicts with the
//! last command it was sent, its report says `missing`, and it is still commanded.

mod agent;
mod guaranteed;
mod law;
mod lloyd;
mod message;
mod profile;
mod step;
mod team;

use nalgebra::{Matrix3, Vector3};

pub use agent::{
    Agent, AgentInput, AgentOptions, AgentOutput, AgentReport, Localization, LocalizationInput,
    NeighbourStatus,
};
pub use guaranteed::{GuaranteedCoverage, GuaranteedCoverageOptions};
pub use lloyd::{Lloyd, LloydOptions};
pub use message::DiskMessage;
pub use profile::RobotProfile;
pub use step::{RobotCommand, RobotId, RobotInput, RobotReport, StepInput, StepOutput};

use crate::error::{Error, Result};

/// `Sync` when the `parallel` feature is on, any type otherwise: the bound a density needs for
/// [`GuaranteedCoverage`] to be a [`Planner`].
///
/// With `parallel`, the per-robot work of a step (filters and partition from 64 robots up;
/// moments, bound, gradient always) runs on rayon's
/// threads, which share the density. Note that enabling the feature thus adds a `Sync`
/// requirement on densities (every density of this crate, and the simulator's boxed
/// scenario density, is `Sync`).
#[cfg(feature = "parallel")]
pub trait MaybeSync: Sync {}
#[cfg(feature = "parallel")]
impl<T: Sync + ?Sized> MaybeSync for T {}

/// `Sync` when the `parallel` feature is on, any type otherwise: the bound a density needs for
/// [`GuaranteedCoverage`] to be a [`Planner`].
///
/// With `parallel`, the per-robot work of a step (filters and partition from 64 robots up;
/// moments, bound, gradient always) runs on rayon's
/// threads, which share the density; without it, nothing is required.
#[cfg(not(feature = "parallel"))]
pub trait MaybeSync {}
#[cfg(not(feature = "parallel"))]
impl<T: ?Sized> MaybeSync for T {}

/// A coverage planner for a team, driven one control period at a time.
///
/// Robots may join ([`add_robot`](Planner::add_robot)) and leave
/// ([`remove_robot`](Planner::remove_robot)) between steps. Each [`step`](Planner::step) takes
/// every robot's odometry and observations for the period that ended and returns the commands
/// for the next one. Errors in the input (an unknown or missing robot, a non-finite value,
/// `dt` ≤ 0) are found before any state changes.
pub trait Planner {
    /// A short human-readable name, used in plots and tables.
    fn name(&self) -> &str;

    /// The robots in the team, in the order they were added.
    fn robot_ids(&self) -> Vec<RobotId>;

    /// Adds robot `id` with initial pose belief N(`pose`, `covariance`). Fails if `id` is
    /// already in the team or the belief is invalid.
    fn add_robot(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()>;

    /// Adds robot `id` with initial pose belief N(`pose`, `covariance`) and its own motion
    /// model, sensor (or none) and tracker limits, for a team whose robots differ.
    ///
    /// Fails as [`add_robot`](Planner::add_robot) does, or for invalid tracker limits. The
    /// default refuses every call ([`Error::InvalidParameter`]): a planner that keeps one
    /// model for the whole team must not silently ignore a robot's own.
    fn add_robot_with_profile(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        profile: &RobotProfile,
    ) -> Result<()> {
        let _ = (pose, covariance, profile);
        Err(Error::InvalidParameter {
            name: "robot profile".into(),
            reason: format!(
                "planner {:?} keeps one model for its team and cannot add robot {id} with its own",
                self.name()
            ),
        })
    }

    /// Replaces robot `id`'s belief by N(`pose`, `covariance`): a fresh filter with the robot's
    /// models, its landmark map dropped, its controller state kept. For an external fix (a
    /// kidnapped robot found again) and for the simulator's oracle
    /// ([`run_on_truth`](crate::sim::run_on_truth)). Fails if `id` is not in the team or the
    /// belief is invalid; then nothing changes. The default refuses every call.
    fn relocalize(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        let _ = (pose, covariance);
        Err(Error::InvalidParameter {
            name: "relocalize".into(),
            reason: format!(
                "planner {:?} cannot re-seat robot {id}'s belief",
                self.name()
            ),
        })
    }

    /// Removes robot `id`. Fails if it is not in the team.
    fn remove_robot(&mut self, id: RobotId) -> Result<()>;

    /// One control period: estimation, partition, coverage, control.
    fn step(&mut self, input: &StepInput) -> Result<StepOutput>;
}

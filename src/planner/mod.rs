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
mod changes;
mod coverage_law;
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
pub use coverage_law::CoverageLaw;
pub use guaranteed::{GuaranteedCoverage, GuaranteedCoverageOptions};
pub use lloyd::{Lloyd, LloydOptions};
pub use message::DiskMessage;
pub use profile::RobotProfile;
pub use step::{RobotCommand, RobotId, RobotInput, RobotReport, StepInput, StepOutput};

use crate::error::{Error, Result};

/// The bound a density needs for [`GuaranteedCoverage`] and [`Agent`] to plan: `Sync`, in
/// every configuration of the crate.
///
/// With the `parallel` feature the per-robot work of a step (filters and partition from 64
/// robots up; moments, bound, gradient always) runs on rayon's threads, which share the
/// density by reference. The bound used to apply with that feature only, so a crate that
/// compiled without it stopped compiling as soon as any other crate in the build turned it
/// on: the feature was not additive. Now the bound is the same whatever the features (the
/// name is the old one, kept so that code naming it still compiles). Densities are plain data,
/// so this costs nothing: every density of this crate, a [`sim::BoxedDensity`](crate::sim),
/// and an [`FnDensity`](crate::coverage::FnDensity) over a closure that captures only `Sync`
/// values all qualify; a closure that captures an `Rc` or a `Cell` does not, with or without
/// `parallel`.
///
/// A generic function over densities therefore names `Sync`, and compiles the same with any
/// features; without the bound it is refused in every configuration:
///
/// ```compile_fail
/// use coverage_control::coverage::Density;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{GuaranteedCoverage, GuaranteedCoverageOptions, Planner};
///
/// fn planner<D: Density>(region: ConvexPolygon, density: D, motion: Unicycle, sensor: RangeBearing)
///     -> Box<dyn Planner> // `D: Sync` is missing
/// where D: 'static {
///     let options = GuaranteedCoverageOptions::default();
///     Box::new(GuaranteedCoverage::new(region, density, motion, sensor, options).unwrap())
/// }
/// ```
///
/// ```
/// # use coverage_control::coverage::Density;
/// # use coverage_control::estimation::{RangeBearing, Unicycle};
/// # use coverage_control::geometry::ConvexPolygon;
/// # use coverage_control::planner::{GuaranteedCoverage, GuaranteedCoverageOptions, Planner};
/// fn planner<D: Density + Sync>(region: ConvexPolygon, density: D, motion: Unicycle, sensor: RangeBearing)
///     -> Box<dyn Planner>
/// where D: 'static {
///     let options = GuaranteedCoverageOptions::default();
///     Box::new(GuaranteedCoverage::new(region, density, motion, sensor, options).unwrap())
/// }
/// ```
pub trait MaybeSync: Sync {}
impl<T: Sync + ?Sized> MaybeSync for T {}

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

    /// [`step`](Planner::step) written into `out`, for a control loop that keeps one output
    /// from period to period: the same commands and reports, bit for bit, in storage reused
    /// from earlier steps (the vectors, and each report's cell vertices). In a steady step
    /// (no team change, cells and observation batches no larger than before, one thread)
    /// [`GuaranteedCoverage`] under [`CoverageLaw::Paper`] then allocates nothing, and
    /// [`Lloyd`] only the dozen vectors `delaunator` allocates inside each triangulation
    /// (as does the paper law's Voronoi fallback, in a step where some gV cell is empty).
    /// On an error `out` is left as it was.
    ///
    /// The default calls [`step`](Planner::step) and moves its output into `out`.
    ///
    /// ```
    /// use coverage_control::coverage::Uniform;
    /// use coverage_control::estimation::{RangeBearing, Unicycle};
    /// use coverage_control::geometry::ConvexPolygon;
    /// use coverage_control::planner::{Lloyd, LloydOptions, Planner, RobotInput, StepInput, StepOutput};
    /// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
    ///
    /// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
    /// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
    /// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
    /// let mut lloyd = Lloyd::new(region, Uniform::new(), motion, sensor, LloydOptions::default())?;
    /// lloyd.add_robot(1, Vector3::new(0.2, 0.5, 0.0), Matrix3::zeros())?;
    /// lloyd.add_robot(2, Vector3::new(1.8, 0.5, 0.0), Matrix3::zeros())?;
    /// let idle = StepInput {
    ///     dt: 0.1,
    ///     robots: vec![RobotInput::new(1, Vector2::zeros()), RobotInput::new(2, Vector2::zeros())],
    /// };
    /// let mut out = StepOutput::default();
    /// for _ in 0..3 {
    ///     lloyd.step_into(&idle, &mut out)?; // one output, refilled every period
    /// }
    /// assert_eq!(out.commands.len(), 2);
    /// // A bad input (`dt` = 0) fails and leaves the last output as it was.
    /// let before = out.clone();
    /// assert!(lloyd.step_into(&StepInput { dt: 0.0, ..idle }, &mut out).is_err());
    /// assert_eq!(out, before);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`step`](Planner::step).
    fn step_into(&mut self, input: &StepInput, out: &mut StepOutput) -> Result<()> {
        *out = self.step(input)?;
        Ok(())
    }
}

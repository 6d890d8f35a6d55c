//! The baseline: Lloyd's method of Cortés et al. (2004) on the point estimates.

use nalgebra::{Matrix3, Point2, Vector3};

use super::Planner;
use super::law::steer;
use super::profile::RobotProfile;
use super::step::{RobotId, RobotReport, StepInput, StepOutput, placeholder_cell};
use super::team::{Prepared, Team};
use crate::control::{MomentumGains, TrackerLimits, UnicycleTracker};
use crate::coverage::{DEFAULT_REL_TOL, Density, moments_with_tolerance};
use crate::error::{Result, ensure_non_negative, ensure_positive};
use crate::estimation::{RangeBearing, SlamOptions, Unicycle};
use crate::geometry::{Cell, ConvexPolygon, Disk, Partitioner};

/// Settings of [`Lloyd`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LloydOptions {
    /// Fraction of the way to the centroid taken per step, $k$ in
    /// $p \leftarrow p + k (c_{V_i} - p)$. Default 0.3, the same step size as
    /// [`MomentumGains::default`], so the comparison with [`GuaranteedCoverage`](super::GuaranteedCoverage)
    /// isolates the partition and the momentum.
    pub gain: f64,
    /// Relative accuracy of the cell moments. Default [`DEFAULT_REL_TOL`].
    pub moment_tolerance: f64,
    /// Speed and turn limits of the robots.
    pub tracker: TrackerLimits,
    /// A robot closer than this to its target (region units) counts as arrived: its gradient
    /// is taken as zero and its momentum decays. Default 0.02, a tenth of the paper
    /// scenario's uncertainty radius: closer than that, steering only chases the estimate's
    /// step-to-step jitter, and a unicycle chasing it drives loops on the spot.
    pub arrival_tolerance: f64,
    /// Whether observations update the filters (default true). The robots localise exactly as
    /// in the proposed method; Lloyd only ignores the uncertainty when partitioning.
    pub use_landmarks: bool,
    /// Association and gating of the filters.
    pub slam: SlamOptions,
}

impl Default for LloydOptions {
    fn default() -> Self {
        Self {
            gain: MomentumGains::default().step_size,
            moment_tolerance: DEFAULT_REL_TOL,
            tracker: TrackerLimits::default(),
            arrival_tolerance: 0.02,
            use_landmarks: true,
            slam: SlamOptions::default(),
        }
    }
}

impl LloydOptions {
    /// Checks every setting; returns the tracker the limits give.
    fn validate(&self) -> Result<UnicycleTracker> {
        ensure_positive("gain", self.gain)?;
        ensure_positive("moment_tolerance", self.moment_tolerance)?;
        ensure_non_negative("arrival_tolerance", self.arrival_tolerance)?;
        self.slam.thresholds()?;
        UnicycleTracker::new(self.tracker)
    }
}

/// Cortés, Martínez, Karataş and Bullo (2004): each robot moves toward the centroid of its
/// ordinary Voronoi cell, computed from the point estimates as if they were exact.
///
/// The robots run the same EKF-SLAM as in [`GuaranteedCoverage`](super::GuaranteedCoverage);
/// the step is $w = -k(\mu_i - c_{V_i})$ (no momentum), clipped to the speed limit, tracked by
/// the same unicycle controller. Reports carry the Voronoi cell, a zero-radius disk, no outer
/// cell and a zero centroid-error bound; `expected_cost` is the Voronoi cost about the
/// estimates.
///
/// ```
/// use coverage_control::coverage::Uniform;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{Lloyd, LloydOptions, Planner, RobotInput, StepInput};
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
/// let mut lloyd = Lloyd::new(region, Uniform::new(), motion, sensor, LloydOptions::default())?;
/// lloyd.add_robot(7, Vector3::new(0.2, 0.5, 0.0), Matrix3::zeros())?;
/// let out = lloyd.step(&StepInput { dt: 0.1, robots: vec![RobotInput::new(7, Vector2::zeros())] })?;
/// // Alone, the robot's cell is the whole region and it heads for the middle.
/// assert!((out.reports[0].target - Point2::new(1.0, 0.5)).norm() < 1e-9);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug)]
pub struct Lloyd<D> {
    region: ConvexPolygon,
    density: D,
    motion: Unicycle,
    sensor: RangeBearing,
    options: LloydOptions,
    /// The limits of robots added without a profile of their own.
    tracker: UnicycleTracker,
    team: Team,
    partitioner: Partitioner,
    /// The step's buffers, refilled every step (see [`Planner::step_into`]).
    buffers: Buffers,
    /// The output [`Planner::step`] builds in before copying it out.
    kept_output: StepOutput,
}

/// What [`Lloyd`] refills every step instead of allocating it.
#[derive(Debug, Default)]
struct Buffers {
    prepared: Prepared,
    sites: Vec<Point2<f64>>,
    cells: Vec<Cell>,
    /// The output being built; swapped with the caller's once the step has succeeded.
    output: StepOutput,
}

impl<D: Density> Lloyd<D> {
    /// A planner with no robots yet. Fails for a gain that is not finite and positive, or
    /// bad tracker limits.
    pub fn new(
        region: ConvexPolygon,
        density: D,
        motion: Unicycle,
        sensor: RangeBearing,
        options: LloydOptions,
    ) -> Result<Self> {
        let tracker = options.validate()?;
        Ok(Self {
            region,
            density,
            motion,
            sensor,
            options,
            tracker,
            team: Team::default(),
            partitioner: Partitioner::new(),
            buffers: Buffers::default(),
            kept_output: StepOutput::default(),
        })
    }

    /// The settings.
    pub fn options(&self) -> &LloydOptions {
        &self.options
    }

    /// The profile of a robot added without one: the planner's own models and limits.
    fn own_profile(&self) -> RobotProfile {
        RobotProfile {
            motion: self.motion.clone(),
            sensor: Some(self.sensor.clone()),
            tracker: *self.tracker.limits(),
        }
    }

    fn gains(&self) -> MomentumGains {
        MomentumGains {
            step_size: self.options.gain,
            momentum: 0.0,
            ..MomentumGains::default()
        }
    }
}

impl<D: Density> Planner for Lloyd<D> {
    fn name(&self) -> &str {
        "Lloyd (Cortes et al. 2004)"
    }

    fn robot_ids(&self) -> Vec<RobotId> {
        self.team.ids()
    }

    fn add_robot(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        let profile = self.own_profile();
        self.add_robot_with_profile(id, pose, covariance, &profile)
    }

    fn add_robot_with_profile(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        profile: &RobotProfile,
    ) -> Result<()> {
        let gains = self.gains();
        let (sensor, slam) = (&self.sensor, self.options.slam);
        self.team
            .add(id, pose, covariance, profile, sensor, slam, gains)
    }

    fn relocalize(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        self.team.relocalize(id, pose, covariance)
    }

    fn remove_robot(&mut self, id: RobotId) -> Result<()> {
        self.team.remove(id)
    }

    fn step(&mut self, input: &StepInput) -> Result<StepOutput> {
        // Built in an output the planner keeps and handed out as a copy: the copy allocates
        // each vector once at its size, and the buffers behind it stay warm.
        let mut kept = std::mem::take(&mut self.kept_output);
        let result = self.step_into(input, &mut kept).map(|()| kept.clone());
        self.kept_output = kept;
        result
    }

    fn step_into(&mut self, input: &StepInput, out: &mut StepOutput) -> Result<()> {
        let mut buffers = std::mem::take(&mut self.buffers);
        let result = self
            .team
            .prepare(
                &self.region,
                input,
                self.options.use_landmarks,
                None,
                &mut buffers.prepared,
            )
            .and_then(|()| {
                let planned = self.plan(input, &mut buffers);
                if planned.is_err() {
                    // All or nothing: a failure after the filters ran puts them back.
                    self.team.rollback();
                }
                planned
            });
        if result.is_ok() {
            std::mem::swap(out, &mut buffers.output);
        }
        self.buffers = buffers;
        result
    }
}

impl<D: Density> Lloyd<D> {
    /// Cells, moments and commands into `buffers.output`, once the filters have run into
    /// `buffers.prepared`.
    fn plan(&mut self, input: &StepInput, buffers: &mut Buffers) -> Result<()> {
        let Buffers {
            prepared:
                Prepared {
                    estimates,
                    disks,
                    moved,
                },
            sites,
            cells,
            output: out,
        } = buffers;
        sites.clear();
        sites.extend(disks.iter().map(Disk::center));
        self.partitioner
            .voronoi_cells_into(&self.region, sites, cells)?;
        out.begin(estimates.len());
        for (i, (e, cell)) in estimates.iter().zip(cells.iter_mut()).enumerate() {
            let m = moments_with_tolerance(cell, &self.density, self.options.moment_tolerance)?;
            let mean = sites[i];
            let cost = m.cost_about(&mean);
            let centroid = m.centroid();
            let target = centroid.unwrap_or(mean);
            let member = &mut self.team.members[e.member];
            let command = steer(
                member.id,
                &mut member.descent,
                &member.slam.pose(),
                &member.tracker,
                &(mean - target),
                None,
                self.options.arrival_tolerance,
                input.dt,
            )?;
            out.expected_cost += cost;
            member.last_command = command.control();
            out.commands.push(command);
            let report = RobotReport {
                id: member.id,
                pose: member.slam.pose(),
                pose_covariance: member.slam.pose_covariance(),
                disk: disks[i],
                projected: moved[i],
                cell: placeholder_cell(),
                outer_cell: None,
                centroid,
                target,
                centroid_error_bound: 0.0,
                expected_cost: cost,
                fused: e.fused,
                gated_out: e.gated_out,
                missing: e.missing,
            };
            out.place_report(i, report, cell, None);
        }
        Ok(())
    }
}

/// A world that changes while the team runs: a new density or new settings between steps.
impl<D: Density> Lloyd<D> {
    /// Plans with `density` from the next step on, keeping every robot's filter and last
    /// command.
    ///
    /// # Errors
    /// As [`GuaranteedCoverage::set_density`](super::GuaranteedCoverage::set_density); the
    /// planner then keeps its density.
    pub fn set_density(&mut self, density: D) -> Result<()> {
        super::changes::check_density(&self.region, &density, self.options.moment_tolerance)?;
        self.density = density;
        Ok(())
    }

    /// New settings from the next step on, all or nothing: `gain` goes to every robot's
    /// descent, `slam` to every robot's running filter (belief and map kept), `tracker`
    /// replaces the limits of every robot that had the old team-wide ones (a robot added with
    /// a [`RobotProfile`](super::RobotProfile) of its own keeps its limits), and the
    /// tolerances and `use_landmarks` are read every step. Robots added later start with the new settings.
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`Error::InvalidParameter`](crate::Error::InvalidParameter)
    /// for bad filter probabilities; then nothing has changed.
    pub fn set_options(&mut self, options: LloydOptions) -> Result<()> {
        let tracker = options.validate()?;
        let gains = MomentumGains {
            step_size: options.gain,
            ..self.gains()
        };
        self.team.set_options(options.slam, gains)?;
        self.team.set_team_tracker(self.tracker.limits(), &tracker);
        self.tracker = tracker;
        self.options = options;
        Ok(())
    }
}

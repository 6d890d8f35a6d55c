//! The paper's planner: EKF-SLAM per robot, guaranteed Voronoi cells, momentum descent.

use nalgebra::{Matrix3, Point2, Vector3};

use super::coverage_law::CoverageLaw;
use super::law::{Share, Shared, law_gradient, shares_into, steer};
use super::profile::RobotProfile;
use super::step::{RobotCommand, RobotId, RobotReport, StepInput, StepOutput, placeholder_cell};
use super::team::{Prepared, Team};
use super::{MaybeSync, Planner};
use crate::control::{MomentumGains, TrackerLimits, UnicycleTracker};
use crate::coverage::{DEFAULT_REL_TOL, Density};
use crate::error::{Error, Result, ensure_non_negative, ensure_positive};
use crate::estimation::{RangeBearing, SlamOptions, Unicycle};
use crate::geometry::{Cell, ConvexPolygon, Disk, Partitioner, power_cells_into};

/// Settings of [`GuaranteedCoverage`]. Every field has a documented default.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GuaranteedCoverageOptions {
    /// Probability that a robot's true position lies in its disk. Default 0.99: the disk
    /// radius is $\sqrt{\chi^2_2(0.99)\thinspace \lambda_{\max}} \approx 3.03\sqrt{\lambda_{\max}}$, so
    /// about one step in a hundred per robot breaks the guarantee.
    pub confidence: f64,
    /// Largest chord error of the hyperbolic arcs, in region units. Default 5e-3: five
    /// millimetres in a metre-scale region, a fortieth of the paper scenario's uncertainty
    /// radius (≈ 0.2). The chords are taken so that the polygonal gV stays inside the exact gV
    /// and the polygonal dgV contains the exact dgV for any tolerance, so a coarser one only
    /// gives up a sliver of area (at most about tolerance × perimeter per cell), never the
    /// guarantee; the vertex count, and with it the partition and moment cost, scales as
    /// 1/√tolerance (1e-3 made the 32-robot bench step ≈ 1.6× slower).
    pub arc_tolerance: f64,
    /// Relative accuracy of the cell moments. Default [`DEFAULT_REL_TOL`].
    pub moment_tolerance: f64,
    /// Momentum descent gains; see [`MomentumGains`] for why the defaults are what they are.
    /// The step is also clipped to the tracker's speed limit times `dt`.
    pub gains: MomentumGains,
    /// Speed and turn limits of the robots.
    pub tracker: TrackerLimits,
    /// A robot closer than this to its target (region units) counts as arrived: its gradient
    /// is taken as zero and its momentum decays. Default 0.02, a tenth of the paper
    /// scenario's uncertainty radius: closer than that, steering only chases the estimate's
    /// step-to-step jitter, and a unicycle chasing it drives loops on the spot.
    pub arrival_tolerance: f64,
    /// Whether observations update the filters. Default true; false gives the odometry-only
    /// ablation, where uncertainty grows without bound.
    pub use_landmarks: bool,
    /// Weight λ of the Proposition 1 centroid-error term in each robot's objective. Default 0:
    /// the term is reported every step, but its position gradient (central differences of
    /// robot i's own gV and dgV, four extra cell evaluations per robot) is only computed
    /// when λ > 0.
    pub centroid_error_weight: f64,
    /// Association and gating of the filters.
    pub slam: SlamOptions,
    /// The law steered by. Default [`CoverageLaw::Paper`], the paper's; see [`CoverageLaw`]
    /// for [`CoverageLaw::SafePower`].
    pub law: CoverageLaw,
    /// Body radius $b_i$ of every robot added from now on (region units), the margin
    /// [`CoverageLaw::SafePower`] keeps from the edges of gVᵢ on top of the disk radius; a
    /// robot's own is set with [`GuaranteedCoverage::set_body_radius`]. Default 0 (point
    /// robots). Unused by [`CoverageLaw::Paper`].
    pub body_radius: f64,
}

impl Default for GuaranteedCoverageOptions {
    fn default() -> Self {
        Self {
            confidence: 0.99,
            arc_tolerance: 5e-3,
            moment_tolerance: DEFAULT_REL_TOL,
            gains: MomentumGains::default(),
            tracker: TrackerLimits::default(),
            arrival_tolerance: 0.02,
            use_landmarks: true,
            centroid_error_weight: 0.0,
            slam: SlamOptions::default(),
            law: CoverageLaw::Paper,
            body_radius: 0.0,
        }
    }
}

impl GuaranteedCoverageOptions {
    pub(crate) fn validate(&self) -> Result<()> {
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(Error::InvalidParameter {
                name: "confidence".into(),
                reason: format!("must lie in (0, 1), got {}", self.confidence),
            });
        }
        ensure_positive("arc_tolerance", self.arc_tolerance)?;
        ensure_positive("moment_tolerance", self.moment_tolerance)?;
        ensure_non_negative("centroid_error_weight", self.centroid_error_weight)?;
        ensure_non_negative("arrival_tolerance", self.arrival_tolerance)?;
        ensure_non_negative("body_radius", self.body_radius)?;
        self.gains.validate()?;
        UnicycleTracker::new(self.tracker)?;
        self.slam.thresholds()?;
        Ok(())
    }
}

/// Coverage under localization uncertainty, the method of the paper.
///
/// Each step, for every robot $i$:
/// 1. **Inner layer** — its EKF-SLAM predicts with the odometry and fuses its range-bearing
///    observations ([`EkfSlam`](crate::estimation::EkfSlam)).
/// 2. Its belief $\mathcal N(\mu_i, \Sigma_i)$ becomes the disk $D_i = (\mu_i, r_i)$,
///    $r_i = \sqrt{\chi^2_2(p)\lambda_{\max}(\Sigma_i)}$ (an estimate outside the region is
///    projected onto it first).
/// 3. The disks give $gV_i \subseteq V_i \subseteq dgV_i$
///    ([`Partitioner::guaranteed_and_dual_cells_into`]).
/// 4. **Outer layer** — robot $i$'s objective is its share of the expected cost
///    $\mathcal H(b) = \sum_i \int_{gV_i}|q-\mu_i|^2\varphi + \operatorname{tr}(\Sigma_i)\thinspace  m_{gV_i}$
///    plus $\lambda$ times the Proposition 1 bound $d_m(dgV_i)(1 - m_{gV_i}/m_{dgV_i})$.
///    The gradient of the first part is $2 m_{gV_i}(\mu_i - c_{gV_i})$ (the cell held fixed,
///    as in Lloyd's method; the boundary terms cancel for Voronoi-like partitions), scaled by
///    the inverse Hessian $1/(2 m_{gV_i})$ so that it reads $\mu_i - c_{gV_i}$; the gradient of
///    the second part is taken by central differences of robot $i$'s own cells (only when
///    $\lambda > 0$).
/// 5. [`MomentumDescent`](crate::control::MomentumDescent) turns the gradient into a step
///    $w$, clipped to the speed limit times `dt`; the desired velocity $w/\Delta t$ goes
///    through [`UnicycleTracker`] to $(v, \omega)$.
///
/// That is [`CoverageLaw::Paper`], the default. With [`GuaranteedCoverageOptions::law`] =
/// [`CoverageLaw::SafePower`] step 4 instead descends the expected cost over the power cells
/// of the means and step 5 keeps each step inside gVᵢ shrunk by the disk and body radius
/// (no collisions while the disks hold); see [`CoverageLaw`].
///
/// A robot whose gV cell is empty (its disk meets a neighbour's) has no guaranteed centroid to
/// steer to; it falls back to the centroid of its ordinary Voronoi cell about the disk
/// centres (the certainty-equivalent cell). That centroid lies on the robot's own side of
/// every neighbour, so crowded robots spread out until their disks separate. Its report then
/// has `centroid: None` and that fallback as `target`.
///
/// ```
/// use coverage_control::coverage::Gaussian;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{
///     GuaranteedCoverage, GuaranteedCoverageOptions, Planner, RobotInput, StepInput,
/// };
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let density = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
/// let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.005)))?;
/// let sensor = RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.001)), 4.0, std::f64::consts::TAU)?;
/// let mut planner = GuaranteedCoverage::new(
///     region, density, motion, sensor, GuaranteedCoverageOptions::default())?;
/// planner.add_robot(0, Vector3::new(8.0, 8.0, 0.0), Matrix3::identity() * 1e-4)?;
/// planner.add_robot(1, Vector3::new(6.0, 9.0, 0.0), Matrix3::identity() * 1e-4)?;
///
/// let input = StepInput {
///     dt: 0.1,
///     robots: vec![RobotInput::new(0, Vector2::zeros()), RobotInput::new(1, Vector2::zeros())],
/// };
/// let out = planner.step(&input)?;
/// // Both robots head toward the density's peak at (2, 2).
/// assert!(out.reports.iter().all(|r| r.target.x < r.pose.x));
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug)]
pub struct GuaranteedCoverage<D> {
    region: ConvexPolygon,
    density: D,
    motion: Unicycle,
    sensor: RangeBearing,
    options: GuaranteedCoverageOptions,
    /// The limits of robots added without a profile of their own.
    tracker: UnicycleTracker,
    team: Team,
    partitioner: Partitioner,
    /// The step's buffers, refilled every step (see [`Planner::step_into`]).
    buffers: Buffers,
    /// The output [`Planner::step`] builds in before copying it out.
    kept_output: StepOutput,
}

/// What [`GuaranteedCoverage`] refills every step instead of allocating it.
#[derive(Debug, Default)]
struct Buffers {
    prepared: Prepared,
    gv: Vec<Cell>,
    dgv: Vec<Cell>,
    covariances: Vec<nalgebra::Matrix2<f64>>,
    body_radii: Vec<f64>,
    sites: Vec<Point2<f64>>,
    weights: Vec<f64>,
    /// The power cells (under [`CoverageLaw::SafePower`]).
    power: Vec<Cell>,
    /// The team's Voronoi cells, in the steps that need them.
    voronoi: Vec<Cell>,
    shares: Vec<Share>,
    /// The step's commands, kept until every robot's has been computed: the caller's output
    /// is written only once nothing can fail any more.
    commands: Vec<RobotCommand>,
}

impl<D: Density> GuaranteedCoverage<D> {
    /// A planner with no robots yet.
    ///
    /// Fails with [`Error::InvalidParameter`], [`Error::NonPositive`] or
    /// [`Error::NonFinite`] for bad options.
    pub fn new(
        region: ConvexPolygon,
        density: D,
        motion: Unicycle,
        sensor: RangeBearing,
        options: GuaranteedCoverageOptions,
    ) -> Result<Self> {
        options.validate()?;
        let tracker = UnicycleTracker::new(options.tracker)?;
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
    pub fn options(&self) -> &GuaranteedCoverageOptions {
        &self.options
    }

    /// The region.
    pub fn region(&self) -> &ConvexPolygon {
        &self.region
    }

    /// The density.
    pub fn density(&self) -> &D {
        &self.density
    }

    /// Sets robot `id`'s body radius $b_i$ (region units), which
    /// [`CoverageLaw::SafePower`] keeps between the robot's reachable disk and the edges of its
    /// gV cell; a robot starts with [`GuaranteedCoverageOptions::body_radius`].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `id` is not in the team, [`Error::NonFinite`] or
    /// [`Error::Negative`] for a bad radius; nothing changes then.
    pub fn set_body_radius(&mut self, id: RobotId, radius: f64) -> Result<()> {
        self.team.set_body_radius(id, radius)
    }

    /// Robot `id`'s filter, if it is in the team.
    pub fn filter(&self, id: RobotId) -> Option<&crate::estimation::EkfSlam> {
        self.team
            .members
            .iter()
            .find(|m| m.id == id)
            .map(|m| &m.slam)
    }
}

impl<D: Density + MaybeSync> Planner for GuaranteedCoverage<D> {
    fn name(&self) -> &str {
        "guaranteed Voronoi + momentum (proposed)"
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
        let profile = RobotProfile {
            motion: self.motion.clone(),
            sensor: Some(self.sensor.clone()),
            tracker: *self.tracker.limits(),
        };
        self.add_robot_with_profile(id, pose, covariance, &profile)
    }

    fn add_robot_with_profile(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        profile: &RobotProfile,
    ) -> Result<()> {
        let (sensor, slam, gains) = (&self.sensor, self.options.slam, self.options.gains);
        self.team
            .add(id, pose, covariance, profile, sensor, slam, gains)?;
        self.team.set_body_radius(id, self.options.body_radius)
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
                Some(self.options.confidence),
                &mut buffers.prepared,
            )
            .and_then(|()| {
                let b = &mut buffers;
                let planned = self
                    .partitioner
                    .guaranteed_and_dual_cells_for_bound_into(
                        &self.region,
                        &b.prepared.disks,
                        self.options.arc_tolerance,
                        &mut b.gv,
                        &mut b.dgv,
                    )
                    .and_then(|()| self.plan(input, b, out));
                if planned.is_err() {
                    // All or nothing: a failure after the filters ran (a density that
                    // returns NaN) puts every filter and momentum back.
                    self.team.rollback();
                }
                planned
            });
        self.buffers = buffers;
        result
    }
}

impl<D: Density + MaybeSync> GuaranteedCoverage<D> {
    /// Steps 4 and 5 for every robot, once the cells are in `b`; `out` is written only after
    /// the last fallible call, so a failed step leaves it as it was. Each report's cells are
    /// copied into the report's own storage ([`StepOutput::place_report`]): an output reused
    /// from step to step keeps its storage, and so do the partition's buffers.
    fn plan(&mut self, input: &StepInput, b: &mut Buffers, out: &mut StepOutput) -> Result<()> {
        let Prepared {
            estimates,
            disks,
            moved,
        } = &b.prepared;
        let members = &self.team.members;
        b.covariances.clear();
        b.covariances.extend(
            estimates
                .iter()
                .map(|e| members[e.member].slam.position_covariance()),
        );
        b.body_radii.clear();
        b.body_radii
            .extend(estimates.iter().map(|e| members[e.member].body_radius));
        let safe_power = self.options.law == CoverageLaw::SafePower;
        b.sites.clear();
        b.sites.extend(disks.iter().map(Disk::center));
        if safe_power {
            b.weights.clear();
            b.weights.extend(b.covariances.iter().map(|c| -c.trace()));
            power_cells_into(&self.region, &b.sites, &b.weights, &mut b.power)?;
        }
        // A robot whose gV cell is empty heads for its Voronoi cell (the paper's law): only
        // those cells are computed, each by the on-board agent's route (nearest neighbours
        // first, from the grid), so that both give the same bits. SafePower keeps steps in the
        // Voronoi cells of the means where gV is too thin: computed as power cells of equal
        // weights, likewise the agent's route.
        let voronoi = if safe_power {
            b.weights.clear();
            b.weights.resize(b.sites.len(), 0.0);
            power_cells_into(&self.region, &b.sites, &b.weights, &mut b.voronoi)?;
            true
        } else if b.gv.iter().any(Cell::is_empty) {
            let gv = &b.gv;
            self.partitioner.voronoi_cells_where_into(
                &self.region,
                &b.sites,
                |i| gv[i].is_empty(),
                &mut b.voronoi,
            )?;
            true
        } else {
            false
        };
        let shared = Shared {
            region: &self.region,
            density: &self.density,
            options: &self.options,
            disks,
            voronoi: voronoi.then_some(b.voronoi.as_slice()),
            power: safe_power.then_some(b.power.as_slice()),
        };
        shares_into(
            &shared,
            &mut self.partitioner,
            (&b.gv, &b.dgv),
            &b.covariances,
            &b.body_radii,
            &mut b.shares,
        )?;
        b.commands.clear();
        for (i, (e, share)) in estimates.iter().zip(&b.shares).enumerate() {
            let member = &mut self.team.members[e.member];
            let gradient = law_gradient(&member.descent, disks[i].center(), share);
            let command = steer(
                member.id,
                &mut member.descent,
                &member.slam.pose(),
                &member.tracker,
                &gradient,
                share.step_limit,
                self.options.arrival_tolerance,
                input.dt,
            )?;
            b.commands.push(command);
        }
        // Nothing fails from here on.
        out.begin(estimates.len());
        out.commands.extend_from_slice(&b.commands);
        for (i, ((e, share), command)) in
            estimates.iter().zip(&b.shares).zip(&b.commands).enumerate()
        {
            let member = &mut self.team.members[e.member];
            let Share {
                bound,
                expected,
                centroid,
                target,
                ..
            } = *share;
            out.expected_cost += expected;
            member.last_command = command.control();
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
                centroid_error_bound: bound,
                expected_cost: expected,
                fused: e.fused,
                gated_out: e.gated_out,
                missing: e.missing,
            };
            out.place_report(i, report, &b.gv[i], Some(&b.dgv[i]));
        }
        Ok(())
    }
}

/// A world that changes while the team runs: a new density or new settings between steps.
impl<D: Density> GuaranteedCoverage<D> {
    /// Plans with `density` from the next step on (a moving target, a map of interest that
    /// was updated), keeping every robot's filter, momentum and last command.
    ///
    /// # Errors
    /// The errors of [`moments`](crate::coverage::moments) (a NaN, infinite or negative
    /// sample) or [`Error::InvalidParameter`] when the density's moments over the region
    /// cannot be computed or its mass there is not finite; the planner then keeps its density.
    pub fn set_density(&mut self, density: D) -> Result<()> {
        super::changes::check_density(&self.region, &density, self.options.moment_tolerance)?;
        self.density = density;
        Ok(())
    }

    /// New settings from the next step on, all or nothing.
    ///
    /// How each takes effect: `confidence`, `arc_tolerance`, `moment_tolerance`,
    /// `arrival_tolerance`, `use_landmarks` and `centroid_error_weight` are read every step,
    /// so they simply apply to the next one, and so does `law`; `tracker` replaces the limits
    /// of every robot that had the old team-wide ones (a robot added with a
    /// [`RobotProfile`](super::RobotProfile) of its own keeps its limits); `body_radius` is the
    /// body of robots added later (change a robot's own with
    /// [`set_body_radius`](Self::set_body_radius));
    /// `gains` go to every robot's running descent, which keeps its momentum $w$ (the next
    /// step is $\beta' w - \alpha' g$); `slam` goes to every robot's running filter, which
    /// keeps its belief and map ([`EkfSlam::set_options`](crate::estimation::EkfSlam::set_options)).
    /// Robots added later start with the new settings.
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`Error::InvalidParameter`] for bad filter probabilities;
    /// then nothing has changed.
    pub fn set_options(&mut self, options: GuaranteedCoverageOptions) -> Result<()> {
        options.validate()?;
        let tracker = UnicycleTracker::new(options.tracker)?;
        self.team.set_options(options.slam, options.gains)?;
        self.team.set_team_tracker(self.tracker.limits(), &tracker);
        self.tracker = tracker;
        self.options = options;
        Ok(())
    }
}

#[cfg(all(test, feature = "parallel", feature = "scenario"))]
mod parallel_tests {
    use crate::planner::{Planner, RobotInput, StepInput};
    use crate::sim::Scenario;

    /// Runs `steps` steps of the paper's scenario with `robots` robots (λ > 0, so the bound's
    /// gradient is threaded too) in a rayon pool of `threads` threads.
    fn run_in_pool(threads: usize, robots: usize, steps: usize) -> Vec<crate::planner::StepOutput> {
        let mut s = Scenario::paper();
        s.robots.count = robots;
        s.planner.centroid_error_weight = 0.5;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut planner = s.guaranteed_planner().unwrap();
            let mut world = s.world().unwrap();
            let mut outputs = Vec::new();
            let mut odometry = vec![nalgebra::Vector2::zeros(); s.robots.count];
            for _ in 0..steps {
                let robots = planner
                    .robot_ids()
                    .into_iter()
                    .zip(world.sense())
                    .zip(&odometry)
                    .map(|((id, observations), u)| RobotInput {
                        observations,
                        ..RobotInput::new(id, *u)
                    })
                    .collect();
                let out = planner.step(&StepInput { dt: s.dt, robots }).unwrap();
                odometry = world.advance(&out.commands, s.dt).unwrap();
                outputs.push(out);
            }
            outputs
        })
    }

    #[test]
    fn parallel_steps_equal_sequential_steps() {
        // One thread takes the sequential path; three take rayon's. 20 robots spread only the
        // coverage work; 80 also the filters and the partition.
        for robots in [20, 80] {
            let sequential = run_in_pool(1, robots, 8);
            let parallel = run_in_pool(3, robots, 8);
            assert_eq!(sequential, parallel);
            assert!(sequential.iter().all(|o| o.expected_cost.is_finite()));
        }
    }
}

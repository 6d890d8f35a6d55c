//! One robot's own planner: its localisation, the disks its neighbours broadcast, and the
//! paper's law, on board.

use std::collections::BTreeMap;

use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

use super::MaybeSync;
use super::coverage_law::CoverageLaw;
use super::guaranteed::GuaranteedCoverageOptions;
use super::law::{Shared, law_gradient, steer};
use super::message::DiskMessage;
use super::step::{RobotCommand, RobotId, RobotReport};
use super::team::partition_sites;
use crate::control::{MomentumDescent, UnicycleTracker};
use crate::coverage::Density;
use crate::error::{Error, Result, ensure_finite, ensure_non_negative, ensure_positive};
use crate::estimation::{Association, EkfSlam, Observation, Snapshot, uncertainty_radius};
use crate::geometry::{Cell, ConvexPolygon, Disk, Partitioner, clip_to_disk, power_cell};

/// Settings of an [`Agent`]. Every field has a documented default.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AgentOptions {
    /// The law's settings, as for [`GuaranteedCoverage`](super::GuaranteedCoverage): confidence,
    /// arc and moment tolerances, gains, speed limits, arrival tolerance, λ, filter options,
    /// the law ([`CoverageLaw`](super::CoverageLaw)) and this robot's body radius.
    pub coverage: GuaranteedCoverageOptions,
    /// An upper bound on this robot's true speed, slip included (region units per second),
    /// broadcast so that neighbours can grow its disk while its messages are late. Default
    /// `None`: the tracker's speed limit, which holds only if the robot never slips.
    pub max_speed: Option<f64>,
    /// A bound on how far two robots' clocks may disagree, seconds: every neighbour's disk
    /// age is taken as `now − stamp + clock_skew`. Default 0, right only for synchronised
    /// clocks (one machine, PTP); set it to your synchronisation's bound.
    pub clock_skew: f64,
    /// The communication range ρ: every robot whose disk centre lies within ρ of this robot's
    /// is assumed heard. `None` (the default): every robot of the team is heard, so the known
    /// neighbours always certify the cells.
    pub communication_range: Option<f64>,
    /// A bound on the radius of any robot not heard (region units), used with
    /// `communication_range`. Default 0.
    pub unheard_radius: f64,
}

impl Default for AgentOptions {
    fn default() -> Self {
        Self {
            coverage: GuaranteedCoverageOptions::default(),
            max_speed: None,
            clock_skew: 0.0,
            communication_range: None,
            unheard_radius: 0.0,
        }
    }
}

impl AgentOptions {
    fn validate(&self) -> Result<()> {
        if let Some(v) = self.max_speed {
            ensure_non_negative("agent max_speed", v)?;
        }
        ensure_non_negative("agent clock_skew", self.clock_skew)?;
        if let Some(rho) = self.communication_range {
            ensure_positive("agent communication_range", rho)?;
        }
        ensure_non_negative("agent unheard_radius", self.unheard_radius)?;
        Ok(())
    }
}

/// How an [`Agent`] knows where its robot is.
#[derive(Debug, Clone)]
pub enum Localization {
    /// The crate's EKF-SLAM, fed each period with the robot's odometry and observations (seed
    /// it with a surveyed map through [`EkfSlam::insert_landmark`]).
    Slam(Box<EkfSlam>),
    /// The robot's own localisation stack (AMCL, robot_localization, motion capture): each
    /// period's input carries its pose and covariance. Holds the last one given.
    External {
        /// The last pose given.
        pose: Vector3<f64>,
        /// Its covariance.
        covariance: Matrix3<f64>,
    },
}

/// This period's news about the robot's own pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LocalizationInput<'a> {
    /// For [`Localization::Slam`]: the control applied over the period that ended and the
    /// observations taken at its end.
    Odometry {
        /// $(v, \omega)$ over the period.
        odometry: Vector2<f64>,
        /// Range-bearing measurements; may be empty.
        observations: &'a [Observation],
    },
    /// For [`Localization::External`]: the pose and its covariance now.
    External {
        /// $(x, y, \theta)$.
        pose: Vector3<f64>,
        /// Its covariance (symmetric positive semi-definite).
        covariance: Matrix3<f64>,
    },
}

/// One control period's input to an [`Agent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentInput<'a> {
    /// The time now on this robot's clock, seconds (the same epoch as the neighbours' stamps,
    /// up to [`AgentOptions::clock_skew`]).
    pub now: f64,
    /// The control period that just ended, seconds (> 0).
    pub dt: f64,
    /// The robot's own localisation news.
    pub localization: LocalizationInput<'a>,
    /// The neighbours' messages received since the last period, in any order (duplicates and
    /// stale ones are sorted out by sequence number).
    pub messages: &'a [DiskMessage],
    /// Robots known to have left (a liveliness token withdrawn): they are forgotten.
    pub departed: &'a [RobotId],
}

/// What an agent knew of one neighbour this period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NeighbourStatus {
    /// Which robot.
    pub id: RobotId,
    /// Age of its newest message: `now − stamp + clock_skew`, seconds.
    pub age: f64,
    /// The radius it was partitioned with: its broadcast radius grown by its speed bound
    /// times the age.
    pub radius: f64,
}

/// What an agent knew and decided this period.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AgentReport {
    /// As a team planner reports each robot. `cell` is the cell steered by: gVᵢ, limited to
    /// what the communication range certifies.
    pub robot: RobotReport,
    /// The neighbours the cells were computed from, by id.
    pub neighbours: Vec<NeighbourStatus>,
    /// Whether the known neighbours certify gVᵢ as computed: no unheard robot can cut it
    /// (always true without a communication range). When false, `robot.cell` is gVᵢ limited
    /// to the disk the range certifies.
    pub certified: bool,
    /// With a communication range, the radius about the disk centre within which no unheard
    /// robot can cut the cell, $(\rho - r_i - r_{\text{unheard}})/2$.
    pub certified_radius: Option<f64>,
    /// Robots forgotten this period because they left.
    pub forgotten: Vec<RobotId>,
    /// Messages ignored this period: older than or as old as one already held, or from this
    /// robot itself.
    pub stale_messages: usize,
    /// Messages refused this period because a field was invalid.
    pub invalid_messages: usize,
}

/// An agent's answer for one period.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AgentOutput {
    /// The command for the next period.
    pub command: RobotCommand,
    /// What it knew and decided.
    pub report: AgentReport,
    /// The message to broadcast about itself.
    pub message: DiskMessage,
}

/// One robot's own planner: the paper's law run on board from the robot's own localisation
/// and the disks its neighbours broadcast.
///
/// Each [`step`](Self::step):
/// 1. localisation: the EKF-SLAM predicts and fuses, or the external pose is taken;
/// 2. the neighbour table takes the new messages (newest sequence per robot wins) and forgets
///    robots that left; a silent neighbour is never dropped, only grown: its disk of age $a$
///    enters with radius $r_j + v_{\max,j}\thinspace a$ ([`DiskMessage::grown_radius`]: if the true
///    position was in the disk when it was sent and the robot moves no faster than its bound,
///    it is in the grown disk now, so gVᵢ ⊆ Vᵢ ⊆ dgVᵢ keep their probability);
/// 3. gVᵢ and dgVᵢ from its own disk and the neighbours' grown disks; with a communication
///    range ρ, gVᵢ is certified if $2R_i + r_i + r_{\text{unheard}} \le \rho$ ($R_i$ its farthest
///    extent from $c_i$): an unheard robot $j$ has $d_{ij} > \rho$, and it can cut the cell only
///    within $(d_{ij} - r_i - r_j)/2$ of $c_i$. Otherwise the cell is limited to the disk of
///    that radius ([`clip_to_disk`]), certified by construction. An unheard robot can only
///    shrink dgVᵢ, so the dgVᵢ of the known neighbours contains the true one;
/// 4. the law of [`GuaranteedCoverage`](super::GuaranteedCoverage) (the same code): the
///    share of the expected cost, Proposition 1, momentum descent, unicycle tracking;
/// 5. the message to broadcast: its disk at `now`, numbered.
///
/// With every message delivered at once, N agents give the commands that
/// [`GuaranteedCoverage`](super::GuaranteedCoverage) gives for the same data (tested).
///
/// ```
/// use coverage_control::coverage::Gaussian;
/// use coverage_control::estimation::{EkfSlam, RangeBearing, SlamOptions, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{Agent, AgentInput, AgentOptions, Localization, LocalizationInput};
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let density = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())?;
/// let filter = |x: f64, y: f64| -> Result<Localization, coverage_control::Error> {
///     let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
///     let sensor = RangeBearing::new(Matrix2::identity() * 1e-3, 4.0, 6.28)?;
///     let slam = EkfSlam::new(Vector3::new(x, y, 0.0), Matrix3::identity() * 1e-4, motion, sensor, SlamOptions::default())?;
///     Ok(Localization::Slam(Box::new(slam)))
/// };
/// let mut a = Agent::new(0, region.clone(), density.clone(), filter(8.0, 8.0)?, AgentOptions::default())?;
/// let mut b = Agent::new(1, region, density, filter(6.0, 9.0)?, AgentOptions::default())?;
/// let still = LocalizationInput::Odometry { odometry: Vector2::zeros(), observations: &[] };
/// let input = |now| AgentInput { now, dt: 0.1, localization: still, messages: &[], departed: &[] };
/// // Period 1: nobody has heard anybody yet; each publishes its disk.
/// let out_a = a.step(&input(0.1))?;
/// let out_b = b.step(&input(0.1))?;
/// // Period 2: each takes the other's message.
/// let out_a = a.step(&AgentInput { messages: &[out_b.message], ..input(0.2) })?;
/// assert_eq!(out_a.report.neighbours.len(), 1);
/// assert!(out_a.report.certified);
/// assert!(out_a.report.robot.target.x < 8.0); // heads for the density's peak
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug)]
pub struct Agent<D> {
    id: RobotId,
    region: ConvexPolygon,
    density: D,
    options: AgentOptions,
    tracker: UnicycleTracker,
    localization: Localization,
    descent: MomentumDescent,
    neighbours: BTreeMap<RobotId, DiskMessage>,
    sequence: u64,
    partitioner: Partitioner,
    /// Phase 1's result, waiting for [`plan`](Agent::plan).
    pending: Option<Localized>,
    /// The filter before the current [`step`](Agent::step), in reused buffers, to undo it.
    saved: Snapshot,
}

/// This period's own belief, from [`Agent::localize`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Localized {
    now: f64,
    dt: f64,
    pose: Vector3<f64>,
    pose_covariance: Matrix3<f64>,
    center: Point2<f64>,
    /// Whether the estimate lay outside the region and was projected.
    projected: bool,
    radius: f64,
    fused: usize,
    gated_out: usize,
    message: DiskMessage,
}

impl<D: Clone> Clone for Agent<D> {
    /// A copy with its own (empty) scratch space.
    fn clone(&self) -> Self {
        Self {
            id: self.id,
            region: self.region.clone(),
            density: self.density.clone(),
            options: self.options.clone(),
            tracker: self.tracker,
            localization: self.localization.clone(),
            descent: self.descent.clone(),
            neighbours: self.neighbours.clone(),
            sequence: self.sequence,
            partitioner: Partitioner::new(),
            pending: self.pending,
            saved: Snapshot::default(),
        }
    }
}

impl<D: Density + MaybeSync> Agent<D> {
    /// Robot `id`'s planner in `region` under `density`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`], [`Error::NonPositive`], [`Error::Negative`] or
    /// [`Error::NonFinite`] for bad options or an invalid external pose.
    pub fn new(
        id: RobotId,
        region: ConvexPolygon,
        density: D,
        localization: Localization,
        options: AgentOptions,
    ) -> Result<Self> {
        options.validate()?;
        options.coverage.validate()?;
        let tracker = UnicycleTracker::new(options.coverage.tracker)?;
        let descent = MomentumDescent::new(options.coverage.gains)?;
        if let Localization::External { pose, covariance } = &localization {
            check_external(pose, covariance)?;
        }
        Ok(Self {
            id,
            region,
            density,
            options,
            tracker,
            localization,
            descent,
            neighbours: BTreeMap::new(),
            sequence: 0,
            partitioner: Partitioner::new(),
            pending: None,
            saved: Snapshot::default(),
        })
    }

    /// The robot's id.
    pub fn id(&self) -> RobotId {
        self.id
    }

    /// The settings.
    pub fn options(&self) -> &AgentOptions {
        &self.options
    }

    /// The localisation.
    pub fn localization(&self) -> &Localization {
        &self.localization
    }

    /// The newest message held for each neighbour, by id.
    pub fn neighbours(&self) -> impl Iterator<Item = &DiskMessage> {
        self.neighbours.values()
    }

    /// The robot's speed bound as broadcast.
    pub fn max_speed(&self) -> f64 {
        self.options
            .max_speed
            .unwrap_or(self.options.coverage.tracker.max_speed)
    }

    /// One control period (see the type's docs): [`localize`](Self::localize) with the
    /// input's localisation news, then [`plan`](Self::plan) with the messages received since
    /// the last period. Everything is checked before anything changes, and a failure later in
    /// the step leaves the agent as it was.
    ///
    /// # Errors
    /// As [`localize`](Self::localize) and [`plan`](Self::plan).
    pub fn step(&mut self, input: &AgentInput<'_>) -> Result<AgentOutput> {
        let sequence = self.sequence;
        // The filter into reused buffers (no copy of the whole filter per period).
        let external = match &self.localization {
            Localization::Slam(slam) => {
                slam.save(&mut self.saved);
                None
            }
            Localization::External { pose, covariance } => Some((*pose, *covariance)),
        };
        self.localize(input.now, input.dt, input.localization)?;
        let planned = self.plan(input.messages, input.departed);
        if planned.is_err() {
            match (&mut self.localization, external) {
                (Localization::Slam(slam), _) => slam.restore(&self.saved),
                (Localization::External { pose, covariance }, Some(before)) => {
                    (*pose, *covariance) = before;
                }
                (Localization::External { .. }, None) => {}
            }
            self.sequence = sequence;
            self.pending = None;
        }
        planned
    }

    /// Phase 1 of a period: localisation, and the message to broadcast about this robot now.
    ///
    /// Split from [`plan`](Self::plan) so that a team whose messages arrive within the period
    /// can exchange this period's disks before planning (what a one-process planner does);
    /// [`step`](Self::step) runs both with the messages received so far.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::NonPositive`] for a bad `now` or `dt`;
    /// [`Error::InvalidParameter`] for news of the wrong kind; the filter's errors. The agent
    /// is unchanged on error.
    pub fn localize(
        &mut self,
        now: f64,
        dt: f64,
        news: LocalizationInput<'_>,
    ) -> Result<DiskMessage> {
        ensure_finite("agent now", now)?;
        ensure_positive("agent dt", dt)?;
        let options = &self.options.coverage;
        let (fused, gated_out) = match (&mut self.localization, news) {
            (
                Localization::Slam(slam),
                LocalizationInput::Odometry {
                    odometry,
                    observations,
                },
            ) => {
                // A predict that fails leaves the filter as it was; an update does not fail (it
                // reports bad observations one by one).
                slam.predict(&odometry, dt)?;
                let (mut fused, mut gated_out) = (0, 0);
                if options.use_landmarks && !observations.is_empty() {
                    for a in &slam.update(observations)?.associations {
                        match a {
                            Association::Fused { .. } | Association::Created { .. } => fused += 1,
                            _ => gated_out += 1,
                        }
                    }
                }
                (fused, gated_out)
            }
            (
                Localization::External { pose, covariance },
                LocalizationInput::External {
                    pose: p,
                    covariance: c,
                },
            ) => {
                check_external(&p, &c)?;
                (*pose, *covariance) = (p, (c + c.transpose()) * 0.5);
                (0, 0)
            }
            _ => {
                return Err(Error::InvalidParameter {
                    name: "agent localization input".into(),
                    reason: "odometry goes with Localization::Slam, a pose with \
                             Localization::External"
                        .into(),
                });
            }
        };
        let (pose, pose_covariance) = self.belief();
        let position_covariance: Matrix2<f64> = pose_covariance.fixed_view::<2, 2>(0, 0).into();
        let radius = uncertainty_radius(&position_covariance, options.confidence)?;
        let estimate = Point2::new(pose.x, pose.y);
        let projected = !self.region.contains(&estimate);
        let center = if projected {
            self.region.project(&estimate)?
        } else {
            estimate
        };
        let message = DiskMessage {
            robot: self.id,
            sequence: self.sequence + 1,
            stamp: now,
            center,
            radius,
            confidence: options.confidence,
            position_covariance,
            max_speed: self.max_speed(),
        };
        self.sequence += 1;
        self.pending = Some(Localized {
            now,
            dt,
            pose,
            pose_covariance,
            center,
            projected,
            radius,
            fused,
            gated_out,
            message,
        });
        Ok(message)
    }

    /// Phase 2 of a period: the neighbour table takes `messages` and forgets `departed`, then
    /// cells, the law and the command, from the belief of the last [`localize`](Self::localize).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if [`localize`](Self::localize) has not run since the last
    /// plan; the law's errors (e.g. [`Error::InvalidDensity`]). The agent is unchanged on
    /// error (it can plan again).
    pub fn plan(&mut self, messages: &[DiskMessage], departed: &[RobotId]) -> Result<AgentOutput> {
        let Some(own) = self.pending else {
            return Err(Error::InvalidParameter {
                name: "agent plan".into(),
                reason: "call localize (or step) first: this period has no belief yet".into(),
            });
        };
        let before = (self.neighbours.clone(), self.descent.clone());
        let result = self.try_plan(&own, messages, departed);
        match &result {
            Ok(_) => self.pending = None,
            Err(_) => (self.neighbours, self.descent) = before,
        }
        result
    }

    fn try_plan(
        &mut self,
        own: &Localized,
        messages: &[DiskMessage],
        departed: &[RobotId],
    ) -> Result<AgentOutput> {
        let options = &self.options.coverage;
        // Neighbours.
        let mut forgotten = Vec::new();
        for id in departed {
            if self.neighbours.remove(id).is_some() {
                forgotten.push(*id);
            }
        }
        let (mut stale, mut invalid) = (0, 0);
        for m in messages {
            if m.robot == self.id || departed.contains(&m.robot) {
                stale += 1;
                continue;
            }
            if m.validate().is_err() {
                invalid += 1;
                continue;
            }
            match self.neighbours.get(&m.robot) {
                Some(held) if held.sequence >= m.sequence => stale += 1,
                _ => {
                    self.neighbours.insert(m.robot, *m);
                }
            }
        }

        // Cells: own disk first, then the neighbours' grown disks by id.
        let skew = self.options.clock_skew;
        let mut status = Vec::with_capacity(self.neighbours.len());
        let mut centres = Vec::with_capacity(self.neighbours.len() + 1);
        let mut radii = Vec::with_capacity(self.neighbours.len() + 1);
        // Power weights −tr Σ (position block), from the broadcast covariances.
        let mut weights = Vec::with_capacity(self.neighbours.len() + 1);
        let position_covariance: Matrix2<f64> = own.pose_covariance.fixed_view::<2, 2>(0, 0).into();
        centres.push(own.center);
        radii.push(own.radius);
        weights.push(-position_covariance.trace());
        for m in self.neighbours.values() {
            let r = m.grown_radius(own.now, skew)?;
            status.push(NeighbourStatus {
                id: m.robot,
                age: own.now - m.stamp + skew,
                radius: r,
            });
            centres.push(m.center);
            radii.push(r);
            weights.push(-m.position_covariance.trace());
        }
        let (sites, moved) = partition_sites(&self.region, centres.into_iter())?;
        let disks = sites
            .iter()
            .zip(&radii)
            .map(|(c, r)| Disk::new(*c, *r))
            .collect::<Result<Vec<_>>>()?;
        let tol = options.arc_tolerance;
        let mut gv = self
            .partitioner
            .guaranteed_cell(0, &self.region, &disks, tol)?;
        let dgv = self
            .partitioner
            .dual_guaranteed_cell(0, &self.region, &disks, tol)?;
        let certified_radius = self
            .options
            .communication_range
            .map(|rho| 0.5 * (rho - own.radius - self.options.unheard_radius));
        let mut certified = true;
        if let Some(limit) = certified_radius
            && extent(&gv, &disks[0].center()) > limit
        {
            certified = false;
            gv = clip_to_disk(&gv, &Disk::new(disks[0].center(), limit.max(0.0))?, tol)?;
        }
        let safe_power = options.law == CoverageLaw::SafePower;
        // Under the paper's law a robot with an empty gV heads for its Voronoi cell's centroid
        // (limited likewise).
        // Under SafePower the Voronoi cell of the means bounds the step where gV is too thin:
        // computed as a power cell of equal weights, as the team planner does.
        let voronoi = if safe_power || gv.is_empty() {
            let mut cell = if safe_power {
                power_cell(0, &self.region, &sites, &vec![0.0; sites.len()])?
            } else {
                self.partitioner.voronoi_cell(0, &self.region, &sites)?
            };
            if let Some(limit) = certified_radius
                && extent(&cell, &sites[0]) > limit
            {
                cell = clip_to_disk(&cell, &Disk::new(sites[0], limit.max(0.0))?, tol)?;
            }
            Some(vec![cell])
        } else {
            None
        };

        let power = if safe_power {
            Some(vec![power_cell(0, &self.region, &sites, &weights)?])
        } else {
            None
        };

        // The law.
        let shared = Shared {
            region: &self.region,
            density: &self.density,
            options,
            disks: &disks,
            voronoi: voronoi.as_deref(),
            power: power.as_deref(),
        };
        let share = shared.share(
            &mut self.partitioner,
            0,
            &gv,
            &dgv,
            &position_covariance,
            options.body_radius,
        )?;
        let gradient = law_gradient(&self.descent, disks[0].center(), &share);
        let command = steer(
            self.id,
            &mut self.descent,
            &own.pose,
            &self.tracker,
            &gradient,
            share.step_limit,
            options.arrival_tolerance,
            own.dt,
        )?;
        Ok(AgentOutput {
            command,
            message: own.message,
            report: AgentReport {
                robot: RobotReport {
                    id: self.id,
                    pose: own.pose,
                    pose_covariance: own.pose_covariance,
                    disk: disks[0],
                    projected: own.projected || moved[0],
                    cell: gv,
                    outer_cell: Some(dgv),
                    centroid: share.centroid,
                    target: share.target,
                    centroid_error_bound: share.bound,
                    expected_cost: share.expected,
                    fused: own.fused,
                    gated_out: own.gated_out,
                    missing: false,
                },
                neighbours: status,
                certified,
                certified_radius,
                forgotten,
                stale_messages: stale,
                invalid_messages: invalid,
            },
        })
    }

    /// The robot's pose and its covariance.
    fn belief(&self) -> (Vector3<f64>, Matrix3<f64>) {
        match &self.localization {
            Localization::Slam(slam) => (slam.pose(), slam.pose_covariance()),
            Localization::External { pose, covariance } => (*pose, *covariance),
        }
    }
}

/// A world that changes while the robot runs: a new density or new settings between periods.
impl<D: Density> Agent<D> {
    /// Plans with `density` from the next period on, keeping the filter, the momentum and the
    /// neighbour table. Each robot of a team holds its own copy: give every agent the new
    /// density at the same period, or their cells are drawn for different objectives.
    ///
    /// # Errors
    /// As [`GuaranteedCoverage::set_density`](super::GuaranteedCoverage::set_density); the
    /// agent then keeps its density.
    pub fn set_density(&mut self, density: D) -> Result<()> {
        super::changes::check_density(
            &self.region,
            &density,
            self.options.coverage.moment_tolerance,
        )?;
        self.density = density;
        Ok(())
    }

    /// New settings from the next period on, all or nothing: `coverage` as in
    /// [`GuaranteedCoverage::set_options`](super::GuaranteedCoverage::set_options) (gains to the
    /// running descent, momentum kept; filter options to the EKF-SLAM, belief and map kept;
    /// an external localisation has no filter to change); `max_speed`, `clock_skew`,
    /// `communication_range` and `unheard_radius` are read every period.
    ///
    /// # Errors
    /// As [`new`](Self::new); then nothing has changed.
    pub fn set_options(&mut self, options: AgentOptions) -> Result<()> {
        options.validate()?;
        options.coverage.validate()?;
        let tracker = UnicycleTracker::new(options.coverage.tracker)?;
        // Both validated above, so neither call below can fail half-way.
        self.descent.set_gains(options.coverage.gains)?;
        if let Localization::Slam(filter) = &mut self.localization {
            filter.set_options(options.coverage.slam)?;
        }
        self.tracker = tracker;
        self.options = options;
        Ok(())
    }
}

/// The farthest a cell's vertex lies from `centre` (0 for an empty cell).
fn extent(cell: &Cell, centre: &Point2<f64>) -> f64 {
    cell.vertices()
        .iter()
        .map(|v| (v - centre).norm())
        .fold(0.0, f64::max)
}

fn check_external(pose: &Vector3<f64>, covariance: &Matrix3<f64>) -> Result<()> {
    for (what, v) in [("x", pose.x), ("y", pose.y), ("heading", pose.z)] {
        ensure_finite(format!("external pose {what}"), v)?;
    }
    let sym = (covariance + covariance.transpose()) * 0.5;
    let ok = covariance.iter().all(|v| v.is_finite())
        && (covariance - covariance.transpose()).amax() <= 1e-9 * covariance.amax()
        && sym.symmetric_eigenvalues().min() >= -1e-12 * sym.amax();
    if !ok {
        return Err(Error::NotPositiveDefinite {
            what: "external pose covariance".into(),
        });
    }
    Ok(())
}

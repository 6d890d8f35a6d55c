//! What a simulated run records, step by step.

use std::borrow::Borrow;

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::geometry::{Cell, Disk};
use crate::planner::RobotReport;

use super::World;

/// One step of a run: the truth, what the planner believed, and the costs.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepRecord {
    /// True poses at the start of the step, in robot order.
    pub true_poses: Vec<Vector3<f64>>,
    /// The planner's pose estimates, in robot order.
    pub estimated_poses: Vec<Vector3<f64>>,
    /// The covariances of those estimates.
    pub pose_covariances: Vec<Matrix3<f64>>,
    /// The disks the planner partitioned with.
    pub disks: Vec<Disk>,
    /// Areas of the cells the robots steered by (gV, or V for Lloyd).
    pub cell_areas: Vec<f64>,
    /// Areas of the outer (dgV) cells, where the planner computes them.
    pub outer_cell_areas: Vec<Option<f64>>,
    /// Proposition 1 bounds, in robot order.
    pub bounds: Vec<f64>,
    /// Whether each robot's true position lay in its disk.
    pub inside_disk: Vec<bool>,
    /// The true coverage cost $\mathcal H(P, V(P))$ at the true positions, on the true
    /// Voronoi partition: what the team really achieves.
    pub true_cost: f64,
    /// The planner's expected cost $\mathcal H(b)$.
    pub expected_cost: f64,
    /// Robot pairs in contact at the start of the step: true positions closer than the sum
    /// of the two body radii, $\Vert p_i - p_j\Vert < \rho_i + \rho_j$ (for point robots,
    /// only the same position). A state, not an event: a pair that stays in contact for
    /// three steps counts three times.
    pub collisions: usize,
}

impl StepRecord {
    /// The record of one step from the world at its start and the planner's reports, one per
    /// robot in the world's robot order (a [`StepOutput`](crate::planner::StepOutput)'s
    /// `reports`, or one report from each robot's own agent), as [`run`](super::run) keeps
    /// it: the true cost (from [`TrueVoronoi`](super::TrueVoronoi), say) and the expected
    /// cost are the caller's, the rest comes from the world and the reports. A robot is
    /// [inside its disk](Self::inside_disk) when its true position is within the disk's
    /// radius of its estimated position.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if there is not one report per robot of the world.
    ///
    /// ```
    /// use coverage_control::planner::Planner;
    /// use coverage_control::sim::{Scenario, StepRecord, TrueVoronoi};
    /// use nalgebra::Vector2;
    ///
    /// let s = Scenario::from_toml_str("steps = 1\n[robots]\ncount = 3\n")?;
    /// let (mut world, mut planner, density) = (s.world()?, s.guaranteed_planner()?, s.density()?);
    /// let out = planner.step(&world.sensed_input(s.dt, &[Vector2::zeros(); 3])?)?;
    /// let true_cost = TrueVoronoi::new().measure(&world, density.as_ref())?;
    /// let record = StepRecord::new(&world, &out.reports, true_cost, out.expected_cost)?;
    /// assert_eq!(record.disks.len(), 3);
    /// assert!(record.cell_areas.iter().all(|&a| a > 0.0));
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn new<R: Borrow<RobotReport>>(
        world: &World,
        reports: &[R],
        true_cost: f64,
        expected_cost: f64,
    ) -> Result<Self> {
        let truth = world.positions();
        if reports.len() != truth.len() {
            return Err(Error::InvalidParameter {
                name: "reports".into(),
                reason: format!(
                    "{} reports for a world of {} robots",
                    reports.len(),
                    truth.len()
                ),
            });
        }
        let reports = || reports.iter().map(Borrow::borrow);
        Ok(Self {
            true_poses: world.poses().to_vec(),
            estimated_poses: reports().map(|r| r.pose).collect(),
            pose_covariances: reports().map(|r| r.pose_covariance).collect(),
            disks: reports().map(|r| r.disk).collect(),
            cell_areas: reports().map(|r| r.cell.area()).collect(),
            outer_cell_areas: reports()
                .map(|r| r.outer_cell.as_ref().map(Cell::area))
                .collect(),
            bounds: reports().map(|r| r.centroid_error_bound).collect(),
            inside_disk: reports()
                .zip(&truth)
                .map(|(r, p)| (p.coords - r.pose.xy()).norm() <= r.disk.radius())
                .collect(),
            true_cost,
            expected_cost,
            collisions: world.contacts(),
        })
    }

    /// Mean disk radius over the team.
    pub fn mean_radius(&self) -> f64 {
        mean(self.disks.iter().map(Disk::radius))
    }

    /// Mean Proposition 1 bound over the team.
    pub fn mean_bound(&self) -> f64 {
        mean(self.bounds.iter().copied())
    }

    /// Mean distance between true and estimated positions.
    pub fn mean_position_error(&self) -> f64 {
        mean(
            self.true_poses
                .iter()
                .zip(&self.estimated_poses)
                .map(|(t, e)| (t.xy() - e.xy()).norm()),
        )
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// The record of one run of a planner in a [`World`](super::World).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct History {
    /// The planner's [`name`](crate::planner::Planner::name).
    pub planner: String,
    /// The control period, in seconds.
    pub dt: f64,
    /// One record per step.
    pub steps: Vec<StepRecord>,
    /// The planner's reports of the last step (cells, centroids, bounds), for plots.
    pub final_reports: Vec<RobotReport>,
}

impl History {
    /// The true coverage cost per step.
    pub fn true_costs(&self) -> Vec<f64> {
        self.steps.iter().map(|s| s.true_cost).collect()
    }

    /// The expected cost per step.
    pub fn expected_costs(&self) -> Vec<f64> {
        self.steps.iter().map(|s| s.expected_cost).collect()
    }

    /// The mean uncertainty radius per step.
    pub fn mean_radii(&self) -> Vec<f64> {
        self.steps.iter().map(StepRecord::mean_radius).collect()
    }

    /// The mean Proposition 1 bound per step.
    pub fn mean_bounds(&self) -> Vec<f64> {
        self.steps.iter().map(StepRecord::mean_bound).collect()
    }

    /// The true cost of the last step (NaN for an empty run).
    pub fn final_cost(&self) -> f64 {
        self.steps.last().map_or(f64::NAN, |s| s.true_cost)
    }

    /// The first step from which the true cost stays within `relative` (e.g. 0.01) of its
    /// final value for the rest of the run: the step at which the team settled.
    pub fn settling_step(&self, relative: f64) -> Option<usize> {
        let last = self.steps.last()?.true_cost;
        let band = relative.abs() * last.abs();
        let mut settled = None;
        for (k, s) in self.steps.iter().enumerate().rev() {
            if (s.true_cost - last).abs() <= band {
                settled = Some(k);
            } else {
                break;
            }
        }
        settled
    }

    /// The collisions of the whole run: the sum over steps of the pairs in contact at the
    /// start of each step ([`StepRecord::collisions`]), i.e. pair-steps in contact.
    pub fn collisions(&self) -> usize {
        self.steps.iter().map(|s| s.collisions).sum()
    }

    /// Fraction of (robot, step) pairs whose true position lay in the robot's disk.
    pub fn disk_hit_rate(&self) -> f64 {
        let (hits, n) = self
            .steps
            .iter()
            .flat_map(|s| s.inside_disk.iter())
            .fold((0usize, 0usize), |(h, n), &b| (h + usize::from(b), n + 1));
        if n == 0 {
            f64::NAN
        } else {
            hits as f64 / n as f64
        }
    }
}

#[cfg(feature = "serde")]
#[cfg_attr(docsrs, doc(cfg(feature = "serde")))]
impl History {
    /// The run as JSON, to be stored and later read back by [`from_json`](Self::from_json)
    /// (for instance to draw it again without re-running it).
    ///
    /// Every field is written: the per-step records and the last step's reports with their
    /// cells. JSON has no NaN or infinity, so a history holding one (none that
    /// [`run`](super::run) records does) is refused rather than written as something that
    /// would not load.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) when the history holds a
    /// value JSON cannot carry.
    ///
    /// ```
    /// use coverage_control::coverage::Uniform;
    /// use coverage_control::estimation::{RangeBearing, Unicycle};
    /// use coverage_control::geometry::ConvexPolygon;
    /// use coverage_control::planner::{Lloyd, LloydOptions, Planner};
    /// use coverage_control::sim::{History, World, run};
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
    /// let history = run(&mut world, &mut planner, &Uniform::new(), 5, 0.1)?;
    /// let json = history.to_json()?;
    /// assert_eq!(History::from_json(&json)?, history);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn to_json(&self) -> crate::Result<String> {
        let refuse = |reason: String| crate::Error::InvalidParameter {
            name: "history".into(),
            reason,
        };
        let json = serde_json::to_string(self).map_err(|e| refuse(e.to_string()))?;
        // serde_json writes a non-finite float as `null`, which no float field reads back:
        // reading the text once proves it loads.
        serde_json::from_str::<History>(&json)
            .map_err(|e| refuse(format!("it holds a value JSON cannot carry ({e})")))?;
        Ok(json)
    }

    /// Reads a history written by [`to_json`](Self::to_json).
    ///
    /// Values are validated as they are read: a disk of negative radius, a cell that is not
    /// star-shaped about its kernel, a missing field are all refused (fields this version does
    /// not know are skipped).
    ///
    /// # Errors
    /// [`Error::Decode`](crate::Error::Decode) naming what was wrong and where.
    pub fn from_json(json: &str) -> crate::Result<Self> {
        serde_json::from_str(json).map_err(|e| crate::Error::Decode {
            what: "history JSON".into(),
            reason: e.to_string(),
        })
    }
}

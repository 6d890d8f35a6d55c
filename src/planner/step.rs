//! What a planner takes in and gives back each control period.

use nalgebra::{Matrix3, Point2, Vector2, Vector3};

use crate::estimation::Observation;
use crate::geometry::{Cell, CellKind, Disk};

/// A robot's name, stable while other robots join or leave the team.
pub type RobotId = u32;

/// One robot's own data for one control period.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotInput {
    /// Which robot.
    pub id: RobotId,
    /// The control $(v, \omega)$ applied over the period that just ended (odometry), in m/s and
    /// rad/s. The filter predicts with it.
    pub odometry: Vector2<f64>,
    /// Range-bearing measurements taken at the end of the period; may be empty.
    pub observations: Vec<Observation>,
}

impl RobotInput {
    /// Input with odometry and no observations.
    pub fn new(id: RobotId, odometry: Vector2<f64>) -> Self {
        Self {
            id,
            odometry,
            observations: Vec::new(),
        }
    }
}

/// Everything a [`Planner`](super::Planner) needs for one step.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepInput {
    /// The control period that just ended, in seconds (> 0).
    pub dt: f64,
    /// One entry per robot of the team, each robot at most once, in any order. A robot left
    /// out is predicted with the last command it was sent and still commanded; its report says
    /// `missing`.
    pub robots: Vec<RobotInput>,
}

/// The command for one robot for the next period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotCommand {
    /// Which robot.
    pub id: RobotId,
    /// Forward speed v (m/s).
    pub linear: f64,
    /// Turn rate ω (rad/s).
    pub angular: f64,
    /// The world-frame velocity the command tracks (m/s).
    pub velocity: Vector2<f64>,
}

impl RobotCommand {
    /// The command as a unicycle control vector $(v, \omega)$.
    pub fn control(&self) -> Vector2<f64> {
        Vector2::new(self.linear, self.angular)
    }
}

/// What a planner knows and decided about one robot this step.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotReport {
    /// Which robot.
    pub id: RobotId,
    /// Estimated pose (x, y, θ).
    pub pose: Vector3<f64>,
    /// Covariance of the estimated pose.
    pub pose_covariance: Matrix3<f64>,
    /// The uncertainty disk the partition used: centred on the estimate (projected onto the
    /// region if it lay outside), radius from the position covariance at the planner's
    /// confidence (zero for a planner that ignores uncertainty).
    pub disk: Disk,
    /// Whether the estimate lay outside the region and was projected onto it.
    pub projected: bool,
    /// The cell the robot steers by: gVᵢ for [`GuaranteedCoverage`](super::GuaranteedCoverage)
    /// (under [`CoverageLaw::SafePower`](super::CoverageLaw::SafePower) the cell its step is
    /// kept in), Vᵢ of the estimates for [`Lloyd`](super::Lloyd).
    pub cell: Cell,
    /// The outer cell dgVᵢ, where the planner computes one.
    pub outer_cell: Option<Cell>,
    /// The centroid of `cell` under the density (`None` for a cell of zero mass); under
    /// [`CoverageLaw::SafePower`](super::CoverageLaw::SafePower), of the robot's power cell.
    pub centroid: Option<Point2<f64>>,
    /// The point the robot was steered toward this step (under
    /// [`CoverageLaw::SafePower`](super::CoverageLaw::SafePower): the power centroid, or, when
    /// the robot is not deep enough in gVᵢ, the safe set's vertex average or its own mean).
    pub target: Point2<f64>,
    /// Proposition 1: an upper bound on the distance between `centroid` and the centroid of
    /// the robot's unknown true Voronoi cell (0 when the planner assumes exact positions).
    pub centroid_error_bound: f64,
    /// This robot's term of the expected coverage cost (over gVᵢ under the paper's law, over
    /// its power cell under [`CoverageLaw::SafePower`](super::CoverageLaw::SafePower)).
    pub expected_cost: f64,
    /// How many of this step's observations the filter fused.
    pub fused: usize,
    /// How many observations were not used: gated out, ignored by id or rejected.
    pub gated_out: usize,
    /// The robot had no entry in the step's input (a lost message, a late sensor): its filter
    /// predicted with the last command it was sent as odometry and no observations, so its
    /// uncertainty grew by its motion model, and it is still commanded from that belief.
    pub missing: bool,
}

/// A planner's answer for one step.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepOutput {
    /// One command per robot: the input's robots in input order, then the robots the input
    /// left out, in the order they joined the team.
    pub commands: Vec<RobotCommand>,
    /// One report per robot, in the order of `commands`.
    pub reports: Vec<RobotReport>,
    /// The team's expected coverage cost $\mathcal H(b)$ (the Lloyd baseline reports its
    /// Voronoi cost about the point estimates).
    pub expected_cost: f64,
}

impl StepOutput {
    /// Empties the output for a step of `robots` robots, keeping its storage: the commands
    /// are cleared, the reports kept to be overwritten in place by
    /// [`place_report`](Self::place_report) (and cut to `robots`).
    pub(crate) fn begin(&mut self, robots: usize) {
        self.commands.clear();
        self.commands.reserve(robots);
        self.reports.truncate(robots);
        self.reports.reserve(robots - self.reports.len());
        self.expected_cost = 0.0;
    }

    /// Makes `report` the `i`-th report (`i` at most the number placed since
    /// [`begin`](Self::begin)), its cell a copy of `cell` and its outer cell of `outer`,
    /// written into the vertex storage the report's slot already has: each report keeps its
    /// own storage from step to step instead of trading it with the planner's buffers, so
    /// an output reused from step to step, and the buffers, each grow only when a cell
    /// outgrows what that storage has held ([`Cell::copy_from`]). `report`'s own cells are
    /// ignored (pass empty ones).
    pub(crate) fn place_report(
        &mut self,
        i: usize,
        report: RobotReport,
        cell: &Cell,
        outer: Option<&Cell>,
    ) {
        let slot = if i < self.reports.len() {
            let slot = &mut self.reports[i];
            let old_cell = std::mem::replace(&mut slot.cell, placeholder_cell());
            let old_outer = slot.outer_cell.take();
            *slot = report;
            slot.cell = old_cell;
            slot.outer_cell = old_outer;
            slot
        } else {
            self.reports.push(report);
            &mut self.reports[i]
        };
        slot.cell.copy_from(cell);
        match outer {
            Some(c) => slot
                .outer_cell
                .get_or_insert_with(placeholder_cell)
                .copy_from(c),
            None => slot.outer_cell = None,
        }
    }
}

/// A cell without storage, to fill a report's place until its real cell is copied in.
pub(crate) fn placeholder_cell() -> Cell {
    Cell::empty(CellKind::Voronoi, Point2::origin())
}

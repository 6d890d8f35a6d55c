//! What a simulated run records, step by step.

use nalgebra::{Matrix3, Vector3};

use crate::geometry::Disk;
use crate::planner::RobotReport;

/// One step of a run: the truth, what the planner believed, and the costs.
#[derive(Debug, Clone, PartialEq)]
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

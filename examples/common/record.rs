//! A planner wrapper that keeps what `History` does not: full reports (cells, centroids)
//! every few steps; it also advances a progress bar.

use coverage_control::Result;
use coverage_control::planner::{
    Planner, RobotId, RobotProfile, RobotReport, StepInput, StepOutput,
};
use indicatif::ProgressBar;
use nalgebra::{Matrix3, Vector3};

/// The planner's reports at one step.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Index of the step (0-based, as in `History::steps`).
    pub step: usize,
    /// One report per robot, in team order.
    pub reports: Vec<RobotReport>,
}

/// Forwards every call to `inner` and records along the way.
#[derive(Debug)]
pub struct Recorder<P> {
    inner: P,
    every: usize,
    step: usize,
    progress: ProgressBar,
    /// Reports at steps 0, `every`, 2·`every`, …
    pub snapshots: Vec<Snapshot>,
}

impl<P: Planner> Recorder<P> {
    /// Records reports every `every` steps (0: never), and counts steps on `progress`.
    pub fn new(inner: P, every: usize, progress: ProgressBar) -> Self {
        Self {
            inner,
            every,
            step: 0,
            progress,
            snapshots: Vec::new(),
        }
    }
}

impl<P: Planner> Planner for Recorder<P> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn robot_ids(&self) -> Vec<RobotId> {
        self.inner.robot_ids()
    }

    fn add_robot(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        self.inner.add_robot(id, pose, covariance)
    }

    fn add_robot_with_profile(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        profile: &RobotProfile,
    ) -> Result<()> {
        self.inner
            .add_robot_with_profile(id, pose, covariance, profile)
    }

    fn relocalize(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        self.inner.relocalize(id, pose, covariance)
    }

    fn remove_robot(&mut self, id: RobotId) -> Result<()> {
        self.inner.remove_robot(id)
    }

    fn step(&mut self, input: &StepInput) -> Result<StepOutput> {
        let out = self.inner.step(input)?;
        if self.every > 0 && self.step.is_multiple_of(self.every) {
            self.snapshots.push(Snapshot {
                step: self.step,
                reports: out.reports.clone(),
            });
        }
        self.step += 1;
        self.progress.inc(1);
        Ok(out)
    }
}

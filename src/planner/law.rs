//! The paper's per-robot law, once: from a robot's cells to its share of the objective, its
//! target and its command. [`GuaranteedCoverage`](super::GuaranteedCoverage) runs it for a whole
//! team from one partition; [`Agent`](super::Agent) runs it on board from its own cells.

use nalgebra::{Point2, Vector2, Vector3};

use super::MaybeSync;
use super::guaranteed::GuaranteedCoverageOptions;
use super::step::{RobotCommand, RobotId};
use crate::control::{MomentumDescent, UnicycleTracker};
use crate::coverage::{
    Density, Moments, centroid_error_bound_from_masses, expected_cell_cost, mass_with_tolerance,
    moments_with_tolerance,
};
use crate::error::Result;
use crate::geometry::{Cell, ConvexPolygon, Disk, Partitioner};

/// What the per-robot work of a step reads: shared, immutable, so robots can be processed on
/// any thread.
pub(crate) struct Shared<'a, D> {
    pub region: &'a ConvexPolygon,
    pub density: &'a D,
    pub options: &'a GuaranteedCoverageOptions,
    pub disks: &'a [Disk],
    /// The team's ordinary Voronoi cells about the disk centres, computed once in a step in
    /// which some robot's gV cell is empty (its fallback target).
    pub voronoi: Option<&'a [Cell]>,
}

/// One robot's coverage quantities for a step (everything but the momentum update).
pub(crate) struct Share {
    pub bound: f64,
    pub expected: f64,
    pub centroid: Option<Point2<f64>>,
    pub target: Point2<f64>,
    /// λ times the gradient of the Proposition 1 bound (zero when λ = 0).
    pub bound_gradient: Vector2<f64>,
}

impl<D: Density> Shared<'_, D> {
    /// Moments of a cell at the planner's accuracy.
    fn moments(&self, cell: &Cell) -> Result<Moments> {
        moments_with_tolerance(cell, self.density, self.options.moment_tolerance)
    }

    /// The mass alone of a cell at the planner's accuracy (what Proposition 1 needs of dgV).
    fn mass(&self, cell: &Cell) -> Result<f64> {
        mass_with_tolerance(cell, self.density, self.options.moment_tolerance)
    }

    /// Robot `i`'s share of step 4 from its cells, position covariance and look-ahead point.
    pub fn share(
        &self,
        partitioner: &mut Partitioner,
        i: usize,
        gv: &Cell,
        dgv: &Cell,
        covariance: &nalgebra::Matrix2<f64>,
    ) -> Result<Share> {
        let (mg, md) = (self.moments(gv)?, self.mass(dgv)?);
        let bound = centroid_error_bound_from_masses(mg.mass(), md, dgv.diameter())?;
        let mean = self.disks[i].center();
        let expected = expected_cell_cost(&mg, &mean, covariance)?;
        let centroid = mg.centroid();
        let target = match centroid {
            Some(c) => c,
            None => self.fallback_target(i)?.unwrap_or(mean),
        };
        let lambda = self.options.centroid_error_weight;
        let bound_gradient = if lambda > 0.0 {
            self.bound_gradient(partitioner, i, bound)? * lambda
        } else {
            Vector2::zeros()
        };
        Ok(Share {
            bound,
            expected,
            centroid,
            target,
            bound_gradient,
        })
    }

    /// Where a robot with an empty gV cell heads: the centroid of its ordinary Voronoi cell
    /// about the disk centres, the best guess of its true cell, whose centroid lies on its own
    /// side of every neighbour and so moves crowded robots apart.
    fn fallback_target(&self, i: usize) -> Result<Option<Point2<f64>>> {
        match self.voronoi.and_then(|cells| cells.get(i)) {
            Some(cell) => Ok(self.moments(cell)?.centroid()),
            None => Ok(None),
        }
    }

    /// Proposition 1 bound of robot `i` with its centre moved to `centre`, from its own cells.
    fn bound_at(
        &self,
        partitioner: &mut Partitioner,
        i: usize,
        centre: Point2<f64>,
    ) -> Result<f64> {
        let mut moved = self.disks.to_vec();
        moved[i] = Disk::new(centre, self.disks[i].radius())?;
        let tol = self.options.arc_tolerance;
        let g = partitioner.guaranteed_cell(i, self.region, &moved, tol)?;
        let d = partitioner.dual_guaranteed_cell(i, self.region, &moved, tol)?;
        let (mg, md) = (self.mass(&g)?, self.mass(&d)?);
        centroid_error_bound_from_masses(mg, md, d.diameter())
    }

    /// Central-difference gradient of the bound in robot `i`'s centre; a side that would leave
    /// the region falls back to a one-sided difference.
    fn bound_gradient(
        &self,
        partitioner: &mut Partitioner,
        i: usize,
        at_centre: f64,
    ) -> Result<Vector2<f64>> {
        let h = (self.options.arc_tolerance * 10.0).max(1e-6 * self.region.diameter());
        let c = self.disks[i].center();
        let mut g = Vector2::zeros();
        for axis in 0..2 {
            let mut e = Vector2::zeros();
            e[axis] = h;
            let (plus, minus) = (c + e, c - e);
            let fp = if self.region.contains(&plus) {
                Some(self.bound_at(partitioner, i, plus)?)
            } else {
                None
            };
            let fm = if self.region.contains(&minus) {
                Some(self.bound_at(partitioner, i, minus)?)
            } else {
                None
            };
            g[axis] = match (fp, fm) {
                (Some(p), Some(m)) => (p - m) / (2.0 * h),
                (Some(p), None) => (p - at_centre) / h,
                (None, Some(m)) => (at_centre - m) / h,
                (None, None) => 0.0,
            };
        }
        Ok(g)
    }
}

/// Every robot's [`Share`], in robot order: on rayon's threads with the `parallel` feature
/// (each worker with its own partitioner scratch; in turn on a one-thread pool), else in turn
/// with the planner's own scratch. Each share is a pure function of the step's cells and
/// disks, so both give the same bits.
pub(crate) fn shares<D: Density + MaybeSync>(
    shared: &Shared<'_, D>,
    partitioner: &mut Partitioner,
    gv: &[Cell],
    dgv: &[Cell],
    covariances: &[nalgebra::Matrix2<f64>],
) -> Result<Vec<Share>> {
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        // A one-thread pool gains nothing from the fork-join machinery.
        if rayon::current_num_threads() == 1 {
            return (0..gv.len())
                .map(|i| shared.share(partitioner, i, &gv[i], &dgv[i], &covariances[i]))
                .collect();
        }
        (0..gv.len())
            .into_par_iter()
            .map_init(Partitioner::new, |p, i| {
                shared.share(p, i, &gv[i], &dgv[i], &covariances[i])
            })
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        (0..gv.len())
            .map(|i| shared.share(partitioner, i, &gv[i], &dgv[i], &covariances[i]))
            .collect()
    }
}

/// The gradient robot `i` descends this step: its position (or, with Nesterov momentum, the
/// look-ahead point) minus its target, plus λ times the bound's gradient.
pub(crate) fn law_gradient(
    descent: &MomentumDescent,
    mean: Point2<f64>,
    share: &Share,
) -> Vector2<f64> {
    descent.lookahead(&mean) - share.target + share.bound_gradient
}

/// One momentum step on `gradient` (clipped to the speed limit over `dt`; taken as zero when
/// shorter than `arrival`), tracked by the unicycle controller from `pose`'s heading.
pub(crate) fn steer(
    id: RobotId,
    descent: &mut MomentumDescent,
    pose: &Vector3<f64>,
    tracker: &UnicycleTracker,
    gradient: &Vector2<f64>,
    arrival: f64,
    dt: f64,
) -> Result<RobotCommand> {
    let limit = tracker.limits().max_speed * dt;
    let g = if gradient.norm() < arrival {
        Vector2::zeros()
    } else {
        *gradient
    };
    let w = descent.step_within(&g, limit)?;
    let velocity = w / dt;
    let (linear, angular) = tracker.command(pose, &velocity)?;
    Ok(RobotCommand {
        id,
        linear,
        angular,
        velocity,
    })
}

//! The per-robot law, once (the paper's, or [`CoverageLaw::SafePower`]): from a robot's
//! cells to its share of the objective, its target, its step limit and its command. [`GuaranteedCoverage`](super::GuaranteedCoverage) runs it for a whole
//! team from one partition; [`Agent`](super::Agent) runs it on board from its own cells.

use nalgebra::{Point2, Vector2, Vector3};

use super::MaybeSync;
use super::coverage_law::CoverageLaw;
use super::guaranteed::GuaranteedCoverageOptions;
use super::step::{RobotCommand, RobotId};
use crate::control::{MomentumDescent, UnicycleTracker};
use crate::coverage::{
    Density, Moments, centroid_error_bound_from_masses, expected_cell_cost, mass_with_tolerance,
    moments_with_tolerance,
};
use crate::error::Result;
use crate::geometry::{Cell, ConvexPolygon, Disk, Partitioner, convex_depth, shrink_convex};

/// What the per-robot work of a step reads: shared, immutable, so robots can be processed on
/// any thread.
pub(crate) struct Shared<'a, D> {
    pub region: &'a ConvexPolygon,
    pub density: &'a D,
    pub options: &'a GuaranteedCoverageOptions,
    pub disks: &'a [Disk],
    /// Ordinary Voronoi cells about the disk centres, index-aligned like `power`: under the
    /// paper's law, those of the robots whose gV cell is empty (their fallback targets; the
    /// other entries empty), in a step in which there are any; under
    /// [`CoverageLaw::SafePower`], every robot's, every step (the cell a robot's step is kept
    /// in when gV is too thin).
    pub voronoi: Option<&'a [Cell]>,
    /// Under [`CoverageLaw::SafePower`], the power cells of the disk centres, index-aligned
    /// with `disks` (robot `i`'s at `i`; an on-board agent passes its own alone, at 0).
    pub power: Option<&'a [Cell]>,
}

/// What a law makes of robot `i`'s cells: the parts of its [`Share`] that differ by law.
struct Aim {
    gv_mass: f64,
    expected: f64,
    centroid: Option<Point2<f64>>,
    target: Point2<f64>,
    step_limit: Option<f64>,
}

/// One robot's coverage quantities for a step (everything but the momentum update).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Share {
    pub bound: f64,
    pub expected: f64,
    pub centroid: Option<Point2<f64>>,
    pub target: Point2<f64>,
    /// λ times the gradient of the Proposition 1 bound (zero when λ = 0).
    pub bound_gradient: Vector2<f64>,
    /// The longest step allowed this period besides the speed limit (`None`: the speed limit
    /// alone, as in the paper's law).
    pub step_limit: Option<f64>,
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

    /// Robot `i`'s share of step 4 from its cells, position covariance and body radius, by
    /// the options' law.
    pub fn share(
        &self,
        partitioner: &mut Partitioner,
        i: usize,
        gv: &Cell,
        dgv: &Cell,
        covariance: &nalgebra::Matrix2<f64>,
        body_radius: f64,
    ) -> Result<Share> {
        let mean = self.disks[i].center();
        let aim = match self.options.law {
            CoverageLaw::Paper => self.paper_aim(i, gv, &mean, covariance)?,
            CoverageLaw::SafePower => self.safe_power_aim(i, gv, &mean, covariance, body_radius)?,
        };
        let bound = centroid_error_bound_from_masses(aim.gv_mass, self.mass(dgv)?, dgv.diameter())?;
        let lambda = self.options.centroid_error_weight;
        let bound_gradient = if lambda > 0.0 {
            self.bound_gradient(partitioner, i, bound)? * lambda
        } else {
            Vector2::zeros()
        };
        Ok(Share {
            bound,
            expected: aim.expected,
            centroid: aim.centroid,
            target: aim.target,
            bound_gradient,
            step_limit: aim.step_limit,
        })
    }

    /// The paper's law: the gV centroid, the speed limit alone.
    fn paper_aim(
        &self,
        i: usize,
        gv: &Cell,
        mean: &Point2<f64>,
        covariance: &nalgebra::Matrix2<f64>,
    ) -> Result<Aim> {
        let mg = self.moments(gv)?;
        let centroid = mg.centroid();
        let target = match centroid {
            Some(c) => c,
            None => self.fallback_target(i)?.unwrap_or(*mean),
        };
        Ok(Aim {
            gv_mass: mg.mass(),
            expected: expected_cell_cost(&mg, mean, covariance)?,
            centroid,
            target,
            step_limit: None,
        })
    }

    /// [`CoverageLaw::SafePower`]: the power centroid, the step kept in
    /// $gV_i \ominus (r_i + b_i)$ (see [`CoverageLaw`] for the why and for what happens when
    /// the robot is not that deep).
    fn safe_power_aim(
        &self,
        i: usize,
        gv: &Cell,
        mean: &Point2<f64>,
        covariance: &nalgebra::Matrix2<f64>,
        body_radius: f64,
    ) -> Result<Aim> {
        let power = match self.power.and_then(|cells| cells.get(i)) {
            Some(cell) => self.moments(cell)?,
            None => Moments::default(),
        };
        let centroid = power.centroid();
        let margin = self.disks[i].radius() + body_radius;
        let buffered = self.voronoi.and_then(|cells| cells.get(i));
        let (target, step_limit) = match convex_depth(gv, mean) {
            // Deep in gV: the body stays in the true Voronoi cell.
            Some(depth) if depth > margin => (centroid.unwrap_or(*mean), Some(depth - margin)),
            // Deep in the Voronoi cell of the means: the body stays on the robot's side of
            // every bisector of the means, which every robot computes alike (and gV lies
            // inside that cell, so robots of either kind keep apart).
            _ => match buffered.and_then(|cell| convex_depth(cell, mean).map(|d| (cell, d))) {
                Some((_, depth)) if depth > margin => {
                    (centroid.unwrap_or(*mean), Some(depth - margin))
                }
                // Too close to a neighbour: back off toward the inside of that cell, or stay.
                Some((cell, _)) => {
                    let safe = shrink_convex(cell, margin)?;
                    if safe.is_empty() {
                        (*mean, Some(0.0))
                    } else {
                        let v = safe.vertices();
                        let sum = v.iter().fold(Vector2::zeros(), |acc, p| acc + p.coords);
                        let aim = Point2::from(sum / v.len() as f64);
                        (aim, Some((aim - mean).norm()))
                    }
                }
                None => (*mean, Some(0.0)),
            },
        };
        Ok(Aim {
            gv_mass: self.mass(gv)?,
            expected: expected_cell_cost(&power, mean, covariance)?,
            centroid,
            target,
            step_limit,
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

/// Every robot's [`Share`], in robot order, into `out` (cleared first): on rayon's threads
/// with the `parallel` feature (each worker with its own partitioner scratch; in turn on a
/// one-thread pool), else in turn with the planner's own scratch. Each share is a pure
/// function of the step's cells and disks, so both give the same bits.
pub(crate) fn shares_into<D: Density + MaybeSync>(
    shared: &Shared<'_, D>,
    partitioner: &mut Partitioner,
    (gv, dgv): (&[Cell], &[Cell]),
    covariances: &[nalgebra::Matrix2<f64>],
    body_radii: &[f64],
    out: &mut Vec<Share>,
) -> Result<()> {
    let one = |p: &mut Partitioner, i: usize| {
        shared.share(p, i, &gv[i], &dgv[i], &covariances[i], body_radii[i])
    };
    out.clear();
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        // A one-thread pool gains nothing from the fork-join machinery.
        if rayon::current_num_threads() > 1 {
            let all: Vec<Share> = (0..gv.len())
                .into_par_iter()
                .map_init(Partitioner::new, one)
                .collect::<Result<_>>()?;
            out.extend(all);
            return Ok(());
        }
    }
    for i in 0..gv.len() {
        out.push(one(partitioner, i)?);
    }
    Ok(())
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

/// One momentum step on `gradient` (clipped to the speed limit over `dt` and to
/// `step_limit`; taken as zero when shorter than `arrival`), tracked by the unicycle
/// controller from `pose`'s heading.
#[allow(clippy::too_many_arguments)]
pub(crate) fn steer(
    id: RobotId,
    descent: &mut MomentumDescent,
    pose: &Vector3<f64>,
    tracker: &UnicycleTracker,
    gradient: &Vector2<f64>,
    step_limit: Option<f64>,
    arrival: f64,
    dt: f64,
) -> Result<RobotCommand> {
    let speed_limit = tracker.limits().max_speed * dt;
    let limit = step_limit.map_or(speed_limit, |l| speed_limit.min(l));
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

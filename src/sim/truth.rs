//! The ground truth of one step: the Voronoi partition of the robots' true positions and the
//! coverage cost it gives.

use crate::coverage::{Density, coverage_cost};
use crate::error::Result;
use crate::geometry::{Cell, Partitioner};

use super::World;

/// The true Voronoi partition $V(P)$ of a world's robots and its coverage cost
/// $\mathcal H(P, V(P)) = \sum_i \int_{V_i} |q - p_i|^2 \phi(q)\thinspace dq$ at their true
/// positions $P$: what the team really achieves, whatever its planner believed.
///
/// [`run`](super::run) measures it every step for
/// [`StepRecord::true_cost`](super::StepRecord::true_cost); a loop of your own (robots as
/// separate agents, a planner of yours) measures it the same way. The partitioner and the
/// cells' storage are kept from call to call.
///
/// ```
/// use coverage_control::coverage::Uniform;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::sim::{TrueVoronoi, World};
/// use nalgebra::{Matrix2, Point2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
/// let mut world = World::new(region, Vec::new(), motion, sensor, 7)?;
/// world.add_robot(0, Vector3::new(0.5, 0.5, 0.0))?;
/// world.add_robot(1, Vector3::new(1.5, 0.5, 0.0))?;
/// let mut truth = TrueVoronoi::new();
/// // Two unit squares, each robot at its centre: 2 · ∫∫ |q − c|² = 2 · (1/12 + 1/12).
/// let cost = truth.measure(&world, &Uniform::new())?;
/// assert!((cost - 1.0 / 3.0).abs() < 1e-12);
/// assert!((truth.cells()[1].area() - 1.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Default)]
pub struct TrueVoronoi {
    partitioner: Partitioner,
    cells: Vec<Cell>,
}

impl TrueVoronoi {
    /// An empty measurer; its storage grows on the first [`measure`](Self::measure).
    pub fn new() -> Self {
        Self::default()
    }

    /// Partitions the world's region by the robots' true positions and returns the coverage
    /// cost under `density`.
    ///
    /// # Errors
    /// Those of [`Partitioner::voronoi_cells_into`] (coincident robots) and of
    /// [`coverage_cost`] (a density that cannot be integrated). After an error,
    /// [`cells`](Self::cells) may be empty or from an earlier step.
    pub fn measure<D: Density + ?Sized>(&mut self, world: &World, density: &D) -> Result<f64> {
        let truth = world.positions();
        self.partitioner
            .voronoi_cells_into(world.region(), &truth, &mut self.cells)?;
        coverage_cost(&self.cells, &truth, density)
    }

    /// The true Voronoi cells of the last [`measure`](Self::measure), in the world's robot
    /// order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }
}

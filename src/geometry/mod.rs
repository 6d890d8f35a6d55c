//! Plane geometry of coverage: the convex region, and the Voronoi, guaranteed Voronoi (gV) and
//! dual-guaranteed Voronoi (dgV) cells of a team of robots (paper §II).
//!
//! This layer knows nothing of densities or filters.

mod cell;
mod constraint;
mod delaunay_voronoi;
mod disk;
mod envelope;
mod parry_glue;
mod partition;
mod polygon;

pub use cell::{Cell, CellKind};
pub use disk::Disk;
pub use partition::{
    Partitioner, dual_guaranteed_cell, dual_guaranteed_cells, guaranteed_cell, guaranteed_cells,
    voronoi_cell, voronoi_cells,
};
pub use polygon::ConvexPolygon;

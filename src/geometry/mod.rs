//! Plane geometry of coverage: the convex region, and the Voronoi, guaranteed Voronoi (gV) and
//! dual-guaranteed Voronoi (dgV) cells of a team of robots (paper §II).
//!
//! This layer knows nothing of densities or filters.

mod cell;
mod polygon;

pub use cell::{Cell, CellKind};
pub use polygon::ConvexPolygon;

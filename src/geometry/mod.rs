//! Plane geometry of coverage: the convex region, and the Voronoi, guaranteed Voronoi (gV) and
//! dual-guaranteed Voronoi (dgV) cells of a team of robots (paper §II).
//!
//! For robots with uncertainty disks $D_k = (c_k, r_k)$ in a convex region $\mathcal S$:
//!
//! - the Voronoi cell (eq. 1) $V_i = \lbrace q \in \mathcal S : \Vert q - p_i\Vert  \le \Vert q - p_j\Vert \ \forall j\rbrace $;
//! - the guaranteed cell (eq. 2) $gV_i = \lbrace q : \Vert q - c_j\Vert  - \Vert q - c_i\Vert  \ge r_i + r_j\ \forall j\rbrace $,
//!   the points closer to robot $i$ wherever the robots are in their disks;
//! - the dual-guaranteed cell (eq. 3) $dgV_i = \lbrace q : \Vert q - c_i\Vert  - \Vert q - c_j\Vert  \le r_i + r_j\ \forall j\rbrace $,
//!   the points that may be closer to robot $i$.
//!
//! For any true positions $p_k \in D_k$: $gV_i \subseteq V_i(p) \subseteq dgV_i$. All three
//! come from one polar lower-envelope routine with exact breakpoints, the hyperbolic arcs
//! sampled so that the computed gV lies inside the exact one and the computed dgV contains
//! the exact one (see [`Partitioner`]). Robots that cannot affect a cell are pruned exactly
//! with a nearest-first search (a bucket grid for the team, an R-tree for the Voronoi
//! fallback).
//!
//! This layer knows nothing of densities or filters.

mod cell;
mod constraint;
mod delaunay_voronoi;
mod diameter;
mod disk;
mod disk_clip;
mod envelope;
mod hull;
#[cfg(test)]
mod parry_glue;
mod partition;
mod point_grid;
mod polygon;
mod power;
mod shrink;

pub use cell::{Cell, CellKind};
pub(crate) use diameter::point_set_diameter;
pub use disk::Disk;
pub use disk_clip::clip_to_disk;
pub use partition::{
    MAX_CELL_VERTICES, Partitioner, dual_guaranteed_cell, dual_guaranteed_cells, guaranteed_cell,
    guaranteed_cells, voronoi_cell, voronoi_cells,
};
pub use polygon::ConvexPolygon;
pub use power::{power_cell, power_cells, power_cells_into};
pub use shrink::{convex_depth, shrink_convex};

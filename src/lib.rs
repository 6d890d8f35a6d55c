//! # coverage-control
//!
//! Multi-robot coverage control under localization uncertainty.
//!
//! Each robot estimates its pose with EKF-SLAM; its position uncertainty becomes a disk; the
//! region is split into guaranteed (gV) and dual-guaranteed (dgV) Voronoi cells bounded by
//! hyperbola arcs; each robot steers toward the centroid of its gV cell by momentum gradient
//! descent, with a bound (Proposition 1) on how far that centroid can be from the centroid of
//! the unknown true Voronoi cell.
//!
//! The layers, from the bottom up:
//!
//! - [`geometry`]: the convex region and the V, gV and dgV cells;
//! - [`coverage`]: densities, cell moments, centroids, coverage cost, Proposition 1;
//! - [`estimation`]: motion and sensor models, EKF-SLAM, uncertainty disks;
//! - [`control`]: momentum descent and unicycle tracking;
//! - [`planner`]: the `Planner` trait that a user drives one control period at a time.
//!
//! ```
//! use coverage_control::geometry::ConvexPolygon;
//! use nalgebra::Point2;
//!
//! let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
//! assert!(region.contains(&Point2::new(5.0, 5.0)));
//! # Ok::<(), coverage_control::Error>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod error;

pub mod control;
pub mod coverage;
pub mod estimation;
pub mod geometry;
pub mod planner;
pub mod sim;

pub use coverage::{Density, Moments, moments};
pub use error::{Error, Result};
pub use estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
pub use geometry::{Cell, CellKind, ConvexPolygon, Disk, Partitioner};

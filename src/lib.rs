//! # coverage-control
//!
//! Multi-robot coverage control under localization uncertainty: the method of Zhang et al.,
//! *Coverage Control for Multi-Robot System Under Localization Uncertainty*, with the Lloyd
//! baseline of Cortés et al. (2004) behind the same interface.
//!
// The animation is inlined as a `data:` URI so that it shows on docs.rs and in a local
// `cargo doc` alike, with no URL to resolve and no proc macro or build script to compile.
// `docs/crate-page/animation.gif.b64` is `animation.gif` beside it in base64, one line;
// tests/crate_page.rs checks that the two agree.
#![doc = concat!(
    "![eight robots of the paper's scenario spreading over a Gaussian density: guaranteed ",
    "cells filled, dual-guaranteed cells dashed, uncertainty disks around each robot]",
    "(data:image/gif;base64,",
    include_str!("../docs/crate-page/animation.gif.b64"),
    ")"
)]
//!
//! ## The problem
//!
//! Robots at positions $p_1, \dots, p_n$ in a convex region $\mathcal S$ should minimise the
//! coverage cost
//! $$\mathcal H(P, W) = \sum_i \int_{W_i} \Vert q - p_i\Vert ^2 \varphi(q)\thinspace dq,$$
//! where $\varphi \ge 0$ weighs where coverage matters and $W_i$ is robot $i$'s share. With
//! exact positions the best shares are the Voronoi cells $V_i$ and each robot should sit at
//! its cell's centroid (Lloyd's method). Here a robot only has a belief
//! $p_i \sim \mathcal N(\mu_i, \Sigma_i)$ from its own EKF-SLAM.
//!
//! ## The method, layer by layer
//!
//! 1. [`estimation`]: each robot runs [`EkfSlam`] on odometry and range-bearing landmark
//!    measurements; its belief gives an uncertainty disk $D_i = (\mu_i, r_i)$ with
//!    $r_i = \sqrt{\chi^2_2(p)\thinspace \lambda_{\max}(\Sigma_i)}$, holding the true position with
//!    probability at least $p$.
//! 2. [`geometry`]: from the disks, the guaranteed cell
//!    $gV_i = \lbrace q : \max_{x \in D_i}\Vert q - x\Vert  \le \min_{y \in D_j}\Vert q - y\Vert \ \forall j\rbrace $
//!    (surely closest to $i$) and the dual-guaranteed cell $dgV_i$ (possibly closest), so that
//!    $gV_i \subseteq V_i \subseteq dgV_i$ for any true positions in the disks. Their boundaries
//!    are hyperbola branches, sampled conservatively to a chord tolerance.
//! 3. [`coverage`]: moments of the cells under $\varphi$, the centroid $c_{gV_i}$, the expected
//!    cost $\mathcal H(b) = \sum_i \int_{gV_i}\Vert q-\mu_i\Vert ^2\varphi + \operatorname{tr}(\Sigma_i)\thinspace m_{gV_i}$,
//!    and Proposition 1:
//!    $\Vert c_{V_i} - c_{gV_i}\Vert  \le d_m(dgV_i)\thinspace (1 - m_{gV_i}/m_{dgV_i})$, a computable bound on
//!    how far the unknown true centroid can be.
//! 4. [`control`]: [`MomentumDescent`] on the gradient
//!    $2 m_{gV_i}(\mu_i - c_{gV_i})$, and a unicycle tracker producing $(v, \omega)$.
//! 5. [`planner`]: the [`Planner`] trait composes all of it; [`GuaranteedCoverage`] is the
//!    paper's method and [`Lloyd`] the baseline. You drive a planner one control period at a
//!    time with your robots' own data.
//! 6. [`sim`]: a seeded world with ground truth for experiments ([`sim::Scenario`] reads them
//!    from TOML); never needed on real robots.
//! 7. [`plot`] (feature `plot`): figures of a [`sim::History`] or of cells — cost curves,
//!    paths with confidence ellipses, V / gV / dgV panels, an animated GIF.
//!
//! Each layer is usable alone, and every fallible function returns [`Result`] with an
//! [`Error`] that names what was wrong; no caller input makes the crate panic.
//!
//! ## Example: the cells of three uncertain robots
//!
//! ```
//! use coverage_control::geometry::{ConvexPolygon, Disk, dual_guaranteed_cells, guaranteed_cells};
//! use nalgebra::Point2;
//!
//! let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
//! let disks = [
//!     Disk::new(Point2::new(2.0, 2.0), 0.3)?,
//!     Disk::new(Point2::new(7.0, 3.0), 0.5)?,
//!     Disk::new(Point2::new(5.0, 8.0), 0.2)?,
//! ];
//! let gv = guaranteed_cells(&region, &disks, 1e-3)?;
//! let dgv = dual_guaranteed_cells(&region, &disks, 1e-3)?;
//! // Guaranteed cells leave a gap between them; dual-guaranteed cells overlap.
//! let (inner, outer): (f64, f64) = (gv.iter().map(|c| c.area()).sum(), dgv.iter().map(|c| c.area()).sum());
//! assert!(inner < region.area() && outer > region.area());
//! # Ok::<(), coverage_control::Error>(())
//! ```
//!
//! ## Example: a closed loop in the simulator
//!
//! ```
//! use coverage_control::sim::Scenario;
//!
//! let scenario = Scenario { steps: 60, ..Scenario::paper() };
//! let ours = scenario.run_guaranteed()?;
//! let lloyd = scenario.run_lloyd()?;
//! println!("final cost: proposed {:.2}, Lloyd {:.2}", ours.final_cost(), lloyd.final_cost());
//! assert!(ours.final_cost() < ours.steps[0].true_cost);
//! # Ok::<(), coverage_control::Error>(())
//! ```
//!
//! ## Features
//!
//! Every feature is additive: turning one on adds items and never changes what other code
//! must satisfy. In particular a planner's density must be `Sync` in every configuration
//! ([`planner::MaybeSync`]), not only with `parallel`.
//!
//! - `scenario` (default): [`sim::Scenario`] files in TOML (serde + toml).
//! - `plot` (default): [`plot`], figures of a [`sim::History`] or of cells as SVG, and an
//!   animated GIF (plotters + gif).
//! - `parallel`: per-robot work of a planner step spread over threads (rayon); results are
//!   the same as on one thread.
//! - `serde`: `Serialize` and `Deserialize` on the public data types (below), the compact
//!   binary encoding of [`planner::DiskMessage`] (postcard), and a recorded run as JSON
//!   (`sim::History::to_json` and `from_json`, named without links so that the docs also
//!   build without the feature).
//! - `zenoh`: [`transport`]'s Zenoh implementation, robots exchanging disks over Zenoh
//!   (implies `serde`).
//!
//! ### What `serde` covers
//!
//! - geometry: [`Disk`], [`ConvexPolygon`], [`Cell`], [`CellKind`];
//! - densities and moments: [`coverage::Uniform`], [`coverage::Gaussian`],
//!   [`coverage::GaussianMixture`], [`coverage::GridDensity`], [`Moments`];
//! - estimation: [`Observation`], [`Unicycle`], [`RangeBearing`] and their mode enums,
//!   [`SlamOptions`], [`estimation::Linearization`], [`estimation::AssociationMode`], the
//!   update reports ([`estimation::UpdateReport`], [`estimation::Association`],
//!   [`estimation::Rejection`], [`estimation::Advance`]) and the noise fits'
//!   inputs, options and results;
//! - control: [`control::MomentumGains`], [`control::TrackerLimits`], [`MomentumDescent`]
//!   (gains and running step), [`UnicycleTracker`];
//! - planner: every options struct ([`planner::GuaranteedCoverageOptions`],
//!   [`planner::LloydOptions`], [`planner::AgentOptions`]), [`StepInput`],
//!   [`planner::RobotInput`], [`StepOutput`], [`planner::RobotCommand`],
//!   [`planner::RobotReport`], [`planner::AgentOutput`], [`planner::AgentReport`],
//!   [`planner::NeighbourStatus`], [`planner::DiskMessage`];
//! - sim and transport: [`sim::History`], [`sim::StepRecord`], [`transport::BusOptions`],
//!   `transport::zenoh::ZenohEndpoints` (with `zenoh`).
//!
//! A type with an invariant is written in a plain form (a polygon as its vertices, a Gaussian
//! as mean, covariance and peak, a model as its noise and settings) and read back through
//! its own validating constructor, so bad data is a deserialization error, never an invalid
//! value: a non-convex or degenerate polygon, a negative or NaN radius, a covariance that is
//! not symmetric positive definite, a cell that is not star-shaped about its kernel, moments
//! with a negative mass. These plain forms refuse unknown fields. Types whose fields are all
//! public (the options structs, [`planner::DiskMessage`], the step inputs) are read as
//! written, since any value of them can be built in code anyway; they are validated where
//! they are used (`new`, `set_options`, `step`; an agent counts an invalid message and
//! ignores it). A Gaussian is rebuilt from
//! its covariance, so its Cholesky factor may differ in the last bits after a round trip;
//! every other type comes back bit for bit (JSON included). JSON has no infinity: the fields
//! that may be unbounded (`MomentumGains::max_step`, `RangeBearing`'s maximum range,
//! `SlamOptions::max_measurement_lag`) are written as `"inf"` in human-readable formats.
//!
//! Left out on purpose: the planners and the filter ([`GuaranteedCoverage`], [`Lloyd`],
//! [`planner::Agent`], [`EkfSlam`], [`planner::Localization`], which holds one, and
//! [`estimation::InnovationMonitor`]): they are running state over a generic density or
//! model with scratch space and internal bookkeeping, not data, and a faithful copy would
//! freeze their internals into a format (rebuild them from serialized options, models and
//! regions instead); [`coverage::FnDensity`], which holds a closure; [`Partitioner`]
//! (scratch buffers only); [`sim::World`] (its random generator's state is not portable);
//! the borrowed views [`planner::AgentInput`] and [`planner::LocalizationInput`] (serialize
//! the owned parts, the observations and messages); the transports (live connections); and
//! [`Error`].
//!
//! ## Running on a real team
//!
//! One [`planner::Agent`] per robot, each with its own localisation, exchanging
//! [`planner::DiskMessage`]s through a [`transport::Transport`]; a late or silent neighbour's
//! disk is grown by its speed bound, so the cells keep their guarantee (docs/robots.md).
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// docs.rs builds with `--cfg docsrs` on nightly: feature-gated items then carry their badge.
#![cfg_attr(docsrs, feature(doc_cfg))]

mod angle;
mod error;
#[cfg(feature = "serde")]
mod serde_float;

pub mod control;
pub mod coverage;
pub mod estimation;
pub mod geometry;
pub mod planner;
#[cfg(feature = "plot")]
#[cfg_attr(docsrs, doc(cfg(feature = "plot")))]
pub mod plot;
pub mod sim;
pub mod transport;

pub use angle::wrap_angle;
pub use control::{MomentumDescent, UnicycleTracker};
pub use coverage::{Density, Moments, moments};
pub use error::{Error, Result};
pub use estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
pub use geometry::{Cell, CellKind, ConvexPolygon, Disk, Partitioner};
/// The linear-algebra crate of the whole public API, re-exported so that users need not match
/// its version: `use coverage_control::nalgebra::{Point2, Vector2};`.
pub use nalgebra;
pub use planner::{GuaranteedCoverage, Lloyd, Planner, RobotInput, StepInput, StepOutput};

// Compile and run the code samples of the README and the guide with the doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

#[cfg(doctest)]
#[doc = include_str!("../docs/guide.md")]
struct GuideDoctests;

//! Coverage quantities over cells: densities, moments, centroids, the coverage cost and the
//! Proposition 1 centroid-error bound (paper §II-B, §III, §IV-B).
//!
//! - [`Density`] is a non-negative weight φ; [`Uniform`], [`Gaussian`], [`GaussianMixture`],
//!   [`GridDensity`] and [`FnDensity`] (a closure) implement it.
//! - [`moments`] integrates mass, first and second moments ([`Moments`]) over any
//!   [`StarShaped`] region: a [`Cell`](crate::Cell) of any kind (fanned from its kernel) or a
//!   [`ConvexPolygon`](crate::ConvexPolygon).
//! - [`coverage_cost`], [`expected_cost`] and [`expected_cost_gradient`] evaluate the paper's
//!   objectives; [`expected_cell_cost`] and [`expected_cost_gradient_from_moments`] do the same
//!   from moments computed once.
//! - [`centroid_error_bound`] is Proposition 1.
//!
//! # How the integration error is controlled
//! A region is fanned into triangles (centre, vₖ, vₖ₊₁) and the density integrates each one
//! through [`Density::triangle_moments`] with the same relative tolerance ε
//! ([`DEFAULT_REL_TOL`] = 1e-10 unless [`moments_with_tolerance`] says otherwise). Each
//! triangle's estimated error is at most ε times the integral of the absolute value of the
//! integrand (for the mass: ε × mass; for the first and second moments, taken about a point of
//! the triangle, at least ε × mass × L or L², L the triangle's size). These bounds are relative
//! to non-negative quantities, so they add up over the fan: the cell's mass is within about
//! ε·m, its centroid within about ε·L, its central second moment within about ε·m·L².
//!
//! - [`Uniform`]: closed form, exact to rounding; ε is not used.
//! - [`Gaussian`] (and each component of a [`GaussianMixture`]): whitening maps the triangle to
//!   one where the weight is $e^{-|z|^2/2}$; one coordinate is integrated in closed form (erf),
//!   the other by adaptive Gauss–Kronrod (7/15) until |Kronrod − Gauss| ≤ ε on every moment.
//!   A small cell (whitened, $|o|\rho + \rho^2/2 \le 1$ about its bounding box's centre o,
//!   ρ its radius) is integrated along the rays of a fan from o: along a ray the weight is
//!   $e^{-ar-br^2}$, whose power series in r has a three-term recursion, so the inner
//!   integrals need no exponential and the Gauss rule along each edge is exact for the
//!   truncated series; the truncation is bounded by a majorant series. Larger cells are tried
//!   in one pass over their edges (Green's theorem, the 5- or 7-point Gauss rule with one
//!   exponential per node; up to whitened radius 1 a cancellation-free recursion over the
//!   powers of the offset from the cell's centre). The rule's error there is bounded
//!   rigorously, on a Bernstein ellipse around each edge (the integrands are entire). Every
//!   route's result is kept only if its propagated bound (rule, truncation and rounding)
//!   meets the guarantee above with a margin of 4; otherwise an adaptive rule, and last the
//!   fan.
//!   [`mass`] certifies the mass alone, which on small cells costs a third of all moments.
//! - [`GridDensity`]: exact to rounding (clipped against the grid cells, integrated by a rule
//!   exact for the bilinear integrand).
//! - Any other density ([`FnDensity`], or a type that keeps the default hook): global adaptive
//!   cubature on the triangle, a collapsed tensor Kronrod rule with the embedded Gauss rule as
//!   error estimate, splitting the worst sub-triangle in four until the summed estimates meet
//!   ε. A feature that no sample point of the first rule sees can be missed, as with any
//!   sampling method; a negative or non-finite value fails with
//!   [`Error::InvalidDensity`](crate::Error::InvalidDensity).
//!
//! Where the error is estimated rather than bounded, by |Kronrod − Gauss|, the estimate is
//! that of the weaker rule, so the returned (Kronrod) values are in practice far more accurate
//! than ε. A tolerance that cannot be
//! reached within the subdivision budget fails with
//! [`Error::NoConvergence`](crate::Error::NoConvergence) rather than returning a worse value.
//! The hot paths (uniform, Gaussian, grid) allocate nothing; the generic cubature reuses a
//! per-thread buffer.

// `!(x > 0.0)` deliberately counts NaN as not positive; small fixed-size arrays of moment
// components are updated in parallel by index.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod bound;
mod cost;
mod cubature;
mod density;
mod fn_density;
mod gauss_bound;
mod gaussian;
mod gaussian_boundary;
mod gaussian_recursion;
mod gaussian_series;
mod grid;
mod integrate;
mod mixture;
mod moments;
mod quadrature;
mod region;
mod uniform;

pub use bound::{
    centroid_error_bound, centroid_error_bound_from_masses, centroid_error_bound_from_moments,
};
pub use cost::{
    coverage_cost, expected_cell_cost, expected_cost, expected_cost_gradient,
    expected_cost_gradient_from_moments,
};
pub use density::{Density, Triangle};
pub use fn_density::{FnDensity, from_fn};
pub use gaussian::Gaussian;
pub use grid::GridDensity;
pub use integrate::{DEFAULT_REL_TOL, mass, mass_with_tolerance, moments, moments_with_tolerance};
pub use mixture::GaussianMixture;
pub use moments::Moments;
pub use region::StarShaped;
pub use uniform::Uniform;

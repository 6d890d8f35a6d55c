//! Coverage quantities over cells: densities, moments, centroids, the coverage cost and the
//! Proposition 1 centroid-error bound (paper §II-B, §III, §IV-B).
//!
//! Not yet implemented: see the project's issue on the `coverage` layer.

//! Control laws: momentum gradient descent toward a cell centroid and unicycle tracking
//! (paper §I, §IV-B).
//!
//! Not yet implemented: see the project's issue on the `control` layer.

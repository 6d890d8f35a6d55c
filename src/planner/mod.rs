//! The [`Planner`] abstraction that composes estimation, geometry, coverage and control into
//! one step per control period.
//!
//! Not yet implemented: see the project's issue on the `planner` layer.

//! Self-localization: motion and observation models with Jacobians, EKF-SLAM with landmark
//! augmentation and data association, and the uncertainty disk of a pose belief (paper §IV-A).
//!
//! Not yet implemented: see the project's issue on the `estimation` layer.

//! Self-localization: motion and observation models with Jacobians, EKF-SLAM with landmark
//! augmentation and data association, and the uncertainty disk of a pose belief (paper §IV-A).
//!
//! - [`MotionModel`] / [`Unicycle`]: $x' = f(x, u, \Delta t)$ for $u = (v, \omega)$, exact arc
//!   (half-angle form) or Euler, with Jacobians and control noise $Q$.
//! - [`ObservationModel`] / [`RangeBearing`]: $z = (r, \varphi)$ of a point landmark, bearing
//!   relative to the heading, with Jacobians, the inverse $l = g(x, z)$, noise $R$, maximum
//!   range and field of view.
//! - [`EkfSlam`]: predict in $O(M)$, sequential sparse updates in $O(n^2)$ each, landmark
//!   augmentation, known-id or nearest-neighbour association with a $\chi^2$ gate
//!   ([`SlamOptions`], [`UpdateReport`]).
//! - [`uncertainty_radius`]: $r = \sqrt{\chi^2_2(p)\,\lambda_{\max}(P_{xy})}$; [`pose_nees`]
//!   and [`position_nees`] for consistency checks.
//!
//! Conventions: SI units, angles in radians wrapped to $(-\pi, \pi]$ by [`wrap_angle`], a pose
//! is `Vector3` $(x, y, \theta)$. This layer knows nothing of cells or densities.

mod association;
mod checks;
mod disk;
mod ekf_slam;
mod motion;
mod nees;
mod noise;
mod observation;
mod options;
#[cfg(test)]
mod test_support;

pub use crate::angle::wrap_angle;
pub use association::{Association, AssociationMode, UpdateReport};
pub use disk::{chi_squared_2_quantile, uncertainty_radius};
pub use ekf_slam::EkfSlam;
pub use motion::{MotionModel, Unicycle, UnicycleMode};
pub use nees::{pose_error, pose_nees, position_nees};
pub use observation::{Observation, ObservationModel, RangeBearing};
pub use options::SlamOptions;

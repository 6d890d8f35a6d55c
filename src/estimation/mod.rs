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
//! - [`uncertainty_radius`]: $r = \sqrt{\chi^2_2(p)\thinspace \lambda_{\max}(P_{xy})}$; [`pose_nees`]
//!   and [`position_nees`] for consistency checks.
//!
//! - Real logs: stamped calls ([`EkfSlam::set_control`], [`EkfSlam::predict_to`],
//!   [`EkfSlam::update_at`]) hold each control until the next stamp, take repeated and
//!   out-of-order stamps ([`Advance`]), and report every observation's fate, one bad
//!   observation never costing the rest ([`Association::Rejected`], [`Association::Ignored`],
//!   [`EkfSlam::ignore_ids`]).
//! - Models for real sensors: per-second, speed-dependent control noise
//!   ([`Unicycle::per_second`], [`Unicycle::with_speed_noise`]), range-proportional noise and a
//!   mounting offset ([`RangeBearing::with_range_proportional_noise`],
//!   [`RangeBearing::with_mount`]), first-estimates Jacobians ([`Linearization`]), and their
//!   fits from ground truth ([`fit_unicycle_noise`], [`fit_range_bearing_noise`]).
//! - [`InnovationMonitor`]: calibrates the disk online from the filter's own innovations
//!   ([`EkfSlam::calibrated_uncertainty_radius`]).
//!
//! # What the disk's guarantee rests on
//!
//! The disk holds the true position with probability $p$ only if the belief is *consistent*:
//! the true error is no larger than the covariance says. On simulated data the default models
//! are exactly right and it is. On a real robot it holds as far as:
//! 1. the noise models fit the robot: fit them on ground truth ([`fit_unicycle_noise`],
//!    [`fit_range_bearing_noise`]) with per-second noise for irregular stamps, and with the
//!    inflation of [`RangeBearingNoiseFit::sensor`] for errors correlated between sightings
//!    (the largest single effect on real cameras);
//! 2. outliers are kept out: [`SlamOptions::gate_known_ids`] rejects them one at a time;
//! 3. what is left over is caught online: [`EkfSlam::calibrated_uncertainty_radius`] grows
//!    the disk by what the innovations show (never shrinks it);
//! 4. in SLAM, the map frame: a map built in a drifted frame makes the pose consistent with the
//!    map but not with the world. The filter cannot see that; first-estimates Jacobians
//!    ([`Linearization::FirstEstimates`]) keep its heading uncertainty honest, at the price of
//!    a worse estimate when the first landmark estimates are poor.
//!
//! docs/results.md ("Real data") measures each of these on the UTIAS MRCLAM dataset.
//!
//! Conventions: SI units, angles in radians wrapped to $(-\pi, \pi]$ by [`wrap_angle`], a pose
//! is `Vector3` $(x, y, \theta)$. This layer knows nothing of cells or densities.

mod association;
mod calibration;
mod checks;
mod disk;
mod ekf_slam;
mod motion;
mod nees;
mod noise;
mod noise_fit;
mod observation;
mod options;
#[cfg(test)]
mod test_support;

pub use crate::angle::wrap_angle;
pub use association::{Advance, Association, AssociationMode, Rejection, UpdateReport};
pub use calibration::InnovationMonitor;
pub use disk::{chi_squared_2_quantile, uncertainty_radius};
pub use ekf_slam::EkfSlam;
pub(crate) use ekf_slam::Snapshot;
pub use motion::{MotionModel, NoiseTimeBase, Unicycle, UnicycleMode};
pub use nees::{pose_error, pose_nees, position_nees};
pub use noise_fit::{
    MotionWindow, RangeBearingFitOptions, RangeBearingNoiseFit, RangeBearingSample,
    UnicycleNoiseFit, fit_range_bearing_noise, fit_unicycle_noise,
};
pub use observation::{Observation, ObservationModel, RangeBearing};
pub use options::{Linearization, SlamOptions};

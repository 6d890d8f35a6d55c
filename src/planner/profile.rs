//! One robot's own models and limits, for teams whose robots differ.

use crate::control::{TrackerLimits, UnicycleTracker};
use crate::error::Result;
use crate::estimation::{RangeBearing, Unicycle};

/// What a planner needs to know about one robot that may differ from its teammates: how
/// its motion is disturbed, what it senses, and how fast it may drive and turn.
///
/// A planner's own models (the `motion`, `sensor` and tracker limits it was built with) are
/// the profile of every robot added with [`Planner::add_robot`](super::Planner::add_robot);
/// [`Planner::add_robot_with_profile`](super::Planner::add_robot_with_profile) gives one
/// robot its own. The robot's filter predicts with `motion` (its control noise $Q$), fuses
/// with `sensor` (none: it never fuses, whatever its input carries, and its uncertainty grows
/// by $Q$ alone), and its command is tracked within `tracker`.
///
/// ```
/// use coverage_control::control::TrackerLimits;
/// use coverage_control::coverage::Uniform;
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::{Lloyd, LloydOptions, Planner, RobotProfile};
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0))?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
/// let mut lloyd = Lloyd::new(region, Uniform::new(), motion.clone(), sensor, LloydOptions::default())?;
/// // A slow robot with five times the odometry noise and no landmark sensor.
/// let blind = RobotProfile {
///     motion: Unicycle::new(Matrix2::identity() * 25e-4)?,
///     sensor: None,
///     tracker: TrackerLimits { max_speed: 0.2, ..TrackerLimits::default() },
/// };
/// lloyd.add_robot_with_profile(3, Vector3::new(1.0, 1.0, 0.0), Matrix3::zeros(), &blind)?;
/// assert_eq!(lloyd.robot_ids(), vec![3]);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RobotProfile {
    /// The robot's motion model: its control noise $Q$ drives its filter's prediction.
    pub motion: Unicycle,
    /// Its landmark sensor, or `None` for a robot that does not sense landmarks.
    pub sensor: Option<RangeBearing>,
    /// Its speed and turn-rate limits (and tracker gain).
    pub tracker: TrackerLimits,
}

impl RobotProfile {
    /// The profile's tracker, its limits validated (speed, turn rate and gain finite and
    /// positive, dead band finite and non-negative).
    pub fn unicycle_tracker(&self) -> Result<UnicycleTracker> {
        UnicycleTracker::new(self.tracker)
    }
}

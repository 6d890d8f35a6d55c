//! One simulated robot's physical make-up: how its motion is disturbed, what it senses, how
//! big it is.

use crate::error::{Result, ensure_non_negative};
use crate::estimation::{RangeBearing, Unicycle};

/// A simulated robot's true models: its motion noise, its sensor (or none) and its body
/// radius.
///
/// The [`World`](super::World) moves the robot with control noise drawn from
/// `motion`'s $Q$, senses with `sensor` (`None`: the robot never observes a landmark) and
/// counts it as colliding with robot $j$ when their true positions are closer than
/// $\rho_i + \rho_j$ ([`count_contacts`](super::count_contacts)).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotBody {
    /// The true motion: the command plus noise drawn from this model's control noise.
    pub motion: Unicycle,
    /// The landmark sensor, or `None`.
    pub sensor: Option<RangeBearing>,
    /// Radius $\rho$ of the robot's footprint, m (finite, ≥ 0). Zero: a point robot, which
    /// only collides with one at exactly the same position.
    pub body_radius: f64,
}

impl RobotBody {
    /// A point robot (body radius 0) with the given motion and sensor.
    pub fn point(motion: Unicycle, sensor: Option<RangeBearing>) -> Self {
        Self {
            motion,
            sensor,
            body_radius: 0.0,
        }
    }

    /// Checks the body radius (finite, non-negative).
    pub fn validate(&self) -> Result<()> {
        ensure_non_negative("body_radius", self.body_radius)?;
        Ok(())
    }
}

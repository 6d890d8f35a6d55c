//! Turning a desired planar velocity into unicycle commands (v, ω).

use nalgebra::{Vector2, Vector3};

use crate::angle::wrap_angle;
use crate::error::{Result, ensure_finite, ensure_non_negative, ensure_positive};

/// Limits and gain of [`UnicycleTracker`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrackerLimits {
    /// Largest forward speed |v| (m/s). Default 1.0, a small ground robot.
    pub max_speed: f64,
    /// Largest turn rate |ω| (rad/s). Default 2.0: a full turn-around in about 1.6 s.
    pub max_turn_rate: f64,
    /// Proportional gain on the heading error (1/s). Default 2.0: the heading error decays
    /// with time constant 0.5 s, a few control periods at the usual 10 Hz.
    pub heading_gain: f64,
    /// Whether the robot may drive backwards when the target lies behind it. Default false:
    /// forward-only robots turn on the spot instead.
    pub allow_reverse: bool,
    /// Desired speeds below this (m/s) give (0, 0). Default 0.01, 1 % of the default speed
    /// limit: a robot that has reached its centroid gets steps of a few millimetres whose
    /// direction is noise, and without a dead band it would spin on the spot chasing them.
    pub dead_band: f64,
}

impl Default for TrackerLimits {
    fn default() -> Self {
        Self {
            max_speed: 1.0,
            max_turn_rate: 2.0,
            heading_gain: 2.0,
            allow_reverse: false,
            dead_band: 0.01,
        }
    }
}

/// A heading-error controller for a unicycle tracking a desired world-frame velocity $u$.
///
/// With heading error $e = \operatorname{wrap}(\operatorname{atan2}(u_y, u_x) - \theta)$,
/// $$v = \operatorname{sat}_{v_{max}}(|u| \cos e),\qquad
///   \omega = \operatorname{sat}_{\omega_{max}}(k\thinspace  e),$$
/// so the robot drives at the speed of $u$ projected on its heading and turns toward $u$; a
/// forward-only robot gets $v = 0$ while the target lies behind it. With `allow_reverse` a
/// target behind is tracked backwards (the error is taken to the reversed heading).
///
/// ```
/// use coverage_control::control::{TrackerLimits, UnicycleTracker};
/// use nalgebra::{Vector2, Vector3};
///
/// let tracker = UnicycleTracker::new(TrackerLimits::default())?;
/// // Heading along +x, asked to go along +x at 0.5 m/s: drive straight.
/// let (v, w) = tracker.command(&Vector3::new(0.0, 0.0, 0.0), &Vector2::new(0.5, 0.0))?;
/// assert!((v - 0.5).abs() < 1e-12 && w.abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "TrackerLimits", into = "TrackerLimits")
)]
pub struct UnicycleTracker {
    limits: TrackerLimits,
}

impl UnicycleTracker {
    /// A tracker with validated limits (speed, turn rate and gain finite and > 0, dead band
    /// finite and ≥ 0).
    pub fn new(limits: TrackerLimits) -> Result<Self> {
        ensure_positive("max_speed", limits.max_speed)?;
        ensure_positive("max_turn_rate", limits.max_turn_rate)?;
        ensure_positive("heading_gain", limits.heading_gain)?;
        ensure_non_negative("dead_band", limits.dead_band)?;
        Ok(Self { limits })
    }

    /// The limits.
    pub fn limits(&self) -> &TrackerLimits {
        &self.limits
    }

    /// The command (v, ω) for a robot at `pose` = (x, y, θ) asked to move at `velocity`.
    ///
    /// A desired speed below the dead band gives (0, 0). Non-finite input is an
    /// [`crate::Error::NonFinite`].
    pub fn command(&self, pose: &Vector3<f64>, velocity: &Vector2<f64>) -> Result<(f64, f64)> {
        ensure_finite("pose heading", pose.z)?;
        ensure_finite("velocity x", velocity.x)?;
        ensure_finite("velocity y", velocity.y)?;
        let speed = velocity.norm();
        if speed == 0.0 || speed < self.limits.dead_band {
            return Ok((0.0, 0.0));
        }
        let mut error = wrap_angle(velocity.y.atan2(velocity.x) - pose.z);
        let mut sign = 1.0;
        if self.limits.allow_reverse && error.abs() > std::f64::consts::FRAC_PI_2 {
            error = wrap_angle(error + std::f64::consts::PI);
            sign = -1.0;
        }
        let forward = (speed * error.cos()).max(0.0).min(self.limits.max_speed);
        let omega = (self.limits.heading_gain * error)
            .clamp(-self.limits.max_turn_rate, self.limits.max_turn_rate);
        Ok((sign * forward, omega))
    }
}

/// A tracker is written as its limits and read back through [`UnicycleTracker::new`].
#[cfg(feature = "serde")]
impl From<UnicycleTracker> for TrackerLimits {
    fn from(t: UnicycleTracker) -> Self {
        t.limits
    }
}

#[cfg(feature = "serde")]
impl TryFrom<TrackerLimits> for UnicycleTracker {
    type Error = crate::Error;

    fn try_from(limits: TrackerLimits) -> Result<Self> {
        Self::new(limits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn turns_toward_target_and_respects_limits() {
        let t = UnicycleTracker::new(TrackerLimits::default()).unwrap();
        let pose = Vector3::new(0.0, 0.0, 0.0);
        // Target to the left: turn left, drive at the projected speed.
        let (v, w) = t.command(&pose, &Vector2::new(1.0, 1.0)).unwrap();
        assert!((v - 1.0).abs() < 1e-12, "{v}"); // √2 cos 45° = 1, at the limit
        assert!((w - 2.0 * PI / 4.0).abs() < 1e-12, "{w}"); // k e = 2 · π/4, within the limit
        // Far too fast: saturated.
        let (v, _) = t.command(&pose, &Vector2::new(10.0, 0.0)).unwrap();
        assert_eq!(v, 1.0);
        // Behind: a forward-only robot turns in place.
        let (v, w) = t.command(&pose, &Vector2::new(-1.0, 0.1)).unwrap();
        assert_eq!(v, 0.0);
        assert_eq!(w, 2.0); // error ≈ π − 0.1, so k e saturates at +2
        // With reverse allowed it backs up instead.
        let r = UnicycleTracker::new(TrackerLimits {
            allow_reverse: true,
            ..Default::default()
        })
        .unwrap();
        let (v, w) = r.command(&pose, &Vector2::new(-0.5, 0.0)).unwrap();
        assert!((v + 0.5).abs() < 1e-12 && w.abs() < 1e-12);
        assert_eq!(t.command(&pose, &Vector2::zeros()).unwrap(), (0.0, 0.0));
        // A creeping target behind the robot: no spinning on the spot.
        assert_eq!(
            t.command(&pose, &Vector2::new(-0.005, 0.001)).unwrap(),
            (0.0, 0.0)
        );
        let no_band = UnicycleTracker::new(TrackerLimits {
            dead_band: 0.0,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(
            no_band
                .command(&pose, &Vector2::new(-0.005, 0.001))
                .unwrap()
                .1,
            2.0
        );
        assert!(t.command(&pose, &Vector2::new(f64::NAN, 0.0)).is_err());
        assert!(
            UnicycleTracker::new(TrackerLimits {
                max_speed: -1.0,
                ..Default::default()
            })
            .is_err()
        );
    }
}

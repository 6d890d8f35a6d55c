//! From a robot's gradient to its command: the part both planners share.

use nalgebra::Vector2;

use super::step::RobotCommand;
use super::team::Member;
use crate::control::UnicycleTracker;
use crate::error::Result;

/// One momentum step on `gradient` (clipped to the speed limit over `dt`; taken as zero when
/// shorter than `arrival`), tracked by the unicycle controller from the robot's estimated
/// heading.
pub(crate) fn steer(
    member: &mut Member,
    tracker: &UnicycleTracker,
    gradient: &Vector2<f64>,
    arrival: f64,
    dt: f64,
) -> Result<RobotCommand> {
    let limit = tracker.limits().max_speed * dt;
    let g = if gradient.norm() < arrival {
        Vector2::zeros()
    } else {
        *gradient
    };
    let w = member.descent.step_within(&g, limit)?;
    let velocity = w / dt;
    let (linear, angular) = tracker.command(&member.slam.pose(), &velocity)?;
    Ok(RobotCommand {
        id: member.id,
        linear,
        angular,
        velocity,
    })
}

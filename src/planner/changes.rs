//! What the planners share for changes between steps: checking a new density, and new
//! filter and descent settings applied to a running team.

use super::team::Team;
use crate::control::{MomentumGains, TrackerLimits, UnicycleTracker};
use crate::coverage::{Density, moments_with_tolerance};
use crate::error::{Error, Result};
use crate::estimation::SlamOptions;
use crate::geometry::ConvexPolygon;

/// Checks that `density` can be planned with over `region`: its moments over the whole
/// region exist (every sample finite and ≥ 0) and its mass there is finite.
pub(crate) fn check_density<D: Density + ?Sized>(
    region: &ConvexPolygon,
    density: &D,
    rel_tol: f64,
) -> Result<()> {
    let m = moments_with_tolerance(region, density, rel_tol)?;
    if !m.mass().is_finite() {
        return Err(Error::InvalidParameter {
            name: "density".into(),
            reason: format!("its mass over the region is {}", m.mass()),
        });
    }
    Ok(())
}

impl Team {
    /// Gives every member's filter `slam` and every member's descent `gains`, keeping the
    /// beliefs, maps and momenta. Both are checked before anything changes.
    pub(crate) fn set_options(&mut self, slam: SlamOptions, gains: MomentumGains) -> Result<()> {
        slam.thresholds()?;
        gains.validate()?;
        for m in &mut self.members {
            // Both checked above: neither can fail, so no member is left half-updated.
            m.slam.set_options(slam)?;
            m.descent.set_gains(gains)?;
        }
        Ok(())
    }

    /// Gives `tracker` to every member whose limits are `previous` (the planner's team-wide
    /// limits until now); members added with limits of their own
    /// ([`RobotProfile`](super::RobotProfile)) keep theirs.
    pub(crate) fn set_team_tracker(&mut self, previous: &TrackerLimits, tracker: &UnicycleTracker) {
        for m in &mut self.members {
            if m.tracker.limits() == previous {
                m.tracker = *tracker;
            }
        }
    }
}

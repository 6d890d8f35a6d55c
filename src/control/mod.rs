//! Control laws (paper §IV-B, the outer layer): momentum gradient descent toward a cell
//! centroid, and a unicycle tracker that turns the desired velocity into (v, ω).
//!
//! Each robot owns one [`MomentumDescent`]: given the gradient of its objective it returns the
//! step to take this period. [`UnicycleTracker`] then converts a desired world-frame velocity
//! into forward speed and turn rate within the robot's limits.

mod momentum;
mod unicycle_tracker;

pub use momentum::{MomentumDescent, MomentumGains};
pub use unicycle_tracker::{TrackerLimits, UnicycleTracker};

//! How robots exchange their [`DiskMessage`]s: the [`Transport`] trait, an in-memory
//! [`MemoryBus`] for tests and simulation, and, with the `zenoh` feature,
//! `transport::zenoh::ZenohTransport` over a real pub/sub engine.
//!
//! Each robot publishes its own disk once per control period and, before planning, collects
//! what its neighbours published. A transport promises little: messages may arrive late, out
//! of order, twice, or not at all. The receiver keeps the newest message per robot by
//! [`sequence`](DiskMessage::sequence) and grows stale disks with
//! [`DiskMessage::grown_radius`]; a robot that left is reported by
//! [`departed`](Transport::departed) (a liveliness signal) so that its disk can be dropped.
//!
//! ```
//! use coverage_control::planner::DiskMessage;
//! use coverage_control::transport::{BusOptions, MemoryBus, Transport};
//! use nalgebra::{Matrix2, Point2};
//!
//! let bus = MemoryBus::new(BusOptions { delay: 0.05, loss: 0.0, seed: 1 })?;
//! let mut a = bus.endpoint(0)?;
//! let mut b = bus.endpoint(1)?;
//! let disk = DiskMessage {
//!     robot: 0,
//!     sequence: 1,
//!     stamp: 0.0,
//!     center: Point2::new(1.0, 2.0),
//!     radius: 0.3,
//!     confidence: 0.99,
//!     position_covariance: Matrix2::identity() * 0.01,
//!     max_speed: 0.5,
//! };
//! a.publish(&disk)?;
//! let mut inbox = Vec::new();
//! b.receive(&mut inbox)?;
//! assert!(inbox.is_empty()); // still in flight
//! bus.set_time(0.05)?;
//! b.receive(&mut inbox)?;
//! assert_eq!(inbox, [disk]);
//! # Ok::<(), coverage_control::Error>(())
//! ```
//!
//! ## Features
//!
//! - `serde`: serde derives on [`DiskMessage`] and its binary encoding
//!   (`DiskMessage::to_bytes`, `DiskMessage::from_bytes`).
//! - `zenoh` (implies `serde`): the `transport::zenoh` module, Zenoh sessions in peer mode
//!   over TCP.

mod memory;
#[cfg(feature = "zenoh")]
#[cfg_attr(docsrs, doc(cfg(feature = "zenoh")))]
pub mod zenoh;

pub use memory::{BusOptions, MemoryBus, MemoryEndpoint};

use crate::error::Result;
use crate::planner::{DiskMessage, RobotId};

/// One robot's connection to its team: publish its own disk, collect the neighbours'.
///
/// Calls never block for long: [`receive`](Transport::receive) and
/// [`departed`](Transport::departed) return what has arrived so far.
pub trait Transport {
    /// Publishes this robot's message to every other robot of the team.
    ///
    /// # Errors
    /// [`Error::InvalidMessage`](crate::Error::InvalidMessage) if the message fails
    /// [`DiskMessage::validate`] or is not from this robot;
    /// [`Error::Transport`](crate::Error::Transport) if the transport cannot send.
    fn publish(&mut self, message: &DiskMessage) -> Result<()>;

    /// Appends to `out` the neighbours' messages received since the last call, never this
    /// robot's own. They come in any order and may hold duplicates or stale ones: the receiver
    /// keeps the newest per robot by [`sequence`](DiskMessage::sequence). Every message
    /// appended is valid ([`DiskMessage::validate`]).
    ///
    /// # Errors
    /// [`Error::Transport`](crate::Error::Transport) if the transport is no longer usable.
    fn receive(&mut self, out: &mut Vec<DiskMessage>) -> Result<()>;

    /// Appends to `out` the robots known to have left since the last call (their session
    /// closed, or they were lost). A robot may be reported more than once if it comes back and
    /// leaves again.
    ///
    /// # Errors
    /// [`Error::Transport`](crate::Error::Transport) if the transport is no longer usable.
    fn departed(&mut self, out: &mut Vec<RobotId>) -> Result<()>;
}

/// The checks [`Transport::publish`] implementations make: a valid message from `robot`.
pub(crate) fn check_outgoing(robot: RobotId, message: &DiskMessage) -> Result<()> {
    message.validate()?;
    if message.robot != robot {
        return Err(crate::Error::InvalidMessage {
            robot: message.robot,
            field: "robot".into(),
            reason: format!("is not this endpoint's robot {robot}"),
        });
    }
    Ok(())
}

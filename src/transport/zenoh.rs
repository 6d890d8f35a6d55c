//! [`DiskMessage`]s over [Zenoh](https://zenoh.io) pub/sub: one session per robot, in peer
//! mode, over TCP (the `zenoh` feature).
//!
//! Keys, for a team `T` and a robot `R` (its decimal id):
//!
//! | key | what |
//! |---|---|
//! | `coverage/T/R/disk` | robot R's messages, [`DiskMessage::to_bytes`] |
//! | `coverage/T/R/alive` | robot R's liveliness token: it vanishes when R's session closes or is lost |
//!
//! The session is configured in code, not from a file: peer mode, multicast scouting off (so
//! nothing leaves the endpoints you give), gossip on (peers learn of each other's non-loopback
//! addresses through their neighbours), and explicit `listen` and `connect` endpoints such as
//! `tcp/192.168.1.20:7447`. On one machine's loopback, where gossip does not help, give each
//! robot the full list of the others. Connections to peers that are not up yet are retried in
//! the background, so robots may start in any order. Multi-hop routing needs a Zenoh router
//! (`connect` to it); peers talk only to the peers they are linked with.
//!
//! ```no_run
//! use coverage_control::planner::DiskMessage;
//! use coverage_control::transport::Transport;
//! use coverage_control::transport::zenoh::{ZenohEndpoints, ZenohTransport};
//! use nalgebra::{Matrix2, Point2};
//!
//! let endpoints = ZenohEndpoints {
//!     listen: vec!["tcp/0.0.0.0:7447".into()],
//!     connect: vec!["tcp/192.168.1.21:7447".into(), "tcp/192.168.1.22:7447".into()],
//! };
//! let mut link = ZenohTransport::open("lab", 0, &endpoints)?;
//! link.publish(&DiskMessage {
//!     robot: 0,
//!     sequence: 1,
//!     stamp: 0.0,
//!     center: Point2::new(1.0, 2.0),
//!     radius: 0.3,
//!     confidence: 0.99,
//!     position_covariance: Matrix2::identity() * 0.01,
//!     max_speed: 0.5,
//! })?;
//! let (mut inbox, mut gone) = (Vec::new(), Vec::new());
//! link.receive(&mut inbox)?;
//! link.departed(&mut gone)?;
//! # Ok::<(), coverage_control::Error>(())
//! ```

use std::sync::{Arc, Mutex};

use ::zenoh::Wait;
use ::zenoh::handlers::{RingChannel, RingChannelHandler};
use ::zenoh::liveliness::LivelinessToken;
use ::zenoh::pubsub::{Publisher, Subscriber};
use ::zenoh::sample::{Sample, SampleKind};

use super::{Transport, check_outgoing};
use crate::error::{Error, Result};
use crate::planner::{DiskMessage, RobotId};

/// Where a robot's Zenoh session listens and which peers (or router) it connects to, as
/// Zenoh endpoints (`tcp/HOST:PORT`; the build has the TCP link only).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ZenohEndpoints {
    /// Endpoints to listen on, e.g. `tcp/0.0.0.0:7447`, or `tcp/127.0.0.1:0` for any free
    /// port (then no one can be told to connect to it).
    pub listen: Vec<String>,
    /// Peers or a router to connect to, e.g. `tcp/192.168.1.21:7447`.
    pub connect: Vec<String>,
}

/// How many received messages wait for [`receive`](Transport::receive) at most; past that,
/// the oldest are dropped (they are superseded by newer ones anyway), so a robot that stops
/// reading never blocks Zenoh's threads.
pub const RECEIVE_CAPACITY: usize = 1024;

/// A robot's [`Transport`] over a Zenoh session.
///
/// Dropping it closes the session: its liveliness token goes, and the other robots see it in
/// [`departed`](Transport::departed).
pub struct ZenohTransport {
    robot: RobotId,
    team: String,
    // Declared on `session`; dropped (undeclared) in `Drop` before the session is closed.
    token: Option<LivelinessToken>,
    publisher: Option<Publisher<'static>>,
    subscriber: Option<Subscriber<RingChannelHandler<Sample>>>,
    alive_subscriber: Option<Subscriber<()>>,
    departed: Arc<Mutex<Vec<RobotId>>>,
    decode_errors: u64,
    session: ::zenoh::Session,
}

impl std::fmt::Debug for ZenohTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZenohTransport")
            .field("team", &self.team)
            .field("robot", &self.robot)
            .field("zid", &self.session.zid())
            .field("decode_errors", &self.decode_errors)
            .finish_non_exhaustive()
    }
}

/// Fails unless `team` can be one chunk of a key expression: not empty, none of `* $ / # ?`.
fn check_team(team: &str) -> Result<()> {
    let bad = |reason: &str| Error::InvalidParameter {
        name: "team".into(),
        reason: format!("{team:?} {reason}"),
    };
    if team.is_empty() {
        return Err(bad("is empty"));
    }
    if let Some(c) = team
        .chars()
        .find(|c| matches!(c, '*' | '$' | '/' | '#' | '?'))
    {
        return Err(bad(&format!(
            "contains {c:?}, which key expressions reserve"
        )));
    }
    if team.starts_with('@') {
        return Err(bad("starts with '@', which key expressions reserve"));
    }
    Ok(())
}

/// A JSON string literal holding `s`.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_list(items: &[String]) -> String {
    let items: Vec<String> = items.iter().map(|s| json_string(s)).collect();
    format!("[{}]", items.join(","))
}

/// The robot id in a key `coverage/<team>/<robot>/<leaf>`.
fn robot_of(key: &str) -> Option<RobotId> {
    key.rsplit('/').nth(1)?.parse().ok()
}

fn transport_error(what: &str) -> impl FnOnce(::zenoh::Error) -> Error + '_ {
    move |e| Error::Transport {
        what: what.into(),
        reason: e.to_string(),
    }
}

impl ZenohTransport {
    /// Opens robot `robot`'s session in team `team`: declares its publisher on
    /// `coverage/<team>/<robot>/disk`, a subscriber on `coverage/<team>/*/disk`, its
    /// liveliness token `coverage/<team>/<robot>/alive` and a liveliness subscriber on
    /// `coverage/<team>/*/alive`.
    ///
    /// Returns once the session is listening and has tried its `connect` endpoints; peers not
    /// reachable yet are retried in the background.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad team name or endpoint; [`Error::Transport`] if
    /// Zenoh cannot open the session (e.g. a `listen` port already in use) or declare on it.
    pub fn open(team: &str, robot: RobotId, endpoints: &ZenohEndpoints) -> Result<ZenohTransport> {
        check_team(team)?;
        let mut config = ::zenoh::Config::default();
        let settings = [
            ("mode", json_string("peer")),
            ("scouting/multicast/enabled", "false".into()),
            ("scouting/gossip/enabled", "true".into()),
            ("listen/endpoints", json_list(&endpoints.listen)),
            ("connect/endpoints", json_list(&endpoints.connect)),
        ];
        for (key, value) in &settings {
            config
                .insert_json5(key, value)
                .map_err(|e| Error::InvalidParameter {
                    name: format!("zenoh config {key}"),
                    reason: format!("{value}: {e}"),
                })?;
        }
        let session = ::zenoh::open(config)
            .wait()
            .map_err(transport_error("open"))?;
        let mut transport = ZenohTransport {
            robot,
            team: team.into(),
            token: None,
            publisher: None,
            subscriber: None,
            alive_subscriber: None,
            departed: Arc::new(Mutex::new(Vec::new())),
            decode_errors: 0,
            session,
        };
        // On an error below, dropping `transport` closes the session.
        transport.declare()?;
        Ok(transport)
    }

    fn declare(&mut self) -> Result<()> {
        let (team, robot) = (&self.team, self.robot);
        self.publisher = Some(
            self.session
                .declare_publisher(format!("coverage/{team}/{robot}/disk"))
                .wait()
                .map_err(transport_error("declare publisher"))?,
        );
        self.subscriber = Some(
            self.session
                .declare_subscriber(format!("coverage/{team}/*/disk"))
                .with(RingChannel::new(RECEIVE_CAPACITY))
                .wait()
                .map_err(transport_error("declare subscriber"))?,
        );
        let departed = Arc::clone(&self.departed);
        self.alive_subscriber = Some(
            self.session
                .liveliness()
                .declare_subscriber(format!("coverage/{team}/*/alive"))
                .history(true)
                .callback(move |sample: Sample| {
                    if sample.kind() == SampleKind::Delete
                        && let Some(r) = robot_of(sample.key_expr().as_str())
                        && r != robot
                    {
                        departed.lock().unwrap_or_else(|e| e.into_inner()).push(r);
                    }
                })
                .wait()
                .map_err(transport_error("declare liveliness subscriber"))?,
        );
        self.token = Some(
            self.session
                .liveliness()
                .declare_token(format!("coverage/{team}/{robot}/alive"))
                .wait()
                .map_err(transport_error("declare liveliness token"))?,
        );
        Ok(())
    }

    /// The robot this session publishes for.
    pub fn robot(&self) -> RobotId {
        self.robot
    }

    /// The team name.
    pub fn team(&self) -> &str {
        &self.team
    }

    /// How many received payloads were skipped so far because they did not decode
    /// ([`DiskMessage::from_bytes`] failed) or named another robot than their key.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors
    }

    /// The underlying Zenoh session, e.g. to publish other data on it.
    pub fn session(&self) -> &::zenoh::Session {
        &self.session
    }
}

impl Transport for ZenohTransport {
    /// Puts [`to_bytes`](DiskMessage::to_bytes) on `coverage/<team>/<robot>/disk`.
    fn publish(&mut self, message: &DiskMessage) -> Result<()> {
        check_outgoing(self.robot, message)?;
        let publisher = self.publisher.as_ref().ok_or_else(|| Error::Transport {
            what: "publish".into(),
            reason: "the session is closed".into(),
        })?;
        publisher
            .put(message.to_bytes())
            .wait()
            .map_err(transport_error("publish"))
    }

    /// Drains what arrived on `coverage/<team>/*/disk`, skipping this robot's own messages and
    /// counting (in [`decode_errors`](ZenohTransport::decode_errors)) payloads that do not
    /// decode into a valid message from the robot their key names.
    fn receive(&mut self, out: &mut Vec<DiskMessage>) -> Result<()> {
        let subscriber = self.subscriber.as_ref().ok_or_else(|| Error::Transport {
            what: "receive".into(),
            reason: "the session is closed".into(),
        })?;
        while let Some(sample) = subscriber.try_recv().map_err(transport_error("receive"))? {
            let key_robot = robot_of(sample.key_expr().as_str());
            if key_robot == Some(self.robot) {
                continue;
            }
            match DiskMessage::from_bytes(&sample.payload().to_bytes()) {
                Ok(message) if Some(message.robot) == key_robot => out.push(message),
                _ => self.decode_errors += 1,
            }
        }
        Ok(())
    }

    /// Drains the robots whose liveliness token went away (`Delete` on `coverage/<team>/*/alive`).
    fn departed(&mut self, out: &mut Vec<RobotId>) -> Result<()> {
        out.append(&mut self.departed.lock().unwrap_or_else(|e| e.into_inner()));
        Ok(())
    }
}

impl Drop for ZenohTransport {
    /// Undeclares the token (so peers see the departure at once), the subscribers and the
    /// publisher, then closes the session.
    fn drop(&mut self) {
        if let Some(token) = self.token.take() {
            let _ = token.undeclare().wait();
        }
        if let Some(s) = self.alive_subscriber.take() {
            let _ = s.undeclare().wait();
        }
        if let Some(s) = self.subscriber.take() {
            let _ = s.undeclare().wait();
        }
        if let Some(p) = self.publisher.take() {
            let _ = p.undeclare().wait();
        }
        let _ = self.session.close().wait();
    }
}

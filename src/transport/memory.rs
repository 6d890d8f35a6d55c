//! An in-memory bus with a simulated clock, delay and loss: for tests and simulation.

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::{Transport, check_outgoing};
use crate::error::{Error, Result};
use crate::planner::{DiskMessage, RobotId};

/// How a [`MemoryBus`] delivers messages.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BusOptions {
    /// Seconds between a publication and its delivery, on the bus's clock
    /// ([`MemoryBus::set_time`]); finite and ≥ 0.
    pub delay: f64,
    /// Probability in [0, 1] that a message is lost, drawn independently for each receiver.
    pub loss: f64,
    /// Seed of the loss draws: the same options and the same calls give the same deliveries.
    pub seed: u64,
}

impl Default for BusOptions {
    /// No delay, no loss, seed 0.
    fn default() -> Self {
        BusOptions {
            delay: 0.0,
            loss: 0.0,
            seed: 0,
        }
    }
}

/// What the bus holds for one member.
#[derive(Debug, Default)]
struct Inbox {
    /// Which endpoint owns the inbox (a robot that left and joined again gets a new one).
    key: u64,
    /// Messages in flight, in order of delivery time (the clock never goes back).
    pending: VecDeque<(f64, DiskMessage)>,
    /// Robots that left, not yet reported.
    departed: Vec<RobotId>,
}

#[derive(Debug)]
struct State {
    options: BusOptions,
    rng: StdRng,
    now: f64,
    next_key: u64,
    members: BTreeMap<RobotId, Inbox>,
}

/// A simulated network shared by a team: every [`MemoryEndpoint`] it hands out receives what
/// the others publish, after [`delay`](BusOptions::delay) seconds of the bus's own clock and
/// with probability 1 − [`loss`](BusOptions::loss).
///
/// `MemoryBus` is a cheap handle (`Clone` shares the same bus): an `Arc<Mutex<…>>` inside, so
/// that the bus and its endpoints are `Send` and robots may run on their own threads; the lock
/// is held only for the duration of a call. Time moves only by [`set_time`](MemoryBus::set_time),
/// so a simulation is deterministic: the same options, seed and sequence of calls give the
/// same deliveries.
///
/// See the [module example](crate::transport).
#[derive(Debug, Clone)]
pub struct MemoryBus {
    state: Arc<Mutex<State>>,
}

/// One robot's connection to a [`MemoryBus`], made by [`MemoryBus::endpoint`].
///
/// Dropping the endpoint makes its robot leave the bus, as [`MemoryBus::leave`] does.
#[derive(Debug)]
pub struct MemoryEndpoint {
    state: Arc<Mutex<State>>,
    robot: RobotId,
    key: u64,
}

fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    // A panic elsewhere while holding the lock leaves the state consistent (every update is a
    // single push or pop), so a poisoned lock is still usable.
    state.lock().unwrap_or_else(|e| e.into_inner())
}

impl MemoryBus {
    /// A bus with no members, its clock at 0.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::Negative`] for a bad `delay`;
    /// [`Error::InvalidParameter`] for a `loss` outside [0, 1].
    pub fn new(options: BusOptions) -> Result<MemoryBus> {
        crate::error::ensure_non_negative("bus delay", options.delay)?;
        if !(0.0..=1.0).contains(&options.loss) {
            return Err(Error::InvalidParameter {
                name: "bus loss".into(),
                reason: format!("{} is not a probability in [0, 1]", options.loss),
            });
        }
        Ok(MemoryBus {
            state: Arc::new(Mutex::new(State {
                options,
                rng: StdRng::seed_from_u64(options.seed),
                now: 0.0,
                next_key: 0,
                members: BTreeMap::new(),
            })),
        })
    }

    /// The options the bus was made with.
    pub fn options(&self) -> BusOptions {
        lock(&self.state).options
    }

    /// Joins `robot` to the bus. It receives what is published from now on, not before.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `robot` already has an endpoint on this bus.
    pub fn endpoint(&self, robot: RobotId) -> Result<MemoryEndpoint> {
        let mut state = lock(&self.state);
        if state.members.contains_key(&robot) {
            return Err(Error::InvalidParameter {
                name: "robot".into(),
                reason: format!("robot {robot} already has an endpoint on this bus"),
            });
        }
        let key = state.next_key;
        state.next_key += 1;
        state.members.insert(
            robot,
            Inbox {
                key,
                ..Inbox::default()
            },
        );
        Ok(MemoryEndpoint {
            state: Arc::clone(&self.state),
            robot,
            key,
        })
    }

    /// The robots currently on the bus, in increasing order.
    pub fn members(&self) -> Vec<RobotId> {
        lock(&self.state).members.keys().copied().collect()
    }

    /// The bus's clock, seconds.
    pub fn now(&self) -> f64 {
        lock(&self.state).now
    }

    /// Moves the clock to `now`: a message published at time t reaches each other endpoint's
    /// [`receive`](Transport::receive) once `now` ≥ t + delay.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `now`; [`Error::InvalidParameter`] if `now` is
    /// earlier than the current time.
    pub fn set_time(&self, now: f64) -> Result<()> {
        crate::error::ensure_finite("bus time", now)?;
        let mut state = lock(&self.state);
        if now < state.now {
            return Err(Error::InvalidParameter {
                name: "bus time".into(),
                reason: format!("{now} is earlier than the current time {}", state.now),
            });
        }
        state.now = now;
        Ok(())
    }

    /// Makes `robot` leave, as if it crashed or shut down: every other member sees it in
    /// [`departed`](Transport::departed), its messages still in flight are dropped (so none
    /// arrives after its departure is reported), and its endpoint's calls fail from now on.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `robot` is not on the bus.
    pub fn leave(&self, robot: RobotId) -> Result<()> {
        let mut state = lock(&self.state);
        if state.members.remove(&robot).is_none() {
            return Err(Error::InvalidParameter {
                name: "robot".into(),
                reason: format!("robot {robot} is not on this bus"),
            });
        }
        for inbox in state.members.values_mut() {
            inbox.pending.retain(|(_, m)| m.robot != robot);
            inbox.departed.push(robot);
        }
        Ok(())
    }
}

impl MemoryEndpoint {
    /// The robot this endpoint belongs to.
    pub fn robot(&self) -> RobotId {
        self.robot
    }

    /// This endpoint's inbox, or an error if its robot has left.
    fn inbox<'a>(&self, state: &'a mut State) -> Result<&'a mut Inbox> {
        match state.members.get_mut(&self.robot) {
            Some(inbox) if inbox.key == self.key => Ok(inbox),
            _ => Err(Error::Transport {
                what: format!("memory endpoint of robot {}", self.robot),
                reason: "the robot has left the bus".into(),
            }),
        }
    }
}

impl Transport for MemoryEndpoint {
    /// Queues the message for every other member, each copy lost with probability `loss`.
    fn publish(&mut self, message: &DiskMessage) -> Result<()> {
        check_outgoing(self.robot, message)?;
        let mut guard = lock(&self.state);
        self.inbox(&mut guard)?;
        let state = &mut *guard;
        let due = state.now + state.options.delay;
        let loss = state.options.loss;
        for (&robot, inbox) in &mut state.members {
            if robot == self.robot {
                continue;
            }
            // One draw per receiver, even without loss, so that the stream of draws (and thus
            // which messages a lossy run drops) does not depend on `loss` being 0.
            let lost = state.rng.random::<f64>() < loss;
            if !lost {
                inbox.pending.push_back((due, *message));
            }
        }
        Ok(())
    }

    /// Appends the messages whose delivery time has come, in order of publication.
    fn receive(&mut self, out: &mut Vec<DiskMessage>) -> Result<()> {
        let mut guard = lock(&self.state);
        let now = guard.now;
        let inbox = self.inbox(&mut guard)?;
        while let Some(&(due, message)) = inbox.pending.front() {
            if due > now {
                break;
            }
            out.push(message);
            inbox.pending.pop_front();
        }
        Ok(())
    }

    fn departed(&mut self, out: &mut Vec<RobotId>) -> Result<()> {
        let mut guard = lock(&self.state);
        let inbox = self.inbox(&mut guard)?;
        out.append(&mut inbox.departed);
        Ok(())
    }
}

impl Drop for MemoryEndpoint {
    /// Leaves the bus, unless the robot has left already.
    fn drop(&mut self) {
        let bus = MemoryBus {
            state: Arc::clone(&self.state),
        };
        let mine = lock(&self.state)
            .members
            .get(&self.robot)
            .is_some_and(|inbox| inbox.key == self.key);
        if mine {
            // Cannot fail: the robot is a member.
            let _ = bus.leave(self.robot);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Point2};

    fn disk(robot: RobotId, sequence: u64) -> DiskMessage {
        DiskMessage {
            robot,
            sequence,
            stamp: sequence as f64 * 0.1,
            center: Point2::new(robot as f64, 1.0),
            radius: 0.2,
            confidence: 0.99,
            position_covariance: Matrix2::identity() * 0.01,
            max_speed: 0.5,
        }
    }

    fn drain(e: &mut MemoryEndpoint) -> Vec<DiskMessage> {
        let mut out = Vec::new();
        e.receive(&mut out).unwrap();
        out
    }

    #[test]
    fn options_are_validated() {
        let bad = |delay, loss| {
            MemoryBus::new(BusOptions {
                delay,
                loss,
                seed: 0,
            })
            .unwrap_err()
        };
        assert!(matches!(bad(-0.1, 0.0), Error::Negative { .. }));
        assert!(matches!(bad(f64::NAN, 0.0), Error::NonFinite { .. }));
        assert!(matches!(bad(f64::INFINITY, 0.0), Error::NonFinite { .. }));
        assert!(matches!(bad(0.0, 1.5), Error::InvalidParameter { .. }));
        assert!(matches!(bad(0.0, -0.1), Error::InvalidParameter { .. }));
        assert!(matches!(bad(0.0, f64::NAN), Error::InvalidParameter { .. }));
        assert!(
            MemoryBus::new(BusOptions {
                delay: 0.0,
                loss: 1.0,
                seed: 0
            })
            .is_ok()
        );
    }

    #[test]
    fn no_self_delivery_and_no_delay_by_default() {
        let bus = MemoryBus::new(BusOptions::default()).unwrap();
        let (mut a, mut b, mut c) = (
            bus.endpoint(0).unwrap(),
            bus.endpoint(1).unwrap(),
            bus.endpoint(2).unwrap(),
        );
        a.publish(&disk(0, 1)).unwrap();
        assert!(drain(&mut a).is_empty());
        assert_eq!(drain(&mut b), [disk(0, 1)]);
        assert_eq!(drain(&mut c), [disk(0, 1)]);
        assert!(drain(&mut b).is_empty(), "delivered once");
        assert!(matches!(
            bus.endpoint(1),
            Err(Error::InvalidParameter { .. })
        ));
        assert_eq!(bus.members(), [0, 1, 2]);
    }

    #[test]
    fn delay_holds_messages_until_due() {
        let bus = MemoryBus::new(BusOptions {
            delay: 0.25,
            loss: 0.0,
            seed: 0,
        })
        .unwrap();
        let (mut a, mut b) = (bus.endpoint(0).unwrap(), bus.endpoint(1).unwrap());
        bus.set_time(1.0).unwrap();
        a.publish(&disk(0, 1)).unwrap(); // due at 1.25
        bus.set_time(1.125).unwrap();
        a.publish(&disk(0, 2)).unwrap(); // due at 1.375
        assert!(drain(&mut b).is_empty());
        bus.set_time(1.2499).unwrap();
        assert!(drain(&mut b).is_empty());
        bus.set_time(1.25).unwrap();
        assert_eq!(drain(&mut b), [disk(0, 1)]);
        bus.set_time(2.0).unwrap();
        assert_eq!(drain(&mut b), [disk(0, 2)]);
        assert!(matches!(
            bus.set_time(1.0),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            bus.set_time(f64::NAN),
            Err(Error::NonFinite { .. })
        ));
        assert_eq!(bus.now(), 2.0);
    }

    #[test]
    fn late_joiners_get_only_new_messages() {
        let bus = MemoryBus::new(BusOptions {
            delay: 1.0,
            loss: 0.0,
            seed: 0,
        })
        .unwrap();
        let mut a = bus.endpoint(0).unwrap();
        a.publish(&disk(0, 1)).unwrap();
        let mut b = bus.endpoint(1).unwrap();
        a.publish(&disk(0, 2)).unwrap();
        bus.set_time(1.0).unwrap();
        assert_eq!(drain(&mut b), [disk(0, 2)]);
    }

    #[test]
    fn loss_rate_matches_and_is_per_receiver() {
        let bus = MemoryBus::new(BusOptions {
            delay: 0.0,
            loss: 0.3,
            seed: 42,
        })
        .unwrap();
        let mut a = bus.endpoint(0).unwrap();
        let (mut b, mut c) = (bus.endpoint(1).unwrap(), bus.endpoint(2).unwrap());
        let n = 20_000;
        let (mut got_b, mut got_c, mut both) = (0usize, 0usize, 0usize);
        for s in 0..n {
            a.publish(&disk(0, s)).unwrap();
            let (in_b, in_c) = (!drain(&mut b).is_empty(), !drain(&mut c).is_empty());
            got_b += in_b as usize;
            got_c += in_c as usize;
            both += (in_b && in_c) as usize;
        }
        // Binomial(20000, 0.7): sd ≈ 65, so ±400 is over 6 sd.
        for got in [got_b, got_c] {
            assert!((got as f64 - 0.7 * n as f64).abs() < 400.0, "{got}");
        }
        // Independent draws: both receive with probability 0.49 (sd ≈ 71).
        assert!((both as f64 - 0.49 * n as f64).abs() < 450.0, "{both}");
    }

    #[test]
    fn loss_extremes() {
        let bus = MemoryBus::new(BusOptions {
            delay: 0.0,
            loss: 1.0,
            seed: 3,
        })
        .unwrap();
        let (mut a, mut b) = (bus.endpoint(0).unwrap(), bus.endpoint(1).unwrap());
        for s in 0..100 {
            a.publish(&disk(0, s)).unwrap();
        }
        assert!(drain(&mut b).is_empty());
    }

    #[test]
    fn same_seed_same_deliveries() {
        let run = |seed| {
            let bus = MemoryBus::new(BusOptions {
                delay: 0.1,
                loss: 0.5,
                seed,
            })
            .unwrap();
            let mut eps: Vec<_> = (0..4).map(|r| bus.endpoint(r).unwrap()).collect();
            let mut log = Vec::new();
            for step in 0..50u64 {
                bus.set_time(step as f64 * 0.05).unwrap();
                for (r, e) in eps.iter_mut().enumerate() {
                    e.publish(&disk(r as RobotId, step)).unwrap();
                }
                for e in eps.iter_mut() {
                    let got = drain(e);
                    log.push(
                        got.iter()
                            .map(|m| (m.robot, m.sequence))
                            .collect::<Vec<_>>(),
                    );
                }
            }
            log
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn leave_is_reported_and_cuts_in_flight_messages() {
        let bus = MemoryBus::new(BusOptions {
            delay: 1.0,
            loss: 0.0,
            seed: 0,
        })
        .unwrap();
        let (mut a, mut b, mut c) = (
            bus.endpoint(0).unwrap(),
            bus.endpoint(1).unwrap(),
            bus.endpoint(2).unwrap(),
        );
        a.publish(&disk(0, 1)).unwrap();
        c.publish(&disk(2, 1)).unwrap();
        bus.leave(0).unwrap();
        let mut gone = Vec::new();
        b.departed(&mut gone).unwrap();
        assert_eq!(gone, [0]);
        b.departed(&mut gone).unwrap();
        assert_eq!(gone, [0], "reported once");
        bus.set_time(1.0).unwrap();
        assert_eq!(drain(&mut b), [disk(2, 1)]);
        // The departed robot's endpoint is closed; leaving twice is an error.
        assert!(matches!(
            a.publish(&disk(0, 2)),
            Err(Error::Transport { .. })
        ));
        assert!(matches!(
            a.receive(&mut Vec::new()),
            Err(Error::Transport { .. })
        ));
        assert!(matches!(bus.leave(0), Err(Error::InvalidParameter { .. })));
        // It may join again with a new endpoint; the old one stays closed.
        let mut a2 = bus.endpoint(0).unwrap();
        assert!(matches!(
            a.departed(&mut gone),
            Err(Error::Transport { .. })
        ));
        drop(a);
        assert_eq!(
            bus.members(),
            [0, 1, 2],
            "dropping the old endpoint leaves the new one"
        );
        a2.publish(&disk(0, 3)).unwrap();
        // Dropping an endpoint leaves the bus.
        drop(c);
        let mut gone = Vec::new();
        b.departed(&mut gone).unwrap();
        assert_eq!(gone, [2]);
        assert_eq!(bus.members(), [0, 1]);
    }

    #[test]
    fn publish_checks_the_message() {
        let bus = MemoryBus::new(BusOptions::default()).unwrap();
        let mut a = bus.endpoint(0).unwrap();
        assert!(matches!(
            a.publish(&disk(5, 1)),
            Err(Error::InvalidMessage { robot: 5, ref field, .. }) if field == "robot"
        ));
        let bad = DiskMessage {
            radius: f64::NAN,
            ..disk(0, 1)
        };
        assert!(matches!(a.publish(&bad), Err(Error::InvalidMessage { .. })));
    }

    #[test]
    fn endpoints_are_send() {
        fn is_send<T: Send>() {}
        is_send::<MemoryBus>();
        is_send::<MemoryEndpoint>();
    }
}

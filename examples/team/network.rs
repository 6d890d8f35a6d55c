//! The robots' links and what the example does around them: the join handshake, the
//! per-period barrier, the communication range, and the receiver-side impairment.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use coverage_control::planner::{DiskMessage, RobotId};
use coverage_control::transport::{BusOptions, MemoryBus, MemoryEndpoint, Transport};
use nalgebra::Point2;
use serde::Serialize;

use super::AnyResult;
use super::impair::{Impairment, Inbox};

/// A robot's transport as the example uses it.
pub trait Link: Transport {
    /// Payloads the transport skipped because they did not decode.
    fn decode_errors(&self) -> u64 {
        0
    }
}

impl Link for MemoryEndpoint {}

#[cfg(feature = "zenoh")]
impl Link for coverage_control::transport::zenoh::ZenohTransport {
    fn decode_errors(&self) -> u64 {
        coverage_control::transport::zenoh::ZenohTransport::decode_errors(self)
    }
}

/// Where delay and loss are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Faults {
    /// By the receiver, in simulated time, after the link delivered every copy (the same code
    /// for every transport, so memory and Zenoh give the same run).
    Receiver,
    /// By `MemoryBus` itself (`BusOptions::delay` and `loss`; memory only).
    Bus,
}

/// Message counts of a run. Every copy (a message for one receiver) ends in exactly one of
/// `delivered`, `lost`, `out_of_range`, `in_flight_at_end`, `never_arrived`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MessageStats {
    /// Messages the agents published (one per robot per period).
    pub published: u64,
    /// Copies: each message, once per other robot.
    pub copies: u64,
    /// Copies handed to an agent's `plan`.
    pub delivered: u64,
    /// Copies dropped by the loss draw.
    pub lost: u64,
    /// Copies dropped because sender and receiver were farther apart than the range.
    pub out_of_range: u64,
    /// Copies still held (delayed) when the run ended.
    pub in_flight_at_end: u64,
    /// Copies the link never brought (a barrier that timed out; 0 on a healthy link).
    pub never_arrived: u64,
    /// Join announcements handed over before the first period (one per ordered pair of
    /// robots within range).
    pub join_messages: u64,
    /// Repeated join messages that came after the join, ignored.
    pub join_duplicates: u64,
    /// Payloads that did not decode (Zenoh).
    pub decode_errors: u64,
    /// Periods whose barrier gave up waiting.
    pub barrier_timeouts: u64,
    /// Mean wait of the barrier per period, seconds.
    pub barrier_wait_mean: f64,
    /// Longest wait of the barrier, seconds.
    pub barrier_wait_max: f64,
    /// Wall time of the join handshake, seconds.
    pub join_seconds: f64,
}

/// The team's links and the example's handling of them.
pub struct Network {
    ids: Vec<RobotId>,
    links: Vec<Box<dyn Link>>,
    bus: Option<MemoryBus>,
    /// Receiver-side faults: the link must bring every copy, so the barrier waits for them.
    receiver_side: bool,
    inboxes: Vec<Inbox>,
    range: Option<f64>,
    own_centres: Vec<BTreeMap<u64, Point2<f64>>>,
    /// `latest[k][j]`: the highest sequence robot k's link brought from robot j.
    latest: Vec<Vec<u64>>,
    arrived: u64,
    barrier_timeout: Duration,
    barrier_wait_total: f64,
    periods: u64,
    stats: MessageStats,
    delay: f64,
}

impl Network {
    /// Links over a `MemoryBus`, with the faults applied where `faults` says.
    pub fn memory(
        ids: &[RobotId],
        faults: Faults,
        impairment: Impairment,
        range: Option<f64>,
    ) -> AnyResult<Network> {
        let bus = MemoryBus::new(match faults {
            Faults::Bus => BusOptions {
                delay: impairment.delay,
                loss: impairment.loss,
                seed: impairment.seed,
            },
            Faults::Receiver => BusOptions::default(),
        })?;
        let links = ids
            .iter()
            .map(|&id| Ok(Box::new(bus.endpoint(id)?) as Box<dyn Link>))
            .collect::<AnyResult<Vec<_>>>()?;
        let mut net = Network::new(ids, links, faults, impairment, range, Duration::ZERO);
        net.bus = Some(bus);
        Ok(net)
    }

    /// Any links (one per robot, in the order of `ids`), with faults at the receiver and a
    /// barrier that waits up to `barrier_timeout` each period.
    pub fn new(
        ids: &[RobotId],
        links: Vec<Box<dyn Link>>,
        faults: Faults,
        impairment: Impairment,
        range: Option<f64>,
        barrier_timeout: Duration,
    ) -> Network {
        let receiver_side = faults == Faults::Receiver;
        let inbox_faults = if receiver_side {
            impairment
        } else {
            Impairment::NONE
        };
        let n = ids.len();
        Network {
            ids: ids.to_vec(),
            links,
            bus: None,
            receiver_side,
            inboxes: ids.iter().map(|&id| Inbox::new(id, inbox_faults)).collect(),
            range,
            own_centres: vec![BTreeMap::new(); n],
            latest: vec![vec![0; n]; n],
            arrived: 0,
            barrier_timeout,
            barrier_wait_total: 0.0,
            periods: 0,
            stats: MessageStats::default(),
            delay: impairment.delay,
        }
    }

    fn index(&self, robot: RobotId) -> Option<usize> {
        self.ids.iter().position(|&r| r == robot)
    }

    /// The join handshake: every robot announces its initial disk (`hello[k]`, sequence 0)
    /// until every robot has heard every other, within `timeout`. Returns each robot's
    /// announcements from the others within range, for its first plan. With the bus's own faults (which
    /// would delay or drop the announcements too) they are handed over directly.
    pub fn join(
        &mut self,
        hello: &[DiskMessage],
        timeout: Duration,
    ) -> AnyResult<Vec<Vec<DiskMessage>>> {
        let n = self.ids.len();
        let start = Instant::now();
        let mut got: Vec<BTreeMap<RobotId, DiskMessage>> = vec![BTreeMap::new(); n];
        if !self.receiver_side {
            for (k, g) in got.iter_mut().enumerate() {
                for (j, m) in hello.iter().enumerate() {
                    if j != k {
                        g.insert(m.robot, *m);
                    }
                }
            }
        } else {
            let mut buf = Vec::new();
            while got.iter().any(|g| g.len() < n - 1) {
                if start.elapsed() > timeout {
                    let heard: Vec<usize> = got.iter().map(BTreeMap::len).collect();
                    return Err(format!(
                        "the links did not come up within {timeout:?}: robots heard {heard:?} \
                         of {} others",
                        n - 1
                    )
                    .into());
                }
                for (link, m) in self.links.iter_mut().zip(hello) {
                    link.publish(m)?;
                }
                let round = Instant::now();
                while round.elapsed() < Duration::from_millis(20) {
                    for (k, link) in self.links.iter_mut().enumerate() {
                        buf.clear();
                        link.receive(&mut buf)?;
                        for m in &buf {
                            if m.sequence == 0 && m.robot != self.ids[k] {
                                got[k].insert(m.robot, *m);
                            }
                        }
                    }
                    if got.iter().all(|g| g.len() == n - 1) {
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
        }
        self.stats.join_seconds = start.elapsed().as_secs_f64();
        // The announcements obey the range like every other message.
        let heard: Vec<Vec<DiskMessage>> = got
            .into_iter()
            .zip(hello)
            .map(|(g, own)| {
                g.into_values()
                    .filter(|m| {
                        self.range
                            .is_none_or(|rho| (m.center - own.center).norm() <= rho)
                    })
                    .collect()
            })
            .collect();
        self.stats.join_messages = heard.iter().map(|h| h.len() as u64).sum();
        Ok(heard)
    }

    /// Starts the period at simulated time `now` (moves the bus's clock).
    pub fn begin(&mut self, now: f64) -> AnyResult<()> {
        if let Some(bus) = &self.bus {
            bus.set_time(now)?;
        }
        Ok(())
    }

    /// Robot `k` publishes `message`.
    pub fn publish(&mut self, k: usize, message: &DiskMessage) -> AnyResult<()> {
        self.own_centres[k].insert(message.sequence, message.center);
        self.links[k].publish(message)?;
        self.stats.published += 1;
        self.stats.copies += (self.ids.len() - 1) as u64;
        Ok(())
    }

    /// Takes in what every link has brought: join repeats ignored, the range applied (against
    /// the receiver's own centre of the same sequence), the rest into the inbox.
    fn poll(&mut self) -> AnyResult<()> {
        let mut buf = Vec::new();
        for k in 0..self.links.len() {
            buf.clear();
            self.links[k].receive(&mut buf)?;
            for m in buf.drain(..) {
                if m.sequence == 0 {
                    self.stats.join_duplicates += 1;
                    continue;
                }
                let Some(j) = self.index(m.robot) else {
                    continue;
                };
                self.latest[k][j] = self.latest[k][j].max(m.sequence);
                self.arrived += 1;
                if let (Some(rho), Some(own)) = (self.range, self.own_centres[k].get(&m.sequence))
                    && (m.center - own).norm() > rho
                {
                    self.stats.out_of_range += 1;
                    continue;
                }
                self.inboxes[k].arrive(m);
            }
        }
        Ok(())
    }

    /// Whether every robot's link has brought `sequence` from every other robot.
    fn complete(&self, sequence: u64) -> bool {
        self.latest.iter().enumerate().all(|(k, row)| {
            row.iter()
                .enumerate()
                .all(|(j, &s)| j == k || s >= sequence)
        })
    }

    /// The period's deliveries at simulated time `now`: with receiver-side faults, first waits
    /// (polling, up to the barrier timeout) until every link has brought this period's
    /// `sequence` from every peer, so that the network's timing cannot change what is
    /// delivered; then each inbox hands over what is due. Appends to `inboxes[k]` and
    /// `departed[k]` for robot k.
    pub fn gather(
        &mut self,
        now: f64,
        sequence: u64,
        inboxes: &mut [Vec<DiskMessage>],
        departed: &mut [Vec<RobotId>],
    ) -> AnyResult<()> {
        let start = Instant::now();
        loop {
            self.poll()?;
            if !self.receiver_side || self.complete(sequence) {
                break;
            }
            if start.elapsed() > self.barrier_timeout {
                self.stats.barrier_timeouts += 1;
                break;
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        let wait = start.elapsed().as_secs_f64();
        self.barrier_wait_total += wait;
        self.stats.barrier_wait_max = self.stats.barrier_wait_max.max(wait);
        self.periods += 1;
        for (k, inbox) in self.inboxes.iter_mut().enumerate() {
            inbox.deliver(now, &mut inboxes[k]);
            self.links[k].departed(&mut departed[k])?;
        }
        Ok(())
    }

    /// Ends the run at simulated time `now`: takes in stragglers and returns the counts.
    pub fn finish(&mut self, now: f64) -> AnyResult<MessageStats> {
        if let Some(bus) = &self.bus
            && !self.receiver_side
        {
            // Let everything the bus still holds arrive; what never does was lost.
            bus.set_time(now + self.delay + 1.0)?;
        }
        self.poll()?;
        let mut s = self.stats.clone();
        s.delivered = self.inboxes.iter().map(|i| i.delivered).sum();
        s.in_flight_at_end = self.inboxes.iter().map(|i| i.in_flight() as u64).sum();
        s.decode_errors = self.links.iter().map(|l| l.decode_errors()).sum();
        let missing = s.copies - self.arrived;
        if self.receiver_side {
            s.lost = self.inboxes.iter().map(|i| i.lost).sum();
            s.never_arrived = missing;
        } else {
            s.lost = missing;
        }
        s.barrier_wait_mean = if self.periods == 0 {
            0.0
        } else {
            self.barrier_wait_total / self.periods as f64
        };
        Ok(s)
    }
}

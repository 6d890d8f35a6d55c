//! Delay and loss applied by the receiver, in simulated time, so that the network's own timing
//! cannot change a run: a message is held until the receiver's clock reaches its stamp plus
//! the delay, and dropped by a draw that depends only on (seed, receiver, sender, sequence).

use coverage_control::planner::{DiskMessage, RobotId};

/// What happens to a message between its publication and the receiving agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impairment {
    /// Seconds of simulated time between a message's stamp and its delivery (≥ 0).
    pub delay: f64,
    /// Probability in [0, 1] that a copy is lost, independently per receiver.
    pub loss: f64,
    /// Seed of the loss draws.
    pub seed: u64,
}

impl Impairment {
    /// Every message delivered at once.
    pub const NONE: Impairment = Impairment {
        delay: 0.0,
        loss: 0.0,
        seed: 0,
    };

    /// Whether `receiver` loses `message`: a counter-based draw (SplitMix64 of the seed, the
    /// receiver, the sender and the sequence number), so it does not depend on the order or
    /// the moment in which copies arrive, and each receiver's draws form their own stream.
    pub fn lost(&self, receiver: RobotId, message: &DiskMessage) -> bool {
        if self.loss <= 0.0 {
            return false;
        }
        let receiver_seed = splitmix64(self.seed ^ splitmix64(u64::from(receiver)));
        let h = splitmix64(splitmix64(receiver_seed ^ u64::from(message.robot)) ^ message.sequence);
        // The top 53 bits as a uniform draw in [0, 1).
        let u = (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        u < self.loss
    }
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One receiver's side of the impairment: copies that arrived, held until due.
#[derive(Debug, Clone)]
pub struct Inbox {
    receiver: RobotId,
    impairment: Impairment,
    held: Vec<DiskMessage>,
    /// Copies dropped by the loss draw.
    pub lost: u64,
    /// Copies handed to the agent.
    pub delivered: u64,
}

impl Inbox {
    /// An empty inbox for `receiver`.
    pub fn new(receiver: RobotId, impairment: Impairment) -> Self {
        Self {
            receiver,
            impairment,
            held: Vec::new(),
            lost: 0,
            delivered: 0,
        }
    }

    /// A copy arrived from the link: lost, or held until due.
    pub fn arrive(&mut self, message: DiskMessage) {
        if self.impairment.lost(self.receiver, &message) {
            self.lost += 1;
        } else {
            self.held.push(message);
        }
    }

    /// Appends to `out` the held copies due at `now` (stamp + delay ≤ now, the same test and
    /// arithmetic as `MemoryBus`), sorted by sender and sequence.
    pub fn deliver(&mut self, now: f64, out: &mut Vec<DiskMessage>) {
        let delay = self.impairment.delay;
        let start = out.len();
        self.held.retain(|m| {
            let due = m.stamp + delay <= now;
            if due {
                out.push(*m);
            }
            !due
        });
        out[start..].sort_by_key(|m| (m.robot, m.sequence));
        self.delivered += (out.len() - start) as u64;
    }

    /// Copies held, not yet due.
    pub fn in_flight(&self) -> usize {
        self.held.len()
    }
}

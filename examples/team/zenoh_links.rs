//! One Zenoh session per robot on 127.0.0.1 with explicit endpoints, and the transport's own
//! figures (`--measure-transport`): loopback round trip and message rate.

use std::net::TcpListener;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use coverage_control::planner::{DiskMessage, RobotId};
use coverage_control::transport::Transport;
use coverage_control::transport::zenoh::{ZenohEndpoints, ZenohTransport};
use nalgebra::{Matrix2, Point2};
use serde::Serialize;

use super::AnyResult;
use super::network::Link;

/// A port that was free a moment ago: the OS picks it when we bind port 0.
fn free_port() -> AnyResult<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// Opens one session per robot of `ids`, in team `team`: each listens on its own loopback
/// port (picked by binding port 0) and connects to every session opened before it, so the
/// team is a full mesh with no multicast scouting. A port taken between the pick and the
/// open is picked again (up to five times).
pub fn open_team(team: &str, ids: &[RobotId]) -> AnyResult<Vec<Box<dyn Link>>> {
    let mut ports: Vec<u16> = Vec::new();
    let mut links: Vec<Box<dyn Link>> = Vec::new();
    for &id in ids {
        let mut last = None;
        let mut opened = None;
        for _attempt in 0..5 {
            let port = free_port()?;
            let endpoints = ZenohEndpoints {
                listen: vec![endpoint(port)],
                connect: ports.iter().map(|&p| endpoint(p)).collect(),
            };
            match ZenohTransport::open(team, id, &endpoints) {
                Ok(t) => {
                    opened = Some((t, port));
                    break;
                }
                Err(e) => last = Some(e),
            }
        }
        let (t, port) = opened.ok_or_else(|| {
            format!("could not open robot {id}'s Zenoh session on loopback: {last:?}")
        })?;
        ports.push(port);
        links.push(Box::new(t));
    }
    Ok(links)
}

fn probe(robot: RobotId, sequence: u64) -> DiskMessage {
    DiskMessage {
        robot,
        sequence,
        stamp: sequence as f64 * 1e-3,
        center: Point2::new(1.0 + f64::from(robot), 2.0),
        radius: 0.2,
        confidence: 0.99,
        position_covariance: Matrix2::new(0.004, 0.0005, 0.0005, 0.005),
        max_speed: 0.5,
    }
}

/// What `--measure-transport` found.
#[derive(Debug, Clone, Serialize)]
pub struct TransportFigures {
    /// Round trips timed.
    pub round_trips: usize,
    /// Round-trip time percentiles, microseconds.
    pub rtt_p50_us: f64,
    /// 99th percentile.
    pub rtt_p99_us: f64,
    /// Smallest and largest.
    pub rtt_min_us: f64,
    /// Largest.
    pub rtt_max_us: f64,
    /// Messages in the burst.
    pub burst: usize,
    /// Of them, received.
    pub burst_received: usize,
    /// Publish side: messages per second put.
    pub publish_per_second: f64,
    /// Receive side: messages received per second, first publication to last arrival.
    pub receive_per_second: f64,
    /// The windowed stream: at most this many messages in flight.
    pub window: usize,
    /// Of its `burst` messages, received.
    pub window_received: usize,
    /// Its rate, messages per second, first publication to last arrival.
    pub window_per_second: f64,
    /// Bytes per message on the wire (the payload).
    pub payload_bytes: usize,
}

/// Publishes on `link` until `probe` arrives at `other` (links and subscriptions come up
/// asynchronously), within 10 s.
fn handshake(a: &mut ZenohTransport, b: &mut ZenohTransport) -> AnyResult<()> {
    let start = Instant::now();
    let (mut heard_a, mut heard_b) = (false, false);
    let mut buf = Vec::new();
    while !(heard_a && heard_b) {
        if start.elapsed() > Duration::from_secs(10) {
            return Err("the two sessions did not link within 10 s".into());
        }
        a.publish(&probe(0, 0))?;
        b.publish(&probe(1, 0))?;
        std::thread::sleep(Duration::from_millis(10));
        buf.clear();
        a.receive(&mut buf)?;
        heard_a |= !buf.is_empty();
        buf.clear();
        b.receive(&mut buf)?;
        heard_b |= !buf.is_empty();
    }
    // Drain what is still in flight.
    std::thread::sleep(Duration::from_millis(50));
    a.receive(&mut Vec::new())?;
    b.receive(&mut Vec::new())?;
    Ok(())
}

/// Busy-polls `link` (bounded by `limit`) until a message from `robot` with `sequence`
/// arrives.
fn await_message(
    link: &mut ZenohTransport,
    robot: RobotId,
    sequence: u64,
    limit: Duration,
) -> AnyResult<bool> {
    let start = Instant::now();
    let mut buf = Vec::new();
    while start.elapsed() < limit {
        buf.clear();
        link.receive(&mut buf)?;
        if buf
            .iter()
            .any(|m| m.robot == robot && m.sequence == sequence)
        {
            return Ok(true);
        }
        std::thread::yield_now();
    }
    Ok(false)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let k = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

/// At most this many messages in flight in the windowed stream.
pub const WINDOW: usize = 64;

/// Two sessions on loopback (B connects to A): `round_trips` ping-pongs of a `DiskMessage`
/// (A publishes, B answers when it has it, A waits for the answer; both busy-poll), then
/// `burst` messages from A to B as fast as A can put them, then `burst` more with at most
/// [`WINDOW`] unreceived at any time; B drains on its own thread.
pub fn measure(round_trips: usize, burst: usize) -> AnyResult<TransportFigures> {
    if round_trips == 0 || burst == 0 {
        return Err("--round-trips and --burst must be at least 1".into());
    }
    let team = format!("team-measure-{}", std::process::id());
    let port = free_port()?;
    let mut a = ZenohTransport::open(
        &team,
        0,
        &ZenohEndpoints {
            listen: vec![endpoint(port)],
            connect: vec![],
        },
    )?;
    let mut b = ZenohTransport::open(
        &team,
        1,
        &ZenohEndpoints {
            listen: vec![endpoint(free_port()?)],
            connect: vec![endpoint(port)],
        },
    )?;
    handshake(&mut a, &mut b)?;

    let limit = Duration::from_secs(1);
    let mut rtt = Vec::with_capacity(round_trips);
    for k in 1..=round_trips as u64 {
        let sent = Instant::now();
        a.publish(&probe(0, k))?;
        if !await_message(&mut b, 0, k, limit)? {
            return Err(format!("ping {k} did not arrive within {limit:?}").into());
        }
        b.publish(&probe(1, k))?;
        if !await_message(&mut a, 1, k, limit)? {
            return Err(format!("pong {k} did not arrive within {limit:?}").into());
        }
        rtt.push(sent.elapsed().as_secs_f64() * 1e6);
    }
    rtt.sort_by(f64::total_cmp);

    let first = round_trips as u64 + 1;
    let (burst_received, burst_span, burst_put) = stream(&mut a, &mut b, first, burst, None)?;
    let first = first + burst as u64;
    let (window_received, window_span, _) = stream(&mut a, &mut b, first, burst, Some(WINDOW))?;
    Ok(TransportFigures {
        round_trips,
        rtt_p50_us: percentile(&rtt, 0.5),
        rtt_p99_us: percentile(&rtt, 0.99),
        rtt_min_us: rtt[0],
        rtt_max_us: rtt[rtt.len() - 1],
        burst,
        burst_received,
        publish_per_second: burst as f64 / burst_put,
        receive_per_second: burst_received as f64 / burst_span,
        window: WINDOW,
        window_received,
        window_per_second: window_received as f64 / window_span,
        payload_bytes: probe(0, first).to_bytes().len(),
    })
}

/// Streams `count` messages (sequences from `first`) from `a` to `b`, which drains them on
/// its own thread; with a window, `a` waits (up to 1 s) while that many are unreceived.
/// Returns (received, seconds from the first put to the last arrival, seconds to put all).
fn stream(
    a: &mut ZenohTransport,
    b: &mut ZenohTransport,
    first: u64,
    count: usize,
    window: Option<usize>,
) -> AnyResult<(usize, f64, f64)> {
    let last = first + count as u64 - 1;
    let got = AtomicUsize::new(0);
    let start = Instant::now();
    let (put, received) = std::thread::scope(|scope| {
        let got = &got;
        let receiver = scope.spawn(move || -> Result<Instant, String> {
            let mut last_arrival = Instant::now();
            let mut idle = Instant::now();
            let mut buf = Vec::new();
            // Until the last message, or 0.5 s without any.
            while idle.elapsed() < Duration::from_millis(500) {
                buf.clear();
                b.receive(&mut buf).map_err(|e| e.to_string())?;
                let fresh = buf
                    .iter()
                    .filter(|m| m.robot == 0 && m.sequence >= first)
                    .count();
                if fresh > 0 {
                    got.fetch_add(fresh, Ordering::Release);
                    last_arrival = Instant::now();
                    idle = last_arrival;
                    if buf.iter().any(|m| m.sequence == last) {
                        break;
                    }
                } else {
                    std::thread::yield_now();
                }
            }
            Ok(last_arrival)
        });
        let mut put = || -> AnyResult<f64> {
            for (k, s) in (first..=last).enumerate() {
                if let Some(w) = window {
                    let stalled = Instant::now();
                    while k - got.load(Ordering::Acquire).min(k) >= w {
                        if stalled.elapsed() > Duration::from_secs(1) {
                            return Err(format!("the window stalled at message {k}").into());
                        }
                        std::thread::yield_now();
                    }
                }
                a.publish(&probe(0, s))?;
            }
            Ok(start.elapsed().as_secs_f64())
        };
        let put = put();
        let joined = receiver
            .join()
            .map_err(|_| "the receiving thread panicked".to_owned());
        (put, joined)
    });
    let put = put?;
    let last_arrival = received??;
    let span = last_arrival.duration_since(start).as_secs_f64();
    Ok((got.into_inner(), span, put))
}

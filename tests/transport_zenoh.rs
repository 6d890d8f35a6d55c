//! Three robots' Zenoh sessions in one process, linked over TCP on 127.0.0.1 with explicit
//! endpoints (no multicast, nothing leaves the loopback): publish and receive, a malformed
//! payload skipped and counted, a departure seen through liveliness. Every wait is bounded.
#![cfg(feature = "zenoh")]

use std::net::TcpListener;
use std::time::{Duration, Instant};

use coverage_control::Error;
use coverage_control::planner::{DiskMessage, RobotId};
use coverage_control::transport::Transport;
use coverage_control::transport::zenoh::{ZenohEndpoints, ZenohTransport};
use nalgebra::{Matrix2, Point2};
use zenoh::Wait;

const TEAM: &str = "transport-test";

fn disk(robot: RobotId, sequence: u64) -> DiskMessage {
    DiskMessage {
        robot,
        sequence,
        stamp: sequence as f64 * 0.1,
        center: Point2::new(robot as f64, 2.0),
        radius: 0.25,
        confidence: 0.99,
        position_covariance: Matrix2::new(0.02, 0.001, 0.001, 0.03),
        max_speed: 0.5,
    }
}

/// A port that was free a moment ago (the OS picks it; a clash is retried by `open_team`).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("bind 127.0.0.1:0")
}

/// Three sessions, each listening on its own port and connecting to the two others.
fn open_team() -> Vec<ZenohTransport> {
    let mut last = None;
    for _attempt in 0..5 {
        let ports = [free_port(), free_port(), free_port()];
        if ports[0] == ports[1] || ports[1] == ports[2] || ports[0] == ports[2] {
            continue;
        }
        let endpoint = |p: u16| format!("tcp/127.0.0.1:{p}");
        let mut team = Vec::new();
        for (i, &port) in ports.iter().enumerate() {
            let endpoints = ZenohEndpoints {
                listen: vec![endpoint(port)],
                connect: ports
                    .iter()
                    .filter(|&&p| p != port)
                    .map(|&p| endpoint(p))
                    .collect(),
            };
            match ZenohTransport::open(TEAM, i as RobotId, &endpoints) {
                Ok(t) => team.push(t),
                Err(e) => {
                    last = Some(e);
                    break;
                }
            }
        }
        if team.len() == 3 {
            return team;
        }
    }
    panic!("could not open three sessions on loopback: {last:?}");
}

/// Polls `done` every millisecond until it holds or `limit` has passed; returns whether it held.
fn wait_until(limit: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() > limit {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn three_robots_on_loopback() {
    let opened = Instant::now();
    let mut team = open_team();
    eprintln!("three sessions opened in {:?}", opened.elapsed());

    // 1. Links and subscriptions come up asynchronously: every robot publishes each period
    // until each has heard from both others.
    let mut heard = [[false; 3]; 3];
    let mut sequence = 0;
    let meshed = Instant::now();
    let all_heard = wait_until(Duration::from_secs(5), || {
        sequence += 1;
        for (r, t) in team.iter_mut().enumerate() {
            t.publish(&disk(r as RobotId, sequence)).unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
        for (r, t) in team.iter_mut().enumerate() {
            let mut inbox = Vec::new();
            t.receive(&mut inbox).unwrap();
            for m in &inbox {
                assert_ne!(m.robot as usize, r, "a robot received its own message");
                assert_eq!(*m, disk(m.robot, m.sequence), "payload altered in transit");
                heard[r][m.robot as usize] = true;
            }
        }
        (0..3).all(|r| (0..3).all(|s| r == s || heard[r][s]))
    });
    assert!(
        all_heard,
        "not every robot heard the others within 5 s: {heard:?}"
    );
    eprintln!("all robots heard each other after {:?}", meshed.elapsed());

    // Drain what is still in flight, then time one message from robot 0 to robot 1.
    std::thread::sleep(Duration::from_millis(20));
    for t in team.iter_mut() {
        t.receive(&mut Vec::new()).unwrap();
    }
    let mut latencies = Vec::new();
    for k in 0..20 {
        let m = disk(0, 1_000 + k);
        let sent = Instant::now();
        team[0].publish(&m).unwrap();
        let mut inbox = Vec::new();
        // Busy polling (bounded to 1 s) so that the figure is the transport's, not a sleep's.
        let mut arrived = false;
        while sent.elapsed() < Duration::from_secs(1) {
            team[1].receive(&mut inbox).unwrap();
            if inbox.contains(&m) {
                arrived = true;
                break;
            }
            std::thread::yield_now();
        }
        assert!(arrived, "message {k} did not arrive within 1 s");
        latencies.push(sent.elapsed());
    }
    latencies.sort();
    eprintln!(
        "publish → receive, 20 messages, busy polling: median {:?}, max {:?}",
        latencies[10], latencies[19]
    );

    // 2. Garbage on robot 0's key, and a valid message from robot 2 put on robot 0's key: both
    // are skipped and counted; the valid message published after them still arrives.
    let key = format!("coverage/{TEAM}/0/disk");
    team[0].session().put(&key, vec![1u8, 2, 3]).wait().unwrap();
    team[0]
        .session()
        .put(&key, disk(2, 7).to_bytes())
        .wait()
        .unwrap();
    let after = disk(0, 5_000);
    team[0].publish(&after).unwrap();
    let before = team[1].decode_errors();
    let mut inbox = Vec::new();
    let arrived = wait_until(Duration::from_secs(2), || {
        team[1].receive(&mut inbox).unwrap();
        inbox.contains(&after)
    });
    assert!(
        arrived,
        "the valid message after the garbage did not arrive"
    );
    assert_eq!(inbox, [after], "only the valid message is delivered");
    assert_eq!(team[1].decode_errors() - before, 2);

    // 3. Robot 2 closes its session: the others see it leave, through liveliness.
    let closed = Instant::now();
    drop(team.pop());
    let mut gone = [Vec::new(), Vec::new()];
    let seen = wait_until(Duration::from_secs(5), || {
        for (t, g) in team.iter_mut().zip(gone.iter_mut()) {
            t.departed(g).unwrap();
        }
        gone.iter().all(|g| g.contains(&2))
    });
    assert!(seen, "departure not seen within 5 s: {gone:?}");
    assert!(gone.iter().all(|g| g == &[2]), "{gone:?}");
    eprintln!("departure seen after {:?}", closed.elapsed());

    // 4. Close the remaining sessions.
    drop(team);
}

#[test]
fn bad_team_names_and_endpoints_are_errors() {
    let local = ZenohEndpoints::default();
    for team in ["", "a/b", "a*", "$x", "a#b", "q?", "@admin"] {
        assert!(
            matches!(
                ZenohTransport::open(team, 0, &local),
                Err(Error::InvalidParameter { .. })
            ),
            "{team:?}"
        );
    }
    let bad = ZenohEndpoints {
        listen: vec!["not an endpoint".into()],
        connect: vec![],
    };
    assert!(ZenohTransport::open("lab", 0, &bad).is_err());
}

//! A team exchanging disks over the in-memory bus, as a simulation would drive it: each
//! robot publishes once per period, keeps the newest message per neighbour by sequence, and
//! drops neighbours reported as departed.

use std::collections::BTreeMap;

use coverage_control::planner::{DiskMessage, RobotId};
use coverage_control::transport::{BusOptions, MemoryBus, MemoryEndpoint, Transport};
use nalgebra::{Matrix2, Point2};

fn disk(robot: RobotId, sequence: u64, stamp: f64) -> DiskMessage {
    DiskMessage {
        robot,
        sequence,
        stamp,
        center: Point2::new(robot as f64, 1.0),
        radius: 0.2,
        confidence: 0.99,
        position_covariance: Matrix2::identity() * 0.01,
        max_speed: 0.5,
    }
}

struct Robot {
    link: MemoryEndpoint,
    known: BTreeMap<RobotId, DiskMessage>,
}

impl Robot {
    fn update(&mut self) {
        let mut inbox = Vec::new();
        self.link.receive(&mut inbox).unwrap();
        for m in inbox {
            let newer = self
                .known
                .get(&m.robot)
                .is_none_or(|k| m.sequence > k.sequence);
            if newer {
                self.known.insert(m.robot, m);
            }
        }
        let mut gone = Vec::new();
        self.link.departed(&mut gone).unwrap();
        for r in gone {
            self.known.remove(&r);
        }
    }
}

#[test]
fn lossy_delayed_team_keeps_fresh_views_and_forgets_the_departed() {
    let period = 0.1;
    let bus = MemoryBus::new(BusOptions {
        delay: 0.15,
        loss: 0.2,
        seed: 9,
    })
    .unwrap();
    let mut team: Vec<Robot> = (0..5)
        .map(|r| Robot {
            link: bus.endpoint(r).unwrap(),
            known: BTreeMap::new(),
        })
        .collect();
    let mut worst_age: f64 = 0.0;
    for step in 0..200u64 {
        let now = step as f64 * period;
        bus.set_time(now).unwrap();
        for (r, robot) in team.iter_mut().enumerate() {
            robot.link.publish(&disk(r as RobotId, step, now)).unwrap();
        }
        for robot in team.iter_mut() {
            robot.update();
        }
        if step >= 20 {
            for (r, robot) in team.iter().enumerate() {
                assert_eq!(
                    robot.known.len(),
                    4,
                    "robot {r} misses a neighbour at step {step}"
                );
                assert!(!robot.known.contains_key(&(r as RobotId)));
                for m in robot.known.values() {
                    worst_age = worst_age.max(now - m.stamp);
                    // The grown disk is what the receiver plans with.
                    let grown = m.grown_radius(now, 0.0).unwrap();
                    assert!(grown >= m.radius + m.max_speed * 0.15 - 1e-12);
                }
            }
        }
    }
    // Delay 0.15 s, so at least 2 periods old; with 20 % loss a few more in a row are lost
    // now and then, but over 200 steps never 10 in a row (0.2^10 ≈ 1e-7 per chance).
    assert!((0.2 - 1e-9..1.2).contains(&worst_age), "{worst_age}");

    // Robot 4 leaves: the others forget it, and stop hearing from it.
    let leaving = team.pop().unwrap();
    drop(leaving);
    for robot in team.iter_mut() {
        robot.update();
        assert_eq!(robot.known.keys().copied().collect::<Vec<_>>().len(), 3);
        assert!(!robot.known.contains_key(&4));
    }
    assert_eq!(bus.members(), [0, 1, 2, 3]);
}

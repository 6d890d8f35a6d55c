//! The on-board planner: the same law as the team planner, the staleness rule, certification
//! by communication range, and the neighbour table.

#![cfg(feature = "scenario")]

use coverage_control::coverage::Uniform;
use coverage_control::geometry::{ConvexPolygon, Disk, guaranteed_cells};
use coverage_control::planner::{
    Agent, AgentInput, AgentOptions, DiskMessage, Localization, LocalizationInput, Planner,
    RobotInput, StepInput,
};
use coverage_control::sim::Scenario;
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use proptest::prelude::*;

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn agents_with_every_message_give_the_team_planners_commands() -> TestResult {
    let mut s = Scenario::paper();
    s.robots.count = 8;
    let mut team = s.guaranteed_planner()?;
    let mut agents = s.agents(AgentOptions::default())?;
    let mut world = s.world()?;
    let ids = team.robot_ids();
    let mut odometry = vec![Vector2::zeros(); ids.len()];
    let mut worst: f64 = 0.0;
    for step in 0..80 {
        let observations = world.sense();
        let input = StepInput {
            dt: s.dt,
            robots: ids
                .iter()
                .zip(&observations)
                .zip(&odometry)
                .map(|((&id, obs), u)| RobotInput {
                    id,
                    odometry: *u,
                    observations: obs.clone(),
                })
                .collect(),
        };
        let out = team.step(&input)?;
        let now = s.dt * (step + 1) as f64;
        // Every message delivered at once: all localise, then all plan.
        let mut messages = Vec::new();
        for (k, a) in agents.iter_mut().enumerate() {
            messages.push(a.localize(
                now,
                s.dt,
                LocalizationInput::Odometry {
                    odometry: odometry[k],
                    observations: &observations[k],
                },
            )?);
        }
        for (k, a) in agents.iter_mut().enumerate() {
            let o = a.plan(&messages, &[])?;
            let (c, t) = (&o.command, &out.commands[k]);
            let r = &o.report.robot;
            let tr = &out.reports[k];
            assert_eq!(c.id, t.id);
            assert_eq!(r.pose, tr.pose, "the filters see the same data");
            assert_eq!(r.disk, tr.disk);
            for (a, b) in [
                (c.linear, t.linear),
                (c.angular, t.angular),
                (c.velocity.x, t.velocity.x),
                (c.velocity.y, t.velocity.y),
                (r.cell.area(), tr.cell.area()),
                (r.target.x, tr.target.x),
                (r.target.y, tr.target.y),
                (r.centroid_error_bound, tr.centroid_error_bound),
                (r.expected_cost, tr.expected_cost),
            ] {
                worst = worst.max((a - b).abs());
                assert!(close(a, b, 1e-12), "step {step} robot {k}: {a} vs {b}");
            }
            assert!(o.report.certified);
            assert_eq!(o.report.neighbours.len(), ids.len() - 1);
            assert!(o.report.neighbours.iter().all(|n| n.age == 0.0));
        }
        odometry = world.advance(&out.commands, s.dt)?;
    }
    eprintln!("largest difference agent vs team over 80 steps: {worst:e}");
    Ok(())
}

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap()
}

fn external_agent(id: u32, x: f64, y: f64, options: AgentOptions) -> Agent<Uniform> {
    Agent::new(
        id,
        region(),
        Uniform::new(),
        Localization::External {
            pose: Vector3::new(x, y, 0.0),
            covariance: Matrix3::identity() * 1e-3,
        },
        options,
    )
    .unwrap()
}

fn at(x: f64, y: f64) -> LocalizationInput<'static> {
    LocalizationInput::External {
        pose: Vector3::new(x, y, 0.0),
        covariance: Matrix3::identity() * 1e-3,
    }
}

fn message(robot: u32, sequence: u64, stamp: f64, x: f64, y: f64, radius: f64) -> DiskMessage {
    DiskMessage {
        robot,
        sequence,
        stamp,
        center: Point2::new(x, y),
        radius,
        confidence: 0.99,
        position_covariance: Matrix2::identity() * (radius * radius / 9.21),
        max_speed: 0.5,
    }
}

#[test]
fn a_silent_neighbour_is_grown_never_dropped_and_forgotten_only_when_it_leaves() -> TestResult {
    let options = AgentOptions {
        clock_skew: 0.05,
        ..AgentOptions::default()
    };
    let mut a = external_agent(0, 3.0, 5.0, options);
    let first = [message(1, 5, 1.0, 6.0, 5.0, 0.2)];
    let input = |now, messages: &'static [DiskMessage], departed: &'static [u32]| AgentInput {
        now,
        dt: 0.1,
        localization: at(3.0, 5.0),
        messages,
        departed,
    };
    let out = a.step(&AgentInput {
        messages: &first,
        ..input(1.0, &[], &[])
    })?;
    let area_fresh = out.report.robot.cell.area();
    assert!((out.report.neighbours[0].radius - (0.2 + 0.5 * 0.05)).abs() < 1e-12);
    // Silence: the neighbour stays, its disk grows at its speed bound, our cell shrinks.
    let mut last_area = area_fresh;
    for k in 1..=10 {
        let now = 1.0 + 0.1 * f64::from(k);
        let out = a.step(&input(now, &[], &[]))?;
        let n = out.report.neighbours[0];
        assert_eq!(n.id, 1);
        assert!((n.age - (now - 1.0 + 0.05)).abs() < 1e-12);
        assert!((n.radius - (0.2 + 0.5 * (now - 1.0 + 0.05))).abs() < 1e-12);
        let area = out.report.robot.cell.area();
        assert!(area < last_area);
        last_area = area;
    }
    // An older or repeated sequence is ignored; a newer one replaces the disk.
    let old = [
        message(1, 4, 2.0, 1.0, 1.0, 0.1),
        message(1, 5, 2.0, 1.0, 1.0, 0.1),
    ];
    let out = a.step(&AgentInput {
        messages: &old,
        ..input(2.1, &[], &[])
    })?;
    assert_eq!(out.report.stale_messages, 2);
    assert_eq!(a.neighbours().next().unwrap().center, Point2::new(6.0, 5.0));
    let newer = [
        message(1, 9, 2.2, 6.5, 5.0, 0.2),
        message(0, 99, 2.2, 0.0, 0.0, 0.1),
    ];
    let out = a.step(&AgentInput {
        messages: &newer,
        ..input(2.2, &[], &[])
    })?;
    assert_eq!(out.report.stale_messages, 1, "its own id is ignored");
    assert!(
        out.report.robot.cell.area() > area_fresh,
        "the neighbour moved away"
    );
    // Invalid messages are counted, never fatal.
    let mut bad = message(2, 1, 2.3, f64::NAN, 5.0, 0.2);
    let bad2 = DiskMessage {
        radius: -1.0,
        ..message(3, 1, 2.3, 5.0, 5.0, 0.2)
    };
    let bad_list = Box::leak(Box::new([bad, bad2]));
    let out = a.step(&AgentInput {
        messages: bad_list,
        ..input(2.3, &[], &[])
    })?;
    assert_eq!(out.report.invalid_messages, 2);
    assert_eq!(out.report.neighbours.len(), 1);
    // Leaving: forgotten, and the report says so; a message after leaving is ignored.
    bad.center.x = 7.0;
    let out = a.step(&AgentInput {
        messages: Box::leak(Box::new([message(1, 10, 2.4, 6.5, 5.0, 0.2)])),
        ..input(2.4, &[], &[1])
    })?;
    assert_eq!(out.report.forgotten, vec![1]);
    assert!(out.report.neighbours.is_empty());
    assert_eq!(out.message.robot, 0);
    assert!(out.message.sequence > 0);
    Ok(())
}

#[test]
fn a_failed_step_leaves_the_agent_as_it_was() {
    let mut a = external_agent(0, 3.0, 5.0, AgentOptions::default());
    let before = a.clone();
    let wrong = LocalizationInput::Odometry {
        odometry: Vector2::zeros(),
        observations: &[],
    };
    let input = AgentInput {
        now: 1.0,
        dt: 0.1,
        localization: wrong,
        messages: &[],
        departed: &[],
    };
    assert!(a.step(&input).is_err());
    let nan = AgentInput {
        localization: LocalizationInput::External {
            pose: Vector3::new(f64::NAN, 0.0, 0.0),
            covariance: Matrix3::identity(),
        },
        ..input
    };
    assert!(a.step(&nan).is_err());
    assert!(a.step(&AgentInput { dt: 0.0, ..input }).is_err());
    assert!(a.plan(&[], &[]).is_err(), "plan needs a localize first");
    let mut twin = before.clone();
    let good = AgentInput {
        localization: at(3.0, 5.0),
        ..input
    };
    assert_eq!(a.step(&good).unwrap(), twin.step(&good).unwrap());
}

#[test]
fn a_cell_the_range_cannot_certify_is_limited_to_what_it_can() -> TestResult {
    // A 5 × 5 lattice; robot 12 in the middle hears only robots within ρ of it.
    let r = 0.1;
    let centres: Vec<Point2<f64>> = (0..25)
        .map(|k| Point2::new(1.0 + 2.0 * f64::from(k % 5), 1.0 + 2.0 * f64::from(k / 5)))
        .collect();
    let disks: Vec<Disk> = centres.iter().map(|c| Disk::new(*c, r).unwrap()).collect();
    let truth = guaranteed_cells(&region(), &disks, 5e-3)?;
    for (rho, expect_certified) in [(10.0, true), (2.5, false), (1.2, false)] {
        let options = AgentOptions {
            communication_range: Some(rho),
            unheard_radius: r,
            ..AgentOptions::default()
        };
        let mut a = external_agent(12, centres[12].x, centres[12].y, options);
        // Covariance giving radius r at 0.99.
        let q = coverage_control::estimation::chi_squared_2_quantile(0.99)?;
        let cov = Matrix3::from_diagonal(&Vector3::new(r * r / q, r * r / q, 1e-4));
        let heard: Vec<DiskMessage> = (0..25)
            .filter(|&k| k != 12 && (centres[k] - centres[12]).norm() <= rho)
            .map(|k| message(k as u32, 1, 1.0, centres[k].x, centres[k].y, r))
            .collect();
        let out = a.step(&AgentInput {
            now: 1.0,
            dt: 0.1,
            localization: LocalizationInput::External {
                pose: Vector3::new(centres[12].x, centres[12].y, 0.0),
                covariance: cov,
            },
            messages: &heard,
            departed: &[],
        })?;
        let rep = &out.report;
        assert_eq!(rep.certified, expect_certified, "ρ = {rho}");
        let limit = rep.certified_radius.unwrap();
        assert!((limit - 0.5 * (rho - 2.0 * r)).abs() < 1e-6);
        // Never over-claimed: the cell steered by lies inside the gV of the whole team.
        let full = &truth[12];
        for v in rep.robot.cell.vertices() {
            assert!(
                full.contains(v) || distance_to_polygon(full.vertices(), v) < 1e-9,
                "ρ = {rho}: {v} outside the true gV"
            );
            if !expect_certified {
                assert!((v - centres[12]).norm() <= limit + 1e-12);
            }
        }
        if expect_certified {
            assert!((rep.robot.cell.area() - full.area()).abs() < 1e-9);
        }
    }
    Ok(())
}

/// Distance from `p` to the boundary of a polygon.
fn distance_to_polygon(vertices: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|k| {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - p).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The staleness rule on sampled true positions: a robot that starts anywhere in its disk
    /// and then moves along any path no faster than its bound stays in the grown disk, for any
    /// clock skew within the bound.
    #[test]
    fn a_grown_disk_holds_every_path_within_the_speed_bound(
        (cx, cy, r) in (-5.0..5.0f64, -5.0..5.0f64, 0.0..2.0f64),
        (u, angle) in (0.0..1.0f64, 0.0..std::f64::consts::TAU),
        v_max in 0.0..3.0f64,
        legs in prop::collection::vec((0.0..1.0f64, 0.0..std::f64::consts::TAU, 0.0..1.0f64), 1..8),
        (skew, true_skew) in (0.0..0.2f64, -1.0..1.0f64),
    ) {
        let m = DiskMessage {
            robot: 1,
            sequence: 1,
            stamp: 10.0,
            center: Point2::new(cx, cy),
            radius: r,
            confidence: 0.99,
            position_covariance: Matrix2::identity(),
            max_speed: v_max,
        };
        // A true start in the disk (uniform by area), then legs of random duration, heading
        // and speed ≤ v_max.
        let rho = r * u.sqrt();
        let mut p = m.center + Vector2::new(angle.cos(), angle.sin()) * rho;
        let mut t = m.stamp;
        for (dt, heading, speed) in legs {
            p += Vector2::new(heading.cos(), heading.sin()) * (speed * v_max * dt);
            t += dt;
            // The receiver's clock reads `t` shifted by at most the skew bound.
            let now = t + true_skew * skew;
            let grown = m.grown_radius(now, skew).unwrap();
            prop_assert!((p - m.center).norm() <= grown * (1.0 + 1e-12) + 1e-12,
                "{} > {grown}", (p - m.center).norm());
        }
    }
}

#[test]
fn a_step_that_fails_after_localising_puts_the_filter_back() {
    use coverage_control::coverage::from_fn;
    use coverage_control::estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    let fail = Arc::new(AtomicBool::new(false));
    let switch = fail.clone();
    let density = from_fn(move |q: &Point2<f64>| {
        if switch.load(Ordering::Relaxed) {
            f64::NAN
        } else {
            (-((q.x - 2.0).powi(2) + (q.y - 2.0).powi(2)) / 25.0).exp()
        }
    });
    let slam = EkfSlam::new(
        Vector3::new(6.0, 6.0, 0.3),
        Matrix3::identity() * 1e-3,
        Unicycle::new(Matrix2::identity() * 1e-4).unwrap(),
        RangeBearing::new(Matrix2::identity() * 1e-3, 5.0, std::f64::consts::TAU).unwrap(),
        SlamOptions::default(),
    )
    .unwrap();
    let options = AgentOptions {
        coverage: coverage_control::planner::GuaranteedCoverageOptions {
            moment_tolerance: 1e-6,
            ..Default::default()
        },
        ..AgentOptions::default()
    };
    let mut a = Agent::new(
        0,
        region(),
        density,
        Localization::Slam(Box::new(slam)),
        options,
    )
    .unwrap();
    let obs = [Observation::new(2.0, 0.2, 4)];
    let input = |now| AgentInput {
        now,
        dt: 0.1,
        localization: LocalizationInput::Odometry {
            odometry: Vector2::new(0.3, 0.1),
            observations: &obs,
        },
        messages: &[],
        departed: &[],
    };
    a.step(&input(0.1)).unwrap();
    let mut twin = a.clone();
    fail.store(true, Ordering::Relaxed);
    assert!(a.step(&input(0.2)).is_err());
    fail.store(false, Ordering::Relaxed);
    // The failed period left no trace: the filter (its new landmark included) is back.
    let (Localization::Slam(x), Localization::Slam(y)) = (a.localization(), twin.localization())
    else {
        unreachable!()
    };
    assert_eq!(x.state(), y.state());
    assert_eq!(x.covariance(), y.covariance());
    assert_eq!(x.landmark_count(), y.landmark_count());
    assert_eq!(
        a.step(&input(0.2)).unwrap(),
        twin.step(&input(0.2)).unwrap()
    );
}

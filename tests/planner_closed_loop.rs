//! Closed-loop behaviour of the planners on the paper's scenario, driven through `sim`.

use coverage_control::Error;
use coverage_control::estimation::Observation;
use coverage_control::geometry::{Disk, dual_guaranteed_cell, guaranteed_cell};
use coverage_control::planner::{Planner, RobotInput, StepInput};
use coverage_control::sim::{History, Scenario};
use nalgebra::{Matrix3, Point2, Vector2, Vector3};

fn short_paper(steps: usize) -> Scenario {
    Scenario {
        steps,
        ..Scenario::paper()
    }
}

/// The largest relative change of the true cost over the last `window` steps.
fn tail_spread(h: &History, window: usize) -> f64 {
    let c = h.true_costs();
    let tail = &c[c.len() - window..];
    let hi = tail.iter().cloned().fold(f64::MIN, f64::max);
    let lo = tail.iter().cloned().fold(f64::MAX, f64::min);
    (hi - lo) / lo
}

fn idle_input(p: &dyn Planner, dt: f64) -> StepInput {
    StepInput {
        dt,
        robots: p
            .robot_ids()
            .iter()
            .map(|&id| RobotInput::new(id, Vector2::zeros()))
            .collect(),
    }
}

#[test]
fn proposed_method_lowers_the_true_cost_and_settles() {
    let s = short_paper(250);
    let h = s.run_guaranteed().unwrap();
    let c = h.true_costs();
    assert!(
        c[c.len() - 1] < 0.85 * c[0],
        "cost {} -> {}",
        c[0],
        c[c.len() - 1]
    );
    assert!(
        tail_spread(&h, 50) < 0.01,
        "still moving: {}",
        tail_spread(&h, 50)
    );
    assert!(h.settling_step(0.01).unwrap() < 200);
    // Robots stay in the region all along.
    let region = s.region().unwrap();
    for step in &h.steps {
        for p in &step.true_poses {
            assert!(region.contains(&Point2::new(p.x, p.y)));
        }
    }
}

#[test]
fn lloyd_baseline_lowers_the_true_cost() {
    let h = short_paper(250).run_lloyd().unwrap();
    let c = h.true_costs();
    assert!(c[c.len() - 1] < 0.85 * c[0]);
    assert!(h.steps.iter().all(|s| s.bounds.iter().all(|&b| b == 0.0)));
}

#[test]
fn uncertainty_stays_bounded_with_landmarks_and_grows_without() {
    let s = short_paper(300);
    let with = s.run_guaranteed().unwrap().mean_radii();
    let mut blind = s.clone();
    blind.planner.use_landmarks = false;
    let without = blind.run_guaranteed().unwrap().mean_radii();
    let (mid, end) = (with.len() / 2, with.len() - 1);
    // With landmarks: bounded, and no longer growing in the second half.
    let max = with.iter().cloned().fold(0.0, f64::max);
    assert!(max < 0.5, "max {max}");
    assert!(
        with[end] < 1.2 * with[mid],
        "{} vs {}",
        with[end],
        with[mid]
    );
    // Odometry only: never shrinks, and ends well past the landmark case.
    assert!(without.windows(2).all(|w| w[1] >= w[0] - 1e-12));
    assert!(
        without[end] > 1.5 * with[end],
        "{} vs {}",
        without[end],
        with[end]
    );
    assert!(
        without[end] > 1.5 * without[0],
        "{} vs {}",
        without[end],
        without[0]
    );
}

#[test]
fn true_positions_lie_in_their_disks_at_the_stated_rate() {
    // Known and unknown associations; the disk is built for 99 %.
    for known_ids in [true, false] {
        let mut s = short_paper(200);
        s.landmarks.known_ids = known_ids;
        let h = s.run_guaranteed().unwrap();
        let rate = h.disk_hit_rate();
        // 1,600 robot-steps: a 99 % disk would fall below 97 % with negligible probability.
        assert!(rate >= 0.97, "known_ids = {known_ids}: {rate}");
    }
}

#[test]
fn reports_match_the_per_robot_geometry() {
    let s = short_paper(5);
    let mut planner = s.guaranteed_planner().unwrap();
    let out = planner.step(&idle_input(&planner, s.dt)).unwrap();
    let disks: Vec<Disk> = out.reports.iter().map(|r| r.disk).collect();
    let region = s.region().unwrap();
    for (i, r) in out.reports.iter().enumerate() {
        let gv = guaranteed_cell(i, &region, &disks, s.planner.arc_tolerance).unwrap();
        let dgv = dual_guaranteed_cell(i, &region, &disks, s.planner.arc_tolerance).unwrap();
        assert!((gv.area() - r.cell.area()).abs() < 1e-9);
        assert!((dgv.area() - r.outer_cell.as_ref().unwrap().area()).abs() < 1e-9);
        assert!(r.centroid_error_bound >= 0.0 && r.centroid_error_bound <= dgv.diameter());
        let c = out.commands[i];
        assert!(c.linear.is_finite() && c.angular.is_finite());
        assert!(c.linear.abs() <= s.planner.max_speed + 1e-12);
    }
}

#[test]
fn empty_guaranteed_cell_gets_a_finite_command_away_from_the_crowd() {
    let s = Scenario::from_toml_str(
        "[robots]\nposes = [[5.0, 5.0, 0.0], [5.3, 5.0, 0.0]]\ninitial_std = [0.3, 0.3, 0.05]\n",
    )
    .unwrap();
    let mut planner = s.guaranteed_planner().unwrap();
    let out = planner.step(&idle_input(&planner, s.dt)).unwrap();
    for (r, c) in out.reports.iter().zip(&out.commands) {
        assert!(
            r.cell.is_empty(),
            "disks of radius {} overlap",
            r.disk.radius()
        );
        assert!(r.centroid.is_none());
        assert!(c.linear.is_finite() && c.angular.is_finite() && c.velocity.norm() > 0.0);
        assert!(r.outer_cell.as_ref().unwrap().contains(&r.target));
        // The fallback target lies on the robot's own side of the bisector.
        let other = out.reports.iter().find(|o| o.id != r.id).unwrap();
        let (me, them) = (r.disk.center(), other.disk.center());
        assert!((r.target - me).norm() < (r.target - them).norm());
    }
    // The two robots are pushed apart.
    let (v0, v1) = (out.commands[0].velocity, out.commands[1].velocity);
    let apart = out.reports[1].disk.center() - out.reports[0].disk.center();
    assert!((v1 - v0).dot(&apart) > 0.0);
}

#[test]
fn robots_join_and_leave_between_steps() {
    let s = short_paper(1);
    let mut planner = s.guaranteed_planner().unwrap();
    let out = planner.step(&idle_input(&planner, 0.1)).unwrap();
    assert_eq!(out.commands.len(), 8);
    planner.remove_robot(3).unwrap();
    let out = planner.step(&idle_input(&planner, 0.1)).unwrap();
    assert_eq!(out.commands.len(), 7);
    planner
        .add_robot(42, Vector3::new(9.0, 1.0, 0.0), Matrix3::identity() * 1e-3)
        .unwrap();
    let out = planner.step(&idle_input(&planner, 0.1)).unwrap();
    assert_eq!(out.commands.len(), 8);
    assert!(out.reports.iter().any(|r| r.id == 42));
    assert!(planner.remove_robot(3).is_err());
    assert!(
        planner
            .add_robot(42, Vector3::zeros(), Matrix3::zeros())
            .is_err()
    );
}

#[test]
fn a_robot_missing_from_the_input_is_predicted_and_still_commanded() {
    let s = short_paper(1);
    for lloyd in [false, true] {
        let (mut left_out, mut silent): (Box<dyn Planner>, Box<dyn Planner>) = if lloyd {
            (
                Box::new(s.lloyd_planner().unwrap()),
                Box::new(s.lloyd_planner().unwrap()),
            )
        } else {
            (
                Box::new(s.guaranteed_planner().unwrap()),
                Box::new(s.guaranteed_planner().unwrap()),
            )
        };
        let input = |without: Option<u32>, held: Vector2<f64>| StepInput {
            dt: 0.1,
            robots: (0..8)
                .filter(|&id| Some(id) != without)
                .map(|id| {
                    RobotInput::new(
                        id,
                        if id == 2 {
                            held
                        } else {
                            Vector2::new(0.2, 0.1)
                        },
                    )
                })
                .collect(),
        };
        let mut held = Vector2::zeros();
        for _ in 0..3 {
            let a = left_out.step(&input(Some(2), held)).unwrap();
            let b = silent.step(&input(None, held)).unwrap();
            // Robot 2 comes last, marked missing, with the belief and command of a robot that
            // reported its last command as odometry and saw nothing.
            held = b.commands[2].control();
            assert_eq!(a.commands.len(), 8);
            assert_eq!(a.reports[7].id, 2);
            assert!(a.reports[7].missing);
            assert!(a.reports[..7].iter().all(|r| !r.missing));
            let mut reordered = b.clone();
            let (cmd, mut rep) = (reordered.commands.remove(2), reordered.reports.remove(2));
            rep.missing = true;
            reordered.commands.push(cmd);
            reordered.reports.push(rep);
            assert_eq!(a.commands, reordered.commands);
            assert_eq!(a.reports, reordered.reports);
        }
    }
    // An id that never joined is still an error.
    let mut planner = s.guaranteed_planner().unwrap();
    assert!(
        planner
            .step(&StepInput {
                dt: 0.1,
                robots: vec![RobotInput::new(99, Vector2::zeros())]
            })
            .is_err()
    );
}

#[test]
fn bad_input_is_rejected_before_any_state_changes() {
    let s = short_paper(1);
    let mut spoiled = s.guaranteed_planner().unwrap();
    let mut clean = s.guaranteed_planner().unwrap();
    let good = StepInput {
        dt: 0.1,
        robots: (0..8)
            .map(|id| RobotInput::new(id, Vector2::new(0.2, 0.1)))
            .collect(),
    };
    let mut unknown = good.clone();
    unknown.robots[2].id = 99;
    assert!(spoiled.step(&unknown).is_err());
    let mut twice = good.clone();
    twice.robots[3].id = 4;
    assert!(spoiled.step(&twice).is_err());
    // A huge odometry (a unit error) is refused before any filter moves, naming the robot:
    // the planner is not left with a diverged filter.
    let mut huge = good.clone();
    huge.robots[5].odometry.x = 1e155;
    let e = spoiled.step(&huge).unwrap_err();
    assert!(e.to_string().contains("robot 5"), "{e}");
    let mut nan = good.clone();
    nan.robots[7].odometry.x = f64::NAN;
    assert!(matches!(spoiled.step(&nan), Err(Error::NonFinite { .. })));
    let mut negative = good.clone();
    negative.robots[5]
        .observations
        .push(Observation::new(-1.0, 0.0, 0));
    assert!(spoiled.step(&negative).is_err());
    let zero_dt = StepInput {
        dt: 0.0,
        ..good.clone()
    };
    assert!(spoiled.step(&zero_dt).is_err());
    // The spoiled planner behaves exactly as one that never saw the bad input.
    assert_eq!(spoiled.step(&good).unwrap(), clean.step(&good).unwrap());
}

#[test]
fn a_step_that_fails_on_the_density_changes_nothing() {
    use coverage_control::coverage::from_fn;
    use coverage_control::planner::{GuaranteedCoverage, GuaranteedCoverageOptions};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    let s = short_paper(1);
    let fail = Arc::new(AtomicBool::new(false));
    let switch = fail.clone();
    let density = from_fn(move |q: &nalgebra::Point2<f64>| {
        if switch.load(Ordering::Relaxed) {
            f64::NAN
        } else {
            (-((q.x - 2.0).powi(2) + (q.y - 2.0).powi(2)) / 25.0).exp()
        }
    });
    let twin_density = from_fn(|q: &nalgebra::Point2<f64>| {
        (-((q.x - 2.0).powi(2) + (q.y - 2.0).powi(2)) / 25.0).exp()
    });
    let options = GuaranteedCoverageOptions {
        moment_tolerance: 1e-6,
        ..GuaranteedCoverageOptions::default()
    };
    let make = |d| {
        GuaranteedCoverage::new(
            s.region().unwrap(),
            d,
            s.motion().unwrap(),
            s.sensor().unwrap(),
            options.clone(),
        )
    };
    let mut flaky = make(density).unwrap();
    let mut twin = GuaranteedCoverage::new(
        s.region().unwrap(),
        twin_density,
        s.motion().unwrap(),
        s.sensor().unwrap(),
        options.clone(),
    )
    .unwrap();
    for p in [
        &mut flaky as &mut dyn Planner,
        &mut twin as &mut dyn Planner,
    ] {
        p.add_robot(0, Vector3::new(8.0, 8.0, 0.0), Matrix3::identity() * 1e-3)
            .unwrap();
        p.add_robot(1, Vector3::new(6.0, 9.0, 1.0), Matrix3::identity() * 1e-3)
            .unwrap();
        p.add_robot(2, Vector3::new(3.0, 7.0, 2.0), Matrix3::identity() * 1e-3)
            .unwrap();
    }
    let input = StepInput {
        dt: 0.1,
        robots: (0..3)
            .map(|id| RobotInput {
                id,
                odometry: Vector2::new(0.3, 0.1),
                observations: vec![Observation::new(2.0, 0.3, id as usize)],
            })
            .collect(),
    };
    assert_eq!(flaky.step(&input).unwrap(), twin.step(&input).unwrap());
    fail.store(true, Ordering::Relaxed);
    assert!(flaky.step(&input).is_err());
    fail.store(false, Ordering::Relaxed);
    // The failed step left no trace: filters (landmarks included), momentum and commands.
    for _ in 0..2 {
        assert_eq!(flaky.step(&input).unwrap(), twin.step(&input).unwrap());
    }
}

/// Runs the scenario's world with two copies of a planner, one through `step`, the other
/// through `step_into` into one reused output, with a robot leaving, one joining and a bad
/// input on the way; every output must agree bit for bit, and the failed call must leave the
/// reused output as it was.
fn step_into_matches_step<P: Planner>(s: &Scenario, make: impl Fn() -> P) {
    let (mut plain, mut reusing) = (make(), make());
    let mut world = s.world().unwrap();
    let mut out = coverage_control::planner::StepOutput::default();
    let mut odometry = vec![Vector2::zeros(); s.robots.count];
    for k in 0..30 {
        if k == 10 {
            for p in [&mut plain as &mut dyn Planner, &mut reusing] {
                p.remove_robot(7).unwrap();
            }
        }
        if k == 20 {
            for p in [&mut plain as &mut dyn Planner, &mut reusing] {
                let pose = Vector3::new(9.0, 1.0, 0.0);
                p.add_robot(42, pose, Matrix3::identity() * 1e-3).unwrap();
            }
        }
        let robots: Vec<RobotInput> = plain
            .robot_ids()
            .into_iter()
            .zip(world.sense())
            .zip(&odometry)
            .map(|((id, observations), u)| RobotInput {
                observations,
                ..RobotInput::new(id, *u)
            })
            .collect();
        let input = StepInput { dt: s.dt, robots };
        if k == 15 {
            let before = out.clone();
            let bad = StepInput {
                dt: -1.0,
                ..input.clone()
            };
            assert!(plain.step(&bad).is_err());
            assert!(reusing.step_into(&bad, &mut out).is_err());
            assert_eq!(out, before);
        }
        let expected = plain.step(&input).unwrap();
        reusing.step_into(&input, &mut out).unwrap();
        assert_eq!(out, expected, "step {k}");
        // The world moves while the team is the world's; after that the robots idle in it.
        odometry = if k < 9 {
            world.advance(&expected.commands, s.dt).unwrap()
        } else {
            vec![Vector2::zeros(); plain.robot_ids().len() + 1]
        };
    }
}

#[test]
fn step_into_a_reused_output_gives_the_bits_of_step() {
    let s = short_paper(30);
    step_into_matches_step(&s, || s.lloyd_planner().unwrap());
    step_into_matches_step(&s, || s.guaranteed_planner().unwrap());
    let mut safe = s.clone();
    safe.planner.law = coverage_control::planner::CoverageLaw::SafePower;
    step_into_matches_step(&safe, || safe.guaranteed_planner().unwrap());
}

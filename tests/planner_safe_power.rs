//! `CoverageLaw::SafePower`: Lloyd on the estimates when the robots are equally sure, every
//! commanded next mean in gV ⊖ (r + b), no collisions in a closed loop built by hand, and
//! on-board agents that give the team planner's commands bit for bit.

#![cfg(feature = "scenario")]

use coverage_control::coverage::{Gaussian, moments};
use coverage_control::estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle};
use coverage_control::geometry::{Cell, ConvexPolygon, convex_depth, shrink_convex, voronoi_cells};
use coverage_control::planner::{
    Agent, AgentOptions, CoverageLaw, GuaranteedCoverage, GuaranteedCoverageOptions, Localization,
    LocalizationInput, Planner, RobotInput, StepInput, StepOutput,
};
use coverage_control::sim::World;
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use proptest::prelude::*;

type TestResult = Result<(), Box<dyn std::error::Error>>;

const DT: f64 = 0.1;

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap()
}

fn density() -> Gaussian {
    Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt()).unwrap()
}

fn motion() -> Unicycle {
    Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
        0.05_f64.powi(2),
        0.05_f64.powi(2),
    )))
    .unwrap()
}

fn sensor() -> RangeBearing {
    RangeBearing::new(
        Matrix2::from_diagonal(&Vector2::new(0.05_f64.powi(2), 0.02_f64.powi(2))),
        3.0,
        std::f64::consts::TAU,
    )
    .unwrap()
}

fn safe_power(body_radius: f64) -> GuaranteedCoverageOptions {
    GuaranteedCoverageOptions {
        law: CoverageLaw::SafePower,
        body_radius,
        ..GuaranteedCoverageOptions::default()
    }
}

fn planner(options: GuaranteedCoverageOptions) -> GuaranteedCoverage<Gaussian> {
    GuaranteedCoverage::new(region(), density(), motion(), sensor(), options).unwrap()
}

fn idle(ids: &[u32]) -> StepInput {
    StepInput {
        dt: DT,
        robots: ids
            .iter()
            .map(|&id| RobotInput::new(id, Vector2::zeros()))
            .collect(),
    }
}

/// A step's input: each robot's odometry and what it sensed.
fn sensed(ids: &[u32], observations: &[Vec<Observation>], odometry: &[Vector2<f64>]) -> StepInput {
    StepInput {
        dt: DT,
        robots: ids
            .iter()
            .zip(observations)
            .zip(odometry)
            .map(|((&id, obs), u)| RobotInput {
                id,
                odometry: *u,
                observations: obs.clone(),
            })
            .collect(),
    }
}

/// A 4 × 4 grid of landmarks.
fn landmarks() -> Vec<Point2<f64>> {
    (0..16)
        .map(|k| Point2::new(1.25 + 2.5 * (k % 4) as f64, 1.25 + 2.5 * (k / 4) as f64))
        .collect()
}

#[test]
fn equal_covariances_give_lloyd_on_the_estimates() {
    let sites = [
        (1.0, 1.5),
        (4.0, 2.0),
        (7.5, 1.0),
        (2.0, 6.0),
        (6.0, 5.5),
        (8.5, 8.5),
    ];
    let mut p = planner(safe_power(0.0));
    for (id, &(x, y)) in sites.iter().enumerate() {
        // Same heading and covariance: the predictions keep the covariances equal.
        p.add_robot(
            id as u32,
            Vector3::new(x, y, 0.3),
            Matrix3::identity() * 1e-4,
        )
        .unwrap();
    }
    let out = p.step(&idle(&p.robot_ids())).unwrap();
    let centres: Vec<Point2<f64>> = out.reports.iter().map(|r| r.disk.center()).collect();
    let cells = voronoi_cells(&region(), &centres).unwrap();
    for (r, cell) in out.reports.iter().zip(&cells) {
        let c = moments(cell, &density()).unwrap().centroid().unwrap();
        assert!((r.target - c).norm() < 1e-9, "{} vs {c}", r.target);
        assert_eq!(r.centroid, Some(r.target));
        // It moves toward the centroid.
        let w = out.commands.iter().find(|k| k.id == r.id).unwrap().velocity * DT;
        assert!(w.norm() > 0.0 && w.dot(&(c - r.disk.center())) > 0.0);
    }
}

/// Checks every robot's commanded next mean against its safe set: gV ⊖ (r + b) when the mean
/// is that deep in gV, else the Voronoi cell of the means ⊖ (r + b) (recomputed here with
/// `voronoi_cells`, an independent route), else a move toward the inside of the latter.
fn check_steps_in_safe_sets(out: &StepOutput, body: &[f64]) -> Result<(), TestCaseError> {
    let centres: Vec<Point2<f64>> = out.reports.iter().map(|r| r.disk.center()).collect();
    let voronoi = voronoi_cells(&region(), &centres).unwrap();
    for (k, (r, c)) in out.reports.iter().zip(&out.commands).enumerate() {
        let mean = r.disk.center();
        let next = mean + c.velocity * DT;
        let margin = r.disk.radius() + body[k];
        let deep_in = |cell: &Cell| convex_depth(cell, &mean).is_some_and(|d| d > margin + 1e-9);
        let kept_in = |cell: &Cell| convex_depth(cell, &next).is_some_and(|d| d >= margin - 1e-9);
        if deep_in(&r.cell) {
            prop_assert!(kept_in(&r.cell), "robot {k}: {next} not in gV ⊖ {margin}");
        } else if deep_in(&voronoi[k]) {
            prop_assert!(
                kept_in(&voronoi[k]),
                "robot {k}: {next} not in V(μ) ⊖ {margin}"
            );
        } else {
            let safe = shrink_convex(&voronoi[k], margin).unwrap();
            if safe.is_empty() {
                prop_assert_eq!(c.velocity, Vector2::zeros(), "robot {} must stay", k);
            } else {
                prop_assert!(
                    safe.contains(&r.target),
                    "robot {k} heads outside its safe set"
                );
            }
        }
        prop_assert!(r.target.x.is_finite() && r.target.y.is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_commanded_mean_stays_in_its_safe_set(
        team in prop::collection::vec(
            (0.3..9.7f64, 0.3..9.7f64, -3.0..3.0f64, 1e-4..3e-2f64, 1e-4..3e-2f64, 0.0..0.6f64),
            2..9,
        ),
    ) {
        let mut p = planner(safe_power(0.0));
        let mut body = Vec::new();
        for (id, &(x, y, heading, sx, sy, b)) in team.iter().enumerate() {
            let cov = Matrix3::from_diagonal(&Vector3::new(sx, sy, 1e-3));
            p.add_robot(id as u32, Vector3::new(x, y, heading), cov).unwrap();
            p.set_body_radius(id as u32, b).unwrap();
            body.push(b);
        }
        let ids = p.robot_ids();
        for _ in 0..3 {
            match p.step(&idle(&ids)) {
                Ok(out) => check_steps_in_safe_sets(&out, &body)?,
                // Two robots placed on one spot: refused, as by every partition.
                Err(e) => {
                    prop_assert!(matches!(e, coverage_control::Error::CoincidentRobots { .. }), "{e}");
                    break;
                }
            }
        }
    }
}

#[test]
fn body_radius_is_checked_per_robot() {
    let mut p = planner(safe_power(0.1));
    p.add_robot(7, Vector3::new(5.0, 5.0, 0.0), Matrix3::identity() * 1e-4)
        .unwrap();
    assert!(p.set_body_radius(7, 0.3).is_ok());
    assert!(p.set_body_radius(7, -0.1).is_err());
    assert!(p.set_body_radius(7, f64::NAN).is_err());
    assert!(p.set_body_radius(8, 0.1).is_err());
    let bad = GuaranteedCoverageOptions {
        body_radius: -1.0,
        ..safe_power(0.0)
    };
    assert!(GuaranteedCoverage::new(region(), density(), motion(), sensor(), bad).is_err());
}

/// Nine robots packed 2.4 apart near the peak of a narrow density (σ = 1), bodies 0.9 and
/// 1.1: Lloyd-like laws pack them closer than their bodies allow. Returns the closest gap
/// between two bodies after a step that started with every disk holding, the number of such
/// steps, and the mean displacement.
fn packed_team_under(law: CoverageLaw) -> Result<(f64, usize, f64), Box<dyn std::error::Error>> {
    let body = [0.9, 1.1, 0.9, 1.1, 0.9, 1.1, 0.9, 1.1, 0.9];
    let options = GuaranteedCoverageOptions {
        law,
        ..GuaranteedCoverageOptions::default()
    };
    let narrow = Gaussian::isotropic(Point2::new(2.0, 2.0), 1.0)?;
    let mut p = GuaranteedCoverage::new(region(), narrow, motion(), sensor(), options)?;
    let mut world = World::new(region(), landmarks(), motion(), sensor(), 7)?;
    for (k, &b) in body.iter().enumerate() {
        let id = k as u32;
        let pose = Vector3::new(1.5 + 2.4 * (k % 3) as f64, 1.5 + 2.4 * (k / 3) as f64, 0.5);
        world.add_robot(id, pose)?;
        // The estimate starts a little off the truth.
        let guess = pose + Vector3::new(0.03, -0.02, 0.01);
        p.add_robot(
            id,
            guess,
            Matrix3::from_diagonal(&Vector3::new(2.5e-3, 2.5e-3, 4e-4)),
        )?;
        p.set_body_radius(id, b)?;
    }
    let ids = p.robot_ids();
    let start: Vec<Point2<f64>> = world.positions();
    let mut odometry = vec![Vector2::zeros(); ids.len()];
    let (mut checked, mut closest) = (0, f64::INFINITY);
    for _ in 0..300 {
        let observations = world.sense();
        let input = sensed(&ids, &observations, &odometry);
        let out = p.step(&input)?;
        let truth = world.positions();
        let held = out
            .reports
            .iter()
            .zip(&truth)
            .all(|(r, q)| r.disk.contains(q));
        odometry = world.advance(&out.commands, DT)?;
        if !held {
            continue;
        }
        checked += 1;
        let after = world.positions();
        for i in 0..ids.len() {
            for j in 0..i {
                closest = closest.min((after[i] - after[j]).norm() - body[i] - body[j]);
            }
        }
    }
    let moved = world
        .positions()
        .iter()
        .zip(&start)
        .map(|(a, b)| (a - b).norm())
        .sum::<f64>()
        / ids.len() as f64;
    Ok((closest, checked, moved))
}

#[test]
fn bodies_never_touch_while_the_disks_hold() -> TestResult {
    let (closest, checked, moved) = packed_team_under(CoverageLaw::SafePower)?;
    eprintln!("SafePower: closest gap {closest}, {checked} steps checked, moved {moved}");
    assert!(checked > 250, "the disks held in only {checked} steps");
    assert!(closest >= 0.0, "two bodies overlap by {}", -closest);
    // Not a standstill: the team gathered toward the peak.
    assert!(moved > 0.3, "mean displacement {moved}");
    // The paper's law, blind to bodies, packs them into each other here: the check bites.
    let (closest, _, _) = packed_team_under(CoverageLaw::Paper)?;
    eprintln!("Paper: closest gap {closest}");
    assert!(closest < 0.0, "{closest}");
    Ok(())
}

#[test]
fn agents_with_every_message_give_the_team_planners_commands_bit_for_bit() -> TestResult {
    let options = safe_power(0.15);
    let mut team = planner(options.clone());
    let mut world = World::new(region(), landmarks(), motion(), sensor(), 3)?;
    let mut agents = Vec::new();
    let starts = [
        (8.0, 8.0),
        (6.0, 9.0),
        (9.0, 5.0),
        (4.0, 7.5),
        (7.0, 3.0),
        (3.0, 3.5),
    ];
    for (k, &(x, y)) in starts.iter().enumerate() {
        let id = k as u32;
        let pose = Vector3::new(x, y, 0.2 * k as f64);
        // Unequal certainty, so the power cells are not Voronoi cells.
        let cov = Matrix3::from_diagonal(&Vector3::new(1e-3 * (k + 1) as f64, 2e-3, 1e-3));
        world.add_robot(id, pose)?;
        team.add_robot(id, pose, cov)?;
        let slam = EkfSlam::new(pose, cov, motion(), sensor(), SlamOptions::default())?;
        let agent_options = AgentOptions {
            coverage: options.clone(),
            ..AgentOptions::default()
        };
        agents.push(Agent::new(
            id,
            region(),
            density(),
            Localization::Slam(Box::new(slam)),
            agent_options,
        )?);
    }
    let ids = team.robot_ids();
    let mut odometry = vec![Vector2::zeros(); ids.len()];
    for step in 0..60 {
        let observations = world.sense();
        let input = sensed(&ids, &observations, &odometry);
        let out = team.step(&input)?;
        let now = DT * (step + 1) as f64;
        let mut messages = Vec::new();
        for (k, a) in agents.iter_mut().enumerate() {
            messages.push(a.localize(
                now,
                DT,
                LocalizationInput::Odometry {
                    odometry: odometry[k],
                    observations: &observations[k],
                },
            )?);
        }
        for (k, a) in agents.iter_mut().enumerate() {
            let o = a.plan(&messages, &[])?;
            let (r, tr) = (&o.report.robot, &out.reports[k]);
            assert_eq!(o.command, out.commands[k], "step {step} robot {k}");
            assert_eq!(r.target, tr.target, "step {step} robot {k}");
            assert_eq!(r.centroid, tr.centroid);
            assert_eq!(r.expected_cost, tr.expected_cost);
            assert_eq!(r.centroid_error_bound, tr.centroid_error_bound);
            assert_eq!(r.cell, tr.cell);
        }
        odometry = world.advance(&out.commands, DT)?;
    }
    Ok(())
}

/// Final true cost of Lloyd, the paper's law and `SafePower` on the paper scenario and the
/// sparse-landmark one, a few seeds each. A measurement, not a check: run with
/// `cargo test --release --test planner_safe_power -- --ignored --nocapture`.
#[test]
#[ignore]
fn compare_laws_on_the_paper_scenarios() -> TestResult {
    use coverage_control::sim::Scenario;
    let sparse = Scenario::from_toml_str(include_str!("../examples/sparse_landmarks.toml"))?;
    for (name, base) in [("paper", Scenario::paper()), ("sparse", sparse)] {
        eprintln!("{name}: seed, final true cost Lloyd / Paper / SafePower");
        let mut sums = [0.0; 3];
        for seed in 1..=5 {
            let s = Scenario {
                seed,
                ..base.clone()
            };
            let lloyd = s.run_lloyd()?.final_cost();
            let paper = s.run_guaranteed()?.final_cost();
            let options = GuaranteedCoverageOptions {
                law: CoverageLaw::SafePower,
                ..s.guaranteed_planner()?.options().clone()
            };
            let mut p = GuaranteedCoverage::new(
                s.region()?,
                s.density()?,
                s.motion()?,
                s.sensor()?,
                options,
            )?;
            s.add_team(&mut p)?;
            let power = s.run_with(&mut p)?.final_cost();
            eprintln!("  {seed}: {lloyd:.3} / {paper:.3} / {power:.3}");
            for (acc, v) in sums.iter_mut().zip([lloyd, paper, power]) {
                *acc += v / 5.0;
            }
        }
        eprintln!("  mean: {:.3} / {:.3} / {:.3}", sums[0], sums[1], sums[2]);
    }
    Ok(())
}

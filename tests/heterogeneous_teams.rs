//! Teams whose robots differ: scenario groups (parse, validate, round-trip), per-robot models
//! in the planners and the world, and the oracle that feeds a planner the truth.
#![cfg(feature = "scenario")]

use coverage_control::control::TrackerLimits;
use coverage_control::coverage::Uniform;
use coverage_control::estimation::{Observation, RangeBearing, Unicycle, chi_squared_2_quantile};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::{
    GuaranteedCoverage, GuaranteedCoverageOptions, Lloyd, LloydOptions, Planner, RobotInput,
    RobotProfile, StepInput,
};
use coverage_control::sim::{
    GroupNoiseSpec, GroupSensorSpec, GroupSpec, RobotBody, Scenario, World,
};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

const GROUPS: &str = r#"
name = "groups"
steps = 20

[robots]
count = 6
body_radius = 0.1

[[groups]]
count = 2
sensor = "none"
max_speed = 0.2
body_radius = 0.3

[groups.noise]
speed = 0.25
turn_rate = 0.25

[[groups]]
count = 1
max_turn_rate = 1.0

[groups.sensor]
max_range = 1.5
field_of_view_deg = 120.0
"#;

#[test]
fn groups_parse_into_what_the_file_says() {
    let s = Scenario::from_toml_str(GROUPS).unwrap();
    assert_eq!(s.groups.len(), 2);
    assert_eq!(
        s.groups[0],
        GroupSpec {
            count: 2,
            noise: Some(GroupNoiseSpec {
                speed: Some(0.25),
                turn_rate: Some(0.25),
                range: None,
                bearing: None,
            }),
            sensor: Some(GroupSensorSpec::None),
            max_speed: Some(0.2),
            max_turn_rate: None,
            body_radius: Some(0.3),
        }
    );
    assert_eq!(
        s.groups[1].sensor,
        Some(GroupSensorSpec::Own {
            max_range: Some(1.5),
            field_of_view_deg: Some(120.0),
        })
    );
    // Robots 0-1: group 0; robot 2: group 1; robots 3-5: the scenario's settings.
    let profiles = s.robot_profiles().unwrap();
    let bodies = s.robot_bodies().unwrap();
    assert_eq!((profiles.len(), bodies.len()), (6, 6));
    let shared = s.motion().unwrap();
    let noisy = Unicycle::new(Matrix2::identity() * 0.0625).unwrap();
    for k in 0..2 {
        assert_eq!(profiles[k].motion, noisy);
        assert_eq!(profiles[k].sensor, None);
        assert_eq!(profiles[k].tracker.max_speed, 0.2);
        assert_eq!(profiles[k].tracker.max_turn_rate, s.planner.max_turn_rate);
        assert_eq!(bodies[k].body_radius, 0.3);
        assert_eq!(bodies[k].motion, noisy);
        assert!(bodies[k].sensor.is_none());
    }
    let own = profiles[2].sensor.as_ref().unwrap();
    assert_eq!(own.max_range(), 1.5);
    assert!((own.field_of_view() - 120f64.to_radians()).abs() < 1e-15);
    assert_eq!(own.noise(), s.sensor().unwrap().noise());
    assert_eq!(profiles[2].motion, shared);
    assert_eq!(profiles[2].tracker.max_turn_rate, 1.0);
    assert_eq!(bodies[2].body_radius, 0.1);
    for k in 3..6 {
        assert_eq!(profiles[k].motion, shared);
        assert_eq!(profiles[k].sensor, Some(s.sensor().unwrap()));
        assert_eq!(bodies[k].body_radius, 0.1);
    }
}

#[test]
fn groups_round_trip_through_toml() {
    let s = Scenario::from_toml_str(GROUPS).unwrap();
    let text = s.to_toml_string().unwrap();
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s, "{text}");
    // A scenario without groups writes no `groups` key.
    let paper = Scenario::paper().to_toml_string().unwrap();
    assert!(!paper.contains("groups"), "{paper}");
    assert_eq!(Scenario::from_toml_str(&paper).unwrap(), Scenario::paper());
}

#[test]
fn bad_groups_are_errors_naming_the_field() {
    let cases = [
        ("[[groups]]\ncount = 0\n", "groups[0].count"),
        (
            "[[groups]]\ncount = 1\n[[groups]]\ncount = 1\n[groups.noise]\nspeed = -1.0\n",
            "groups[1].noise.speed",
        ),
        (
            "[[groups]]\ncount = 1\n[groups.noise]\nbearing = nan\n",
            "groups[0].noise.bearing",
        ),
        ("[[groups]]\ncount = 1\nsensor = \"sonar\"\n", "sonar"),
        ("[[groups]]\ncount = 1\ncolour = \"red\"\n", "colour"),
        (
            "[[groups]]\ncount = 1\n[groups.sensor]\nrange = 2.0\n",
            "range",
        ),
        (
            "[[groups]]\ncount = 1\n[groups.sensor]\nfield_of_view_deg = 400.0\n",
            "groups[0].sensor.field_of_view_deg",
        ),
        (
            "[[groups]]\ncount = 1\n[groups.sensor]\nmax_range = 0.0\n",
            "groups[0].sensor.max_range",
        ),
        (
            "[[groups]]\ncount = 1\nmax_speed = 0.0\n",
            "groups[0].max_speed",
        ),
        (
            "[[groups]]\ncount = 1\nmax_turn_rate = -2.0\n",
            "groups[0].max_turn_rate",
        ),
        (
            "[[groups]]\ncount = 1\nbody_radius = -0.1\n",
            "groups[0].body_radius",
        ),
        ("[robots]\nbody_radius = inf\n", "robots.body_radius"),
        ("[[groups]]\ncount = 5\n[[groups]]\ncount = 4\n", "groups"),
        ("[[groups]]\nsensor = \"none\"\n", "count"),
    ];
    for (text, name) in cases {
        match Scenario::from_toml_str(text) {
            Ok(_) => panic!("{text:?} was accepted"),
            Err(e) => assert!(e.to_string().contains(name), "{text:?}: {e}"),
        }
    }
    // Groups that fill the team exactly are fine.
    assert!(Scenario::from_toml_str("[[groups]]\ncount = 5\n[[groups]]\ncount = 3\n").is_ok());
}

/// A group that changes nothing goes through `add_robot_with_profile` and
/// `add_robot_with_body`, and must give the same run, bit for bit, as no group at all.
#[test]
fn a_group_that_changes_nothing_changes_nothing() {
    let mut plain = Scenario::paper();
    plain.steps = 40;
    let mut grouped = plain.clone();
    grouped.groups = vec![GroupSpec {
        count: 5,
        noise: None,
        sensor: None,
        max_speed: None,
        max_turn_rate: None,
        body_radius: None,
    }];
    assert_eq!(
        plain.run_guaranteed().unwrap(),
        grouped.run_guaranteed().unwrap()
    );
    assert_eq!(plain.run_lloyd().unwrap(), grouped.run_lloyd().unwrap());
}

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap()
}

fn sensor() -> RangeBearing {
    RangeBearing::new(Matrix2::identity() * 1e-4, 5.0, std::f64::consts::TAU).unwrap()
}

/// A planner for the 10 m square with the speed noise 0.05 m/s.
fn guaranteed() -> GuaranteedCoverage<Uniform> {
    let options = GuaranteedCoverageOptions::default();
    GuaranteedCoverage::new(region(), Uniform::new(), motion(0.05), sensor(), options).unwrap()
}

/// The Lloyd planner of the same square and models.
fn lloyd() -> Lloyd<Uniform> {
    let options = LloydOptions::default();
    Lloyd::new(region(), Uniform::new(), motion(0.05), sensor(), options).unwrap()
}

fn motion(speed_sd: f64) -> Unicycle {
    Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
        speed_sd * speed_sd,
        1e-4,
    )))
    .unwrap()
}

#[test]
fn a_robot_without_a_sensor_never_fuses() {
    let mut planner = guaranteed();
    planner
        .add_robot(0, Vector3::new(3.0, 3.0, 0.0), Matrix3::identity() * 1e-3)
        .unwrap();
    let blind = RobotProfile {
        motion: motion(0.05),
        sensor: None,
        tracker: TrackerLimits::default(),
    };
    planner
        .add_robot_with_profile(
            1,
            Vector3::new(7.0, 7.0, 0.0),
            Matrix3::identity() * 1e-3,
            &blind,
        )
        .unwrap();
    // Both get a landmark 1 m ahead, every step; only the sighted one may use it.
    let seen = vec![Observation::new(1.0, 0.0, 0)];
    let (mut fused, mut blind_fused) = (0, 0);
    for _ in 0..10 {
        let robots = [0, 1]
            .map(|id| RobotInput {
                observations: seen.clone(),
                ..RobotInput::new(id, Vector2::zeros())
            })
            .to_vec();
        let out = planner.step(&StepInput { dt: 0.1, robots }).unwrap();
        fused += out.reports[0].fused;
        blind_fused += out.reports[1].fused + out.reports[1].gated_out;
    }
    assert!(fused > 0);
    assert_eq!(blind_fused, 0);
    assert_eq!(planner.filter(1).unwrap().landmark_count(), 0);
    assert_eq!(planner.filter(0).unwrap().landmark_count(), 1);
}

/// Standing still with heading 0 and no observations, a robot's position covariance grows
/// along x by $\Delta t^2 \sigma_v^2$ per step and not at all along y, so after $N$ steps
/// its disk radius is $\sqrt{\chi^2_2(p)\thinspace (a + N \Delta t^2 \sigma_v^2)}$: five
/// times the speed noise gives the larger disk, by exactly that formula.
#[test]
fn five_times_the_noise_gives_the_larger_disk_of_the_closed_form() {
    let (a, dt, sd, steps) = (1e-4, 0.1, 0.05, 30);
    let mut planner = guaranteed();
    let p0 = Matrix3::from_diagonal(&Vector3::new(a, a, 1e-4));
    planner
        .add_robot(0, Vector3::new(3.0, 3.0, 0.0), p0)
        .unwrap();
    let noisy = RobotProfile {
        motion: motion(5.0 * sd),
        sensor: Some(sensor()),
        tracker: TrackerLimits::default(),
    };
    planner
        .add_robot_with_profile(1, Vector3::new(7.0, 7.0, 0.0), p0, &noisy)
        .unwrap();
    let mut out = None;
    for _ in 0..steps {
        let robots = vec![
            RobotInput::new(0, Vector2::zeros()),
            RobotInput::new(1, Vector2::zeros()),
        ];
        out = Some(planner.step(&StepInput { dt, robots }).unwrap());
    }
    let out = out.unwrap();
    let q = chi_squared_2_quantile(0.99).unwrap();
    for (k, s) in [(0, sd), (1, 5.0 * sd)] {
        let want = (q * (a + steps as f64 * dt * dt * s * s)).sqrt();
        let got = out.reports[k].disk.radius();
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "robot {k}: {got} against {want}"
        );
    }
    assert!(out.reports[1].disk.radius() > 2.0 * out.reports[0].disk.radius());
}

#[test]
fn each_robot_keeps_its_own_speed_limit() {
    let mut lloyd = lloyd();
    let slow = RobotProfile {
        motion: motion(0.05),
        sensor: Some(sensor()),
        tracker: TrackerLimits {
            max_speed: 0.1,
            ..TrackerLimits::default()
        },
    };
    // Both start in a corner, heading for the middle of their cells, metres away.
    lloyd
        .add_robot(0, Vector3::new(0.5, 0.5, 0.0), Matrix3::zeros())
        .unwrap();
    lloyd
        .add_robot_with_profile(1, Vector3::new(0.5, 9.5, 0.0), Matrix3::zeros(), &slow)
        .unwrap();
    let robots = vec![
        RobotInput::new(0, Vector2::zeros()),
        RobotInput::new(1, Vector2::zeros()),
    ];
    let out = lloyd.step(&StepInput { dt: 0.1, robots }).unwrap();
    assert!(out.commands[0].velocity.norm() > 0.5);
    assert!(out.commands[1].velocity.norm() <= 0.1 + 1e-12);
    assert!(out.commands[1].linear.abs() <= 0.1 + 1e-12);
    // Bad limits are refused and nothing is added.
    let bad = RobotProfile {
        tracker: TrackerLimits {
            max_speed: -1.0,
            ..TrackerLimits::default()
        },
        ..slow
    };
    assert!(
        lloyd
            .add_robot_with_profile(2, Vector3::new(5.0, 5.0, 0.0), Matrix3::zeros(), &bad)
            .is_err()
    );
    assert_eq!(lloyd.robot_ids(), vec![0, 1]);
}

#[test]
fn the_world_moves_and_senses_each_robot_with_its_own_models() {
    let landmarks = vec![Point2::new(5.0, 5.0)];
    let mut world = World::new(region(), landmarks, motion(0.05), sensor(), 9).unwrap();
    let still = Unicycle::new(Matrix2::zeros()).unwrap();
    world
        .add_robot_with_body(
            0,
            Vector3::new(4.0, 5.0, 0.0),
            RobotBody::point(still.clone(), None),
        )
        .unwrap();
    world
        .add_robot_with_body(
            1,
            Vector3::new(6.0, 5.0, 0.0),
            RobotBody {
                motion: still,
                sensor: Some(sensor()),
                body_radius: 0.2,
            },
        )
        .unwrap();
    world.add_robot(2, Vector3::new(5.0, 4.0, 0.0)).unwrap();
    let seen = world.sense();
    assert!(seen[0].is_empty());
    assert_eq!((seen[1].len(), seen[2].len()), (1, 1));
    // Noise-free robots drive exactly; the third has the world's noise.
    let drive = |id| coverage_control::planner::RobotCommand {
        id,
        linear: 0.5,
        angular: 0.0,
        velocity: Vector2::new(0.5, 0.0),
    };
    world.advance(&[drive(0), drive(1), drive(2)], 1.0).unwrap();
    assert_eq!(world.pose(0).unwrap(), Vector3::new(4.5, 5.0, 0.0));
    assert_eq!(world.pose(1).unwrap(), Vector3::new(6.5, 5.0, 0.0));
    assert_ne!(world.pose(2).unwrap().x, 5.5);
    // A bad body is refused and nothing is added.
    let bad = RobotBody {
        body_radius: f64::NAN,
        ..RobotBody::point(motion(0.05), None)
    };
    assert!(
        world
            .add_robot_with_body(3, Vector3::new(1.0, 1.0, 0.0), bad)
            .is_err()
    );
    assert_eq!(world.robot_ids(), &[0, 1, 2]);
}

/// Every step's collision count is the brute-force count of the pairs at that step's true
/// positions, in a run of both methods that starts with robots on top of one another.
#[test]
fn recorded_collisions_are_the_pairs_in_contact() {
    let mut s = Scenario::from_toml_str(
        "steps = 40\n[robots]\nbody_radius = 0.15\n[[groups]]\ncount = 3\nbody_radius = 0.4\n",
    )
    .unwrap();
    // Twelve robots packed near the density's peak, several pairs touching.
    s.robots.poses = Some(
        (0..12)
            .map(|k| [1.0 + 0.35 * (k % 4) as f64, 1.0 + 0.5 * (k / 4) as f64, 0.0])
            .collect(),
    );
    let radii: Vec<f64> = s
        .robot_bodies()
        .unwrap()
        .iter()
        .map(|b| b.body_radius)
        .collect();
    for history in [s.run_lloyd().unwrap(), s.run_guaranteed().unwrap()] {
        let mut total = 0;
        for step in &history.steps {
            let p: Vec<Point2<f64>> = step
                .true_poses
                .iter()
                .map(|q| Point2::new(q.x, q.y))
                .collect();
            let mut brute = 0;
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let d = (p[i] - p[j]).norm();
                    brute += usize::from(d < radii[i] + radii[j] || d == 0.0);
                }
            }
            assert_eq!(step.collisions, brute);
            total += brute;
        }
        assert_eq!(history.collisions(), total);
        assert!(
            history.steps[0].collisions > 0,
            "the packed start has contacts"
        );
    }
}

/// Random placement keeps bodies apart (no contact at the start), and leaves a point team's
/// placement as it was.
#[test]
fn random_placement_keeps_bodies_apart() {
    let mut s = Scenario::from_toml_str("[robots]\ncount = 60\nbody_radius = 0.3\n").unwrap();
    for seed in 1..6 {
        s.seed = seed;
        assert_eq!(s.world().unwrap().contacts(), 0, "seed {seed}");
    }
    let mut points = Scenario::paper();
    points.groups = vec![GroupSpec {
        count: 3,
        noise: None,
        sensor: Some(GroupSensorSpec::None),
        max_speed: None,
        max_turn_rate: None,
        body_radius: Some(0.0),
    }];
    assert_eq!(
        points.initial_poses().unwrap(),
        Scenario::paper().initial_poses().unwrap()
    );
}

/// The oracle: Lloyd fed the truth has zero position error at every step, keeps each robot's
/// profile, and moves in the same noisy world.
#[test]
fn the_oracle_planner_has_zero_position_error() {
    let mut s = Scenario::from_toml_str(GROUPS).unwrap();
    s.steps = 60;
    let oracle = s.run_lloyd_on_truth().unwrap();
    let estimated = s.run_lloyd().unwrap();
    assert_eq!(oracle.steps.len(), 60);
    for step in &oracle.steps {
        assert_eq!(step.mean_position_error(), 0.0);
        for (t, e) in step.true_poses.iter().zip(&step.estimated_poses) {
            assert_eq!(t, e);
        }
    }
    assert!(
        estimated
            .steps
            .iter()
            .skip(1)
            .all(|st| st.mean_position_error() > 0.0)
    );
    // Same start, different paths (the planners see different poses).
    assert_eq!(oracle.steps[0].true_poses, estimated.steps[0].true_poses);
    assert_ne!(oracle.steps[59].true_poses, estimated.steps[59].true_poses);
    assert!(oracle.final_cost() < oracle.steps[0].true_cost);
}

#[test]
fn relocalize_refuses_an_unknown_robot_and_a_bad_belief() {
    let mut lloyd = lloyd();
    lloyd
        .add_robot(4, Vector3::new(2.0, 2.0, 0.0), Matrix3::zeros())
        .unwrap();
    assert!(
        lloyd
            .relocalize(5, Vector3::new(1.0, 1.0, 0.0), Matrix3::zeros())
            .is_err()
    );
    let nan = Vector3::new(f64::NAN, 1.0, 0.0);
    assert!(lloyd.relocalize(4, nan, Matrix3::zeros()).is_err());
    assert!(
        lloyd
            .relocalize(4, Vector3::new(1.0, 1.0, 0.0), -Matrix3::identity())
            .is_err()
    );
    // The robot's belief is untouched by the failures, and moved by a good call.
    let robots = vec![RobotInput::new(4, Vector2::zeros())];
    let before = lloyd
        .step(&StepInput {
            dt: 0.1,
            robots: robots.clone(),
        })
        .unwrap();
    assert_eq!(before.reports[0].pose, Vector3::new(2.0, 2.0, 0.0));
    lloyd
        .relocalize(4, Vector3::new(1.0, 3.0, 0.5), Matrix3::zeros())
        .unwrap();
    let after = lloyd.step(&StepInput { dt: 0.1, robots }).unwrap();
    assert_eq!(after.reports[0].pose, Vector3::new(1.0, 3.0, 0.5));
}

/// `planner.law` selects the law in a file, and each robot's body radius reaches the planner:
/// under SafePower, a crowded team whose disks hold never brings two bodies into contact.
#[test]
fn scenario_law_and_body_radii_reach_the_planner() -> Result<(), Box<dyn std::error::Error>> {
    use coverage_control::planner::CoverageLaw;
    let text =
        "steps = 60\n[robots]\ncount = 24\nbody_radius = 0.3\n[planner]\nlaw = \"safe_power\"\n";
    let s = Scenario::from_toml_str(text)?;
    assert_eq!(s.planner.law, CoverageLaw::SafePower);
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()?)?, s);
    assert!(Scenario::from_toml_str("[planner]\nlaw = \"fast\"\n").is_err());
    assert_eq!(Scenario::paper().planner.law, CoverageLaw::Paper);

    // The same team with and without bodies in the planner: the bodies change the commands.
    let with_bodies = s.run_guaranteed()?;
    let mut pointless = s.clone();
    pointless.robots.body_radius = 0.0;
    let mut planner = pointless.guaranteed_planner()?;
    let mut world = s.world()?;
    let without =
        coverage_control::sim::run(&mut world, &mut planner, &s.density()?, s.steps, s.dt)?;
    assert_ne!(with_bodies.final_cost(), without.final_cost());

    // While every disk has held since the start, no two bodies touch.
    for step in &with_bodies.steps {
        if step.inside_disk.iter().all(|&b| b) {
            assert_eq!(step.collisions, 0, "bodies touched with every disk holding");
        } else {
            break;
        }
    }
    Ok(())
}

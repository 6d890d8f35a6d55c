//! A world that changes while the team runs: a density that moves (`set_density`) and
//! settings changed between steps (`set_options`), on Lloyd, GuaranteedCoverage and Agent.
//! A moving peak is followed; bad input is refused and leaves the planner exactly as it was
//! (checked against a twin that never saw the bad call); good changes keep filters and
//! momentum (a change to the same settings is no change at all).

#[allow(dead_code)]
#[path = "../examples/moving_density.rs"]
mod moving_density;

use coverage_control::coverage::{FnDensity, Gaussian};
use coverage_control::estimation::{EkfSlam, RangeBearing, SlamOptions, Unicycle};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::{
    Agent, AgentInput, AgentOptions, GuaranteedCoverage, GuaranteedCoverageOptions, Lloyd,
    LloydOptions, Localization, LocalizationInput, Planner, RobotCommand, RobotInput, StepInput,
    StepOutput,
};
use coverage_control::sim::World;
use coverage_control::{Density, Error};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

const DT: f64 = 0.1;
const STARTS: [(f64, f64); 4] = [(1.0, 1.5), (1.5, 3.0), (3.0, 1.0), (2.5, 2.5)];

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap()
}

fn motion() -> Unicycle {
    Unicycle::new(Matrix2::from_diagonal(&Vector2::new(1e-4, 1e-5))).unwrap()
}

fn sensor() -> RangeBearing {
    RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(1e-4, 1e-5)), 4.0, 6.0).unwrap()
}

fn world() -> World {
    let landmarks = (0..5)
        .flat_map(|i| (0..5).map(move |j| Point2::new(1.0 + 2.0 * i as f64, 1.0 + 2.0 * j as f64)))
        .collect();
    let mut w = World::new(region(), landmarks, motion(), sensor(), 5).unwrap();
    for (id, (x, y)) in STARTS.iter().enumerate() {
        w.add_robot(id as u32, Vector3::new(*x, *y, 0.0)).unwrap();
    }
    w
}

fn guaranteed<D: Density>(density: D) -> GuaranteedCoverage<D> {
    GuaranteedCoverage::new(
        region(),
        density,
        motion(),
        sensor(),
        GuaranteedCoverageOptions::default(),
    )
    .unwrap()
}

fn lloyd<D: Density>(density: D) -> Lloyd<D> {
    Lloyd::new(
        region(),
        density,
        motion(),
        sensor(),
        LloydOptions::default(),
    )
    .unwrap()
}

fn add_team(planner: &mut dyn Planner) {
    for (id, (x, y)) in STARTS.iter().enumerate() {
        planner
            .add_robot(
                id as u32,
                Vector3::new(*x, *y, 0.0),
                Matrix3::identity() * 1e-4,
            )
            .unwrap();
    }
}

/// The peak's path: from (2.5, 2.5) to (7.5, 7.5) over `steps` steps.
fn peak(k: usize, steps: usize) -> Point2<f64> {
    let s = (k as f64 / steps as f64).min(1.0);
    Point2::new(2.5 + 5.0 * s, 2.5 + 5.0 * s)
}

fn bump(centre: Point2<f64>) -> Gaussian {
    Gaussian::isotropic(centre, 1.5).unwrap()
}

/// One closed-loop step: sense, plan, move. Returns the plan.
fn step(
    world: &mut World,
    planner: &mut dyn Planner,
    odometry: &mut Vec<Vector2<f64>>,
) -> StepOutput {
    let robots = planner
        .robot_ids()
        .into_iter()
        .zip(world.sense())
        .zip(odometry.iter())
        .map(|((id, observations), u)| RobotInput {
            observations,
            ..RobotInput::new(id, *u)
        })
        .collect();
    let out = planner.step(&StepInput { dt: DT, robots }).unwrap();
    *odometry = world.advance(&out.commands, DT).unwrap();
    out
}

fn team_mean(world: &World) -> Point2<f64> {
    let p = world.positions();
    Point2::from(p.iter().map(|q| q.coords).sum::<Vector2<f64>>() / p.len() as f64)
}

/// Runs a team under a peak moving for `moving` steps then held `hold` more; with `follow`
/// false the planner keeps the first density. Returns the team's final distance to the
/// final peak.
fn final_distance<P: Planner>(
    mut planner: P,
    set: impl Fn(&mut P, Gaussian),
    follow: bool,
    moving: usize,
    hold: usize,
) -> f64 {
    add_team(&mut planner);
    let mut w = world();
    let mut odometry = vec![Vector2::zeros(); STARTS.len()];
    for k in 0..moving + hold {
        if follow {
            set(&mut planner, bump(peak(k, moving)));
        }
        step(&mut w, &mut planner, &mut odometry);
    }
    (team_mean(&w) - peak(moving, moving)).norm()
}

#[test]
fn both_planners_follow_a_moving_peak() {
    let (moving, hold) = (150, 100);
    let start = bump(peak(0, moving));
    let set_g = |p: &mut GuaranteedCoverage<Gaussian>, g| p.set_density(g).unwrap();
    let set_l = |p: &mut Lloyd<Gaussian>, g| p.set_density(g).unwrap();
    let travelled = (peak(moving, moving) - peak(0, moving)).norm();
    for (name, followed, static_) in [
        (
            "guaranteed",
            final_distance(guaranteed(start), set_g, true, moving, hold),
            final_distance(guaranteed(start), set_g, false, moving, hold),
        ),
        (
            "lloyd",
            final_distance(lloyd(start), set_l, true, moving, hold),
            final_distance(lloyd(start), set_l, false, moving, hold),
        ),
    ] {
        // The team that was told settles around the new peak (four robots spread about it);
        // the one that was not stays about the old one, a whole path length away.
        assert!(followed < 1.0, "{name}: {followed} from the moved peak");
        assert!(
            static_ > travelled - 1.0,
            "{name}: static team at {static_}"
        );
    }
}

/// A density that is NaN everywhere: the same Rust type as a good one.
fn nan_density(_: &Point2<f64>) -> f64 {
    f64::NAN
}

fn good_density(q: &Point2<f64>) -> f64 {
    (-(q - Point2::new(6.0, 6.0)).norm_squared() / 8.0).exp()
}

type FnPtrDensity = FnDensity<fn(&Point2<f64>) -> f64>;

/// Two planners built alike, stepped alike; `a` gets the refused calls and must go on exactly
/// as `b`, which did not.
fn assert_refusals_change_nothing<P: Planner>(mut a: P, mut b: P, refuse: impl Fn(&mut P)) {
    add_team(&mut a);
    add_team(&mut b);
    let (mut wa, mut wb) = (world(), world());
    let (mut ua, mut ub) = (vec![Vector2::zeros(); 4], vec![Vector2::zeros(); 4]);
    for k in 0..12 {
        if k == 5 {
            refuse(&mut a);
        }
        let (oa, ob) = (
            step(&mut wa, &mut a, &mut ua),
            step(&mut wb, &mut b, &mut ub),
        );
        assert_eq!(oa, ob, "step {k}");
    }
}

#[test]
fn bad_densities_and_options_are_refused_and_change_nothing() {
    let density: FnPtrDensity = FnDensity::new(good_density);
    let bad: FnPtrDensity = FnDensity::new(nan_density);
    let g = || guaranteed(density);
    assert_refusals_change_nothing(g(), g(), |p| {
        let before = p.options().clone();
        assert!(matches!(
            p.set_density(bad),
            Err(Error::InvalidDensity { .. })
        ));
        let mut o = GuaranteedCoverageOptions::default();
        o.gains.momentum = 1.5;
        o.confidence = 0.5; // valid on its own: all or nothing
        assert!(p.set_options(o).is_err());
        let mut o = GuaranteedCoverageOptions::default();
        o.slam.gate_probability = 1.0;
        assert!(p.set_options(o).is_err());
        let mut o = GuaranteedCoverageOptions::default();
        o.tracker.max_speed = -1.0;
        assert!(p.set_options(o).is_err());
        o = GuaranteedCoverageOptions {
            confidence: f64::NAN,
            ..GuaranteedCoverageOptions::default()
        };
        assert!(p.set_options(o).is_err());
        assert_eq!(p.options(), &before);
    });
    let l = || lloyd(density);
    assert_refusals_change_nothing(l(), l(), |p| {
        let before = p.options().clone();
        assert!(p.set_density(bad).is_err());
        let mut o = LloydOptions {
            gain: -0.3,
            ..LloydOptions::default()
        };
        assert!(p.set_options(o.clone()).is_err());
        o.gain = 0.5;
        o.slam.new_landmark_probability = 0.5; // below the gate
        assert!(p.set_options(o).is_err());
        assert_eq!(p.options(), &before);
    });
}

#[test]
fn same_settings_again_change_nothing_and_new_gains_act_at_once() {
    let density = bump(Point2::new(6.0, 6.0));
    let g = || guaranteed(density);
    // Re-setting the same options and density mid-run keeps every filter and momentum: the
    // run is bit-identical to one never touched.
    assert_refusals_change_nothing(g(), g(), |p| {
        p.set_options(GuaranteedCoverageOptions::default()).unwrap();
        p.set_density(density).unwrap();
    });
    let l = || lloyd(density);
    assert_refusals_change_nothing(l(), l(), |p| {
        p.set_options(LloydOptions::default()).unwrap();
        p.set_density(density).unwrap();
    });

    // A new step size applies at the next step to the running descents: the Lloyd step
    // $w = -k(\mu - c)$ scales with k, so the first commanded velocity after the change
    // scales with it too (before the speed limit; the change is small enough to stay below).
    let run = |gain: f64| -> Vec<RobotCommand> {
        let mut p = l();
        add_team(&mut p);
        let mut w = world();
        let mut u = vec![Vector2::zeros(); 4];
        for _ in 0..3 {
            step(&mut w, &mut p, &mut u);
        }
        let mut options = p.options().clone();
        options.gain = gain;
        options.tracker.max_speed = 100.0;
        p.set_options(options).unwrap();
        assert_eq!(p.options().gain, gain);
        step(&mut w, &mut p, &mut u).commands
    };
    let (slow, fast) = (run(0.01), run(0.02));
    assert!(slow.iter().all(|c| c.velocity.norm() > 0.0), "{slow:?}");
    for (a, b) in slow.iter().zip(&fast) {
        assert!((b.velocity - 2.0 * a.velocity).norm() <= 1e-9 * b.velocity.norm());
    }
}

fn agent<D: coverage_control::Density + Sync>(density: D) -> Agent<D> {
    let slam = EkfSlam::new(
        Vector3::new(2.0, 2.0, 0.0),
        Matrix3::identity() * 1e-4,
        motion(),
        sensor(),
        SlamOptions::default(),
    )
    .unwrap();
    Agent::new(
        0,
        region(),
        density,
        Localization::Slam(Box::new(slam)),
        AgentOptions::default(),
    )
    .unwrap()
}

#[test]
fn an_agent_refuses_bad_changes_and_follows_a_new_density() {
    let still = LocalizationInput::Odometry {
        odometry: Vector2::zeros(),
        observations: &[],
    };
    let input = |now: f64| AgentInput {
        now,
        dt: DT,
        localization: still,
        messages: &[],
        departed: &[],
    };
    let density: FnPtrDensity = FnDensity::new(good_density);
    let (mut a, mut b) = (agent(density), agent(density));
    a.step(&input(0.1)).unwrap();
    b.step(&input(0.1)).unwrap();
    assert!(a.set_density(FnDensity::new(nan_density)).is_err());
    let before = a.options().clone();
    let mut o = AgentOptions {
        clock_skew: -1.0,
        ..AgentOptions::default()
    };
    assert!(a.set_options(o.clone()).is_err());
    o.clock_skew = 0.0;
    o.coverage.slam.gate_probability = 0.0;
    assert!(a.set_options(o).is_err());
    assert_eq!(a.options(), &before);
    assert_eq!(a.step(&input(0.2)).unwrap(), b.step(&input(0.2)).unwrap());

    // A density moved to the other corner turns the robot's target there.
    let mut c = agent(bump(Point2::new(8.0, 8.0)));
    let first = c.step(&input(0.1)).unwrap().report.robot.target;
    c.set_density(bump(Point2::new(8.0, 1.0))).unwrap();
    let mut options = c.options().clone();
    options.coverage.gains.step_size = 0.5;
    c.set_options(options).unwrap();
    assert_eq!(c.options().coverage.gains.step_size, 0.5);
    let second = c.step(&input(0.2)).unwrap().report.robot.target;
    assert!(first.y > 5.0 && second.y < 5.0, "{first} then {second}");
}

#[test]
fn the_moving_density_example_follows_its_peak() {
    let args = moving_density::Args {
        steps: 300,
        robots: 4,
        lap: 30.0,
        sigma: 1.5,
        seed: 3,
        out: None,
    };
    let rows = moving_density::simulate(&args).unwrap();
    assert_eq!(rows.len(), 3);
    let baseline = &rows[2];
    // The uninformed team settles about the first peak, 3 m from the circle's centre, so
    // the peak circling at radius 3 is 0 to 6 m away: a few metres on average.
    assert!(baseline.mean_tracking_error > 2.0, "{baseline:?}");
    for told in &rows[..2] {
        assert!(told.mean_tracking_error < 1.2, "{told:?}");
        assert!(
            told.mean_true_cost < baseline.mean_true_cost,
            "{told:?} vs {baseline:?}"
        );
    }
}

/// A new tracker reaches every robot that had the team-wide limits, not one added with limits
/// of its own, in both planners.
#[test]
fn new_tracker_limits_reach_the_team_default_robots_only() {
    use coverage_control::control::TrackerLimits;
    use coverage_control::planner::RobotProfile;
    let own = TrackerLimits {
        max_speed: 0.3,
        ..TrackerLimits::default()
    };
    let profile = RobotProfile {
        motion: motion(),
        sensor: Some(sensor()),
        tracker: own,
    };
    let slow = 0.05;
    let mut lloyd_p = lloyd(bump(Point2::new(8.0, 8.0)));
    let mut guaranteed_p = guaranteed(bump(Point2::new(8.0, 8.0)));
    for p in [&mut lloyd_p as &mut dyn Planner, &mut guaranteed_p] {
        p.add_robot(0, Vector3::new(1.0, 1.0, 0.8), Matrix3::identity() * 1e-4)
            .unwrap();
        p.add_robot_with_profile(
            1,
            Vector3::new(2.0, 1.0, 0.8),
            Matrix3::identity() * 1e-4,
            &profile,
        )
        .unwrap();
    }
    let mut o = lloyd_p.options().clone();
    o.tracker.max_speed = slow;
    lloyd_p.set_options(o).unwrap();
    let mut o = guaranteed_p.options().clone();
    o.tracker.max_speed = slow;
    guaranteed_p.set_options(o).unwrap();
    for p in [&mut lloyd_p as &mut dyn Planner, &mut guaranteed_p] {
        let idle = StepInput {
            dt: DT,
            robots: vec![
                RobotInput::new(0, Vector2::zeros()),
                RobotInput::new(1, Vector2::zeros()),
            ],
        };
        let out = p.step(&idle).unwrap();
        // The peak is far: both drive at their limits.
        assert!(
            out.commands[0].linear <= slow + 1e-12,
            "{:?}",
            out.commands[0]
        );
        assert!(out.commands[1].linear > slow, "{:?}", out.commands[1]);
        assert!(out.commands[1].linear <= own.max_speed + 1e-12);
    }
}

//! The record-keeping of a run, as a loop of the caller's own keeps it: `TrueVoronoi` and
//! `StepRecord::new` reproduce `sim::run` to the bit, the true cost meets a closed form, and
//! a record with the wrong number of reports is refused.

use coverage_control::Error;
use coverage_control::coverage::Uniform;
use coverage_control::estimation::{RangeBearing, Unicycle};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::Planner;
use coverage_control::sim::{History, Scenario, StepRecord, TrueVoronoi, World, run};
use nalgebra::{Matrix2, Point2, Vector2, Vector3};

/// `sim::run`'s loop written out with the public pieces.
fn own_loop<P: Planner>(s: &Scenario, mut planner: P) -> History {
    let mut world = s.world().expect("world");
    let density = s.density().expect("density");
    let mut odometry = vec![Vector2::zeros(); world.robot_ids().len()];
    let mut truth = TrueVoronoi::new();
    let mut history = History {
        planner: planner.name().to_owned(),
        dt: s.dt,
        steps: Vec::new(),
        final_reports: Vec::new(),
    };
    for _ in 0..s.steps {
        let input = world.sensed_input(s.dt, &odometry).expect("input");
        let out = planner.step(&input).expect("step");
        let true_cost = truth.measure(&world, density.as_ref()).expect("truth");
        let record = StepRecord::new(&world, &out.reports, true_cost, out.expected_cost);
        history.steps.push(record.expect("record"));
        odometry = world.advance(&out.commands, s.dt).expect("advance");
        history.final_reports = out.reports;
    }
    history
}

/// `sim::run` on the scenario's world.
fn run_scenario<P: Planner>(s: &Scenario, mut planner: P) -> History {
    let density = s.density().expect("density");
    let mut world = s.world().expect("world");
    run(&mut world, &mut planner, density.as_ref(), s.steps, s.dt).expect("run")
}

#[test]
fn an_own_loop_records_what_run_records() {
    let s = Scenario::from_toml_str("steps = 12\nseed = 5\n[robots]\ncount = 6\n").expect("toml");
    let ours = run_scenario(&s, s.guaranteed_planner().expect("planner"));
    assert_eq!(own_loop(&s, s.guaranteed_planner().expect("planner")), ours);
    let lloyd = run_scenario(&s, s.lloyd_planner().expect("planner"));
    assert_eq!(own_loop(&s, s.lloyd_planner().expect("planner")), lloyd);
    // The records are not empty shells: the disks hold the truth at the stated rate or so,
    // and the outer cells are there for the guaranteed planner only.
    let last = ours.steps.last().expect("steps");
    assert!(last.outer_cell_areas.iter().all(Option::is_some));
    assert!(lloyd.steps[0].outer_cell_areas.iter().all(Option::is_none));
    assert!(last.inside_disk.iter().filter(|&&b| b).count() >= 4);
}

/// A 3 × 2 grid of robots at the centres of w × h rectangles: under a uniform density each
/// cell costs its area times (w² + h²)/12.
#[test]
fn the_true_cost_of_a_grid_is_the_closed_form() {
    let (w, h) = (1.5, 0.8);
    let region =
        ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(3.0 * w, 2.0 * h)).expect("r");
    let motion = Unicycle::new(Matrix2::identity() * 1e-4).expect("motion");
    let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 1.0, 1.0).expect("sensor");
    let mut world = World::new(region, Vec::new(), motion, sensor, 3).expect("world");
    for k in 0..6 {
        let (x, y) = ((k % 3) as f64 + 0.5, (k / 3) as f64 + 0.5);
        world
            .add_robot(k as u32, Vector3::new(x * w, y * h, 0.3 * k as f64))
            .expect("robot");
    }
    let mut truth = TrueVoronoi::new();
    let cost = truth.measure(&world, &Uniform::new()).expect("cost");
    let expected = 6.0 * w * h * (w * w + h * h) / 12.0;
    assert!(
        (cost - expected).abs() <= 1e-12 * expected,
        "{cost} vs {expected}"
    );
    assert_eq!(truth.cells().len(), 6);
    for cell in truth.cells() {
        assert!((cell.area() - w * h).abs() <= 1e-12);
    }
}

#[test]
fn a_record_needs_one_report_per_robot() {
    let s = Scenario::from_toml_str("steps = 1\n[robots]\ncount = 3\n").expect("toml");
    let mut world = s.world().expect("world");
    let mut planner = s.guaranteed_planner().expect("planner");
    let odometry = vec![Vector2::zeros(); 3];
    assert!(world.sensed_input(s.dt, &odometry[..2]).is_err());
    let out = planner
        .step(&world.sensed_input(s.dt, &odometry).expect("input"))
        .expect("step");
    let fewer = StepRecord::new(&world, &out.reports[..2], 0.0, 0.0);
    assert!(matches!(fewer, Err(Error::InvalidParameter { ref name, .. }) if name == "reports"));
    let record = StepRecord::new(&world, &out.reports, 1.0, 2.0).expect("record");
    assert_eq!((record.true_cost, record.expected_cost), (1.0, 2.0));
    assert_eq!(record.true_poses, world.poses());
    for (k, (r, truth)) in out.reports.iter().zip(world.positions()).enumerate() {
        assert_eq!(record.estimated_poses[k], r.pose);
        assert_eq!(record.disks[k], r.disk);
        assert_eq!(record.cell_areas[k], r.cell.area());
        let outer = r.outer_cell.as_ref().expect("dgV").area();
        assert_eq!(record.outer_cell_areas[k], Some(outer));
        assert!(outer >= record.cell_areas[k]);
        assert_eq!(record.bounds[k], r.centroid_error_bound);
        let error = ((truth.x - r.pose.x).powi(2) + (truth.y - r.pose.y).powi(2)).sqrt();
        assert_eq!(record.inside_disk[k], error <= r.disk.radius());
    }
}

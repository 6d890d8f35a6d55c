//! Features are additive: code written against the crate compiles the same whether or not
//! `parallel` (or any other feature) is on, because the density bound is `Sync` in every
//! configuration. CI builds this file with the default features and with
//! `parallel,scenario,serde`; it is written as a downstream crate would write it, with
//! generic helpers bounded by `Density + Sync` and nothing feature-specific.

use coverage_control::coverage::{Density, FnDensity, Gaussian, GaussianMixture, Uniform};
use coverage_control::estimation::{EkfSlam, RangeBearing, SlamOptions, Unicycle};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::{
    Agent, AgentInput, AgentOptions, GuaranteedCoverage, GuaranteedCoverageOptions, Lloyd,
    LloydOptions, Localization, LocalizationInput, Planner, RobotInput, StepInput,
};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(6.0, 6.0)).unwrap()
}

fn models() -> (Unicycle, RangeBearing) {
    (
        Unicycle::new(Matrix2::identity() * 1e-4).unwrap(),
        RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU).unwrap(),
    )
}

/// Both team planners over any shareable density, boxed behind the trait.
fn team_planners<D: Density + Sync + Clone + 'static>(density: D) -> Vec<Box<dyn Planner>> {
    let (motion, sensor) = models();
    let proposed = GuaranteedCoverage::new(
        region(),
        density.clone(),
        motion.clone(),
        sensor.clone(),
        GuaranteedCoverageOptions::default(),
    )
    .unwrap();
    let lloyd = Lloyd::new(region(), density, motion, sensor, LloydOptions::default()).unwrap();
    vec![Box::new(proposed), Box::new(lloyd)]
}

/// One robot's own planner over any shareable density.
fn agent<D: Density + Sync>(density: D) -> Agent<D> {
    let (motion, sensor) = models();
    let slam = EkfSlam::new(
        Vector3::new(5.0, 5.0, 0.0),
        Matrix3::identity() * 1e-4,
        motion,
        sensor,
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

/// Every density kind drives every planner one step toward where the density lies.
fn drive<D: Density + Sync + Clone + 'static>(density: D, peak: Point2<f64>) {
    for mut planner in team_planners(density.clone()) {
        planner
            .add_robot(0, Vector3::new(5.0, 5.0, 0.0), Matrix3::zeros())
            .unwrap();
        let out = planner
            .step(&StepInput {
                dt: 0.1,
                robots: vec![RobotInput::new(0, Vector2::zeros())],
            })
            .unwrap();
        let start = Point2::new(5.0, 5.0);
        assert!((out.reports[0].target - peak).norm() < (start - peak).norm());
    }
    let mut a = agent(density);
    let out = a
        .step(&AgentInput {
            now: 0.1,
            dt: 0.1,
            localization: LocalizationInput::Odometry {
                odometry: Vector2::zeros(),
                observations: &[],
            },
            messages: &[],
            departed: &[],
        })
        .unwrap();
    let start = Point2::new(5.0, 5.0);
    assert!((out.report.robot.target - peak).norm() < (start - peak).norm());
}

#[test]
fn the_same_generic_code_drives_every_density() {
    let peak = Point2::new(1.5, 2.0);
    drive(Gaussian::isotropic(peak, 1.0).unwrap(), peak);
    drive(
        GaussianMixture::new(vec![Gaussian::isotropic(peak, 1.0).unwrap()]).unwrap(),
        peak,
    );
    // A closure over plain data is `Sync`, so it qualifies in every configuration.
    let far = 10.0;
    drive(
        FnDensity::new(move |q: &Point2<f64>| (far - (q - peak).norm()).max(0.0)),
        peak,
    );
    // Alone under a uniform density the robot heads for the region's centre.
    drive(Uniform::new(), Point2::new(3.0, 3.0));
}

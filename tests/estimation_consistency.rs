//! Long-run health and Monte Carlo consistency of EKF-SLAM on a robot circling a ring of
//! landmarks.

use coverage_control::estimation::{
    Association, EkfSlam, Linearization, MotionModel, Observation, ObservationModel, RangeBearing,
    SlamOptions, Unicycle, pose_error, wrap_angle,
};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{ChiSquared, ContinuousCDF};

const DT: f64 = 0.1;
/// Nominal (v, ω): 1 m/s on a circle of radius 5 m about (0, 5), one lap in about 314 steps.
const CONTROL: [f64; 2] = [1.0, 0.2];

/// Steers the estimated pose onto the circle of radius 5 m about (0, 5), counter-clockwise
/// at 1 m/s, so that the true path stays among the landmarks over long runs.
fn circle_control(estimate: &Vector3<f64>) -> Vector2<f64> {
    let (v, radius) = (CONTROL[0], 5.0);
    let rel = estimate.xy() - Vector2::new(0.0, 5.0);
    let tangent = rel.y.atan2(rel.x) + std::f64::consts::FRAC_PI_2;
    let desired = tangent + (0.5 * (rel.norm() - radius)).atan();
    let omega = CONTROL[1] + 1.5 * wrap_angle(desired - estimate.z);
    Vector2::new(v, omega.clamp(-1.0, 1.0))
}

/// The scenario's fixed parts: models, landmarks, initial belief.
struct Scenario {
    motion: Unicycle,
    sensor: RangeBearing,
    landmarks: Vec<Point2<f64>>,
    p0: Matrix3<f64>,
}

impl Scenario {
    fn new() -> Self {
        let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
            0.1f64.powi(2),
            0.05f64.powi(2),
        )))
        .unwrap();
        let sensor = RangeBearing::new(
            Matrix2::from_diagonal(&Vector2::new(0.1f64.powi(2), 1f64.to_radians().powi(2))),
            7.0,
            std::f64::consts::PI,
        )
        .unwrap();
        // Twelve landmarks outside the path and four inside, at least 3 m apart.
        let mut landmarks: Vec<_> = (0..12)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 12.0;
                Point2::new(8.0 * a.cos(), 5.0 + 8.0 * a.sin())
            })
            .collect();
        landmarks.extend([
            Point2::new(1.5, 5.0),
            Point2::new(-1.5, 5.0),
            Point2::new(0.0, 6.5),
            Point2::new(0.0, 3.5),
        ]);
        Self {
            motion,
            sensor,
            landmarks,
            p0: Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 1e-5)),
        }
    }

    /// A seeded run: true trajectory, noisy controls and measurements, and the filter.
    fn run(
        &self,
        seed: u64,
        options: SlamOptions,
        steps: usize,
        mut visit: impl FnMut(usize, &EkfSlam, &Vector3<f64>, &[Observation], &[Association]),
    ) {
        let mut rng = StdRng::seed_from_u64(seed);
        let estimate0 = Vector3::zeros();
        // The true start is a draw from the initial belief.
        let l = self.p0.cholesky().unwrap().unpack();
        let e = Vector3::new(
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
        );
        let mut truth: Vector3<f64> = estimate0 + l * e;
        let mut slam = EkfSlam::new(
            estimate0,
            self.p0,
            self.motion.clone(),
            self.sensor.clone(),
            options,
        )
        .unwrap();
        for step in 1..=steps {
            let u = circle_control(&slam.pose());
            let applied = self.motion.sample_control(&u, &mut rng);
            truth = self.motion.propagate(&truth, &applied, DT);
            slam.predict(&u, DT).unwrap();
            let obs: Vec<_> = self
                .landmarks
                .iter()
                .enumerate()
                .filter(|(_, lm)| self.sensor.in_view(&truth, lm))
                .map(|(id, lm)| {
                    Observation::from_measurement(
                        &self.sensor.sample(&truth, lm, &mut rng),
                        Some(id),
                    )
                })
                .collect();
            let report = slam.update(&obs).unwrap();
            visit(step, &slam, &truth, &obs, &report.associations);
        }
    }
}

/// The 95% interval of the mean of `runs` independent $\chi^2_3$ draws.
fn mean_nees_interval(runs: usize) -> (f64, f64) {
    let dof = 3.0 * runs as f64;
    let chi2 = ChiSquared::new(dof).unwrap();
    (
        chi2.inverse_cdf(0.025) / runs as f64,
        chi2.inverse_cdf(0.975) / runs as f64,
    )
}

const RUNS: usize = 50;
/// The horizon over which the test asserts consistency (about two thirds of a lap).
const HORIZON: usize = 200;
/// How far the runs continue, only to report the drift beyond the horizon.
const REPORT_TO: usize = 1000;

/// Mean pose NEES per step over `RUNS` seeded runs, and the count of wrong associations.
fn monte_carlo(options: SlamOptions, first_seed: u64) -> (Vec<f64>, usize, usize) {
    let scenario = Scenario::new();
    let mut sum = vec![0.0; REPORT_TO + 1];
    let mut wrong = 0;
    let mut fused = 0;
    for run in 0..RUNS {
        // Map index -> true id of the landmark it was created from.
        let mut origin: Vec<usize> = Vec::new();
        scenario.run(
            first_seed + run as u64,
            options,
            REPORT_TO,
            |step, slam, truth, obs, assoc| {
                for (o, a) in obs.iter().zip(assoc) {
                    let id = o.id.unwrap();
                    match *a {
                        Association::Created { landmark } => {
                            assert_eq!(landmark, origin.len());
                            origin.push(id);
                        }
                        Association::Fused { landmark, .. } => {
                            fused += 1;
                            if origin[landmark] != id {
                                wrong += 1;
                            }
                        }
                        _ => {}
                    }
                }
                sum[step] += slam.pose_nees(truth).unwrap();
            },
        );
    }
    (sum.iter().map(|s| s / RUNS as f64).collect(), wrong, fused)
}

fn window_mean(v: &[f64], from: usize, to: usize) -> f64 {
    v[from..=to].iter().sum::<f64>() / (to - from + 1) as f64
}

/// Mean pose NEES over the assertion horizon and over the last 200 steps reported.
fn check_consistency(options: SlamOptions, label: &str) -> (f64, f64) {
    let (mean, wrong, fused) = monte_carlo(options, 1000);
    let (lo, hi) = mean_nees_interval(RUNS);
    let window = window_mean(&mean, 1, HORIZON);
    let later: Vec<String> = [(201, 400), (401, 600), (601, 800), (801, 1000)]
        .iter()
        .map(|&(a, b)| format!("{a}-{b}: {:.2}", window_mean(&mean, a, b)))
        .collect();
    eprintln!(
        "{label}: mean pose NEES over steps 1-{HORIZON} = {window:.3} (95% band [{lo:.3}, {hi:.3}]); beyond: {}; wrong associations {wrong} of {fused}",
        later.join(", ")
    );
    assert!(
        window > lo && window < hi,
        "{label}: window mean NEES {window} outside [{lo}, {hi}]"
    );
    assert_eq!(wrong, 0, "{label}: wrong associations");
    (window, window_mean(&mean, 801, 1000))
}

#[test]
fn pose_nees_is_consistent_with_known_ids() {
    check_consistency(SlamOptions::default(), "known ids");
}

#[test]
fn first_estimates_jacobians_are_consistent_and_drift_less() {
    let fej = SlamOptions {
        linearization: Linearization::FirstEstimates,
        ..SlamOptions::default()
    };
    let (_, fej_late) = check_consistency(fej, "first-estimates Jacobians");
    let (_, std_late) = {
        let (mean, _, _) = monte_carlo(SlamOptions::default(), 1000);
        (0.0, window_mean(&mean, 801, 1000))
    };
    eprintln!(
        "steps 801-1000: mean pose NEES {fej_late:.3} (FEJ) against {std_late:.3} (standard)"
    );
    // FEJ gains no spurious heading information: it is not over-confident at the end of
    // the long run either, nor more so than the standard filter on the same seeds.
    let (_, hi) = mean_nees_interval(RUNS);
    assert!(fej_late < hi, "FEJ late NEES {fej_late}");
    assert!(
        fej_late <= std_late,
        "FEJ {fej_late} vs standard {std_late}"
    );
}

#[test]
fn pose_nees_is_consistent_with_nearest_neighbour_association() {
    check_consistency(SlamOptions::nearest_neighbour(), "nearest neighbour");
}

#[test]
fn ten_thousand_steps_keep_a_healthy_covariance_and_bounded_error() {
    let scenario = Scenario::new();
    let mut worst_position: f64 = 0.0;
    let mut worst_heading: f64 = 0.0;
    scenario.run(
        7,
        SlamOptions::default(),
        10_000,
        |step, slam, truth, _, _| {
            let e = pose_error(&slam.pose(), truth);
            worst_position = worst_position.max(e.xy().norm());
            worst_heading = worst_heading.max(e.z.abs());
            if step % 50 == 0 {
                let p = slam.covariance().into_owned();
                assert!(
                    p.iter().all(|v| v.is_finite()),
                    "step {step}: non-finite covariance"
                );
                assert_eq!(
                    p,
                    p.transpose(),
                    "step {step}: covariance not exactly symmetric"
                );
                assert!(
                    p.clone().cholesky().is_some(),
                    "step {step}: covariance not positive definite"
                );
                assert!(slam.state().iter().all(|v| v.is_finite()));
            }
        },
    );
    eprintln!(
        "10,000 steps: worst position error {worst_position:.3} m, worst heading error {worst_heading:.4} rad"
    );
    // The map anchors the pose: loop closures keep the error at the scale of the landmark
    // uncertainty instead of letting dead reckoning drift (which would reach metres).
    assert!(worst_position < 1.0, "position error {worst_position}");
    assert!(worst_heading < 0.2, "heading error {worst_heading}");
}

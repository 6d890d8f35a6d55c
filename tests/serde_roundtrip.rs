//! serde on the public data types (the `serde` feature): every type survives a JSON and a
//! postcard round trip unchanged, values come from real runs or proptest, and data that would
//! make an invalid value (a non-convex region, a negative radius, a NaN, a covariance that is
//! not positive definite…) is a deserialization error.

use std::fmt::Debug;

use coverage_control::control::{MomentumDescent, MomentumGains, TrackerLimits, UnicycleTracker};
use coverage_control::coverage::{
    Gaussian, GaussianMixture, GridDensity, Moments, Uniform, moments,
};
use coverage_control::estimation::{
    EkfSlam, Linearization, NoiseTimeBase, Observation, ObservationModel, RangeBearing,
    RangeBearingFitOptions, SlamOptions, Unicycle, UnicycleMode, UpdateReport,
};
use coverage_control::geometry::{Cell, ConvexPolygon, Disk, Partitioner};
use coverage_control::planner::{
    Agent, AgentInput, AgentOptions, AgentOutput, DiskMessage, GuaranteedCoverage,
    GuaranteedCoverageOptions, Lloyd, LloydOptions, Localization, LocalizationInput, Planner,
    StepInput, StepOutput,
};
use coverage_control::sim::{History, World, run};
use coverage_control::transport::BusOptions;
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use proptest::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// `value` through JSON and back.
fn via_json<T: Serialize + DeserializeOwned>(value: &T) -> T {
    let text = serde_json::to_string(value).expect("serialize to JSON");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("read back {text}: {e}"))
}

/// `value` through postcard and back.
fn via_postcard<T: Serialize + DeserializeOwned>(value: &T) -> T {
    let bytes = postcard::to_allocvec(value).expect("serialize to postcard");
    postcard::from_bytes(&bytes).expect("read back postcard")
}

/// Both round trips give `value` back exactly.
fn assert_round_trips<T: Serialize + DeserializeOwned + PartialEq + Debug>(value: &T) {
    assert_eq!(&via_json(value), value, "JSON");
    assert_eq!(&via_postcard(value), value, "postcard");
}

fn region() -> ConvexPolygon {
    ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap()
}

fn motion() -> Unicycle {
    Unicycle::new(Matrix2::from_diagonal(&Vector2::new(1e-3, 1e-4))).unwrap()
}

fn sensor() -> RangeBearing {
    RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(1e-3, 1e-4)), 4.0, 6.0).unwrap()
}

fn landmarks() -> Vec<Point2<f64>> {
    (0..4)
        .flat_map(|i| (0..4).map(move |j| Point2::new(1.5 + 2.3 * i as f64, 1.5 + 2.3 * j as f64)))
        .collect()
}

const STARTS: [(f64, f64); 4] = [(1.0, 1.0), (2.0, 8.5), (8.0, 2.0), (6.0, 6.5)];

/// A recorded run of the proposed planner: histories, reports, cells from the real code.
fn recorded_run(steps: usize) -> History {
    let density = Gaussian::isotropic(Point2::new(3.0, 4.0), 2.0).unwrap();
    let mut world = World::new(region(), landmarks(), motion(), sensor(), 7).unwrap();
    let mut planner = GuaranteedCoverage::new(
        region(),
        density,
        motion(),
        sensor(),
        GuaranteedCoverageOptions::default(),
    )
    .unwrap();
    for (id, (x, y)) in STARTS.iter().enumerate() {
        let pose = Vector3::new(*x, *y, 0.3 * id as f64);
        world.add_robot(id as u32, pose).unwrap();
        planner
            .add_robot(id as u32, pose, Matrix3::identity() * 1e-3)
            .unwrap();
    }
    run(&mut world, &mut planner, &density, steps, 0.1).unwrap()
}

#[test]
fn history_round_trips_through_its_json_methods_and_both_formats() {
    let history = recorded_run(12);
    assert_eq!(history.steps.len(), 12);
    assert!(history.final_reports.iter().all(|r| r.outer_cell.is_some()));
    let json = history.to_json().unwrap();
    assert_eq!(History::from_json(&json).unwrap(), history);
    assert_round_trips(&history);
    for record in &history.steps {
        assert_round_trips(record);
    }
}

#[test]
fn lloyd_history_round_trips() {
    let mut world = World::new(region(), landmarks(), motion(), sensor(), 3).unwrap();
    let mut planner = Lloyd::new(
        region(),
        Uniform::new(),
        motion(),
        sensor(),
        LloydOptions::default(),
    )
    .unwrap();
    for (id, (x, y)) in STARTS.iter().enumerate() {
        let pose = Vector3::new(*x, *y, 0.0);
        world.add_robot(id as u32, pose).unwrap();
        planner
            .add_robot(id as u32, pose, Matrix3::zeros())
            .unwrap();
    }
    let history = run(&mut world, &mut planner, &Uniform::new(), 6, 0.1).unwrap();
    assert_eq!(
        History::from_json(&history.to_json().unwrap()).unwrap(),
        history
    );
    assert_round_trips(&history);
}

#[test]
fn step_inputs_and_outputs_round_trip() {
    let density = Gaussian::isotropic(Point2::new(3.0, 4.0), 2.0).unwrap();
    let mut world = World::new(region(), landmarks(), motion(), sensor(), 11).unwrap();
    let mut planner = GuaranteedCoverage::new(
        region(),
        density,
        motion(),
        sensor(),
        GuaranteedCoverageOptions {
            centroid_error_weight: 0.5,
            ..GuaranteedCoverageOptions::default()
        },
    )
    .unwrap();
    for (id, (x, y)) in STARTS.iter().enumerate() {
        let pose = Vector3::new(*x, *y, 0.0);
        world.add_robot(id as u32, pose).unwrap();
        planner
            .add_robot(id as u32, pose, Matrix3::identity() * 1e-3)
            .unwrap();
    }
    let mut odometry = vec![Vector2::zeros(); STARTS.len()];
    for _ in 0..3 {
        let robots = world
            .sense()
            .into_iter()
            .zip(&odometry)
            .enumerate()
            .map(
                |(id, (observations, u))| coverage_control::planner::RobotInput {
                    id: id as u32,
                    odometry: *u,
                    observations,
                },
            )
            .collect();
        let input = StepInput { dt: 0.1, robots };
        assert!(input.robots.iter().any(|r| !r.observations.is_empty()));
        assert_round_trips(&input);
        let out: StepOutput = planner.step(&input).unwrap();
        assert_round_trips(&out);
        for (command, report) in out.commands.iter().zip(&out.reports) {
            assert_round_trips(command);
            assert_round_trips(report);
            assert_round_trips(&report.cell);
        }
        odometry = world.advance(&out.commands, 0.1).unwrap();
    }
}

#[test]
fn agent_outputs_and_filter_reports_round_trip() {
    let density = Gaussian::isotropic(Point2::new(2.0, 2.0), 3.0).unwrap();
    let slam = EkfSlam::new(
        Vector3::new(5.0, 5.0, 0.0),
        Matrix3::identity() * 1e-3,
        motion(),
        sensor(),
        SlamOptions::default(),
    )
    .unwrap();
    let mut agent = Agent::new(
        0,
        region(),
        density,
        Localization::Slam(Box::new(slam.clone())),
        AgentOptions {
            communication_range: Some(3.0),
            max_speed: Some(0.8),
            ..AgentOptions::default()
        },
    )
    .unwrap();
    let neighbour = DiskMessage {
        robot: 1,
        sequence: 4,
        stamp: 0.05,
        center: Point2::new(6.0, 6.0),
        radius: 0.2,
        confidence: 0.99,
        position_covariance: Matrix2::identity() * 4e-3,
        max_speed: 0.5,
    };
    let z = sensor().observe(&slam.pose(), &Point2::new(6.0, 4.0));
    let observations = [Observation::new(z.x, z.y, 3)];
    let out: AgentOutput = agent
        .step(&AgentInput {
            now: 0.1,
            dt: 0.1,
            localization: LocalizationInput::Odometry {
                odometry: Vector2::new(0.1, 0.0),
                observations: &observations,
            },
            messages: &[neighbour],
            departed: &[],
        })
        .unwrap();
    assert_eq!(out.report.neighbours.len(), 1);
    assert_round_trips(&out);
    assert_round_trips(&out.report);
    assert_round_trips(&out.report.neighbours[0]);
    assert_round_trips(&neighbour);

    let mut filter = slam;
    let report: UpdateReport = filter
        .update(&[
            Observation::new(z.x, z.y, 3),
            Observation::new(f64::NAN, 0.0, 4),
        ])
        .unwrap();
    assert_eq!(report.created(), vec![0]);
    assert_eq!(report.rejected().len(), 1);
    assert_round_trips(&report);
}

#[test]
fn options_and_models_round_trip_with_infinite_fields() {
    let gains = MomentumGains::default();
    assert!(gains.max_step.is_infinite());
    // JSON has no infinity: the unbounded step is written as a name, not as `null`.
    let json = serde_json::to_string(&gains).unwrap();
    assert!(json.contains(r#""max_step":"inf""#), "{json}");
    assert_round_trips(&gains);
    assert_round_trips(&GuaranteedCoverageOptions::default());
    assert_round_trips(&LloydOptions::default());
    assert_round_trips(&AgentOptions {
        max_speed: Some(0.5),
        communication_range: Some(2.5),
        ..AgentOptions::default()
    });
    assert_round_trips(&SlamOptions {
        linearization: Linearization::FirstEstimates,
        max_measurement_lag: f64::INFINITY,
        ..SlamOptions::nearest_neighbour()
    });
    assert_round_trips(&TrackerLimits::default());
    assert_round_trips(&UnicycleTracker::new(TrackerLimits::default()).unwrap());
    assert_round_trips(&RangeBearingFitOptions::default());
    assert_round_trips(&BusOptions {
        delay: 0.05,
        loss: 0.1,
        seed: 9,
    });
    assert_round_trips(&Uniform::with_weight(2.5).unwrap());
    let unbounded = RangeBearing::new(Matrix2::identity() * 1e-2, f64::INFINITY, 1.5)
        .unwrap()
        .with_mount(Vector2::new(0.1, -0.05), 0.2)
        .unwrap()
        .with_range_proportional_noise(0.01)
        .unwrap();
    assert_round_trips(&unbounded);
    let fitted = Unicycle::per_second(Matrix2::from_diagonal(&Vector2::new(2e-3, 1e-3)))
        .unwrap()
        .with_speed_noise(Matrix2::new(0.1, 0.0, 0.0, 0.2))
        .unwrap()
        .with_mode(UnicycleMode::Euler);
    assert_eq!(fitted.time_base(), NoiseTimeBase::PerSecond);
    assert_round_trips(&fitted);
}

/// A Gaussian is written by its covariance and rebuilt through a Cholesky factor, so a
/// round trip may move the factor by rounding: compare what it computes, to 1e-12.
fn assert_gaussian_close(a: &Gaussian, b: &Gaussian) {
    assert_eq!(a.mean(), b.mean());
    assert_eq!(a.weight(), b.weight());
    let scale = a.covariance().amax();
    assert!((a.covariance() - b.covariance()).amax() <= 1e-12 * scale);
}

/// A convex polygon: `n` points on an ellipse at increasing angles.
fn convex_polygon() -> impl Strategy<Value = ConvexPolygon> {
    (
        3usize..12,
        0.5f64..50.0,
        0.5f64..50.0,
        -1e3f64..1e3,
        -1e3f64..1e3,
        0.0f64..1.0,
    )
        .prop_map(|(n, a, b, cx, cy, phase)| {
            let vertices = (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * (k as f64 + phase) / n as f64;
                    Point2::new(cx + a * t.cos(), cy + b * t.sin())
                })
                .collect();
            ConvexPolygon::new(vertices).unwrap()
        })
}

fn gaussian() -> impl Strategy<Value = Gaussian> {
    (
        -10.0f64..10.0,
        -10.0f64..10.0,
        0.1f64..5.0,
        0.1f64..5.0,
        -0.9f64..0.9,
        0.0f64..3.0,
    )
        .prop_map(|(x, y, sx, sy, rho, w)| {
            let c = Matrix2::new(sx * sx, rho * sx * sy, rho * sx * sy, sy * sy);
            Gaussian::new(Point2::new(x, y), c)
                .unwrap()
                .with_weight(w)
                .unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn disks_round_trip(x in -1e6f64..1e6, y in -1e6f64..1e6, r in 0.0f64..1e3) {
        assert_round_trips(&Disk::new(Point2::new(x, y), r).unwrap());
    }

    #[test]
    fn polygons_round_trip_bit_for_bit(polygon in convex_polygon()) {
        let back = via_json(&polygon);
        prop_assert_eq!(&back, &polygon);
        prop_assert_eq!(back.area().to_bits(), polygon.area().to_bits());
        prop_assert_eq!(&via_postcard(&polygon), &polygon);
    }

    #[test]
    fn partition_cells_round_trip(
        sites in proptest::collection::vec((0.5f64..9.5, 0.5f64..9.5, 0.0f64..0.4), 2..7),
    ) {
        let disks: Vec<Disk> = sites
            .iter()
            .map(|&(x, y, r)| Disk::new(Point2::new(x, y), r).unwrap())
            .collect();
        let centres: Vec<_> = disks.iter().map(Disk::center).collect();
        let mut partitioner = Partitioner::new();
        // Coincident sites are refused by the partition itself; nothing to serialise then.
        let Ok(voronoi) = partitioner.voronoi_cells(&region(), &centres) else {
            return Ok(());
        };
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        partitioner
            .guaranteed_and_dual_cells_into(&region(), &disks, 5e-3, &mut gv, &mut dgv)
            .unwrap();
        for cell in voronoi.iter().chain(&gv).chain(&dgv) {
            prop_assert_eq!(&via_json(cell), cell);
            prop_assert_eq!(&via_postcard(cell), cell);
        }
    }

    #[test]
    fn gaussians_and_mixtures_round_trip(
        gs in proptest::collection::vec(gaussian(), 1..4),
    ) {
        for g in &gs {
            assert_gaussian_close(&via_json(g), g);
            assert_gaussian_close(&via_postcard(g), g);
        }
        let mixture = GaussianMixture::new(gs).unwrap();
        for back in [via_json(&mixture), via_postcard(&mixture)] {
            prop_assert_eq!(back.components().len(), mixture.components().len());
            for (a, b) in back.components().iter().zip(mixture.components()) {
                assert_gaussian_close(a, b);
            }
        }
    }

    #[test]
    fn moments_round_trip_exactly(polygon in convex_polygon(), g in gaussian()) {
        let m: Moments = moments(&polygon, &g).unwrap();
        assert_round_trips(&m);
        assert_round_trips(&Moments::zero());
    }

    #[test]
    fn grids_round_trip(
        nx in 2usize..6,
        ny in 2usize..6,
        seed in proptest::collection::vec(0.0f64..5.0, 36),
    ) {
        let values = seed[..nx * ny].to_vec();
        let grid = GridDensity::new(Point2::new(-1.0, 2.0), Vector2::new(0.5, 0.25), nx, ny, values)
            .unwrap();
        assert_round_trips(&grid);
    }

    #[test]
    fn observations_and_descents_round_trip(
        range in 0.0f64..100.0,
        bearing in -std::f64::consts::PI..std::f64::consts::PI,
        id in proptest::option::of(0usize..1000),
        wx in -1.0f64..1.0,
        wy in -1.0f64..1.0,
    ) {
        assert_round_trips(&Observation::from_measurement(&Vector2::new(range, bearing), id));
        let mut descent = MomentumDescent::new(MomentumGains::default()).unwrap();
        descent.step(&Vector2::new(wx, wy)).unwrap();
        assert_round_trips(&descent);
    }
}

/// The error from reading `json` as a `T`; fails the test if it reads.
fn json_error<T: DeserializeOwned + Debug>(json: &str) -> String {
    match serde_json::from_str::<T>(json) {
        Ok(v) => panic!("{json} was read as {v:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn invalid_geometry_is_a_deserialization_error() {
    let e = json_error::<ConvexPolygon>(r#"{"vertices":[[0,0],[4,0],[1,1],[4,4],[0,4]]}"#);
    assert!(e.contains("not convex"), "{e}");
    let e = json_error::<ConvexPolygon>(r#"{"vertices":[[0,0],[1,1],[2,2]]}"#);
    assert!(e.contains("degenerate") || e.contains("at least 3"), "{e}");
    let e = json_error::<ConvexPolygon>(r#"{"vertices":[[0,0],[1,0]]}"#);
    assert!(e.contains("at least 3"), "{e}");
    let e = json_error::<Disk>(r#"{"center":[1,2],"radius":-0.5}"#);
    assert!(e.contains("negative"), "{e}");
    let e = json_error::<Disk>(r#"{"center":[1,2],"radius":0.5,"extra":1}"#);
    assert!(e.contains("unknown field"), "{e}");
    // A clockwise outline about its kernel, and one that winds twice.
    let e = json_error::<Cell>(
        r#"{"kind":"Voronoi","kernel":[0.5,0.5],"vertices":[[0,0],[0,1],[1,1],[1,0]]}"#,
    );
    assert!(e.contains("clockwise"), "{e}");
    let twice: Vec<String> = (0..10)
        .map(|k| {
            let t = std::f64::consts::TAU * 2.0 * k as f64 / 10.0 + 0.1;
            format!("[{},{}]", t.cos(), t.sin())
        })
        .collect();
    let e = json_error::<Cell>(&format!(
        r#"{{"kind":"DualGuaranteed","kernel":[0,0],"vertices":[{}]}}"#,
        twice.join(",")
    ));
    assert!(e.contains("winds"), "{e}");
}

/// A disk as plain fields, to write values the real type refuses (NaN has no JSON form).
#[derive(Serialize)]
struct RawDisk {
    center: Point2<f64>,
    radius: f64,
}

#[test]
fn nan_is_refused_in_binary_data() {
    for raw in [
        RawDisk {
            center: Point2::new(1.0, 2.0),
            radius: f64::NAN,
        },
        RawDisk {
            center: Point2::new(f64::NAN, 2.0),
            radius: 1.0,
        },
        RawDisk {
            center: Point2::new(1.0, 2.0),
            radius: f64::INFINITY,
        },
    ] {
        let bytes = postcard::to_allocvec(&raw).unwrap();
        let e = postcard::from_bytes::<Disk>(&bytes).unwrap_err();
        assert!(matches!(e, postcard::Error::SerdeDeCustom), "{e:?}");
    }
    let e = json_error::<Gaussian>(r#"{"mean":[0,0],"covariance":[1,0,0,"NaN"],"weight":1}"#);
    assert!(e.contains("invalid type"), "{e}");
}

#[test]
fn invalid_densities_models_and_states_are_refused() {
    // Not positive definite, not symmetric, negative weight.
    for json in [
        r#"{"mean":[0,0],"covariance":[1,2,2,1],"weight":1}"#,
        r#"{"mean":[0,0],"covariance":[1,0.5,0,1],"weight":1}"#,
        r#"{"mean":[0,0],"covariance":[1,0,0,1],"weight":-1}"#,
    ] {
        json_error::<Gaussian>(json);
    }
    assert!(json_error::<GaussianMixture>(r#"{"components":[]}"#).contains("at least one"));
    assert!(json_error::<Uniform>(r#"{"weight":-2}"#).contains("negative"));
    let e = json_error::<GridDensity>(
        r#"{"origin":[0,0],"spacing":[1,1],"nx":2,"ny":2,"values":[0,1,2]}"#,
    );
    assert!(e.contains("expected 4"), "{e}");
    json_error::<GridDensity>(
        r#"{"origin":[0,0],"spacing":[1,1],"nx":2,"ny":2,"values":[0,1,2,-3]}"#,
    );
    json_error::<Moments>(r#"{"mass":-1,"first_moment":[0,0],"central_second_moment":0}"#);
    json_error::<Moments>(r#"{"mass":0,"first_moment":[1,0],"central_second_moment":0}"#);
    json_error::<Unicycle>(
        r#"{"control_noise":[-1,0,0,1],"mode":"ExactArc","speed_gains":[0,0,0,0],"time_base":"PerStep"}"#,
    );
    json_error::<Unicycle>(
        r#"{"control_noise":[1,0,0,1],"mode":"ExactArc","speed_gains":[-1,0,0,0],"time_base":"PerStep"}"#,
    );
    let e = json_error::<RangeBearing>(
        r#"{"noise":[1,0,0,1],"max_range":"inf","field_of_view":7,"mount":[0,0],"mount_yaw":0,"range_noise_slope":0}"#,
    );
    assert!(e.contains("field of view"), "{e}");
    json_error::<RangeBearing>(
        r#"{"noise":[1,0,0,1],"max_range":"far","field_of_view":1,"mount":[0,0],"mount_yaw":0,"range_noise_slope":0}"#,
    );
    let e = json_error::<MomentumDescent>(
        r#"{"gains":{"step_size":0.3,"momentum":1.0,"max_step":"inf","nesterov":false},"velocity":[0,0]}"#,
    );
    assert!(e.contains("momentum"), "{e}");
    let e = json_error::<UnicycleTracker>(
        r#"{"max_speed":-1,"max_turn_rate":2,"heading_gain":2,"allow_reverse":false,"dead_band":0.01}"#,
    );
    assert!(e.contains("max_speed"), "{e}");
}

#[test]
fn a_history_with_a_bad_value_neither_writes_nor_reads() {
    let history = recorded_run(2);
    let mut broken = history.clone();
    broken.steps[0].true_cost = f64::NAN;
    assert!(matches!(
        broken.to_json(),
        Err(coverage_control::Error::InvalidParameter { .. })
    ));
    // A negative radius edited into a stored run.
    let json = history.to_json().unwrap();
    let radius = history.steps[0].disks[0].radius();
    let needle = format!(r#""radius":{}"#, serde_json::to_string(&radius).unwrap());
    assert!(json.contains(&needle));
    let edited = json.replacen(&needle, r#""radius":-1.0"#, 1);
    let e = History::from_json(&edited).unwrap_err();
    assert!(matches!(e, coverage_control::Error::Decode { .. }), "{e}");
    assert!(e.to_string().contains("negative"), "{e}");
    assert!(History::from_json("{").is_err());
}

/// A run saved as JSON and read back draws the same figures, byte for byte, as the run itself
/// (what `examples/replay.rs` does with a file).
#[cfg(all(feature = "plot", feature = "scenario"))]
#[test]
fn a_replayed_history_draws_the_same_figures() {
    use coverage_control::plot::{self, CostOptions, PathsOptions};
    use coverage_control::sim::Scenario;
    let mut s = Scenario::paper();
    s.steps = 25;
    s.robots.count = 4;
    let recorded = s.run_guaranteed().unwrap();
    let replayed = History::from_json(&recorded.to_json().unwrap()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (region, landmarks) = (s.region().unwrap(), s.landmark_positions().unwrap());
    let mut figures = Vec::new();
    for (name, history) in [("recorded", &recorded), ("replayed", &replayed)] {
        let costs = dir.path().join(format!("{name}_costs.svg"));
        plot::costs(&costs, &[("run", history)], &CostOptions::default()).unwrap();
        let paths = dir.path().join(format!("{name}_paths.svg"));
        plot::paths(
            &paths,
            history,
            &region,
            &landmarks,
            &PathsOptions::default(),
        )
        .unwrap();
        let read = |p: &std::path::Path| std::fs::read(p).unwrap();
        figures.push((read(&costs), read(&paths)));
    }
    assert!(figures[0].0.len() > 1000 && figures[0].1.len() > 1000);
    assert_eq!(figures[0], figures[1]);
}

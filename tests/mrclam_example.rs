//! Runs `examples/mrclam` on a synthetic dataset in the published UTIAS MRCLAM format, since
//! the real one is not in the repository: the loader must read it back exactly, the whole
//! pipeline must meet its own `--check` targets on well-specified data and recover the noise
//! it was simulated with, and a malformed folder must be an error naming file and line.
//!
//! The synthetic folder: two robots and six landmarks. Each robot logs commanded velocities
//! at ~30 Hz with irregular stamps (a few repeated, one 1.2 s gap); its true motion follows
//! the commands with white control noise of a known per-second density, integrated by the
//! crate's own [`Unicycle`] on a 10 ms grid (and at every stamp); Vicon-like ground truth at
//! 100 Hz starts 3 s before the first command; a camera reports at ~5 Hz every landmark within
//! 6 m and ±0.5 rad with white noise $\sigma_r^2 = a^2 + (b r)^2$ and $\sigma_\varphi$, plus a
//! few sightings of the other robot and one misread barcode.

#[allow(dead_code)]
#[path = "../examples/mrclam/main.rs"]
mod mrclam;

use std::collections::BTreeSet;
use std::ffi::OsStr;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use clap::Parser;
use coverage_control::estimation::{MotionModel, ObservationModel, RangeBearing, Unicycle};
use coverage_control::wrap_angle;
use mrclam::data::{Dataset, LoadError, Measurement, MeasurementCounts};
use nalgebra::{Matrix2, Point2, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;
use tempfile::TempDir;

type TestResult = Result<(), Box<dyn std::error::Error>>;

/// Absolute stamps are this many seconds plus milliseconds since it, like the real logs.
const EPOCH_S: i64 = 1_248_272_260;
/// Length of each robot's run, from its first command [ms].
const RUN_MS: i64 = 300_000;
/// Ground truth starts this long before the first command [ms].
const TRUTH_LEAD_MS: i64 = 3_000;
/// And ends this long after the run [ms].
const TRUTH_TAIL_MS: i64 = 1_000;
/// Step of the simulation grid and of the ground truth [ms].
const GRID_MS: i64 = 10;
/// The one long stretch without odometry [ms], starting near the middle of the run.
const GAP_MS: i64 = 1_200;
/// Odometry records whose stamp is written twice.
const REPEATS: [usize; 4] = [300, 2_100, 4_400, 7_000];

/// Control-noise density $(f_v, f_\omega)$ [(m/s)²·s, (rad/s)²·s].
const CONTROL_DENSITY: [f64; 2] = [4e-4, 1e-3];
/// $a$ of $\sigma_r^2 = a^2 + (b r)^2$ [m].
const RANGE_STD0: f64 = 0.03;
/// $b$.
const RANGE_SLOPE: f64 = 0.025;
/// $\sigma_\varphi$ [rad].
const BEARING_STD: f64 = 0.025;
const MAX_RANGE: f64 = 6.0;
const FIELD_OF_VIEW: f64 = 1.0;

/// `(subject, barcode)` of the robots.
const ROBOTS: [(usize, usize); 2] = [(1, 5), (2, 14)];
/// `(subject, barcode, x, y)` of the landmarks: three at each end of a 6 m × 3 m arena that
/// the robots cross end to end, so that a frame mostly holds two or three landmarks at ranges
/// from under 1 m to 6 m (what the range-slope fit needs).
const LANDMARKS: [(usize, usize, f64, f64); 6] = [
    (6, 27, -0.5, 0.2),
    (7, 54, -0.6, 1.6),
    (8, 70, -0.5, 2.9),
    (9, 36, 6.5, 0.3),
    (10, 18, 6.6, 1.4),
    (11, 25, 6.5, 2.8),
];
/// A barcode in no table.
const MISREAD: usize = 61;
/// Sightings of the other robot per log.
const ROBOT_SIGHTINGS: usize = 5;
/// Survey standard deviation of the landmarks [m].
const SURVEY_STD: f64 = 0.001;

/// An absolute stamp `ms` milliseconds after the epoch, as written and as read.
fn stamp(ms: i64) -> (String, f64) {
    let text = format!(
        "{}.{:03}",
        EPOCH_S + ms.div_euclid(1000),
        ms.rem_euclid(1000)
    );
    let value = text.parse().expect("a formatted stamp parses");
    (text, value)
}

/// `x` with `digits` decimals, as written and as read.
fn quantised(x: f64, digits: usize) -> (String, f64) {
    let text = format!("{x:.digits$}");
    let value = text.parse().expect("a formatted number parses");
    (text, value)
}

/// What the generator wrote for one robot, with the values as the files hold them.
struct RobotRecord {
    id: usize,
    odometry: Vec<(f64, Vector2<f64>)>,
    measurements: Vec<Measurement>,
    truth: Vec<(f64, Vector3<f64>)>,
    repeated: usize,
    /// Start stamp and length of the 1.2 s gap [s].
    gap: (f64, f64),
    counts: MeasurementCounts,
}

/// A synthetic MRCLAM folder and what was written to it.
struct Synthetic {
    dir: TempDir,
    robots: Vec<RobotRecord>,
}

impl Synthetic {
    fn path(&self) -> &Path {
        self.dir.path()
    }
}

/// The commanded velocity of a waypoint follower that sees the true pose (as the people
/// driving the real robots did): on arrival it picks a waypoint near the other end.
fn command(pose: &Vector3<f64>, waypoint: &mut Point2<f64>, rng: &mut StdRng) -> Vector2<f64> {
    let mut to = waypoint.coords - pose.xy();
    if to.norm() < 0.25 {
        let x = if waypoint.x < 3.0 { 5.2 } else { 0.8 };
        *waypoint = Point2::new(x + rng.random_range(-0.3..0.3), rng.random_range(0.4..2.6));
        to = waypoint.coords - pose.xy();
    }
    let e = wrap_angle(to.y.atan2(to.x) - pose.z);
    let w = (1.2 * e).clamp(-0.7, 0.7) + rng.random_range(-0.02..0.02);
    let v = if e.abs() > 0.9 {
        0.0
    } else {
        0.22 * e.cos() * (to.norm() / 0.5).min(1.0)
    };
    Vector2::new(v, w)
}

/// Simulates one robot and writes its three files into `dir`.
fn simulate_robot(
    dir: &Path,
    id: usize,
    other_barcode: usize,
    start: Vector3<f64>,
    rng: &mut StdRng,
) -> std::io::Result<RobotRecord> {
    // First command at `origin` ms after the epoch; all times below are relative to it.
    let origin = 10_000 + 250 * i64::try_from(id).expect("small id");
    let motion = Unicycle::per_second(Matrix2::from_diagonal(&Vector2::from(CONTROL_DENSITY)))
        .expect("a valid density");
    let camera = RangeBearing::new(
        Matrix2::from_diagonal(&Vector2::new(RANGE_STD0.powi(2), BEARING_STD.powi(2))),
        MAX_RANGE,
        FIELD_OF_VIEW,
    )
    .and_then(|c| c.with_range_proportional_noise(RANGE_SLOPE))
    .expect("a valid camera");

    // Odometry stamps: ~30 Hz with jitter, a few written twice, one 1.2 s gap.
    let mut odo_stamps = Vec::new();
    let mut t = 0;
    let mut gap_at = None;
    while t <= RUN_MS {
        odo_stamps.push(t);
        if REPEATS.contains(&(odo_stamps.len() - 1)) {
            odo_stamps.push(t);
        }
        if gap_at.is_none() && t >= RUN_MS / 2 {
            gap_at = Some(t);
            t += GAP_MS;
        } else {
            t += rng.random_range(22..=45);
        }
    }
    let gap_at = gap_at.expect("the run is long enough for the gap");
    // Camera frames: ~5 Hz with jitter, from just after the first command.
    let mut frames = BTreeSet::new();
    let mut t = 37;
    while t <= RUN_MS {
        frames.insert(t);
        t += rng.random_range(170..=230);
    }
    let n_frames = frames.len();
    // Which frames also carry a sighting of the other robot, or the misread.
    let sighting_frames: Vec<usize> = (1..=ROBOT_SIGHTINGS)
        .map(|k| k * n_frames / (ROBOT_SIGHTINGS + 1))
        .collect();
    let misread_frame = n_frames / 3 + 7;

    let mut times: BTreeSet<i64> = (-TRUTH_LEAD_MS..=RUN_MS + TRUTH_TAIL_MS)
        .step_by(GRID_MS as usize)
        .collect();
    times.extend(odo_stamps.iter().copied());
    times.extend(frames.iter().copied());

    let mut odo_text = String::from(
        "# Robot odometry (synthetic)\n# Time [s]    Forward Velocity [m/s]    Angular Velocity [rad/s]\n",
    );
    let mut meas_text = String::from(
        "# Robot measurements (synthetic)\n# Time [s]    Subject #    range [m]    bearing [rad]\n",
    );
    let mut truth_text = String::from(
        "# Robot ground truth (synthetic)\n# Time [s]    x [m]    y [m]    orientation [rad]\n\n",
    );
    let mut record = RobotRecord {
        id,
        odometry: Vec::new(),
        measurements: Vec::new(),
        truth: Vec::new(),
        repeated: REPEATS.len(),
        gap: (stamp(origin + gap_at).1, 0.0),
        counts: MeasurementCounts::default(),
    };
    record.gap.1 = stamp(origin + gap_at + GAP_MS).1 - record.gap.0;

    let mut pose = start;
    let mut held: Option<Vector2<f64>> = None;
    let mut waypoint = Point2::new(if start.x < 3.0 { 5.2 } else { 0.8 }, start.y);
    let mut prev = -TRUTH_LEAD_MS;
    let mut next_odo = 0;
    let mut frame_index = 0;
    for &t in &times {
        // The robot rests until the first command, then follows the held one with noise.
        if let Some(u) = held {
            let dt = (t - prev) as f64 / 1000.0;
            let applied = motion.sample_control_over(&u, dt, rng);
            pose = motion.propagate(&pose, &applied, dt);
        }
        prev = t;
        if t % GRID_MS == 0 {
            let (ts, tv) = stamp(origin + t);
            let (xs, x) = quantised(pose.x, 6);
            let (ys, y) = quantised(pose.y, 6);
            let (hs, h) = quantised(pose.z, 6);
            writeln!(truth_text, "{ts}\t{xs}\t{ys}\t{hs}").expect("to a string");
            record.truth.push((tv, Vector3::new(x, y, h)));
        }
        while odo_stamps.get(next_odo) == Some(&t) {
            let u = command(&pose, &mut waypoint, rng);
            let (ts, tv) = stamp(origin + t);
            let (vs, v) = quantised(u.x, 4);
            let (ws, w) = quantised(u.y, 4);
            writeln!(odo_text, "{ts}\t{vs}\t{ws}").expect("to a string");
            record.odometry.push((tv, Vector2::new(v, w)));
            held = Some(Vector2::new(v, w));
            next_odo += 1;
        }
        if frames.contains(&t) {
            let mut seen = Vec::new();
            for &(_, barcode, x, y) in &LANDMARKS {
                let l = Point2::new(x, y);
                if camera.in_view(&pose, &l) {
                    seen.push((barcode, camera.sample(&pose, &l, rng)));
                    record.counts.landmarks += 1;
                }
            }
            if sighting_frames.contains(&frame_index) {
                let z = Vector2::new(rng.random_range(1.0..4.0), rng.random_range(-0.4..0.4));
                seen.push((other_barcode, z));
                record.counts.robots += 1;
            }
            if frame_index == misread_frame {
                seen.push((MISREAD, Vector2::new(2.5, 0.1)));
                record.counts.misreads += 1;
            }
            let (ts, tv) = stamp(origin + t);
            for (barcode, z) in seen {
                let (rs, r) = quantised(z.x, 6);
                let (bs, b) = quantised(z.y, 6);
                writeln!(meas_text, "{ts}\t{barcode}\t{rs}\t{bs}").expect("to a string");
                record.measurements.push(Measurement {
                    time: tv,
                    barcode,
                    range: r,
                    bearing: b,
                });
            }
            frame_index += 1;
        }
    }
    assert_eq!(
        next_odo,
        odo_stamps.len(),
        "every odometry stamp is simulated"
    );
    std::fs::write(dir.join(format!("Robot{id}_Odometry.dat")), odo_text)?;
    std::fs::write(dir.join(format!("Robot{id}_Measurement.dat")), meas_text)?;
    std::fs::write(dir.join(format!("Robot{id}_Groundtruth.dat")), truth_text)?;
    Ok(record)
}

/// Writes the synthetic folder (seeded: the same bytes every run).
fn synthetic(seed: u64) -> std::io::Result<Synthetic> {
    let dir = tempfile::tempdir()?;
    let mut rng = StdRng::seed_from_u64(seed);
    let mut barcodes = String::from("# Subject #    Barcode #\n");
    for (subject, barcode) in ROBOTS {
        writeln!(barcodes, "{subject}\t{barcode}").expect("to a string");
    }
    let mut landmarks =
        String::from("# Subject #    x [m]    y [m]    x std-dev [m]    y std-dev [m]\n");
    for (subject, barcode, x, y) in LANDMARKS {
        writeln!(barcodes, "{subject}\t{barcode}").expect("to a string");
        writeln!(landmarks, "{subject}\t{x}\t{y}\t{SURVEY_STD}\t{SURVEY_STD}")
            .expect("to a string");
    }
    std::fs::write(dir.path().join("Barcodes.dat"), barcodes)?;
    std::fs::write(dir.path().join("Landmark_Groundtruth.dat"), landmarks)?;
    let starts = [Vector3::new(1.0, 1.2, 0.1), Vector3::new(5.0, 1.8, 3.0)];
    let mut robots = Vec::new();
    for (k, (id, _)) in ROBOTS.into_iter().enumerate() {
        let other = ROBOTS[1 - k].1;
        robots.push(simulate_robot(dir.path(), id, other, starts[k], &mut rng)?);
    }
    Ok(Synthetic { dir, robots })
}

#[test]
fn loader_reads_the_synthetic_folder_back_exactly() -> TestResult {
    let data = synthetic(1)?;
    let dataset = Dataset::load(data.path())?;
    assert_eq!(dataset.robots.len(), 2);
    assert_eq!(dataset.robot_barcodes, vec![5, 14]);
    assert_eq!(dataset.landmarks.len(), LANDMARKS.len());
    for (l, (subject, barcode, x, y)) in dataset.landmarks.iter().zip(LANDMARKS) {
        assert_eq!((l.subject, l.barcode), (subject, barcode));
        assert_eq!(l.position, Point2::new(x, y));
        assert_eq!(l.std, Vector2::new(SURVEY_STD, SURVEY_STD));
    }
    for rec in &data.robots {
        let log = dataset
            .robot(rec.id)
            .ok_or_else(|| format!("robot {} not loaded", rec.id))?;
        // Whole logs compared value by value: counts, order, first and last records.
        assert_eq!(log.odometry.len(), rec.odometry.len());
        assert_eq!(log.odometry, rec.odometry, "robot {} odometry", rec.id);
        assert_eq!(
            log.measurements, rec.measurements,
            "robot {} measurements",
            rec.id
        );
        assert_eq!(log.truth, rec.truth, "robot {} ground truth", rec.id);
        assert_eq!(log.odometry.first(), rec.odometry.first());
        assert_eq!(log.truth.last(), rec.truth.last());

        // ~30 Hz over 300 s, ~5 Hz frames, 100 Hz truth from 3 s before to 1 s after.
        let start = log.start_time().ok_or("no odometry")?;
        assert_eq!(start, stamp(10_000 + 250 * rec.id as i64).1);
        assert!(
            (start - 1.248e9).abs() < 1e6,
            "stamps are absolute like the real ones"
        );
        assert!(
            (8_000..10_000).contains(&log.odometry.len()),
            "{}",
            log.odometry.len()
        );
        assert_eq!(
            log.truth.len() as i64,
            (RUN_MS + TRUTH_LEAD_MS + TRUTH_TAIL_MS) / GRID_MS + 1
        );
        assert!((log.truth[0].0 - (start - 3.0)).abs() < 1e-6);
        assert!(log.end_time().ok_or("empty")? - start <= 300.0 + 1e-6);

        assert_eq!(log.repeated_odometry_stamps(), rec.repeated);
        let (gap_at, gap) = log.largest_odometry_gap().ok_or("no gap")?;
        assert_eq!((gap_at, gap), rec.gap);
        assert!((gap - 1.2).abs() < 1e-6, "gap {gap}");

        let counts = dataset.measurement_counts(log);
        assert_eq!(counts, rec.counts);
        assert_eq!(counts.robots, ROBOT_SIGHTINGS);
        assert_eq!(counts.misreads, 1);
        assert!(
            counts.landmarks > 800,
            "{} landmark sightings",
            counts.landmarks
        );
        let frames: BTreeSet<u64> = log.measurements.iter().map(|m| m.time.to_bits()).collect();
        assert_eq!(log.events().len(), log.odometry.len() + frames.len());
    }
    Ok(())
}

/// The `--check` pipeline on the synthetic folder: what it returns and writes.
#[test]
fn pipeline_meets_its_targets_and_recovers_the_noise() -> TestResult {
    let t0 = Instant::now();
    let data = synthetic(1)?;
    let generated = t0.elapsed();
    let out = data.path().join("out");
    // The CLI as a user types it. 2 s motion windows: the fitted 60 s hold 30 of them (the
    // default 5 s, made for 25-minute runs, would give 12 for 6 parameters).
    let args = mrclam::Args::try_parse_from([
        OsStr::new("mrclam"),
        data.path().as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
        OsStr::new("--fit-window"),
        OsStr::new("2"),
        OsStr::new("--check"),
    ])?;
    assert_eq!(args.fit_fraction, 0.2);
    let report = mrclam::run(&args)?;
    let dataset = Dataset::load(data.path())?;
    eprintln!(
        "generated in {generated:.2?}, pipeline in {:.2?}",
        t0.elapsed() - generated
    );

    for id in [1, 2] {
        for file in [
            format!("paths_robot{id}.svg"),
            format!("errors_localization_robot{id}.svg"),
            format!("errors_slam_robot{id}.svg"),
        ] {
            let text = std::fs::read_to_string(out.join(&file))?;
            assert!(
                text.contains("<svg") && text.trim_end().ends_with("</svg>"),
                "{file}"
            );
        }
    }
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json"))?)?;
    // The file holds what `run` returned (floats to the last digit or so: no round-trip mode).
    assert_eq!(
        summary["robots"][1]["odometry_records"],
        report.summary["robots"][1]["odometry_records"]
    );
    let close = |a: &Value, b: &Value| match (a.as_f64(), b.as_f64()) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * a.abs().max(1.0),
        _ => a == b,
    };
    for (a, b) in summary["pooled"]
        .as_array()
        .ok_or("no pooled")?
        .iter()
        .zip(report.summary["pooled"].as_array().ok_or("no pooled")?)
    {
        for key in ["estimator", "samples", "pos_rmse_m", "mean_nees", "hit99"] {
            assert!(close(&a[key], &b[key]), "{key}: {} vs {}", a[key], b[key]);
        }
    }
    assert_eq!(
        summary["localization_targets_missed"],
        serde_json::json!([])
    );
    assert_eq!(summary["landmarks"], 6);

    // The targets of `--check`, on the pooled calibrated localisation.
    let pooled = |name: &str| {
        report
            .pooled
            .iter()
            .find(|r| r.1 == name)
            .map(|r| &r.2)
            .ok_or(format!("no pooled row {name}"))
    };
    let loc = pooled("localization + calibration")?;
    let (hit99, nees) = (loc.hit99.ok_or("no hit")?, loc.mean_nees.ok_or("no NEES")?);
    eprintln!(
        "pooled localization + calibration: hit95 {:.4}, hit99 {hit99:.4}, NEES {nees:.3}, RMSE {:.4} m",
        loc.hit95.unwrap_or(f64::NAN),
        loc.pos_rmse
    );
    assert!(hit99 >= 0.97, "99 % hit {hit99}");
    assert!(nees <= 6.0, "NEES {nees}");
    for (_, name, s, map) in &report.pooled {
        eprintln!(
            "  {name:<32} RMSE {:.4} m, NEES {}, hit95 {}, hit99 {}, map {}",
            s.pos_rmse,
            s.mean_nees.map_or("—".into(), |v| format!("{v:.3}")),
            s.hit95.map_or("—".into(), |v| format!("{v:.4}")),
            s.hit99.map_or("—".into(), |v| format!("{v:.4}")),
            map.map_or("—".into(), |v| format!("{v:.4}")),
        );
    }

    let robots = summary["robots"].as_array().ok_or("no robots")?;
    assert_eq!(robots.len(), 2);
    for robot in robots {
        let id = robot["id"].as_u64().ok_or("no id")?;
        let f = |key: &str| robot["noise_fit"][key].as_f64().ok_or(format!("no {key}"));
        eprintln!("robot {id} fit: {}", robot["noise_fit"]);
        assert_eq!(robot["of_robots"], ROBOT_SIGHTINGS);
        assert_eq!(robot["misreads"], 1);
        assert_eq!(robot["repeated_odometry_stamps"], REPEATS.len());
        assert!((robot["largest_odometry_gap_s"].as_f64().ok_or("gap")? - 1.2).abs() < 1e-6);

        // Fitted on the first 60 s (~600 landmark sightings, 29 motion windows). The bounds are
        // about 4 standard errors; over seeds 1–30 (60 fits) the ratios to the truth spanned
        // slope 0.90–1.12, σ_r(3 m) 0.92–1.07, σ_φ 0.93–1.07, |ρ| ≤ 0.11, and the control
        // density at the mean speed 0.59–1.56.
        let n = f("sensor_samples")?;
        assert!(n > 400.0, "{n} samples");
        let slope = f("range_slope")?;
        assert!(
            (slope / RANGE_SLOPE - 1.0).abs() < 0.2,
            "range slope {slope}"
        );
        let at3 = |a: f64, b: f64| (a * a + (3.0 * b).powi(2)).sqrt();
        let range3 = at3(f("range_std_at_zero_m")?, slope);
        let true3 = at3(RANGE_STD0, RANGE_SLOPE);
        assert!(
            (range3 / true3 - 1.0).abs() < 0.1,
            "σ_r(3 m) {range3} against {true3}"
        );
        let bearing = f("bearing_std_rad")?;
        assert!(
            (bearing / BEARING_STD - 1.0).abs() < 0.15,
            "bearing σ {bearing}"
        );
        for key in ["range_correlation", "bearing_correlation"] {
            let rho = f(key)?;
            assert!(rho.abs() < 0.15, "{key} {rho}");
        }
        // The truth has no speed terms; the fit splits the density between base and gains, so
        // compare the density it implies at the mean squared commands of the fitted part.
        let log = dataset.robot(id as usize).ok_or("robot not loaded")?;
        let until = log.start_time().ok_or("no odometry")? + f("until_s")?;
        let fitted: Vec<Vector2<f64>> = log
            .odometry
            .iter()
            .filter(|(t, _)| *t < until)
            .map(|(_, u)| u.component_mul(u))
            .collect();
        let mean_sq = fitted.iter().sum::<Vector2<f64>>() / fitted.len() as f64;
        let nf = &robot["noise_fit"];
        let num = |v: &Value| v.as_f64().ok_or("not a number");
        let density = Vector2::new(
            num(&nf["control_density"][0])?
                + num(&nf["speed_gains"][0][0])? * mean_sq.x
                + num(&nf["speed_gains"][0][1])? * mean_sq.y,
            num(&nf["control_density"][1])?
                + num(&nf["speed_gains"][1][0])? * mean_sq.x
                + num(&nf["speed_gains"][1][1])? * mean_sq.y,
        );
        for k in 0..2 {
            let ratio = density[k] / CONTROL_DENSITY[k];
            eprintln!("robot {id}: control density {k} at the mean speed: {ratio:.3} × the truth");
            assert!(
                (0.5..2.0).contains(&ratio),
                "robot {id}: density {k} ratio {ratio}"
            );
        }

        // Every sample lies within the ground truth; localisation beats dead reckoning by far.
        let scores = robot["scores"].as_array().ok_or("no scores")?;
        let row = |name: &str| {
            scores
                .iter()
                .find(|s| s["estimator"] == name)
                .ok_or(format!("robot {id}: no {name}"))
        };
        for s in scores {
            assert_eq!(s["skipped_outside_truth"], 0);
            // The other robot's marker and the misread stay out of the SLAM maps.
            let name = s["estimator"].as_str().unwrap_or_default();
            if name.starts_with("SLAM") {
                assert_eq!(s["unsurveyed_landmarks"], 0, "robot {id}: {name}");
            }
        }
        let rmse = |name: &str| -> Result<f64, String> {
            row(name)?["pos_rmse_m"]
                .as_f64()
                .ok_or(format!("robot {id}: no RMSE for {name}"))
        };
        let (dead, loc, slam) = (
            rmse("dead reckoning")?,
            rmse("localization + calibration")?,
            rmse("SLAM + calibration")?,
        );
        // Over seeds 1–30 dead reckoning was 8–56 times worse than localisation, and SLAM at
        // most 0.34 times dead reckoning.
        eprintln!(
            "robot {id}: RMSE dead reckoning {dead:.3} m, localisation {loc:.4} m, SLAM {slam:.4} m"
        );
        assert!(
            loc < dead / 5.0,
            "robot {id}: localisation {loc} vs dead reckoning {dead}"
        );
        assert!(
            slam < dead / 2.0,
            "robot {id}: SLAM {slam} vs dead reckoning {dead}"
        );
    }
    Ok(())
}

/// Writes the synthetic folder, lets `spoil` break it, and returns the loader's error.
fn load_error(spoil: impl FnOnce(&Path) -> std::io::Result<()>) -> Result<LoadError, String> {
    let data = synthetic(2).map_err(|e| e.to_string())?;
    spoil(data.path()).map_err(|e| e.to_string())?;
    let err = match Dataset::load(data.path()) {
        Ok(_) => return Err("a broken folder loaded".into()),
        Err(e) => e,
    };
    // The pipeline reports the same error instead of panicking.
    let args = mrclam::Args::try_parse_from([
        OsStr::new("mrclam"),
        data.path().as_os_str(),
        OsStr::new("--out"),
        data.path().join("out").as_os_str(),
    ])
    .map_err(|e| e.to_string())?;
    let via_run = mrclam::run(&args)
        .err()
        .ok_or("run accepted a broken folder")?;
    assert_eq!(via_run.to_string(), err.to_string());
    err.downcast::<LoadError>()
        .map(|e| *e)
        .map_err(|e| format!("not a LoadError: {e}"))
}

/// Replaces line `line` (1-based) of `file` with `f(old line)`.
fn edit_line(file: &Path, line: usize, f: impl FnOnce(&str) -> String) -> std::io::Result<()> {
    let text = std::fs::read_to_string(file)?;
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[line - 1] = f(&lines[line - 1]);
    std::fs::write(file, lines.join("\n") + "\n")
}

#[test]
fn malformed_folders_are_errors_naming_file_and_line() -> TestResult {
    // A line cut short: two of four fields (line 40: past the two header lines).
    let err = load_error(|dir| {
        edit_line(&dir.join("Robot2_Measurement.dat"), 40, |l| {
            l.split_whitespace().take(2).collect::<Vec<_>>().join("\t")
        })
    })?;
    assert!(err.file.ends_with("Robot2_Measurement.dat"), "{err}");
    assert_eq!(err.line, Some(40), "{err}");
    assert!(
        err.to_string()
            .contains("Robot2_Measurement.dat:40: expected 4 fields, found 2"),
        "{err}"
    );

    // A field that is not a number.
    let err = load_error(|dir| {
        edit_line(&dir.join("Robot1_Odometry.dat"), 1000, |l| {
            l.replacen("\t", "\tfast\t", 1)
        })
    })?;
    assert!(err.file.ends_with("Robot1_Odometry.dat"), "{err}");
    assert_eq!(err.line, Some(1000), "{err}");

    // A clock that runs backwards.
    let err = load_error(|dir| {
        let file = dir.join("Robot1_Groundtruth.dat");
        let earlier = std::fs::read_to_string(&file)?
            .lines()
            .nth(3)
            .map(str::to_owned)
            .unwrap_or_default();
        edit_line(&file, 500, |_| earlier)
    })?;
    assert!(err.file.ends_with("Robot1_Groundtruth.dat"), "{err}");
    assert_eq!(err.line, Some(500), "{err}");
    assert!(err.reason.contains("before the previous"), "{err}");

    // One of a robot's three files missing.
    let err = load_error(|dir| std::fs::remove_file(dir.join("Robot1_Groundtruth.dat")))?;
    assert!(err.file.ends_with("Robot1_Groundtruth.dat"), "{err}");
    assert_eq!(err.line, None);
    assert!(err.reason.contains("missing"), "{err}");

    // A landmark without a barcode.
    let err = load_error(|dir| {
        let file = dir.join("Landmark_Groundtruth.dat");
        let text = std::fs::read_to_string(&file)? + "12\t1.0\t1.0\t0.001\t0.001\n";
        std::fs::write(file, text)
    })?;
    assert!(err.file.ends_with("Landmark_Groundtruth.dat"), "{err}");
    assert_eq!(err.line, Some(LANDMARKS.len() + 2), "{err}");
    Ok(())
}

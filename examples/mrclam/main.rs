//! Localisation on the UTIAS MRCLAM dataset (Leung et al., IJRR 2011), scored against its
//! Vicon ground truth: per robot a table row for each estimator, a map and an error plot.
//!
//! The crate ships no data: download a folder (e.g. `MRCLAM_Dataset7`), unpack it and run
//! `cargo run --release --example mrclam -- path/to/MRCLAM_Dataset7 [--out DIR] [--robots 1,3]`
//! (default `target/mrclam`). Writes `paths_robot{n}.svg`, `errors_robot{n}.svg` and
//! `summary.json`.
//!
//! Per robot: the noise models are fitted on the first `--fit-fraction` of the run against
//! ground truth (`filter::fit`), then dead reckoning and the crate's `EkfSlam` run on the whole
//! run and are scored on all of it: localisation against the surveyed map and SLAM (standard
//! and first-estimates Jacobians), each with its own disks and with the disks calibrated by its
//! innovation monitor, and a baseline with constant noise for comparison.

pub mod data;
pub mod filter;
/// The library's own legend (src/plot/legend.rs), shared rather than copied.
#[path = "../../src/plot/legend.rs"]
pub mod legend;
pub mod plot;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use coverage_control::estimation::{MotionModel, Unicycle};
use coverage_control::wrap_angle;
use data::{Dataset, RobotLog};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{Matrix2, Point2};
use plot::AnyResult;
use serde_json::json;

/// Scores localisation on one MRCLAM folder against its ground truth.
#[derive(Parser)]
pub struct Args {
    /// The dataset folder (with Barcodes.dat, Landmark_Groundtruth.dat, Robot{n}_*.dat).
    pub dir: PathBuf,
    /// Folder for the SVG figures and summary.json.
    #[arg(long, default_value = "target/mrclam")]
    pub out: PathBuf,
    /// Robots to run, e.g. `--robots 1,3` (default: all in the folder).
    #[arg(long, value_delimiter = ',')]
    pub robots: Vec<usize>,
    /// Share of each run (from its start, by time) on which the noise models are fitted.
    #[arg(long, default_value_t = 0.2)]
    pub fit_fraction: f64,
    /// Length of the motion windows of the process-noise fit [s].
    #[arg(long, default_value_t = 5.0)]
    pub fit_window: f64,
    /// Exit with an error unless the pooled localisation results with calibrated disks meet
    /// the targets (99 % disk hit ≥ 0.97, mean pose NEES ≤ 6).
    #[arg(long)]
    pub check: bool,
    /// Also run localisation with each part of the fitted models switched off in turn
    /// (rows named `localization − …`).
    #[arg(long)]
    pub ablation: bool,
}

/// One estimator's output for one robot, sampled at the robot's distinct odometry stamps so
/// that all tracks share a time axis. Every per-sample vector has one value per time.
pub struct Track {
    /// Row label.
    name: String,
    /// Sample times [s].
    times: Vec<f64>,
    /// Estimated positions [m].
    positions: Vec<Point2<f64>>,
    /// Estimated headings [rad].
    headings: Vec<f64>,
    /// Radius of the 99 % uncertainty disk at each sample, for estimators with a covariance.
    radius99: Option<Vec<f64>>,
    /// Radius of the 95 % disk.
    radius95: Option<Vec<f64>>,
    /// Pose NEES at each sample.
    nees: Option<Vec<f64>>,
    /// Final landmark estimates, for a SLAM estimator.
    landmarks: Vec<Point2<f64>>,
    /// RMSE of the final map against the surveyed landmarks, for a SLAM estimator.
    map_rmse: Option<f64>,
    /// Landmarks in the final map that are not surveyed ones, for a SLAM estimator: none
    /// unless another robot's marker or a misread got into the map.
    unsurveyed_landmarks: Option<usize>,
}

impl Track {
    /// A track with no samples yet, room for `n`.
    fn empty(name: &str, n: usize) -> Self {
        Self {
            name: name.to_owned(),
            times: Vec::with_capacity(n),
            positions: Vec::with_capacity(n),
            headings: Vec::with_capacity(n),
            radius99: None,
            radius95: None,
            nees: None,
            landmarks: Vec::new(),
            map_rmse: None,
            unsurveyed_landmarks: None,
        }
    }
}

/// A track scored against ground truth at its samples inside the ground-truth span.
pub struct Scores {
    /// Samples scored.
    pub samples: usize,
    /// Samples outside the ground-truth span, not scored.
    pub skipped: usize,
    pub pos_rmse: f64,
    pub heading_rmse: f64,
    pub final_pos_error: f64,
    pub max_pos_error: f64,
    /// Mean pose NEES (3 for a consistent filter).
    pub mean_nees: Option<f64>,
    /// Share of samples whose true position lies in the 95 % disk.
    pub hit95: Option<f64>,
    /// Share in the 99 % disk.
    pub hit99: Option<f64>,
}

/// Position error at each sample of `track` (NaN where there is no ground truth).
fn position_errors(track: &Track, log: &RobotLog) -> Vec<f64> {
    track
        .times
        .iter()
        .zip(&track.positions)
        .map(|(&t, p)| {
            log.truth_at(t)
                .map_or(f64::NAN, |g| (p - Point2::new(g.x, g.y)).norm())
        })
        .collect()
}

fn score(track: &Track, log: &RobotLog) -> Scores {
    let errors = position_errors(track, log);
    let scored: Vec<usize> = (0..errors.len())
        .filter(|&k| errors[k].is_finite())
        .collect();
    let n = scored.len();
    let mean = |f: &dyn Fn(usize) -> f64| {
        if n == 0 {
            f64::NAN
        } else {
            scored.iter().map(|&k| f(k)).sum::<f64>() / n as f64
        }
    };
    let heading_sq = |k: usize| {
        log.truth_at(track.times[k])
            .map_or(f64::NAN, |g| wrap_angle(track.headings[k] - g.z).powi(2))
    };
    let hits = |radius: &Option<Vec<f64>>| {
        radius
            .as_ref()
            .map(|r| mean(&|k| if errors[k] <= r[k] { 1.0 } else { 0.0 }))
    };
    Scores {
        samples: n,
        skipped: errors.len() - n,
        pos_rmse: mean(&|k| errors[k].powi(2)).sqrt(),
        heading_rmse: mean(&heading_sq).sqrt(),
        final_pos_error: scored.last().map_or(f64::NAN, |&k| errors[k]),
        max_pos_error: scored.iter().map(|&k| errors[k]).fold(f64::NAN, f64::max),
        mean_nees: track.nees.as_ref().map(|e| mean(&|k| e[k])),
        hit95: hits(&track.radius95),
        hit99: hits(&track.radius99),
    }
}

/// Integrates the commanded velocities alone from the true pose at the first odometry stamp:
/// each record's $(v, \omega)$ held along an exact arc until the next stamp.
fn dead_reckoning(log: &RobotLog) -> AnyResult<Track> {
    let motion = Unicycle::new(Matrix2::zeros())?;
    let start = log
        .start_time()
        .ok_or_else(|| format!("robot {}: no odometry", log.id))?;
    let mut pose = log.truth_at(start).ok_or_else(|| {
        format!(
            "robot {}: no ground truth at the first odometry stamp {start}",
            log.id
        )
    })?;
    let mut track = Track::empty("dead reckoning", log.odometry.len());
    let mut held: Option<(f64, nalgebra::Vector2<f64>)> = None;
    for &(t, control) in &log.odometry {
        if let Some((t_prev, u)) = held {
            let dt = t - t_prev;
            // A repeated stamp only replaces the control held from that instant.
            if dt > 0.0 {
                pose = motion.propagate(&pose, &u, dt);
            }
        }
        if track.times.last() != Some(&t) {
            track.times.push(t);
            track.positions.push(Point2::new(pose.x, pose.y));
            track.headings.push(pose.z);
        }
        held = Some((t, control));
    }
    Ok(track)
}

/// About this many uncertainty disks are drawn along a path.
const DISKS_PER_PATH: usize = 30;

/// The estimators drawn in the figures; the others are in the table only.
const DRAWN: [&str; 3] = [
    "dead reckoning",
    "localization + calibration",
    "SLAM + calibration",
];

/// `paths_robot{n}.svg` (true and estimated paths, the SLAM track's 99 % disks, true and
/// mapped landmarks) and, for each filter drawn, `errors_{filter}_robot{n}.svg` (its position
/// error against its 99 % disk radius).
fn figures(args: &Args, log: &RobotLog, dataset: &Dataset, tracks: &[Track]) -> AnyResult<()> {
    let (Some(start), Some(end)) = (log.start_time(), log.end_time()) else {
        return Ok(());
    };
    let truth: Vec<(f64, f64)> = log
        .truth
        .iter()
        .filter(|(t, _)| (start..=end).contains(t))
        .map(|(_, g)| (g.x, g.y))
        .collect();
    let drawn: Vec<&Track> = DRAWN
        .iter()
        .filter_map(|name| tracks.iter().find(|tr| tr.name == *name))
        .collect();
    let estimates: Vec<(&str, Vec<(f64, f64)>)> = drawn
        .iter()
        .map(|tr| {
            let xy = tr.positions.iter().map(|p| (p.x, p.y)).collect();
            (tr.name.as_str(), xy)
        })
        .collect();
    let mut disks = Vec::new();
    let slam = drawn
        .iter()
        .find(|tr| !tr.landmarks.is_empty() && tr.radius99.is_some());
    if let Some(tr) = slam
        && let Some(r) = &tr.radius99
    {
        let every = (tr.positions.len() / DISKS_PER_PATH).max(1);
        for k in (0..tr.positions.len()).step_by(every) {
            disks.push(((tr.positions[k].x, tr.positions[k].y), r[k]));
        }
    }
    let landmarks_true: Vec<_> = dataset
        .landmarks
        .iter()
        .map(|l| (l.position.x, l.position.y))
        .collect();
    let landmarks_est: Vec<_> = slam
        .map(|tr| tr.landmarks.iter().map(|p| (p.x, p.y)).collect())
        .unwrap_or_default();
    plot::paths(
        &args.out.join(format!("paths_robot{}.svg", log.id)),
        &format!("robot {}: true path, estimates, 99 % disks of SLAM", log.id),
        &truth,
        &estimates,
        &disks,
        &landmarks_true,
        &landmarks_est,
    )?;

    for tr in drawn.iter().filter(|tr| tr.radius99.is_some()) {
        let t: Vec<f64> = tr.times.iter().map(|t| t - start).collect();
        let file = tr.name.split(' ').next().unwrap_or("filter").to_lowercase();
        plot::errors(
            &args.out.join(format!("errors_{file}_robot{}.svg", log.id)),
            &format!(
                "robot {}: {} position error and 99 % disk radius",
                log.id, tr.name
            ),
            &t,
            &[(tr.name.as_str(), position_errors(tr, log))],
            tr.radius99.clone(),
        )?;
    }
    Ok(())
}

fn option(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".to_owned(), |v| format!("{v:.digits$}"))
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// What [`run`] found: the table as printed, and what it wrote to `summary.json`.
pub struct Report {
    /// One row per robot and estimator.
    pub rows: Vec<Row>,
    /// One row per estimator, pooled over the robots (robot id 0).
    pub pooled: Vec<Row>,
    /// The content of `summary.json`.
    pub summary: serde_json::Value,
}

/// Loads `args.dir`, fits, filters and scores each robot, prints the table and writes the
/// figures and `summary.json` to `args.out`.
///
/// # Errors
/// A load error naming the file and line, a robot that is not in the folder, a failed fit or
/// filter step, a file that cannot be written; with `args.check`, a missed localisation target.
pub fn run(args: &Args) -> AnyResult<Report> {
    let dataset = Dataset::load(&args.dir)?;
    let available: Vec<usize> = dataset.robots.iter().map(|r| r.id).collect();
    let ids = if args.robots.is_empty() {
        available.clone()
    } else {
        args.robots.clone()
    };
    let mut logs = Vec::new();
    for &id in &ids {
        let log = dataset.robot(id).ok_or_else(|| {
            format!(
                "no robot {id} in {} (robots there: {available:?})",
                args.dir.display()
            )
        })?;
        logs.push(log);
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    println!(
        "{}: {} robots, {} landmarks, robot barcodes {:?}",
        args.dir.display(),
        dataset.robots.len(),
        dataset.landmarks.len(),
        dataset.robot_barcodes
    );

    let mut rows = Vec::new();
    let mut robots_json = Vec::new();
    // A robot's filters take about a second; the lines about it print above the bar.
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} robots")?;
    let progress = ProgressBar::new(logs.len() as u64).with_style(style);
    for log in logs {
        let counts = dataset.measurement_counts(log);
        let batches = log
            .events()
            .iter()
            .filter(|e| matches!(e, data::Event::Observe { .. }))
            .count();
        let (start, end) = (
            log.start_time().unwrap_or(0.0),
            log.end_time().unwrap_or(0.0),
        );
        let (gap_at, gap) = log.largest_odometry_gap().unwrap_or((start, 0.0));
        let repeated = log.repeated_odometry_stamps();
        progress.suspend(|| {
            println!(
                "robot {}: {:.1} s, {} odometry records ({repeated} repeated stamps, largest gap \
             {gap:.3} s at +{:.1} s), {} measurements in {batches} frames ({} of landmarks, {} \
             of robots, {} misreads)",
                log.id,
                end - start,
                log.odometry.len(),
                gap_at - start,
                log.measurements.len(),
                counts.landmarks,
                counts.robots,
                counts.misreads,
            )
        });

        let fit = filter::fit(log, &dataset, args.fit_fraction, args.fit_window)?;
        let (fr, fb) = fit.sensor.inflation();
        let (a, g) = (fit.motion.base, fit.motion.gains);
        progress.suspend(|| {
            println!(
                "  fitted on the first {:.0} s: control density f = ({:.2e}, {:.2e}), speed gains \
             [{:.2e} {:.2e}; {:.2e} {:.2e}] ({} windows); range σ² = {:.3}² + ({:.4} r)², bearing \
             σ {:.4} rad, correlations ρ = ({:.3}, {:.3}) → inflation ({fr:.1}, {fb:.2}), {:.1} % \
             clipped",
                fit.until - start,
                a.m11,
                a.m22,
                g.m11,
                g.m12,
                g.m21,
                g.m22,
                fit.motion.windows,
                fit.sensor.range_std_at_zero,
                fit.sensor.range_slope,
                fit.sensor.bearing_std,
                fit.sensor.range_correlation,
                fit.sensor.bearing_correlation,
                100.0 * fit.sensor.clipped_fraction,
            )
        });
        let mut tracks = vec![dead_reckoning(log)?];
        for (mode, name) in [
            (filter::Mode::Localization, "localization"),
            (filter::Mode::Slam, "SLAM"),
            (filter::Mode::SlamFirstEstimates, "SLAM FEJ"),
        ] {
            if mode != filter::Mode::SlamFirstEstimates {
                let (baseline, _) = filter::run(
                    log,
                    &dataset,
                    &fit,
                    mode,
                    filter::Models::Baseline,
                    &format!("{name}, baseline"),
                )?;
                tracks.push(baseline);
            }
            let (raw, calibrated) =
                filter::run(log, &dataset, &fit, mode, filter::Models::Fitted, name)?;
            tracks.extend([raw, calibrated]);
        }
        if args.ablation {
            let all = filter::Ablation::ALL;
            for (what, a) in [
                (
                    "correlation inflation",
                    filter::Ablation {
                        inflate: false,
                        ..all
                    },
                ),
                (
                    "range-proportional noise",
                    filter::Ablation {
                        range_slope: false,
                        ..all
                    },
                ),
                (
                    "inflation, range noise",
                    filter::Ablation {
                        inflate: false,
                        range_slope: false,
                        ..all
                    },
                ),
                (
                    "speed-dependent noise",
                    filter::Ablation {
                        speed_terms: false,
                        ..all
                    },
                ),
                ("gate", filter::Ablation { gate: false, ..all }),
            ] {
                let (raw, _) = filter::run(
                    log,
                    &dataset,
                    &fit,
                    filter::Mode::Localization,
                    filter::Models::Ablated(a),
                    &format!("localization − {what}"),
                )?;
                tracks.push(raw);
            }
        }
        let mut scores_json = Vec::new();
        for track in &tracks {
            let s = score(track, log);
            scores_json.push(json!({
                "estimator": track.name,
                "samples": s.samples,
                "skipped_outside_truth": s.skipped,
                "pos_rmse_m": s.pos_rmse,
                "heading_rmse_rad": s.heading_rmse,
                "final_pos_error_m": s.final_pos_error,
                "max_pos_error_m": s.max_pos_error,
                "mean_nees": s.mean_nees,
                "hit95": s.hit95,
                "hit99": s.hit99,
                "map_rmse_m": track.map_rmse,
                "unsurveyed_landmarks": track.unsurveyed_landmarks,
            }));
            rows.push((log.id, track.name.clone(), s, track.map_rmse));
        }
        figures(args, log, &dataset, &tracks)?;
        robots_json.push(json!({
            "id": log.id,
            "duration_s": end - start,
            "odometry_records": log.odometry.len(),
            "repeated_odometry_stamps": repeated,
            "largest_odometry_gap_s": gap,
            "largest_odometry_gap_at_s": gap_at - start,
            "measurements": log.measurements.len(),
            "measurement_frames": batches,
            "of_landmarks": counts.landmarks,
            "of_robots": counts.robots,
            "misreads": counts.misreads,
            "noise_fit": {
                "until_s": fit.until - start,
                "control_density": [a.m11, a.m22],
                "speed_gains": [[g.m11, g.m12], [g.m21, g.m22]],
                "motion_windows": fit.motion.windows,
                "range_std_at_zero_m": fit.sensor.range_std_at_zero,
                "range_slope": fit.sensor.range_slope,
                "bearing_std_rad": fit.sensor.bearing_std,
                "range_correlation": fit.sensor.range_correlation,
                "bearing_correlation": fit.sensor.bearing_correlation,
                "inflation": [fr, fb],
                "clipped_fraction": fit.sensor.clipped_fraction,
                "sensor_samples": fit.sensor.samples,
            },
            "scores": scores_json,
        }));
        progress.inc(1);
    }
    progress.finish_and_clear();

    print_table(&rows);
    let pooled = pool(&rows);
    println!("\npooled over the robots:");
    print_table(&pooled);
    let failures = check_targets(&pooled);
    for (id, _, s, _) in rows.iter().filter(|r| r.1 == "localization") {
        if let Some(b) = find(&rows, *id, "localization, baseline") {
            println!(
                "robot {id}: localization RMSE {:.3} m against the baseline's {:.3} m ({:+.1} %)",
                s.pos_rmse,
                b.pos_rmse,
                100.0 * (s.pos_rmse / b.pos_rmse - 1.0)
            );
        }
    }
    for f in &failures {
        println!("target missed: {f}");
    }

    let summary = json!({
        "dataset": args.dir.display().to_string(),
        "landmarks": dataset.landmarks.len(),
        "robot_barcodes": dataset.robot_barcodes,
        "robots": robots_json,
        "pooled": pooled.iter().map(|(_, name, s, map)| json!({
            "estimator": name,
            "samples": s.samples,
            "pos_rmse_m": s.pos_rmse,
            "heading_rmse_rad": s.heading_rmse,
            "mean_nees": s.mean_nees,
            "hit95": s.hit95,
            "hit99": s.hit99,
            "map_rmse_m": map,
        })).collect::<Vec<_>>(),
        "fit": { "fraction": args.fit_fraction, "window_s": args.fit_window },
        "localization_targets_missed": failures,
    });
    let path = args.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!("\nwrote {}", args.out.display());
    if args.check && !failures.is_empty() {
        return Err(format!("{} localization target(s) missed", failures.len()).into());
    }
    Ok(Report {
        rows,
        pooled,
        summary,
    })
}

/// One table row: robot id (0 for pooled), estimator, scores, map RMSE.
pub type Row = (usize, String, Scores, Option<f64>);

fn print_table(rows: &[Row]) {
    println!(
        "{:>5}  {:<46} {:>7} {:>9} {:>10} {:>8} {:>8} {:>6} {:>6} {:>6} {:>8}",
        "robot",
        "estimator",
        "samples",
        "pos RMSE",
        "head RMSE",
        "final",
        "max",
        "NEES",
        "95 %",
        "99 %",
        "map RMSE"
    );
    for (id, name, s, map) in rows {
        let id = if *id == 0 {
            "all".to_owned()
        } else {
            id.to_string()
        };
        println!(
            "{id:>5}  {name:<46} {:>7} {:>9.3} {:>10.3} {:>8.3} {:>8.3} {:>6} {:>6} {:>6} {:>8}",
            s.samples,
            s.pos_rmse,
            s.heading_rmse,
            s.final_pos_error,
            s.max_pos_error,
            option(s.mean_nees, 2),
            option(s.hit95, 3),
            option(s.hit99, 3),
            option(*map, 3),
        );
    }
}

/// Each estimator's scores over all robots' samples together (sample-weighted), the map RMSE
/// over all robots' landmarks.
fn pool(rows: &[Row]) -> Vec<Row> {
    let mut names: Vec<&String> = Vec::new();
    for (_, name, _, _) in rows {
        if !names.contains(&name) {
            names.push(name);
        }
    }
    names
        .into_iter()
        .map(|name| {
            let mine: Vec<&Row> = rows.iter().filter(|r| &r.1 == name).collect();
            let n: usize = mine.iter().map(|r| r.2.samples).sum();
            let weighted = |f: &dyn Fn(&Scores) -> Option<f64>| -> Option<f64> {
                let mut total = 0.0;
                for r in &mine {
                    total += f(&r.2)? * r.2.samples as f64;
                }
                Some(total / n.max(1) as f64)
            };
            let maps: Vec<f64> = mine.iter().filter_map(|r| r.3).collect();
            let scores = Scores {
                samples: n,
                skipped: mine.iter().map(|r| r.2.skipped).sum(),
                pos_rmse: weighted(&|s| Some(s.pos_rmse.powi(2)))
                    .unwrap_or(f64::NAN)
                    .sqrt(),
                heading_rmse: weighted(&|s| Some(s.heading_rmse.powi(2)))
                    .unwrap_or(f64::NAN)
                    .sqrt(),
                final_pos_error: mine
                    .iter()
                    .map(|r| r.2.final_pos_error)
                    .fold(f64::NAN, f64::max),
                max_pos_error: mine
                    .iter()
                    .map(|r| r.2.max_pos_error)
                    .fold(f64::NAN, f64::max),
                mean_nees: weighted(&|s| s.mean_nees),
                hit95: weighted(&|s| s.hit95),
                hit99: weighted(&|s| s.hit99),
            };
            let map = (!maps.is_empty())
                .then(|| (maps.iter().map(|m| m * m).sum::<f64>() / maps.len() as f64).sqrt());
            (0, name.clone(), scores, map)
        })
        .collect()
}

/// The scores of estimator `name` on robot `id` (0: pooled).
fn find<'a>(rows: &'a [Row], id: usize, name: &str) -> Option<&'a Scores> {
    rows.iter().find(|r| r.0 == id && r.1 == name).map(|r| &r.2)
}

/// The localisation targets, on the filter with calibrated disks: pooled 99 % hit ≥ 0.97
/// and mean NEES ≤ 6.
fn check_targets(pooled: &[Row]) -> Vec<String> {
    let mut missed = Vec::new();
    if let Some(s) = find(pooled, 0, "localization + calibration") {
        if s.hit99.is_none_or(|h| h < 0.97) {
            missed.push(format!(
                "pooled 99 % disk hit {} < 0.97",
                option(s.hit99, 3)
            ));
        }
        if s.mean_nees.is_none_or(|e| e > 6.0) {
            missed.push(format!("pooled mean NEES {} > 6", option(s.mean_nees, 2)));
        }
    }
    missed
}

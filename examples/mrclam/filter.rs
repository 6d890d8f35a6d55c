//! The EKF runs on one robot's log: the noise fitted on the first part of the run, then the
//! filter over the whole run, localising against the surveyed map or mapping as it goes.

use coverage_control::estimation::{
    EkfSlam, Linearization, MotionWindow, ObservationModel, RangeBearing, RangeBearingFitOptions,
    RangeBearingNoiseFit, RangeBearingSample, SlamOptions, Unicycle, UnicycleNoiseFit,
    fit_range_bearing_noise, fit_unicycle_noise,
};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2};

// `super`, not `crate`: tests/mrclam_example.rs includes main.rs as a module.
use super::Track;
use super::data::{Dataset, Event, Measurement, RobotLog, Target};
use super::plot::AnyResult;

/// The noise models fitted on the first `fraction` of a robot's run against its ground truth.
pub struct Fit {
    /// Per-second control noise with speed terms.
    pub motion: UnicycleNoiseFit,
    /// Per-second control noise, constant (the baseline).
    pub motion_constant: UnicycleNoiseFit,
    /// Range-bearing noise with range slope and correlations.
    pub sensor: RangeBearingNoiseFit,
    /// Plain standard deviations of the range and bearing residuals (the baseline).
    pub sensor_constant: Vector2<f64>,
    /// End of the fitting part of the run [s].
    pub until: f64,
}

/// Cuts `[from, until)` into windows of `length` seconds between two ground-truth poses,
/// each with the commanded controls held over it.
fn motion_windows(log: &RobotLog, from: f64, until: f64, length: f64) -> Vec<MotionWindow> {
    let mut windows = Vec::new();
    let mut start = from;
    while start + length <= until {
        let end = start + length;
        let (Some(s), Some(e)) = (log.truth_at(start), log.truth_at(end)) else {
            start = end;
            continue;
        };
        // The control in force at `start` is the last record at or before it.
        let first = log.odometry.partition_point(|(t, _)| *t <= start);
        let mut controls = Vec::new();
        let mut t = start;
        let mut k = first.saturating_sub(1);
        while t < end && k < log.odometry.len() {
            let next = log.odometry.get(k + 1).map_or(end, |(tn, _)| tn.min(end));
            if next > t {
                controls.push((next - t, log.odometry[k].1));
                t = next;
            }
            k += 1;
        }
        if !controls.is_empty() {
            windows.push(MotionWindow {
                start: s,
                controls,
                end: e,
            });
        }
        start = end;
    }
    windows
}

/// The range and bearing that the ground truth predicts for a landmark measurement.
fn true_measurement(
    log: &RobotLog,
    landmark: Point2<f64>,
    m: &Measurement,
) -> Option<Vector2<f64>> {
    let pose = log.truth_at(m.time)?;
    let geometry =
        RangeBearing::new(Matrix2::identity(), f64::INFINITY, std::f64::consts::TAU).ok()?;
    Some(geometry.observe(&pose, &landmark))
}

/// Fits every noise model on the first `fraction` of the run (by time), with motion windows
/// of `window` seconds.
pub fn fit(log: &RobotLog, dataset: &Dataset, fraction: f64, window: f64) -> AnyResult<Fit> {
    let (Some(start), Some(end)) = (log.start_time(), log.end_time()) else {
        return Err(format!("robot {}: empty log", log.id).into());
    };
    let until = start + fraction * (end - start);
    let windows = motion_windows(log, start, until, window);
    let motion = fit_unicycle_noise(&windows, true)?;
    let motion_constant = fit_unicycle_noise(&windows, false)?;
    let mut samples = Vec::new();
    for m in log.measurements.iter().filter(|m| m.time < until) {
        if let Target::Landmark(l) = dataset.target(m.barcode)
            && let Some(truth) = true_measurement(log, l.position, m)
        {
            samples.push(RangeBearingSample {
                time: m.time,
                landmark: m.barcode,
                measured: Vector2::new(m.range, m.bearing),
                truth,
            });
        }
    }
    let sensor = fit_range_bearing_noise(&samples, &RangeBearingFitOptions::default())?;
    let n = samples.len() as f64;
    let sensor_constant = Vector2::new(
        (samples
            .iter()
            .map(|s| (s.measured.x - s.truth.x).powi(2))
            .sum::<f64>()
            / n)
            .sqrt(),
        (samples
            .iter()
            .map(|s| coverage_control::wrap_angle(s.measured.y - s.truth.y).powi(2))
            .sum::<f64>()
            / n)
            .sqrt(),
    );
    Ok(Fit {
        motion,
        motion_constant,
        sensor,
        sensor_constant,
        until,
    })
}

/// Whether the filter starts from the surveyed map or builds its own.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Every landmark inserted at its surveyed position, none created.
    Localization,
    /// Landmarks added at first sight.
    Slam,
    /// As `Slam`, with first-estimates Jacobians.
    SlamFirstEstimates,
}

/// Which models the filter uses.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Models {
    /// Constant per-second control noise, constant range-bearing noise.
    Baseline,
    /// Speed-dependent control noise, range-proportional noise, inflation for correlated errors.
    Fitted,
    /// The fitted models with parts switched off, to measure what each does.
    Ablated(Ablation),
}

/// Which parts of [`Models::Fitted`] are on.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Ablation {
    /// Control noise growing with speed (else constant per second).
    pub speed_terms: bool,
    /// Range noise growing with range (else the fit's constant σ at 3 m).
    pub range_slope: bool,
    /// Variances inflated for errors correlated between sightings.
    pub inflate: bool,
    /// Each known id gated at χ²₂(0.99).
    pub gate: bool,
}

impl Ablation {
    /// Everything on: the same filter as [`Models::Fitted`].
    pub const ALL: Self = Self {
        speed_terms: true,
        range_slope: true,
        inflate: true,
        gate: true,
    };
}

/// The sensor for an ablation: the fit's sensor, or its noise at 3 m held constant.
fn ablated_sensor(fit: &Fit, a: Ablation) -> AnyResult<RangeBearing> {
    let s = fit
        .sensor
        .sensor(f64::INFINITY, std::f64::consts::TAU, a.inflate)?;
    if a.range_slope {
        return Ok(s);
    }
    let r = s.noise_at(&Vector2::new(3.0, 0.0));
    Ok(RangeBearing::new(r, f64::INFINITY, std::f64::consts::TAU)?)
}

/// One filter run: the track with the filter's own disks, and the same track with the
/// calibrated disks of its innovation monitor.
pub fn run(
    log: &RobotLog,
    dataset: &Dataset,
    fit: &Fit,
    mode: Mode,
    models: Models,
    label: &str,
) -> AnyResult<(Track, Track)> {
    let (motion, sensor): (Unicycle, RangeBearing) = match models {
        Models::Baseline => (
            fit.motion_constant.unicycle()?,
            RangeBearing::new(
                Matrix2::from_diagonal(&fit.sensor_constant.component_mul(&fit.sensor_constant)),
                f64::INFINITY,
                std::f64::consts::TAU,
            )?,
        ),
        Models::Fitted => (
            fit.motion.unicycle()?,
            fit.sensor
                .sensor(f64::INFINITY, std::f64::consts::TAU, true)?,
        ),
        Models::Ablated(a) => (
            if a.speed_terms {
                fit.motion.unicycle()?
            } else {
                fit.motion_constant.unicycle()?
            },
            ablated_sensor(fit, a)?,
        ),
    };
    let gate = !matches!(models, Models::Ablated(Ablation { gate: false, .. }));
    let start = log
        .start_time()
        .ok_or_else(|| format!("robot {}: no odometry", log.id))?;
    let pose = log
        .truth_at(start)
        .ok_or_else(|| format!("robot {}: no ground truth at {start}", log.id))?;
    let options = SlamOptions {
        gate_known_ids: gate,
        create_landmarks: mode != Mode::Localization,
        linearization: if mode == Mode::SlamFirstEstimates {
            Linearization::FirstEstimates
        } else {
            Linearization::Current
        },
        ..SlamOptions::default()
    };
    let mut slam = EkfSlam::new(
        pose,
        Matrix3::from_diagonal_element(1e-4),
        motion,
        sensor,
        options,
    )?;
    if mode == Mode::Localization {
        for l in &dataset.landmarks {
            let cov = Matrix2::from_diagonal(&l.std.component_mul(&l.std));
            slam.insert_landmark(Some(l.barcode), l.position, cov)?;
        }
    }
    // Other robots' markers and barcodes in no table are not landmarks.
    let not_landmarks: Vec<usize> = log
        .measurements
        .iter()
        .map(|m| m.barcode)
        .filter(|&b| !matches!(dataset.target(b), Target::Landmark(_)))
        .collect();
    slam.ignore_ids(not_landmarks);

    let n = log.odometry.len();
    let mut raw = Track::empty(label, n);
    let mut calibrated = Track::empty(&format!("{label} + calibration"), n);
    raw.radius95 = Some(Vec::with_capacity(n));
    raw.radius99 = Some(Vec::with_capacity(n));
    raw.nees = Some(Vec::with_capacity(n));
    calibrated.radius95 = Some(Vec::with_capacity(n));
    calibrated.radius99 = Some(Vec::with_capacity(n));
    calibrated.nees = Some(Vec::with_capacity(n));
    // Stamps are relative to the first odometry record: absolute ones (≈ 1.2e9 s) would
    // leave only ~0.2 µs of resolution.
    for event in log.events() {
        match event {
            Event::Control { time, control } => {
                slam.set_control(time - start, control)?;
                if raw.times.last() == Some(&time) {
                    continue;
                }
                let truth = log.truth_at(time);
                let scale = slam.innovation_monitor().disk_scale();
                let r95 = slam.uncertainty_radius(0.95)?;
                let r99 = slam.uncertainty_radius(0.99)?;
                let nees = truth.map_or(f64::NAN, |g| slam.pose_nees(&g).unwrap_or(f64::NAN));
                for (track, s) in [(&mut raw, 1.0), (&mut calibrated, scale)] {
                    track.times.push(time);
                    track.positions.push(slam.position());
                    track.headings.push(slam.pose().z);
                    if let (Some(a), Some(b), Some(c)) =
                        (&mut track.radius95, &mut track.radius99, &mut track.nees)
                    {
                        a.push(r95 * s.sqrt());
                        b.push(r99 * s.sqrt());
                        c.push(nees / s);
                    }
                }
            }
            Event::Observe { time, batch } => {
                let obs: Vec<_> = batch
                    .iter()
                    .map(|m| {
                        coverage_control::estimation::Observation::new(
                            m.range, m.bearing, m.barcode,
                        )
                    })
                    .collect();
                slam.update_at(time - start, &obs)?;
            }
        }
    }
    let mut squared = 0.0;
    let mut mapped = 0;
    for k in 0..slam.landmark_count() {
        if let (Some(id), Some(est)) = (slam.landmark_id(k), slam.landmark(k))
            && let Some(l) = dataset.landmark_of_barcode(id)
        {
            squared += (est - l.position).norm_squared();
            mapped += 1;
            raw.landmarks.push(est);
        }
    }
    if mode != Mode::Localization {
        raw.unsurveyed_landmarks = Some(slam.landmark_count() - mapped as usize);
        calibrated.unsurveyed_landmarks = raw.unsurveyed_landmarks;
    }
    if mode != Mode::Localization && mapped > 0 {
        raw.map_rmse = Some((squared / f64::from(mapped)).sqrt());
        calibrated.map_rmse = raw.map_rmse;
    }
    calibrated.landmarks = raw.landmarks.clone();
    Ok((raw, calibrated))
}

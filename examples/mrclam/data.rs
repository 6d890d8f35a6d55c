//! Reader for one folder of the UTIAS MRCLAM dataset (Leung et al., IJRR 2011).
//!
//! The crate ships no data, so everything here is checked on load: a file that is missing,
//! a line with the wrong number of fields, a value that is not a number or a clock that runs
//! backwards is an error naming the file and the line, never a panic.

use std::collections::{BTreeMap, BTreeSet};
use std::error::Error;
use std::fmt;
use std::path::{Path, PathBuf};

use coverage_control::wrap_angle;
use nalgebra::{Point2, Vector2, Vector3};

/// A load failure, located in its file (and line, when one is to blame).
#[derive(Debug)]
pub struct LoadError {
    /// The file at fault.
    pub file: PathBuf,
    /// The 1-based line, counting comments.
    pub line: Option<usize>,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.file.display(), self.reason),
            None => write!(f, "{}: {}", self.file.display(), self.reason),
        }
    }
}

impl Error for LoadError {}

fn fail(file: &Path, line: Option<usize>, reason: impl Into<String>) -> LoadError {
    LoadError {
        file: file.to_path_buf(),
        line,
        reason: reason.into(),
    }
}

/// One range-bearing measurement as logged: the barcode is what the camera read, which may be
/// a landmark's, another robot's or a misread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time stamp [s].
    pub time: f64,
    /// Barcode number read (not a subject number).
    pub barcode: usize,
    /// Range [m].
    pub range: f64,
    /// Bearing [rad], in the robot frame.
    pub bearing: f64,
}

/// A surveyed landmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// Subject number (6–20 in the published folders).
    pub subject: usize,
    /// Its barcode, as measurements report it.
    pub barcode: usize,
    /// Surveyed position [m].
    pub position: Point2<f64>,
    /// Standard deviation of the survey in x and y [m].
    pub std: Vector2<f64>,
}

/// What a barcode refers to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target<'a> {
    /// A landmark: the only kind the filter uses.
    Landmark(&'a Landmark),
    /// Another robot, by subject number.
    Robot(usize),
    /// A barcode in no table: a misread.
    Unknown,
}

/// One robot's logs, each sorted by time (checked on load).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLog {
    /// Robot (= subject) number, from the file name.
    pub id: usize,
    /// `(time, (v, ω))`: commanded velocities, each held until the next record.
    pub odometry: Vec<(f64, Vector2<f64>)>,
    /// Every measurement, whatever its barcode.
    pub measurements: Vec<Measurement>,
    /// `(time, (x, y, θ))` from Vicon.
    pub truth: Vec<(f64, Vector3<f64>)>,
}

/// One step of a robot's merged log.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A new commanded velocity, held from `time` on.
    Control {
        /// Time stamp [s].
        time: f64,
        /// `(v, ω)` [m/s, rad/s].
        control: Vector2<f64>,
    },
    /// All measurements sharing one time stamp (one camera frame).
    Observe {
        /// Time stamp [s].
        time: f64,
        /// The measurements, in file order.
        batch: Vec<Measurement>,
    },
}

impl Event {
    /// The event's time stamp.
    #[allow(dead_code, reason = "for the filter loops to come")]
    pub fn time(&self) -> f64 {
        match self {
            Self::Control { time, .. } | Self::Observe { time, .. } => *time,
        }
    }
}

impl RobotLog {
    /// The first odometry stamp: before it no control is known.
    pub fn start_time(&self) -> Option<f64> {
        self.odometry.first().map(|r| r.0)
    }

    /// The last stamp of odometry or measurements, i.e. of [`Self::events`].
    pub fn end_time(&self) -> Option<f64> {
        let odo = self.odometry.last().map(|r| r.0);
        let meas = self.measurements.last().map(|m| m.time);
        match (odo, meas) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }

    /// The ground-truth pose at `t`, linear between the bracketing samples with the heading
    /// taken along the shorter arc and wrapped to (−π, π]; `None` outside the ground truth.
    pub fn truth_at(&self, t: f64) -> Option<Vector3<f64>> {
        let (first, last) = (self.truth.first()?, self.truth.last()?);
        if !(t >= first.0 && t <= last.0) {
            return None;
        }
        // First sample strictly after t; t >= first.0 makes it at least 1.
        let k = self.truth.partition_point(|s| s.0 <= t);
        let (t0, a) = self.truth[k - 1];
        let Some(&(t1, b)) = self.truth.get(k) else {
            return Some(Vector3::new(a.x, a.y, wrap_angle(a.z)));
        };
        let s = (t - t0) / (t1 - t0);
        let p = a.xy() + (b.xy() - a.xy()) * s;
        let heading = wrap_angle(a.z + s * wrap_angle(b.z - a.z));
        Some(Vector3::new(p.x, p.y, heading))
    }

    /// Odometry and measurements in one time-ordered sequence. At equal stamps odometry comes
    /// first (the new control applies to that instant), and measurements sharing a stamp form
    /// one batch.
    pub fn events(&self) -> Vec<Event> {
        let mut out = Vec::with_capacity(self.odometry.len() + self.measurements.len());
        let (mut i, mut j) = (0, 0);
        loop {
            match (self.odometry.get(i), self.measurements.get(j)) {
                (Some(&(time, control)), m) if m.is_none_or(|m| time <= m.time) => {
                    out.push(Event::Control { time, control });
                    i += 1;
                }
                (_, Some(m)) => {
                    let time = m.time;
                    let n = self.measurements[j..]
                        .iter()
                        .take_while(|x| x.time == time)
                        .count();
                    out.push(Event::Observe {
                        time,
                        batch: self.measurements[j..j + n].to_vec(),
                    });
                    j += n;
                }
                // Odometry left only if it passed the guard above.
                (_, None) => break,
            }
        }
        out
    }

    /// How many odometry records repeat the stamp of the one before (zero-length steps).
    pub fn repeated_odometry_stamps(&self) -> usize {
        self.odometry
            .windows(2)
            .filter(|w| w[1].0 == w[0].0)
            .count()
    }

    /// The longest stretch between consecutive odometry stamps, as `(start time, length)`:
    /// the commanded velocity is held blind over it.
    pub fn largest_odometry_gap(&self) -> Option<(f64, f64)> {
        self.odometry
            .windows(2)
            .map(|w| (w[0].0, w[1].0 - w[0].0))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// Measurement counts by what the barcode refers to.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeasurementCounts {
    /// Of landmarks.
    pub landmarks: usize,
    /// Of other robots.
    pub robots: usize,
    /// Of barcodes in no table.
    pub misreads: usize,
}

/// One dataset folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The folder it was read from.
    pub dir: PathBuf,
    /// The robots whose three files are present, by increasing id.
    pub robots: Vec<RobotLog>,
    /// The surveyed landmarks, in file order.
    pub landmarks: Vec<Landmark>,
    /// Barcodes of the subjects that are not landmarks (the robots), by subject number,
    /// including robots whose logs are absent: they can still be seen.
    pub robot_barcodes: Vec<usize>,
    /// Barcode → subject, from `Barcodes.dat`.
    subject_of_barcode: BTreeMap<usize, usize>,
    /// Subjects that are robots (in `Barcodes.dat` but not `Landmark_Groundtruth.dat`).
    robot_subjects: BTreeSet<usize>,
}

impl Dataset {
    /// Reads `Barcodes.dat`, `Landmark_Groundtruth.dat` and every robot whose
    /// `Robot{n}_Odometry.dat`, `Robot{n}_Measurement.dat` or `Robot{n}_Groundtruth.dat` is in
    /// `dir` (then all three must be).
    ///
    /// Robots are told from landmarks by the tables, not by number: a subject in
    /// `Barcodes.dat` without a surveyed position is a robot.
    ///
    /// # Errors
    /// A [`LoadError`] naming the file (and line) that is missing or malformed.
    pub fn load(dir: &Path) -> Result<Self, Box<dyn Error>> {
        if !dir.is_dir() {
            return Err(fail(dir, None, "not a folder").into());
        }
        let barcodes_file = dir.join("Barcodes.dat");
        let mut subject_of_barcode = BTreeMap::new();
        let mut barcode_of_subject = BTreeMap::new();
        for (line, [subject, barcode]) in read_rows::<2>(&barcodes_file)? {
            let subject = index(&barcodes_file, line, "subject", subject)?;
            let barcode = index(&barcodes_file, line, "barcode", barcode)?;
            if subject_of_barcode.insert(barcode, subject).is_some() {
                return Err(fail(
                    &barcodes_file,
                    Some(line),
                    format!("barcode {barcode} listed twice"),
                )
                .into());
            }
            if barcode_of_subject.insert(subject, barcode).is_some() {
                return Err(fail(
                    &barcodes_file,
                    Some(line),
                    format!("subject {subject} listed twice"),
                )
                .into());
            }
        }

        let landmarks_file = dir.join("Landmark_Groundtruth.dat");
        let mut landmarks = Vec::new();
        for (line, [subject, x, y, sx, sy]) in read_rows::<5>(&landmarks_file)? {
            let subject = index(&landmarks_file, line, "subject", subject)?;
            let Some(&barcode) = barcode_of_subject.get(&subject) else {
                let reason = format!(
                    "landmark {subject} has no barcode in {}",
                    barcodes_file.display()
                );
                return Err(fail(&landmarks_file, Some(line), reason).into());
            };
            if landmarks.iter().any(|l: &Landmark| l.subject == subject) {
                return Err(fail(
                    &landmarks_file,
                    Some(line),
                    format!("landmark {subject} listed twice"),
                )
                .into());
            }
            if sx < 0.0 || sy < 0.0 {
                return Err(
                    fail(&landmarks_file, Some(line), "negative standard deviation").into(),
                );
            }
            landmarks.push(Landmark {
                subject,
                barcode,
                position: Point2::new(x, y),
                std: Vector2::new(sx, sy),
            });
        }
        let robot_subjects: BTreeSet<usize> = barcode_of_subject
            .keys()
            .copied()
            .filter(|s| !landmarks.iter().any(|l| l.subject == *s))
            .collect();
        let robot_barcodes = robot_subjects
            .iter()
            .filter_map(|s| barcode_of_subject.get(s).copied())
            .collect();

        let mut robots = Vec::new();
        for id in robot_ids(dir)? {
            if landmarks.iter().any(|l| l.subject == id) {
                let reason = format!(
                    "robot {id} has logs in {} but is a surveyed landmark",
                    dir.display()
                );
                return Err(fail(&landmarks_file, None, reason).into());
            }
            robots.push(load_robot(dir, id)?);
        }
        if robots.is_empty() {
            let reason = "no Robot{n}_Odometry.dat, _Measurement.dat or _Groundtruth.dat here";
            return Err(fail(dir, None, reason).into());
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            robots,
            landmarks,
            robot_barcodes,
            subject_of_barcode,
            robot_subjects,
        })
    }

    /// The robot with this id, if its logs were loaded.
    pub fn robot(&self, id: usize) -> Option<&RobotLog> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// The landmark carrying barcode `b`.
    pub fn landmark_of_barcode(&self, b: usize) -> Option<&Landmark> {
        let subject = self.subject_of_barcode.get(&b)?;
        self.landmarks.iter().find(|l| l.subject == *subject)
    }

    /// Whether `b` is a robot's barcode (a measurement the filter skips).
    #[allow(dead_code, reason = "for the filter loops to come")]
    pub fn is_robot_barcode(&self, b: usize) -> bool {
        self.robot_barcodes.contains(&b)
    }

    /// What barcode `b` refers to.
    pub fn target(&self, b: usize) -> Target<'_> {
        if let Some(l) = self.landmark_of_barcode(b) {
            return Target::Landmark(l);
        }
        match self.subject_of_barcode.get(&b) {
            Some(s) if self.robot_subjects.contains(s) => Target::Robot(*s),
            _ => Target::Unknown,
        }
    }

    /// A robot's measurements counted by [`Self::target`].
    pub fn measurement_counts(&self, log: &RobotLog) -> MeasurementCounts {
        let mut c = MeasurementCounts::default();
        for m in &log.measurements {
            match self.target(m.barcode) {
                Target::Landmark(_) => c.landmarks += 1,
                Target::Robot(_) => c.robots += 1,
                Target::Unknown => c.misreads += 1,
            }
        }
        c
    }
}

/// The robot numbers with at least one log file in `dir`, increasing.
fn robot_ids(dir: &Path) -> Result<BTreeSet<usize>, LoadError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| fail(dir, None, format!("cannot list folder: {e}")))?;
    let mut ids = BTreeSet::new();
    for entry in entries {
        let entry = entry.map_err(|e| fail(dir, None, format!("cannot list folder: {e}")))?;
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix("Robot")) else {
            continue;
        };
        for kind in ["_Odometry.dat", "_Measurement.dat", "_Groundtruth.dat"] {
            if let Some(Ok(id)) = rest.strip_suffix(kind).map(str::parse::<usize>) {
                ids.insert(id);
            }
        }
    }
    Ok(ids)
}

fn load_robot(dir: &Path, id: usize) -> Result<RobotLog, LoadError> {
    let odo_file = dir.join(format!("Robot{id}_Odometry.dat"));
    let meas_file = dir.join(format!("Robot{id}_Measurement.dat"));
    let truth_file = dir.join(format!("Robot{id}_Groundtruth.dat"));
    for file in [&odo_file, &meas_file, &truth_file] {
        if !file.exists() {
            let reason = format!("missing, while other logs of robot {id} are present");
            return Err(fail(file, None, reason));
        }
    }

    let odo_rows = read_rows::<3>(&odo_file)?;
    increasing(&odo_file, odo_rows.iter().map(|(l, r)| (*l, r[0])))?;
    let odometry: Vec<_> = odo_rows
        .into_iter()
        .map(|(_, [t, v, w])| (t, Vector2::new(v, w)))
        .collect();
    if odometry.is_empty() {
        return Err(fail(&odo_file, None, "no odometry records"));
    }

    let meas_rows = read_rows::<4>(&meas_file)?;
    increasing(&meas_file, meas_rows.iter().map(|(l, r)| (*l, r[0])))?;
    let mut measurements = Vec::with_capacity(meas_rows.len());
    for (line, [time, barcode, range, bearing]) in meas_rows {
        let barcode = index(&meas_file, line, "barcode", barcode)?;
        if range < 0.0 {
            return Err(fail(
                &meas_file,
                Some(line),
                format!("negative range {range}"),
            ));
        }
        measurements.push(Measurement {
            time,
            barcode,
            range,
            bearing,
        });
    }

    let truth_rows = read_rows::<4>(&truth_file)?;
    increasing(&truth_file, truth_rows.iter().map(|(l, r)| (*l, r[0])))?;
    let truth: Vec<_> = truth_rows
        .into_iter()
        .map(|(_, [t, x, y, th])| (t, Vector3::new(x, y, th)))
        .collect();
    if truth.is_empty() {
        return Err(fail(&truth_file, None, "no ground-truth records"));
    }
    Ok(RobotLog {
        id,
        odometry,
        measurements,
        truth,
    })
}

/// Fails at the first stamp earlier than the one before (repeats are allowed: they occur).
fn increasing(file: &Path, stamps: impl Iterator<Item = (usize, f64)>) -> Result<(), LoadError> {
    let mut last = f64::NEG_INFINITY;
    for (line, t) in stamps {
        if t < last {
            return Err(fail(
                file,
                Some(line),
                format!("time {t} is before the previous {last}"),
            ));
        }
        last = t;
    }
    Ok(())
}

/// An integer field stored as a number: subject or barcode.
fn index(file: &Path, line: usize, what: &str, value: f64) -> Result<usize, LoadError> {
    if value >= 0.0 && value.fract() == 0.0 && value < 1e9 {
        Ok(value as usize)
    } else {
        Err(fail(
            file,
            Some(line),
            format!("{what} {value} is not a small non-negative integer"),
        ))
    }
}

/// The data rows of a whitespace-separated table with exactly `N` finite numbers per line,
/// with their 1-based line numbers; blank lines and `#` comments are skipped.
fn read_rows<const N: usize>(file: &Path) -> Result<Vec<(usize, [f64; N])>, LoadError> {
    let text =
        std::fs::read_to_string(file).map_err(|e| fail(file, None, format!("cannot read: {e}")))?;
    let mut rows = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let mut row = [0.0; N];
        let mut fields = content.split_whitespace();
        for (i, slot) in row.iter_mut().enumerate() {
            let Some(field) = fields.next() else {
                return Err(fail(
                    file,
                    Some(line),
                    format!("expected {N} fields, found {i}"),
                ));
            };
            match field.parse::<f64>() {
                Ok(v) if v.is_finite() => *slot = v,
                _ => {
                    return Err(fail(
                        file,
                        Some(line),
                        format!("field {} is not a finite number: {field:?}", i + 1),
                    ));
                }
            }
        }
        let extra = fields.count();
        if extra > 0 {
            return Err(fail(
                file,
                Some(line),
                format!("expected {N} fields, found {}", N + extra),
            ));
        }
        rows.push((line, row));
    }
    Ok(rows)
}

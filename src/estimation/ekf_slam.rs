//! EKF-SLAM: a joint Gaussian belief over a robot pose and a growing map of point landmarks.

use std::collections::{HashMap, HashSet};

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView, Matrix2, Matrix2x3, Matrix3};
use nalgebra::{Point2, Vector2, Vector3};
use wide::f64x4;

use super::association::{Advance, Association, AssociationMode, Rejection, UpdateReport};
use super::calibration::InnovationMonitor;
use super::checks::{positive_semidefinite2, positive_semidefinite3};
use super::disk::uncertainty_radius;
use super::motion::MotionModel;
use super::nees::pose_nees;
use super::observation::{Observation, ObservationModel};
use super::options::{Linearization, SlamOptions};
use super::{RangeBearing, Unicycle};
use crate::angle::wrap_angle;
use crate::error::{Error, Result, ensure_finite, ensure_finite_point, ensure_positive};

/// Size of the robot block of the state.
const POSE: usize = 3;

/// The largest state or covariance entry a predict or a new landmark may produce: beyond it
/// the filter's products lose every digit (negative variances) or overflow. Errors and
/// rejections report it instead.
const MAX_MAGNITUDE: f64 = super::checks::MAX_COVARIANCE_ENTRY;

/// An extended Kalman filter over the state $\mathbf x = (x, y, \theta, l_{1x}, l_{1y}, \dots,
/// l_{Mx}, l_{My})$ with covariance $P$ ($n = 3 + 2M$).
///
/// - [`predict`](Self::predict) moves the robot block only:
///   $P_{rr} \leftarrow F P_{rr} F^\top + G Q G^\top$, $P_{rl} \leftarrow F P_{rl}$ — $O(M)$.
/// - [`update`](Self::update) processes observations one at a time. The Jacobian of one
///   measurement has a 2×3 robot block $H_r$ and a 2×2 landmark block $H_l$ and is zero
///   elsewhere, so $B = P H^\top = P_{:,r} H_r^\top + P_{:,l} H_l^\top$ costs $O(n)$,
///   $S = H P H^\top + R$ is 2×2, and with the Cholesky factor $S = CC^\top$ and $L = B C^{-\top}$
///   the update is $\mathbf x \mathrel{+}= L\thinspace C^{-1}\nu$, $P \mathrel{-}= L L^\top$. That is the
///   Joseph form $(I-KH)P(I-KH)^\top + KRK^\top$ for the optimal gain $K = BS^{-1}$, written as a
///   rank-2 downdate whose entries $(i, j)$ and $(j, i)$ are computed by the same floating-point
///   operations, so $P$ stays exactly symmetric. Cost $O(n^2)$ per observation, against
///   $O(n^3)$ for dense products.
/// - A new landmark $l = g(x, z)$ is appended with $P_{ll} = J_x P_{rr} J_x^\top + J_z R J_z^\top$
///   and $P_{l\cdot} = J_x P_{r\cdot}$ — $O(n)$ (amortised: storage grows by doubling).
///
/// Every method that returns an error leaves the filter exactly as it was.
///
/// ```
/// use coverage_control::estimation::{EkfSlam, Observation, ObservationModel, RangeBearing, SlamOptions, Unicycle};
/// use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
///
/// let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.001)))?;
/// let sensor = RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.0003)), 10.0, 6.0)?;
/// let mut slam = EkfSlam::new(Vector3::zeros(), Matrix3::zeros(), motion, sensor.clone(), SlamOptions::default())?;
///
/// let landmark = Point2::new(3.0, 1.0);
/// slam.predict(&Vector2::new(1.0, 0.1), 0.1)?;
/// let z = sensor.observe(&slam.pose(), &landmark);
/// let report = slam.update(&[Observation::new(z.x, z.y, 7)])?;
/// assert_eq!(report.created(), vec![0]);
/// assert_eq!(slam.landmark_index(7), Some(0));
/// let r99 = slam.uncertainty_radius(0.99)?;
/// assert!(r99 > 0.0 && r99 < 0.1);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct EkfSlam<M = Unicycle, O = RangeBearing> {
    motion: M,
    sensor: O,
    options: SlamOptions,
    gate: f64,
    new_landmark_gate: f64,
    /// Used length of the state, $3 + 2M$.
    n: usize,
    /// Allocated length (`mean.len()`, `cov` is `cap × cap`), a multiple of [`LANE`]; only
    /// the leading `n` are live.
    cap: usize,
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    ids: Vec<Option<usize>>,
    index_of_id: HashMap<usize, usize>,
    /// Scratch columns of $L$ (length `cap`), reused across updates.
    l0: Vec<f64>,
    l1: Vec<f64>,
    /// Each landmark's first estimate, for [`Linearization::FirstEstimates`].
    first_estimates: Vec<Point2<f64>>,
    /// The pose as last predicted, $\hat x_{k|k-1}$ (FEJ linearisation point).
    predicted_pose: Vector3<f64>,
    /// The filter's clock (stamped calls), and the control held since its last change.
    time: Option<f64>,
    held_control: Vector2<f64>,
    ignored: HashSet<usize>,
    monitor: InnovationMonitor,
}

/// A copy of an [`EkfSlam`]'s live state, to undo a step that failed later on.
#[derive(Debug, Clone, Default)]
pub(crate) struct Snapshot {
    n: usize,
    landmarks: usize,
    mean: Vec<f64>,
    cov: Vec<f64>,
    predicted_pose: Vector3<f64>,
    time: Option<f64>,
    held_control: Vector2<f64>,
    monitor: InnovationMonitor,
}

/// Everything about one measurement–landmark pair that the gate and the update need.
struct Innovation {
    nu: Vector2<f64>,
    hr: Matrix2x3<f64>,
    hl: Matrix2<f64>,
    /// Lower Cholesky factor of $S$.
    c: Matrix2<f64>,
    /// $C^{-1}\nu$; its squared norm is the Mahalanobis distance.
    w: Vector2<f64>,
}

impl<M: MotionModel, O: ObservationModel> EkfSlam<M, O> {
    /// A filter with an empty map, pose mean `initial_pose` (heading wrapped) and covariance
    /// `initial_covariance` (symmetric positive semi-definite; zero for a known start).
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::NotPositiveDefinite`] for a bad pose or covariance;
    /// [`Error::InvalidParameter`] for bad `options` probabilities.
    pub fn new(
        initial_pose: Vector3<f64>,
        initial_covariance: Matrix3<f64>,
        motion: M,
        sensor: O,
        options: SlamOptions,
    ) -> Result<Self> {
        ensure_finite("initial pose x", initial_pose.x)?;
        ensure_finite("initial pose y", initial_pose.y)?;
        ensure_finite("initial pose heading", initial_pose.z)?;
        let p0 = positive_semidefinite3("initial pose covariance", &initial_covariance)?;
        positive_semidefinite2("measurement noise", &sensor.noise())?;
        positive_semidefinite2("control noise", &motion.control_noise())?;
        let (gate, new_landmark_gate) = options.thresholds()?;
        let cap = (POSE + 2 * 8).next_multiple_of(LANE);
        let mut mean = DVector::zeros(cap);
        mean.fixed_rows_mut::<3>(0).copy_from(&Vector3::new(
            initial_pose.x,
            initial_pose.y,
            wrap_angle(initial_pose.z),
        ));
        let mut cov = DMatrix::zeros(cap, cap);
        cov.fixed_view_mut::<3, 3>(0, 0).copy_from(&p0);
        Ok(Self {
            motion,
            sensor,
            options,
            gate,
            new_landmark_gate,
            n: POSE,
            cap,
            mean,
            cov,
            ids: Vec::new(),
            index_of_id: HashMap::new(),
            l0: vec![0.0; cap],
            l1: vec![0.0; cap],
            first_estimates: Vec::new(),
            predicted_pose: Vector3::new(
                initial_pose.x,
                initial_pose.y,
                wrap_angle(initial_pose.z),
            ),
            time: None,
            held_control: Vector2::zeros(),
            ignored: HashSet::new(),
            monitor: InnovationMonitor::default(),
        })
    }

    /// Observations with any of these ids are reported as [`Association::Ignored`] and not
    /// used (other robots' markers, known misreads). Adds to the ids already ignored.
    pub fn ignore_ids(&mut self, ids: impl IntoIterator<Item = usize>) {
        self.ignored.extend(ids);
    }

    /// Whether observations with id `id` are ignored.
    pub fn is_ignored(&self, id: usize) -> bool {
        self.ignored.contains(&id)
    }

    /// The normalised innovations of the fused observations so far, and the disk
    /// calibration they give (see [`InnovationMonitor`]).
    pub fn innovation_monitor(&self) -> &InnovationMonitor {
        &self.monitor
    }

    /// Replaces the innovation monitor (to change its window, or to carry one over).
    pub fn set_innovation_monitor(&mut self, monitor: InnovationMonitor) {
        self.monitor = monitor;
    }

    /// The filter's clock: the stamp of the last stamped call
    /// ([`predict_to`](Self::predict_to), [`set_control`](Self::set_control),
    /// [`update_at`](Self::update_at)), `None` before the first.
    pub fn time(&self) -> Option<f64> {
        self.time
    }

    /// The control held by the stamped calls (zero until the first
    /// [`set_control`](Self::set_control)).
    pub fn held_control(&self) -> Vector2<f64> {
        self.held_control
    }

    /// Predicts with the held control from the clock to `time` (zero-order hold, as odometry
    /// and velocity commands are logged) and moves the clock there.
    ///
    /// - The first stamp starts the clock ([`Advance::Started`]); nothing moves.
    /// - A stamp equal to the clock changes nothing ([`Advance::Repeated`]).
    /// - A stamp before the clock changes nothing ([`Advance::Late`]): the filter never
    ///   predicts backwards.
    ///
    /// ```
    /// use coverage_control::estimation::{Advance, EkfSlam, RangeBearing, SlamOptions, Unicycle};
    /// use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
    ///
    /// let motion = Unicycle::per_second(Matrix2::from_diagonal(&Vector2::new(1e-3, 1e-3)))?;
    /// let sensor = RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(0.01, 1e-3)), 8.0, 1.0)?;
    /// let mut slam = EkfSlam::new(Vector3::zeros(), Matrix3::zeros(), motion, sensor, SlamOptions::default())?;
    /// assert_eq!(slam.set_control(100.0, Vector2::new(0.5, 0.0))?, Advance::Started);
    /// assert_eq!(slam.set_control(100.0, Vector2::new(1.0, 0.0))?, Advance::Repeated); // last one wins
    /// assert_eq!(slam.predict_to(102.0)?, Advance::Predicted { dt: 2.0 });
    /// assert!((slam.pose().x - 2.0).abs() < 1e-12);
    /// assert_eq!(slam.predict_to(101.5)?, Advance::Late { lag: 0.5 });
    /// assert_eq!(slam.time(), Some(102.0));
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite stamp or a prediction that is not finite; the
    /// filter (clock included) is unchanged on error.
    pub fn predict_to(&mut self, time: f64) -> Result<Advance> {
        ensure_finite("time stamp", time)?;
        let Some(now) = self.time else {
            self.time = Some(time);
            return Ok(Advance::Started);
        };
        if time == now {
            return Ok(Advance::Repeated);
        }
        if time < now {
            return Ok(Advance::Late { lag: now - time });
        }
        let dt = time - now;
        // A stamp a few ulps after the clock gives a step too short to move anything.
        if dt > 0.0 {
            let control = self.held_control;
            self.predict(&control, dt)?;
        }
        self.time = Some(time);
        Ok(Advance::Predicted { dt })
    }

    /// Predicts to `time` with the control held so far, then holds `control` from there on:
    /// one record of a velocity or odometry log. With repeated stamps the last control wins;
    /// a late control is held from the clock on.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite stamp, control or prediction; the filter is
    /// unchanged on error.
    pub fn set_control(&mut self, time: f64, control: Vector2<f64>) -> Result<Advance> {
        ensure_finite("control v", control.x)?;
        ensure_finite("control omega", control.y)?;
        let advance = self.predict_to(time)?;
        self.held_control = control;
        Ok(advance)
    }

    /// Predicts to `time` with the held control, then fuses `observations` taken at that time
    /// ([`update`](Self::update)); the report's `advance` says how the clock moved.
    ///
    /// A batch stamped before the clock (out of order) by at most
    /// [`SlamOptions::max_measurement_lag`] is fused at the current pose with its innovation
    /// covariance grown by the motion over the lag (the process noise of the held control over
    /// the lag, plus the displacement $(|v|\thinspace \ell, |v|\thinspace \ell, |\omega|\thinspace \ell)$ as a standard
    /// deviation, since the pose is not rolled back); an older batch is rejected
    /// ([`Rejection::TooLate`]).
    ///
    /// # Errors
    /// As [`predict_to`](Self::predict_to); then as [`update`](Self::update).
    pub fn update_at(&mut self, time: f64, observations: &[Observation]) -> Result<UpdateReport> {
        let advance = self.predict_to(time)?;
        let extra = match advance {
            Advance::Late { lag } if lag > self.options.max_measurement_lag => {
                return Ok(UpdateReport {
                    associations: vec![
                        Association::Rejected(Rejection::TooLate);
                        observations.len()
                    ],
                    advance: Some(advance),
                });
            }
            Advance::Late { lag } => {
                let u = self.held_control;
                let pose = self.pose();
                let drift = Vector3::new(u.x.abs() * lag, u.x.abs() * lag, u.y.abs() * lag);
                let q = self.motion.process_noise(&pose, &u, lag)
                    + Matrix3::from_diagonal(&drift.component_mul(&drift));
                q.iter().all(|v| v.is_finite()).then_some(q)
            }
            _ => None,
        };
        let mut report = UpdateReport::default();
        self.update_with(observations, extra.as_ref(), &mut report);
        report.advance = Some(advance);
        Ok(report)
    }

    /// The motion model.
    pub fn motion(&self) -> &M {
        &self.motion
    }

    /// The sensor model.
    pub fn sensor(&self) -> &O {
        &self.sensor
    }

    /// The options in force: those the filter was built with, or the last
    /// [`set_options`](Self::set_options).
    pub fn options(&self) -> &SlamOptions {
        &self.options
    }

    /// Changes the association and gating settings of a running filter, keeping its belief
    /// and map.
    ///
    /// They act from the next call on: the gates and the association mode on the next
    /// update, `create_landmarks` on the next unmatched measurement, the linearisation on the
    /// next predict and update (every landmark's first estimate is kept whatever the mode, so
    /// a switch to [`Linearization::FirstEstimates`] uses the true first estimates),
    /// `max_measurement_lag` on the next [`update_at`](Self::update_at).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for probabilities outside
    /// $0 < p_{\text{gate}} \le p_{\text{new}} < 1$ or a negative lag; the filter is then
    /// unchanged.
    pub fn set_options(&mut self, options: SlamOptions) -> Result<()> {
        let (gate, new_landmark_gate) = options.thresholds()?;
        self.options = options;
        self.gate = gate;
        self.new_landmark_gate = new_landmark_gate;
        Ok(())
    }

    /// The pose mean $(x, y, \theta)$, heading in $(-\pi, \pi]$.
    pub fn pose(&self) -> Vector3<f64> {
        self.mean.fixed_rows::<3>(0).into_owned()
    }

    /// The pose covariance $P_{rr}$ (3×3).
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        self.cov.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The mean position $(x, y)$.
    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.mean[0], self.mean[1])
    }

    /// The position covariance $P_{xy}$ (2×2).
    pub fn position_covariance(&self) -> Matrix2<f64> {
        self.cov.fixed_view::<2, 2>(0, 0).into_owned()
    }

    /// The number of landmarks $M$ in the map.
    pub fn landmark_count(&self) -> usize {
        self.ids.len()
    }

    /// The mean of landmark `index`, or `None` past the end of the map.
    pub fn landmark(&self, index: usize) -> Option<Point2<f64>> {
        (index < self.ids.len()).then(|| {
            let a = POSE + 2 * index;
            Point2::new(self.mean[a], self.mean[a + 1])
        })
    }

    /// The covariance of landmark `index`, or `None` past the end of the map.
    pub fn landmark_covariance(&self, index: usize) -> Option<Matrix2<f64>> {
        (index < self.ids.len()).then(|| {
            let a = POSE + 2 * index;
            self.cov.fixed_view::<2, 2>(a, a).into_owned()
        })
    }

    /// The means of all landmarks, in map order.
    pub fn landmarks(&self) -> impl Iterator<Item = Point2<f64>> + '_ {
        (0..self.ids.len()).filter_map(|i| self.landmark(i))
    }

    /// The id of landmark `index` (`None` if it has none, was created by nearest-neighbour
    /// association, or `index` is past the end).
    pub fn landmark_id(&self, index: usize) -> Option<usize> {
        self.ids.get(index).copied().flatten()
    }

    /// The map index of the landmark with id `id`, if the map holds it.
    pub fn landmark_index(&self, id: usize) -> Option<usize> {
        self.index_of_id.get(&id).copied()
    }

    /// The live state mean, length $3 + 2M$.
    pub fn state(&self) -> DVectorView<'_, f64> {
        self.mean.rows(0, self.n)
    }

    /// The live covariance, $(3 + 2M) \times (3 + 2M)$.
    pub fn covariance(&self) -> DMatrixView<'_, f64> {
        self.cov.view((0, 0), (self.n, self.n))
    }

    /// The radius of the disk about [`position`](Self::position) that holds the true position
    /// with probability at least `confidence`: $\sqrt{\chi^2_2(p)\thinspace \lambda_{\max}(P_{xy})}$
    /// (see [`uncertainty_radius`](super::uncertainty_radius)).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless $0 < p < 1$.
    pub fn uncertainty_radius(&self, confidence: f64) -> Result<f64> {
        uncertainty_radius(&self.position_covariance(), confidence)
    }

    /// The radius of the calibrated disk: [`uncertainty_radius`](Self::uncertainty_radius)
    /// grown by $\sqrt{\max(1, \hat\lambda)}$, the square root of the
    /// [`innovation_monitor`](Self::innovation_monitor)'s disk scale. Use it where the models
    /// may be too confident (real sensors): it needs no ground truth.
    ///
    /// # Errors
    /// As [`uncertainty_radius`](Self::uncertainty_radius).
    pub fn calibrated_uncertainty_radius(&self, confidence: f64) -> Result<f64> {
        Ok(self.uncertainty_radius(confidence)? * self.monitor.disk_scale().sqrt())
    }

    /// The uncertainty disk as (centre, radius): [`position`](Self::position) and
    /// [`uncertainty_radius`](Self::uncertainty_radius).
    ///
    /// # Errors
    /// As [`uncertainty_radius`](Self::uncertainty_radius).
    pub fn uncertainty_disk(&self, confidence: f64) -> Result<(Point2<f64>, f64)> {
        Ok((self.position(), self.uncertainty_radius(confidence)?))
    }

    /// The pose NEES against a true pose (see [`pose_nees`](super::pose_nees)).
    ///
    /// # Errors
    /// [`Error::NotPositiveDefinite`] if the pose covariance is singular.
    pub fn pose_nees(&self, truth: &Vector3<f64>) -> Result<f64> {
        pose_nees(&self.pose(), &self.pose_covariance(), truth)
    }

    /// Adds a landmark known in advance at `position` with covariance `covariance`,
    /// uncorrelated with the rest of the state, and returns its map index. `id` names it for
    /// known-id association.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::NotPositiveDefinite`] for a bad position or covariance;
    /// [`Error::InvalidParameter`] if `id` is already in the map.
    pub fn insert_landmark(
        &mut self,
        id: Option<usize>,
        position: Point2<f64>,
        covariance: Matrix2<f64>,
    ) -> Result<usize> {
        ensure_finite_point("landmark position", &position)?;
        let cov = positive_semidefinite2("landmark covariance", &covariance)?;
        if let Some(id) = id
            && self.index_of_id.contains_key(&id)
        {
            return Err(Error::InvalidParameter {
                name: "landmark id".into(),
                reason: format!("id {id} is already in the map"),
            });
        }
        let n = self.n;
        self.reserve(n + 2);
        for j in n..n + 2 {
            self.cov.column_mut(j).rows_mut(0, n + 2).fill(0.0);
            self.cov.row_mut(j).columns_mut(0, n + 2).fill(0.0);
        }
        self.cov.fixed_view_mut::<2, 2>(n, n).copy_from(&cov);
        Ok(self.append(id, position))
    }

    /// Propagates the belief through the motion model for control `control` held `dt`
    /// seconds. Only the robot block and the robot–map cross-covariances change: $O(M)$.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite control, dt or predicted pose, or one whose pose or
    /// covariance entries would exceed 1e30 (meaningless, and the arithmetic would overflow);
    /// [`Error::NonPositive`] for `dt <= 0`. The filter is unchanged on error.
    pub fn predict(&mut self, control: &Vector2<f64>, dt: f64) -> Result<()> {
        ensure_finite("control v", control.x)?;
        ensure_finite("control omega", control.y)?;
        ensure_positive("time step", dt)?;
        let pose = self.pose();
        let next = self.motion.propagate(&pose, control, dt);
        let f = match self.options.linearization {
            Linearization::Current => self.motion.jacobian_state(&pose, control, dt),
            // The displacement between the last two predictions, not from the update.
            Linearization::FirstEstimates => Matrix3::new(
                1.0,
                0.0,
                -(next.y - self.predicted_pose.y),
                0.0,
                1.0,
                next.x - self.predicted_pose.x,
                0.0,
                0.0,
                1.0,
            ),
        };
        let q = self.motion.process_noise(&pose, control, dt);
        let prr = f * self.pose_covariance() * f.transpose() + q;
        if !(next
            .iter()
            .chain(f.iter())
            .chain(prr.iter())
            .all(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE))
            || (0..3).any(|i| prr[(i, i)] < 0.0)
        {
            return Err(Error::NonFinite {
                what: "predicted pose or covariance".into(),
                value: f64::NAN,
            });
        }
        // Nothing can fail from here on.
        self.mean.fixed_rows_mut::<3>(0).copy_from(&next);
        self.predicted_pose = next;
        self.cov
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&((prr + prr.transpose()) * 0.5));
        for j in POSE..self.n {
            let c = f * self.cov.fixed_view::<3, 1>(0, j);
            self.cov.fixed_view_mut::<3, 1>(0, j).copy_from(&c);
            self.cov
                .fixed_view_mut::<1, 3>(j, 0)
                .copy_from(&c.transpose());
        }
        Ok(())
    }

    /// Corrects the belief with a batch of observations, processed one after another in
    /// input order, and reports what happened to each: fused, created a landmark, gated out
    /// (see [`SlamOptions`] and [`AssociationMode`]), ignored by id
    /// ([`ignore_ids`](Self::ignore_ids)), or rejected ([`Rejection`]: a non-finite or
    /// negative measurement, a missing or unknown id, a singular innovation). One bad
    /// observation never costs the others: the rest of the batch is used as if it were
    /// absent.
    ///
    /// # Errors
    /// None at present: every problem with an observation is reported in the
    /// [`UpdateReport`] instead (the `Result` leaves room for filters that can fail as a
    /// whole).
    pub fn update(&mut self, observations: &[Observation]) -> Result<UpdateReport> {
        let mut report = UpdateReport::default();
        self.update_into(observations, &mut report)?;
        Ok(report)
    }

    /// [`update`](Self::update) written into `report` (cleared first; its storage reused), for
    /// a caller that updates every step and wants no allocation once the report has grown to
    /// the batch size. Same belief, same associations as [`update`](Self::update).
    ///
    /// ```
    /// use coverage_control::estimation::{EkfSlam, Observation, RangeBearing, SlamOptions, Unicycle, UpdateReport};
    /// use nalgebra::{Matrix2, Matrix3, Vector3};
    ///
    /// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
    /// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 5.0, std::f64::consts::TAU)?;
    /// let mut slam = EkfSlam::new(Vector3::zeros(), Matrix3::identity() * 1e-4, motion, sensor, SlamOptions::default())?;
    /// let mut report = UpdateReport::default();
    /// let seen = [Observation::new(1.0, 0.0, 3)];
    /// slam.update_into(&seen, &mut report)?;
    /// assert_eq!(report.created(), vec![0]);
    /// slam.update_into(&seen, &mut report)?; // the same storage, refilled
    /// assert_eq!(report.fused(), vec![0]);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`update`](Self::update) (none at present); on an error `report` is left empty.
    pub fn update_into(
        &mut self,
        observations: &[Observation],
        report: &mut UpdateReport,
    ) -> Result<()> {
        self.update_with(observations, None, report);
        Ok(())
    }

    /// [`update`](Self::update) with an extra pose covariance added into every innovation,
    /// into `report`.
    fn update_with(
        &mut self,
        observations: &[Observation],
        extra: Option<&Matrix3<f64>>,
        report: &mut UpdateReport,
    ) {
        report.associations.clear();
        report.associations.reserve(observations.len());
        report.advance = None;
        for (index, obs) in observations.iter().enumerate() {
            let a = self.process(index, obs, extra);
            report.associations.push(a);
        }
    }

    fn process(
        &mut self,
        index: usize,
        obs: &Observation,
        extra: Option<&Matrix3<f64>>,
    ) -> Association {
        let z = obs.measurement();
        if obs.id.is_some_and(|id| self.ignored.contains(&id)) {
            return Association::Ignored;
        }
        if self.sensor.validate_measurement(&z, index).is_err() {
            return Association::Rejected(Rejection::InvalidMeasurement);
        }
        match (self.options.association, obs.id) {
            (AssociationMode::KnownIds, Some(id)) => match self.index_of_id.get(&id).copied() {
                Some(k) => {
                    let Some(inn) = self.innovation(k, &z, extra) else {
                        return Association::Rejected(Rejection::SingularInnovation);
                    };
                    let d2 = inn.w.norm_squared();
                    self.record_innovation(k, &inn);
                    if self.options.gate_known_ids && d2 > self.gate {
                        return Association::GatedOut {
                            nearest: Some(k),
                            distance_squared: d2,
                        };
                    }
                    if !self.fuse(k, &inn) {
                        return Association::Rejected(Rejection::SingularInnovation);
                    }
                    Association::Fused {
                        landmark: k,
                        distance_squared: d2,
                    }
                }
                None if self.options.create_landmarks => self.create(Some(id), &z),
                None => Association::Rejected(Rejection::UnknownLandmark),
            },
            (AssociationMode::KnownIds, None) => Association::Rejected(Rejection::MissingId),
            (AssociationMode::NearestNeighbour, _) => {
                let mut best: Option<(usize, Innovation, f64)> = None;
                for k in 0..self.ids.len() {
                    if let Some(inn) = self.innovation(k, &z, extra) {
                        let d2 = inn.w.norm_squared();
                        if best.as_ref().is_none_or(|b| d2 < b.2) {
                            best = Some((k, inn, d2));
                        }
                    }
                }
                match best {
                    Some((k, inn, d2)) if d2 <= self.gate => {
                        self.record_innovation(k, &inn);
                        if !self.fuse(k, &inn) {
                            return Association::Rejected(Rejection::SingularInnovation);
                        }
                        Association::Fused {
                            landmark: k,
                            distance_squared: d2,
                        }
                    }
                    _ => {
                        let (nearest, d2) =
                            best.map_or((None, f64::INFINITY), |b| (Some(b.0), b.2));
                        if self.options.create_landmarks && d2 > self.new_landmark_gate {
                            self.create(None, &z)
                        } else {
                            Association::GatedOut {
                                nearest,
                                distance_squared: d2,
                            }
                        }
                    }
                }
            }
        }
    }

    /// Innovation, Jacobians and factored $S$ of measurement `z` against landmark `k`, from
    /// the four 2–3 wide blocks of $P$ that $H$ touches: $O(1)$. `extra` is a pose covariance
    /// added into $S$ (late measurements). `None` if $S$ is not positive definite or anything
    /// is not finite.
    fn innovation(
        &self,
        k: usize,
        z: &Vector2<f64>,
        extra: Option<&Matrix3<f64>>,
    ) -> Option<Innovation> {
        let a = POSE + 2 * k;
        let pose = self.pose();
        let lm = Point2::new(self.mean[a], self.mean[a + 1]);
        let predicted = self.sensor.observe(&pose, &lm);
        let (hr, hl) = match self.options.linearization {
            Linearization::Current => (
                self.sensor.jacobian_pose(&pose, &lm),
                self.sensor.jacobian_landmark(&pose, &lm),
            ),
            Linearization::FirstEstimates => {
                let first = self.first_estimates[k];
                (
                    self.sensor.jacobian_pose(&self.predicted_pose, &first),
                    self.sensor.jacobian_landmark(&self.predicted_pose, &first),
                )
            }
        };
        let prr = self.cov.fixed_view::<3, 3>(0, 0);
        let prl = self.cov.fixed_view::<3, 2>(0, a);
        let pll = self.cov.fixed_view::<2, 2>(a, a);
        let cross = hr * prl * hl.transpose();
        let mut s = hr * prr * hr.transpose()
            + cross
            + cross.transpose()
            + hl * pll * hl.transpose()
            + self.sensor.noise_at(&predicted);
        if let Some(q) = extra {
            s += hr * q * hr.transpose();
        }
        let s = (s + s.transpose()) * 0.5;
        let nu = self.sensor.residual(z, &predicted);
        if !s.iter().chain(nu.iter()).all(|v| v.is_finite()) {
            return None;
        }
        let c = s.cholesky()?.unpack();
        let w0 = nu.x / c.m11;
        let w = Vector2::new(w0, (nu.y - c.m21 * w0) / c.m22);
        w.iter()
            .all(|v| v.is_finite())
            .then_some(Innovation { nu, hr, hl, c, w })
    }

    /// Feeds the innovation monitor: $\epsilon$ and $\nu_i/\sqrt{S_{ii}}$ (from $S = CC^\top$).
    fn record_innovation(&mut self, k: usize, inn: &Innovation) {
        let (c00, c10, c11) = (inn.c.m11, inn.c.m21, inn.c.m22);
        let s00 = c00 * c00;
        let s11 = c10 * c10 + c11 * c11;
        let z = Vector2::new(inn.nu.x / s00.sqrt(), inn.nu.y / s11.sqrt());
        self.monitor
            .record(k, self.time, z, inn.w.norm_squared(), 2);
    }

    /// The Kalman update for one measurement of landmark `k`: $O(n)$ for $B = PH^\top$, $O(n^2)$
    /// for the rank-2 downdate of $P$. `false` (and nothing changed) if some variance would
    /// come out negative beyond rounding.
    fn fuse(&mut self, k: usize, inn: &Innovation) -> bool {
        let n = self.n;
        let a = POSE + 2 * k;
        debug_assert!(inn.nu.iter().all(|v| v.is_finite()));
        // B = P[:, r] Hrᵀ + P[:, l] Hlᵀ, then L = B C⁻ᵀ, both column by column, four rows at a
        // time over the rows padded to `m` (`cap` is a multiple of four); the padding of L is
        // zeroed after, so that the update below leaves the unused rows as they are.
        let (c00, c10, c11) = (inn.c.m11, inn.c.m21, inn.c.m22);
        let m = n.next_multiple_of(LANE);
        let (l0, l1) = (&mut self.l0[..m], &mut self.l1[..m]);
        l0.fill(0.0);
        l1.fill(0.0);
        let data = self.cov.as_slice();
        let cap = self.cap;
        let columns = [
            (0, inn.hr[(0, 0)], inn.hr[(1, 0)]),
            (1, inn.hr[(0, 1)], inn.hr[(1, 1)]),
            (2, inn.hr[(0, 2)], inn.hr[(1, 2)]),
            (a, inn.hl[(0, 0)], inn.hl[(1, 0)]),
            (a + 1, inn.hl[(0, 1)], inn.hl[(1, 1)]),
        ];
        for (c, h0, h1) in columns {
            let (h0, h1) = (f64x4::splat(h0), f64x4::splat(h1));
            let col = &data[c * cap..c * cap + m];
            for ((b0, b1), p) in l0
                .chunks_exact_mut(LANE)
                .zip(l1.chunks_exact_mut(LANE))
                .zip(col.chunks_exact(LANE))
            {
                let p = lanes(p);
                store(b0, lanes(b0) + h0 * p);
                store(b1, lanes(b1) + h1 * p);
            }
        }
        let (c00, c10, c11) = (f64x4::splat(c00), f64x4::splat(c10), f64x4::splat(c11));
        for (b0, b1) in l0.chunks_exact_mut(LANE).zip(l1.chunks_exact_mut(LANE)) {
            let x0 = lanes(b0) / c00;
            store(b0, x0);
            store(b1, (lanes(b1) - x0 * c10) / c11);
        }
        l0[n..].fill(0.0);
        l1[n..].fill(0.0);
        let (l0, l1) = (&self.l0[..n], &self.l1[..n]);
        // Every variance after the update is P_ii − (L_i0² + L_i1²): if one would come out
        // negative beyond rounding (an update so informative that the arithmetic cannot carry
        // it, e.g. a noise of 1e-300), refuse the observation before anything changes.
        let data = self.cov.as_slice();
        let (w0, w1) = (inn.w.x, inn.w.y);
        let mean = self.mean.as_slice();
        for (i, (p, q)) in l0.iter().zip(l1).enumerate() {
            let var = data[i * cap + i];
            let after = var - (p * p + q * q);
            let moved = mean[i] + (p * w0 + q * w1);
            if !after.is_finite()
                || after < -1e-9 * var.abs() - f64::MIN_POSITIVE
                || !moved.is_finite()
                || moved.abs() > MAX_MAGNITUDE
            {
                return false;
            }
        }
        // x += L C⁻¹ ν.
        for ((x, p), q) in self.mean.as_mut_slice()[..n].iter_mut().zip(l0).zip(l1) {
            *x += p * w0 + q * w1;
        }
        self.mean[2] = wrap_angle(self.mean[2]);
        // P -= L Lᵀ; entry (i, j) uses the same products and sum order as (j, i).
        let data = self.cov.as_mut_slice();
        let (l0, l1) = (&self.l0[..m], &self.l1[..m]);
        for j in 0..n {
            let (pj, qj) = (f64x4::splat(l0[j]), f64x4::splat(l1[j]));
            let col = &mut data[j * cap..j * cap + m];
            for ((x, p), q) in col
                .chunks_exact_mut(LANE)
                .zip(l0.chunks_exact(LANE))
                .zip(l1.chunks_exact(LANE))
            {
                store(x, lanes(x) - (lanes(p) * pj + lanes(q) * qj));
            }
            // Rounding may leave a variance a few ulps below zero (checked above).
            if col[j] < 0.0 {
                col[j] = 0.0;
            }
        }
        true
    }

    /// Appends the landmark that measurement `z` implies, with the inverse-observation
    /// cross-covariances. Checks everything before it mutates.
    fn create(&mut self, id: Option<usize>, z: &Vector2<f64>) -> Association {
        let pose = self.pose();
        let lm = self.sensor.landmark_from(&pose, z);
        let jx = self.sensor.inverse_jacobian_pose(&pose, z);
        let jz = self.sensor.inverse_jacobian_measurement(&pose, z);
        let pll = jx * self.pose_covariance() * jx.transpose()
            + jz * self.sensor.noise_at(z) * jz.transpose();
        let pll = (pll + pll.transpose()) * 0.5;
        if !(lm
            .coords
            .iter()
            .chain(jx.iter())
            .chain(pll.iter())
            .all(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE))
            // Positive semi-definite, or the arithmetic has lost it (huge lever arms).
            || pll.m11 < 0.0
            || pll.m22 < 0.0
            || pll.m11 * pll.m22 < pll.m12 * pll.m12 * (1.0 - 1e-9)
        {
            return Association::Rejected(Rejection::SingularInnovation);
        }
        let n = self.n;
        self.reserve(n + 2);
        // P_l· = Jx P_r·, written into the new rows and (mirrored) columns.
        for j in 0..n {
            let c: Vector2<f64> = jx * self.cov.fixed_view::<3, 1>(0, j);
            self.cov.fixed_view_mut::<2, 1>(n, j).copy_from(&c);
            self.cov
                .fixed_view_mut::<1, 2>(j, n)
                .copy_from(&c.transpose());
        }
        self.cov.fixed_view_mut::<2, 2>(n, n).copy_from(&pll);
        Association::Created {
            landmark: self.append(id, lm),
        }
    }

    /// Records a landmark whose covariance rows are already written at `n..n + 2`.
    fn append(&mut self, id: Option<usize>, position: Point2<f64>) -> usize {
        let n = self.n;
        self.mean[n] = position.x;
        self.mean[n + 1] = position.y;
        self.n = n + 2;
        let k = self.ids.len();
        self.ids.push(id);
        self.first_estimates.push(position);
        if let Some(id) = id {
            self.index_of_id.insert(id, k);
        }
        k
    }

    /// Copies the live state into `snapshot` (its buffers are reused: no allocation once they
    /// are large enough), so that [`restore`](Self::restore) can undo what follows.
    pub(crate) fn save(&self, snapshot: &mut Snapshot) {
        let n = self.n;
        snapshot.n = n;
        snapshot.landmarks = self.ids.len();
        snapshot.mean.clear();
        snapshot.mean.extend_from_slice(&self.mean.as_slice()[..n]);
        snapshot.cov.clear();
        let data = self.cov.as_slice();
        for j in 0..n {
            snapshot
                .cov
                .extend_from_slice(&data[j * self.cap..j * self.cap + n]);
        }
        snapshot.predicted_pose = self.predicted_pose;
        snapshot.time = self.time;
        snapshot.held_control = self.held_control;
        snapshot.monitor.clone_from(&self.monitor);
    }

    /// Puts back the state [`save`](Self::save) copied; landmarks added since are dropped.
    pub(crate) fn restore(&mut self, snapshot: &Snapshot) {
        let n = snapshot.n;
        self.mean.as_mut_slice()[..n].copy_from_slice(&snapshot.mean);
        let cap = self.cap;
        let data = self.cov.as_mut_slice();
        for (j, col) in snapshot.cov.chunks_exact(n).enumerate() {
            data[j * cap..j * cap + n].copy_from_slice(col);
        }
        self.n = n;
        for id in self.ids.drain(snapshot.landmarks..).flatten() {
            self.index_of_id.remove(&id);
        }
        self.first_estimates.truncate(snapshot.landmarks);
        self.predicted_pose = snapshot.predicted_pose;
        self.time = snapshot.time;
        self.held_control = snapshot.held_control;
        self.monitor.clone_from(&snapshot.monitor);
    }

    /// Makes room for a state of length `len` (capacity doubles).
    fn reserve(&mut self, len: usize) {
        if len <= self.cap {
            return;
        }
        let cap = len.max(2 * self.cap).next_multiple_of(LANE);
        self.mean.resize_vertically_mut(cap, 0.0);
        self.cov.resize_mut(cap, cap, 0.0);
        self.l0.resize(cap, 0.0);
        self.l1.resize(cap, 0.0);
        self.cap = cap;
    }
}

/// Rows per packed operation in the update; the covariance's column stride is a multiple.
const LANE: usize = 4;

/// Four consecutive entries (a chunk of [`LANE`]) as one packed value.
#[inline]
fn lanes(x: &[f64]) -> f64x4 {
    f64x4::new([x[0], x[1], x[2], x[3]])
}

/// Writes a packed value back to its chunk.
#[inline]
fn store(x: &mut [f64], v: f64x4) {
    x.copy_from_slice(&v.to_array());
}

#[cfg(test)]
mod tests;

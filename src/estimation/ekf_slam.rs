//! EKF-SLAM: a joint Gaussian belief over a robot pose and a growing map of point landmarks.

use std::collections::HashMap;

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView, Matrix2, Matrix2x3, Matrix3};
use nalgebra::{Point2, Vector2, Vector3};

use super::association::{Association, AssociationMode, UpdateReport};
use super::checks::{positive_semidefinite2, positive_semidefinite3};
use super::disk::uncertainty_radius;
use super::motion::MotionModel;
use super::nees::pose_nees;
use super::observation::{Observation, ObservationModel};
use super::options::SlamOptions;
use super::{RangeBearing, Unicycle};
use crate::angle::wrap_angle;
use crate::error::{Error, Result, ensure_finite, ensure_finite_point, ensure_positive};

/// Size of the robot block of the state.
const POSE: usize = 3;

/// An extended Kalman filter over the state $\mathbf x = (x, y, \theta, l_{1x}, l_{1y}, \dots,
/// l_{Mx}, l_{My})$ with covariance $P$ ($n = 3 + 2M$).
///
/// - [`predict`](Self::predict) moves the robot block only:
///   $P_{rr} \leftarrow F P_{rr} F^\top + G Q G^\top$, $P_{rl} \leftarrow F P_{rl}$ — $O(M)$.
/// - [`update`](Self::update) processes observations one at a time. The Jacobian of one
///   measurement has a 2×3 robot block $H_r$ and a 2×2 landmark block $H_l$ and is zero
///   elsewhere, so $B = P H^\top = P_{:,r} H_r^\top + P_{:,l} H_l^\top$ costs $O(n)$,
///   $S = H P H^\top + R$ is 2×2, and with the Cholesky factor $S = CC^\top$ and $L = B C^{-\top}$
///   the update is $\mathbf x \mathrel{+}= L\,C^{-1}\nu$, $P \mathrel{-}= L L^\top$. That is the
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
    /// Allocated length (`mean.len()`, `cov` is `cap × cap`); only the leading `n` are live.
    cap: usize,
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    ids: Vec<Option<usize>>,
    index_of_id: HashMap<usize, usize>,
    /// Scratch columns of $L$ (length `cap`), reused across updates.
    l0: Vec<f64>,
    l1: Vec<f64>,
    /// Copy of the live state taken before a multi-observation update, to undo it on error.
    backup_mean: Vec<f64>,
    backup_cov: Vec<f64>,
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
        let cap = POSE + 2 * 8;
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
            backup_mean: Vec::new(),
            backup_cov: Vec::new(),
        })
    }

    /// The motion model.
    pub fn motion(&self) -> &M {
        &self.motion
    }

    /// The sensor model.
    pub fn sensor(&self) -> &O {
        &self.sensor
    }

    /// The options the filter was built with.
    pub fn options(&self) -> &SlamOptions {
        &self.options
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
    /// with probability at least `confidence`: $\sqrt{\chi^2_2(p)\,\lambda_{\max}(P_{xy})}$
    /// (see [`uncertainty_radius`](super::uncertainty_radius)).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless $0 < p < 1$.
    pub fn uncertainty_radius(&self, confidence: f64) -> Result<f64> {
        uncertainty_radius(&self.position_covariance(), confidence)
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
    /// [`Error::NonFinite`] for a non-finite control, dt or predicted pose;
    /// [`Error::NonPositive`] for `dt <= 0`. The filter is unchanged on error.
    pub fn predict(&mut self, control: &Vector2<f64>, dt: f64) -> Result<()> {
        ensure_finite("control v", control.x)?;
        ensure_finite("control omega", control.y)?;
        ensure_positive("time step", dt)?;
        let pose = self.pose();
        let f = self.motion.jacobian_state(&pose, control, dt);
        let q = self.motion.process_noise(&pose, control, dt);
        let next = self.motion.propagate(&pose, control, dt);
        let prr = f * self.pose_covariance() * f.transpose() + q;
        if !(next
            .iter()
            .chain(f.iter())
            .chain(prr.iter())
            .all(|v| v.is_finite()))
        {
            return Err(Error::NonFinite {
                what: "predicted pose or covariance".into(),
                value: f64::NAN,
            });
        }
        // Nothing can fail from here on.
        self.mean.fixed_rows_mut::<3>(0).copy_from(&next);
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
    /// input order, and reports what happened to each (fused, created a landmark, or gated
    /// out; see [`SlamOptions`] and [`AssociationMode`]).
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::Negative`] for a bad range or bearing;
    /// [`Error::InvalidParameter`] for an observation without id in known-id mode;
    /// [`Error::UnknownLandmark`] for an id the map does not hold when landmark creation is
    /// off; [`Error::SingularInnovation`] if an innovation covariance is not positive definite
    /// (e.g. a landmark estimated at the robot's position). On any error the filter is left as
    /// it was before the call.
    pub fn update(&mut self, observations: &[Observation]) -> Result<UpdateReport> {
        for (index, obs) in observations.iter().enumerate() {
            self.sensor
                .validate_measurement(&obs.measurement(), index)?;
            if self.options.association == AssociationMode::KnownIds {
                let id = obs.id.ok_or_else(|| Error::InvalidParameter {
                    name: format!("observation {index} id"),
                    reason: "known-id association needs an id".into(),
                })?;
                if !self.options.create_landmarks && !self.index_of_id.contains_key(&id) {
                    return Err(Error::UnknownLandmark { index, id });
                }
            }
        }
        // Each observation checks everything before it mutates, so only a batch can fail
        // half-way.
        let backup = observations.len() > 1;
        if backup {
            self.save();
        }
        let saved = (self.n, self.ids.len());
        let mut report = UpdateReport {
            associations: Vec::with_capacity(observations.len()),
        };
        for (index, obs) in observations.iter().enumerate() {
            match self.process(index, obs) {
                Ok(a) => report.associations.push(a),
                Err(e) => {
                    if backup {
                        self.restore(saved.0, saved.1);
                    }
                    return Err(e);
                }
            }
        }
        Ok(report)
    }

    fn process(&mut self, index: usize, obs: &Observation) -> Result<Association> {
        let z = obs.measurement();
        match (self.options.association, obs.id) {
            (AssociationMode::KnownIds, Some(id)) => match self.index_of_id.get(&id).copied() {
                Some(k) => {
                    let inn = self
                        .innovation(k, &z)
                        .ok_or(Error::SingularInnovation { index })?;
                    let d2 = inn.w.norm_squared();
                    if self.options.gate_known_ids && d2 > self.gate {
                        return Ok(Association::GatedOut {
                            nearest: Some(k),
                            distance_squared: d2,
                        });
                    }
                    self.fuse(k, &inn);
                    Ok(Association::Fused {
                        landmark: k,
                        distance_squared: d2,
                    })
                }
                None => self.create(index, Some(id), &z),
            },
            // Validated in `update`.
            (AssociationMode::KnownIds, None) => Err(Error::InvalidParameter {
                name: format!("observation {index} id"),
                reason: "known-id association needs an id".into(),
            }),
            (AssociationMode::NearestNeighbour, _) => {
                let mut best: Option<(usize, Innovation, f64)> = None;
                for k in 0..self.ids.len() {
                    if let Some(inn) = self.innovation(k, &z) {
                        let d2 = inn.w.norm_squared();
                        if best.as_ref().is_none_or(|b| d2 < b.2) {
                            best = Some((k, inn, d2));
                        }
                    }
                }
                match best {
                    Some((k, inn, d2)) if d2 <= self.gate => {
                        self.fuse(k, &inn);
                        Ok(Association::Fused {
                            landmark: k,
                            distance_squared: d2,
                        })
                    }
                    _ => {
                        let (nearest, d2) =
                            best.map_or((None, f64::INFINITY), |b| (Some(b.0), b.2));
                        if self.options.create_landmarks && d2 > self.new_landmark_gate {
                            self.create(index, None, &z)
                        } else {
                            Ok(Association::GatedOut {
                                nearest,
                                distance_squared: d2,
                            })
                        }
                    }
                }
            }
        }
    }

    /// Innovation, Jacobians and factored $S$ of measurement `z` against landmark `k`, from
    /// the four 2–3 wide blocks of $P$ that $H$ touches: $O(1)$. `None` if $S$ is not
    /// positive definite or anything is not finite.
    fn innovation(&self, k: usize, z: &Vector2<f64>) -> Option<Innovation> {
        let a = POSE + 2 * k;
        let pose = self.pose();
        let lm = Point2::new(self.mean[a], self.mean[a + 1]);
        let predicted = self.sensor.observe(&pose, &lm);
        let hr = self.sensor.jacobian_pose(&pose, &lm);
        let hl = self.sensor.jacobian_landmark(&pose, &lm);
        let prr = self.cov.fixed_view::<3, 3>(0, 0);
        let prl = self.cov.fixed_view::<3, 2>(0, a);
        let pll = self.cov.fixed_view::<2, 2>(a, a);
        let cross = hr * prl * hl.transpose();
        let s = hr * prr * hr.transpose()
            + cross
            + cross.transpose()
            + hl * pll * hl.transpose()
            + self.sensor.noise();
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

    /// The Kalman update for one measurement of landmark `k`: $O(n)$ for $B = PH^\top$, $O(n^2)$
    /// for the rank-2 downdate of $P$. Cannot fail.
    fn fuse(&mut self, k: usize, inn: &Innovation) {
        let n = self.n;
        let a = POSE + 2 * k;
        debug_assert!(inn.nu.iter().all(|v| v.is_finite()));
        // B = P[:, r] Hrᵀ + P[:, l] Hlᵀ, then L = B C⁻ᵀ, both column by column.
        let (c00, c10, c11) = (inn.c.m11, inn.c.m21, inn.c.m22);
        let (l0, l1) = (&mut self.l0[..n], &mut self.l1[..n]);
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
            let col = &data[c * cap..c * cap + n];
            for ((b0, b1), p) in l0.iter_mut().zip(l1.iter_mut()).zip(col) {
                *b0 += h0 * p;
                *b1 += h1 * p;
            }
        }
        for (b0, b1) in l0.iter_mut().zip(l1.iter_mut()) {
            *b0 /= c00;
            *b1 = (*b1 - *b0 * c10) / c11;
        }
        // x += L C⁻¹ ν.
        let (w0, w1) = (inn.w.x, inn.w.y);
        for ((x, p), q) in self.mean.as_mut_slice()[..n].iter_mut().zip(&*l0).zip(&*l1) {
            *x += p * w0 + q * w1;
        }
        self.mean[2] = wrap_angle(self.mean[2]);
        // P -= L Lᵀ; entry (i, j) uses the same products and sum order as (j, i).
        let data = self.cov.as_mut_slice();
        for j in 0..n {
            let (pj, qj) = (l0[j], l1[j]);
            let col = &mut data[j * cap..j * cap + n];
            for ((x, p), q) in col.iter_mut().zip(&*l0).zip(&*l1) {
                *x -= p * pj + q * qj;
            }
        }
    }

    /// Appends the landmark that measurement `z` implies, with the inverse-observation
    /// cross-covariances. Checks everything before it mutates.
    fn create(&mut self, index: usize, id: Option<usize>, z: &Vector2<f64>) -> Result<Association> {
        let pose = self.pose();
        let lm = self.sensor.landmark_from(&pose, z);
        let jx = self.sensor.inverse_jacobian_pose(&pose, z);
        let jz = self.sensor.inverse_jacobian_measurement(&pose, z);
        let pll = jx * self.pose_covariance() * jx.transpose()
            + jz * self.sensor.noise() * jz.transpose();
        let pll = (pll + pll.transpose()) * 0.5;
        if !(lm
            .coords
            .iter()
            .chain(jx.iter())
            .chain(pll.iter())
            .all(|v| v.is_finite()))
        {
            return Err(Error::SingularInnovation { index });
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
        Ok(Association::Created {
            landmark: self.append(id, lm),
        })
    }

    /// Records a landmark whose covariance rows are already written at `n..n + 2`.
    fn append(&mut self, id: Option<usize>, position: Point2<f64>) -> usize {
        let n = self.n;
        self.mean[n] = position.x;
        self.mean[n + 1] = position.y;
        self.n = n + 2;
        let k = self.ids.len();
        self.ids.push(id);
        if let Some(id) = id {
            self.index_of_id.insert(id, k);
        }
        k
    }

    /// Makes room for a state of length `len` (capacity doubles).
    fn reserve(&mut self, len: usize) {
        if len <= self.cap {
            return;
        }
        let cap = len.max(2 * self.cap);
        self.mean.resize_vertically_mut(cap, 0.0);
        self.cov.resize_mut(cap, cap, 0.0);
        self.l0.resize(cap, 0.0);
        self.l1.resize(cap, 0.0);
        self.cap = cap;
    }

    fn save(&mut self) {
        let n = self.n;
        self.backup_mean.clear();
        self.backup_mean
            .extend_from_slice(&self.mean.as_slice()[..n]);
        self.backup_cov.clear();
        let data = self.cov.as_slice();
        for j in 0..n {
            self.backup_cov
                .extend_from_slice(&data[j * self.cap..j * self.cap + n]);
        }
    }

    fn restore(&mut self, n: usize, landmarks: usize) {
        self.mean.as_mut_slice()[..n].copy_from_slice(&self.backup_mean);
        let cap = self.cap;
        let data = self.cov.as_mut_slice();
        for (j, col) in self.backup_cov.chunks_exact(n).enumerate() {
            data[j * cap..j * cap + n].copy_from_slice(col);
        }
        self.n = n;
        for id in self.ids.drain(landmarks..).flatten() {
            self.index_of_id.remove(&id);
        }
    }
}

#[cfg(test)]
mod tests;

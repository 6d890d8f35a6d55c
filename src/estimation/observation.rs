//! Observation models: what a robot's sensor reports about a landmark, and the inverse.

use nalgebra::{Matrix2, Matrix2x3, Point2, Vector2, Vector3};
use rand::Rng;

use super::checks::positive_definite2;
use super::noise::{sample_with_sqrt, sqrt_psd2};
use crate::angle::wrap_angle;
use crate::error::{Error, Result, ensure_finite};

/// One range-bearing measurement of a landmark.
///
/// `range` is the distance from the robot's position to the landmark in metres; `bearing` is
/// the direction to the landmark relative to the robot's heading, in radians, counter-clockwise
/// positive, wrapped to $(-\pi, \pi]$ (a bearing outside that interval is accepted and treated
/// modulo $2\pi$). `id` is the landmark's identity when the sensor knows it (used by
/// [`AssociationMode::KnownIds`](super::AssociationMode::KnownIds), ignored by nearest-neighbour
/// association). With an [`ObservationModel`] other than [`RangeBearing`] the two fields
/// carry that model's two measurement components, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Observation {
    /// Distance to the landmark, metres, $\ge 0$.
    pub range: f64,
    /// Direction to the landmark relative to the heading, radians, in $(-\pi, \pi]$.
    pub bearing: f64,
    /// The landmark's identity, if known.
    pub id: Option<usize>,
}

impl Observation {
    /// An observation with a known landmark id.
    pub fn new(range: f64, bearing: f64, id: usize) -> Self {
        Self {
            range,
            bearing,
            id: Some(id),
        }
    }

    /// An observation without an id, to be associated by the filter.
    pub fn anonymous(range: f64, bearing: f64) -> Self {
        Self {
            range,
            bearing,
            id: None,
        }
    }

    /// An observation from a measurement vector $z = (r, \varphi)$.
    pub fn from_measurement(z: &Vector2<f64>, id: Option<usize>) -> Self {
        Self {
            range: z.x,
            bearing: z.y,
            id,
        }
    }

    /// The measurement vector $z = (r, \varphi)$.
    pub fn measurement(&self) -> Vector2<f64> {
        Vector2::new(self.range, self.bearing)
    }
}

/// A sensor that measures a 2-D vector $z = h(x, l)$ of a point landmark $l$ from a pose
/// $x = (x, y, \theta)$, with additive Gaussian noise of covariance $R$, and that can be
/// inverted, $l = g(x, z)$, to initialise a landmark from its first measurement.
///
/// The filter uses $H_x = \partial h/\partial x$ (2×3) and $H_l = \partial h/\partial l$ (2×2)
/// in updates and $J_x = \partial g/\partial x$ (2×3), $J_z = \partial g/\partial z$ (2×2) to
/// augment the map.
pub trait ObservationModel {
    /// The noise-free measurement of `landmark` from `pose`.
    fn observe(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Vector2<f64>;

    /// $H_x = \partial h / \partial x$.
    fn jacobian_pose(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2x3<f64>;

    /// $H_l = \partial h / \partial l$.
    fn jacobian_landmark(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2<f64>;

    /// $R$, the measurement noise covariance (the nominal one; see
    /// [`noise_at`](Self::noise_at)).
    fn noise(&self) -> Matrix2<f64>;

    /// The noise covariance $R(\hat z)$ of a measurement whose noise-free value is `predicted`:
    /// what the filter puts in $S = HPH^\top + R(\hat z)$ (and, with the measured value, in a new
    /// landmark's covariance). The default is the constant [`noise`](Self::noise); models whose
    /// noise grows with range override it. Evaluated at the prediction, not the measurement, so
    /// that a long reading does not down-weight itself.
    fn noise_at(&self, predicted: &Vector2<f64>) -> Matrix2<f64> {
        let _ = predicted;
        self.noise()
    }

    /// The landmark position that `pose` and measurement `z` imply, $l = g(x, z)$.
    fn landmark_from(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Point2<f64>;

    /// $J_x = \partial g / \partial x$.
    fn inverse_jacobian_pose(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2x3<f64>;

    /// $J_z = \partial g / \partial z$.
    fn inverse_jacobian_measurement(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2<f64>;

    /// The innovation $z - \hat z$. The default is plain subtraction; models with angular
    /// components wrap them.
    fn residual(&self, z: &Vector2<f64>, predicted: &Vector2<f64>) -> Vector2<f64> {
        z - predicted
    }

    /// Checks measurement `z` (observation `index` of a batch) before the filter uses it.
    /// The default accepts any finite vector.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite component (and whatever a model adds).
    fn validate_measurement(&self, z: &Vector2<f64>, index: usize) -> Result<()> {
        // Messages are only formatted for a bad value: this runs for every observation.
        if !z.x.is_finite() {
            ensure_finite(format!("observation {index} component 0"), z.x)?;
        }
        if !z.y.is_finite() {
            ensure_finite(format!("observation {index} component 1"), z.y)?;
        }
        Ok(())
    }

    /// Whether the sensor can see `landmark` from `pose`. The default sees everything.
    fn in_view(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> bool {
        let _ = (pose, landmark);
        true
    }
}

/// A range-bearing sensor with a maximum range and a field of view centred on the heading.
///
/// With $\Delta = l - (x, y)$ and $q = |\Delta|^2$:
/// $$h(x, l) = \begin{pmatrix} \sqrt q \\\\ \operatorname{wrap}(\operatorname{atan2}(\Delta_y, \Delta_x) - \theta) \end{pmatrix},\quad
/// H_l = \begin{pmatrix} \Delta_x/\sqrt q & \Delta_y/\sqrt q \\\\ -\Delta_y/q & \Delta_x/q \end{pmatrix},\quad
/// H_x = \begin{pmatrix} -H_l & \begin{matrix} 0 \\\\ -1 \end{matrix} \end{pmatrix},$$
/// and the inverse, with $\alpha = \theta + \varphi$,
/// $g(x, z) = (x + r\cos\alpha,\ y + r\sin\alpha)$.
///
/// Two refinements for real sensors, both off by default:
/// - a **mounting offset** ([`with_mount`](Self::with_mount)): the sensor sits at $d$ in the body
///   frame and looks along $\theta + \psi$, so ranges and bearings are taken from
///   $s = (x, y) + R(\theta)\thinspace d$ with $\Delta = l - s$ and
///   $\varphi = \operatorname{atan2}(\Delta_y, \Delta_x) - \theta - \psi$; the heading column of
///   $H_x$ gains $H_l\thinspace \partial\Delta/\partial\theta$ and the inverse starts from $s$;
/// - **range-proportional noise** ([`with_range_proportional_noise`](Self::with_range_proportional_noise)):
///   $R(\hat z) = R_0 + \operatorname{diag}(k^2 \hat r^2, 0)$, i.e.
///   $\sigma_r^2(\hat r) = \sigma_{r,0}^2 + (k\hat r)^2$, for cameras whose range comes from the
///   apparent size of a target.
///
/// The Jacobians are undefined at $q = 0$ (landmark at the robot): there they are not finite,
/// and [`EkfSlam::update`](super::EkfSlam::update) reports the observation as singular.
///
/// ```
/// use coverage_control::estimation::{ObservationModel, RangeBearing};
/// use nalgebra::{Matrix2, Point2, Vector3};
/// use std::f64::consts::FRAC_PI_2;
///
/// let sensor = RangeBearing::new(Matrix2::from_diagonal_element(1e-4), 5.0, FRAC_PI_2 * 2.0)?;
/// let pose = Vector3::new(1.0, 1.0, FRAC_PI_2);
/// let z = sensor.observe(&pose, &Point2::new(0.0, 2.0));
/// assert!((z.x - 2f64.sqrt()).abs() < 1e-12 && (z.y - FRAC_PI_2 / 2.0).abs() < 1e-12);
/// assert!(sensor.in_view(&pose, &Point2::new(0.0, 2.0)));
/// assert!(!sensor.in_view(&pose, &Point2::new(1.0, -1.0))); // behind
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::RangeBearingData",
        into = "serde_repr::RangeBearingData"
    )
)]
pub struct RangeBearing {
    noise: Matrix2<f64>,
    noise_sqrt: Matrix2<f64>,
    max_range: f64,
    field_of_view: f64,
    /// Sensor position in the body frame, metres.
    mount: Vector2<f64>,
    /// Sensor yaw relative to the heading, radians.
    mount_yaw: f64,
    /// $k$ in $\sigma_r^2 = \sigma_{r,0}^2 + (k r)^2$.
    range_slope: f64,
}

impl RangeBearing {
    /// A sensor with noise covariance `noise` on $(r, \varphi)$ (symmetric positive definite;
    /// m², rad²), maximum range `max_range` (metres, $> 0$, may be `f64::INFINITY`) and a field of
    /// view `field_of_view` (radians, in $(0, 2\pi]$, centred on the heading).
    ///
    /// # Errors
    /// [`Error::NotPositiveDefinite`], [`Error::NonFinite`], [`Error::NonPositive`] or
    /// [`Error::InvalidParameter`] for a bad argument.
    pub fn new(noise: Matrix2<f64>, max_range: f64, field_of_view: f64) -> Result<Self> {
        let noise = positive_definite2("range-bearing noise", &noise)?;
        if max_range.is_nan() || max_range <= 0.0 {
            return Err(Error::NonPositive {
                what: "maximum range".into(),
                value: max_range,
            });
        }
        ensure_finite("field of view", field_of_view)?;
        if field_of_view <= 0.0 || field_of_view > std::f64::consts::TAU {
            return Err(Error::InvalidParameter {
                name: "field of view".into(),
                reason: format!("must lie in (0, 2π], got {field_of_view}"),
            });
        }
        Ok(Self {
            noise,
            noise_sqrt: sqrt_psd2(&noise),
            max_range,
            field_of_view,
            mount: Vector2::zeros(),
            mount_yaw: 0.0,
            range_slope: 0.0,
        })
    }

    /// The same sensor mounted at `offset` (body frame, metres: forward, left) and turned by
    /// `yaw` (radians) from the heading.
    ///
    /// ```
    /// use coverage_control::estimation::{ObservationModel, RangeBearing};
    /// use nalgebra::{Matrix2, Point2, Vector2, Vector3};
    ///
    /// // A camera 10 cm ahead of the centre sees a landmark 1 m ahead of the centre at 0.9 m.
    /// let camera = RangeBearing::new(Matrix2::from_diagonal_element(1e-4), 5.0, 1.0)?
    ///     .with_mount(Vector2::new(0.1, 0.0), 0.0)?;
    /// let z = camera.observe(&Vector3::zeros(), &Point2::new(1.0, 0.0));
    /// assert!((z.x - 0.9).abs() < 1e-12 && z.y.abs() < 1e-12);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite offset or yaw.
    pub fn with_mount(mut self, offset: Vector2<f64>, yaw: f64) -> Result<Self> {
        ensure_finite("sensor mount x", offset.x)?;
        ensure_finite("sensor mount y", offset.y)?;
        ensure_finite("sensor mount yaw", yaw)?;
        self.mount = offset;
        self.mount_yaw = wrap_angle(yaw);
        Ok(self)
    }

    /// The same sensor with range noise that grows with range:
    /// $\sigma_r^2(r) = R_{0,rr} + (k r)^2$ for `slope` $k \ge 0$ (dimensionless).
    ///
    /// ```
    /// use coverage_control::estimation::{ObservationModel, RangeBearing};
    /// use nalgebra::{Matrix2, Vector2};
    ///
    /// let camera = RangeBearing::new(Matrix2::from_diagonal(&Vector2::new(0.02f64.powi(2), 1e-4)), 8.0, 1.0)?
    ///     .with_range_proportional_noise(0.03)?;
    /// let r6 = camera.noise_at(&Vector2::new(6.0, 0.0));
    /// assert!((r6.m11 - (0.02f64.powi(2) + 0.18f64.powi(2))).abs() < 1e-15);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Negative`] or [`Error::NonFinite`] for a bad slope.
    pub fn with_range_proportional_noise(mut self, slope: f64) -> Result<Self> {
        ensure_finite("range noise slope", slope)?;
        if slope < 0.0 {
            return Err(Error::Negative {
                what: "range noise slope".into(),
                value: slope,
            });
        }
        self.range_slope = slope;
        Ok(self)
    }

    /// The sensor's mounting offset (body frame) and yaw.
    pub fn mount(&self) -> (Vector2<f64>, f64) {
        (self.mount, self.mount_yaw)
    }

    /// $k$ of the range-proportional noise (0 when off).
    pub fn range_noise_slope(&self) -> f64 {
        self.range_slope
    }

    /// The sensor's position for a robot pose, $s = (x, y) + R(\theta)\thinspace d$, and
    /// $\partial s/\partial\theta$.
    fn sensor_position(&self, pose: &Vector3<f64>) -> (Point2<f64>, Vector2<f64>) {
        if self.mount == Vector2::zeros() {
            return (Point2::new(pose.x, pose.y), Vector2::zeros());
        }
        let (sin, cos) = pose.z.sin_cos();
        let d = self.mount;
        let ds = Vector2::new(-d.x * sin - d.y * cos, d.x * cos - d.y * sin);
        (
            Point2::new(
                pose.x + d.x * cos - d.y * sin,
                pose.y + d.x * sin + d.y * cos,
            ),
            ds,
        )
    }

    /// The maximum range, metres.
    pub fn max_range(&self) -> f64 {
        self.max_range
    }

    /// The full field of view, radians.
    pub fn field_of_view(&self) -> f64 {
        self.field_of_view
    }

    /// The measurement noise covariance $R$.
    pub fn noise(&self) -> Matrix2<f64> {
        self.noise
    }

    /// A noisy measurement $h(x, l) + n$, $n \sim \mathcal N(0, R)$, bearing wrapped, range
    /// clamped at 0 (a landmark closer than the range noise can otherwise draw a negative
    /// range, which no sensor reports): what a simulator reports for a landmark in view.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        pose: &Vector3<f64>,
        landmark: &Point2<f64>,
        rng: &mut R,
    ) -> Vector2<f64> {
        let clean = self.observe(pose, landmark);
        let noise = if self.range_slope == 0.0 {
            sample_with_sqrt(&self.noise_sqrt, rng)
        } else {
            sample_with_sqrt(&sqrt_psd2(&self.noise_at(&clean)), rng)
        };
        let z = clean + noise;
        Vector2::new(z.x.max(0.0), wrap_angle(z.y))
    }
}

impl ObservationModel for RangeBearing {
    fn observe(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Vector2<f64> {
        let (s, _) = self.sensor_position(pose);
        let dx = landmark.x - s.x;
        let dy = landmark.y - s.y;
        // √(dx² + dy²) where the squares can neither overflow nor underflow; `hypot`
        // (several times slower) beyond.
        let big = dx.abs().max(dy.abs());
        let range = if (1e-150..1e150).contains(&big) {
            (dx * dx + dy * dy).sqrt()
        } else {
            dx.hypot(dy)
        };
        Vector2::new(range, wrap_angle(dy.atan2(dx) - pose.z - self.mount_yaw))
    }

    fn jacobian_pose(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2x3<f64> {
        let hl = self.jacobian_landmark(pose, landmark);
        let (_, ds) = self.sensor_position(pose);
        // Δ = l − s(θ): ∂Δ/∂θ = −∂s/∂θ.
        let turn = hl * -ds;
        Matrix2x3::new(-hl.m11, -hl.m12, turn.x, -hl.m21, -hl.m22, turn.y - 1.0)
    }

    fn jacobian_landmark(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2<f64> {
        let (s, _) = self.sensor_position(pose);
        let dx = landmark.x - s.x;
        let dy = landmark.y - s.y;
        let q = dx * dx + dy * dy;
        let r = q.sqrt();
        Matrix2::new(dx / r, dy / r, -dy / q, dx / q)
    }

    fn noise(&self) -> Matrix2<f64> {
        self.noise
    }

    fn noise_at(&self, predicted: &Vector2<f64>) -> Matrix2<f64> {
        let mut r = self.noise;
        if self.range_slope > 0.0 {
            r.m11 += (self.range_slope * predicted.x).powi(2);
        }
        r
    }

    fn landmark_from(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Point2<f64> {
        let (s, _) = self.sensor_position(pose);
        let (sin, cos) = (pose.z + self.mount_yaw + z.y).sin_cos();
        Point2::new(s.x + z.x * cos, s.y + z.x * sin)
    }

    fn inverse_jacobian_pose(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2x3<f64> {
        let (_, ds) = self.sensor_position(pose);
        let (sin, cos) = (pose.z + self.mount_yaw + z.y).sin_cos();
        Matrix2x3::new(1.0, 0.0, ds.x - z.x * sin, 0.0, 1.0, ds.y + z.x * cos)
    }

    fn inverse_jacobian_measurement(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2<f64> {
        let (sin, cos) = (pose.z + self.mount_yaw + z.y).sin_cos();
        Matrix2::new(cos, -z.x * sin, sin, z.x * cos)
    }

    fn residual(&self, z: &Vector2<f64>, predicted: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(z.x - predicted.x, wrap_angle(z.y - predicted.y))
    }

    /// Range and bearing must be finite and the range not negative.
    fn validate_measurement(&self, z: &Vector2<f64>, index: usize) -> Result<()> {
        if !z.x.is_finite() {
            ensure_finite(format!("observation {index} range"), z.x)?;
        }
        if !z.y.is_finite() {
            ensure_finite(format!("observation {index} bearing"), z.y)?;
        }
        if z.x < 0.0 {
            return Err(Error::Negative {
                what: format!("observation {index} range"),
                value: z.x,
            });
        }
        Ok(())
    }

    fn in_view(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> bool {
        let z = self.observe(pose, landmark);
        z.x <= self.max_range && z.y.abs() <= 0.5 * self.field_of_view
    }
}

/// The plain form a [`RangeBearing`] is written in, read back through its validating
/// constructors.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::{Matrix2, Vector2};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RangeBearingData {
        noise: Matrix2<f64>,
        #[serde(with = "crate::serde_float")]
        max_range: f64,
        field_of_view: f64,
        mount: Vector2<f64>,
        mount_yaw: f64,
        range_noise_slope: f64,
    }

    impl From<super::RangeBearing> for RangeBearingData {
        fn from(s: super::RangeBearing) -> Self {
            Self {
                noise: s.noise,
                max_range: s.max_range,
                field_of_view: s.field_of_view,
                mount: s.mount,
                mount_yaw: s.mount_yaw,
                range_noise_slope: s.range_slope,
            }
        }
    }

    impl TryFrom<RangeBearingData> for super::RangeBearing {
        type Error = crate::Error;

        fn try_from(s: RangeBearingData) -> crate::Result<Self> {
            Self::new(s.noise, s.max_range, s.field_of_view)?
                .with_mount(s.mount, s.mount_yaw)?
                .with_range_proportional_noise(s.range_noise_slope)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimation::test_support::{fd_jacobian, measurement_difference};
    use nalgebra::Vector2 as V2;

    fn sensor() -> RangeBearing {
        RangeBearing::new(Matrix2::new(0.01, 0.0, 0.0, 0.001), 10.0, 2.0).unwrap()
    }

    /// The plain sensor and one mounted off-centre and turned, with range-proportional noise.
    fn sensors() -> [RangeBearing; 2] {
        [
            sensor(),
            sensor()
                .with_mount(V2::new(0.12, -0.05), 0.2)
                .unwrap()
                .with_range_proportional_noise(0.03)
                .unwrap(),
        ]
    }

    const CASES: [([f64; 3], [f64; 2]); 4] = [
        ([0.0, 0.0, 0.0], [3.0, 1.0]),
        ([1.0, -2.0, 2.5], [-1.5, 0.7]),
        ([-3.0, 4.0, -1.0], [-3.2, 1.1]),
        ([0.5, 0.5, 3.0], [-2.0, 0.6]),
    ];

    /// The range is the Euclidean distance to rounding, and stays finite where the squares
    /// of the offsets would overflow.
    #[test]
    fn range_is_the_distance_at_every_scale() {
        let s = sensor();
        for scale in [1e-200, 1e-3, 1.0, 1e3, 1e149, 1e151, 1e300] {
            let landmark = Point2::new(3.0 * scale, -4.0 * scale);
            let z = s.observe(&Vector3::zeros(), &landmark);
            let want = (3.0 * scale).hypot(4.0 * scale);
            assert!(z.x.is_finite(), "{scale}");
            assert!(
                (z.x - want).abs() <= 2.0 * f64::EPSILON * want,
                "{scale}: {}",
                z.x
            );
        }
    }

    #[test]
    fn observation_jacobians_match_central_differences() {
        for (s, (p, l)) in sensors()
            .into_iter()
            .flat_map(|s| CASES.map(|c| (s.clone(), c)))
        {
            let pose = Vector3::from(p);
            let lm = V2::from(l);
            let hx = s.jacobian_pose(&pose, &Point2::from(lm));
            let fd = fd_jacobian::<3, 2>(
                &pose,
                |x| s.observe(x, &Point2::from(lm)),
                measurement_difference,
            );
            assert!((hx - fd).amax() < 1e-8, "{hx}{fd}");
            let hl = s.jacobian_landmark(&pose, &Point2::from(lm));
            let fd = fd_jacobian::<2, 2>(
                &lm,
                |l| s.observe(&pose, &Point2::from(*l)),
                measurement_difference,
            );
            assert!((hl - fd).amax() < 1e-8, "{hl}{fd}");
        }
    }

    #[test]
    fn inverse_is_an_inverse_and_its_jacobians_match() {
        for (s, (p, l)) in sensors()
            .into_iter()
            .flat_map(|s| CASES.map(|c| (s.clone(), c)))
        {
            let pose = Vector3::from(p);
            let lm = Point2::from(l);
            let z = s.observe(&pose, &lm);
            assert!((s.landmark_from(&pose, &z) - lm).norm() < 1e-12);
            let jx = s.inverse_jacobian_pose(&pose, &z);
            let fd = fd_jacobian::<3, 2>(&pose, |x| s.landmark_from(x, &z).coords, |a, b| a - b);
            assert!((jx - fd).amax() < 1e-8, "{jx}{fd}");
            let jz = s.inverse_jacobian_measurement(&pose, &z);
            let fd = fd_jacobian::<2, 2>(&z, |m| s.landmark_from(&pose, m).coords, |a, b| a - b);
            assert!((jz - fd).amax() < 1e-8, "{jz}{fd}");
        }
    }

    #[test]
    fn mount_moves_the_sensor_and_noise_grows_with_range() {
        let s = sensor().with_mount(V2::new(0.1, 0.2), 0.3).unwrap();
        let pose = Vector3::new(1.0, 2.0, 0.5);
        let (sin, cos) = 0.5f64.sin_cos();
        let at = Point2::new(1.0 + 0.1 * cos - 0.2 * sin, 2.0 + 0.1 * sin + 0.2 * cos);
        // A landmark 2 m along the sensor's own axis.
        let (ys, yc) = 0.8f64.sin_cos();
        let lm = Point2::new(at.x + 2.0 * yc, at.y + 2.0 * ys);
        let z = s.observe(&pose, &lm);
        assert!((z - V2::new(2.0, 0.0)).norm() < 1e-12, "{z}");
        assert_eq!(s.mount(), (V2::new(0.1, 0.2), 0.3));
        assert!(sensor().with_mount(V2::new(f64::NAN, 0.0), 0.0).is_err());
        let k = sensor().with_range_proportional_noise(0.05).unwrap();
        assert_eq!(k.noise_at(&V2::new(0.0, 0.0)), sensor().noise());
        assert!((k.noise_at(&V2::new(4.0, 0.1)).m11 - (0.01 + 0.04)).abs() < 1e-15);
        assert_eq!(k.noise_at(&V2::new(4.0, 0.1)).m22, 0.001);
        assert!(sensor().with_range_proportional_noise(-0.1).is_err());
        // Samples follow the noise of their own range.
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(5);
        let far = Point2::new(8.0, 0.0);
        let n = 20_000;
        let var = (0..n)
            .map(|_| (k.sample(&Vector3::zeros(), &far, &mut rng).x - 8.0).powi(2))
            .sum::<f64>()
            / f64::from(n);
        let expect = 0.01 + (0.05f64 * 8.0).powi(2);
        assert!((var / expect - 1.0).abs() < 0.05, "{var} vs {expect}");
    }

    #[test]
    fn bearing_wraps_and_view_limits() {
        let s = sensor();
        let pose = Vector3::new(0.0, 0.0, 3.0);
        // Landmark just below the negative x axis: atan2 ≈ -π, minus heading 3 wraps to ≈ 0.14.
        let z = s.observe(&pose, &Point2::new(-5.0, -0.01));
        assert!(z.y > -std::f64::consts::PI && z.y <= std::f64::consts::PI);
        assert!((z.y - wrap_angle(-std::f64::consts::PI + 0.002 - 3.0)).abs() < 1e-3);
        let nu = s.residual(&V2::new(1.0, 3.1), &V2::new(1.0, -3.1));
        assert!((nu.y - (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!(s.in_view(&pose, &Point2::new(-5.0, -0.01)));
        assert!(!s.in_view(&pose, &Point2::new(-11.0, 0.0)));
        assert!(!s.in_view(&pose, &Point2::new(5.0, 0.0)));
        assert!(RangeBearing::new(Matrix2::zeros(), 1.0, 1.0).is_err());
        assert!(RangeBearing::new(Matrix2::identity(), 0.0, 1.0).is_err());
        assert!(RangeBearing::new(Matrix2::identity(), 1.0, 7.0).is_err());
        assert!(RangeBearing::new(Matrix2::identity(), f64::INFINITY, 1.0).is_ok());
        assert!(s.validate_measurement(&V2::new(f64::NAN, 0.0), 0).is_err());
        assert!(
            s.validate_measurement(&V2::new(1.0, f64::INFINITY), 0)
                .is_err()
        );
        assert!(s.validate_measurement(&V2::new(-1.0, 0.0), 0).is_err());
        assert!(s.validate_measurement(&V2::new(0.0, 4.0), 0).is_ok());
    }
}

//! Motion models: how a robot's pose moves under a control over one time step.

use nalgebra::{Matrix2, Matrix3, Matrix3x2, Vector2, Vector3};
use rand::Rng;

use super::checks::positive_semidefinite2;
use super::noise::{sample_with_sqrt, sqrt_psd2};
use crate::angle::wrap_angle;
use crate::error::Result;

/// A discrete-time motion model for a planar pose $x = (x, y, \theta)$ driven by a
/// two-dimensional control $u$ held over a step $\Delta t$.
///
/// The filter linearises $x' = f(x, u, \Delta t)$ with $F = \partial f/\partial x$ and
/// $G = \partial f/\partial u$, and treats the control as noisy with covariance $Q$, so the
/// process noise on the pose is $G Q G^\top$. Implementations must return a heading wrapped to
/// $(-\pi, \pi]$ and, for finite input, finite values.
pub trait MotionModel {
    /// The pose after applying `control` for `dt` seconds from `pose` (noise-free).
    fn propagate(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Vector3<f64>;

    /// $F = \partial f / \partial x$ at `(pose, control, dt)`.
    fn jacobian_state(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Matrix3<f64>;

    /// $G = \partial f / \partial u$ at `(pose, control, dt)`.
    fn jacobian_control(
        &self,
        pose: &Vector3<f64>,
        control: &Vector2<f64>,
        dt: f64,
    ) -> Matrix3x2<f64>;

    /// $Q$, the nominal covariance of the error in the control actually applied over one step
    /// (see [`control_noise_at`](Self::control_noise_at)).
    fn control_noise(&self) -> Matrix2<f64>;

    /// $Q(u, \Delta t)$, the covariance of the control error for control `control` held `dt`
    /// seconds. The default is the constant [`control_noise`](Self::control_noise); models
    /// whose noise scales with speed or with time override it.
    fn control_noise_at(&self, control: &Vector2<f64>, dt: f64) -> Matrix2<f64> {
        let _ = (control, dt);
        self.control_noise()
    }

    /// The process noise on the pose, $G\thinspace Q(u, \Delta t)\thinspace G^\top$.
    fn process_noise(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Matrix3<f64> {
        let g = self.jacobian_control(pose, control, dt);
        g * self.control_noise_at(control, dt) * g.transpose()
    }
}

/// How [`Unicycle`] integrates one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum UnicycleMode {
    /// The exact circular arc for constant $(v, \omega)$ (the default), written in half-angle
    /// form so that it stays accurate as $\omega \to 0$.
    #[default]
    ExactArc,
    /// The forward-Euler step $x' = x + v\thinspace \Delta t \cos\theta$, $y' = y + v\thinspace \Delta t \sin\theta$,
    /// $\theta' = \theta + \omega\thinspace \Delta t$.
    Euler,
}

/// What the control-noise matrices of a [`Unicycle`] mean.
///
/// With base matrix $Q_0$ and speed gains $A = \begin{pmatrix}a_{vv} & a_{v\omega}\\\\ a_{\omega v} & a_{\omega\omega}\end{pmatrix}$,
/// the control error of one step has covariance
/// $$Q(u) = Q_0 + \operatorname{diag}\big(a_{vv} v^2 + a_{v\omega}\omega^2,\ a_{\omega v} v^2 + a_{\omega\omega}\omega^2\big)$$
/// ([`PerStep`](Self::PerStep)), or $Q(u)/\Delta t$ ([`PerSecond`](Self::PerSecond)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NoiseTimeBase {
    /// Covariance of the control error of each step, whatever its length (units (m/s)² and
    /// (rad/s)²). Pose noise then shrinks with the step as $\Delta t^2$, so a filter's belief
    /// depends on how often it is fed: right for a simulator with a fixed step.
    #[default]
    PerStep,
    /// Power spectral density of a white control error (units (m/s)²·s and (rad/s)²·s): the
    /// step's covariance is $Q(u)/\Delta t$ and the pose noise $G Q G^\top$ grows as
    /// $\Delta t$, so $k$ steps of $\Delta t/k$ give the same uncertainty as one of $\Delta t$
    /// (to first order). Right for real logs, whose stamps are irregular.
    PerSecond,
}

/// The unicycle: control $u = (v, \omega)$, forward speed in m/s and turn rate in rad/s.
///
/// In [`UnicycleMode::ExactArc`] the robot moves along the arc of constant curvature. With
/// $s = \omega\thinspace \Delta t / 2$ the chord has length $c = v\thinspace \Delta t\thinspace \frac{\sin s}{s}$ and points
/// along the mid-arc heading $\varphi = \theta + s$:
/// $$x' = x + c\cos\varphi,\quad y' = y + c\sin\varphi,\quad \theta' = \theta + \omega\thinspace \Delta t.$$
/// This is the same point as the textbook form
/// $x' = x + \frac{v}{\omega}(\sin(\theta + \omega\Delta t) - \sin\theta)$, but that form
/// cancels catastrophically as $\omega \to 0$; here $\frac{\sin s}{s}$ is evaluated by its
/// series near $s = 0$, so the map and its Jacobians pass continuously into the straight line.
///
/// ```
/// use coverage_control::estimation::{MotionModel, Unicycle};
/// use nalgebra::{Matrix2, Vector2, Vector3};
///
/// let robot = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(0.01, 0.001)))?;
/// // A quarter turn of radius 1 m.
/// let w = std::f64::consts::FRAC_PI_2;
/// let p = robot.propagate(&Vector3::zeros(), &Vector2::new(w, w), 1.0);
/// assert!((p - Vector3::new(1.0, 1.0, w)).norm() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::UnicycleData",
        into = "serde_repr::UnicycleData"
    )
)]
pub struct Unicycle {
    control_noise: Matrix2<f64>,
    control_noise_sqrt: Matrix2<f64>,
    mode: UnicycleMode,
    /// $A$ of [`NoiseTimeBase`]: variance added per squared speed.
    speed_gains: Matrix2<f64>,
    time_base: NoiseTimeBase,
}

/// $\frac{\sin s}{s}$ and its derivative, by Taylor series near 0 where the quotient cancels.
fn sinc_and_derivative(s: f64) -> (f64, f64) {
    if s.abs() < 1e-2 {
        let s2 = s * s;
        (
            1.0 - s2 / 6.0 * (1.0 - s2 / 20.0),
            -s / 3.0 * (1.0 - s2 / 10.0 * (1.0 - s2 / 28.0)),
        )
    } else {
        let (sin, cos) = s.sin_cos();
        (sin / s, (s * cos - sin) / (s * s))
    }
}

impl Unicycle {
    /// A unicycle in [`UnicycleMode::ExactArc`] whose applied control $(v, \omega)$ has error
    /// covariance `control_noise` (symmetric positive semi-definite, units (m/s)² and
    /// (rad/s)²).
    ///
    /// # Errors
    /// [`Error::NonFinite`](crate::Error::NonFinite) or
    /// [`Error::NotPositiveDefinite`](crate::Error::NotPositiveDefinite) for a bad matrix.
    pub fn new(control_noise: Matrix2<f64>) -> Result<Self> {
        let control_noise = positive_semidefinite2("unicycle control noise", &control_noise)?;
        Ok(Self {
            control_noise,
            control_noise_sqrt: sqrt_psd2(&control_noise),
            mode: UnicycleMode::ExactArc,
            speed_gains: Matrix2::zeros(),
            time_base: NoiseTimeBase::PerStep,
        })
    }

    /// A unicycle whose control error is white noise of power spectral density
    /// `density` ((m/s)²·s, (rad/s)²·s; [`NoiseTimeBase::PerSecond`]): the uncertainty after a
    /// time does not depend on how many steps it was split into.
    ///
    /// ```
    /// use coverage_control::estimation::{MotionModel, Unicycle};
    /// use nalgebra::{Matrix2, Vector2, Vector3};
    ///
    /// let robot = Unicycle::per_second(Matrix2::from_diagonal(&Vector2::new(1e-3, 1e-3)))?;
    /// let (x, u) = (Vector3::zeros(), Vector2::new(0.5, 0.0));
    /// // Heading variance after one second: 1e-3, in one step or in ten.
    /// assert!((robot.process_noise(&x, &u, 1.0)[(2, 2)] - 1e-3).abs() < 1e-15);
    /// assert!((robot.process_noise(&x, &u, 0.1)[(2, 2)] * 10.0 - 1e-3).abs() < 1e-15);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn per_second(density: Matrix2<f64>) -> Result<Self> {
        let mut m = Self::new(density)?;
        m.time_base = NoiseTimeBase::PerSecond;
        Ok(m)
    }

    /// The same model with control noise that grows with speed: the gains $A$ of
    /// [`NoiseTimeBase`] (non-negative, row $v$ then row $\omega$; `gains[(0, 1)]` is the
    /// variance of $v$ added per unit $\omega^2$). A robot at rest then has only the base noise.
    ///
    /// # Errors
    /// [`Error::NonFinite`](crate::Error::NonFinite) or
    /// [`Error::Negative`](crate::Error::Negative) for a bad gain.
    pub fn with_speed_noise(mut self, gains: Matrix2<f64>) -> Result<Self> {
        for (k, g) in gains.iter().enumerate() {
            crate::error::ensure_finite(format!("speed noise gain {k}"), *g)?;
            if *g < 0.0 {
                return Err(crate::Error::Negative {
                    what: format!("speed noise gain {k}"),
                    value: *g,
                });
            }
        }
        self.speed_gains = gains;
        Ok(self)
    }

    /// What the noise matrices mean.
    pub fn time_base(&self) -> NoiseTimeBase {
        self.time_base
    }

    /// The speed gains $A$ (zero unless [`with_speed_noise`](Self::with_speed_noise)).
    pub fn speed_gains(&self) -> Matrix2<f64> {
        self.speed_gains
    }

    /// $Q_0 + \operatorname{diag}(A\thinspace (v^2, \omega^2))$, before the time base is applied.
    fn noise_for_speed(&self, control: &Vector2<f64>) -> Matrix2<f64> {
        let mut q = self.control_noise;
        if self.speed_gains != Matrix2::zeros() {
            let add = self.speed_gains * Vector2::new(control.x * control.x, control.y * control.y);
            q.m11 += add.x;
            q.m22 += add.y;
        }
        q
    }

    /// A draw of the control actually applied over a step of `dt` seconds, $u + n$ with
    /// $n \sim \mathcal N(0, Q(u, \Delta t))$ ([`MotionModel::control_noise_at`]): the
    /// simulator's counterpart of [`sample_control`](Self::sample_control) for any noise model.
    pub fn sample_control_over<R: Rng + ?Sized>(
        &self,
        control: &Vector2<f64>,
        dt: f64,
        rng: &mut R,
    ) -> Vector2<f64> {
        control + sample_with_sqrt(&sqrt_psd2(&self.control_noise_at(control, dt)), rng)
    }

    /// The same model integrated in `mode`.
    #[must_use]
    pub fn with_mode(mut self, mode: UnicycleMode) -> Self {
        self.mode = mode;
        self
    }

    /// The integration mode.
    pub fn mode(&self) -> UnicycleMode {
        self.mode
    }

    /// A draw of the control actually applied, $u + n$ with $n \sim \mathcal N(0, Q)$: what a
    /// simulator feeds to [`MotionModel::propagate`] for the true motion.
    pub fn sample_control<R: Rng + ?Sized>(
        &self,
        control: &Vector2<f64>,
        rng: &mut R,
    ) -> Vector2<f64> {
        control + sample_with_sqrt(&self.control_noise_sqrt, rng)
    }

    /// Chord length, mid heading and the derivatives of the chord in $(v, \omega)$.
    fn arc(&self, theta: f64, control: &Vector2<f64>, dt: f64) -> Arc {
        let (v, w) = (control.x, control.y);
        match self.mode {
            UnicycleMode::ExactArc => {
                let s = 0.5 * w * dt;
                let (sinc, dsinc) = sinc_and_derivative(s);
                Arc {
                    chord: v * dt * sinc,
                    heading: theta + s,
                    dchord_dv: dt * sinc,
                    dchord_dw: v * dt * dsinc * 0.5 * dt,
                    dheading_dw: 0.5 * dt,
                }
            }
            UnicycleMode::Euler => Arc {
                chord: v * dt,
                heading: theta,
                dchord_dv: dt,
                dchord_dw: 0.0,
                dheading_dw: 0.0,
            },
        }
    }
}

/// One step as a straight chord: length, direction, and their control derivatives.
struct Arc {
    chord: f64,
    heading: f64,
    dchord_dv: f64,
    dchord_dw: f64,
    dheading_dw: f64,
}

impl MotionModel for Unicycle {
    fn propagate(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Vector3<f64> {
        let a = self.arc(pose.z, control, dt);
        let (sin, cos) = a.heading.sin_cos();
        Vector3::new(
            pose.x + a.chord * cos,
            pose.y + a.chord * sin,
            wrap_angle(pose.z + control.y * dt),
        )
    }

    fn jacobian_state(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Matrix3<f64> {
        let a = self.arc(pose.z, control, dt);
        let (sin, cos) = a.heading.sin_cos();
        Matrix3::new(
            1.0,
            0.0,
            -a.chord * sin,
            0.0,
            1.0,
            a.chord * cos,
            0.0,
            0.0,
            1.0,
        )
    }

    fn jacobian_control(
        &self,
        pose: &Vector3<f64>,
        control: &Vector2<f64>,
        dt: f64,
    ) -> Matrix3x2<f64> {
        let a = self.arc(pose.z, control, dt);
        let (sin, cos) = a.heading.sin_cos();
        Matrix3x2::new(
            a.dchord_dv * cos,
            a.dchord_dw * cos - a.chord * sin * a.dheading_dw,
            a.dchord_dv * sin,
            a.dchord_dw * sin + a.chord * cos * a.dheading_dw,
            0.0,
            dt,
        )
    }

    fn control_noise(&self) -> Matrix2<f64> {
        self.control_noise
    }

    fn control_noise_at(&self, control: &Vector2<f64>, dt: f64) -> Matrix2<f64> {
        let q = self.noise_for_speed(control);
        match self.time_base {
            NoiseTimeBase::PerStep => q,
            NoiseTimeBase::PerSecond => q / dt,
        }
    }

    fn process_noise(&self, pose: &Vector3<f64>, control: &Vector2<f64>, dt: f64) -> Matrix3<f64> {
        let g = self.jacobian_control(pose, control, dt);
        match self.time_base {
            NoiseTimeBase::PerStep => g * self.noise_for_speed(control) * g.transpose(),
            // G is O(Δt): divide the product, not Q, so a tiny step cannot overflow.
            NoiseTimeBase::PerSecond => g * self.noise_for_speed(control) * g.transpose() / dt,
        }
    }
}

/// The plain form a [`Unicycle`] is written in, read back through its validating
/// constructors.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Matrix2;

    use super::{NoiseTimeBase, UnicycleMode};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct UnicycleData {
        control_noise: Matrix2<f64>,
        mode: UnicycleMode,
        speed_gains: Matrix2<f64>,
        time_base: NoiseTimeBase,
    }

    impl From<super::Unicycle> for UnicycleData {
        fn from(u: super::Unicycle) -> Self {
            Self {
                control_noise: u.control_noise,
                mode: u.mode,
                speed_gains: u.speed_gains,
                time_base: u.time_base,
            }
        }
    }

    impl TryFrom<UnicycleData> for super::Unicycle {
        type Error = crate::Error;

        fn try_from(u: UnicycleData) -> crate::Result<Self> {
            let base = match u.time_base {
                NoiseTimeBase::PerStep => Self::new(u.control_noise)?,
                NoiseTimeBase::PerSecond => Self::per_second(u.control_noise)?,
            };
            Ok(base.with_speed_noise(u.speed_gains)?.with_mode(u.mode))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimation::test_support::{fd_jacobian, pose_difference};

    #[test]
    fn per_second_noise_does_not_depend_on_the_step() {
        let m = Unicycle::per_second(Matrix2::new(4e-4, 0.0, 0.0, 1e-3))
            .unwrap()
            .with_speed_noise(Matrix2::new(0.01, 0.002, 0.003, 0.05))
            .unwrap();
        let (v, w) = (0.4, 0.3);
        let u = Vector2::new(v, w);
        let q = m.control_noise_at(&u, 0.5);
        let expect = Matrix2::new(
            (4e-4 + 0.01 * v * v + 0.002 * w * w) / 0.5,
            0.0,
            0.0,
            (1e-3 + 0.003 * v * v + 0.05 * w * w) / 0.5,
        );
        assert!((q - expect).amax() < 1e-15);
        // Linear covariance propagation over 1 s in 1, 10 and 100 steps: equal to first order,
        // and converging as the step shrinks (the pose noise is a Riemann sum).
        let cov_after = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let mut x = Vector3::new(0.0, 0.0, 0.2);
            let mut p = Matrix3::zeros();
            for _ in 0..steps {
                let f = m.jacobian_state(&x, &u, dt);
                p = f * p * f.transpose() + m.process_noise(&x, &u, dt);
                x = m.propagate(&x, &u, dt);
            }
            p
        };
        let (p1, p10, p100) = (cov_after(1), cov_after(10), cov_after(100));
        assert!(
            (p10[(2, 2)] - p1[(2, 2)]).abs() < 1e-15,
            "heading variance is exact"
        );
        assert!((p100 - p10).amax() < 0.1 * p10.amax());
        assert!((p100 - p10).amax() < 0.2 * (p10 - p1).amax());
        // Per step: ten steps give ten times the heading variance of one.
        let s = Unicycle::new(Matrix2::new(4e-4, 0.0, 0.0, 1e-3)).unwrap();
        let h = |steps: usize| -> f64 {
            let dt = 1.0 / steps as f64;
            (0..steps)
                .map(|_| s.process_noise(&Vector3::zeros(), &u, dt)[(2, 2)])
                .sum()
        };
        assert!((h(1) / h(10) - 10.0).abs() < 1e-9);
        // At rest only the base noise is left; a tiny step does not overflow.
        let rest = m.process_noise(&Vector3::zeros(), &Vector2::zeros(), 1e-300);
        assert!(rest.iter().all(|v| v.is_finite()));
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3);
        let n = 20_000;
        let var = (0..n)
            .map(|_| (m.sample_control_over(&u, 0.5, &mut rng).y - w).powi(2))
            .sum::<f64>()
            / f64::from(n);
        assert!((var / expect.m22 - 1.0).abs() < 0.05, "{var}");
    }

    fn model(mode: UnicycleMode) -> Unicycle {
        Unicycle::new(Matrix2::new(0.04, 0.001, 0.001, 0.01))
            .unwrap()
            .with_mode(mode)
    }

    const CONTROLS: [(f64, f64); 6] = [
        (1.0, 0.5),
        (0.7, -2.0),
        (1.3, 1e-9),
        (0.9, 0.0),
        (-0.5, 0.3),
        (2.0, 4e-3),
    ];

    #[test]
    fn jacobians_match_central_differences() {
        let pose = Vector3::new(0.3, -1.2, 0.8);
        let dt = 0.4;
        for mode in [UnicycleMode::ExactArc, UnicycleMode::Euler] {
            let m = model(mode);
            for (v, w) in CONTROLS {
                let u = Vector2::new(v, w);
                let f = m.jacobian_state(&pose, &u, dt);
                let fd = fd_jacobian::<3, 3>(&pose, |p| m.propagate(p, &u, dt), pose_difference);
                assert!((f - fd).amax() < 1e-8, "{mode:?} u={u:?}\n{f}{fd}");
                let g = m.jacobian_control(&pose, &u, dt);
                let gd = fd_jacobian::<2, 3>(&u, |c| m.propagate(&pose, c, dt), pose_difference);
                assert!((g - gd).amax() < 1e-8, "{mode:?} u={u:?}\n{g}{gd}");
            }
        }
    }

    #[test]
    fn exact_arc_matches_textbook_form_and_circle() {
        let m = model(UnicycleMode::ExactArc);
        let pose = Vector3::new(1.0, 2.0, -0.4);
        let (v, w, dt) = (1.5, 0.8, 0.7);
        let p = m.propagate(&pose, &Vector2::new(v, w), dt);
        let r = v / w;
        let t1 = pose.z + w * dt;
        let x = pose.x + r * (t1.sin() - pose.z.sin());
        let y = pose.y - r * (t1.cos() - pose.z.cos());
        assert!((p - Vector3::new(x, y, t1)).norm() < 1e-12);
        // Full circle returns to the start.
        let q = m.propagate(&pose, &Vector2::new(v, w), std::f64::consts::TAU / w);
        assert!((pose_difference(&q, &pose)).norm() < 1e-12);
    }

    #[test]
    fn continuous_as_turn_rate_vanishes() {
        let m = model(UnicycleMode::ExactArc);
        let pose = Vector3::new(1.0, 2.0, 0.9);
        let straight = Vector2::new(1.2, 0.0);
        let p0 = m.propagate(&pose, &straight, 0.5);
        let g0 = m.jacobian_control(&pose, &straight, 0.5);
        // The straight line.
        assert!(
            (p0 - Vector3::new(1.0 + 0.6 * 0.9f64.cos(), 2.0 + 0.6 * 0.9f64.sin(), 0.9)).norm()
                < 1e-15
        );
        for w in [1e-3, 1e-6, 1e-9] {
            let u = Vector2::new(1.2, w);
            // Both map and Jacobian move by O(w), nothing larger (no cancellation blow-up).
            assert!((m.propagate(&pose, &u, 0.5) - p0).amax() < w);
            assert!((m.jacobian_control(&pose, &u, 0.5) - g0).amax() < w);
        }
        // Either side of the series threshold agree.
        for s in [0.0099999, 0.0100001] {
            let (a, b) = sinc_and_derivative(s);
            assert!((a - s.sin() / s).abs() < 1e-15);
            assert!((b - (s * s.cos() - s.sin()) / (s * s)).abs() < 1e-11);
        }
    }

    #[test]
    fn euler_step_and_noise() {
        let m = model(UnicycleMode::Euler);
        let p = m.propagate(&Vector3::new(0.0, 0.0, 0.0), &Vector2::new(2.0, 1.0), 0.5);
        assert!((p - Vector3::new(1.0, 0.0, 0.5)).norm() < 1e-15);
        let g = m.jacobian_control(&Vector3::zeros(), &Vector2::new(2.0, 1.0), 0.5);
        let q = m.process_noise(&Vector3::zeros(), &Vector2::new(2.0, 1.0), 0.5);
        assert!((q - g * m.control_noise() * g.transpose()).amax() < 1e-15);
        assert!(Unicycle::new(Matrix2::new(1.0, 0.0, 0.0, -1.0)).is_err());
        assert!(
            m.clone()
                .with_speed_noise(Matrix2::new(0.1, -1.0, 0.0, 0.0))
                .is_err()
        );
        assert!(Unicycle::new(Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)).is_err());
    }
}

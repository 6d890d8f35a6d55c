//! Heavy-ball (and Nesterov) momentum descent, one instance per robot.

use nalgebra::{Point2, Vector2};

use crate::error::{Error, Result, ensure_finite, ensure_positive};

/// Gains of [`MomentumDescent`].
///
/// The update on a gradient $g$ is
/// $$w \leftarrow \beta w - \alpha g,\qquad x \leftarrow x + w,$$
/// with the step $w$ clipped to length `max_step`.
///
/// The defaults are chosen for a gradient preconditioned by the cell's Hessian: the coverage
/// cost of robot $i$ about $p$ has Hessian $2 m_i I$ for a fixed cell, so feeding
/// $g = \nabla H_i / (2 m_i) = p - c_i$ makes $\alpha = 1, \beta = 0$ the Lloyd jump onto the
/// centroid. On that quadratic model heavy-ball iterates obey
/// $\lambda^2 - (1 - \alpha + \beta)\lambda + \beta = 0$; the critically damped choice
/// $\beta = (1 - \sqrt\alpha)^2$ gives a double root $\lambda = 1 - \sqrt\alpha$, faster than
/// the $1 - \alpha$ of plain gradient steps with the same gain and free of overshoot
/// oscillation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MomentumGains {
    /// Step size α > 0 (dimensionless for a preconditioned gradient). Default 0.3: a
    /// partial step, since the cell moves with the robot and a full jump overshoots when the
    /// partition changes a lot in one step.
    pub step_size: f64,
    /// Momentum β ∈ [0, 1). Default $(1 - \sqrt{0.3})^2 \approx 0.2$, critical damping for the
    /// default step size.
    pub momentum: f64,
    /// Largest step length per iteration (region units), the robot's speed limit times the
    /// control period. Default: unbounded (`f64::INFINITY`, written `"inf"` in JSON).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_float"))]
    pub max_step: f64,
    /// Evaluate the gradient at the look-ahead point $x + \beta w$ (Nesterov). Default false:
    /// the planner's gradient comes from cells computed at the current estimate.
    pub nesterov: bool,
}

impl Default for MomentumGains {
    fn default() -> Self {
        let step_size = 0.3_f64;
        Self {
            step_size,
            momentum: (1.0 - step_size.sqrt()).powi(2),
            max_step: f64::INFINITY,
            nesterov: false,
        }
    }
}

impl MomentumGains {
    /// Checks every gain: `step_size` finite and > 0, `momentum` in [0, 1), `max_step` > 0
    /// (infinite allowed).
    pub fn validate(&self) -> Result<()> {
        ensure_positive("step_size", self.step_size)?;
        ensure_finite("momentum", self.momentum)?;
        if !(0.0..1.0).contains(&self.momentum) {
            return Err(Error::InvalidParameter {
                name: "momentum".into(),
                reason: format!("must lie in [0, 1), got {}", self.momentum),
            });
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(Error::NonPositive {
                what: "max_step".into(),
                value: self.max_step,
            });
        }
        Ok(())
    }
}

/// One robot's momentum-descent state: the gains and the running step $w$.
///
/// ```
/// use coverage_control::control::{MomentumDescent, MomentumGains};
/// use nalgebra::{Point2, Vector2};
///
/// // Descend f(x) = ½|x − c|², whose gradient is x − c.
/// let c = Point2::new(3.0, -1.0);
/// let mut x = Point2::new(0.0, 0.0);
/// let mut descent = MomentumDescent::new(MomentumGains::default())?;
/// for _ in 0..60 {
///     x += descent.step(&(x - c))?;
/// }
/// assert!((x - c).norm() < 1e-9);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::MomentumDescentData",
        into = "serde_repr::MomentumDescentData"
    )
)]
pub struct MomentumDescent {
    gains: MomentumGains,
    velocity: Vector2<f64>,
}

impl MomentumDescent {
    /// A descent at rest with the given gains (validated by [`MomentumGains::validate`]).
    pub fn new(gains: MomentumGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self {
            gains,
            velocity: Vector2::zeros(),
        })
    }

    /// The gains.
    pub fn gains(&self) -> &MomentumGains {
        &self.gains
    }

    /// The step taken last, $w$ (zero at rest).
    pub fn velocity(&self) -> Vector2<f64> {
        self.velocity
    }

    /// Where the gradient should be evaluated for the next step: $x + \beta w$ with Nesterov
    /// momentum, $x$ itself otherwise.
    pub fn lookahead(&self, position: &Point2<f64>) -> Point2<f64> {
        if self.gains.nesterov {
            position + self.gains.momentum * self.velocity
        } else {
            *position
        }
    }

    /// One iteration on `gradient`: updates and returns the step $w$ to add to the position.
    ///
    /// A non-finite gradient is rejected with [`Error::NonFinite`] and leaves the state as it
    /// was.
    pub fn step(&mut self, gradient: &Vector2<f64>) -> Result<Vector2<f64>> {
        self.step_within(gradient, f64::INFINITY)
    }

    /// As [`step`](Self::step), with the step also clipped to `limit` (for instance the speed
    /// limit times this period's length); the stored momentum is the clipped step, the one the
    /// robot can actually take. A NaN `limit` counts as no limit.
    pub fn step_within(&mut self, gradient: &Vector2<f64>, limit: f64) -> Result<Vector2<f64>> {
        ensure_finite("gradient x", gradient.x)?;
        ensure_finite("gradient y", gradient.y)?;
        let limit = if limit.is_nan() {
            self.gains.max_step
        } else {
            self.gains.max_step.min(limit.max(0.0))
        };
        let mut w = self.gains.momentum * self.velocity - self.gains.step_size * gradient;
        let len = w.norm();
        if len.is_finite() {
            if len > limit {
                w *= limit / len;
            }
        } else {
            // A huge gradient overflowed: redo it scaled, for a full step in its direction.
            let scale = gradient.amax().max(self.velocity.amax());
            let d = self.gains.momentum * (self.velocity / scale)
                - self.gains.step_size * (gradient / scale);
            w = if d.norm() > 0.0 && limit.is_finite() {
                d / d.norm() * limit
            } else {
                d * f64::INFINITY
            };
        }
        if !(w.x.is_finite() && w.y.is_finite()) {
            return Err(crate::Error::NonFinite {
                what: "momentum step".into(),
                value: w.x + w.y,
            });
        }
        self.velocity = w;
        Ok(w)
    }

    /// Replaces the gains and keeps the running step $w$, so a robot in motion keeps its
    /// momentum under new gains (the next step is $\beta' w - \alpha' g$).
    ///
    /// # Errors
    /// As [`MomentumGains::validate`]; the descent is then unchanged.
    pub fn set_gains(&mut self, gains: MomentumGains) -> Result<()> {
        gains.validate()?;
        self.gains = gains;
        Ok(())
    }

    /// Forgets the momentum (for example after a robot was re-initialised).
    pub fn reset(&mut self) {
        self.velocity = Vector2::zeros();
    }

    /// Scales the stored momentum by `factor` (clamped to [0, 1]), e.g. to damp it when the
    /// objective changed under the robot.
    pub fn damp(&mut self, factor: f64) {
        let f = if factor.is_finite() {
            factor.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.velocity *= f;
    }
}

/// The plain form a [`MomentumDescent`] is written in, read back with its gains validated.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Vector2;

    use super::MomentumGains;

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct MomentumDescentData {
        gains: MomentumGains,
        velocity: Vector2<f64>,
    }

    impl From<super::MomentumDescent> for MomentumDescentData {
        fn from(d: super::MomentumDescent) -> Self {
            Self {
                gains: d.gains,
                velocity: d.velocity,
            }
        }
    }

    impl TryFrom<MomentumDescentData> for super::MomentumDescent {
        type Error = crate::Error;

        fn try_from(d: MomentumDescentData) -> crate::Result<Self> {
            crate::error::ensure_finite("momentum velocity x", d.velocity.x)?;
            crate::error::ensure_finite("momentum velocity y", d.velocity.y)?;
            let mut descent = Self::new(d.gains)?;
            descent.velocity = d.velocity;
            Ok(descent)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Iterations for ½|x − c|² to get within `tol`, starting 1 away.
    fn iterations(gains: MomentumGains, tol: f64) -> usize {
        let c = Point2::new(1.0, 0.0);
        let mut x = Point2::origin();
        let mut d = MomentumDescent::new(gains).unwrap();
        for k in 0..10_000 {
            if (x - c).norm() < tol {
                return k;
            }
            let g = d.lookahead(&x) - c;
            x += d.step(&g).unwrap();
        }
        usize::MAX
    }

    #[test]
    fn critical_damping_rate_matches_theory() {
        let g = MomentumGains::default();
        let alpha: f64 = g.step_size;
        // Double root λ = 1 − √α: error after k steps ~ (1 + c k) λ^k.
        let lambda = 1.0 - alpha.sqrt();
        let k = iterations(g, 1e-8);
        let plain = iterations(MomentumGains { momentum: 0.0, ..g }, 1e-8);
        assert!(k < plain, "momentum {k} vs plain {plain}");
        let predicted = (1e-8_f64).ln() / lambda.ln();
        assert!((k as f64) > predicted && (k as f64) < 2.0 * predicted);
        let predicted_plain = ((1e-8_f64).ln() / (1.0 - alpha).ln()).ceil() as usize;
        assert_eq!(plain, predicted_plain);
    }

    #[test]
    fn nesterov_converges_and_step_is_clipped() {
        let g = MomentumGains {
            nesterov: true,
            max_step: 0.05,
            ..MomentumGains::default()
        };
        let mut d = MomentumDescent::new(g).unwrap();
        let w = d.step(&Vector2::new(-100.0, 0.0)).unwrap();
        assert!((w.norm() - 0.05).abs() < 1e-15);
        let w = d.step_within(&Vector2::new(-100.0, 0.0), 0.01).unwrap();
        assert!((w.norm() - 0.01).abs() < 1e-15);
        assert_eq!(d.velocity(), w);
        assert!(iterations(g, 1e-6) < 1000);
    }

    #[test]
    fn bad_input_is_rejected_and_state_kept() {
        assert!(
            MomentumDescent::new(MomentumGains {
                momentum: 1.0,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            MomentumDescent::new(MomentumGains {
                step_size: 0.0,
                ..Default::default()
            })
            .is_err()
        );
        assert!(
            MomentumDescent::new(MomentumGains {
                max_step: f64::NAN,
                ..Default::default()
            })
            .is_err()
        );
        let mut d = MomentumDescent::new(MomentumGains::default()).unwrap();
        d.step(&Vector2::new(1.0, 2.0)).unwrap();
        let before = d.clone();
        assert!(d.step(&Vector2::new(f64::NAN, 0.0)).is_err());
        assert_eq!(d, before);
        d.damp(0.5);
        assert!((d.velocity() - 0.5 * before.velocity()).norm() < 1e-15);
        d.reset();
        assert_eq!(d.velocity(), Vector2::zeros());
    }
}

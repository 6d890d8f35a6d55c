//! Fitting a robot's noise models from ground truth (a motion-capture run, a surveyed
//! calibration drive): the procedure, as code, that turns a log into the models a
//! [`EkfSlam`](super::EkfSlam) needs.
//!
//! Both fits are maximum likelihood for a covariance that is linear in unknown non-negative
//! parameters, $\Sigma_w(\theta) = \sum_j \theta_j M_{wj}$, over independent zero-mean
//! Gaussian errors $e_w$:
//! $$\ell(\theta) = \tfrac12 \sum_w \big(e_w^\top \Sigma_w^{-1} e_w + \ln\det \Sigma_w\big).$$
//! They are solved by Fisher scoring, $\theta \leftarrow \theta + \mathcal I^{-1} s$ with
//! $s_j = \tfrac12\sum_w \big(e_w^\top \Sigma_w^{-1} M_{wj} \Sigma_w^{-1} e_w - \operatorname{tr}(\Sigma_w^{-1} M_{wj})\big)$
//! and $\mathcal I_{jk} = \tfrac12 \sum_w \operatorname{tr}(\Sigma_w^{-1} M_{wj} \Sigma_w^{-1} M_{wk})$,
//! halving the step until $\ell$ decreases and keeping $\theta \ge 0$.
//!
//! - [`fit_unicycle_noise`]: the per-second control-noise density of a [`Unicycle`], with
//!   optional speed gains ([`NoiseTimeBase`](super::NoiseTimeBase)), from windows of commanded controls between two
//!   true poses. $M_{wj}$ is the pose covariance that a unit of parameter $j$ alone builds up
//!   over window $w$ by the filter's own linearised propagation.
//! - [`fit_range_bearing_noise`]: $\sigma_r^2(r) = a^2 + b^2 r^2$ and $\sigma_\varphi$ from
//!   measurement residuals against the true geometry (with iterative outlier clipping), and
//!   the lag-one correlation $\rho$ of the residuals between consecutive sightings of one
//!   landmark. A white-noise filter that fuses $n$ errors correlated as AR(1) gains the
//!   information of only about $n(1-\rho)/(1+\rho)$ of them, so
//!   [`RangeBearingNoiseFit::sensor`] inflates each variance by $(1+\rho)/(1-\rho)$.

use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Vector2, Vector3};

use super::motion::{MotionModel, Unicycle};
use super::observation::RangeBearing;
use crate::angle::wrap_angle;
use crate::error::{Error, Result};

/// A stretch of a run between two known poses: start at the true pose `start`, apply
/// `controls` (each held for its `dt` seconds, in order), and compare with the true pose
/// `end`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotionWindow {
    /// True pose at the start.
    pub start: Vector3<f64>,
    /// `(dt, (v, ω))` in order; `dt > 0`.
    pub controls: Vec<(f64, Vector2<f64>)>,
    /// True pose at the end.
    pub end: Vector3<f64>,
}

/// The result of [`fit_unicycle_noise`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UnicycleNoiseFit {
    /// The base density $\operatorname{diag}(f_v, f_\omega)$, (m/s)²·s and (rad/s)²·s.
    pub base: Matrix2<f64>,
    /// The speed gains $A$ of [`NoiseTimeBase`](super::NoiseTimeBase) (zero without `speed_terms`).
    pub gains: Matrix2<f64>,
    /// The negative log-likelihood per window at the fit.
    pub nll_per_window: f64,
    /// How many windows were used.
    pub windows: usize,
}

impl UnicycleNoiseFit {
    /// The fitted model: [`Unicycle::per_second`] with [`Unicycle::with_speed_noise`].
    ///
    /// # Errors
    /// As those constructors (cannot fail for a fit's own values).
    pub fn unicycle(&self) -> Result<Unicycle> {
        Unicycle::per_second(self.base)?.with_speed_noise(self.gains)
    }
}

/// A small floor on every fitted covariance, relative to its own scale, so that a parameter
/// at zero cannot make it singular.
const FLOOR: f64 = 1e-8;

/// Fits the control-noise density of an exact-arc [`Unicycle`] to `windows` by maximum
/// likelihood (module docs). With `speed_terms` the variance density of each control grows
/// with $v^2$ and $\omega^2$ (six parameters), otherwise it is constant (two).
///
/// ```
/// use coverage_control::estimation::{fit_unicycle_noise, MotionModel, MotionWindow, Unicycle};
/// use nalgebra::{Matrix2, Vector2, Vector3};
/// use rand::SeedableRng;
///
/// // Simulate 400 windows of 5 s from a known density, then recover it.
/// let truth = Unicycle::per_second(Matrix2::from_diagonal(&Vector2::new(4e-4, 2e-3)))?;
/// let mut rng = rand::rngs::StdRng::seed_from_u64(1);
/// let windows: Vec<_> = (0..400).map(|_| {
///     let u = Vector2::new(0.3, 0.2);
///     let mut x = Vector3::zeros();
///     for _ in 0..50 {
///         x = truth.propagate(&x, &truth.sample_control_over(&u, 0.1, &mut rng), 0.1);
///     }
///     MotionWindow { start: Vector3::zeros(), controls: vec![(0.1, u); 50], end: x }
/// }).collect();
/// let fit = fit_unicycle_noise(&windows, false)?;
/// assert!((fit.base.m11 / 4e-4 - 1.0).abs() < 0.2);
/// assert!((fit.base.m22 / 2e-3 - 1.0).abs() < 0.2);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for fewer windows than parameters, a window without controls,
/// a non-positive or non-finite step; [`Error::NonFinite`] for non-finite poses or controls;
/// [`Error::NoConvergence`] if scoring does not settle.
pub fn fit_unicycle_noise(windows: &[MotionWindow], speed_terms: bool) -> Result<UnicycleNoiseFit> {
    let params = if speed_terms { 6 } else { 2 };
    if windows.len() < 2 * params {
        return Err(Error::InvalidParameter {
            name: "motion windows".into(),
            reason: format!(
                "{} windows cannot determine {params} noise parameters (need at least {})",
                windows.len(),
                2 * params
            ),
        });
    }
    let model = Unicycle::new(Matrix2::zeros())?;
    let mut errors = Vec::with_capacity(windows.len());
    let mut bases = Vec::with_capacity(windows.len());
    for (w, win) in windows.iter().enumerate() {
        let (e, m) = window_bases(&model, win, w)?;
        errors.push(DVector::from_column_slice(e.as_slice()));
        bases.push(
            m[..params]
                .iter()
                .map(|b| DMatrix::from_column_slice(3, 3, b.as_slice()))
                .collect::<Vec<_>>(),
        );
    }
    let (theta, nll) = fit_linear_covariance(&errors, &bases)?;
    let (base, gains) = if speed_terms {
        (
            Matrix2::new(theta[0], 0.0, 0.0, theta[1]),
            Matrix2::new(theta[2], theta[3], theta[4], theta[5]),
        )
    } else {
        (Matrix2::new(theta[0], 0.0, 0.0, theta[1]), Matrix2::zeros())
    };
    Ok(UnicycleNoiseFit {
        base,
        gains,
        nll_per_window: nll / windows.len() as f64,
        windows: windows.len(),
    })
}

/// The window's end error (heading wrapped) and the pose covariance that each unit parameter
/// builds up: bases in the order $f_v, f_\omega, a_{vv}, a_{v\omega}, a_{\omega v}, a_{\omega\omega}$.
fn window_bases(
    model: &Unicycle,
    win: &MotionWindow,
    w: usize,
) -> Result<(Vector3<f64>, [Matrix3<f64>; 6])> {
    let bad = |reason: String| Error::InvalidParameter {
        name: format!("motion window {w}"),
        reason,
    };
    if win.controls.is_empty() {
        return Err(bad("has no controls".into()));
    }
    for v in win.start.iter().chain(win.end.iter()) {
        crate::error::ensure_finite(format!("motion window {w} pose"), *v)?;
    }
    let mut x = win.start;
    let mut m = [Matrix3::zeros(); 6];
    for (k, (dt, u)) in win.controls.iter().enumerate() {
        if !(dt.is_finite() && *dt > 0.0) {
            return Err(bad(format!("step {k} has dt = {dt}")));
        }
        crate::error::ensure_finite(format!("motion window {w} control {k} v"), u.x)?;
        crate::error::ensure_finite(format!("motion window {w} control {k} omega"), u.y)?;
        let f = model.jacobian_state(&x, u, *dt);
        let g = model.jacobian_control(&x, u, *dt);
        let gv = g.column(0) * g.column(0).transpose() / *dt;
        let gw = g.column(1) * g.column(1).transpose() / *dt;
        let (v2, w2) = (u.x * u.x, u.y * u.y);
        for (b, add) in m
            .iter_mut()
            .zip([gv, gw, gv * v2, gv * w2, gw * v2, gw * w2])
        {
            *b = f * *b * f.transpose() + add;
        }
        x = model.propagate(&x, u, *dt);
    }
    let e = Vector3::new(
        win.end.x - x.x,
        win.end.y - x.y,
        wrap_angle(win.end.z - x.z),
    );
    Ok((e, m))
}

/// One range-bearing measurement of a landmark at a known (true) geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RangeBearingSample {
    /// Time stamp, seconds.
    pub time: f64,
    /// Which landmark (any label; consecutive sightings of one label are paired).
    pub landmark: usize,
    /// What the sensor reported, $(r, \varphi)$.
    pub measured: Vector2<f64>,
    /// What the true pose and landmark give, $h(x, l)$.
    pub truth: Vector2<f64>,
}

/// Settings of [`fit_range_bearing_noise`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RangeBearingFitOptions {
    /// Residuals beyond this many standard deviations are left out of the next round.
    /// Default 4.5.
    pub clip_sigmas: f64,
    /// Rounds of fitting and clipping. Default 5.
    pub rounds: usize,
    /// Consecutive sightings of one landmark further apart than this (seconds) are not
    /// paired for the correlation. Default 2.
    pub max_pair_gap: f64,
    /// The largest correlation used for the inflation (keeps it finite). Default 0.95.
    pub max_correlation: f64,
}

impl Default for RangeBearingFitOptions {
    fn default() -> Self {
        Self {
            clip_sigmas: 4.5,
            rounds: 5,
            max_pair_gap: 2.0,
            max_correlation: 0.95,
        }
    }
}

/// The result of [`fit_range_bearing_noise`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RangeBearingNoiseFit {
    /// $a$ of $\sigma_r^2 = a^2 + b^2 r^2$, metres.
    pub range_std_at_zero: f64,
    /// $b$, dimensionless.
    pub range_slope: f64,
    /// $\sigma_\varphi$, radians.
    pub bearing_std: f64,
    /// Mean range and bearing residuals of the kept samples (reported, not corrected).
    pub bias: Vector2<f64>,
    /// Lag-one correlation of normalised range residuals between consecutive sightings.
    pub range_correlation: f64,
    /// The same for bearings.
    pub bearing_correlation: f64,
    /// Samples left out by the last clipping round, as a fraction.
    pub clipped_fraction: f64,
    /// Samples used.
    pub samples: usize,
    /// Consecutive pairs used for the correlations.
    pub pairs: usize,
    max_correlation: f64,
}

impl RangeBearingNoiseFit {
    /// $(1+\rho)/(1-\rho)$ for range and bearing, $\rho$ clipped to $[0, \rho_{\max}]$.
    pub fn inflation(&self) -> (f64, f64) {
        let f = |rho: f64| {
            let r = rho.clamp(0.0, self.max_correlation);
            (1.0 + r) / (1.0 - r)
        };
        (f(self.range_correlation), f(self.bearing_correlation))
    }

    /// A sensor with the fitted noise: $R_0 = \operatorname{diag}(a^2 f_r, \sigma_\varphi^2 f_\varphi)$
    /// and range slope $b\sqrt{f_r}$, with the inflations $f$ of [`inflation`](Self::inflation)
    /// when `inflate`.
    ///
    /// # Errors
    /// As [`RangeBearing::new`].
    pub fn sensor(
        &self,
        max_range: f64,
        field_of_view: f64,
        inflate: bool,
    ) -> Result<RangeBearing> {
        let (fr, fb) = if inflate {
            self.inflation()
        } else {
            (1.0, 1.0)
        };
        let var_r = (self.range_std_at_zero.powi(2) * fr).max(FLOOR * FLOOR);
        let var_b = (self.bearing_std.powi(2) * fb).max(FLOOR * FLOOR);
        RangeBearing::new(
            Matrix2::new(var_r, 0.0, 0.0, var_b),
            max_range,
            field_of_view,
        )?
        .with_range_proportional_noise(self.range_slope * fr.sqrt())
    }
}

/// Fits range-bearing noise to `samples` (module docs): maximum likelihood for $(a^2, b^2)$
/// and the standard deviation of the bearings, in rounds that leave out residuals beyond
/// `clip_sigmas`; then the lag-one correlations on the kept samples.
///
/// ```
/// use coverage_control::estimation::{fit_range_bearing_noise, RangeBearingFitOptions, RangeBearingSample};
/// use nalgebra::Vector2;
/// use rand::SeedableRng;
/// use rand_distr::{Distribution, Normal};
///
/// let mut rng = rand::rngs::StdRng::seed_from_u64(2);
/// let n = Normal::new(0.0, 1.0).unwrap();
/// let samples: Vec<_> = (0..4000).map(|k| {
///     let r = 0.5 + 7.0 * f64::from(k % 100) / 100.0;
///     let sr = (0.02f64.powi(2) + (0.04 * r).powi(2)).sqrt();
///     let truth = Vector2::new(r, 0.1);
///     let measured = truth + Vector2::new(sr * n.sample(&mut rng), 0.01 * n.sample(&mut rng));
///     RangeBearingSample { time: f64::from(k), landmark: 0, measured, truth }
/// }).collect();
/// let fit = fit_range_bearing_noise(&samples, &RangeBearingFitOptions::default())?;
/// assert!((fit.range_slope / 0.04 - 1.0).abs() < 0.1);
/// assert!((fit.bearing_std / 0.01 - 1.0).abs() < 0.1);
/// # Ok::<(), coverage_control::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for fewer than 10 samples or bad options; [`Error::NonFinite`]
/// for a non-finite sample; [`Error::NoConvergence`] if scoring does not settle.
pub fn fit_range_bearing_noise(
    samples: &[RangeBearingSample],
    options: &RangeBearingFitOptions,
) -> Result<RangeBearingNoiseFit> {
    if samples.len() < 10 {
        return Err(Error::InvalidParameter {
            name: "range-bearing samples".into(),
            reason: format!(
                "{} samples are too few to fit noise (need 10)",
                samples.len()
            ),
        });
    }
    if !(options.clip_sigmas > 0.0
        && options.rounds > 0
        && options.max_pair_gap >= 0.0
        && (0.0..1.0).contains(&options.max_correlation))
    {
        return Err(Error::InvalidParameter {
            name: "range-bearing fit options".into(),
            reason: format!("{options:?}"),
        });
    }
    let mut residuals = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        for v in [s.time, s.measured.x, s.measured.y, s.truth.x, s.truth.y] {
            crate::error::ensure_finite(format!("range-bearing sample {k}"), v)?;
        }
        residuals.push(Vector2::new(
            s.measured.x - s.truth.x,
            wrap_angle(s.measured.y - s.truth.y),
        ));
    }
    let mut keep = vec![true; samples.len()];
    let (mut a2, mut b2, mut sb) = (0.0, 0.0, 0.0);
    for _ in 0..options.rounds {
        let kept: Vec<usize> = (0..samples.len()).filter(|&k| keep[k]).collect();
        if kept.len() < 10 {
            break;
        }
        let errors: Vec<_> = kept
            .iter()
            .map(|&k| DVector::from_element(1, residuals[k].x))
            .collect();
        let bases: Vec<_> = kept
            .iter()
            .map(|&k| {
                let r = samples[k].truth.x;
                vec![
                    DMatrix::from_element(1, 1, 1.0),
                    DMatrix::from_element(1, 1, r * r),
                ]
            })
            .collect();
        let (theta, _) = fit_linear_covariance(&errors, &bases)?;
        (a2, b2) = (theta[0], theta[1]);
        sb = (kept.iter().map(|&k| residuals[k].y.powi(2)).sum::<f64>() / kept.len() as f64).sqrt();
        for (k, flag) in keep.iter_mut().enumerate() {
            let sr = (a2 + b2 * samples[k].truth.x.powi(2)).sqrt();
            *flag = residuals[k].x.abs() < options.clip_sigmas * sr
                && residuals[k].y.abs() < options.clip_sigmas * sb;
        }
    }
    let kept = keep.iter().filter(|&&k| k).count().max(1);
    let bias = (0..samples.len())
        .filter(|&k| keep[k])
        .map(|k| residuals[k])
        .sum::<Vector2<f64>>()
        / kept as f64;
    // Normalised residuals, then pairs of consecutive kept sightings of one landmark.
    let mut order: Vec<usize> = (0..samples.len()).filter(|&k| keep[k]).collect();
    order.sort_by(|&i, &j| {
        (samples[i].landmark, samples[i].time)
            .partial_cmp(&(samples[j].landmark, samples[j].time))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let z = |k: usize| {
        let sr = (a2 + b2 * samples[k].truth.x.powi(2)).sqrt().max(FLOOR);
        Vector2::new(residuals[k].x / sr, residuals[k].y / sb.max(FLOOR))
    };
    let (mut first, mut second) = (Vec::new(), Vec::new());
    for w in order.windows(2) {
        let (i, j) = (w[0], w[1]);
        if samples[i].landmark == samples[j].landmark
            && samples[j].time - samples[i].time < options.max_pair_gap
        {
            first.push(z(i));
            second.push(z(j));
        }
    }
    let pearson = |c: usize| -> f64 {
        let n = first.len() as f64;
        if first.len() < 3 {
            return 0.0;
        }
        let (ma, mb) = (
            first.iter().map(|v| v[c]).sum::<f64>() / n,
            second.iter().map(|v| v[c]).sum::<f64>() / n,
        );
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (a, b) in first.iter().zip(&second) {
            let (da, db) = (a[c] - ma, b[c] - mb);
            sab += da * db;
            saa += da * da;
            sbb += db * db;
        }
        if saa > 0.0 && sbb > 0.0 {
            sab / (saa * sbb).sqrt()
        } else {
            0.0
        }
    };
    Ok(RangeBearingNoiseFit {
        range_std_at_zero: a2.sqrt(),
        range_slope: b2.sqrt(),
        bearing_std: sb,
        bias,
        range_correlation: pearson(0),
        bearing_correlation: pearson(1),
        clipped_fraction: 1.0 - keep.iter().filter(|&&k| k).count() as f64 / samples.len() as f64,
        samples: samples.len(),
        pairs: first.len(),
        max_correlation: options.max_correlation,
    })
}

/// $\ell(\theta)$ of the module docs, or `None` if some $\Sigma_w$ is not positive definite.
fn negative_log_likelihood(
    errors: &[DVector<f64>],
    bases: &[Vec<DMatrix<f64>>],
    theta: &[f64],
) -> Option<f64> {
    let mut total = 0.0;
    for (e, m) in errors.iter().zip(bases) {
        let sigma = covariance(m, theta);
        let chol = sigma.cholesky()?;
        let logdet = 2.0
            * chol
                .l_dirty()
                .diagonal()
                .iter()
                .map(|d| d.ln())
                .sum::<f64>();
        total += 0.5 * (e.dot(&chol.solve(e)) + logdet);
    }
    total.is_finite().then_some(total)
}

/// $\sum_j \theta_j M_j$ plus the floor.
fn covariance(m: &[DMatrix<f64>], theta: &[f64]) -> DMatrix<f64> {
    let d = m[0].nrows();
    let mut sigma = DMatrix::zeros(d, d);
    for (b, t) in m.iter().zip(theta) {
        sigma += b * *t;
    }
    let scale = sigma.diagonal().amax().max(f64::MIN_POSITIVE);
    for i in 0..d {
        sigma[(i, i)] += FLOOR * scale + f64::MIN_POSITIVE;
    }
    sigma
}

/// Fisher scoring for $\theta \ge 0$ (module docs); returns $\theta$ and $\ell(\theta)$.
fn fit_linear_covariance(
    errors: &[DVector<f64>],
    bases: &[Vec<DMatrix<f64>>],
) -> Result<(Vec<f64>, f64)> {
    let p = bases[0].len();
    // Start where the mean squared error matches the mean basis trace, for every parameter.
    let (mut se, mut tr) = (vec![0.0; p], vec![0.0; p]);
    for (e, m) in errors.iter().zip(bases) {
        for j in 0..p {
            se[j] += e.norm_squared();
            tr[j] += m[j].trace();
        }
    }
    let mut theta: Vec<f64> = (0..p)
        .map(|j| {
            if tr[j] > 0.0 {
                se[j] / tr[j] / p as f64
            } else {
                0.0
            }
        })
        .collect();
    let no_convergence = || Error::NoConvergence {
        what: "noise fit (Fisher scoring)".into(),
        reason: "a fitted covariance is not positive definite".into(),
    };
    let mut nll = negative_log_likelihood(errors, bases, &theta).ok_or_else(no_convergence)?;
    for _ in 0..500 {
        let mut score = DVector::zeros(p);
        let mut info = DMatrix::zeros(p, p);
        for (e, m) in errors.iter().zip(bases) {
            let sigma = covariance(m, &theta);
            let chol = sigma.cholesky().ok_or_else(no_convergence)?;
            let inv = chol.inverse();
            let u = &inv * e;
            let a: Vec<DMatrix<f64>> = m.iter().map(|b| &inv * b).collect();
            for j in 0..p {
                score[j] += 0.5 * (u.dot(&(&m[j] * &u)) - a[j].trace());
                for k in 0..=j {
                    let t = 0.5 * (&a[j] * &a[k]).trace();
                    info[(j, k)] += t;
                    info[(k, j)] = info[(j, k)];
                }
            }
        }
        // Parameters held at zero by the bound take no step.
        let free: Vec<usize> = (0..p)
            .filter(|&j| theta[j] > 0.0 || score[j] > 0.0)
            .collect();
        if free.is_empty() {
            break;
        }
        let sub_info: DMatrix<f64> =
            DMatrix::from_fn(free.len(), free.len(), |a, b| info[(free[a], free[b])]);
        let sub_score: DVector<f64> = DVector::from_fn(free.len(), |a, _| score[free[a]]);
        let step: DVector<f64> = match sub_info.clone().cholesky() {
            Some(c) => c.solve(&sub_score),
            None => {
                sub_info
                    .pseudo_inverse(1e-14)
                    .map_err(|_| no_convergence())?
                    * &sub_score
            }
        };
        let mut scale: f64 = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let mut trial = theta.clone();
            for (a, &j) in free.iter().enumerate() {
                trial[j] = (theta[j] + scale * step[a]).max(0.0);
            }
            if let Some(v) = negative_log_likelihood(errors, bases, &trial)
                && v <= nll
            {
                let done = nll - v <= 1e-12 * nll.abs().max(1.0);
                theta = trial;
                nll = v;
                accepted = true;
                if done {
                    return Ok((theta, nll));
                }
                break;
            }
            scale *= 0.5;
        }
        if !accepted {
            return Ok((theta, nll));
        }
    }
    Ok((theta, nll))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimation::ObservationModel;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, Normal};

    fn simulate_windows(truth: &Unicycle, count: usize, seed: u64) -> Vec<MotionWindow> {
        let mut rng = StdRng::seed_from_u64(seed);
        (0..count)
            .map(|k| {
                // Controls vary between windows so that speed terms are identifiable.
                let u = Vector2::new(
                    0.1 + 0.4 * ((k % 5) as f64 / 4.0),
                    -0.5 + ((k % 7) as f64) / 6.0,
                );
                let dt = if k % 2 == 0 { 0.05 } else { 0.2 };
                let steps = (5.0 / dt) as usize;
                let mut x = Vector3::new(1.0, 2.0, 0.3);
                let start = x;
                for _ in 0..steps {
                    x = truth.propagate(&x, &truth.sample_control_over(&u, dt, &mut rng), dt);
                }
                MotionWindow {
                    start,
                    controls: vec![(dt, u); steps],
                    end: x,
                }
            })
            .collect()
    }

    #[test]
    fn recovers_a_speed_dependent_density() {
        let truth = Unicycle::per_second(Matrix2::new(2e-4, 0.0, 0.0, 5e-4))
            .unwrap()
            .with_speed_noise(Matrix2::new(0.02, 0.0, 0.0, 0.03))
            .unwrap();
        let windows = simulate_windows(&truth, 3000, 4);
        let fit = fit_unicycle_noise(&windows, true).unwrap();
        // The pose covariance the fit predicts over a typical window matches the truth's.
        let check = |u: Vector2<f64>| {
            let q_fit = fit.unicycle().unwrap().control_noise_at(&u, 1.0);
            let q_true = truth.control_noise_at(&u, 1.0);
            (q_fit.m11 / q_true.m11 - 1.0)
                .abs()
                .max((q_fit.m22 / q_true.m22 - 1.0).abs())
        };
        for u in [
            Vector2::new(0.1, 0.0),
            Vector2::new(0.5, 0.5),
            Vector2::new(0.3, -0.4),
        ] {
            assert!(check(u) < 0.15, "{u}: {fit:?}");
        }
        // Two parameters fit the same data worse (higher likelihood loss) than six.
        let plain = fit_unicycle_noise(&windows, false).unwrap();
        assert!(plain.nll_per_window > fit.nll_per_window);
        assert_eq!(plain.gains, Matrix2::zeros());
    }

    #[test]
    fn rejects_bad_windows() {
        let truth = Unicycle::per_second(Matrix2::from_diagonal_element(1e-3)).unwrap();
        let mut windows = simulate_windows(&truth, 20, 1);
        assert!(fit_unicycle_noise(&windows[..3], false).is_err());
        windows[3].controls[0].0 = 0.0;
        assert!(fit_unicycle_noise(&windows, false).is_err());
        windows[3].controls[0].0 = 0.1;
        windows[4].end.x = f64::NAN;
        assert!(fit_unicycle_noise(&windows, false).is_err());
        windows[4].end.x = 0.0;
        windows[5].controls.clear();
        assert!(fit_unicycle_noise(&windows, false).is_err());
    }

    /// Residuals correlated as AR(1) with coefficient `rho` along each landmark's sightings,
    /// plus a few gross outliers.
    fn correlated_samples(rho: f64, seed: u64) -> Vec<RangeBearingSample> {
        let mut rng = StdRng::seed_from_u64(seed);
        let n = Normal::new(0.0, 1.0).unwrap();
        let mut out = Vec::new();
        for landmark in 0..20 {
            let (mut er, mut eb) = (n.sample(&mut rng), n.sample(&mut rng));
            for k in 0..400 {
                let r = 1.0 + 6.0 * ((landmark * 7 + k) % 50) as f64 / 50.0;
                er = rho * er + (1.0 - rho * rho).sqrt() * n.sample(&mut rng);
                eb = rho * eb + (1.0 - rho * rho).sqrt() * n.sample(&mut rng);
                let sr = (0.03f64.powi(2) + (0.04 * r).powi(2)).sqrt();
                let truth = Vector2::new(r, 0.2);
                let mut measured = truth + Vector2::new(sr * er, 0.01 * eb);
                if k % 97 == 5 {
                    measured.x += 5.0;
                }
                out.push(RangeBearingSample {
                    time: f64::from(k as u32) * 0.5,
                    landmark,
                    measured,
                    truth,
                });
            }
        }
        out
    }

    #[test]
    fn recovers_range_dependent_noise_and_its_correlation() {
        for rho in [0.0, 0.6, 0.9] {
            let fit = fit_range_bearing_noise(
                &correlated_samples(rho, 9),
                &RangeBearingFitOptions::default(),
            )
            .unwrap();
            assert!(
                (fit.range_slope / 0.04 - 1.0).abs() < 0.15,
                "{rho}: {fit:?}"
            );
            assert!((fit.bearing_std / 0.01 - 1.0).abs() < 0.1, "{rho}: {fit:?}");
            assert!((fit.range_correlation - rho).abs() < 0.05, "{rho}: {fit:?}");
            assert!(
                (fit.bearing_correlation - rho).abs() < 0.05,
                "{rho}: {fit:?}"
            );
            // The outliers (1 in 97) are clipped.
            assert!(
                fit.clipped_fraction > 0.008 && fit.clipped_fraction < 0.03,
                "{fit:?}"
            );
            let (fr, fb) = fit.inflation();
            let expect = (1.0 + rho) / (1.0 - rho);
            assert!((fr / expect - 1.0).abs() < 0.6 && (fb / expect - 1.0).abs() < 0.6);
            let s = fit.sensor(10.0, 1.0, true).unwrap();
            let r = s.noise_at(&Vector2::new(5.0, 0.0));
            let sr2 = (fit.range_std_at_zero.powi(2) + (fit.range_slope * 5.0).powi(2)) * fr;
            assert!((r.m11 / sr2 - 1.0).abs() < 1e-9);
            assert!((r.m22 / (fit.bearing_std.powi(2) * fb) - 1.0).abs() < 1e-9);
        }
        assert!(
            fit_range_bearing_noise(
                &correlated_samples(0.0, 1)[..5],
                &RangeBearingFitOptions::default()
            )
            .is_err()
        );
    }
}

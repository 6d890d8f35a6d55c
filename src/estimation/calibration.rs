//! Online calibration of the uncertainty disk from the filter's own innovations.

use std::collections::{HashMap, VecDeque};

use nalgebra::Vector2;

use crate::error::{Error, Result};

/// A running estimate, from the innovations alone, of how much too small the filter's
/// covariance is.
///
/// Two effects make a real filter over-confident, and the monitor measures both without
/// ground truth:
/// - **noise too small**: for a consistent filter the normalised innovation squared of a
///   $d$-dimensional measurement, $\epsilon = \nu^\top S^{-1}\nu$, has mean $d$; if every noise
///   is too small by one factor, so is $S$, and $\bar\epsilon / d$ (the mean over the last
///   `window` measurements, taken before any gate) estimates that factor;
/// - **errors correlated in time**: a white-noise filter that fuses $n$ measurements whose
///   errors follow an AR(1) process of coefficient $\rho$ gains the information of only about
///   $n(1-\rho)/(1+\rho)$ of them. $\rho$ is estimated from consecutive sightings of the same
///   landmark less than `max_pair_gap` seconds apart, over the last `pair_window` pairs, from
///   the normalised innovations $z = \nu_i/\sqrt{S_{ii}}$:
///   $\hat\rho = \sum z_k\cdot z_{k-1} / \sum \tfrac12(|z_k|^2 + |z_{k-1}|^2)$, clipped to
///   $[0, \rho_{\max}]$ and used once `min_pairs` pairs exist.
///
/// The disk scale is $\hat\lambda = \max\big(1, \tfrac{\bar\epsilon}{d}\thinspace \tfrac{1+\hat\rho}{1-\hat\rho}\big)$
/// and the calibrated radius is $r = \sqrt{\hat\lambda\thinspace \chi^2_2(p)\thinspace \lambda_{\max}(P_{xy})}$: never
/// smaller than the filter's own, so a consistent filter keeps its disks.
///
/// ```
/// use coverage_control::estimation::InnovationMonitor;
/// use nalgebra::Vector2;
///
/// let mut m = InnovationMonitor::default();
/// assert_eq!(m.disk_scale(), 1.0); // nothing seen yet
/// for k in 0..500 {
///     // Innovations twice as wide as predicted (ε = 4 d), each landmark seen once.
///     m.record(k, Some(k as f64), Vector2::new(2.0, 2.0), 8.0, 2);
/// }
/// assert!((m.mean_normalised_nis() - 4.0).abs() < 1e-9);
/// assert_eq!(m.correlation(), 0.0);
/// assert!((m.disk_scale() - 4.0).abs() < 1e-9);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, PartialEq)]
pub struct InnovationMonitor {
    window: usize,
    pair_window: usize,
    max_pair_gap: f64,
    min_pairs: usize,
    max_correlation: f64,
    nis: VecDeque<f64>,
    nis_sum: f64,
    pairs: VecDeque<(f64, f64)>,
    pair_sums: (f64, f64),
    last: HashMap<usize, (f64, Vector2<f64>)>,
    count: u64,
}

impl Clone for InnovationMonitor {
    fn clone(&self) -> Self {
        let mut copy = Self {
            nis: VecDeque::new(),
            pairs: VecDeque::new(),
            last: HashMap::new(),
            ..*self
        };
        copy.clone_from(self);
        copy
    }

    /// Field by field, so that a filter's per-step snapshot reuses its windows' storage.
    fn clone_from(&mut self, source: &Self) {
        let Self {
            window,
            pair_window,
            max_pair_gap,
            min_pairs,
            max_correlation,
            nis,
            nis_sum,
            pairs,
            pair_sums,
            last,
            count,
        } = source;
        (self.window, self.pair_window, self.max_pair_gap) = (*window, *pair_window, *max_pair_gap);
        (self.min_pairs, self.max_correlation) = (*min_pairs, *max_correlation);
        self.nis.clone_from(nis);
        self.nis_sum = *nis_sum;
        self.pairs.clone_from(pairs);
        self.pair_sums = *pair_sums;
        self.last.clone_from(last);
        self.count = *count;
    }
}

impl Default for InnovationMonitor {
    /// `window` 100 measurements, `pair_window` 200 pairs, `max_pair_gap` 2 s, `min_pairs`
    /// 20, $\rho_{\max}$ 0.95.
    fn default() -> Self {
        Self {
            window: 100,
            pair_window: 200,
            max_pair_gap: 2.0,
            min_pairs: 20,
            max_correlation: 0.95,
            nis: VecDeque::new(),
            nis_sum: 0.0,
            pairs: VecDeque::new(),
            pair_sums: (0.0, 0.0),
            last: HashMap::new(),
            count: 0,
        }
    }
}

impl InnovationMonitor {
    /// A monitor with the given windows (see the type's docs).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a zero window, a negative or NaN gap, or
    /// $\rho_{\max} \notin [0, 1)$.
    pub fn new(
        window: usize,
        pair_window: usize,
        max_pair_gap: f64,
        min_pairs: usize,
        max_correlation: f64,
    ) -> Result<Self> {
        if window == 0
            || pair_window == 0
            || max_pair_gap.is_nan()
            || max_pair_gap < 0.0
            || !(0.0..1.0).contains(&max_correlation)
        {
            return Err(Error::InvalidParameter {
                name: "innovation monitor".into(),
                reason: format!(
                    "windows must be positive, the gap non-negative and the correlation limit in [0, 1) \
                     (window {window}, pair window {pair_window}, gap {max_pair_gap}, limit {max_correlation})"
                ),
            });
        }
        Ok(Self {
            window,
            pair_window,
            max_pair_gap,
            min_pairs,
            max_correlation,
            ..Self::default()
        })
    }

    /// Adds one measurement of landmark `landmark` at `time` (`None`: unstamped, never
    /// paired) with normalised innovation `normalised` ($\nu_i/\sqrt{S_{ii}}$), $\epsilon$ = `nis`
    /// and `dof` degrees of freedom. Non-finite values are skipped.
    pub fn record(
        &mut self,
        landmark: usize,
        time: Option<f64>,
        normalised: Vector2<f64>,
        nis: f64,
        dof: u32,
    ) {
        if !(nis.is_finite() && nis >= 0.0) || dof == 0 || !normalised.iter().all(|v| v.is_finite())
        {
            return;
        }
        self.count += 1;
        let value = nis / f64::from(dof);
        self.nis.push_back(value);
        self.nis_sum += value;
        if self.nis.len() > self.window
            && let Some(old) = self.nis.pop_front()
        {
            self.nis_sum -= old;
        }
        let Some(t) = time.filter(|t| t.is_finite()) else {
            return;
        };
        if let Some((t0, z0)) = self.last.insert(landmark, (t, normalised))
            && t >= t0
            && t - t0 < self.max_pair_gap
        {
            let pair = (
                normalised.dot(&z0),
                0.5 * (normalised.norm_squared() + z0.norm_squared()),
            );
            self.pairs.push_back(pair);
            self.pair_sums.0 += pair.0;
            self.pair_sums.1 += pair.1;
            if self.pairs.len() > self.pair_window
                && let Some(old) = self.pairs.pop_front()
            {
                self.pair_sums.0 -= old.0;
                self.pair_sums.1 -= old.1;
            }
        }
    }

    /// How many measurements were recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// $\bar\epsilon / d$ over the window, or 1 before the first measurement.
    pub fn mean_normalised_nis(&self) -> f64 {
        if self.nis.is_empty() {
            1.0
        } else {
            // Recomputed rather than kept as a running sum's drift would be.
            self.nis.iter().sum::<f64>() / self.nis.len() as f64
        }
    }

    /// $\hat\rho$, or 0 with fewer than `min_pairs` pairs.
    pub fn correlation(&self) -> f64 {
        if self.pairs.len() < self.min_pairs.max(1) || self.pair_sums.1 <= 0.0 {
            return 0.0;
        }
        (self.pair_sums.0 / self.pair_sums.1).clamp(0.0, self.max_correlation)
    }

    /// $\hat\lambda$: the factor on the position covariance of the calibrated disk, at least 1.
    pub fn disk_scale(&self) -> f64 {
        let rho = self.correlation();
        (self.mean_normalised_nis() * (1.0 + rho) / (1.0 - rho)).max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn estimates_scale_and_correlation_of_ar1_innovations() {
        let n = Normal::new(0.0, 1.0).unwrap();
        for (rho, sigma) in [(0.0, 1.0), (0.5, 1.0), (0.9, 1.5)] {
            let mut rng = StdRng::seed_from_u64(7);
            let mut m = InnovationMonitor::new(2000, 4000, 2.0, 20, 0.95).unwrap();
            let mut z = Vector2::new(n.sample(&mut rng), n.sample(&mut rng));
            for k in 0..8000 {
                let e = Vector2::new(n.sample(&mut rng), n.sample(&mut rng));
                z = z * rho + e * (1.0f64 - rho * rho).sqrt();
                let nu = z * sigma;
                m.record(3, Some(f64::from(k) * 0.5), nu, nu.norm_squared(), 2);
            }
            assert!(
                (m.correlation() - rho).abs() < 0.05,
                "{rho}: {}",
                m.correlation()
            );
            let lambda = sigma * sigma;
            assert!(
                (m.mean_normalised_nis() / lambda - 1.0).abs() < 0.2,
                "{}",
                m.mean_normalised_nis()
            );
            let expect = (lambda * (1.0 + rho) / (1.0 - rho)).max(1.0);
            assert!(
                (m.disk_scale() / expect - 1.0).abs() < 0.4,
                "{} vs {expect}",
                m.disk_scale()
            );
        }
    }

    #[test]
    fn windows_gaps_and_bad_values() {
        let mut m = InnovationMonitor::new(10, 10, 1.0, 2, 0.95).unwrap();
        for k in 0..100 {
            m.record(0, Some(f64::from(k) * 2.0), Vector2::new(1.0, 1.0), 2.0, 2);
        }
        // Sightings 2 s apart are beyond the 1 s gap: no pairs, no correlation.
        assert_eq!(m.correlation(), 0.0);
        for k in 0..10 {
            m.record(
                0,
                Some(200.0 + f64::from(k) * 0.1),
                Vector2::new(1.0, 1.0),
                6.0,
                2,
            );
        }
        // The window holds only the last ten, all ε/d = 3; perfectly correlated pairs clip.
        assert!((m.mean_normalised_nis() - 3.0).abs() < 1e-12);
        assert_eq!(m.correlation(), 0.95);
        assert!((m.disk_scale() - 3.0 * 39.0).abs() < 1e-9);
        m.record(0, None, Vector2::new(f64::NAN, 0.0), 1.0, 2);
        m.record(0, None, Vector2::zeros(), f64::INFINITY, 2);
        assert_eq!(m.count(), 110);
        assert!(InnovationMonitor::new(0, 1, 1.0, 1, 0.5).is_err());
        assert!(InnovationMonitor::new(1, 1, f64::NAN, 1, 0.5).is_err());
        assert!(InnovationMonitor::new(1, 1, 1.0, 1, 1.0).is_err());
    }
}

//! Settings of [`EkfSlam`](super::EkfSlam).

use super::association::AssociationMode;
use super::disk::chi_squared_2_quantile;
use crate::error::{Error, Result};

/// How [`EkfSlam`](super::EkfSlam) associates and gates measurements.
///
/// The two probabilities become thresholds on the squared Mahalanobis distance
/// $d^2 = \nu^\top S^{-1} \nu$ of a measurement's innovation through the $\chi^2_2$ quantile:
/// $d^2 \le \chi^2_2(p_{\text{gate}})$ fuses; $d^2 > \chi^2_2(p_{\text{new}})$ to every landmark
/// starts a new one (nearest-neighbour mode); anything between is reported as gated out.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SlamOptions {
    /// How measurements find their landmark. Default [`AssociationMode::KnownIds`].
    pub association: AssociationMode,
    /// Validation-gate probability $p_{\text{gate}}$. Default 0.99 ($\chi^2_2 \approx 9.21$).
    pub gate_probability: f64,
    /// New-landmark probability $p_{\text{new}} \ge p_{\text{gate}}$. Default 0.9999
    /// ($\chi^2_2 \approx 18.4$).
    pub new_landmark_probability: f64,
    /// Whether measurements may add landmarks to the map. Default `true`. With `false`, in
    /// known-id mode an id the map does not hold is an error
    /// ([`Error::UnknownLandmark`]); in nearest-neighbour mode an unmatched measurement is
    /// gated out. Use it with [`EkfSlam::insert_landmark`](super::EkfSlam::insert_landmark)
    /// for a map given in advance.
    pub create_landmarks: bool,
    /// Whether the validation gate also applies to measurements with known ids (outlier
    /// rejection, one observation at a time: the rest of the batch is still fused). Default
    /// `false`: a known id is trusted.
    pub gate_known_ids: bool,
    /// Where the update linearises the sensor. Default [`Linearization::Current`].
    pub linearization: Linearization,
    /// The oldest a measurement may be, relative to the filter's clock, and still be fused by
    /// [`EkfSlam::update_at`](super::EkfSlam::update_at), in seconds. Default 0.5.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_float"))]
    pub max_measurement_lag: f64,
}

/// The point at which [`EkfSlam`](super::EkfSlam) evaluates its Jacobians.
///
/// A standard EKF re-linearises at each new estimate. In SLAM that makes the linearised
/// system observable in directions the real one is not (the global heading and position): the
/// filter gains information it cannot have, its heading variance collapses and it becomes
/// overconfident (Huang, Mourikis and Roumeliotis, "Analysis and improvement of the
/// consistency of extended Kalman filter based SLAM", ICRA 2008).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Linearization {
    /// Jacobians at the current estimate (the textbook EKF).
    #[default]
    Current,
    /// First-estimates Jacobians (FEJ-EKF): a landmark's measurement Jacobians use the
    /// landmark's first estimate (from its creation or insertion) and the robot's pose as last
    /// predicted, $\hat x_{k|k-1}$; the propagation Jacobian uses the predicted displacement,
    /// $F = I + \begin{pmatrix}0 & 0 & -(\hat y_{k+1|k} - \hat y_{k|k-1})\\\\ 0 & 0 & \hat x_{k+1|k} - \hat x_{k|k-1}\\\\ 0 & 0 & 0\end{pmatrix}$.
    /// The innovation itself is still taken at the current estimate. With these choices the
    /// linearised SLAM system keeps the three unobservable directions of the real one.
    FirstEstimates,
}

impl Default for SlamOptions {
    fn default() -> Self {
        Self {
            association: AssociationMode::KnownIds,
            gate_probability: 0.99,
            new_landmark_probability: 0.9999,
            create_landmarks: true,
            gate_known_ids: false,
            linearization: Linearization::Current,
            max_measurement_lag: 0.5,
        }
    }
}

impl SlamOptions {
    /// The defaults with nearest-neighbour association.
    pub fn nearest_neighbour() -> Self {
        Self {
            association: AssociationMode::NearestNeighbour,
            ..Self::default()
        }
    }

    /// The two $\chi^2_2$ thresholds (gate, new landmark), after checking
    /// $0 < p_{\text{gate}} \le p_{\text{new}} < 1$.
    pub(crate) fn thresholds(&self) -> Result<(f64, f64)> {
        let gate = chi_squared_2_quantile(self.gate_probability)?;
        let new = chi_squared_2_quantile(self.new_landmark_probability)?;
        if self.max_measurement_lag.is_nan() || self.max_measurement_lag < 0.0 {
            return Err(Error::InvalidParameter {
                name: "max_measurement_lag".into(),
                reason: format!(
                    "must be a non-negative number, got {}",
                    self.max_measurement_lag
                ),
            });
        }
        if self.new_landmark_probability < self.gate_probability {
            return Err(Error::InvalidParameter {
                name: "new_landmark_probability".into(),
                reason: format!(
                    "must be at least gate_probability ({} < {})",
                    self.new_landmark_probability, self.gate_probability
                ),
            });
        }
        Ok((gate, new))
    }
}

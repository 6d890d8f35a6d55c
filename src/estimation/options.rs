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
    /// rejection). Default `false`: a known id is trusted.
    pub gate_known_ids: bool,
}

impl Default for SlamOptions {
    fn default() -> Self {
        Self {
            association: AssociationMode::KnownIds,
            gate_probability: 0.99,
            new_landmark_probability: 0.9999,
            create_landmarks: true,
            gate_known_ids: false,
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

//! Data association: which landmark a measurement belongs to, and what the update did with it.

/// How measurements are matched to landmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AssociationMode {
    /// Every [`Observation`](super::Observation) carries the landmark's id; the first
    /// measurement of an id creates its landmark (unless
    /// [`SlamOptions::create_landmarks`](super::SlamOptions::create_landmarks) is off).
    #[default]
    KnownIds,
    /// Ids are ignored. Each measurement goes to the landmark of smallest squared Mahalanobis
    /// distance $d^2 = \nu^\top S^{-1}\nu$ if that is within the validation gate, starts a new
    /// landmark if even the nearest is beyond the new-landmark threshold, and is gated out
    /// otherwise. Measurements are processed in order, so a landmark created by one
    /// measurement can take later ones of the same batch.
    NearestNeighbour,
}

/// What [`EkfSlam::update`](super::EkfSlam::update) did with one observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Association {
    /// Fused into the estimate of landmark `landmark` (an index into the map), at squared
    /// Mahalanobis distance `distance_squared`.
    Fused {
        /// Map index of the landmark.
        landmark: usize,
        /// $\nu^\top S^{-1}\nu$ of the innovation (before the update).
        distance_squared: f64,
    },
    /// Started a new landmark with map index `landmark`.
    Created {
        /// Map index of the new landmark.
        landmark: usize,
    },
    /// Not used: too far from every landmark to be fused, not far enough (or not allowed) to
    /// start a new one.
    GatedOut {
        /// The nearest landmark, if the map held any usable one.
        nearest: Option<usize>,
        /// Its squared Mahalanobis distance (infinite if there was none).
        distance_squared: f64,
    },
}

/// The outcome of one [`EkfSlam::update`](super::EkfSlam::update): one [`Association`] per
/// observation, in input order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UpdateReport {
    /// `associations[i]` is what happened to observation `i`.
    pub associations: Vec<Association>,
}

impl UpdateReport {
    /// Indices of the observations fused into existing landmarks.
    pub fn fused(&self) -> Vec<usize> {
        self.indices(|a| matches!(a, Association::Fused { .. }))
    }

    /// Indices of the observations that created landmarks.
    pub fn created(&self) -> Vec<usize> {
        self.indices(|a| matches!(a, Association::Created { .. }))
    }

    /// Indices of the observations that were gated out.
    pub fn gated_out(&self) -> Vec<usize> {
        self.indices(|a| matches!(a, Association::GatedOut { .. }))
    }

    fn indices(&self, keep: impl Fn(&Association) -> bool) -> Vec<usize> {
        self.associations
            .iter()
            .enumerate()
            .filter(|(_, a)| keep(a))
            .map(|(i, _)| i)
            .collect()
    }
}

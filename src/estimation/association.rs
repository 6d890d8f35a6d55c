//! Data association: which landmark a measurement belongs to, and what the update did with it.

/// How measurements are matched to landmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    /// Not used because its id is one the filter was told to ignore
    /// ([`EkfSlam::ignore_ids`](super::EkfSlam::ignore_ids)): another robot's marker, a known
    /// misread.
    Ignored,
    /// Not used because the observation itself could not be: see [`Rejection`]. The rest of
    /// the batch is processed as if it were absent.
    Rejected(Rejection),
}

/// Why an observation was [rejected](Association::Rejected).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Rejection {
    /// A range or bearing that is not finite, or a negative range (what the sensor model's
    /// [`validate_measurement`](super::ObservationModel::validate_measurement) refuses).
    InvalidMeasurement,
    /// Known-id association, but the observation has no id.
    MissingId,
    /// Known-id association, landmark creation off, and the map holds no landmark with this id.
    UnknownLandmark,
    /// The innovation covariance was not positive definite or something was not finite (e.g. a
    /// landmark estimated at the sensor's position).
    SingularInnovation,
    /// Stamped before the filter's time by more than
    /// [`SlamOptions::max_measurement_lag`](super::SlamOptions::max_measurement_lag).
    TooLate,
}

/// The outcome of one [`EkfSlam::update`](super::EkfSlam::update): one [`Association`] per
/// observation, in input order.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UpdateReport {
    /// `associations[i]` is what happened to observation `i`.
    pub associations: Vec<Association>,
    /// How the filter's clock moved to the batch's stamp
    /// ([`EkfSlam::update_at`](super::EkfSlam::update_at)); `None` for an unstamped
    /// [`update`](super::EkfSlam::update).
    pub advance: Option<Advance>,
}

/// How [`EkfSlam::predict_to`](super::EkfSlam::predict_to) (and the stamped calls built on
/// it) moved the filter's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Advance {
    /// The first stamp: the clock starts here, nothing is predicted.
    Started,
    /// Predicted over `dt` seconds with the held control.
    Predicted {
        /// The step, seconds (> 0).
        dt: f64,
    },
    /// The stamp equals the clock: nothing to predict (repeated stamps in a log).
    Repeated,
    /// The stamp is `lag` seconds before the clock (out of order): nothing is predicted
    /// backwards. A control is held from now on; a measurement is fused with the lag's extra
    /// uncertainty, or rejected past the lag limit.
    Late {
        /// How far behind the clock, seconds (> 0).
        lag: f64,
    },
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

    /// Indices of the observations that were ignored by id.
    pub fn ignored(&self) -> Vec<usize> {
        self.indices(|a| matches!(a, Association::Ignored))
    }

    /// Indices of the rejected observations, with the reason.
    pub fn rejected(&self) -> Vec<(usize, Rejection)> {
        self.associations
            .iter()
            .enumerate()
            .filter_map(|(i, a)| match a {
                Association::Rejected(r) => Some((i, *r)),
                _ => None,
            })
            .collect()
    }

    /// How many observations changed the state (fused or created a landmark).
    pub fn used(&self) -> usize {
        self.associations
            .iter()
            .filter(|a| matches!(a, Association::Fused { .. } | Association::Created { .. }))
            .count()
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

//! The crate's single error type.

use thiserror::Error as ThisError;

/// Everything that can go wrong when calling into this crate.
///
/// Each variant names one kind of bad input or numerical failure, and its message names the
/// value or index that was wrong. Functions that return an `Error` leave every value the caller
/// owns as it was before the call.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// A coordinate, parameter or measurement was NaN or infinite.
    #[error("{what} is not finite (got {value})")]
    NonFinite {
        /// What the value was, e.g. `"vertex 2 x"` or `"control v"`.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A quantity that must be strictly positive (a tolerance, a time step, a variance) was not.
    #[error("{what} must be positive (got {value})")]
    NonPositive {
        /// What the value was.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A quantity that must not be negative (a radius, a density) was negative.
    #[error("{what} must not be negative (got {value})")]
    Negative {
        /// What the value was.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A polygon had fewer than three distinct, non-collinear vertices.
    #[error("a polygon needs at least 3 distinct non-collinear vertices (got {count})")]
    TooFewVertices {
        /// How many usable vertices were left after removing repeats and collinear points.
        count: usize,
    },
    /// A polygon turned the wrong way at a vertex.
    #[error("the polygon is not convex at vertex {index}")]
    NonConvex {
        /// Index of the vertex, in the caller's input order.
        index: usize,
    },
    /// A region of zero area (all vertices on one line).
    #[error("the region is degenerate: its area is {area}")]
    DegenerateRegion {
        /// The (near-zero) area found.
        area: f64,
    },
    /// Two robots share one position, so no cell can separate them.
    #[error("robots {first} and {second} are at the same point ({x}, {y})")]
    CoincidentRobots {
        /// The lower index.
        first: usize,
        /// The higher index.
        second: usize,
        /// Shared x coordinate.
        x: f64,
        /// Shared y coordinate.
        y: f64,
    },
    /// A robot's centre lies outside the region.
    #[error("robot {index} at ({x}, {y}) lies outside the region")]
    OutsideRegion {
        /// Index of the robot.
        index: usize,
        /// x coordinate of the centre.
        x: f64,
        /// y coordinate of the centre.
        y: f64,
    },
    /// No robots were given.
    #[error("the team is empty")]
    EmptyTeam,
    /// An index did not name an item of a collection.
    #[error("index {index} is out of range for {len} {what}")]
    IndexOutOfRange {
        /// What was indexed, e.g. `"robots"`.
        what: String,
        /// The index given.
        index: usize,
        /// The number of items.
        len: usize,
    },
    /// Two inputs that must match in size did not.
    #[error("{what}: expected {expected} items, got {got}")]
    DimensionMismatch {
        /// What was mismatched.
        what: String,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A density evaluated to a negative or non-finite value.
    #[error("the density is {value} at ({x}, {y}); it must be finite and non-negative")]
    InvalidDensity {
        /// x coordinate of the evaluation point.
        x: f64,
        /// y coordinate of the evaluation point.
        y: f64,
        /// The value returned.
        value: f64,
    },
    /// A matrix that must be symmetric positive (semi-)definite was not.
    #[error("{what} is not symmetric positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
    },
    /// The innovation covariance of a measurement update could not be inverted.
    #[error("the innovation covariance of observation {index} is singular")]
    SingularInnovation {
        /// Index of the observation in the batch.
        index: usize,
    },
    /// An observation named a landmark id the map does not hold, where ids must be known.
    #[error("observation {index} names unknown landmark id {id}")]
    UnknownLandmark {
        /// Index of the observation in the batch.
        index: usize,
        /// The landmark id.
        id: usize,
    },
    /// A parameter was outside its allowed range.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A message from another robot had a field out of its domain.
    #[error("message from robot {robot}: {field} {reason}")]
    InvalidMessage {
        /// The robot the message claims to come from.
        robot: u32,
        /// The field that was wrong.
        field: String,
        /// Why.
        reason: String,
    },
    /// Bytes that should hold a message could not be decoded.
    #[error("cannot decode {what}: {reason}")]
    Decode {
        /// What was being decoded.
        what: String,
        /// Why it failed (truncated, unknown version, malformed field…).
        reason: String,
    },
    /// A transport (a pub/sub session) failed.
    #[error("transport {what}: {reason}")]
    Transport {
        /// The operation that failed.
        what: String,
        /// The transport's own message.
        reason: String,
    },
    /// A figure could not be drawn or its file not written (the `plot` feature).
    #[error("cannot write the figure {path}: {reason}")]
    Plot {
        /// The file the figure was for.
        path: String,
        /// What failed (the I/O or drawing error's message).
        reason: String,
    },
    /// An iterative computation did not reach its requested accuracy.
    #[error("{what} did not converge: {reason}")]
    NoConvergence {
        /// The computation.
        what: String,
        /// What limit was reached.
        reason: String,
    },
}

/// Shorthand for `Result<T, coverage_control::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Fails with [`Error::NonFinite`] unless `value` is finite.
pub(crate) fn ensure_finite(what: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            what: what.into(),
            value,
        })
    }
}

#[allow(dead_code)] // used by later layers
/// Fails with [`Error::NonFinite`] or [`Error::NonPositive`] unless `value` is finite and > 0.
pub(crate) fn ensure_positive(what: impl Into<String>, value: f64) -> Result<f64> {
    // The name becomes a `String` only on failure: these checks run every step.
    if value.is_finite() && value > 0.0 {
        return Ok(value);
    }
    let what = what.into();
    let value = ensure_finite(what.clone(), value)?;
    Err(Error::NonPositive { what, value })
}

#[allow(dead_code)] // used by later layers
/// Fails with [`Error::NonFinite`] or [`Error::Negative`] unless `value` is finite and ≥ 0.
pub(crate) fn ensure_non_negative(what: impl Into<String>, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        return Ok(value);
    }
    let what = what.into();
    let value = ensure_finite(what.clone(), value)?;
    Err(Error::Negative { what, value })
}

/// Fails with [`Error::NonFinite`] unless both coordinates of a point are finite.
pub(crate) fn ensure_finite_point(
    what: impl Into<String>,
    p: &nalgebra::Point2<f64>,
) -> Result<()> {
    if p.x.is_finite() && p.y.is_finite() {
        return Ok(());
    }
    let what = what.into();
    ensure_finite(format!("{what} x"), p.x)?;
    ensure_finite(format!("{what} y"), p.y)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_value() {
        let e = ensure_positive("tolerance", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "tolerance must be positive (got -1)");
        let e = ensure_finite("vertex 2 x", f64::NAN).unwrap_err();
        assert!(e.to_string().contains("vertex 2 x"));
        assert!(ensure_non_negative("radius", 0.0).is_ok());
        assert!(matches!(
            ensure_non_negative("radius", -0.5),
            Err(Error::Negative { .. })
        ));
    }
}

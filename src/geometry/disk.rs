//! Uncertainty disks: where a robot may be.

use nalgebra::Point2;

use crate::error::{Result, ensure_finite_point, ensure_non_negative};

/// A closed disk $D = \lbrace q : |q - c| \le r\rbrace $: a robot's estimated position $c$ and a radius $r$
/// that holds its true position (with the confidence the estimator chose).
///
/// ```
/// use coverage_control::geometry::Disk;
/// use nalgebra::Point2;
///
/// let d = Disk::new(Point2::new(1.0, 2.0), 0.25)?;
/// assert_eq!(d.radius(), 0.25);
/// assert!(Disk::new(Point2::new(1.0, 2.0), -0.1).is_err());
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "serde_repr::DiskData", into = "serde_repr::DiskData")
)]
pub struct Disk {
    center: Point2<f64>,
    radius: f64,
}

impl Disk {
    /// A disk of centre `center` and radius `radius` ≥ 0 (zero: a point known exactly).
    ///
    /// Fails with [`Error::NonFinite`](crate::Error::NonFinite) for a NaN or infinite
    /// coordinate or radius and [`Error::Negative`](crate::Error::Negative) for a negative
    /// radius.
    pub fn new(center: Point2<f64>, radius: f64) -> Result<Self> {
        // Build the error messages only on failure: every step makes a disk per robot.
        if !(center.x.is_finite() && center.y.is_finite() && radius.is_finite() && radius >= 0.0) {
            ensure_finite_point("disk centre", &center)?;
            ensure_non_negative("disk radius", radius)?;
        }
        Ok(Self { center, radius })
    }

    /// The centre: the estimated position.
    pub fn center(&self) -> Point2<f64> {
        self.center
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Whether `p` lies in the closed disk.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        (p - self.center).norm() <= self.radius
    }
}

/// The plain form a [`Disk`] is written in and read back through [`Disk::new`].
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Point2;

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct DiskData {
        center: Point2<f64>,
        radius: f64,
    }

    impl From<super::Disk> for DiskData {
        fn from(d: super::Disk) -> Self {
            Self {
                center: d.center,
                radius: d.radius,
            }
        }
    }

    impl TryFrom<DiskData> for super::Disk {
        type Error = crate::Error;

        fn try_from(d: DiskData) -> crate::Result<Self> {
            Self::new(d.center, d.radius)
        }
    }
}

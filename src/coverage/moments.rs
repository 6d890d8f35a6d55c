//! Mass, first and second moments of a density over a region.

use std::iter::Sum;
use std::ops::{Add, AddAssign};

use nalgebra::{Point2, Vector2};

use crate::error::{Error, Result, ensure_finite, ensure_finite_point, ensure_non_negative};

/// The moments of a density φ over a region W:
/// mass $m = \int_W \varphi$, first moment $M_1 = \int_W q\thinspace \varphi$ and polar second moment
/// $J = \int_W |q|^2 \varphi$.
///
/// Stored as mass, first moment and the *central* second moment $\int_W |q - c|^2\varphi$
/// about the centroid $c = M_1/m$, so that the cost about a point near the centroid,
/// $J - 2p\cdot M_1 + |p|^2 m = \int_W |q-c|^2\varphi + m|p - c|^2$, loses no digits to
/// cancellation even far from the origin. Moments of disjoint regions add
/// ([`Add`], by the parallel-axis theorem).
///
/// ```
/// use coverage_control::coverage::{Moments, Uniform, moments};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let square = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 2.0))?;
/// let m: Moments = moments(&square, &Uniform::new())?;
/// assert!((m.mass() - 4.0).abs() < 1e-12);
/// assert_eq!(m.centroid(), Some(Point2::new(1.0, 1.0)));
/// // ∫|q − c|² over a 2×2 square is 4·(2² + 2²)/12.
/// assert!((m.cost_about(&Point2::new(1.0, 1.0)) - 32.0 / 12.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "serde_repr::MomentsData", into = "serde_repr::MomentsData")
)]
pub struct Moments {
    mass: f64,
    first: Vector2<f64>,
    central: f64,
}

impl Moments {
    /// The moments of an empty region, or of a zero density: all zero.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Moments from mass $m$, centroid $c$ and central second moment $\int|q-c|^2\varphi$.
    ///
    /// Fails with [`Error::NonFinite`] or [`Error::Negative`] for a non-finite input or a
    /// negative mass or central moment. With zero mass the result is [`Moments::zero`].
    pub fn from_central(mass: f64, centroid: Point2<f64>, central_second: f64) -> Result<Self> {
        // The checks build their message only on failure: this runs once per triangle.
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(mass) && ok(central_second) && centroid.x.is_finite() && centroid.y.is_finite()) {
            ensure_non_negative("mass", mass)?;
            ensure_finite_point("centroid", &centroid)?;
            ensure_non_negative("central second moment", central_second)?;
        }
        if mass == 0.0 {
            return Ok(Self::zero());
        }
        Ok(Self {
            mass,
            first: centroid.coords * mass,
            central: central_second,
        })
    }

    /// Moments from mass $m$, first moment $M_1$ and polar second moment $J$ about the origin.
    ///
    /// The central moment is recovered as $J - |M_1|^2/m$ (clamped at 0), which loses
    /// precision for regions far from the origin; prefer [`Moments::from_central`].
    /// Fails like [`Moments::from_central`], and with [`Error::InvalidParameter`] when
    /// $J < |M_1|^2/m$ beyond rounding (no density has such moments).
    pub fn from_raw(mass: f64, first: Vector2<f64>, second: f64) -> Result<Self> {
        ensure_non_negative("mass", mass)?;
        ensure_finite("first moment x", first.x)?;
        ensure_finite("first moment y", first.y)?;
        ensure_non_negative("second moment", second)?;
        if mass == 0.0 {
            return Ok(Self::zero());
        }
        let central = second - first.norm_squared() / mass;
        if central < -1e-12 * second.max(f64::MIN_POSITIVE) {
            return Err(Error::InvalidParameter {
                name: "second moment".into(),
                reason: format!("{second} is below |M1|²/m = {}", second - central),
            });
        }
        Ok(Self {
            mass,
            first,
            central: central.max(0.0),
        })
    }

    /// Mass $m = \int_W \varphi$.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// First moment $M_1 = \int_W q\thinspace \varphi$.
    pub fn first_moment(&self) -> Vector2<f64> {
        self.first
    }

    /// Polar second moment about the origin, $J = \int_W |q|^2\varphi$.
    pub fn second_moment(&self) -> f64 {
        if self.mass == 0.0 {
            0.0
        } else {
            self.central + self.first.norm_squared() / self.mass
        }
    }

    /// Polar second moment about the centroid, $\int_W |q - c|^2\varphi$ (0 for zero mass).
    pub fn central_second_moment(&self) -> f64 {
        self.central
    }

    /// Centroid $c = M_1 / m$; `None` when the mass is zero (never NaN).
    pub fn centroid(&self) -> Option<Point2<f64>> {
        if self.mass > 0.0 {
            Some(Point2::from(self.first / self.mass))
        } else {
            None
        }
    }

    /// $\int_W |q - p|^2 \varphi = J - 2p\cdot M_1 + |p|^2 m$, evaluated in the stable form
    /// $\int_W|q-c|^2\varphi + m|p-c|^2$ (0 for zero mass).
    pub fn cost_about(&self, p: &Point2<f64>) -> f64 {
        match self.centroid() {
            Some(c) => self.central + self.mass * (p - c).norm_squared(),
            None => 0.0,
        }
    }
}

impl Add for Moments {
    type Output = Moments;

    /// Moments of the union of two regions with disjoint interiors.
    fn add(self, other: Moments) -> Moments {
        let (ca, cb) = match (self.centroid(), other.centroid()) {
            (None, _) => return other,
            (_, None) => return self,
            (Some(a), Some(b)) => (a, b),
        };
        let mass = self.mass + other.mass;
        let first = self.first + other.first;
        let c = Point2::from(first / mass);
        Moments {
            mass,
            first,
            central: self.central
                + other.central
                + self.mass * (ca - c).norm_squared()
                + other.mass * (cb - c).norm_squared(),
        }
    }
}

impl AddAssign for Moments {
    fn add_assign(&mut self, other: Moments) {
        *self = *self + other;
    }
}

impl Sum for Moments {
    fn sum<I: Iterator<Item = Moments>>(iter: I) -> Moments {
        iter.fold(Moments::zero(), Add::add)
    }
}

/// Moments from sums [∫φ, ∫φ·dx, ∫φ·dy, ∫φ·|d|²] with d = q − `origin`.
pub(crate) fn from_local_sums(origin: Point2<f64>, sums: [f64; 4]) -> Result<Moments> {
    let [m, fx, fy, s] = sums;
    if !(m > 0.0) {
        return Ok(Moments::zero());
    }
    let d = Vector2::new(fx, fy) / m;
    Moments::from_central(m, origin + d, (s - m * d.norm_squared()).max(0.0))
}

/// Signed accumulation of triangle moments about a fixed reference point o, so that a fan
/// whose triangles have either orientation sums correctly; converted to [`Moments`] at the end.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FanAccumulator {
    origin: Point2<f64>,
    mass: f64,
    first: Vector2<f64>,
    second: f64,
}

impl FanAccumulator {
    pub(crate) fn new(origin: Point2<f64>) -> Self {
        Self {
            origin,
            mass: 0.0,
            first: Vector2::zeros(),
            second: 0.0,
        }
    }

    /// Adds (`sign` = 1) or removes (`sign` = −1) one piece's moments.
    pub(crate) fn add(&mut self, piece: &Moments, sign: f64) {
        if let Some(c) = piece.centroid() {
            let d = c - self.origin;
            self.mass += sign * piece.mass;
            self.first += d * (sign * piece.mass);
            self.second += sign * (piece.central + piece.mass * d.norm_squared());
        }
    }

    pub(crate) fn finish(self) -> Moments {
        if self.mass <= 0.0 {
            return Moments::zero();
        }
        let local_centroid = self.first / self.mass;
        let central = (self.second - self.first.dot(&local_centroid)).max(0.0);
        Moments {
            mass: self.mass,
            first: (self.origin.coords + local_centroid) * self.mass,
            central,
        }
    }
}

/// The plain form [`Moments`] are written in, read back with their invariants checked.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Vector2;

    use crate::error::{Error, ensure_finite, ensure_non_negative};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct MomentsData {
        mass: f64,
        first_moment: Vector2<f64>,
        central_second_moment: f64,
    }

    impl From<super::Moments> for MomentsData {
        fn from(m: super::Moments) -> Self {
            Self {
                mass: m.mass,
                first_moment: m.first,
                central_second_moment: m.central,
            }
        }
    }

    impl TryFrom<MomentsData> for super::Moments {
        type Error = Error;

        /// Exactly the moments written (no centroid round trip), once finite, with a mass and
        /// a central moment ≥ 0, and all zero when the mass is.
        fn try_from(m: MomentsData) -> crate::Result<Self> {
            ensure_non_negative("mass", m.mass)?;
            ensure_finite("first moment x", m.first_moment.x)?;
            ensure_finite("first moment y", m.first_moment.y)?;
            ensure_non_negative("central second moment", m.central_second_moment)?;
            if m.mass == 0.0
                && (m.first_moment != Vector2::zeros() || m.central_second_moment != 0.0)
            {
                return Err(Error::InvalidParameter {
                    name: "moments".into(),
                    reason: "zero mass with a non-zero first or second moment".into(),
                });
            }
            Ok(Self {
                mass: m.mass,
                first: m.first_moment,
                central: m.central_second_moment,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adding_matches_raw_moments() {
        let a = Moments::from_raw(2.0, Vector2::new(2.0, 4.0), 30.0).unwrap();
        let b = Moments::from_raw(1.0, Vector2::new(-1.0, 0.5), 4.0).unwrap();
        let s = a + b;
        assert!((s.mass() - 3.0).abs() < 1e-14);
        assert!((s.first_moment() - Vector2::new(1.0, 4.5)).norm() < 1e-14);
        assert!((s.second_moment() - 34.0).abs() < 1e-12);
        assert_eq!(a + Moments::zero(), a);
        let p = Point2::new(0.3, -0.7);
        let raw = s.second_moment() - 2.0 * p.coords.dot(&s.first_moment())
            + p.coords.norm_squared() * s.mass();
        assert!((s.cost_about(&p) - raw).abs() < 1e-12);
    }

    #[test]
    fn zero_mass_has_no_centroid() {
        let z = Moments::from_central(0.0, Point2::new(1.0, 1.0), 0.0).unwrap();
        assert_eq!(z.centroid(), None);
        assert_eq!(z.cost_about(&Point2::new(5.0, 5.0)), 0.0);
        assert!(Moments::from_central(-1.0, Point2::origin(), 0.0).is_err());
        assert!(Moments::from_raw(1.0, Vector2::new(3.0, 0.0), 1.0).is_err());
    }
}

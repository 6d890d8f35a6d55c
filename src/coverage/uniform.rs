//! The uniform density φ ≡ w.

use nalgebra::Point2;

use super::density::{Density, Triangle, signed_area2};
use super::moments::Moments;
use crate::error::{Result, ensure_non_negative};

/// The constant density φ(q) = w (w = 1 by default), integrated in closed form.
///
/// Over a triangle with area A and side lengths a, b, c: m = wA, the centroid is the vertex
/// average, and $\int|q-c|^2\varphi = wA(a^2+b^2+c^2)/36$. The tolerance is not used.
///
/// ```
/// use coverage_control::coverage::{Uniform, moments};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let r = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 1.0))?;
/// let m = moments(&r, &Uniform::with_weight(0.5)?)?;
/// assert!((m.mass() - 2.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "serde_repr::UniformData", into = "serde_repr::UniformData")
)]
pub struct Uniform {
    weight: f64,
}

impl Uniform {
    /// φ ≡ 1.
    pub fn new() -> Self {
        Self { weight: 1.0 }
    }

    /// φ ≡ `weight`; [`Error::NonFinite`](crate::Error::NonFinite) or
    /// [`Error::Negative`](crate::Error::Negative) unless finite and ≥ 0.
    pub fn with_weight(weight: f64) -> Result<Self> {
        Ok(Self {
            weight: ensure_non_negative("uniform weight", weight)?,
        })
    }

    /// The constant value w.
    pub fn weight(&self) -> f64 {
        self.weight
    }
}

impl Default for Uniform {
    fn default() -> Self {
        Self::new()
    }
}

impl Density for Uniform {
    fn value(&self, _q: &Point2<f64>) -> f64 {
        self.weight
    }

    fn triangle_moments(&self, t: &Triangle, _rel_tol: f64) -> Result<Moments> {
        let area = 0.5 * signed_area2(t).abs();
        let mass = self.weight * area;
        let centroid = Point2::from((t[0].coords + t[1].coords + t[2].coords) / 3.0);
        let sides2 = (t[0] - t[1]).norm_squared()
            + (t[1] - t[2]).norm_squared()
            + (t[2] - t[0]).norm_squared();
        Moments::from_central(mass, centroid, mass * sides2 / 36.0)
    }
}

/// The plain form a [`Uniform`] is written in, read back through [`Uniform::with_weight`].
#[cfg(feature = "serde")]
mod serde_repr {
    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct UniformData {
        weight: f64,
    }

    impl From<super::Uniform> for UniformData {
        fn from(u: super::Uniform) -> Self {
            Self { weight: u.weight }
        }
    }

    impl TryFrom<UniformData> for super::Uniform {
        type Error = crate::Error;

        fn try_from(u: UniformData) -> crate::Result<Self> {
            Self::with_weight(u.weight)
        }
    }
}

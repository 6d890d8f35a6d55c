//! A sum of Gaussian bumps.

use nalgebra::Point2;

use super::density::{Density, Triangle};
use super::gaussian::Gaussian;
use super::moments::Moments;
use crate::error::{Error, Result};

/// φ(q) = Σₖ φₖ(q), a sum of [`Gaussian`] bumps (each with its own peak weight).
///
/// Moments are the sums of the components' semi-analytic moments, each to the requested
/// relative tolerance, so the sum meets it too.
///
/// ```
/// use coverage_control::coverage::{Density, Gaussian, GaussianMixture};
/// use nalgebra::Point2;
///
/// let phi = GaussianMixture::new(vec![
///     Gaussian::isotropic(Point2::new(2.0, 2.0), 1.0)?,
///     Gaussian::isotropic(Point2::new(8.0, 7.0), 2.0)?.with_weight(0.5)?,
/// ])?;
/// assert!(phi.value(&Point2::new(2.0, 2.0)) > 1.0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::GaussianMixtureData",
        into = "serde_repr::GaussianMixtureData"
    )
)]
pub struct GaussianMixture {
    components: Vec<Gaussian>,
}

impl GaussianMixture {
    /// A mixture of at least one component ([`Error::InvalidParameter`] for none).
    pub fn new(components: Vec<Gaussian>) -> Result<Self> {
        if components.is_empty() {
            return Err(Error::InvalidParameter {
                name: "mixture components".into(),
                reason: "a mixture needs at least one Gaussian".into(),
            });
        }
        Ok(Self { components })
    }

    /// The components.
    pub fn components(&self) -> &[Gaussian] {
        &self.components
    }
}

impl Density for GaussianMixture {
    fn value(&self, q: &Point2<f64>) -> f64 {
        self.components.iter().map(|g| g.value(q)).sum()
    }

    fn triangle_moments(&self, t: &Triangle, rel_tol: f64) -> Result<Moments> {
        let mut total = Moments::zero();
        for g in &self.components {
            total += g.triangle_moments(t, rel_tol)?;
        }
        Ok(total)
    }

    fn polygon_moments(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<Moments> {
        let mut total = Moments::zero();
        for g in &self.components {
            total += g.polygon_moments(center, boundary, rel_tol)?;
        }
        Ok(total)
    }

    fn polygon_mass(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<f64> {
        let mut total = 0.0;
        for g in &self.components {
            total += g.polygon_mass(center, boundary, rel_tol)?;
        }
        Ok(total)
    }
}

/// The plain form a [`GaussianMixture`] is written in, read back through
/// [`GaussianMixture::new`] (each component validated as a [`Gaussian`]).
#[cfg(feature = "serde")]
mod serde_repr {
    use super::Gaussian;

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct GaussianMixtureData {
        components: Vec<Gaussian>,
    }

    impl From<super::GaussianMixture> for GaussianMixtureData {
        fn from(m: super::GaussianMixture) -> Self {
            Self {
                components: m.components,
            }
        }
    }

    impl TryFrom<GaussianMixtureData> for super::GaussianMixture {
        type Error = crate::Error;

        fn try_from(m: GaussianMixtureData) -> crate::Result<Self> {
            Self::new(m.components)
        }
    }
}

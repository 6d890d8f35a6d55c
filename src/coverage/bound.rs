//! Proposition 1: how far the centroid of an unknown cell can be from a known inner cell's.

use super::density::Density;
use super::integrate::mass;
use super::moments::Moments;
use super::region::StarShaped;
use crate::error::{Result, ensure_non_negative};

/// The Proposition 1 bound $d_m(W)\thinspace (1 - m_U/m_W)$ from the masses of the inner region U
/// and the outer region W, and W's diameter $d_m(W)$ (that of its convex hull).
///
/// For any region V with U ⊆ V ⊆ W and the same density,
/// $|c_V - c_U| \le d_m(W)(1 - m_U/m_W)$: writing V as U plus the rest R,
/// $c_V - c_U = \tfrac{m_R}{m_V}(c_R - c_U)$, both centroids lie in W's convex hull, and
/// $m_R/m_V = 1 - m_U/m_V \le 1 - m_U/m_W$. With U = gVᵢ and W = dgVᵢ it bounds the distance
/// from the guaranteed-cell centroid a robot steers to, to the centroid of its unknown true
/// Voronoi cell. Only masses enter, so W's can come from [`mass`](super::mass), which is
/// cheaper than all its moments.
///
/// Zero masses: when $m_W = 0$ nothing is known about any centroid inside W and the result is
/// the trivial bound $d_m(W)$ (no centroid is then defined, and 0 when W is empty); when
/// $m_U = 0 < m_W$ the formula gives $d_m(W)$ too. The mass ratio is clamped to [0, 1], so
/// rounding can never make the bound negative.
///
/// Fails with [`Error::NonFinite`](crate::Error::NonFinite) or
/// [`Error::Negative`](crate::Error::Negative) for a bad diameter or mass, and with
/// [`Error::InvalidParameter`](crate::Error::InvalidParameter) for an inner mass larger than the
/// outer one beyond rounding (relative 1e-9): the regions cannot then be nested, and the bound
/// would be claimed where it does not hold.
///
/// ```
/// use coverage_control::coverage::centroid_error_bound_from_masses;
///
/// // Half the outer mass known: the centroid can be off by half the outer diameter.
/// assert_eq!(centroid_error_bound_from_masses(1.0, 2.0, 3.0)?, 1.5);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn centroid_error_bound_from_masses(
    inner_mass: f64,
    outer_mass: f64,
    outer_diameter: f64,
) -> Result<f64> {
    let dm = ensure_non_negative("outer diameter", outer_diameter)?;
    let inner_mass = ensure_non_negative("inner mass", inner_mass)?;
    let outer_mass = ensure_non_negative("outer mass", outer_mass)?;
    if inner_mass > outer_mass * (1.0 + 1e-9) + f64::MIN_POSITIVE {
        return Err(crate::Error::InvalidParameter {
            name: "masses".into(),
            reason: format!(
                "inner mass {inner_mass} exceeds outer mass {outer_mass}: the regions are not nested"
            ),
        });
    }
    let ratio = if outer_mass > 0.0 {
        (inner_mass / outer_mass).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Ok(dm * (1.0 - ratio))
}

/// [`centroid_error_bound_from_masses`] with the masses taken from precomputed moments.
pub fn centroid_error_bound_from_moments(
    inner: &Moments,
    outer: &Moments,
    outer_diameter: f64,
) -> Result<f64> {
    centroid_error_bound_from_masses(inner.mass(), outer.mass(), outer_diameter)
}

/// The Proposition 1 bound for nested regions `inner` ⊆ `outer` (e.g. a robot's gV ⊆ dgV
/// cells): integrates both masses with [`mass`](super::mass) and uses `outer`'s
/// [`diameter`](StarShaped::diameter). See [`centroid_error_bound_from_moments`] for the
/// statement and the zero-mass convention.
///
/// Errors as [`mass`](super::mass).
///
/// ```
/// use coverage_control::coverage::{Uniform, centroid_error_bound};
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let inner = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
/// let outer = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let b = centroid_error_bound(&inner, &outer, &Uniform::new())?;
/// assert!((b - 5.0_f64.sqrt() * 0.5).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn centroid_error_bound<U, W, D>(inner: &U, outer: &W, density: &D) -> Result<f64>
where
    U: StarShaped + ?Sized,
    W: StarShaped + ?Sized,
    D: Density + ?Sized,
{
    let mi = mass(inner, density)?;
    let mo = mass(outer, density)?;
    centroid_error_bound_from_masses(mi, mo, outer.diameter())
}

//! The Gaussian bump φ(q) = w exp(−½ (q − μ)ᵀ Σ⁻¹ (q − μ)), integrated semi-analytically.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use nalgebra::{Matrix2, Point2, Vector2};

use super::density::{Density, Triangle, fan_moments};
use super::gaussian_boundary::{self, Assembled, finish};
use super::gaussian_recursion::Wanted;
use super::moments::Moments;
use super::quadrature::{self, GAUSS_WEIGHTS, KRONROD_NODES};
use crate::error::{
    Error, Result, ensure_finite, ensure_finite_point, ensure_non_negative, ensure_positive,
};

/// A Gaussian-shaped weight $\varphi(q) = w\thinspace \exp(-\tfrac12 (q-\mu)^\top\Sigma^{-1}(q-\mu))$
/// with peak value w (1 by default): a weight, not a probability density.
///
/// The paper's $\varphi(q) = \exp(-|q - (2,2)|^2/25)$ is
/// `Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt())`.
///
/// # Integration
/// With Σ = LLᵀ (Cholesky), q = μ + Lz maps each triangle to a triangle in z, where the weight
/// is $e^{-|z|^2/2}$. The z-triangle is cut at its middle vertex into two pieces bounded by
/// straight lines y = lo(x), y = hi(x); in y the integrals of $e^{-y^2/2}$, $y e^{-y^2/2}$ and
/// $y^2e^{-y^2/2}$ have closed forms in erf/erfc (from `libm`, with erfc on the tails so that
/// nothing cancels), and the remaining integral in x is adaptive Gauss–Kronrod (7/15 points)
/// on all six moments at once, to the requested relative tolerance. Short inner intervals use
/// the 7-point Gauss rule instead of the closed forms, which would cancel there.
///
/// ```
/// use coverage_control::coverage::{Density, Gaussian};
/// use nalgebra::{Matrix2, Point2};
///
/// let g = Gaussian::new(Point2::new(1.0, 0.0), Matrix2::new(2.0, 0.5, 0.5, 1.0))?.with_weight(3.0)?;
/// assert!((g.value(&Point2::new(1.0, 0.0)) - 3.0).abs() < 1e-15);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::GaussianData",
        into = "serde_repr::GaussianData"
    )
)]
pub struct Gaussian {
    mean: Point2<f64>,
    chol: Matrix2<f64>,
    inv_chol: Matrix2<f64>,
    weight: f64,
}

impl Gaussian {
    /// An isotropic bump exp(−|q − centre|²/(2σ²)) with peak 1.
    ///
    /// Fails with [`Error::NonFinite`] or [`Error::NonPositive`] for a bad centre or σ.
    pub fn isotropic(center: Point2<f64>, sigma: f64) -> Result<Self> {
        let sigma = ensure_positive("sigma", sigma)?;
        Self::new(center, Matrix2::identity() * (sigma * sigma))
    }

    /// A bump with full covariance Σ (symmetric positive definite) and peak 1.
    ///
    /// Fails with [`Error::NonFinite`] for a non-finite entry and
    /// [`Error::NotPositiveDefinite`] for an asymmetric or not positive definite Σ.
    pub fn new(mean: Point2<f64>, covariance: Matrix2<f64>) -> Result<Self> {
        ensure_finite_point("mean", &mean)?;
        for (k, v) in covariance.iter().enumerate() {
            ensure_finite(format!("covariance entry {k}"), *v)?;
        }
        let not_pd = || Error::NotPositiveDefinite {
            what: "Gaussian covariance".into(),
        };
        let scale = covariance.abs().max();
        if (covariance[(0, 1)] - covariance[(1, 0)]).abs() > 1e-12 * scale {
            return Err(not_pd());
        }
        let sym = (covariance + covariance.transpose()) * 0.5;
        let chol = sym.cholesky().ok_or_else(not_pd)?.l();
        let inv_chol = chol.try_inverse().ok_or_else(not_pd)?;
        if chol[(0, 0)] <= 0.0 || chol[(1, 1)] <= 0.0 || !inv_chol.iter().all(|v| v.is_finite()) {
            return Err(not_pd());
        }
        Ok(Self {
            mean,
            chol,
            inv_chol,
            weight: 1.0,
        })
    }

    /// The same bump with peak value `weight` (≥ 0, finite).
    pub fn with_weight(mut self, weight: f64) -> Result<Self> {
        self.weight = ensure_non_negative("Gaussian weight", weight)?;
        Ok(self)
    }

    /// The centre μ.
    pub fn mean(&self) -> Point2<f64> {
        self.mean
    }

    /// The covariance Σ.
    pub fn covariance(&self) -> Matrix2<f64> {
        self.chol * self.chol.transpose()
    }

    /// The peak value w.
    pub fn weight(&self) -> f64 {
        self.weight
    }
}

impl Density for Gaussian {
    fn value(&self, q: &Point2<f64>) -> f64 {
        let z = self.inv_chol * (q - self.mean);
        self.weight * (-0.5 * z.norm_squared()).exp()
    }

    fn triangle_moments(&self, t: &Triangle, rel_tol: f64) -> Result<Moments> {
        if self.weight == 0.0 {
            return Ok(Moments::zero());
        }
        let z = t.map(|p| self.whiten(&p));
        match whitened_moments(&z, rel_tol)? {
            Some(w) => self.unwhiten(&w),
            None => Ok(Moments::zero()),
        }
    }

    /// One pass over the polygon's edges by Green's theorem; where its error bound
    /// cannot meet `rel_tol`, the triangle fan.
    fn polygon_moments(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<Moments> {
        if self.weight == 0.0 || boundary.len() < 3 {
            return Ok(Moments::zero());
        }
        let found = self
            .whitened_routes(center, boundary, rel_tol, Wanted::All)
            .map(|(a, about)| finish(&a, about));
        match found {
            Some(w) => self.unwhiten(&w),
            None => fan_moments(self, center, boundary, rel_tol),
        }
    }

    fn polygon_mass(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
    ) -> Result<f64> {
        if self.weight == 0.0 || boundary.len() < 3 {
            return Ok(0.0);
        }
        let found = self
            .whitened_routes(center, boundary, rel_tol, Wanted::Mass)
            .map(|(a, _)| a.mass);
        match found {
            Some(m) => Ok(self.weight * self.chol[(0, 0)] * self.chol[(1, 1)] * m),
            None => Ok(fan_moments(self, center, boundary, rel_tol)?.mass()),
        }
    }
}

/// Polygons up to this many vertices are whitened once into a stack buffer; larger ones are
/// whitened vertex by vertex as the routes ask (they read each vertex a few times).
const WHITENED_ON_STACK: usize = 32;

impl Gaussian {
    /// z = L⁻¹(q − μ).
    #[inline]
    pub(crate) fn whiten(&self, q: &Point2<f64>) -> Point2<f64> {
        Point2::from(self.inv_chol * (q - self.mean))
    }

    /// The one-pass routes of [`gaussian_boundary::boundary`] on the whitened polygon (about the point they
    /// return), `None` where none certifies.
    fn whitened_routes(
        &self,
        center: &Point2<f64>,
        boundary: &[Point2<f64>],
        rel_tol: f64,
        wanted: Wanted,
    ) -> Option<(Assembled, Point2<f64>)> {
        let (o, n) = (self.whiten(center), boundary.len());
        if n <= WHITENED_ON_STACK {
            let mut z = [Point2::origin(); WHITENED_ON_STACK];
            for (z, q) in z.iter_mut().zip(boundary) {
                *z = self.whiten(q);
            }
            gaussian_boundary::boundary(n, &|k| z[k], o, rel_tol, wanted)
        } else {
            gaussian_boundary::boundary(n, &|k| self.whiten(&boundary[k]), o, rel_tol, wanted)
        }
    }

    /// Moments of φ from those of e^{−|z|²/2} over the whitened region.
    fn unwhiten(&self, w: &WhitenedMoments) -> Result<Moments> {
        let scale = self.weight * self.chol[(0, 0)] * self.chol[(1, 1)];
        let mass = scale * w.mass;
        if !(mass > 0.0) {
            return Ok(Moments::zero());
        }
        let centroid = self.mean + self.chol * w.centroid.coords;
        let metric = self.chol.transpose() * self.chol;
        let central = scale * (metric.component_mul(&w.central)).sum();
        Moments::from_central(mass, centroid, central.max(0.0))
    }
}

/// Moments of e^{−|z|²/2} over a triangle: mass, centroid and central second-moment matrix.
pub(crate) struct WhitenedMoments {
    pub(crate) mass: f64,
    pub(crate) centroid: Point2<f64>,
    pub(crate) central: Matrix2<f64>,
}

/// A lower bound on $|z|^2$ over the triangle `p`: 0 if the origin may lie in it, else the
/// squared distance to its nearest edge, a little less for rounding.
fn min_norm_squared(p: &[Point2<f64>; 3]) -> f64 {
    let s = [(0, 1), (1, 2), (2, 0)].map(|(i, j)| p[i].coords.perp(&p[j].coords));
    // All of one sign, or a zero: the origin inside or on the boundary (to rounding).
    if s.iter().all(|&c| c >= 0.0) || s.iter().all(|&c| c <= 0.0) {
        return 0.0;
    }
    let to_edge = |a: &Point2<f64>, b: &Point2<f64>| {
        let e = b - a;
        let t = (-a.coords.dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
        (a.coords + e * t).norm_squared()
    };
    let d = to_edge(&p[0], &p[1])
        .min(to_edge(&p[1], &p[2]))
        .min(to_edge(&p[2], &p[0]));
    // NaN (a zero-length edge, whose clamp is NaN) falls back to no relief.
    if d.is_nan() { 0.0 } else { d * (1.0 - 1e-9) }
}

/// `None` for a degenerate triangle or one whose mass underflows to zero.
pub(crate) fn whitened_moments(z: &Triangle, rel_tol: f64) -> Result<Option<WhitenedMoments>> {
    let mut p = *z;
    p.sort_by(|a, b| a.x.total_cmp(&b.x));
    let [p0, p1, p2] = p;
    if !(p2.x > p0.x) {
        return Ok(None);
    }
    // Moments are taken about the vertex average, which keeps them well scaled.
    let a = Point2::from((p0.coords + p1.coords + p2.coords) / 3.0);
    let size = (p2 - p0).norm().max((p1 - p0).norm()).max((p2 - p1).norm());
    let scales = [1.0, size, size, size * size, size * size, size * size];
    let r2max = p0
        .coords
        .norm_squared()
        .max(p1.coords.norm_squared())
        .max(p2.coords.norm_squared());
    // The weight varies over the triangle by at most this factor (largest over smallest):
    // far from the mean both ends are tiny, and only their ratio bounds a piece's share.
    let spread = (0.5 * (r2max - min_norm_squared(&[p0, p1, p2]))).exp();
    // A sliver's area is only known from its coordinates to about 8ε·c·W/(2·area) (c the
    // coordinates' size, W the width): no rule can do better, so the tolerance is floored
    // there. Its share of a cell's moments is at that same rounding level.
    let (u, v) = (p1 - p0, p2 - p0);
    let area2 = (u.x * v.y - u.y * v.x).abs();
    let c = [p0, p1, p2]
        .iter()
        .fold(0.0_f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    let rel_tol = rel_tol.max(16.0 * f64::EPSILON * c.max(1.0) * (p2.x - p0.x) / area2);
    let long = |x: f64| p0.y + (x - p0.x) * ((p2.y - p0.y) / (p2.x - p0.x));
    let mut total = [0.0; 6];
    let mut piece = |x0: f64, x1: f64, short: &dyn Fn(f64) -> f64| -> Result<()> {
        let strip = |x: f64| -> Result<[f64; 6]> {
            let (ya, yb) = (long(x), short(x));
            let (h0, h1, h2) = inner_moments(ya.min(yb), ya.max(yb), a.y);
            let e = (-0.5 * x * x).exp();
            let dx = x - a.x;
            Ok([
                e * h0,
                e * dx * h0,
                e * h1,
                e * dx * dx * h0,
                e * dx * h1,
                e * h2,
            ])
        };
        // The piece is a share f = width/full width of the area, so its integrals are at most
        // f·s times the triangle's, s = e^{(r²max − r²min)/2} the weight's spread over the
        // triangle: it may have that much more relative error, which keeps a sliver's
        // rounding noise (its height is a difference of nearly equal lines) from stalling the
        // rule while the triangle's error stays within rel_tol. (Bounding the spread by
        // e^{r²max/2}, as before, gave no relief far from the mean, where a sliver's noise
        // then stalled the rule: 8.5σ out, a piece 6e-10 wide with a slope of 8e7.)
        let share = (x1 - x0) / (p2.x - p0.x) * spread;
        let tol = (0.5 * rel_tol / share).max(rel_tol);
        let r = quadrature::integrate(strip, x0, x1, tol, scales)?;
        for (t, v) in total.iter_mut().zip(r) {
            *t += v;
        }
        Ok(())
    };
    // A piece is a share (its width / the triangle's) of the area, with weight within the
    // factor `spread` of the rest: one far thinner than the tolerance, or at the rounding
    // level of the x-coordinates, is dropped, since its steep edge would only feed rounding
    // noise to the quadrature (which then cannot converge).
    let negligible = (1e-3 * rel_tol / spread).max(64.0 * f64::EPSILON) * (p2.x - p0.x);
    if p1.x - p0.x > negligible {
        let s = (p1.y - p0.y) / (p1.x - p0.x);
        piece(p0.x, p1.x, &|x| p0.y + (x - p0.x) * s)?;
    }
    if p2.x - p1.x > negligible {
        let s = (p2.y - p1.y) / (p2.x - p1.x);
        piece(p1.x, p2.x, &|x| p1.y + (x - p1.x) * s)?;
    }
    let [m, fx, fy, sxx, sxy, syy] = total;
    if !(m > 0.0) {
        return Ok(None);
    }
    let d = Vector2::new(fx, fy) / m;
    let central = Matrix2::new(sxx, sxy, sxy, syy) - d * d.transpose() * m;
    Ok(Some(WhitenedMoments {
        mass: m,
        centroid: a + d,
        central,
    }))
}

/// ∫_lo^hi (y − a)^k e^{−y²/2} dy for k = 0, 1, 2.
fn inner_moments(lo: f64, hi: f64, a: f64) -> (f64, f64, f64) {
    let d = hi - lo;
    if !(d > 0.0) {
        return (0.0, 0.0, 0.0);
    }
    let reach = 1.0_f64.max(lo.abs()).max(hi.abs());
    if d * reach <= 1.0 {
        // Short interval (in units of the local decay length): the closed forms would cancel,
        // while the 7-point Gauss rule (error ~ (d·reach/2)^14/14! < 1e-15) is exact to
        // rounding for this smooth integrand.
        let (half, mid) = (0.5 * d, 0.5 * (lo + hi));
        let (mut h0, mut h1, mut h2) = (0.0, 0.0, 0.0);
        for g in 0..4 {
            let k = 2 * g + 1;
            let w = GAUSS_WEIGHTS[g] * half;
            let nodes: &[f64] = if k == 7 { &[0.0] } else { &[-1.0, 1.0] };
            for s in nodes {
                let y = mid + s * KRONROD_NODES[k] * half;
                let e = w * (-0.5 * y * y).exp();
                let u = y - a;
                h0 += e;
                h1 += e * u;
                h2 += e * u * u;
            }
        }
        return (h0, h1, h2);
    }
    let (elo, ehi) = ((-0.5 * lo * lo).exp(), (-0.5 * hi * hi).exp());
    let g0 = gauss_interval(lo, hi);
    let g1 = elo - ehi;
    let g2 = g0 + lo * elo - hi * ehi;
    (g0, g1 - a * g0, g2 - 2.0 * a * g1 + a * a * g0)
}

/// ∫_lo^hi e^{−y²/2} dy, through erfc on either tail so that the difference does not cancel.
fn gauss_interval(lo: f64, hi: f64) -> f64 {
    let c = (0.5 * PI).sqrt();
    let s = FRAC_1_SQRT_2;
    if lo >= 0.0 {
        c * (libm::erfc(lo * s) - libm::erfc(hi * s))
    } else if hi <= 0.0 {
        c * (libm::erfc(-hi * s) - libm::erfc(-lo * s))
    } else {
        c * (libm::erf(hi * s) - libm::erf(lo * s))
    }
}

/// The plain form a [`Gaussian`] is written in (mean, covariance, peak), read back through
/// [`Gaussian::new`] and [`Gaussian::with_weight`], so a covariance that is not symmetric
/// positive definite is refused.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::{Matrix2, Point2};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct GaussianData {
        mean: Point2<f64>,
        covariance: Matrix2<f64>,
        weight: f64,
    }

    impl From<super::Gaussian> for GaussianData {
        fn from(g: super::Gaussian) -> Self {
            Self {
                mean: g.mean,
                covariance: g.covariance(),
                weight: g.weight,
            }
        }
    }

    impl TryFrom<GaussianData> for super::Gaussian {
        type Error = crate::Error;

        fn try_from(g: GaussianData) -> crate::Result<Self> {
            Self::new(g.mean, g.covariance)?.with_weight(g.weight)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coverage::quadrature::KRONROD_WEIGHTS;

    /// `whitened_moments` of the triangle against the one-pass boundary route (Green's
    /// theorem, an independent method), about the triangle's vertex average.
    fn assert_fan_matches_boundary(t: [Point2<f64>; 3]) {
        let fan = whitened_moments(&t, 1e-10)
            .expect("the fan converges")
            .expect("a mass");
        let ccw = if (t[1] - t[0]).perp(&(t[2] - t[0])) > 0.0 {
            t
        } else {
            [t[0], t[2], t[1]]
        };
        let o = Point2::from((t[0].coords + t[1].coords + t[2].coords) / 3.0);
        let reference =
            crate::coverage::gaussian_boundary::boundary_moments(3, |k| ccw[k], o, 1e-10)
                .expect("the boundary route certifies");
        assert!(
            (fan.mass - reference.mass).abs() <= 1e-9 * reference.mass,
            "{t:?}: mass {:e} vs {:e}",
            fan.mass,
            reference.mass
        );
        let size = (t[1] - t[0]).norm().max((t[2] - t[0]).norm());
        assert!(
            (fan.centroid - reference.centroid).norm() <= 1e-9 * size,
            "{t:?}: centroid {} vs {}",
            fan.centroid,
            reference.centroid
        );
    }

    /// A fan triangle of a planner's cell 8.5σ from the mean, with a piece 6e-10 wide under
    /// an edge of slope 8e7: the piece's rounding noise (3e-6 of its height) stalled the
    /// quadrature, since its tolerance was relaxed by e^{r²max/2} (no relief that far out)
    /// instead of the weight's spread over the triangle.
    #[test]
    fn a_far_sliver_piece_converges() {
        assert_fan_matches_boundary([
            Point2::new(8.570092090097551, 1.9967049145488474),
            Point2::new(8.472324174502889, 1.935963338669472),
            Point2::new(8.472324175119562, 1.8879831126945927),
        ]);
    }

    proptest::proptest! {
        /// Triangles 3σ to 9σ from the mean with a sliver piece: two vertices 1e-12 to 1e-6
        /// apart in x, far apart in y.
        #[test]
        fn far_sliver_triangles_converge(
            r in 3.0f64..9.0,
            angle in 0.0f64..std::f64::consts::TAU,
            gap in -12.0f64..-6.0,
            h in 0.01f64..0.1,
            (dx, dy) in (0.02f64..0.1, -0.1f64..0.1),
        ) {
            let p0 = Point2::new(r * angle.cos(), r * angle.sin());
            let p1 = p0 + nalgebra::Vector2::new(10f64.powf(gap), h);
            let p2 = p0 + nalgebra::Vector2::new(dx, dy);
            assert_fan_matches_boundary([p0, p1, p2]);
        }
    }

    #[test]
    fn inner_moments_agree_across_branches() {
        // Where both branches apply, the Kronrod rule and the closed forms agree.
        for &(lo, hi, a) in &[(-0.6, 0.35, 0.1), (0.2, 0.9, 0.5), (-1.0, -0.1, -0.4)] {
            let (half, mid) = (0.5 * (hi - lo), 0.5 * (lo + hi));
            let mut q = (0.0, 0.0, 0.0);
            for k in 0..8 {
                let w = KRONROD_WEIGHTS[k] * half;
                let nodes: &[f64] = if k == 7 { &[0.0] } else { &[-1.0, 1.0] };
                for s in nodes {
                    let y: f64 = mid + s * KRONROD_NODES[k] * half;
                    let e = w * (-0.5 * y * y).exp();
                    q.0 += e;
                    q.1 += e * (y - a);
                    q.2 += e * (y - a) * (y - a);
                }
            }
            let (elo, ehi) = ((-0.5 * lo * lo).exp(), (-0.5 * hi * hi).exp());
            let g0 = gauss_interval(lo, hi);
            let g1 = elo - ehi;
            let g2 = g0 + lo * elo - hi * ehi;
            let closed = (g0, g1 - a * g0, g2 - 2.0 * a * g1 + a * a * g0);
            assert!((q.0 - closed.0).abs() < 1e-14);
            assert!((q.1 - closed.1).abs() < 1e-14);
            assert!((q.2 - closed.2).abs() < 1e-14);
        }
    }

    #[test]
    fn rejects_bad_covariances() {
        let m = Point2::origin();
        assert!(Gaussian::new(m, Matrix2::new(1.0, 2.0, 2.0, 1.0)).is_err());
        assert!(Gaussian::new(m, Matrix2::new(1.0, 0.1, 0.0, 1.0)).is_err());
        assert!(Gaussian::isotropic(m, 0.0).is_err());
        assert!(
            Gaussian::isotropic(m, 1.0)
                .unwrap()
                .with_weight(-1.0)
                .is_err()
        );
    }
}

//! An importance map sampled on a regular grid, bilinear between samples.

use nalgebra::{Point2, Vector2};

use super::density::{Density, Triangle, signed_area2};
use super::moments::{Moments, from_local_sums};
use crate::error::{Error, Result, ensure_finite_point, ensure_positive};

/// A density given by samples on a regular grid: sample (i, j) sits at
/// origin + (i·Δx, j·Δy), values are bilinear inside each grid cell and zero outside the
/// grid's rectangle.
///
/// Moments are exact up to rounding, whatever the tolerance: each triangle is clipped against
/// the grid cells it meets, and on each clipped piece the integrand (bilinear × a polynomial
/// of degree ≤ 2) is integrated by a 6-point triangle rule exact for degree 4.
///
/// ```
/// use coverage_control::coverage::{Density, GridDensity};
/// use nalgebra::{Point2, Vector2};
///
/// // 2 × 2 samples on the unit square: φ = x + y.
/// let phi = GridDensity::new(Point2::new(0.0, 0.0), Vector2::new(1.0, 1.0), 2, 2,
///                            vec![0.0, 1.0, 1.0, 2.0])?;
/// assert!((phi.value(&Point2::new(0.25, 0.5)) - 0.75).abs() < 1e-15);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::GridDensityData",
        into = "serde_repr::GridDensityData"
    )
)]
pub struct GridDensity {
    origin: Point2<f64>,
    spacing: Vector2<f64>,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
}

/// Degree-4 rule on a triangle: barycentric points (α, α, 1−2α) and permutations, weights
/// relative to the area.
const RULE_POINTS: [(f64, f64); 2] = [
    (0.445_948_490_915_965, 0.223_381_589_678_011),
    (0.091_576_213_509_771, 0.109_951_743_655_322),
];

impl GridDensity {
    /// A grid of `nx` × `ny` samples (≥ 2 each), `values[i + nx·j]` at
    /// origin + (i·spacing.x, j·spacing.y).
    ///
    /// Fails with [`Error::NonFinite`]/[`Error::NonPositive`] for a bad origin or spacing,
    /// [`Error::InvalidParameter`] for fewer than 2 samples along an axis,
    /// [`Error::DimensionMismatch`] when `values` has not nx·ny entries, and
    /// [`Error::InvalidDensity`] for a negative or non-finite sample.
    pub fn new(
        origin: Point2<f64>,
        spacing: Vector2<f64>,
        nx: usize,
        ny: usize,
        values: Vec<f64>,
    ) -> Result<Self> {
        ensure_finite_point("grid origin", &origin)?;
        ensure_positive("grid spacing x", spacing.x)?;
        ensure_positive("grid spacing y", spacing.y)?;
        if nx < 2 || ny < 2 {
            return Err(Error::InvalidParameter {
                name: "grid size".into(),
                reason: format!("need at least 2 × 2 samples, got {nx} × {ny}"),
            });
        }
        let expected = nx.checked_mul(ny).ok_or_else(|| Error::InvalidParameter {
            name: "grid size".into(),
            reason: format!("{nx} × {ny} overflows"),
        })?;
        if values.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "grid samples".into(),
                expected,
                got: values.len(),
            });
        }
        for (k, &v) in values.iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidDensity {
                    x: origin.x + (k % nx) as f64 * spacing.x,
                    y: origin.y + (k / nx) as f64 * spacing.y,
                    value: v,
                });
            }
        }
        Ok(Self {
            origin,
            spacing,
            nx,
            ny,
            values,
        })
    }

    /// Samples `f` at the grid points; errors as [`GridDensity::new`].
    pub fn sample(
        origin: Point2<f64>,
        spacing: Vector2<f64>,
        nx: usize,
        ny: usize,
        f: impl Fn(&Point2<f64>) -> f64,
    ) -> Result<Self> {
        let values = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                f(&Point2::new(
                    origin.x + i as f64 * spacing.x,
                    origin.y + j as f64 * spacing.y,
                ))
            })
            .collect();
        Self::new(origin, spacing, nx, ny, values)
    }

    /// The corner opposite the origin.
    pub fn max_corner(&self) -> Point2<f64> {
        self.origin
            + Vector2::new(
                (self.nx - 1) as f64 * self.spacing.x,
                (self.ny - 1) as f64 * self.spacing.y,
            )
    }

    fn sample_at(&self, i: usize, j: usize) -> f64 {
        self.values.get(i + self.nx * j).copied().unwrap_or(0.0)
    }

    /// The four corner values of grid cell (i, j): (v00, v10, v01, v11).
    fn corners(&self, i: usize, j: usize) -> [f64; 4] {
        [
            self.sample_at(i, j),
            self.sample_at(i + 1, j),
            self.sample_at(i, j + 1),
            self.sample_at(i + 1, j + 1),
        ]
    }

    /// The grid cell holding coordinate `t` (in cells from the origin) along an axis of `n`
    /// samples, with the local coordinate in [0, 1]; None outside.
    fn locate(t: f64, n: usize) -> Option<(usize, f64)> {
        let last = (n - 1) as f64;
        if !(t >= 0.0 && t <= last) {
            return None;
        }
        let i = (t.floor() as usize).min(n - 2);
        Some((i, t - i as f64))
    }
}

fn bilinear(c: &[f64; 4], s: f64, t: f64) -> f64 {
    c[0] * (1.0 - s) * (1.0 - t) + c[1] * s * (1.0 - t) + c[2] * (1.0 - s) * t + c[3] * s * t
}

/// Most vertices a triangle clipped by four half-planes can have.
const MAX_CLIP: usize = 8;

/// Clips a convex polygon to {q : sign·(q[axis] − bound) ≥ 0}, Sutherland–Hodgman style.
fn clip(
    poly: &[Point2<f64>; MAX_CLIP],
    n: usize,
    axis: usize,
    bound: f64,
    sign: f64,
) -> ([Point2<f64>; MAX_CLIP], usize) {
    let mut out = [Point2::origin(); MAX_CLIP];
    let mut m = 0;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        let (da, db) = (sign * (a[axis] - bound), sign * (b[axis] - bound));
        if da >= 0.0 && m < MAX_CLIP {
            out[m] = a;
            m += 1;
        }
        if (da >= 0.0) != (db >= 0.0) && m < MAX_CLIP {
            let t = da / (da - db);
            out[m] = a + (b - a) * t;
            m += 1;
        }
    }
    (out, m)
}

impl Density for GridDensity {
    fn value(&self, q: &Point2<f64>) -> f64 {
        let u = (q - self.origin).component_div(&self.spacing);
        match (Self::locate(u.x, self.nx), Self::locate(u.y, self.ny)) {
            (Some((i, s)), Some((j, t))) => bilinear(&self.corners(i, j), s, t),
            _ => 0.0,
        }
    }

    fn triangle_moments(&self, tri: &Triangle, _rel_tol: f64) -> Result<Moments> {
        if signed_area2(tri) == 0.0 {
            return Ok(Moments::zero());
        }
        let origin = Point2::from((tri[0].coords + tri[1].coords + tri[2].coords) / 3.0);
        let to_grid =
            |p: &Point2<f64>| Point2::from((p - self.origin).component_div(&self.spacing));
        let g = tri.map(|p| to_grid(&p));
        let lo = g[0].inf(&g[1]).inf(&g[2]);
        let hi = g[0].sup(&g[1]).sup(&g[2]);
        let (lastx, lasty) = ((self.nx - 2) as f64, (self.ny - 2) as f64);
        if hi.x < 0.0 || hi.y < 0.0 || lo.x > lastx + 1.0 || lo.y > lasty + 1.0 {
            return Ok(Moments::zero());
        }
        let range = |l: f64, h: f64, last: f64| {
            (
                l.floor().clamp(0.0, last) as usize,
                h.floor().clamp(0.0, last) as usize,
            )
        };
        let (i0, i1) = range(lo.x, hi.x, lastx);
        let (j0, j1) = range(lo.y, hi.y, lasty);
        let mut poly0 = [Point2::origin(); MAX_CLIP];
        poly0[..3].copy_from_slice(&g);
        let mut sum = [0.0; 4];
        for j in j0..=j1 {
            let (row, nrow) = clip(&poly0, 3, 1, j as f64, 1.0);
            let (row, nrow) = clip(&row, nrow, 1, j as f64 + 1.0, -1.0);
            if nrow < 3 {
                continue;
            }
            for i in i0..=i1 {
                let (p, n) = clip(&row, nrow, 0, i as f64, 1.0);
                let (p, n) = clip(&p, n, 0, i as f64 + 1.0, -1.0);
                if n < 3 {
                    continue;
                }
                let c = self.corners(i, j);
                for k in 1..n - 1 {
                    let t = [p[0], p[k], p[k + 1]];
                    // Area in world units: grid units times the cell area.
                    let area = 0.5 * signed_area2(&t).abs() * self.spacing.x * self.spacing.y;
                    for &(alpha, w) in &RULE_POINTS {
                        let beta = 1.0 - 2.0 * alpha;
                        for bary in [
                            [alpha, alpha, beta],
                            [alpha, beta, alpha],
                            [beta, alpha, alpha],
                        ] {
                            let gp = Point2::from(
                                t[0].coords * bary[0]
                                    + t[1].coords * bary[1]
                                    + t[2].coords * bary[2],
                            );
                            let f = bilinear(&c, gp.x - i as f64, gp.y - j as f64);
                            let q = self.origin + gp.coords.component_mul(&self.spacing);
                            let d = q - origin;
                            let wf = w * area * f;
                            sum[0] += wf;
                            sum[1] += wf * d.x;
                            sum[2] += wf * d.y;
                            sum[3] += wf * d.norm_squared();
                        }
                    }
                }
            }
        }
        from_local_sums(origin, sum)
    }
}

/// The plain form a [`GridDensity`] is written in, read back through [`GridDensity::new`].
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::{Point2, Vector2};

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct GridDensityData {
        origin: Point2<f64>,
        spacing: Vector2<f64>,
        nx: usize,
        ny: usize,
        values: Vec<f64>,
    }

    impl From<super::GridDensity> for GridDensityData {
        fn from(g: super::GridDensity) -> Self {
            Self {
                origin: g.origin,
                spacing: g.spacing,
                nx: g.nx,
                ny: g.ny,
                values: g.values,
            }
        }
    }

    impl TryFrom<GridDensityData> for super::GridDensity {
        type Error = crate::Error;

        fn try_from(g: GridDensityData) -> crate::Result<Self> {
            Self::new(g.origin, g.spacing, g.nx, g.ny, g.values)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_is_exact_for_degree_four() {
        // ∫ xᵃ yᵇ over the unit right triangle = a! b! / (a + b + 2)!.
        let fact = |n: u32| (1..=n).product::<u32>().max(1) as f64;
        let t = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        for a in 0..=4u32 {
            for b in 0..=(4 - a) {
                let mut q = 0.0;
                for &(alpha, w) in &RULE_POINTS {
                    let beta = 1.0 - 2.0 * alpha;
                    for bary in [
                        [alpha, alpha, beta],
                        [alpha, beta, alpha],
                        [beta, alpha, alpha],
                    ] {
                        let p =
                            t[0].coords * bary[0] + t[1].coords * bary[1] + t[2].coords * bary[2];
                        q += 0.5 * w * p.x.powi(a as i32) * p.y.powi(b as i32);
                    }
                }
                let exact = fact(a) * fact(b) / fact(a + b + 2);
                assert!((q - exact).abs() < 1e-14, "x^{a} y^{b}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn rejects_bad_grids() {
        let o = Point2::origin();
        let s = Vector2::new(1.0, 1.0);
        assert!(GridDensity::new(o, s, 2, 2, vec![0.0; 3]).is_err());
        assert!(GridDensity::new(o, s, 1, 2, vec![0.0; 2]).is_err());
        assert!(matches!(
            GridDensity::new(o, s, 2, 2, vec![0.0, -1.0, 0.0, 0.0]),
            Err(Error::InvalidDensity { .. })
        ));
        assert!(GridDensity::new(o, Vector2::new(0.0, 1.0), 2, 2, vec![0.0; 4]).is_err());
    }
}

//! The 5- and 7-point Gauss–Legendre rules along a segment, with rigorous error bounds for
//! integrands built from $w(z) = e^{-|z|^2/2}$ (whitened coordinates).
//!
//! For a rule with positive weights summing to 2 that is exact to degree D, and f analytic
//! inside the Bernstein ellipse $E_r$ (foci ±1, semi-axes $a = (r + 1/r)/2$,
//! $b = (r - 1/r)/2$) with $|f| \le M_r$ there, the Chebyshev coefficients obey
//! $|a_k| \le 2M_r r^{-k}$ and each $T_k$ with $k > D$ costs the rule at most
//! $|\int T_k| + \sum_i w_i|T_k(x_i)| \le 2 + 2/(k^2 - 1)$, so
//! $$\Big|\int_{-1}^{1} f - \sum_i w_i f(x_i)\Big| \le 4.05\thinspace M_r\thinspace \frac{r^{-(D+1)}}{1 - 1/r}\quad(D \ge 9).$$
//! Along the segment $p(s) = c + hs$ the weight is entire and, on $E_r$,
//! $|w(p(s))| \le \exp(-|c|^2/2 + |c\cdot h|\thinspace a + |h|^2 b^2/2)$ (the real part of
//! $p\cdot p = |c|^2 + 2(c\cdot h)s + |h|^2s^2$ is at least $|c|^2 - 2|c\cdot h|a - |h|^2b^2$);
//! a coordinate offset $\xi = p_x - o_x$ obeys $|\xi| \le |c_x - o_x| + |h_x|a$. Every
//! integrand here is a product of such factors, so its bound is the product of theirs.

use nalgebra::{Point2, Vector2};

use super::quadrature::{GAUSS_WEIGHTS, KRONROD_NODES};

/// Degree to which the 7-point Gauss rule is exact.
pub(crate) const DEGREE7: i32 = 13;

/// Degree to which the 5-point Gauss rule is exact.
pub(crate) const DEGREE5: i32 = 9;

/// The Chebyshev-tail constant 2·(2 + 2/(k² − 1)) for the lowest k used (10, the 5-point
/// rule), rounded up, times a little for the rounding of the bound itself.
const TAIL_CONSTANT: f64 = 4.05 * (1.0 + 1e-12);

/// The 5-point Gauss–Legendre rule on [-1, 1], from the closed forms of its nodes
/// $\pm\tfrac13\sqrt{5 \mp 2\sqrt{10/7}}$, 0 and weights $(322 \pm 13\sqrt{70})/900$, 128/225.
pub(crate) fn gauss5() -> [(f64, f64); 5] {
    let (s, t) = ((10.0_f64 / 7.0).sqrt(), 70.0_f64.sqrt());
    let (inner, outer) = ((5.0 - 2.0 * s).sqrt() / 3.0, (5.0 + 2.0 * s).sqrt() / 3.0);
    let (w_inner, w_outer) = ((322.0 + 13.0 * t) / 900.0, (322.0 - 13.0 * t) / 900.0);
    [
        (-outer, w_outer),
        (-inner, w_inner),
        (0.0, 128.0 / 225.0),
        (inner, w_inner),
        (outer, w_outer),
    ]
}

/// The 7-point Gauss–Legendre rule on [-1, 1]: the odd-indexed 15-point Kronrod nodes.
pub(crate) fn gauss7() -> [(f64, f64); 7] {
    let mut rule = [(0.0, 0.0); 7];
    for k in 0..4 {
        let (x, w) = (KRONROD_NODES[2 * k + 1], GAUSS_WEIGHTS[k]);
        rule[k] = (-x, w);
        rule[6 - k] = (x, w);
    }
    rule
}

/// One Bernstein ellipse for the segment c + hs.
#[derive(Clone, Copy)]
pub(crate) struct Ellipse {
    /// $4.05\thinspace r^{-(D+1)}/(1 - 1/r)$: the rule's error per unit bound of the integrand.
    pub(crate) tail: f64,
    /// The semi-axis a along the segment.
    pub(crate) a: f64,
    /// A bound on |w| over the ellipse.
    pub(crate) weight: f64,
}

impl Ellipse {
    fn new(r: f64, a: f64, weight: f64, degree: i32) -> Option<Self> {
        (r > 1.01 && r.is_finite() && weight.is_finite()).then(|| Self {
            tail: TAIL_CONSTANT * r.powi(-(degree + 1)) / (1.0 - 1.0 / r),
            a,
            weight,
        })
    }

    /// Bounds on the offsets $|\xi|, |\eta|$ of $p - o$ over the ellipse.
    pub(crate) fn offsets(&self, c: Point2<f64>, h: Vector2<f64>, o: Point2<f64>) -> (f64, f64) {
        (
            (c.x - o.x).abs() + h.x.abs() * self.a,
            (c.y - o.y).abs() + h.y.abs() * self.a,
        )
    }
}

/// The exponent budget E of the first ellipse, and $e^E$ rounded up.
const GROWTH: f64 = 10.0;
const EXP_GROWTH: f64 = 22_026.465_794_806_72;

/// A polygon's share of the ellipse bounds: its radius ρ about o and
/// $\exp((|o| + \rho)\rho + \rho^2/2)$, the weight's largest growth over an ellipse that
/// reaches ρ along any of its edges (one exponential per polygon, none per edge).
#[derive(Clone, Copy)]
pub(crate) struct PolygonReach {
    size: f64,
    growth: f64,
}

impl PolygonReach {
    pub(crate) fn new(o: Point2<f64>, size: f64) -> Self {
        let c = o.coords.norm() + size;
        Self {
            size,
            growth: (c * size + 0.5 * size * size).exp() * (1.0 + 1e-14),
        }
    }

    /// Two ellipses worth trying for the edge piece c + hs, `w_c` = w(c): the one over which
    /// the weight grows by at most $e^{10}$ (near the best trade against $r^{-(D+1)}$), and the
    /// one that reaches ρ along the piece (which keeps polynomial factors near their size on
    /// the polygon). The caller keeps, for each integrand, the smaller of the two bounds.
    pub(crate) fn ellipses(
        &self,
        c: Point2<f64>,
        h: Vector2<f64>,
        w_c: f64,
        degree: i32,
    ) -> [Option<Ellipse>; 2] {
        // a = ρ/|h| exactly for r = a + √(a² − 1); the exponent is then at most
        // |c|ρ + ρ²/2 ≤ (|o| + ρ)ρ + ρ²/2, c lying within ρ of o.
        let a = self.size / h.norm();
        let r = a + (a * a - 1.0).max(0.0).sqrt();
        let reaching = Ellipse::new(r, a, w_c * self.growth, degree);
        [growth_ellipse(c, h, w_c, degree), reaching]
    }
}

/// The first ellipse of [`PolygonReach::ellipses`] alone, over which the weight grows by at
/// most $e^{10}$: enough where the integrand has no high powers of the offsets.
pub(crate) fn growth_ellipse(
    c: Point2<f64>,
    h: Vector2<f64>,
    w_c: f64,
    degree: i32,
) -> Option<Ellipse> {
    let (ch, hh) = (c.coords.dot(&h).abs(), h.norm_squared());
    // r solves |c·h| r/2 + |h|² r²/8 = E. With a = (r + 1/r)/2 and b < r/2 the exponent is
    // at most E + δ, δ = |c·h|/(2r), and e^δ ≤ 1/(1 − δ) for δ < 1.
    let r = 2.0 * GROWTH / (0.5 * ch + (0.25 * ch * ch + 0.5 * hh * GROWTH).sqrt());
    let delta = 0.5 * ch / r;
    let extra = if delta < 0.5 {
        EXP_GROWTH / (1.0 - delta)
    } else {
        (GROWTH + delta).exp() * (1.0 + 1e-14)
    };
    Ellipse::new(r, 0.5 * (r + 1.0 / r), w_c * extra, degree)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_rules_are_exact_to_their_degree() {
        let check = |rule: &[(f64, f64)], degree: i32| {
            for d in 0..=degree + 2 {
                let exact = if d % 2 == 0 {
                    2.0 / (d as f64 + 1.0)
                } else {
                    0.0
                };
                let q: f64 = rule.iter().map(|&(x, w)| w * x.powi(d)).sum();
                if d <= degree {
                    assert!((q - exact).abs() < 1e-15, "degree {d}: {q} vs {exact}");
                } else if d % 2 == 0 {
                    assert!((q - exact).abs() > 1e-6, "degree {d} should not be exact");
                }
            }
        };
        check(&gauss5(), DEGREE5);
        check(&gauss7(), DEGREE7);
    }

    /// The bound covers the rule's true error (up to the reference's rounding).
    #[test]
    fn bound_covers_the_true_error() {
        let rule = gauss7();
        for (c, h, size) in [
            (Point2::new(1.0, 0.5), Vector2::new(0.8, -0.6), 1.1),
            (Point2::new(-2.0, 1.0), Vector2::new(1.5, 1.5), 2.5),
            (Point2::new(0.3, 0.2), Vector2::new(0.01, 0.02), 0.1),
            (Point2::new(2.5, -1.0), Vector2::new(0.1, 0.05), 0.3),
        ] {
            let o = c + Vector2::new(0.05, -0.03);
            assert!((c - o).norm() + h.norm() <= size);
            let f = |s: f64| {
                let p = c + h * s;
                let xi = p.x - o.x;
                xi.powi(3) * (-0.5 * p.coords.norm_squared()).exp()
            };
            // Reference by the composite rule on 200 pieces.
            let reference: f64 = (0..200)
                .map(|k| {
                    let (lo, hi) = (-1.0 + k as f64 / 100.0, -1.0 + (k + 1) as f64 / 100.0);
                    let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                    rule.iter().map(|&(x, w)| w * r * f(m + r * x)).sum::<f64>()
                })
                .sum();
            let rough: f64 = rule.iter().map(|&(x, w)| w * f(x)).sum();
            let w_c = (-0.5 * c.coords.norm_squared()).exp();
            let bound = PolygonReach::new(o, size)
                .ellipses(c, h, w_c, DEGREE7)
                .into_iter()
                .flatten()
                .map(|e| {
                    let (bx, _) = e.offsets(c, h, o);
                    e.tail * e.weight * bx.powi(3)
                })
                .fold(f64::INFINITY, f64::min);
            let err = (rough - reference).abs();
            assert!(
                err <= bound + 1e-15 * reference.abs(),
                "error {err:e} above bound {bound:e}"
            );
        }
    }
}

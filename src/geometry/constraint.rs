//! Polar constraints about a robot's centre: the one family of curves that bounds V, gV and dgV.
//!
//! Seen from the centre $c$ along the ray $c + \rho\thinspace \omega(\theta)$, every boundary of a cell
//! (a region edge, a bisector, either branch of a hyperbola) is
//! $\rho_k(\theta) = \kappa_k / (\omega\cdot v_k + \sigma_k)$ where the denominator is positive,
//! and $+\infty$ (no bound) elsewhere.

use nalgebra::{Point2, Vector2};

/// One bound $\rho \le \kappa / (\omega\cdot v + \sigma)$ on the radius along direction $\omega$.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Constraint {
    kappa: f64,
    v: Vector2<f64>,
    sigma: f64,
    /// Closest approach to the centre, $\kappa / (|v| + \sigma)$.
    min_rho: f64,
    /// The direction of that approach, $v / |v|$.
    closest: Vector2<f64>,
    /// $\sigma / |v|$, so that the denominator per unit of $|v|$ is one dot product.
    sigma_unit: f64,
    /// The hyperbola carrying a curved constraint, for sampling; `None` for a straight line.
    branch: Option<Branch>,
}

/// A hyperbola branch in its own frame: $x = s\thinspace a\cosh t$, $y = b \sinh t$ about the midpoint
/// of the foci, $x$ along the focal axis, $s = -1$ for the branch nearer the centre.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Branch {
    mid: Point2<f64>,
    axis: Vector2<f64>,
    a: f64,
    b: f64,
    side: f64,
}

impl Branch {
    /// $\sinh t$ for the parameter $t$ of a point on (or next to) the branch: its $y / b$.
    pub(crate) fn sinh_parameter(&self, q: &Point2<f64>) -> f64 {
        let w = Vector2::new(-self.axis.y, self.axis.x);
        (q - self.mid).dot(&w) / self.b
    }

    /// The hyperbolic parameter of a point on (or next to) the branch.
    #[cfg(test)]
    pub(crate) fn parameter(&self, q: &Point2<f64>) -> f64 {
        self.sinh_parameter(q).asinh()
    }

    /// The point of the branch with parameter `t`.
    #[cfg(test)]
    pub(crate) fn point(&self, t: f64) -> Point2<f64> {
        self.point_from(t.cosh(), t.sinh())
    }

    /// The point of the branch whose parameter has hyperbolic cosine `ch` and sine `sh`.
    #[inline]
    pub(crate) fn point_from(&self, ch: f64, sh: f64) -> Point2<f64> {
        let w = Vector2::new(-self.axis.y, self.axis.x);
        self.mid + self.axis * (self.side * self.a * ch) + w * (self.b * sh)
    }

    /// The centre of the hyperbola (the midpoint of the foci).
    #[inline]
    pub(crate) fn center(&self) -> Point2<f64> {
        self.mid
    }

    /// The semi-axes $(a, b)$.
    #[inline]
    pub(crate) fn semi_axes(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// The position $X = P(t) - m$ about the centre and the tangent $Y = P'(t)$ at the
    /// parameter with hyperbolic cosine `ch` and sine `sh`: then
    /// $P(t + u) = m + X\cosh u + Y\sinh u$ for every $u$, since $P$ is linear in
    /// $(\cosh t, \sinh t)$.
    #[inline]
    pub(crate) fn frame(&self, ch: f64, sh: f64) -> (Vector2<f64>, Vector2<f64>) {
        let x = self.axis * (self.side * self.a);
        let y = Vector2::new(-self.axis.y, self.axis.x) * self.b;
        (x * ch + y * sh, x * sh + y * ch)
    }
}

impl Constraint {
    fn new(kappa: f64, v: Vector2<f64>, sigma: f64, branch: Option<Branch>) -> Self {
        let norm = v.norm();
        Self {
            kappa,
            v,
            sigma,
            min_rho: kappa / (norm + sigma),
            closest: v / norm,
            sigma_unit: sigma / norm,
            branch,
        }
    }

    /// The region edge from `a` to `b` (counter-clockwise), seen from `center`.
    pub(crate) fn edge(center: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> Self {
        let e = b - a;
        let n = Vector2::new(e.y, -e.x) / e.norm();
        Self::new(n.dot(&(a - center)), n, 0.0, None)
    }

    /// The gV boundary $|q - c_j| - |q - c_i| = r_i + r_j$ (branch nearer $c_i$); `None` when
    /// the disks touch or overlap (then gVᵢ is empty). Zero radii give the bisector.
    #[cfg(test)]
    pub(crate) fn guaranteed(ci: &Point2<f64>, ri: f64, cj: &Point2<f64>, rj: f64) -> Option<Self> {
        Self::guaranteed_and_dual(ci, ri, cj, rj).map(|(g, _)| g)
    }

    /// The dgV boundary $|q - c_i| - |q - c_j| = r_i + r_j$ (branch nearer $c_j$); `None` when
    /// the disks touch or overlap (then robot j does not bound dgVᵢ).
    #[cfg(test)]
    pub(crate) fn dual(ci: &Point2<f64>, ri: f64, cj: &Point2<f64>, rj: f64) -> Option<Self> {
        Self::guaranteed_and_dual(ci, ri, cj, rj).map(|(_, d)| d)
    }

    /// The gV boundary $|q - c_j| - |q - c_i| = r_i + r_j$ (branch nearer $c_i$) and the dgV
    /// boundary $|q - c_i| - |q - c_j| = r_i + r_j$ (branch nearer $c_j$) at once: the two
    /// branches of one hyperbola, with $\kappa = (d^2 - 4a^2)/2$ and $v = c_j - c_i$ in common
    /// and $\sigma = +2a$ (gV) or $-2a$ (dgV), $a = (r_i + r_j)/2$, so that the distance, the
    /// axis and the closest direction are computed once. `None` when the disks touch or
    /// overlap (then gVᵢ is empty and robot j does not bound dgVᵢ). Zero radii give the
    /// bisector twice.
    pub(crate) fn guaranteed_and_dual(
        ci: &Point2<f64>,
        ri: f64,
        cj: &Point2<f64>,
        rj: f64,
    ) -> Option<(Self, Self)> {
        let a = 0.5 * (ri + rj);
        let delta = cj - ci;
        let d = delta.norm();
        if d <= 2.0 * a || d == 0.0 {
            return None;
        }
        // (d² − 4a²)/2, factored to keep precision when the disks nearly touch.
        let kappa = 0.5 * (d - 2.0 * a) * (d + 2.0 * a);
        let axis = delta / d;
        // gV (the branch nearer c_i, side −1): σ = +2a; dgV (side +1): σ = −2a, and its
        // σ/|v| the negation of gV's (exact).
        let sigma = 2.0 * a;
        let gv = Self {
            kappa,
            v: delta,
            sigma,
            min_rho: kappa / (d + sigma),
            closest: axis,
            sigma_unit: sigma / d,
            branch: (a > 0.0).then(|| Branch {
                mid: nalgebra::center(ci, cj),
                axis,
                a,
                b: (0.5 * kappa).sqrt(),
                side: -1.0,
            }),
        };
        let dgv = Self {
            sigma: -sigma,
            min_rho: kappa / (d - sigma),
            sigma_unit: -gv.sigma_unit,
            branch: gv.branch.map(|b| Branch { side: 1.0, ..b }),
            ..gv
        };
        Some((gv, dgv))
    }

    /// $\kappa$, the numerator.
    #[inline]
    pub(crate) fn kappa(&self) -> f64 {
        self.kappa
    }

    /// $v$, the denominator's direction part.
    #[inline]
    pub(crate) fn v(&self) -> Vector2<f64> {
        self.v
    }

    /// $\sigma$, the denominator's constant.
    #[inline]
    pub(crate) fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Closest approach of the curve to the centre.
    pub(crate) fn min_rho(&self) -> f64 {
        self.min_rho
    }

    /// The unit direction of closest approach; the radius grows with the angle from it.
    pub(crate) fn closest_direction(&self) -> &Vector2<f64> {
        &self.closest
    }

    /// The hyperbola of a curved constraint.
    pub(crate) fn branch(&self) -> Option<&Branch> {
        self.branch.as_ref()
    }

    /// The bound along direction `omega` (unit), or `+∞` where the curve is not met.
    #[inline]
    pub(crate) fn rho(&self, omega: &Vector2<f64>) -> f64 {
        let den = omega.dot(&self.v) + self.sigma;
        if den > 0.0 {
            self.kappa / den
        } else {
            f64::INFINITY
        }
    }

    /// Whether `rho(omega) >= r` (`omega` unit, `r` ≥ 0), without the division: the
    /// denominator is not positive (no bound there), or $\kappa \ge r\thinspace(\omega\cdot v + \sigma)$.
    #[inline]
    pub(crate) fn rho_at_least(&self, omega: &Vector2<f64>, r: f64) -> bool {
        let den = omega.dot(&self.v) + self.sigma;
        den <= 0.0 || self.kappa >= r * den
    }

    /// Whether `self` is strictly below `other` along the direction of `s` (any length, its
    /// norm `norm`), as `rho` compares them, without a division: with both denominators
    /// scaled by |s|, $D_k = s\cdot v_k + |s|\sigma_k$, `self` is below iff its curve is met
    /// there ($D_s > 0$) and either `other`'s is not or $\kappa_s D_o < \kappa_o D_s$.
    #[inline]
    pub(crate) fn below(&self, other: &Self, s: &Vector2<f64>, norm: f64) -> bool {
        let mine = s.dot(&self.v) + norm * self.sigma;
        if mine.is_nan() || mine <= 0.0 {
            return false;
        }
        let theirs = s.dot(&other.v) + norm * other.sigma;
        theirs.is_nan() || theirs <= 0.0 || self.kappa * theirs < other.kappa * mine
    }

    /// How well `rho(omega)` is conditioned: its denominator over $|v|$,
    /// $\omega\cdot\hat v + \sigma/|v|$ (larger is better). The relative error of the radius
    /// is the direction's rounding over this: the bisector of two nearly coincident sites,
    /// seen nearly along itself, is ill-conditioned where the region edge it meets is not.
    #[inline]
    pub(crate) fn conditioning(&self, omega: &Vector2<f64>) -> f64 {
        omega.dot(&self.closest) + self.sigma_unit
    }

    /// Unit directions where `self` and `other` give the same radius: the unit solutions of
    /// $\omega\cdot(A, B) = C$ with $(A, B) = \kappa_k v_l - \kappa_l v_k$ and
    /// $C = \kappa_l\sigma_k - \kappa_k\sigma_l$ (some may be spurious, with both radii
    /// negative). With $u = (A, B)/|(A, B)|$ and $\cos h = C / |(A, B)|$ they are $u$ turned by
    /// $\mp h$, clockwise one first: no trigonometric call.
    #[inline]
    pub(crate) fn crossing_directions(&self, other: &Self) -> Option<[Vector2<f64>; 2]> {
        let ab = other.v * self.kappa - self.v * other.kappa;
        let c = other.kappa * self.sigma - self.kappa * other.sigma;
        let r = ab.norm();
        if r == 0.0 || c.abs() > r {
            return None;
        }
        let u = ab / r;
        let perp = Vector2::new(-u.y, u.x);
        let cos = c / r;
        let sin = ((1.0 - cos) * (1.0 + cos)).sqrt();
        Some([u * cos - perp * sin, u * cos + perp * sin])
    }

    /// The angles of [`crossing_directions`](Self::crossing_directions), as
    /// $\varphi \mp \arccos(C / |(A, B)|)$ with $\varphi$ the angle of $(A, B)$.
    #[cfg(test)]
    pub(crate) fn crossings(&self, other: &Self) -> Option<[f64; 2]> {
        let ab = other.v * self.kappa - self.v * other.kappa;
        let c = other.kappa * self.sigma - self.kappa * other.sigma;
        let r = ab.norm();
        if r == 0.0 || c.abs() > r {
            return None;
        }
        let phi = ab.y.atan2(ab.x);
        let half = (c / r).acos();
        Some([phi - half, phi + half])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(t: f64) -> Vector2<f64> {
        Vector2::new(t.cos(), t.sin())
    }

    #[test]
    fn curves_satisfy_their_defining_equations() {
        let ci = Point2::new(0.3, -0.2);
        let cj = Point2::new(2.1, 1.0);
        let (ri, rj) = (0.2, 0.35);
        let g = Constraint::guaranteed(&ci, ri, &cj, rj).unwrap();
        let dg = Constraint::dual(&ci, ri, &cj, rj).unwrap();
        for k in 0..64 {
            let w = dir(k as f64 * 0.1);
            let rho = g.rho(&w);
            if rho.is_finite() {
                let q = ci + w * rho;
                assert!(((q - cj).norm() - (q - ci).norm() - (ri + rj)).abs() < 1e-12);
                let t = g.branch().unwrap().parameter(&q);
                assert!((g.branch().unwrap().point(t) - q).norm() < 1e-12);
            }
            let rho = dg.rho(&w);
            if rho.is_finite() {
                let q = ci + w * rho;
                assert!(((q - ci).norm() - (q - cj).norm() - (ri + rj)).abs() < 1e-12);
                let t = dg.branch().unwrap().parameter(&q);
                assert!((dg.branch().unwrap().point(t) - q).norm() < 1e-12);
            }
        }
        let d = (cj - ci).norm();
        assert!((g.min_rho() - (d - ri - rj) / 2.0).abs() < 1e-12);
        assert!((dg.min_rho() - (d + ri + rj) / 2.0).abs() < 1e-12);
        assert!(Constraint::guaranteed(&ci, 1.0, &cj, 1.5).is_none());
    }

    #[test]
    fn crossings_are_where_radii_agree() {
        let c = Point2::new(0.0, 0.0);
        let e = Constraint::edge(&c, &Point2::new(0.5, -3.0), &Point2::new(0.5, 3.0));
        let g = Constraint::guaranteed(&c, 0.1, &Point2::new(1.5, 0.2), 0.2).unwrap();
        let roots = e.crossings(&g).unwrap();
        let mut real = 0;
        for t in roots {
            let (a, b) = (e.rho(&dir(t)), g.rho(&dir(t)));
            if a.is_finite() && b.is_finite() {
                real += 1;
                assert!((a - b).abs() < 1e-9 * a.max(1.0));
            }
        }
        assert_eq!(real, 2);
    }

    #[test]
    fn crossing_directions_are_unit_and_match_the_angles() {
        let c = Point2::new(0.2, 0.1);
        let e = Constraint::edge(&c, &Point2::new(0.9, -3.0), &Point2::new(0.9, 3.0));
        let g = Constraint::guaranteed(&c, 0.1, &Point2::new(1.5, 0.6), 0.2).unwrap();
        let dg = Constraint::dual(&c, 0.1, &Point2::new(0.4, 1.3), 0.3).unwrap();
        for (p, q) in [(&e, &g), (&g, &dg), (&dg, &e)] {
            let (Some(angles), Some(dirs)) = (p.crossings(q), p.crossing_directions(q)) else {
                panic!("these pairs cross");
            };
            for (t, w) in angles.into_iter().zip(dirs) {
                assert!((w.norm() - 1.0).abs() < 1e-14);
                assert!((w - dir(t)).norm() < 1e-12);
                // Where both bounds are finite they agree.
                let (a, b) = (p.rho(&w), q.rho(&w));
                if a.is_finite() && b.is_finite() {
                    assert!((a - b).abs() < 1e-9 * a.max(1.0));
                }
            }
        }
        // A gV branch lies strictly inside its dgV twin: no crossing.
        let g2 = Constraint::guaranteed(&c, 0.1, &Point2::new(0.4, 1.3), 0.3).unwrap();
        assert!(g2.crossing_directions(&dg).is_none_or(|dirs| {
            dirs.iter()
                .all(|w| !(g2.rho(w).is_finite() && dg.rho(w).is_finite()))
        }));
    }

    /// One constraint of each kind about the centre (0.1, −0.2): a region edge, a gV and a
    /// dgV branch, from the proptest's draws.
    fn some_constraint(kind: u8, x: f64, y: f64, r: f64) -> Option<Constraint> {
        let c = Point2::new(0.1, -0.2);
        let q = Point2::new(x, y);
        match kind % 3 {
            0 => Some(Constraint::edge(&c, &q, &Point2::new(x - 1.0, y + 2.0))),
            1 => Constraint::guaranteed(&c, r, &q, 0.5 * r),
            _ => Constraint::dual(&c, r, &q, 0.5 * r),
        }
    }

    proptest::proptest! {
        /// The division-free tests agree with the radii they stand for, wherever the two
        /// sides are more than rounding apart (and where a curve is not met).
        #[test]
        fn division_free_tests_match_the_radii(
            (ka, xa, ya) in (0u8..3, -5.0..5.0f64, -5.0..5.0f64),
            (kb, xb, yb) in (0u8..3, -5.0..5.0f64, -5.0..5.0f64),
            r in 0.0..0.4f64,
            t in -4.0..4.0f64,
            len in -3.0..3.0f64,
            top in 0.0..8.0f64,
        ) {
            let (Some(a), Some(b)) = (some_constraint(ka, xa, ya, r), some_constraint(kb, xb, yb, r))
            else {
                return Ok(());
            };
            let w = dir(t);
            let s = w * 10f64.powf(len);
            let (ra, rb) = (a.rho(&w), b.rho(&w));
            let apart = |p: f64, q: f64| p.is_infinite() != q.is_infinite()
                || (p - q).abs() > 1e-9 * (1.0 + p.abs().min(q.abs()));
            if apart(ra, rb) || (ra.is_infinite() && rb.is_infinite()) {
                proptest::prop_assert_eq!(a.below(&b, &s, s.norm()), ra < rb, "{} vs {}", ra, rb);
            }
            if apart(ra, top) {
                proptest::prop_assert_eq!(a.rho_at_least(&w, top), ra >= top, "{} vs {}", ra, top);
            }
        }
    }
}

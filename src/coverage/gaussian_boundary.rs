//! Moments of the standard weight $e^{-|z|^2/2}$ over a whole polygon from one pass over its
//! edges (Green's theorem), with error bounds.
//!
//! For a counter-clockwise polygon P and a reference point o (whitened coordinates):
//! - mass: P is the signed fan of triangles (0, a, b) from the weight's centre, and in polar
//!   coordinates such a triangle has mass $h\int g(h^2 + s^2)\thinspace ds$ along its edge, with h the
//!   signed distance of the edge's line from 0, s the position along it and
//!   $g(u) = (1 - e^{-u/2})/u$ (entire and positive, so the rule's error is relative to the
//!   edge's own share);
//! - first moment: $\partial_x w = -x w$ gives $\int_P x w = -\oint w\thinspace dy$ and
//!   $\int_P y w = \oint w\thinspace dx$;
//! - second moments: $\partial_x[(x-o_x)w] = w - x(x-o_x)w$ and its companions give
//!   $\int_P (x-o_x)^2 w = m - \oint (x-o_x) w\thinspace dy - o_x F_x$,
//!   $\int_P (y-o_y)^2 w = m + \oint (y-o_y) w\thinspace dx - o_y F_y$ and
//!   $\int_P (x-o_x)(y-o_y) w = -\oint (y-o_y) w\thinspace dy - o_x F_y$, F the first moment about o.
//!
//! Each edge is integrated once (the fan's spokes cancel) by the 5-point Gauss rule, one
//! exponential per node, with a rigorous bound on the rule's error (a Bernstein-ellipse
//! bound, [`gauss_bound`](super::gauss_bound)); edges whose bound is too coarse for their
//! share are integrated again in 4 or 16 pieces. The combined bound (rule plus rounding,
//! propagated through the formulas) is checked against the fan's guarantee.
//!
//! The routes, in turn ([`boundary`]): cells small enough for the ray series
//! ([`series_moments`], $|o|\rho + \rho^2/2 \le 1$ about their bounding box's centre), which
//! needs no exponential per node and nearly always certifies; then small cells (whitened
//! radius ≤ 0.2 about their
//! bounding box's centre) lose their second moments to cancellation here (terms of the size
//! of the mass, a result of mass × radius²), so they take [`recursion_moments`] first, whose
//! terms are all of the size of the result; then these direct formulas; then the recursion
//! for cells up to radius 1 the direct formulas could not certify; then adaptive
//! Gauss–Kronrod on every edge with its a-posteriori estimates. When all of them fail (a cell
//! far out in the tail for its size) the caller fans the polygon into triangles. The mass
//! alone ([`boundary_mass`], what Proposition 1 needs of the outer cell) takes the same
//! routes with only the mass certified, which the direct formulas nearly always manage.

use nalgebra::{Matrix2, Point2, Vector2};

use super::gauss_bound::{DEGREE5, gauss5, growth_ellipse};
use super::gaussian::WhitenedMoments;
use super::gaussian_recursion::{Wanted, recursion_moments};
use super::gaussian_series::series_moments;
use super::quadrature;

/// Number of edge integrands: mass share, ∫w ds, ∫(x − oₓ)w ds, ∫(y − o_y)w ds.
const K: usize = 4;

/// One edge a → a + ℓu in whitened coordinates, with the reference point o.
#[derive(Clone, Copy)]
struct Edge {
    a: Point2<f64>,
    u: Vector2<f64>,
    len: f64,
    h: f64,
    o: Point2<f64>,
}

impl Edge {
    /// The integrands at arc length t from a.
    #[inline]
    fn integrands(&self, t: f64) -> [f64; K] {
        let p = self.a + self.u * t;
        let r2 = p.coords.norm_squared();
        // One exponential per node: expm1 where 1 − e would cancel, exp elsewhere.
        let (e, g) = if r2 < 1.0 {
            let em1 = (-0.5 * r2).exp_m1();
            (1.0 + em1, if r2 > 0.0 { -em1 / r2 } else { 0.5 })
        } else {
            let e = (-0.5 * r2).exp();
            (e, (1.0 - e) / r2)
        };
        [self.h * g, e, (p.x - self.o.x) * e, (p.y - self.o.y) * e]
    }

    /// The 5-point Gauss values over the edge in `pieces` equal pieces, rigorous bounds on
    /// their errors ([`gauss_bound`](super::gauss_bound)) and the rule's integrals of |f|.
    fn gauss(&self, pieces: usize) -> ([f64; K], [f64; K], [f64; K]) {
        let half = 0.5 * self.len / pieces as f64;
        let (mut value, mut err, mut abs) = ([0.0; K], [0.0; K], [0.0; K]);
        for p in 0..pieces {
            let t_mid = half * (2 * p + 1) as f64;
            let mut w_mid = 0.0;
            for (x, w) in gauss5() {
                let f = self.integrands(t_mid + half * x);
                if x == 0.0 {
                    w_mid = f[1];
                }
                for c in 0..K {
                    value[c] += w * f[c];
                    abs[c] += w * f[c].abs();
                }
            }
            let bound = self.rule_bound(t_mid, half, w_mid);
            for c in 0..K {
                err[c] += bound[c];
            }
        }
        for c in 0..K {
            value[c] *= half;
            abs[c] *= half;
            err[c] *= half;
        }
        (value, err, abs)
    }

    /// The bounds of [`gauss`](Self::gauss) on one piece, centred at arc length `t_mid`
    /// with half-length `half`, `w_mid` the weight there, before the scaling by `half`.
    fn rule_bound(&self, t_mid: f64, half: f64, w_mid: f64) -> [f64; K] {
        let (c, h) = (self.a + self.u * t_mid, self.u * half);
        // The integrands have offsets to the first power at most: the growth ellipse alone.
        match growth_ellipse(c, h, w_mid, DEGREE5) {
            Some(e) => {
                let (bx, by) = e.offsets(c, h, self.o);
                // |g(u)| = |∫₀^½ e^{−tu} dt| ≤ ½ max(1, |e^{−u/2}|) on the ellipse.
                [
                    self.h.abs() * 0.5 * e.weight.max(1.0),
                    e.weight,
                    bx * e.weight,
                    by * e.weight,
                ]
                .map(|m| e.tail * m)
            }
            None => [f64::INFINITY; K],
        }
    }

    /// The whole-edge bound of [`gauss`](Self::gauss) with one piece, without the rule.
    fn one_piece_bound(&self) -> [f64; K] {
        let half = 0.5 * self.len;
        let mid = self.a + self.u * half;
        let w_mid = (-0.5 * mid.coords.norm_squared()).exp();
        self.rule_bound(half, half, w_mid).map(|b| b * half)
    }
}

/// Sums over the edges of a polygon: signed values as the formulas use them, the rules'
/// error estimates and integrals of the absolute integrands.
#[derive(Default, Clone, Copy)]
struct Sums {
    mass: f64,
    /// Σ u_y ∫w, Σ u_x ∫w, Σ u_y ∫(x − oₓ)w, Σ u_x ∫(y − o_y)w, Σ u_y ∫(y − o_y)w.
    w_dy: f64,
    w_dx: f64,
    xw_dy: f64,
    yw_dx: f64,
    yw_dy: f64,
    err: [f64; K],
    abs: [f64; K],
}

impl Sums {
    /// Takes back an edge's [`add`](Self::add), to put it in again more finely.
    fn remove(&mut self, e: &Edge, value: &[f64; K], err: &[f64; K], abs: &[f64; K]) {
        let neg = |x: &[f64; K]| x.map(|v| -v);
        self.add(e, &neg(value), &neg(err), &neg(abs));
    }

    fn add(&mut self, e: &Edge, value: &[f64; K], err: &[f64; K], abs: &[f64; K]) {
        self.mass += value[0];
        self.w_dy += e.u.y * value[1];
        self.w_dx += e.u.x * value[1];
        self.xw_dy += e.u.y * value[2];
        self.yw_dx += e.u.x * value[3];
        self.yw_dy += e.u.y * value[3];
        for c in 0..K {
            self.err[c] += err[c];
            self.abs[c] += abs[c];
        }
    }
}

/// Moments about o from the sums, and bounds on the errors of the mass, of the first moment
/// and of the second-moment matrix (entry-wise).
pub(crate) struct Assembled {
    pub(crate) mass: f64,
    pub(crate) first: Vector2<f64>,
    pub(crate) second: Matrix2<f64>,
    pub(crate) err_mass: f64,
    pub(crate) err_first: f64,
    pub(crate) err_second: f64,
}

fn assemble(s: &Sums, o: &Point2<f64>, rounding: f64) -> Assembled {
    let m = s.mass;
    let first = Vector2::new(-s.w_dy - o.x * m, s.w_dx - o.y * m);
    let sxx = m - s.xw_dy - o.x * first.x;
    let syy = m + s.yw_dx - o.y * first.y;
    let sxy = -s.yw_dy - o.x * first.y;
    let on = o.coords.abs().max();
    let k = rounding;
    let err_mass = s.err[0] + k * s.abs[0];
    let err_first = s.err[1] + k * (s.abs[1] + on * m) + on * err_mass;
    let err_second = err_mass
        + s.err[2]
        + s.err[3]
        + k * (m + s.abs[2] + s.abs[3] + on * (s.abs[1] + on * m))
        + on * err_first;
    Assembled {
        mass: m,
        first,
        second: Matrix2::new(sxx, sxy, sxy, syy),
        err_mass,
        err_first,
        err_second,
    }
}

/// Whether the bounds meet the fan's guarantee: mass within ε·m/4, first moment within
/// ε·m·L/4, second moments within ε·m·L²/4 (L the polygon's radius about o), which keeps the
/// centroid within ε·L and the central moment within about ε·m·L².
pub(crate) fn meets(a: &Assembled, rel_tol: f64, size: f64) -> bool {
    let budget = 0.25 * rel_tol * a.mass;
    a.mass > 0.0
        && a.err_mass <= budget
        && a.err_first <= budget * size
        && a.err_second <= budget * size * size
}

/// Moments of $e^{-|z|^2/2}$ over the polygon whose whitened vertices `vertex(0..n)` run
/// counter-clockwise, about the whitened reference point `o` (a point of the polygon).
///
/// `None` when the polygon has zero mass or its error bound cannot meet `rel_tol` (the
/// caller then fans it into triangles).
#[cfg(test)]
pub(crate) fn boundary_moments(
    n: usize,
    vertex: impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    rel_tol: f64,
) -> Option<WhitenedMoments> {
    boundary(n, &vertex, o, rel_tol, Wanted::All).map(|(a, about)| finish(&a, about))
}

/// The mass alone of $e^{-|z|^2/2}$ over the polygon, to a relative `rel_tol`, by the same
/// routes as [`boundary_moments`] with only the mass certified (the recursion then carries
/// only its l = 0 chain, a third of the work). `None` as there.
#[cfg(test)]
pub(crate) fn boundary_mass(
    n: usize,
    vertex: impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    rel_tol: f64,
) -> Option<f64> {
    boundary(n, &vertex, o, rel_tol, Wanted::Mass).map(|(a, _)| a.mass)
}

/// The routes in turn: the recursion for small cells, the direct formulas by the 5-point
/// rule (whole edges, then in 4 or 16 pieces the edges whose bound is too coarse), the recursion for
/// medium cells the direct formulas lose to cancellation, adaptive Gauss–Kronrod. Returns
/// the moments with the point they are taken about.
pub(crate) fn boundary(
    n: usize,
    vertex: &impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    rel_tol: f64,
    wanted: Wanted,
) -> Option<(Assembled, Point2<f64>)> {
    if n < 3 {
        return None;
    }
    let edge = |k: usize| -> Option<Edge> {
        let (a, b) = (vertex(k), vertex((k + 1) % n));
        let d = b - a;
        let len = d.norm();
        if !(len > 0.0) {
            return None;
        }
        let u = d / len;
        Some(Edge {
            a,
            u,
            len,
            h: a.x * u.y - a.y * u.x,
            o,
        })
    };
    // Relative rounding of one edge's share (a 5-term rule of values a few ulps off) and of
    // summing n of them.
    let rounding = (16 + n) as f64 * f64::EPSILON;
    // The recursion takes its moments about the centre of the bounding box, where the
    // polygon's radius (which sets the truncation order) is smallest or nearly so.
    let (lo, hi) = (1..n)
        .map(vertex)
        .fold((vertex(0), vertex(0)), |(lo, hi), v| {
            (lo.inf(&v), hi.sup(&v))
        });
    let centre = nalgebra::center(&lo, &hi);
    let centre_size = radius_about(n, vertex, centre);
    // Small cells first take the series along the fan's rays: no exponential per node.
    if let Some(a) = series_moments(n, vertex, centre, centre_size, rel_tol, wanted) {
        return Some((a, centre));
    }
    let size = radius_about(n, vertex, o);
    let recursion = |limit: f64| {
        (centre_size <= limit)
            .then(|| recursion_moments(n, vertex, centre, centre_size, rel_tol, wanted))
            .flatten()
            .map(|a| (a, centre))
    };
    // Small cells lose their second moments to cancellation in the direct formulas, so they
    // take the recursion first; the mass alone never needs it first.
    let tried_first = wanted == Wanted::All && centre_size <= SERIES_FIRST_SIZE;
    if tried_first && let Some(a) = recursion(SERIES_FIRST_SIZE) {
        return Some(a);
    }
    let certified = |sums: &Sums| {
        let mut a = assemble(sums, &o, rounding);
        if wanted == Wanted::Mass {
            (a.err_first, a.err_second) = (0.0, 0.0);
        }
        meets(&a, rel_tol, size).then_some((a, o))
    };
    let mut sums = Sums::default();
    let mut perimeter = 0.0;
    for k in 0..n {
        if let Some(e) = edge(k) {
            let (v, err, abs) = e.gauss(1);
            sums.add(&e, &v, &err, &abs);
            perimeter += e.len;
        }
    }
    if let Some(a) = certified(&sums) {
        return Some(a);
    }
    // Should the rule's bounds be what fails, integrate again in pieces the edges whose bound
    // exceeds their share of the budget (the bound falls like the 10th power of the piece).
    let rule_free = Sums {
        err: [0.0; K],
        ..sums
    };
    if sums.mass > 0.0 && certified(&rule_free).is_some() {
        let on = o.coords.abs().max();
        let budget = 0.25 * rel_tol * sums.mass;
        let limit = [
            budget / ((1.0 + on) * (1.0 + on)),
            budget * size / (1.0 + on),
            budget * size * size,
            budget * size * size,
        ];
        for k in 0..n {
            let Some(e) = edge(k) else { continue };
            let share = 0.5 * e.len / perimeter;
            let coarse = |err: &[f64; K]| (0..K).any(|c| err[c] > share * limit[c]);
            if !coarse(&e.one_piece_bound()) {
                continue;
            }
            let (v, err, abs) = e.gauss(1);
            sums.remove(&e, &v, &err, &abs);
            let mut finer = e.gauss(4);
            if coarse(&finer.1) {
                finer = e.gauss(16);
            }
            sums.add(&e, &finer.0, &finer.1, &finer.2);
        }
        if let Some(a) = certified(&sums) {
            return Some(a);
        }
    }
    if !tried_first && let Some(a) = recursion(SERIES_FALLBACK_SIZE) {
        return Some(a);
    }
    if !(sums.mass > 0.0) {
        return None;
    }
    // Last: adaptive Gauss–Kronrod (7/15) per edge, asked for the relative tolerance that the
    // sums so far say the bound needs (or the rounding floor), and charged its own error
    // estimates.
    let (m, on, a) = (sums.mass, o.coords.abs().max(), &sums.abs);
    let budget = 0.25 * rel_tol * m;
    let t = [
        budget / a[0],
        budget * size / (a[1] + on * a[0]),
        budget * size * size / (a[0] + a[2] + a[3] + on * (a[1] + on * a[0])),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
        * 0.5;
    if !(t > 0.0) {
        return None;
    }
    let mut sums = Sums::default();
    for j in 0..n {
        if let Some(e) = edge(j) {
            let (v, err, abs) = quadrature::try_integrate_with_error(
                |s| Ok(e.integrands(s)),
                0.0,
                e.len,
                t,
                [0.0; K],
            )?;
            sums.add(&e, &v, &err, &abs);
        }
    }
    certified(&sums)
}

/// The polygon's radius about o: its farthest vertex.
fn radius_about(n: usize, vertex: &impl Fn(usize) -> Point2<f64>, o: Point2<f64>) -> f64 {
    // One square root: it is monotone and correctly rounded, so this is the largest norm.
    (0..n)
        .map(|k| (vertex(k) - o).norm_squared())
        .fold(0.0_f64, f64::max)
        .sqrt()
}

/// Cells up to this whitened radius (about their bounding box's centre) take
/// [`recursion_moments`] first for all moments: for them the direct formulas lose the second
/// moments to cancellation (their terms are of the size of the mass, the result of the size
/// of mass × radius²). Larger cells try the cheaper direct formulas first; measured on the
/// planner's cells, 0.2 does the least work.
const SERIES_FIRST_SIZE: f64 = 0.2;

/// Cells up to this whitened radius that the direct formulas cannot certify try the recursion
/// before the adaptive rule (its truncation order is then still within reach).
const SERIES_FALLBACK_SIZE: f64 = 1.0;

pub(crate) fn finish(a: &Assembled, o: Point2<f64>) -> WhitenedMoments {
    let d = a.first / a.mass;
    WhitenedMoments {
        mass: a.mass,
        centroid: o + d,
        central: a.second - d * d.transpose() * a.mass,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::coverage::density::fan_moments;
    use crate::coverage::{Density, Gaussian, Moments};
    use nalgebra::Matrix2;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    /// A star-shaped polygon about `c`: `n` vertices at angles 2πk/n, radii in [r/2, r]
    /// (convex when `jagged` is false: all radii r, an n-gon).
    fn star(rng: &mut StdRng, c: Point2<f64>, r: f64, n: usize, jagged: bool) -> Vec<Point2<f64>> {
        let phase = rng.random_range(0.0..1.0);
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * (k as f64 + phase) / n as f64;
                let rk = if jagged {
                    r * rng.random_range(0.5..1.0)
                } else {
                    r
                };
                c + Vector2::new(t.cos(), t.sin()) * rk
            })
            .collect()
    }

    fn assert_close(a: &Moments, b: &Moments, size: f64, tol: f64) {
        let rel_m = (a.mass() - b.mass()).abs() / b.mass();
        let dc = (a.centroid().unwrap() - b.centroid().unwrap()).norm() / size;
        let ds = (a.central_second_moment() - b.central_second_moment()).abs()
            / (b.mass() * size * size);
        assert!(
            rel_m < tol && dc < tol && ds < tol,
            "{rel_m:e} {dc:e} {ds:e}"
        );
    }

    #[test]
    fn boundary_moments_equal_fan_moments_on_convex_and_star_cells() {
        let mut rng = StdRng::seed_from_u64(7);
        let paper = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt()).unwrap();
        let tilted =
            Gaussian::new(Point2::new(6.0, 3.0), Matrix2::new(4.0, 1.5, 1.5, 2.0)).unwrap();
        let mut used = 0;
        for trial in 0..400 {
            let g = if trial % 2 == 0 { &paper } else { &tilted };
            let c = Point2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0));
            let r = rng.random_range(0.05..3.0);
            let n = rng.random_range(3..50);
            let v = star(&mut rng, c, r, n, trial % 3 == 0);
            let z = |k: usize| g.whiten(&v[k]);
            if trial % 2 == 0 && boundary_moments(n, z, g.whiten(&c), 1e-10).is_some() {
                used += 1;
            }
            let fast = g.polygon_moments(&c, &v, 1e-10).unwrap();
            let fan = fan_moments(g, &c, &v, 1e-11).unwrap();
            assert_close(&fast, &fan, r, 1e-10);
        }
        // On the paper's density most cells take a one-pass path (direct formulas, or the
        // recursion for small cells) rather than the fan; the rest (cells far out in the tail
        // for their size) fall back, and all agree with the fan.
        assert!(
            used > 155,
            "boundary path used on {used} of 200 paper cells"
        );
    }

    #[test]
    fn mass_route_agrees_with_all_moments_and_the_fan() {
        // Star-shaped cells from planner size (whitened radius ≈ 0.005) up, near and far.
        let mut rng = StdRng::seed_from_u64(13);
        let g = Gaussian::isotropic(Point2::new(2.0, 2.0), 12.5_f64.sqrt()).unwrap();
        for trial in 0..300 {
            let c = Point2::new(rng.random_range(-6.0..14.0), rng.random_range(-6.0..14.0));
            let r = 10f64.powf(rng.random_range(-1.6..0.5));
            let n = rng.random_range(3..40);
            let v = star(&mut rng, c, r, n, trial % 2 == 0);
            let z = |k: usize| g.whiten(&v[k]);
            let fan = fan_moments(&g, &c, &v, 1e-12).unwrap().mass();
            let alone = g.polygon_mass(&c, &v, 1e-10).unwrap();
            let all = g.polygon_moments(&c, &v, 1e-10).unwrap().mass();
            assert!((alone - fan).abs() <= 1.1e-10 * fan, "{alone} vs fan {fan}");
            assert!((all - fan).abs() <= 1.1e-10 * fan, "{all} vs fan {fan}");
            if let Some(m) = boundary_mass(n, z, g.whiten(&c), 1e-10) {
                let scale = g.weight() * 12.5;
                assert!((m * scale - fan).abs() <= 1.1e-10 * fan);
            }
        }
    }

    #[test]
    fn far_or_narrow_cases_fall_back_and_stay_accurate() {
        // σ = 0.3 with cells many σ away: the edges' shares cancel, the bound says so, and the
        // fan takes over.
        let mut rng = StdRng::seed_from_u64(11);
        let narrow = Gaussian::isotropic(Point2::new(0.0, 0.0), 0.3).unwrap();
        let mut fell_back = 0;
        for _ in 0..100 {
            let c = Point2::new(rng.random_range(0.5..4.0), rng.random_range(0.5..4.0));
            let r = rng.random_range(0.01..0.5);
            let v = star(&mut rng, c, r, 12, false);
            let z = |k: usize| narrow.whiten(&v[k]);
            if boundary_moments(v.len(), z, narrow.whiten(&c), 1e-10).is_none() {
                fell_back += 1;
            }
            let fast = narrow.polygon_moments(&c, &v, 1e-10).unwrap();
            let fan = fan_moments(&narrow, &c, &v, 1e-11).unwrap();
            if fan.mass() > 0.0 {
                assert_close(&fast, &fan, r, 1e-9);
            }
        }
        assert!(fell_back > 0);
    }
}

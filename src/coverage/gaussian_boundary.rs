//! Moments of the standard weight $e^{-|z|^2/2}$ over a whole polygon from one pass over its
//! edges (Green's theorem), with a-posteriori error bounds.
//!
//! For a counter-clockwise polygon P and a reference point o (whitened coordinates):
//! - mass: P is the signed fan of triangles (0, a, b) from the weight's centre, and in polar
//!   coordinates such a triangle has mass $h\int g(h^2 + s^2)\,ds$ along its edge, with h the
//!   signed distance of the edge's line from 0, s the position along it and
//!   $g(u) = (1 - e^{-u/2})/u$ (entire and positive, so the rule's error is relative to the
//!   edge's own share);
//! - first moment: $\partial_x w = -x w$ gives $\int_P x w = -\oint w\,dy$ and
//!   $\int_P y w = \oint w\,dx$;
//! - second moments: $\partial_x[(x-o_x)w] = w - x(x-o_x)w$ and its companions give
//!   $\int_P (x-o_x)^2 w = m - \oint (x-o_x) w\,dy - o_x F_x$,
//!   $\int_P (y-o_y)^2 w = m + \oint (y-o_y) w\,dx - o_y F_y$ and
//!   $\int_P (x-o_x)(y-o_y) w = -\oint (y-o_y) w\,dy - o_x F_y$, F the first moment about o.
//!
//! Each edge is integrated once (the fan's spokes cancel) with one exponential per node. The
//! combined error bound (rule estimates plus rounding, propagated through the formulas) is
//! checked against the fan's guarantee; when cancellation between the edges' shares (a cell
//! far from the weight's centre, relative to its size) would break it, the caller falls back
//! to the triangle fan.
//!
//! Small cells (whitened radius ≤ 0.5, nearly every planner cell) lose their second moments
//! to that cancellation (terms of the size of the mass, a result of mass × radius²), so they
//! try [`recursion_moments`] first, whose terms are all of the size of the result.

use nalgebra::{Matrix2, Point2, Vector2};

use super::gaussian::WhitenedMoments;
use super::quadrature;

/// Abscissae of the 7-point Kronrod extension of the 3-point Gauss rule on [-1, 1]:
/// non-negative half, largest first, the last one the centre. Nodes 1 and 3 are Gauss nodes.
pub(crate) const K7_NODES: [f64; 4] = [
    0.960_491_268_708_020_3,
    0.774_596_669_241_483_4,
    0.434_243_749_346_802_6,
    0.0,
];

/// Kronrod weights matching [`K7_NODES`].
pub(crate) const K7_WEIGHTS: [f64; 4] = [
    0.104_656_226_026_467_27,
    0.268_488_089_868_333_44,
    0.401_397_414_775_962_2,
    0.450_916_538_658_474_14,
];

/// Weights of the 3-point Gauss rule on nodes 1 and 3 of [`K7_NODES`].
pub(crate) const G3_WEIGHTS: [f64; 2] = [5.0 / 9.0, 8.0 / 9.0];

/// The 7 nodes on [-1, 1] with their K7 and G3 weights (0 off the Gauss nodes).
pub(crate) fn k7_rule() -> [(f64, f64, f64); 7] {
    let mut rule = [(0.0, 0.0, 0.0); 7];
    for k in 0..4 {
        let wg = match k {
            1 => G3_WEIGHTS[0],
            3 => G3_WEIGHTS[1],
            _ => 0.0,
        };
        rule[k] = (-K7_NODES[k], K7_WEIGHTS[k], wg);
        rule[6 - k] = (K7_NODES[k], K7_WEIGHTS[k], wg);
    }
    rule
}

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

    /// The K7 values, |K7 − G3| error estimates and K7 integrals of |f| over the edge.
    fn k7(&self) -> ([f64; K], [f64; K], [f64; K]) {
        let half = 0.5 * self.len;
        let (mut kron, mut gauss, mut abs) = ([0.0; K], [0.0; K], [0.0; K]);
        for (x, wk, wg) in k7_rule() {
            let f = self.integrands(half * (1.0 + x));
            for c in 0..K {
                kron[c] += wk * f[c];
                gauss[c] += wg * f[c];
                abs[c] += wk * f[c].abs();
            }
        }
        let mut err = [0.0; K];
        for c in 0..K {
            err[c] = ((kron[c] - gauss[c]) * half).abs();
            kron[c] *= half;
            abs[c] *= half;
        }
        (kron, err, abs)
    }
}

/// Sums over the edges of a polygon: signed values as the formulas use them, the rules'
/// error estimates and integrals of the absolute integrands.
#[derive(Default)]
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
struct Assembled {
    mass: f64,
    first: Vector2<f64>,
    second: Matrix2<f64>,
    err_mass: f64,
    err_first: f64,
    err_second: f64,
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
fn meets(a: &Assembled, rel_tol: f64, size: f64) -> bool {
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
pub(crate) fn boundary_moments(
    n: usize,
    vertex: impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    rel_tol: f64,
) -> Option<WhitenedMoments> {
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
    let size = (0..n)
        .map(|k| (vertex(k) - o).norm())
        .fold(0.0_f64, f64::max);
    // Relative rounding of one edge's share (a 7-term rule of values a few ulps off) and of
    // summing n of them.
    let rounding = (16 + n) as f64 * f64::EPSILON;
    // Small cells: the cancellation-free recursion first.
    if size <= SERIES_MAX_SIZE
        && let Some(w) = recursion_moments(n, &vertex, o, size, rel_tol)
    {
        return Some(w);
    }
    // First pass: the cheap 7-point rule on every edge.
    let mut sums = Sums::default();
    for k in 0..n {
        if let Some(e) = edge(k) {
            let (v, err, abs) = e.k7();
            sums.add(&e, &v, &err, &abs);
        }
    }
    let first = assemble(&sums, &o, rounding);
    if meets(&first, rel_tol, size) {
        return Some(finish(&first, o));
    }
    if !(first.mass > 0.0) {
        return None;
    }
    // Second pass: adaptive Gauss–Kronrod (7/15) per edge, asked for the relative tolerance
    // that the first pass's sums say the bound needs (or the rounding floor), and charged its
    // own error estimates.
    let (m, on, a) = (first.mass, o.coords.abs().max(), &sums.abs);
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
            let (v, err, abs) =
                quadrature::integrate_with_error(|s| Ok(e.integrands(s)), 0.0, e.len, t, [0.0; K])
                    .ok()?;
            sums.add(&e, &v, &err, &abs);
        }
    }
    let second = assemble(&sums, &o, rounding);
    meets(&second, rel_tol, size).then(|| finish(&second, o))
}

/// Cells up to this whitened radius take [`recursion_moments`] first: for them the direct
/// formulas lose the second moments to cancellation (their terms are of the size of the mass,
/// the result of the size of mass × radius²).
const SERIES_MAX_SIZE: f64 = 0.5;

/// Highest power of ξ = x − oₓ that [`recursion_moments`] may keep.
const SERIES_ORDER: usize = 18;

/// Array length for the recursion's tables (powers 0..=SERIES_ORDER + 2).
const SERIES_LEN: usize = SERIES_ORDER + 3;

/// The smallest truncation order J (even, 6..=SERIES_ORDER + 2) whose truncation error,
/// carried down the recursion, stays below a tenth of the budgets of [`meets`] for a polygon
/// of mass at least `mass_low`, mass bound `mass_bound`, radius `size` about o. The
/// certificate in [`recursion_moments`] still charges the truncation in full; this only
/// avoids carrying powers that cannot matter.
fn series_order(size: f64, ox: f64, mass_bound: f64, mass_low: f64, rel_tol: f64) -> usize {
    let budget = 0.025 * rel_tol * mass_low;
    let limit = [budget, budget * size, budget * size * size];
    let mut order = 6;
    while order < SERIES_ORDER + 2 {
        let fits = (0..3).all(|l| {
            let mut e = [0.0; SERIES_LEN];
            e[order] = size.powi((order + l) as i32) * mass_bound;
            e[order - 1] = size.powi((order - 1 + l) as i32) * mass_bound;
            for k in (0..order - 1).rev() {
                e[k] = (ox * e[k + 1] + e[k + 2]) / (k + 1) as f64;
            }
            // A_{k,l} with k + l ≤ 2 enter the moments of order k + l.
            (0..3 - l).all(|k| e[k] <= limit[k + l])
        });
        if fits {
            return order;
        }
        order += 2;
    }
    SERIES_ORDER + 2
}

/// Moments of a small polygon about o through the downward recursion
/// $(k+1)A_{k,l} = B_{k+1,l} + o_x A_{k+1,l} + A_{k+2,l}$ for
/// $A_{k,l} = \int_P \xi^k\eta^l w$ ($\xi = x - o_x$, $\eta = y - o_y$), with
/// $B_{j,l} = \oint \xi^j\eta^l w\,dy$ from the 15-point Kronrod rule along the edges (its
/// embedded 7-point Gauss rule, exact to degree 13, gives the error estimate). It follows from
/// $\partial_x[\xi^{k+1}\eta^l w] = (k+1)\xi^k\eta^l w - x\,\xi^{k+1}\eta^l w$; every term is
/// of the size of the result, so small cells lose nothing to cancellation. The recursion
/// starts from $A \approx 0$ beyond an order J chosen from the cell's size ([`series_order`]),
/// charged its bound $|A_{k,l}| \le \rho^{k+l} M$ (ρ the radius about o, M a bound on the
/// mass), and carries that and the rule's error estimates down to the moments.
fn recursion_moments(
    n: usize,
    vertex: &impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    size: f64,
    rel_tol: f64,
) -> Option<WhitenedMoments> {
    let mut area2 = 0.0;
    for k in 0..n {
        let (a, c) = (vertex(k), vertex((k + 1) % n));
        area2 += (a.x - o.x) * (c.y - o.y) - (a.y - o.y) * (c.x - o.x);
    }
    if !(area2 > 0.0) {
        return None;
    }
    // w ≤ e^{−d²/2} on the polygon, d ≥ |o| − ρ its distance from the weight's centre, and
    // w ≥ e^{−(|o| + ρ)²/2}.
    let on = o.coords.norm();
    let reach = (on - size).max(0.0);
    let mass_bound = 0.5 * area2 * (-0.5 * reach * reach).exp();
    let mass_low = 0.5 * area2 * (-0.5 * (on + size) * (on + size)).exp();
    let ox = o.x.abs();
    let order = series_order(size, ox, mass_bound, mass_low, rel_tol);
    // b[l][j] = B_{j,l} for j = 0..=order (j = 0 unused), with error estimates.
    let mut b = [[0.0; SERIES_LEN]; 3];
    let mut be = [[0.0; SERIES_LEN]; 3];
    let rule = quadrature::kronrod_rule();
    let rounding = (16 + n) as f64 * f64::EPSILON;
    // size^j: |ξ|, |η| ≤ ρ on every edge (distance to o is convex along a segment).
    let mut size_pow = [1.0; SERIES_LEN + 2];
    for j in 1..SERIES_LEN + 2 {
        size_pow[j] = size_pow[j - 1] * size;
    }
    for k in 0..n {
        let (a, c) = (vertex(k), vertex((k + 1) % n));
        let d = c - a;
        if d.y == 0.0 {
            continue;
        }
        let half = 0.5;
        // K15 sums and K15 − G7 sums of ξ^j η^l w.
        let (mut kron, mut diff) = ([[0.0; SERIES_LEN]; 3], [[0.0; SERIES_LEN]; 3]);
        let mut e_max = 0.0_f64;
        for &(x, wk, wg) in &rule {
            let p = a + d * (half * (1.0 + x));
            let (xi, eta) = (p.x - o.x, p.y - o.y);
            let e = (-0.5 * p.coords.norm_squared()).exp();
            e_max = e_max.max(e);
            // Powers of ξ in two interleaved chains (shorter dependency).
            let mut xi_pow = [0.0; SERIES_LEN];
            let xi2 = xi * xi;
            xi_pow[0] = 1.0;
            xi_pow[1] = xi;
            for j in 2..=order {
                xi_pow[j] = xi_pow[j - 2] * xi2;
            }
            let pw = &xi_pow[1..=order];
            let mut le = e;
            for l in 0..3 {
                let (ck, cd) = (wk * le, (wk - wg) * le);
                for ((k, d), &p) in kron[l][1..=order]
                    .iter_mut()
                    .zip(diff[l][1..=order].iter_mut())
                    .zip(pw)
                {
                    *k += ck * p;
                    *d += cd * p;
                }
                le *= eta;
            }
        }
        // ∮ f dy over the edge = d_y ∫₀¹ f dt; the rule ran on [0, 1] with half-width ½.
        // Rounding is charged on Σ wₖ|f| ≤ 2 ρ^{j+l} max w (the weights sum to 2).
        let scale = d.y * half;
        for l in 0..3 {
            for j in 1..=order {
                b[l][j] += scale * kron[l][j];
                be[l][j] += (scale * diff[l][j]).abs()
                    + rounding * (scale * 2.0 * size_pow[j + l] * e_max).abs();
            }
        }
    }
    // a[l][k], e[l][k] for k = 0..=order.
    let mut a = [[0.0; SERIES_LEN]; 3];
    let mut e = [[0.0; SERIES_LEN]; 3];
    for l in 0..3 {
        e[l][order] = size_pow[order + l] * mass_bound;
        e[l][order - 1] = size_pow[order - 1 + l] * mass_bound;
        for k in (0..order - 1).rev() {
            let next2 = if k + 2 < order - 1 { a[l][k + 2] } else { 0.0 };
            a[l][k] = (b[l][k + 1] + o.x * a[l][k + 1] + next2) / (k + 1) as f64;
            e[l][k] = (be[l][k + 1] + ox * e[l][k + 1] + e[l][k + 2]) / (k + 1) as f64
                + 4.0 * f64::EPSILON * a[l][k].abs();
        }
    }
    let m = a[0][0];
    let assembled = Assembled {
        mass: m,
        first: Vector2::new(a[0][1], a[1][0]),
        second: Matrix2::new(a[0][2], a[1][1], a[1][1], a[2][0]),
        err_mass: e[0][0],
        err_first: e[0][1].max(e[1][0]),
        err_second: e[0][2].max(e[1][1]).max(e[2][0]),
    };
    meets(&assembled, rel_tol, size).then(|| finish(&assembled, o))
}

fn finish(a: &Assembled, o: Point2<f64>) -> WhitenedMoments {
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

    #[test]
    fn k7_is_exact_to_degree_11_and_g3_to_5() {
        for d in 0..=11 {
            let exact = if d % 2 == 0 {
                2.0 / (d as f64 + 1.0)
            } else {
                0.0
            };
            let (mut k, mut g) = (0.0, 0.0);
            for (x, wk, wg) in k7_rule() {
                k += wk * x.powi(d);
                g += wg * x.powi(d);
            }
            assert!((k - exact).abs() < 1e-15, "K7 degree {d}: {k} vs {exact}");
            if d <= 5 {
                assert!((g - exact).abs() < 1e-15, "G3 degree {d}: {g} vs {exact}");
            }
        }
    }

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

//! Moments of $w(z) = e^{-|z|^2/2}$ over a small polygon from a fan of rays and a power series
//! along each ray: no exponential per node, Gauss rules that are exact for the truncated
//! series, and a rigorous bound on the truncation.
//!
//! With a reference point o and $d = z - o$, $w(o + d) = e^{-|o|^2/2} f(d)$ where
//! $f(d) = e^{-o\cdot d - |d|^2/2}$. The signed triangles $(o, d_k, d_{k+1})$ sum to the polygon
//! whatever o is. In one of them $d = r\thinspace p(u)$ with $p(u) = d_k + u(d_{k+1} - d_k)$,
//! $r, u \in [0, 1]$ and $dA = c_k\thinspace r\thinspace dr\thinspace du$, $c_k = d_k \times d_{k+1}$, so
//! $$\int d^{\alpha} f\thinspace dA = c_k \int_0^1 p(u)^{\alpha} S_{|\alpha|}(u)\thinspace du,\qquad
//! S_j = \int_0^1 r^{1+j} f(r\thinspace p)\thinspace dr.$$
//! Along a ray $f(rp) = e^{-ar - br^2}$ with $a = o\cdot p$, $b = |p|^2/2$, whose Taylor
//! coefficients obey $c_0 = 1$, $c_1 = -a$, $n c_n = -a c_{n-1} - 2b c_{n-2}$; hence
//! $S_j = \sum_n c_n / (n + j + 2)$.
//!
//! - **Exact rule.** Kept to $n \le N$, $c_n$ is a polynomial of degree n in u, so the
//!   integrand of $S_j$ times $p^\alpha$ has degree $N + |\alpha|$ and the G-point
//!   Gauss–Legendre rule with $2G - 1 \ge N + 2$ integrates it exactly (to rounding).
//! - **Truncation.** $|c_n| \le \hat c_n$, the coefficients of $e^{Ar + Br^2}$ with
//!   $A = \max_k |o\cdot d_k| \ge |a|$ (a is linear along an edge) and
//!   $B = \rho^2/2 \ge b$ (ρ the largest $|d_k|$, which bounds |d| on the polygon), so every $S_j$ is off by at most
//!   $\sum_{n > N}\hat c_n/(N + 3) = (e^{A+B} - \sum_{n\le N}\hat c_n)/(N + 3)$. N is the
//!   smallest order whose bound, summed over the fan ($\sum_k |c_k|$), meets four fifths of
//!   the budget of [`meets`]; the rest is left to rounding.
//! - **Rounding.** Every term is at most $e^{A+B}$ times the weights, and the result at least
//!   $e^{-(A+B)}$ times the area: for small cells ($A + B \le$ [`SERIES_LIMIT`]) nothing
//!   cancels, and the bound charges each node's recursion, the sums and the rule's nodes.

use std::f64::consts::PI;
use std::sync::LazyLock;

use nalgebra::{Matrix2, Point2, Vector2};

use super::gaussian_boundary::{Assembled, meets};
use super::gaussian_recursion::Wanted;

/// Highest series order N.
const MAX_ORDER: usize = 22;

/// Most Gauss nodes per edge: $\lceil (N + 3)/2 \rceil$ at N = [`MAX_ORDER`].
const MAX_NODES: usize = MAX_ORDER.div_ceil(2) + 2;

/// Cells with $A + B = |o|\rho + \rho^2/2$ above this take another route: the series grows
/// long and its terms (up to $e^{A+B}$) outgrow the result (down to $e^{-(A+B)}$).
const SERIES_LIMIT: f64 = 1.0;

/// Nodes processed together: independent lanes, so the recursions overlap and vectorise.
const LANES: usize = 4;

/// One value per lane.
type V = wide::f64x4;

/// Constants of the series: 1/n, 1/(n + 2) (the truncation's weight), and at step n the
/// row (n − 1, 1/(n!(n + 2)), 1/(n!(n + 3)), 1/(n!(n + 4))) that the recursion for
/// g_n = n! c_n and the sums $S_0, S_1, S_2$ use (one load a step).
struct Inverses {
    inv: [f64; MAX_ORDER + 1],
    tail_weight: [f64; MAX_ORDER + 2],
    steps: [[f64; 4]; MAX_ORDER + 1],
}

/// A `static`, not a `const`: indexing a `const` table copies it at every use.
static INVERSES: Inverses = {
    let mut t = Inverses {
        inv: [0.0; MAX_ORDER + 1],
        tail_weight: [0.0; MAX_ORDER + 2],
        steps: [[0.0; 4]; MAX_ORDER + 1],
    };
    let mut n = 0;
    let mut inv_factorial = 1.0;
    while n <= MAX_ORDER + 1 {
        t.tail_weight[n] = 1.0 / (n + 2) as f64;
        if n <= MAX_ORDER {
            if n > 0 {
                t.inv[n] = 1.0 / n as f64;
                t.steps[n][0] = (n - 1) as f64;
                inv_factorial /= n as f64;
            }
            let mut j = 0;
            while j < 3 {
                t.steps[n][j + 1] = inv_factorial / (n + j + 2) as f64;
                j += 1;
            }
        }
        n += 1;
    }
    t
};

/// A Gauss–Legendre rule on [0, 1]: (node, weight), the first `len` entries used.
type Rule = [(f64, f64); MAX_NODES];

/// The rules of up to [`LANES`] nodes as (nodes, weights) lanes, padded with weight 0 at 0.
static PADDED: LazyLock<[([f64; LANES], [f64; LANES]); LANES + 1]> = LazyLock::new(|| {
    std::array::from_fn(|g| {
        let (mut u, mut w) = ([0.0; LANES], [0.0; LANES]);
        for (i, &(ui, wi)) in RULES[g][..g].iter().enumerate() {
            (u[i], w[i]) = (ui, wi);
        }
        (u, w)
    })
});

/// `RULES[g]`: the g-point rule, g = 1..=[`MAX_NODES`].
static RULES: LazyLock<[Rule; MAX_NODES + 1]> =
    LazyLock::new(|| std::array::from_fn(gauss_legendre));

/// $P_g(x)$ and $P_g'(x)$ by the three-term recurrence.
fn legendre(g: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 1..g {
        let k = k as f64;
        (p0, p1) = (p1, ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0));
    }
    let dp = g as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

/// The g-point Gauss–Legendre rule mapped to [0, 1] (Newton on the roots of $P_g$).
fn gauss_legendre(g: usize) -> Rule {
    let mut rule = [(0.0, 0.0); MAX_NODES];
    for (i, slot) in rule.iter_mut().enumerate().take(g) {
        let mut x = (PI * (i as f64 + 0.75) / (g as f64 + 0.5)).cos();
        for _ in 0..60 {
            let (p, dp) = legendre(g, x);
            let step = p / dp;
            x -= step;
            if step.abs() <= 1e-17 {
                break;
            }
        }
        let (_, dp) = legendre(g, x);
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        *slot = (0.5 * (1.0 - x), 0.5 * w);
    }
    rule
}

/// Up to [`LANES`] nodes: the weight (edge cross product × rule weight) and the point p.
struct Lanes {
    len: usize,
    wc: [f64; LANES],
    px: [f64; LANES],
    py: [f64; LANES],
}

impl Lanes {
    const EMPTY: Lanes = Lanes {
        len: 0,
        wc: [0.0; LANES],
        px: [0.0; LANES],
        py: [0.0; LANES],
    };
}

/// Running sums about o: mass, first moment, second-moment entries xx, xy, yy.
#[derive(Default)]
struct Sums {
    mass: f64,
    fx: f64,
    fy: f64,
    qxx: f64,
    qxy: f64,
    qyy: f64,
}

/// Adds the lanes' nodes to `sums` and empties them. `ALL` computes $S_1$ and $S_2$ too.
#[inline]
fn flush<const ALL: bool>(lanes: &mut Lanes, o: Point2<f64>, order: usize, sums: &mut Sums) {
    let (px, py, wc) = (V::from(lanes.px), V::from(lanes.py), V::from(lanes.wc));
    add_nodes::<ALL>(wc, px, py, o, order, sums);
    lanes.len = 0;
}

/// Adds to `sums` the nodes p = (`px`, `py`) with weights `wc` (one per lane).
#[inline]
fn add_nodes<const ALL: bool>(wc: V, px: V, py: V, o: Point2<f64>, order: usize, sums: &mut Sums) {
    // −a and −2b of every lane's ray.
    let na = -(px * o.x + py * o.y);
    let nb = -(px * px + py * py);
    // g_n = n!·c_n obeys g_n = −a g_{n−1} − 2b (n − 1) g_{n−2}: no division on the chain.
    let [g0, g1] = [INVERSES.steps[0], INVERSES.steps[1]];
    let mut prev = V::splat(1.0);
    let mut cur = na;
    let mut s0 = na * g1[1] + g0[1];
    let mut s1 = na * g1[2] + g0[2];
    let mut s2 = na * g1[3] + g0[3];
    for &[k, t0, t1, t2] in &INVERSES.steps[2..=order.min(MAX_ORDER)] {
        let c = na * cur + (nb * k) * prev;
        prev = cur;
        cur = c;
        s0 += c * t0;
        if ALL {
            s1 += c * t1;
            s2 += c * t2;
        }
    }
    sums.mass += (wc * s0).reduce_add();
    if ALL {
        let f = wc * s1;
        sums.fx += (f * px).reduce_add();
        sums.fy += (f * py).reduce_add();
        let q = wc * s2;
        let (qx, qy) = (q * px, q * py);
        sums.qxx += (qx * px).reduce_add();
        sums.qxy += (qx * py).reduce_add();
        sums.qyy += (qy * py).reduce_add();
    }
}

/// The truncation order N and its bound per unit of $|c_k|$ (see the module docs), or
/// `None` if no N ≤ [`MAX_ORDER`] meets `limit`. `e` is an upper bound on $e^{A+B}$.
fn series_order(a: f64, b: f64, e: f64, limit: f64) -> Option<(usize, f64)> {
    let (mut prev, mut cur) = (1.0, a);
    let mut partial = 1.0 + a;
    for n in 2..=MAX_ORDER {
        (prev, cur) = (cur, (a * cur + 2.0 * b * prev) * INVERSES.inv[n]);
        partial += cur;
        // The partial sum of positive terms is within (n + 1)ε of the true one.
        let tail = ((e - partial).max(0.0) + 4.0 * (n + 2) as f64 * f64::EPSILON * e)
            * INVERSES.tail_weight[n + 1];
        if tail <= limit {
            return Some((n, tail));
        }
    }
    None
}

/// The sums over every edge's `nodes` Gauss nodes, the polygon's vertices relative to o
/// being `d(0..n)`, each node's series of `order` terms.
fn place_nodes<const ALL: bool>(
    n: usize,
    d: &impl Fn(usize) -> Vector2<f64>,
    o: Point2<f64>,
    order: usize,
    nodes: usize,
) -> Sums {
    let mut sums = Sums::default();
    if nodes <= LANES {
        // One edge's nodes fill the lanes, the rule padded with weight-0 nodes.
        let (u, w) = (V::from(PADDED[nodes].0), V::from(PADDED[nodes].1));
        let mut start = d(0);
        for k in 0..n {
            let end = d(if k + 1 == n { 0 } else { k + 1 });
            let c = start.x * end.y - start.y * end.x;
            if c != 0.0 {
                let (wc, px, py) = (
                    w * c,
                    u * (end.x - start.x) + start.x,
                    u * (end.y - start.y) + start.y,
                );
                add_nodes::<ALL>(wc, px, py, o, order, &mut sums);
            }
            start = end;
        }
        return sums;
    }
    let rule = &RULES[nodes][..nodes];
    let mut lanes = Lanes::EMPTY;
    let mut start = d(0);
    for k in 0..n {
        let end = d(if k + 1 == n { 0 } else { k + 1 });
        let c = start.x * end.y - start.y * end.x;
        if c != 0.0 {
            let step = end - start;
            for &(u, w) in rule {
                let i = lanes.len;
                lanes.wc[i] = c * w;
                lanes.px[i] = start.x + u * step.x;
                lanes.py[i] = start.y + u * step.y;
                lanes.len += 1;
                if lanes.len == LANES {
                    flush::<ALL>(&mut lanes, o, order, &mut sums);
                }
            }
        }
        start = end;
    }
    if lanes.len > 0 {
        // The unused lanes still hold earlier (finite) nodes: a zero weight drops them.
        lanes.wc[lanes.len..].fill(0.0);
        flush::<ALL>(&mut lanes, o, order, &mut sums);
    }
    sums
}

/// Moments of $e^{-|z|^2/2}$ about `o` over the polygon whose whitened vertices `vertex(0..n)`
/// run counter-clockwise, `size` (ρ) the largest distance of a vertex from o, by the series
/// of the module docs. `None` when the cell is too large for the series, its mass underflows,
/// or the bound cannot meet `rel_tol` (the caller then takes another route).
pub(crate) fn series_moments(
    n: usize,
    vertex: &impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    size: f64,
    rel_tol: f64,
    wanted: Wanted,
) -> Option<Assembled> {
    let on = o.coords.norm();
    let b = 0.5 * size * size;
    if n < 3 || !(on * size + b <= SERIES_LIMIT) {
        return None;
    }
    let scale = (-0.5 * on * on).exp();
    if !(scale >= f64::MIN_POSITIVE) {
        return None;
    }
    let d = |k: usize| vertex(k) - o;
    // a = o·d is linear along each edge, so its largest |a| over the polygon is at a vertex:
    // often well below |o|ρ, and it sets the series' length.
    let (mut area2, mut abs_cross, mut edges, mut a) = (0.0, 0.0, 0usize, 0.0_f64);
    let mut first = d(0);
    for k in 0..n {
        let next = d(if k + 1 == n { 0 } else { k + 1 });
        let c = first.x * next.y - first.y * next.x;
        area2 += c;
        abs_cross += c.abs();
        edges += usize::from(c != 0.0);
        a = a.max(o.coords.dot(&first).abs());
        first = next;
    }
    if !(area2 > 0.0) {
        return None;
    }
    // The bound on |a| must survive its own rounding.
    let a = a * (1.0 + 4.0 * f64::EPSILON);
    // e ≥ e^{A+B}; the mass of f is at least area · e^{−(A+B)} ≥ area / e.
    let e = (a + b).exp() * (1.0 + 4.0 * f64::EPSILON);
    let mass_low = 0.5 * area2 / e;
    // Four fifths of `meets`' budget (¼ ε m) go to the truncation, the rest is far more
    // than the rounding; ρ's powers cancel on both sides for the first and second moments.
    let (order, tail) = series_order(a, b, e, 0.2 * rel_tol * mass_low / abs_cross)?;
    let nodes = match wanted {
        Wanted::All => (order + 4) / 2,
        Wanted::Mass => (order + 2) / 2,
    };
    let sums = match wanted {
        Wanted::All => place_nodes::<true>(n, &d, o, order, nodes),
        Wanted::Mass => place_nodes::<false>(n, &d, o, order, nodes),
    };
    // Rounding per unit of |c_k|, as a multiple of ε·e: each node's recursion (3ε a step,
    // compounding to 3Nε on the terms' majorant) and its sum, the sums over the nodes, the
    // final scaling, and the rule's nodes and weights (ε-sized errors, times the integrand's
    // slope along the edge, |P'| ≤ 2ρ((|o| + ρ)ρʲ + jρʲ⁻¹)e ≤ 8ρʲe for A + B ≤ 1).
    let rounding = (4.0 * order as f64 + 48.0 + 2.0 * (nodes * edges) as f64) * f64::EPSILON * e;
    let unit = scale * abs_cross * (tail + rounding) * (1.0 + 1e-12);
    let assembled = match wanted {
        Wanted::All => Assembled {
            mass: scale * sums.mass,
            first: Vector2::new(sums.fx, sums.fy) * scale,
            second: Matrix2::new(sums.qxx, sums.qxy, sums.qxy, sums.qyy) * scale,
            err_mass: unit,
            err_first: unit * size,
            err_second: unit * size * size,
        },
        Wanted::Mass => Assembled {
            mass: scale * sums.mass,
            first: Vector2::zeros(),
            second: Matrix2::zeros(),
            err_mass: unit,
            err_first: 0.0,
            err_second: 0.0,
        },
    };
    meets(&assembled, rel_tol, size).then_some(assembled)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_rules_are_exact_to_their_degree() {
        for g in 1..=MAX_NODES {
            let rule = &RULES[g][..g];
            for p in 0..2 * g {
                let got: f64 = rule.iter().map(|&(u, w)| w * u.powi(p as i32)).sum();
                let want = 1.0 / (p + 1) as f64;
                assert!(
                    (got - want).abs() <= 1e-15,
                    "g = {g}, p = {p}: {got} vs {want}"
                );
            }
            // One degree more is not integrated exactly (visibly so for few nodes).
            if g > 5 {
                continue;
            }
            let p = 2 * g;
            let got: f64 = rule.iter().map(|&(u, w)| w * u.powi(p as i32)).sum();
            assert!((got - 1.0 / (p + 1) as f64).abs() > 1e-14);
        }
    }

    /// ∫ xᵏ e^{−x²/2} over [lo, hi], k = 0, 1, 2, in closed form (erf and exp).
    fn line_moments(lo: f64, hi: f64) -> [f64; 3] {
        let (elo, ehi) = ((-0.5 * lo * lo).exp(), (-0.5 * hi * hi).exp());
        let i0 = (PI / 2.0).sqrt()
            * (libm::erf(hi * std::f64::consts::FRAC_1_SQRT_2)
                - libm::erf(lo * std::f64::consts::FRAC_1_SQRT_2));
        [i0, elo - ehi, lo * elo - hi * ehi + i0]
    }

    #[test]
    fn series_matches_closed_form_rectangles() {
        for (lo, hi) in [
            (Point2::new(0.1, 0.2), Point2::new(0.15, 0.28)),
            (Point2::new(-0.7, 1.1), Point2::new(-0.62, 1.16)),
            (Point2::new(1.9, -0.4), Point2::new(2.1, -0.3)),
            (Point2::new(-0.02, -0.03), Point2::new(0.03, 0.01)),
        ] {
            let v = [lo, Point2::new(hi.x, lo.y), hi, Point2::new(lo.x, hi.y)];
            let o = nalgebra::center(&lo, &hi);
            let size = (hi - o).norm();
            let a = series_moments(4, &|k| v[k], o, size, 1e-12, Wanted::All).unwrap();
            let [x0, x1, x2] = line_moments(lo.x, hi.x);
            let [y0, y1, y2] = line_moments(lo.y, hi.y);
            let mass = x0 * y0;
            // About o: ∫(x − oₓ)w, ∫(x − oₓ)²w, ∫(x − oₓ)(y − o_y)w.
            let (fx, fy) = ((x1 - o.x * x0) * y0, (y1 - o.y * y0) * x0);
            let sxx = (x2 - 2.0 * o.x * x1 + o.x * o.x * x0) * y0;
            let syy = (y2 - 2.0 * o.y * y1 + o.y * o.y * y0) * x0;
            let sxy = (x1 - o.x * x0) * (y1 - o.y * y0);
            assert!(
                (a.mass - mass).abs() <= 1e-12 * mass,
                "{} vs {mass}",
                a.mass
            );
            // The closed forms' own cancellation (terms |o|² against ρ²) sets these tolerances.
            let (l1, l2) = (mass * size, mass * size * size);
            assert!((a.first - Vector2::new(fx, fy)).abs().max() <= 1e-11 * l1);
            let want = Matrix2::new(sxx, sxy, sxy, syy);
            assert!(
                (a.second - want).abs().max() <= 1e-9 * l2,
                "{} vs {want}",
                a.second
            );
            let m = series_moments(4, &|k| v[k], o, size, 1e-12, Wanted::Mass).unwrap();
            assert!((m.mass - mass).abs() <= 1e-12 * mass);
            assert!(a.err_mass <= 0.25e-12 * mass && m.err_mass <= 0.25e-12 * mass);
        }
    }

    /// The series against the triangle fan (erf in one direction, adaptive Gauss–Kronrod in
    /// the other) on random small convex and star-shaped cells: the results agree, and the
    /// fan's value lies within the series' certified bound (plus the fan's own tolerance).
    #[test]
    fn series_agrees_with_the_fan_within_its_bound() {
        use crate::coverage::Gaussian;
        use crate::coverage::density::fan_moments;
        use rand::rngs::StdRng;
        use rand::{RngExt, SeedableRng};

        let unit = Gaussian::isotropic(Point2::origin(), 1.0).unwrap();
        let mut rng = StdRng::seed_from_u64(23);
        let mut used = 0;
        for trial in 0..400 {
            let c = Point2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let r = 10f64.powf(rng.random_range(-3.0..-0.5));
            let n = rng.random_range(3..40);
            let phase = rng.random_range(0.0..1.0);
            let v: Vec<Point2<f64>> = (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * (k as f64 + phase) / n as f64;
                    let rk = if trial % 2 == 0 {
                        r
                    } else {
                        r * rng.random_range(0.5..1.0)
                    };
                    c + Vector2::new(t.cos(), t.sin()) * rk
                })
                .collect();
            let size = v.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
            let Some(a) = series_moments(n, &|k| v[k], c, size, 1e-10, Wanted::All) else {
                continue;
            };
            used += 1;
            let fan = fan_moments(&unit, &c, &v, 1e-13).unwrap();
            // The fan works from differences of absolute coordinates, which lose
            // log10(|c|/r) digits on a tiny cell; the series from differences to a nearby o.
            let floor = 1e-13 + 64.0 * f64::EPSILON * (c.coords.norm() + 1.0) / r;
            let (m, fm) = (a.mass, fan.mass());
            assert!((m - fm).abs() <= a.err_mass + floor * fm, "{m} vs fan {fm}");
            assert!(a.err_mass <= 0.25e-10 * m);
            let alone = series_moments(n, &|k| v[k], c, size, 1e-10, Wanted::Mass).unwrap();
            assert!((alone.mass - fm).abs() <= alone.err_mass + floor * fm);
            let centroid = c + a.first / m;
            let dc = (centroid - fan.centroid().unwrap()).norm();
            assert!(
                dc <= (1e-10 + floor) * size,
                "centroid off by {dc:e}, size {size:e}"
            );
            let d = a.first / m;
            let central = (a.second - d * d.transpose() * m).trace();
            let ds = (central - fan.central_second_moment()).abs();
            assert!(
                ds <= (1e-10 + floor) * m * size * size,
                "central moment off by {ds:e}"
            );
        }
        // Every cell this small and this near is taken by the series.
        assert!(used > 390, "the series took {used} of 400 cells");
    }

    #[test]
    fn large_or_far_cells_are_declined() {
        let v = [
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.0, 2.0),
        ];
        let o = Point2::new(1.0, 1.0);
        assert!(series_moments(4, &|k| v[k], o, 2f64.sqrt(), 1e-10, Wanted::All).is_none());
        // Far out the weight's scale e^{−|o|²/2} underflows: declined, not a zero.
        let far = v.map(|p| Point2::new(40.0 + 0.01 * p.x, 0.01 * p.y));
        let o = Point2::new(40.01, 0.01);
        assert!(series_moments(4, &|k| far[k], o, 0.015, 1e-10, Wanted::All).is_none());
        let near = v.map(|p| Point2::new(3.0 + 0.01 * p.x, 0.01 * p.y));
        let o = Point2::new(3.01, 0.01);
        assert!(series_moments(4, &|k| near[k], o, 0.015, 1e-10, Wanted::All).is_some());
    }
}

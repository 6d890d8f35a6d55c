//! Moments of $w(z) = e^{-|z|^2/2}$ over a small polygon by a downward recursion of edge
//! integrals, each edge integrated by 7-point Gauss–Legendre with a rigorous error bound.
//!
//! For $A_{k,l} = \int_P \xi^k\eta^l w$ ($\xi = x - o_x$, $\eta = y - o_y$, o a point of the
//! polygon) Green's theorem applied to $\partial_x[\xi^{k+1}\eta^l w] = (k+1)\xi^k\eta^l w -
//! x\thinspace \xi^{k+1}\eta^l w$ gives
//! $(k+1)A_{k,l} = B_{k+1,l} + o_x A_{k+1,l} + A_{k+2,l}$ with
//! $B_{j,l} = \oint \xi^j\eta^l w\thinspace dy$. Every term is of the size of the result, so small
//! cells lose nothing to cancellation. The recursion starts from $A \approx 0$ beyond an order
//! J chosen from the cell's size, charged its bound $|A_{k,l}| \le \rho^{k+l} M$ (ρ the radius
//! about o, M a bound on the mass).
//!
//! Each edge integrand $\xi^j\eta^l w$ is entire; the 7-point Gauss rule's error on it is
//! bounded on a Bernstein ellipse ([`gauss_bound`](super::gauss_bound)), the smaller of two
//! ellipses' bounds kept for every $(j, l)$. Should the bounds fail the tolerance, every edge
//! is integrated again in four pieces. The bounds, the truncation and the rounding are
//! carried down the recursion to the moments, and the result is returned only if they meet
//! the tolerance.

use nalgebra::{Matrix2, Point2, Vector2};

use super::gauss_bound::{DEGREE7, PolygonReach, gauss7};
use super::gaussian_boundary::{Assembled, meets};

/// Which moments the recursion computes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Wanted {
    /// Mass, first and second moments.
    All,
    /// The mass alone (a third of the work: only the l = 0 chain).
    Mass,
}

impl Wanted {
    /// Number of η powers carried (l = 0..ls).
    fn ls(self) -> usize {
        match self {
            Wanted::All => 3,
            Wanted::Mass => 1,
        }
    }
}

/// Highest power of ξ that [`recursion_moments`] may keep.
const SERIES_ORDER: usize = 18;

/// Array length for the recursion's tables (powers 0..=SERIES_ORDER + 2).
const SERIES_LEN: usize = SERIES_ORDER + 3;

type Table = [[f64; SERIES_LEN]; 3];

/// 1/(k + 1), k = 0..SERIES_LEN (the recursion divides by k + 1 at every step).
const INV: [f64; SERIES_LEN] = {
    let mut t = [0.0; SERIES_LEN];
    let mut k = 0;
    while k < SERIES_LEN {
        t[k] = 1.0 / (k + 1) as f64;
        k += 1;
    }
    t
};

/// The smallest truncation order J (even, 6..=SERIES_ORDER + 2) whose truncation error,
/// carried down the recursion, stays below a tenth of the budgets of [`meets`] for a polygon
/// of mass at least `mass_low`, mass bound `mass_bound`, radius `size` about o. The
/// certificate in [`recursion_moments`] still charges the truncation in full; this only
/// avoids carrying powers that cannot matter.
fn series_order(size: f64, ox: f64, mass_bound: f64, mass_low: f64, rel_tol: f64) -> usize {
    let budget = 0.025 * rel_tol * mass_low;
    let limit = [budget, budget * size, budget * size * size];
    // The l-chains are the l = 0 chain times size^l (the seeds are, and the recursion is
    // linear), and so are their limits: checking l = 0 checks them all.
    let mut order = 6;
    while order < SERIES_ORDER + 2 {
        let mut e = [0.0; SERIES_LEN];
        e[order] = size.powi(order as i32) * mass_bound;
        e[order - 1] = size.powi((order - 1) as i32) * mass_bound;
        for k in (0..order - 1).rev() {
            e[k] = (ox * e[k + 1] + e[k + 2]) * INV[k];
        }
        // A_{k,0} with k ≤ 2 enter the moments of order k.
        if (0..3).all(|k| e[k] <= limit[k]) {
            return order;
        }
        order += 2;
    }
    SERIES_ORDER + 2
}

/// Adds to `out[l][j]` (j = 1..=order, l < ls) a bound on the 7-point Gauss error of
/// $h_y\int_{-1}^{1}\xi^j\eta^l w\thinspace ds$ over the edge piece c + hs.
fn add_rule_bound<const LS: usize>(
    c: Point2<f64>,
    h: Vector2<f64>,
    w_c: f64,
    o: Point2<f64>,
    reach: &PolygonReach,
    order: usize,
    out: &mut Table,
) {
    let factors = reach.ellipses(c, h, w_c, DEGREE7).map(|e| match e {
        Some(e) => {
            let (rx, ry) = e.offsets(c, h, o);
            (e.tail * e.weight * h.y.abs(), rx, ry)
        }
        None => (f64::INFINITY, 1.0, 1.0),
    });
    // t[l][e]: every (l, ellipse) product chain advances together, so the chains overlap.
    let mut t: [[f64; 2]; LS] =
        std::array::from_fn(|l| factors.map(|(k0, _, ry)| k0 * ry.powi(l as i32)));
    let rx = factors.map(|(_, rx, _)| rx);
    for j in 1..=order {
        for (l, tl) in t.iter_mut().enumerate() {
            tl[0] *= rx[0];
            tl[1] *= rx[1];
            out[l][j] += tl[0].min(tl[1]);
        }
    }
}

/// Carries edge-integral errors `be` down the recursion: bounds on $A_{k,l}$, k = 0..order.
/// `tail` seeds orders J − 1 and J (the truncation), `a` (if given) adds the rounding of
/// the recursion's own arithmetic.
fn propagate(
    be: &Table,
    ox: f64,
    order: usize,
    ls: usize,
    tail: [[f64; 2]; 3],
    a: Option<&Table>,
) -> Table {
    let mut e = [[0.0; SERIES_LEN]; 3];
    for l in 0..ls {
        e[l][order - 1] = tail[l][0];
        e[l][order] = tail[l][1];
    }
    // k outside, l inside: the l-chains' serial recursions overlap.
    for k in (0..order - 1).rev() {
        for l in 0..ls {
            e[l][k] = (be[l][k + 1] + ox * e[l][k + 1] + e[l][k + 2]) * INV[k]
                + a.map_or(0.0, |a| 4.0 * f64::EPSILON * a[l][k].abs());
        }
    }
    e
}

/// Moments of a small polygon about o through the downward recursion (see the module docs).
/// `None` when the certificate cannot meet `rel_tol` (the caller then takes another route).
pub(crate) fn recursion_moments(
    n: usize,
    vertex: &impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    size: f64,
    rel_tol: f64,
    wanted: Wanted,
) -> Option<Assembled> {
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
    // Every edge in one piece first; should the bound fail, once more in quarters (the rule's
    // bound falls like the 14th power of the piece's length).
    for pieces in [1, 4] {
        let (b, be) = match wanted {
            Wanted::All => edge_integrals::<3>(n, vertex, o, size, order, pieces),
            Wanted::Mass => edge_integrals::<1>(n, vertex, o, size, order, pieces),
        };
        let assembled = assemble(
            &b,
            &be,
            o.x,
            order,
            size_pow_tail(size, order, mass_bound),
            wanted,
        );
        if meets(&assembled, rel_tol, size) {
            return Some(assembled);
        }
    }
    None
}

/// $B_{j,l}$ (j = 1..=order, l < ls) from the 7-point Gauss rule on `pieces` equal pieces of
/// every edge, and bounds on their errors (the rule's, by [`add_rule_bound`], and rounding).
fn edge_integrals<const LS: usize>(
    n: usize,
    vertex: &impl Fn(usize) -> Point2<f64>,
    o: Point2<f64>,
    size: f64,
    order: usize,
    pieces: usize,
) -> (Table, Table) {
    let rule = gauss7();
    let reach = PolygonReach::new(o, size);
    let mut b: Table = [[0.0; SERIES_LEN]; 3];
    let mut be: Table = [[0.0; SERIES_LEN]; 3];
    // Σ over pieces of |h_y| max w, for the rounding charge.
    let mut rounding_mass = 0.0;
    // One node's powers ξ^j, j = 1..=order (rewritten for every node).
    let mut pw = [0.0; SERIES_LEN];
    for k in 0..n {
        let (a, c) = (vertex(k), vertex((k + 1) % n));
        let d = c - a;
        if d.y == 0.0 {
            continue;
        }
        let h = d / (2 * pieces) as f64;
        for p in 0..pieces {
            let mid = a + d * ((p as f64 + 0.5) / pieces as f64);
            let (mut e_max, mut w_mid) = (0.0_f64, 0.0);
            for (i, &(x, wi)) in rule.iter().enumerate() {
                let q = mid + h * x;
                let e = (-0.5 * q.coords.norm_squared()).exp();
                e_max = e_max.max(e);
                // Node 3 is the centre, s = 0: w(mid) for the rule's bound.
                if i == 3 {
                    w_mid = e;
                }
                // The node's powers of ξ, then each row of B takes them times the node's
                // weight: a loop over j with independent iterations (it vectorises).
                let xi = q.x - o.x;
                let mut power = 1.0;
                for v in &mut pw[1..=order] {
                    power *= xi;
                    *v = power;
                }
                let mut cw = wi * e * h.y;
                for row in b.iter_mut().take(LS) {
                    for (bj, pj) in row[1..=order].iter_mut().zip(&pw[1..=order]) {
                        *bj += cw * pj;
                    }
                    cw *= q.y - o.y;
                }
            }
            add_rule_bound::<LS>(mid, h, w_mid, o, &reach, order, &mut be);
            rounding_mass += (h.y * e_max).abs();
        }
    }
    // Rounding on Σ wᵢ|f| ≤ 2 ρ^{j+l} max w (the weights sum to 2).
    let r = (16 + n) as f64 * f64::EPSILON * 2.0 * rounding_mass;
    let mut pow = 1.0;
    let mut size_pow = [0.0; SERIES_LEN + 2];
    for sp in &mut size_pow {
        *sp = pow;
        pow *= size;
    }
    for l in 0..LS {
        for j in 1..=order {
            be[l][j] += r * size_pow[j + l];
        }
    }
    (b, be)
}

/// The truncation seeds of [`propagate`]: $|A_{k,l}| \le \rho^{k+l}M$ at k = J − 1, J.
fn size_pow_tail(size: f64, order: usize, mass_bound: f64) -> [[f64; 2]; 3] {
    [0, 1, 2].map(|l| [order - 1 + l, order + l].map(|p| size.powi(p as i32) * mass_bound))
}

/// Runs the recursion on the edge integrals and carries their error bounds, the truncation
/// and the rounding of the recursion down to the moments.
fn assemble(
    b: &Table,
    be: &Table,
    ox_signed: f64,
    order: usize,
    tail: [[f64; 2]; 3],
    wanted: Wanted,
) -> Assembled {
    let ls = wanted.ls();
    // a[l][k] for k = 0..order, then the bounds: rule and rounding, truncation, arithmetic.
    let mut a: Table = [[0.0; SERIES_LEN]; 3];
    for k in (0..order - 1).rev() {
        for l in 0..ls {
            let next2 = if k + 2 < order - 1 { a[l][k + 2] } else { 0.0 };
            a[l][k] = (b[l][k + 1] + ox_signed * a[l][k + 1] + next2) * INV[k];
        }
    }
    let e = propagate(be, ox_signed.abs(), order, ls, tail, Some(&a));
    match wanted {
        Wanted::All => Assembled {
            mass: a[0][0],
            first: Vector2::new(a[0][1], a[1][0]),
            second: Matrix2::new(a[0][2], a[1][1], a[1][1], a[2][0]),
            err_mass: e[0][0],
            err_first: e[0][1].max(e[1][0]),
            err_second: e[0][2].max(e[1][1]).max(e[2][0]),
        },
        Wanted::Mass => Assembled {
            mass: a[0][0],
            first: Vector2::zeros(),
            second: Matrix2::zeros(),
            err_mass: e[0][0],
            err_first: 0.0,
            err_second: 0.0,
        },
    }
}

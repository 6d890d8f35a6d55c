//! The polar lower envelope $\rho(\theta) = \min_k \rho_k(\theta)$ of a set of [`Constraint`]s
//! about one centre, and its conversion to a polygon.
//!
//! The envelope is a list of angular pieces, each owned by one constraint. Inserting a
//! constraint splits the pieces it undercuts at the exact crossing directions (closed form, see
//! [`Constraint::crossing_directions`]) and reassigns the sub-pieces where it is lower, tested at their
//! mid-angles. Straight pieces become polygon edges; curved (hyperbolic) pieces are sampled by
//! bisection in the hyperbola's own parameter $t$: on $x = a\cosh t$, $y = b\sinh t$ the point
//! of an arc farthest from its chord is the one at the mid-parameter, so the sagitta of each
//! chord is computed exactly and kept at or below the tolerance. The mid-parameter points come
//! from the ends by the addition formulas of $\cosh$ and $\sinh$ (one square root per level).

use std::f64::consts::{PI, TAU};

use nalgebra::{Point2, Vector2};

use super::constraint::Constraint;
use super::polygon::{ConvexPolygon, cross};

/// Deepest bisection of one curved piece (2⁴⁰ chords): a guard, never reached in practice.
const MAX_DEPTH: u32 = 40;

/// A reusable lower envelope about one centre.
///
/// Breakpoints are kept both as angles (for ordering) and as unit directions (for every
/// evaluation), so that inserting a constraint costs no trigonometric call except one
/// `atan2` per crossing that falls inside a piece.
#[derive(Debug, Clone, Default)]
pub(crate) struct Envelope {
    center: Point2<f64>,
    constraints: Vec<Constraint>,
    /// Start angle of each piece; piece k ends where piece k+1 starts, the last at `end`.
    theta: Vec<f64>,
    /// Unit direction of each start angle.
    dirs: Vec<Vector2<f64>>,
    owner: Vec<usize>,
    /// Envelope radius at each piece's start angle.
    radius: Vec<f64>,
    end: f64,
    end_dir: Vector2<f64>,
    end_radius: f64,
    /// The largest of `radius` and `end_radius`.
    max_radius: f64,
    /// Whether the pieces go once round the centre (centre inside the region) or span an
    /// angle of at most π (centre on the region's boundary, which then joins the polygon).
    closed: bool,
    scratch_theta: Vec<f64>,
    scratch_dirs: Vec<Vector2<f64>>,
    scratch_owner: Vec<usize>,
    scratch_radius: Vec<f64>,
    edits: Vec<Edit>,
}

#[inline]
fn dir(t: f64) -> Vector2<f64> {
    let (s, c) = t.sin_cos();
    Vector2::new(c, s)
}

/// Sub-pieces narrower than this (radians) take their test direction from the sum of their
/// end directions, which is then far from zero; wider ones from the mid-angle.
const NARROW: f64 = 3.0;

impl Envelope {
    /// Resets the envelope to the region seen from `center`, which must lie in the region;
    /// edges closer than `boundary_eps` to it count as passing through it.
    ///
    /// A centre just outside (within `boundary_eps`, as the callers check) is replaced by its
    /// projection, so that the envelope is always seen from a point of the region and the
    /// cell never has a negative area; [`center`](Self::center) is then that point.
    pub(crate) fn reset(&mut self, region: &ConvexPolygon, center: Point2<f64>, boundary_eps: f64) {
        self.reset_at(region, center, boundary_eps);
        if self.constraints.iter().any(|c| c.min_rho() < 0.0)
            && let Ok(inside) = region.project(&center)
        {
            self.reset_at(region, inside, boundary_eps);
        }
    }

    fn reset_at(&mut self, region: &ConvexPolygon, center: Point2<f64>, boundary_eps: f64) {
        self.center = center;
        self.constraints.clear();
        self.theta.clear();
        self.dirs.clear();
        self.owner.clear();
        let v = region.vertices();
        let n = v.len();
        for k in 0..n {
            self.constraints
                .push(Constraint::edge(&center, &v[k], &v[(k + 1) % n]));
        }
        let on_edge = |k: usize| self.constraints[k].min_rho() <= boundary_eps;
        // First edge of the visible chain: one whose predecessor passes through the centre.
        let first = (0..n).find(|&k| !on_edge(k) && on_edge((k + n - 1) % n));
        let angle = |p: &Point2<f64>| (p.y - center.y).atan2(p.x - center.x);
        // Vertices used here are never the centre (their edges would pass through it).
        let unit = |p: &Point2<f64>| {
            let u = p - center;
            u / u.norm()
        };
        // Closed: all n edges from edge 0; open: the visible chain from `first` to the edge
        // that passes through the centre.
        self.closed = first.is_none();
        let mut k = first.unwrap_or(0);
        let mut prev = angle(&v[k]);
        for _ in 0..n {
            if !self.closed && on_edge(k) {
                break;
            }
            self.theta.push(prev);
            self.dirs.push(unit(&v[k]));
            self.owner.push(k);
            let mut next = angle(&v[(k + 1) % n]);
            while next <= prev {
                next += TAU;
            }
            prev = next;
            k = (k + 1) % n;
        }
        if self.closed {
            self.end = self.theta[0] + TAU;
            self.end_dir = self.dirs[0];
        } else {
            self.end = prev;
            self.end_dir = unit(&v[k]);
        }
        self.update_radii();
    }

    fn update_radii(&mut self) {
        self.radius.clear();
        self.radius.resize(self.theta.len(), f64::NAN);
        self.fill_radii();
    }

    /// Evaluates the radius at every breakpoint marked NaN, and at the end; updates the
    /// maximum.
    fn fill_radii(&mut self) {
        let m = self.theta.len();
        let mut max = 0.0_f64;
        for k in 0..m {
            if self.radius[k].is_nan() {
                let w = &self.dirs[k];
                let prev = if k > 0 {
                    Some(self.owner[k - 1])
                } else if self.closed {
                    Some(self.owner[m - 1])
                } else {
                    None
                };
                self.radius[k] = match prev {
                    Some(o) => self.breakpoint_radius(self.owner[k], o, w),
                    None => self.constraints[self.owner[k]].rho(w),
                };
            }
            max = max.max(self.radius[k]);
        }
        let w = &self.end_dir;
        self.end_radius = if self.closed {
            self.breakpoint_radius(self.owner[m - 1], self.owner[0], w)
        } else {
            self.constraints[self.owner[m - 1]].rho(w)
        };
        self.max_radius = max.max(self.end_radius);
    }

    /// The radius at a breakpoint between the pieces of constraints `a` and `b`, along `w`:
    /// both give it (it is where they cross, or a region vertex), so it is taken from the
    /// better conditioned of the two. Taking the smaller instead let the bisector of two
    /// nearly coincident sites, seen almost along itself, move the vertex where it meets a
    /// region edge by up to ε R²/d along the bisector, off that edge: a sliver of V lost
    /// from dgV.
    ///
    /// Where the two agree to a relative 1e-12 (nearly always) the smaller is taken, as
    /// before; only a real disagreement, which only ill-conditioning causes, pays for the
    /// conditioning test.
    #[inline(always)]
    fn breakpoint_radius(&self, a: usize, b: usize, w: &Vector2<f64>) -> f64 {
        let (ca, cb) = (&self.constraints[a], &self.constraints[b]);
        let (ra, rb) = (ca.rho(w), cb.rho(w));
        // (Both infinite: NaN, false, and the test below returns infinity.)
        if (ra - rb).abs() <= 1e-12 * (ra + rb) {
            return ra.min(rb);
        }
        if !(ra.is_finite() && rb.is_finite()) {
            return ra.min(rb);
        }
        if ca.conditioning(w) >= cb.conditioning(w) {
            ra
        } else {
            rb
        }
    }

    /// The largest radius of the envelope: the farthest point of the cell from the centre.
    ///
    /// Along each piece the radius is largest at an end (the denominator $\omega\cdot v+\sigma$
    /// has one maximum, at the direction of $v$), so the maximum over breakpoints is exact.
    pub(crate) fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// The centre.
    pub(crate) fn center(&self) -> Point2<f64> {
        self.center
    }

    /// Lowers the envelope to `c` where `c` is below it.
    ///
    /// A first pass finds the pieces `c` may undercut (cheap bounds reject the rest) and
    /// splits those at the crossings; only if `c` wins somewhere does a second pass splice
    /// the new pieces in, re-evaluating the radius only at breakpoints that changed.
    pub(crate) fn insert(&mut self, c: Constraint) {
        if c.min_rho() >= self.max_radius {
            return;
        }
        let id = self.constraints.len();
        let m = self.theta.len();
        self.edits.clear();
        for k in 0..m {
            let (alpha, ua) = (self.theta[k], self.dirs[k]);
            let (beta, ub, r_beta) = if k + 1 < m {
                (self.theta[k + 1], self.dirs[k + 1], self.radius[k + 1])
            } else {
                (self.end, self.end_dir, self.end_radius)
            };
            // On a piece the envelope is at most its larger end radius (see `max_radius`);
            // c is at least its closest approach, or, when the direction of that approach
            // lies outside the piece, its smaller end value (c's radius grows with the
            // angle from that direction). Either bound clearing the envelope skips the piece.
            let top = self.radius[k].max(r_beta);
            if c.min_rho() >= top {
                continue;
            }
            // A piece narrower than a half-turn holds a direction iff it lies strictly left
            // of the start and right of the end: no angle needed.
            let narrow = beta - alpha < PI;
            let holds = |w: &Vector2<f64>| cross(&ua, w) > 0.0 && cross(w, &ub) > 0.0;
            if narrow && !holds(c.closest_direction()) && c.rho(&ua).min(c.rho(&ub)) >= top {
                continue;
            }
            let o = self.owner[k];
            let other = &self.constraints[o];
            let mut cuts = [(alpha, ua), (beta, ub), (beta, ub), (beta, ub)];
            let mut n_cuts = 1;
            if let Some(roots) = c.crossing_directions(other) {
                for w in roots {
                    if narrow && !holds(&w) {
                        continue;
                    }
                    let mut t = w.y.atan2(w.x);
                    while t <= alpha {
                        t += TAU;
                    }
                    while t > alpha + TAU {
                        t -= TAU;
                    }
                    if t < beta {
                        cuts[n_cuts] = (t, w);
                        n_cuts += 1;
                    }
                }
            }
            if n_cuts == 3 && cuts[1].0 > cuts[2].0 {
                cuts.swap(1, 2);
            }
            cuts[n_cuts] = (beta, ub);
            let mut edit = Edit {
                piece: k,
                len: 0,
                sub: [(0.0, Vector2::zeros(), 0); 3],
            };
            let mut wins = false;
            for s in 0..n_cuts {
                let ((t0, u0), (t1, u1)) = (cuts[s], cuts[s + 1]);
                let mid = if t1 - t0 < NARROW {
                    let sum = u0 + u1;
                    sum / sum.norm()
                } else {
                    dir(0.5 * (t0 + t1))
                };
                let who = if c.rho(&mid) < other.rho(&mid) {
                    wins = true;
                    id
                } else {
                    o
                };
                edit.sub[edit.len] = (t0, u0, who);
                edit.len += 1;
            }
            if wins {
                self.edits.push(edit);
            }
        }
        if self.edits.is_empty() {
            return;
        }
        self.constraints.push(c);
        self.splice();
    }

    /// Rebuilds the pieces with `edits` spliced in (pass two of [`insert`](Self::insert)).
    fn splice(&mut self) {
        let m = self.theta.len();
        self.scratch_theta.clear();
        self.scratch_dirs.clear();
        self.scratch_owner.clear();
        self.scratch_radius.clear();
        let mut out = Pieces {
            theta: &mut self.scratch_theta,
            dirs: &mut self.scratch_dirs,
            owner: &mut self.scratch_owner,
            radius: &mut self.scratch_radius,
        };
        let mut edits = self.edits.iter().peekable();
        for k in 0..m {
            if let Some(edit) = edits.next_if(|e| e.piece == k) {
                for &(t, w, who) in &edit.sub[..edit.len] {
                    out.push(t, w, who, f64::NAN);
                }
            } else {
                // An untouched breakpoint keeps its radius if its left neighbour did too.
                let same_left = k > 0 && out.owner.last() == Some(&self.owner[k - 1]);
                let r = if same_left { self.radius[k] } else { f64::NAN };
                out.push(self.theta[k], self.dirs[k], self.owner[k], r);
            }
        }
        std::mem::swap(&mut self.theta, &mut self.scratch_theta);
        std::mem::swap(&mut self.dirs, &mut self.scratch_dirs);
        std::mem::swap(&mut self.owner, &mut self.scratch_owner);
        std::mem::swap(&mut self.radius, &mut self.scratch_radius);
        let last = self.owner.len() - 1;
        if self.closed && last > 0 && self.owner[last] == self.owner[0] {
            // The first and last pieces wrap round into one.
            self.theta[0] = self.theta[last] - TAU;
            self.dirs[0] = self.dirs[last];
            self.end = self.theta[0] + TAU;
            self.end_dir = self.dirs[0];
            self.theta.pop();
            self.dirs.pop();
            self.owner.pop();
            self.radius.pop();
        }
        // The first breakpoint's left neighbour is the last piece: always re-evaluate.
        self.radius[0] = f64::NAN;
        self.fill_radii();
    }

    fn point_at(&self, w: &Vector2<f64>, radius: f64) -> Point2<f64> {
        self.center + w * radius
    }

    /// Writes the boundary, counter-clockwise, into `out`: exact breakpoints, and curved
    /// pieces sampled so that no chord is farther than `tolerance` from its arc. Returns
    /// `false` (with `out` incomplete) if that would take more than `budget` vertices: the
    /// work is bounded by the budget whatever the tolerance.
    pub(crate) fn polygon(
        &self,
        tolerance: f64,
        budget: usize,
        out: &mut Vec<Point2<f64>>,
    ) -> bool {
        out.clear();
        // Refinement stops once the budget is exceeded, which the caller then learns.
        let cap = budget.saturating_add(1);
        if !self.closed {
            out.push(self.center);
        }
        let m = self.theta.len();
        for k in 0..m {
            let start = self.point_at(&self.dirs[k], self.radius[k]);
            out.push(start);
            if let Some(branch) = self.constraints[self.owner[k]].branch() {
                let end = if k + 1 < m {
                    self.point_at(&self.dirs[k + 1], self.radius[k + 1])
                } else {
                    self.point_at(&self.end_dir, self.end_radius)
                };
                let (s0, s1) = (branch.sinh_parameter(&start), branch.sinh_parameter(&end));
                let (c0, c1) = ((1.0 + s0 * s0).sqrt(), (1.0 + s1 * s1).sqrt());
                let ends = ((c0, s0, start), (c1, s1, end));
                self.sample(
                    branch,
                    ends,
                    cosh_half_width(c0, s0, c1, s1),
                    tolerance,
                    (0, cap),
                    out,
                );
                if out.len() > budget {
                    return false;
                }
            }
        }
        if !self.closed {
            out.push(self.point_at(&self.end_dir, self.end_radius));
        }
        // Drop repeats (pieces of zero length, a centre at a region vertex).
        let scale = 1e-13 * self.max_radius();
        out.dedup_by(|a, b| (*a - *b).norm() <= scale);
        while out.len() > 1 && (out[0] - out[out.len() - 1]).norm() <= scale {
            out.pop();
        }
        out.len() <= budget
    }

    /// Appends the interior sample points of the arc between two points of `branch` (ends
    /// excluded), each given as $(\cosh t, \sinh t, p)$; `cosh_half` is $\cosh((t_1-t_0)/2)$.
    ///
    /// The mid-parameter point needs no exponential: $\cosh t_m = (\cosh t_0 + \cosh t_1) /
    /// (2\cosh\frac{t_1-t_0}{2})$, likewise for $\sinh$, and the halves' $\cosh$ of half
    /// their width is $\sqrt{(1 + \cosh\frac{t_1-t_0}{2})/2}$.
    ///
    /// Stops refining once `out` holds `budget` points (the caller checks the count).
    #[allow(clippy::type_complexity)]
    fn sample(
        &self,
        branch: &super::constraint::Branch,
        ((c0, s0, p0), (c1, s1, p1)): ((f64, f64, Point2<f64>), (f64, f64, Point2<f64>)),
        cosh_half: f64,
        tolerance: f64,
        (depth, budget): (u32, usize),
        out: &mut Vec<Point2<f64>>,
    ) {
        let k = 0.5 / cosh_half;
        let (cm, sm) = ((c0 + c1) * k, (s0 + s1) * k);
        let pm = branch.point_from(cm, sm);
        let chord = p1 - p0;
        let len2 = chord.norm_squared();
        // The sagitta |chord × (pm − p0)| / |chord| against the tolerance, squared.
        let flat = if len2 > 0.0 {
            cross(&chord, &(pm - p0)).powi(2) <= tolerance * tolerance * len2
        } else {
            (pm - p0).norm_squared() <= tolerance * tolerance
        };
        // Keep each chord well under a half-turn about the centre so the polygon stays a
        // polar graph.
        let (u0, u1) = (p0 - self.center, p1 - self.center);
        let narrow = u0.dot(&u1) > 0.0;
        if (flat && narrow) || depth >= MAX_DEPTH || out.len() >= budget {
            return;
        }
        let cosh_quarter = (0.5 * (1.0 + cosh_half)).sqrt();
        let m = (cm, sm, pm);
        self.sample(
            branch,
            ((c0, s0, p0), m),
            cosh_quarter,
            tolerance,
            (depth + 1, budget),
            out,
        );
        out.push(pm);
        self.sample(
            branch,
            (m, (c1, s1, p1)),
            cosh_quarter,
            tolerance,
            (depth + 1, budget),
            out,
        )
    }

    /// The envelope radius along angle `theta` (for tests).
    #[cfg(test)]
    pub(crate) fn radius_at(&self, theta: f64) -> f64 {
        let w = dir(theta);
        self.constraints
            .iter()
            .map(|c| c.rho(&w))
            .fold(f64::INFINITY, f64::min)
    }
}

/// $\cosh\frac{t_1 - t_0}{2}$ from $\cosh t_k = c_k$, $\sinh t_k = s_k$, without a
/// logarithm or an exponential, and without cancellation:
/// $\cosh(t_1 - t_0) - 1 = (s_1 - s_0)^2 / (1 + \cosh(t_0 + t_1))$, where
/// $\cosh(t_0 + t_1) = c_0 c_1 + s_0 s_1$, which for $s_0 s_1 < 0$ is evaluated as
/// $(1 + s_0^2 + s_1^2) / (c_0 c_1 - s_0 s_1)$.
fn cosh_half_width(c0: f64, s0: f64, c1: f64, s1: f64) -> f64 {
    let cosh_sum = if s0 * s1 >= 0.0 {
        c0 * c1 + s0 * s1
    } else {
        (1.0 + s0 * s0 + s1 * s1) / (c0 * c1 - s0 * s1)
    };
    let d = s1 - s0;
    (1.0 + 0.5 * d * d / (1.0 + cosh_sum)).sqrt()
}

/// The pieces being built by [`Envelope::splice`].
struct Pieces<'a> {
    theta: &'a mut Vec<f64>,
    dirs: &'a mut Vec<Vector2<f64>>,
    owner: &'a mut Vec<usize>,
    radius: &'a mut Vec<f64>,
}

impl Pieces<'_> {
    /// Starts a piece of `who` at angle `t` (direction `w`, envelope radius `r` there, NaN
    /// if unknown), unless `who` owns the last one.
    #[inline]
    fn push(&mut self, t: f64, w: Vector2<f64>, who: usize, r: f64) {
        if self.owner.last() != Some(&who) {
            self.theta.push(t);
            self.dirs.push(w);
            self.owner.push(who);
            self.radius.push(r);
        }
    }
}

/// How [`Envelope::insert`] re-splits one piece: its sub-pieces' starts and owners.
#[derive(Debug, Clone, Copy)]
struct Edit {
    piece: usize,
    len: usize,
    sub: [(f64, Vector2<f64>, usize); 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_envelope_is_the_region() {
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0)).unwrap();
        let mut env = Envelope::default();
        env.reset(&region, Point2::new(0.5, 0.5), 1e-12);
        let mut out = Vec::new();
        env.polygon(1e-3, usize::MAX, &mut out);
        assert_eq!(out.len(), 4);
        let area = super::super::polygon::signed_area2(out.iter().copied()) / 2.0;
        assert!((area - 2.0).abs() < 1e-12);
        assert!((env.max_radius() - (1.5f64.powi(2) + 0.25).sqrt()).abs() < 1e-12);
        // On the boundary: the centre joins the outline.
        env.reset(&region, Point2::new(1.0, 0.0), 1e-12);
        env.polygon(1e-3, usize::MAX, &mut out);
        assert_eq!(out.len(), 5);
        let area = super::super::polygon::signed_area2(out.iter().copied()) / 2.0;
        assert!((area - 2.0).abs() < 1e-12);
        // At a corner.
        env.reset(&region, Point2::new(0.0, 0.0), 1e-12);
        env.polygon(1e-3, usize::MAX, &mut out);
        assert_eq!(out.len(), 4);
        let area = super::super::polygon::signed_area2(out.iter().copied()) / 2.0;
        assert!((area - 2.0).abs() < 1e-12);
    }

    #[test]
    fn sampling_stops_at_the_vertex_budget() {
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0)).unwrap();
        let c = Point2::new(1.0, 2.0);
        let mut env = Envelope::default();
        env.reset(&region, c, 1e-12);
        env.insert(Constraint::dual(&c, 0.2, &Point2::new(3.0, 2.0), 0.3).unwrap());
        let mut out = Vec::new();
        assert!(env.polygon(1e-3, usize::MAX, &mut out));
        let needed = out.len();
        assert!(needed > 20);
        assert!(env.polygon(1e-3, needed, &mut out));
        assert!(!env.polygon(1e-3, needed / 2, &mut out));
        // The pending levels of the recursion (at most `MAX_DEPTH`) may each add one point.
        assert!(out.len() <= needed / 2 + 1 + MAX_DEPTH as usize);
        // A tolerance of 1e-300 would need some 10^150 vertices: stopped at the budget.
        assert!(!env.polygon(1e-300, 1000, &mut out));
        assert!(out.len() <= 1001 + MAX_DEPTH as usize);
    }

    #[test]
    fn cosh_half_width_matches_the_closed_form() {
        for (t0, t1) in [
            (0.0, 0.5),
            (-2.0, 3.0),
            (4.0, 4.000001),
            (-6.0, -5.5),
            (-1e-3, 1e-3),
        ] {
            let f = |t: f64| (t.cosh(), t.sinh());
            let ((c0, s0), (c1, s1)) = (f(t0), f(t1));
            let want = (0.5 * (t1 - t0)).cosh();
            let got = cosh_half_width(c0, s0, c1, s1);
            assert!(
                (got - want).abs() <= 1e-14 * want,
                "{t0} {t1}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn breakpoints_match_the_brute_force_minimum() {
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0)).unwrap();
        let c = Point2::new(1.7, 2.1);
        let mut env = Envelope::default();
        env.reset(&region, c, 1e-12);
        for (q, r) in [((3.0, 2.5), 0.3), ((1.0, 3.4), 0.1), ((0.9, 0.8), 0.2)] {
            let q = Point2::new(q.0, q.1);
            env.insert(Constraint::guaranteed(&c, 0.15, &q, r).unwrap());
        }
        for k in 0..env.theta.len() {
            let t = env.theta[k];
            assert!((env.radius[k] - env.radius_at(t)).abs() < 1e-9);
        }
        let mut out = Vec::new();
        env.polygon(1e-4, usize::MAX, &mut out);
        for p in &out {
            let u = p - c;
            let rho = env.radius_at(u.y.atan2(u.x));
            assert!((u.norm() - rho).abs() < 1e-9, "{} vs {rho}", u.norm());
        }
    }
}

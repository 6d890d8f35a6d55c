//! The polar lower envelope $\rho(\theta) = \min_k \rho_k(\theta)$ of a set of [`Constraint`]s
//! about one centre, and its conversion to a polygon.
//!
//! The envelope is a list of angular pieces, each owned by one constraint. Many constraints
//! at once are placed by one walk round the centre ([`Envelope::stage`], [`Envelope::settle`]):
//! from each breakpoint to the first direction where another constraint rises above the
//! owner. Inserting one constraint splits the pieces it undercuts at the exact crossing
//! directions (closed form, see [`Constraint::crossing_directions`]) and reassigns the
//! sub-pieces where it is lower, tested at a direction inside each; the pieces are ordered by
//! [`turn_of`], a pseudo-angle of one division. Straight pieces become polygon edges; curved
//! (hyperbolic) pieces are sampled in the hyperbola's own parameter $t$ ([`ArcPlan`]): on
//! $x = a\cosh t$, $y = b\sinh t$ the
//! sagitta of the chord over $[t - h, t + h]$ is exactly $(\cosh h - 1)\thinspace ab/|P'(t)|$, so the
//! number of equal chords that keeps every sagitta at or below the tolerance follows in
//! closed form; the points come from anchors and a table of $(\cosh j\Delta, \sinh j\Delta)$
//! by the addition formulas (no square root per point).

use nalgebra::{Point2, Vector2};
use wide::{CmpGe, CmpGt, CmpLe, CmpLt, f64x2, f64x4};

use super::cell::reserve_vertices;
use super::constraint::Constraint;
use super::polygon::{ConvexPolygon, cross};

/// A reusable lower envelope about one centre.
///
/// Breakpoints are kept both as [`turn_of`] values (for ordering) and as unit directions
/// (for every evaluation), so that inserting a constraint costs no trigonometric call.
#[derive(Debug, Clone, Default)]
pub(crate) struct Envelope {
    center: Point2<f64>,
    constraints: Vec<Constraint>,
    /// The pieces in angular order; piece k ends where piece k+1 starts, the last at `end`.
    pieces: Vec<Piece>,
    end: f64,
    end_dir: Vector2<f64>,
    end_radius: f64,
    /// The largest of the pieces' start radii and `end_radius`.
    max_radius: f64,
    /// Whether the pieces go once round the centre (centre inside the region) or span an
    /// angle of at most π (centre on the region's boundary, which then joins the polygon).
    closed: bool,
    /// The pieces being rebuilt by [`splice`](Self::splice).
    scratch: Vec<Piece>,
    edits: Vec<Edit>,
    /// The curved pieces' sampling plans, between the passes of [`polygon`](Self::polygon).
    plans: Vec<ArcPlan>,
    /// Where the constraints [`stage`](Self::stage)d since the last
    /// [`settle`](Self::settle) begin (`None`: nothing staged).
    staged_from: Option<usize>,
    /// The staged constraints, when the walk gives up and they go in one by one.
    unplaced: Vec<Constraint>,
    /// The constraints four at a time, for the walk.
    lanes: Vec<Lanes>,
    /// How many of the constraints, at the front, are the region's edges.
    edges: usize,
}

/// Four constraints' $v/\kappa$ and $\sigma/\kappa$ (see [`scaled`]), one per lane.
#[derive(Debug, Clone, Copy)]
struct Lanes {
    vx: f64x4,
    vy: f64x4,
    sigma: f64x4,
}

/// A constraint as $u = 1/\rho = \omega\cdot\tilde v + \tilde\sigma$ with
/// $\tilde v = v/\kappa$, $\tilde\sigma = \sigma/\kappa$: $(\tilde v_x, \tilde v_y, \tilde\sigma)$.
#[inline]
fn scaled(c: &Constraint) -> [f64; 3] {
    let k = c.kappa();
    [c.v().x / k, c.v().y / k, c.sigma() / k]
}

/// One piece of the envelope: where it starts, and which constraint owns it.
#[derive(Debug, Clone, Copy)]
struct Piece {
    /// Where it starts, in [`turn_of`]'s units (quarter-turns; not reduced modulo 4, so
    /// that the pieces' starts increase).
    theta: f64,
    /// Unit direction of the start.
    dir: Vector2<f64>,
    /// The constraint that is the envelope on this piece.
    owner: usize,
    /// Envelope radius at the start angle (NaN until evaluated).
    radius: f64,
}

/// A full turn in the units of [`turn_of`].
const TURN: f64 = 4.0;

/// A half-turn in the units of [`turn_of`].
const HALF_TURN: f64 = 2.0;

/// How far round a non-zero direction lies, in quarter-turns from the +x axis: a number in
/// [0, 4) that grows with the angle, with its quadrant as the integer part and the fraction
/// $y'/(x' + y')$ of the direction $(x', y')$ turned back into the first quadrant. Turning
/// a direction by a quarter-turn adds 1 (to rounding); within a quadrant it is monotone in the
/// angle (its derivative per radian is $1/(\sin\varphi + \cos\varphi)^2 \in [1/2, 1]$). The
/// envelope orders its breakpoints by it: one division where an angle would take an
/// `atan2`.
#[inline]
fn turn_of(w: &Vector2<f64>) -> f64 {
    let (x, y) = (w.x, w.y);
    if y >= 0.0 {
        if x > 0.0 {
            y / (x + y)
        } else {
            1.0 + (-x) / (y - x)
        }
    } else if x < 0.0 {
        2.0 + (-y) / (-x - y)
    } else {
        3.0 + x / (x - y)
    }
}

/// The unit direction whose [`turn_of`] is `t` (any real, taken modulo 4).
#[inline]
fn direction_at(t: f64) -> Vector2<f64> {
    let t = t.rem_euclid(TURN);
    let quadrant = t.floor();
    let f = t - quadrant;
    let (x, y) = (1.0 - f, f);
    let w = match quadrant as u8 {
        0 => Vector2::new(x, y),
        1 => Vector2::new(-y, x),
        2 => Vector2::new(-x, -y),
        _ => Vector2::new(y, -x),
    };
    w / w.norm()
}

/// Sub-pieces narrower than this (in [`turn_of`]'s units: under 3 radians) take their
/// test direction from the sum of their end directions, which is then far from zero; wider
/// ones from the middle of their turn values.
const NARROW: f64 = 1.5;

impl Envelope {
    /// Resets the envelope to the region seen from `center`, which must lie in the region;
    /// edges closer than `boundary_eps` to it count as passing through it.
    ///
    /// A centre that close to the boundary, or just outside (within `boundary_eps`, as the
    /// callers check), is moved onto the boundary: to its foot on the one edge that close,
    /// or to the vertex of two. The envelope is then seen from a point of the region, the
    /// cell never has a negative area, and the cell's side along that edge lies on the
    /// edge, not up to `boundary_eps` inside it (which left points of the edge that are in
    /// V outside dgV). [`center`](Self::center) is then that point.
    pub(crate) fn reset(&mut self, region: &ConvexPolygon, center: Point2<f64>, boundary_eps: f64) {
        self.reset_at(region, center, boundary_eps);
        let mut at = center;
        if self.constraints.iter().any(|c| c.min_rho() < 0.0)
            && let Ok(inside) = region.project(&center)
        {
            at = inside;
            self.reset_at(region, at, boundary_eps);
        }
        // Twice at most: the foot on one edge may come within reach of the next.
        for _ in 0..2 {
            match self.onto_boundary(region, at, boundary_eps) {
                Some(on) if on != at => {
                    at = on;
                    self.reset_at(region, at, boundary_eps);
                }
                _ => break,
            }
        }
    }

    /// Makes this envelope what `other` is (a fresh [`reset`](Self::reset) of the same
    /// region and centre, typically), reusing this one's storage: a robot's gV and dgV start
    /// from the same region seen from the same point.
    pub(crate) fn reset_like(&mut self, other: &Envelope) {
        self.center = other.center;
        self.constraints.clone_from(&other.constraints);
        self.pieces.clone_from(&other.pieces);
        self.end = other.end;
        self.end_dir = other.end_dir;
        self.end_radius = other.end_radius;
        self.max_radius = other.max_radius;
        self.closed = other.closed;
        self.staged_from = other.staged_from;
        self.edges = other.edges;
    }

    /// The point of the boundary that `center` is taken at: its foot on the one region edge
    /// within `boundary_eps` of it, the vertex of two, `None` if no edge is that close.
    fn onto_boundary(
        &self,
        region: &ConvexPolygon,
        center: Point2<f64>,
        boundary_eps: f64,
    ) -> Option<Point2<f64>> {
        let v = region.vertices();
        let n = v.len();
        let near = |k: usize| self.constraints[k].min_rho() <= boundary_eps;
        let first = (0..n).find(|&k| near(k))?;
        // Two close edges are adjacent (else the region would be thinner than 2 eps there);
        // their shared vertex is the end of the first or the start of the last.
        let second = (first + 1..n).find(|&k| near(k));
        Some(match second {
            Some(k) if k == first + 1 => v[k],
            Some(_) => v[first],
            None => {
                let (a, b) = (v[first], v[(first + 1) % n]);
                let e = b - a;
                let t = ((center - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
                a + e * t
            }
        })
    }

    fn reset_at(&mut self, region: &ConvexPolygon, center: Point2<f64>, boundary_eps: f64) {
        self.center = center;
        self.constraints.clear();
        self.pieces.clear();
        self.staged_from = None;
        let v = region.vertices();
        let n = v.len();
        // Round the region without integer division (this runs twice per robot and call).
        let succ = |k: usize| if k + 1 == n { 0 } else { k + 1 };
        for k in 0..n {
            self.constraints
                .push(Constraint::edge(&center, &v[k], &v[succ(k)]));
        }
        self.edges = n;
        let on_edge = |k: usize| self.constraints[k].min_rho() <= boundary_eps;
        // First edge of the visible chain: one whose predecessor passes through the centre.
        let first = (0..n).find(|&k| !on_edge(k) && on_edge(if k == 0 { n - 1 } else { k - 1 }));
        let angle = |p: &Point2<f64>| turn_of(&(p - center));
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
            self.pieces.push(Piece {
                theta: prev,
                dir: unit(&v[k]),
                owner: k,
                radius: f64::NAN,
            });
            let mut next = angle(&v[succ(k)]);
            while next <= prev {
                next += TURN;
            }
            prev = next;
            k = succ(k);
        }
        if self.closed {
            self.end = self.pieces[0].theta + TURN;
            self.end_dir = self.pieces[0].dir;
        } else {
            self.end = prev;
            self.end_dir = unit(&v[k]);
        }
        self.end_radius = f64::NAN;
        self.fill_radii();
    }

    /// Evaluates the radius at every breakpoint marked NaN, and at the end if it is NaN;
    /// updates the maximum.
    fn fill_radii(&mut self) {
        let pieces = &mut self.pieces[..];
        let m = pieces.len();
        let mut max = 0.0_f64;
        for k in 0..m {
            if pieces[k].radius.is_nan() {
                let prev = if k > 0 {
                    Some(pieces[k - 1].owner)
                } else if self.closed {
                    Some(pieces[m - 1].owner)
                } else {
                    None
                };
                let piece = &mut pieces[k];
                piece.radius = match prev {
                    Some(o) => {
                        Self::breakpoint_radius(&self.constraints, piece.owner, o, &piece.dir)
                    }
                    None => self.constraints[piece.owner].rho(&piece.dir),
                };
            }
            max = max.max(pieces[k].radius);
        }
        if self.end_radius.is_nan() {
            let (w, first, last) = (&self.end_dir, pieces[0].owner, pieces[m - 1].owner);
            self.end_radius = if self.closed {
                Self::breakpoint_radius(&self.constraints, last, first, w)
            } else {
                self.constraints[last].rho(w)
            };
        }
        self.max_radius = max.max(self.end_radius);
    }

    /// The radius at a breakpoint between the pieces of constraints `a` and `b`, along `w`:
    /// both give it (it is where they cross, or a region vertex), so it is taken from the
    /// better conditioned of the two ([`Constraint::conditioning`]), which puts the vertex
    /// on both curves to rounding.
    ///
    /// Taking the smaller instead loses what the worse conditioned one rounds away, which is
    /// not bounded: the bisector of two nearly coincident sites seen almost along itself
    /// moved the vertex where it meets a region edge off that edge, by up to ε R²/d; a region
    /// edge that passes 1e-4 of the region from the centre put a region vertex 1.7e-12 of
    /// its radius inside; either way points of the region's boundary that lie in V fell
    /// outside dgV.
    #[inline(always)]
    fn breakpoint_radius(constraints: &[Constraint], a: usize, b: usize, w: &Vector2<f64>) -> f64 {
        let (ca, cb) = (&constraints[a], &constraints[b]);
        let (ra, rb) = (ca.rho(w), cb.rho(w));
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
        if self.plan_edits(&c) {
            self.constraints.push(c);
            self.splice();
        }
    }

    /// Adds `c` for the next [`settle`](Self::settle), which places every constraint staged
    /// since the last one at once; until then the pieces (and
    /// [`max_radius`](Self::max_radius)) are those of before. A constraint that starts
    /// beyond the envelope's farthest point cannot lower it and is not kept.
    pub(crate) fn stage(&mut self, c: Constraint) {
        if c.min_rho() >= self.max_radius {
            return;
        }
        if self.staged_from.is_none() {
            self.staged_from = Some(self.constraints.len());
        }
        self.constraints.push(c);
    }

    /// [`stage`](Self::stage)s `c` if `staged`, else [`insert`](Self::insert)s it.
    pub(crate) fn add(&mut self, c: Constraint, staged: bool) {
        if staged {
            self.stage(c);
        } else {
            self.insert(c);
        }
    }

    /// Places the constraints staged since the last call: one [`walk`](Self::walk) round the
    /// centre over all the constraints rebuilds the pieces; where the walk does not vouch
    /// for its result (an open envelope, a meeting of three it cannot order), the staged
    /// constraints are inserted one by one instead. Either way the envelope is then the
    /// lower envelope of every constraint, to rounding. Returns whether the walk did it.
    pub(crate) fn settle(&mut self) -> bool {
        let Some(from) = self.staged_from.take() else {
            return true;
        };
        // The region's edges cannot cut a cell that stays nearer than all of them: first
        // without them (a quarter fewer lanes for a cell among neighbours), then with them.
        // Not without them if the other constraints reach the nearest edge along its own
        // closest direction: that walk could only fail its limit.
        let (edges, rest) = self.constraints.split_at(self.edges);
        let nearest = edges
            .iter()
            .min_by(|a, b| a.min_rho().total_cmp(&b.min_rho()));
        let nearest_edge = nearest.map_or(f64::INFINITY, Constraint::min_rho);
        let doomed = nearest.is_some_and(|e| {
            let w = e.closest_direction();
            rest.iter().all(|c| c.rho(w) >= nearest_edge)
        });
        if (!doomed && self.walk(self.edges, nearest_edge)) || self.walk(0, f64::INFINITY) {
            return true;
        }
        let mut unplaced = std::mem::take(&mut self.unplaced);
        unplaced.clear();
        unplaced.extend(self.constraints.drain(from..));
        for c in &unplaced {
            self.insert(*c);
        }
        self.unplaced = unplaced;
        false
    }

    /// Rebuilds the pieces of a closed envelope from all its constraints at once, going
    /// counter-clockwise round the centre.
    ///
    /// With $u_k = 1/\rho_k = \omega\cdot\tilde v_k + \tilde\sigma_k$ ([`scaled`]: $v$ and
    /// $\sigma$ over $\kappa > 0$), affine in the direction $\omega$, the envelope is the
    /// largest $u_k$. The walk starts at the closest approach of the nearest curve (the
    /// largest value any $u_k$ takes, so that curve owns it); from each breakpoint the next
    /// is the first direction counter-clockwise where another constraint rises above the
    /// owner ([`next_rise`]: one square root per pair, no division). Each step costs one
    /// pass over the constraints, and there are at most $2K$ pieces for $K$ constraints.
    /// Only the constraints from index `first` on take part, and the result is kept only if
    /// it lies within `limit` of the centre (the nearest of those left out).
    ///
    /// Returns `false`, with the pieces as they were, for an open envelope, a result beyond
    /// `limit`, or a start or turn it cannot close (a tie where the walk starts, a
    /// constraint below the owner everywhere, more steps than pieces can be): rounding at a
    /// meeting of three curves, which the one-by-one insertion orders by its tests at
    /// interior directions.
    fn walk(&mut self, first: usize, limit: f64) -> bool {
        if !self.closed || first >= self.constraints.len() {
            return false;
        }
        let cs = &self.constraints[first..];
        let mut c0 = 0;
        for (k, ck) in cs.iter().enumerate().skip(1) {
            if ck.min_rho() < cs[c0].min_rho() {
                c0 = k;
            }
        }
        // Each constraint as u = ω·ṽ + σ̃ (v and σ over κ > 0: closed, the centre is inside
        // every curve). Unused lanes hold u = −∞, below everything.
        self.lanes.clear();
        for chunk in cs.chunks(4) {
            let mut l = [[0.0, 0.0, f64::NEG_INFINITY]; 4];
            for (x, c) in l.iter_mut().zip(chunk) {
                *x = scaled(c);
            }
            self.lanes.push(Lanes {
                vx: f64x4::new(l.map(|x| x[0])),
                vy: f64x4::new(l.map(|x| x[1])),
                sigma: f64x4::new(l.map(|x| x[2])),
            });
        }
        let w0 = *cs[c0].closest_direction();
        let out = &mut self.scratch;
        out.clear();
        out.push(Piece {
            theta: turn_of(&w0),
            dir: w0,
            owner: first + c0,
            radius: f64::NAN,
        });
        // The walk's position: the breakpoint's direction as computed (not normalised, so
        // that the pair that made it sees it at exactly zero), its unit direction and turn.
        let (mut c, mut at, mut ws, mut ts) = (c0, w0, w0, out[0].theta);
        for _ in 0..2 * cs.len() + 4 {
            let at_start = out.len() == 1;
            // What is left of the turn before the start again.
            let left = if at_start { TURN } else { turn_from(&at, &w0) };
            let Some((alpha, up, k)) = next_rise(&self.lanes, lane_values(&self.lanes, c), &at)
            else {
                return false;
            };
            if k == usize::MAX || alpha >= left {
                // Round once: the owner there must be the one the walk started with.
                if c != c0 || at_start {
                    return false;
                }
                let last = out.pop().expect("two pieces or more");
                out[0].theta = last.theta - TURN;
                out[0].dir = last.dir;
                let kept = (self.end, self.end_dir, self.end_radius, self.max_radius);
                std::mem::swap(&mut self.pieces, &mut self.scratch);
                self.end = self.pieces[0].theta + TURN;
                self.end_dir = self.pieces[0].dir;
                self.end_radius = f64::NAN;
                self.fill_radii();
                if self.max_radius < limit && (first == 0 || self.bounded()) {
                    return true;
                }
                // Not within `limit`: the constraints left out may cut it. As it was.
                std::mem::swap(&mut self.pieces, &mut self.scratch);
                (self.end, self.end_dir, self.end_radius, self.max_radius) = kept;
                return false;
            }
            if alpha == 0.0 {
                // It takes over where the owner's piece starts: that piece has no width.
                if at_start {
                    return false;
                }
                out.pop();
                if out.last().is_some_and(|p| p.owner == first + k) {
                    c = k;
                    continue;
                }
                out.push(Piece {
                    theta: ts,
                    dir: ws,
                    owner: first + k,
                    radius: f64::NAN,
                });
            } else {
                let w = up / up.norm();
                let mut t = turn_of(&w);
                while t <= ts {
                    t += TURN;
                }
                if alpha < HALF_TURN && t - ts > HALF_TURN {
                    // Rounding put a direction just past `ws` at or before it.
                    t = ts;
                }
                out.push(Piece {
                    theta: t,
                    dir: w,
                    owner: first + k,
                    radius: f64::NAN,
                });
                (at, ws, ts) = (up, w, t);
            }
            c = k;
        }
        false
    }

    /// Whether every piece's owner bounds the radius all along the piece (its denominator
    /// $\omega\cdot v + \sigma$ positive there), so that the largest radius is at the
    /// breakpoints. Without the region's edges the largest $u_k$ may be negative somewhere
    /// (no bound), inside a piece whose ends are finite. The denominator is a sinusoid
    /// smallest at $-\hat v$: positive on a piece iff positive at both ends and $-\hat v$
    /// lies outside it.
    fn bounded(&self) -> bool {
        let m = self.pieces.len();
        (0..m).all(|k| {
            let p = &self.pieces[k];
            let end = self.pieces.get(k + 1).map_or(self.end_dir, |q| q.dir);
            let c = &self.constraints[p.owner];
            let den = |w: &Vector2<f64>| w.dot(&c.v()) + c.sigma();
            let away = -c.v();
            den(&p.dir) > 0.0
                && den(&end) > 0.0
                && turn_from(&p.dir, &away) > turn_from(&p.dir, &end)
        })
    }

    /// [`insert`](Self::insert) with the splice as it was first written (a push per piece,
    /// every radius left of a change and the first and the end re-evaluated): the reference
    /// for the tests.
    #[cfg(test)]
    fn insert_reference(&mut self, c: Constraint) {
        if self.plan_edits(&c) {
            self.constraints.push(c);
            self.splice_reference();
        }
    }

    /// Pass one of [`insert`](Self::insert): fills `edits` with the pieces `c` undercuts,
    /// re-split; returns whether there are any.
    #[inline(always)]
    fn plan_edits(&mut self, c: &Constraint) -> bool {
        if c.min_rho() >= self.max_radius {
            return false;
        }
        let id = self.constraints.len();
        self.edits.clear();
        // The pieces as a local slice: its pointer and length stay in registers across the
        // pushes to `edits`, and indexing it below needs no bounds check.
        let pieces = &self.pieces[..];
        let m = pieces.len();
        let (end, end_dir, end_radius) = (self.end, self.end_dir, self.end_radius);
        let constraints = &self.constraints[..];
        let edits = &mut self.edits;
        for k in 0..m {
            let (alpha, ua, r_alpha) = (pieces[k].theta, pieces[k].dir, pieces[k].radius);
            let (beta, ub, r_beta) = if k + 1 < m {
                let next = &pieces[k + 1];
                (next.theta, next.dir, next.radius)
            } else {
                (end, end_dir, end_radius)
            };
            // On a piece the envelope is at most its larger end radius (see `max_radius`);
            // c is at least its closest approach, or, when the direction of that approach
            // lies outside the piece, its smaller end value (c's radius grows with the
            // angle from that direction). Either bound clearing the envelope skips the piece.
            let top = r_alpha.max(r_beta);
            if c.min_rho() >= top {
                continue;
            }
            // A piece narrower than a half-turn holds a direction iff it lies strictly left
            // of the start and right of the end: no angle needed.
            let narrow = beta - alpha < HALF_TURN;
            let holds = |w: &Vector2<f64>| cross(&ua, w) > 0.0 && cross(w, &ub) > 0.0;
            if narrow
                && !holds(c.closest_direction())
                && c.rho_at_least(&ua, top)
                && c.rho_at_least(&ub, top)
            {
                continue;
            }
            let o = pieces[k].owner;
            let other = &constraints[o];
            let mut cuts = [(alpha, ua), (beta, ub), (beta, ub), (beta, ub)];
            let mut n_cuts = 1;
            if let Some(roots) = c.crossing_directions(other) {
                for w in roots {
                    if narrow && !holds(&w) {
                        continue;
                    }
                    let mut t = turn_of(&w);
                    while t <= alpha {
                        t += TURN;
                    }
                    while t > alpha + TURN {
                        t -= TURN;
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
                // A direction inside the sub-piece, and its length (not normalised: the
                // comparison needs no unit vector).
                let (mid, norm) = if t1 - t0 < NARROW {
                    let sum = u0 + u1;
                    (sum, sum.norm())
                } else {
                    (direction_at(0.5 * (t0 + t1)), 1.0)
                };
                let who = if c.below(other, &mid, norm) {
                    wins = true;
                    id
                } else {
                    o
                };
                edit.sub[edit.len] = (t0, u0, who);
                edit.len += 1;
            }
            if wins {
                edits.push(edit);
            }
        }
        !self.edits.is_empty()
    }

    /// Rebuilds the pieces with `edits` spliced in (pass two of [`insert`](Self::insert)):
    /// the runs of untouched pieces between edits are copied whole.
    fn splice(&mut self) {
        let m = self.pieces.len();
        let old = &self.pieces[..];
        let first_kept = self.edits[0].piece > 0;
        let old_last = old[m - 1].owner;
        let out = &mut self.scratch;
        out.clear();
        let mut next = 0;
        for edit in &self.edits {
            copy_untouched(out, old, next, edit.piece);
            for &(theta, dir, owner) in &edit.sub[..edit.len] {
                // Consecutive pieces of one owner are one piece.
                if out.last().is_none_or(|p| p.owner != owner) {
                    out.push(Piece {
                        theta,
                        dir,
                        owner,
                        radius: f64::NAN,
                    });
                }
            }
            next = edit.piece + 1;
        }
        copy_untouched(out, old, next, m);
        std::mem::swap(&mut self.pieces, &mut self.scratch);
        let last = self.pieces.len() - 1;
        let mut wrapped = false;
        if self.closed && last > 0 && self.pieces[last].owner == self.pieces[0].owner {
            // The first and last pieces wrap round into one.
            let (theta, dir) = (self.pieces[last].theta, self.pieces[last].dir);
            self.pieces[0].theta = theta - TURN;
            self.pieces[0].dir = dir;
            self.end = self.pieces[0].theta + TURN;
            self.end_dir = dir;
            self.pieces.pop();
            wrapped = true;
        }
        // The first breakpoint and the end depend on the first piece's start and owner and
        // on the last piece's owner (and, closed, the end is the first breakpoint): their
        // radii are kept only if none of these changed.
        let last_kept = self.pieces[self.pieces.len() - 1].owner == old_last;
        if self.closed {
            if !(first_kept && !wrapped && last_kept) {
                self.pieces[0].radius = f64::NAN;
                self.end_radius = f64::NAN;
            }
        } else {
            if !first_kept {
                self.pieces[0].radius = f64::NAN;
            }
            if !last_kept {
                self.end_radius = f64::NAN;
            }
        }
        self.fill_radii();
    }

    /// [`splice`](Self::splice) as first written, for [`insert_reference`](Self::insert_reference).
    #[cfg(test)]
    fn splice_reference(&mut self) {
        let m = self.pieces.len();
        let mut out: Vec<Piece> = Vec::new();
        let push = |out: &mut Vec<Piece>, p: Piece| {
            if out.last().is_none_or(|q| q.owner != p.owner) {
                out.push(p);
            }
        };
        let mut edits = self.edits.iter().peekable();
        for k in 0..m {
            if let Some(edit) = edits.next_if(|e| e.piece == k) {
                for &(theta, dir, owner) in &edit.sub[..edit.len] {
                    let radius = f64::NAN;
                    push(
                        &mut out,
                        Piece {
                            theta,
                            dir,
                            owner,
                            radius,
                        },
                    );
                }
            } else {
                let same_left =
                    k > 0 && out.last().map(|p| p.owner) == Some(self.pieces[k - 1].owner);
                let mut piece = self.pieces[k];
                if !same_left {
                    piece.radius = f64::NAN;
                }
                push(&mut out, piece);
            }
        }
        self.pieces = out;
        let last = self.pieces.len() - 1;
        if self.closed && last > 0 && self.pieces[last].owner == self.pieces[0].owner {
            self.pieces[0].theta = self.pieces[last].theta - TURN;
            self.pieces[0].dir = self.pieces[last].dir;
            self.end = self.pieces[0].theta + TURN;
            self.end_dir = self.pieces[0].dir;
            self.pieces.pop();
        }
        self.pieces[0].radius = f64::NAN;
        self.end_radius = f64::NAN;
        self.fill_radii();
    }

    fn point_at(&self, w: &Vector2<f64>, radius: f64) -> Point2<f64> {
        self.center + w * radius
    }

    /// The breakpoints alone, counter-clockwise, into `out` (cleared first): the centre and
    /// the end too for an open envelope. They are [`polygon`](Self::polygon)'s vertices
    /// without the points sampled on the curved pieces, the same values.
    pub(crate) fn breakpoints_into(&self, out: &mut Vec<Point2<f64>>) {
        out.clear();
        if !self.closed {
            out.push(self.center);
        }
        out.extend(self.pieces.iter().map(|p| self.point_at(&p.dir, p.radius)));
        if !self.closed {
            out.push(self.point_at(&self.end_dir, self.end_radius));
        }
    }

    /// Writes the boundary, counter-clockwise, into `out`: exact breakpoints, and curved
    /// pieces sampled so that no chord is farther than `tolerance` from its arc. Returns
    /// `false` (with `out` incomplete) if that would take more than `budget` vertices: the
    /// count is known before any vertex is written, so the work is bounded by the budget
    /// whatever the tolerance.
    ///
    /// Two passes: the first plans every curved piece (its chord count in closed form, see
    /// [`ArcPlan`]) and counts the vertices, the second reserves them at once and writes
    /// them.
    pub(crate) fn polygon(
        &mut self,
        tolerance: f64,
        budget: usize,
        out: &mut Vec<Point2<f64>>,
    ) -> bool {
        out.clear();
        self.plans.clear();
        let m = self.pieces.len();
        // Counted in f64: a tiny tolerance may ask for more vertices than `usize` holds.
        let mut total = (m + if self.closed { 0 } else { 2 }) as f64;
        for k in 0..m {
            if let Some(branch) = self.constraints[self.pieces[k].owner].branch() {
                let (start, end) = self.piece_ends(k);
                // A piece wider than a quarter-turn about the centre may need more chords
                // than the sagitta asks, so that each spans less than a quarter-turn and the
                // polygon stays a polar graph (narrower pieces satisfy it by construction:
                // the points of a piece are in angular order). The count is then rounded up
                // to a multiple of the fewest that do, whose chords the finer ones
                // subdivide: the rule holds, and the count still grows as the tolerance
                // shrinks.
                let wide = self.piece_end_angle(k) - self.pieces[k].theta >= 0.25 * TURN - 1e-6;
                let first = self.plans.len();
                ArcPlan::plan_piece(branch, &start, &end, tolerance, k, &mut self.plans);
                for j in first..self.plans.len() {
                    let mut plan = self.plans[j];
                    if wide {
                        let (p, q) = (plan.start(branch, &start), self.plan_end(j, branch, &end));
                        let fewest = self.quarter_turn_chords(branch, &plan, &p, &q, out);
                        plan.set_chords(fewest * (plan.chords / fewest).ceil());
                        self.plans[j] = plan;
                    }
                    // The segment's interior points, and its end unless it is the piece's.
                    total += plan.chords - 1.0 + if j + 1 < self.plans.len() { 1.0 } else { 0.0 };
                }
            }
        }
        if total.is_nan() || total > budget as f64 {
            return false;
        }
        out.clear();
        reserve_vertices(out, total as usize);
        if !self.closed {
            out.push(self.center);
        }
        // Repeats (pieces of zero length, a centre at a region vertex) are dropped as they
        // come. Only breakpoints can repeat: the points of an arc are apart by at least its
        // shortest chord, |P(t + Δ) − P(t)| = 2 sinh(Δ/2) |P'(t + Δ/2)| ≥ |Δ| D_min, which
        // only a degenerate arc brings near the threshold (then every point is checked).
        let scale = 1e-13 * self.max_radius();
        let scale2 = scale * scale;
        let push_new = |out: &mut Vec<Point2<f64>>, p: Point2<f64>| {
            if out.last().is_none_or(|q| (p - q).norm_squared() > scale2) {
                out.push(p);
            }
        };
        let mut check_all = false;
        let mut plans = self.plans.iter().peekable();
        for k in 0..m {
            push_new(
                out,
                self.point_at(&self.pieces[k].dir, self.pieces[k].radius),
            );
            if let Some(branch) = self.constraints[self.pieces[k].owner].branch() {
                while let Some(plan) = plans.next_if(|p| p.piece == k) {
                    if !plan.first {
                        // The cut between two segments, on the curve.
                        push_new(out, branch.point_from(plan.c0, plan.s0));
                    }
                    plan.push_points(branch, out);
                    check_all = check_all || !plan.points_apart(4.0 * scale);
                }
            }
        }
        if !self.closed {
            push_new(out, self.point_at(&self.end_dir, self.end_radius));
        }
        if check_all {
            out.dedup_by(|a, b| (*a - *b).norm_squared() <= scale2);
        }
        while out.len() > 1 && (out[0] - out[out.len() - 1]).norm_squared() <= scale2 {
            out.pop();
        }
        out.len() <= budget
    }

    /// The exact end points of piece `k`.
    fn piece_ends(&self, k: usize) -> (Point2<f64>, Point2<f64>) {
        let piece = &self.pieces[k];
        let start = self.point_at(&piece.dir, piece.radius);
        let end = if let Some(next) = self.pieces.get(k + 1) {
            self.point_at(&next.dir, next.radius)
        } else {
            self.point_at(&self.end_dir, self.end_radius)
        };
        (start, end)
    }

    /// The angle where piece `k` ends.
    fn piece_end_angle(&self, k: usize) -> f64 {
        self.pieces.get(k + 1).map_or(self.end, |p| p.theta)
    }

    /// Where segment `j` of the plans ends: the next segment's start, or the piece's end.
    fn plan_end(
        &self,
        j: usize,
        branch: &super::constraint::Branch,
        end: &Point2<f64>,
    ) -> Point2<f64> {
        match self.plans.get(j + 1) {
            Some(next) if next.piece == self.plans[j].piece => next.start(branch, end),
            _ => *end,
        }
    }

    /// The fewest chords, a power of two, of `plan`'s arc from `start` to `end` that each
    /// span less than a quarter-turn about the centre (`scratch` holds the trial points).
    fn quarter_turn_chords(
        &self,
        branch: &super::constraint::Branch,
        plan: &ArcPlan,
        start: &Point2<f64>,
        end: &Point2<f64>,
        scratch: &mut Vec<Point2<f64>>,
    ) -> f64 {
        let c = self.center;
        // The points go counter-clockwise round the centre, so a chord spans less than a
        // quarter-turn iff its ends are less than a quarter-turn apart *and* the second is
        // left of the first: the dot product alone also passes a chord that goes the long
        // way round, three quarter-turns or more (an arc hugging a centre that is closer to
        // it than the tolerance, seen from inside), whose chord then passes on the far side
        // of the centre. A cross product of a relative −1e-9 still counts as left: the
        // rounding of two points a hair apart in angle.
        let turns = |p: &Point2<f64>, q: &Point2<f64>| {
            let (u, w) = (p - c, q - c);
            u.dot(&w) > 0.0 && cross(&u, &w) >= -1e-9 * u.norm() * w.norm()
        };
        let mut trial = *plan;
        trial.chords = 1.0;
        for _ in 0..MAX_DOUBLINGS {
            scratch.clear();
            scratch.push(*start);
            trial.push_points(branch, scratch);
            scratch.push(*end);
            if scratch.windows(2).all(|w| turns(&w[0], &w[1])) {
                break;
            }
            trial.chords *= 2.0;
        }
        trial.chords
    }

    /// The envelope radius along the unit direction `w` (for tests).
    #[cfg(test)]
    pub(crate) fn radius_along(&self, w: &Vector2<f64>) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.rho(w))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Chords per anchor: the points between two anchors come from one table of
/// $(\cosh j\Delta, \sinh j\Delta)$, $j \le$ `BLOCK`, each within a few ulps.
const BLOCK: usize = 32;

/// The most bands of a hyperbola's speed an arc is cut into ($D$ up to $4^{64} b$), a guard.
const MAX_BANDS: f64 = 64.0;

/// Most doublings of a wide piece's chord count (see [`Envelope::polygon`]): a guard.
const MAX_DOUBLINGS: u32 = 40;

/// The chord count is planned for a tolerance a relative 1e-6 under the requested one, so
/// that the rounding of the parameters cannot push a sagitta over it.
const TOLERANCE_MARGIN: f64 = 1.0 - 1e-6;

/// How one curved piece is sampled: `chords` chords of equal width in the hyperbola's
/// parameter $t$, from the start point's $(\cosh t_0, \sinh t_0)$.
///
/// On $P(t) = m + (a\cosh t)\thinspace e_1 + (b\sinh t)\thinspace e_2$ the chord from
/// $t - h$ to $t + h$ has its midpoint at $m + \cosh h\thinspace(P(t) - m)$ and its
/// direction along $P'(t)$, so its sagitta (the distance from it of $P(t)$, the arc's
/// farthest point) is exactly
/// $$s(t, h) = (\cosh h - 1)\thinspace\frac{ab}{D(t)},\qquad D(t) = |P'(t)| =
/// \sqrt{b^2 + (a^2 + b^2)\sinh^2 t},$$
/// largest where $|t|$ is smallest. Over the arc $D \ge D_{\min}$, its value at the arc's
/// smallest $|\sinh t|$ (0 when the arc holds $t = 0$), so every chord of half-width at
/// most $h^* = \operatorname{arcosh}(1 + g)$, $g = \varepsilon D_{\min}/(ab)$, has sagitta
/// at most $\varepsilon$: an arc of parameter width $W$ takes $\lceil W / 2h^* \rceil$
/// equal chords.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArcPlan {
    /// $(\cosh, \sinh)$ of the start and end parameters.
    c0: f64,
    s0: f64,
    c1: f64,
    s1: f64,
    /// The signed parameter width of the arc, $t_1 - t_0$ (NaN until needed: an arc of one
    /// chord is planned without it).
    width: f64,
    /// $\cosh\frac{t_1 - t_0}{2}$.
    cosh_half: f64,
    /// The smallest speed $D_{\min} = \min |P'(t)|$ over the arc.
    d_min: f64,
    /// A lower bound on every chord's length (for two or more chords).
    min_chord: f64,
    /// The envelope piece the arc belongs to.
    piece: usize,
    /// Whether it is the piece's first segment (which starts at the piece's breakpoint).
    first: bool,
    /// The number of chords, at least 1 (a float: a tiny tolerance may ask for more than
    /// `usize` holds, which the budget check then refuses).
    chords: f64,
}

impl ArcPlan {
    /// Plans the arc of `branch` from `p0` to `p1` (piece `piece`) at chord tolerance
    /// `tolerance`, appending one plan per segment to `plans`.
    ///
    /// The arc is cut where its speed $D$ crosses $4^k b$ ($b = D(0)$), at
    /// $\sinh t = \pm b\sqrt{(16^k - 1)/(a^2 + b^2)}$, so that $D$ varies by at most a
    /// factor four on each segment and the chords there are at most twice as many as the
    /// sagitta needs ($h^*$ grows as $\sqrt D$). The cuts depend on the hyperbola only, not on
    /// the tolerance, so each segment's count, and the area error, only grow as the
    /// tolerance shrinks; a factor two would save 3 % of the vertices at 1e-6 and cost 6 %
    /// at coarse tolerances, where the cuts themselves are most of the vertices.
    pub(crate) fn plan_piece(
        branch: &super::constraint::Branch,
        p0: &Point2<f64>,
        p1: &Point2<f64>,
        tolerance: f64,
        piece: usize,
        plans: &mut Vec<ArcPlan>,
    ) {
        let (s0, s1) = (branch.sinh_parameter(p0), branch.sinh_parameter(p1));
        let (a, b) = branch.semi_axes();
        let unit = b / (a * a + b * b).sqrt();
        // Most arcs stay in band 0 (D < 4b, |sinh t| < √15 unit): one segment, no logarithm.
        let far = s0.abs().max(s1.abs());
        if far * far < 15.0 * unit * unit {
            let mut plan = ArcPlan::new(branch, s0, s1, tolerance, piece);
            plan.first = true;
            plans.push(plan);
            return;
        }
        // The band of |sinh t|: the k with D in [4^k b, 4^(k+1) b).
        let band = |s: f64| {
            let r = s / unit;
            (0.25 * (1.0 + r * r).log2()).floor().clamp(0.0, MAX_BANDS)
        };
        let cut = |k: f64| unit * (16.0_f64.powf(k) - 1.0).sqrt();
        let (k0, k1) = (band(s0), band(s1));
        let mut from = s0;
        let start = plans.len();
        let mut push = |to: f64| {
            plans.push(ArcPlan::new(branch, from, to, tolerance, piece));
            from = to;
        };
        // Inward from s0 to band 0 (or to s1's band, on s1's side), then outward to s1.
        let down_to = if s0 * s1 > 0.0 { k1 } else { 0.0 };
        let mut k = k0;
        while k > down_to {
            push(cut(k).copysign(s0));
            k -= 1.0;
        }
        let mut k = if s0 * s1 > 0.0 { k0 } else { 0.0 };
        while k < k1 {
            k += 1.0;
            push(cut(k).copysign(s1));
        }
        push(s1);
        plans[start].first = true;
    }

    /// The plan for the arc of `branch` between the points of parameter sinh `s0` and `s1`.
    fn new(
        branch: &super::constraint::Branch,
        s0: f64,
        s1: f64,
        tolerance: f64,
        piece: usize,
    ) -> Self {
        let (c0, c1) = ((1.0 + s0 * s0).sqrt(), (1.0 + s1 * s1).sqrt());
        let (a, b) = branch.semi_axes();
        let sigma = if s0 * s1 <= 0.0 {
            0.0
        } else {
            s0.abs().min(s1.abs())
        };
        let d_min = (b * b + (a * a + b * b) * sigma * sigma).sqrt();
        let g = TOLERANCE_MARGIN * tolerance * d_min / (a * b);
        let mut plan = Self {
            c0,
            s0,
            c1,
            s1,
            width: f64::NAN,
            cosh_half: 1.0,
            d_min,
            min_chord: 0.0,
            chords: 1.0,
            piece,
            first: false,
        };
        // One chord (no interior point) iff cosh(W/2) − 1 ≤ g: decided without a logarithm,
        // from cosh(W/2) = √(1 + (s1 − s0)² / (2 (1 + cosh(t0 + t1)))), where
        // cosh(t0 + t1) = c0 c1 + s0 s1, or (1 + s0² + s1²) / (c0 c1 − s0 s1) for s0 s1 < 0.
        let cosh_sum = if s0 * s1 >= 0.0 {
            c0 * c1 + s0 * s1
        } else {
            (1.0 + s0 * s0 + s1 * s1) / (c0 * c1 - s0 * s1)
        };
        let q = 0.5 * (s1 - s0) * (s1 - s0) / (1.0 + cosh_sum);
        plan.cosh_half = (1.0 + q).sqrt();
        let e1 = q / (plan.cosh_half + 1.0);
        if e1 <= g {
            return plan;
        }
        // Two chords iff cosh(W/4) − 1 ≤ g, with cosh(W/4) = √(1 + e1/2), e1 = cosh(W/2) − 1;
        // their midpoint then comes from the ends alone (see `push_points`).
        let e2 = 0.5 * e1 / ((1.0 + 0.5 * e1).sqrt() + 1.0);
        if e2 <= g {
            plan.chords = 2.0;
            // Each chord 2 sinh(W/4) D(t) ≥ 2 √(e2 (e2 + 2)) D_min long.
            plan.min_chord = 2.0 * (e2 * (e2 + 2.0)).sqrt() * d_min;
            return plan;
        }
        plan.width = plan.width();
        // arcosh(1 + g) = ln(1 + g + √(g(2 + g))), accurate for small g.
        let h = (g + (g * (2.0 + g)).sqrt()).ln_1p();
        let chords = (plan.width.abs() / (2.0 * h)).ceil();
        // NaN (a zero-width arc, 0/0) or 0: one chord.
        plan.set_chords(if chords >= 1.0 { chords } else { 1.0 });
        plan
    }

    /// Sets the number of chords (and the shortest chord's bound that goes with it).
    fn set_chords(&mut self, chords: f64) {
        self.chords = chords;
        self.min_chord = (self.width() / chords).abs() * self.d_min;
    }

    /// The signed parameter width $t_1 - t_0$ (kept once computed).
    fn width(&self) -> f64 {
        if !self.width.is_nan() {
            return self.width;
        }
        let (c0, s0, c1, s1) = (self.c0, self.s0, self.c1, self.s1);
        // sinh(t1 − t0), without cancellation: for ends on one side of t = 0,
        // s1 c0 − s0 c1 = (s1 − s0)(s1 + s0) / (s1 c0 + s0 c1).
        let sinh_width = if s0 * s1 > 0.0 {
            (s1 - s0) * (s1 + s0) / (s1 * c0 + s0 * c1)
        } else {
            s1 * c0 - s0 * c1
        };
        asinh(sinh_width)
    }

    /// The segment's start: `breakpoint` for a piece's first segment, else its cut.
    fn start(&self, branch: &super::constraint::Branch, breakpoint: &Point2<f64>) -> Point2<f64> {
        if self.first {
            *breakpoint
        } else {
            branch.point_from(self.c0, self.s0)
        }
    }

    /// Whether consecutive points are farther apart than `gap`: every chord is at least
    /// $|\Delta| D_{\min}$ long ($2\sinh(\Delta/2) D(t) \ge |\Delta| D_{\min}$).
    fn points_apart(&self, gap: f64) -> bool {
        self.chords < 2.0 || self.min_chord > gap
    }

    /// The vertices of the arc of `branch` from `p0` to `p1`, ends included, as
    /// [`Envelope::polygon`] writes them (without its removal of repeats), and the number of
    /// segments.
    #[cfg(test)]
    pub(crate) fn sample(
        branch: &super::constraint::Branch,
        p0: &Point2<f64>,
        p1: &Point2<f64>,
        tolerance: f64,
    ) -> (Vec<Point2<f64>>, usize) {
        let mut plans = Vec::new();
        Self::plan_piece(branch, p0, p1, tolerance, 0, &mut plans);
        let mut out = vec![*p0];
        for plan in &plans {
            if !plan.first {
                out.push(branch.point_from(plan.c0, plan.s0));
            }
            plan.push_points(branch, &mut out);
        }
        out.push(*p1);
        (out, plans.len())
    }

    /// The arcs that need no table: none for fewer than two chords, the one mid-parameter
    /// point (pushed) for two chords of an unmeasured width; else the chord count, the
    /// parameter step and the block length for the table.
    fn short_or_steps(
        &self,
        branch: &super::constraint::Branch,
        out: &mut Vec<Point2<f64>>,
    ) -> Option<(usize, f64, usize)> {
        let n = self.chords as usize;
        if n < 2 {
            return None;
        }
        if n == 2 && self.width.is_nan() {
            // The mid-parameter point: cosh t_m = (cosh t0 + cosh t1) / (2 cosh((t1 − t0)/2)),
            // and likewise sinh t_m.
            let k = 0.5 / self.cosh_half;
            out.push(branch.point_from((self.c0 + self.c1) * k, (self.s0 + self.s1) * k));
            return None;
        }
        Some((n, self.width() / self.chords, BLOCK.min(n - 1)))
    }

    /// Appends the interior points, at $t_0 + k\Delta$ for $k = 1, \dots,$ `chords` − 1.
    ///
    /// Every `BLOCK` points an anchor, $(\cosh, \sinh)$ of $t_0 + k\Delta$, is computed
    /// afresh as $(\cosh t_0, \sinh t_0)$ turned by $k\Delta$ (one `exp_m1`); the points
    /// after it are $m + X\cosh j\Delta + Y\sinh j\Delta$ with the anchor's
    /// [`frame`](super::constraint::Branch::frame) $(X, Y)$ and one table of
    /// $(\cosh j\Delta, \sinh j\Delta)$: two multiply-adds per coordinate, no square root,
    /// and no rounding carried from block to block.
    pub(crate) fn push_points(
        &self,
        branch: &super::constraint::Branch,
        out: &mut Vec<Point2<f64>>,
    ) {
        let Some((n, step, len)) = self.short_or_steps(branch, out) else {
            return;
        };
        // The table by doubling: entries f+1..2f are entries 1..f turned by f·Δ (each
        // entry a handful of roundings from the exact one). Each entry is held in both
        // lanes of a pair, so that a point below is two packed products and two packed
        // sums, the same roundings as coordinate by coordinate.
        let mut ch = [f64x2::splat(1.0); BLOCK + 1];
        let mut sh = [f64x2::splat(0.0); BLOCK + 1];
        let (c1, s1) = cosh_sinh(step);
        (ch[1], sh[1]) = (f64x2::splat(c1), f64x2::splat(s1));
        let mut filled = 1;
        while filled < len {
            let (cf, sf) = (ch[filled], sh[filled]);
            let upto = (2 * filled).min(len);
            let (ch_lo, ch_hi) = ch.split_at_mut(filled + 1);
            let (sh_lo, sh_hi) = sh.split_at_mut(filled + 1);
            let count = upto - filled;
            for (((c, s), &ci), &si) in ch_hi[..count]
                .iter_mut()
                .zip(&mut sh_hi[..count])
                .zip(&ch_lo[1..=count])
                .zip(&sh_lo[1..=count])
            {
                *c = ci * cf + si * sf;
                *s = si * cf + ci * sf;
            }
            filled = upto;
        }
        let mid = branch.center();
        let mid = f64x2::new([mid.x, mid.y]);
        let mut k = 0;
        while k + 1 < n {
            let (ca, sa) = if k == 0 {
                (self.c0, self.s0)
            } else {
                let (cu, su) = cosh_sinh(k as f64 * step);
                (self.c0 * cu + self.s0 * su, self.s0 * cu + self.c0 * su)
            };
            let (x, y) = branch.frame(ca, sa);
            let (x, y) = (f64x2::new([x.x, x.y]), f64x2::new([y.x, y.y]));
            let count = BLOCK.min(n - 1 - k);
            out.extend(ch[1..=count].iter().zip(&sh[1..=count]).map(|(&c, &s)| {
                let [px, py] = (mid + x * c + y * s).to_array();
                Point2::new(px, py)
            }));
            k += count;
        }
    }
}

/// $\operatorname{arsinh} x = \operatorname{sign}(x)\ln\bigl(1 + |x| + x^2/(1 + \sqrt{1 + x^2})\bigr)$, one
/// square root and one `ln_1p` (the standard library's adds a `hypot`, for |x| near
/// overflow, which only `f64::asinh` then handles).
#[inline]
fn asinh(x: f64) -> f64 {
    let a = x.abs();
    if a < 1e150 {
        (a + a * a / (1.0 + (1.0 + a * a).sqrt()))
            .ln_1p()
            .copysign(x)
    } else {
        x.asinh()
    }
}

/// $(\cosh u, \sinh u)$ from one `exp_m1`, accurate near $u = 0$: with $e = e^{|u|} - 1$,
/// $\sinh|u| = e(e + 2) / (2(e + 1))$ and $\cosh|u| = (e + 1) - \sinh|u|$ (no
/// cancellation: $\sinh|u| \le e^{|u|}/2$).
fn cosh_sinh(u: f64) -> (f64, f64) {
    let e = u.abs().exp_m1();
    if !e.is_finite() {
        return (u.cosh(), u.sinh());
    }
    let s = 0.5 * e * (e + 2.0) / (e + 1.0);
    ((e + 1.0) - s, s.copysign(u))
}

/// [`turn_of`] of four directions `(x, y)` at once, without a branch: with
/// $q = y/(|x| + |y|)$, it is $q$ (or $4 + q$ below the x axis) for $x \ge 0$ and $2 - q$
/// otherwise, the same value to rounding.
#[inline]
fn turn_of_lanes(x: f64x4, y: f64x4) -> f64x4 {
    let zero = f64x4::splat(0.0);
    let q = y / (x.abs() + y.abs());
    let right = y.cmp_ge(zero).blend(q, q + f64x4::splat(TURN));
    x.cmp_ge(zero).blend(right, f64x4::splat(HALF_TURN) - q)
}

/// [`turn_of`] of `w` seen from the direction `from` (any lengths): how far
/// counter-clockwise from `from` it lies, in [0, 4).
#[inline]
fn turn_from(from: &Vector2<f64>, w: &Vector2<f64>) -> f64 {
    turn_of(&Vector2::new(from.dot(w), cross(from, w)))
}

/// The first constraint to rise above the owner (its [`lane_values`]) counter-clockwise from the
/// direction `at` (any length), for [`Envelope::walk`]: its [`turn_of`]-turn from `at` (0
/// for one that rises there, or just before by rounding), the direction where it rises and
/// its index (`usize::MAX` if none rises anywhere). `None` if some constraint is above the
/// owner everywhere, or the arithmetic gave a NaN. Four constraints a lane each, no branch
/// per constraint.
///
/// With $(A, B) = \tilde v_k - \tilde v_c$ and $C = \tilde\sigma_c - \tilde\sigma_k$,
/// $u_k - u_c = \omega\cdot(A, B) - C$ turns positive at $(A, B)\thinspace C - (A, B)^\perp
/// \sqrt{|(A, B)|^2 - C^2}$; pairs with $|C| \ge |(A, B)|$ never cross (and then $C < 0$ means
/// $k$ is above the owner everywhere). Only each lane's best turn and index are kept; the
/// winner's direction is recomputed after the loop, in the same operations, so to the bit.
#[inline]
fn next_rise(
    lanes: &[Lanes],
    owner: [f64; 3],
    at: &Vector2<f64>,
) -> Option<(f64, Vector2<f64>, usize)> {
    let [vcx, vcy, sc] = owner;
    let (vx, vy, sg) = (f64x4::splat(vcx), f64x4::splat(vcy), f64x4::splat(sc));
    let (atx, aty) = (f64x4::splat(at.x), f64x4::splat(at.y));
    let zero = f64x4::splat(0.0);
    let inf = f64x4::splat(f64::INFINITY);
    let mut best = (inf, f64x4::splat(f64::MAX));
    let mut index = f64x4::new([0.0, 1.0, 2.0, 3.0]);
    for l in lanes {
        let (abx, aby, rhs) = (l.vx - vx, l.vy - vy, sg - l.sigma);
        let gap = (abx * abx + aby * aby) - rhs * rhs;
        // NaN where gap < 0: those lanes take their key from `never` below.
        let s = gap.sqrt();
        let upx = abx * rhs + aby * s;
        let upy = aby * rhs - abx * s;
        let x = atx * upx + aty * upy;
        let y = atx * upy - aty * upx;
        let key = turn_of_lanes(x, y);
        let key = key.cmp_gt(f64x4::splat(TURN - 1e-9)).blend(zero, key);
        // Never crossing: +∞ if below the owner everywhere, −∞ (refused below) if above it
        // everywhere or NaN.
        let never = gap.cmp_le(zero) & rhs.cmp_ge(zero);
        let key = gap
            .cmp_gt(zero)
            .blend(key, never.blend(inf, f64x4::splat(f64::NEG_INFINITY)));
        let better = key.cmp_lt(best.0);
        best = (better.blend(key, best.0), better.blend(index, best.1));
        index += f64x4::splat(4.0);
    }
    let (keys, ks) = (best.0.to_array(), best.1.to_array());
    let mut pick = 0;
    for j in 1..4 {
        if keys[j] < keys[pick] || (keys[j] == keys[pick] && ks[j] < ks[pick]) {
            pick = j;
        }
    }
    let key = keys[pick];
    if key == f64::NEG_INFINITY || key.is_nan() {
        return None;
    }
    if key == f64::INFINITY {
        return Some((f64::INFINITY, Vector2::zeros(), usize::MAX));
    }
    let k = ks[pick] as usize;
    let [vkx, vky, sk] = lane_values(lanes, k);
    let (abx, aby, rhs) = (vkx - vcx, vky - vcy, sc - sk);
    let s = ((abx * abx + aby * aby) - rhs * rhs).sqrt();
    Some((
        key,
        Vector2::new(abx * rhs + aby * s, aby * rhs - abx * s),
        k,
    ))
}

/// Constraint `k`'s [`scaled`] values as the walk's lanes hold them.
#[inline]
fn lane_values(lanes: &[Lanes], k: usize) -> [f64; 3] {
    let (l, j) = (&lanes[k / 4], k % 4);
    [
        l.vx.to_array()[j],
        l.vy.to_array()[j],
        l.sigma.to_array()[j],
    ]
}

/// Appends the untouched pieces `from..to` of `old` to `out` as [`Envelope::splice`]
/// rebuilds them: a piece keeps its start radius if its left neighbour is unchanged, which
/// holds inside the run and, for the run's first piece, if `out` ends with the owner of
/// `old[from − 1]` (the very first piece is settled by the caller). A piece whose owner
/// already ends `out` merges into it, as in every push; consecutive pieces of `old` have
/// different owners, so only the run's first could.
#[inline]
fn copy_untouched(out: &mut Vec<Piece>, old: &[Piece], mut from: usize, to: usize) {
    while from < to {
        let same_left = from == 0 || out.last().is_some_and(|p| p.owner == old[from - 1].owner);
        if out.last().is_some_and(|p| p.owner == old[from].owner) {
            from += 1;
            continue;
        }
        let mut first = old[from];
        if !same_left {
            first.radius = f64::NAN;
        }
        out.push(first);
        out.extend_from_slice(&old[from + 1..to]);
        return;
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

    /// `turn_of` orders directions as their angles do, adds 1 per quarter-turn, and
    /// `direction_at` inverts it.
    #[test]
    fn turn_values_follow_the_angle() {
        let mut rng_state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            rng_state ^= rng_state << 13;
            rng_state ^= rng_state >> 7;
            rng_state ^= rng_state << 17;
            (rng_state >> 11) as f64 / (1u64 << 53) as f64
        };
        let axes = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
        let mut dirs: Vec<Vector2<f64>> = axes.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
        for _ in 0..4000 {
            let t = (uniform() - 0.5) * 7.0;
            let r = 10f64.powf(uniform() * 6.0 - 3.0);
            dirs.push(Vector2::new(r * t.cos(), r * t.sin()));
        }
        let angle = |w: &Vector2<f64>| w.y.atan2(w.x).rem_euclid(std::f64::consts::TAU);
        for w in &dirs {
            let t = turn_of(w);
            assert!((0.0..TURN).contains(&t), "{t}");
            let back = direction_at(t);
            assert!(
                (back - w / w.norm()).norm() < 1e-14,
                "{w:?} -> {t} -> {back:?}"
            );
            // A quarter-turn later: one more (modulo a full turn).
            let turned = turn_of(&Vector2::new(-w.y, w.x));
            let step = (turned - t).rem_euclid(TURN);
            assert!((step - 1.0).abs() < 1e-15, "{w:?}: {step}");
        }
        for pair in dirs.windows(2) {
            let (a, b) = (angle(&pair[0]), angle(&pair[1]));
            if (a - b).abs() > 1e-12 {
                assert_eq!(a < b, turn_of(&pair[0]) < turn_of(&pair[1]), "{pair:?}");
            }
        }
    }

    /// The arc width's `asinh` agrees with the standard library's to a few ulps, from
    /// tiny to huge arguments, of either sign.
    #[test]
    fn asinh_matches_the_standard_library() {
        let mut x = 1e-300_f64;
        while x < 1e300 {
            for v in [x, -x, 1.7 * x] {
                let (got, want) = (asinh(v), v.asinh());
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                    "{v}: {got} vs {want}"
                );
            }
            x *= 3.7;
        }
        assert_eq!(asinh(0.0), 0.0);
    }

    /// The lanes' pseudo-angle is [`turn_of`]'s, to rounding, on every side of the axes.
    #[test]
    fn lane_turns_are_turn_of() {
        let mut dirs = vec![
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, 1.0),
            Vector2::new(-1.0, 0.0),
            Vector2::new(0.0, -1.0),
            Vector2::new(-0.0, 1.0),
            Vector2::new(-0.0, -1.0),
        ];
        dirs.extend((0..400).map(|k| {
            let t = 0.0157 * k as f64;
            Vector2::new(t.cos(), t.sin()) * (1.0 + k as f64)
        }));
        for w in dirs.chunks(4).filter(|c| c.len() == 4) {
            let x = f64x4::new([w[0].x, w[1].x, w[2].x, w[3].x]);
            let y = f64x4::new([w[0].y, w[1].y, w[2].y, w[3].y]);
            for (v, t) in w.iter().zip(turn_of_lanes(x, y).to_array()) {
                let d = (t - turn_of(v)).abs();
                assert!(d.min(TURN - d) < 1e-15, "{v:?}: {t} vs {}", turn_of(v));
            }
        }
    }

    /// A hyperbolic piece wider than a quarter-turn takes at least the chords that keep each
    /// under a quarter-turn, even at a tolerance that one chord would meet: the points added
    /// (a mid-parameter point when it is two) lie on the curve.
    #[test]
    fn wide_pieces_are_cut_at_points_of_the_curve() {
        let region =
            ConvexPolygon::rectangle(Point2::new(-10.0, -10.0), Point2::new(10.0, 10.0)).unwrap();
        let (ci, cj, r) = (Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), 0.1);
        for tolerance in [1e3, 30.0, 1.0, 0.1] {
            let mut env = Envelope::default();
            env.reset(&region, ci, 1e-12);
            env.insert(Constraint::guaranteed(&ci, r, &cj, r).unwrap());
            let mut out = Vec::new();
            assert!(env.polygon(tolerance, usize::MAX, &mut out));
            let on_edge = |q: &Point2<f64>| (q.x.abs().max(q.y.abs()) - 10.0).abs() < 1e-9;
            let gap = |q: &Point2<f64>| (q - cj).norm() - (q - ci).norm() - 2.0 * r;
            let inside: Vec<_> = out.iter().filter(|q| !on_edge(q)).collect();
            assert!(inside.len() >= 2, "{tolerance}: {out:?}");
            for q in inside {
                assert!(
                    gap(q).abs() < 1e-9,
                    "{tolerance}: {q} is off the curve by {}",
                    gap(q)
                );
            }
        }
    }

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
        assert!(env.polygon(1e-4, usize::MAX, &mut out));
        let needed = out.len();
        assert!(needed > 20);
        assert!(env.polygon(1e-4, needed, &mut out));
        assert!(!env.polygon(1e-4, needed / 2, &mut out));
        // The count is known before any vertex is written.
        assert!(out.len() <= needed / 2);
        // A tolerance of 1e-300 would need some 10^150 vertices: stopped at the budget.
        assert!(!env.polygon(1e-300, 1000, &mut out));
        assert!(out.len() <= 1000);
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
        for p in &env.pieces {
            assert!((p.radius - env.radius_along(&p.dir)).abs() < 1e-9);
        }
        let mut out = Vec::new();
        env.polygon(1e-4, usize::MAX, &mut out);
        for p in &out {
            let u = p - c;
            let rho = env.radius_along(&(u / u.norm()));
            assert!((u.norm() - rho).abs() < 1e-9, "{} vs {rho}", u.norm());
        }
    }

    /// Zero radii on a lattice: every cell vertex is a meeting of three bisectors, where
    /// the walk's rounding may not order the three (it then gives up and the constraints go
    /// in one by one). Either way the cell is the lattice's hexagon.
    #[test]
    fn meetings_of_three_give_the_lattice_cell() {
        let region =
            ConvexPolygon::rectangle(Point2::new(-5.0, -5.0), Point2::new(5.0, 5.0)).unwrap();
        let c = Point2::new(0.0, 0.0);
        let mut env = Envelope::default();
        env.reset(&region, c, 1e-12);
        let h = 3f64.sqrt() / 2.0;
        for (x, y) in [
            (1.0, 0.0),
            (0.5, h),
            (-0.5, h),
            (-1.0, 0.0),
            (-0.5, -h),
            (0.5, -h),
            (2.0, 0.0),
            (1.5, h),
            (0.0, 2.0 * h),
        ] {
            let q = Point2::new(x, y);
            env.stage(Constraint::guaranteed(&c, 0.0, &q, 0.0).unwrap());
        }
        env.settle();
        let mut out = Vec::new();
        env.polygon(1e-3, usize::MAX, &mut out);
        assert_eq!(out.len(), 6, "{out:?}");
        for p in &out {
            assert!(((p - c).norm() - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        }
    }

    /// An independent frame of the hyperbola $|q - c_j| - |q - c_i| = \pm 2a$ of two disks:
    /// centre, unit axis towards $c_j$, unit normal, $a$, $b$, and the sign of the branch.
    struct Frame {
        mid: Point2<f64>,
        axis: Vector2<f64>,
        normal: Vector2<f64>,
        a: f64,
        b: f64,
        side: f64,
    }

    impl Frame {
        fn new(ci: &Point2<f64>, cj: &Point2<f64>, a: f64, side: f64) -> Self {
            let d = cj - ci;
            let half = 0.5 * d.norm();
            let axis = d / d.norm();
            Self {
                mid: ci + d * 0.5,
                axis,
                normal: Vector2::new(-axis.y, axis.x),
                a,
                b: ((half - a) * (half + a)).sqrt(),
                side,
            }
        }

        fn point(&self, t: f64) -> Point2<f64> {
            self.mid
                + self.axis * (self.side * self.a * t.cosh())
                + self.normal * (self.b * t.sinh())
        }

        fn parameter(&self, q: &Point2<f64>) -> f64 {
            ((q - self.mid).dot(&self.normal) / self.b).asinh()
        }

        /// The largest distance from the arc between parameters `u` and `v` to its chord,
        /// over 16 points of the arc and its mid-parameter point (the farthest one).
        fn sagitta(&self, u: f64, v: f64) -> f64 {
            let (p, q) = (self.point(u), self.point(v));
            let e = (q - p) / (q - p).norm();
            (0..=16)
                .map(|k| u + (v - u) * k as f64 / 16.0)
                .chain([0.5 * (u + v)])
                .map(|t| cross(&e, &(self.point(t) - p)).abs())
                .fold(0.0, f64::max)
        }

        /// Chords of a reference bisection in the parameter: halve until the sagitta is
        /// within `tol`.
        fn bisection_chords(&self, u: f64, v: f64, tol: f64, depth: u32) -> usize {
            let (p, q, m) = (self.point(u), self.point(v), self.point(0.5 * (u + v)));
            let e = (q - p) / (q - p).norm();
            if depth >= 30 || cross(&e, &(m - p)).abs() <= tol {
                return 1;
            }
            let w = 0.5 * (u + v);
            self.bisection_chords(u, w, tol, depth + 1)
                + self.bisection_chords(w, v, tol, depth + 1)
        }
    }

    /// The gV (or, `dual`, dgV) constraints of the disk (`c`, `ri`) against disks
    /// `(x, y, r)`, those that exist (disks apart).
    fn constraints_about(
        c: &Point2<f64>,
        ri: f64,
        sites: &[(f64, f64, f64)],
        dual: bool,
    ) -> Vec<Constraint> {
        sites
            .iter()
            .filter_map(|&(x, y, rj)| {
                let q = Point2::new(x, y);
                if dual {
                    Constraint::dual(c, ri, &q, rj)
                } else {
                    Constraint::guaranteed(c, ri, &q, rj)
                }
            })
            .collect()
    }

    /// The radii at every breakpoint and at the end recomputed from scratch: what the kept
    /// radii of [`Envelope::splice`] must equal, bit for bit.
    fn recomputed(env: &Envelope) -> (Vec<f64>, f64, f64) {
        let mut fresh = env.clone();
        fresh.pieces.iter_mut().for_each(|p| p.radius = f64::NAN);
        fresh.end_radius = f64::NAN;
        fresh.fill_radii();
        let radius = fresh.pieces.iter().map(|p| p.radius).collect();
        (radius, fresh.end_radius, fresh.max_radius)
    }

    /// [`ArcPlan::push_points`] as written before its points were computed two lanes at a
    /// time: the scalar table and the scalar sum per coordinate.
    fn push_points_scalar(
        plan: &ArcPlan,
        branch: &super::super::constraint::Branch,
        out: &mut Vec<Point2<f64>>,
    ) {
        let Some((n, step, len)) = plan.short_or_steps(branch, out) else {
            return;
        };
        let mut ch = [1.0; BLOCK + 1];
        let mut sh = [0.0; BLOCK + 1];
        (ch[1], sh[1]) = cosh_sinh(step);
        let mut filled = 1;
        while filled < len {
            let (cf, sf) = (ch[filled], sh[filled]);
            let upto = (2 * filled).min(len);
            for j in filled + 1..=upto {
                let (ci, si) = (ch[j - filled], sh[j - filled]);
                ch[j] = ci * cf + si * sf;
                sh[j] = si * cf + ci * sf;
            }
            filled = upto;
        }
        let mid = branch.center();
        let mut k = 0;
        while k + 1 < n {
            let (ca, sa) = if k == 0 {
                (plan.c0, plan.s0)
            } else {
                let (cu, su) = cosh_sinh(k as f64 * step);
                (plan.c0 * cu + plan.s0 * su, plan.s0 * cu + plan.c0 * su)
            };
            let (x, y) = branch.frame(ca, sa);
            let count = BLOCK.min(n - 1 - k);
            for j in 1..=count {
                out.push(mid + x * ch[j] + y * sh[j]);
            }
            k += count;
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

        /// After every insertion the pieces equal those of the reference splice, the radii
        /// that [`Envelope::splice`] kept (and the end's) equal those recomputed from
        /// scratch, bit for bit, and the breakpoints match the brute-force minimum.
        #[test]
        fn spliced_pieces_equal_the_reference_and_kept_radii_are_exact(
            (cx, cy) in (0.0..4.0f64, 0.0..4.0f64),
            sites in proptest::collection::vec((-1.0..5.0f64, -1.0..5.0f64, 0.0..0.3f64), 1..16),
            ri in 0.0..0.2f64,
            dual in proptest::bool::ANY,
            corner in proptest::bool::ANY,
        ) {
            let region =
                ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0)).unwrap();
            // Also from a corner and an edge, where the envelope is open.
            let c = if corner { Point2::new(cx, 0.0) } else { Point2::new(cx, cy) };
            let mut env = Envelope::default();
            env.reset(&region, c, 1e-12);
            let mut reference = env.clone();
            for constraint in constraints_about(&c, ri, &sites, dual) {
                env.insert(constraint);
                reference.insert_reference(constraint);
                // The same pieces as the reference splice's, bit for bit.
                let bits = |e: &Envelope| {
                    let pieces = e.pieces.iter().map(|p| {
                        let t = |x: f64| x.to_bits();
                        (t(p.theta), t(p.dir.x), t(p.dir.y), p.owner, t(p.radius))
                    });
                    let end = [e.end, e.end_dir.x, e.end_dir.y, e.end_radius, e.max_radius];
                    (pieces.collect::<Vec<_>>(), end.map(f64::to_bits))
                };
                proptest::prop_assert_eq!(bits(&env), bits(&reference));
                let (radius, end_radius, max_radius) = recomputed(&env);
                proptest::prop_assert_eq!(
                    radius.iter().map(|r| r.to_bits()).collect::<Vec<_>>(),
                    env.pieces.iter().map(|p| p.radius.to_bits()).collect::<Vec<_>>()
                );
                proptest::prop_assert_eq!(end_radius.to_bits(), env.end_radius.to_bits());
                proptest::prop_assert_eq!(max_radius.to_bits(), env.max_radius.to_bits());
                for (k, p) in env.pieces.iter().enumerate() {
                    let r = env.radius_along(&p.dir);
                    proptest::prop_assert!((p.radius - r).abs() <= 1e-9 * (1.0 + r));
                    // The ordering values are those of the directions, and increase.
                    let t = turn_of(&p.dir);
                    let off = (p.theta - t).rem_euclid(TURN);
                    proptest::prop_assert!(off.min(TURN - off) <= 1e-12, "{} vs {t}", p.theta);
                    let next = env.pieces.get(k + 1).map_or(env.end, |q| q.theta);
                    proptest::prop_assert!(next > p.theta);
                }
            }
        }

        /// One walk over staged constraints gives the envelope that inserting them one by
        /// one gives: every breakpoint on the brute-force minimum, every piece's owner the
        /// lowest constraint inside it, the same polygon. Centres inside the region walk;
        /// on an edge (an open envelope) the staged constraints go in one by one.
        #[test]
        fn a_walk_gives_the_envelope_of_its_constraints(
            (cx, cy) in (0.0..4.0f64, 0.0..4.0f64),
            sites in proptest::collection::vec((-1.0..5.0f64, -1.0..5.0f64, 0.0..0.3f64), 1..24),
            ri in 0.0..0.2f64,
            dual in proptest::bool::ANY,
            edge in proptest::bool::ANY,
        ) {
            let region =
                ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 4.0)).unwrap();
            let c = if edge { Point2::new(cx, 0.0) } else { Point2::new(cx, cy) };
            let mut walked = Envelope::default();
            walked.reset(&region, c, 1e-12);
            let mut inserted = walked.clone();
            for constraint in constraints_about(&c, ri, &sites, dual) {
                walked.stage(constraint);
                inserted.insert(constraint);
            }
            // Random inputs meet no ties: a closed envelope is walked.
            let by_walk = walked.settle();
            proptest::prop_assert!(by_walk || edge);
            let scale = 1.0 + walked.max_radius();
            proptest::prop_assert!((walked.max_radius() - inserted.max_radius()).abs() <= 1e-9 * scale);
            let m = walked.pieces.len();
            for (k, p) in walked.pieces.iter().enumerate() {
                let r = walked.radius_along(&p.dir);
                proptest::prop_assert!((p.radius - r).abs() <= 1e-9 * scale, "breakpoint {k}: {} vs {r}", p.radius);
                let next = walked.pieces.get(k + 1).map_or(walked.end, |q| q.theta);
                proptest::prop_assert!(next >= p.theta);
                // The owner is the envelope inside its piece.
                let end_dir = walked.pieces.get(k + 1).map_or(walked.end_dir, |q| q.dir);
                if next - p.theta > 1e-6 && m > 1 {
                    let mid = if next - p.theta < NARROW {
                        let s = p.dir + end_dir;
                        s / s.norm()
                    } else {
                        direction_at(0.5 * (p.theta + next))
                    };
                    let own = walked.constraints[p.owner].rho(&mid);
                    let low = walked.radius_along(&mid);
                    proptest::prop_assert!(own <= low + 1e-9 * scale, "piece {k}: {own} above {low}");
                }
            }
            let (mut a, mut b) = (Vec::new(), Vec::new());
            walked.polygon(1e-3, usize::MAX, &mut a);
            inserted.polygon(1e-3, usize::MAX, &mut b);
            let area = |v: &[Point2<f64>]| {
                0.5 * (0..v.len()).map(|k| cross(&v[k].coords, &v[(k + 1) % v.len()].coords)).sum::<f64>()
            };
            proptest::prop_assert!((area(&a) - area(&b)).abs() <= 1e-9 * scale * scale);
        }

        /// A few dgV (or gV) neighbours far inside a large region: without the region's edges
        /// the walk may leave directions with no bound at all, inside pieces whose ends are
        /// finite; such a walk must not stand for the envelope (which the edges bound).
        #[test]
        fn a_walk_without_the_edges_stands_only_when_bounded(
            neighbours in proptest::collection::vec((0.0..std::f64::consts::TAU, 0.5..2.0f64, 0.0..0.45f64), 1..5),
            ri in 0.0..0.45f64,
            dual in proptest::bool::ANY,
        ) {
            let region =
                ConvexPolygon::rectangle(Point2::new(-50.0, -50.0), Point2::new(50.0, 50.0)).unwrap();
            let c = Point2::new(0.3, -0.2);
            let sites: Vec<(f64, f64, f64)> = neighbours
                .iter()
                .map(|&(a, d, r)| (c.x + d * a.cos(), c.y + d * a.sin(), r))
                .collect();
            let mut walked = Envelope::default();
            walked.reset(&region, c, 1e-12);
            for constraint in constraints_about(&c, ri, &sites, dual) {
                walked.stage(constraint);
            }
            walked.settle();
            let scale = 1.0 + walked.max_radius();
            for j in 0..720 {
                let w = direction_at(j as f64 / 180.0);
                let low = walked.radius_along(&w);
                // The piece that holds `w`.
                let t = turn_of(&w);
                let holds = |k: usize| {
                    let start = walked.pieces[k].theta;
                    (t - start).rem_euclid(TURN) <= walked.piece_end_angle(k) - start
                };
                let Some(k) = (0..walked.pieces.len()).find(|&k| holds(k)) else { continue };
                let own = walked.constraints[walked.pieces[k].owner].rho(&w);
                proptest::prop_assert!(own <= low * (1.0 + 1e-9) + 1e-9 * scale, "direction {j}: piece {k} gives {own}, the envelope {low}");
            }
        }

        /// The two-lane points are the scalar ones, bit for bit.
        #[test]
        fn paired_points_equal_scalar_ones(
            (xi, yi, xj, yj) in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64),
            (ri, rj) in (0.0..0.5f64, 0.001..0.5f64),
            dual in proptest::bool::ANY,
            (t0, t1) in (-4.0..4.0f64, -4.0..4.0f64),
            log_tol in -8.0..-2.0f64,
        ) {
            let (ci, cj) = (Point2::new(xi, yi), Point2::new(xj, yj));
            proptest::prop_assume!((cj - ci).norm() > ri + rj + 1e-3);
            let constraint = if dual {
                Constraint::dual(&ci, ri, &cj, rj)
            } else {
                Constraint::guaranteed(&ci, ri, &cj, rj)
            };
            let branch = *constraint.unwrap().branch().unwrap();
            let (p0, p1) = (branch.point(t0), branch.point(t1));
            let mut plans = Vec::new();
            ArcPlan::plan_piece(&branch, &p0, &p1, 10f64.powf(log_tol), 0, &mut plans);
            for plan in &plans {
                let (mut paired, mut scalar) = (Vec::new(), Vec::new());
                plan.push_points(&branch, &mut paired);
                push_points_scalar(plan, &branch, &mut scalar);
                let bits = |v: &[Point2<f64>]| {
                    v.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>()
                };
                proptest::prop_assert_eq!(bits(&paired), bits(&scalar));
            }
        }

        /// The sampler against an independent frame of the hyperbola: the vertices on it, every
        /// chord's sagitta within the tolerance, and the count near the fewest possible.
        #[test]
        fn sampled_arcs_meet_the_tolerance_with_few_chords(
            (xi, yi, xj, yj) in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64),
            (ri, rj) in (0.0..0.5f64, 0.001..0.5f64),
            dual in proptest::bool::ANY,
            (t0, t1) in (-4.0..4.0f64, -4.0..4.0f64),
            log_tol in -8.0..-2.0f64,
        ) {
            let (ci, cj) = (Point2::new(xi, yi), Point2::new(xj, yj));
            let d = (cj - ci).norm();
            proptest::prop_assume!(d > ri + rj + 1e-3 && (t1 - t0).abs() > 1e-9);
            let (constraint, side) = if dual {
                (Constraint::dual(&ci, ri, &cj, rj), 1.0)
            } else {
                (Constraint::guaranteed(&ci, ri, &cj, rj), -1.0)
            };
            let constraint = constraint.unwrap();
            let branch = constraint.branch().unwrap();
            let frame = Frame::new(&ci, &cj, 0.5 * (ri + rj), side);
            let tol = 10f64.powf(log_tol);
            let (p0, p1) = (frame.point(t0), frame.point(t1));
            let (points, segments) = ArcPlan::sample(branch, &p0, &p1, tol);
            let scale = 1.0 + (p0 - ci).norm().max((p1 - ci).norm());
            let mut params = Vec::new();
            for q in &points {
                // On the hyperbola, to rounding.
                let residual = (q - cj).norm() - (q - ci).norm() + side * (ri + rj);
                proptest::prop_assert!(residual.abs() <= 1e-12 * scale, "off the curve by {residual:e}");
                params.push(frame.parameter(q));
            }
            // In order along the arc, and every chord within the tolerance.
            for w in params.windows(2) {
                proptest::prop_assert!((w[1] - w[0]) * (t1 - t0) > 0.0);
                let sagitta = frame.sagitta(w[0], w[1]);
                proptest::prop_assert!(sagitta <= tol * (1.0 + 1e-9) + 1e-13 * scale, "sagitta {sagitta:e} > {tol:e}");
            }
            // Near the fewest: no more than 1.5 times a bisection's chords (plus one per cut
            // between segments), and never fewer than the lower bound: no chord of the arc
            // can be wider than the widest allowed where the curve is flattest.
            let chords = points.len() - 1;
            let bisection = frame.bisection_chords(t0, t1, tol, 0);
            proptest::prop_assert!(
                chords as f64 <= 1.5 * bisection as f64 + segments as f64,
                "{chords} chords, bisection {bisection}"
            );
            let (a, b) = (frame.a, frame.b);
            let s_max = t0.abs().max(t1.abs()).sinh();
            let d_max = (b * b + (a * a + b * b) * s_max * s_max).sqrt();
            let h_max = (1.0 + tol * d_max / (a * b)).acosh();
            proptest::prop_assert!(chords as f64 >= ((t1 - t0).abs() / (2.0 * h_max)).floor());
        }
    }
}

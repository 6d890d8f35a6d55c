//! Bounded Voronoi cells from a Delaunay triangulation (`delaunator`) and half-plane clipping.
//!
//! A site's Voronoi cell is bounded only by the bisectors of its Delaunay neighbours. An
//! interior site whose Voronoi vertices (the circumcentres of its triangles) all lie in the
//! region has that polygon as its cell; every other cell is the region clipped by its
//! neighbours' bisectors. Both are exact for point sites and faster than the general
//! envelope, which V shares with gV and dgV.
//!
//! `delaunator` orients exactly but tests circles in plain floating point. Nearly cocircular or
//! nearly collinear sites (a tilted lattice, robots projected onto a slanted edge) can leave it
//! with edges that are not Delaunay, and nearly coincident sites (closer than about 1e-8 of the
//! region) with flipped triangles too. So the triangulation is checked with `robust`'s exact
//! predicates wherever floating point is not clear-cut: every triangle clockwise and the hull
//! convex (a valid triangulation), every site in a triangle; edges that are not locally
//! Delaunay are flipped until all are, which makes it the Delaunay triangulation. Anything
//! else makes the caller fall back on [`clip_nearest_first`], which needs no triangulation.
//!
//! Four far corners (see [`far_corners`]) are triangulated with the sites. They take no point
//! of the region from any site, so the cells are the same; but the hull is theirs, so it
//! never changes as the sites move, and collinear or too few sites triangulate too. That is
//! what lets the next call keep this call's triangulation (see [`voronoi_into`]): a team
//! whose robots moved a little needs a few flips, not a new triangulation, and nothing is
//! allocated.

use delaunator::{EMPTY, Triangulation, next_halfedge, prev_halfedge};
use nalgebra::{Point2, Vector2};
use robust::{Coord, incircle, orient2d};
use rstar::RTree;
use rstar::primitives::GeomWithData;

use super::cell::{Cell, CellKind};
use super::polygon::{ConvexPolygon, cross};

/// Voronoi vertices closer than this (relative to the region's scale) are one vertex computed
/// twice, from two triangles of cocircular sites.
const MERGE_REL: f64 = 1e-13;

/// A triangle whose cross product is below this fraction of its two sides' product (the sine
/// of its largest angle) is too flat for a floating-point circumcentre; its orientation is
/// decided exactly and its sites are clipped.
const FLAT_SIN: f64 = 1e-8;

/// A vertex this far outside a circumcircle (relative to the squared radius) is outside
/// whatever the rounding of the centre; nearer ones are decided by the exact in-circle test.
const CLEAR_REL: f64 = 1e-6;

/// A triangle's circumcircle.
#[derive(Debug, Clone, Copy)]
struct Circle {
    centre: Point2<f64>,
    /// The squared radius; NaN for a triangle too flat to have a trustworthy centre.
    radius2: f64,
    /// Whether the centre lies in the region (never for a too flat triangle).
    inside: bool,
}

/// Reusable buffers for [`voronoi_into`] and [`clip_nearest_first`].
#[derive(Debug, Default)]
pub(crate) struct ClipBuffers {
    other: Vec<Point2<f64>>,
    neighbours: Vec<usize>,
    /// The sites and the four far corners (see [`far_corners`]).
    sites: Vec<Point2<f64>>,
    /// The same in `delaunator`'s point type.
    points: Vec<delaunator::Point>,
    /// Per site, one halfedge ending there: a hull halfedge if there is one, so that the walk
    /// from it meets every triangle of the site before leaving through the hull.
    inedges: Vec<usize>,
    /// Circumcircle of each triangle, by triangle index.
    circles: Vec<Circle>,
    /// Edges still to check while flipping.
    stack: Vec<usize>,
    /// The last certified triangulation and its number of sites: sites that moved a little
    /// since (a team's next step) keep a valid triangulation, which the certification's
    /// flips make Delaunay again, with no new triangulation and no allocation.
    last: Option<(usize, Triangulation)>,
    /// The last call's `sites` (with its corners), and positions on the way from them.
    previous: Vec<Point2<f64>>,
    between: Vec<Point2<f64>>,
    /// Calls that made a new triangulation (tests check that moves repair the last one).
    #[cfg(test)]
    fresh: usize,
}

/// Writes the Voronoi cell of every site (kind [`CellKind::Voronoi`], kernel the site) into
/// `cells`, resized to the sites, in input order, reusing the cells' vertex storage.
///
/// The last call's triangulation is tried first when it had as many sites: the certification
/// below decides exactly whether it is still a valid triangulation of the new positions, and
/// its flips then make it the Delaunay one. Only if it is not (a triangle turned over, the
/// hull changed) is a new one made. The cells depend on the Delaunay triangulation alone
/// (each triangle's centre is computed from its sites in a fixed rotation, each walk starts at
/// the first neighbour in (x, y) order), so they come out bit-identical either way; only where
/// cocircular sites admit two Delaunay triangulations may the choice differ, and then the
/// cells agree to rounding.
///
/// Returns `false`, with `cells` untouched, when the triangulation cannot be used: a site in
/// no triangle (`delaunator` drops repeated and nearly repeated sites), or an invalid
/// triangulation (see above). (Collinear or too few sites triangulate with the corners.)
pub(crate) fn voronoi_into(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    buffers: &mut ClipBuffers,
    cells: &mut Vec<Cell>,
) -> bool {
    let merge_eps2 = region.tolerance(MERGE_REL).powi(2);
    let n = sites.len();
    std::mem::swap(&mut buffers.sites, &mut buffers.previous);
    let mut all = std::mem::take(&mut buffers.sites);
    all.clear();
    all.reserve(n + 4);
    all.extend_from_slice(sites);
    all.extend(far_corners(region));
    let mut last = buffers.last.take().filter(|(m, _)| *m == n);
    if let Some((_, t)) = &mut last
        && !repair(region, &all, t, merge_eps2, buffers)
    {
        last = None;
    }
    let t = last.map(|(_, t)| t).or_else(|| {
        #[cfg(test)]
        {
            buffers.fresh += 1;
        }
        buffers.points.clear();
        buffers
            .points
            .extend(all.iter().map(|p| delaunator::Point { x: p.x, y: p.y }));
        let mut fresh = delaunator::triangulate(&buffers.points);
        certify(region, &all, &mut fresh, merge_eps2, buffers).then_some(fresh)
    });
    // Room for the shorter moves of a later repair, so that taking them allocates nothing.
    buffers.between.clear();
    buffers.between.reserve(all.len());
    buffers.sites = all;
    let Some(t) = t else {
        return false;
    };
    resize_cells(cells, n);
    for (i, (site, cell)) in sites.iter().zip(cells.iter_mut()).enumerate() {
        let vertices = cell.reset(CellKind::Voronoi, *site);
        if !walk(&t, buffers, i, n, merge_eps2, vertices) {
            clip_to_bisectors(region, sites, i, buffers, vertices);
        }
    }
    buffers.last = Some((n, t));
    true
}

/// Makes `t`, the Delaunay triangulation of `buffers.previous`, that of `sites` (as many),
/// as [`certify`] does; returns `false` if it cannot.
///
/// Where a triangle would turn over on the direct way, the sites go there in shorter moves,
/// each made Delaunay by flips before the next: the certification decides each exactly, so a
/// move only has to keep the triangles turning the same way, which flips on the way let much
/// longer moves do than one jump. The step grows after a move that worked and shrinks by four
/// after one that did not. The tries are bounded (three failures, one flip per site in all),
/// so that sites that jumped (an unrelated set) cost little before a new triangulation.
fn repair(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &mut Triangulation,
    merge_eps2: f64,
    buffers: &mut ClipBuffers,
) -> bool {
    if circumcircles(region, sites, t, &mut buffers.circles) {
        let mut flips = t.triangles.len();
        return certify_circled(region, sites, t, merge_eps2, buffers, &mut flips);
    }
    if buffers.previous.len() != sites.len() {
        return false;
    }
    let mut flips = sites.len();
    let mut between = std::mem::take(&mut buffers.between);
    let (mut done, mut step, mut failures) = (0.0_f64, 0.25_f64, 0);
    let repaired = loop {
        let s = (done + step).min(1.0);
        let at = if s >= 1.0 {
            sites
        } else {
            between.clear();
            between.extend(
                buffers
                    .previous
                    .iter()
                    .zip(sites)
                    .map(|(p, q)| p + (q - p) * s),
            );
            &between
        };
        if circumcircles(region, at, t, &mut buffers.circles) {
            if s >= 1.0 {
                break certify_circled(region, sites, t, merge_eps2, buffers, &mut flips);
            }
            if !make_delaunay(region, at, t, merge_eps2, buffers, &mut flips) {
                break false;
            }
            (done, step) = (s, 2.0 * step);
        } else {
            failures += 1;
            if failures > 3 {
                break false;
            }
            step *= 0.25;
        }
    };
    buffers.between = between;
    repaired
}

/// Four points far round the region, triangulated with the sites so that the hull is theirs
/// and never changes as the sites move: the corners of the region's bounding box grown by
/// twice its diagonal D on every side. Every point of the region is then farther than D
/// from each corner, and nearer than D to every site, so the corners take no point of the
/// region from any site: the sites' Delaunay neighbours among themselves still bound their
/// cells in the region exactly, and the corners' bisectors, which miss the region, are left
/// out.
fn far_corners(region: &ConvexPolygon) -> [Point2<f64>; 4] {
    let (lo, hi) = region.bounding_box();
    let grow = 2.0 * (hi - lo).norm();
    let (lo, hi) = (lo.coords.add_scalar(-grow), hi.coords.add_scalar(grow));
    [(lo.x, lo.y), (hi.x, lo.y), (hi.x, hi.y), (lo.x, hi.y)].map(|(x, y)| Point2::new(x, y))
}

/// Makes `t` the Delaunay triangulation of `sites`, with `buffers`' circles and in-edges
/// filled for it; `false` if it is not a valid triangulation of them (see the module).
fn certify(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &mut Triangulation,
    merge_eps2: f64,
    buffers: &mut ClipBuffers,
) -> bool {
    let mut flips = t.triangles.len();
    !t.is_empty()
        && circumcircles(region, sites, t, &mut buffers.circles)
        && certify_circled(region, sites, t, merge_eps2, buffers, &mut flips)
}

/// [`certify`] once `buffers.circles` holds `t`'s circles for `sites`, with at most `flips`
/// flips (counted down).
fn certify_circled(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &mut Triangulation,
    merge_eps2: f64,
    buffers: &mut ClipBuffers,
    flips: &mut usize,
) -> bool {
    hull_is_convex(sites, &t.hull)
        && make_delaunay(region, sites, t, merge_eps2, buffers, flips)
        && find_inedges(t, sites, &mut buffers.inedges)
}

/// Resizes `cells` to `n`, new cells with room for a typical Voronoi cell (six vertices on
/// average), so that filling one takes a single allocation.
fn resize_cells(cells: &mut Vec<Cell>, n: usize) {
    cells.resize_with(n, || {
        Cell::from_star_polygon(CellKind::Voronoi, Point2::origin(), Vec::with_capacity(8))
    });
}

/// Fills `inedges`; returns `false` if some site is in no triangle.
///
/// A hull site's in-edge is its hull halfedge; an interior site's the halfedge from its
/// first neighbour in (x, y) order, so that the walk's start, and with it the cell's first
/// vertex, depends neither on the triangulation's layout nor on the sites' order.
fn find_inedges(t: &Triangulation, sites: &[Point2<f64>], inedges: &mut Vec<usize>) -> bool {
    inedges.clear();
    inedges.resize(sites.len(), EMPTY);
    for e in 0..t.triangles.len() {
        let p = t.triangles[next_halfedge(e)];
        let current = inedges[p];
        let better = current == EMPTY
            || t.halfedges[e] == EMPTY
            || (t.halfedges[current] != EMPTY
                && before(sites[t.triangles[e]], sites[t.triangles[current]]));
        if better {
            inedges[p] = e;
        }
    }
    !inedges.contains(&EMPTY)
}

/// Fills `circles`; returns `false` if a triangle is not clockwise (`delaunator`'s
/// orientation).
fn circumcircles(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &Triangulation,
    circles: &mut Vec<Circle>,
) -> bool {
    circles.clear();
    for v in t.triangles.chunks_exact(3) {
        let Some(circle) = circle_of(region, sites, v) else {
            return false;
        };
        circles.push(circle);
    }
    true
}

/// The circumcircle of triangle `v` (three site indices), or `None` if it is not clockwise
/// or two of its sites are coincident by the crate's rule (`partition::coincident_eps`).
/// The closest pair of sites is an edge of every Delaunay triangulation, so a certified
/// triangulation without such an edge has no coincident sites at all; with one, the caller
/// falls back to the sorted check, which names the pair.
///
/// The sites are taken from the first in (x, y) order, whatever the triangle's rotation in
/// the layout or the sites' order in the input, so that a triangle's centre is the same bits
/// in every triangulation that has it.
fn circle_of(region: &ConvexPolygon, sites: &[Point2<f64>], v: &[usize]) -> Option<Circle> {
    let [p, q, r] = [sites[v[0]], sites[v[1]], sites[v[2]]];
    let [a, b, c] = if before(p, q) && before(p, r) {
        [p, q, r]
    } else if before(q, r) {
        [q, r, p]
    } else {
        [r, p, q]
    };
    let coincident = super::partition::coincident_eps(region);
    // A margin over the sorted check's own rounding: the fallback decides near the threshold.
    match circumcentre(a, b, c, coincident * coincident * (1.0 + 1e-6)) {
        Turn::Clockwise(centre) => Some(Circle {
            centre,
            radius2: (centre - a).norm_squared(),
            inside: region.contains(&centre),
        }),
        Turn::Flat if orient2d(coord(a), coord(b), coord(c)) < 0.0 => Some(Circle {
            centre: a,
            radius2: f64::NAN,
            inside: false,
        }),
        _ => None,
    }
}

/// Whether `p` comes before `q` in (x, y) order.
#[inline]
fn before(p: Point2<f64>, q: Point2<f64>) -> bool {
    p.x < q.x || (p.x == q.x && p.y < q.y)
}

fn coord(p: Point2<f64>) -> Coord<f64> {
    Coord { x: p.x, y: p.y }
}

/// How a triangle turns in floating point.
enum Turn {
    /// Clockwise, with this circumcentre.
    Clockwise(Point2<f64>),
    /// Too flat to tell, or to place the centre.
    Flat,
    /// Counter-clockwise.
    CounterClockwise,
    /// Two of the points are one by the coincidence rule.
    Coincident,
}

/// The centre of the circle through `a`, `b`, `c` if they turn clockwise clearly. Taken
/// relative to the vertex opposite the longest side, so that the cross product of the two
/// shorter sides does not cancel, even when two of the points nearly coincide.
///
/// Two points at most `coincident2` apart (squared) make it [`Turn::Coincident`].
fn circumcentre(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, coincident2: f64) -> Turn {
    let (ab, bc, ca) = (
        (b - a).norm_squared(),
        (c - b).norm_squared(),
        (a - c).norm_squared(),
    );
    let (o, p, q, dd, ee) = if bc >= ab && bc >= ca {
        (a, b, c, ab, ca)
    } else if ca >= ab {
        (b, c, a, bc, ab)
    } else {
        (c, a, b, ca, bc)
    };
    if dd.min(ee) <= coincident2 {
        return Turn::Coincident;
    }
    let (d, e) = (p - o, q - o);
    let turn = cross(&d, &e);
    // |turn| = |d||e| sin θ, θ the largest angle.
    if turn.is_nan() || turn * turn <= FLAT_SIN * FLAT_SIN * dd * ee {
        return Turn::Flat;
    }
    if turn > 0.0 {
        return Turn::CounterClockwise;
    }
    // Relative to `o`, the centre is w turned clockwise over 2 d×e, w = |d|² e − |e|² d.
    let w = e * dd - d * ee;
    let centre = o + Vector2::new(w.y, -w.x) / (2.0 * turn);
    if centre.x.is_finite() && centre.y.is_finite() {
        Turn::Clockwise(centre)
    } else {
        Turn::Flat
    }
}

/// Whether the hull (clockwise) never turns left, exactly: collinear hull sites are fine.
fn hull_is_convex(sites: &[Point2<f64>], hull: &[usize]) -> bool {
    let n = hull.len();
    (0..n).all(|k| {
        let [u, v, w] = [0, 1, 2].map(|d| coord(sites[hull[(k + d) % n]]));
        orient2d(u, v, w) <= 0.0
    })
}

/// Makes every interior edge locally Delaunay, which for a valid triangulation makes it the
/// Delaunay triangulation: `delaunator`'s in-circle test is floating point, and can leave an
/// edge of nearly cocircular or nearly collinear sites the wrong way round. Such an edge is
/// flipped (Lawson's algorithm), and the sides of its quadrilateral checked again. Returns
/// `false` if a flip would not give two clockwise triangles, or flips do not settle within
/// `flips_left` (counted down).
fn make_delaunay(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &mut Triangulation,
    merge_eps2: f64,
    buffers: &mut ClipBuffers,
    flips_left: &mut usize,
) -> bool {
    let stack = &mut buffers.stack;
    for e in 0..t.triangles.len() {
        stack.clear();
        stack.push(e);
        while let Some(a) = stack.pop() {
            if locally_delaunay(sites, t, &buffers.circles, a, merge_eps2) {
                continue;
            }
            let b = t.halfedges[a];
            if *flips_left == 0 || !flip(region, sites, t, &mut buffers.circles, a) {
                return false;
            }
            *flips_left -= 1;
            // The quadrilateral's four sides may now fail.
            stack.extend([a, next_halfedge(a), b, next_halfedge(b)]);
        }
    }
    true
}

/// Whether halfedge `a`'s edge is locally Delaunay: the far vertex across it is not strictly
/// inside its triangle's circumcircle. Exact where floating point is not clear-cut; a
/// violation passes when the two triangles' centres are one Voronoi vertex (within
/// `merge_eps2`, squared), as for cocircular sites whose exact test is rounding of their
/// coordinates: either diagonal then gives the same cells.
fn locally_delaunay(
    sites: &[Point2<f64>],
    t: &Triangulation,
    circles: &[Circle],
    a: usize,
    merge_eps2: f64,
) -> bool {
    let b = t.halfedges[a];
    if b == EMPTY {
        return true;
    }
    let (circle, across) = (circles[a / 3], circles[b / 3]);
    let far = sites[t.triangles[prev_halfedge(b)]];
    let slack = (far - circle.centre).norm_squared() - circle.radius2;
    if slack >= CLEAR_REL * circle.radius2 {
        return true;
    }
    // The triangle is clockwise; `incircle` wants it counter-clockwise.
    let v = &t.triangles[a - a % 3..][..3];
    let [p, q, r] = [v[0], v[2], v[1]].map(|k| coord(sites[k]));
    incircle(p, q, r, coord(far)) <= 0.0
        || (circle.radius2.is_finite()
            && across.radius2.is_finite()
            && near(circle.centre, across.centre, merge_eps2))
}

/// Flips the edge of halfedge `a` to the other diagonal of its quadrilateral, keeping
/// `delaunator`'s layout: afterwards `prev(a)` is the new diagonal. Returns `false`, changing
/// nothing, if the quadrilateral is not convex (exactly).
fn flip(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    t: &mut Triangulation,
    circles: &mut [Circle],
    a: usize,
) -> bool {
    // Triangle a/3 is (start, end, left) along a, next(a), prev(a); b/3 is (end, start, right).
    let b = t.halfedges[a];
    let (an, ap, bp) = (next_halfedge(a), prev_halfedge(a), prev_halfedge(b));
    let (start, end, left, right) = (
        t.triangles[a],
        t.triangles[an],
        t.triangles[ap],
        t.triangles[bp],
    );
    let (first, second) = ([right, end, left], [left, start, right]);
    let clockwise =
        |v: [usize; 3]| orient2d(coord(sites[v[0]]), coord(sites[v[1]]), coord(sites[v[2]])) < 0.0;
    if !clockwise(first) || !clockwise(second) {
        return false;
    }
    let (Some(c1), Some(c2)) = (
        circle_of(region, sites, &first),
        circle_of(region, sites, &second),
    ) else {
        return false;
    };
    // a: right → end, next(a): end → left, prev(a): left → right (the new diagonal);
    // b: left → start, next(b): start → right, prev(b): right → left.
    t.triangles[a] = right;
    t.triangles[b] = left;
    let (outer_bp, outer_ap) = (t.halfedges[bp], t.halfedges[ap]);
    link(t, a, outer_bp);
    link(t, b, outer_ap);
    link(t, ap, bp);
    circles[a / 3] = c1;
    circles[b / 3] = c2;
    true
}

/// Makes halfedges `a` and `b` (possibly none) twins.
fn link(t: &mut Triangulation, a: usize, b: usize) {
    t.halfedges[a] = b;
    if b != EMPTY {
        t.halfedges[b] = a;
    }
}

/// Walks once around site `i`, collecting its Delaunay neighbours into `buffers.neighbours`
/// and, while they are all in the region, its triangles' circumcentres into `cell`.
///
/// Returns `true` when `cell` is then the site's whole Voronoi cell, counter-clockwise: the
/// site is interior (the walk came back to its start) and every circumcentre is in the region.
fn walk(
    t: &Triangulation,
    buffers: &mut ClipBuffers,
    i: usize,
    n: usize,
    merge_eps2: f64,
    cell: &mut Vec<Point2<f64>>,
) -> bool {
    buffers.neighbours.clear();
    let start = buffers.inedges[i];
    let mut e = start;
    let mut inside = true;
    loop {
        // `e` ends at site i; the next halfedge of its triangle leaves it, and that one's
        // twin ends at site i again, one triangle further counter-clockwise. Points from `n`
        // on are the far corners: not neighbours.
        if t.triangles[e] < n {
            buffers.neighbours.push(t.triangles[e]);
        }
        if inside {
            let circle = buffers.circles[e / 3];
            if circle.inside {
                push_merged(cell, circle.centre, merge_eps2);
            } else {
                inside = false;
            }
        }
        let out = next_halfedge(e);
        e = t.halfedges[out];
        if e == EMPTY {
            // Hull site: the outgoing hull edge's end is the last neighbour.
            let last = t.triangles[next_halfedge(out)];
            if last < n {
                buffers.neighbours.push(last);
            }
            return false;
        }
        if e == start {
            break;
        }
    }
    if cell.len() > 1 && near(cell[0], cell[cell.len() - 1], merge_eps2) {
        cell.pop();
    }
    inside && cell.len() >= 3
}

fn near(a: Point2<f64>, b: Point2<f64>, eps2: f64) -> bool {
    (a - b).norm_squared() <= eps2
}

/// Appends `c` unless it repeats the last vertex (cocircular sites share a circumcentre).
fn push_merged(cell: &mut Vec<Point2<f64>>, c: Point2<f64>, eps2: f64) {
    if cell.last().is_none_or(|&last| !near(last, c, eps2)) {
        cell.push(c);
    }
}

/// Every site's cell as the region clipped by the bisectors of the other sites, nearest first
/// from `tree` (the sites with their indices), as [`clip_site_nearest_first`]. Written into
/// `cells`, resized to the sites, reusing their storage.
pub(crate) fn clip_nearest_first(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    tree: &RTree<GeomWithData<[f64; 2], usize>>,
    buffers: &mut ClipBuffers,
    cells: &mut Vec<Cell>,
) {
    resize_cells(cells, sites.len());
    for (i, (&ci, cell)) in sites.iter().zip(cells.iter_mut()).enumerate() {
        let nearest = tree
            .nearest_neighbor_iter_with_distance_2([ci.x, ci.y])
            .map(|(site, d2)| (site.data, d2));
        let vertices = cell.reset(CellKind::Voronoi, ci);
        clip_site_nearest_first(region, sites, i, nearest, buffers, vertices);
    }
}

/// Site `i`'s cell as the region clipped by the bisectors of the sites in `nearest`
/// (index, squared distance from site `i`; nearest first), stopping once a site is too far to
/// cut the cell: exact, and robust to nearly coincident sites, for any distinct sites.
pub(crate) fn clip_site_nearest_first(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    i: usize,
    nearest: impl Iterator<Item = (usize, f64)>,
    buffers: &mut ClipBuffers,
    vertices: &mut Vec<Point2<f64>>,
) {
    let ci = sites[i];
    vertices.clear();
    vertices.extend_from_slice(region.vertices());
    for (j, d2) in nearest {
        if j == i {
            continue;
        }
        // The bisector is d/2 from the site, the cell within its farthest vertex: a site
        // beyond twice that cannot cut it (a margin over rounding keeps it exact).
        let reach2 = vertices
            .iter()
            .map(|v| (v - ci).norm_squared())
            .fold(0.0, f64::max);
        if d2 > 4.0 * reach2 * (1.0 + 1e-9) {
            break;
        }
        clip_by_bisector(sites, i, j, &mut buffers.other, vertices);
        if vertices.is_empty() {
            break;
        }
    }
}

/// The region clipped by the bisector half-planes of site `i` and `buffers.neighbours`.
fn clip_to_bisectors(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    i: usize,
    buffers: &mut ClipBuffers,
    cell: &mut Vec<Point2<f64>>,
) {
    cell.clear();
    cell.extend_from_slice(region.vertices());
    for &j in &buffers.neighbours {
        clip_by_bisector(sites, i, j, &mut buffers.other, cell);
        if cell.is_empty() {
            return;
        }
    }
}

/// Keeps the part of `cell` on site `i`'s side of its bisector with site `j` (`other` is
/// scratch space).
fn clip_by_bisector(
    sites: &[Point2<f64>],
    i: usize,
    j: usize,
    other: &mut Vec<Point2<f64>>,
    cell: &mut Vec<Point2<f64>>,
) {
    let (ci, cj) = (sites[i], sites[j]);
    clip_half_plane(cell, other, &nalgebra::center(&ci, &cj), &(cj - ci));
    std::mem::swap(cell, other);
}

/// Keeps the part of the convex polygon `poly` where $(q - m)\cdot n \le 0$, into `out`.
pub(crate) fn clip_half_plane(
    poly: &[Point2<f64>],
    out: &mut Vec<Point2<f64>>,
    m: &Point2<f64>,
    n: &Vector2<f64>,
) {
    out.clear();
    let Some(last) = poly.last() else {
        return;
    };
    let mut prev = *last;
    let mut s_prev = (prev - m).dot(n);
    for &cur in poly {
        let s_cur = (cur - m).dot(n);
        if (s_prev < 0.0 && s_cur > 0.0) || (s_prev > 0.0 && s_cur < 0.0) {
            let t = s_prev / (s_prev - s_cur);
            out.push(prev + (cur - prev) * t);
        }
        if s_cur <= 0.0 {
            out.push(cur);
        }
        prev = cur;
        s_prev = s_cur;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Partitioner;
    use rand::{RngExt, SeedableRng};

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    fn square(side: f64) -> ConvexPolygon {
        ConvexPolygon::rectangle(p(0.0, 0.0), p(side, side)).unwrap()
    }

    fn random_sites(n: usize, side: f64, seed: u64) -> Vec<Point2<f64>> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..n)
            .map(|_| p(rng.random_range(0.0..side), rng.random_range(0.0..side)))
            .collect()
    }

    /// The reference: site i's cell clipped by every other site's bisector.
    fn all_bisectors(region: &ConvexPolygon, sites: &[Point2<f64>], i: usize) -> Vec<Point2<f64>> {
        let mut buffers = ClipBuffers {
            neighbours: (0..sites.len()).filter(|&j| j != i).collect(),
            ..Default::default()
        };
        let mut cell = Vec::new();
        clip_to_bisectors(region, sites, i, &mut buffers, &mut cell);
        cell
    }

    fn area(v: &[Point2<f64>]) -> f64 {
        super::super::polygon::signed_area2(v.iter().copied()) / 2.0
    }

    /// Largest distance from a vertex of `a` to the boundary of `b` (parry's segments).
    fn off_boundary(a: &[Point2<f64>], b: &[Point2<f64>]) -> f64 {
        use super::super::parry_glue::to_parry;
        use parry2d_f64::query::PointQuery;
        let n = b.len();
        let edges: Vec<_> = (0..n)
            .map(|k| parry2d_f64::shape::Segment::new(to_parry(&b[k]), to_parry(&b[(k + 1) % n])))
            .collect();
        a.iter()
            .map(|q| {
                edges
                    .iter()
                    .map(|s| s.distance_to_local_point(to_parry(q), true))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    /// Every cell equals the all-bisector clipping: same area, same boundary.
    fn assert_cells_exact(
        region: &ConvexPolygon,
        sites: &[Point2<f64>],
        cells: &[Cell],
        what: &str,
    ) {
        assert_eq!(cells.len(), sites.len());
        let scale = region.scale();
        for (i, c) in cells.iter().enumerate() {
            let r = all_bisectors(region, sites, i);
            let v = c.vertices();
            assert!(
                (area(&r) - c.area()).abs() < 1e-12 * scale * scale,
                "{what}, site {i}: area {} vs {}",
                c.area(),
                area(&r)
            );
            assert!(
                off_boundary(v, &r) < 1e-10 * scale && off_boundary(&r, v) < 1e-10 * scale,
                "{what}, site {i}: {v:?} vs {r:?}"
            );
            assert_eq!((c.kind(), c.kernel()), (CellKind::Voronoi, sites[i]));
        }
    }

    /// Runs the triangulation route; returns the cells, or `None` where it refuses.
    fn triangulated(region: &ConvexPolygon, sites: &[Point2<f64>]) -> Option<Vec<Cell>> {
        let mut cells = Vec::new();
        voronoi_into(region, sites, &mut ClipBuffers::default(), &mut cells).then_some(cells)
    }

    /// A lattice turned by 30° in the 10 × 10 square: cocircular fours whose in-circle tests
    /// are rounding in floating point, and nearly collinear rows along the boundary.
    fn tilted_lattice(region: &ConvexPolygon) -> Vec<Point2<f64>> {
        let (sin, cos) = (std::f64::consts::FRAC_PI_6).sin_cos();
        (-8..8)
            .flat_map(|i| (0..14).map(move |j| (f64::from(i), f64::from(j))))
            .map(|(i, j)| {
                p(
                    0.2 + 0.7 * (i * cos - j * sin) + 6.0,
                    0.2 + 0.7 * (i * sin + j * cos),
                )
            })
            .filter(|q| region.contains(q))
            .collect()
    }

    /// Every interior edge of `t` locally Delaunay, twins consistent, triangles clockwise.
    fn assert_delaunay(sites: &[Point2<f64>], t: &Triangulation, circles: &[Circle]) {
        for e in 0..t.triangles.len() {
            let twin = t.halfedges[e];
            if twin != EMPTY {
                assert_eq!(t.halfedges[twin], e);
                assert_eq!(t.triangles[twin], t.triangles[next_halfedge(e)]);
            }
            assert!(locally_delaunay(sites, t, circles, e, 0.0), "edge {e}");
        }
        for v in t.triangles.chunks_exact(3) {
            assert!(orient2d(coord(sites[v[0]]), coord(sites[v[1]]), coord(sites[v[2]])) < 0.0);
        }
    }

    #[test]
    fn flips_repair_the_edges_delaunator_leaves_not_delaunay() {
        let region = square(10.0);
        let tilted = tilted_lattice(&region);
        // Sites pushed onto a slanted edge of a hexagon, as projection leaves robots that
        // noise put outside: nearly collinear in floating point.
        let hexagon = ConvexPolygon::new(
            (0..6)
                .map(|k| {
                    let (s, c) = (std::f64::consts::TAU * f64::from(k) / 6.0 + 0.1).sin_cos();
                    p(5.0 + 5.0 * c, 5.0 + 5.0 * s)
                })
                .collect(),
        )
        .unwrap();
        let (a, b) = (hexagon.vertices()[0], hexagon.vertices()[1]);
        let mut slanted = random_sites(60, 10.0, 12);
        slanted.retain(|q| hexagon.contains(q));
        slanted.extend((1..12).map(|k| {
            let d = b - a;
            // The projection of a point just outside onto the edge (parry's point query, as
            // the crate's projection once was): on the edge to rounding.
            use super::super::parry_glue::to_parry;
            use parry2d_f64::query::PointQuery;
            let q = a + d * (f64::from(k) / 12.0) + Vector2::new(d.y, -d.x) * 0.1;
            let shape = parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(
                hexagon.vertices().iter().map(to_parry).collect(),
            )
            .expect("a hexagon");
            Point2::from(shape.project_local_point(to_parry(&q), true).point)
        }));
        for (region, sites) in [(&region, tilted), (&hexagon, slanted)] {
            let mut buffers = ClipBuffers::default();
            let points: Vec<_> = sites
                .iter()
                .map(|q| delaunator::Point { x: q.x, y: q.y })
                .collect();
            let mut t = delaunator::triangulate(&points);
            assert!(circumcircles(region, &sites, &t, &mut buffers.circles));
            let before = (0..t.triangles.len())
                .filter(|&e| !locally_delaunay(&sites, &t, &buffers.circles, e, 0.0))
                .count();
            assert!(
                before > 0,
                "delaunator's triangulation was Delaunay already"
            );
            let mut flips = t.triangles.len();
            assert!(make_delaunay(
                region,
                &sites,
                &mut t,
                0.0,
                &mut buffers,
                &mut flips
            ));
            assert_delaunay(&sites, &t, &buffers.circles);
            let cells = triangulated(region, &sites).expect("certified after flips");
            assert_cells_exact(region, &sites, &cells, "flipped");
        }
    }

    /// `sites`, each moved by up to `step` in x and y (a fixed seed).
    fn jittered(sites: &[Point2<f64>], step: f64, seed: u64) -> Vec<Point2<f64>> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        sites
            .iter()
            .map(|q| q + Vector2::new(rng.random_range(-step..step), rng.random_range(-step..step)))
            .collect()
    }

    /// The triangles of `t` as sorted site triples, sorted: the triangulation as a set.
    fn triangle_set(t: &Triangulation) -> Vec<[usize; 3]> {
        let mut set: Vec<[usize; 3]> = t
            .triangles
            .chunks_exact(3)
            .map(|v| {
                let mut k = [v[0], v[1], v[2]];
                k.sort_unstable();
                k
            })
            .collect();
        set.sort_unstable();
        set
    }

    /// 300 random sites in the 20 × 20 square (seed `seed`), partitioned once: the region,
    /// the sites, the buffers and the cells.
    fn random_team(seed: u64) -> (ConvexPolygon, Vec<Point2<f64>>, ClipBuffers, Vec<Cell>) {
        let region = square(20.0);
        let sites = random_sites(300, 20.0, seed);
        let mut buffers = ClipBuffers::default();
        let mut cells = Vec::new();
        assert!(voronoi_into(&region, &sites, &mut buffers, &mut cells));
        (region, sites, buffers, cells)
    }

    #[test]
    fn a_kept_triangulation_gives_the_cells_of_a_fresh_one() {
        let (region, start, mut kept, mut cells) = random_team(5);
        let eps2 = region.tolerance(MERGE_REL).powi(2);
        let mut reversed = start.clone();
        reversed.reverse();
        let wide = jittered(&start, 0.03, 2);
        // (next positions, whether the last triangulation is valid for them as they are,
        // whether it is repaired rather than made anew)
        let cases = [
            (jittered(&start, 0.002, 1), true, true),
            (jittered(&start, 0.004, 2), true, true),
            (start.clone(), true, true),
            (wide, true, true),
            // Back from `wide`, a triangle turns over on the direct way: shorter moves.
            (start.clone(), false, true),
            (reversed, false, false),
            (random_sites(300, 20.0, 6), false, false),
        ];
        let mut flipped = 0;
        for (k, (sites, valid, repaired)) in cases.iter().enumerate() {
            let (n, before) = kept.last.clone().expect("kept");
            assert_eq!(n, sites.len());
            let old = triangle_set(&before);
            let mut probe = ClipBuffers::default();
            let all: Vec<_> = sites.iter().copied().chain(far_corners(&region)).collect();
            let mut t = before;
            let certified = certify(&region, &all, &mut t, eps2, &mut probe);
            assert_eq!(certified, *valid, "case {k}");
            if certified {
                assert_delaunay(&all, &t, &probe.circles);
                flipped += usize::from(triangle_set(&t) != old);
            }
            let fresh = kept.fresh;
            assert!(voronoi_into(&region, sites, &mut kept, &mut cells));
            assert_eq!(kept.fresh == fresh, *repaired, "case {k}");
            let (_, t) = kept.last.as_ref().expect("kept");
            assert_delaunay(&all, t, &kept.circles);
            let fresh = triangulated(&region, sites).expect("a fresh triangulation");
            assert_eq!(
                cells, fresh,
                "case {k}: kept and fresh triangulations differ"
            );
            assert_cells_exact(&region, sites, &cells, "kept");
        }
        assert!(flipped >= 2, "the moves flipped no edge in {flipped} cases");
        // The sites' order does not matter either: the same cells, bit for bit.
        let mut backwards = triangulated(&region, &cases[5].0).expect("fresh");
        backwards.reverse();
        assert_eq!(backwards, triangulated(&region, &start).expect("fresh"));
    }

    /// The area centroid of a polygon (shoelace).
    fn area_centroid(v: &[Point2<f64>]) -> Point2<f64> {
        let (mut a, mut c) = (0.0, Vector2::zeros());
        for (p, q) in v.iter().zip(v.iter().cycle().skip(1)) {
            let w = p.x * q.y - q.x * p.y;
            a += w;
            c += (p.coords + q.coords) * w;
        }
        Point2::from(c / (3.0 * a))
    }

    #[test]
    fn a_lloyd_run_repairs_its_triangulation_after_the_first_step() {
        let region = square(30.0);
        let mut sites = random_sites(900, 30.0, 9);
        let mut kept = ClipBuffers::default();
        let mut cells = Vec::new();
        for step in 0..25 {
            assert!(voronoi_into(&region, &sites, &mut kept, &mut cells));
            if step % 8 == 0 {
                assert_eq!(
                    cells,
                    triangulated(&region, &sites).expect("fresh"),
                    "step {step}"
                );
            }
            for (q, c) in sites.iter_mut().zip(&cells) {
                *q = area_centroid(c.vertices());
            }
        }
        // Measured: only the first call triangulates (the first Lloyd moves, from random
        // sites, are repaired in shorter moves).
        assert!(
            kept.fresh <= 2,
            "{} of 25 calls triangulated anew",
            kept.fresh
        );
    }

    #[test]
    fn a_kept_triangulation_of_cocircular_sites_gives_exact_cells() {
        let region = square(10.0);
        let lattice = tilted_lattice(&region);
        let mut kept = ClipBuffers::default();
        let mut cells = Vec::new();
        for sites in [
            jittered(&lattice, 0.05, 3),
            lattice.clone(),
            jittered(&lattice, 0.05, 4),
        ] {
            assert!(voronoi_into(&region, &sites, &mut kept, &mut cells));
            assert_cells_exact(&region, &sites, &cells, "cocircular, kept");
        }
    }

    #[test]
    fn the_walk_turns_counter_clockwise_and_interior_cells_need_no_clipping() {
        let (region, sites, mut buffers, cells) = random_team(3);
        // The walk on its own, site by site: interior polygons come out counter-clockwise.
        let t = delaunator::triangulate(&buffers.points);
        let mut interior = 0;
        for (i, cell) in cells.iter().enumerate() {
            let mut polygon = Vec::new();
            if walk(&t, &mut buffers, i, sites.len(), 0.0, &mut polygon) {
                interior += 1;
                assert!(area(&polygon) > 0.0, "site {i} walked clockwise");
                assert_eq!(polygon, cell.vertices());
            }
        }
        assert!(interior > 200, "only {interior} interior cells");
        assert_cells_exact(&region, &sites, &cells, "random");
    }

    #[test]
    fn triangulated_cells_equal_all_bisector_clipping() {
        let square10 = square(10.0);
        let tilted = tilted_lattice(&square10);
        // Hull-heavy: a ring of sites (all on the hull and cocircular) with three inside.
        let mut ring: Vec<_> = (0..40)
            .map(|k| {
                let (s, c) = (std::f64::consts::TAU * f64::from(k) / 40.0).sin_cos();
                p(5.0 + 4.5 * c, 5.0 + 4.5 * s)
            })
            .collect();
        ring.extend([p(5.0, 5.0), p(5.3, 4.1), p(4.2, 5.6)]);
        // Sites on the region's boundary, a corner included.
        let mut rim: Vec<_> = (0..10)
            .flat_map(|k| [p(k as f64, 0.0), p(10.0, k as f64 + 1.0)])
            .collect();
        rim.extend(random_sites(30, 10.0, 9));
        let hexagon = ConvexPolygon::new(
            (0..6)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / 6.0;
                    p(5.0 + 5.0 * t.cos(), 5.0 + 5.0 * t.sin())
                })
                .collect(),
        )
        .unwrap();
        let far = ConvexPolygon::rectangle(p(1000.0, -2000.0), p(1010.0, -1990.0)).unwrap();
        let far_sites: Vec<_> = random_sites(200, 10.0, 4)
            .iter()
            .map(|q| p(q.x + 1000.0, q.y - 2000.0))
            .collect();
        for (what, region, sites) in [
            ("random", &square10, random_sites(500, 10.0, 1)),
            ("tilted lattice", &square10, tilted),
            ("rim", &square10, rim),
            ("hexagon", &hexagon, ring),
            ("far from the origin", &far, far_sites),
        ] {
            let cells = triangulated(region, &sites).unwrap_or_else(|| panic!("{what} refused"));
            assert_cells_exact(region, &sites, &cells, what);
        }
    }

    #[test]
    fn too_few_or_exactly_collinear_sites_are_triangulated_with_the_far_corners() {
        let region = square(10.0);
        for sites in [
            vec![p(3.0, 3.0)],
            vec![p(3.0, 3.0), p(7.0, 6.0)],
            (0..6).map(|k| p(1.0 + k as f64, 0.5 + k as f64)).collect(),
            (0..6).map(|k| p(0.0, k as f64 * 2.0)).collect(),
        ] {
            let cells = triangulated(&region, &sites).expect("the corners make triangles");
            assert_cells_exact(&region, &sites, &cells, "collinear, triangulated");
            let cells = Partitioner::new().voronoi_cells(&region, &sites).unwrap();
            assert_cells_exact(&region, &sites, &cells, "collinear");
        }
    }

    /// `delaunator` mishandles some clusters of nearly coincident sites (flipped or
    /// non-Delaunay triangles); the certificate must refuse exactly those, and both routes
    /// must give the exact cells.
    #[test]
    fn nearly_coincident_sites_are_certified_or_refused() {
        let region = square(10.0);
        let mut partitioner = Partitioner::new();
        let mut refused = 0;
        for (k, rel) in [1e-15, 1e-12, 1e-9, 1e-6].into_iter().enumerate() {
            for seed in 0..150 {
                let mut sites = random_sites(15, 10.0, 100 * k as u64 + seed);
                let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
                // Up to three sites right next to the first, distinct by `rel` relative.
                for _ in 0..3 {
                    let b = sites[0];
                    let t: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                    let r = rel * 10.0 * rng.random_range(1.0..3.0);
                    let q = p(b.x + r * t.cos(), b.y + r * t.sin());
                    if region.contains(&q) && !sites.contains(&q) {
                        sites.push(q);
                    }
                }
                match triangulated(&region, &sites) {
                    Some(cells) => assert_cells_exact(&region, &sites, &cells, "certified"),
                    None => refused += 1,
                }
                // Sites within the coincidence rule (a relative 1e-12 of the region) are
                // refused; all others get exact cells.
                match partitioner.voronoi_cells(&region, &sites) {
                    Ok(cells) => assert_cells_exact(&region, &sites, &cells, "public"),
                    Err(crate::Error::CoincidentRobots { first, second, .. }) => {
                        let d = (sites[first] - sites[second]).norm();
                        assert!(d <= super::super::partition::coincident_eps(&region), "{d}");
                    }
                    Err(e) => panic!("{e}"),
                }
            }
        }
        assert!(refused > 0, "no triangulation was refused");
    }

    #[test]
    fn repeated_sites_are_refused_before_the_cells_are_touched() {
        let region = square(10.0);
        let mut sites = random_sites(40, 10.0, 5);
        sites.push(sites[17]);
        let mut cells = vec![Cell::empty(CellKind::Guaranteed, p(1.0, 2.0))];
        let before = cells.clone();
        assert!(!voronoi_into(
            &region,
            &sites,
            &mut ClipBuffers::default(),
            &mut cells
        ));
        assert_eq!(cells, before);
    }

    use proptest::prelude::*;

    /// Sites in the 10 × 10 square, and where they go next: each moved by 10^e (e from
    /// −13, nearly in place, to 0, a jump), some onto another site (coincident), some onto
    /// a line, or all shuffled.
    fn moves() -> impl Strategy<Value = (Vec<Point2<f64>>, Vec<Point2<f64>>)> {
        let site = (0.0f64..10.0, 0.0f64..10.0).prop_map(|(x, y)| Point2::new(x, y));
        (
            prop::collection::vec((site, -1.0f64..1.0, -1.0f64..1.0), 3..40),
            -13.0f64..0.0,
            0usize..4,
        )
            .prop_map(|(sites, e, kind)| {
                let step = 10f64.powf(e);
                let start: Vec<Point2<f64>> = sites.iter().map(|s| s.0).collect();
                let mut next: Vec<Point2<f64>> = sites
                    .iter()
                    .map(|(q, u, v)| {
                        let moved = q + Vector2::new(*u, *v) * step;
                        Point2::new(moved.x.clamp(0.0, 10.0), moved.y.clamp(0.0, 10.0))
                    })
                    .collect();
                match kind {
                    1 => next[1] = next[0],
                    2 => {
                        for q in next.iter_mut().take(5) {
                            q.y = 3.0;
                        }
                    }
                    3 => next.reverse(),
                    _ => {}
                }
                (start, next)
            })
    }

    proptest! {
        /// A partitioner that saw other positions last gives what a new one gives: the same
        /// error, or cells that are exactly the all-bisector cells.
        #[test]
        fn a_kept_triangulation_never_changes_the_answer((start, next) in moves()) {
            let region = square(10.0);
            let mut kept = Partitioner::new();
            let _ = kept.voronoi_cells(&region, &start);
            let after = kept.voronoi_cells(&region, &next);
            let fresh = Partitioner::new().voronoi_cells(&region, &next);
            match (after, fresh) {
                (Ok(a), Ok(f)) => {
                    assert_cells_exact(&region, &next, &a, "kept");
                    assert_cells_exact(&region, &next, &f, "fresh");
                }
                (Err(a), Err(f)) => prop_assert_eq!(a.to_string(), f.to_string()),
                (a, f) => prop_assert!(false, "kept {:?}, fresh {:?}", a.err(), f.err()),
            }
        }
    }
}

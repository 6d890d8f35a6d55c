//! The diameter of a finite point set: the convex hull ([`super::hull`]) and its antipodal
//! pairs (rotating calipers), in O(n log n). Up to [`ON_STACK`] points the work happens in
//! stack buffers; larger sets (cells sampled at a fine arc tolerance have hundreds of
//! vertices) use buffers kept per thread, so that a planner's steady step does not allocate.
//!
//! A cell's vertices need no sort: [`star_diameter`] checks, exactly, that they run
//! counter-clockwise once round a point strictly inside, and then takes their hull by
//! Graham's scan in the order given, in O(n).
//!
//! The largest distance between two points of a set is attained between two hull vertices
//! that are antipodal (they admit parallel supporting lines). Walking the hull's edges in
//! order, the vertex farthest from the current edge's line only moves forward, so every
//! antipodal pair is met in one lap. Each candidate distance is computed from the original
//! coordinates, exactly as the all-pairs maximum computes it, so the two agree to the bit
//! whenever the walk meets the farthest pair; the walk's area comparisons are rounded, and
//! each step looks at both ends of the edge against the current vertex and its successor, so
//! a comparison decided by rounding only ever passes over a pair that ties with one it looks
//! at (tested against all pairs).

use std::cell::RefCell;

use nalgebra::Point2;

use super::hull::{monotone_chain_into, sort_unique, turn};
use super::polygon::cross;

/// Point sets up to this size are handled in stack buffers; larger ones in [`SCRATCH`].
const ON_STACK: usize = 96;

thread_local! {
    /// The sorted copy (n points) then the hull (2n) of sets larger than [`ON_STACK`], kept
    /// between calls.
    static SCRATCH: RefCell<Vec<Point2<f64>>> = const { RefCell::new(Vec::new()) };
}

/// The largest distance between two of `points` (0 for fewer than two).
pub(crate) fn point_set_diameter(points: &[Point2<f64>]) -> f64 {
    let n = points.len();
    if n <= 8 {
        return all_pairs(points);
    }
    if n <= ON_STACK {
        let mut sorted = [Point2::origin(); ON_STACK];
        let mut hull = [Point2::origin(); 2 * ON_STACK];
        return hull_diameter(points, &mut sorted[..n], &mut hull[..2 * n]);
    }
    with_scratch(3 * n, |scratch| {
        let (sorted, hull) = scratch.split_at_mut(n);
        hull_diameter(points, sorted, hull)
    })
}

/// Runs `f` on `len` points of working space: the thread's [`SCRATCH`], or a fresh vector
/// if it is taken (only a re-entrant call, and none exists, could find it so).
fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [Point2<f64>]) -> R) -> R {
    SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
        Ok(mut scratch) => {
            scratch.clear();
            scratch.resize(len, Point2::origin());
            f(&mut scratch)
        }
        Err(_) => f(&mut vec![Point2::origin(); len]),
    })
}

/// The largest distance between two of `points`, as [`point_set_diameter`] gives it, for a
/// polygon that is usually star-shaped about `kernel`.
///
/// If every fan triangle (kernel, vₖ, vₖ₊₁) turns strictly counter-clockwise (exact
/// orientation) and the fan winds exactly once, the vertices are in strict angular order
/// about a point inside their hull, and Graham's scan from the lowest-leftmost vertex (a hull
/// vertex) in that order pops exactly the points that are not hull vertices. Otherwise (a
/// kernel on the boundary, a power cell without its site) the points are sorted.
pub(crate) fn star_diameter(points: &[Point2<f64>], kernel: &Point2<f64>) -> f64 {
    let n = points.len();
    if n <= 8 || !winds_once(points, kernel) {
        return point_set_diameter(points);
    }
    if n <= ON_STACK {
        let mut hull = [Point2::origin(); ON_STACK];
        return star_hull_diameter(points, &mut hull[..n]);
    }
    with_scratch(n, |hull| star_hull_diameter(points, hull))
}

/// Whether the polygon `points` runs strictly counter-clockwise once round `kernel`: every
/// turn kernel → vₖ → vₖ₊₁ is positive (exact orientation), so each step turns by less than
/// a half-turn, and the polygon passes the ray from the kernel towards +x exactly once.
/// With steps under a half-turn, passing that ray is exactly going from below the kernel's
/// horizontal line (y < y₀) to on or above it, an exact comparison: a step that ends at or
/// above the line from below it cannot have gone the other way round, through the ray
/// towards −x, which it would meet coming from above.
fn winds_once(points: &[Point2<f64>], kernel: &Point2<f64>) -> bool {
    let n = points.len();
    let mut wraps = 0;
    for k in 0..n {
        let next = points[if k + 1 == n { 0 } else { k + 1 }];
        let t = turn(kernel, &points[k], &next);
        if t.is_nan() || t <= 0.0 {
            return false;
        }
        wraps += usize::from(points[k].y < kernel.y && next.y >= kernel.y);
    }
    wraps == 1
}

/// The diameter of a polygon in strict angular order about an inside point (see
/// [`star_diameter`]), `hull` (as long as `points`) holding the scan's stack.
fn star_hull_diameter(points: &[Point2<f64>], hull: &mut [Point2<f64>]) -> f64 {
    let n = points.len();
    let start = (0..n)
        .min_by(|&a, &b| {
            let (p, q) = (points[a], points[b]);
            p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y))
        })
        .unwrap_or(0);
    let mut h = 0;
    for &p in points[start..].iter().chain(&points[..start]) {
        while h >= 2 && turn(&hull[h - 2], &hull[h - 1], &p) <= 0.0 {
            h -= 1;
        }
        hull[h] = p;
        h += 1;
    }
    // The last points against the first, which is a hull vertex and stays.
    while h >= 3 && turn(&hull[h - 2], &hull[h - 1], &hull[0]) <= 0.0 {
        h -= 1;
    }
    if h < 3 {
        return all_pairs(&hull[..h]);
    }
    calipers(&hull[..h])
}

/// The diameter from the hull of `points`, with `sorted` (as long as `points`) and `hull`
/// (twice as long) as working space.
fn hull_diameter(
    points: &[Point2<f64>],
    sorted: &mut [Point2<f64>],
    hull: &mut [Point2<f64>],
) -> f64 {
    sorted.copy_from_slice(points);
    let unique = sort_unique(sorted);
    let h = monotone_chain_into(&sorted[..unique], hull);
    if h < 3 {
        return all_pairs(&hull[..h]);
    }
    calipers(&hull[..h])
}

/// The diameter by comparing every pair.
fn all_pairs(points: &[Point2<f64>]) -> f64 {
    points
        .iter()
        .enumerate()
        .flat_map(|(k, a)| points[k + 1..].iter().map(move |b| (a - b).norm_squared()))
        .fold(0.0, f64::max)
        .sqrt()
}

/// Rotating calipers over a counter-clockwise convex polygon without collinear vertices.
fn calipers(hull: &[Point2<f64>]) -> f64 {
    let h = hull.len();
    let area = |i: usize, j: usize, k: usize| cross(&(hull[j] - hull[i]), &(hull[k] - hull[i]));
    // The next index round the hull (no integer division: it is in the inner loop).
    let succ = |k: usize| if k + 1 == h { 0 } else { k + 1 };
    let mut best = 0.0_f64;
    let mut j = 1;
    for i in 0..h {
        let next = succ(i);
        // Advance j while the next vertex lies farther from edge (i, i + 1).
        while area(i, next, succ(j)) > area(i, next, j) {
            j = succ(j);
        }
        // Both ends of the edge against j and its successor: ties between a pair and its
        // neighbour are both looked at.
        for a in [i, next] {
            for b in [j, succ(j)] {
                best = best.max((hull[a] - hull[b]).norm_squared());
            }
        }
    }
    best.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn points(max: usize) -> impl Strategy<Value = Vec<Point2<f64>>> {
        prop::collection::vec((-1e3..1e3_f64, -1e3..1e3_f64), 0..max)
            .prop_map(|v| v.into_iter().map(|(x, y)| Point2::new(x, y)).collect())
    }

    proptest! {
        #[test]
        fn equals_all_pairs_on_random_sets(p in points(120)) {
            prop_assert_eq!(point_set_diameter(&p), all_pairs(&p));
        }

        /// Sets beyond the stack buffers, as fine-tolerance cells have: scattered points
        /// and a jittered circle of hundreds of points.
        #[test]
        fn equals_all_pairs_on_large_sets(
            p in points(1500),
            n in 97usize..1200,
            jitter in 0.0..1e-9_f64,
        ) {
            prop_assert_eq!(point_set_diameter(&p), all_pairs(&p));
            let round: Vec<Point2<f64>> = (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    let r = 1.0 + jitter * ((k * 7919) % 13) as f64;
                    Point2::new(r * t.cos(), r * t.sin())
                })
                .collect();
            prop_assert_eq!(point_set_diameter(&round), all_pairs(&round));
        }

        /// Cells' shapes: points on a circle (every pair of opposite points ties), with
        /// repeats, collinear runs and a small jitter.
        #[test]
        fn equals_all_pairs_on_round_and_degenerate_sets(
            n in 3usize..90,
            jitter in 0.0..1e-9_f64,
            cx in -1e6..1e6_f64,
            repeat in 0usize..3,
        ) {
            let mut p: Vec<Point2<f64>> = (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    let r = 1.0 + jitter * ((k * 7919) % 13) as f64;
                    Point2::new(cx + r * t.cos(), r * t.sin())
                })
                .collect();
            for k in 0..repeat {
                p.push(p[k]);
                p.push(Point2::new(cx + 0.5, 0.0));
            }
            prop_assert_eq!(point_set_diameter(&p), all_pairs(&p));
        }
    }

    /// A polygon in angular order about `kernel`: `angles` (sorted here) and radii.
    fn star(kernel: (f64, f64), mut angles: Vec<f64>, radii: &[f64]) -> Vec<Point2<f64>> {
        angles.sort_by(f64::total_cmp);
        angles
            .iter()
            .zip(radii.iter().cycle())
            .map(|(t, r)| Point2::new(kernel.0 + r * t.cos(), kernel.1 + r * t.sin()))
            .collect()
    }

    proptest! {
        /// Star-shaped polygons as the partition makes them, from round to spiky (radii
        /// spread over three decades), small to beyond the stack buffers: the scan in the
        /// given order agrees with all pairs to the bit.
        #[test]
        fn star_scan_equals_all_pairs(
            angles in prop::collection::vec(0.0..std::f64::consts::TAU, 3..400),
            radii in prop::collection::vec(-3.0..0.0_f64, 1..400),
            kx in -1e4..1e4_f64,
            ky in -1e4..1e4_f64,
        ) {
            let radii: Vec<f64> = radii.iter().map(|e| 10f64.powf(*e)).collect();
            let mut sorted = angles.clone();
            sorted.sort_by(f64::total_cmp);
            let gaps = sorted
                .windows(2)
                .map(|w| w[1] - w[0])
                .chain([sorted[0] + std::f64::consts::TAU - sorted[sorted.len() - 1]]);
            let (min_gap, max_gap) = gaps.fold((f64::MAX, 0.0_f64), |(a, b), g| (a.min(g), b.max(g)));
            let p = star((kx, ky), angles, &radii);
            let kernel = Point2::new(kx, ky);
            // Clear angular order is recognised (the scan, not the sort, is what is tested).
            if min_gap > 1e-6 && max_gap < 3.0 {
                prop_assert!(winds_once(&p, &kernel));
            }
            prop_assert_eq!(star_diameter(&p, &kernel), all_pairs(&p));
            // A kernel off the polygon (a power cell without its site), on a vertex (a cell
            // whose robot stands on the boundary) or the order reversed: the sorted route.
            let far = Point2::new(kx + 5.0, ky);
            prop_assert_eq!(star_diameter(&p, &far), all_pairs(&p));
            prop_assert_eq!(star_diameter(&p, &p[0]), all_pairs(&p));
            let reversed: Vec<_> = p.iter().rev().copied().collect();
            prop_assert_eq!(star_diameter(&reversed, &kernel), all_pairs(&p));
        }
    }

    /// Polygons that look star-shaped but are not: winding twice round the kernel, and a
    /// repeated vertex. Both must take the sorted route, and agree with all pairs.
    #[test]
    fn polygons_that_do_not_wind_once_are_sorted() {
        let kernel = Point2::new(0.5, -0.25);
        let twice: Vec<Point2<f64>> = (0..40)
            .map(|k| {
                let t = 2.0 * std::f64::consts::TAU * k as f64 / 40.0;
                let r = 1.0 + 0.5 * (k as f64 / 40.0);
                Point2::new(kernel.x + r * t.cos(), kernel.y + r * t.sin())
            })
            .collect();
        assert!(!winds_once(&twice, &kernel));
        assert_eq!(star_diameter(&twice, &kernel), all_pairs(&twice));
        let mut repeated = star(
            (0.5, -0.25),
            (0..30).map(|k| 0.2 * k as f64).collect(),
            &[1.0],
        );
        repeated.insert(7, repeated[7]);
        assert!(!winds_once(&repeated, &kernel));
        assert_eq!(star_diameter(&repeated, &kernel), all_pairs(&repeated));
        let once = star(
            (0.5, -0.25),
            (0..30).map(|k| 0.2 * k as f64).collect(),
            &[1.0, 0.3],
        );
        assert!(winds_once(&once, &kernel));
        // Vertices exactly on the kernel's horizontal line, on both sides: one pass of the
        // +x ray, none of the −x one.
        let mut level: Vec<Point2<f64>> = (0..12)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 12.0;
                let r = if k % 2 == 0 { 1.0 } else { 0.6 };
                Point2::new(kernel.x + r * t.cos(), kernel.y + r * t.sin())
            })
            .collect();
        level[0].y = kernel.y;
        level[6].y = kernel.y;
        assert!(winds_once(&level, &kernel));
        assert_eq!(star_diameter(&level, &kernel), all_pairs(&level));
        let start_below: Vec<_> = level[7..].iter().chain(&level[..7]).copied().collect();
        assert!(winds_once(&start_below, &kernel));
    }

    #[test]
    fn collinear_and_tiny_sets() {
        let line: Vec<_> = (0..20)
            .map(|k| Point2::new(k as f64, 2.0 * k as f64))
            .collect();
        assert_eq!(point_set_diameter(&line), all_pairs(&line));
        let same = vec![Point2::new(1.0, 1.0); 12];
        assert_eq!(point_set_diameter(&same), 0.0);
        assert_eq!(point_set_diameter(&[]), 0.0);
    }
}

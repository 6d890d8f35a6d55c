//! The diameter of a finite point set: the convex hull ([`super::hull`]) and its antipodal
//! pairs (rotating calipers), in O(n log n). Up to [`ON_STACK`] points the work happens in
//! stack buffers; larger sets (cells sampled at a fine arc tolerance have hundreds of
//! vertices) use buffers kept per thread, so that a planner's steady step does not allocate.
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

use super::hull::{monotone_chain_into, sort_unique};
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
    SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
        Ok(mut scratch) => {
            scratch.clear();
            scratch.resize(3 * n, Point2::origin());
            let (sorted, hull) = scratch.split_at_mut(n);
            hull_diameter(points, sorted, hull)
        }
        // Only a re-entrant call (none exists) could find the buffers taken.
        Err(_) => {
            let mut scratch = vec![Point2::origin(); 3 * n];
            let (sorted, hull) = scratch.split_at_mut(n);
            hull_diameter(points, sorted, hull)
        }
    })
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
    let mut best = 0.0_f64;
    let mut j = 1;
    for i in 0..h {
        let next = (i + 1) % h;
        // Advance j while the next vertex lies farther from edge (i, i + 1).
        while area(i, next, (j + 1) % h) > area(i, next, j) {
            j = (j + 1) % h;
        }
        // Both ends of the edge against j and its successor: ties between a pair and its
        // neighbour are both looked at.
        for a in [i, next] {
            for b in [j, (j + 1) % h] {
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

//! Convex hulls of point sets by Andrew's monotone chain with the exact orientation test
//! (`robust::orient2d`): counter-clockwise, no repeated and no exactly collinear vertices.

use nalgebra::Point2;

/// Sign of the turn o → a → b, exactly (positive counter-clockwise).
pub(crate) fn turn(o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    robust::orient2d(
        robust::Coord { x: o.x, y: o.y },
        robust::Coord { x: a.x, y: a.y },
        robust::Coord { x: b.x, y: b.y },
    )
}

/// Sorts `points` lexicographically and drops repeats (−0.0 and 0.0 are one point), in place;
/// returns how many remain at the front.
pub(crate) fn sort_unique(points: &mut [Point2<f64>]) -> usize {
    points.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut kept = 0;
    for k in 0..points.len() {
        if kept == 0 || points[k] != points[kept - 1] {
            points[kept] = points[k];
            kept += 1;
        }
    }
    kept
}

/// The hull of sorted, repeat-free `points` (see [`sort_unique`]) into `hull`, which must
/// hold `2 · points.len()` entries; returns the hull's length. Fewer than three points come
/// back as they are.
pub(crate) fn monotone_chain_into(points: &[Point2<f64>], hull: &mut [Point2<f64>]) -> usize {
    if points.len() < 3 {
        hull[..points.len()].copy_from_slice(points);
        return points.len();
    }
    let mut k = 0;
    for pass in 0..2 {
        let start = k;
        let mut add = |p: &Point2<f64>| {
            while k >= start + 2 && turn(&hull[k - 2], &hull[k - 1], p) <= 0.0 {
                k -= 1;
            }
            hull[k] = *p;
            k += 1;
        };
        if pass == 0 {
            points.iter().for_each(&mut add);
        } else {
            points.iter().rev().for_each(&mut add);
        }
        // Each chain's last point starts the other.
        k -= 1;
    }
    k
}

/// The convex hull of `points` (see the module docs).
pub(crate) fn convex_hull(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let mut pts = points.to_vec();
    let n = sort_unique(&mut pts);
    let mut hull = vec![Point2::origin(); 2 * n];
    let h = monotone_chain_into(&pts[..n], &mut hull);
    hull.truncate(h);
    hull
}

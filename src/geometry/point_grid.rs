//! A uniform bucket grid over the team's centres, rebuilt in place every call: the range
//! queries of the gV/dgV partition without a tree to allocate.

use nalgebra::Point2;

/// Centres sorted into square buckets of about one mean spacing (a counting sort), with
/// their indices. [`rebuild`](Self::rebuild) reuses the storage.
#[derive(Debug, Default, Clone)]
pub(crate) struct PointGrid {
    origin: Point2<f64>,
    /// The corner of the centres' box opposite `origin`.
    top: Point2<f64>,
    inv_side: f64,
    nx: usize,
    ny: usize,
    /// Bucket b holds `items[starts[b]..starts[b + 1]]`.
    starts: Vec<usize>,
    /// The most centres in one bucket.
    largest: usize,
    items: Vec<(Point2<f64>, usize)>,
}

impl PointGrid {
    /// Sorts `centers` (finite) into the grid, about one per bucket.
    pub(crate) fn rebuild(&mut self, centers: impl ExactSizeIterator<Item = Point2<f64>> + Clone) {
        let n = centers.len();
        let (lo, hi) = centers.clone().fold(
            (
                Point2::new(f64::INFINITY, f64::INFINITY),
                Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), c| (lo.inf(&c), hi.sup(&c)),
        );
        let (w, h) = ((hi.x - lo.x).max(0.0), (hi.y - lo.y).max(0.0));
        // Side of a bucket: the mean spacing over the centres' box (never zero).
        let side = ((w * h) / n.max(1) as f64)
            .sqrt()
            .max(w.max(h) / n.max(1) as f64);
        let side = if side > 0.0 && side.is_finite() {
            side
        } else {
            1.0
        };
        self.origin = if n > 0 { lo } else { Point2::origin() };
        self.top = if n > 0 { hi } else { Point2::origin() };
        self.inv_side = 1.0 / side;
        // At most about 2n buckets either way, so a degenerate box stays small.
        let cap = 2 * n.max(1);
        self.nx = ((w * self.inv_side) as usize + 1).min(cap);
        self.ny = ((h * self.inv_side) as usize + 1).min(cap / self.nx.max(1) + 1);
        let buckets = self.nx * self.ny;
        self.starts.clear();
        self.starts.resize(buckets + 1, 0);
        for c in centers.clone() {
            let b = self.bucket(&c);
            self.starts[b + 1] += 1;
        }
        self.largest = self.starts.iter().copied().max().unwrap_or(0);
        for b in 0..buckets {
            self.starts[b + 1] += self.starts[b];
        }
        self.items.clear();
        self.items.resize(n, (Point2::origin(), 0));
        // Fill with a running cursor per bucket (kept in `starts[b]`, restored after).
        for (i, c) in centers.enumerate() {
            let b = self.bucket(&c);
            self.items[self.starts[b]] = (c, i);
            self.starts[b] += 1;
        }
        for b in (1..=buckets).rev() {
            self.starts[b] = self.starts[b - 1];
        }
        self.starts[0] = 0;
    }

    /// The distance from `c` to the farthest corner of the centres' box: no centre is
    /// farther.
    pub(crate) fn farthest_from(&self, c: &Point2<f64>) -> f64 {
        let far = |v: f64, lo: f64, hi: f64| (v - lo).abs().max((hi - v).abs());
        far(c.x, self.origin.x, self.top.x).hypot(far(c.y, self.origin.y, self.top.y))
    }

    /// The most centres in one bucket: large for clustered centres, where the queries would
    /// scan many centres each.
    pub(crate) fn largest_bucket(&self) -> usize {
        self.largest
    }

    fn cell_of(&self, v: f64, origin: f64, count: usize) -> usize {
        let k = ((v - origin) * self.inv_side).floor();
        if k <= 0.0 {
            0
        } else {
            (k as usize).min(count - 1)
        }
    }

    fn bucket(&self, c: &Point2<f64>) -> usize {
        self.cell_of(c.y, self.origin.y, self.ny) * self.nx
            + self.cell_of(c.x, self.origin.x, self.nx)
    }

    /// Calls `f(centre, index)` for every centre in the buckets that meet the square of
    /// half-side `half` about `c` (a superset of the centres in the square).
    pub(crate) fn for_each_near(
        &self,
        c: Point2<f64>,
        half: f64,
        mut f: impl FnMut(Point2<f64>, usize),
    ) {
        if self.items.is_empty() {
            return;
        }
        let (x0, x1) = (
            self.cell_of(c.x - half, self.origin.x, self.nx),
            self.cell_of(c.x + half, self.origin.x, self.nx),
        );
        let (y0, y1) = (
            self.cell_of(c.y - half, self.origin.y, self.ny),
            self.cell_of(c.y + half, self.origin.y, self.ny),
        );
        for y in y0..=y1 {
            let row = y * self.nx;
            for &(p, i) in &self.items[self.starts[row + x0]..self.starts[row + x1 + 1]] {
                f(p, i);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    /// Every centre within the square is visited once, against a brute-force scan.
    #[test]
    fn queries_find_every_centre_in_the_square() {
        let mut rng = StdRng::seed_from_u64(3);
        let mut grid = PointGrid::default();
        for n in [1, 2, 7, 100, 500] {
            let pts: Vec<Point2<f64>> = (0..n)
                .map(|_| Point2::new(rng.random_range(0.0..10.0), rng.random_range(-3.0..3.0)))
                .collect();
            grid.rebuild(pts.iter().copied());
            for _ in 0..50 {
                let c = Point2::new(rng.random_range(-2.0..12.0), rng.random_range(-5.0..5.0));
                let half = rng.random_range(0.0..6.0);
                let mut seen = vec![0; n];
                grid.for_each_near(c, half, |p, i| {
                    assert_eq!(p, pts[i]);
                    seen[i] += 1;
                });
                for (i, p) in pts.iter().enumerate() {
                    assert!(seen[i] <= 1);
                    if (p.x - c.x).abs() <= half && (p.y - c.y).abs() <= half {
                        assert_eq!(seen[i], 1, "centre {i} missed");
                    }
                }
            }
        }
        // All centres on one vertical line, and all coincident.
        let line: Vec<_> = (0..20).map(|k| Point2::new(1.0, k as f64)).collect();
        grid.rebuild(line.iter().copied());
        let mut count = 0;
        grid.for_each_near(Point2::new(1.0, 10.0), 2.5, |_, _| count += 1);
        assert!(count >= 5);
        let same = [Point2::new(2.0, 2.0); 5];
        grid.rebuild(same.iter().copied());
        let mut count = 0;
        grid.for_each_near(Point2::new(2.0, 2.0), 0.0, |_, _| count += 1);
        assert_eq!(count, 5);
        assert_eq!(grid.largest_bucket(), 5);
    }
}

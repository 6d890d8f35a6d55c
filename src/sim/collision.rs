//! Counting the robots that touch: pairs of true positions closer than their body radii.

use nalgebra::Point2;
use rstar::RTree;
use rstar::primitives::{GeomWithData, Rectangle};

use crate::error::{Error, Result, ensure_non_negative};

/// Whether two robots at distance `d` with body radii `a` and `b` touch: $d < a + b$, or
/// $d = 0$ (two point robots touch only when they coincide).
pub(crate) fn in_contact(d: f64, a: f64, b: f64) -> bool {
    d < a + b || d == 0.0
}

/// The number of robot pairs in contact: unordered pairs $\lbrace i, j\rbrace$ whose positions
/// $p_i$, $p_j$ are closer than the sum of their body radii,
/// $\Vert p_i - p_j\Vert < \rho_i + \rho_j$, or coincide (so point robots, $\rho = 0$, count only at the same position).
///
/// An R-tree of the bodies' bounding boxes, joined with itself, yields the pairs whose boxes
/// meet, so a thousand robots with small bodies cost about $O(n \log n)$, not the $O(n^2)$
/// of comparing every pair (which teams up to 200 robots do: it is faster there).
/// Fails, before anything is
/// counted, if the slices differ in length or a radius is negative or not finite.
///
/// ```
/// use coverage_control::sim::count_contacts;
/// use nalgebra::Point2;
///
/// let p = [Point2::new(0.0, 0.0), Point2::new(0.25, 0.0), Point2::new(1.0, 0.0)];
/// // Bodies of 0.15 m: the first two touch (0.25 < 0.3), the third is clear.
/// assert_eq!(count_contacts(&p, &[0.15; 3])?, 1);
/// // Point robots touch only where they coincide.
/// assert_eq!(count_contacts(&p, &[0.0; 3])?, 0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn count_contacts(positions: &[Point2<f64>], radii: &[f64]) -> Result<usize> {
    if positions.len() != radii.len() {
        return Err(Error::DimensionMismatch {
            what: "body radii".into(),
            expected: positions.len(),
            got: radii.len(),
        });
    }
    for (k, &r) in radii.iter().enumerate() {
        if !(r.is_finite() && r >= 0.0) {
            ensure_non_negative(format!("robot {k} body radius"), r)?;
        }
    }
    Ok(count_valid(positions, radii))
}

/// Teams up to this size compare every pair: below it that beats building a tree
/// (`benches/sim.rs`).
const ALL_PAIRS_UP_TO: usize = 200;

/// [`count_contacts`] for inputs already checked: equal lengths, radii finite and ≥ 0.
pub(crate) fn count_valid(positions: &[Point2<f64>], radii: &[f64]) -> usize {
    let n = positions.len();
    if n <= ALL_PAIRS_UP_TO {
        let mut count = 0;
        for i in 0..n {
            for j in i + 1..n {
                let d = (positions[i] - positions[j]).norm();
                count += usize::from(in_contact(d, radii[i], radii[j]));
            }
        }
        return count;
    }
    // Each robot's box of half-width ρ, padded so that rounding in the box corners cannot
    // drop a touching pair; the exact test below decides.
    let boxes: Vec<_> = positions
        .iter()
        .zip(radii)
        .enumerate()
        .map(|(k, (p, &r))| {
            let pad = r * (1.0 + 1e-9) + 4.0 * f64::EPSILON * p.x.abs().max(p.y.abs());
            let corners = ([p.x - pad, p.y - pad], [p.x + pad, p.y + pad]);
            GeomWithData::new(Rectangle::from_corners(corners.0, corners.1), k)
        })
        .collect();
    let tree = RTree::bulk_load(boxes);
    // Two bodies can touch only if their boxes meet: one traversal of the tree against
    // itself finds those pairs, each in both orders (and every box with itself).
    tree.intersection_candidates_with_other_tree(&tree)
        .filter(|(a, b)| {
            let (i, j) = (a.data, b.data);
            i < j && in_contact((positions[i] - positions[j]).norm(), radii[i], radii[j])
        })
        .count()
}

/// Bodies placed one at a time, for placing robots apart: does a new body touch any placed?
#[cfg(feature = "scenario")]
#[derive(Default)]
pub(crate) struct PlacedBodies {
    tree: RTree<GeomWithData<[f64; 2], f64>>,
    largest: f64,
}

#[cfg(feature = "scenario")]
impl PlacedBodies {
    /// Whether a body of radius `r` (finite, ≥ 0) at `p` would touch a placed one.
    pub fn touches(&self, p: &Point2<f64>, r: f64) -> bool {
        let reach = (r + self.largest) * (1.0 + 1e-9);
        self.tree
            .locate_within_distance([p.x, p.y], reach * reach)
            .any(|b| {
                let d = (p - Point2::new(b.geom()[0], b.geom()[1])).norm();
                in_contact(d, r, b.data)
            })
    }

    /// Places a body of radius `r` at `p`.
    pub fn insert(&mut self, p: &Point2<f64>, r: f64) {
        self.largest = self.largest.max(r);
        self.tree.insert(GeomWithData::new([p.x, p.y], r));
    }
}

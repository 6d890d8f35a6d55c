//! The partitions of a team: Voronoi (V), guaranteed Voronoi (gV) and dual-guaranteed Voronoi
//! (dgV) cells, one per robot in input order.
//!
//! # Definitions
//!
//! For robots with uncertainty disks $D_k = (c_k, r_k)$ in a convex region $S$:
//!
//! - $V_i = \lbrace q \in S : |q - c_i| \le |q - c_j|\ \forall j\rbrace $ (point sites $c_k$);
//! - $gV_i = \lbrace q \in S : |q - c_j| - |q - c_i| \ge r_i + r_j\ \forall j\rbrace $, the points surely
//!   closer to robot i wherever the robots are in their disks; empty as soon as two disks
//!   touch or overlap;
//! - $dgV_i = \lbrace q \in S : |q - c_i| - |q - c_j| \le r_i + r_j\ \forall j\rbrace $, the points that may
//!   be closer to robot i; a robot whose disk meets $D_i$ puts no bound on it.
//!
//! For any true positions $p_k \in D_k$, $gV_i \subseteq V_i(p) \subseteq dgV_i$.
//!
//! # Method
//!
//! All three are computed by one routine, the polar lower envelope of DESIGN.md §3: about
//! $c_i$ every boundary curve (region edge, bisector, hyperbola branch) has the form
//! $\rho_k(\theta) = \kappa_k / (\omega\cdot v_k + \sigma_k)$, and the cell is
//! $\rho \le \min_k \rho_k(\theta)$. Breakpoints are exact (closed-form crossing angles);
//! hyperbolic pieces are sampled in equal steps of the hyperbola's parameter (on each of a few
//! segments), their number chosen in closed form so that every chord's sagitta is at most
//! `tolerance`. Because gV is convex, its chords lie inside it: the
//! computed gV is contained in the exact one. The curved pieces of dgV bound the convex sets it
//! excludes, so its chords lie outside: the computed dgV contains the exact one. Both are
//! within Hausdorff distance `tolerance` of the exact cells. With all radii zero every
//! constraint is a bisector and gV = dgV = V up to rounding.
//!
//! Plain Voronoi cells of a whole team ([`voronoi_cells`]) take a faster exact route: a
//! Delaunay triangulation (`delaunator`) gives each site's neighbours and Voronoi vertices;
//! interior cells come straight from the circumcentres, the others from clipping the region
//! by their neighbours' bisectors. The per-robot [`voronoi_cell`] clips the region by the other
//! sites' bisectors, nearest first.
//!
//! # Pruning
//!
//! Neighbours are visited in increasing distance $d$ from $c_i$ (range queries on a bucket
//! grid rebuilt in place for a team, an R-tree for clustered teams; a sort for one robot)
//! and the visit stops once no later robot can reach the cell
//! built so far, whose farthest point is at distance $R$ from $c_i$: for gV when
//! $(d - r_i - r_{\max})/2 > R$, for dgV when $(d + r_i)/2 > R$, for V when $d/2 > R$. These
//! bounds are the closest approach of each curve to $c_i$, so the pruned cell equals the
//! all-pairs one.
//!
//! # Centres on and off the region
//!
//! A centre must lie in the region (closed; within a relative $10^{-12}$ of the region's
//! size, plus the rounding of its coordinates, of its boundary): otherwise the call fails
//! with [`Error::OutsideRegion`]. Project an estimate first with [`ConvexPolygon::project`].
//! A centre on the boundary is handled exactly (the cell then has the centre as a vertex); a
//! centre accepted just outside (within that tolerance) is taken at its projection for its
//! own gV and dgV cells, whose kernel is then that projection.
//!
//! # Robustness rules
//!
//! - **Coincidence.** Two centres at most a relative $10^{-12}$ of the region's size apart
//!   (plus the rounding of the coordinates) are one point: [`Error::CoincidentRobots`], from
//!   V, gV and dgV, team and per-robot functions alike.
//! - **Nearly coincident robots.** For gV and dgV, two robots closer than a relative
//!   $10^{-8}$ are treated as overlapping disks: no dgV bound between them, empty gV cells.
//!   Both are conservative (gV ⊆ V ⊆ dgV still holds); the crossings of two such robots'
//!   bisector would otherwise be ill-conditioned.
//! - **Tolerance floor.** The arc tolerance used is
//!   $\max(\text{tolerance}, 10^{-10} \times \text{size} + \text{coordinate rounding})$, size the
//!   region's bounding-box diagonal: a smaller request cannot make the work grow without
//!   bound.
//! - **Vertex budget.** A gV or dgV cell needing more than [`MAX_CELL_VERTICES`] vertices
//!   fails with [`Error::InvalidParameter`] naming the tolerance (the outputs are then left
//!   as they were).

use std::ops::ControlFlow;

use nalgebra::Point2;
use rstar::primitives::GeomWithData;
use rstar::{AABB, RTree};

use super::cell::{Cell, CellKind};
use super::constraint::Constraint;
use super::delaunay_voronoi::{
    ClipBuffers, clip_nearest_first, clip_site_nearest_first, voronoi_into,
};
use super::diameter::star_diameter;
use super::disk::Disk;
use super::envelope::Envelope;
use super::point_grid::PointGrid;
use super::polygon::ConvexPolygon;
use crate::error::{Error, Result, ensure_finite_point, ensure_positive};

type IndexedPoint = GeomWithData<[f64; 2], usize>;

/// Reusable workspace for the partitions: envelopes, neighbour lists and clipping buffers.
///
/// The free functions ([`guaranteed_cells`] and so on) each create one; a planner that
/// partitions every step should keep one and call its methods, and use
/// [`guaranteed_and_dual_cells_into`](Partitioner::guaranteed_and_dual_cells_into) to get gV and
/// dgV from a single neighbour search while reusing the output cells' storage.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 2.0))?;
/// let disks = [
///     Disk::new(Point2::new(1.0, 1.0), 0.2)?,
///     Disk::new(Point2::new(3.0, 1.0), 0.1)?,
/// ];
/// let mut partitioner = Partitioner::new();
/// let (mut gv, mut dgv) = (Vec::new(), Vec::new());
/// partitioner.guaranteed_and_dual_cells_into(&region, &disks, 1e-3, &mut gv, &mut dgv)?;
/// assert!(gv[0].area() < 4.0 && dgv[0].area() > 4.0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Default)]
pub struct Partitioner {
    gv: Envelope,
    dgv: Envelope,
    clip: ClipBuffers,
    /// A dgV envelope's breakpoints, for its cell's diameter (see [`emit`](Self::emit)).
    breakpoints: Vec<Point2<f64>>,
    by_distance: Vec<(f64, usize)>,
    /// The team's centres in buckets, for the gV/dgV range queries.
    grid: PointGrid,
    /// Cells of the call before last, filled by the next call and swapped with the caller's
    /// on success (so a failed call leaves the caller's cells as they were).
    spare_gv: Vec<Cell>,
    spare_dgv: Vec<Cell>,
    /// The centres sorted by the team check, kept so that the check allocates nothing.
    check_sorted: Vec<(Point2<f64>, usize)>,
}

/// One team partition's shared, read-only inputs, so each robot's cells can be built by any
/// [`Partitioner`] (the planner's own, or one per thread).
struct Job<'a> {
    region: &'a ConvexPolygon,
    disks: &'a [Disk],
    near: Neighbours<'a>,
    r_max: f64,
    guess: f64,
    tolerance: f64,
    wanted: Wanted,
}

/// Where the team search finds the robots in a window.
#[derive(Clone, Copy)]
enum Neighbours<'a> {
    /// The bucket grid, allocation-free once warm.
    Grid(&'a PointGrid),
    /// An R-tree, for centres so clustered that the grid's buckets would be crowded.
    Tree(&'a RTree<IndexedPoint>),
}

/// A grid bucket holding more centres than this sends the team search to an R-tree: uniform
/// teams hold about one per bucket (ten or so at most for 10,000 robots), while a cluster
/// far from the rest lands in one bucket and would make every query scan all of it.
const CROWDED_BUCKET: usize = 32;

/// Teams smaller than this are partitioned in turn even with the `parallel` feature: below
/// it the fork-join costs more than it spreads.
#[cfg(feature = "parallel")]
const PARALLEL_MIN_ROBOTS: usize = 64;

impl Job<'_> {
    /// Robot `i`'s requested cells, built in `p`'s envelopes.
    fn robot(
        &self,
        p: &mut Partitioner,
        i: usize,
        gv: Option<&mut Cell>,
        dgv: Option<&mut Cell>,
    ) -> Result<()> {
        let mut build = p.start(self.region, self.disks, i, self.r_max, self.wanted, true);
        // Inputs were checked, so this cannot fail; the outputs are complete either way.
        p.feed_from(&mut build, self.disks, self.near, self.guess)?;
        if let Some(cell) = gv {
            p.emit(
                CellKind::Guaranteed,
                build.gv_empty,
                self.tolerance,
                i,
                cell,
            )?;
        }
        if let Some(cell) = dgv {
            p.emit(CellKind::DualGuaranteed, false, self.tolerance, i, cell)?;
            if self.wanted.dgv_diameter {
                p.record_dgv_diameter(cell);
            }
        }
        Ok(())
    }

    /// Every robot's cells, in turn (or on rayon's pool with the `parallel` feature).
    fn run(&self, p: &mut Partitioner, gv: &mut [Cell], dgv: &mut [Cell]) -> Result<()> {
        #[cfg(feature = "parallel")]
        if rayon::current_num_threads() > 1 && self.disks.len() >= PARALLEL_MIN_ROBOTS {
            return self.run_parallel(gv, dgv);
        }
        for i in 0..self.disks.len() {
            self.robot(
                p,
                i,
                self.wanted.gv.then(|| &mut gv[i]),
                self.wanted.dgv.then(|| &mut dgv[i]),
            )?;
        }
        Ok(())
    }

    /// Every robot's cells on rayon's pool, one scratch partitioner per worker; each cell is
    /// a function of the inputs alone, so the result is the sequential one, bit for bit.
    #[cfg(feature = "parallel")]
    fn run_parallel(&self, gv: &mut [Cell], dgv: &mut [Cell]) -> Result<()> {
        use rayon::prelude::*;
        match (self.wanted.gv, self.wanted.dgv) {
            (true, true) => gv
                .par_iter_mut()
                .zip(dgv.par_iter_mut())
                .enumerate()
                .try_for_each_init(Partitioner::new, |p, (i, (g, d))| {
                    self.robot(p, i, Some(g), Some(d))
                }),
            (true, false) => gv
                .par_iter_mut()
                .enumerate()
                .try_for_each_init(Partitioner::new, |p, (i, g)| {
                    self.robot(p, i, Some(g), None)
                }),
            (false, true) => dgv
                .par_iter_mut()
                .enumerate()
                .try_for_each_init(Partitioner::new, |p, (i, d)| {
                    self.robot(p, i, None, Some(d))
                }),
            (false, false) => Ok(()),
        }
    }
}

/// Which cells one envelope pass builds, and whether the dgV cells get their diameters
/// ([`Partitioner::record_dgv_diameter`]) for a caller that will ask for them.
#[derive(Debug, Clone, Copy)]
struct Wanted {
    gv: bool,
    dgv: bool,
    dgv_diameter: bool,
}

impl Wanted {
    const GV: Self = Self {
        gv: true,
        dgv: false,
        dgv_diameter: false,
    };
    const DGV: Self = Self {
        gv: false,
        dgv: true,
        dgv_diameter: false,
    };
    const BOTH: Self = Self {
        gv: true,
        dgv: true,
        dgv_diameter: false,
    };
    /// What Proposition 1 needs: both cells and dgV's diameters.
    const BOUND: Self = Self {
        dgv_diameter: true,
        ..Self::BOTH
    };
}

/// Relative distance under which a centre counts as on the region's boundary.
const BOUNDARY_REL: f64 = 1e-12;

fn boundary_eps(region: &ConvexPolygon) -> f64 {
    region.tolerance(BOUNDARY_REL)
}

/// Relative distance (of the region's size, plus the rounding of its coordinates) under
/// which two centres are one: [`Error::CoincidentRobots`], for V, gV and dgV alike.
pub(crate) const COINCIDENT_REL: f64 = 1e-12;

/// The distance at or under which two centres are coincident.
pub(crate) fn coincident_eps(region: &ConvexPolygon) -> f64 {
    region.tolerance(COINCIDENT_REL)
}

/// Relative distance under which the envelope treats two distinct robots as overlapping
/// disks: no dgV bound from each other, empty gV cells. Both are conservative (dgV only
/// grows, gV only shrinks), and they keep gV ⊆ V ⊆ dgV where the envelope's crossings would
/// lose precision (the bisector of two nearly coincident sites).
pub(crate) const NEAR_REL: f64 = 1e-8;

/// The smallest tolerance used to sample the hyperbolic arcs, relative to the region's size
/// (plus the rounding of its coordinates): a smaller requested tolerance is raised to it.
pub(crate) const TOLERANCE_FLOOR_REL: f64 = 1e-10;

/// The most vertices one gV or dgV cell may have; a tolerance that needs more fails with
/// [`Error::InvalidParameter`] instead of allocating without bound.
pub const MAX_CELL_VERTICES: usize = 1 << 20;

/// Checks a team's centres: non-empty, finite, in the region, pairwise distinct.
fn check_team(
    region: &ConvexPolygon,
    centers: impl ExactSizeIterator<Item = Point2<f64>> + Clone,
    sorted: &mut Vec<(Point2<f64>, usize)>,
) -> Result<()> {
    check_placed(region, centers.clone())?;
    check_distinct_in(region, centers, sorted)
}

/// The first part of [`check_team`]: non-empty, finite, in the region.
pub(crate) fn check_placed(
    region: &ConvexPolygon,
    centers: impl ExactSizeIterator<Item = Point2<f64>>,
) -> Result<()> {
    if centers.len() == 0 {
        return Err(Error::EmptyTeam);
    }
    for (index, c) in centers.enumerate() {
        // The message is only formatted for a bad centre.
        if !(c.x.is_finite() && c.y.is_finite()) {
            ensure_finite_point(format!("robot {index} centre"), &c)?;
        }
        if region.signed_distance_inside(&c) < -boundary_eps(region) {
            return Err(Error::OutsideRegion {
                index,
                x: c.x,
                y: c.y,
            });
        }
    }
    Ok(())
}

/// The second part of [`check_team`]: no two centres within [`coincident_eps`] of each
/// other (the pair reported is the lowest first index, then the lowest second).
pub(crate) fn check_distinct(
    region: &ConvexPolygon,
    centers: impl Iterator<Item = Point2<f64>>,
) -> Result<()> {
    check_distinct_in(region, centers, &mut Vec::new())
}

/// [`check_distinct`] sorting in `sorted` (its storage reused).
fn check_distinct_in(
    region: &ConvexPolygon,
    centers: impl Iterator<Item = Point2<f64>>,
    sorted: &mut Vec<(Point2<f64>, usize)>,
) -> Result<()> {
    let eps = coincident_eps(region);
    sorted.clear();
    sorted.extend(centers.zip(0..));
    sorted.sort_unstable_by(|a, b| a.0.x.total_cmp(&b.0.x).then(a.0.y.total_cmp(&b.0.y)));
    let mut found: Option<(usize, usize, Point2<f64>)> = None;
    for k in 0..sorted.len() {
        let (p, i) = sorted[k];
        for &(q, j) in &sorted[k + 1..] {
            if q.x - p.x > eps {
                break;
            }
            if within(&p, &q, eps) {
                let pair = (i.min(j), i.max(j), if i < j { p } else { q });
                if found.is_none_or(|f| (pair.0, pair.1) < (f.0, f.1)) {
                    found = Some(pair);
                }
            }
        }
    }
    match found {
        Some((first, second, c)) => Err(Error::CoincidentRobots {
            first,
            second,
            x: c.x,
            y: c.y,
        }),
        None => Ok(()),
    }
}

/// Whether `p` and `q` are at most `eps` apart, without squaring the (possibly tiny)
/// difference.
pub(crate) fn within(p: &Point2<f64>, q: &Point2<f64>, eps: f64) -> bool {
    let d = q - p;
    let m = d.amax();
    m <= eps && (m == 0.0 || m * (d / m).norm() <= eps)
}

pub(crate) fn check_index(index: usize, len: usize) -> Result<()> {
    if index >= len {
        return Err(Error::IndexOutOfRange {
            what: "robots".into(),
            index,
            len,
        });
    }
    Ok(())
}

/// The radius of a robot's first team search, about its nearest ring of neighbours
/// (measured best): the neighbours within it are placed in one walk
/// ([`Envelope::settle`]), those beyond one by one.
fn first_ring(region: &ConvexPolygon, robots: usize, r_max: f64) -> f64 {
    2.0 * (region.area() / robots as f64).sqrt() + r_max
}

/// The tolerance checked, and raised to the floor [`TOLERANCE_FLOOR_REL`] of the region.
fn check_tolerance(region: &ConvexPolygon, tolerance: f64) -> Result<f64> {
    Ok(ensure_positive("tolerance", tolerance)?.max(region.tolerance(TOLERANCE_FLOOR_REL)))
}

fn largest_radius(disks: &[Disk]) -> f64 {
    disks.iter().map(Disk::radius).fold(0.0, f64::max)
}

fn point_tree(centers: impl Iterator<Item = Point2<f64>>) -> RTree<IndexedPoint> {
    RTree::bulk_load(
        centers
            .enumerate()
            .map(|(i, c)| GeomWithData::new([c.x, c.y], i))
            .collect(),
    )
}

/// Sorts (distance, index) pairs by distance, ties by index: one order for every caller.
///
/// Distances are norms, never negative (nor −0), and on such floats the bit patterns as
/// integers order as [`f64::total_cmp`] does: one integer comparison per pair.
fn sort_nearest_first(pairs: &mut [(f64, usize)]) {
    pairs.sort_unstable_by_key(|&(d, j)| (u128::from(d.to_bits()) << 64) | j as u128);
}

/// Fills `found` (cleared first) with the robots at distance in `(inner, outer]` from `c`,
/// sorted by (distance, index): consecutive rings give the team nearest first, as one sort
/// of it would.
fn collect_ring(
    near: Neighbours<'_>,
    c: Point2<f64>,
    inner: f64,
    outer: f64,
    found: &mut Vec<(f64, usize)>,
) {
    found.clear();
    let mut keep = |p: Point2<f64>, j: usize| {
        let d = (p - c).norm();
        if d > inner && d <= outer {
            found.push((d, j));
        }
    };
    match near {
        Neighbours::Grid(grid) => grid.for_each_near(c, outer, keep),
        Neighbours::Tree(tree) => {
            let window = AABB::from_corners([c.x - outer, c.y - outer], [c.x + outer, c.y + outer]);
            let _: ControlFlow<()> = tree.locate_in_envelope_int(window, |p| {
                keep(Point2::new(p.geom()[0], p.geom()[1]), p.data);
                ControlFlow::Continue(())
            });
        }
    }
    sort_nearest_first(found);
}

/// State of one robot's envelope build, between [`Partitioner::start`] and its feeds.
#[derive(Debug, Clone, Copy)]
struct Build {
    i: usize,
    ci: Point2<f64>,
    ri: f64,
    r_max: f64,
    prune: bool,
    gv_on: bool,
    dgv_on: bool,
    gv_empty: bool,
    /// Whether [`feed`](Partitioner::feed) stages constraints for one walk
    /// ([`Envelope::settle`]) or inserts them one by one.
    staging: bool,
    /// Robots this close are treated as overlapping disks ([`NEAR_REL`]).
    near: f64,
}

impl Partitioner {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds robot `i`'s envelopes from neighbours visited in increasing distance, stopping
    /// at the pruning bounds, as the team search does (see [`first_ring`]: the same
    /// constraints placed the same way, so the same cells to the bit). Returns whether gVᵢ
    /// is empty (a neighbour's disk meets Dᵢ).
    fn build(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        i: usize,
        r_max: f64,
        neighbours: impl Iterator<Item = (usize, f64)>,
        wanted: Wanted,
    ) -> Result<bool> {
        let ring = first_ring(region, disks.len(), r_max);
        self.build_with(region, disks, i, r_max, neighbours, wanted, true, ring)
    }

    /// [`build`](Self::build), with pruning optional (off: every neighbour is inserted);
    /// the neighbours within `ring` (which must come first) are placed by one walk, the
    /// rest one by one.
    #[allow(clippy::too_many_arguments)]
    fn build_with(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        i: usize,
        r_max: f64,
        neighbours: impl Iterator<Item = (usize, f64)>,
        wanted: Wanted,
        prune: bool,
        ring: f64,
    ) -> Result<bool> {
        let mut build = self.start(region, disks, i, r_max, wanted, prune);
        for (j, d) in neighbours {
            if build.staging && d > ring {
                self.settle();
                build.staging = false;
            }
            match self.feed(&mut build, disks, j, d) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    self.settle();
                    return Err(e);
                }
            }
        }
        self.settle();
        Ok(build.gv_empty)
    }

    /// Resets the requested envelopes to the region about robot `i`'s centre.
    fn start(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        i: usize,
        r_max: f64,
        wanted: Wanted,
        prune: bool,
    ) -> Build {
        let eps = boundary_eps(region);
        // A centre accepted just outside is taken at its projection by the envelope (see
        // `Envelope::reset`): the constraints are built from that point.
        let mut ci = disks[i].center();
        if wanted.gv {
            self.gv.reset(region, ci, eps);
            ci = self.gv.center();
        }
        if wanted.dgv {
            // Both envelopes start as the region seen from the same (possibly moved) centre.
            if wanted.gv {
                self.dgv.reset_like(&self.gv);
            } else {
                self.dgv.reset(region, ci, eps);
            }
            ci = self.dgv.center();
        }
        Build {
            i,
            ci,
            ri: disks[i].radius(),
            r_max,
            prune,
            gv_on: wanted.gv,
            dgv_on: wanted.dgv,
            gv_empty: false,
            staging: true,
            near: region.tolerance(NEAR_REL),
        }
    }

    /// Inserts robot `j`, at distance `d` from the centre; neighbours must come nearest
    /// first. Returns `false` once no robot at distance `d` or more can change the cells.
    #[inline]
    fn feed(&mut self, b: &mut Build, disks: &[Disk], j: usize, d: f64) -> Result<bool> {
        if j == b.i {
            return Ok(true);
        }
        if d == 0.0 {
            return Err(Error::CoincidentRobots {
                first: b.i.min(j),
                second: b.i.max(j),
                x: b.ci.x,
                y: b.ci.y,
            });
        }
        if b.prune {
            b.gv_on = b.gv_on && (d - b.ri - b.r_max) <= 2.0 * self.gv.max_radius();
            b.dgv_on = b.dgv_on && (d + b.ri) <= 2.0 * self.dgv.max_radius();
        }
        if !b.gv_on && !b.dgv_on {
            return Ok(false);
        }
        let (ci, ri) = (b.ci, b.ri);
        let (cj, rj) = (disks[j].center(), disks[j].radius());
        if d <= b.near {
            // Nearly coincident: as if the disks overlapped (conservative for both cells).
            b.gv_empty = b.gv_empty || b.gv_on;
            b.gv_on = false;
            return Ok(true);
        }
        // Both branches of the pair's hyperbola, or neither: the disks touch or overlap, gVᵢ
        // is empty and robot j does not bound dgVᵢ.
        match Constraint::guaranteed_and_dual(&ci, ri, &cj, rj) {
            Some((g, d)) => {
                if b.gv_on {
                    self.gv.add(g, b.staging);
                }
                if b.dgv_on {
                    self.dgv.add(d, b.staging);
                }
            }
            None => {
                b.gv_empty = b.gv_empty || b.gv_on;
                b.gv_on = false;
            }
        }
        Ok(true)
    }

    /// Places what [`feed`](Self::feed) staged in both envelopes.
    fn settle(&mut self) {
        // Walked or inserted one by one, the envelopes are the same.
        let _ = (self.gv.settle(), self.dgv.settle());
    }

    /// A distance beyond which [`feed`](Self::feed) accepts no robot now (nor later: the
    /// envelopes only shrink), with a relative margin over its own tests' rounding.
    fn reach(&self, b: &Build) -> f64 {
        let mut reach = f64::NEG_INFINITY;
        if b.gv_on {
            reach = reach.max(2.0 * self.gv.max_radius() + b.ri + b.r_max);
        }
        if b.dgv_on {
            reach = reach.max(2.0 * self.dgv.max_radius() - b.ri);
        }
        reach * (1.0 + 1e-9) + 1e-300
    }

    /// Feeds robot `i`'s neighbours from the team's grid or tree, nearest first (ties by index, as
    /// [`sort_by_distance`](Self::sort_by_distance)), stopping at the pruning bounds.
    ///
    /// Range queries replace a nearest-neighbour search: the robots within `guess` (the
    /// [`first_ring`], placed by one walk per envelope), then, while the envelopes still
    /// reach farther, the next annulus out to the current [`reach`](Self::reach) (beyond
    /// which nothing can be accepted any more) or to twice the radius searched so far,
    /// whichever is nearer, its robots inserted one by one.
    fn feed_from(
        &mut self,
        b: &mut Build,
        disks: &[Disk],
        near: Neighbours<'_>,
        guess: f64,
    ) -> Result<()> {
        let mut inner = 0.0;
        let mut outer = guess;
        loop {
            self.collect_between(near, b.ci, inner, outer);
            let order = std::mem::take(&mut self.by_distance);
            let mut go_on = true;
            for &(d, j) in &order {
                match self.feed(b, disks, j, d) {
                    Ok(true) => {}
                    Ok(false) => {
                        go_on = false;
                        break;
                    }
                    Err(e) => {
                        self.by_distance = order;
                        self.settle();
                        return Err(e);
                    }
                }
            }
            self.by_distance = order;
            // The first ring is placed by one walk; the few robots of later rings that can
            // still cut the cells go in one by one.
            self.settle();
            b.staging = false;
            let reach = self.reach(b);
            if !go_on || reach <= outer {
                return Ok(());
            }
            // Grow by at most a factor two: early on the reach can far exceed what the
            // next few neighbours leave of it.
            (inner, outer) = (outer, reach.min(2.0 * outer));
        }
    }

    /// Fills `by_distance` with the robots at distance in `(inner, outer]` from `c`, sorted
    /// by (distance, index).
    fn collect_between(&mut self, near: Neighbours<'_>, c: Point2<f64>, inner: f64, outer: f64) {
        collect_ring(near, c, inner, outer, &mut self.by_distance);
    }

    /// Fills `by_distance` with every robot but `i` (whose centre is `ci`), nearest first.
    fn sort_by_distance(
        &mut self,
        centers: impl Iterator<Item = Point2<f64>>,
        ci: Point2<f64>,
        i: usize,
    ) {
        self.by_distance.clear();
        self.by_distance.extend(
            centers
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(j, c)| ((c - ci).norm(), j)),
        );
        sort_nearest_first(&mut self.by_distance);
    }

    /// Writes the requested cells of robot `i` after [`build`](Self::build); fails with
    /// [`Error::InvalidParameter`] (naming the tolerance) if the cell would need more than
    /// [`MAX_CELL_VERTICES`] vertices.
    fn emit(
        &mut self,
        kind: CellKind,
        gv_empty: bool,
        tolerance: f64,
        i: usize,
        cell: &mut Cell,
    ) -> Result<()> {
        let (env, empty) = match kind {
            CellKind::DualGuaranteed => (&mut self.dgv, false),
            _ => (&mut self.gv, gv_empty),
        };
        let vertices = cell.reset(kind, env.center());
        if !empty && !env.polygon(tolerance, MAX_CELL_VERTICES, vertices) {
            vertices.clear();
            return Err(Error::InvalidParameter {
                name: "tolerance".into(),
                reason: format!(
                    "{tolerance:e} needs more than {MAX_CELL_VERTICES} vertices for robot {i}'s \
                     {} cell; use a larger arc tolerance",
                    if kind == CellKind::DualGuaranteed {
                        "dgV"
                    } else {
                        "gV"
                    }
                ),
            });
        }
        Ok(())
    }

    /// Records in `cell`, just [`emit`](Self::emit)ted from the dgV envelope, its diameter.
    /// A dgV side bulges towards the centre (its chords lie on the neighbour's convex side),
    /// so a point sampled inside it lies in the triangle of its piece's ends and the centre,
    /// and is no hull vertex: the diameter is the breakpoints'.
    fn record_dgv_diameter(&mut self, cell: &mut Cell) {
        self.dgv.breakpoints_into(&mut self.breakpoints);
        cell.set_diameter(star_diameter(&self.breakpoints, &self.dgv.center()));
    }

    /// The Voronoi cells of point sites, one per site in input order.
    ///
    /// Exact (to rounding): a Delaunay triangulation (`delaunator`) gives each site's
    /// neighbours; an interior site whose Voronoi vertices (its triangles' circumcentres) all
    /// lie in the region takes that polygon, every other cell is the region clipped by its
    /// neighbours' bisectors. The triangulation is checked, and edges left not Delaunay are
    /// flipped, with exact predicates (`robust`); sites it cannot take (some nearly
    /// coincident) are clipped by their nearest sites' bisectors instead (an R-tree search,
    /// exactly pruned).
    ///
    /// The partitioner keeps its last triangulation: when the next call has as many sites,
    /// moved a little (a team's next step), the exact checks and a few flips repair it
    /// (moving the sites there in shorter steps where a triangle would turn over on the way),
    /// and only if that fails is a new one made. The cells are the same bits either way.
    /// Errors: [`Error::EmptyTeam`], [`Error::NonFinite`], [`Error::OutsideRegion`],
    /// [`Error::CoincidentRobots`].
    ///
    /// To reuse the cells' storage from call to call, use
    /// [`voronoi_cells_into`](Self::voronoi_cells_into).
    pub fn voronoi_cells(
        &mut self,
        region: &ConvexPolygon,
        sites: &[Point2<f64>],
    ) -> Result<Vec<Cell>> {
        let mut out = Vec::new();
        self.voronoi_cells_into(region, sites, &mut out)?;
        Ok(out)
    }

    /// The Voronoi cells of point sites as [`voronoi_cells`](Self::voronoi_cells) computes
    /// them, written into `out` (resized to the sites, each existing cell's vertex storage
    /// reused), for a caller that partitions every step.
    ///
    /// On error `out` is left as it was. Errors as for
    /// [`voronoi_cells`](Self::voronoi_cells).
    ///
    /// ```
    /// use coverage_control::geometry::{ConvexPolygon, Partitioner};
    /// use nalgebra::Point2;
    ///
    /// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 2.0))?;
    /// let square = [(0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5)].map(|(x, y)| Point2::new(x, y));
    /// let mut partitioner = Partitioner::new();
    /// let mut cells = Vec::new();
    /// partitioner.voronoi_cells_into(&region, &square, &mut cells)?;
    /// assert!(cells.iter().all(|c| (c.area() - 1.0).abs() < 1e-12));
    /// // The next step, one robot short, refills the same cells.
    /// partitioner.voronoi_cells_into(&region, &square[..3], &mut cells)?;
    /// let total: f64 = cells.iter().map(|c| c.area()).sum();
    /// assert!(cells.len() == 3 && (total - 4.0).abs() < 1e-12);
    /// // A failed call (a site outside the region) leaves them as they were.
    /// let before = cells.clone();
    /// assert!(partitioner.voronoi_cells_into(&region, &[Point2::new(3.0, 1.0)], &mut cells).is_err());
    /// assert_eq!(cells, before);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn voronoi_cells_into(
        &mut self,
        region: &ConvexPolygon,
        sites: &[Point2<f64>],
        out: &mut Vec<Cell>,
    ) -> Result<()> {
        // Distinctness is checked by the triangulation itself (a repeated site is in none of
        // its triangles), so the sort of `check_team` only runs when that happens.
        check_placed(region, sites.iter().copied())?;
        if voronoi_into(region, sites, &mut self.clip, out) {
            return Ok(());
        }
        // Repeated sites: report them. Nearly coincident ones: plain clipping.
        check_distinct(region, sites.iter().copied())?;
        let tree = point_tree(sites.iter().copied());
        clip_nearest_first(region, sites, &tree, &mut self.clip, out);
        Ok(())
    }

    /// Team-level envelope cells, gV or dgV, neighbours from the bucket grid.
    fn envelope_cells(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        wanted: Wanted,
    ) -> Result<Vec<Cell>> {
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        self.pair_into(region, disks, tolerance, wanted, &mut gv, &mut dgv)?;
        Ok(if wanted.gv { gv } else { dgv })
    }

    /// The guaranteed Voronoi cells, one per disk in input order.
    ///
    /// Each computed cell lies inside the exact gVᵢ and within Hausdorff distance `tolerance` of
    /// it (the tolerance raised to its floor, see the module's robustness rules). A robot
    /// whose disk touches or overlaps another's gets an empty cell. Errors:
    /// [`Error::EmptyTeam`], [`Error::NonFinite`] / [`Error::NonPositive`] for the tolerance,
    /// [`Error::OutsideRegion`], [`Error::CoincidentRobots`], [`Error::InvalidParameter`]
    /// when a cell would need more than [`MAX_CELL_VERTICES`] vertices.
    pub fn guaranteed_cells(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
    ) -> Result<Vec<Cell>> {
        self.envelope_cells(region, disks, tolerance, Wanted::GV)
    }

    /// The dual-guaranteed Voronoi cells, one per disk in input order.
    ///
    /// Each computed cell contains the exact dgVᵢ and lies within Hausdorff distance
    /// `tolerance` of it. Errors as for [`guaranteed_cells`](Self::guaranteed_cells).
    pub fn dual_guaranteed_cells(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
    ) -> Result<Vec<Cell>> {
        self.envelope_cells(region, disks, tolerance, Wanted::DGV)
    }

    /// The guaranteed Voronoi cells as [`guaranteed_cells`](Self::guaranteed_cells) computes
    /// them, written into `out` (resized to the team), reusing the vertex storage of the
    /// cells of the call before last: in steady state no cell allocates. On error `out` is
    /// left as it was.
    ///
    /// ```
    /// use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner};
    /// use nalgebra::Point2;
    ///
    /// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(4.0, 2.0))?;
    /// let disks = [Disk::new(Point2::new(1.0, 1.0), 0.2)?, Disk::new(Point2::new(3.0, 1.0), 0.1)?];
    /// let mut partitioner = Partitioner::new();
    /// let mut cells = Vec::new();
    /// for _ in 0..3 {
    ///     partitioner.guaranteed_cells_into(&region, &disks, 1e-6, &mut cells)?;
    /// }
    /// assert_eq!(cells, partitioner.guaranteed_cells(&region, &disks, 1e-6)?);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn guaranteed_cells_into(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        out: &mut Vec<Cell>,
    ) -> Result<()> {
        self.pair_into(region, disks, tolerance, Wanted::GV, out, &mut Vec::new())
    }

    /// The dual-guaranteed Voronoi cells as
    /// [`dual_guaranteed_cells`](Self::dual_guaranteed_cells) computes them, written into
    /// `out` as [`guaranteed_cells_into`](Self::guaranteed_cells_into) writes gV.
    pub fn dual_guaranteed_cells_into(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        out: &mut Vec<Cell>,
    ) -> Result<()> {
        self.pair_into(region, disks, tolerance, Wanted::DGV, &mut Vec::new(), out)
    }

    /// gV and dgV cells of every robot from one neighbour search per robot, written into
    /// `gv` and `dgv` (resized to the team). The cells are built in the workspace's spare
    /// vectors (the caller's cells of the call before) and swapped in once all are done, so
    /// vertex storage is reused from call to call.
    ///
    /// On error both vectors are left as they were.
    pub fn guaranteed_and_dual_cells_into(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        gv: &mut Vec<Cell>,
        dgv: &mut Vec<Cell>,
    ) -> Result<()> {
        self.pair_into(region, disks, tolerance, Wanted::BOTH, gv, dgv)
    }

    /// [`guaranteed_and_dual_cells_into`](Self::guaranteed_and_dual_cells_into), with each dgV
    /// cell's diameter recorded as it is built (a planner's Proposition 1 bound asks every
    /// one of them; other callers would pay for diameters they may not use).
    pub(crate) fn guaranteed_and_dual_cells_for_bound_into(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        gv: &mut Vec<Cell>,
        dgv: &mut Vec<Cell>,
    ) -> Result<()> {
        self.pair_into(region, disks, tolerance, Wanted::BOUND, gv, dgv)
    }

    fn pair_into(
        &mut self,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        wanted: Wanted,
        gv: &mut Vec<Cell>,
        dgv: &mut Vec<Cell>,
    ) -> Result<()> {
        check_team(
            region,
            disks.iter().map(Disk::center),
            &mut self.check_sorted,
        )?;
        let tolerance = check_tolerance(region, tolerance)?;
        let n = disks.len();
        let r_max = largest_radius(disks);
        // The grid is rebuilt in place (no allocation once warm) and lent to the job.
        let mut grid = std::mem::take(&mut self.grid);
        grid.rebuild(disks.iter().map(Disk::center));
        let tree = (grid.largest_bucket() > CROWDED_BUCKET)
            .then(|| point_tree(disks.iter().map(Disk::center)));
        let near = match &tree {
            Some(tree) => Neighbours::Tree(tree),
            None => Neighbours::Grid(&grid),
        };
        // The cells are built in the spare vectors (the caller's cells of the call before
        // last) and swapped in only once all are done: a failed call (a tolerance that needs
        // too many vertices) leaves the caller's cells as they were.
        let mut new_gv = std::mem::take(&mut self.spare_gv);
        let mut new_dgv = std::mem::take(&mut self.spare_dgv);
        let blank = |k| Cell::empty(k, Point2::origin());
        if wanted.gv {
            new_gv.resize_with(n, || blank(CellKind::Guaranteed));
        }
        if wanted.dgv {
            new_dgv.resize_with(n, || blank(CellKind::DualGuaranteed));
        }
        let job = Job {
            region,
            disks,
            near,
            r_max,
            guess: first_ring(region, n, r_max),
            tolerance,
            wanted,
        };
        let result = job.run(self, &mut new_gv, &mut new_dgv);
        if result.is_ok() {
            if wanted.gv {
                std::mem::swap(gv, &mut new_gv);
            }
            if wanted.dgv {
                std::mem::swap(dgv, &mut new_dgv);
            }
        }
        self.spare_gv = new_gv;
        self.spare_dgv = new_dgv;
        self.grid = grid;
        result
    }

    /// Robot `i`'s cell of one kind from only the robots that can affect it, found by sorting
    /// the team by distance from robot `i`.
    fn one_cell(
        &mut self,
        i: usize,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
        kind: CellKind,
    ) -> Result<Cell> {
        check_index(i, disks.len())?;
        check_team(
            region,
            disks.iter().map(Disk::center),
            &mut self.check_sorted,
        )?;
        let tolerance = check_tolerance(region, tolerance)?;
        self.sort_by_distance(disks.iter().map(Disk::center), disks[i].center(), i);
        let order = std::mem::take(&mut self.by_distance);
        let wanted = match kind {
            CellKind::DualGuaranteed => Wanted::DGV,
            _ => Wanted::GV,
        };
        let built = self.build(
            region,
            disks,
            i,
            largest_radius(disks),
            order.iter().map(|&(d, j)| (j, d)),
            wanted,
        );
        self.by_distance = order;
        let gv_empty = built?;
        let mut cell = Cell::empty(kind, disks[i].center());
        self.emit(kind, gv_empty, tolerance, i, &mut cell)?;
        if kind == CellKind::DualGuaranteed {
            // Next to sorting the whole team, the diameter costs nothing here.
            self.record_dgv_diameter(&mut cell);
        }
        Ok(cell)
    }

    /// The Voronoi cells of the sites that `wanted` picks, into `out` (one cell per site, the
    /// others left empty), each as [`voronoi_cell`](Self::voronoi_cell) computes it: the same
    /// bisectors in the same nearest-first order, so the same cell to the bit, with the
    /// neighbours found in the bucket grid ring by ring instead of by sorting the whole team.
    /// A team too clustered for the grid gets [`voronoi_cells_into`](Self::voronoi_cells_into)
    /// instead. For a planner's fallback, on the centres of a partition that succeeded
    /// (checked already).
    pub(crate) fn voronoi_cells_where_into(
        &mut self,
        region: &ConvexPolygon,
        sites: &[Point2<f64>],
        wanted: impl Fn(usize) -> bool,
        out: &mut Vec<Cell>,
    ) -> Result<()> {
        let mut grid = std::mem::take(&mut self.grid);
        grid.rebuild(sites.iter().copied());
        if grid.largest_bucket() > CROWDED_BUCKET {
            self.grid = grid;
            return self.voronoi_cells_into(region, sites, out);
        }
        let guess = first_ring(region, sites.len(), 0.0);
        let mut ring = std::mem::take(&mut self.by_distance);
        out.resize_with(sites.len(), || {
            Cell::empty(CellKind::Voronoi, Point2::origin())
        });
        for (i, cell) in out.iter_mut().enumerate() {
            let vertices = cell.reset(CellKind::Voronoi, sites[i]);
            if !wanted(i) {
                continue;
            }
            // Every site lies within `far` of this one: the ring reaching it is the last.
            let far = grid.farthest_from(&sites[i]) * (1.0 + 1e-9);
            let (mut inner, mut outer, mut next, mut last) = (0.0, guess, 0, false);
            ring.clear();
            let nearest = std::iter::from_fn(|| {
                loop {
                    if let Some(&(d, j)) = ring.get(next) {
                        next += 1;
                        return Some((j, d * d));
                    }
                    if last {
                        return None;
                    }
                    collect_ring(Neighbours::Grid(&grid), sites[i], inner, outer, &mut ring);
                    (next, last) = (0, outer >= far);
                    (inner, outer) = (outer, 2.0 * outer);
                }
            });
            clip_site_nearest_first(region, sites, i, nearest, &mut self.clip, vertices);
        }
        self.by_distance = ring;
        self.grid = grid;
        Ok(())
    }

    /// Robot `i`'s Voronoi cell: the region clipped by the bisectors of the other sites,
    /// nearest first, stopping once a site is too far to cut it (exactly pruned, and exact
    /// to rounding even for nearly coincident sites, like the team route's fallback).
    pub fn voronoi_cell(
        &mut self,
        i: usize,
        region: &ConvexPolygon,
        sites: &[Point2<f64>],
    ) -> Result<Cell> {
        check_index(i, sites.len())?;
        check_team(region, sites.iter().copied(), &mut self.check_sorted)?;
        self.sort_by_distance(sites.iter().copied(), sites[i], i);
        let nearest = self.by_distance.iter().map(|&(d, j)| (j, d * d));
        let mut vertices = Vec::new();
        clip_site_nearest_first(region, sites, i, nearest, &mut self.clip, &mut vertices);
        Ok(Cell::from_star_polygon(
            CellKind::Voronoi,
            sites[i],
            vertices,
        ))
    }

    /// Robot `i`'s guaranteed Voronoi cell, using only the robots that can bound it.
    pub fn guaranteed_cell(
        &mut self,
        i: usize,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
    ) -> Result<Cell> {
        self.one_cell(i, region, disks, tolerance, CellKind::Guaranteed)
    }

    /// Robot `i`'s dual-guaranteed Voronoi cell, using only the robots that can bound it.
    pub fn dual_guaranteed_cell(
        &mut self,
        i: usize,
        region: &ConvexPolygon,
        disks: &[Disk],
        tolerance: f64,
    ) -> Result<Cell> {
        self.one_cell(i, region, disks, tolerance, CellKind::DualGuaranteed)
    }
}

/// The Voronoi cells of point `sites` in `region`, one per site in input order.
///
/// See [`Partitioner::voronoi_cells`] for the method and the errors.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, voronoi_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let cells = voronoi_cells(&region, &[Point2::new(0.5, 0.5), Point2::new(1.5, 0.5)])?;
/// assert!((cells[0].area() - 1.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn voronoi_cells(region: &ConvexPolygon, sites: &[Point2<f64>]) -> Result<Vec<Cell>> {
    Partitioner::new().voronoi_cells(region, sites)
}

/// The guaranteed Voronoi cells of `disks` in `region`, one per disk in input order, with
/// hyperbolic boundaries sampled to within `tolerance`.
///
/// See [`Partitioner::guaranteed_cells`] for the guarantee and the errors.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, guaranteed_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let disks = [Disk::new(Point2::new(0.5, 0.5), 0.1)?, Disk::new(Point2::new(1.5, 0.5), 0.1)?];
/// let cells = guaranteed_cells(&region, &disks, 1e-4)?;
/// // The gap between the cells is 2a = 0.2 wide on the axis.
/// assert!(cells[0].contains(&Point2::new(0.89, 0.5)) && !cells[0].contains(&Point2::new(0.91, 0.5)));
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn guaranteed_cells(
    region: &ConvexPolygon,
    disks: &[Disk],
    tolerance: f64,
) -> Result<Vec<Cell>> {
    Partitioner::new().guaranteed_cells(region, disks, tolerance)
}

/// The dual-guaranteed Voronoi cells of `disks` in `region`, one per disk in input order, with
/// hyperbolic boundaries sampled to within `tolerance`.
///
/// See [`Partitioner::dual_guaranteed_cells`] for the guarantee and the errors.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, dual_guaranteed_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let disks = [Disk::new(Point2::new(0.5, 0.5), 0.1)?, Disk::new(Point2::new(1.5, 0.5), 0.1)?];
/// let cells = dual_guaranteed_cells(&region, &disks, 1e-4)?;
/// assert!(cells[0].contains(&Point2::new(1.09, 0.5)) && !cells[0].contains(&Point2::new(1.11, 0.5)));
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn dual_guaranteed_cells(
    region: &ConvexPolygon,
    disks: &[Disk],
    tolerance: f64,
) -> Result<Vec<Cell>> {
    Partitioner::new().dual_guaranteed_cells(region, disks, tolerance)
}

/// Site `i`'s Voronoi cell from only the sites that bound it. Fails with
/// [`Error::IndexOutOfRange`] for a bad `i`, otherwise as [`voronoi_cells`].
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, voronoi_cell};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let cell = voronoi_cell(1, &region, &[Point2::new(0.5, 0.5), Point2::new(1.5, 0.5)])?;
/// assert!((cell.area() - 1.0).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn voronoi_cell(i: usize, region: &ConvexPolygon, sites: &[Point2<f64>]) -> Result<Cell> {
    Partitioner::new().voronoi_cell(i, region, sites)
}

/// Robot `i`'s guaranteed Voronoi cell from only the robots that can bound it, as robot `i`
/// would compute it on board. Equal to entry `i` of [`guaranteed_cells`].
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, guaranteed_cell};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let disks = [Disk::new(Point2::new(0.5, 0.5), 0.1)?, Disk::new(Point2::new(1.5, 0.5), 0.1)?];
/// let cell = guaranteed_cell(0, &region, &disks, 1e-4)?;
/// assert!(cell.area() < 1.0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn guaranteed_cell(
    i: usize,
    region: &ConvexPolygon,
    disks: &[Disk],
    tolerance: f64,
) -> Result<Cell> {
    Partitioner::new().guaranteed_cell(i, region, disks, tolerance)
}

/// Robot `i`'s dual-guaranteed Voronoi cell from only the robots that can bound it. Equal to
/// entry `i` of [`dual_guaranteed_cells`].
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, dual_guaranteed_cell};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let disks = [Disk::new(Point2::new(0.5, 0.5), 0.1)?, Disk::new(Point2::new(1.5, 0.5), 0.1)?];
/// let cell = dual_guaranteed_cell(0, &region, &disks, 1e-4)?;
/// assert!(cell.area() > 1.0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn dual_guaranteed_cell(
    i: usize,
    region: &ConvexPolygon,
    disks: &[Disk],
    tolerance: f64,
) -> Result<Cell> {
    Partitioner::new().dual_guaranteed_cell(i, region, disks, tolerance)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sites for the picked-cells test: uniform, on a lattice (ties everywhere) or with 40 in
    /// a cluster that crowds one grid bucket.
    fn layout_sites(n: usize, seed: u64, layout: usize) -> Vec<Point2<f64>> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        match layout {
            0 => (0..n)
                .map(|_| Point2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0)))
                .collect(),
            1 => {
                let k = (n as f64).sqrt().ceil() as usize;
                let step = 10.0 / k as f64;
                (0..n)
                    .map(|m| {
                        Point2::new((0.5 + (m % k) as f64) * step, (0.5 + (m / k) as f64) * step)
                    })
                    .collect()
            }
            _ => {
                (0..40)
                    .map(|m| Point2::new(3.0 + 1e-3 * (m % 7) as f64, 3.0 + 1e-3 * (m / 7) as f64))
                    .chain((0..n).map(|_| {
                        Point2::new(rng.random_range(5.0..10.0), rng.random_range(0.0..10.0))
                    }))
                    .collect()
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]
        /// The cells picked from the grid are the one-cell route's to the bit (uniform and
        /// lattice teams, ties included), those not picked are empty, and a team that crowds
        /// the grid gets the team route's cells.
        #[test]
        fn picked_voronoi_cells_are_the_one_cell_routes(
            n in 1usize..70,
            seed in 0u64..1_000,
            layout in 0usize..3,
            mask in proptest::prelude::any::<u64>(),
        ) {
            let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap();
            let sites = layout_sites(n, seed, layout);
            let wanted = |i: usize| i >= 64 || mask >> i & 1 == 1;
            let mut p = Partitioner::new();
            let mut picked = vec![Cell::empty(CellKind::Guaranteed, Point2::new(1.0, 1.0)); 3];
            p.voronoi_cells_where_into(&region, &sites, wanted, &mut picked).unwrap();
            proptest::prop_assert_eq!(picked.len(), sites.len());
            let mut grid = PointGrid::default();
            grid.rebuild(sites.iter().copied());
            if grid.largest_bucket() > CROWDED_BUCKET {
                let mut team = Vec::new();
                p.voronoi_cells_into(&region, &sites, &mut team).unwrap();
                proptest::prop_assert_eq!(&picked, &team);
            } else {
                for (i, cell) in picked.iter().enumerate() {
                    if wanted(i) {
                        proptest::prop_assert_eq!(cell, &p.voronoi_cell(i, &region, &sites).unwrap());
                    } else {
                        proptest::prop_assert!(cell.is_empty() && cell.kind() == CellKind::Voronoi);
                    }
                }
            }
        }
    }

    proptest::proptest! {
        /// The integer-key sort orders non-negative distances (zero, subnormal, huge,
        /// infinite, with ties) as `total_cmp` then the index does.
        #[test]
        fn nearest_first_matches_total_cmp(
            pairs in proptest::collection::vec(
                (proptest::prop_oneof![
                    proptest::prelude::Just(0.0),
                    proptest::prelude::Just(f64::INFINITY),
                    proptest::prelude::Just(f64::MIN_POSITIVE / 4.0),
                    0.0..1e300f64,
                    0.0..2.0f64,
                ], 0..8usize),
                0..40,
            )
        ) {
            let mut fast = pairs.clone();
            sort_nearest_first(&mut fast);
            let mut reference = pairs;
            reference.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let bits = |v: &[(f64, usize)]| v.iter().map(|p| (p.0.to_bits(), p.1)).collect::<Vec<_>>();
            proptest::prop_assert_eq!(bits(&fast), bits(&reference));
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// The diameter a dgV cell gets from its breakpoints is its outline's, to the bit,
        /// at coarse and fine tolerances, with radii from 0 (straight sides) up, and for
        /// centres on the region's boundary (open envelopes).
        #[test]
        fn dgv_diameters_from_breakpoints_are_the_outlines(
            n in 2usize..40,
            seed in 0u64..1_000,
            tolerance in proptest::prop_oneof![
                proptest::prelude::Just(1e-6),
                proptest::prelude::Just(5e-3),
                proptest::prelude::Just(0.5),
            ],
            on_boundary in proptest::prelude::any::<bool>(),
        ) {
            let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap();
            let mut disks = team(n, seed);
            if on_boundary {
                disks[0] = Disk::new(Point2::new(0.0, disks[0].center().y), 0.1).unwrap();
            }
            let mut p = Partitioner::new();
            let (mut gv, mut dgv) = (Vec::new(), Vec::new());
            if p.guaranteed_and_dual_cells_for_bound_into(&region, &disks, tolerance, &mut gv, &mut dgv).is_err() {
                return Ok(()); // two random centres too close
            }
            for (i, cell) in dgv.iter().enumerate() {
                let outline = star_diameter(cell.vertices(), &cell.kernel());
                proptest::prop_assert_eq!(cell.diameter().to_bits(), outline.to_bits(), "robot {}", i);
                let one = p.dual_guaranteed_cell(i, &region, &disks, tolerance).unwrap();
                proptest::prop_assert_eq!(one.diameter().to_bits(), outline.to_bits());
            }
        }
    }

    fn team(n: usize, seed: u64) -> Vec<Disk> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut out = Vec::new();
        while out.len() < n {
            let c = Point2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0));
            let r = rng.random_range(0.0..0.3);
            out.push(Disk::new(c, r).unwrap());
        }
        out
    }

    fn all_pairs(
        p: &mut Partitioner,
        region: &ConvexPolygon,
        disks: &[Disk],
        i: usize,
        wanted: Wanted,
    ) -> bool {
        // No pruning: every robot, in input order.
        let ci = disks[i].center();
        let all: Vec<(usize, f64)> = (0..disks.len())
            .map(|j| (j, (disks[j].center() - ci).norm()))
            .collect();
        p.build_with(
            region,
            disks,
            i,
            0.0,
            all.into_iter(),
            wanted,
            false,
            f64::INFINITY,
        )
        .unwrap()
    }

    /// Team cells against all-pairs cells, robot by robot, and against the per-robot calls.
    fn assert_team_matches_all_pairs(region: &ConvexPolygon, disks: &[Disk], tol: f64) {
        let mut p = Partitioner::new();
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        p.guaranteed_and_dual_cells_into(region, disks, tol, &mut gv, &mut dgv)
            .unwrap();
        for i in 0..disks.len() {
            let empty = all_pairs(&mut p, region, disks, i, Wanted::BOTH);
            let mut a = Cell::empty(CellKind::Guaranteed, Point2::origin());
            let mut b = Cell::empty(CellKind::DualGuaranteed, Point2::origin());
            p.emit(CellKind::Guaranteed, empty, tol, i, &mut a).unwrap();
            p.emit(CellKind::DualGuaranteed, false, tol, i, &mut b)
                .unwrap();
            assert!((a.area() - gv[i].area()).abs() < 1e-9, "gV {i}");
            assert!((b.area() - dgv[i].area()).abs() < 1e-9, "dgV {i}");
            // Same neighbours in the same order: identical cells.
            assert_eq!(p.guaranteed_cell(i, region, disks, tol).unwrap(), gv[i]);
            assert_eq!(
                p.dual_guaranteed_cell(i, region, disks, tol).unwrap(),
                dgv[i]
            );
        }
    }

    #[test]
    fn sparse_and_clustered_teams_need_wider_searches_and_stay_exact() {
        // A tight cluster and a few far robots: the first range query (sized by the mean
        // spacing) misses the far robots' neighbours, so the search widens in annuli.
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(40.0, 40.0)).unwrap();
        let mut disks = team(40, 11);
        for (x, y, r) in [
            (35.0, 35.0, 0.2),
            (38.0, 2.0, 0.0),
            (20.0, 39.0, 0.5),
            (1.0, 30.0, 0.1),
        ] {
            disks.push(Disk::new(Point2::new(x, y), r).unwrap());
        }
        assert_team_matches_all_pairs(&region, &disks, 1e-3);
        // 120 robots in one 1 × 1 corner and the far four: one grid bucket would hold the
        // whole cluster, so the search takes the R-tree.
        let mut cluster: Vec<Disk> = team(120, 12)
            .into_iter()
            .map(|d| Disk::new(d.center() * 0.1, 0.1 * d.radius()).unwrap())
            .collect();
        cluster.extend_from_slice(&disks[40..]);
        let mut grid = PointGrid::default();
        grid.rebuild(cluster.iter().map(Disk::center));
        assert!(grid.largest_bucket() > CROWDED_BUCKET);
        assert_team_matches_all_pairs(&region, &cluster, 1e-3);
        // Overlapping disks everywhere: dgV cells reach far, gV cells are empty.
        let small = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(3.0, 3.0)).unwrap();
        let crowded: Vec<Disk> = team(30, 5)
            .into_iter()
            .map(|d| Disk::new(d.center() * 0.3, 0.4).unwrap())
            .collect();
        assert_team_matches_all_pairs(&small, &crowded, 1e-3);
    }

    #[test]
    fn pruned_cells_equal_all_pairs_cells() {
        let region =
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap();
        let disks = team(60, 7);
        let tol = 1e-3;
        let mut p = Partitioner::new();
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        p.guaranteed_and_dual_cells_into(&region, &disks, tol, &mut gv, &mut dgv)
            .unwrap();
        for i in 0..disks.len() {
            let empty = all_pairs(&mut p, &region, &disks, i, Wanted::BOTH);
            let mut a = Cell::empty(CellKind::Guaranteed, Point2::origin());
            let mut b = Cell::empty(CellKind::DualGuaranteed, Point2::origin());
            p.emit(CellKind::Guaranteed, empty, tol, i, &mut a).unwrap();
            p.emit(CellKind::DualGuaranteed, false, tol, i, &mut b)
                .unwrap();
            assert!((a.area() - gv[i].area()).abs() < 1e-9, "gV {i}");
            assert!((b.area() - dgv[i].area()).abs() < 1e-9, "dgV {i}");
            assert_eq!(a.vertices().len(), gv[i].vertices().len());
        }
    }
}

#[cfg(all(test, feature = "parallel"))]
mod parallel_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// gV + dgV, gV alone and dgV alone for `disks`, in a rayon pool of `threads` threads.
    fn partitions(threads: usize, disks: &[Disk]) -> [Vec<Cell>; 4] {
        let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(20.0, 20.0))
            .expect("a square");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        pool.install(|| {
            let mut p = Partitioner::new();
            let (mut gv, mut dgv) = (Vec::new(), Vec::new());
            p.guaranteed_and_dual_cells_into(&region, disks, 1e-3, &mut gv, &mut dgv)
                .expect("both");
            let gv_alone = p.guaranteed_cells(&region, disks, 1e-3).expect("gV");
            let dgv_alone = p.dual_guaranteed_cells(&region, disks, 1e-3).expect("dgV");
            [gv, dgv, gv_alone, dgv_alone]
        })
    }

    #[test]
    fn parallel_partitions_equal_sequential_ones() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let disks: Vec<Disk> = (0..300)
            .map(|_| {
                let c = Point2::new(rng.random_range(0.0..20.0), rng.random_range(0.0..20.0));
                Disk::new(c, rng.random_range(0.0..0.4)).expect("a disk")
            })
            .collect();
        assert!(disks.len() >= PARALLEL_MIN_ROBOTS);
        // One thread takes the sequential loop; three take rayon's.
        let sequential = partitions(1, &disks);
        let parallel = partitions(3, &disks);
        assert_eq!(sequential, parallel);
        assert!(
            sequential[0].iter().any(Cell::is_empty),
            "some disks overlap"
        );
        assert!(sequential[1].iter().all(|c| !c.is_empty()));
    }
}

//! Power diagrams (Laguerre–Voronoi cells) of weighted point sites in a convex region.
//!
//! Site $s_i$ with weight $w_i$ has power $\pi_i(q) = \Vert q - s_i\Vert^2 - w_i$ at $q$, and its
//! power cell is $P_i = \lbrace q \in \mathcal S : \pi_i(q) \le \pi_j(q)\ \forall j\rbrace$. Since
//! $\pi_i(q) - \pi_j(q) = 2(q - m_{ij})\cdot(s_j - s_i) - (w_i - w_j)$ with
//! $m_{ij} = (s_i + s_j)/2$ is affine in $q$, each condition is a half-plane and every power
//! cell is convex: the region clipped by at most $N - 1$ half-planes. Equal weights give the
//! Voronoi cells. A cell may be empty (a site dominated by heavier neighbours), and a
//! non-empty cell need not contain its own site.

use nalgebra::{Point2, Vector2};
use rstar::RTree;
use rstar::primitives::GeomWithData;

use super::cell::{Cell, CellKind};
use super::delaunay_voronoi::clip_half_plane;
use super::partition::{check_distinct, check_index, check_placed};
use super::polygon::ConvexPolygon;
use crate::error::{Error, Result, ensure_finite};

/// Relative margin on the pruning radius, so that rounding never prunes a site that cuts.
const PRUNE_MARGIN: f64 = 1e-9;

/// The power cells of weighted `sites` in `region`, one per site in input order.
///
/// Site $j$ is visited nearest first (an R-tree search) and clips cell $i$ by the half-plane
/// $\pi_i \le \pi_j$; the search stops at the first site $j$ with
/// $d_{ij} \ge R + \sqrt{\max(0, R^2 + w_{\max} - w_i)}$, where $R$ is the distance from $s_i$
/// to the cell's farthest vertex so far and $w_{\max}$ the largest weight. That rule is exact:
/// every point $q$ of the cell has $\Vert q - s_i\Vert \le R$, hence
/// $\Vert q - s_j\Vert \ge d_{ij} - R$, and $\pi_j(q) < \pi_i(q)$ would need
/// $(d_{ij} - R)^2 - w_j < R^2 - w_i$, i.e. $d_{ij} < R + \sqrt{R^2 + w_j - w_i}$; with
/// $w_j \le w_{\max}$ this fails for $j$ and every farther site.
///
/// The sites must be finite, in the region, and pairwise distinct by the rule of the Voronoi
/// cells (two sites closer than a relative $10^{-12}$ of the region are one); the weights
/// finite. An empty cell has no vertices and its site as kernel; a cell that does not contain
/// its site has its vertex average as kernel (inside, by convexity), so that integrals can
/// still fan from the kernel.
///
/// Errors: [`Error::EmptyTeam`], [`Error::DimensionMismatch`] for a weight count that is not
/// the site count, [`Error::NonFinite`], [`Error::OutsideRegion`], [`Error::CoincidentRobots`].
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, power_cells};
/// use nalgebra::Point2;
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(2.0, 1.0))?;
/// let sites = [Point2::new(0.5, 0.5), Point2::new(1.5, 0.5)];
/// // Equal weights: the bisector x = 1. Weight 0.4 more on the left: x = 1.2.
/// let cells = power_cells(&region, &sites, &[0.4, 0.0])?;
/// assert!((cells[0].area() - 1.2).abs() < 1e-12 && (cells[1].area() - 0.8).abs() < 1e-12);
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn power_cells(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    weights: &[f64],
) -> Result<Vec<Cell>> {
    let mut out = Vec::new();
    power_cells_into(region, sites, weights, &mut out)?;
    Ok(out)
}

/// The power cells as [`power_cells`] computes them, written into `out` (resized to the
/// sites, each existing cell's vertex storage reused), for a caller that partitions every
/// step. On error `out` is left as it was. Errors as for [`power_cells`].
pub fn power_cells_into(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    weights: &[f64],
    out: &mut Vec<Cell>,
) -> Result<()> {
    let w_max = check_power_sites(region, sites, weights)?;
    let tree = RTree::bulk_load(
        sites
            .iter()
            .enumerate()
            .map(|(j, s)| GeomWithData::new([s.x, s.y], j))
            .collect(),
    );
    out.truncate(sites.len());
    while out.len() < sites.len() {
        out.push(Cell::empty(CellKind::Power, Point2::origin()));
    }
    let mut other = Vec::new();
    for (i, cell) in out.iter_mut().enumerate() {
        let s = sites[i];
        let nearest = tree
            .nearest_neighbor_iter_with_distance_2([s.x, s.y])
            .map(|(site, d2)| (site.data, d2));
        fill_power_cell(region, sites, weights, w_max, i, nearest, &mut other, cell);
    }
    Ok(())
}

/// Site `i`'s power cell alone, exactly as [`power_cells`] would give it (the other sites
/// sorted by distance instead of searched in an R-tree). Errors as for [`power_cells`], and
/// [`Error::IndexOutOfRange`] for a bad `i`.
pub fn power_cell(
    i: usize,
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    weights: &[f64],
) -> Result<Cell> {
    check_index(i, sites.len())?;
    let w_max = check_power_sites(region, sites, weights)?;
    let s = sites[i];
    let mut order: Vec<(f64, usize)> = sites
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(j, c)| ((c - s).norm_squared(), j))
        .collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut cell = Cell::empty(CellKind::Power, s);
    let nearest = order.into_iter().map(|(d2, j)| (j, d2));
    fill_power_cell(
        region,
        sites,
        weights,
        w_max,
        i,
        nearest,
        &mut Vec::new(),
        &mut cell,
    );
    Ok(cell)
}

/// Checks sites and weights; returns the largest weight.
fn check_power_sites(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    weights: &[f64],
) -> Result<f64> {
    check_placed(region, sites.iter().copied())?;
    if weights.len() != sites.len() {
        return Err(Error::DimensionMismatch {
            what: "power weights".into(),
            expected: sites.len(),
            got: weights.len(),
        });
    }
    for (j, &w) in weights.iter().enumerate() {
        if !w.is_finite() {
            ensure_finite(format!("power weight {j}"), w)?;
        }
    }
    check_distinct(region, sites.iter().copied())?;
    Ok(weights.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// Site `i`'s power cell from the sites in `nearest` (index, squared distance; nearest first),
/// into `cell`; `other` is scratch space.
#[allow(clippy::too_many_arguments)]
fn fill_power_cell(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    weights: &[f64],
    w_max: f64,
    i: usize,
    nearest: impl Iterator<Item = (usize, f64)>,
    other: &mut Vec<Point2<f64>>,
    cell: &mut Cell,
) {
    let (si, wi) = (sites[i], weights[i]);
    let vertices = cell.reset(CellKind::Power, si);
    vertices.extend_from_slice(region.vertices());
    // The farthest vertex's squared distance, recomputed only after a clip that cut.
    let mut reach2 = None;
    for (j, d2) in nearest {
        if j == i {
            continue;
        }
        let r2 = *reach2.get_or_insert_with(|| {
            vertices
                .iter()
                .map(|v| (v - si).norm_squared())
                .fold(0.0, f64::max)
        });
        let bound = r2.sqrt() + (r2 + w_max - wi).max(0.0).sqrt();
        if d2.sqrt() >= bound * (1.0 + PRUNE_MARGIN) {
            break;
        }
        let n: Vector2<f64> = sites[j] - si;
        // The line π_i = π_j, shifted from the bisector toward the lighter site; with equal
        // weights it is the bisector exactly (the shift is zero), as in the Voronoi clip.
        let shift = (wi - weights[j]) / (2.0 * n.norm_squared());
        if !shift.is_finite() {
            // The line lies beyond any float: one site has all of the region.
            if shift > 0.0 {
                continue;
            }
            vertices.clear();
            break;
        }
        let m = nalgebra::center(&si, &sites[j]) + n * shift;
        // A half-plane that holds every vertex leaves the cell as it is.
        if vertices.iter().all(|v| (v - m).dot(&n) <= 0.0) {
            continue;
        }
        clip_half_plane(vertices, other, &m, &n);
        std::mem::swap(vertices, other);
        reach2 = None;
        if vertices.len() < 3 {
            break;
        }
    }
    if vertices.len() < 3 || super::polygon::signed_area2(vertices.iter().copied()) <= 0.0 {
        vertices.clear();
        return;
    }
    let kernel = if cell.contains(&si) {
        si
    } else {
        let v = cell.vertices();
        let sum = v.iter().fold(Vector2::zeros(), |acc, p| acc + p.coords);
        Point2::from(sum / v.len() as f64)
    };
    cell.set_kernel(kernel);
}

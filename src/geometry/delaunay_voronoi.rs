//! Bounded Voronoi cells from a Delaunay triangulation (`spade`) and half-plane clipping.
//!
//! A site's Voronoi cell is bounded only by the bisectors of its Delaunay neighbours, so each
//! cell is the region clipped by a handful of half-planes. That is exact for point sites and
//! faster than the general envelope, which V shares with gV and dgV.

use nalgebra::{Point2, Vector2};
use spade::{DelaunayTriangulation, HasPosition, Triangulation};

use super::polygon::ConvexPolygon;

/// A site in the triangulation, remembering its input index.
#[derive(Debug, Clone, Copy)]
struct Site {
    position: spade::Point2<f64>,
    index: usize,
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> spade::Point2<f64> {
        self.position
    }
}

/// Reusable buffers for [`voronoi_into`].
#[derive(Debug, Default)]
pub(crate) struct ClipBuffers {
    other: Vec<Point2<f64>>,
    neighbours: Vec<usize>,
    /// Circumcentre of each Delaunay face, by face index, when it lies in the region.
    centres: Vec<Option<Point2<f64>>>,
}

/// Writes the Voronoi cell vertices of every site (distinct, inside the region) into `cells`,
/// in input order. Returns `false` (leaving `cells` unspecified) if `spade` rejects the input,
/// e.g. coordinates too close to zero for its predicates.
pub(crate) fn voronoi_into(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    buffers: &mut ClipBuffers,
    cells: &mut [Vec<Point2<f64>>],
) -> bool {
    debug_assert_eq!(sites.len(), cells.len());
    let input: Vec<Site> = sites
        .iter()
        .enumerate()
        .map(|(index, p)| Site {
            position: spade::Point2::new(p.x, p.y),
            index,
        })
        .collect();
    let Ok(triangulation) = DelaunayTriangulation::<Site>::bulk_load(input) else {
        return false;
    };
    if triangulation.num_vertices() != sites.len() {
        return false;
    }
    buffers.centres.clear();
    buffers.centres.resize(triangulation.num_all_faces(), None);
    for face in triangulation.inner_faces() {
        let c = face.circumcenter();
        let c = Point2::new(c.x, c.y);
        buffers.centres[face.index()] = region.contains(&c).then_some(c);
    }
    for vertex in triangulation.vertices() {
        let i = vertex.data().index;
        if cell_from_centres(vertex, &buffers.centres, &mut cells[i]) {
            continue;
        }
        buffers.neighbours.clear();
        buffers
            .neighbours
            .extend(vertex.out_edges().map(|e| e.to().data().index));
        let cell = &mut cells[i];
        clip_to_bisectors(region, sites, i, buffers, cell);
    }
    true
}

/// An interior site whose Voronoi vertices (the circumcentres of its Delaunay faces) all lie
/// in the region has exactly that polygon as its cell, counter-clockwise like the faces around
/// it: no clipping needed. Returns `false`, leaving `cell` unspecified, for a site on the hull
/// or with a Voronoi vertex outside the region.
fn cell_from_centres(
    vertex: spade::handles::VertexHandle<'_, Site>,
    centres: &[Option<Point2<f64>>],
    cell: &mut Vec<Point2<f64>>,
) -> bool {
    cell.clear();
    for edge in vertex.out_edges() {
        let face = edge.face();
        if face.is_outer() {
            return false;
        }
        let Some(c) = centres.get(face.index()).copied().flatten() else {
            return false;
        };
        // Cocircular sites share a circumcentre: keep one.
        if cell.last() != Some(&c) {
            cell.push(c);
        }
    }
    if cell.len() > 1 && cell.first() == cell.last() {
        cell.pop();
    }
    cell.len() >= 3
}

/// The region clipped by the bisector half-planes of site `i` and `buffers.neighbours`.
pub(crate) fn clip_to_bisectors(
    region: &ConvexPolygon,
    sites: &[Point2<f64>],
    i: usize,
    buffers: &mut ClipBuffers,
    cell: &mut Vec<Point2<f64>>,
) {
    cell.clear();
    cell.extend_from_slice(region.vertices());
    let ci = sites[i];
    for &j in &buffers.neighbours {
        let normal = sites[j] - ci;
        let mid = nalgebra::center(&ci, &sites[j]);
        clip_half_plane(cell, &mut buffers.other, &mid, &normal);
        std::mem::swap(cell, &mut buffers.other);
        if cell.is_empty() {
            return;
        }
    }
}

/// Keeps the part of the convex polygon `poly` where $(q - m)\cdot n \le 0$, into `out`.
fn clip_half_plane(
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

//! Convex polygons: the region robots cover.

use nalgebra::{Point2, Vector2};

use parry2d_f64::query::PointQuery;

use super::constraint::Constraint;
use super::parry_glue::{from_parry, parry_polygon, to_parry};
use crate::error::{Error, Result, ensure_finite_point};

/// A convex polygon with counter-clockwise vertices, no repeated and no collinear vertices.
///
/// This is the type of the coverage region 𝒮. Construction validates the input, so every
/// `ConvexPolygon` has at least three vertices, a positive area and turns left at every vertex.
///
/// ```
/// use coverage_control::geometry::ConvexPolygon;
/// use nalgebra::Point2;
///
/// let square = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// assert_eq!(square.area(), 100.0);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<Point2<f64>>,
    /// Unit inward normal of edge k (vertex k to k + 1), so that distance tests need no
    /// square root or division per call. A function of `vertices`.
    inward_normals: Vec<Vector2<f64>>,
    /// Length scale for relative tolerances: the largest coordinate magnitude, at least 1.
    scale: f64,
}

/// Relative tolerance under which three vertices count as collinear.
const COLLINEAR_REL: f64 = 1e-12;

impl ConvexPolygon {
    /// Validates and normalises a convex polygon.
    ///
    /// Accepts either orientation (clockwise input is reversed), drops repeated vertices and
    /// vertices lying on the segment between their neighbours, and rejects the rest:
    /// [`Error::NonFinite`] for a NaN or infinite coordinate, [`Error::TooFewVertices`] when
    /// fewer than three usable vertices remain, [`Error::DegenerateRegion`] for zero area and
    /// [`Error::NonConvex`] for a reflex vertex or a self-overlapping outline.
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self> {
        for (i, v) in vertices.iter().enumerate() {
            ensure_finite_point(format!("vertex {i}"), v)?;
        }
        let scale = vertices
            .iter()
            .map(|v| v.x.abs().max(v.y.abs()))
            .fold(1.0_f64, f64::max);
        let eps = COLLINEAR_REL * scale * scale;

        // Keep the caller's indices alongside, so errors can name them.
        let mut pts: Vec<(usize, Point2<f64>)> = Vec::with_capacity(vertices.len());
        for (i, v) in vertices.iter().enumerate() {
            if pts
                .last()
                .is_none_or(|(_, p)| (v - p).norm() > scale * 1e-14)
            {
                pts.push((i, *v));
            }
        }
        while pts.len() > 1 && (pts[0].1 - pts[pts.len() - 1].1).norm() <= scale * 1e-14 {
            pts.pop();
        }
        let area2 = signed_area2(pts.iter().map(|(_, p)| *p));
        if pts.len() >= 3 && area2.abs() <= eps {
            return Err(Error::DegenerateRegion { area: area2 / 2.0 });
        }
        if area2 < 0.0 {
            pts.reverse();
        }
        // Remove collinear vertices until none is left (each pass is O(n)).
        loop {
            let n = pts.len();
            if n < 3 {
                return Err(Error::TooFewVertices { count: n });
            }
            let before = n;
            let mut kept = Vec::with_capacity(n);
            for k in 0..n {
                let prev = pts[(k + n - 1) % n].1;
                let (idx, cur) = pts[k];
                let next = pts[(k + 1) % n].1;
                let turn = cross(&(cur - prev), &(next - cur));
                if turn.abs() <= eps {
                    continue;
                }
                if turn < 0.0 {
                    return Err(Error::NonConvex { index: idx });
                }
                kept.push((idx, cur));
            }
            pts = kept;
            if pts.len() == before {
                break;
            }
        }
        // Left turns everywhere still allow a star that winds twice: total turning must be 2π.
        let n = pts.len();
        let mut turning = 0.0;
        for k in 0..n {
            let a = pts[(k + n - 1) % n].1;
            let b = pts[k].1;
            let c = pts[(k + 1) % n].1;
            let (u, w) = (b - a, c - b);
            turning += cross(&u, &w).atan2(u.dot(&w));
        }
        if turning > 3.0 * std::f64::consts::PI {
            return Err(Error::NonConvex { index: pts[0].0 });
        }
        let vertices: Vec<_> = pts.into_iter().map(|(_, p)| p).collect();
        let inward_normals = (0..n)
            .map(|k| {
                let d = vertices[(k + 1) % n] - vertices[k];
                Vector2::new(-d.y, d.x) / d.norm()
            })
            .collect();
        Ok(Self {
            vertices,
            inward_normals,
            scale,
        })
    }

    /// The convex hull of a point cloud (parry2d's hull), validated as by [`new`](Self::new).
    ///
    /// ```
    /// use coverage_control::geometry::ConvexPolygon;
    /// use nalgebra::Point2;
    ///
    /// let pts = [(0.0, 0.0), (2.0, 0.0), (1.0, 0.5), (2.0, 2.0), (0.0, 2.0)];
    /// let hull = ConvexPolygon::from_convex_hull(&pts.map(|(x, y)| Point2::new(x, y)))?;
    /// assert_eq!(hull.vertices().len(), 4);
    /// assert!((hull.area() - 4.0).abs() < 1e-12);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn from_convex_hull(points: &[Point2<f64>]) -> Result<Self> {
        for (i, p) in points.iter().enumerate() {
            ensure_finite_point(format!("point {i}"), p)?;
        }
        let pts: Vec<_> = points.iter().map(to_parry).collect();
        let hull = parry2d_f64::transformation::convex_hull(&pts);
        Self::new(hull.into_iter().map(from_parry).collect())
    }

    /// The axis-aligned rectangle with opposite corners `min` and `max`.
    ///
    /// Fails with [`Error::DegenerateRegion`] when the rectangle has no area.
    pub fn rectangle(min: Point2<f64>, max: Point2<f64>) -> Result<Self> {
        ensure_finite_point("rectangle min", &min)?;
        ensure_finite_point("rectangle max", &max)?;
        let (x0, x1) = (min.x.min(max.x), min.x.max(max.x));
        let (y0, y1) = (min.y.min(max.y), min.y.max(max.y));
        if x1 - x0 <= 0.0 || y1 - y0 <= 0.0 {
            return Err(Error::DegenerateRegion {
                area: (x1 - x0) * (y1 - y0),
            });
        }
        Self::new(vec![
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ])
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// The area, by the shoelace formula A = ½ Σ (xₖ yₖ₊₁ − xₖ₊₁ yₖ).
    pub fn area(&self) -> f64 {
        signed_area2(self.vertices.iter().copied()) / 2.0
    }

    /// Whether `p` lies inside or on the boundary: left of (or on) every directed edge, within
    /// a relative $10^{-12}$ of the polygon's size.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let eps = -1e-12 * self.scale;
        self.edge_distances(p).all(|d| d >= eps)
    }

    /// The length scale used for relative tolerances (largest coordinate magnitude, ≥ 1).
    pub(crate) fn scale(&self) -> f64 {
        self.scale
    }

    /// The smallest distance from `p` to an edge line, positive inside and negative outside.
    pub(crate) fn signed_distance_inside(&self, p: &Point2<f64>) -> f64 {
        self.edge_distances(p).fold(f64::INFINITY, f64::min)
    }

    /// The signed distance from `p` to each edge line, positive on the inner side.
    fn edge_distances(&self, p: &Point2<f64>) -> impl Iterator<Item = f64> {
        self.vertices
            .iter()
            .zip(&self.inward_normals)
            .map(move |(a, n)| (p - a).dot(n))
    }

    /// The centroid $\frac{1}{A}\int q\,dA$ (parry2d's mass properties).
    pub fn centroid(&self) -> Point2<f64> {
        let pts: Vec<_> = self.vertices.iter().map(to_parry).collect();
        let (_, com) =
            parry2d_f64::mass_properties::details::convex_polygon_area_and_center_of_mass(&pts);
        from_parry(com)
    }

    /// The diameter: the largest distance between two vertices.
    pub fn diameter(&self) -> f64 {
        point_set_diameter(&self.vertices)
    }

    /// The axis-aligned bounding box, as its (min, max) corners.
    pub fn bounding_box(&self) -> (Point2<f64>, Point2<f64>) {
        let first = self.vertices[0];
        self.vertices
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
    }

    /// The point of the polygon nearest to `p`: `p` itself when inside, else its projection on
    /// the boundary (parry2d's point query). Fails with [`Error::NonFinite`] for a bad `p`.
    ///
    /// Use it to bring an estimated position that noise pushed out of the region back in
    /// before partitioning.
    ///
    /// ```
    /// use coverage_control::geometry::ConvexPolygon;
    /// use nalgebra::Point2;
    ///
    /// let square = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
    /// let q = square.project(&Point2::new(1.5, 0.5))?;
    /// assert!((q - Point2::new(1.0, 0.5)).norm() < 1e-12 && square.contains(&q));
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn project(&self, p: &Point2<f64>) -> Result<Point2<f64>> {
        if !(p.x.is_finite() && p.y.is_finite()) {
            ensure_finite_point("point", p)?;
        }
        if self.signed_distance_inside(p) >= 0.0 {
            return Ok(*p);
        }
        let shape =
            parry_polygon(&self.vertices).ok_or(Error::DegenerateRegion { area: self.area() })?;
        let proj = shape.project_local_point(to_parry(p), true);
        Ok(from_parry(proj.point))
    }

    /// How far a ray from `origin` (in the polygon) along `direction` (any non-zero length)
    /// travels before it leaves: $\min_k h_k / (\hat u\cdot n_k)$ over edges with outward unit
    /// normal $n_k$, distance $h_k$ from the origin, facing the ray.
    ///
    /// This closed form is exact and is the same one that bounds the cells, which is why it is
    /// used rather than parry2d's iterative (GJK) ray cast. Errors: [`Error::NonFinite`],
    /// [`Error::OutsideRegion`] (index 0) for an origin outside, [`Error::InvalidParameter`]
    /// for a zero direction.
    ///
    /// ```
    /// use coverage_control::geometry::ConvexPolygon;
    /// use nalgebra::{Point2, Vector2};
    ///
    /// let square = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(1.0, 1.0))?;
    /// let t = square.ray_exit_distance(&Point2::new(0.5, 0.5), &Vector2::new(1.0, 1.0))?;
    /// assert!((t - 0.5 * 2f64.sqrt()).abs() < 1e-12);
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn ray_exit_distance(
        &self,
        origin: &Point2<f64>,
        direction: &nalgebra::Vector2<f64>,
    ) -> Result<f64> {
        ensure_finite_point("ray origin", origin)?;
        ensure_finite_point("ray direction", &Point2::from(*direction))?;
        if !self.contains(origin) {
            return Err(Error::OutsideRegion {
                index: 0,
                x: origin.x,
                y: origin.y,
            });
        }
        let len = direction.norm();
        if len == 0.0 {
            return Err(Error::InvalidParameter {
                name: "ray direction".into(),
                reason: "it has zero length".into(),
            });
        }
        let u = direction / len;
        let n = self.vertices.len();
        Ok((0..n)
            .map(|k| {
                Constraint::edge(origin, &self.vertices[k], &self.vertices[(k + 1) % n]).rho(&u)
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.0))
    }
}

/// The largest distance between two of `points` (0 for fewer than two): the diameter of
/// their convex hull. O(n²), fine for the tens of vertices of a cell.
pub(crate) fn point_set_diameter(points: &[Point2<f64>]) -> f64 {
    points
        .iter()
        .enumerate()
        .flat_map(|(k, a)| points[k + 1..].iter().map(move |b| (a - b).norm_squared()))
        .fold(0.0, f64::max)
        .sqrt()
}

/// z component of the cross product of two plane vectors.
pub(crate) fn cross(a: &nalgebra::Vector2<f64>, b: &nalgebra::Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Twice the signed area of a closed polygon (positive when counter-clockwise).
pub(crate) fn signed_area2(points: impl Iterator<Item = Point2<f64>> + Clone) -> f64 {
    let first = points.clone().next();
    let mut sum = 0.0;
    let mut prev: Option<Point2<f64>> = None;
    for p in points {
        if let Some(q) = prev {
            sum += q.x * p.y - p.x * q.y;
        }
        prev = Some(p);
    }
    if let (Some(last), Some(first)) = (prev, first) {
        sum += last.x * first.y - first.x * last.y;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn clockwise_input_is_reoriented_and_cleaned() {
        let poly = ConvexPolygon::new(vec![
            p(0.0, 0.0),
            p(0.0, 2.0),
            p(0.0, 2.0),
            p(2.0, 2.0),
            p(2.0, 1.0), // collinear
            p(2.0, 0.0),
        ])
        .unwrap();
        assert_eq!(poly.vertices().len(), 4);
        assert!((poly.area() - 4.0).abs() < 1e-12);
        assert!(poly.contains(&p(1.0, 1.0)));
        assert!(poly.contains(&p(2.0, 1.0)));
        assert!(!poly.contains(&p(2.1, 1.0)));
    }

    #[test]
    fn signed_distance_uses_the_stored_normals_exactly_as_the_edges() {
        let poly =
            ConvexPolygon::new(vec![p(0.0, 0.0), p(3.0, -1.0), p(5.0, 2.0), p(1.0, 4.0)]).unwrap();
        let v = poly.vertices();
        for q in [
            p(1.0, 1.0),
            p(4.9, 2.0),
            p(-1.0, 0.5),
            p(3.0, -1.0),
            p(2.0, 6.0),
        ] {
            let by_edges = (0..4)
                .map(|k| {
                    let (a, b) = (v[k], v[(k + 1) % 4]);
                    cross(&(b - a), &(q - a)) / (b - a).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!((poly.signed_distance_inside(&q) - by_edges).abs() < 1e-14);
            assert_eq!(poly.contains(&q), by_edges >= -1e-12 * poly.scale());
        }
        assert!(!poly.contains(&p(f64::NAN, 1.0)));
    }

    #[test]
    fn rejects_bad_polygons() {
        assert!(matches!(
            ConvexPolygon::new(vec![p(0.0, 0.0), p(1.0, 0.0)]),
            Err(Error::TooFewVertices { count: 2 })
        ));
        assert!(matches!(
            ConvexPolygon::new(vec![p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)]),
            Err(Error::DegenerateRegion { .. })
        ));
        assert!(matches!(
            ConvexPolygon::new(vec![
                p(0.0, 0.0),
                p(2.0, 0.0),
                p(1.0, 0.5),
                p(2.0, 2.0),
                p(0.0, 2.0)
            ]),
            Err(Error::NonConvex { index: 2 })
        ));
        assert!(matches!(
            ConvexPolygon::new(vec![p(0.0, 0.0), p(f64::NAN, 0.0), p(1.0, 1.0)]),
            Err(Error::NonFinite { .. })
        ));
        // A pentagram: left turns everywhere, but it winds twice.
        let star: Vec<_> = (0..5)
            .map(|k| {
                let t = std::f64::consts::TAU * (2 * k) as f64 / 5.0;
                p(t.cos(), t.sin())
            })
            .collect();
        assert!(matches!(
            ConvexPolygon::new(star),
            Err(Error::NonConvex { .. })
        ));
    }
}

//! Convex polygons: the region robots cover.

use nalgebra::{Point2, Vector2};

use super::constraint::Constraint;
use super::hull::convex_hull;
use crate::error::{Error, Result, ensure_finite_point};

/// A convex polygon with counter-clockwise vertices, no repeated and no collinear vertices.
///
/// This is the type of the coverage region 𝒮. Construction validates the input, so every
/// `ConvexPolygon` has at least three vertices, a positive area and turns left at every vertex.
///
/// Every test and tolerance is taken relative to the polygon itself, never to the origin of
/// coordinates: cleaning and convexity are decided in a normalised frame (bounding-box centre
/// at the origin, largest side 1), areas and centroids are summed relative to that centre,
/// and the boundary tolerance is a relative $10^{-12}$ of the polygon's size plus the rounding
/// of its coordinates (a few ulps of the largest one). So a region in UTM coordinates (near
/// $(5\cdot10^5, 4\cdot10^6)$) behaves as the same region near the origin, to the precision
/// its coordinates carry.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "serde_repr::ConvexPolygonData",
        into = "serde_repr::ConvexPolygonData"
    )
)]
pub struct ConvexPolygon {
    vertices: Vec<Point2<f64>>,
    /// Unit inward normal of edge k (vertex k to k + 1), so that distance tests need no
    /// square root or division per call. A function of `vertices`.
    inward_normals: Vec<Vector2<f64>>,
    /// The local origin: the centre of the bounding box.
    origin: Point2<f64>,
    /// The diagonal of the bounding box: the length scale of relative tolerances.
    size: f64,
    /// The rounding of a coordinate: a few ulps of the largest coordinate magnitude.
    noise: f64,
    area: f64,
    centroid: Point2<f64>,
}

/// Relative tolerance under which three vertices count as collinear (in the normalised frame,
/// where the polygon's largest bounding-box side is 1).
const COLLINEAR_REL: f64 = 1e-12;

/// Relative distance (normalised frame) under which two consecutive vertices are one.
const REPEAT_REL: f64 = 1e-14;

/// Relative boundary tolerance of [`ConvexPolygon::contains`].
const BOUNDARY_REL: f64 = 1e-12;

/// The largest coordinate magnitude accepted for a polygon vertex: squared distances between
/// points of the region then stay finite.
pub(crate) const MAX_COORDINATE: f64 = 1e100;

/// The smallest bounding-box diagonal accepted: squared relative tolerances of the region then
/// stay normal numbers.
pub(crate) const MIN_SIZE: f64 = 1e-100;

/// A region must be at least this many coordinate roundings wide (else too few significant
/// digits are left to tell its vertices apart).
const MIN_SIZE_OVER_NOISE: f64 = 1e4;

/// A coordinate's rounding, in units of its magnitude.
const NOISE_ULPS: f64 = 8.0 * f64::EPSILON;

impl ConvexPolygon {
    /// Validates and normalises a convex polygon.
    ///
    /// Accepts either orientation (clockwise input is reversed), drops repeated vertices and
    /// vertices lying on the segment between their neighbours (both relative to the
    /// polygon's size, and to the rounding of its coordinates), and rejects the rest:
    /// [`Error::NonFinite`] for a NaN or infinite coordinate, [`Error::InvalidParameter`] for
    /// a coordinate beyond ±1e100, [`Error::TooFewVertices`] when fewer than three usable
    /// vertices remain, [`Error::DegenerateRegion`] for zero area (or a polygon narrower than
    /// 1e-100, or than 10⁴ roundings of its coordinates) and [`Error::NonConvex`] for a
    /// reflex vertex or a self-overlapping outline.
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self> {
        check_coordinates(&vertices, "vertex")?;
        if vertices.is_empty() {
            return Err(Error::TooFewVertices { count: 0 });
        }
        let frame = Frame::of(&vertices);
        if frame.size < MIN_SIZE || frame.size < MIN_SIZE_OVER_NOISE * frame.noise {
            return Err(Error::DegenerateRegion {
                area: frame.width * frame.height,
            });
        }
        // Relative tolerances in the normalised frame; the rounding of the coordinates, in
        // that frame, widens them.
        let noise = frame.noise / frame.side;
        let repeat = REPEAT_REL + 2.0 * noise;
        let eps = COLLINEAR_REL + 8.0 * noise;

        // Keep the caller's indices alongside, so errors can name them.
        let mut pts: Vec<(usize, Point2<f64>)> = Vec::with_capacity(vertices.len());
        for (i, v) in vertices.iter().enumerate() {
            let q = frame.local(v);
            if pts.last().is_none_or(|(_, p)| (q - p).amax() > repeat) {
                pts.push((i, q));
            }
        }
        while pts.len() > 1 && (pts[0].1 - pts[pts.len() - 1].1).amax() <= repeat {
            pts.pop();
        }
        let area2 = signed_area2(pts.iter().map(|(_, p)| *p));
        if pts.len() >= 3 && area2.abs() <= eps {
            return Err(Error::DegenerateRegion {
                area: area2 / 2.0 * frame.side * frame.side,
            });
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
        // Back to the caller's own coordinates (exactly the input vertices).
        let vertices: Vec<_> = pts.into_iter().map(|(i, _)| vertices[i]).collect();
        let inward_normals = (0..n)
            .map(|k| {
                let d = vertices[(k + 1) % n] - vertices[k];
                Vector2::new(-d.y, d.x) / d.norm()
            })
            .collect();
        let (area, centroid) = area_and_centroid(&vertices, &frame.centre);
        Ok(Self {
            vertices,
            inward_normals,
            origin: frame.centre,
            size: frame.size,
            noise: frame.noise,
            area,
            centroid,
        })
    }

    /// The convex hull of a point cloud, validated as by [`new`](Self::new).
    ///
    /// The hull is Andrew's monotone chain with `robust`'s exact orientation test, so it is
    /// exact for any finite input and never panics; the result then goes through
    /// [`new`](Self::new). Errors: [`Error::NonFinite`], [`Error::InvalidParameter`] for a
    /// coordinate beyond ±1e100, [`Error::TooFewVertices`] for fewer than three distinct
    /// points or points all on one line (exactly), and the errors of [`new`](Self::new).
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
        check_coordinates(points, "point")?;
        let hull = convex_hull(points);
        if hull.len() < 3 {
            return Err(Error::TooFewVertices { count: hull.len() });
        }
        Self::new(hull)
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

    /// The area, by the shoelace formula A = ½ Σ (xₖ yₖ₊₁ − xₖ₊₁ yₖ) about the bounding-box
    /// centre (so that far from the origin no digits are lost).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Whether `p` lies inside or on the boundary: left of (or on) every directed edge, within
    /// a relative $10^{-12}$ of the polygon's size plus the rounding of its coordinates.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let eps = -self.tolerance(BOUNDARY_REL);
        self.edge_distances(p).all(|d| d >= eps)
    }

    /// The length scale used for relative tolerances: the bounding box's diagonal.
    #[cfg(test)]
    pub(crate) fn scale(&self) -> f64 {
        self.size
    }

    /// The absolute tolerance for a relative one: `rel` times the size, plus the rounding
    /// of the coordinates (a few ulps of the largest one).
    pub(crate) fn tolerance(&self, rel: f64) -> f64 {
        rel * self.size + self.noise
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

    /// The centroid $\frac{1}{A}\int q\thinspace dA$ (triangles fanned from the bounding-box centre).
    pub fn centroid(&self) -> Point2<f64> {
        self.centroid
    }

    /// The diameter: the largest distance between two vertices.
    pub fn diameter(&self) -> f64 {
        super::diameter::point_set_diameter(&self.vertices)
    }

    /// The axis-aligned bounding box, as its (min, max) corners.
    pub fn bounding_box(&self) -> (Point2<f64>, Point2<f64>) {
        let first = self.vertices[0];
        self.vertices
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
    }

    /// The point of the polygon nearest to `p`: `p` itself when inside, else its projection on
    /// the boundary. Fails with [`Error::NonFinite`] for a bad `p`.
    ///
    /// Closed form, with no squared lengths (so no overflow, for any finite `p`): the foot of
    /// the perpendicular on the edge whose slab holds `p` and that `p` lies beyond, else the
    /// vertex whose normal cone holds `p`. The result is in the polygon (to rounding, well
    /// within the tolerance of [`contains`](Self::contains)).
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
        let n = self.vertices.len();
        for k in 0..n {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % n]);
            let normal = self.inward_normals[k];
            let along = Vector2::new(normal.y, -normal.x);
            let (d, halved) = offset(p, &a);
            if d.dot(&normal) >= 0.0 {
                continue;
            }
            // p lies beyond edge k: its foot is the nearest point if it falls on the edge.
            let len = (b - a).norm();
            let t = d.dot(&along);
            let len_here = if halved { 0.5 * len } else { len };
            if t > 0.0 && t < len_here {
                let t = if halved { 2.0 * t } else { t };
                return Ok(self.clamp_into(a + along * t));
            }
        }
        // Otherwise a vertex: the one whose normal cone (between the outward normals of its
        // two edges) holds p.
        for k in 0..n {
            let a = self.vertices[k];
            let e_in = a - self.vertices[(k + n - 1) % n];
            let e_out = self.vertices[(k + 1) % n] - a;
            let (d, _) = offset(p, &a);
            if d.dot(&e_in) >= 0.0 && d.dot(&e_out) <= 0.0 {
                return Ok(a);
            }
        }
        // Unreachable for a valid polygon; the nearest vertex by a scaled distance otherwise.
        let far = |v: &Point2<f64>| {
            let (d, _) = offset(p, v);
            let m = d.amax();
            if m == 0.0 { 0.0 } else { m * (d / m).norm() }
        };
        Ok(*self
            .vertices
            .iter()
            .min_by(|u, v| far(u).total_cmp(&far(v)))
            .unwrap_or(&self.vertices[0]))
    }

    /// `q`, moved onto the polygon if rounding left it just outside.
    fn clamp_into(&self, q: Point2<f64>) -> Point2<f64> {
        let mut q = q;
        for (a, n) in self.vertices.iter().zip(&self.inward_normals) {
            let s = (q - a).dot(n);
            if s < 0.0 {
                q -= n * s;
            }
        }
        q
    }

    /// How far a ray from `origin` (in the polygon) along `direction` (any non-zero length)
    /// travels before it leaves: $\min_k h_k / (\hat u\cdot n_k)$ over edges with outward unit
    /// normal $n_k$, distance $h_k$ from the origin, facing the ray.
    ///
    /// This closed form is exact and is the same one that bounds the cells. The direction is
    /// normalised by its largest component first, so any finite non-zero vector (1e-320 or
    /// 1e300 long) is a direction; the result is finite and at most the polygon's diameter
    /// (0 for an origin on the boundary, pointing out). Errors: [`Error::NonFinite`],
    /// [`Error::OutsideRegion`] (index 0) for an origin outside (beyond the tolerance of
    /// [`contains`](Self::contains)), [`Error::InvalidParameter`] for a zero direction.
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
        let m = direction.amax();
        if m == 0.0 {
            return Err(Error::InvalidParameter {
                name: "ray direction".into(),
                reason: "it has zero length".into(),
            });
        }
        let u = direction / m;
        let u = u / u.norm();
        let n = self.vertices.len();
        let exit = (0..n)
            .map(|k| {
                Constraint::edge(origin, &self.vertices[k], &self.vertices[(k + 1) % n]).rho(&u)
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        // A bounded polygon always stops the ray; rounding cannot take it past the diameter.
        Ok(exit.min(self.diameter()))
    }
}

/// `p - a`, or `p/2 - a/2` (flagged) when the plain difference would overflow.
fn offset(p: &Point2<f64>, a: &Point2<f64>) -> (Vector2<f64>, bool) {
    let d = p - a;
    if d.amax() <= 1e300 {
        (d, false)
    } else {
        (p.coords * 0.5 - a.coords * 0.5, true)
    }
}

/// Checks that every point is finite and within ±[`MAX_COORDINATE`].
fn check_coordinates(points: &[Point2<f64>], what: &str) -> Result<()> {
    for (i, v) in points.iter().enumerate() {
        ensure_finite_point(format!("{what} {i}"), v)?;
        if v.coords.amax() > MAX_COORDINATE {
            return Err(Error::InvalidParameter {
                name: format!("{what} {i}"),
                reason: format!(
                    "coordinates ({}, {}) exceed ±{MAX_COORDINATE:e} (use local coordinates)",
                    v.x, v.y
                ),
            });
        }
    }
    Ok(())
}

/// A point set's normalised frame: bounding-box centre and largest side.
struct Frame {
    centre: Point2<f64>,
    side: f64,
    width: f64,
    height: f64,
    size: f64,
    noise: f64,
}

impl Frame {
    /// Of a non-empty set of finite points within ±[`MAX_COORDINATE`].
    fn of(points: &[Point2<f64>]) -> Self {
        let first = points[0];
        let (lo, hi) = points
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        let (width, height) = (hi.x - lo.x, hi.y - lo.y);
        let magnitude = lo.coords.amax().max(hi.coords.amax());
        Self {
            centre: nalgebra::center(&lo, &hi),
            side: width.max(height),
            width,
            height,
            size: width.hypot(height),
            noise: NOISE_ULPS * magnitude,
        }
    }

    /// `p` in the frame: relative to the centre, in units of the largest side.
    fn local(&self, p: &Point2<f64>) -> Point2<f64> {
        Point2::from((p - self.centre) / self.side)
    }
}

/// Area and centroid of a counter-clockwise polygon, by triangles fanned from `origin`.
fn area_and_centroid(vertices: &[Point2<f64>], origin: &Point2<f64>) -> (f64, Point2<f64>) {
    let n = vertices.len();
    let (mut a2, mut mx, mut my) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let p = vertices[k] - origin;
        let q = vertices[(k + 1) % n] - origin;
        let w = cross(&p, &q);
        a2 += w;
        mx += w * (p.x + q.x);
        my += w * (p.y + q.y);
    }
    let centroid = origin + Vector2::new(mx, my) / (3.0 * a2);
    (a2 / 2.0, centroid)
}

/// z component of the cross product of two plane vectors.
pub(crate) fn cross(a: &nalgebra::Vector2<f64>, b: &nalgebra::Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Twice the signed area of a closed polygon (positive when counter-clockwise), summed about
/// its first point so that coordinates far from the origin lose no digits.
pub(crate) fn signed_area2(points: impl Iterator<Item = Point2<f64>> + Clone) -> f64 {
    let mut it = points;
    let Some(o) = it.next() else {
        return 0.0;
    };
    let mut sum = 0.0;
    let mut prev: Option<Vector2<f64>> = None;
    for p in it {
        let q = p - o;
        if let Some(r) = prev {
            sum += cross(&r, &q);
        }
        prev = Some(q);
    }
    sum
}

/// The plain form a [`ConvexPolygon`] is written in (its vertices) and read back through
/// [`ConvexPolygon::new`], so a non-convex or degenerate outline is refused.
#[cfg(feature = "serde")]
mod serde_repr {
    use nalgebra::Point2;

    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ConvexPolygonData {
        vertices: Vec<Point2<f64>>,
    }

    impl From<super::ConvexPolygon> for ConvexPolygonData {
        fn from(p: super::ConvexPolygon) -> Self {
            Self {
                vertices: p.vertices,
            }
        }
    }

    impl TryFrom<ConvexPolygonData> for super::ConvexPolygon {
        type Error = crate::Error;

        fn try_from(p: ConvexPolygonData) -> crate::Result<Self> {
            Self::new(p.vertices)
        }
    }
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

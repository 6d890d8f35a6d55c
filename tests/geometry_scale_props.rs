//! Property tests of the partition invariants at every scale and offset (issue 12): V tiles
//! the region, gV ⊆ V(p) ⊆ dgV for true positions drawn in the disks, gV cells disjoint
//! (each inside the exact gV), every cell inside the region; and translation invariance.
//!
//! Families: random sites, nearly coincident pairs (down to a relative 1e-15), sites on
//! edges and vertices, cocircular lattices and rings; squares, thin rectangles (aspect down
//! to 1e-4) and random convex polygons; sizes 1e-3 to 1e3 and offsets up to 1e7.

use coverage_control::Error;
use coverage_control::geometry::{
    Cell, ConvexPolygon, Disk, Partitioner, dual_guaranteed_cell, guaranteed_cell, voronoi_cell,
};
use nalgebra::{Point2, Vector2};
use proptest::prelude::*;

/// A configuration in the unit frame, and where it is put in the world.
#[derive(Debug, Clone)]
struct Config {
    /// Region vertices in the unit frame (within [0, 1]²).
    region: Vec<Point2<f64>>,
    /// Sites in the unit frame, with radii in units of the region.
    sites: Vec<(Point2<f64>, f64)>,
    offset: Vector2<f64>,
    scale: f64,
}

impl Config {
    fn world(&self, q: &Point2<f64>, offset: &Vector2<f64>) -> Point2<f64> {
        Point2::from(q.coords * self.scale + offset)
    }

    /// The region and the disks at `offset`.
    fn build(&self, offset: &Vector2<f64>) -> Option<(ConvexPolygon, Vec<Disk>)> {
        let region =
            ConvexPolygon::new(self.region.iter().map(|q| self.world(q, offset)).collect()).ok()?;
        let disks = self
            .sites
            .iter()
            .map(|(q, r)| Disk::new(self.world(q, offset), r * self.scale).expect("a disk"))
            .collect();
        Some((region, disks))
    }
}

fn unit_region() -> impl Strategy<Value = Vec<Point2<f64>>> {
    prop_oneof![
        Just(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0)
        ]),
        // Thin rectangles, aspect 1e-4 to 1.
        (-4.0f64..0.0).prop_map(|e| {
            let h = 10f64.powf(e);
            vec![
                Point2::new(0.0, 0.0),
                Point2::new(1.0, 0.0),
                Point2::new(1.0, h),
                Point2::new(0.0, h),
            ]
        }),
        // Random convex polygons: points on an ellipse.
        (prop::collection::vec(0.0f64..1.0, 3..9), 0.2f64..1.0).prop_map(|(mut t, ry)| {
            t.sort_by(f64::total_cmp);
            t.dedup_by(|a, b| (*a - *b).abs() < 0.02);
            if t.len() < 3 {
                t = vec![0.0, 0.33, 0.66];
            }
            t.iter()
                .map(|u| {
                    let (s, c) = (std::f64::consts::TAU * u).sin_cos();
                    Point2::new(0.5 + 0.5 * c, 0.5 + 0.5 * ry * s)
                })
                .collect()
        }),
    ]
}

/// A point of the convex polygon `v` from two uniforms: a vertex-fan triangle, barycentric.
fn point_in(v: &[Point2<f64>], k: usize, a: f64, b: f64) -> Point2<f64> {
    let n = v.len();
    let k = 1 + k % (n - 2);
    let (a, b) = if a + b > 1.0 {
        (1.0 - a, 1.0 - b)
    } else {
        (a, b)
    };
    v[0] + (v[k] - v[0]) * a + (v[k + 1] - v[0]) * b
}

/// A region and its sites (with radii), in the unit frame.
type UnitConfig = (Vec<Point2<f64>>, Vec<(Point2<f64>, f64)>);

/// Sites for `region` by family.
fn sites_for(region: Vec<Point2<f64>>) -> impl Strategy<Value = UnitConfig> {
    let n = region.len();
    let uniforms = prop::collection::vec((0usize..64, 0.0f64..1.0, 0.0f64..1.0), 2..12);
    (
        Just(region),
        0usize..4,
        uniforms,
        1u32..16,
        0.0f64..std::f64::consts::TAU,
        prop::collection::vec(0usize..64, 1..4),
        0.0f64..1.0,
        prop::bool::ANY,
    )
        .prop_map(
            move |(region, family, uni, k, angle, picks, t, zero_radii)| {
                let mut pts: Vec<Point2<f64>> = uni
                    .iter()
                    .map(|&(k, a, b)| point_in(&region, k, a, b))
                    .collect();
                match family {
                    // Nearly coincident: copies of some sites moved by 10^-k.
                    1 => {
                        let gap = 10f64.powi(-(k as i32));
                        for &p in &picks {
                            let base = pts[p % pts.len()];
                            let q = base + Vector2::new(angle.cos(), angle.sin()) * gap;
                            pts.push(q);
                        }
                    }
                    // On vertices and edges.
                    2 => {
                        for &p in &picks {
                            let (a, b) = (region[p % n], region[(p + 1) % n]);
                            pts.push(a);
                            pts.push(a + (b - a) * t);
                        }
                    }
                    // Cocircular: a lattice, and a ring about the first site.
                    3 => {
                        let m = 2 + k as usize % 5;
                        let (lo, hi) = region
                            .iter()
                            .fold((region[0], region[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
                        for a in 0..m {
                            for b in 0..m {
                                pts.push(Point2::new(
                                    lo.x + (hi.x - lo.x) * (a as f64 + 0.5) / m as f64,
                                    lo.y + (hi.y - lo.y) * (b as f64 + 0.5) / m as f64,
                                ));
                            }
                        }
                        let c = pts[0];
                        let rad = 0.1 * (hi - lo).amin().max(1e-6);
                        for j in 0..6 {
                            let (s, co) =
                                (angle + std::f64::consts::TAU * j as f64 / 6.0).sin_cos();
                            pts.push(c + Vector2::new(co, s) * rad);
                        }
                    }
                    _ => {}
                }
                // Keep the sites in the region (in the unit frame) and distinct.
                let poly = ConvexPolygon::new(region.clone()).expect("a unit region");
                pts.retain(|q| poly.contains(q));
                pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
                pts.dedup();
                if pts.is_empty() {
                    pts.push(point_in(&region, 0, 0.3, 0.3));
                }
                let diam = poly.diameter();
                let sites = pts
                    .iter()
                    .enumerate()
                    .map(|(i, &q)| {
                        let r = if zero_radii {
                            0.0
                        } else {
                            0.02 * diam * ((i * 7919 % 13) as f64 / 13.0)
                        };
                        (q, r)
                    })
                    .collect();
                (region, sites)
            },
        )
}

fn config() -> impl Strategy<Value = Config> {
    (
        unit_region().prop_flat_map(sites_for),
        -3.0f64..3.0,
        prop_oneof![Just(0.0), 0.0f64..7.0],
        0.0f64..std::f64::consts::TAU,
    )
        .prop_map(|((region, sites), s, o, a)| {
            let offset = if o == 0.0 {
                Vector2::zeros()
            } else {
                Vector2::new(a.cos(), a.sin()) * 10f64.powf(o)
            };
            Config {
                region,
                sites,
                offset,
                scale: 10f64.powf(s),
            }
        })
}

/// The rounding slack of a configuration: relative to its size and to its coordinates.
fn slack(region: &ConvexPolygon) -> f64 {
    let (lo, hi) = region.bounding_box();
    let mag = lo.coords.amax().max(hi.coords.amax());
    1e-9 * region.diameter() + 1e3 * f64::EPSILON * mag
}

/// Query points: a grid over the bounding box, kept in the region, and the sites.
fn queries(region: &ConvexPolygon, disks: &[Disk]) -> Vec<Point2<f64>> {
    let (lo, hi) = region.bounding_box();
    let k = 17;
    let mut out: Vec<Point2<f64>> = (0..=k)
        .flat_map(|a| {
            (0..=k).map(move |b| {
                Point2::new(
                    lo.x + (hi.x - lo.x) * a as f64 / k as f64,
                    lo.y + (hi.y - lo.y) * b as f64 / k as f64,
                )
            })
        })
        .filter(|q| region.contains(q))
        .collect();
    out.extend(disks.iter().map(Disk::center));
    out
}

/// A coincidence error must name a pair that is close by the documented rule.
fn assert_coincident_pair(region: &ConvexPolygon, disks: &[Disk], e: &Error) {
    match e {
        Error::CoincidentRobots { first, second, .. } => {
            let d = (disks[*first].center() - disks[*second].center()).norm();
            let (lo, hi) = region.bounding_box();
            let mag = lo.coords.amax().max(hi.coords.amax());
            let rule = 1e-12 * (hi - lo).norm() + 8.0 * f64::EPSILON * mag;
            assert!(
                d <= rule * (1.0 + 1e-9),
                "refused {first}, {second} at {d} > {rule}"
            );
        }
        e => panic!("unexpected {e}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn voronoi_cells_tile_the_region_at_any_scale_and_offset(cfg in config()) {
        let Some((region, disks)) = cfg.build(&cfg.offset) else { return Ok(()) };
        let sites: Vec<_> = disks.iter().map(Disk::center).collect();
        let mut part = Partitioner::new();
        let v = match part.voronoi_cells(&region, &sites) {
            Ok(v) => v,
            Err(e) => {
                assert_coincident_pair(&region, &disks, &e);
                // The per-robot route refuses too.
                prop_assert!(voronoi_cell(0, &region, &sites).is_err());
                return Ok(());
            }
        };
        // Within a relative 1e-9, plus what the coordinates' own rounding allows (far from
        // the origin a vertex is only known to an ulp of its coordinates).
        let total: f64 = v.iter().map(Cell::area).sum();
        let (lo, hi) = region.bounding_box();
        let mag = lo.coords.amax().max(hi.coords.amax());
        let area_tol = 1e-9 * region.area() + 10.0 * f64::EPSILON * mag * region.diameter();
        prop_assert!((total - region.area()).abs() <= area_tol, "{total} vs {}", region.area());
        for c in &v {
            prop_assert!(c.area() >= -1e-12 * region.area());
            for q in c.vertices() {
                prop_assert!(region.contains(q), "{q:?}");
            }
        }
        // Per robot: the same cells.
        for i in [0, sites.len() / 2, sites.len() - 1] {
            let one = voronoi_cell(i, &region, &sites).expect("as the team");
            prop_assert!((one.area() - v[i].area()).abs() <= area_tol);
        }
        // Translation: the same configuration at the origin has the same areas, to the
        // precision the offset's coordinates carry.
        if cfg.offset != Vector2::zeros() {
            let min_gap = sites.iter().enumerate().flat_map(|(i, a)| {
                sites[i + 1..].iter().map(move |b| (a - b).norm())
            }).fold(f64::INFINITY, f64::min);
            if let Some((here, d0)) = cfg.build(&Vector2::zeros())
                && min_gap > 1e-6 * region.diameter()
            {
                let s0: Vec<_> = d0.iter().map(Disk::center).collect();
                let v0 = part.voronoi_cells(&here, &s0).expect("distinct at the origin too");
                let tol = 1e-9 * region.area()
                    + 1e3 * slack(&region) * region.diameter() * (region.diameter() / min_gap).min(1e3);
                for (a, b) in v.iter().zip(&v0) {
                    prop_assert!((a.area() - b.area()).abs() <= tol, "{} vs {} ({tol})", a.area(), b.area());
                }
            }
        }
    }

    #[test]
    fn guaranteed_within_true_voronoi_within_dual_at_any_scale(
        cfg in config(),
        seeds in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 3),
    ) {
        let Some((region, disks)) = cfg.build(&cfg.offset) else { return Ok(()) };
        let tol = 1e-4 * region.diameter();
        let mut part = Partitioner::new();
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        if let Err(e) = part.guaranteed_and_dual_cells_into(&region, &disks, tol, &mut gv, &mut dgv) {
            assert_coincident_pair(&region, &disks, &e);
            let sites: Vec<_> = disks.iter().map(Disk::center).collect();
            prop_assert!(part.voronoi_cells(&region, &sites).is_err(), "V must refuse too");
            prop_assert!(guaranteed_cell(0, &region, &disks, tol).is_err());
            return Ok(());
        }
        let s = slack(&region);
        let qs = queries(&region, &disks);
        for c in gv.iter().chain(&dgv) {
            for q in c.vertices() {
                prop_assert!(region.contains(q), "{:?} vertex {q:?}", c.kind());
            }
        }
        // gV inside the exact gV: disjoint, and surely closer.
        for q in &qs {
            for (i, g) in gv.iter().enumerate() {
                if !g.contains(q) {
                    continue;
                }
                let di = (q - disks[i].center()).norm();
                for (j, dj) in disks.iter().enumerate() {
                    if j != i {
                        let gap = (q - dj.center()).norm() - di - disks[i].radius() - dj.radius();
                        prop_assert!(gap >= -s - 2.0 * tol, "{q:?} in gV_{i}, {gap} from robot {j}");
                    }
                }
            }
        }
        // True positions in the disks: gV ⊆ V(p) ⊆ dgV.
        for (u, w) in &seeds {
            let p: Vec<Point2<f64>> = disks.iter().enumerate().map(|(k, d)| {
                let t = std::f64::consts::TAU * ((u + k as f64 * 0.618) % 1.0);
                let rho = d.radius() * ((w + k as f64 * 0.414) % 1.0).sqrt();
                d.center() + Vector2::new(t.cos(), t.sin()) * rho
            }).collect();
            for q in &qs {
                let dist: Vec<f64> = p.iter().map(|pk| (q - pk).norm()).collect();
                for i in 0..disks.len() {
                    let others = dist.iter().enumerate().filter(|&(j, _)| j != i)
                        .map(|(_, &d)| d).fold(f64::INFINITY, f64::min);
                    if gv[i].contains(q) {
                        prop_assert!(dist[i] <= others + s, "{q:?} in gV_{i}, not in V_{i}(p)");
                    }
                    if dist[i] + s < others {
                        prop_assert!(dgv[i].contains(q), "{q:?} in V_{i}(p), not in dgV_{i}");
                    }
                }
            }
        }
        // The per-robot functions agree with the team, within a relative 1e-9 plus the
        // coordinates' own rounding (far from the origin a vertex is known to an ulp only).
        let (lo, hi) = region.bounding_box();
        let mag = lo.coords.amax().max(hi.coords.amax());
        let area_tol = 1e-9 * region.area() + 10.0 * f64::EPSILON * mag * region.diameter();
        for i in [0, disks.len() - 1] {
            let g = guaranteed_cell(i, &region, &disks, tol).expect("as the team");
            let d = dual_guaranteed_cell(i, &region, &disks, tol).expect("as the team");
            prop_assert!((g.area() - gv[i].area()).abs() <= area_tol, "gV {} vs {}", g.area(), gv[i].area());
            prop_assert!((d.area() - dgv[i].area()).abs() <= area_tol, "dgV {} vs {}", d.area(), dgv[i].area());
        }
    }
}

/// A configuration whose first site lies 10^e of the region (e from −13 to −2) inside one of
/// its edges, so that the region's boundary is seen from it nearly along that edge: where
/// its cell's vertices on the boundary are worst conditioned.
fn grazing_config() -> impl Strategy<Value = Config> {
    (
        unit_region(),
        0usize..8,
        0.05f64..0.95,
        -13.0f64..-2.0,
        prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..0.03), 1..5),
        -3.0f64..3.0,
        prop_oneof![Just(0.0), 0.0f64..7.0],
    )
        .prop_map(|(region, edge, t, e, others, s, o)| {
            let n = region.len();
            let (a, b) = (region[edge % n], region[(edge + 1) % n]);
            let d = b - a;
            let inward = Vector2::new(-d.y, d.x) / d.norm();
            let first = a + d * t + inward * 10f64.powf(e);
            let mut sites = vec![(first, 0.0)];
            for (k, (u, v, r)) in others.into_iter().enumerate() {
                sites.push((point_in(&region, k, u, v), r));
            }
            Config {
                region,
                sites,
                offset: Vector2::new(1.0, 0.6) * (10f64.powf(o) - 1.0),
                scale: 10f64.powf(s),
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Points of the region's boundary (its vertices, and points along its edges) that some
    /// true positions in the disks give to robot i are in dgV_i, and those of gV_i are given
    /// to i by every such positions: the cells' vertices on the boundary stay on it, however
    /// nearly along an edge the robot sees it.
    #[test]
    fn the_boundary_seen_along_an_edge_is_in_the_right_cells(cfg in grazing_config()) {
        let Some((region, disks)) = cfg.build(&cfg.offset) else { return Ok(()) };
        let tol = 1e-4 * region.diameter();
        let (mut gv, mut dgv) = (Vec::new(), Vec::new());
        if Partitioner::new()
            .guaranteed_and_dual_cells_into(&region, &disks, tol, &mut gv, &mut dgv)
            .is_err()
        {
            return Ok(());
        }
        let s = slack(&region);
        let v = region.vertices();
        let boundary = (0..v.len()).flat_map(|k| {
            let (a, b) = (v[k], v[(k + 1) % v.len()]);
            (0..8).map(move |j| a + (b - a) * (j as f64 / 8.0))
        });
        for q in boundary {
            for i in 0..disks.len() {
                let near = |k: usize| (q - disks[k].center()).norm();
                let others = (0..disks.len()).filter(|&j| j != i);
                let best_other = others.clone().map(|j| near(j) + disks[j].radius()).fold(f64::INFINITY, f64::min);
                if near(i) - disks[i].radius() + s < best_other {
                    prop_assert!(dgv[i].contains(&q), "{q:?} may be robot {i}'s, not in dgV_{i}");
                }
                if gv[i].contains(&q) {
                    let worst_other = others.map(|j| near(j) - disks[j].radius()).fold(f64::INFINITY, f64::min);
                    prop_assert!(near(i) + disks[i].radius() <= worst_other + s + 2.0 * tol, "{q:?} in gV_{i}");
                }
            }
        }
    }
}

/// A random case of the test above (64,420 cases in): a region vertex seen from robot 0
/// nearly along an edge that passes 1e-4 of the region from it; the envelope took the worse
/// conditioned edge's radius there and put the vertex 1.7e-12 of its radius inside.
#[test]
fn a_region_vertex_seen_along_an_edge_is_in_dgv() {
    let s = 0.561433893168722;
    let at = |x: f64, y: f64| Point2::new(x * s, y * s);
    let region = ConvexPolygon::new(vec![
        at(1.0, 0.5),
        at(0.2591231629491423, 0.8348164170964674),
        at(0.23208660251050184, 0.17740192182840886),
    ])
    .expect("a triangle");
    let disks = [
        Disk::new(at(0.4788617743326905, 0.28107510193740537), 0.0).expect("a disk"),
        Disk::new(
            at(0.5977522247511516, 0.5264584668448602),
            0.0025628395976262115 * s,
        )
        .expect("a disk"),
    ];
    let dgv = Partitioner::new()
        .dual_guaranteed_cells(&region, &disks, 1e-4 * region.diameter())
        .expect("cells");
    let corner = region.vertices()[2];
    assert!(
        (corner - disks[0].center()).norm() < (corner - disks[1].center()).norm(),
        "the corner is robot 0's"
    );
    assert!(dgv[0].contains(&corner), "{:?}", dgv[0].vertices());
}

//! Oracles and invariants for the coverage layer.

use coverage_control::Error;
use coverage_control::coverage::{
    Density, FnDensity, Gaussian, GaussianMixture, GridDensity, Moments, Uniform,
    centroid_error_bound, centroid_error_bound_from_moments, coverage_cost, expected_cost,
    expected_cost_gradient, mass, mass_with_tolerance, moments, moments_with_tolerance,
};
use coverage_control::geometry::ConvexPolygon;
use nalgebra::{Matrix2, Point2, Vector2};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

fn p(x: f64, y: f64) -> Point2<f64> {
    Point2::new(x, y)
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(p(x0, y0), p(x1, y1)).unwrap()
}

/// Keeps the part of a convex polygon where n·q ≤ h.
fn clip(poly: &[Point2<f64>], n: Vector2<f64>, h: f64) -> Vec<Point2<f64>> {
    let mut out = Vec::new();
    for k in 0..poly.len() {
        let a = poly[k];
        let b = poly[(k + 1) % poly.len()];
        let (da, db) = (h - n.dot(&a.coords), h - n.dot(&b.coords));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// Voronoi cells of `sites` in the square [0, side]², by clipping with bisectors.
fn voronoi_cells(sites: &[Point2<f64>], side: f64) -> Vec<ConvexPolygon> {
    sites
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let mut poly = rect(0.0, 0.0, side, side).vertices().to_vec();
            for (j, t) in sites.iter().enumerate() {
                if i != j {
                    let n = t - s;
                    let h = n.dot(&((s.coords + t.coords) * 0.5));
                    poly = clip(&poly, n, h);
                }
            }
            ConvexPolygon::new(poly).ok()
        })
        .collect()
}

/// erf(v) − erf(u), through erfc on the tails. (libm rather than statrs: statrs 0.19's erf
/// is off by up to ~5e-11, too coarse for a 1e-10 oracle.)
fn erf_diff(u: f64, v: f64) -> f64 {
    if v < 0.0 {
        // Both in the left tail: mirror into the right one.
        erf_diff(-v, -u)
    } else if u > 0.0 {
        libm::erfc(u) - libm::erfc(v)
    } else {
        libm::erf(v) - libm::erf(u)
    }
}

/// ∫_a^b (1, x, x²) e^{−(x−μ)²/(2σ²)} dx in closed form.
fn gauss_1d(a: f64, b: f64, mu: f64, s: f64) -> [f64; 3] {
    let r2 = std::f64::consts::SQRT_2;
    let i0 = s
        * (std::f64::consts::PI / 2.0).sqrt()
        * erf_diff((a - mu) / (s * r2), (b - mu) / (s * r2));
    let (ea, eb) = (
        (-(a - mu).powi(2) / (2.0 * s * s)).exp(),
        (-(b - mu).powi(2) / (2.0 * s * s)).exp(),
    );
    // ∫(x−μ)e = σ²(e_a − e_b), ∫(x−μ)²e = σ²(I0 + (a−μ)e_a − (b−μ)e_b).
    let c1 = s * s * (ea - eb);
    let c2 = s * s * (i0 + (a - mu) * ea - (b - mu) * eb);
    [i0, c1 + mu * i0, c2 + 2.0 * mu * c1 + mu * mu * i0]
}

/// Exact moments of an axis-aligned Gaussian (diagonal Σ) over a rectangle.
fn gaussian_rect_oracle(
    r: [f64; 4],
    mu: Point2<f64>,
    sx: f64,
    sy: f64,
) -> (f64, Vector2<f64>, f64) {
    let gx = gauss_1d(r[0], r[2], mu.x, sx);
    let gy = gauss_1d(r[1], r[3], mu.y, sy);
    (
        gx[0] * gy[0],
        Vector2::new(gx[1] * gy[0], gx[0] * gy[1]),
        gx[2] * gy[0] + gx[0] * gy[2],
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

fn paper_density() -> Gaussian {
    Gaussian::isotropic(p(2.0, 2.0), 12.5_f64.sqrt()).unwrap()
}

fn max_rel_error(m: &Moments, mass: f64, first: Vector2<f64>, second: f64) -> f64 {
    rel(m.mass(), mass)
        .max((m.first_moment() - first).norm() / first.norm())
        .max(rel(m.second_moment(), second))
}

#[test]
fn uniform_rectangle_and_triangle_closed_forms() {
    let r = rect(1.0, 2.0, 4.0, 3.0);
    let m = moments(&r, &Uniform::with_weight(2.0).unwrap()).unwrap();
    assert!(rel(m.mass(), 6.0) < 1e-14);
    assert!((m.centroid().unwrap() - p(2.5, 2.5)).norm() < 1e-14);
    // Central polar moment of a w×h rectangle: A(w² + h²)/12, here with weight 2.
    let central = 2.0 * 3.0 * (9.0 + 1.0) / 12.0;
    assert!(rel(m.central_second_moment(), central) < 1e-13);
    assert!(rel(m.second_moment(), central + 6.0 * 12.5) < 1e-13);

    let t = ConvexPolygon::new(vec![p(0.0, 0.0), p(3.0, 0.0), p(0.0, 4.0)]).unwrap();
    let m = moments(&t, &Uniform::new()).unwrap();
    assert!(rel(m.mass(), 6.0) < 1e-14);
    assert!((m.centroid().unwrap() - p(1.0, 4.0 / 3.0)).norm() < 1e-14);
    // ∫x² over the right triangle with legs a, b is a³b/12; ∫y² is ab³/12.
    assert!(rel(m.second_moment(), (27.0 * 4.0 + 3.0 * 64.0) / 12.0) < 1e-13);
}

#[test]
fn gaussian_matches_erf_oracle_on_rectangles() {
    let g = paper_density();
    let sigma = 12.5_f64.sqrt();
    for r in [
        [0.0, 0.0, 10.0, 10.0],
        [3.0, 1.0, 4.5, 2.2],
        [7.0, 8.0, 10.0, 10.0],
        [0.0, 0.0, 2.0, 2.0],
    ] {
        let m = moments(&rect(r[0], r[1], r[2], r[3]), &g).unwrap();
        let (mass, first, second) = gaussian_rect_oracle(r, p(2.0, 2.0), sigma, sigma);
        let e = max_rel_error(&m, mass, first, second);
        assert!(e < 1e-10, "rectangle {r:?}: relative error {e:e}");
    }
    // Anisotropic (diagonal covariance) with a weight.
    let g = Gaussian::new(p(4.0, 6.0), Matrix2::new(0.5, 0.0, 0.0, 3.0))
        .unwrap()
        .with_weight(2.5)
        .unwrap();
    let r = [3.0, 1.0, 9.0, 7.0];
    let m = moments(&rect(r[0], r[1], r[2], r[3]), &g).unwrap();
    let (mass, first, second) =
        gaussian_rect_oracle(r, p(4.0, 6.0), 0.5_f64.sqrt(), 3.0_f64.sqrt());
    assert!(max_rel_error(&m, 2.5 * mass, 2.5 * first, 2.5 * second) < 1e-10);
}

#[test]
fn paper_density_on_voronoi_cells_meets_1e_10() {
    // Reference: the generic adaptive cubature (an independent code path) at 1e-13.
    let g = paper_density();
    let reference = FnDensity::new(|q: &Point2<f64>| g.value(q));
    let mut rng = StdRng::seed_from_u64(7);
    let sites: Vec<_> = (0..12)
        .map(|_| p(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0)))
        .collect();
    let cells = voronoi_cells(&sites, 10.0);
    assert!(cells.len() >= 10);
    let mut worst = 0.0_f64;
    for cell in &cells {
        let m = moments(cell, &g).unwrap();
        let r = moments_with_tolerance(cell, &reference, 1e-13).unwrap();
        worst = worst.max(max_rel_error(
            &m,
            r.mass(),
            r.first_moment(),
            r.second_moment(),
        ));
    }
    assert!(worst < 1e-10, "worst relative error {worst:e}");
}

#[test]
fn mass_alone_matches_the_erf_oracle_and_the_full_moments() {
    // Rectangles from planner-cell size to the whole region, near the peak and far in the
    // tail: the mass-only route (a third of the work on small cells) against erf.
    let mut rng = StdRng::seed_from_u64(23);
    let sigma = 12.5_f64.sqrt();
    let paper = paper_density();
    let tilted = Gaussian::new(p(4.0, 6.0), Matrix2::new(0.5, 0.0, 0.0, 3.0))
        .unwrap()
        .with_weight(2.5)
        .unwrap();
    let mut worst = 0.0_f64;
    for trial in 0..300 {
        let w = 10f64.powf(rng.random_range(-2.0..0.7));
        let h = w * rng.random_range(0.3..3.0);
        let (x0, y0) = (rng.random_range(-5.0..15.0), rng.random_range(-5.0..15.0));
        let r = [x0, y0, x0 + w, y0 + h];
        let cell = rect(r[0], r[1], r[2], r[3]);
        let (m, exact) = if trial % 2 == 0 {
            (
                mass(&cell, &paper).unwrap(),
                gaussian_rect_oracle(r, p(2.0, 2.0), sigma, sigma).0,
            )
        } else {
            let (sx, sy) = (0.5_f64.sqrt(), 3.0_f64.sqrt());
            (
                mass(&cell, &tilted).unwrap(),
                2.5 * gaussian_rect_oracle(r, p(4.0, 6.0), sx, sy).0,
            )
        };
        if exact > 1e-250 {
            worst = worst.max(rel(m, exact));
        }
    }
    assert!(worst < 1e-10, "worst relative mass error {worst:e}");
    // Every density's mass is its moments' mass, through its own hook or the default.
    let cell =
        ConvexPolygon::new(vec![p(1.0, 1.0), p(3.5, 1.5), p(3.0, 4.0), p(0.5, 3.0)]).unwrap();
    let mixture = GaussianMixture::new(vec![paper, tilted]).unwrap();
    let grid = GridDensity::new(
        p(0.0, 0.0),
        Vector2::new(0.5, 0.5),
        12,
        12,
        (0..144).map(|k| 1.0 + (k % 7) as f64).collect(),
    )
    .unwrap();
    let from_fn = FnDensity::new(|q: &Point2<f64>| 1.0 + q.x * q.y);
    let densities: [&dyn Density; 5] = [&paper, &mixture, &Uniform::new(), &grid, &from_fn];
    for d in densities {
        let m = moments(&cell, d).unwrap().mass();
        let alone = mass_with_tolerance(&cell, d, 1e-12).unwrap();
        assert!(rel(alone, m) < 2e-10, "{alone} vs {m}");
    }
    assert!(mass_with_tolerance(&cell, &paper, 0.0).is_err());
}

#[test]
fn narrow_gaussian_at_a_corner_meets_1e_8() {
    // σ = 0.3 peaking exactly at a corner of the cell: the erf oracle is exact.
    let sigma = 0.3;
    let g = Gaussian::isotropic(p(2.0, 2.0), sigma).unwrap();
    for r in [[2.0, 2.0, 5.0, 4.0], [-1.0, 0.5, 2.0, 2.0]] {
        let m = moments(&rect(r[0], r[1], r[2], r[3]), &g).unwrap();
        let (mass, first, second) = gaussian_rect_oracle(r, p(2.0, 2.0), sigma, sigma);
        let e = max_rel_error(&m, mass, first, second);
        assert!(e < 1e-8, "rectangle {r:?}: relative error {e:e}");
    }
    // A triangle with the peak at a vertex, against the generic cubature at 1e-12.
    let t = ConvexPolygon::new(vec![p(2.0, 2.0), p(5.0, 3.0), p(3.0, 6.0)]).unwrap();
    let reference = FnDensity::new(|q: &Point2<f64>| g.value(q));
    let r = moments_with_tolerance(&t, &reference, 1e-12).unwrap();
    let m = moments(&t, &g).unwrap();
    let e = max_rel_error(&m, r.mass(), r.first_moment(), r.second_moment());
    assert!(e < 1e-8, "triangle: relative error {e:e}");
}

#[test]
fn mixture_is_the_sum_of_its_parts() {
    let a = Gaussian::isotropic(p(2.0, 3.0), 1.5).unwrap();
    let b = Gaussian::new(p(7.0, 6.0), Matrix2::new(2.0, 0.8, 0.8, 1.0))
        .unwrap()
        .with_weight(0.4)
        .unwrap();
    let mix = GaussianMixture::new(vec![a, b]).unwrap();
    let cell =
        ConvexPolygon::new(vec![p(1.0, 1.0), p(8.0, 2.0), p(9.0, 8.0), p(2.0, 7.0)]).unwrap();
    let sum = moments(&cell, &a).unwrap() + moments(&cell, &b).unwrap();
    let m = moments(&cell, &mix).unwrap();
    assert!(max_rel_error(&m, sum.mass(), sum.first_moment(), sum.second_moment()) < 1e-12);
    let q = p(4.0, 4.0);
    assert!(rel(mix.value(&q), a.value(&q) + b.value(&q)) < 1e-15);
    assert!(GaussianMixture::new(vec![]).is_err());
}

#[test]
fn mass_is_additive_when_a_cell_is_cut() {
    let whole = vec![p(0.5, 0.5), p(9.0, 1.5), p(8.0, 9.0), p(1.0, 7.5)];
    let n = Vector2::new(1.0, 0.6);
    let h = 6.0;
    let left = ConvexPolygon::new(clip(&whole, n, h)).unwrap();
    let right = ConvexPolygon::new(clip(&whole, -n, -h)).unwrap();
    let whole = ConvexPolygon::new(whole).unwrap();
    let grid = GridDensity::sample(p(0.0, 0.0), Vector2::new(0.5, 0.5), 21, 21, |q| {
        1.0 + (q.x * 0.7).sin().abs() + 0.1 * q.y
    })
    .unwrap();
    let ramp = FnDensity::new(|q: &Point2<f64>| 1.0 + q.x * q.y);
    let densities: [&dyn Density; 4] = [&Uniform::new(), &paper_density(), &grid, &ramp];
    for d in densities {
        let w = moments(&whole, d).unwrap();
        let s = moments(&left, d).unwrap() + moments(&right, d).unwrap();
        assert!(max_rel_error(&s, w.mass(), w.first_moment(), w.second_moment()) < 1e-10);
    }
}

#[test]
fn grid_sampling_a_gaussian_converges_to_it() {
    let g = Gaussian::isotropic(p(4.0, 5.0), 1.5).unwrap();
    let cell =
        ConvexPolygon::new(vec![p(1.0, 2.0), p(8.0, 1.0), p(7.0, 9.0), p(2.5, 8.0)]).unwrap();
    let exact = moments(&cell, &g).unwrap();
    let mut errors = Vec::new();
    for n in [11, 21, 41, 81, 161] {
        let h = 10.0 / (n - 1) as f64;
        let grid =
            GridDensity::sample(p(0.0, 0.0), Vector2::new(h, h), n, n, |q| g.value(q)).unwrap();
        let m = moments(&cell, &grid).unwrap();
        errors.push(
            rel(m.mass(), exact.mass())
                + (m.centroid().unwrap() - exact.centroid().unwrap()).norm(),
        );
    }
    // Bilinear interpolation converges as h²: each halving cuts the error about four times.
    for w in errors.windows(2) {
        assert!(w[1] < w[0] / 3.0, "errors {errors:?}");
    }
    assert!(errors[4] < 1e-3);
}

#[test]
fn grid_moments_are_exact_for_a_bilinear_field() {
    let f = |q: &Point2<f64>| 1.0 + 0.3 * q.x + 0.2 * q.y + 0.05 * q.x * q.y;
    let grid = GridDensity::sample(p(0.0, 0.0), Vector2::new(0.7, 1.3), 16, 9, f).unwrap();
    let cell =
        ConvexPolygon::new(vec![p(0.3, 0.2), p(9.0, 1.0), p(8.5, 9.9), p(1.0, 8.0)]).unwrap();
    let m = moments(&cell, &grid).unwrap();
    let r = moments_with_tolerance(&cell, &FnDensity::new(f), 1e-13).unwrap();
    assert!(max_rel_error(&m, r.mass(), r.first_moment(), r.second_moment()) < 1e-12);
    // Zero outside the grid.
    assert_eq!(grid.value(&p(-0.1, 1.0)), 0.0);
    let outside = rect(20.0, 20.0, 21.0, 21.0);
    assert_eq!(moments(&outside, &grid).unwrap().centroid(), None);
}

#[test]
fn invalid_densities_and_inputs_are_errors() {
    let cell = rect(0.0, 0.0, 1.0, 1.0);
    let negative = FnDensity::new(|q: &Point2<f64>| q.x - 0.5);
    assert!(matches!(
        moments(&cell, &negative),
        Err(Error::InvalidDensity { .. })
    ));
    let inf = FnDensity::new(|_: &Point2<f64>| f64::INFINITY);
    assert!(matches!(
        moments(&cell, &inf),
        Err(Error::InvalidDensity { .. })
    ));
    assert!(moments_with_tolerance(&cell, &Uniform::new(), 0.0).is_err());
    let u = Uniform::new();
    assert!(matches!(
        coverage_cost(std::slice::from_ref(&cell), &[], &u),
        Err(Error::DimensionMismatch { .. })
    ));
    let bad_cov = Matrix2::new(1.0, 0.0, 0.0, -1.0);
    assert!(matches!(
        expected_cost(std::slice::from_ref(&cell), &[p(0.5, 0.5)], &[bad_cov], &u),
        Err(Error::NotPositiveDefinite { .. })
    ));
    let zero = moments(&cell, &Uniform::with_weight(0.0).unwrap()).unwrap();
    assert_eq!(zero.centroid(), None);
}

#[test]
fn expected_cost_gradient_matches_finite_differences() {
    let cells = voronoi_cells(&[p(2.0, 2.0), p(7.0, 3.0), p(5.0, 8.0)], 10.0);
    let mut means = vec![p(2.5, 1.5), p(6.0, 3.5), p(4.0, 7.0)];
    let covs = vec![Matrix2::identity() * 0.1; 3];
    let phi = paper_density();
    let grad = expected_cost_gradient(&cells, &means, &phi).unwrap();
    let h = 1e-5;
    for i in 0..3 {
        for axis in 0..2 {
            means[i][axis] += h;
            let up = expected_cost(&cells, &means, &covs, &phi).unwrap();
            means[i][axis] -= 2.0 * h;
            let down = expected_cost(&cells, &means, &covs, &phi).unwrap();
            means[i][axis] += h;
            let fd = (up - down) / (2.0 * h);
            assert!(
                (fd - grad[i][axis]).abs() < 1e-6 * (1.0 + fd.abs()),
                "{fd} vs {}",
                grad[i][axis]
            );
        }
    }
}

#[test]
fn expected_cost_matches_monte_carlo() {
    let cell =
        ConvexPolygon::new(vec![p(1.0, 1.0), p(6.0, 2.0), p(5.0, 6.0), p(1.5, 5.0)]).unwrap();
    let phi = paper_density();
    let mean = p(3.0, 3.5);
    let cov = Matrix2::new(0.6, 0.25, 0.25, 0.3);
    let expected = expected_cost(std::slice::from_ref(&cell), &[mean], &[cov], &phi).unwrap();
    let m = moments(&cell, &phi).unwrap();
    let l = cov.cholesky().unwrap().l();
    let mut rng = StdRng::seed_from_u64(2024);
    let n = 20_000;
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let z = Vector2::new(rng.sample(StandardNormal), rng.sample(StandardNormal));
        let pos = mean + l * z;
        // The first few by a fresh integration, the rest from the moments computed once.
        samples.push(if k < 200 {
            coverage_cost(std::slice::from_ref(&cell), &[pos], &phi).unwrap()
        } else {
            m.cost_about(&pos)
        });
    }
    let avg = samples.iter().sum::<f64>() / n as f64;
    let var = samples.iter().map(|s| (s - avg).powi(2)).sum::<f64>() / (n - 1) as f64;
    let stderr = (var / n as f64).sqrt();
    assert!(
        (avg - expected).abs() < 4.0 * stderr,
        "MC {avg} ± {stderr} vs {expected}"
    );
}

#[test]
fn proposition_one_zero_mass_convention() {
    let inner = rect(0.0, 0.0, 1.0, 1.0);
    let outer = rect(0.0, 0.0, 3.0, 4.0);
    let zero = Uniform::with_weight(0.0).unwrap();
    assert!((centroid_error_bound(&inner, &outer, &zero).unwrap() - 5.0).abs() < 1e-12);
    let m = moments(&outer, &Uniform::new()).unwrap();
    assert_eq!(centroid_error_bound_from_moments(&m, &m, 5.0).unwrap(), 0.0);
    assert_eq!(
        centroid_error_bound_from_moments(&Moments::zero(), &m, 5.0).unwrap(),
        5.0
    );
    assert!(centroid_error_bound_from_moments(&m, &m, -1.0).is_err());
}

#[derive(Debug, Clone)]
enum AnyDensity {
    Uniform(Uniform),
    Gaussian(Gaussian),
    Mixture(GaussianMixture),
    Grid(GridDensity),
}

impl AnyDensity {
    fn get(&self) -> &dyn Density {
        match self {
            AnyDensity::Uniform(d) => d,
            AnyDensity::Gaussian(d) => d,
            AnyDensity::Mixture(d) => d,
            AnyDensity::Grid(d) => d,
        }
    }
}

fn arb_density() -> impl Strategy<Value = AnyDensity> {
    prop_oneof![
        Just(AnyDensity::Uniform(Uniform::new())),
        (0.0..10.0, 0.0..10.0, 0.3..5.0)
            .prop_map(|(x, y, s)| AnyDensity::Gaussian(Gaussian::isotropic(p(x, y), s).unwrap())),
        (
            0.0..10.0,
            0.0..10.0,
            0.3..3.0,
            0.3..3.0,
            -0.9..0.9,
            0.0..10.0,
            0.0..10.0
        )
            .prop_map(|(x, y, sx, sy, rho, x2, y2)| {
                let c = rho * sx * sy;
                let a = Gaussian::new(p(x, y), Matrix2::new(sx * sx, c, c, sy * sy)).unwrap();
                let b = Gaussian::isotropic(p(x2, y2), 1.0)
                    .unwrap()
                    .with_weight(0.5)
                    .unwrap();
                AnyDensity::Mixture(GaussianMixture::new(vec![a, b]).unwrap())
            }),
        prop::collection::vec(0.0..5.0, 36).prop_map(|v| {
            AnyDensity::Grid(
                GridDensity::new(p(0.0, 0.0), Vector2::new(2.0, 2.0), 6, 6, v).unwrap(),
            )
        }),
    ]
}

/// A half-plane cut n·q ≤ h through a random point of the square.
fn arb_cut() -> impl Strategy<Value = (Vector2<f64>, f64)> {
    (0.0..std::f64::consts::TAU, 1.0..9.0, 1.0..9.0).prop_map(|(t, x, y)| {
        let n = Vector2::new(t.cos(), t.sin());
        (n, n.dot(&Vector2::new(x, y)))
    })
}

fn apply_cuts(base: Vec<Point2<f64>>, cuts: &[(Vector2<f64>, f64)]) -> Vec<Point2<f64>> {
    cuts.iter().fold(base, |poly, (n, h)| {
        if poly.len() >= 3 {
            clip(&poly, *n, *h)
        } else {
            poly
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn centroid_of_a_convex_cell_lies_inside(
        cuts in prop::collection::vec(arb_cut(), 1..5),
        density in arb_density(),
    ) {
        let poly = apply_cuts(rect(0.0, 0.0, 10.0, 10.0).vertices().to_vec(), &cuts);
        if let Ok(cell) = ConvexPolygon::new(poly) {
            let m = moments(&cell, density.get()).unwrap();
            if let Some(c) = m.centroid() {
                prop_assert!(cell.contains(&c), "centroid {c} outside {:?}", cell.vertices());
            }
        }
    }

    #[test]
    fn proposition_one_holds_for_nested_cells(
        outer_cuts in prop::collection::vec(arb_cut(), 0..3),
        middle_cuts in prop::collection::vec(arb_cut(), 1..3),
        inner_cuts in prop::collection::vec(arb_cut(), 1..3),
        density in arb_density(),
    ) {
        let w = apply_cuts(rect(0.0, 0.0, 10.0, 10.0).vertices().to_vec(), &outer_cuts);
        let v = apply_cuts(w.clone(), &middle_cuts);
        let u = apply_cuts(v.clone(), &inner_cuts);
        let (Ok(w), Ok(v), Ok(u)) = (ConvexPolygon::new(w), ConvexPolygon::new(v), ConvexPolygon::new(u)) else {
            return Ok(());
        };
        let d = density.get();
        let (mu, mv) = (moments(&u, d).unwrap(), moments(&v, d).unwrap());
        let bound = centroid_error_bound(&u, &w, d).unwrap();
        prop_assert!(bound <= w.diameter() + 1e-12);
        if let (Some(cu), Some(cv)) = (mu.centroid(), mv.centroid()) {
            let gap = (cv - cu).norm();
            prop_assert!(gap <= bound + 1e-9 * w.diameter(), "gap {gap} > bound {bound}");
        }
    }
}

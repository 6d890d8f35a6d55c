//! Proposition 1 on real cells: for random disks and random true positions inside them, the
//! distance between the gV centroid and the centroid of the true Voronoi cell never exceeds
//! dm(dgV)(1 − m_gV/m_dgV).

use coverage_control::coverage::{
    Density, Gaussian, GaussianMixture, Uniform, centroid_error_bound, moments,
};
use coverage_control::geometry::{
    ConvexPolygon, Disk, dual_guaranteed_cells, guaranteed_cells, voronoi_cells,
};
use nalgebra::{Matrix2, Point2};
use proptest::prelude::*;

/// Disks with centres in [0.5, 9.5]² and radii up to 0.6, kept apart so most gV cells are
/// non-empty, plus one true position per disk.
fn team() -> impl Strategy<Value = (Vec<Disk>, Vec<Point2<f64>>)> {
    prop::collection::vec(
        (
            0.5..9.5f64,
            0.5..9.5f64,
            0.0..0.6f64,
            0.0..1.0f64,
            0.0..std::f64::consts::TAU,
        ),
        2..9,
    )
    .prop_filter_map("centres too close", |raw| {
        let centres: Vec<Point2<f64>> = raw.iter().map(|r| Point2::new(r.0, r.1)).collect();
        for (i, a) in centres.iter().enumerate() {
            for b in &centres[i + 1..] {
                if (a - b).norm() < 0.2 {
                    return None;
                }
            }
        }
        let disks: Vec<Disk> = raw
            .iter()
            .map(|r| Disk::new(Point2::new(r.0, r.1), r.2).unwrap())
            .collect();
        // A true position anywhere in the disk (uniform in area), kept in the region.
        let truth = raw
            .iter()
            .map(|r| {
                let rho = r.2 * r.3.sqrt();
                Point2::new(
                    (r.0 + rho * r.4.cos()).clamp(0.0, 10.0),
                    (r.1 + rho * r.4.sin()).clamp(0.0, 10.0),
                )
            })
            .collect();
        Some((disks, truth))
    })
}

fn density(kind: u8, x: f64, y: f64, s: f64) -> Box<dyn Density> {
    match kind % 3 {
        0 => Box::new(Uniform::new()),
        1 => Box::new(Gaussian::isotropic(Point2::new(x, y), s).unwrap()),
        _ => Box::new(
            GaussianMixture::new(vec![
                Gaussian::isotropic(Point2::new(x, y), s).unwrap(),
                Gaussian::new(
                    Point2::new(10.0 - y, x),
                    Matrix2::new(2.0 * s * s, 0.3, 0.3, 0.5 * s * s),
                )
                .unwrap()
                .with_weight(0.5)
                .unwrap(),
            ])
            .unwrap(),
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn gv_centroid_is_within_the_bound_of_the_true_centroid(
        (disks, truth) in team(),
        kind in 0u8..3,
        x in 0.0..10.0f64,
        y in 0.0..10.0f64,
        s in 0.8..6.0f64,
    ) {
        let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap();
        let phi = density(kind, x, y, s);
        let gv = guaranteed_cells(&region, &disks, 1e-3).unwrap();
        let dgv = dual_guaranteed_cells(&region, &disks, 1e-3).unwrap();
        let v = voronoi_cells(&region, &truth).unwrap();
        for i in 0..disks.len() {
            let bound = centroid_error_bound(&gv[i], &dgv[i], &phi).unwrap();
            let (Some(cg), Some(cv)) = (moments(&gv[i], &phi).unwrap().centroid(),
                                        moments(&v[i], &phi).unwrap().centroid()) else {
                // An empty gV cell has no centroid: the bound is then the whole diameter.
                prop_assert!((bound - dgv[i].diameter()).abs() < 1e-9);
                continue;
            };
            prop_assert!((cg - cv).norm() <= bound + 1e-9,
                "robot {i}: |c_V − c_gV| = {} > bound {}", (cg - cv).norm(), bound);
        }
    }
}

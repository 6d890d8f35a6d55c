//! Regressions of the hardening work (issue 12) outside geometry: no `Ok` with a NaN, an
//! infinity or an over-claimed bound, whatever finite or non-finite input.

use coverage_control::control::{MomentumDescent, MomentumGains};
use coverage_control::coverage::{Moments, centroid_error_bound_from_masses, expected_cell_cost};
use coverage_control::estimation::{pose_nees, position_nees};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

#[test]
fn the_proposition_1_bound_refuses_bad_or_unnested_masses() {
    assert_eq!(
        centroid_error_bound_from_masses(1.0, 2.0, 3.0).unwrap(),
        1.5
    );
    for (inner, outer) in [
        (f64::NAN, 1.0),
        (1.0, f64::NAN),
        (-1.0, 1.0),
        (1.0, -1.0),
        (f64::INFINITY, 1.0),
        (2.0, 1.0),
    ] {
        assert!(
            centroid_error_bound_from_masses(inner, outer, 1.0).is_err(),
            "({inner}, {outer})"
        );
    }
    // Rounding is not a violation: an inner mass a few ulps above the outer one.
    assert_eq!(
        centroid_error_bound_from_masses(1.0 + 1e-15, 1.0, 2.0).unwrap(),
        0.0
    );
    assert!(centroid_error_bound_from_masses(1.0, 2.0, f64::NAN).is_err());
}

#[test]
fn momentum_takes_a_full_step_for_a_huge_gradient_and_refuses_nan() {
    let gains = MomentumGains::default();
    let mut d = MomentumDescent::new(gains).unwrap();
    let w = d.step_within(&Vector2::new(1e300, 1e300), 0.5).unwrap();
    assert!((w.norm() - 0.5).abs() < 1e-12, "{w}");
    assert!(
        w.x < 0.0 && (w.x - w.y).abs() < 1e-12,
        "descends along the gradient"
    );
    let before = d.velocity();
    assert!(d.step(&Vector2::new(f64::NAN, 0.0)).is_err());
    assert!(d.step(&Vector2::new(0.0, f64::INFINITY)).is_err());
    assert_eq!(d.velocity(), before);
    // Without a limit a huge gradient cannot give a finite step: an error, not infinity.
    let mut free = MomentumDescent::new(MomentumGains {
        max_step: f64::INFINITY,
        ..gains
    })
    .unwrap();
    let r = free.step(&Vector2::new(1e308, 1e308));
    assert!(r.is_err() || r.unwrap().iter().all(|v| v.is_finite()));
}

#[test]
fn costs_and_nees_are_errors_rather_than_infinities() {
    let m = Moments::from_central(1.0, Point2::new(0.5, 0.5), 0.2).unwrap();
    assert!(expected_cell_cost(&m, &Point2::new(0.1, 0.2), &Matrix2::identity()).is_ok());
    assert!(expected_cell_cost(&m, &Point2::new(1e200, 0.0), &Matrix2::identity()).is_err());
    assert!(expected_cell_cost(&m, &Point2::new(f64::NAN, 0.0), &Matrix2::identity()).is_err());
    let p = Matrix3::identity();
    assert!(pose_nees(&Vector3::new(f64::NAN, 0.0, 0.0), &p, &Vector3::zeros()).is_err());
    assert!(pose_nees(&Vector3::new(1e200, 0.0, 0.0), &p, &Vector3::zeros()).is_err());
    assert!(
        position_nees(
            &Point2::new(0.0, f64::INFINITY),
            &Matrix2::identity(),
            &Point2::origin()
        )
        .is_err()
    );
    assert!(pose_nees(&Vector3::new(0.1, 0.0, 0.0), &p, &Vector3::zeros()).is_ok());
}

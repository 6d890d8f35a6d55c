use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Point2, Vector2, Vector3};

use super::*;
use crate::estimation::{RangeBearing, Unicycle};

fn motion() -> Unicycle {
    Unicycle::new(Matrix2::new(0.02, 0.001, 0.001, 0.005)).unwrap()
}

fn sensor() -> RangeBearing {
    RangeBearing::new(
        Matrix2::new(0.01, 0.0005, 0.0005, 0.002),
        20.0,
        std::f64::consts::TAU,
    )
    .unwrap()
}

const LANDMARKS: [[f64; 2]; 5] = [
    [3.0, 1.0],
    [-2.0, 4.0],
    [1.0, -3.0],
    [5.0, 5.0],
    [-4.0, -1.0],
];

/// A filter that has seen the landmarks above (ids 0..5) and moved a little, so that every
/// block of P is populated.
fn populated(options: SlamOptions) -> EkfSlam {
    let p0 = Matrix3::new(0.01, 0.002, 0.0, 0.002, 0.02, 0.001, 0.0, 0.001, 0.003);
    let mut slam = EkfSlam::new(
        Vector3::new(0.1, -0.2, 0.3),
        p0,
        motion(),
        sensor(),
        options,
    )
    .unwrap();
    let truth = Vector3::new(0.0, 0.0, 0.25);
    for (step, _) in (0..3).enumerate() {
        let obs: Vec<_> = LANDMARKS
            .iter()
            .enumerate()
            .map(|(id, l)| {
                let z = sensor().observe(&truth, &Point2::from(*l));
                // Perturb deterministically so the update moves the state.
                Observation::new(
                    z.x + 0.01 * (id as f64 - 2.0),
                    z.y + 0.002 * step as f64,
                    id,
                )
            })
            .collect();
        slam.update(&obs).unwrap();
        slam.predict(&Vector2::new(0.5, 0.2), 0.1).unwrap();
    }
    slam
}

fn dense(slam: &EkfSlam) -> (DVector<f64>, DMatrix<f64>) {
    (slam.state().into_owned(), slam.covariance().into_owned())
}

fn assert_exactly_symmetric(p: &DMatrix<f64>) {
    assert_eq!(p, &p.transpose(), "covariance is not exactly symmetric");
}

#[test]
fn predict_touches_only_the_robot_rows_and_columns() {
    let mut slam = populated(SlamOptions::default());
    let (x, p) = dense(&slam);
    let n = x.len();
    let u = Vector2::new(0.8, -0.6);
    let dt = 0.2;
    let pose = slam.pose();
    let f = slam.motion().jacobian_state(&pose, &u, dt);
    let g = slam.motion().jacobian_control(&pose, &u, dt);
    slam.predict(&u, dt).unwrap();
    let (x1, p1) = dense(&slam);
    // Dense reference: P' = Fx P Fxᵀ + Gx Q Gxᵀ with Fx = blockdiag(F, I).
    let mut fx = DMatrix::<f64>::identity(n, n);
    fx.view_mut((0, 0), (3, 3)).copy_from(&f);
    let mut gx = DMatrix::<f64>::zeros(n, 2);
    gx.view_mut((0, 0), (3, 2)).copy_from(&g);
    let q = slam.motion().control_noise();
    let expect = &fx * &p * fx.transpose() + &gx * q * gx.transpose();
    assert!((&p1 - &expect).amax() < 1e-14);
    // The map block is untouched bit for bit, as is the map mean.
    assert_eq!(
        p1.view((3, 3), (n - 3, n - 3)),
        p.view((3, 3), (n - 3, n - 3))
    );
    assert_eq!(x1.rows(3, n - 3), x.rows(3, n - 3));
    assert_eq!(
        x1.fixed_rows::<3>(0).into_owned(),
        slam.motion().propagate(&pose, &u, dt)
    );
    assert_exactly_symmetric(&p1);
}

/// One update of an existing landmark against the dense textbook formulas with the full H.
#[test]
fn update_matches_dense_joseph_form() {
    let mut slam = populated(SlamOptions::default());
    let (x, p) = dense(&slam);
    let n = x.len();
    let k = 3;
    let pose = slam.pose();
    let lm = slam.landmark(k).unwrap();
    let s_model = sensor();
    let z = s_model.observe(&Vector3::new(0.05, -0.1, 0.31), &Point2::new(5.1, 4.9));
    let mut h = DMatrix::<f64>::zeros(2, n);
    h.view_mut((0, 0), (2, 3))
        .copy_from(&s_model.jacobian_pose(&pose, &lm));
    h.view_mut((0, 3 + 2 * k), (2, 2))
        .copy_from(&s_model.jacobian_landmark(&pose, &lm));
    let r = s_model.noise();
    let s = &h * &p * h.transpose() + r;
    let s_inv = s.try_inverse().unwrap();
    let gain = &p * h.transpose() * s_inv;
    let nu = s_model.residual(&z, &s_model.observe(&pose, &lm));
    let mut x_expect = &x + &gain * nu;
    x_expect[2] = wrap_angle(x_expect[2]);
    let ikh = DMatrix::<f64>::identity(n, n) - &gain * &h;
    let p_expect = &ikh * &p * ikh.transpose() + &gain * r * gain.transpose();
    let d2_expect = (nu.transpose() * s_inv * nu)[(0, 0)];

    let report = slam.update(&[Observation::new(z.x, z.y, k)]).unwrap();
    let (x1, p1) = dense(&slam);
    assert!(
        (&x1 - &x_expect).amax() < 1e-12,
        "{}",
        (&x1 - &x_expect).amax()
    );
    assert!(
        (&p1 - &p_expect).amax() < 1e-12,
        "{}",
        (&p1 - &p_expect).amax()
    );
    assert_exactly_symmetric(&p1);
    match report.associations[0] {
        Association::Fused {
            landmark,
            distance_squared,
        } => {
            assert_eq!(landmark, k);
            assert!((distance_squared - d2_expect).abs() < 1e-9 * d2_expect.max(1.0));
        }
        other => panic!("expected a fused observation, got {other:?}"),
    }
}

#[test]
fn augmentation_uses_inverse_observation_jacobians() {
    let mut slam = populated(SlamOptions::default());
    // Grow past the initial capacity too.
    for extra in 0..12 {
        let (x, p) = dense(&slam);
        let n = x.len();
        let pose = slam.pose();
        let z = Vector2::new(2.0 + 0.3 * f64::from(extra), -2.0 + 0.35 * f64::from(extra));
        let s_model = sensor();
        let jx = s_model.inverse_jacobian_pose(&pose, &z);
        let jz = s_model.inverse_jacobian_measurement(&pose, &z);
        let id = 100 + extra as usize;
        let report = slam.update(&[Observation::new(z.x, z.y, id)]).unwrap();
        let k = slam.landmark_index(id).unwrap();
        assert_eq!(report.associations[0], Association::Created { landmark: k });
        let (x1, p1) = dense(&slam);
        assert_eq!(x1.len(), n + 2);
        assert_eq!(x1.rows(0, n), x.rows(0, n));
        assert_eq!(p1.view((0, 0), (n, n)), p.view((0, 0), (n, n)));
        let lm = s_model.landmark_from(&pose, &z);
        assert_eq!(slam.landmark(k).unwrap(), lm);
        let prr = slam.pose_covariance();
        let pll = jx * prr * jx.transpose() + jz * s_model.noise() * jz.transpose();
        assert!((slam.landmark_covariance(k).unwrap() - pll).amax() < 1e-15);
        let cross = jx * p.view((0, 0), (3, n));
        assert!((p1.view((n, 0), (2, n)) - &cross).amax() < 1e-15);
        assert_exactly_symmetric(&p1);
        // The augmented covariance is still positive definite.
        assert!(p1.clone().cholesky().is_some());
    }
    assert_eq!(slam.landmark_count(), LANDMARKS.len() + 12);
}

#[test]
fn nearest_neighbour_fuses_and_creates() {
    let mut slam = populated(SlamOptions::nearest_neighbour());
    // In nearest-neighbour mode the first sightings were created without ids.
    assert_eq!(slam.landmark_count(), LANDMARKS.len());
    assert_eq!(slam.landmark_id(0), None);
    let pose = slam.pose();
    let s_model = sensor();
    let z_good = s_model.observe(&pose, &slam.landmark(1).unwrap());
    let z_far = s_model.observe(&pose, &Point2::new(20.0, -15.0));
    let report = slam
        .update(&[
            Observation::anonymous(z_good.x, z_good.y),
            Observation::anonymous(z_far.x, z_far.y),
        ])
        .unwrap();
    assert!(matches!(
        report.associations[0],
        Association::Fused { landmark: 1, .. }
    ));
    assert_eq!(
        report.associations[1],
        Association::Created {
            landmark: LANDMARKS.len()
        }
    );
    assert_eq!(report.fused(), vec![0]);
    assert_eq!(report.created(), vec![1]);
    assert_eq!(slam.landmark_id(LANDMARKS.len()), None);
    // With creation off, nothing can be mapped: every measurement is gated out, with no
    // nearest landmark.
    let mut closed = populated(SlamOptions {
        create_landmarks: false,
        ..SlamOptions::nearest_neighbour()
    });
    assert_eq!(closed.landmark_count(), 0);
    let before = dense(&closed);
    let r = closed
        .update(&[Observation::anonymous(z_far.x, z_far.y)])
        .unwrap();
    assert_eq!(
        r.associations[0],
        Association::GatedOut {
            nearest: None,
            distance_squared: f64::INFINITY
        }
    );
    assert_eq!(dense(&closed), before);
}

#[test]
fn gated_out_measurement_is_reported_and_not_fused() {
    let mut slam = populated(SlamOptions::nearest_neighbour());
    let before = dense(&slam);
    let pose = slam.pose();
    let lm = slam.landmark(2).unwrap();
    let z = sensor().observe(&pose, &lm);
    // Try bearing offsets until the distance falls between the two thresholds.
    let mut seen = false;
    for step in 1..400 {
        let zb = z + Vector2::new(0.0, 0.002 * f64::from(step));
        let mut probe = slam.clone();
        let r = probe.update(&[Observation::anonymous(zb.x, zb.y)]).unwrap();
        if let Association::GatedOut {
            nearest,
            distance_squared,
        } = r.associations[0]
        {
            assert_eq!(nearest, Some(2));
            assert!(distance_squared > 9.21 && distance_squared <= 18.43);
            assert_eq!(dense(&probe), before);
            assert_eq!(probe.landmark_count(), slam.landmark_count());
            seen = true;
            break;
        }
    }
    assert!(
        seen,
        "no offset landed between the gate and the new-landmark threshold"
    );
    // Known ids with gating on: an outlier is reported, not fused.
    let mut known = populated(SlamOptions {
        gate_known_ids: true,
        ..SlamOptions::default()
    });
    let before = dense(&known);
    let r = known
        .update(&[Observation::new(z.x + 3.0, z.y, 2)])
        .unwrap();
    assert_eq!(r.gated_out(), vec![0]);
    assert_eq!(dense(&known), before);
    slam.update(&[]).unwrap();
}

fn assert_unchanged(slam: &EkfSlam, before: &(DVector<f64>, DMatrix<f64>), count: usize) {
    assert_eq!(&dense(slam), before);
    assert_eq!(slam.landmark_count(), count);
}

#[test]
fn bad_input_leaves_the_filter_unchanged() {
    let mut slam = populated(SlamOptions::default());
    let before = dense(&slam);
    let count = slam.landmark_count();
    for (u, dt) in [
        (Vector2::new(f64::NAN, 0.0), 0.1),
        (Vector2::new(1.0, f64::INFINITY), 0.1),
        (Vector2::new(1.0, 0.0), 0.0),
        (Vector2::new(1.0, 0.0), -0.1),
        (Vector2::new(1.0, 0.0), f64::NAN),
        (Vector2::new(1e300, 0.0), 1e300),
    ] {
        assert!(slam.predict(&u, dt).is_err(), "{u:?} {dt}");
        assert_unchanged(&slam, &before, count);
    }
    let good = Observation::new(2.0, 0.3, 0);
    let new = Observation::new(2.0, 0.3, 99);
    for (batch, what) in [
        (
            vec![good, new, Observation::new(f64::NAN, 0.0, 1)],
            "NaN range",
        ),
        (
            vec![good, Observation::new(1.0, f64::INFINITY, 1)],
            "infinite bearing",
        ),
        (vec![new, Observation::new(-1.0, 0.0, 1)], "negative range"),
        (vec![good, Observation::anonymous(1.0, 0.0)], "missing id"),
    ] {
        assert!(slam.update(&batch).is_err(), "{what}");
        assert_unchanged(&slam, &before, count);
        assert_eq!(slam.landmark_index(99), None);
    }
    // A map given in advance: unknown ids are errors.
    let mut fixed = EkfSlam::new(
        Vector3::zeros(),
        Matrix3::from_diagonal_element(0.01),
        motion(),
        sensor(),
        SlamOptions {
            create_landmarks: false,
            ..SlamOptions::default()
        },
    )
    .unwrap();
    for (id, l) in LANDMARKS.iter().enumerate() {
        fixed
            .insert_landmark(
                Some(id),
                Point2::from(*l),
                Matrix2::from_diagonal_element(0.04),
            )
            .unwrap();
    }
    // Known landmarks are fused.
    assert_eq!(fixed.update(&[good]).unwrap().fused(), vec![0]);
    let before_fixed = dense(&fixed);
    let e = fixed.update(&[good, new]).unwrap_err();
    assert_eq!(e, Error::UnknownLandmark { index: 1, id: 99 });
    assert_unchanged(&fixed, &before_fixed, count);
    // A landmark sitting on the robot makes the innovation singular; the created landmark
    // of the batch is rolled back.
    let pose = slam.pose();
    let idx = slam
        .insert_landmark(Some(50), Point2::new(pose.x, pose.y), Matrix2::zeros())
        .unwrap();
    let before = dense(&slam);
    let count = slam.landmark_count();
    let e = slam
        .update(&[new, Observation::new(1.0, 0.0, 50)])
        .unwrap_err();
    assert_eq!(e, Error::SingularInnovation { index: 1 });
    assert_unchanged(&slam, &before, count);
    assert_eq!(slam.landmark_index(99), None);
    assert_eq!(slam.landmark_index(50), Some(idx));
    // The filter still works afterwards, and the rolled-back id can be created again.
    assert_eq!(slam.update(&[good, new]).unwrap().created(), vec![1]);
    // Bad constructor and insert arguments.
    assert!(
        slam.insert_landmark(Some(0), Point2::new(1.0, 1.0), Matrix2::identity())
            .is_err()
    );
    assert!(
        slam.insert_landmark(None, Point2::new(f64::NAN, 1.0), Matrix2::identity())
            .is_err()
    );
    assert!(slam.uncertainty_radius(1.0).is_err());
    let bad = SlamOptions {
        gate_probability: 0.999,
        new_landmark_probability: 0.9,
        ..SlamOptions::default()
    };
    assert!(EkfSlam::new(Vector3::zeros(), Matrix3::zeros(), motion(), sensor(), bad).is_err());
    assert!(
        EkfSlam::new(
            Vector3::zeros(),
            -Matrix3::identity(),
            motion(),
            sensor(),
            SlamOptions::default()
        )
        .is_err()
    );
    assert!(
        EkfSlam::new(
            Vector3::new(f64::NAN, 0.0, 0.0),
            Matrix3::zeros(),
            motion(),
            sensor(),
            SlamOptions::default()
        )
        .is_err()
    );
}

#[test]
fn accessors_agree_with_the_state() {
    let slam = populated(SlamOptions::default());
    let (x, p) = dense(&slam);
    assert_eq!(x.len(), 3 + 2 * LANDMARKS.len());
    assert_eq!(slam.pose(), x.fixed_rows::<3>(0).into_owned());
    assert_eq!(
        slam.pose_covariance(),
        p.fixed_view::<3, 3>(0, 0).into_owned()
    );
    assert_eq!(
        slam.position_covariance(),
        p.fixed_view::<2, 2>(0, 0).into_owned()
    );
    for (k, l) in slam.landmarks().enumerate() {
        assert_eq!(slam.landmark_id(k), Some(k));
        assert_eq!(slam.landmark_index(k), Some(k));
        assert_eq!(l, Point2::new(x[3 + 2 * k], x[4 + 2 * k]));
        assert_eq!(
            slam.landmark_covariance(k).unwrap(),
            p.fixed_view::<2, 2>(3 + 2 * k, 3 + 2 * k).into_owned()
        );
    }
    assert_eq!(slam.landmark(LANDMARKS.len()), None);
    assert_eq!(slam.landmark_covariance(LANDMARKS.len()), None);
    let (c, r) = slam.uncertainty_disk(0.99).unwrap();
    assert_eq!(c, slam.position());
    let lmax = slam.position_covariance().symmetric_eigenvalues().max();
    assert!((r - (9.210_340_371_976_182 * lmax).sqrt()).abs() < 1e-12);
    assert!(slam.pose_nees(&slam.pose()).unwrap() == 0.0);
}

/// A range-bearing sensor whose Jacobians are not finite for landmarks beyond x = 1000, to
/// make an innovation fail after earlier observations of a batch were fused.
struct Flaky(RangeBearing);

impl ObservationModel for Flaky {
    fn observe(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Vector2<f64> {
        self.0.observe(pose, landmark)
    }
    fn jacobian_pose(
        &self,
        pose: &Vector3<f64>,
        landmark: &Point2<f64>,
    ) -> nalgebra::Matrix2x3<f64> {
        let h = self.0.jacobian_pose(pose, landmark);
        if landmark.x > 1000.0 { h * f64::NAN } else { h }
    }
    fn jacobian_landmark(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2<f64> {
        self.0.jacobian_landmark(pose, landmark)
    }
    fn noise(&self) -> Matrix2<f64> {
        self.0.noise()
    }
    fn landmark_from(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Point2<f64> {
        self.0.landmark_from(pose, z)
    }
    fn inverse_jacobian_pose(
        &self,
        pose: &Vector3<f64>,
        z: &Vector2<f64>,
    ) -> nalgebra::Matrix2x3<f64> {
        self.0.inverse_jacobian_pose(pose, z)
    }
    fn inverse_jacobian_measurement(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2<f64> {
        self.0.inverse_jacobian_measurement(pose, z)
    }
    fn residual(&self, z: &Vector2<f64>, predicted: &Vector2<f64>) -> Vector2<f64> {
        self.0.residual(z, predicted)
    }
}

#[test]
fn failure_late_in_a_batch_rolls_back_fused_updates() {
    let mut slam = EkfSlam::new(
        Vector3::new(0.0, 0.0, 0.1),
        Matrix3::from_diagonal_element(0.01),
        motion(),
        Flaky(sensor()),
        SlamOptions::default(),
    )
    .unwrap();
    slam.insert_landmark(
        Some(0),
        Point2::new(3.0, 1.0),
        Matrix2::from_diagonal_element(0.1),
    )
    .unwrap();
    slam.insert_landmark(
        Some(1),
        Point2::new(2000.0, 1.0),
        Matrix2::from_diagonal_element(0.1),
    )
    .unwrap();
    slam.predict(&Vector2::new(1.0, 0.1), 0.1).unwrap();
    let before = (slam.state().into_owned(), slam.covariance().into_owned());
    let e = slam
        .update(&[
            Observation::new(3.2, 0.2, 0),
            Observation::new(2.0, -0.5, 7),
            Observation::new(3.0, 0.3, 0),
            Observation::new(1990.0, 0.0, 1),
        ])
        .unwrap_err();
    assert_eq!(e, Error::SingularInnovation { index: 3 });
    assert_eq!(
        (slam.state().into_owned(), slam.covariance().into_owned()),
        before
    );
    assert_eq!(slam.landmark_count(), 2);
    assert_eq!(slam.landmark_index(7), None);
    // Without the bad observation the same batch goes through and moves the state.
    let r = slam
        .update(&[
            Observation::new(3.2, 0.2, 0),
            Observation::new(2.0, -0.5, 7),
        ])
        .unwrap();
    assert_eq!(r.fused(), vec![0]);
    assert_eq!(r.created(), vec![1]);
    assert_ne!(slam.state().rows(0, 3), before.0.rows(0, 3));
}

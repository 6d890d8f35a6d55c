use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Point2, Vector2, Vector3};

use super::*;
use crate::estimation::{Advance, Linearization, MotionModel, Rejection};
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

/// The update runs four rows at a time over the state padded to a multiple of four: the
/// storage outside the live state is neither read into it nor changed.
#[test]
fn update_ignores_and_keeps_the_storage_outside_the_state() {
    // A different value per entry (sums of them do not cancel), or NaN everywhere.
    let run = |fill: &dyn Fn(usize, usize) -> f64| {
        let mut slam = populated(SlamOptions::default());
        let (n, cap) = (slam.n, slam.cap);
        assert!(n % LANE != 0 && cap % LANE == 0, "n = {n}, cap = {cap}");
        let outside = |i: usize, j: usize| i >= n || j >= n;
        for j in 0..cap {
            for i in (0..cap).filter(|&i| outside(i, j)) {
                slam.cov[(i, j)] = fill(i, j);
            }
        }
        let z = sensor().observe(&Vector3::new(0.05, -0.1, 0.31), &Point2::new(5.1, 4.9));
        let report = slam.update(&[Observation::new(z.x, z.y, 3)]).unwrap();
        assert!(matches!(report.associations[0], Association::Fused { .. }));
        for j in 0..cap {
            for i in (0..cap).filter(|&i| outside(i, j)) {
                assert_eq!(
                    slam.cov[(i, j)].to_bits(),
                    fill(i, j).to_bits(),
                    "({i}, {j})"
                );
            }
        }
        dense(&slam)
    };
    let (x, p) = run(&|i, j| 7.25 + 0.5 * i as f64 + 0.125 * j as f64);
    let (x_nan, p_nan) = run(&|_, _| f64::NAN);
    assert!(
        x.iter()
            .zip(&x_nan)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    assert!(
        p.iter()
            .zip(&p_nan)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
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
    // A bad observation is rejected on its own: the filter ends exactly where the batch
    // without it takes it.
    let nan = Observation::new(f64::NAN, 0.0, 1);
    let inf = Observation::new(1.0, f64::INFINITY, 1);
    let negative = Observation::new(-1.0, 0.0, 1);
    let anonymous = Observation::anonymous(1.0, 0.0);
    for (batch, bad_at, reason) in [
        (vec![good, new, nan], 2, Rejection::InvalidMeasurement),
        (vec![good, inf], 1, Rejection::InvalidMeasurement),
        (vec![negative, new], 0, Rejection::InvalidMeasurement),
        (vec![good, anonymous], 1, Rejection::MissingId),
    ] {
        let mut with = slam.clone();
        let report = with.update(&batch).unwrap();
        assert_eq!(report.rejected(), vec![(bad_at, reason)]);
        let mut without = slam.clone();
        let rest: Vec<_> = (0..batch.len())
            .filter(|&i| i != bad_at)
            .map(|i| batch[i])
            .collect();
        without.update(&rest).unwrap();
        assert_eq!(dense(&with), dense(&without), "{reason:?}");
        assert_eq!(with.landmark_count(), without.landmark_count());
    }
    assert_unchanged(&slam, &before, count);
    // A map given in advance: unknown ids are rejected, the rest is fused.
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
    let mut alone = fixed.clone();
    let report = fixed.update(&[new, good]).unwrap();
    assert_eq!(report.rejected(), vec![(0, Rejection::UnknownLandmark)]);
    assert_eq!(report.fused(), vec![1]);
    assert_eq!(alone.update(&[good]).unwrap().fused(), vec![0]);
    assert_eq!(dense(&fixed), dense(&alone));
    assert_eq!(fixed.landmark_count(), count);
    // Ignored ids are reported and change nothing.
    fixed.ignore_ids([3, 99]);
    assert!(fixed.is_ignored(3) && !fixed.is_ignored(0));
    let before_fixed = dense(&fixed);
    let report = fixed.update(&[Observation::new(2.0, 0.1, 3), new]).unwrap();
    assert_eq!(report.ignored(), vec![0, 1]);
    assert_eq!(report.used(), 0);
    assert_eq!(dense(&fixed), before_fixed);
    // A landmark sitting on the robot makes its innovation singular: only it is rejected.
    let pose = slam.pose();
    let idx = slam
        .insert_landmark(Some(50), Point2::new(pose.x, pose.y), Matrix2::zeros())
        .unwrap();
    let mut alone = slam.clone();
    let report = slam.update(&[new, Observation::new(1.0, 0.0, 50)]).unwrap();
    assert_eq!(report.rejected(), vec![(1, Rejection::SingularInnovation)]);
    assert_eq!(report.created(), vec![0]);
    alone.update(&[new]).unwrap();
    assert_eq!(dense(&slam), dense(&alone));
    assert_eq!(slam.landmark_index(50), Some(idx));
    // The filter still works afterwards.
    assert_eq!(slam.update(&[good, new]).unwrap().fused(), vec![0, 1]);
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

/// Where a sensor's pose Jacobians were evaluated: (pose, landmark) per call.
type Calls = std::rc::Rc<std::cell::RefCell<Vec<(Vector3<f64>, Point2<f64>)>>>;

/// A range-bearing sensor for probing the filter: it records where its pose Jacobian is
/// evaluated, and (when `flaky`) makes it non-finite for landmarks beyond x = 1000, so that an
/// innovation fails after earlier observations of a batch were fused.
#[derive(Clone)]
struct Probe {
    inner: RangeBearing,
    flaky: bool,
    calls: Calls,
}

impl Probe {
    fn flaky() -> Self {
        Self {
            inner: sensor(),
            flaky: true,
            calls: Calls::default(),
        }
    }

    fn recording(calls: &Calls) -> Self {
        Self {
            inner: sensor(),
            flaky: false,
            calls: calls.clone(),
        }
    }
}

impl ObservationModel for Probe {
    fn observe(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Vector2<f64> {
        self.inner.observe(pose, landmark)
    }
    fn jacobian_pose(
        &self,
        pose: &Vector3<f64>,
        landmark: &Point2<f64>,
    ) -> nalgebra::Matrix2x3<f64> {
        self.calls.borrow_mut().push((*pose, *landmark));
        let h = self.inner.jacobian_pose(pose, landmark);
        if self.flaky && landmark.x > 1000.0 {
            h * f64::NAN
        } else {
            h
        }
    }
    fn jacobian_landmark(&self, pose: &Vector3<f64>, landmark: &Point2<f64>) -> Matrix2<f64> {
        self.inner.jacobian_landmark(pose, landmark)
    }
    fn noise(&self) -> Matrix2<f64> {
        self.inner.noise()
    }
    fn landmark_from(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Point2<f64> {
        self.inner.landmark_from(pose, z)
    }
    fn inverse_jacobian_pose(
        &self,
        pose: &Vector3<f64>,
        z: &Vector2<f64>,
    ) -> nalgebra::Matrix2x3<f64> {
        self.inner.inverse_jacobian_pose(pose, z)
    }
    fn inverse_jacobian_measurement(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Matrix2<f64> {
        self.inner.inverse_jacobian_measurement(pose, z)
    }
    fn residual(&self, z: &Vector2<f64>, predicted: &Vector2<f64>) -> Vector2<f64> {
        self.inner.residual(z, predicted)
    }
}

#[test]
fn a_singular_observation_late_in_a_batch_costs_only_itself() {
    let mut slam = EkfSlam::new(
        Vector3::new(0.0, 0.0, 0.1),
        Matrix3::from_diagonal_element(0.01),
        motion(),
        Probe::flaky(),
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
    let mut without = slam.clone();
    let report = slam
        .update(&[
            Observation::new(3.2, 0.2, 0),
            Observation::new(2.0, -0.5, 7),
            Observation::new(3.0, 0.3, 0),
            Observation::new(1990.0, 0.0, 1),
        ])
        .unwrap();
    assert_eq!(report.rejected(), vec![(3, Rejection::SingularInnovation)]);
    assert_eq!(report.fused(), vec![0, 2]);
    assert_eq!(report.created(), vec![1]);
    without
        .update(&[
            Observation::new(3.2, 0.2, 0),
            Observation::new(2.0, -0.5, 7),
            Observation::new(3.0, 0.3, 0),
        ])
        .unwrap();
    assert_eq!(
        (slam.state().into_owned(), slam.covariance().into_owned()),
        (
            without.state().into_owned(),
            without.covariance().into_owned()
        )
    );
    assert_eq!(slam.landmark_index(7), Some(2));
    assert_ne!(slam.state().rows(0, 3), before.0.rows(0, 3));
}

#[test]
fn stamped_calls_hold_the_control_between_stamps() {
    let opts = SlamOptions::default();
    let mut stamped = populated(opts);
    let mut plain = stamped.clone();
    assert_eq!(stamped.time(), None);
    assert_eq!(
        stamped.set_control(10.0, Vector2::new(0.4, 0.1)).unwrap(),
        Advance::Started
    );
    assert_eq!(dense(&stamped), dense(&plain));
    // A repeated stamp: the last control wins, nothing moves.
    assert_eq!(
        stamped.set_control(10.0, Vector2::new(0.5, 0.2)).unwrap(),
        Advance::Repeated
    );
    assert_eq!(stamped.held_control(), Vector2::new(0.5, 0.2));
    assert_eq!(
        stamped.set_control(10.25, Vector2::new(0.3, -0.1)).unwrap(),
        Advance::Predicted { dt: 0.25 }
    );
    plain.predict(&Vector2::new(0.5, 0.2), 0.25).unwrap();
    assert_eq!(dense(&stamped), dense(&plain));
    // A measurement batch at a later stamp predicts with the held control first.
    let obs = [Observation::new(2.8, 0.1, 0), Observation::new(4.3, 1.5, 1)];
    let report = stamped.update_at(10.5, &obs).unwrap();
    assert_eq!(report.advance, Some(Advance::Predicted { dt: 0.25 }));
    plain.predict(&Vector2::new(0.3, -0.1), 0.25).unwrap();
    let plain_report = plain.update(&obs).unwrap();
    assert_eq!(report.associations, plain_report.associations);
    assert_eq!(dense(&stamped), dense(&plain));
    assert_eq!(stamped.time(), Some(10.5));
    // Bad stamps and controls change nothing, clock included.
    let before = dense(&stamped);
    assert!(stamped.predict_to(f64::NAN).is_err());
    assert!(
        stamped
            .set_control(11.0, Vector2::new(f64::NAN, 0.0))
            .is_err()
    );
    assert!(stamped.update_at(f64::INFINITY, &obs).is_err());
    assert_eq!(dense(&stamped), before);
    assert_eq!(stamped.time(), Some(10.5));
    assert_eq!(stamped.held_control(), Vector2::new(0.3, -0.1));
}

#[test]
fn late_measurements_are_fused_with_the_lag_or_rejected() {
    let mut slam = populated(SlamOptions::default());
    slam.set_control(0.0, Vector2::new(0.8, 0.3)).unwrap();
    slam.predict_to(1.0).unwrap();
    let obs = [Observation::new(2.8, 0.1, 0)];
    let mut on_time = slam.clone();
    let r = on_time.update_at(1.0, &obs).unwrap();
    assert_eq!(r.advance, Some(Advance::Repeated));
    let mut late = slam.clone();
    let r = late.update_at(0.8, &obs).unwrap();
    assert_eq!(
        r.advance,
        Some(Advance::Late {
            lag: 0.19999999999999996
        })
    );
    assert_eq!(r.fused(), vec![0]);
    // The lag's uncertainty makes the late measurement count for less.
    let gained = |s: &EkfSlam| slam.pose_covariance().trace() - s.pose_covariance().trace();
    assert!(gained(&late) > 0.0 && gained(&late) < gained(&on_time));
    let Association::Fused {
        distance_squared: d_late,
        ..
    } = r.associations[0]
    else {
        unreachable!()
    };
    let Association::Fused {
        distance_squared: d_on_time,
        ..
    } = on_time.update_at(1.0, &obs).unwrap().associations[0]
    else {
        unreachable!()
    };
    assert!(d_late.is_finite() && d_on_time.is_finite());
    // Beyond the limit: rejected, nothing moves, the clock stays.
    let before = dense(&slam);
    let r = slam.update_at(0.4, &obs).unwrap();
    assert_eq!(r.rejected(), vec![(0, Rejection::TooLate)]);
    assert_eq!(dense(&slam), before);
    assert_eq!(slam.time(), Some(1.0));
    assert!(
        EkfSlam::new(
            Vector3::zeros(),
            Matrix3::zeros(),
            motion(),
            sensor(),
            SlamOptions {
                max_measurement_lag: -1.0,
                ..SlamOptions::default()
            }
        )
        .is_err()
    );
}

#[test]
fn first_estimates_jacobians_use_the_first_landmark_and_the_predicted_pose() {
    let calls = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let options = SlamOptions {
        linearization: Linearization::FirstEstimates,
        ..SlamOptions::default()
    };
    let p0 = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.002));
    let mut slam = EkfSlam::new(
        Vector3::new(0.0, 0.0, 0.1),
        p0,
        motion(),
        Probe::recording(&calls),
        options,
    )
    .unwrap();
    let u = Vector2::new(1.0, 0.2);
    slam.predict(&u, 0.1).unwrap();
    let predicted_1 = slam.pose();
    // The first sighting creates the landmark at its first estimate.
    slam.update(&[Observation::new(3.0, 0.2, 4)]).unwrap();
    let first = slam.landmark(0).unwrap();
    slam.update(&[Observation::new(3.1, 0.25, 4)]).unwrap();
    assert_ne!(
        slam.landmark(0).unwrap(),
        first,
        "the update moved the landmark"
    );
    assert_ne!(slam.pose(), predicted_1, "and the pose");
    assert_eq!(calls.borrow().last(), Some(&(predicted_1, first)));
    // The propagation Jacobian is built from the displacement between predictions.
    let updated = slam.pose();
    let prr = slam.pose_covariance();
    slam.predict(&u, 0.1).unwrap();
    let predicted_2 = slam.pose();
    let d = predicted_2 - predicted_1;
    let f = Matrix3::new(1.0, 0.0, -d.y, 0.0, 1.0, d.x, 0.0, 0.0, 1.0);
    let expect = f * prr * f.transpose() + motion().process_noise(&updated, &u, 0.1);
    assert!((slam.pose_covariance() - expect).amax() < 1e-15);
    slam.update(&[Observation::new(3.0, 0.3, 4)]).unwrap();
    assert_eq!(calls.borrow().last(), Some(&(predicted_2, first)));
    // The standard filter linearises at the current estimate instead.
    calls.borrow_mut().clear();
    let mut standard = EkfSlam::new(
        Vector3::new(0.0, 0.0, 0.1),
        p0,
        motion(),
        Probe::recording(&calls),
        SlamOptions::default(),
    )
    .unwrap();
    standard.update(&[Observation::new(3.0, 0.2, 4)]).unwrap();
    let created = standard.landmark(0).unwrap();
    standard.update(&[Observation::new(3.1, 0.25, 4)]).unwrap();
    let (pose, landmark) = (standard.pose(), standard.landmark(0).unwrap());
    assert_ne!(landmark, created);
    standard.update(&[Observation::new(3.0, 0.3, 4)]).unwrap();
    assert_eq!(calls.borrow().last(), Some(&(pose, landmark)));
}

#[test]
fn range_dependent_noise_enters_the_innovation() {
    let diagonal = RangeBearing::new(Matrix2::new(0.01, 0.0, 0.0, 0.002), 20.0, 6.0).unwrap();
    let far = diagonal.clone().with_range_proportional_noise(0.1).unwrap();
    let mut a = EkfSlam::new(
        Vector3::zeros(),
        Matrix3::from_diagonal_element(1e-3),
        motion(),
        diagonal,
        SlamOptions::default(),
    )
    .unwrap();
    let mut b = EkfSlam::new(
        Vector3::zeros(),
        Matrix3::from_diagonal_element(1e-3),
        motion(),
        far,
        SlamOptions::default(),
    )
    .unwrap();
    for s in [&mut a, &mut b] {
        s.insert_landmark(Some(0), Point2::new(6.0, 0.0), Matrix2::zeros())
            .unwrap();
    }
    let ra = a.update(&[Observation::new(6.3, 0.0, 0)]).unwrap();
    let rb = b.update(&[Observation::new(6.3, 0.0, 0)]).unwrap();
    let d2 = |r: &UpdateReport| match r.associations[0] {
        Association::Fused {
            distance_squared, ..
        } => distance_squared,
        _ => f64::NAN,
    };
    // S_rr = P_xx + R_rr (landmark exact, straight ahead): 1e-3 + 0.01, plus (0.1·6)² with the slope.
    assert!((d2(&ra) - 0.09 / (1e-3 + 0.01)).abs() < 1e-9, "{}", d2(&ra));
    assert!(
        (d2(&rb) - 0.09 / (1e-3 + 0.01 + 0.36)).abs() < 1e-9,
        "{}",
        d2(&rb)
    );
    assert_eq!(a.innovation_monitor().count(), 1);
    assert!((a.innovation_monitor().mean_normalised_nis() - d2(&ra) / 2.0).abs() < 1e-12);
    let r = a.uncertainty_radius(0.99).unwrap();
    let scale = a.innovation_monitor().disk_scale();
    assert!((a.calibrated_uncertainty_radius(0.99).unwrap() - r * scale.sqrt()).abs() < 1e-15);
}

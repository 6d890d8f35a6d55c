//! With a linear motion model and a linear sensor the EKF is the exact Kalman filter: the
//! sparse EKF-SLAM must agree with a dense, hand-written Kalman filter over a whole run.

use coverage_control::estimation::{
    EkfSlam, MotionModel, Observation, ObservationModel, SlamOptions,
};
use nalgebra::{
    DMatrix, DVector, Matrix2, Matrix2x3, Matrix3, Matrix3x2, Point2, Vector2, Vector3,
};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// A holonomic robot that moves by `u dt` and keeps its heading.
struct Drift {
    q: Matrix2<f64>,
}

impl MotionModel for Drift {
    fn propagate(&self, pose: &Vector3<f64>, u: &Vector2<f64>, dt: f64) -> Vector3<f64> {
        Vector3::new(pose.x + u.x * dt, pose.y + u.y * dt, pose.z)
    }
    fn jacobian_state(&self, _: &Vector3<f64>, _: &Vector2<f64>, _: f64) -> Matrix3<f64> {
        Matrix3::identity()
    }
    fn jacobian_control(&self, _: &Vector3<f64>, _: &Vector2<f64>, dt: f64) -> Matrix3x2<f64> {
        Matrix3x2::new(dt, 0.0, 0.0, dt, 0.0, 0.0)
    }
    fn control_noise(&self) -> Matrix2<f64> {
        self.q
    }
}

/// Measures the landmark's offset from the robot, $z = l - p$.
struct Offset {
    r: Matrix2<f64>,
}

const H_POSE: Matrix2x3<f64> = Matrix2x3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0);

impl ObservationModel for Offset {
    fn observe(&self, pose: &Vector3<f64>, l: &Point2<f64>) -> Vector2<f64> {
        Vector2::new(l.x - pose.x, l.y - pose.y)
    }
    fn jacobian_pose(&self, _: &Vector3<f64>, _: &Point2<f64>) -> Matrix2x3<f64> {
        H_POSE
    }
    fn jacobian_landmark(&self, _: &Vector3<f64>, _: &Point2<f64>) -> Matrix2<f64> {
        Matrix2::identity()
    }
    fn noise(&self) -> Matrix2<f64> {
        self.r
    }
    fn landmark_from(&self, pose: &Vector3<f64>, z: &Vector2<f64>) -> Point2<f64> {
        Point2::new(pose.x + z.x, pose.y + z.y)
    }
    fn inverse_jacobian_pose(&self, _: &Vector3<f64>, _: &Vector2<f64>) -> Matrix2x3<f64> {
        -H_POSE
    }
    fn inverse_jacobian_measurement(&self, _: &Vector3<f64>, _: &Vector2<f64>) -> Matrix2<f64> {
        Matrix2::identity()
    }
}

/// The textbook dense Kalman filter on the same state layout.
struct DenseKf {
    x: DVector<f64>,
    p: DMatrix<f64>,
    ids: Vec<usize>,
}

impl DenseKf {
    fn predict(&mut self, u: &Vector2<f64>, dt: f64, q: &Matrix2<f64>) {
        let n = self.x.len();
        self.x[0] += u.x * dt;
        self.x[1] += u.y * dt;
        let mut g = DMatrix::zeros(n, 2);
        g[(0, 0)] = dt;
        g[(1, 1)] = dt;
        // F is the identity.
        self.p += &g * q * g.transpose();
    }

    fn augment(&mut self, id: usize, z: &Vector2<f64>, r: &Matrix2<f64>) {
        let n = self.x.len();
        let mut a = DMatrix::zeros(n + 2, n);
        a.view_mut((0, 0), (n, n)).fill_with_identity();
        a[(n, 0)] = 1.0;
        a[(n + 1, 1)] = 1.0;
        let mut noise = DMatrix::zeros(n + 2, n + 2);
        noise.view_mut((n, n), (2, 2)).copy_from(r);
        let mut x = DVector::zeros(n + 2);
        x.rows_mut(0, n).copy_from(&self.x);
        x[n] = self.x[0] + z.x;
        x[n + 1] = self.x[1] + z.y;
        self.p = &a * &self.p * a.transpose() + noise;
        self.x = x;
        self.ids.push(id);
    }

    fn update(&mut self, id: usize, z: &Vector2<f64>, r: &Matrix2<f64>) {
        let n = self.x.len();
        let k = self.ids.iter().position(|&i| i == id).unwrap();
        let mut h = DMatrix::zeros(2, n);
        h.view_mut((0, 0), (2, 3)).copy_from(&H_POSE);
        h[(0, 3 + 2 * k)] = 1.0;
        h[(1, 4 + 2 * k)] = 1.0;
        let s = &h * &self.p * h.transpose() + r;
        let gain = &self.p * h.transpose() * s.try_inverse().unwrap();
        let nu = z - &h * &self.x;
        self.x += &gain * nu;
        let ikh = DMatrix::identity(n, n) - &gain * &h;
        self.p = &ikh * &self.p * ikh.transpose() + &gain * r * gain.transpose();
    }
}

#[test]
fn sparse_ekf_slam_equals_a_dense_kalman_filter_in_the_linear_gaussian_case() {
    let q = Matrix2::new(0.04, 0.01, 0.01, 0.02);
    let r = Matrix2::new(0.05, -0.01, -0.01, 0.03);
    let p0 = Matrix3::new(0.2, 0.05, 0.0, 0.05, 0.1, 0.0, 0.0, 0.0, 0.01);
    let x0 = Vector3::new(1.0, -1.0, 0.2);
    let mut slam = EkfSlam::new(x0, p0, Drift { q }, Offset { r }, SlamOptions::default()).unwrap();
    let mut kf = DenseKf {
        x: DVector::from_column_slice(x0.as_slice()),
        p: DMatrix::from_column_slice(3, 3, p0.as_slice()),
        ids: Vec::new(),
    };
    let mut rng = StdRng::seed_from_u64(11);
    let landmarks = 14; // past the filter's initial capacity
    for step in 0..150 {
        let u = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let dt = rng.random_range(0.05..0.3);
        slam.predict(&u, dt).unwrap();
        kf.predict(&u, dt, &q);
        // A random subset of landmarks, in random order, with arbitrary offsets.
        let mut obs = Vec::new();
        for id in 0..landmarks {
            if rng.random_bool(0.3) || (step == 0 && id < 2) {
                let z = Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                obs.push(Observation::from_measurement(&z, Some(id)));
            }
        }
        let report = slam.update(&obs).unwrap();
        for (o, a) in obs.iter().zip(&report.associations) {
            let id = o.id.unwrap();
            if kf.ids.contains(&id) {
                assert!(matches!(
                    a,
                    coverage_control::estimation::Association::Fused { .. }
                ));
                kf.update(id, &o.measurement(), &r);
            } else {
                kf.augment(id, &o.measurement(), &r);
            }
        }
        let x = slam.state().into_owned();
        let p = slam.covariance().into_owned();
        assert_eq!(x.len(), kf.x.len());
        let dx = (&x - &kf.x).amax();
        let dp = (&p - &kf.p).amax();
        assert!(
            dx < 1e-9 && dp < 1e-9,
            "step {step}: mean off by {dx}, covariance by {dp}"
        );
        assert_eq!(p, p.transpose());
    }
    assert_eq!(slam.landmark_count(), landmarks);
}

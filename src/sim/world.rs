//! Ground truth: the robots' true poses, their noisy motion and their noisy sensors.

use nalgebra::{Point2, Vector2, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;

use super::body::RobotBody;
use super::collision::count_valid;
use crate::error::{Error, Result, ensure_finite, ensure_positive};
use crate::estimation::{MotionModel, Observation, ObservationModel, RangeBearing, Unicycle};
use crate::geometry::ConvexPolygon;
use crate::planner::{RobotCommand, RobotId, RobotInput, StepInput};

/// A simulated world: a region with landmarks and a team of unicycles.
///
/// Each [`advance`](World::advance) applies the commands with control noise drawn from each
/// robot's motion model's $Q$ (the true motion), keeps robots inside the region (the walls
/// stop them), and reports the commanded controls as odometry — the robots' filters know their
/// commands, not the noise. [`sense`](World::sense) returns each robot's noisy range-bearing
/// measurements of the landmarks in its sensor's view (none for a robot without a sensor).
/// Robots added with [`add_robot`](World::add_robot) share the world's motion model and
/// sensor and are points; [`add_robot_with_body`](World::add_robot_with_body) gives one its
/// own ([`RobotBody`]), with a body radius for [`contacts`](World::contacts). Bodies do not
/// stop each other: robots pass through one another, and contacts are only counted. All
/// randomness comes from one seeded generator, so a configuration and a seed give the same
/// run.
///
/// ```
/// use coverage_control::estimation::{RangeBearing, Unicycle};
/// use coverage_control::geometry::ConvexPolygon;
/// use coverage_control::planner::RobotCommand;
/// use coverage_control::sim::World;
/// use nalgebra::{Matrix2, Point2, Vector2, Vector3};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
/// let motion = Unicycle::new(Matrix2::identity() * 1e-4)?;
/// let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)?;
/// let mut world = World::new(region, vec![Point2::new(6.0, 5.0)], motion, sensor, 42)?;
/// world.add_robot(0, Vector3::new(5.0, 5.0, 0.0))?;
/// assert_eq!(world.sense()[0].len(), 1);
/// let drive = RobotCommand { id: 0, linear: 1.0, angular: 0.0, velocity: Vector2::new(1.0, 0.0) };
/// world.advance(&[drive], 0.5)?;
/// assert!((world.pose(0).unwrap().x - 5.5).abs() < 0.05);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug)]
pub struct World {
    region: ConvexPolygon,
    landmarks: Vec<Point2<f64>>,
    motion: Unicycle,
    sensor: RangeBearing,
    ids: Vec<RobotId>,
    poses: Vec<Vector3<f64>>,
    bodies: Vec<RobotBody>,
    report_ids: bool,
    rng: StdRng,
}

impl World {
    /// A world with no robots yet. Landmark coordinates must be finite.
    pub fn new(
        region: ConvexPolygon,
        landmarks: Vec<Point2<f64>>,
        motion: Unicycle,
        sensor: RangeBearing,
        seed: u64,
    ) -> Result<Self> {
        for (k, l) in landmarks.iter().enumerate() {
            ensure_finite(format!("landmark {k} x"), l.x)?;
            ensure_finite(format!("landmark {k} y"), l.y)?;
        }
        Ok(Self {
            region,
            landmarks,
            motion,
            sensor,
            ids: Vec::new(),
            poses: Vec::new(),
            bodies: Vec::new(),
            report_ids: true,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// Whether observations carry the landmark's id (default true). Without ids the filters
    /// must associate by themselves.
    #[must_use]
    pub fn with_landmark_ids(mut self, report_ids: bool) -> Self {
        self.report_ids = report_ids;
        self
    }

    /// Places robot `id` at `pose`, a point robot with the world's motion model and sensor;
    /// its position must lie in the region.
    pub fn add_robot(&mut self, id: RobotId, pose: Vector3<f64>) -> Result<()> {
        let body = RobotBody::point(self.motion.clone(), Some(self.sensor.clone()));
        self.add_robot_with_body(id, pose, body)
    }

    /// Places robot `id` at `pose` with its own motion noise, sensor (or none) and body
    /// radius. Fails, adding nothing, if the id is taken, the pose is not finite or lies
    /// outside the region, or the body radius is negative or not finite.
    pub fn add_robot_with_body(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        body: RobotBody,
    ) -> Result<()> {
        body.validate()?;
        for (k, v) in pose.iter().enumerate() {
            ensure_finite(format!("robot {id} pose component {k}"), *v)?;
        }
        if self.ids.contains(&id) {
            return Err(Error::InvalidParameter {
                name: "robot id".into(),
                reason: format!("robot {id} is already in the world"),
            });
        }
        let p = Point2::new(pose.x, pose.y);
        if !self.region.contains(&p) {
            return Err(Error::OutsideRegion {
                index: self.ids.len(),
                x: p.x,
                y: p.y,
            });
        }
        self.ids.push(id);
        self.poses.push(pose);
        self.bodies.push(body);
        Ok(())
    }

    /// Takes robot `id` out of the world.
    pub fn remove_robot(&mut self, id: RobotId) -> Result<()> {
        let k = self.index(id)?;
        self.ids.remove(k);
        self.poses.remove(k);
        self.bodies.remove(k);
        Ok(())
    }

    /// The robots, in the order they were added.
    pub fn robot_ids(&self) -> &[RobotId] {
        &self.ids
    }

    /// True poses, in the order of [`robot_ids`](Self::robot_ids).
    pub fn poses(&self) -> &[Vector3<f64>] {
        &self.poses
    }

    /// Robot `id`'s true pose.
    pub fn pose(&self, id: RobotId) -> Option<Vector3<f64>> {
        self.index(id).ok().map(|k| self.poses[k])
    }

    /// True positions, in the order of [`robot_ids`](Self::robot_ids).
    pub fn positions(&self) -> Vec<Point2<f64>> {
        self.poses.iter().map(|p| Point2::new(p.x, p.y)).collect()
    }

    /// The region.
    pub fn region(&self) -> &ConvexPolygon {
        &self.region
    }

    /// The landmarks' true positions; an observation's id is its index here.
    pub fn landmarks(&self) -> &[Point2<f64>] {
        &self.landmarks
    }

    /// Each robot's true models and body, in the order of [`robot_ids`](Self::robot_ids).
    pub fn bodies(&self) -> &[RobotBody] {
        &self.bodies
    }

    /// The number of robot pairs whose bodies touch now
    /// ([`count_contacts`](super::count_contacts) on the true positions and body radii).
    pub fn contacts(&self) -> usize {
        // Every body radius was checked when its robot was added.
        let radii: Vec<f64> = self.bodies.iter().map(|b| b.body_radius).collect();
        count_valid(&self.positions(), &radii)
    }

    /// The sensor of robots added with [`add_robot`](Self::add_robot).
    pub fn sensor(&self) -> &RangeBearing {
        &self.sensor
    }

    /// The motion model of robots added with [`add_robot`](Self::add_robot).
    pub fn motion(&self) -> &Unicycle {
        &self.motion
    }

    fn index(&self, id: RobotId) -> Result<usize> {
        self.ids
            .iter()
            .position(|&i| i == id)
            .ok_or_else(|| Error::InvalidParameter {
                name: "robot id".into(),
                reason: format!("robot {id} is not in the world"),
            })
    }

    /// Each robot's noisy measurements of the landmarks in its sensor's view, in robot order
    /// (always empty for a robot without a sensor).
    pub fn sense(&mut self) -> Vec<Vec<Observation>> {
        let mut all = Vec::with_capacity(self.poses.len());
        for (pose, body) in self.poses.iter().zip(&self.bodies) {
            let mut seen = Vec::new();
            let Some(sensor) = &body.sensor else {
                all.push(seen);
                continue;
            };
            for (id, l) in self.landmarks.iter().enumerate() {
                if sensor.in_view(pose, l) {
                    let z = sensor.sample(pose, l, &mut self.rng);
                    // Noise can push a very close landmark's range below zero; a real sensor
                    // reports no return then.
                    if z.x <= 0.0 {
                        continue;
                    }
                    seen.push(Observation::from_measurement(
                        &z,
                        self.report_ids.then_some(id),
                    ));
                }
            }
            all.push(seen);
        }
        all
    }

    /// The input of one planner step from this world's sensors: each robot's odometry (one
    /// per robot, in robot order, as [`advance`](Self::advance) returns them) and what it
    /// senses now ([`sense`](Self::sense)), for a control period of `dt` seconds.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `odometry` does not have one entry per robot (nothing
    /// is sensed then).
    ///
    /// ```
    /// use coverage_control::planner::Planner;
    /// use coverage_control::sim::Scenario;
    /// use nalgebra::Vector2;
    ///
    /// let s = Scenario::from_toml_str("[robots]\ncount = 4\n")?;
    /// let (mut world, mut planner) = (s.world()?, s.guaranteed_planner()?);
    /// let mut odometry = vec![Vector2::zeros(); 4];
    /// for _ in 0..3 {
    ///     let out = planner.step(&world.sensed_input(s.dt, &odometry)?)?;
    ///     odometry = world.advance(&out.commands, s.dt)?;
    /// }
    /// assert!(world.sensed_input(s.dt, &odometry[..3]).is_err());
    /// # Ok::<(), coverage_control::Error>(())
    /// ```
    pub fn sensed_input(&mut self, dt: f64, odometry: &[Vector2<f64>]) -> Result<StepInput> {
        if odometry.len() != self.ids.len() {
            return Err(Error::InvalidParameter {
                name: "odometry".into(),
                reason: format!(
                    "{} entries for a world of {} robots",
                    odometry.len(),
                    self.ids.len()
                ),
            });
        }
        let observations = self.sense();
        let robots = self
            .ids
            .iter()
            .zip(odometry)
            .zip(observations)
            .map(|((&id, u), observations)| RobotInput {
                id,
                odometry: *u,
                observations,
            })
            .collect();
        Ok(StepInput { dt, robots })
    }

    /// Applies one command per robot for `dt` seconds and returns each robot's odometry (the
    /// commanded control), in the order of the commands.
    ///
    /// Every robot must get exactly one command. The true control is the command plus noise;
    /// a robot that would leave the region stops at its boundary. On error nothing moves and
    /// the random numbers are not advanced: the next call behaves as if this one never
    /// happened.
    pub fn advance(&mut self, commands: &[RobotCommand], dt: f64) -> Result<Vec<Vector2<f64>>> {
        ensure_positive("dt", dt)?;
        if commands.len() != self.ids.len() {
            return Err(Error::DimensionMismatch {
                what: "commands".into(),
                expected: self.ids.len(),
                got: commands.len(),
            });
        }
        let mut targets = Vec::with_capacity(commands.len());
        let mut seen = vec![false; self.ids.len()];
        for (k, c) in commands.iter().enumerate() {
            if !(c.linear.is_finite() && c.angular.is_finite()) {
                ensure_finite(format!("robot {} command v", c.id), c.linear)?;
                ensure_finite(format!("robot {} command omega", c.id), c.angular)?;
            }
            // Commands usually come in the world's order: no search then.
            let target = if self.ids[k] == c.id {
                k
            } else {
                self.index(c.id)?
            };
            if std::mem::replace(&mut seen[target], true) {
                return Err(Error::InvalidParameter {
                    name: "commands".into(),
                    reason: format!("robot {} has two commands", c.id),
                });
            }
            targets.push(target);
        }
        // Before any noise is drawn: every robot's next pose must stay finite for its command
        // and for the command moved by 64 standard deviations of the control noise either way
        // (a normal draw beyond that has probability below 1e-800), so that the loop below,
        // which draws, cannot fail half-way and leave some robots moved and the stream
        // advanced.
        for (c, &k) in commands.iter().zip(&targets) {
            let motion = &self.bodies[k].motion;
            let spread = {
                let q = motion.control_noise();
                Vector2::new(q.m11.max(0.0).sqrt(), q.m22.max(0.0).sqrt()) * 64.0
            };
            let u = c.control();
            for du in [
                Vector2::zeros(),
                spread,
                -spread,
                Vector2::new(spread.x, -spread.y),
                Vector2::new(-spread.x, spread.y),
            ] {
                let next = motion.propagate(&self.poses[k], &(u + du), dt);
                if !next.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFinite {
                        what: format!("robot {} next pose (command too large for dt {dt})", c.id),
                        value: f64::INFINITY,
                    });
                }
            }
        }
        let mut rng = &mut self.rng;
        let mut odometry = Vec::with_capacity(commands.len());
        let mut next_poses = Vec::with_capacity(commands.len());
        for (c, &k) in commands.iter().zip(&targets) {
            let u = c.control();
            let motion = &self.bodies[k].motion;
            let applied = motion.sample_control(&u, &mut rng);
            let mut next = motion.propagate(&self.poses[k], &applied, dt);
            if !next.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite {
                    what: format!("robot {} next pose", c.id),
                    value: f64::NAN,
                });
            }
            let p = Point2::new(next.x, next.y);
            if !self.region.contains(&p) {
                let q = self.region.project(&p)?;
                next.x = q.x;
                next.y = q.y;
            }
            next_poses.push(next);
            odometry.push(u);
        }
        for (k, next) in targets.into_iter().zip(next_poses) {
            self.poses[k] = next;
        }
        Ok(odometry)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    #[test]
    fn a_failed_advance_moves_nothing_and_draws_nothing() {
        let mut noisy = World::new(
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap(),
            Vec::new(),
            Unicycle::new(Matrix2::identity() * 1e-2).unwrap(),
            RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU).unwrap(),
            5,
        )
        .unwrap();
        noisy.add_robot(1, Vector3::new(2.0, 2.0, 0.0)).unwrap();
        noisy.add_robot(2, Vector3::new(6.0, 6.0, 0.0)).unwrap();
        let mut twin = World::new(
            ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)).unwrap(),
            Vec::new(),
            Unicycle::new(Matrix2::identity() * 1e-2).unwrap(),
            RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU).unwrap(),
            5,
        )
        .unwrap();
        twin.add_robot(1, Vector3::new(2.0, 2.0, 0.0)).unwrap();
        twin.add_robot(2, Vector3::new(6.0, 6.0, 0.0)).unwrap();
        let cmd = |id, v: f64| RobotCommand {
            id,
            linear: v,
            angular: 0.1,
            velocity: nalgebra::Vector2::zeros(),
        };
        // The second robot's command overflows its pose; the first must not move either.
        let before = noisy.poses().to_vec();
        assert!(noisy.advance(&[cmd(1, 0.5), cmd(2, 1e308)], 10.0).is_err());
        assert_eq!(noisy.poses(), &before[..]);
        let good = [cmd(1, 0.5), cmd(2, 0.3)];
        assert_eq!(
            noisy.advance(&good, 0.1).unwrap(),
            twin.advance(&good, 0.1).unwrap()
        );
        assert_eq!(noisy.poses(), twin.poses());
    }

    fn world() -> World {
        let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))
            .expect("a square");
        let motion = Unicycle::new(Matrix2::zeros()).expect("noise-free motion");
        let sensor = RangeBearing::new(Matrix2::identity() * 1e-4, 3.0, std::f64::consts::TAU)
            .expect("a sensor");
        let mut w = World::new(region, Vec::new(), motion, sensor, 1).expect("a world");
        w.add_robot(7, Vector3::new(2.0, 2.0, 0.0))
            .expect("robot 7");
        w.add_robot(3, Vector3::new(6.0, 6.0, 0.0))
            .expect("robot 3");
        w
    }

    fn drive(id: RobotId, v: f64) -> RobotCommand {
        RobotCommand {
            id,
            linear: v,
            angular: 0.0,
            velocity: Vector2::new(v, 0.0),
        }
    }

    #[test]
    fn commands_in_any_order_reach_their_robots() {
        let mut w = world();
        w.advance(&[drive(3, 1.0), drive(7, 0.5)], 1.0)
            .expect("both robots");
        assert!((w.pose(3).unwrap().x - 7.0).abs() < 1e-12);
        assert!((w.pose(7).unwrap().x - 2.5).abs() < 1e-12);
    }

    #[test]
    fn a_robot_commanded_twice_is_an_error_and_nothing_moves() {
        let mut w = world();
        let before = w.poses().to_vec();
        let err = w.advance(&[drive(7, 1.0), drive(7, 1.0)], 1.0).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert!(w.advance(&[drive(7, 1.0)], 1.0).is_err());
        assert!(
            w.advance(&[drive(7, f64::NAN), drive(3, 1.0)], 1.0)
                .is_err()
        );
        assert_eq!(w.poses(), &before[..]);
    }
}

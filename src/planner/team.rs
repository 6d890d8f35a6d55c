//! The per-robot state both planners keep: a filter and a descent per robot, by id.

use std::collections::HashMap;

use nalgebra::{Matrix3, Point2, Vector3};

use super::step::{RobotId, RobotInput, StepInput};
use crate::control::{MomentumDescent, MomentumGains};
use crate::error::{Error, Result, ensure_finite, ensure_non_negative, ensure_positive};
use crate::estimation::{Association, EkfSlam, RangeBearing, SlamOptions, Unicycle};
use crate::geometry::{ConvexPolygon, Disk};

/// One robot's own estimator and controller state.
#[derive(Debug, Clone)]
pub(crate) struct Member {
    pub id: RobotId,
    pub slam: EkfSlam,
    pub descent: MomentumDescent,
}

/// What the estimation phase of a step produced for one robot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Estimate {
    /// Index into [`Team::members`].
    pub member: usize,
    pub fused: usize,
    pub gated_out: usize,
}

/// The team, in the order robots were added.
#[derive(Debug, Clone, Default)]
pub(crate) struct Team {
    pub members: Vec<Member>,
    index: HashMap<RobotId, usize>,
}

impl Team {
    pub fn ids(&self) -> Vec<RobotId> {
        self.members.iter().map(|m| m.id).collect()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        motion: &Unicycle,
        sensor: &RangeBearing,
        slam: SlamOptions,
        gains: MomentumGains,
    ) -> Result<()> {
        if self.index.contains_key(&id) {
            return Err(Error::InvalidParameter {
                name: "robot id".into(),
                reason: format!("robot {id} is already in the team"),
            });
        }
        let slam = EkfSlam::new(pose, covariance, motion.clone(), sensor.clone(), slam)?;
        let descent = MomentumDescent::new(gains)?;
        self.index.insert(id, self.members.len());
        self.members.push(Member { id, slam, descent });
        Ok(())
    }

    pub fn remove(&mut self, id: RobotId) -> Result<()> {
        let Some(k) = self.index.remove(&id) else {
            return Err(unknown_robot(id));
        };
        self.members.remove(k);
        for (j, m) in self.members.iter().enumerate().skip(k) {
            self.index.insert(m.id, j);
        }
        Ok(())
    }

    /// Checks a step's input against the team before anything is changed: `dt` > 0, every
    /// robot listed once, finite odometry and measurements. Returns member indices in input
    /// order.
    pub fn check(&self, input: &StepInput) -> Result<Vec<usize>> {
        ensure_positive("dt", input.dt)?;
        if self.members.is_empty() {
            return Err(Error::EmptyTeam);
        }
        if input.robots.len() != self.members.len() {
            return Err(Error::DimensionMismatch {
                what: "robots in the step input".into(),
                expected: self.members.len(),
                got: input.robots.len(),
            });
        }
        let mut seen = vec![false; self.members.len()];
        let mut order = Vec::with_capacity(input.robots.len());
        for r in &input.robots {
            let k = *self.index.get(&r.id).ok_or_else(|| unknown_robot(r.id))?;
            if std::mem::replace(&mut seen[k], true) {
                return Err(Error::InvalidParameter {
                    name: "step input".into(),
                    reason: format!("robot {} is listed twice", r.id),
                });
            }
            // Format the messages only on failure: this runs for every robot every step.
            if !(r.odometry.x.is_finite() && r.odometry.y.is_finite()) {
                ensure_finite(format!("robot {} odometry v", r.id), r.odometry.x)?;
                ensure_finite(format!("robot {} odometry omega", r.id), r.odometry.y)?;
            }
            for (j, z) in r.observations.iter().enumerate() {
                if !(z.range.is_finite() && z.range >= 0.0 && z.bearing.is_finite()) {
                    ensure_non_negative(format!("robot {} observation {j} range", r.id), z.range)?;
                    ensure_finite(format!("robot {} observation {j} bearing", r.id), z.bearing)?;
                }
            }
            order.push(k);
        }
        Ok(order)
    }

    /// Predicts every filter with its odometry and, if `use_landmarks`, fuses its
    /// observations. Call after [`check`](Self::check).
    ///
    /// A filter that rejects a batch for a numerical reason (a singular innovation) keeps its
    /// prediction, and the batch counts as gated out: one robot's bad geometry must not stop
    /// the team.
    pub fn estimate(
        &mut self,
        input: &StepInput,
        order: &[usize],
        use_landmarks: bool,
    ) -> Result<Vec<Estimate>> {
        #[cfg(feature = "parallel")]
        if rayon::current_num_threads() > 1 && order.len() >= PARALLEL_MIN_ROBOTS {
            return self.estimate_parallel(input, order, use_landmarks);
        }
        input
            .robots
            .iter()
            .zip(order)
            .map(|(r, &k)| run_filter(&mut self.members[k].slam, r, k, input.dt, use_landmarks))
            .collect()
    }

    /// [`estimate`](Self::estimate) on rayon's pool: the filters are independent, and
    /// `order` (checked) sends each input to a different member. On an error every other
    /// filter has still run; the error of the first failing robot in input order is returned.
    #[cfg(feature = "parallel")]
    fn estimate_parallel(
        &mut self,
        input: &StepInput,
        order: &[usize],
        use_landmarks: bool,
    ) -> Result<Vec<Estimate>> {
        use rayon::prelude::*;
        let mut slot = vec![None; self.members.len()];
        for (pos, &k) in order.iter().enumerate() {
            slot[k] = Some(pos);
        }
        let mut done: Vec<(usize, Result<Estimate>)> = self
            .members
            .par_iter_mut()
            .enumerate()
            .filter_map(|(k, m)| {
                let pos = slot[k]?;
                let r = &input.robots[pos];
                Some((pos, run_filter(&mut m.slam, r, k, input.dt, use_landmarks)))
            })
            .collect();
        done.sort_unstable_by_key(|&(pos, _)| pos);
        done.into_iter().map(|(_, e)| e).collect()
    }
}

/// Teams smaller than this run their filters in turn even with the `parallel` feature.
#[cfg(feature = "parallel")]
const PARALLEL_MIN_ROBOTS: usize = 64;

/// One robot's predict and update for a step: member `k`'s filter with input `r`.
fn run_filter(
    slam: &mut EkfSlam,
    r: &RobotInput,
    k: usize,
    dt: f64,
    use_landmarks: bool,
) -> Result<Estimate> {
    slam.predict(&r.odometry, dt)?;
    let (mut fused, mut gated_out) = (0, 0);
    if use_landmarks && !r.observations.is_empty() {
        let report = slam.update(&r.observations)?;
        for a in &report.associations {
            match a {
                Association::Fused { .. } | Association::Created { .. } => fused += 1,
                // Gated out, ignored or rejected: not used.
                _ => gated_out += 1,
            }
        }
    }
    Ok(Estimate {
        member: k,
        fused,
        gated_out,
    })
}

/// What the first half of a step gives either planner.
pub(crate) struct Prepared {
    /// One per input robot, in input order.
    pub estimates: Vec<Estimate>,
    /// The disks to partition with, in input order.
    pub disks: Vec<Disk>,
    /// Whether each disk centre was moved onto the region (or off a coincident one).
    pub moved: Vec<bool>,
}

impl Team {
    /// The shared first half of a step: check the input, run every filter, and turn the
    /// estimates into disks centred in the region, of radius at `confidence` (zero for
    /// `None`, the point estimates of Lloyd).
    pub fn prepare(
        &mut self,
        region: &ConvexPolygon,
        input: &StepInput,
        use_landmarks: bool,
        confidence: Option<f64>,
    ) -> Result<Prepared> {
        let order = self.check(input)?;
        let estimates = self.estimate(input, &order, use_landmarks)?;
        let (sites, moved) = partition_sites(
            region,
            estimates
                .iter()
                .map(|e| self.members[e.member].slam.position()),
        )?;
        let disks = disks(self, &estimates, &sites, confidence)?;
        Ok(Prepared {
            estimates,
            disks,
            moved,
        })
    }
}

fn unknown_robot(id: RobotId) -> Error {
    Error::InvalidParameter {
        name: "robot id".into(),
        reason: format!("robot {id} is not in the team"),
    }
}

/// Disk centres for a partition: estimates projected onto the region, and nudged apart where
/// two coincide (two estimates projected onto the same corner), since the partition needs
/// distinct sites. Returns the centres and whether each was moved.
fn partition_sites(
    region: &ConvexPolygon,
    estimates: impl Iterator<Item = Point2<f64>>,
) -> Result<(Vec<Point2<f64>>, Vec<bool>)> {
    let mut sites = Vec::new();
    let mut moved = Vec::new();
    for p in estimates {
        if region.contains(&p) {
            sites.push(p);
            moved.push(false);
        } else {
            sites.push(region.project(&p)?);
            moved.push(true);
        }
    }
    separate_coincident(region, &mut sites, &mut moved);
    Ok((sites, moved))
}

/// Moves later duplicates a tiny step toward the region's centroid (inside, by convexity).
fn separate_coincident(region: &ConvexPolygon, sites: &mut [Point2<f64>], moved: &mut [bool]) {
    let mut order: Vec<usize> = (0..sites.len()).collect();
    order.sort_by(|&a, &b| {
        sites[a]
            .x
            .total_cmp(&sites[b].x)
            .then(sites[a].y.total_cmp(&sites[b].y))
    });
    let centre = region.centroid();
    let eps = 1e-9 * region.diameter();
    let original = sites.to_vec();
    let mut run = 0.0;
    for w in 1..order.len() {
        let (a, b) = (order[w - 1], order[w]);
        if original[a] != original[b] {
            run = 0.0;
            continue;
        }
        run += 1.0;
        let towards = centre - original[b];
        let len = towards.norm();
        if len > 0.0 {
            sites[b] = original[b] + towards * (eps * run / len);
            moved[b] = true;
        }
    }
}

/// The disks of a team from filters and centres: radius at `confidence` (zero when
/// `confidence` is `None`).
fn disks(
    team: &Team,
    estimates: &[Estimate],
    sites: &[Point2<f64>],
    confidence: Option<f64>,
) -> Result<Vec<Disk>> {
    estimates
        .iter()
        .zip(sites)
        .map(|(e, c)| {
            let r = match confidence {
                Some(p) => team.members[e.member].slam.uncertainty_radius(p)?,
                None => 0.0,
            };
            Disk::new(*c, r)
        })
        .collect()
}

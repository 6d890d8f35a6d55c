//! The per-robot state both planners keep: a filter and a descent per robot, by id.

use std::collections::HashMap;

use nalgebra::{Matrix3, Point2, Vector3};

use super::profile::RobotProfile;
use super::step::{RobotId, RobotInput, StepInput};
use crate::control::{MomentumDescent, MomentumGains, UnicycleTracker};
use crate::error::{Error, Result, ensure_finite, ensure_non_negative, ensure_positive};
use crate::estimation::{
    Association, EkfSlam, MotionModel, RangeBearing, SlamOptions, Snapshot, UpdateReport,
};
use crate::geometry::{ConvexPolygon, Disk};

/// One robot's own estimator and controller state.
#[derive(Debug, Clone)]
pub(crate) struct Member {
    pub id: RobotId,
    pub slam: EkfSlam,
    pub descent: MomentumDescent,
    /// The last command sent, $(v, \omega)$: what a robot missing from a step's input is taken
    /// to have driven.
    pub last_command: nalgebra::Vector2<f64>,
    /// The robot's body radius $b_i$, the margin [`CoverageLaw::SafePower`] keeps from the
    /// edges of its gV cell on top of its disk radius (0 until set).
    ///
    /// [`CoverageLaw::SafePower`]: super::CoverageLaw::SafePower
    pub body_radius: f64,
    /// The robot's own speed and turn limits.
    pub tracker: UnicycleTracker,
    /// Whether the robot has a landmark sensor; one without never fuses.
    pub senses: bool,
    /// The state before the current step, to undo it if the step fails.
    saved: Saved,
    /// The filter's last update report, kept so that its storage is reused every step.
    report: UpdateReport,
}

/// A member's state before a step.
#[derive(Debug, Clone)]
struct Saved {
    slam: Snapshot,
    descent: MomentumDescent,
    last_command: nalgebra::Vector2<f64>,
}

/// What the estimation phase of a step produced for one robot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Estimate {
    /// Index into [`Team::members`].
    pub member: usize,
    pub fused: usize,
    pub gated_out: usize,
    /// The robot had no entry in the step's input: predicted with its last command.
    pub missing: bool,
}

/// The team, in the order robots were added.
#[derive(Debug, Clone, Default)]
pub(crate) struct Team {
    pub members: Vec<Member>,
    index: HashMap<RobotId, usize>,
    /// Storage of a step's checks and site placement, reused from step to step.
    scratch: Scratch,
}

/// The per-step vectors of [`Team::prepare`], kept between steps so that a steady step
/// allocates nothing.
#[derive(Debug, Clone, Default)]
struct Scratch {
    order: Vec<(usize, Option<usize>)>,
    seen: Vec<bool>,
    sites: Vec<Point2<f64>>,
    placement: SitePlacement,
}

/// The storage [`partition_sites_into`] works in.
#[derive(Debug, Clone, Default)]
struct SitePlacement {
    sorted: Vec<usize>,
    original: Vec<Point2<f64>>,
}

impl Team {
    pub fn ids(&self) -> Vec<RobotId> {
        self.members.iter().map(|m| m.id).collect()
    }

    /// Adds robot `id` with its own `profile`. A robot without a sensor gets a filter built
    /// with `placeholder_sensor`, which it never uses (it never fuses).
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
        profile: &RobotProfile,
        placeholder_sensor: &RangeBearing,
        slam: SlamOptions,
        gains: MomentumGains,
    ) -> Result<()> {
        if self.index.contains_key(&id) {
            return Err(Error::InvalidParameter {
                name: "robot id".into(),
                reason: format!("robot {id} is already in the team"),
            });
        }
        let tracker = profile.unicycle_tracker()?;
        let sensor = profile.sensor.as_ref().unwrap_or(placeholder_sensor);
        let slam = EkfSlam::new(
            pose,
            covariance,
            profile.motion.clone(),
            sensor.clone(),
            slam,
        )?;
        let descent = MomentumDescent::new(gains)?;
        self.index.insert(id, self.members.len());
        self.members.push(Member {
            id,
            slam,
            last_command: nalgebra::Vector2::zeros(),
            body_radius: 0.0,
            tracker,
            senses: profile.sensor.is_some(),
            saved: Saved {
                slam: Snapshot::default(),
                descent: descent.clone(),
                last_command: nalgebra::Vector2::zeros(),
            },
            report: UpdateReport::default(),
            descent,
        });
        Ok(())
    }

    /// Sets robot `id`'s body radius: finite and ≥ 0, else an error and no change.
    pub fn set_body_radius(&mut self, id: RobotId, radius: f64) -> Result<()> {
        let k = *self.index.get(&id).ok_or_else(|| unknown_robot(id))?;
        ensure_non_negative(format!("robot {id} body radius"), radius)?;
        self.members[k].body_radius = radius;
        Ok(())
    }

    /// Replaces robot `id`'s filter by a fresh one at N(`pose`, `covariance`) with the same
    /// models and options (its map is dropped); its momentum and last command are kept.
    pub fn relocalize(
        &mut self,
        id: RobotId,
        pose: Vector3<f64>,
        covariance: Matrix3<f64>,
    ) -> Result<()> {
        let k = *self.index.get(&id).ok_or_else(|| unknown_robot(id))?;
        let old = &self.members[k].slam;
        let slam = EkfSlam::new(
            pose,
            covariance,
            old.motion().clone(),
            old.sensor().clone(),
            *old.options(),
        )?;
        self.members[k].slam = slam;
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
    /// robot listed at most once and known, finite odometry and measurements, and no odometry
    /// that would carry an estimate more than 1,000 region diameters away. Writes into
    /// `order`, for every member, its index and its input's position: first the input's
    /// robots in input order, then the members the input left out (`None`), in team order.
    /// `seen` is scratch.
    fn check(
        &self,
        region: &ConvexPolygon,
        input: &StepInput,
        order: &mut Vec<(usize, Option<usize>)>,
        seen: &mut Vec<bool>,
    ) -> Result<()> {
        ensure_positive("dt", input.dt)?;
        if self.members.is_empty() {
            return Err(Error::EmptyTeam);
        }
        seen.clear();
        seen.resize(self.members.len(), false);
        order.clear();
        for (pos, r) in input.robots.iter().enumerate() {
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
            // An odometry that would carry the estimate absurdly far (a unit error, a
            // corrupted message) is refused here, before any filter moves: accepted, it would
            // leave a diverged filter that fails every later step.
            let m = &self.members[k];
            let next = m
                .slam
                .motion()
                .propagate(&m.slam.pose(), &r.odometry, input.dt);
            let reach = region.diameter() * MAX_REACH;
            let centre = region.centroid();
            if !(next.iter().all(|v| v.is_finite())
                && (next.x - centre.x).abs() <= reach
                && (next.y - centre.y).abs() <= reach)
            {
                return Err(Error::InvalidParameter {
                    name: format!("robot {} odometry", r.id),
                    reason: format!(
                        "({}, {}) over {} s would move the estimate to ({}, {}), more than {MAX_REACH} region diameters away",
                        r.odometry.x, r.odometry.y, input.dt, next.x, next.y
                    ),
                });
            }
            order.push((k, Some(pos)));
        }
        order.extend(
            (0..self.members.len())
                .filter(|&k| !seen[k])
                .map(|k| (k, None)),
        );
        Ok(())
    }

    /// Predicts every filter with its odometry and, if `use_landmarks`, fuses its
    /// observations, writing one estimate per entry of `order` into `estimates`. Call after
    /// [`check`](Self::check).
    ///
    /// A filter that rejects a batch for a numerical reason (a singular innovation) keeps its
    /// prediction, and the batch counts as gated out: one robot's bad geometry must not stop
    /// the team.
    fn estimate(
        &mut self,
        input: &StepInput,
        order: &[(usize, Option<usize>)],
        use_landmarks: bool,
        estimates: &mut Vec<Estimate>,
    ) -> Result<()> {
        estimates.clear();
        #[cfg(feature = "parallel")]
        if rayon::current_num_threads() > 1 && order.len() >= PARALLEL_MIN_ROBOTS {
            estimates.extend(self.estimate_parallel(input, order, use_landmarks)?);
            return Ok(());
        }
        for &(k, pos) in order {
            let r = pos.map(|p| &input.robots[p]);
            let m = &mut self.members[k];
            let fuse = use_landmarks && m.senses;
            let filter = (&mut m.slam, &mut m.report);
            estimates.push(run_filter(filter, r, m.last_command, k, input.dt, fuse)?);
        }
        Ok(())
    }

    /// [`estimate`](Self::estimate) on rayon's pool: the filters are independent, and
    /// `order` (checked) sends each input to a different member. On an error every other
    /// filter has still run; the error of the first failing robot in input order is returned.
    #[cfg(feature = "parallel")]
    fn estimate_parallel(
        &mut self,
        input: &StepInput,
        order: &[(usize, Option<usize>)],
        use_landmarks: bool,
    ) -> Result<Vec<Estimate>> {
        use rayon::prelude::*;
        // Where each member stands in `order`, and its input.
        let mut slot = vec![(0, None); self.members.len()];
        for (at, &(k, pos)) in order.iter().enumerate() {
            slot[k] = (at, pos);
        }
        let mut done: Vec<(usize, Result<Estimate>)> = self
            .members
            .par_iter_mut()
            .enumerate()
            .map(|(k, m)| {
                let (at, pos) = slot[k];
                let r = pos.map(|p| &input.robots[p]);
                let (held, fuse) = (m.last_command, use_landmarks && m.senses);
                let filter = (&mut m.slam, &mut m.report);
                (at, run_filter(filter, r, held, k, input.dt, fuse))
            })
            .collect();
        done.sort_unstable_by_key(|&(pos, _)| pos);
        done.into_iter().map(|(_, e)| e).collect()
    }
}

/// How far (in region diameters from its centroid) one step's odometry may carry an estimate.
const MAX_REACH: f64 = 1e3;

/// Teams smaller than this run their filters in turn even with the `parallel` feature.
#[cfg(feature = "parallel")]
const PARALLEL_MIN_ROBOTS: usize = 64;

/// One robot's predict and update for a step: member `k`'s filter with input `r`, or, for a
/// robot missing from the input, with the last command it was sent (`held`) as odometry and
/// no observations. The update reports into the member's own `report`.
fn run_filter(
    (slam, report): (&mut EkfSlam, &mut UpdateReport),
    r: Option<&RobotInput>,
    held: nalgebra::Vector2<f64>,
    k: usize,
    dt: f64,
    use_landmarks: bool,
) -> Result<Estimate> {
    let Some(r) = r else {
        slam.predict(&held, dt)?;
        return Ok(Estimate {
            member: k,
            fused: 0,
            gated_out: 0,
            missing: true,
        });
    };
    slam.predict(&r.odometry, dt)?;
    let (mut fused, mut gated_out) = (0, 0);
    if use_landmarks && !r.observations.is_empty() {
        slam.update_into(&r.observations, report)?;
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
        missing: false,
    })
}

/// What the first half of a step gives either planner; the planner keeps one and
/// [`Team::prepare`] refills it every step.
#[derive(Debug, Clone, Default)]
pub(crate) struct Prepared {
    /// One per member: the input's robots in input order, then the missing ones.
    pub estimates: Vec<Estimate>,
    /// The disks to partition with, in the order of `estimates`.
    pub disks: Vec<Disk>,
    /// Whether each disk centre was moved onto the region (or off a coincident one).
    pub moved: Vec<bool>,
}

impl Team {
    /// The shared first half of a step, into `out` (its storage reused): check the input,
    /// run every filter, and turn the estimates into disks centred in the region, of radius
    /// at `confidence` (zero for `None`, the point estimates of Lloyd).
    pub fn prepare(
        &mut self,
        region: &ConvexPolygon,
        input: &StepInput,
        use_landmarks: bool,
        confidence: Option<f64>,
        out: &mut Prepared,
    ) -> Result<()> {
        let mut scratch = std::mem::take(&mut self.scratch);
        let result = self.prepare_with(region, input, use_landmarks, confidence, out, &mut scratch);
        self.scratch = scratch;
        result
    }

    fn prepare_with(
        &mut self,
        region: &ConvexPolygon,
        input: &StepInput,
        use_landmarks: bool,
        confidence: Option<f64>,
        out: &mut Prepared,
        scratch: &mut Scratch,
    ) -> Result<()> {
        self.check(region, input, &mut scratch.order, &mut scratch.seen)?;
        self.save();
        let prepared = self
            .estimate(input, &scratch.order, use_landmarks, &mut out.estimates)
            .and_then(|()| {
                partition_sites_into(
                    region,
                    out.estimates
                        .iter()
                        .map(|e| self.members[e.member].slam.position()),
                    &mut scratch.sites,
                    &mut out.moved,
                    &mut scratch.placement,
                )?;
                disks_into(
                    self,
                    &out.estimates,
                    &scratch.sites,
                    confidence,
                    &mut out.disks,
                )
            });
        if prepared.is_err() {
            self.rollback();
        }
        prepared
    }

    /// Copies every member's filter, momentum and last command, so that a step that fails
    /// later can be undone ([`rollback`](Self::rollback)): the step is all or nothing.
    fn save(&mut self) {
        for m in &mut self.members {
            m.slam.save(&mut m.saved.slam);
            m.saved.descent.clone_from(&m.descent);
            m.saved.last_command = m.last_command;
        }
    }

    /// Puts every member back as [`save`](Self::save) found it.
    pub fn rollback(&mut self) {
        for m in &mut self.members {
            m.slam.restore(&m.saved.slam);
            m.descent.clone_from(&m.saved.descent);
            m.last_command = m.saved.last_command;
        }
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
pub(crate) fn partition_sites(
    region: &ConvexPolygon,
    estimates: impl Iterator<Item = Point2<f64>>,
) -> Result<(Vec<Point2<f64>>, Vec<bool>)> {
    let (mut sites, mut moved) = (Vec::new(), Vec::new());
    let mut placement = SitePlacement::default();
    partition_sites_into(region, estimates, &mut sites, &mut moved, &mut placement)?;
    Ok((sites, moved))
}

/// [`partition_sites`] into `sites` and `moved` (cleared first), with `placement` as scratch.
fn partition_sites_into(
    region: &ConvexPolygon,
    estimates: impl Iterator<Item = Point2<f64>>,
    sites: &mut Vec<Point2<f64>>,
    moved: &mut Vec<bool>,
    placement: &mut SitePlacement,
) -> Result<()> {
    sites.clear();
    moved.clear();
    for p in estimates {
        if region.contains(&p) {
            sites.push(p);
            moved.push(false);
        } else {
            sites.push(region.project(&p)?);
            moved.push(true);
        }
    }
    separate_coincident(region, sites, moved, placement);
    Ok(())
}

/// Moves later duplicates a tiny step toward the region's centroid (inside, by convexity).
fn separate_coincident(
    region: &ConvexPolygon,
    sites: &mut [Point2<f64>],
    moved: &mut [bool],
    placement: &mut SitePlacement,
) {
    let order = &mut placement.sorted;
    order.clear();
    order.extend(0..sites.len());
    // Ties broken by index: the order a stable sort gives, without its buffer.
    order.sort_unstable_by(|&a, &b| {
        sites[a]
            .x
            .total_cmp(&sites[b].x)
            .then(sites[a].y.total_cmp(&sites[b].y))
            .then(a.cmp(&b))
    });
    let centre = region.centroid();
    // Well above the geometry's coincidence rule (1e-12 of the size plus the coordinates'
    // rounding), even far from the origin.
    let (lo, hi) = region.bounding_box();
    let magnitude = lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs());
    let eps = (1e-9 * region.diameter())
        .max(4.0 * (1e-12 * region.diameter() + 8.0 * f64::EPSILON * magnitude));
    let original = &mut placement.original;
    original.clear();
    original.extend_from_slice(sites);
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

/// The disks of a team from filters and centres, into `disks` (cleared first): radius at
/// `confidence` (zero when `confidence` is `None`).
fn disks_into(
    team: &Team,
    estimates: &[Estimate],
    sites: &[Point2<f64>],
    confidence: Option<f64>,
    disks: &mut Vec<Disk>,
) -> Result<()> {
    disks.clear();
    for (e, c) in estimates.iter().zip(sites) {
        let r = match confidence {
            Some(p) => team.members[e.member].slam.uncertainty_radius(p)?,
            None => 0.0,
        };
        disks.push(Disk::new(*c, r)?);
    }
    Ok(())
}

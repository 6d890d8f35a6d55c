//! Scenario files: everything a run needs, read from TOML, with the paper's setup as default.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::collision::PlacedBodies;
use super::{History, RobotBody, World, run, run_on_truth};
use crate::control::{MomentumGains, TrackerLimits};
use crate::coverage::{Density, Gaussian, GaussianMixture, Uniform};
use crate::error::{Error, Result};
use crate::estimation::{EkfSlam, RangeBearing, SlamOptions, Unicycle};
use crate::geometry::ConvexPolygon;
use crate::planner::{
    Agent, AgentOptions, CoverageLaw, GuaranteedCoverage, GuaranteedCoverageOptions, Lloyd,
    LloydOptions, Localization, Planner, RobotProfile,
};

/// A robot's id and initial belief (pose mean, covariance).
type Belief = (u32, Vector3<f64>, Matrix3<f64>);
/// A density that a scenario can name, boxed so scenarios of any density share one type.
pub type BoxedDensity = Box<dyn Density + Send + Sync>;

/// A complete experiment: region, density, team, landmarks, noise, sensor, planner settings,
/// length and seed.
///
/// Every field has a default, the paper's scenario ([`Scenario::paper`]), so a TOML file
/// only states what it changes. Unknown keys are errors, and so are values out of range, each
/// naming the field.
///
/// ```
/// use coverage_control::sim::Scenario;
///
/// let s = Scenario::from_toml_str("steps = 20\n[robots]\ncount = 4\n")?;
/// assert_eq!((s.steps, s.robots.count), (20, 4));
/// let (lloyd, ours) = (s.run_lloyd()?, s.run_guaranteed()?);
/// assert_eq!(lloyd.steps.len(), 20);
/// assert!(ours.final_cost() < ours.steps[0].true_cost);
/// # Ok::<(), coverage_control::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// A short name for tables and plots.
    pub name: String,
    /// Seed of every random draw: placement, landmarks, noise.
    pub seed: u64,
    /// Number of control periods.
    pub steps: usize,
    /// Control period in seconds.
    pub dt: f64,
    /// The region.
    pub region: RegionSpec,
    /// The coverage density.
    pub density: DensitySpec,
    /// The team.
    pub robots: RobotsSpec,
    /// The landmarks.
    pub landmarks: LandmarksSpec,
    /// Motion and sensor noise.
    pub noise: NoiseSpec,
    /// The range-bearing sensor.
    pub sensor: SensorSpec,
    /// Planner settings shared by both methods where they apply.
    pub planner: PlannerSpec,
    /// Groups of robots with their own motion noise, sensor, speed limits and body radius.
    /// The first group is the first `count` robots (ids 0, 1, …), the next group the next
    /// ones, and so on; robots beyond the groups keep the scenario-wide settings. Default
    /// none: one team of identical robots.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<GroupSpec>,
}

/// A group of robots that differ from the scenario-wide settings (a `[[groups]]` table).
/// Every field but `count` is optional; what a group leaves out it takes from the scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    /// Number of robots in the group (at least 1).
    pub count: usize,
    /// Motion and sensor noise of the group; absent fields keep `[noise]`'s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<GroupNoiseSpec>,
    /// The group's sensor: absent, the scenario's `[sensor]`; `sensor = "none"`, no landmark
    /// sensor; a `[groups.sensor]` table, the scenario's with the fields it gives changed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<GroupSensorSpec>,
    /// Speed limit, m/s; absent, `planner.max_speed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Turn-rate limit, rad/s; absent, `planner.max_turn_rate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_turn_rate: Option<f64>,
    /// Body radius, m; absent, `robots.body_radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_radius: Option<f64>,
}

/// A group's noise standard deviations; each absent one keeps the scenario's `[noise]` value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroupNoiseSpec {
    /// Of the applied forward speed, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Of the applied turn rate, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_rate: Option<f64>,
    /// Of a range measurement, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    /// Of a bearing measurement, rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bearing: Option<f64>,
}

/// A group's own sensor: none at all, or the scenario's with some fields changed.
///
/// In TOML, `sensor = "none"` or a table `[groups.sensor]` with `max_range` and/or
/// `field_of_view_deg`.
#[derive(Debug, Clone, PartialEq)]
pub enum GroupSensorSpec {
    /// The robots sense no landmarks.
    None,
    /// The scenario's sensor with the given fields changed.
    Own {
        /// Maximum range, m; absent, `sensor.max_range`.
        max_range: Option<f64>,
        /// Field of view, degrees; absent, `sensor.field_of_view_deg`.
        field_of_view_deg: Option<f64>,
    },
}

/// The table form of [`GroupSensorSpec::Own`].
#[derive(Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct OwnSensorTable {
    #[serde(skip_serializing_if = "Option::is_none")]
    max_range: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    field_of_view_deg: Option<f64>,
}

impl Serialize for GroupSensorSpec {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Self::None => serializer.serialize_str("none"),
            Self::Own {
                max_range,
                field_of_view_deg,
            } => OwnSensorTable {
                max_range: *max_range,
                field_of_view_deg: *field_of_view_deg,
            }
            .serialize(serializer),
        }
    }
}

impl<'de> Deserialize<'de> for GroupSensorSpec {
    fn deserialize<De: serde::Deserializer<'de>>(
        deserializer: De,
    ) -> std::result::Result<Self, De::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = GroupSensorSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"none\" or a table with max_range and/or field_of_view_deg")
            }
            fn visit_str<E: serde::de::Error>(
                self,
                v: &str,
            ) -> std::result::Result<Self::Value, E> {
                if v == "none" {
                    Ok(GroupSensorSpec::None)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                let t =
                    OwnSensorTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(GroupSensorSpec::Own {
                    max_range: t.max_range,
                    field_of_view_deg: t.field_of_view_deg,
                })
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// The region: an axis-aligned rectangle, or a convex polygon when `vertices` is given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegionSpec {
    /// Lower-left corner of the rectangle. Default (0, 0).
    pub min: [f64; 2],
    /// Upper-right corner. Default (10, 10): the paper's region is a rectangle of unstated
    /// size, and 10 × 10 puts its density's peak at (2, 2) well inside with a long tail.
    pub max: [f64; 2],
    /// Convex polygon vertices, overriding `min`/`max`.
    pub vertices: Option<Vec<[f64; 2]>>,
}

/// The coverage density φ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DensitySpec {
    /// φ = weight everywhere.
    Uniform {
        /// The constant value. Default 1.
        #[serde(default = "one")]
        weight: f64,
    },
    /// φ(q) = weight · exp(−|q − center|² / (2 σ²)).
    Gaussian {
        /// Peak position.
        center: [f64; 2],
        /// Standard deviation σ.
        sigma: f64,
        /// Peak value. Default 1.
        #[serde(default = "one")]
        weight: f64,
    },
    /// A sum of isotropic Gaussians.
    Mixture {
        /// The components.
        components: Vec<GaussianSpec>,
    },
}

/// One isotropic Gaussian of a mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianSpec {
    /// Peak position.
    pub center: [f64; 2],
    /// Standard deviation σ.
    pub sigma: f64,
    /// Peak value. Default 1.
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// The team: explicit poses, or `count` robots placed at random (seeded).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotsSpec {
    /// Team size when `poses` is not given. Default 8.
    pub count: usize,
    /// Explicit initial poses (x, y, θ), overriding `count`.
    pub poses: Option<Vec<[f64; 3]>>,
    /// Random placement keeps this distance from the region's edges. Default 0.5.
    pub margin: f64,
    /// Standard deviations (x, y, θ) of the initial pose belief; the initial estimate is drawn
    /// from it around the truth. Default (0.05 m, 0.05 m, 0.02 rad).
    pub initial_std: [f64; 3],
    /// Body radius of every robot not in a group, m: two robots closer than the sum of their
    /// radii collide ([`StepRecord::collisions`](super::StepRecord::collisions)). Default 0,
    /// point robots.
    pub body_radius: f64,
}

/// The landmarks: explicit positions, or `count` spread over the region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LandmarksSpec {
    /// Number of landmarks when `positions` is not given. Default 16, in a jittered grid.
    pub count: usize,
    /// Explicit positions, overriding `count`.
    pub positions: Option<Vec<[f64; 2]>>,
    /// Whether observations carry the landmark's id. Default true; false makes the filters
    /// associate by Mahalanobis nearest neighbour.
    pub known_ids: bool,
}

/// Noise standard deviations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSpec {
    /// Of the applied forward speed, m/s. Default 0.05.
    pub speed: f64,
    /// Of the applied turn rate, rad/s. Default 0.05.
    pub turn_rate: f64,
    /// Of a range measurement, m. Default 0.05.
    pub range: f64,
    /// Of a bearing measurement, rad. Default 0.02 (about 1.1°).
    pub bearing: f64,
}

/// The range-bearing sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSpec {
    /// Maximum range, m. Default 3: a robot sees a few landmarks of the default grid.
    pub max_range: f64,
    /// Field of view, degrees, centred on the heading. Default 360 (an all-round sensor).
    pub field_of_view_deg: f64,
}

/// Planner settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSpec {
    /// Disk confidence. Default 0.99.
    pub confidence: f64,
    /// Arc chord tolerance, region units. Default 5e-3 (as
    /// [`GuaranteedCoverageOptions::arc_tolerance`](crate::planner::GuaranteedCoverageOptions::arc_tolerance)).
    pub arc_tolerance: f64,
    /// Step size α (and the Lloyd gain). Default 0.3.
    pub step_size: f64,
    /// Momentum β. Default (1 − √α)² ≈ 0.2.
    pub momentum: f64,
    /// Nesterov look-ahead. Default false.
    pub nesterov: bool,
    /// Speed limit, m/s. Default 0.5.
    pub max_speed: f64,
    /// Turn-rate limit, rad/s. Default 2.
    pub max_turn_rate: f64,
    /// Whether landmark observations update the filters. Default true.
    pub use_landmarks: bool,
    /// Weight of the Proposition 1 term. Default 0.
    pub centroid_error_weight: f64,
    /// Distance to the target under which a robot counts as arrived, m. Default 0.02.
    pub arrival_tolerance: f64,
    /// The law of [`guaranteed_planner`](Scenario::guaranteed_planner) and
    /// [`agents`](Scenario::agents): `"paper"` (the default) or `"safe_power"`
    /// ([`CoverageLaw`]); each robot's body radius is its group's or `robots.body_radius`.
    pub law: CoverageLaw,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "paper".into(),
            seed: 1,
            steps: 400,
            dt: 0.1,
            region: RegionSpec::default(),
            density: DensitySpec::Gaussian {
                center: [2.0, 2.0],
                sigma: 12.5_f64.sqrt(),
                weight: 1.0,
            },
            robots: RobotsSpec::default(),
            landmarks: LandmarksSpec::default(),
            noise: NoiseSpec::default(),
            sensor: SensorSpec::default(),
            planner: PlannerSpec::default(),
            groups: Vec::new(),
        }
    }
}

impl Default for RegionSpec {
    fn default() -> Self {
        Self {
            min: [0.0, 0.0],
            max: [10.0, 10.0],
            vertices: None,
        }
    }
}

impl Default for DensitySpec {
    fn default() -> Self {
        Self::Uniform { weight: 1.0 }
    }
}

impl Default for RobotsSpec {
    fn default() -> Self {
        Self {
            count: 8,
            poses: None,
            margin: 0.5,
            initial_std: [0.05, 0.05, 0.02],
            body_radius: 0.0,
        }
    }
}

impl Default for LandmarksSpec {
    fn default() -> Self {
        Self {
            count: 16,
            positions: None,
            known_ids: true,
        }
    }
}

impl Default for NoiseSpec {
    fn default() -> Self {
        Self {
            speed: 0.05,
            turn_rate: 0.05,
            range: 0.05,
            bearing: 0.02,
        }
    }
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            max_range: 3.0,
            field_of_view_deg: 360.0,
        }
    }
}

impl Default for PlannerSpec {
    fn default() -> Self {
        let gains = MomentumGains::default();
        Self {
            confidence: 0.99,
            arc_tolerance: 5e-3,
            step_size: gains.step_size,
            momentum: gains.momentum,
            nesterov: false,
            max_speed: 0.5,
            max_turn_rate: 2.0,
            use_landmarks: true,
            centroid_error_weight: 0.0,
            arrival_tolerance: 0.02,
            law: CoverageLaw::Paper,
        }
    }
}

/// An error about one field of a scenario.
fn field(name: &str, reason: impl Into<String>) -> Error {
    Error::InvalidParameter {
        name: format!("scenario field `{name}`"),
        reason: reason.into(),
    }
}

fn positive(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(field(name, format!("must be finite and positive, got {v}")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(field(
            name,
            format!("must be finite and non-negative, got {v}"),
        ))
    }
}

fn point(p: &[f64; 2]) -> Point2<f64> {
    Point2::new(p[0], p[1])
}

impl Scenario {
    /// The paper's scenario (the [`Default`]): a 10 × 10 region, the density
    /// exp(−((x−2)² + (y−2)²)/25), eight robots placed at random, sixteen landmarks spread in a
    /// jittered grid, 400 steps of 0.1 s.
    pub fn paper() -> Self {
        Self::default()
    }

    /// Reads a scenario from TOML text; absent fields keep the paper's values.
    ///
    /// Fails with [`Error::InvalidParameter`] naming the field: a syntax error, an unknown
    /// key or a wrong type (the TOML parser's message, with line and column), or a value out
    /// of range (see [`validate`](Self::validate)).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let s: Self = toml::from_str(text).map_err(|e| Error::InvalidParameter {
            name: "scenario file".into(),
            reason: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as TOML text.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| Error::InvalidParameter {
            name: "scenario".into(),
            reason: e.to_string(),
        })
    }

    /// The most robots a scenario may have.
    pub const MAX_ROBOTS: usize = 1_000_000;
    /// The most landmarks a scenario may have.
    pub const MAX_LANDMARKS: usize = 1_000_000;
    /// The most steps a scenario may run.
    pub const MAX_STEPS: usize = 100_000_000;
    /// The most robots × steps a scenario's history may hold (a few hundred bytes each).
    pub const MAX_ROBOT_STEPS: usize = 200_000_000;

    /// Checks every value, naming the first field that is wrong. Counts are bounded so that
    /// no file can make the simulator allocate without bound: at most
    /// [`MAX_ROBOTS`](Self::MAX_ROBOTS) robots, [`MAX_LANDMARKS`](Self::MAX_LANDMARKS)
    /// landmarks, [`MAX_STEPS`](Self::MAX_STEPS) steps and
    /// [`MAX_ROBOT_STEPS`](Self::MAX_ROBOT_STEPS) robots × steps (the history's size).
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 {
            return Err(field("steps", "must be at least 1"));
        }
        let robots = self
            .robots
            .poses
            .as_ref()
            .map_or(self.robots.count, Vec::len);
        let landmarks = self
            .landmarks
            .positions
            .as_ref()
            .map_or(self.landmarks.count, Vec::len);
        for (name, value, limit) in [
            ("robots.count", robots, Self::MAX_ROBOTS),
            ("landmarks.count", landmarks, Self::MAX_LANDMARKS),
            ("steps", self.steps, Self::MAX_STEPS),
        ] {
            if value > limit {
                return Err(field(
                    name,
                    format!("{value} is more than the limit {limit}"),
                ));
            }
        }
        if robots.saturating_mul(self.steps) > Self::MAX_ROBOT_STEPS {
            return Err(field(
                "steps",
                format!(
                    "{} robots × {} steps is more than the history limit of {} robot-steps",
                    robots,
                    self.steps,
                    Self::MAX_ROBOT_STEPS
                ),
            ));
        }
        positive("dt", self.dt)?;
        self.region()?;
        self.density()?;
        if self.robots.poses.is_none() && self.robots.count == 0 {
            return Err(field("robots.count", "must be at least 1"));
        }
        non_negative("robots.margin", self.robots.margin)?;
        non_negative("robots.body_radius", self.robots.body_radius)?;
        self.validate_groups(robots)?;
        for (k, s) in self.robots.initial_std.iter().enumerate() {
            non_negative(&format!("robots.initial_std[{k}]"), *s)?;
        }
        positive("noise.speed", self.noise.speed)?;
        positive("noise.turn_rate", self.noise.turn_rate)?;
        positive("noise.range", self.noise.range)?;
        positive("noise.bearing", self.noise.bearing)?;
        positive("sensor.max_range", self.sensor.max_range)?;
        let fov = positive("sensor.field_of_view_deg", self.sensor.field_of_view_deg)?;
        if fov > 360.0 {
            return Err(field(
                "sensor.field_of_view_deg",
                format!("must be at most 360, got {fov}"),
            ));
        }
        let p = &self.planner;
        if !(p.confidence > 0.0 && p.confidence < 1.0) {
            return Err(field(
                "planner.confidence",
                format!("must lie in (0, 1), got {}", p.confidence),
            ));
        }
        positive("planner.arc_tolerance", p.arc_tolerance)?;
        positive("planner.step_size", p.step_size)?;
        if !(0.0..1.0).contains(&p.momentum) {
            return Err(field(
                "planner.momentum",
                format!("must lie in [0, 1), got {}", p.momentum),
            ));
        }
        positive("planner.max_speed", p.max_speed)?;
        positive("planner.max_turn_rate", p.max_turn_rate)?;
        non_negative("planner.centroid_error_weight", p.centroid_error_weight)?;
        non_negative("planner.arrival_tolerance", p.arrival_tolerance)?;
        let region = self.region()?;
        for (k, q) in self.initial_poses()?.iter().enumerate() {
            if !region.contains(&Point2::new(q.x, q.y)) {
                return Err(field(
                    &format!("robots.poses[{k}]"),
                    "lies outside the region",
                ));
            }
        }
        Ok(())
    }

    /// Checks every `[[groups]]` value, and that the groups fit in a team of `team` robots.
    fn validate_groups(&self, team: usize) -> Result<()> {
        let mut total = 0usize;
        for (k, g) in self.groups.iter().enumerate() {
            let at = |f: &str| format!("groups[{k}].{f}");
            if g.count == 0 {
                return Err(field(&at("count"), "must be at least 1"));
            }
            total = total.saturating_add(g.count);
            if let Some(n) = &g.noise {
                for (name, v) in [
                    ("noise.speed", n.speed),
                    ("noise.turn_rate", n.turn_rate),
                    ("noise.range", n.range),
                    ("noise.bearing", n.bearing),
                ] {
                    if let Some(v) = v {
                        positive(&at(name), v)?;
                    }
                }
            }
            if let Some(GroupSensorSpec::Own {
                max_range,
                field_of_view_deg,
            }) = &g.sensor
            {
                if let Some(r) = max_range {
                    positive(&at("sensor.max_range"), *r)?;
                }
                if let Some(fov) = field_of_view_deg {
                    let fov = positive(&at("sensor.field_of_view_deg"), *fov)?;
                    if fov > 360.0 {
                        return Err(field(
                            &at("sensor.field_of_view_deg"),
                            format!("must be at most 360, got {fov}"),
                        ));
                    }
                }
            }
            if let Some(v) = g.max_speed {
                positive(&at("max_speed"), v)?;
            }
            if let Some(v) = g.max_turn_rate {
                positive(&at("max_turn_rate"), v)?;
            }
            if let Some(v) = g.body_radius {
                non_negative(&at("body_radius"), v)?;
            }
        }
        if total > team {
            return Err(field(
                "groups",
                format!("the groups' counts add up to {total} robots, more than the team's {team}"),
            ));
        }
        Ok(())
    }

    /// The group robot `k` (in id order) belongs to, if any.
    fn group_of(&self, k: usize) -> Option<&GroupSpec> {
        let mut end = 0usize;
        self.groups.iter().find(|g| {
            end = end.saturating_add(g.count);
            k < end
        })
    }

    /// The models of one robot: of its group where the group says, else the scenario's.
    fn robot_model(&self, group: Option<&GroupSpec>) -> Result<RobotModel> {
        let Some(g) = group else {
            return Ok(RobotModel {
                grouped: false,
                profile: RobotProfile {
                    motion: self.motion()?,
                    sensor: Some(self.sensor()?),
                    tracker: self.tracker(),
                },
                body_radius: self.robots.body_radius,
            });
        };
        let noise = g.noise.clone().unwrap_or_default();
        let n = &self.noise;
        let std = |own: Option<f64>, shared: f64| own.unwrap_or(shared);
        let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
            std(noise.speed, n.speed).powi(2),
            std(noise.turn_rate, n.turn_rate).powi(2),
        )))?;
        let sensor = match &g.sensor {
            Some(GroupSensorSpec::None) => None,
            own => {
                let (range, fov) = match own {
                    Some(GroupSensorSpec::Own {
                        max_range,
                        field_of_view_deg,
                    }) => (*max_range, *field_of_view_deg),
                    _ => (None, None),
                };
                Some(RangeBearing::new(
                    Matrix2::from_diagonal(&Vector2::new(
                        std(noise.range, n.range).powi(2),
                        std(noise.bearing, n.bearing).powi(2),
                    )),
                    range.unwrap_or(self.sensor.max_range),
                    fov.unwrap_or(self.sensor.field_of_view_deg)
                        .to_radians()
                        .min(TAU),
                )?)
            }
        };
        Ok(RobotModel {
            grouped: true,
            profile: RobotProfile {
                motion,
                sensor,
                tracker: TrackerLimits {
                    max_speed: g.max_speed.unwrap_or(self.planner.max_speed),
                    max_turn_rate: g.max_turn_rate.unwrap_or(self.planner.max_turn_rate),
                    ..self.tracker()
                },
            },
            body_radius: g.body_radius.unwrap_or(self.robots.body_radius),
        })
    }

    /// Every robot's models, in id order.
    fn robot_models(&self) -> Result<Vec<RobotModel>> {
        (0..self.team_size())
            .map(|k| self.robot_model(self.group_of(k)))
            .collect()
    }

    /// The number of robots: the explicit poses, or `robots.count`.
    pub fn team_size(&self) -> usize {
        self.robots
            .poses
            .as_ref()
            .map_or(self.robots.count, Vec::len)
    }

    /// Each robot's planner profile (motion model, sensor or none, tracker limits), in id
    /// order: its group's where it is in one, else the scenario-wide models.
    pub fn robot_profiles(&self) -> Result<Vec<RobotProfile>> {
        Ok(self
            .robot_models()?
            .into_iter()
            .map(|m| m.profile)
            .collect())
    }

    /// Each robot's true models and body radius for the [`World`], in id order.
    pub fn robot_bodies(&self) -> Result<Vec<RobotBody>> {
        Ok(self
            .robot_models()?
            .into_iter()
            .map(|m| RobotBody {
                motion: m.profile.motion,
                sensor: m.profile.sensor,
                body_radius: m.body_radius,
            })
            .collect())
    }

    /// The region.
    pub fn region(&self) -> Result<ConvexPolygon> {
        let r = &self.region;
        let made = match &r.vertices {
            Some(v) => ConvexPolygon::new(v.iter().map(point).collect()),
            None => ConvexPolygon::rectangle(point(&r.min), point(&r.max)),
        };
        made.map_err(|e| field("region", e.to_string()))
    }

    /// The density.
    pub fn density(&self) -> Result<BoxedDensity> {
        let gaussian = |name: &str, c: &[f64; 2], sigma: f64, weight: f64| {
            Gaussian::isotropic(point(c), sigma)
                .and_then(|g| g.with_weight(weight))
                .map_err(|e| field(name, e.to_string()))
        };
        Ok(match &self.density {
            DensitySpec::Uniform { weight } => Box::new(
                Uniform::with_weight(*weight)
                    .map_err(|e| field("density.weight", e.to_string()))?,
            ),
            DensitySpec::Gaussian {
                center,
                sigma,
                weight,
            } => Box::new(gaussian("density", center, *sigma, *weight)?),
            DensitySpec::Mixture { components } => {
                let parts = components
                    .iter()
                    .enumerate()
                    .map(|(k, g)| {
                        gaussian(
                            &format!("density.components[{k}]"),
                            &g.center,
                            g.sigma,
                            g.weight,
                        )
                    })
                    .collect::<Result<Vec<_>>>()?;
                Box::new(
                    GaussianMixture::new(parts)
                        .map_err(|e| field("density.components", e.to_string()))?,
                )
            }
        })
    }

    /// A generator for one kind of layout draw, its stream separate from the world's noise
    /// and from the other kinds.
    fn layout_rng(&self, stream: u64) -> StdRng {
        StdRng::seed_from_u64(self.seed ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    /// The robots' true initial poses: given, or drawn uniformly in the region shrunk by the
    /// margin (rejection sampling in its bounding box), headings uniform. Random placement
    /// of a team with bodies also rejects a position where the robot would touch one placed
    /// before (robots cannot start inside each other); a team of point robots is placed
    /// without that check.
    pub fn initial_poses(&self) -> Result<Vec<Vector3<f64>>> {
        if let Some(p) = &self.robots.poses {
            return Ok(p.iter().map(|q| Vector3::new(q[0], q[1], q[2])).collect());
        }
        let radii: Vec<f64> = (0..self.robots.count)
            .map(|k| {
                self.group_of(k)
                    .and_then(|g| g.body_radius)
                    .unwrap_or(self.robots.body_radius)
            })
            .collect();
        // Without bodies nothing is checked, so point teams are placed as they always were.
        let bodies = radii.iter().any(|&r| r > 0.0);
        let mut placed = PlacedBodies::default();
        let region = self.region()?;
        let (lo, hi) = region.bounding_box();
        let m = self.robots.margin;
        let mut rng = self.layout_rng(1);
        let mut out = Vec::with_capacity(self.robots.count);
        let mut tries = 0usize;
        while out.len() < self.robots.count {
            tries += 1;
            if tries > 10_000 * self.robots.count.max(1) {
                return Err(field(
                    "robots.margin",
                    "leaves no room to place the robots (with their body radii)",
                ));
            }
            let q = Point2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
            let r = radii[out.len()];
            // For a point of a convex polygon, the distance to the boundary is the smallest
            // distance to an edge line.
            if region.signed_distance_inside(&q) >= m && !(bodies && placed.touches(&q, r)) {
                if bodies {
                    placed.insert(&q, r);
                }
                out.push(Vector3::new(
                    q.x,
                    q.y,
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                ));
            }
        }
        Ok(out)
    }

    /// The landmarks: given, or a √n × √n grid over the region's bounding box, each jittered
    /// by up to a quarter cell, keeping those inside the region.
    pub fn landmark_positions(&self) -> Result<Vec<Point2<f64>>> {
        if let Some(p) = &self.landmarks.positions {
            return Ok(p.iter().map(point).collect());
        }
        let n = self.landmarks.count;
        if n == 0 {
            return Ok(Vec::new());
        }
        let region = self.region()?;
        let (lo, hi) = region.bounding_box();
        let cols = (n as f64).sqrt().ceil() as usize;
        let rows = n.div_ceil(cols);
        let (w, h) = ((hi.x - lo.x) / cols as f64, (hi.y - lo.y) / rows as f64);
        let mut rng = self.layout_rng(2);
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let (i, j) = (k % cols, k / cols);
            let q = Point2::new(
                lo.x + (i as f64 + 0.5 + rng.random_range(-0.25..0.25)) * w,
                lo.y + (j as f64 + 0.5 + rng.random_range(-0.25..0.25)) * h,
            );
            if region.contains(&q) {
                out.push(q);
            }
        }
        Ok(out)
    }

    /// The motion model, with the scenario's control noise.
    pub fn motion(&self) -> Result<Unicycle> {
        Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
            self.noise.speed.powi(2),
            self.noise.turn_rate.powi(2),
        )))
    }

    /// The sensor model.
    pub fn sensor(&self) -> Result<RangeBearing> {
        RangeBearing::new(
            Matrix2::from_diagonal(&Vector2::new(
                self.noise.range.powi(2),
                self.noise.bearing.powi(2),
            )),
            self.sensor.max_range,
            self.sensor.field_of_view_deg.to_radians().min(TAU),
        )
    }

    fn slam_options(&self) -> SlamOptions {
        if self.landmarks.known_ids {
            SlamOptions::default()
        } else {
            SlamOptions::nearest_neighbour()
        }
    }

    fn tracker(&self) -> TrackerLimits {
        TrackerLimits {
            max_speed: self.planner.max_speed,
            max_turn_rate: self.planner.max_turn_rate,
            ..TrackerLimits::default()
        }
    }

    /// The world, with its robots placed.
    pub fn world(&self) -> Result<World> {
        let mut world = World::new(
            self.region()?,
            self.landmark_positions()?,
            self.motion()?,
            self.sensor()?,
            self.seed,
        )?
        .with_landmark_ids(self.landmarks.known_ids);
        let bodies = self.robot_bodies()?;
        for ((id, pose), body) in self.initial_poses()?.into_iter().enumerate().zip(bodies) {
            world.add_robot_with_body(id as u32, pose, body)?;
        }
        Ok(world)
    }

    /// Adds the team to a planner: each robot's initial estimate is its true pose plus a draw
    /// from the initial belief, with that belief's covariance. A robot in a group is added
    /// with its group's profile ([`Planner::add_robot_with_profile`]), the others with
    /// [`Planner::add_robot`] (the planner's own models, which are the scenario's).
    pub fn add_team<P: Planner + ?Sized>(&self, planner: &mut P) -> Result<()> {
        let models = self.robot_models()?;
        for ((id, pose, cov), model) in self.initial_beliefs()?.into_iter().zip(models) {
            if model.grouped {
                planner.add_robot_with_profile(id, pose, cov, &model.profile)?;
            } else {
                planner.add_robot(id, pose, cov)?;
            }
        }
        Ok(())
    }

    /// Each robot's initial belief (id, pose mean, covariance): its true pose plus a draw from the initial belief, with
    /// that belief's covariance (what [`add_team`](Self::add_team) adds).
    fn initial_beliefs(&self) -> Result<Vec<Belief>> {
        let s = self.robots.initial_std;
        let cov = Matrix3::from_diagonal(&Vector3::new(s[0] * s[0], s[1] * s[1], s[2] * s[2]));
        let mut rng = self.layout_rng(3);
        let mut out = Vec::new();
        for (id, truth) in self.initial_poses()?.into_iter().enumerate() {
            let noise = Vector3::new(
                s[0] * standard_normal(&mut rng),
                s[1] * standard_normal(&mut rng),
                s[2] * standard_normal(&mut rng),
            );
            out.push((id as u32, truth + noise, cov));
        }
        Ok(out)
    }

    /// One on-board [`Agent`] per robot, with the settings and initial beliefs of
    /// [`guaranteed_planner`](Self::guaranteed_planner): the team as separate robots.
    pub fn agents(&self, options: AgentOptions) -> Result<Vec<Agent<BoxedDensity>>> {
        let options = AgentOptions {
            coverage: self.guaranteed_options(),
            ..options
        };
        self.initial_beliefs()?
            .into_iter()
            .zip(self.robot_models()?)
            .map(|((id, pose, cov), model)| {
                let RobotProfile {
                    motion,
                    sensor,
                    tracker,
                } = model.profile;
                // A robot without a sensor gets no observations from the world.
                let sensor = sensor.map_or_else(|| self.sensor(), Ok)?;
                let slam = EkfSlam::new(pose, cov, motion, sensor, options.coverage.slam)?;
                let mut own = options.clone();
                own.coverage.tracker = tracker;
                own.coverage.body_radius = model.body_radius;
                Agent::new(
                    id,
                    self.region()?,
                    self.density()?,
                    Localization::Slam(Box::new(slam)),
                    own,
                )
            })
            .collect()
    }

    /// What every planner is built from: region, density, motion and sensor models.
    fn planner_parts(&self) -> Result<(ConvexPolygon, BoxedDensity, Unicycle, RangeBearing)> {
        Ok((
            self.region()?,
            self.density()?,
            self.motion()?,
            self.sensor()?,
        ))
    }

    /// The paper's planner with this scenario's settings, team added.
    pub fn guaranteed_planner(&self) -> Result<GuaranteedCoverage<BoxedDensity>> {
        let options = self.guaranteed_options();
        let (region, density, motion, sensor) = self.planner_parts()?;
        let mut planner = GuaranteedCoverage::new(region, density, motion, sensor, options)?;
        self.add_team(&mut planner)?;
        for (id, body) in self.robot_bodies()?.iter().enumerate() {
            planner.set_body_radius(id as u32, body.body_radius)?;
        }
        Ok(planner)
    }

    /// The paper's planner's settings in this scenario.
    fn guaranteed_options(&self) -> GuaranteedCoverageOptions {
        let p = &self.planner;
        GuaranteedCoverageOptions {
            confidence: p.confidence,
            arc_tolerance: p.arc_tolerance,
            gains: MomentumGains {
                step_size: p.step_size,
                momentum: p.momentum,
                nesterov: p.nesterov,
                ..MomentumGains::default()
            },
            tracker: self.tracker(),
            arrival_tolerance: p.arrival_tolerance,
            use_landmarks: p.use_landmarks,
            centroid_error_weight: p.centroid_error_weight,
            slam: self.slam_options(),
            law: p.law,
            ..GuaranteedCoverageOptions::default()
        }
    }

    /// The Lloyd baseline with this scenario's settings (gain = `planner.step_size`), team
    /// added.
    pub fn lloyd_planner(&self) -> Result<Lloyd<BoxedDensity>> {
        let options = LloydOptions {
            gain: self.planner.step_size,
            tracker: self.tracker(),
            arrival_tolerance: self.planner.arrival_tolerance,
            use_landmarks: self.planner.use_landmarks,
            slam: self.slam_options(),
            ..LloydOptions::default()
        };
        let (region, density, motion, sensor) = self.planner_parts()?;
        let mut planner = Lloyd::new(region, density, motion, sensor, options)?;
        self.add_team(&mut planner)?;
        Ok(planner)
    }

    /// Runs any planner (whose team was added by [`add_team`](Self::add_team)) in a fresh
    /// world of this scenario.
    pub fn run_with<P: Planner + ?Sized>(&self, planner: &mut P) -> Result<History> {
        let mut world = self.world()?;
        run(&mut world, planner, &self.density()?, self.steps, self.dt)
    }

    /// Runs any planner (team added) in a fresh world of this scenario fed the true poses:
    /// the oracle of [`run_on_truth`].
    pub fn run_on_truth_with<P: Planner + ?Sized>(&self, planner: &mut P) -> Result<History> {
        let mut world = self.world()?;
        run_on_truth(&mut world, planner, &self.density()?, self.steps, self.dt)
    }

    /// Runs the Lloyd baseline on the true positions ([`run_on_truth`]): Lloyd with perfect
    /// localisation, the reference for what localisation error costs.
    pub fn run_lloyd_on_truth(&self) -> Result<History> {
        self.run_on_truth_with(&mut self.lloyd_planner()?)
    }

    /// Runs the paper's method.
    pub fn run_guaranteed(&self) -> Result<History> {
        self.run_with(&mut self.guaranteed_planner()?)
    }

    /// Runs [`guaranteed_planner`](Self::guaranteed_planner) with the
    /// [`CoverageLaw::SafePower`] law, whatever `planner.law` says: the power-cell target with
    /// each step kept inside the robot's gV cell shrunk by its disk and body radii.
    pub fn run_safe_power(&self) -> Result<History> {
        let mut s = self.clone();
        s.planner.law = CoverageLaw::SafePower;
        s.run_guaranteed()
    }

    /// Runs the Lloyd baseline.
    pub fn run_lloyd(&self) -> Result<History> {
        self.run_with(&mut self.lloyd_planner()?)
    }
}

/// One robot's resolved models.
struct RobotModel {
    /// Whether the robot is in a `[[groups]]` entry.
    grouped: bool,
    profile: RobotProfile,
    body_radius: f64,
}

fn standard_normal(rng: &mut StdRng) -> f64 {
    rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_bounded_before_anything_is_allocated() {
        for text in [
            "[robots]\ncount = 100000000000\n",
            "[landmarks]\ncount = 100000000000\n",
            "steps = 100000000000\n",
            "steps = 1000000\n[robots]\ncount = 1000\n",
        ] {
            let e = Scenario::from_toml_str(text).unwrap_err().to_string();
            assert!(e.contains("limit"), "{text:?}: {e}");
        }
        // At the limits' scale the checks pass (nothing is built).
        let mut s = Scenario::paper();
        s.robots.count = 100_000;
        s.steps = 2_000;
        assert!(s.robots.count * s.steps <= Scenario::MAX_ROBOT_STEPS);
    }
}

//! One run of the team as separate agents, the one-process planner on the same seed, what
//! is measured, and `summary.json`.

use std::path::Path;
use std::time::{Duration, Instant};

use coverage_control::estimation::uncertainty_radius;
use coverage_control::geometry::{Cell, ConvexPolygon};
use coverage_control::planner::{
    AgentOptions, AgentOutput, DiskMessage, Localization, LocalizationInput, Planner, RobotId,
    RobotReport,
};
use coverage_control::sim::{History, Scenario, StepRecord, TrueVoronoi};
use indicatif::ProgressBar;
use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::AnyResult;
use super::impair::Impairment;
use super::network::{Faults, MessageStats, Network};

/// Relative band of the settling step, as in the `paper` example.
pub const SETTLING_BAND: f64 = 0.01;
/// Tolerance of the gVᵢ ⊆ Vᵢ check: a vertex may lie this far outside Vᵢ.
pub const CONTAINMENT_TOLERANCE: f64 = 1e-9;

/// Which links carry the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TransportKind {
    /// `transport::MemoryBus` endpoints.
    Memory,
    /// One `transport::zenoh::ZenohTransport` session per robot on 127.0.0.1 (feature
    /// `zenoh`).
    Zenoh,
}

/// How a run is set up, besides the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamOptions {
    /// The links.
    pub transport: TransportKind,
    /// Where delay and loss are applied.
    pub faults: Faults,
    /// Message delay, seconds of simulated time.
    pub delay: f64,
    /// Probability that a copy is lost.
    pub loss: f64,
    /// Communication range ρ (region units): copies between robots whose disk centres are
    /// farther apart are not delivered, and the agents certify their cells for it.
    pub range: Option<f64>,
    /// The agents' bound on an unheard robot's radius (with `range`).
    pub unheard_radius: f64,
    /// An experiment, off by default: forget a neighbour whose newest message is older than
    /// this many seconds (passed to `plan` as departed). It breaks the library's rule that a
    /// silent neighbour is only grown; the uncertified-steer count says what that costs.
    pub forget_after: Option<f64>,
    /// How long the per-period barrier waits for the link at most.
    pub barrier_timeout: Duration,
    /// How long the join handshake may take.
    pub join_timeout: Duration,
}

impl Default for TeamOptions {
    fn default() -> Self {
        Self {
            transport: TransportKind::Memory,
            faults: Faults::Receiver,
            delay: 0.0,
            loss: 0.0,
            range: None,
            unheard_radius: 0.5,
            forget_after: None,
            barrier_timeout: Duration::from_secs(2),
            join_timeout: Duration::from_secs(10),
        }
    }
}

/// What is counted over robot-steps, for the agents and for the one-process planner.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Checks {
    /// Robot-steps.
    pub robot_steps: u64,
    /// Robot-steps at which every vertex of the cell steered by lay in the robot's true
    /// Voronoi cell (true positions, `geometry::voronoi_cells`) within 1e-9.
    pub gv_in_v: u64,
    /// Robot-steps at which the cell was limited by certification (`certified` false).
    pub limited_cells: u64,
    /// Robot-steps at which a robot the agent had never heard could have cut the cell it
    /// steered by: (|cⱼ − cᵢ| − rᵢ − rⱼ)/2 below the cell's extent from cᵢ, with this period's
    /// disks. 0 means no robot steered on a cell it could not certify.
    pub uncertified_steers: u64,
    /// Neighbour entries (robot-step, neighbour) and the sum and maximum of their ages, s.
    pub neighbour_entries: u64,
    /// Sum of neighbour ages, s.
    pub neighbour_age_sum: f64,
    /// Largest neighbour age, s.
    pub neighbour_age_max: f64,
    /// Robot-steps at which a robot the agent had never heard broadcast a radius above the
    /// agents' `unheard_radius` bound (the range's certification assumes it does not).
    pub unheard_radius_exceeded: u64,
    /// Messages the agents ignored as stale or invalid.
    pub stale_or_invalid: u64,
    /// Largest disk radius broadcast.
    pub max_radius: f64,
}

impl Checks {
    /// Fraction of robot-steps with gVᵢ ⊆ Vᵢ.
    pub fn gv_in_v_rate(&self) -> f64 {
        ratio(self.gv_in_v, self.robot_steps)
    }

    /// Mean neighbour age, s.
    pub fn mean_age(&self) -> f64 {
        if self.neighbour_entries == 0 {
            0.0
        } else {
            self.neighbour_age_sum / self.neighbour_entries as f64
        }
    }
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 {
        f64::NAN
    } else {
        a as f64 / b as f64
    }
}

/// A finished run: the simulator's record and the counts.
#[derive(Debug, Clone)]
pub struct Run {
    /// Per step: truth, beliefs, costs (as `sim::run` records them).
    pub history: History,
    /// The counts.
    pub checks: Checks,
    /// The messages (agents only).
    pub messages: Option<MessageStats>,
    /// Wall time, s.
    pub seconds: f64,
}

/// Whether `p` lies in the convex counter-clockwise polygon `cell` within `tol`.
pub fn inside_convex(cell: &Cell, p: &Point2<f64>, tol: f64) -> bool {
    let v = cell.vertices();
    let n = v.len();
    if n < 3 {
        return false;
    }
    (0..n).all(|k| {
        let (a, b) = (v[k], v[(k + 1) % n]);
        let e = b - a;
        let len = e.norm();
        len == 0.0 || (e.x * (p.y - a.y) - e.y * (p.x - a.x)) / len >= -tol
    })
}

/// Whether every vertex of `cell` lies in the convex `truth` within the tolerance (an empty
/// cell always does).
pub fn contained(cell: &Cell, truth: &Cell) -> bool {
    cell.vertices()
        .iter()
        .all(|v| inside_convex(truth, v, CONTAINMENT_TOLERANCE))
}

fn extent(cell: &Cell, centre: &Point2<f64>) -> f64 {
    cell.vertices()
        .iter()
        .map(|v| (v - centre).norm())
        .fold(0.0, f64::max)
}

/// The one-process planner (`GuaranteedCoverage`) on the scenario, with the same checks.
pub fn one_process(scenario: &Scenario) -> AnyResult<Run> {
    let start = Instant::now();
    let mut planner = scenario.guaranteed_planner()?;
    let mut world = scenario.world()?;
    let density = scenario.density()?;
    let mut odometry = vec![Vector2::zeros(); world.robot_ids().len()];
    let mut truth = TrueVoronoi::new();
    let mut checks = Checks::default();
    let mut history = History {
        planner: planner.name().to_owned(),
        dt: scenario.dt,
        steps: Vec::with_capacity(scenario.steps),
        final_reports: Vec::new(),
    };
    for _ in 0..scenario.steps {
        let out = planner.step(&world.sensed_input(scenario.dt, &odometry)?)?;
        let true_cost = truth.measure(&world, density.as_ref())?;
        for (r, v) in out.reports.iter().zip(truth.cells()) {
            checks.robot_steps += 1;
            checks.gv_in_v += u64::from(contained(&r.cell, v));
            checks.max_radius = checks.max_radius.max(r.disk.radius());
        }
        history.steps.push(StepRecord::new(
            &world,
            &out.reports,
            true_cost,
            out.expected_cost,
        )?);
        odometry = world.advance(&out.commands, scenario.dt)?;
        history.final_reports = out.reports;
    }
    Ok(Run {
        history,
        checks,
        messages: None,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Robot `id`'s announcement before the first period: its initial disk, built as
/// `Agent::localize` builds its messages, with sequence 0 and stamp `now`.
fn hello(
    id: RobotId,
    localization: &Localization,
    region: &ConvexPolygon,
    confidence: f64,
    max_speed: f64,
    now: f64,
) -> AnyResult<DiskMessage> {
    let Localization::Slam(slam) = localization else {
        return Err("the scenario's agents localise with EKF-SLAM".into());
    };
    let (pose, cov) = (slam.pose(), slam.pose_covariance());
    let position_covariance = cov.fixed_view::<2, 2>(0, 0).into_owned();
    let estimate = Point2::new(pose.x, pose.y);
    let center = if region.contains(&estimate) {
        estimate
    } else {
        region.project(&estimate)?
    };
    Ok(DiskMessage {
        robot: id,
        sequence: 0,
        stamp: now,
        center,
        radius: uncertainty_radius(&position_covariance, confidence)?,
        confidence,
        position_covariance,
        max_speed,
    })
}

/// The links for a run.
fn network(scenario: &Scenario, ids: &[RobotId], options: &TeamOptions) -> AnyResult<Network> {
    let impairment = Impairment {
        delay: options.delay,
        loss: options.loss,
        // Its own stream, apart from the world's noise.
        seed: scenario.seed ^ 0x7ea7_5eed,
    };
    match options.transport {
        TransportKind::Memory => Network::memory(ids, options.faults, impairment, options.range),
        TransportKind::Zenoh => {
            if options.faults == Faults::Bus {
                return Err("--faults bus is for the memory transport only".into());
            }
            zenoh_network(scenario, ids, impairment, options)
        }
    }
}

#[cfg(feature = "zenoh")]
fn zenoh_network(
    scenario: &Scenario,
    ids: &[RobotId],
    impairment: Impairment,
    options: &TeamOptions,
) -> AnyResult<Network> {
    let team = format!("team-example-{}-{}", std::process::id(), scenario.seed);
    let links = super::zenoh_links::open_team(&team, ids)?;
    Ok(Network::new(
        ids,
        links,
        Faults::Receiver,
        impairment,
        options.range,
        options.barrier_timeout,
    ))
}

#[cfg(not(feature = "zenoh"))]
fn zenoh_network(
    _scenario: &Scenario,
    _ids: &[RobotId],
    _impairment: Impairment,
    _options: &TeamOptions,
) -> AnyResult<Network> {
    Err(
        "this build has no Zenoh transport: rebuild with `--features zenoh` \
         (cargo run --release --features zenoh,serde --example team -- --transport zenoh)"
            .into(),
    )
}

/// The scenario as separate agents over the chosen links (see the example's docs).
pub fn distributed(scenario: &Scenario, options: &TeamOptions) -> AnyResult<Run> {
    if !(options.delay.is_finite() && options.delay >= 0.0) {
        return Err(format!("delay {} is not a finite number ≥ 0", options.delay).into());
    }
    if !(0.0..=1.0).contains(&options.loss) {
        return Err(format!("loss {} is not a probability", options.loss).into());
    }
    let start = Instant::now();
    let agent_options = AgentOptions {
        communication_range: options.range,
        unheard_radius: options.unheard_radius,
        ..AgentOptions::default()
    };
    let mut agents = scenario.agents(agent_options)?;
    let mut world = scenario.world()?;
    let density = scenario.density()?;
    let region = scenario.region()?;
    let ids: Vec<RobotId> = agents.iter().map(|a| a.id()).collect();
    if ids != world.robot_ids() {
        return Err("the agents' ids differ from the world's".into());
    }
    let n = ids.len();
    let dt = scenario.dt;
    let mut net = network(scenario, &ids, options)?;
    let hellos = agents
        .iter()
        .map(|a| {
            hello(
                a.id(),
                a.localization(),
                &region,
                scenario.planner.confidence,
                a.max_speed(),
                0.0,
            )
        })
        .collect::<AnyResult<Vec<_>>>()?;
    let mut joined = net.join(&hellos, options.join_timeout)?;

    let mut odometry = vec![Vector2::zeros(); n];
    let mut truth = TrueVoronoi::new();
    let mut checks = Checks::default();
    let mut history = History {
        planner: "agents".into(),
        dt,
        steps: Vec::with_capacity(scenario.steps),
        final_reports: Vec::new(),
    };
    let mut inboxes: Vec<Vec<DiskMessage>> = vec![Vec::new(); n];
    let mut departed: Vec<Vec<RobotId>> = vec![Vec::new(); n];
    let mut now = 0.0;
    for k in 0..scenario.steps {
        now = k as f64 * dt;
        net.begin(now)?;
        let observations = world.sense();
        // 1. Every agent localises and publishes.
        let mut fresh = Vec::with_capacity(n);
        for (i, agent) in agents.iter_mut().enumerate() {
            let m = agent.localize(
                now,
                dt,
                LocalizationInput::Odometry {
                    odometry: odometry[i],
                    observations: &observations[i],
                },
            )?;
            net.publish(i, &m)?;
            fresh.push(m);
        }
        // 2. Every agent receives: the join announcements first, then this period's due copies.
        for (i, inbox) in inboxes.iter_mut().enumerate() {
            inbox.clear();
            departed[i].clear();
            if k == 0 {
                inbox.append(&mut joined[i]);
            }
        }
        net.gather(now, fresh[0].sequence, &mut inboxes, &mut departed)?;
        if let Some(limit) = options.forget_after {
            for ((agent, inbox), gone) in agents.iter().zip(&inboxes).zip(departed.iter_mut()) {
                for m in agent.neighbours() {
                    if now - m.stamp > limit && !inbox.iter().any(|x| x.robot == m.robot) {
                        gone.push(m.robot);
                    }
                }
            }
        }
        // 3. Every agent plans with what was delivered.
        let outs = agents
            .iter_mut()
            .zip(inboxes.iter().zip(&departed))
            .map(|(a, (inbox, gone))| a.plan(inbox, gone))
            .collect::<coverage_control::Result<Vec<AgentOutput>>>()?;
        // 4. The truth of this step, before the world moves.
        let true_cost = truth.measure(&world, density.as_ref())?;
        for (i, (out, v)) in outs.iter().zip(truth.cells()).enumerate() {
            let rep = &out.report;
            checks.robot_steps += 1;
            checks.gv_in_v += u64::from(contained(&rep.robot.cell, v));
            checks.limited_cells += u64::from(!rep.certified);
            checks.stale_or_invalid += (rep.stale_messages + rep.invalid_messages) as u64;
            checks.max_radius = checks.max_radius.max(fresh[i].radius);
            for nb in &rep.neighbours {
                checks.neighbour_entries += 1;
                checks.neighbour_age_sum += nb.age;
                checks.neighbour_age_max = checks.neighbour_age_max.max(nb.age);
            }
            // Could a robot this agent has never heard cut the cell it steers by?
            let own = &fresh[i];
            let reach = extent(&rep.robot.cell, &own.center);
            let known = |id: RobotId| rep.neighbours.iter().any(|nb| nb.id == id);
            let unsafe_steer = fresh.iter().any(|m| {
                m.robot != own.robot
                    && !known(m.robot)
                    && 0.5 * ((m.center - own.center).norm() - own.radius - m.radius)
                        < reach - CONTAINMENT_TOLERANCE
            });
            checks.uncertified_steers += u64::from(unsafe_steer);
            checks.unheard_radius_exceeded += u64::from(
                options.range.is_some()
                    && fresh.iter().any(|m| {
                        m.robot != own.robot && !known(m.robot) && m.radius > options.unheard_radius
                    }),
            );
        }
        let reports: Vec<&RobotReport> = outs.iter().map(|o| &o.report.robot).collect();
        let expected_cost = reports.iter().map(|r| r.expected_cost).sum();
        history
            .steps
            .push(StepRecord::new(&world, &reports, true_cost, expected_cost)?);
        // 5. The world moves.
        let commands: Vec<_> = outs.iter().map(|o| o.command).collect();
        odometry = world.advance(&commands, dt)?;
        history.final_reports = outs.into_iter().map(|o| o.report.robot).collect();
    }
    let messages = net.finish(now)?;
    Ok(Run {
        history,
        checks,
        messages: Some(messages),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// One method's figures in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MethodSummary {
    /// True coverage cost at the last step.
    pub final_cost: f64,
    /// First step from which the true cost stays within 1 % of its final value.
    pub settling_step: Option<usize>,
    /// Fraction of robot-steps whose true position lay in the robot's disk.
    pub disk_hit_rate: f64,
    /// Fraction of robot-steps at which the cell steered by lay inside the true Voronoi cell.
    pub gv_in_v_rate: f64,
    /// The counts behind the rates.
    pub checks: Checks,
    /// Mean neighbour age, s (agents only; 0 for the one-process planner).
    pub neighbour_age_mean: f64,
    /// Largest neighbour age, s.
    pub neighbour_age_max: f64,
    /// True coverage cost per step.
    pub true_cost: Vec<f64>,
    /// Wall time, s.
    pub seconds: f64,
}

impl MethodSummary {
    fn new(run: &Run) -> Self {
        let h = &run.history;
        Self {
            final_cost: h.final_cost(),
            settling_step: h.settling_step(SETTLING_BAND),
            disk_hit_rate: h.disk_hit_rate(),
            gv_in_v_rate: run.checks.gv_in_v_rate(),
            checks: run.checks.clone(),
            neighbour_age_mean: run.checks.mean_age(),
            neighbour_age_max: run.checks.neighbour_age_max,
            true_cost: h.true_costs(),
            seconds: run.seconds,
        }
    }
}

/// One seed in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SeedSummary {
    /// The scenario's seed.
    pub seed: u64,
    /// The agents over the links.
    pub agents: MethodSummary,
    /// Their messages.
    pub messages: MessageStats,
    /// `GuaranteedCoverage` in one process, same seed.
    pub one_process: MethodSummary,
    /// (agents − one process) / one process, final true cost.
    pub relative_difference: f64,
    /// Largest |difference| of the true cost at any step.
    pub max_step_cost_difference: f64,
}

impl SeedSummary {
    /// Compares the agents' run with the one-process run of the same seed.
    pub fn new(seed: u64, agents: &Run, one: &Run) -> Self {
        let (a, o) = (MethodSummary::new(agents), MethodSummary::new(one));
        let max_step_cost_difference = a
            .true_cost
            .iter()
            .zip(&o.true_cost)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        Self {
            seed,
            relative_difference: (a.final_cost - o.final_cost) / o.final_cost,
            max_step_cost_difference,
            messages: agents.messages.clone().unwrap_or_default(),
            agents: a,
            one_process: o,
        }
    }
}

/// The whole `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// Team size.
    pub robots: usize,
    /// Steps per run.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// The disks' confidence.
    pub confidence: f64,
    /// `memory` or `zenoh`.
    pub transport: TransportKind,
    /// Where delay and loss were applied.
    pub faults: Faults,
    /// Message delay, s.
    pub delay: f64,
    /// Loss probability.
    pub loss: f64,
    /// Communication range, if any.
    pub range: Option<f64>,
    /// The agents' bound on an unheard robot's radius.
    pub unheard_radius: f64,
    /// The forgetting experiment's limit, s, if on.
    pub forget_after: Option<f64>,
    /// One entry per seed.
    pub runs: Vec<SeedSummary>,
    /// Over all seeds: gVᵢ ⊆ Vᵢ pooled over robot-steps, agents.
    pub gv_in_v_rate: f64,
    /// The same for the one-process planner.
    pub one_process_gv_in_v_rate: f64,
    /// Mean final true cost, agents.
    pub mean_final_cost: f64,
    /// Mean final true cost, one process.
    pub mean_one_process_final_cost: f64,
    /// Largest |relative difference| of the final cost over the seeds.
    pub max_abs_relative_difference: f64,
}

impl Summary {
    /// The summary of `runs` (one per seed) of `scenario` under `options`.
    pub fn new(scenario: &Scenario, options: &TeamOptions, runs: Vec<SeedSummary>) -> Self {
        let pooled = |f: fn(&SeedSummary) -> &Checks| {
            let (hits, n) = runs
                .iter()
                .map(f)
                .fold((0, 0), |(h, n), c| (h + c.gv_in_v, n + c.robot_steps));
            ratio(hits, n)
        };
        let mean =
            |f: fn(&SeedSummary) -> f64| runs.iter().map(f).sum::<f64>() / runs.len().max(1) as f64;
        Self {
            scenario: scenario.name.clone(),
            robots: runs.first().map_or(0, |r| {
                (r.agents.checks.robot_steps as usize) / scenario.steps.max(1)
            }),
            steps: scenario.steps,
            dt: scenario.dt,
            confidence: scenario.planner.confidence,
            transport: options.transport,
            faults: options.faults,
            delay: options.delay,
            loss: options.loss,
            range: options.range,
            unheard_radius: options.unheard_radius,
            forget_after: options.forget_after,
            gv_in_v_rate: pooled(|r| &r.agents.checks),
            one_process_gv_in_v_rate: pooled(|r| &r.one_process.checks),
            mean_final_cost: mean(|r| r.agents.final_cost),
            mean_one_process_final_cost: mean(|r| r.one_process.final_cost),
            max_abs_relative_difference: runs
                .iter()
                .map(|r| r.relative_difference.abs())
                .fold(0.0, f64::max),
            runs,
        }
    }

    /// Writes `summary.json` into `dir`.
    pub fn write(&self, dir: &Path) -> AnyResult<std::path::PathBuf> {
        std::fs::create_dir_all(dir)?;
        let path = dir.join("summary.json");
        let file = std::fs::File::create(&path)?;
        serde_json::to_writer_pretty(std::io::BufWriter::new(file), self)?;
        Ok(path)
    }

    /// The table the example prints: one row per seed, then the pooled figures.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:>5} {:>11} {:>11} {:>10} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>9}\n",
            "seed",
            "final cost",
            "1-process",
            "rel. diff",
            "settles",
            "disk hit",
            "gV ⊆ V",
            "limited",
            "uncert.",
            "age mean",
            "age max"
        );
        for r in &self.runs {
            let settle = r
                .agents
                .settling_step
                .map_or_else(|| "never".to_owned(), |k| k.to_string());
            out += &format!(
                "{:>5} {:>11.4} {:>11.4} {:>10.2e} {:>8} {:>8.4} {:>8.4} {:>7} {:>7} {:>8.3}s {:>8.3}s\n",
                r.seed,
                r.agents.final_cost,
                r.one_process.final_cost,
                r.relative_difference,
                settle,
                r.agents.disk_hit_rate,
                r.agents.gv_in_v_rate,
                r.agents.checks.limited_cells,
                r.agents.checks.uncertified_steers,
                r.agents.neighbour_age_mean,
                r.agents.neighbour_age_max
            );
        }
        out += &format!(
            "pooled gV ⊆ V: agents {:.4}, one process {:.4}; mean final cost {:.4} against {:.4} \
             (largest |rel. diff| {:.2e})\n",
            self.gv_in_v_rate,
            self.one_process_gv_in_v_rate,
            self.mean_final_cost,
            self.mean_one_process_final_cost,
            self.max_abs_relative_difference
        );
        for r in &self.runs {
            let m = &r.messages;
            out += &format!(
                "seed {}: messages {} published, {} copies: {} delivered, {} lost, {} out of \
                 range, {} in flight at the end, {} never arrived; barrier wait mean {:.2} ms, \
                 max {:.2} ms, {} timeouts; join {:.0} ms\n",
                r.seed,
                m.published,
                m.copies,
                m.delivered,
                m.lost,
                m.out_of_range,
                m.in_flight_at_end,
                m.never_arrived,
                1e3 * m.barrier_wait_mean,
                1e3 * m.barrier_wait_max,
                m.barrier_timeouts,
                1e3 * m.join_seconds
            );
        }
        out
    }
}

/// Runs `seeds` seeds from `scenario.seed` on, each as agents and in one process;
/// `progress` counts the seeds done.
pub fn run_seeds(
    scenario: &Scenario,
    options: &TeamOptions,
    seeds: u64,
    progress: &ProgressBar,
) -> AnyResult<Summary> {
    let mut runs = Vec::new();
    for seed in scenario.seed..scenario.seed + seeds.max(1) {
        let s = Scenario {
            seed,
            ..scenario.clone()
        };
        let agents = distributed(&s, options)?;
        let one = one_process(&s)?;
        runs.push(SeedSummary::new(seed, &agents, &one));
        progress.inc(1);
    }
    Ok(Summary::new(scenario, options, runs))
}

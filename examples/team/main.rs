//! The paper's scenario run as a team of separate robots: each robot has its own
//! `planner::Agent` (from `sim::Scenario::agents`) and its own transport endpoint, and knows
//! only its own odometry and observations and the `DiskMessage`s that reach it.
//!
//! ```text
//! cargo run --release --example team -- [--transport memory|zenoh] [--delay S] [--loss P]
//!     [--seed N] [--seeds K] [--steps N] [--scenario FILE] [--range M] [--out DIR] [--check]
//! cargo run --release --features zenoh,serde --example team -- --transport zenoh
//! cargo run --release --features zenoh,serde --example team -- --measure-transport
//! ```
//!
//! Links: `transport::MemoryBus` endpoints (always built), or with the `zenoh` feature one
//! `transport::zenoh::ZenohTransport` session per robot on 127.0.0.1 with explicit endpoints:
//! each session listens on its own port (picked by binding port 0) and connects to every
//! session opened before it; no multicast scouting. Without the feature `--transport zenoh`
//! fails with a message saying how to build it.
//!
//! Why one process with one session per robot: the world and its ground truth (true poses,
//! true Voronoi cells, true cost) stay in one place, and the schedule is deterministic, so a
//! run can be compared with the one-process planner seed for seed. Each robot still has its
//! own session, its own links and its own agent, and its loop below is the code a per-robot
//! process would run; only the ground truth and the clock are shared.
//!
//! Before the first period the robots join: each announces its initial disk (sequence 0)
//! until every robot has heard every other (over Zenoh this also waits for the links and
//! subscriptions to come up). Then per control period, at simulated time t = k·dt:
//! 1. every agent `localize`s with its robot's odometry and observations from the
//!    `sim::World` and publishes its message;
//! 2. every agent receives. The example waits (polling, at most `--barrier-timeout`, 2 s)
//!    until each robot's link has brought this period's sequence from every peer, so that the
//!    network's timing cannot change the result; then the impairment is applied at the
//!    receiver in simulated time: a copy is held until t ≥ stamp + delay and lost with
//!    probability `--loss`, by a draw seeded per receiver and keyed by sender and sequence
//!    (so arrival order does not matter). With `--range ρ` copies between robots whose disk
//!    centres are farther apart than ρ are not delivered and the agents certify their cells
//!    for ρ. `--faults bus` instead lets `MemoryBus` apply its own delay and loss (memory only;
//!    the announcements are then handed over directly);
//! 3. every agent `plan`s with what was delivered (and departures), and the world advances
//!    with the commands.
//!
//! With delay 0 and loss 0 this reproduces the one-process `GuaranteedCoverage` bit for bit.
//! The example runs that planner on the same seed too, and writes `summary.json` (into
//! `--out`, default `target/team`): per seed the agents' and the one-process planner's true
//! cost per step, final cost, settling step, disk hit rate, the rate over robot-steps at which
//! the cell steered by lay inside the true Voronoi cell (gVᵢ ⊆ Vᵢ, every vertex within 1e-9),
//! cells limited by certification, steers on a cell a robot never heard could have cut,
//! messages published / delivered / lost, neighbour ages, and the relative difference of the
//! final cost. `--measure-transport` (Zenoh) times the loopback round trip and the
//! message rate (a burst, and a stream with at most 64 messages in flight).

pub mod impair;
pub mod network;
pub mod run;
#[cfg(feature = "zenoh")]
pub mod zenoh_links;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use coverage_control::sim::Scenario;
use indicatif::{ProgressBar, ProgressStyle};

use network::Faults;
use run::{TeamOptions, TransportKind};

/// The example's error type.
pub type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// The paper's scenario as separate agents over a transport, against the one-process planner.
#[derive(Parser, Debug)]
pub struct Args {
    /// The links: `memory` (MemoryBus) or `zenoh` (needs `--features zenoh`).
    #[arg(long, value_enum, default_value = "memory")]
    pub transport: TransportKind,
    /// Where delay and loss are applied: by the receiver in simulated time, or by MemoryBus.
    #[arg(long, value_enum, default_value = "receiver")]
    pub faults: Faults,
    /// Message delay, seconds of simulated time.
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
    /// Probability that a message is lost, per receiver.
    #[arg(long, default_value_t = 0.0)]
    pub loss: f64,
    /// The scenario's seed (default: the scenario's own, 1 for the paper's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// How many seeds, from `--seed` on.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Number of control periods (default: the scenario's, 400 for the paper's).
    #[arg(long)]
    pub steps: Option<usize>,
    /// A scenario file (TOML) instead of the paper's scenario.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Communication range ρ, metres: no messages between robots farther apart; cells
    /// certified for it.
    #[arg(long)]
    pub range: Option<f64>,
    /// With `--range`: the agents' bound on the radius of a robot they do not hear, metres.
    #[arg(long, default_value_t = 0.5)]
    pub unheard_radius: f64,
    /// An experiment: forget a neighbour silent for longer than this many seconds (the
    /// library only grows a silent neighbour's disk; this breaks that rule).
    #[arg(long)]
    pub forget_after: Option<f64>,
    /// Longest wait per period for the links to bring every peer's message, seconds.
    #[arg(long, default_value_t = 2.0)]
    pub barrier_timeout: f64,
    /// Folder for summary.json.
    #[arg(long, default_value = "target/team")]
    pub out: PathBuf,
    /// Fail unless every copy arrived within the barrier, no robot steered on a cell an
    /// unheard robot could cut, and, with no delay, loss or range, every step's true cost is
    /// the one-process planner's to 1e-9 of its final cost (for CI).
    #[arg(long)]
    pub check: bool,
    /// Instead of a run: time the Zenoh loopback round trip and message rate.
    #[arg(long)]
    pub measure_transport: bool,
    /// With `--measure-transport`: round trips to time.
    #[arg(long, default_value_t = 1000)]
    pub round_trips: usize,
    /// With `--measure-transport`: messages in the burst (and in the windowed stream).
    #[arg(long, default_value_t = 20_000)]
    pub burst: usize,
}

/// The scenario the arguments name.
pub fn scenario(args: &Args) -> AnyResult<Scenario> {
    let mut s = match &args.scenario {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            Scenario::from_toml_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => Scenario::paper(),
    };
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    if let Some(steps) = args.steps {
        s.steps = steps;
    }
    s.validate()?;
    Ok(s)
}

/// The run's options the arguments give.
pub fn options(args: &Args) -> AnyResult<TeamOptions> {
    if args.transport == TransportKind::Zenoh && !cfg!(feature = "zenoh") {
        return Err(
            "this build has no Zenoh transport: rebuild with `--features zenoh` \
                    (cargo run --release --features zenoh,serde --example team -- --transport \
                    zenoh)"
                .into(),
        );
    }
    if args.faults == Faults::Bus && args.transport != TransportKind::Memory {
        return Err("--faults bus is for the memory transport only".into());
    }
    if !(args.barrier_timeout.is_finite() && args.barrier_timeout > 0.0) {
        return Err("--barrier-timeout must be a positive number of seconds".into());
    }
    Ok(TeamOptions {
        transport: args.transport,
        faults: args.faults,
        delay: args.delay,
        loss: args.loss,
        range: args.range,
        unheard_radius: args.unheard_radius,
        forget_after: args.forget_after,
        barrier_timeout: Duration::from_secs_f64(args.barrier_timeout),
        ..TeamOptions::default()
    })
}

#[cfg(feature = "zenoh")]
fn measure_transport(args: &Args) -> AnyResult<()> {
    let f = zenoh_links::measure(args.round_trips, args.burst)?;
    println!(
        "Zenoh loopback, two sessions in one process, TCP on 127.0.0.1, {}-byte DiskMessage:",
        f.payload_bytes
    );
    println!(
        "round trip (ping-pong, N = {}, busy polling): p50 {:.1} µs, p99 {:.1} µs, min {:.1} µs, \
         max {:.1} µs",
        f.round_trips, f.rtt_p50_us, f.rtt_p99_us, f.rtt_min_us, f.rtt_max_us
    );
    println!(
        "burst of {} as fast as they can be put: {} received; put {:.0} msg/s, received \
         {:.0} msg/s",
        f.burst, f.burst_received, f.publish_per_second, f.receive_per_second
    );
    println!(
        "{} more, at most {} in flight: {} received, {:.0} msg/s",
        f.burst, f.window, f.window_received, f.window_per_second
    );
    std::fs::create_dir_all(&args.out)?;
    let path = args.out.join("transport.json");
    std::fs::write(&path, serde_json::to_string_pretty(&f)?)?;
    println!("wrote {}", path.display());
    Ok(())
}

#[cfg(not(feature = "zenoh"))]
fn measure_transport(_args: &Args) -> AnyResult<()> {
    Err("--measure-transport times Zenoh: rebuild with `--features zenoh`".into())
}

/// The example's work for parsed arguments.
pub fn main_with(args: &Args) -> AnyResult<()> {
    if args.measure_transport {
        return measure_transport(args);
    }
    let scenario = scenario(args)?;
    let options = options(args)?;
    println!(
        "{}: {} robots, {} steps of {} s, seeds {}..={}; transport {:?}, faults at the {:?}, \
         delay {} s, loss {}, range {}{}",
        scenario.name,
        scenario.initial_poses()?.len(),
        scenario.steps,
        scenario.dt,
        scenario.seed,
        scenario.seed + args.seeds.max(1) - 1,
        options.transport,
        options.faults,
        options.delay,
        options.loss,
        options
            .range
            .map_or_else(|| "unlimited".to_owned(), |r| format!("{r} m")),
        options.forget_after.map_or_else(String::new, |s| format!(
            ", neighbours forgotten after {s} s"
        ))
    );
    let start = Instant::now();
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} seeds")?;
    let progress = ProgressBar::new(args.seeds.max(1)).with_style(style);
    let summary = run::run_seeds(&scenario, &options, args.seeds, &progress)?;
    progress.finish_and_clear();
    print!("{}", summary.table());
    let path = summary.write(&args.out)?;
    println!(
        "wrote {} ({:.1} s)",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    if args.check {
        check(&summary, &options)?;
        println!("check passed");
    }
    Ok(())
}

/// What `--check` demands of a finished run.
pub fn check(summary: &run::Summary, options: &TeamOptions) -> AnyResult<()> {
    let exact = options.delay == 0.0 && options.loss == 0.0 && options.range.is_none();
    for r in &summary.runs {
        let m = &r.messages;
        if m.barrier_timeouts > 0 || m.never_arrived > 0 {
            return Err(format!(
                "seed {}: {} barrier timeouts, {} copies never arrived",
                r.seed, m.barrier_timeouts, m.never_arrived
            )
            .into());
        }
        let tolerance = 1e-9 * r.one_process.final_cost.abs();
        if exact && r.max_step_cost_difference > tolerance {
            return Err(format!(
                "seed {}: the agents' true cost differs from the one-process planner's by up \
                 to {:e} (final {} against {})",
                r.seed, r.max_step_cost_difference, r.agents.final_cost, r.one_process.final_cost
            )
            .into());
        }
        if r.agents.checks.uncertified_steers > 0 {
            return Err(format!(
                "seed {}: {} steers on a cell an unheard robot could cut",
                r.seed, r.agents.checks.uncertified_steers
            )
            .into());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match main_with(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! A world that changes while the team runs: the density is a Gaussian whose centre circles
//! the region, handed to the planner every step with `set_density` (filters and momentum are
//! kept), and the team follows it. Lloyd and the proposed planner run in the same simulated
//! world, with the same seed; a third run, never told that the density moves, shows what
//! following it gains.
//!
//! `cargo run --release --example moving_density [-- --steps 600 --lap 40 --out DIR]`
//!
//! Prints, per planner, how far the team's mean position stays from the moving peak and the
//! true coverage cost under the density of the moment; `--out` also writes them to
//! `DIR/summary.json`.

use std::f64::consts::TAU;
use std::path::PathBuf;

use clap::Parser;
use coverage_control::Result;
use coverage_control::coverage::Gaussian;
use coverage_control::estimation::{RangeBearing, Unicycle};
use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::{
    GuaranteedCoverage, GuaranteedCoverageOptions, Lloyd, LloydOptions, Planner,
};
use coverage_control::sim::{TrueVoronoi, World};
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

/// Follows a Gaussian peak that circles a 10 m × 10 m region, with Lloyd and with the
/// proposed planner.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// Control periods to run (0.1 s each).
    #[arg(long, default_value_t = 600)]
    pub steps: usize,
    /// Robots in the team.
    #[arg(long, default_value_t = 6)]
    pub robots: usize,
    /// Seconds the peak takes to go once around its circle (radius 3 m about the centre).
    #[arg(long, default_value_t = 40.0)]
    pub lap: f64,
    /// Standard deviation of the Gaussian, metres.
    #[arg(long, default_value_t = 1.5)]
    pub sigma: f64,
    /// Seed of the simulated noise.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Folder for summary.json (nothing is written without it).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Control period, seconds.
const DT: f64 = 0.1;

/// How one planner did.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The planner's name.
    pub planner: String,
    /// Mean distance between the team's mean true position and the peak over the second
    /// half of the run, metres.
    pub mean_tracking_error: f64,
    /// That distance at the last step.
    pub final_tracking_error: f64,
    /// Mean true coverage cost (true positions, true Voronoi cells, the density of the
    /// moment) over the second half.
    pub mean_true_cost: f64,
}

/// Where the peak is at time `t`.
pub fn peak(args: &Args, t: f64) -> Point2<f64> {
    let a = TAU * t / args.lap;
    Point2::new(5.0 + 3.0 * a.cos(), 5.0 + 3.0 * a.sin())
}

fn models() -> Result<(Unicycle, RangeBearing)> {
    let motion = Unicycle::new(Matrix2::from_diagonal(&Vector2::new(
        0.02_f64.powi(2),
        0.01_f64.powi(2),
    )))?;
    let sensor = RangeBearing::new(
        Matrix2::from_diagonal(&Vector2::new(0.05_f64.powi(2), 0.02_f64.powi(2))),
        4.0,
        TAU,
    )?;
    Ok((motion, sensor))
}

fn start_poses(robots: usize) -> Vec<Vector3<f64>> {
    (0..robots)
        .map(|k| Vector3::new(1.0 + 0.6 * k as f64, 1.0 + 0.25 * (k % 3) as f64, 0.0))
        .collect()
}

/// Runs `planner` (its team already added) in a fresh world, giving it the density of the
/// moment every step through `set_density`.
fn follow<P: Planner>(
    args: &Args,
    mut planner: P,
    set_density: impl Fn(&mut P, Gaussian) -> Result<()>,
) -> Result<Summary> {
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
    let (motion, sensor) = models()?;
    let landmarks = (0..4)
        .flat_map(|i| {
            (0..4).map(move |j| Point2::new(1.25 + 2.5 * i as f64, 1.25 + 2.5 * j as f64))
        })
        .collect();
    let mut world = World::new(region, landmarks, motion, sensor, args.seed)?;
    for (id, pose) in start_poses(args.robots).into_iter().enumerate() {
        world.add_robot(id as u32, pose)?;
    }
    let mut truth = TrueVoronoi::new();
    let mut odometry = vec![Vector2::zeros(); args.robots];
    let (mut errors, mut costs) = (Vec::new(), Vec::new());
    for k in 0..args.steps {
        let t = k as f64 * DT;
        let density = Gaussian::isotropic(peak(args, t), args.sigma)?;
        set_density(&mut planner, density)?;
        let out = planner.step(&world.sensed_input(DT, &odometry)?)?;
        costs.push(truth.measure(&world, &density)?);
        let positions = world.positions();
        let mean =
            positions.iter().map(|p| p.coords).sum::<Vector2<f64>>() / positions.len() as f64;
        errors.push((mean - peak(args, t).coords).norm());
        odometry = world.advance(&out.commands, DT)?;
    }
    let half = |v: &[f64]| {
        let tail = &v[v.len() / 2..];
        tail.iter().sum::<f64>() / tail.len().max(1) as f64
    };
    Ok(Summary {
        planner: planner.name().to_owned(),
        mean_tracking_error: half(&errors),
        final_tracking_error: errors.last().copied().unwrap_or(f64::NAN),
        mean_true_cost: half(&costs),
    })
}

/// Both planners under the moving density, and as a baseline the proposed planner never
/// told that the density moves (it keeps the first one).
pub fn simulate(args: &Args) -> Result<Vec<Summary>> {
    let (motion, sensor) = models()?;
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 10.0))?;
    let first = Gaussian::isotropic(peak(args, 0.0), args.sigma)?;
    let belief = Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 1e-4));

    let mut lloyd = Lloyd::new(
        region.clone(),
        first,
        motion.clone(),
        sensor.clone(),
        LloydOptions::default(),
    )?;
    let proposed = || {
        GuaranteedCoverage::new(
            region.clone(),
            first,
            motion.clone(),
            sensor.clone(),
            GuaranteedCoverageOptions::default(),
        )
    };
    let (mut proposed, mut uninformed) = (proposed()?, proposed()?);
    for (id, pose) in start_poses(args.robots).into_iter().enumerate() {
        lloyd.add_robot(id as u32, pose, belief)?;
        proposed.add_robot(id as u32, pose, belief)?;
        uninformed.add_robot(id as u32, pose, belief)?;
    }
    let mut baseline = follow(args, uninformed, |_, _| Ok(()))?;
    baseline.planner = format!("{} (never told)", baseline.planner);
    Ok(vec![
        follow(args, lloyd, |p, d| p.set_density(d))?,
        follow(args, proposed, |p, d| p.set_density(d))?,
        baseline,
    ])
}

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    println!(
        "{} robots follow a Gaussian (σ = {} m) circling the region once every {} s, {} steps",
        args.robots, args.sigma, args.lap, args.steps
    );
    let summaries = simulate(&args)?;
    println!(
        "{:<58} {:>14} {:>14} {:>12}",
        "planner", "mean error m", "final error m", "mean cost"
    );
    for s in &summaries {
        println!(
            "{:<58} {:>14.3} {:>14.3} {:>12.4}",
            s.planner, s.mean_tracking_error, s.final_tracking_error, s.mean_true_cost
        );
    }
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out)?;
        let rows: Vec<_> = summaries
            .iter()
            .map(|s| {
                serde_json::json!({
                    "planner": s.planner,
                    "mean_tracking_error": s.mean_tracking_error,
                    "final_tracking_error": s.final_tracking_error,
                    "mean_true_cost": s.mean_true_cost,
                })
            })
            .collect();
        let summary = serde_json::json!({
            "steps": args.steps,
            "robots": args.robots,
            "lap_seconds": args.lap,
            "sigma": args.sigma,
            "seed": args.seed,
            "planners": rows,
        });
        let path = out.join("summary.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)?)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

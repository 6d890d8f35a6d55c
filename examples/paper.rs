//! The paper's experiment end to end: its scenario run with the proposed method (guaranteed
//! Voronoi cells + momentum descent) and with Cortés et al. 2004 (Lloyd on the point
//! estimates), under the same seed, with the figures of the paper and a `summary.json`.
//!
//! `cargo run --release --example paper [-- --out DIR] [--steps N]` (default `out/paper`).

mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;

/// Reproduces the paper's Figs. 2–4 and prints a comparison table.
#[derive(Parser)]
struct Args {
    /// Folder for the SVG figures and summary.json.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Run this many steps instead of the paper's 400.
    #[arg(long)]
    steps: Option<usize>,
}

fn main() -> common::AnyResult<()> {
    let args = Args::parse();
    let scenario = common::scenario_from(None, args.steps)?;
    println!(
        "paper scenario: {} robots, {} landmarks, {} steps of {} s, seed {}",
        scenario.robots.count,
        scenario.landmark_positions()?.len(),
        scenario.steps,
        scenario.dt,
        scenario.seed
    );
    let start = Instant::now();
    let progress = common::progress_bar(2 * scenario.steps as u64, "steps (both methods)")?;
    let report = common::run_and_report(&scenario, &args.out, &progress)?;
    common::print_report(&report, &args.out, start.elapsed().as_secs_f64());
    Ok(())
}

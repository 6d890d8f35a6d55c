//! The ablation table of docs/results.md: the proposed method, Lloyd, and variants (no
//! momentum, Nesterov, lower confidence, the centroid-error term, unknown ids, no arrival
//! tolerance, odometry only) over the same seeds of the paper's scenario.
//!
//! `cargo run --release --example ablation [-- --seeds N --steps K]` prints a Markdown table.

mod common;

use clap::Parser;

/// Ablation table over seeds of the paper's scenario.
#[derive(Parser)]
struct Args {
    /// Number of seeds (1, 2, …).
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Steps per run.
    #[arg(long, default_value_t = 400)]
    steps: usize,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    print!("{}", common::ablation::table(args.seeds, args.steps)?);
    Ok(())
}

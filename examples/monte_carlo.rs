//! Many seeds of a scenario, both methods, in parallel: per-seed metrics as CSV, the mean ±
//! one standard deviation of the true cost per step as SVG, and a printed summary.
//!
//! `cargo run --release --example monte_carlo [-- --seeds N] [--scenario FILE] [--steps N]
//! [--out DIR]`
//! (defaults: 20 seeds of the paper's scenario, `out/monte_carlo`). Seeds run from the
//! scenario's own seed upward; each seed changes placement, landmarks and noise alike.

mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;

/// Monte Carlo comparison of the proposed method and Lloyd.
#[derive(Parser)]
struct Args {
    /// Number of seeds.
    #[arg(long, default_value_t = 20)]
    seeds: usize,
    /// A scenario file (default: the paper's scenario).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Run this many steps instead of the scenario's.
    #[arg(long)]
    steps: Option<usize>,
    /// Folder for seeds.csv, cost_band.svg and monte_carlo.json.
    #[arg(long, default_value = "out/monte_carlo")]
    out: PathBuf,
}

fn main() -> common::AnyResult<()> {
    let args = Args::parse();
    let scenario = common::scenario_from(args.scenario.as_deref(), args.steps)?;
    let progress = common::progress_bar(2 * args.seeds as u64, "runs")?;
    let start = Instant::now();
    let study = common::monte_carlo::run_seeds(&scenario, scenario.seed, args.seeds, &progress);
    progress.finish();
    let summary = study.write(&args.out, &scenario)?;
    println!(
        "{}: {} seeds from {}, {} threads, {:.1} s",
        scenario.name,
        args.seeds,
        scenario.seed,
        rayon::current_num_threads(),
        start.elapsed().as_secs_f64()
    );
    print!("{}", summary.table());
    for f in [
        "seeds.csv",
        "cost_band.svg",
        "monte_carlo.json",
        "failures.csv",
    ] {
        let path = args.out.join(f);
        if path.exists() {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

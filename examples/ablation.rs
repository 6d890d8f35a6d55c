//! The tables of docs/results.md, over the same seeds for every row.
//!
//! `--table variants` (the default): the proposed method, Lloyd, and variants (no momentum,
//! Nesterov, lower confidence, the centroid-error term, unknown ids, no arrival tolerance,
//! odometry only) on the paper's scenario. `--table methods`: Lloyd on the estimates, the
//! paper's law, the safe power law and Lloyd on the true positions (the oracle) on four
//! scenarios — the paper's, `examples/heterogeneous.toml`, `sparse_landmarks.toml` and
//! `crowded.toml` — with collisions.
//!
//! `cargo run --release --example ablation -- [--table variants|methods] [--scenario FILE]...
//! [--seeds N] [--steps K]` prints a Markdown table; `--scenario` (repeatable) replaces the
//! default scenarios.

mod common;

use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use coverage_control::sim::Scenario;
use indicatif::{ProgressBar, ProgressStyle};

/// Which table to print.
#[derive(Clone, Copy, ValueEnum)]
enum Table {
    /// Variants of the proposed method (and Lloyd) on one scenario.
    Variants,
    /// Lloyd on the estimates, the paper's law, the safe power law and Lloyd on the truth, on
    /// several scenarios.
    Methods,
}

/// Markdown tables over paired seeds: method variants, or methods across scenarios.
#[derive(Parser)]
struct Args {
    /// Which table.
    #[arg(long, value_enum, default_value_t = Table::Variants)]
    table: Table,
    /// A scenario file (TOML), repeatable. Default: the paper's scenario for `variants`; the
    /// paper's, heterogeneous, sparse landmarks and crowded for `methods`.
    #[arg(long)]
    scenario: Vec<PathBuf>,
    /// Number of seeds, from each scenario's own seed upward.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..))]
    seeds: u64,
    /// Steps per run (default: each scenario's own, 400 for the paper's).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
}

/// The scenario files `--table methods` runs besides the paper's.
const METHOD_SCENARIOS: [&str; 3] = [
    "heterogeneous.toml",
    "sparse_landmarks.toml",
    "crowded.toml",
];

fn main() -> common::AnyResult<()> {
    let args = Args::parse();
    let mut scenarios = args
        .scenario
        .iter()
        .map(|p| common::load_scenario(p))
        .collect::<common::AnyResult<Vec<_>>>()?;
    if scenarios.is_empty() {
        scenarios.push(Scenario::paper());
        if matches!(args.table, Table::Methods) {
            // The examples package lives in examples/, beside the scenario files.
            let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
            for file in METHOD_SCENARIOS {
                scenarios.push(common::load_scenario(&dir.join(file))?);
            }
        }
    }
    let steps = args.steps.map(|k| k as usize);
    let rows = match args.table {
        Table::Variants => common::ablation::variants().len(),
        Table::Methods => common::ablation::methods().len(),
    };
    let runs = scenarios.len() as u64 * rows as u64 * args.seeds;
    let progress = ProgressBar::new(runs).with_style(ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}",
    )?);
    let table = match args.table {
        Table::Variants => scenarios
            .iter()
            .map(|s| {
                common::ablation::variants_table(s, args.seeds, steps.unwrap_or(s.steps), &progress)
            })
            .collect::<coverage_control::Result<Vec<_>>>()?
            .join("\n"),
        Table::Methods => {
            common::ablation::methods_table(&scenarios, args.seeds, steps, &progress)?
        }
    };
    progress.finish_and_clear();
    print!("{table}");
    Ok(())
}

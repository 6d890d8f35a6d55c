//! Runs a scenario file with both methods and writes the same figures and summary as the
//! `paper` example.
//!
//! `cargo run --release --example scenario -- --scenario FILE [--steps N] [--out DIR]`
//! (default `out/<file stem>`). A bad file prints the error, which names the field, and exits
//! with status 1. Files shipped here: `examples/paper.toml`, `mixture.toml`,
//! `large_team.toml`, `sparse_landmarks.toml`, `heterogeneous.toml` (robot groups with their
//! own noise and sensor), `crowded.toml` (40 robots with bodies: collisions).

mod common;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Runs a TOML scenario with the proposed method and with Lloyd.
#[derive(clap::Parser)]
struct Args {
    /// The scenario file (TOML); absent fields keep the paper's values.
    #[arg(long, value_name = "FILE")]
    scenario: PathBuf,
    /// Run this many steps instead of the file's.
    #[arg(long)]
    steps: Option<usize>,
    /// Folder for the figures and summary.json (default `out/<file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = <Args as clap::Parser>::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> common::AnyResult<()> {
    let scenario = common::scenario_from(Some(&args.scenario), args.steps)?;
    let dir = args.out.clone().unwrap_or_else(|| {
        let stem = args.scenario.file_stem().map_or_else(
            || scenario.name.clone(),
            |s| s.to_string_lossy().into_owned(),
        );
        PathBuf::from("out").join(stem)
    });
    println!(
        "scenario {:?} from {}: {} steps of {} s, seed {}",
        scenario.name,
        args.scenario.display(),
        scenario.steps,
        scenario.dt,
        scenario.seed
    );
    let start = Instant::now();
    let progress = common::progress_bar(2 * scenario.steps as u64, "steps (both methods)")?;
    let report = common::run_and_report(&scenario, &dir, &progress)?;
    common::print_report(&report, &dir, start.elapsed().as_secs_f64());
    Ok(())
}

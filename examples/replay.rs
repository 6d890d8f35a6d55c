//! Draws a recorded run: reads a `sim::History` saved as JSON (`History::to_json`, feature
//! `serde`) and writes its cost curve, its paths with confidence ellipses and its last frame
//! (cells, disks) as SVG, with the library's `plot` functions. The scenario file gives what a
//! history does not hold: the region, the landmarks and the disks' confidence.
//!
//! `cargo run --release --features serde --example replay -- --history FILE [--scenario FILE]
//! [--out DIR] [--record]`. With `--record` the scenario is first run with the proposed
//! method and its history saved to FILE, so that `--record` once and then plain runs show the
//! round trip.

mod common;

use std::path::PathBuf;

use clap::Parser;
use coverage_control::plot::{self, AnimationOptions, CostOptions, PathsOptions};
use coverage_control::sim::History;

/// Draws the figures of a run saved as JSON.
#[derive(Parser)]
struct Args {
    /// The run, as `History` JSON.
    #[arg(long)]
    history: PathBuf,
    /// The scenario the run came from (TOML; default the paper's): region, landmarks,
    /// confidence.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Folder for the figures.
    #[arg(long, default_value = "out/replay")]
    out: PathBuf,
    /// Run the scenario with the proposed method first and save its history to `--history`.
    #[arg(long)]
    record: bool,
}

fn main() -> common::AnyResult<()> {
    let args = Args::parse();
    let scenario = common::scenario_from(args.scenario.as_deref(), None)?;
    if args.record {
        let progress = common::progress_bar(scenario.steps as u64, "steps")?;
        let method = common::runs::Method::Proposed;
        let run = common::runs::run_method_shown(&scenario, method, 0, &progress)?;
        progress.finish_and_clear();
        if let Some(dir) = args.history.parent() {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&args.history, run.history.to_json()?)?;
        println!(
            "recorded {} steps into {}",
            run.history.steps.len(),
            args.history.display()
        );
    }
    let text = std::fs::read_to_string(&args.history)
        .map_err(|e| format!("cannot read {}: {e}", args.history.display()))?;
    let history = History::from_json(&text)?;
    for file in draw(&history, &scenario, &args.out)? {
        println!("wrote {}", file.display());
    }
    Ok(())
}

/// The figures of `history` in `dir`: `costs.svg`, `paths.svg`, `last_frame.svg`.
fn draw(
    history: &History,
    scenario: &coverage_control::sim::Scenario,
    dir: &std::path::Path,
) -> common::AnyResult<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let (region, landmarks) = (scenario.region()?, scenario.landmark_positions()?);
    let costs = dir.join("costs.svg");
    plot::costs(
        &costs,
        &[("recorded run", history)],
        &CostOptions::default(),
    )?;
    let paths = dir.join("paths.svg");
    let options = PathsOptions {
        confidence: scenario.planner.confidence,
        ellipse_every: common::ellipse_every(history.steps.len()),
        ..PathsOptions::default()
    };
    plot::paths(&paths, history, &region, &landmarks, &options)?;
    let mut files = vec![costs, paths];
    if let Some(last) = plot::frames(history, history.steps.len().max(1)).last() {
        let frame = dir.join("last_frame.svg");
        plot::frame_svg(
            &frame,
            &region,
            &landmarks,
            last,
            &AnimationOptions::default(),
        )?;
        files.push(frame);
    }
    Ok(files)
}

//! An animation of one run: an SVG frame every K steps (cells, disks, true positions and
//! estimates, landmarks) and the same frames as an animated GIF.
//!
//! `cargo run --release --example animate [-- --scenario FILE] [--steps N] [--every K]
//! [--lloyd] [--no-gif] [--delay MS] [--gif-width PX] [--out DIR]` (defaults: the paper's
//! scenario, the proposed method, K = 10, a 480 px GIF, `out/animation`).

mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::runs::{Method, run_method_shown};
use coverage_control::plot::AnimationOptions;

/// Draws a run as SVG frames and a GIF.
#[derive(Parser)]
struct Args {
    /// A scenario file (default: the paper's scenario).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Run this many steps instead of the scenario's.
    #[arg(long)]
    steps: Option<usize>,
    /// Steps between frames.
    #[arg(long, default_value_t = 10)]
    every: usize,
    /// Animate the Lloyd baseline instead of the proposed method.
    #[arg(long)]
    lloyd: bool,
    /// Skip the GIF.
    #[arg(long)]
    no_gif: bool,
    /// Milliseconds between GIF frames.
    #[arg(long, default_value_t = 100)]
    delay: u32,
    /// Map width of the GIF in pixels (100–10,000); the crate page's copy uses a smaller one.
    #[arg(long, default_value_t = AnimationOptions::default().gif_width)]
    gif_width: u32,
    /// Output folder.
    #[arg(long, default_value = "out/animation")]
    out: PathBuf,
}

fn main() -> common::AnyResult<()> {
    let args = Args::parse();
    let scenario = common::scenario_from(args.scenario.as_deref(), args.steps)?;
    let method = if args.lloyd {
        Method::Lloyd
    } else {
        Method::Proposed
    };
    let start = Instant::now();
    let progress = common::progress_bar(scenario.steps as u64, "steps")?;
    let run = run_method_shown(&scenario, method, args.every.max(1), &progress)?;
    progress.finish_and_clear();
    let progress = common::progress_bar(0, "frames")?;
    let files = common::animation::write_animation(
        &args.out,
        &scenario,
        &run,
        !args.no_gif,
        &AnimationOptions {
            delay_ms: args.delay,
            gif_width: args.gif_width,
            ..AnimationOptions::default()
        },
        &progress,
    )?;
    progress.finish_and_clear();
    println!(
        "{} frames of {} ({}) in {} ({:.1} s)",
        files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "svg"))
            .count(),
        scenario.name,
        method.label(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    if let Some(gif) = files
        .iter()
        .find(|f| f.extension().is_some_and(|e| e == "gif"))
    {
        println!("animated GIF: {}", gif.display());
    }
    Ok(())
}

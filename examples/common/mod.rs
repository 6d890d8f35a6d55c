//! Code the examples share (and `tests/examples.rs` runs on small scenarios): running both
//! methods, which figures of `coverage_control::plot` each writes, `summary.json`, the
//! animation's frames and the Monte Carlo study.
//!
//! Each example uses part of it, hence the `dead_code` allowance.
#![allow(dead_code)]

pub mod ablation;
pub mod animation;
pub mod monte_carlo;
pub mod record;
pub mod runs;

use std::path::{Path, PathBuf};

use coverage_control::plot::{self, CostOptions, DensityCostOptions, PathsOptions};
use coverage_control::sim::{History, Scenario};
use indicatif::{ProgressBar, ProgressStyle};

use runs::{Method, MethodRun, Summary};

/// The examples' error type: library errors, I/O, JSON, CSV.
pub type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// How many steps apart the paths figure draws its intermediate ellipses: about eight
/// along a run.
pub fn ellipse_every(steps: usize) -> usize {
    (steps / 8).max(1)
}

/// The scenario of `--scenario FILE` (the paper's without one), with `--steps N` if given.
pub fn scenario_from(file: Option<&Path>, steps: Option<usize>) -> AnyResult<Scenario> {
    let mut scenario = match file {
        Some(path) => load_scenario(path)?,
        None => Scenario::paper(),
    };
    if let Some(steps) = steps {
        scenario.steps = steps;
    }
    Ok(scenario)
}

/// A progress bar on stderr counting `len` `unit`s (drawn only on a terminal).
pub fn progress_bar(len: u64, unit: &str) -> AnyResult<ProgressBar> {
    let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}, eta {{eta}}");
    Ok(ProgressBar::new(len).with_style(ProgressStyle::with_template(&template)?))
}

/// Reads a scenario file; the error names the file and, from the library, the field.
pub fn load_scenario(path: &Path) -> AnyResult<Scenario> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Scenario::from_toml_str(&text).map_err(|e| format!("{}: {e}", path.display()).into())
}

/// What [`run_and_report`] wrote.
#[derive(Debug)]
pub struct Report {
    /// The summary (also in `summary.json`).
    pub summary: Summary,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

/// The paper example's work for any scenario: runs both methods under the same seed
/// (`progress` counts their steps, 2 × `scenario.steps` in all) and writes into `dir` the cost
/// comparison (Fig. 2), the density and cost curve (Fig. 3), the paths of each method
/// (Fig. 4) and `summary.json`.
pub fn run_and_report(
    scenario: &Scenario,
    dir: &Path,
    progress: &ProgressBar,
) -> AnyResult<Report> {
    std::fs::create_dir_all(dir)?;
    let runs = runs::run_both_shown(scenario, 0, progress)?;
    progress.finish_and_clear();
    write_report(scenario, &runs, dir)
}

/// The figures and summary of finished runs (see [`run_and_report`]).
pub fn write_report(scenario: &Scenario, runs: &[MethodRun], dir: &Path) -> AnyResult<Report> {
    let mut files = Vec::new();
    let fig2 = dir.join("cost_comparison.svg");
    let curves: Vec<(&str, &History)> = runs
        .iter()
        .map(|r| (r.method.label(), &r.history))
        .collect();
    let options = CostOptions {
        title: format!("{}: true coverage cost per iteration", scenario.name),
        colors: runs.iter().map(|r| r.method.color()).collect(),
        settling_band: Some(runs::SETTLING_BAND),
        ..CostOptions::default()
    };
    plot::costs(&fig2, &curves, &options)?;
    files.push(fig2);
    let region = scenario.region()?;
    if let Some(ours) = runs.iter().find(|r| r.method == Method::Proposed) {
        let fig3 = dir.join("density_cost.svg");
        let options = DensityCostOptions {
            title: format!("{}: cost under φ", ours.method.label()),
            color: ours.method.color(),
            ..DensityCostOptions::default()
        };
        let density = scenario.density()?;
        plot::density_and_costs(&fig3, &ours.history, &region, &*density, &options)?;
        files.push(fig3);
    }
    let landmarks = scenario.landmark_positions()?;
    for run in runs {
        let fig4 = dir.join(format!("paths_{}.svg", run.method.key()));
        let cell_name = run.method.cell_name();
        let options = PathsOptions {
            title: Some(format!(
                "{}: paths and final {cell_name} cells",
                run.method.label()
            )),
            cell_name: Some(cell_name.to_owned()),
            confidence: scenario.planner.confidence,
            ellipse_every: ellipse_every(scenario.steps),
            ..PathsOptions::default()
        };
        plot::paths(&fig4, &run.history, &region, &landmarks, &options)?;
        files.push(fig4);
    }
    let summary = Summary::new(scenario, runs);
    let json = dir.join("summary.json");
    let file = std::fs::File::create(&json)?;
    serde_json::to_writer_pretty(std::io::BufWriter::new(file), &summary)?;
    files.push(json);
    Ok(Report { summary, files })
}

/// Prints the table and where the files went.
pub fn print_report(report: &Report, dir: &Path, seconds: f64) {
    print!("{}", report.summary.table());
    println!(
        "(radius: the {:.0} % radius of each robot's own filter, team and time mean; bound: \
         Proposition 1, which Lloyd does not compute; settles: first step within 1 % of the \
         final cost for good)\n",
        100.0 * report.summary.confidence
    );
    println!("wrote into {} ({seconds:.1} s):", dir.display());
    for f in &report.files {
        println!("  {}", f.display());
    }
}

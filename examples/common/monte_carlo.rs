//! Many seeds of one scenario, both methods, in parallel: per-seed metrics and the spread of
//! the cost curves.

use std::path::Path;

use coverage_control::plot::{self, CostOptions};
use coverage_control::sim::Scenario;
use indicatif::ProgressBar;
use rayon::prelude::*;
use serde::Serialize;

use super::AnyResult;
use super::runs::{Method, SETTLING_BAND, mean, run_method};

/// One row of `seeds.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct SeedRow {
    /// The scenario's seed for this run.
    pub seed: u64,
    /// `proposed` or `lloyd`.
    pub method: &'static str,
    /// True coverage cost at the last step.
    pub final_cost: f64,
    /// First step from which the cost stays within 1 % of its final value (empty: never).
    pub settling_step: Option<usize>,
    /// Time and team average of the filters' uncertainty radius.
    pub mean_radius: f64,
    /// Time and team average of the Proposition 1 bound.
    pub mean_bound: f64,
    /// Fraction of (robot, step) pairs with the true position inside the filter's disk.
    pub disk_hit_rate: f64,
}

/// A run that stopped with an error (one row of `failures.csv`).
#[derive(Debug, Clone, Serialize)]
pub struct Failure {
    /// The scenario's seed for this run.
    pub seed: u64,
    /// `proposed` or `lloyd`.
    pub method: &'static str,
    /// The library's error message.
    pub error: String,
}

/// Everything a Monte Carlo study produced.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    /// One row per (seed, method) of the seeds where both methods finished, seeds in order,
    /// proposed first.
    pub rows: Vec<SeedRow>,
    /// Per method, the true cost per step on each of those seeds.
    pub curves: Vec<(Method, Vec<Vec<f64>>)>,
    /// The runs that failed; the study goes on without them.
    pub failures: Vec<Failure>,
}

/// Runs `scenario` with seeds `first_seed .. first_seed + seeds`, both methods, spread over
/// rayon's thread pool; `progress` counts finished runs (2 per seed). A run that fails is
/// listed in [`MonteCarlo::failures`], and its seed is left out of the rows and curves of
/// both methods.
pub fn run_seeds(
    scenario: &Scenario,
    first_seed: u64,
    seeds: usize,
    progress: &ProgressBar,
) -> MonteCarlo {
    let jobs: Vec<(u64, Method)> = (0..seeds as u64)
        .flat_map(|k| Method::BOTH.map(|m| (first_seed + k, m)))
        .collect();
    let results = jobs
        .par_iter()
        .map(|&(seed, method)| {
            let s = Scenario {
                seed,
                ..scenario.clone()
            };
            let run = run_method(&s, method, 0);
            progress.inc(1);
            let run = run.map_err(|e| Failure {
                seed,
                method: method.key(),
                error: e.to_string(),
            })?;
            let h = &run.history;
            let row = SeedRow {
                seed,
                method: method.key(),
                final_cost: h.final_cost(),
                settling_step: h.settling_step(SETTLING_BAND),
                mean_radius: mean(run.mean_radii().into_iter()),
                mean_bound: mean(h.mean_bounds().into_iter()),
                disk_hit_rate: run.hit_rate(),
            };
            Ok((method, row, h.true_costs()))
        })
        .collect::<Vec<Result<_, Failure>>>();
    let mut curves: Vec<(Method, Vec<Vec<f64>>)> =
        Method::BOTH.iter().map(|&m| (m, Vec::new())).collect();
    let mut rows = Vec::with_capacity(results.len());
    let mut failures = Vec::new();
    let mut finished = Vec::with_capacity(results.len());
    for result in results {
        match result {
            Ok(done) => finished.push(done),
            Err(f) => failures.push(f),
        }
    }
    // Both methods are compared on the same seeds: a seed where either failed is left out.
    for (method, row, cost) in finished {
        if failures.iter().any(|f| f.seed == row.seed) {
            continue;
        }
        if let Some((_, c)) = curves.iter_mut().find(|(m, _)| *m == method) {
            c.push(cost);
        }
        rows.push(row);
    }
    MonteCarlo {
        rows,
        curves,
        failures,
    }
}

/// Averages over seeds for one method.
#[derive(Debug, Clone, Serialize)]
pub struct MethodStats {
    /// `proposed` or `lloyd`.
    pub method: &'static str,
    /// Mean final cost.
    pub mean_final_cost: f64,
    /// Mean settling step over the runs that settled.
    pub mean_settling_step: f64,
    /// How many runs settled.
    pub settled: usize,
    /// How many runs finished.
    pub runs: usize,
}

/// The study's headline numbers.
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloSummary {
    /// Number of seeds where both methods finished (all other numbers use these).
    pub seeds: usize,
    /// Runs that failed.
    pub failures: Vec<Failure>,
    /// Per method.
    pub methods: Vec<MethodStats>,
    /// Fraction of seeds where the proposed method settles strictly earlier than Lloyd
    /// (a run that never settles counts as latest).
    pub proposed_settles_faster: f64,
    /// Fraction of seeds where the proposed method ends at a strictly lower true cost.
    pub proposed_ends_lower: f64,
}

impl MonteCarlo {
    fn rows_of(&self, method: Method) -> impl Iterator<Item = &SeedRow> {
        self.rows.iter().filter(move |r| r.method == method.key())
    }

    /// Means per method and head-to-head rates.
    pub fn summary(&self) -> MonteCarloSummary {
        let methods = Method::BOTH
            .iter()
            .map(|&m| {
                let settled: Vec<f64> = self
                    .rows_of(m)
                    .filter_map(|r| r.settling_step.map(|k| k as f64))
                    .collect();
                MethodStats {
                    method: m.key(),
                    mean_final_cost: mean(self.rows_of(m).map(|r| r.final_cost)),
                    mean_settling_step: mean(settled.iter().copied()),
                    settled: settled.len(),
                    runs: self.rows_of(m).count(),
                }
            })
            .collect();
        let pairs: Vec<(&SeedRow, &SeedRow)> = self
            .rows_of(Method::Proposed)
            .filter_map(|p| {
                self.rows_of(Method::Lloyd)
                    .find(|l| l.seed == p.seed)
                    .map(|l| (p, l))
            })
            .collect();
        let n = pairs.len().max(1) as f64;
        let never = |r: &SeedRow| r.settling_step.unwrap_or(usize::MAX);
        MonteCarloSummary {
            seeds: pairs.len(),
            failures: self.failures.clone(),
            methods,
            proposed_settles_faster: pairs.iter().filter(|(p, l)| never(p) < never(l)).count()
                as f64
                / n,
            proposed_ends_lower: pairs
                .iter()
                .filter(|(p, l)| p.final_cost < l.final_cost)
                .count() as f64
                / n,
        }
    }

    /// Writes `seeds.csv`, `cost_band.svg`, `monte_carlo.json` and, if any run failed,
    /// `failures.csv` into `dir`.
    pub fn write(&self, dir: &Path, scenario: &Scenario) -> AnyResult<MonteCarloSummary> {
        std::fs::create_dir_all(dir)?;
        let mut csv = csv::Writer::from_path(dir.join("seeds.csv"))?;
        for row in &self.rows {
            csv.serialize(row)?;
        }
        csv.flush()?;
        if !self.failures.is_empty() {
            let mut csv = csv::Writer::from_path(dir.join("failures.csv"))?;
            for f in &self.failures {
                csv.serialize(f)?;
            }
            csv.flush()?;
        }
        let bands: Vec<(&str, &[Vec<f64>])> = self
            .curves
            .iter()
            .map(|(m, c)| (m.label(), &c[..]))
            .collect();
        let seeds = self.rows.len() / Method::BOTH.len();
        let options = CostOptions {
            title: format!("{}: true cost over {seeds} seeds", scenario.name),
            colors: self.curves.iter().map(|(m, _)| m.color()).collect(),
            ..CostOptions::default()
        };
        plot::cost_bands(dir.join("cost_band.svg"), &bands, &options)?;
        let summary = self.summary();
        let file = std::fs::File::create(dir.join("monte_carlo.json"))?;
        serde_json::to_writer_pretty(std::io::BufWriter::new(file), &summary)?;
        Ok(summary)
    }
}

impl MonteCarloSummary {
    /// The lines the example prints.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:<10} {:>16} {:>20} {:>9}\n",
            "method", "mean final cost", "mean settling step", "settled"
        );
        for m in &self.methods {
            out += &format!(
                "{:<10} {:>16.3} {:>20.1} {:>6}/{}\n",
                m.method, m.mean_final_cost, m.mean_settling_step, m.settled, m.runs
            );
        }
        out += &format!(
            "proposed settles faster than Lloyd in {:.0} % of seeds, ends lower in {:.0} %\n",
            100.0 * self.proposed_settles_faster,
            100.0 * self.proposed_ends_lower
        );
        for f in &self.failures {
            out += &format!("FAILED: seed {} {}: {}\n", f.seed, f.method, f.error);
        }
        out
    }
}

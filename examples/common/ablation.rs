//! The tables of docs/results.md: variants of the proposed method over the same seeds of one
//! scenario, and the methods compared over the same seeds of several scenarios.

use coverage_control::Result;
use coverage_control::estimation::uncertainty_radius;
use coverage_control::sim::{History, Scenario};
use indicatif::ProgressBar;
use rayon::prelude::*;

use super::runs::SETTLING_BAND;

/// One row of the table: a name, which method, and what it changes in the scenario.
pub struct Variant {
    /// Row label.
    pub name: &'static str,
    /// Lloyd (true) or the proposed method (false).
    pub lloyd: bool,
    /// The change to the paper's scenario.
    pub change: fn(&mut Scenario),
}

/// The rows of docs/results.md.
pub fn variants() -> Vec<Variant> {
    fn none(_: &mut Scenario) {}
    vec![
        Variant {
            name: "proposed (defaults)",
            lloyd: false,
            change: none,
        },
        Variant {
            name: "Lloyd (Cortés 2004)",
            lloyd: true,
            change: none,
        },
        Variant {
            name: "proposed, no momentum (β = 0)",
            lloyd: false,
            change: |s| s.planner.momentum = 0.0,
        },
        Variant {
            name: "proposed, Nesterov",
            lloyd: false,
            change: |s| s.planner.nesterov = true,
        },
        Variant {
            name: "proposed, confidence 0.9",
            lloyd: false,
            change: |s| s.planner.confidence = 0.9,
        },
        Variant {
            name: "proposed, λ = 1 (centroid-error term)",
            lloyd: false,
            change: |s| s.planner.centroid_error_weight = 1.0,
        },
        Variant {
            name: "proposed, unknown landmark ids",
            lloyd: false,
            change: |s| s.landmarks.known_ids = false,
        },
        Variant {
            name: "proposed, arrival tolerance 0",
            lloyd: false,
            change: |s| s.planner.arrival_tolerance = 0.0,
        },
        Variant {
            name: "Lloyd, arrival tolerance 0",
            lloyd: true,
            change: |s| s.planner.arrival_tolerance = 0.0,
        },
        Variant {
            name: "proposed, odometry only",
            lloyd: false,
            change: |s| s.planner.use_landmarks = false,
        },
        Variant {
            name: "Lloyd, odometry only",
            lloyd: true,
            change: |s| s.planner.use_landmarks = false,
        },
    ]
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// One Markdown row from the runs of one variant.
fn row(name: &str, lloyd: bool, runs: &[History]) -> String {
    let finals: Vec<f64> = runs.iter().map(History::final_cost).collect();
    let early: Vec<f64> = runs
        .iter()
        .map(|h| h.steps[h.steps.len() / 8].true_cost)
        .collect();
    let settle: Vec<f64> = runs
        .iter()
        .map(|h| h.settling_step(SETTLING_BAND).unwrap_or(h.steps.len()) as f64)
        .collect();
    let per_run =
        |f: fn(&History) -> Vec<f64>| -> Vec<f64> { runs.iter().map(|h| mean(&f(h))).collect() };
    let (radius, bound) = (per_run(History::mean_radii), per_run(History::mean_bounds));
    let hits: Vec<f64> = runs.iter().map(History::disk_hit_rate).collect();
    let (radius, bound, hits) = if lloyd {
        ("—".to_owned(), "—".to_owned(), "—".to_owned())
    } else {
        (
            format!("{:.3}", mean(&radius)),
            format!("{:.3}", mean(&bound)),
            format!("{:.4}", mean(&hits)),
        )
    };
    format!(
        "| {name} | {:.3} ± {:.3} | {:.3} | {:.1} ± {:.1} | {radius} | {bound} | {hits} |",
        mean(&finals),
        sd(&finals),
        mean(&early),
        mean(&settle),
        sd(&settle),
    )
}

/// The whole table for `seeds` seeds (1, 2, …) of the paper's scenario cut to `steps` steps.
pub fn table(seeds: u64, steps: usize) -> Result<String> {
    variants_table(&Scenario::paper(), seeds, steps, &ProgressBar::hidden())
}

/// The variants table on `base`: seeds from its own seed upward, runs cut to `steps` steps;
/// `progress` advances by one per run.
pub fn variants_table(
    base: &Scenario,
    seeds: u64,
    steps: usize,
    progress: &ProgressBar,
) -> Result<String> {
    let mut out = String::from(
        "| variant | final cost | cost at 1/8 of the run | settling step | mean radius | mean bound | disk hit rate |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for v in variants() {
        let runs = (1..=seeds)
            .into_par_iter()
            .map(|k| {
                let mut s = Scenario {
                    seed: base.seed + k - 1,
                    steps,
                    ..base.clone()
                };
                (v.change)(&mut s);
                let run = if v.lloyd {
                    s.run_lloyd()
                } else {
                    s.run_guaranteed()
                };
                progress.inc(1);
                run
            })
            .collect::<Result<Vec<_>>>()?;
        out += &row(v.name, v.lloyd, &runs);
        out.push('\n');
    }
    Ok(out)
}

/// A method of the comparison table: its row label and how it runs a scenario.
pub struct NamedMethod {
    /// Row label.
    pub name: &'static str,
    /// Runs the method on a scenario (its team added, in a fresh world).
    pub run: fn(&Scenario) -> Result<History>,
}

/// The methods of the comparison table, in row order. A new method is one more entry.
pub fn methods() -> Vec<NamedMethod> {
    vec![
        NamedMethod {
            name: "Lloyd on the estimates",
            run: Scenario::run_lloyd,
        },
        NamedMethod {
            name: "paper's law (gV + momentum)",
            run: Scenario::run_guaranteed,
        },
        NamedMethod {
            name: "safe power law (power cells, kept in gV)",
            run: Scenario::run_safe_power,
        },
        NamedMethod {
            name: "Lloyd on the true positions (oracle)",
            run: Scenario::run_lloyd_on_truth,
        },
    ]
}

/// What the comparison table keeps of one run (not the whole history: a crowded scenario's
/// histories over all seeds would take hundreds of megabytes).
#[derive(Debug, Clone, Copy)]
pub struct RunMetrics {
    /// True cost of the last step.
    pub final_cost: f64,
    /// True cost at step `steps / 8`.
    pub early_cost: f64,
    /// First step within the settling band for good (the run's length if never).
    pub settling_step: f64,
    /// Pair-steps in contact ([`History::collisions`]).
    pub collisions: f64,
    /// Fraction of robot-steps whose true position lay within the robot's own filter disk
    /// (estimate, radius at the scenario's confidence): comparable across methods, since
    /// Lloyd partitions with zero-radius disks but localises as the proposed method does.
    pub hit_rate: f64,
}

impl RunMetrics {
    /// The metrics of one run of a scenario whose disks have confidence `confidence`.
    pub fn of(history: &History, confidence: f64) -> Result<Self> {
        if history.steps.is_empty() {
            return Err(coverage_control::Error::InvalidParameter {
                name: "run".into(),
                reason: "has no steps".into(),
            });
        }
        let (mut hits, mut n) = (0usize, 0usize);
        for s in &history.steps {
            for ((t, e), c) in s
                .true_poses
                .iter()
                .zip(&s.estimated_poses)
                .zip(&s.pose_covariances)
            {
                let r = uncertainty_radius(&c.fixed_view::<2, 2>(0, 0).into_owned(), confidence)?;
                hits += usize::from((t.xy() - e.xy()).norm() <= r);
                n += 1;
            }
        }
        Ok(Self {
            final_cost: history.final_cost(),
            early_cost: history.steps[history.steps.len() / 8].true_cost,
            settling_step: history
                .settling_step(SETTLING_BAND)
                .unwrap_or(history.steps.len()) as f64,
            collisions: history.collisions() as f64,
            hit_rate: hits as f64 / n.max(1) as f64,
        })
    }
}

/// The comparison table: every method of [`methods`] on each scenario, over `seeds` seeds
/// from the scenario's own upward (the same seeds for every method: paired), each run cut
/// to `steps` steps if given. All runs share rayon's pool; `progress` advances by one per
/// run.
pub fn methods_table(
    scenarios: &[Scenario],
    seeds: u64,
    steps: Option<usize>,
    progress: &ProgressBar,
) -> Result<String> {
    let methods = methods();
    let jobs: Vec<(usize, usize, u64)> = (0..scenarios.len())
        .flat_map(|i| (0..methods.len()).flat_map(move |m| (0..seeds).map(move |k| (i, m, k))))
        .collect();
    let metrics = jobs
        .par_iter()
        .map(|&(i, m, k)| {
            let base = &scenarios[i];
            let s = Scenario {
                seed: base.seed + k,
                steps: steps.unwrap_or(base.steps),
                ..base.clone()
            };
            let run = (methods[m].run)(&s).and_then(|h| RunMetrics::of(&h, s.planner.confidence));
            progress.inc(1);
            run
        })
        .collect::<Result<Vec<_>>>()?;
    let mut out = String::from(
        "| scenario | method | final cost | cost at 1/8 of the run | settling step | collisions | disk hit rate |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (chunk, &(i, m, _)) in metrics
        .chunks(seeds.max(1) as usize)
        .zip(jobs.iter().step_by(seeds.max(1) as usize))
    {
        out += &method_row(&scenarios[i].name, methods[m].name, chunk);
        out.push('\n');
    }
    Ok(out)
}

/// One Markdown row of the comparison table.
fn method_row(scenario: &str, method: &str, runs: &[RunMetrics]) -> String {
    let col = |f: fn(&RunMetrics) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    let (finals, early, settle) = (
        col(|r| r.final_cost),
        col(|r| r.early_cost),
        col(|r| r.settling_step),
    );
    let (collisions, hits) = (col(|r| r.collisions), col(|r| r.hit_rate));
    format!(
        "| {scenario} | {method} | {:.3} ± {:.3} | {:.3} | {:.1} ± {:.1} | {:.2} ± {:.2} | {:.4} |",
        mean(&finals),
        sd(&finals),
        mean(&early),
        mean(&settle),
        sd(&settle),
        mean(&collisions),
        sd(&collisions),
        mean(&hits),
    )
}

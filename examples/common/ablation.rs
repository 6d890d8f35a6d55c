//! The ablation table of docs/results.md: both methods and variants of the proposed one over
//! the same seeds, summarised per variant.

use coverage_control::Result;
use coverage_control::sim::{History, Scenario};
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
    let mut out = String::from(
        "| variant | final cost | cost at 1/8 of the run | settling step | mean radius | mean bound | disk hit rate |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for v in variants() {
        let runs = (1..=seeds)
            .into_par_iter()
            .map(|seed| {
                let mut s = Scenario {
                    seed,
                    steps,
                    ..Scenario::paper()
                };
                (v.change)(&mut s);
                if v.lloyd {
                    s.run_lloyd()
                } else {
                    s.run_guaranteed()
                }
            })
            .collect::<Result<Vec<_>>>()?;
        out += &row(v.name, v.lloyd, &runs);
        out.push('\n');
    }
    Ok(out)
}

//! Running a scenario with both methods, and what a run is summarised to.

use coverage_control::Result;
use coverage_control::estimation::uncertainty_radius;
use coverage_control::planner::Planner;
use coverage_control::plot::Rgb;
use coverage_control::sim::{History, Scenario};
use indicatif::ProgressBar;
use serde::Serialize;

use super::record::{Recorder, Snapshot};

/// Relative band of `History::settling_step`: settled once the cost stays within 1 % of its
/// final value.
pub const SETTLING_BAND: f64 = 0.01;

/// The two methods compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Guaranteed Voronoi cells and momentum descent (the paper).
    Proposed,
    /// Lloyd's method on the point estimates (Cortés et al. 2004).
    Lloyd,
}

impl Method {
    /// Both, in the order tables and plots list them.
    pub const BOTH: [Method; 2] = [Method::Proposed, Method::Lloyd];

    /// A short key for files and CSV rows.
    pub fn key(self) -> &'static str {
        match self {
            Method::Proposed => "proposed",
            Method::Lloyd => "lloyd",
        }
    }

    /// The colour of its curves.
    pub fn color(self) -> Rgb {
        match self {
            Method::Proposed => Rgb::BLUE,
            Method::Lloyd => Rgb::RED,
        }
    }

    /// The cells its robots steer by: guaranteed for the proposed method, Voronoi for Lloyd.
    pub fn cell_name(self) -> &'static str {
        match self {
            Method::Proposed => "gV",
            Method::Lloyd => "V",
        }
    }

    /// The label in plot legends and tables.
    pub fn label(self) -> &'static str {
        match self {
            Method::Proposed => "proposed (gV + momentum)",
            Method::Lloyd => "Cortés 2004 (Lloyd)",
        }
    }
}

/// One method's run of a scenario.
#[derive(Debug, Clone)]
pub struct MethodRun {
    /// Which method.
    pub method: Method,
    /// What the simulator recorded.
    pub history: History,
    /// Per step, per robot: the filter's uncertainty radius at the scenario's confidence.
    pub radii: Vec<Vec<f64>>,
    /// Full reports every few steps (the last step is `history.final_reports`).
    pub snapshots: Vec<Snapshot>,
}

impl MethodRun {
    /// Mean uncertainty radius over the team, per step.
    pub fn mean_radii(&self) -> Vec<f64> {
        self.radii.iter().map(|r| mean(r.iter().copied())).collect()
    }

    /// Fraction of (robot, step) pairs whose true position lay within the radius of the
    /// robot's own filter around its estimate (for the proposed method: within its disk,
    /// unless the estimate was projected onto the region).
    pub fn hit_rate(&self) -> f64 {
        let mut hits = 0usize;
        let mut n = 0usize;
        for (s, radii) in self.history.steps.iter().zip(&self.radii) {
            for ((t, e), r) in s.true_poses.iter().zip(&s.estimated_poses).zip(radii) {
                hits += usize::from((t.xy() - e.xy()).norm() <= *r);
                n += 1;
            }
        }
        if n == 0 {
            f64::NAN
        } else {
            hits as f64 / n as f64
        }
    }

    /// The summary written to `summary.json`.
    pub fn summary(&self) -> MethodSummary {
        let h = &self.history;
        let radius = self.mean_radii();
        let bound = h.mean_bounds();
        MethodSummary {
            key: self.method.key(),
            label: self.method.label(),
            name: h.planner.clone(),
            final_cost: h.final_cost(),
            settling_step: h.settling_step(SETTLING_BAND),
            mean_uncertainty_radius: mean(radius.iter().copied()),
            mean_prop1_bound: mean(bound.iter().copied()),
            hit_rate: self.hit_rate(),
            true_cost: h.true_costs(),
            expected_cost: h.expected_costs(),
            uncertainty_radius: radius,
            prop1_bound: bound,
        }
    }
}

/// Mean of a sequence (0 for an empty one).
pub fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// Runs `scenario` with one method, keeping full reports every `snapshot_every` steps.
pub fn run_method(scenario: &Scenario, method: Method, snapshot_every: usize) -> Result<MethodRun> {
    run_method_shown(scenario, method, snapshot_every, &ProgressBar::hidden())
}

/// [`run_method`], advancing `progress` by one every step.
pub fn run_method_shown(
    scenario: &Scenario,
    method: Method,
    snapshot_every: usize,
    progress: &ProgressBar,
) -> Result<MethodRun> {
    let confidence = scenario.planner.confidence;
    let progress = progress.clone();
    match method {
        Method::Proposed => record(
            scenario,
            method,
            Recorder::new(scenario.guaranteed_planner()?, snapshot_every, progress),
            confidence,
        ),
        Method::Lloyd => record(
            scenario,
            method,
            Recorder::new(scenario.lloyd_planner()?, snapshot_every, progress),
            confidence,
        ),
    }
}

fn record<P: Planner>(
    scenario: &Scenario,
    method: Method,
    mut recorder: Recorder<P>,
    confidence: f64,
) -> Result<MethodRun> {
    let history = scenario.run_with(&mut recorder)?;
    // The filter's own radius for both methods: Lloyd partitions with zero-radius disks, but
    // its robots localise exactly like the proposed method's, so this is the number to compare.
    let radii = history
        .steps
        .iter()
        .map(|s| {
            s.pose_covariances
                .iter()
                .map(|c| uncertainty_radius(&c.fixed_view::<2, 2>(0, 0).into_owned(), confidence))
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(MethodRun {
        method,
        history,
        radii,
        snapshots: recorder.snapshots,
    })
}

/// Both methods on the same scenario and seed (so the same placement, landmarks and initial
/// estimates), one per core.
pub fn run_both(scenario: &Scenario, snapshot_every: usize) -> Result<[MethodRun; 2]> {
    run_both_shown(scenario, snapshot_every, &ProgressBar::hidden())
}

/// [`run_both`], advancing `progress` by one every step of either run.
pub fn run_both_shown(
    scenario: &Scenario,
    snapshot_every: usize,
    progress: &ProgressBar,
) -> Result<[MethodRun; 2]> {
    let (ours, lloyd) = rayon::join(
        || run_method_shown(scenario, Method::Proposed, snapshot_every, progress),
        || run_method_shown(scenario, Method::Lloyd, snapshot_every, progress),
    );
    Ok([ours?, lloyd?])
}

/// One method in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MethodSummary {
    /// `proposed` or `lloyd`.
    pub key: &'static str,
    /// The label of tables and plots.
    pub label: &'static str,
    /// The planner's own name.
    pub name: String,
    /// True coverage cost at the last step.
    pub final_cost: f64,
    /// First step from which the true cost stays within 1 % of its final value.
    pub settling_step: Option<usize>,
    /// Time average of `uncertainty_radius`.
    pub mean_uncertainty_radius: f64,
    /// Time average of `prop1_bound`.
    pub mean_prop1_bound: f64,
    /// See [`MethodRun::hit_rate`].
    pub hit_rate: f64,
    /// True coverage cost per step (true positions, true Voronoi cells).
    pub true_cost: Vec<f64>,
    /// The planner's own cost estimate per step.
    pub expected_cost: Vec<f64>,
    /// Mean uncertainty radius over the team per step.
    pub uncertainty_radius: Vec<f64>,
    /// Mean Proposition 1 bound over the team per step (0 for Lloyd, which assumes exact
    /// positions).
    pub prop1_bound: Vec<f64>,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// Its seed.
    pub seed: u64,
    /// Number of steps.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// Team size.
    pub robots: usize,
    /// Confidence of the uncertainty radii.
    pub confidence: f64,
    /// One entry per method.
    pub methods: Vec<MethodSummary>,
}

impl Summary {
    /// The summary of `runs` of `scenario`.
    pub fn new(scenario: &Scenario, runs: &[MethodRun]) -> Self {
        Self {
            scenario: scenario.name.clone(),
            seed: scenario.seed,
            steps: scenario.steps,
            dt: scenario.dt,
            robots: runs
                .first()
                .and_then(|r| r.history.steps.first())
                .map_or(0, |s| s.true_poses.len()),
            confidence: scenario.planner.confidence,
            methods: runs.iter().map(MethodRun::summary).collect(),
        }
    }

    /// The table the examples print.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:<26} {:>11} {:>10} {:>13} {:>12}\n",
            "method", "final cost", "settles at", "mean radius", "mean bound"
        );
        for m in &self.methods {
            let settle = m
                .settling_step
                .map_or_else(|| "never".to_owned(), |k| k.to_string());
            out += &format!(
                "{:<26} {:>11.3} {:>10} {:>13.4} {:>12.4}\n",
                m.label, m.final_cost, settle, m.mean_uncertainty_radius, m.mean_prop1_bound
            );
        }
        out
    }
}

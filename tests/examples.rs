//! Runs every example's logic on small scenarios, so that none can rot: the shared code in
//! `examples/common/` (paper, scenario, Monte Carlo, animation, ablation), the quickstart loop
//! and the partition picture.

#[path = "../examples/common/mod.rs"]
mod common;

#[allow(dead_code)]
#[path = "../examples/quickstart.rs"]
mod quickstart;

#[allow(dead_code)]
#[path = "../examples/partition.rs"]
mod partition;

use std::path::{Path, PathBuf};

use common::runs::{Method, run_both, run_method};
use coverage_control::control::TrackerLimits;
use coverage_control::estimation::MotionModel;
use coverage_control::plot::AnimationOptions;
use coverage_control::sim::{DensitySpec, Scenario};
use indicatif::ProgressBar;
use serde_json::Value;

type TestResult = Result<(), Box<dyn std::error::Error>>;

const TINY_STEPS: usize = 30;

/// The paper's scenario cut to 4 robots and 30 steps.
fn tiny() -> Scenario {
    let mut s = Scenario::paper();
    s.name = "tiny".into();
    s.steps = TINY_STEPS;
    s.robots.count = 4;
    s
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        text.len() > 200 && (text.starts_with("<svg") || text.starts_with("<?xml")),
        "{} is not an SVG file",
        path.display()
    );
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} is cut short",
        path.display()
    );
}

#[test]
fn paper_toml_is_the_paper_scenario() -> TestResult {
    assert_eq!(
        common::load_scenario(&shipped("paper.toml"))?,
        Scenario::paper()
    );
    Ok(())
}

#[test]
fn shipped_scenarios_say_what_their_names_say() -> TestResult {
    let mixture = common::load_scenario(&shipped("mixture.toml"))?;
    assert!(
        matches!(&mixture.density, DensitySpec::Mixture { components } if components.len() >= 2)
    );
    let large = common::load_scenario(&shipped("large_team.toml"))?;
    assert!(large.robots.count >= 100);
    let sparse = common::load_scenario(&shipped("sparse_landmarks.toml"))?;
    let paper = Scenario::paper();
    assert!(sparse.landmark_positions()?.len() < paper.landmark_positions()?.len() / 2);
    assert!(sparse.sensor.max_range < paper.sensor.max_range);
    // Half the team with five times the odometry noise and no sensor.
    let mixed = common::load_scenario(&shipped("heterogeneous.toml"))?;
    let profiles = mixed.robot_profiles()?;
    let blind: Vec<_> = profiles.iter().filter(|p| p.sensor.is_none()).collect();
    assert_eq!(2 * blind.len(), profiles.len());
    let q = paper.motion()?.control_noise();
    assert!(
        blind
            .iter()
            .all(|p| (p.motion.control_noise() - q * 25.0).norm() <= 1e-12 * q.norm())
    );
    // At least 40 robots of 0.15 m in the paper's region.
    let crowded = common::load_scenario(&shipped("crowded.toml"))?;
    assert!(crowded.team_size() >= 40);
    assert_eq!(crowded.region, paper.region);
    assert!(
        crowded
            .robot_bodies()?
            .iter()
            .all(|b| b.body_radius == 0.15)
    );
    Ok(())
}

/// Every shipped file runs with both methods (a few steps of each).
#[test]
fn shipped_scenarios_run() -> TestResult {
    for name in [
        "paper.toml",
        "mixture.toml",
        "large_team.toml",
        "sparse_landmarks.toml",
        "heterogeneous.toml",
        "crowded.toml",
    ] {
        let mut s = common::load_scenario(&shipped(name))?;
        s.steps = 3;
        let [ours, lloyd] = run_both(&s, 0)?;
        assert_eq!(ours.history.steps.len(), 3, "{name}");
        assert_eq!(lloyd.history.steps.len(), 3, "{name}");
    }
    Ok(())
}

#[test]
fn a_bad_file_is_an_error_naming_the_field() -> TestResult {
    let dir = tempfile::tempdir()?;
    let cases = [
        ("[sensor]\nmax_range = -1.0\n", "sensor.max_range"),
        ("[robots]\ncuont = 3\n", "cuont"),
        ("steps = \"many\"\n", "steps"),
    ];
    for (k, (text, field)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&path, text)?;
        let message = match common::load_scenario(&path) {
            Ok(_) => panic!("{text:?} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(message.contains(field), "{message:?} does not name {field}");
        assert!(
            message.contains(&*path.to_string_lossy()),
            "{message:?} does not name the file"
        );
    }
    let missing = dir.path().join("missing.toml");
    assert!(common::load_scenario(&missing).is_err());
    Ok(())
}

/// The paper and scenario examples' work: figures and a summary.json with every field.
#[test]
fn report_writes_figures_and_summary() -> TestResult {
    let dir = tempfile::tempdir()?;
    let report = common::run_and_report(&tiny(), dir.path(), &ProgressBar::hidden())?;
    for name in [
        "cost_comparison.svg",
        "density_cost.svg",
        "paths_proposed.svg",
        "paths_lloyd.svg",
    ] {
        let path = dir.path().join(name);
        assert!(report.files.contains(&path), "{name} not reported");
        assert_svg(&path);
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json"))?)?;
    assert_eq!(json["steps"], TINY_STEPS);
    let methods = json["methods"]
        .as_array()
        .ok_or("methods is not an array")?;
    assert_eq!(methods.len(), 2);
    for m in methods {
        assert!(m["name"].is_string());
        for series in [
            "true_cost",
            "expected_cost",
            "uncertainty_radius",
            "prop1_bound",
        ] {
            let values = m[series].as_array().ok_or(series)?;
            assert_eq!(values.len(), TINY_STEPS, "{series}");
            assert!(
                values
                    .iter()
                    .all(|v| v.as_f64().is_some_and(f64::is_finite)),
                "{series}"
            );
        }
        let costs = m["true_cost"].as_array().ok_or("true_cost")?;
        assert_eq!(
            m["final_cost"].as_f64(),
            costs.last().and_then(Value::as_f64)
        );
        let settle = m["settling_step"].as_u64().ok_or("settling_step")? as usize;
        assert!(settle < TINY_STEPS);
        // Settled: every later cost is within the 1 % band of the final one.
        let last = costs[TINY_STEPS - 1].as_f64().ok_or("cost")?;
        assert!(
            costs[settle..]
                .iter()
                .all(|c| (c.as_f64().unwrap_or(f64::NAN) - last).abs() <= 0.01 * last)
        );
        assert!(
            m["mean_uncertainty_radius"]
                .as_f64()
                .is_some_and(|r| r > 0.0)
        );
        assert!(m["mean_prop1_bound"].as_f64().is_some_and(|b| b >= 0.0));
    }
    let lloyd = methods
        .iter()
        .find(|m| m["key"] == "lloyd")
        .ok_or("no lloyd")?;
    assert_eq!(lloyd["mean_prop1_bound"].as_f64(), Some(0.0));
    let table = report.summary.table();
    assert_eq!(table.lines().count(), 3, "{table}");
    Ok(())
}

/// The recorder's filter radii are the proposed method's disk radii, and its snapshots fall
/// where asked.
#[test]
fn recorded_radii_are_the_disk_radii() -> TestResult {
    let [ours, lloyd] = run_both(&tiny(), 7)?;
    for (k, (step, radii)) in ours.history.steps.iter().zip(&ours.radii).enumerate() {
        for (disk, r) in step.disks.iter().zip(radii) {
            assert!((disk.radius() - r).abs() <= 1e-9 * r.max(1e-12), "step {k}");
        }
    }
    assert_eq!(ours.radii.len(), TINY_STEPS);
    let steps: Vec<usize> = lloyd.snapshots.iter().map(|s| s.step).collect();
    assert_eq!(steps, vec![0, 7, 14, 21, 28]);
    // Lloyd partitions with zero-radius disks, but its filters are uncertain all the same.
    assert!(lloyd.radii.iter().flatten().all(|&r| r > 0.0));
    assert!((0.0..=1.0).contains(&ours.hit_rate()));
    Ok(())
}

#[test]
fn monte_carlo_writes_csv_plot_and_summary() -> TestResult {
    let dir = tempfile::tempdir()?;
    let seeds = 3;
    let study = common::monte_carlo::run_seeds(&tiny(), 1, seeds, &ProgressBar::hidden());
    let summary = study.write(dir.path(), &tiny())?;
    let failed: std::collections::BTreeSet<u64> = study.failures.iter().map(|f| f.seed).collect();
    let good = seeds - failed.len();
    assert_eq!(summary.seeds, good);

    let mut csv = csv::Reader::from_path(dir.path().join("seeds.csv"))?;
    let header: Vec<String> = csv.headers()?.iter().map(str::to_owned).collect();
    assert_eq!(
        header,
        [
            "seed",
            "method",
            "final_cost",
            "settling_step",
            "mean_radius",
            "mean_bound",
            "disk_hit_rate"
        ]
    );
    let rows: Vec<csv::StringRecord> = csv.records().collect::<Result<_, _>>()?;
    assert_eq!(rows.len(), 2 * good);
    for row in &rows {
        let cost: f64 = row[2].parse()?;
        let hit: f64 = row[6].parse()?;
        assert!(cost.is_finite() && cost > 0.0);
        assert!((0.0..=1.0).contains(&hit));
    }
    assert_eq!(
        dir.path().join("failures.csv").exists(),
        !study.failures.is_empty()
    );
    assert_svg(&dir.path().join("cost_band.svg"));
    let json: Value = serde_json::from_str(&std::fs::read_to_string(
        dir.path().join("monte_carlo.json"),
    )?)?;
    for key in ["proposed_settles_faster", "proposed_ends_lower"] {
        assert!(
            json[key].as_f64().is_some_and(|f| (0.0..=1.0).contains(&f)),
            "{key}"
        );
    }
    Ok(())
}

#[test]
fn animation_writes_frames_and_gif() -> TestResult {
    let dir = tempfile::tempdir()?;
    let scenario = tiny();
    let run = run_method(&scenario, Method::Proposed, 10)?;
    let files = common::animation::write_animation(
        dir.path(),
        &scenario,
        &run,
        true,
        &AnimationOptions {
            gif_width: 200,
            ..AnimationOptions::default()
        },
        &ProgressBar::hidden(),
    )?;
    let frames: Vec<&PathBuf> = files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
        .collect();
    // Steps 0, 10, 20 and the last one, 29.
    assert_eq!(frames.len(), 4);
    for f in frames {
        assert_svg(f);
    }
    let gif = std::fs::read(dir.path().join("animation.gif"))?;
    assert!(gif.starts_with(b"GIF89a") && gif.len() > 1000);
    // The logical screen width (bytes 6–7, little-endian): the map's 200 px and the margin of 20.
    assert_eq!(u16::from_le_bytes([gif[6], gif[7]]), 220);
    Ok(())
}

#[test]
fn quickstart_loop_covers() -> coverage_control::Result<()> {
    let (costs, last) = quickstart::run(60)?;
    assert_eq!(costs.len(), 60);
    assert!(costs[59] < costs[0], "cost {} → {}", costs[0], costs[59]);
    assert_eq!(last.reports.len(), 3);
    let limit = TrackerLimits::default().max_speed;
    assert!(
        last.commands
            .iter()
            .all(|c| c.linear.abs() <= limit + 1e-12)
    );
    // With landmarks in view the filters stay confident.
    assert!(
        last.reports
            .iter()
            .all(|r| r.disk.radius() > 0.0 && r.disk.radius() < 0.5)
    );
    Ok(())
}

#[test]
fn ablation_table_has_a_row_per_variant() -> TestResult {
    let table = common::ablation::table(2, 12)?;
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 2 + common::ablation::variants().len());
    assert!(rows[2].starts_with("| proposed (defaults) | "));
    // Lloyd computes no disks, so its uncertainty columns are blank.
    assert!(rows[3].ends_with("| — | — | — |"));
    Ok(())
}

#[test]
fn methods_table_has_a_row_per_scenario_and_method() -> TestResult {
    let mut mixed = common::load_scenario(&shipped("heterogeneous.toml"))?;
    mixed.robots.count = 4;
    mixed.groups[0].count = 2;
    let scenarios = [tiny(), mixed];
    let table = common::ablation::methods_table(&scenarios, 2, Some(12), &ProgressBar::hidden())?;
    let rows: Vec<&str> = table.lines().collect();
    let methods = common::ablation::methods();
    assert_eq!(rows.len(), 2 + scenarios.len() * methods.len());
    assert!(rows[2].starts_with("| tiny | Lloyd on the estimates | "));
    assert!(
        rows.last()
            .unwrap_or(&"")
            .starts_with("| heterogeneous | Lloyd on the true")
    );
    // The oracle's robots are exactly where it thinks: every disk holds its robot.
    assert!(rows.last().unwrap_or(&"").ends_with("| 1.0000 |"));
    Ok(())
}

#[test]
fn partition_picture_is_drawn() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = partition::draw(dir.path())?;
    assert_eq!(path, dir.path().join("partition.svg"));
    assert_svg(&path);
    Ok(())
}

#[allow(dead_code)]
#[path = "../examples/team/main.rs"]
mod team;

/// The team example over the memory transport: with every message delivered at once the
/// separate agents end where the one-process planner ends and the summary is written; with
/// 0.1 s delay and 20 % loss the run goes through, reports its gV ⊆ V rate, and keeps it.
#[test]
fn team_example_reproduces_the_one_process_planner_and_survives_delay_and_loss() -> TestResult {
    use team::run::{TeamOptions, contained, distributed, run_seeds};

    let scenario = tiny();
    let exact = team::run::TeamOptions::default();
    let dir = tempfile::tempdir()?;
    let summary = run_seeds(&scenario, &exact, 1, &ProgressBar::hidden())?;
    let path = summary.write(dir.path())?;
    let reference = scenario.run_guaranteed()?.final_cost();
    let run = &summary.runs[0];
    assert!(
        (run.agents.final_cost - reference).abs() <= 1e-9 * reference,
        "agents {} against one process {reference}",
        run.agents.final_cost
    );
    assert_eq!(run.one_process.final_cost, reference);
    assert!(run.max_step_cost_difference <= 1e-9 * reference);
    assert_eq!(run.messages.delivered, run.messages.copies);
    let json: Value = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let agents = &json["runs"][0]["agents"];
    assert_eq!(
        agents["true_cost"].as_array().map(Vec::len),
        Some(TINY_STEPS)
    );
    for key in [
        "final_cost",
        "disk_hit_rate",
        "gv_in_v_rate",
        "neighbour_age_mean",
    ] {
        assert!(agents[key].as_f64().is_some_and(f64::is_finite), "{key}");
    }
    assert!(json["runs"][0]["one_process"]["final_cost"].is_f64());
    assert!(json["runs"][0]["messages"]["published"].is_u64());

    let impaired = TeamOptions {
        delay: 0.1,
        loss: 0.2,
        ..TeamOptions::default()
    };
    let run = distributed(&scenario, &impaired)?;
    assert_eq!(run.history.steps.len(), TINY_STEPS);
    let rate = run.checks.gv_in_v_rate();
    assert!(rate >= 0.97, "gV ⊆ V held in {rate} of robot-steps");
    let m = run.messages.ok_or("no message counts")?;
    assert!(m.lost > 0 && m.delivered < m.copies);
    assert_eq!(
        m.delivered + m.lost + m.out_of_range + m.in_flight_at_end + m.never_arrived,
        m.copies
    );
    assert!(run.checks.mean_age() > 0.0);
    // The same run twice is the same run.
    let again = distributed(&scenario, &impaired)?;
    assert_eq!(again.history.final_cost(), run.history.final_cost());

    // The containment check itself: a cell lies in itself, not in its neighbour's.
    let cells = coverage_control::geometry::voronoi_cells(
        &scenario.region()?,
        &scenario.world()?.positions(),
    )?;
    assert!(contained(&cells[0], &cells[0]));
    assert!(!contained(&cells[0], &cells[1]));
    Ok(())
}

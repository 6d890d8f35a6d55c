//! The figures of `coverage_control::plot` are well-formed SVG with the elements their inputs
//! call for, the GIF decodes to one frame per `Frame`, and bad options or paths are errors
//! that write nothing.

use std::path::Path;

use coverage_control::Error;
use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner};
use coverage_control::plot::{
    self, AnimationOptions, CellsOptions, CostOptions, DensityCostOptions, GifAnimation,
    PathsOptions,
};
use coverage_control::sim::{History, Scenario};
use nalgebra::Point2;

type TestResult = Result<(), Box<dyn std::error::Error>>;

const ROBOTS: usize = 5;
const STEPS: usize = 24;

fn scenario() -> Scenario {
    let mut s = Scenario {
        steps: STEPS,
        ..Scenario::paper()
    };
    s.robots.count = ROBOTS;
    s
}

fn runs() -> coverage_control::Result<(Scenario, History, History)> {
    let s = scenario();
    let ours = s.run_guaranteed()?;
    let lloyd = s.run_lloyd()?;
    Ok((s, ours, lloyd))
}

/// The text of an SVG file, after checking that it is one document, opened and closed.
fn svg(path: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path)?;
    assert!(
        text.starts_with("<svg"),
        "{} does not open an <svg>",
        path.display()
    );
    assert_eq!(text.matches("<svg").count(), 1);
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} is cut short",
        path.display()
    );
    Ok(text)
}

/// How many elements of `text` start with `<tag` and contain every one of `attributes`.
fn count(text: &str, tag: &str, attributes: &[&str]) -> usize {
    text.split('<')
        .filter(|e| e.starts_with(tag) && e[tag.len()..].starts_with([' ', '/', '>']))
        .filter(|e| {
            let head = e.split('>').next().unwrap_or("");
            attributes.iter().all(|a| head.contains(a))
        })
        .count()
}

/// The trimmed contents of the `<text>` elements of `text`.
fn texts(text: &str) -> Vec<&str> {
    text.split("<text")
        .skip(1)
        .filter_map(|e| {
            e.split_once('>')
                .and_then(|(_, rest)| rest.split_once("</text>"))
        })
        .map(|(content, _)| content.trim())
        .collect()
}

/// Whether some `<text>` element of `text` reads `label`.
fn has_text(text: &str, label: &str) -> bool {
    texts(text).contains(&label)
}

#[test]
fn costs_draw_one_curve_and_one_settling_mark_per_run() -> TestResult {
    let (_, ours, lloyd) = runs()?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("costs.svg");
    let options = CostOptions::default();
    plot::costs(&path, &[("ours", &ours), ("lloyd", &lloyd)], &options)?;
    let text = svg(&path)?;
    let settled = [&ours, &lloyd]
        .iter()
        .filter(|h| h.settling_step(0.01).is_some())
        .count();
    assert_eq!(count(&text, "circle", &[]), settled);
    // The curve and its legend swatch, each in the run's colour, at width 2.
    for color in ["#1F77B4", "#D62728"] {
        let stroke = format!("stroke=\"{color}\"");
        assert_eq!(count(&text, "polyline", &[&stroke]), 2, "{color}");
    }
    assert!(has_text(&text, "ours") && has_text(&text, "lloyd"));

    let none = CostOptions {
        settling_band: None,
        ..CostOptions::default()
    };
    plot::costs(&path, &[("ours", &ours)], &none)?;
    assert_eq!(count(&svg(&path)?, "circle", &[]), 0);
    Ok(())
}

#[test]
fn cost_bands_draw_one_band_per_method() -> TestResult {
    let curves = [
        vec![vec![3.0, 2.0, 1.0], vec![4.0, 2.5, 1.5]],
        vec![vec![3.0, 2.8, 2.6]],
    ];
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("band.svg");
    let bands = [("a", &curves[0][..]), ("b", &curves[1][..])];
    plot::cost_bands(&path, &bands, &CostOptions::default())?;
    let text = svg(&path)?;
    assert_eq!(count(&text, "polygon", &[]), 2);
    assert!(has_text(&text, "a (mean ± 1 sd)") && has_text(&text, "b (mean ± 1 sd)"));
    Ok(())
}

#[test]
fn density_map_has_a_square_per_grid_cell_inside_the_region() -> TestResult {
    let (s, ours, _) = runs()?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("density.svg");
    let region = s.region()?;
    let density = s.density()?;
    let grid = 12;
    let options = DensityCostOptions {
        grid,
        ..DensityCostOptions::default()
    };
    plot::density_and_costs(&path, &ours, &region, &*density, &options)?;
    let text = svg(&path)?;
    // The paper's region is a rectangle, so every square's centre is inside; three more
    // <rect>s are the background and the legend's fill and border.
    assert_eq!(count(&text, "rect", &["stroke=\"none\""]), grid * grid + 2);
    assert_eq!(count(&text, "rect", &[]), grid * grid + 3);
    // The final positions, as white dots.
    assert_eq!(count(&text, "circle", &["fill=\"#FFFFFF\""]), ROBOTS);
    Ok(())
}

#[test]
fn paths_draw_a_start_and_end_per_robot_and_every_cell_and_landmark() -> TestResult {
    let (s, ours, lloyd) = runs()?;
    let dir = tempfile::tempdir()?;
    let region = s.region()?;
    let landmarks = s.landmark_positions()?;
    for (name, history) in [("gV", &ours), ("V", &lloyd)] {
        let path = dir.path().join(format!("paths_{name}.svg"));
        plot::paths(
            &path,
            history,
            &region,
            &landmarks,
            &PathsOptions::default(),
        )?;
        let text = svg(&path)?;
        // Rings at the start, dots at the end, and three rings in the legend.
        assert_eq!(
            count(&text, "circle", &["r=\"4\"", "fill=\"none\""]),
            ROBOTS
        );
        assert_eq!(
            count(&text, "circle", &["r=\"4\"", "stroke=\"none\""]),
            ROBOTS
        );
        assert_eq!(count(&text, "circle", &[]), 2 * ROBOTS + 3);
        // Filled cells, landmark triangles and the legend's triangle.
        let cells = history
            .final_reports
            .iter()
            .filter(|r| !r.cell.is_empty())
            .count();
        assert_eq!(count(&text, "polygon", &[]), cells + landmarks.len() + 1);
        assert!(has_text(&text, &format!("final {name} cell")), "{name}");
        assert_eq!(has_text(&text, "final dgV cell"), name == "gV");
    }
    Ok(())
}

#[test]
fn paths_draw_an_ellipse_per_robot_at_each_chosen_step() -> TestResult {
    let (s, ours, _) = runs()?;
    let dir = tempfile::tempdir()?;
    let (region, landmarks) = (s.region()?, s.landmark_positions()?);
    let path = dir.path().join("paths.svg");
    let thick = |every| -> Result<usize, Box<dyn std::error::Error>> {
        let options = PathsOptions {
            ellipse_every: every,
            ..PathsOptions::default()
        };
        plot::paths(&path, &ours, &region, &landmarks, &options)?;
        let text = svg(&path)?;
        Ok(count(&text, "polyline", &["stroke-width=\"1\""]))
    };
    // Each extra ellipse step adds one thin outline per robot.
    let (none, every_8) = (thick(0)?, thick(8)?);
    assert_eq!(every_8 - none, ROBOTS * STEPS.div_ceil(8));
    Ok(())
}

#[test]
fn cells_draw_every_panel_cell_and_disk() -> TestResult {
    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(6.0, 4.0))?;
    let disks = [
        Disk::new(Point2::new(1.0, 1.0), 0.4)?,
        Disk::new(Point2::new(4.5, 1.2), 0.2)?,
        Disk::new(Point2::new(3.0, 3.0), 0.0)?,
    ];
    let centres: Vec<_> = disks.iter().map(Disk::center).collect();
    let mut partitioner = Partitioner::new();
    let v = partitioner.voronoi_cells(&region, &centres)?;
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    partitioner.guaranteed_and_dual_cells_into(&region, &disks, 1e-3, &mut gv, &mut dgv)?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("cells.svg");
    let panels = [("V", &v[..]), ("gV", &gv[..]), ("dgV", &dgv[..])];
    let options = CellsOptions {
        title: Some("three robots".into()),
        ..CellsOptions::default()
    };
    plot::cells(&path, &region, &panels, &disks, &options)?;
    let text = svg(&path)?;
    let filled: usize = panels
        .iter()
        .map(|(_, c)| c.iter().filter(|c| !c.is_empty()).count())
        .sum();
    // The shaded region of each panel, then the cells.
    assert_eq!(count(&text, "polygon", &[]), panels.len() + filled);
    // A centre dot per disk on every panel.
    assert_eq!(count(&text, "circle", &[]), panels.len() * disks.len());
    for label in ["V", "gV", "dgV", "three robots"] {
        assert!(has_text(&text, label), "{label}");
    }
    Ok(())
}

#[test]
fn frames_are_every_kth_step_and_the_last() -> TestResult {
    let (_, ours, _) = runs()?;
    let steps: Vec<usize> = plot::frames(&ours, 10).iter().map(|f| f.step).collect();
    assert_eq!(steps, [0, 10, 20, STEPS - 1]);
    let steps: Vec<usize> = plot::frames(&ours, 1).iter().map(|f| f.step).collect();
    assert_eq!(steps, (0..STEPS).collect::<Vec<_>>());
    let last = plot::frames(&ours, 0);
    assert_eq!(last.len(), 1);
    assert_eq!(last[0].step, STEPS - 1);
    assert_eq!(last[0].reports.len(), ROBOTS);
    assert!((last[0].time - (STEPS - 1) as f64 * ours.dt).abs() < 1e-12);
    // Only the last frame has cells: a History keeps no earlier ones.
    assert!(
        plot::frames(&ours, 10)[..3]
            .iter()
            .all(|f| f.reports.is_empty())
    );
    let empty = History {
        steps: Vec::new(),
        ..ours.clone()
    };
    assert!(plot::frames(&empty, 5).is_empty());
    Ok(())
}

#[test]
fn gif_has_one_frame_per_frame_given() -> TestResult {
    let (s, ours, _) = runs()?;
    let (region, landmarks) = (s.region()?, s.landmark_positions()?);
    let frames = plot::frames(&ours, 7);
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("run.gif");
    let options = AnimationOptions {
        delay_ms: 250,
        ..AnimationOptions::default()
    };
    plot::animation_gif(&path, &region, &landmarks, &frames, &options)?;
    let mut decoder = gif::DecodeOptions::new().read_info(std::fs::File::open(&path)?)?;
    let mut decoded = 0;
    while let Some(frame) = decoder.read_next_frame()? {
        assert_eq!(frame.delay, 25);
        decoded += 1;
    }
    assert_eq!(decoded, frames.len());
    assert_eq!(decoded, 5); // steps 0, 7, 14, 21 and 23

    let svg_path = dir.path().join("frame.svg");
    let options = AnimationOptions {
        title: "ours".into(),
        ..AnimationOptions::default()
    };
    plot::frame_svg(&svg_path, &region, &landmarks, &frames[4], &options)?;
    let text = svg(&svg_path)?;
    assert!(
        has_text(&text, "ours — step 23 (t = 2.3 s)"),
        "{:?}",
        texts(&text)
    );
    // The true positions, one dot each.
    assert_eq!(count(&text, "circle", &[]), ROBOTS);
    Ok(())
}

#[test]
fn bad_options_and_paths_are_errors_that_write_nothing() -> TestResult {
    let (s, ours, _) = runs()?;
    let (region, landmarks) = (s.region()?, s.landmark_positions()?);
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("never.svg");

    let tiny = CostOptions {
        size: (10, 560),
        ..CostOptions::default()
    };
    let e = plot::costs(&path, &[("ours", &ours)], &tiny).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { ref name, .. } if name.contains("width")));
    let nan_band = CostOptions {
        settling_band: Some(f64::NAN),
        ..CostOptions::default()
    };
    assert!(plot::costs(&path, &[("ours", &ours)], &nan_band).is_err());
    let bad_confidence = PathsOptions {
        confidence: 1.0,
        ..PathsOptions::default()
    };
    assert!(plot::paths(&path, &ours, &region, &landmarks, &bad_confidence).is_err());
    let no_room = DensityCostOptions {
        map_width: 5000,
        ..DensityCostOptions::default()
    };
    let density = s.density()?;
    assert!(plot::density_and_costs(&path, &ours, &region, &*density, &no_room).is_err());
    assert!(!path.exists());

    // A folder that does not exist: the error names the file.
    let missing = dir.path().join("no such folder").join("costs.svg");
    let e = plot::costs(&missing, &[("ours", &ours)], &CostOptions::default()).unwrap_err();
    match e {
        Error::Plot { path, .. } => assert!(path.contains("no such folder")),
        other => panic!("expected Error::Plot, got {other:?}"),
    }

    let gif_path = dir.path().join("never.gif");
    let options = AnimationOptions::default();
    let e = plot::animation_gif(&gif_path, &region, &landmarks, &[], &options).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { ref name, .. } if name == "frames"));
    let long = AnimationOptions {
        delay_ms: 1_000_000,
        ..AnimationOptions::default()
    };
    assert!(GifAnimation::new(&gif_path, &region, &landmarks, &long).is_err());
    assert!(!gif_path.exists());
    Ok(())
}

/// Costs that are NaN, infinite or near `f64::MAX` still give a figure (the finite ones
/// set the axis), not a panic.
#[test]
fn extreme_costs_still_draw() -> TestResult {
    let (_, ours, _) = runs()?;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("extreme.svg");
    let patterns = [
        [f64::NAN, f64::INFINITY, 1.0],
        [f64::MAX, 0.0, f64::MAX],
        [-f64::MAX, f64::MAX, 0.0],
        [1e20, 1e20, 1e20],
        [f64::NAN, f64::NAN, f64::NAN],
    ];
    for pattern in patterns {
        let mut h = ours.clone();
        for (k, s) in h.steps.iter_mut().enumerate() {
            s.true_cost = pattern[k % 3];
            s.expected_cost = pattern[(k + 1) % 3];
        }
        plot::costs(&path, &[("extreme", &h)], &CostOptions::default())?;
        svg(&path)?;
        let curves: Vec<Vec<f64>> = vec![h.true_costs(), h.expected_costs()];
        plot::cost_bands(&path, &[("extreme", &curves[..])], &CostOptions::default())?;
        svg(&path)?;
    }
    Ok(())
}

/// Estimates and covariances that are NaN or huge draw no ellipse for that robot, and the
/// figure is still written.
#[test]
fn extreme_estimates_still_draw() -> TestResult {
    let (s, mut ours, _) = runs()?;
    let (region, landmarks) = (s.region()?, s.landmark_positions()?);
    for (k, step) in ours.steps.iter_mut().enumerate() {
        step.pose_covariances[0] *= if k % 2 == 0 { f64::NAN } else { 1e300 };
        step.estimated_poses[1].x = f64::INFINITY;
    }
    ours.final_reports[0].pose_covariance *= f64::NAN;
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("paths.svg");
    plot::paths(&path, &ours, &region, &landmarks, &PathsOptions::default())?;
    svg(&path)?;
    Ok(())
}

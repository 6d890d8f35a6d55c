//! A run's paths with their confidence ellipses and final cells.

use std::path::Path;

use nalgebra::{Matrix3, Point2, Vector3};
use plotters::prelude::*;

use super::{
    Mark, check_side, draw_cell, draw_dashed_outline, draw_region, ellipse, region_ranges,
    region_size, robot_color, side_legend, write_svg,
};
use crate::error::Result;
use crate::estimation::chi_squared_2_quantile;
use crate::geometry::ConvexPolygon;
use crate::sim::History;

/// The team's pose estimates and their covariances at one step.
type Estimates<'a> = (&'a [Vector3<f64>], &'a [Matrix3<f64>]);

/// How [`paths`] looks.
#[derive(Debug, Clone, PartialEq)]
pub struct PathsOptions {
    /// Width of the map in pixels (100–10,000); the height follows the region's aspect.
    pub width: u32,
    /// Width of the legend beside the map, in pixels (0–10,000).
    pub legend_width: u32,
    /// The caption; `None`: "paths and final … cells".
    pub title: Option<String>,
    /// What the filled cells are called in the caption and legend; `None`: "gV" if the
    /// final reports carry dual-guaranteed cells (the proposed method), else "V" (Lloyd).
    pub cell_name: Option<String>,
    /// Probability $p$ of the ellipses $\lbrace q : (q-\mu)^\top \Sigma^{-1} (q-\mu) \le \chi^2_2(p)\rbrace$,
    /// in (0, 1); normally the planner's disk confidence.
    pub confidence: f64,
    /// Thin ellipses every this many steps from step 0 (0: none); the last step's are thick.
    pub ellipse_every: usize,
}

impl Default for PathsOptions {
    fn default() -> Self {
        Self {
            width: 700,
            legend_width: 250,
            title: None,
            cell_name: None,
            confidence: 0.99,
            ellipse_every: 10,
        }
    }
}

/// Each robot's true path (solid) and estimated path (dashed), its start (ring) and end (dot),
/// the confidence ellipses of its position estimate along the way (thin) and at the last step
/// (thick), the landmarks (triangles), and the final cells: the cell each robot steered by,
/// filled, and its dual-guaranteed cell dashed where the planner computed one. A legend sits
/// beside the map.
///
/// ```
/// use coverage_control::plot::{PathsOptions, paths};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 15, ..Scenario::paper() };
/// scenario.robots.count = 4;
/// let history = scenario.run_guaranteed()?;
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("paths.svg");
/// let options = PathsOptions { confidence: scenario.planner.confidence, ..PathsOptions::default() };
/// paths(&path, &history, &scenario.region()?, &scenario.landmark_positions()?, &options)?;
/// let svg = std::fs::read_to_string(&path)?;
/// assert!(svg.contains("final gV cell"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`](crate::Error::InvalidParameter) for a width outside its range
/// or a confidence outside (0, 1); [`Error::Plot`](crate::Error::Plot) if the file cannot be
/// written.
pub fn paths(
    path: impl AsRef<Path>,
    history: &History,
    region: &ConvexPolygon,
    landmarks: &[Point2<f64>],
    options: &PathsOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_side("width", options.width, 100)?;
    check_side("legend_width", options.legend_width, 0)?;
    let k = chi_squared_2_quantile(options.confidence)?;
    let reports = &history.final_reports;
    let has_outer = reports.iter().any(|r| r.outer_cell.is_some());
    let cell_name = options
        .cell_name
        .clone()
        .unwrap_or_else(|| if has_outer { "gV" } else { "V" }.to_owned());
    let title = options
        .title
        .clone()
        .unwrap_or_else(|| format!("paths and final {cell_name} cells"));
    let (xr, yr) = region_ranges(region);
    let size = region_size(region, options.width, (60 + options.legend_width, 70));
    let robots = reports
        .len()
        .max(history.steps.first().map_or(0, |s| s.true_poses.len()));
    // Ellipses along the way from the recorded estimates, then the last step's from the
    // final reports (the same estimates, drawn thicker).
    let along: Vec<Estimates<'_>> = match options.ellipse_every {
        0 => Vec::new(),
        every => history
            .steps
            .iter()
            .step_by(every)
            .map(|s| (&s.estimated_poses[..], &s.pose_covariances[..]))
            .collect(),
    };
    let last: (Vec<_>, Vec<_>) = reports.iter().map(|r| (r.pose, r.pose_covariance)).unzip();
    write_svg(path, size, |root| {
        root.fill(&WHITE)?;
        let (map, legend) = root.split_horizontally(size.0 - options.legend_width);
        let mut chart = ChartBuilder::on(&map)
            .caption(&title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(xr, yr)?;
        chart.configure_mesh().disable_mesh().draw()?;
        draw_region(&mut chart, region)?;

        for (i, r) in reports.iter().enumerate() {
            let c = robot_color(i);
            draw_cell(&mut chart, &r.cell, c.mix(0.18), c.stroke_width(1))?;
        }
        let grey = RGBColor(90, 90, 90);
        for r in reports {
            if let Some(outer) = &r.outer_cell {
                draw_dashed_outline(&mut chart, outer, grey.stroke_width(1))?;
            }
        }
        chart.draw_series(
            landmarks
                .iter()
                .map(|l| TriangleMarker::new((l.x, l.y), 6, BLACK.filled())),
        )?;

        for i in 0..robots {
            let c = robot_color(i);
            let track = |poses: fn(&crate::sim::StepRecord) -> &[Vector3<f64>]| -> Vec<_> {
                history
                    .steps
                    .iter()
                    .filter_map(|s| poses(s).get(i).map(|p| (p.x, p.y)))
                    .collect()
            };
            let truth = track(|s| &s.true_poses);
            let est = track(|s| &s.estimated_poses);
            chart.draw_series(LineSeries::new(truth.clone(), c.stroke_width(2)))?;
            chart.draw_series(DashedLineSeries::new(est, 5, 4, c.stroke_width(1)))?;
            if let (Some(&start), Some(&end)) = (truth.first(), truth.last()) {
                chart.draw_series([
                    Circle::new(start, 4, c.stroke_width(2)),
                    Circle::new(end, 4, c.filled()),
                ])?;
            }
        }
        let thin = along.iter().map(|&(p, c)| (p, c, 1, 40));
        for (poses, covs, width, n) in
            thin.chain(std::iter::once((&last.0[..], &last.1[..], 3, 60)))
        {
            for (i, (pose, cov)) in poses.iter().zip(covs).enumerate() {
                let cov = cov.fixed_view::<2, 2>(0, 0).into_owned();
                let e = ellipse((pose.x, pose.y), &cov, k, n);
                chart.draw_series(std::iter::once(PathElement::new(
                    e,
                    robot_color(i).stroke_width(width),
                )))?;
            }
        }

        let mut entries = vec![
            (Mark::Line(BLACK.stroke_width(2)), "true path".to_owned()),
            (
                Mark::Dashed(BLACK.stroke_width(1)),
                "estimated path".to_owned(),
            ),
            (
                Mark::Ring(BLACK.stroke_width(2)),
                "start (ring), end (dot)".to_owned(),
            ),
            (
                Mark::Ring(BLACK.stroke_width(1)),
                format!("{:.0} % ellipse along the way", 100.0 * options.confidence),
            ),
            (
                Mark::Ring(BLACK.stroke_width(3)),
                "… and at the last step".to_owned(),
            ),
            (Mark::Triangle, "landmark".to_owned()),
            (
                Mark::Fill(BLACK.mix(0.18)),
                format!("final {cell_name} cell"),
            ),
        ];
        if has_outer {
            entries.push((
                Mark::Dashed(grey.stroke_width(1)),
                "final dgV cell".to_owned(),
            ));
        }
        side_legend(&legend, &entries)
    })
}

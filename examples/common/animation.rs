//! An animation of a run: one SVG frame per snapshot, and the same frames as an animated GIF.
//!
//! The GIF is drawn without any text, so the bitmap backend needs no font.

use std::path::{Path, PathBuf};

use coverage_control::geometry::ConvexPolygon;
use coverage_control::planner::RobotReport;
use coverage_control::sim::Scenario;
use nalgebra::{Point2, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::AnyResult;
use super::plots::{
    circle, draw_cell, draw_dashed_outline, draw_region, region_ranges, region_size, robot_color,
};
use super::runs::MethodRun;

/// What one frame shows.
struct Frame<'a> {
    step: usize,
    true_poses: &'a [Vector3<f64>],
    reports: &'a [RobotReport],
}

fn frames(run: &MethodRun) -> Vec<Frame<'_>> {
    let steps = &run.history.steps;
    let mut out: Vec<Frame<'_>> = run
        .snapshots
        .iter()
        .filter_map(|s| {
            steps.get(s.step).map(|rec| Frame {
                step: s.step,
                true_poses: &rec.true_poses,
                reports: &s.reports,
            })
        })
        .collect();
    // End on the last step if the snapshots missed it.
    if let Some(last) = steps.len().checked_sub(1)
        && out.last().is_none_or(|f| f.step != last)
    {
        out.push(Frame {
            step: last,
            true_poses: &steps[last].true_poses,
            reports: &run.history.final_reports,
        });
    }
    out
}

/// Draws one frame: region, landmarks, cells (filled: the steering cell; dashed: dgV), disks,
/// the true positions (dots) and the estimates (crosses). `caption` is the only text.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    region: &ConvexPolygon,
    landmarks: &[Point2<f64>],
    frame: &Frame<'_>,
    caption: Option<String>,
) -> AnyResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (xr, yr) = region_ranges(region);
    let mut builder = ChartBuilder::on(root);
    builder.margin(10);
    if let Some(text) = caption {
        builder.caption(text, ("sans-serif", 18));
    }
    let mut chart = builder.build_cartesian_2d(xr, yr)?;
    draw_region(&mut chart, region)?;
    for (i, r) in frame.reports.iter().enumerate() {
        let c = robot_color(i);
        draw_cell(&mut chart, &r.cell, c.mix(0.25), c.stroke_width(1))?;
    }
    for r in frame.reports {
        if let Some(outer) = &r.outer_cell {
            draw_dashed_outline(&mut chart, outer, RGBColor(110, 110, 110).stroke_width(1))?;
        }
    }
    chart.draw_series(
        landmarks
            .iter()
            .map(|l| TriangleMarker::new((l.x, l.y), 5, BLACK.filled())),
    )?;
    for (i, r) in frame.reports.iter().enumerate() {
        let c = robot_color(i);
        let centre = (r.disk.center().x, r.disk.center().y);
        if r.disk.radius() > 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                circle(centre, r.disk.radius(), 40),
                c.stroke_width(2),
            )))?;
        }
        chart.draw_series(std::iter::once(Cross::new(centre, 4, c.stroke_width(2))))?;
    }
    chart.draw_series(
        frame
            .true_poses
            .iter()
            .enumerate()
            .map(|(i, p)| Circle::new((p.x, p.y), 3, robot_color(i).filled())),
    )?;
    root.present()?;
    Ok(())
}

/// Writes `dir/frame_NNNN.svg` for every snapshot of `run` (and its last step) and, when
/// `gif` is set, `dir/animation.gif` with the same frames `delay_ms` apart. Returns the
/// files written, frames first.
pub fn write_animation(
    dir: &Path,
    scenario: &Scenario,
    run: &MethodRun,
    gif: bool,
    delay_ms: u32,
) -> AnyResult<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let region = scenario.region()?;
    let landmarks = scenario.landmark_positions()?;
    let frames = frames(run);
    let size = region_size(&region, 640, (20, 50));
    let mut written = Vec::with_capacity(frames.len() + 1);
    for f in &frames {
        let path = dir.join(format!("frame_{:04}.svg", f.step));
        let root = SVGBackend::new(&path, size).into_drawing_area();
        let caption = format!(
            "{} — step {} (t = {:.1} s)",
            run.method.label(),
            f.step,
            f.step as f64 * scenario.dt
        );
        draw_frame(&root, &region, &landmarks, f, Some(caption))?;
        drop(root);
        written.push(path);
    }
    if gif && !frames.is_empty() {
        let path = dir.join("animation.gif");
        let (w, h) = region_size(&region, 480, (20, 20));
        let (w16, h16) = (u16::try_from(w)?, u16::try_from(h)?);
        let mut encoder = gif::Encoder::new(std::fs::File::create(&path)?, w16, h16, &[])?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        let mut pixels = vec![0u8; 3 * w as usize * h as usize];
        for f in &frames {
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                draw_frame(&root, &region, &landmarks, f, None)?;
            }
            // Anti-aliased edges give a frame more than 256 colours, so it is quantised; speed 1
            // is the most faithful (at 10, as in plotters' own GIF backend, the cells' pastel
            // colours merge into one).
            let mut frame = gif::Frame::from_rgb_speed(w16, h16, &pixels, 1);
            frame.delay = u16::try_from(delay_ms.div_ceil(10))?;
            encoder.write_frame(&frame)?;
        }
        written.push(path);
    }
    Ok(written)
}

//! A run as an animation: frames of cells, disks and positions, as SVG or as one GIF.
//!
//! The GIF frames carry no text, so the bitmap backend needs no font.

use std::path::{Path, PathBuf};

use nalgebra::{Point2, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Drawn, check_side, circle, draw_cell, draw_dashed_outline, draw_region, plot_error,
    region_ranges, region_size, robot_color, write_svg,
};
use crate::error::{Error, Result};
use crate::geometry::{ConvexPolygon, Disk};
use crate::planner::RobotReport;
use crate::sim::History;

/// What one frame shows: the true positions, the disks, and the cells of `reports` if there
/// are any.
///
/// A [`History`] records disks every step but cells only at the last ([`frames`] takes
/// them from there); to see cells in every frame, keep the planner's reports at those steps
/// and set [`reports`](Frame::reports).
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Index of the step (0-based, as in [`History::steps`]).
    pub step: usize,
    /// Time of the step, in seconds.
    pub time: f64,
    /// True poses $(x, y, \theta)$, in robot order.
    pub true_poses: &'a [Vector3<f64>],
    /// The uncertainty disks, in robot order.
    pub disks: &'a [Disk],
    /// The planner's reports at this step (cells, dgV cells); empty: no cells drawn.
    pub reports: &'a [RobotReport],
}

/// Frames of `history` at steps $0, K, 2K, \dots$ for $K$ = `every`, and at the last step
/// (with the final cells); `every` = 0 gives the last step alone. Empty for an empty run.
///
/// ```
/// use coverage_control::plot::frames;
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 12, ..Scenario::paper() };
/// scenario.robots.count = 3;
/// let history = scenario.run_lloyd()?;
/// let steps: Vec<usize> = frames(&history, 5).iter().map(|f| f.step).collect();
/// assert_eq!(steps, [0, 5, 10, 11]);
/// assert_eq!(frames(&history, 0)[0].reports.len(), 3); // the last step's cells
/// # Ok::<(), coverage_control::Error>(())
/// ```
pub fn frames(history: &History, every: usize) -> Vec<Frame<'_>> {
    let Some(last) = history.steps.len().checked_sub(1) else {
        return Vec::new();
    };
    let frame = |step: usize| {
        let s = &history.steps[step];
        Frame {
            step,
            time: step as f64 * history.dt,
            true_poses: &s.true_poses,
            disks: &s.disks,
            reports: if step == last {
                &history.final_reports
            } else {
                &[]
            },
        }
    };
    let mut out: Vec<_> = match every {
        0 => Vec::new(),
        every => (0..=last).step_by(every).map(frame).collect(),
    };
    if out.last().is_none_or(|f| f.step != last) {
        out.push(frame(last));
    }
    out
}

/// How [`frame_svg`] and [`animation_gif`] look.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimationOptions {
    /// Map width of an SVG frame in pixels (100–10,000).
    pub svg_width: u32,
    /// Map width of the GIF in pixels (100–10,000).
    pub gif_width: u32,
    /// Time between GIF frames, in milliseconds (rounded up to the GIF's 10 ms).
    pub delay_ms: u32,
    /// The start of an SVG frame's caption, e.g. the method's name (the GIF has no text).
    pub title: String,
}

impl Default for AnimationOptions {
    fn default() -> Self {
        Self {
            svg_width: 640,
            gif_width: 480,
            delay_ms: 100,
            title: String::new(),
        }
    }
}

/// One frame as SVG: the region, the landmarks (triangles), the cells of the frame's reports
/// (filled: the cell each robot steered by; dashed: dgV), the disks (circles) with their
/// centres (crosses) and the true positions (dots), under a caption with the step and time.
///
/// ```
/// use coverage_control::plot::{AnimationOptions, frame_svg, frames};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 15, ..Scenario::paper() };
/// scenario.robots.count = 4;
/// let history = scenario.run_guaranteed()?;
/// let last = frames(&history, 0)[0];
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("last.svg");
/// let (region, landmarks) = (scenario.region()?, scenario.landmark_positions()?);
/// frame_svg(&path, &region, &landmarks, &last, &AnimationOptions::default())?;
/// assert!(std::fs::read_to_string(&path)?.contains("step 14"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a width outside its range; [`Error::Plot`] if the file
/// cannot be written.
pub fn frame_svg(
    path: impl AsRef<Path>,
    region: &ConvexPolygon,
    landmarks: &[Point2<f64>],
    frame: &Frame<'_>,
    options: &AnimationOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_side("svg_width", options.svg_width, 100)?;
    let size = region_size(region, options.svg_width, (20, 50));
    let when = format!("step {} (t = {:.1} s)", frame.step, frame.time);
    let caption = if options.title.is_empty() {
        when
    } else {
        format!("{} — {when}", options.title)
    };
    write_svg(path, size, |root| {
        draw_frame(root, region, landmarks, frame, Some(&caption))
    })
}

/// The frames as an animated GIF that loops forever, `delay_ms` apart, each drawn like
/// [`frame_svg`] but without text (see [`GifAnimation`] to add frames one at a time).
///
/// ```
/// use coverage_control::plot::{AnimationOptions, animation_gif, frames};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 15, ..Scenario::paper() };
/// scenario.robots.count = 4;
/// let history = scenario.run_guaranteed()?;
/// let frames = frames(&history, 5); // steps 0, 5, 10 and 14
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("run.gif");
/// let (region, landmarks) = (scenario.region()?, scenario.landmark_positions()?);
/// animation_gif(&path, &region, &landmarks, &frames, &AnimationOptions::default())?;
/// assert!(std::fs::read(&path)?.starts_with(b"GIF89a"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// As [`GifAnimation::new`], [`push`](GifAnimation::push) and
/// [`finish`](GifAnimation::finish): an invalid option, no frames, or a file that cannot be
/// written.
pub fn animation_gif(
    path: impl AsRef<Path>,
    region: &ConvexPolygon,
    landmarks: &[Point2<f64>],
    frames: &[Frame<'_>],
    options: &AnimationOptions,
) -> Result<()> {
    let mut gif = GifAnimation::new(path, region, landmarks, options)?;
    for f in frames {
        gif.push(f)?;
    }
    gif.finish()
}

/// An animated GIF built a frame at a time (for progress, or frames made on the fly), held in
/// memory until [`finish`](GifAnimation::finish) writes it.
///
/// ```
/// use coverage_control::plot::{AnimationOptions, GifAnimation, frames};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 10, ..Scenario::paper() };
/// scenario.robots.count = 3;
/// let history = scenario.run_lloyd()?;
/// let dir = tempfile::tempdir()?;
/// let (region, landmarks) = (scenario.region()?, scenario.landmark_positions()?);
/// let path = dir.path().join("run.gif");
/// let mut gif = GifAnimation::new(&path, &region, &landmarks, &AnimationOptions::default())?;
/// for (k, frame) in frames(&history, 3).iter().enumerate() {
///     gif.push(frame)?;
///     println!("frame {k} drawn");
/// }
/// assert_eq!(gif.frame_count(), 4); // steps 0, 3, 6, 9
/// gif.finish()?;
/// assert!(path.exists());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct GifAnimation<'a> {
    path: PathBuf,
    region: &'a ConvexPolygon,
    landmarks: &'a [Point2<f64>],
    encoder: gif::Encoder<Vec<u8>>,
    pixels: Vec<u8>,
    size: (u32, u32),
    gif_size: (u16, u16),
    delay: u16,
    frames: usize,
}

impl std::fmt::Debug for GifAnimation<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifAnimation")
            .field("path", &self.path)
            .field("size", &self.size)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl<'a> GifAnimation<'a> {
    /// An empty animation of `region` and its `landmarks`, to be written to `path`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a GIF width outside 100–10,000 pixels or a delay over
    /// 655 s.
    pub fn new(
        path: impl AsRef<Path>,
        region: &'a ConvexPolygon,
        landmarks: &'a [Point2<f64>],
        options: &AnimationOptions,
    ) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        check_side("gif_width", options.gif_width, 100)?;
        let delay =
            u16::try_from(options.delay_ms.div_ceil(10)).map_err(|_| Error::InvalidParameter {
                name: "delay_ms".into(),
                reason: format!(
                    "{} ms is longer than a GIF frame can last",
                    options.delay_ms
                ),
            })?;
        let (w, h) = region_size(region, options.gif_width, (20, 20));
        // Both sides are at most 10,020 pixels (checked width, clamped height).
        let (w16, h16) = (
            u16::try_from(w).unwrap_or(u16::MAX),
            u16::try_from(h).unwrap_or(u16::MAX),
        );
        let mut encoder =
            gif::Encoder::new(Vec::new(), w16, h16, &[]).map_err(|e| plot_error(&path, e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| plot_error(&path, e))?;
        Ok(Self {
            region,
            landmarks,
            encoder,
            pixels: vec![0u8; 3 * w as usize * h as usize],
            size: (w, h),
            gif_size: (w16, h16),
            delay,
            frames: 0,
            path,
        })
    }

    /// Draws `frame` and appends it.
    ///
    /// # Errors
    /// [`Error::Plot`] if drawing or encoding fails; the frames before stay.
    pub fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        {
            let root = BitMapBackend::with_buffer(&mut self.pixels, self.size).into_drawing_area();
            draw_frame(&root, self.region, self.landmarks, frame, None)
                .map_err(|e| plot_error(&self.path, e))?;
        }
        let (w, h) = self.gif_size;
        // Anti-aliased edges give a frame more than 256 colours, so it is quantised; speed 1
        // is the most faithful (at 10, as in plotters' own GIF backend, the cells' pastel
        // colours merge into one).
        let mut gif_frame = gif::Frame::from_rgb_speed(w, h, &self.pixels, 1);
        gif_frame.delay = self.delay;
        self.encoder
            .write_frame(&gif_frame)
            .map_err(|e| plot_error(&self.path, e))?;
        self.frames += 1;
        Ok(())
    }

    /// How many frames have been added.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Writes the GIF to its path.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if no frame was added (nothing is written);
    /// [`Error::Plot`] if the file cannot be written.
    pub fn finish(self) -> Result<()> {
        if self.frames == 0 {
            return Err(Error::InvalidParameter {
                name: "frames".into(),
                reason: "an animation needs at least one frame".into(),
            });
        }
        let path = self.path;
        let bytes = self
            .encoder
            .into_inner()
            .map_err(|e| plot_error(&path, e))?;
        std::fs::write(&path, bytes).map_err(|e| plot_error(&path, e))
    }
}

/// Draws one frame (see [`frame_svg`]); `caption` is its only text.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    region: &ConvexPolygon,
    landmarks: &[Point2<f64>],
    frame: &Frame<'_>,
    caption: Option<&str>,
) -> Drawn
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
    for (i, d) in frame.disks.iter().enumerate() {
        let c = robot_color(i);
        let centre = (d.center().x, d.center().y);
        if d.radius() > 0.0 {
            chart.draw_series(std::iter::once(PathElement::new(
                circle(centre, d.radius(), 40),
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

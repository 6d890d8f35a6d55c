//! Figures of a run or of a partition, written as SVG (and one animated GIF), so that a user
//! can draw their own [`History`](crate::sim::History) (the `plot` feature).
//!
//! One figure per function, each with an options struct whose [`Default`] gives the look of
//! the examples' figures:
//!
//! - [`costs`]: the true coverage cost per step of one or more runs, with each run's settling
//!   step marked; [`cost_bands`]: the mean $\pm$ one standard deviation over many seeds;
//!   [`density_and_costs`]: the density as a heat map with the final cells beside one run's
//!   true and expected cost.
//! - [`paths`]: true and estimated paths, the confidence ellipses
//!   $\lbrace q : (q - \mu)^\top \Sigma^{-1} (q - \mu) \le \chi^2_2(p)\rbrace$ along the way and at
//!   the end, landmarks, and the final cells.
//! - [`cells`]: panels of cells (V, gV, dgV, …) over the region with the uncertainty disks.
//! - [`animation_gif`] (or [`GifAnimation`], a frame at a time) and [`frame_svg`]: a run as an
//!   animated GIF of [`Frame`]s, or one frame as SVG.
//!
//! Every function draws the whole figure in memory and then writes it to its path in one go,
//! so a failed call writes nothing; a file that cannot be written is an
//! [`Error::Plot`] naming it. Colours are [`Rgb`] triples; robot $k$ gets the $k$-th colour of
//! a fixed 99-colour palette in every figure.

mod animation;
mod cells;
mod costs;
mod legend;
mod paths;

pub use animation::{AnimationOptions, Frame, GifAnimation, animation_gif, frame_svg, frames};
pub use cells::{CellsOptions, cells};
pub use costs::{CostOptions, DensityCostOptions, cost_bands, costs, density_and_costs};
pub use paths::{PathsOptions, paths};

use legend::{Mark, side_legend};

use std::ops::Range;
use std::path::Path;

use nalgebra::{Matrix2, Point2, SymmetricEigen};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::{Cell, ConvexPolygon};

/// A colour as red, green and blue, 0–255 each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// The first curve's colour (blue).
    pub const BLUE: Rgb = Rgb(31, 119, 180);
    /// The second curve's colour (red).
    pub const RED: Rgb = Rgb(214, 39, 40);

    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// The colours given to curves in order when the options name none: blue, red, green,
/// orange, purple, then again.
pub(crate) const CURVE_COLORS: [Rgb; 5] = [
    Rgb::BLUE,
    Rgb::RED,
    Rgb(44, 160, 44),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
];

/// The `k`-th colour of `colors`, cycling (the default palette if `colors` is empty).
fn nth_color(colors: &[Rgb], k: usize) -> RGBColor {
    let palette = if colors.is_empty() {
        &CURVE_COLORS[..]
    } else {
        colors
    };
    palette[k % palette.len()].plotters()
}

/// What drawing returns inside this module; public functions turn it into [`Error::Plot`].
type Drawn = std::result::Result<(), Box<dyn std::error::Error>>;

/// A chart in region (or step–cost) coordinates.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The largest side, in pixels, a figure may have.
const MAX_SIDE: u32 = 10_000;

/// Fails with [`Error::InvalidParameter`] unless `value` pixels is a usable figure side.
fn check_side(name: &str, value: u32, least: u32) -> Result<()> {
    if (least..=MAX_SIDE).contains(&value) {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: name.into(),
            reason: format!("{value} pixels is outside {least}..={MAX_SIDE}"),
        })
    }
}

fn plot_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Draws an SVG of `size` pixels with `draw` in memory, then writes it to `path`.
fn write_svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Drawn,
) -> Result<()> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&root)
            .and_then(|()| root.present().map_err(Into::into))
            .map_err(|e| plot_error(path, e))?;
    }
    std::fs::write(path, text).map_err(|e| plot_error(path, e))
}

fn xy(p: &Point2<f64>) -> (f64, f64) {
    (p.x, p.y)
}

fn closed(points: &[Point2<f64>]) -> Vec<(f64, f64)> {
    let mut out: Vec<_> = points.iter().map(xy).collect();
    if let Some(&first) = out.first() {
        out.push(first);
    }
    out
}

/// Robot `k`'s colour.
fn robot_color(k: usize) -> PaletteColor<Palette99> {
    Palette99::pick(k)
}

/// The region's bounding box grown by 3 % of its larger side on each side, as plot ranges.
fn region_ranges(region: &ConvexPolygon) -> (Range<f64>, Range<f64>) {
    let (lo, hi) = region.bounding_box();
    let pad = 0.03 * (hi.x - lo.x).max(hi.y - lo.y);
    (lo.x - pad..hi.x + pad, lo.y - pad..hi.y + pad)
}

/// Pixel size of a map of the region `width` pixels wide (height by the region's aspect,
/// within 200–2000), plus `extra` for labels and legends.
fn region_size(region: &ConvexPolygon, width: u32, extra: (u32, u32)) -> (u32, u32) {
    let (lo, hi) = region.bounding_box();
    let aspect = (hi.y - lo.y) / (hi.x - lo.x);
    let h = (f64::from(width) * aspect).round().clamp(200.0, 2000.0) as u32;
    (width + extra.0, h + extra.1)
}

/// The region's outline.
fn draw_region<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, region: &ConvexPolygon) -> Drawn
where
    DB::ErrorType: 'static,
{
    chart.draw_series(std::iter::once(PathElement::new(
        closed(region.vertices()),
        BLACK.stroke_width(2),
    )))?;
    Ok(())
}

/// A cell filled with `fill` and outlined with `line` (nothing for an empty cell).
fn draw_cell<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    cell: &Cell,
    fill: RGBAColor,
    line: ShapeStyle,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if cell.is_empty() {
        return Ok(());
    }
    let pts: Vec<_> = cell.vertices().iter().map(xy).collect();
    chart.draw_series(std::iter::once(Polygon::new(pts, fill)))?;
    chart.draw_series(std::iter::once(PathElement::new(
        closed(cell.vertices()),
        line,
    )))?;
    Ok(())
}

/// A cell's outline dashed (the dgV cells).
fn draw_dashed_outline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    cell: &Cell,
    style: ShapeStyle,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    if cell.is_empty() {
        return Ok(());
    }
    chart.draw_series(DashedLineSeries::new(closed(cell.vertices()), 6, 4, style))?;
    Ok(())
}

/// `n` + 1 points on the boundary of the confidence ellipse
/// $(q-c)^\top \Sigma^{-1} (q-c) = k$ (none if an entry of the covariance is not finite or
/// so large that the eigen-decomposition could overflow: such an ellipse is off any chart).
fn ellipse(center: (f64, f64), cov: &Matrix2<f64>, k: f64, n: usize) -> Vec<(f64, f64)> {
    if !cov.iter().all(|v| v.abs() < 1e150) {
        return Vec::new();
    }
    let eig = SymmetricEigen::new(*cov);
    let (a, b) = (
        (k * eig.eigenvalues[0].max(0.0)).sqrt(),
        (k * eig.eigenvalues[1].max(0.0)).sqrt(),
    );
    let (u, v) = (eig.eigenvectors.column(0), eig.eigenvectors.column(1));
    (0..=n)
        .map(|s| {
            let t = std::f64::consts::TAU * s as f64 / n as f64;
            let (c, si) = (a * t.cos(), b * t.sin());
            (
                center.0 + c * u[0] + si * v[0],
                center.1 + c * u[1] + si * v[1],
            )
        })
        .collect()
}

/// A circle in data coordinates (so it scales with the axes), as `n` + 1 points.
fn circle(center: (f64, f64), radius: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|s| {
            let t = std::f64::consts::TAU * s as f64 / n as f64;
            (center.0 + radius * t.cos(), center.1 + radius * t.sin())
        })
        .collect()
}

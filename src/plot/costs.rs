//! Cost curves: runs side by side, a band over seeds, and one run's costs beside its density.

use std::ops::Range;
use std::path::Path;

use nalgebra::Point2;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Chart, Drawn, Rgb, check_side, draw_cell, draw_region, nth_color, region_ranges, write_svg,
};
use crate::coverage::Density;
use crate::error::{Error, Result};
use crate::geometry::ConvexPolygon;
use crate::sim::History;

/// How [`costs`] and [`cost_bands`] look.
#[derive(Debug, Clone, PartialEq)]
pub struct CostOptions {
    /// Width and height in pixels (each at least 100).
    pub size: (u32, u32),
    /// The caption.
    pub title: String,
    /// Curve colours in the order of the curves, cycled; empty: [`Rgb::BLUE`], [`Rgb::RED`],
    /// then green, orange, purple.
    pub colors: Vec<Rgb>,
    /// Mark each run's [`settling_step`](History::settling_step) within this relative band
    /// (`None`: no marks). Not used by [`cost_bands`].
    pub settling_band: Option<f64>,
}

impl Default for CostOptions {
    fn default() -> Self {
        Self {
            size: (900, 560),
            title: "true coverage cost per iteration".into(),
            colors: Vec::new(),
            settling_band: Some(0.01),
        }
    }
}

/// The true coverage cost $\mathcal H(P, V(P))$ per step of each run, one labelled curve per
/// `(label, history)`, with a dot at each run's settling step.
///
/// ```
/// use coverage_control::plot::{CostOptions, costs};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 15, ..Scenario::paper() };
/// scenario.robots.count = 4;
/// let ours = scenario.run_guaranteed()?;
/// let lloyd = scenario.run_lloyd()?;
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("costs.svg");
/// costs(&path, &[("proposed", &ours), ("Lloyd", &lloyd)], &CostOptions::default())?;
/// assert!(std::fs::read_to_string(&path)?.contains("Lloyd"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a size outside 100–10,000 pixels or a negative or
/// non-finite settling band; [`Error::Plot`] if the file cannot be written.
pub fn costs(
    path: impl AsRef<Path>,
    runs: &[(&str, &History)],
    options: &CostOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_size(options.size)?;
    if let Some(band) = options.settling_band
        && !(band.is_finite() && band >= 0.0)
    {
        return Err(Error::InvalidParameter {
            name: "settling_band".into(),
            reason: format!("{band} is not a finite relative band ≥ 0"),
        });
    }
    let curves: Vec<Vec<f64>> = runs.iter().map(|(_, h)| h.true_costs()).collect();
    let refs: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
    let steps = curves.iter().map(Vec::len).max().unwrap_or(1);
    write_svg(path, options.size, |root| {
        root.fill(&WHITE)?;
        let mut chart = cost_axes(root, &options.title, steps, y_range(&refs))?;
        for (k, ((label, history), cost)) in runs.iter().zip(&curves).enumerate() {
            let color = nth_color(&options.colors, k);
            chart
                .draw_series(LineSeries::new(
                    cost.iter().enumerate().map(|(k, c)| (k as f64, *c)),
                    color.stroke_width(2),
                ))?
                .label(*label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            if let Some(k) = options.settling_band.and_then(|b| history.settling_step(b)) {
                chart.draw_series(std::iter::once(Circle::new(
                    (k as f64, cost[k]),
                    5,
                    color.filled(),
                )))?;
            }
        }
        draw_legend(&mut chart)
    })
}

/// Per method, the mean $\pm$ one standard deviation over seeds of the true cost per step: a
/// shaded band and its mean line for each `(label, curves)`, where `curves` holds one cost
/// curve per seed (for instance [`History::true_costs`]); curves of unequal length are cut to
/// the shortest.
///
/// ```
/// use coverage_control::plot::{CostOptions, cost_bands};
///
/// // Two seeds of two methods, three steps each.
/// let ours = vec![vec![9.0, 6.0, 5.0], vec![8.0, 6.5, 5.2]];
/// let lloyd = vec![vec![9.0, 7.0, 6.0], vec![8.5, 7.5, 6.1]];
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("band.svg");
/// cost_bands(&path, &[("proposed", &ours), ("Lloyd", &lloyd)], &CostOptions::default())?;
/// assert!(std::fs::read_to_string(&path)?.contains("mean ± 1 sd"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a size outside 100–10,000 pixels; [`Error::Plot`] if the
/// file cannot be written.
pub fn cost_bands(
    path: impl AsRef<Path>,
    bands: &[(&str, &[Vec<f64>])],
    options: &CostOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_size(options.size)?;
    let spreads: Vec<Vec<(f64, f64)>> = bands.iter().map(|(_, c)| mean_and_spread(c)).collect();
    let ends: Vec<Vec<f64>> = spreads
        .iter()
        .map(|b| b.iter().flat_map(|(m, s)| [m - s, m + s]).collect())
        .collect();
    let refs: Vec<&[f64]> = ends.iter().map(Vec::as_slice).collect();
    let steps = spreads.iter().map(Vec::len).max().unwrap_or(1);
    write_svg(path, options.size, |root| {
        root.fill(&WHITE)?;
        let mut chart = cost_axes(root, &options.title, steps, y_range(&refs))?;
        for (k, ((label, _), band)) in bands.iter().zip(&spreads).enumerate() {
            let color = nth_color(&options.colors, k);
            let upper = band.iter().enumerate().map(|(k, (m, s))| (k as f64, m + s));
            let lower = band
                .iter()
                .enumerate()
                .rev()
                .map(|(k, (m, s))| (k as f64, m - s));
            chart.draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                color.mix(0.2),
            )))?;
            chart
                .draw_series(LineSeries::new(
                    band.iter().enumerate().map(|(k, (m, _))| (k as f64, *m)),
                    color.stroke_width(2),
                ))?
                .label(format!("{label} (mean ± 1 sd)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        draw_legend(&mut chart)
    })
}

/// How [`density_and_costs`] looks.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityCostOptions {
    /// Width and height in pixels (each at least 100).
    pub size: (u32, u32),
    /// Width of the map on the left, in pixels (the cost chart takes the rest; at least 50
    /// and less than the width).
    pub map_width: u32,
    /// The map's caption.
    pub map_title: String,
    /// The cost chart's caption.
    pub title: String,
    /// The colour of the cost curves.
    pub color: Rgb,
    /// The heat map has `grid` × `grid` squares over the region's bounding box (1–1000).
    pub grid: usize,
}

impl Default for DensityCostOptions {
    fn default() -> Self {
        Self {
            size: (1300, 560),
            map_width: 560,
            map_title: "density φ and final gV cells".into(),
            title: "cost under φ".into(),
            color: Rgb::BLUE,
            grid: 60,
        }
    }
}

/// The density $\varphi$ as a heat map over the region (viridis, scaled to its largest value)
/// with the final cells and true positions of `history`, beside its true cost
/// $\mathcal H(P, V(P))$ (solid) and the planner's expected cost $\mathcal H(b)$ (dashed)
/// per step.
///
/// ```
/// use coverage_control::plot::{DensityCostOptions, density_and_costs};
/// use coverage_control::sim::Scenario;
///
/// let mut scenario = Scenario { steps: 15, ..Scenario::paper() };
/// scenario.robots.count = 4;
/// let history = scenario.run_guaranteed()?;
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("density.svg");
/// let (region, density) = (scenario.region()?, scenario.density()?);
/// density_and_costs(&path, &history, &region, &*density, &DensityCostOptions::default())?;
/// assert!(std::fs::read_to_string(&path)?.contains("expected cost"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`] for a size outside 100–10,000 pixels, a map width that leaves
/// no room, or a grid outside 1–1000; [`Error::Plot`] if the file cannot be written.
pub fn density_and_costs<D: Density + ?Sized>(
    path: impl AsRef<Path>,
    history: &History,
    region: &ConvexPolygon,
    density: &D,
    options: &DensityCostOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_size(options.size)?;
    if !(50..options.size.0).contains(&options.map_width) {
        return Err(Error::InvalidParameter {
            name: "map_width".into(),
            reason: format!(
                "{} pixels leaves no room in a figure {} wide",
                options.map_width, options.size.0
            ),
        });
    }
    if !(1..=1000).contains(&options.grid) {
        return Err(Error::InvalidParameter {
            name: "grid".into(),
            reason: format!("{} squares a side is outside 1..=1000", options.grid),
        });
    }
    let (xr, yr) = region_ranges(region);
    let (true_cost, expected) = (history.true_costs(), history.expected_costs());
    write_svg(path, options.size, |root| {
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(options.map_width);
        let mut map = ChartBuilder::on(&left)
            .caption(&options.map_title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(xr, yr)?;
        map.configure_mesh().disable_mesh().draw()?;
        draw_density(&mut map, region, density, options.grid)?;
        draw_region(&mut map, region)?;
        for r in &history.final_reports {
            draw_cell(&mut map, &r.cell, WHITE.mix(0.0), WHITE.stroke_width(2))?;
        }
        if let Some(last) = history.steps.last() {
            map.draw_series(
                last.true_poses
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), 4, WHITE.filled())),
            )?;
        }

        let mut chart = cost_axes(
            &right,
            &options.title,
            true_cost.len(),
            y_range(&[&true_cost, &expected]),
        )?;
        let color = options.color.plotters();
        chart
            .draw_series(LineSeries::new(
                true_cost.iter().enumerate().map(|(k, c)| (k as f64, *c)),
                color.stroke_width(2),
            ))?
            .label("true cost H(P, V(P))")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        let faint = color.mix(0.6);
        chart
            .draw_series(DashedLineSeries::new(
                expected.iter().enumerate().map(|(k, c)| (k as f64, *c)),
                6,
                4,
                faint.stroke_width(2),
            ))?
            .label("expected cost H(b) (planner's estimate)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], faint.stroke_width(2))
            });
        draw_legend(&mut chart)
    })
}

fn check_size(size: (u32, u32)) -> Result<()> {
    check_side("size (width)", size.0, 100)?;
    check_side("size (height)", size.1, 100)
}

/// Per-step mean and sample standard deviation over curves (cut to the shortest).
fn mean_and_spread(curves: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = curves.iter().map(Vec::len).min().unwrap_or(0);
    (0..n)
        .map(|k| {
            let m = curves.len() as f64;
            let mean = curves.iter().map(|c| c[k]).sum::<f64>() / m;
            let var = if curves.len() > 1 {
                curves.iter().map(|c| (c[k] - mean).powi(2)).sum::<f64>() / (m - 1.0)
            } else {
                0.0
            };
            (mean, var.sqrt())
        })
        .collect()
}

/// The range of the finite values of `curves`, padded by 5 % and kept at or above 0.
fn y_range(curves: &[&[f64]]) -> Range<f64> {
    let finite = curves
        .iter()
        .flat_map(|c| c.iter())
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    // A flat curve still gets a range of nonzero width at its scale; costs are not
    // negative, so the axis starts at 0 at the lowest unless a value is below it.
    let pad = 0.05 * (hi - lo).max(1e-9 * hi.abs().max(lo.abs()).max(1.0));
    let start = if lo >= 0.0 {
        (lo - pad).max(0.0)
    } else {
        lo - pad
    };
    let end = hi + pad;
    if start.is_finite() && end.is_finite() && start < end {
        start..end
    } else {
        // Values near ±f64::MAX: halve the range's ends until it is finite and not empty.
        let (mut a, mut b) = (lo.min(0.0), hi.max(0.0));
        while !(b - a).is_finite() {
            (a, b) = (0.5 * a, 0.5 * b);
        }
        if a < b { a..b } else { a..a + 1.0 }
    }
}

fn cost_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    steps: usize,
    y: Range<f64>,
) -> std::result::Result<Chart<'a, DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..steps.max(1) as f64, y)?;
    chart
        .configure_mesh()
        .x_desc("iteration")
        .y_desc("coverage cost")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    Ok(chart)
}

fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> Drawn
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
}

/// The density as `n` × `n` squares of the region's bounding box whose centres lie in the
/// region, coloured by $\varphi / \max \varphi$ on the viridis scale (a value that is not
/// finite and non-negative counts as 0).
fn draw_density<DB: DrawingBackend, D: Density + ?Sized>(
    chart: &mut Chart<'_, DB>,
    region: &ConvexPolygon,
    density: &D,
    n: usize,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = region.bounding_box();
    let (w, h) = ((hi.x - lo.x) / n as f64, (hi.y - lo.y) / n as f64);
    let mut squares = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let c = Point2::new(lo.x + (i as f64 + 0.5) * w, lo.y + (j as f64 + 0.5) * h);
            if region.contains(&c) {
                let v = density.value(&c);
                squares.push((i, j, if v.is_finite() { v.max(0.0) } else { 0.0 }));
            }
        }
    }
    let top = squares.iter().map(|s| s.2).fold(0.0, f64::max);
    let scale = if top > 0.0 { 1.0 / top } else { 0.0 };
    chart.draw_series(squares.into_iter().map(|(i, j, v)| {
        let x0 = lo.x + i as f64 * w;
        let y0 = lo.y + j as f64 * h;
        let color = ViridisRGB.get_color((v * scale) as f32);
        Rectangle::new([(x0, y0), (x0 + w, y0 + h)], color.filled())
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_spread_of_known_curves() {
        // The longer curve is cut to the shorter's two steps.
        let bands = mean_and_spread(&[vec![1.0, 2.0, 5.0], vec![3.0, 2.0]]);
        assert_eq!(bands.len(), 2);
        assert!((bands[0].0 - 2.0).abs() < 1e-15 && (bands[0].1 - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(bands[1], (2.0, 0.0));
        assert_eq!(mean_and_spread(&[vec![4.0]]), [(4.0, 0.0)]);
    }

    #[test]
    fn y_range_pads_the_finite_values_and_stays_non_negative() {
        let r = y_range(&[&[1.0, f64::NAN, 3.0], &[f64::INFINITY, 2.0]]);
        assert!((r.start - 0.9).abs() < 1e-12 && (r.end - 3.1).abs() < 1e-12);
        assert_eq!(y_range(&[&[0.0, 10.0]]).start, 0.0);
        assert_eq!(y_range(&[&[f64::NAN]]), 0.0..1.0);
        for flat in [1e20, 0.0, 5.0] {
            let r = y_range(&[&[flat, flat]]);
            assert!(
                r.start < r.end && r.start <= flat && flat <= r.end,
                "{flat}: {r:?}"
            );
        }
        for extreme in [[f64::MAX, 0.0], [f64::MAX, f64::MAX], [-f64::MAX, f64::MAX]] {
            let r = y_range(&[&extreme]);
            assert!(
                r.start.is_finite() && r.end.is_finite() && r.start < r.end,
                "{r:?}"
            );
        }
        let r = y_range(&[&[-3.0, -1.0]]);
        assert!(r.start < -3.0 && r.end > -1.0);
    }
}

//! The figures: cost curves (paper Figs. 2 and 3), paths with ellipses and cells (Fig. 4),
//! and the Monte Carlo band. Everything is drawn with plotters' SVG backend.

use std::path::Path;

use coverage_control::estimation::chi_squared_2_quantile;
use coverage_control::geometry::{Cell, ConvexPolygon};
use coverage_control::sim::{BoxedDensity, Scenario};
use nalgebra::{Matrix2, Point2, SymmetricEigen};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::AnyResult;
use super::runs::{Method, MethodRun, SETTLING_BAND};

/// A chart in region (or step–cost) coordinates.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The colour of a method's curves.
pub fn method_color(method: Method) -> RGBColor {
    match method {
        Method::Proposed => RGBColor(31, 119, 180),
        Method::Lloyd => RGBColor(214, 39, 40),
    }
}

/// Robot `k`'s colour.
pub fn robot_color(k: usize) -> PaletteColor<Palette99> {
    Palette99::pick(k)
}

/// The region's bounding box grown by 3 % on each side, as plot ranges.
pub fn region_ranges(region: &ConvexPolygon) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (lo, hi) = region.bounding_box();
    let pad = 0.03 * (hi.x - lo.x).max(hi.y - lo.y);
    (lo.x - pad..hi.x + pad, lo.y - pad..hi.y + pad)
}

/// Pixel size for a plot of the region `width` pixels wide plus `extra` for labels.
pub fn region_size(region: &ConvexPolygon, width: u32, extra: (u32, u32)) -> (u32, u32) {
    let (lo, hi) = region.bounding_box();
    let aspect = (hi.y - lo.y) / (hi.x - lo.x);
    let h = (f64::from(width) * aspect).round().clamp(200.0, 2000.0) as u32;
    (width + extra.0, h + extra.1)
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

/// The density as a heat map over the region: `n` × `n` squares of its bounding box whose
/// centres lie in the region, coloured by φ / max φ on the viridis scale.
pub fn draw_density<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    region: &ConvexPolygon,
    density: &BoxedDensity,
    n: usize,
) -> AnyResult<()>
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
                squares.push((i, j, density.value(&c)));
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

/// The region's outline.
pub fn draw_region<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    region: &ConvexPolygon,
) -> AnyResult<()>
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
pub fn draw_cell<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    cell: &Cell,
    fill: RGBAColor,
    line: ShapeStyle,
) -> AnyResult<()>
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

/// A cell's outline dashed (for dgV cells).
pub fn draw_dashed_outline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    cell: &Cell,
    style: ShapeStyle,
) -> AnyResult<()>
where
    DB::ErrorType: 'static,
{
    if cell.is_empty() {
        return Ok(());
    }
    chart.draw_series(DashedLineSeries::new(closed(cell.vertices()), 6, 4, style))?;
    Ok(())
}

/// Points on the boundary of $\{q : (q-c)^\top \Sigma^{-1} (q-c) \le k\}$, the
/// confidence ellipse of a Gaussian position belief ($k = \chi^2_2(p)$).
pub fn ellipse(center: (f64, f64), cov: &Matrix2<f64>, k: f64, n: usize) -> Vec<(f64, f64)> {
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

/// A circle in data coordinates (so it scales with the axes).
pub fn circle(center: (f64, f64), radius: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|s| {
            let t = std::f64::consts::TAU * s as f64 / n as f64;
            (center.0 + radius * t.cos(), center.1 + radius * t.sin())
        })
        .collect()
}

fn y_range(curves: &[&[f64]]) -> std::ops::Range<f64> {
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
    let pad = 0.05 * (hi - lo).max(1e-9);
    (lo - pad).max(0.0)..hi + pad
}

fn cost_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    steps: usize,
    y: std::ops::Range<f64>,
) -> AnyResult<Chart<'a, DB>>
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

fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> AnyResult<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
}

/// Paper Fig. 2: the true coverage cost per iteration of every run, with each run's settling
/// step marked.
pub fn cost_comparison(path: &Path, title: &str, runs: &[MethodRun]) -> AnyResult<()> {
    let costs: Vec<Vec<f64>> = runs.iter().map(|r| r.history.true_costs()).collect();
    let refs: Vec<&[f64]> = costs.iter().map(Vec::as_slice).collect();
    let steps = costs.iter().map(Vec::len).max().unwrap_or(1);
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = cost_axes(&root, title, steps, y_range(&refs))?;
    for (run, cost) in runs.iter().zip(&costs) {
        let color = method_color(run.method);
        chart
            .draw_series(LineSeries::new(
                cost.iter().enumerate().map(|(k, c)| (k as f64, *c)),
                color.stroke_width(2),
            ))?
            .label(run.method.label())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if let Some(k) = run.history.settling_step(SETTLING_BAND) {
            let c = cost[k];
            chart.draw_series(std::iter::once(Circle::new(
                (k as f64, c),
                5,
                color.filled(),
            )))?;
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// Paper Fig. 3: the density as a heat map with the final positions and guaranteed cells,
/// beside the proposed method's cost curve (true and expected).
pub fn density_and_cost(path: &Path, scenario: &Scenario, run: &MethodRun) -> AnyResult<()> {
    let region = scenario.region()?;
    let density = scenario.density()?;
    let (xr, yr) = region_ranges(&region);
    let root = SVGBackend::new(path, (1300, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(560);

    let mut map = ChartBuilder::on(&left)
        .caption("density φ and final gV cells", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xr, yr)?;
    map.configure_mesh().disable_mesh().draw()?;
    draw_density(&mut map, &region, &density, 60)?;
    draw_region(&mut map, &region)?;
    for r in &run.history.final_reports {
        draw_cell(&mut map, &r.cell, WHITE.mix(0.0), WHITE.stroke_width(2))?;
    }
    if let Some(last) = run.history.steps.last() {
        map.draw_series(
            last.true_poses
                .iter()
                .map(|p| Circle::new((p.x, p.y), 4, WHITE.filled())),
        )?;
    }

    let h = &run.history;
    let (true_cost, expected) = (h.true_costs(), h.expected_costs());
    let mut chart = cost_axes(
        &right,
        &format!("{}: cost under φ", run.method.label()),
        true_cost.len(),
        y_range(&[&true_cost, &expected]),
    )?;
    let color = method_color(run.method);
    chart
        .draw_series(LineSeries::new(
            true_cost.iter().enumerate().map(|(k, c)| (k as f64, *c)),
            color.stroke_width(2),
        ))?
        .label("true cost H(P, V(P))")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    let faint = color.mix(0.6);
    chart
        .draw_series(DashedLineSeries::new(
            expected.iter().enumerate().map(|(k, c)| (k as f64, *c)),
            6,
            4,
            faint.stroke_width(2),
        ))?
        .label("expected cost H(b) (planner's estimate)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], faint.stroke_width(2)));
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// A legend entry's symbol.
pub enum Mark {
    /// A solid line.
    Line(ShapeStyle),
    /// A dashed line.
    Dashed(ShapeStyle),
    /// A filled triangle.
    Triangle,
    /// A ring.
    Ring(ShapeStyle),
    /// A cross.
    Cross(ShapeStyle),
    /// A filled square.
    Fill(RGBAColor),
}

/// A legend drawn in its own area (beside a map, so it hides nothing).
pub fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Mark, String)],
) -> AnyResult<()>
where
    DB::ErrorType: 'static,
{
    let x = 10;
    for (k, (mark, label)) in entries.iter().enumerate() {
        let y = 70 + 28 * k as i32;
        match mark {
            Mark::Line(style) => area.draw(&PathElement::new(vec![(x, y), (x + 26, y)], *style))?,
            Mark::Dashed(style) => {
                for s in 0..3 {
                    let a = x + 10 * s;
                    area.draw(&PathElement::new(vec![(a, y), (a + 6, y)], *style))?;
                }
            }
            Mark::Triangle => area.draw(&TriangleMarker::new((x + 13, y), 6, BLACK.filled()))?,
            Mark::Ring(style) => area.draw(&Circle::new((x + 13, y), 7, *style))?,
            Mark::Cross(style) => area.draw(&Cross::new((x + 13, y), 6, *style))?,
            Mark::Fill(color) => area.draw(&Rectangle::new(
                [(x, y - 7), (x + 26, y + 7)],
                color.filled(),
            ))?,
        }
        area.draw(&Text::new(
            label.clone(),
            (x + 36, y - 8),
            ("sans-serif", 15),
        ))?;
    }
    Ok(())
}

/// Paper Fig. 4: true (solid) and estimated (dashed) paths, landmarks, confidence ellipses at
/// the recorded snapshots (thin) and at the last step (thick), and the final cells: the cell
/// each robot steered by, filled (gV for the proposed method, V for Lloyd), and dgV dashed.
pub fn paths(path: &Path, scenario: &Scenario, run: &MethodRun) -> AnyResult<()> {
    let region = scenario.region()?;
    let landmarks = scenario.landmark_positions()?;
    let confidence = scenario.planner.confidence;
    let k = chi_squared_2_quantile(confidence)?;
    let (xr, yr) = region_ranges(&region);
    let legend_width = 250;
    let size = region_size(&region, 700, (60 + legend_width, 70));
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (map, legend) = root.split_horizontally(size.0 - legend_width);
    let cell_name = match run.method {
        Method::Proposed => "gV",
        Method::Lloyd => "V",
    };
    let mut chart = ChartBuilder::on(&map)
        .caption(
            format!("{}: paths and final {cell_name} cells", run.method.label()),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(xr, yr)?;
    chart.configure_mesh().disable_mesh().draw()?;
    draw_region(&mut chart, &region)?;

    let reports = &run.history.final_reports;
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

    let steps = &run.history.steps;
    for i in 0..reports.len() {
        let c = robot_color(i);
        let truth: Vec<_> = steps
            .iter()
            .map(|s| (s.true_poses[i].x, s.true_poses[i].y))
            .collect();
        let est: Vec<_> = steps
            .iter()
            .map(|s| (s.estimated_poses[i].x, s.estimated_poses[i].y))
            .collect();
        chart.draw_series(LineSeries::new(truth.clone(), c.stroke_width(2)))?;
        chart.draw_series(DashedLineSeries::new(est, 5, 4, c.stroke_width(1)))?;
        if let (Some(&start), Some(&end)) = (truth.first(), truth.last()) {
            chart.draw_series([
                Circle::new(start, 4, c.stroke_width(2)),
                Circle::new(end, 4, c.filled()),
            ])?;
        }
    }
    let snapshots = run.snapshots.iter().map(|s| (&s.reports, 1, 40));
    for (reports, width, n) in snapshots.chain(std::iter::once((reports, 3, 60))) {
        for (i, r) in reports.iter().enumerate() {
            let cov = r.pose_covariance.fixed_view::<2, 2>(0, 0).into_owned();
            let e = ellipse((r.pose.x, r.pose.y), &cov, k, n);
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
            format!("{:.0} % ellipse along the way", 100.0 * confidence),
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
    if reports.iter().any(|r| r.outer_cell.is_some()) {
        entries.push((
            Mark::Dashed(grey.stroke_width(1)),
            "final dgV cell".to_owned(),
        ));
    }
    side_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}

/// Per-step mean and standard deviation over runs (curves of unequal length are cut to the
/// shortest).
pub fn mean_and_spread(curves: &[Vec<f64>]) -> Vec<(f64, f64)> {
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

/// Mean ± one standard deviation over seeds of the true cost per step, one band per method.
pub fn cost_band(path: &Path, title: &str, bands: &[(Method, Vec<(f64, f64)>)]) -> AnyResult<()> {
    let ends: Vec<Vec<f64>> = bands
        .iter()
        .map(|(_, b)| b.iter().flat_map(|(m, s)| [m - s, m + s]).collect())
        .collect();
    let refs: Vec<&[f64]> = ends.iter().map(Vec::as_slice).collect();
    let steps = bands.iter().map(|(_, b)| b.len()).max().unwrap_or(1);
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = cost_axes(&root, title, steps, y_range(&refs))?;
    for (method, band) in bands {
        let color = method_color(*method);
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
            .label(format!("{} (mean ± 1 sd)", method.label()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

//! The two figures per robot, as SVG: paths on the map and position error over time.
//!
//! The logs hold ~60 000 poses per robot, so curves are thinned before drawing (by distance on
//! the map, by min/max envelope over time) to keep the files small without hiding spikes.

use std::ops::Range;
use std::path::Path;

use plotters::prelude::*;

use super::legend::{Mark, side_legend};

/// The example's error type.
pub type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Estimate colours (matplotlib's tab10 without its grey, and without its red, which marks
/// misses): ground truth is black.
const COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The colour of estimate `k`.
pub fn color(k: usize) -> RGBColor {
    COLORS[k % COLORS.len()]
}

const MARGIN: u32 = 12;
const X_LABELS: u32 = 40;
const Y_LABELS: u32 = 56;
/// About how many points a curve keeps after thinning.
const CURVE_POINTS: usize = 2000;

#[derive(Clone, Copy)]
struct Bounds {
    lo: (f64, f64),
    hi: (f64, f64),
}

impl Bounds {
    fn of<'a>(points: impl IntoIterator<Item = &'a (f64, f64)>) -> Option<Self> {
        let mut b: Option<Self> = None;
        for &(x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Self {
                    lo: (x, y),
                    hi: (x, y),
                },
                Some(b) => Self {
                    lo: (b.lo.0.min(x), b.lo.1.min(y)),
                    hi: (b.hi.0.max(x), b.hi.1.max(y)),
                },
            });
        }
        b
    }

    fn union(self, other: Option<Self>) -> Self {
        match other {
            None => self,
            Some(o) => Self {
                lo: (self.lo.0.min(o.lo.0), self.lo.1.min(o.lo.1)),
                hi: (self.hi.0.max(o.hi.0), self.hi.1.max(o.hi.1)),
            },
        }
    }

    fn grown(self, d: f64) -> Self {
        Self {
            lo: (self.lo.0 - d, self.lo.1 - d),
            hi: (self.hi.0 + d, self.hi.1 + d),
        }
    }

    fn clamped_to(self, limit: Self) -> Self {
        Self {
            lo: (self.lo.0.max(limit.lo.0), self.lo.1.max(limit.lo.1)),
            hi: (self.hi.0.min(limit.hi.0), self.hi.1.min(limit.hi.1)),
        }
    }

    fn size(self) -> (f64, f64) {
        (self.hi.0 - self.lo.0, self.hi.1 - self.lo.1)
    }

    fn contains(self, (x, y): (f64, f64)) -> bool {
        x >= self.lo.0 && x <= self.hi.0 && y >= self.lo.1 && y <= self.hi.1
    }

    /// Grows the shorter side so that the box has the aspect `width / height` of the pixels.
    fn with_aspect(self, width: f64, height: f64) -> Self {
        let (w, h) = self.size();
        let (cx, cy) = (0.5 * (self.lo.0 + self.hi.0), 0.5 * (self.lo.1 + self.hi.1));
        let scale = (w / width).max(h / height);
        let (hw, hh) = (0.5 * scale * width, 0.5 * scale * height);
        Self {
            lo: (cx - hw, cy - hh),
            hi: (cx + hw, cy + hh),
        }
    }
}

/// Keeps the first point, then each point at least `step` from the last one kept, and the
/// last point.
fn thin_by_distance(points: &[(f64, f64)], step: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &p in points {
        match out.last() {
            Some(&q) if (p.0 - q.0).hypot(p.1 - q.1) < step => {}
            _ => out.push(p),
        }
    }
    if let (Some(&last), Some(&kept)) = (points.last(), out.last())
        && last != kept
    {
        out.push(last);
    }
    out
}

/// The pieces of a polyline whose points lie in `view` (plotters does not clip lines to
/// the plotting area, and a diverging estimate should not stretch the map).
fn pieces_inside(points: &[(f64, f64)], view: Bounds) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut run = Vec::new();
    for &p in points {
        if view.contains(p) {
            run.push(p);
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

/// A circle in data coordinates, as a closed polyline.
fn circle(center: (f64, f64), radius: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|s| {
            let t = std::f64::consts::TAU * s as f64 / n as f64;
            (center.0 + radius * t.cos(), center.1 + radius * t.sin())
        })
        .collect()
}

/// The map: ground truth in black, each estimate in its colour, uncertainty `disks`
/// (centre, radius) outlined in the first estimate's colour, surveyed landmarks as crosses and
/// estimated ones as circles, on equal axis scales.
///
/// The view holds the ground truth and the surveyed landmarks, grown to take in the estimates
/// but by at most the arena's size on each side: what lies beyond is cut, so one diverging
/// estimate cannot shrink the rest to a dot.
pub fn paths(
    path: &Path,
    title: &str,
    truth: &[(f64, f64)],
    estimates: &[(&str, Vec<(f64, f64)>)],
    disks: &[((f64, f64), f64)],
    landmarks_true: &[(f64, f64)],
    landmarks_est: &[(f64, f64)],
) -> AnyResult<()> {
    let core = Bounds::of(truth.iter().chain(landmarks_true))
        .or_else(|| Bounds::of(estimates.iter().flat_map(|e| &e.1)))
        .unwrap_or(Bounds {
            lo: (0.0, 0.0),
            hi: (1.0, 1.0),
        });
    let arena = core.size().0.max(core.size().1).max(1.0);
    let others = Bounds::of(estimates.iter().flat_map(|e| &e.1).chain(landmarks_est));
    let view = core
        .union(others)
        .clamped_to(core.grown(arena))
        .grown(0.03 * arena);

    let (width, height, legend_width) = (760u32, 760u32, 250u32);
    let root = SVGBackend::new(path, (width + legend_width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (map, legend) = root.split_horizontally(width);
    let map = map.titled(title, ("sans-serif", 20))?;
    let (aw, ah) = map.dim_in_pixel();
    let plot_w = f64::from(aw.saturating_sub(2 * MARGIN + Y_LABELS).max(1));
    let plot_h = f64::from(ah.saturating_sub(2 * MARGIN + X_LABELS).max(1));
    let view = view.with_aspect(plot_w, plot_h);

    let mut chart = ChartBuilder::on(&map)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(view.lo.0..view.hi.0, view.lo.1..view.hi.1)?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .draw()?;

    let step = view.size().0.max(view.size().1) / (CURVE_POINTS as f64);
    let mut entries = vec![(Mark::Line(BLACK.stroke_width(2)), "ground truth".to_owned())];
    for piece in pieces_inside(&thin_by_distance(truth, step), view) {
        chart.draw_series(std::iter::once(PathElement::new(
            piece,
            BLACK.stroke_width(2),
        )))?;
    }
    for (k, (name, points)) in estimates.iter().enumerate() {
        let c = color(k);
        for piece in pieces_inside(&thin_by_distance(points, step), view) {
            chart.draw_series(std::iter::once(PathElement::new(piece, c.stroke_width(1))))?;
        }
        entries.push((Mark::Line(c.stroke_width(2)), (*name).to_owned()));
    }
    if let Some(&start) = truth.first().filter(|p| view.contains(**p)) {
        chart.draw_series(std::iter::once(Circle::new(
            start,
            6,
            BLACK.stroke_width(2),
        )))?;
        entries.push((Mark::Ring(BLACK.stroke_width(2)), "start".to_owned()));
    }
    let disk_color = color(0).mix(0.7);
    for &(center, radius) in disks {
        for piece in pieces_inside(&circle(center, radius, 48), view) {
            chart.draw_series(std::iter::once(PathElement::new(
                piece,
                disk_color.stroke_width(1),
            )))?;
        }
    }
    if !disks.is_empty() {
        entries.push((
            Mark::Ring(disk_color.stroke_width(1)),
            "uncertainty disk".to_owned(),
        ));
    }
    chart.draw_series(
        landmarks_true
            .iter()
            .filter(|p| view.contains(**p))
            .map(|&p| Cross::new(p, 6, BLACK.stroke_width(2))),
    )?;
    entries.push((
        Mark::Cross(BLACK.stroke_width(2)),
        "landmark (surveyed)".to_owned(),
    ));
    if !landmarks_est.is_empty() {
        let c = color(0);
        chart.draw_series(
            landmarks_est
                .iter()
                .filter(|p| view.contains(**p))
                .map(|&p| Circle::new(p, 5, c.stroke_width(2))),
        )?;
        entries.push((
            Mark::Ring(c.stroke_width(2)),
            "landmark (estimated)".to_owned(),
        ));
    }
    side_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}

/// `(t, y)` thinned to the minimum and maximum of each of about `CURVE_POINTS / 2` bins, in
/// time order: the envelope, spikes included.
fn envelope(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    let bin = n.div_ceil(CURVE_POINTS / 2).max(1);
    let mut out = Vec::with_capacity(2 * n.div_ceil(bin));
    for start in (0..n).step_by(bin) {
        let end = (start + bin).min(n);
        let finite = (start..end).filter(|&i| y[i].is_finite());
        let lo = finite.clone().min_by(|&a, &b| y[a].total_cmp(&y[b]));
        let hi = finite.max_by(|&a, &b| y[a].total_cmp(&y[b]));
        if let (Some(lo), Some(hi)) = (lo, hi) {
            let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
            out.push((t[a], y[a]));
            if b != a {
                out.push((t[b], y[b]));
            }
        }
    }
    out
}

fn value_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let top = values.filter(|v| v.is_finite()).fold(0.0, f64::max);
    0.0..if top > 0.0 { 1.05 * top } else { 1.0 }
}

/// Position error over time, one curve per series, with the 99 % disk radius of the first
/// series shaded under its dashed curve and the times where that series leaves the disk (a
/// miss) marked in red along the bottom.
///
/// # Errors
/// When a series or the radius does not have one value per time, or on a drawing failure.
pub fn errors(
    path: &Path,
    title: &str,
    t: &[f64],
    series: &[(&str, Vec<f64>)],
    radius: Option<Vec<f64>>,
) -> AnyResult<()> {
    for (name, s) in series {
        if s.len() != t.len() {
            return Err(format!(
                "errors plot: {name} has {} values for {} times",
                s.len(),
                t.len()
            )
            .into());
        }
    }
    if let Some(r) = &radius
        && r.len() != t.len()
    {
        return Err(format!(
            "errors plot: radius has {} values for {} times",
            r.len(),
            t.len()
        )
        .into());
    }
    let t_lo = t.first().copied().unwrap_or(0.0);
    let t_hi = t
        .last()
        .copied()
        .filter(|&h| h > t_lo)
        .unwrap_or(t_lo + 1.0);
    let y = value_range(
        series
            .iter()
            .flat_map(|s| s.1.iter())
            .chain(radius.iter().flatten())
            .copied(),
    );

    let (width, height, legend_width) = (900u32, 480u32, 300u32);
    let root = SVGBackend::new(path, (width + legend_width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot, legend) = root.split_horizontally(width);
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, ("sans-serif", 20))
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(t_lo..t_hi, y.clone())?;
    chart
        .configure_mesh()
        .x_desc("time since start [s]")
        .y_desc("position error [m]")
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .draw()?;

    let mut entries = Vec::new();
    if let Some(r) = &radius {
        let c = color(0);
        let upper = envelope(t, r);
        let mut band = upper.clone();
        if let (Some(&(a, _)), Some(&(b, _))) = (upper.first(), upper.last()) {
            band.extend([(b, 0.0), (a, 0.0)]);
        }
        chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.12))))?;
        chart.draw_series(DashedLineSeries::new(upper, 6, 4, c.stroke_width(1)))?;
        entries.push((
            Mark::Dashed(c.stroke_width(1)),
            "99 % disk radius".to_owned(),
        ));
        entries.push((Mark::Fill(c.mix(0.12)), "inside: a hit".to_owned()));
    }
    for (k, (name, s)) in series.iter().enumerate() {
        let c = color(k);
        chart.draw_series(LineSeries::new(envelope(t, s), c.stroke_width(1)))?;
        entries.push((Mark::Line(c.stroke_width(2)), (*name).to_owned()));
    }
    if let (Some(r), Some((_, first))) = (&radius, series.first()) {
        let miss: Vec<bool> = first.iter().zip(r).map(|(e, r)| e > r).collect();
        let count = miss.iter().filter(|&&m| m).count();
        // Samples without ground truth (NaN error) are neither hits nor misses.
        let scored = first
            .iter()
            .zip(r)
            .filter(|(e, r)| e.is_finite() && r.is_finite())
            .count();
        // Runs of misses as red bars, at least 1/1000 of the axis wide so a lone one shows.
        let min_width = (t_hi - t_lo) / 1000.0;
        let strip = 0.03 * (y.end - y.start);
        let red = RGBColor(220, 0, 0);
        let mut k = 0;
        while k < miss.len() {
            if !miss[k] {
                k += 1;
                continue;
            }
            let start = k;
            while k < miss.len() && miss[k] {
                k += 1;
            }
            let (a, b) = (t[start], t[k - 1].max(t[start] + min_width));
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, 0.0), (b, strip)],
                red.filled(),
            )))?;
        }
        let share = 100.0 * count as f64 / scored.max(1) as f64;
        entries.push((
            Mark::Fill(red.to_rgba()),
            format!("miss: {count} of {scored} ({share:.1} %)"),
        ));
    }
    side_legend(&legend, &entries)?;
    root.present()?;
    Ok(())
}

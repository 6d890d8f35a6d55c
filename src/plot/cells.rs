//! Partitions side by side: V, gV, dgV (or any cells) with the uncertainty disks.

use std::path::Path;

use plotters::prelude::*;

use super::{
    check_side, circle, closed, draw_cell, region_ranges, region_size, robot_color, write_svg,
};
use crate::error::Result;
use crate::geometry::{Cell, ConvexPolygon, Disk};

/// How [`cells`] looks.
#[derive(Debug, Clone, PartialEq)]
pub struct CellsOptions {
    /// Width of one panel in pixels (100–10,000); the height follows the region's aspect.
    pub panel_width: u32,
    /// A caption above all panels (`None`: none; each panel has its own label).
    pub title: Option<String>,
}

impl Default for CellsOptions {
    fn default() -> Self {
        Self {
            panel_width: 480,
            title: None,
        }
    }
}

/// One panel per `(label, cells)`, side by side: the region (lightly shaded), cell $i$ filled
/// and outlined in robot $i$'s colour, and on every panel the disks $D_i$ (circles) and their
/// centres (dots). Empty cells are skipped.
///
/// ```
/// use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner};
/// use coverage_control::nalgebra::Point2;
/// use coverage_control::plot::{CellsOptions, cells};
///
/// let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 8.0))?;
/// let disks = [
///     Disk::new(Point2::new(2.0, 2.0), 0.5)?,
///     Disk::new(Point2::new(7.0, 3.0), 0.8)?,
///     Disk::new(Point2::new(5.0, 6.0), 0.3)?,
/// ];
/// let centres: Vec<_> = disks.iter().map(Disk::center).collect();
/// let mut partitioner = Partitioner::new();
/// let v = partitioner.voronoi_cells(&region, &centres)?;
/// let (mut gv, mut dgv) = (Vec::new(), Vec::new());
/// partitioner.guaranteed_and_dual_cells_into(&region, &disks, 1e-3, &mut gv, &mut dgv)?;
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("cells.svg");
/// let panels = [("V", &v[..]), ("gV", &gv[..]), ("dgV", &dgv[..])];
/// cells(&path, &region, &panels, &disks, &CellsOptions::default())?;
/// assert!(std::fs::read_to_string(&path)?.contains("dgV"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`Error::InvalidParameter`](crate::Error::InvalidParameter) for a panel width outside its
/// range or a figure wider than 10,000 pixels; [`Error::Plot`](crate::Error::Plot) if the file
/// cannot be written.
pub fn cells(
    path: impl AsRef<Path>,
    region: &ConvexPolygon,
    panels: &[(&str, &[Cell])],
    disks: &[Disk],
    options: &CellsOptions,
) -> Result<()> {
    let path = path.as_ref();
    check_side("panel_width", options.panel_width, 100)?;
    let count = u32::try_from(panels.len().max(1)).unwrap_or(u32::MAX);
    let caption = if options.title.is_some() { 40 } else { 0 };
    let (panel_w, panel_h) = region_size(region, options.panel_width, (20, 40));
    let width = panel_w.saturating_mul(count);
    check_side("figure width (panel_width × panels)", width, 100)?;
    let size = (width, panel_h + caption);
    let (xr, yr) = region_ranges(region);
    write_svg(path, size, |root| {
        root.fill(&WHITE)?;
        let body = match &options.title {
            Some(title) => root.titled(title, ("sans-serif", 24))?,
            None => root.clone(),
        };
        let areas = body.split_evenly((1, panels.len().max(1)));
        for (area, (label, cells)) in areas.iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(*label, ("sans-serif", 22))
                .margin(10)
                .build_cartesian_2d(xr.clone(), yr.clone())?;
            let outline: Vec<_> = closed(region.vertices());
            chart.draw_series(std::iter::once(Polygon::new(outline, BLACK.mix(0.05))))?;
            for (k, cell) in cells.iter().enumerate() {
                let c = robot_color(k);
                draw_cell(&mut chart, cell, c.mix(0.3), c.stroke_width(2))?;
            }
            for d in disks {
                let centre = (d.center().x, d.center().y);
                if d.radius() > 0.0 {
                    chart.draw_series(std::iter::once(PathElement::new(
                        circle(centre, d.radius(), 60),
                        BLACK.stroke_width(1),
                    )))?;
                }
                chart.draw_series(std::iter::once(Circle::new(centre, 2, BLACK.filled())))?;
            }
        }
        Ok(())
    })
}

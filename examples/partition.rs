//! Draws a small team's Voronoi, guaranteed and dual-guaranteed cells, with the uncertainty
//! disks, as one SVG picture (three panels).
//!
//! `cargo run --release --example partition -- [--out DIR]` (default `out/partition`).

use std::error::Error;
use std::path::{Path, PathBuf};

use coverage_control::geometry::{Cell, ConvexPolygon, Disk, Partitioner};
use nalgebra::Point2;
use plotters::prelude::*;

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let mut dir = PathBuf::from("out/partition");
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => dir = PathBuf::from(args.next().ok_or("--out needs a directory")?),
            other => {
                return Err(
                    format!("unknown argument {other}; usage: partition [--out DIR]").into(),
                );
            }
        }
    }
    let path = draw(&dir)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Computes the three partitions of a fixed team and draws them into `dir/partition.svg`.
pub fn draw(dir: &Path) -> Result<PathBuf, Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;

    let region = ConvexPolygon::rectangle(Point2::new(0.0, 0.0), Point2::new(10.0, 8.0))?;
    let team = [
        ((1.8, 1.5), 0.5),
        ((5.0, 2.0), 0.7),
        ((8.2, 1.4), 0.4),
        ((2.5, 5.5), 0.6),
        ((5.5, 5.0), 0.3),
        ((8.0, 6.3), 0.8),
        ((4.0, 7.2), 0.4),
    ];
    let disks = team
        .iter()
        .map(|&((x, y), r)| Disk::new(Point2::new(x, y), r))
        .collect::<Result<Vec<_>, _>>()?;
    let sites: Vec<_> = disks.iter().map(Disk::center).collect();
    let mut partitioner = Partitioner::new();
    let v = partitioner.voronoi_cells(&region, &sites)?;
    let (mut gv, mut dgv) = (Vec::new(), Vec::new());
    partitioner.guaranteed_and_dual_cells_into(&region, &disks, 1e-3, &mut gv, &mut dgv)?;

    let path = dir.join("partition.svg");
    let root = SVGBackend::new(&path, (1500, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    for (panel, (title, cells)) in panels.iter().zip([("V", &v), ("gV", &gv), ("dgV", &dgv)]) {
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 22))
            .margin(10)
            .build_cartesian_2d(-0.2..10.2, -0.2..8.2)?;
        let outline: Vec<_> = region.vertices().iter().map(|p| (p.x, p.y)).collect();
        chart.draw_series(std::iter::once(Polygon::new(outline, BLACK.mix(0.05))))?;
        for (k, cell) in cells.iter().enumerate() {
            draw_cell(&mut chart, cell, Palette99::pick(k))?;
        }
        for d in &disks {
            chart.draw_series(std::iter::once(Circle::new(
                (d.center().x, d.center().y),
                // Pixels per region unit in a panel about 480 px wide for 10.4 units.
                (d.radius() * 46.0) as i32,
                BLACK.stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                (d.center().x, d.center().y),
                2,
                BLACK.filled(),
            )))?;
        }
    }
    root.present()?;
    Ok(path.clone())
}

fn draw_cell<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    cell: &Cell,
    color: PaletteColor<Palette99>,
) -> Result<(), Box<dyn Error>>
where
    DB::ErrorType: 'static,
{
    if cell.is_empty() {
        return Ok(());
    }
    let pts: Vec<_> = cell.vertices().iter().map(|p| (p.x, p.y)).collect();
    chart.draw_series(std::iter::once(Polygon::new(pts.clone(), color.mix(0.3))))?;
    let mut closed = pts;
    closed.push(closed[0]);
    chart.draw_series(std::iter::once(PathElement::new(
        closed,
        color.stroke_width(2),
    )))?;
    Ok(())
}

//! Draws a small team's Voronoi, guaranteed and dual-guaranteed cells, with the uncertainty
//! disks, as one SVG picture (three panels, `coverage_control::plot::cells`).
//!
//! `cargo run --release --example partition [-- --out DIR]` (default `out/partition`).

use std::error::Error;
use std::path::{Path, PathBuf};

use clap::Parser;
use coverage_control::geometry::{ConvexPolygon, Disk, Partitioner};
use coverage_control::plot::{self, CellsOptions};
use nalgebra::Point2;

/// Draws the V, gV and dgV cells of a fixed team of seven uncertain robots.
#[derive(Parser)]
struct Args {
    /// Folder for partition.svg.
    #[arg(long, default_value = "out/partition")]
    out: PathBuf,
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = Args::parse();
    let path = draw(&args.out)?;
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
    let panels = [("V", &v[..]), ("gV", &gv[..]), ("dgV", &dgv[..])];
    plot::cells(&path, &region, &panels, &disks, &CellsOptions::default())?;
    Ok(path)
}

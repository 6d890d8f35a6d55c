//! A legend drawn in its own area beside a figure, so that it hides nothing: one entry per
//! row, a symbol and its label.
//!
//! Plain plotters, nothing of the crate's own: the MRCLAM example draws its figures with the
//! same legend and includes this file (`#[path]`), so each side uses only some of the marks.

use plotters::coord::Shift;
use plotters::prelude::*;

/// A legend entry's symbol.
#[allow(dead_code)] // shared with examples/mrclam, which draws other marks than the library
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    /// A solid line.
    Line(ShapeStyle),
    /// A dashed line.
    Dashed(ShapeStyle),
    /// A filled black triangle.
    Triangle,
    /// A ring.
    Ring(ShapeStyle),
    /// A cross.
    Cross(ShapeStyle),
    /// A filled square.
    Fill(RGBAColor),
}

/// Draws `entries` down the left of `area`, 28 pixels a row.
pub(crate) fn side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Mark, String)],
) -> Result<(), Box<dyn std::error::Error>>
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

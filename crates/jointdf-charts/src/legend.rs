//! The legend panel right of a plot, and the marker shapes of scatter charts.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::colors::{Rgb, rgb};
use crate::{ChartError, FONT, err};

/// The symbol of a legend entry.
#[derive(Clone, Debug)]
pub(crate) enum LegendSym {
    Line { color: Rgb, dashed: bool },
    Circle { color: Rgb, filled: bool },
    Shape { color: Rgb, shape: usize },
    Swatch(Rgb),
}

/// One row of a legend.
#[derive(Clone, Debug)]
pub(crate) struct LegendEntry {
    pub(crate) sym: LegendSym,
    pub(crate) text: String,
}

/// The width of the legend panel for `entries` (0 without entries).
pub(crate) fn legend_width(entries: &[LegendEntry]) -> u32 {
    if entries.is_empty() {
        return 0;
    }
    let chars = entries
        .iter()
        .map(|e| e.text.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (chars * 7 + 52).clamp(120, 300)
}

/// Draws `entries` in `area`, the first row at `top`; rows that do not fit are
/// summarised as "... and n more".
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
) -> Result<(), ChartError> {
    let (_, h) = area.dim_in_pixel();
    let row = 19;
    let max_rows = ((h as i32 - top - 20) / row).max(1) as usize;
    let font = (FONT, 13).into_font().color(&BLACK);
    let shown = if entries.len() > max_rows {
        max_rows - 1
    } else {
        entries.len()
    };
    for (i, e) in entries.iter().take(shown).enumerate() {
        let y = top + row * i as i32;
        let (x0, x1) = (6, 34);
        match e.sym {
            LegendSym::Line { color, dashed } => {
                let st = ShapeStyle::from(&rgb(color)).stroke_width(2);
                if dashed {
                    for s in [x0, x0 + 11, x0 + 22] {
                        area.draw(&PathElement::new(vec![(s, y), (s + 6, y)], st))
                            .map_err(err)?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x0, y), (x1, y)], st))
                        .map_err(err)?;
                }
            }
            LegendSym::Circle { color, filled } => {
                let st = if filled {
                    ShapeStyle::from(&rgb(color)).filled()
                } else {
                    ShapeStyle::from(&rgb(color)).stroke_width(2)
                };
                area.draw(&Circle::new((20, y), 5, st)).map_err(err)?;
            }
            LegendSym::Shape { color, shape } => {
                draw_shape(area, (20, y), shape, rgb(color))?;
            }
            LegendSym::Swatch(c) => {
                area.draw(&Rectangle::new(
                    [(x0 + 4, y - 6), (x1 - 4, y + 6)],
                    rgb(c).filled(),
                ))
                .map_err(err)?;
                area.draw(&Rectangle::new(
                    [(x0 + 4, y - 6), (x1 - 4, y + 6)],
                    BLACK.mix(0.5),
                ))
                .map_err(err)?;
            }
        }
        area.draw(&Text::new(e.text.clone(), (x1 + 8, y - 7), font.clone()))
            .map_err(err)?;
    }
    if shown < entries.len() {
        let y = top + row * shown as i32;
        area.draw(&Text::new(
            format!("… and {} more", entries.len() - shown),
            (10, y - 7),
            font.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Scatter marker shapes: circle, triangle, square, diamond, cross.
pub(crate) fn draw_shape<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    shape: usize,
    color: RGBColor,
) -> Result<(), ChartError> {
    let st = ShapeStyle::from(&color).stroke_width(2);
    let r = 5;
    match shape % 5 {
        0 => area.draw(&Circle::new((x, y), r, st)).map_err(err),
        1 => area
            .draw(&PathElement::new(
                vec![
                    (x, y - r - 1),
                    (x + r + 1, y + r),
                    (x - r - 1, y + r),
                    (x, y - r - 1),
                ],
                st,
            ))
            .map_err(err),
        2 => area
            .draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], st))
            .map_err(err),
        3 => area
            .draw(&PathElement::new(
                vec![
                    (x, y - r - 1),
                    (x + r + 1, y),
                    (x, y + r + 1),
                    (x - r - 1, y),
                    (x, y - r - 1),
                ],
                st,
            ))
            .map_err(err),
        _ => {
            area.draw(&PathElement::new(vec![(x - r, y - r), (x + r, y + r)], st))
                .map_err(err)?;
            area.draw(&PathElement::new(vec![(x - r, y + r), (x + r, y - r)], st))
                .map_err(err)
        }
    }
}

//! Heat map of one cell field over the y–z plane (y across, z up), with the shear band outlined
//! and a labelled scale. Colour: one character holds two rows of cells (`▀`, upper cell in the
//! foreground, lower in the background). Monochrome: one glyph of the ramp per character.
//!
//! By default only bulk cells (φ ≥ [`BULK_MIN_PACKING_FRACTION`], the analysis's own threshold)
//! are coloured and set the scale: the near-empty cells at the surface would swamp it (an
//! inertial number of 1e18 there, 1e-3 in the bed); `b` shows every cell.

use crate::app::LOG_SCALE_FIELDS;
use crate::palette::{Palette, RAMP};
use lsc_shared::fields::{BULK_MIN_PACKING_FRACTION, FieldsFrame};
use lsc_shared::format;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget};

/// The finite minimum and maximum of `values` (None when there is none).
pub fn range(values: &[f32]) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &v in values.iter().filter(|v| v.is_finite()) {
        lo = lo.min(f64::from(v));
        hi = hi.max(f64::from(v));
    }
    lo.is_finite().then_some((lo, hi))
}

/// A value as a length in mm when the unit is m, else as it is.
pub fn display_unit(unit: &str) -> (&str, f64) {
    match unit {
        "m" => ("mm", 1e3),
        "1" => ("", 1.0),
        u => (u, 1.0),
    }
}

/// Index of the cell of `edges` (ascending) holding `x`, if any.
fn cell_of(edges: &[f32], x: f64) -> Option<usize> {
    let n = edges.len().checked_sub(1)?;
    let i = edges.partition_point(|&e| f64::from(e) <= x);
    (i >= 1 && i <= n).then(|| i - 1)
}

/// The band's left and right edges (y, m) in row `iz`: from `band_centre` ± `band_width`/2, or
/// where the `shear_band` cell field changes.
pub fn band_edges(frame: &FieldsFrame, iz: usize) -> Option<(f64, f64)> {
    let c = frame.get("band_centre")?;
    let w = frame.get("band_width")?;
    if let (Some(&c), Some(&w)) = (c.value.get(iz), w.value.get(iz))
        && c.is_finite()
        && w.is_finite()
        && w > 0.0
    {
        let (c, w) = (f64::from(c), f64::from(w));
        return Some((c - w / 2.0, c + w / 2.0));
    }
    let band = frame.get("shear_band")?;
    let ny = frame.layout().ny;
    let row = band.value.get(iz * ny..(iz + 1) * ny)?;
    let first = row.iter().position(|&v| v > 0.5)?;
    let last = row.iter().rposition(|&v| v > 0.5)?;
    let y = frame.y_edges();
    Some((f64::from(y[first]), f64::from(y[last + 1])))
}

/// The height the map shows up to, m: a little above the highest surface point (the grid
/// reaches higher than the grains do), or None to show the whole grid.
pub fn visible_top(frame: &FieldsFrame) -> Option<f64> {
    let z = frame.z_edges();
    let (z0, z1) = (f64::from(*z.first()?), f64::from(*z.last()?));
    let (_, h) = range(frame.get("surface_height")?.value)?;
    let dz = (z1 - z0) / (z.len().max(2) - 1) as f64;
    (h > z0).then(|| (h + 0.1 * (h - z0) + dz).min(z1))
}

/// The cells below `top` (all cells without one): the rows of cells the map shows.
pub fn visible_cells<'v>(frame: &FieldsFrame, values: &'v [f32], top: Option<f64>) -> &'v [f32] {
    let Some(top) = top else {
        return values;
    };
    let layout = frame.layout();
    let z = frame.z_edges();
    let rows = (0..layout.nz)
        .take_while(|&iz| f64::from(z[iz]) < top)
        .count();
    &values[..(rows * layout.ny).min(values.len())]
}

/// How values become positions 0…1 on the colour ramp: linear between the lowest and highest
/// shown, or by their logarithm for the fields of [`LOG_SCALE_FIELDS`] (a linear scale over
/// four decades is one colour with two bright cells). A log scale needs a positive maximum; its
/// lowest colour is the lowest positive value, and values at or below zero take it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    /// Value at the bottom of the ramp (display units as given).
    pub lo: f64,
    /// Value at the top of the ramp.
    pub hi: f64,
    /// Logarithmic.
    pub log: bool,
}

impl ColourScale {
    /// The scale of `values` (the shown cells) for `field`; None without a finite value.
    pub fn of(field: &str, values: &[f32]) -> Option<Self> {
        let (lo, hi) = range(values)?;
        let positive = values
            .iter()
            .filter(|v| v.is_finite() && **v > 0.0)
            .map(|&v| f64::from(v))
            .fold(f64::INFINITY, f64::min);
        if LOG_SCALE_FIELDS.contains(&field) && hi > 0.0 && positive < hi {
            return Some(Self {
                lo: positive,
                hi,
                log: true,
            });
        }
        Some(Self { lo, hi, log: false })
    }

    /// Position of `v` on the ramp, 0…1 (clamped).
    pub fn position(&self, v: f64) -> f64 {
        let x = if self.log {
            (v.max(self.lo).log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else if self.hi > self.lo {
            (v - self.lo) / (self.hi - self.lo)
        } else {
            0.0
        };
        x.clamp(0.0, 1.0)
    }
}

/// The heat map of `field` (a catalogue name of a cell field).
pub struct HeatMap<'a> {
    /// The frame.
    pub frame: Option<&'a FieldsFrame>,
    /// The catalogue name of the field.
    pub field: &'a str,
    /// Colours or glyphs.
    pub palette: Palette,
    /// The surrounding block (its title is set here).
    pub block: Block<'a>,
    /// Colour only bulk cells (φ ≥ [`BULK_MIN_PACKING_FRACTION`]).
    pub bulk_only: bool,
}

/// `values` with the cells that are not bulk (φ below [`BULK_MIN_PACKING_FRACTION`] or unknown)
/// set to NaN; as they are when the frame has no packing fraction.
pub fn bulk_cells(frame: &FieldsFrame, values: &[f32]) -> Vec<f32> {
    let Some(phi) = frame.get("packing_fraction") else {
        return values.to_vec();
    };
    values
        .iter()
        .zip(phi.value)
        .map(|(&v, &p)| {
            if f64::from(p) >= BULK_MIN_PACKING_FRACTION {
                v
            } else {
                f32::NAN
            }
        })
        .collect()
}

impl Widget for HeatMap<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Some(frame) = self.frame else {
            let inner = self.block.inner(area);
            self.block.title(" heat map ").render(area, buf);
            Paragraph::new(super::NO_FIELDS)
                .wrap(ratatui::widgets::Wrap { trim: true })
                .render(inner, buf);
            return;
        };
        let Some(field) = frame.get(self.field) else {
            self.block.render(area, buf);
            return;
        };
        let (unit, scale) = display_unit(field.entry.unit);
        let masked;
        let cells: &[f32] = if self.bulk_only {
            masked = bulk_cells(frame, field.value);
            &masked
        } else {
            field.value
        };
        let window = format!(
            "window {}–{} s",
            format::significant(frame.header.window_from_s, 3),
            format::significant(frame.header.header.sim_time_s, 3)
        );
        let title = Line::from(vec![
            Span::styled(
                format!(" {} ", field.entry.label),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Span::raw(format!(
                "{} · y–z · {window} ",
                self.field.replace('_', " ")
            )),
        ]);
        let top = visible_top(frame);
        let scale_of_values = ColourScale::of(self.field, visible_cells(frame, cells, top));
        let which = if self.bulk_only {
            format!("φ≥{BULK_MIN_PACKING_FRACTION} ")
        } else {
            "all ".to_string()
        };
        let scale_line = match scale_of_values {
            Some(ColourScale { lo, hi, log }) => {
                let mut spans = vec![Span::raw(format!(
                    " {which}{}{} ",
                    if log { "log " } else { "" },
                    format::significant(lo * scale, 3)
                ))];
                for k in 0..6 {
                    let x = k as f64 / 5.0;
                    spans.push(if self.palette.is_mono() {
                        Span::raw(Palette::glyph(x).to_string())
                    } else {
                        Span::styled("█", Style::default().fg(self.palette.color(x)))
                    });
                }
                spans.push(Span::raw(format!(
                    " {} {unit} ",
                    format::significant(hi * scale, 3)
                )));
                Line::from(spans).right_aligned()
            }
            None => Line::from(" no values yet ").right_aligned(),
        };
        let block = self.block.title(title).title(scale_line);
        let inner = block.inner(area);
        block.render(area, buf);
        if inner.width < 12 || inner.height < 3 {
            return;
        }
        let y_edges = frame.y_edges();
        let z_edges = frame.z_edges();
        let (Some(&y0), Some(&y1), Some(&z0), Some(&z1)) = (
            y_edges.first(),
            y_edges.last(),
            z_edges.first(),
            z_edges.last(),
        ) else {
            return;
        };
        let (y0, y1, z0) = (f64::from(y0), f64::from(y1), f64::from(z0));
        let z1 = top.unwrap_or(f64::from(z1));
        // Gutter for z labels on the left, one row for y labels at the bottom.
        let gutter = 6u16;
        let plot = Rect {
            x: inner.x + gutter,
            y: inner.y,
            width: inner.width - gutter,
            height: inner.height - 1,
        };
        let ny = frame.layout().ny;
        let sub_rows = if self.palette.is_mono() { 1 } else { 2 };
        let rows = usize::from(plot.height) * sub_rows;
        let value_at = |cx: u16, r: usize| -> Option<f64> {
            let y = y0 + (f64::from(cx) + 0.5) / f64::from(plot.width) * (y1 - y0);
            let z = z1 - (r as f64 + 0.5) / rows as f64 * (z1 - z0);
            let iy = cell_of(y_edges, y)?;
            let iz = cell_of(z_edges, z)?;
            let v = *cells.get(iz * ny + iy)?;
            let colour_scale = scale_of_values?;
            v.is_finite().then(|| colour_scale.position(f64::from(v)))
        };
        for cy in 0..plot.height {
            for cx in 0..plot.width {
                let Some(cell) = buf.cell_mut((plot.x + cx, plot.y + cy)) else {
                    continue;
                };
                if self.palette.is_mono() {
                    let g = value_at(cx, usize::from(cy)).map_or(RAMP[0], Palette::glyph);
                    cell.set_char(g);
                } else {
                    let upper = value_at(cx, 2 * usize::from(cy));
                    let lower = value_at(cx, 2 * usize::from(cy) + 1);
                    let color = |v: Option<f64>| v.map_or(Color::Reset, |x| self.palette.color(x));
                    match (upper, lower) {
                        (None, None) => {
                            cell.set_char(' ');
                        }
                        _ => {
                            cell.set_char('▀').set_fg(color(upper)).set_bg(color(lower));
                        }
                    }
                }
            }
            // The band outline at this height.
            let z = z1 - (f64::from(cy) + 0.5) / f64::from(plot.height) * (z1 - z0);
            if let Some(iz) = cell_of(z_edges, z)
                && let Some((left, right)) = band_edges(frame, iz)
            {
                for edge in [left, right] {
                    let cx = ((edge - y0) / (y1 - y0) * f64::from(plot.width)).round();
                    if cx >= 0.0 && cx < f64::from(plot.width) {
                        let x = plot.x + cx as u16;
                        if let Some(cell) = buf.cell_mut((x, plot.y + cy)) {
                            let bg = if self.palette.is_mono() {
                                Color::Reset
                            } else {
                                value_at(cx as u16, 2 * usize::from(cy) + 1)
                                    .map_or(Color::Reset, |v| self.palette.color(v))
                            };
                            cell.set_char(if self.palette.is_mono() { '|' } else { '┆' })
                                .set_fg(if self.palette.is_mono() {
                                    Color::Reset
                                } else {
                                    Color::White
                                })
                                .set_bg(bg);
                        }
                    }
                }
            }
        }
        // Axes: z (mm) at the top and bottom of the gutter, y (mm) under the plot.
        let mm = |v: f64| format::significant(v * 1e3, 3);
        buf.set_stringn(
            inner.x,
            plot.y,
            format!("{:>5}", mm(z1)),
            5,
            Style::default(),
        );
        buf.set_stringn(
            inner.x,
            plot.y + plot.height - 1,
            format!("{:>5}", mm(z0)),
            5,
            Style::default(),
        );
        if plot.height > 4 {
            buf.set_stringn(
                inner.x,
                plot.y + plot.height / 2,
                "z mm",
                5,
                Style::default(),
            );
        }
        let bottom = inner.y + inner.height - 1;
        let left = mm(y0);
        let right = mm(y1);
        buf.set_stringn(
            plot.x,
            bottom,
            &left,
            usize::from(plot.width),
            Style::default(),
        );
        let label = if self.palette.is_mono() {
            "y mm · | band"
        } else {
            "y mm · ┆ band"
        };
        let mid = plot.x + plot.width.saturating_sub(label.chars().count() as u16) / 2;
        buf.set_stringn(
            mid,
            bottom,
            label,
            usize::from(plot.width),
            Style::default(),
        );
        let rx = (plot.x + plot.width).saturating_sub(right.len() as u16);
        buf.set_stringn(rx, bottom, &right, right.len(), Style::default());
    }
}

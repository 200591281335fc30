//! A legend drawn beside the plot rather than over it, so it never hides
//! obstacles or curves.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::FAMILY;
use crate::output::DrawFailure;

/// What the sample in front of a label looks like.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    /// A path or curve: a short thick line.
    Line(RGBColor),
    /// A start: a filled circle.
    Start,
    /// A goal: an open square.
    Goal,
    /// A moving obstacle: its filled shape colour and its thin track.
    Mover,
    /// An obstacle the map lacks: a filled square in its colour.
    Unmapped,
}

pub(crate) const FONT_SIZE: f64 = 15.0;
const SAMPLE_W: i32 = 28;
const GAP: i32 = 8;
const PAD: i32 = 8;
const ROW_H: i32 = 22;
/// Space between the plot and the legend box.
pub(crate) const OFFSET: u32 = 16;

/// Start/goal markers and mover styling shared with the map figure.
pub(crate) const MARKER: RGBColor = BLACK;
pub(crate) const MOVER_TRACK: RGBColor = RGBColor(30, 90, 200);
pub(crate) const MOVER_FILL: RGBColor = RGBColor(160, 190, 240);
/// Unmapped obstacles ([`ftrnav_map::Map::unmapped`]): orange, apart from
/// the black mapped ones.
pub(crate) const UNMAPPED_FILL: RGBColor = RGBColor(230, 120, 20);

#[derive(Debug, Default)]
pub(crate) struct Legend {
    entries: Vec<(Mark, String)>,
}

impl Legend {
    pub(crate) fn push(&mut self, mark: Mark, label: impl Into<String>) {
        let label = label.into();
        if !label.is_empty() {
            self.entries.push((mark, label));
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    fn text_width(label: &str) -> i32 {
        // Measuring fails only without a font; a rough estimate then keeps
        // the layout usable.
        (FAMILY, FONT_SIZE).into_font().box_size(label).map_or(label.chars().count() as i32 * 9, |(w, _)| w as i32)
    }

    /// Width of the legend box (0 when empty), not counting [`OFFSET`].
    pub(crate) fn width(&self) -> u32 {
        let text = self.entries.iter().map(|(_, l)| Self::text_width(l)).max().unwrap_or(0);
        if self.is_empty() { 0 } else { (PAD + SAMPLE_W + GAP + text + PAD) as u32 }
    }

    /// Height of the legend box (0 when empty).
    pub(crate) fn height(&self) -> u32 {
        if self.is_empty() { 0 } else { (2 * PAD + ROW_H * self.entries.len() as i32) as u32 }
    }

    /// Draws the box with its top-left corner at `(x, y)` of `area`.
    pub(crate) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (x, y): (i32, i32),
    ) -> Result<(), DrawFailure> {
        if self.is_empty() {
            return Ok(());
        }
        let (w, h) = (self.width() as i32, self.height() as i32);
        area.draw(&Rectangle::new([(x, y), (x + w, y + h)], WHITE.filled()))?;
        area.draw(&Rectangle::new([(x, y), (x + w, y + h)], RGBColor(160, 160, 160)))?;
        let text =
            TextStyle::from((FAMILY, FONT_SIZE).into_font()).color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        for (i, (mark, label)) in self.entries.iter().enumerate() {
            let cy = y + PAD + ROW_H * i as i32 + ROW_H / 2;
            let sx = x + PAD;
            let cx = sx + SAMPLE_W / 2;
            match *mark {
                Mark::Line(c) => {
                    area.draw(&PathElement::new(vec![(sx, cy), (sx + SAMPLE_W, cy)], c.stroke_width(3)))?;
                }
                Mark::Start => area.draw(&Circle::new((cx, cy), 6, MARKER.filled()))?,
                Mark::Goal => area.draw(&PathElement::new(square((cx, cy), 6), MARKER.stroke_width(2)))?,
                Mark::Mover => {
                    area.draw(&PathElement::new(vec![(sx, cy), (sx + SAMPLE_W, cy)], MOVER_TRACK.stroke_width(1)))?;
                    area.draw(&Rectangle::new([(cx - 6, cy - 6), (cx + 6, cy + 6)], MOVER_FILL.filled()))?;
                    area.draw(&PathElement::new(square((cx, cy), 6), MOVER_TRACK.stroke_width(1)))?;
                }
                Mark::Unmapped => {
                    area.draw(&Rectangle::new([(cx - 6, cy - 6), (cx + 6, cy + 6)], UNMAPPED_FILL.filled()))?;
                }
            }
            area.draw_text(label, &text, (sx + SAMPLE_W + GAP, cy))?;
        }
        Ok(())
    }
}

/// The closed outline of a square of half-side `r` pixels around `c`.
pub(crate) fn square((x, y): (i32, i32), r: i32) -> Vec<(i32, i32)> {
    vec![(x - r, y - r), (x + r, y - r), (x + r, y + r), (x - r, y + r), (x - r, y - r)]
}

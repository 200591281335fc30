//! Figures for ftrnav, written as SVG or PNG (picked by the file name).
//!
//! - [`render_map`] draws a [`MapFigure`]: the map's bounds as a frame,
//!   static obstacles filled black, movers (their track and their shape at
//!   step 0), start ● / goal □ markers and each planner's path in its own
//!   colour with a legend — the style of the paper's 30 × 30 m figures.
//!   Axes are in metres with equal aspect: a metre is as long along y as
//!   along x, and y points up.
//! - [`render_bars`] and [`render_lines`] draw result charts (decision time
//!   per controller, learning curves).
//!
//! Every file is written through a temporary file in the same folder and
//! renamed into place, so a failure never leaves a partial figure. Text uses
//! an embedded copy of DejaVu Sans (`fonts/`), so no system fonts or
//! fontconfig are needed at build or run time. The library never prints.
//!
//! ```
//! use ftrnav_map::{Map, Shape};
//! use ftrnav_plot::{MapFigure, PathLayer, palette, render_map};
//!
//! let mut map = Map::new("demo", [0.0, 0.0], [30.0, 30.0]);
//! map.obstacles.push(Shape::Box { center: [15.0, 15.0], size: [4.0, 2.0], angle_deg: 30.0 });
//!
//! let mut fig = MapFigure::new(&map);
//! fig.title = Some("demo".into());
//! fig.tasks.push(([3.0, 3.0], [27.0, 27.0]));
//! fig.paths.push(PathLayer::new("fuzzy", palette(0), vec![[3.0, 3.0], [10.0, 20.0], [27.0, 27.0]]));
//!
//! let dir = tempfile::tempdir().unwrap();
//! let out = dir.path().join("demo.svg");
//! render_map(&fig, &out).unwrap();
//! assert!(std::fs::read_to_string(&out).unwrap().contains("fuzzy"));
//! ```

// Tests may unwrap: a panic there is a failed test, not a user's crash.
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod charts;
mod error;
mod font;
mod legend;
mod map_figure;
mod output;
mod palette;

pub use charts::{render_bars, render_lines};
pub use error::PlotError;
pub use map_figure::{MapFigure, MapLayout, PathLayer, render_map};
pub use palette::palette;

/// An axis tick value printed without float noise: rounded to a thousandth
/// of the axis span, so 5.0 prints as "5" and 0.30000000000000004 as "0.3".
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = if span.is_finite() && span > 0.0 { 10f64.powi(span.log10().floor() as i32 - 3) } else { 1e-3 };
    let r = (v / step).round() * step;
    // Rounding may leave e.g. 0.30000000000000004; print as few digits as
    // the step needs.
    let decimals = (-step.log10().round()).max(0.0) as usize;
    let s = format!("{r:.decimals$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" { "0".into() } else { s }
}

#[cfg(test)]
mod tests {
    #[test]
    fn tick_labels_drop_float_noise() {
        use super::tick_label;
        assert_eq!(tick_label(5.0, 30.0), "5");
        assert_eq!(tick_label(0.30000000000000004, 1.2), "0.3");
        assert_eq!(tick_label(-0.0, 30.0), "0");
        assert_eq!(tick_label(0.00015, 0.001), "0.00015");
        assert_eq!(tick_label(2.5, 40.0), "2.5");
    }
}

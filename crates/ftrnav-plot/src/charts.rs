//! Plain charts for results: a bar chart (decision time per controller)
//! and a line chart (learning curves).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::FAMILY;
use crate::legend::{self, Legend, Mark};
use crate::output::{DrawFailure, Figure, write_figure};
use crate::{PlotError, palette, tick_label};

const MARGIN: u32 = 12;
const GRID: RGBColor = RGBColor(228, 228, 228);

fn rgb(i: usize) -> RGBColor {
    let (r, g, b) = palette(i);
    RGBColor(r, g, b)
}

/// A bar's value with three significant digits and no trailing zeros.
fn value_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Lower and upper y limits holding `values` and zero, with headroom.
fn y_limits(values: impl Iterator<Item = f64>, with_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if with_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        let d = hi.abs().max(1.0) * 0.5;
        return (lo - d, hi + d);
    }
    let span = hi - lo;
    let lo = if with_zero && lo == 0.0 { 0.0 } else { lo - 0.05 * span };
    (lo, hi + 0.1 * span)
}

struct Bars<'a> {
    title: &'a str,
    y_label: &'a str,
    bars: &'a [(String, f64)],
}

impl Figure for Bars<'_> {
    fn size(&self) -> (u32, u32) {
        ((120 + 90 * self.bars.len() as u32).max(480), 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        root.fill(&WHITE)?;
        // Bar i is centred on x = i. A plain numeric axis (rather than
        // plotters' segmented one, which mis-sizes a single bar) with the
        // names drawn under the bars by hand.
        let n = self.bars.len().max(1) as f64;
        let (lo, hi) = y_limits(self.bars.iter().map(|b| b.1), true);
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, (FAMILY, 20.0))
            .margin(MARGIN)
            .x_label_area_size(36)
            .y_label_area_size(72)
            .build_cartesian_2d(-0.5..n - 0.5, lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .max_light_lines(0)
            .bold_line_style(GRID)
            .y_desc(self.y_label)
            .y_label_formatter(&|v| tick_label(*v, hi - lo))
            .label_style((FAMILY, 13.0))
            .axis_desc_style((FAMILY, 15.0))
            .draw()?;
        let value_style = TextStyle::from((FAMILY, 12.0).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        let name_style = TextStyle::from((FAMILY, 13.0).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        let (_, bottom) = chart.backend_coord(&(0.0, lo));
        for (i, (name, v)) in self.bars.iter().enumerate() {
            let x = i as f64;
            chart.draw_series(std::iter::once(Rectangle::new([(x - 0.35, 0.0), (x + 0.35, *v)], rgb(i).filled())))?;
            let dy = if *v >= 0.0 { -3 } else { 15 };
            chart
                .plotting_area()
                .draw(&(EmptyElement::at((x, *v)) + Text::new(value_label(*v), (0, dy), value_style.clone())))?;
            let (px, _) = chart.backend_coord(&(x, lo));
            root.draw_text(name, &name_style, (px, bottom + 8))?;
        }
        Ok(())
    }
}

/// Writes a bar chart of `bars` (label, value) to `out` (SVG or PNG by
/// extension, atomically), one palette colour per bar and each value
/// printed above its bar. `y_label` should name the unit, e.g.
/// `"decision time (ms)"`.
pub fn render_bars(title: &str, y_label: &str, bars: &[(String, f64)], out: &Path) -> Result<(), PlotError> {
    if let Some((name, v)) = bars.iter().find(|b| !b.1.is_finite()) {
        return Err(PlotError::invalid(out, format!("bar {name:?} has the non-finite value {v}")));
    }
    write_figure(&Bars { title, y_label, bars }, out)
}

struct Lines<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [(String, Vec<(f64, f64)>)],
    legend: Legend,
}

const LINES_CHART_W: u32 = 640;

impl Figure for Lines<'_> {
    fn size(&self) -> (u32, u32) {
        let legend = if self.legend.is_empty() { 0 } else { legend::OFFSET + self.legend.width() + MARGIN };
        (LINES_CHART_W + legend, 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        root.fill(&WHITE)?;
        let points = || self.series.iter().flat_map(|s| s.1.iter());
        // The x axis spans the data exactly (no headroom) unless it is flat.
        let (xlo, xhi) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.0), h.max(p.0)));
        let (x0, x1) = if xhi > xlo { (xlo, xhi) } else { y_limits(points().map(|p| p.0), false) };
        let (y0, y1) = y_limits(points().map(|p| p.1), false);
        let (chart_area, _) = root.split_horizontally(LINES_CHART_W);
        let mut chart = ChartBuilder::on(&chart_area)
            .caption(self.title, (FAMILY, 20.0))
            .margin(MARGIN)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_label_formatter(&|v| tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .label_style((FAMILY, 13.0))
            .axis_desc_style((FAMILY, 15.0))
            .draw()?;
        for (i, (_, pts)) in self.series.iter().enumerate() {
            chart.draw_series(LineSeries::new(pts.iter().copied(), rgb(i).stroke_width(2)))?;
            if pts.len() == 1 {
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, rgb(i).filled())))?;
            }
        }
        let (px, py) = chart.plotting_area().get_base_pixel();
        let (pw, _) = chart.plotting_area().dim_in_pixel();
        self.legend.draw(root, (px + pw as i32 + legend::OFFSET as i32, py))?;
        Ok(())
    }
}

/// Writes a line chart of `series` (label, points (x, y)) to `out` (SVG or
/// PNG by extension, atomically), one palette colour per series, with a
/// legend beside the plot.
pub fn render_lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
    out: &Path,
) -> Result<(), PlotError> {
    if let Some((name, _)) = series.iter().find(|s| !s.1.iter().all(|p| p.0.is_finite() && p.1.is_finite())) {
        return Err(PlotError::invalid(out, format!("series {name:?} has a non-finite point")));
    }
    crate::font::ensure_registered();
    let mut legend = Legend::default();
    for (i, (name, _)) in series.iter().enumerate() {
        legend.push(Mark::Line(rgb(i)), name.clone());
    }
    write_figure(&Lines { title, x_label, y_label, series, legend }, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_limits_include_zero_for_bars_and_handle_flat_data() {
        assert_eq!(y_limits([2.0, 4.0].into_iter(), true), (0.0, 4.4));
        let (lo, hi) = y_limits([3.0, 3.0].into_iter(), false);
        assert!(lo < 3.0 && hi > 3.0);
        assert_eq!(y_limits(std::iter::empty(), false), (0.0, 1.0));
    }

    #[test]
    fn value_labels_stay_short() {
        assert_eq!(value_label(0.0), "0");
        assert_eq!(value_label(1.23456), "1.23");
        assert_eq!(value_label(1.8), "1.8");
        assert_eq!(value_label(0.012), "0.012");
        assert_eq!(value_label(0.004), "0.004");
        assert_eq!(value_label(-0.35), "-0.35");
        assert_eq!(value_label(0.000123), "1.23e-4");
        assert_eq!(value_label(1234.4), "1234");
        assert_eq!(value_label(250.0), "250");
    }
}

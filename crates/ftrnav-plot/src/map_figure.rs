//! The map figure: obstacles, movers, start/goal markers and planned paths
//! on a metric, equal-aspect frame (the paper's 30 × 30 m figures).

use std::path::Path;

use ftrnav_map::{Map, MoveMode, Shape};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::PlotError;
use crate::font::FAMILY;
use crate::legend::{self, Legend, Mark};
use crate::output::{DrawFailure, Figure, write_figure};

/// One planner's path: a polyline drawn in its own colour and named in the
/// legend.
#[derive(Debug, Clone, PartialEq)]
pub struct PathLayer {
    /// Legend label (e.g. the controller's name); empty leaves it out of
    /// the legend.
    pub label: String,
    /// Line colour (RGB); [`palette`](crate::palette) gives distinct ones.
    pub colour: (u8, u8, u8),
    /// The robot's positions (m), in order.
    pub points: Vec<[f32; 2]>,
}

impl PathLayer {
    /// A path layer from its parts.
    pub fn new(label: impl Into<String>, colour: (u8, u8, u8), points: Vec<[f32; 2]>) -> Self {
        PathLayer { label: label.into(), colour, points }
    }
}

/// What a map figure shows. Build it with [`MapFigure::new`], fill in the
/// public fields, and write it with [`render_map`].
#[derive(Debug, Clone)]
pub struct MapFigure<'a> {
    /// The world: bounds (drawn as a frame), static obstacles (filled
    /// black) and movers.
    pub map: &'a Map,
    /// A caption above the plot.
    pub title: Option<String>,
    /// Planned paths, drawn in order (later ones on top).
    pub paths: Vec<PathLayer>,
    /// Start (filled circle ●) and goal (open square □) of each task; more
    /// than ten are drawn with small markers (e.g. a map's 100 pairs).
    pub tasks: Vec<([f32; 2], [f32; 2])>,
    /// Draws each mover's waypoint polyline (thin, blue) and its shape at
    /// step 0; when false, movers are left out entirely.
    pub show_mover_tracks: bool,
    /// Pixels along the longer side of the map's plotting area (default
    /// 600); the other side follows the bounds' aspect ratio.
    pub size_px: u32,
}

impl<'a> MapFigure<'a> {
    /// A figure of `map` alone: no title, paths or tasks, movers shown,
    /// 600 px plotting area.
    pub fn new(map: &'a Map) -> Self {
        MapFigure { map, title: None, paths: Vec::new(), tasks: Vec::new(), show_mover_tracks: true, size_px: 600 }
    }

    /// Where everything goes in the image: pixel sizes and the
    /// world-to-pixel transform the drawing uses.
    pub fn layout(&self) -> MapLayout {
        crate::font::ensure_registered();
        let legend_w = self.legend().width();
        let b = self.map.bounds;
        let (bw, bh) = (f64::from(b.max[0] - b.min[0]), f64::from(b.max[1] - b.min[1]));
        let long = f64::from(self.size_px.max(MIN_PLOT_PX));
        let short = |ratio: f64| (long * ratio).round().clamp(f64::from(MIN_PLOT_PX), long) as u32;
        let (pw, ph) = if bw >= bh { (long as u32, short(bh / bw)) } else { (short(bw / bh), long as u32) };
        // A thin white border inside the axes keeps the bounds frame visible.
        let pad = 0.02 * bw.max(bh);
        let (x_range, y_range) = equal_aspect(
            (f64::from(b.min[0]) - pad, f64::from(b.max[0]) + pad),
            (f64::from(b.min[1]) - pad, f64::from(b.max[1]) + pad),
            (pw, ph),
        );
        let top = if self.title.is_some() { TITLE_H } else { MARGIN };
        let right = if legend_w > 0 { legend::OFFSET + legend_w + MARGIN } else { MARGIN };
        MapLayout {
            width: MARGIN + Y_LABEL + pw + right,
            height: top + ph + X_LABEL + MARGIN,
            plot_origin: ((MARGIN + Y_LABEL) as i32, top as i32),
            plot_size: (pw, ph),
            x_range,
            y_range,
        }
    }

    fn legend(&self) -> Legend {
        let mut legend = Legend::default();
        for p in &self.paths {
            let (r, g, b) = p.colour;
            legend.push(Mark::Line(RGBColor(r, g, b)), p.label.clone());
        }
        if !self.tasks.is_empty() {
            legend.push(Mark::Start, "start");
            legend.push(Mark::Goal, "goal");
        }
        if self.show_mover_tracks && !self.map.movers.is_empty() {
            legend.push(Mark::Mover, "moving obstacle");
        }
        if !self.map.unmapped.is_empty() {
            legend.push(Mark::Unmapped, "unmapped obstacle");
        }
        legend
    }

    fn check(&self, out: &Path) -> Result<(), PlotError> {
        let b = self.map.bounds;
        if !b.min.iter().chain(&b.max).all(|v| v.is_finite()) || b.max[0] <= b.min[0] || b.max[1] <= b.min[1] {
            return Err(PlotError::invalid(out, format!("map bounds {:?}–{:?} are empty or not finite", b.min, b.max)));
        }
        for p in &self.paths {
            if !p.points.iter().flatten().all(|v| v.is_finite()) {
                return Err(PlotError::invalid(out, format!("path {:?} has a non-finite point", p.label)));
            }
        }
        for (i, (s, g)) in self.tasks.iter().enumerate() {
            if !s.iter().chain(g).all(|v| v.is_finite()) {
                return Err(PlotError::invalid(out, format!("task {i} has a non-finite start or goal")));
            }
        }
        Ok(())
    }
}

/// Pixel layout of a map figure (see [`MapFigure::layout`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapLayout {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Top-left pixel of the plotting area.
    pub plot_origin: (i32, i32),
    /// Width and height of the plotting area (px).
    pub plot_size: (u32, u32),
    /// World x (m) at the plotting area's left and right edges.
    pub x_range: (f64, f64),
    /// World y (m) at the plotting area's bottom and top edges.
    pub y_range: (f64, f64),
}

impl MapLayout {
    /// The pixel (column, row from the top) showing world point `p` (m):
    /// y points up in the world and down in the image.
    pub fn to_pixel(&self, p: [f32; 2]) -> (i32, i32) {
        let (x0, y0) = self.plot_origin;
        let (pw, ph) = self.plot_size;
        let fx = (f64::from(p[0]) - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let fy = (self.y_range.1 - f64::from(p[1])) / (self.y_range.1 - self.y_range.0);
        (x0 + (fx * f64::from(pw - 1)).round() as i32, y0 + (fy * f64::from(ph - 1)).round() as i32)
    }

    /// Metres per pixel, the same along x and y.
    pub fn metres_per_pixel(&self) -> f64 {
        (self.x_range.1 - self.x_range.0) / f64::from(self.plot_size.0 - 1)
    }
}

const MARGIN: u32 = 12;
const TITLE_H: u32 = 40;
/// Room left of the plot for tick labels and "y (m)".
const Y_LABEL: u32 = 56;
/// Room below the plot for tick labels and "x (m)".
const X_LABEL: u32 = 44;
const MIN_PLOT_PX: u32 = 80;
const GRID: RGBColor = RGBColor(228, 228, 228);

/// Widens one of the ranges (about its centre) so that a metre spans the
/// same number of pixels along x and y: a square map stays square.
fn equal_aspect(x: (f64, f64), y: (f64, f64), (pw, ph): (u32, u32)) -> ((f64, f64), (f64, f64)) {
    // plotters maps a range onto pixels 0..=n-1, i.e. n-1 steps.
    let (sx, sy) = (f64::from(pw.max(2) - 1), f64::from(ph.max(2) - 1));
    let m = ((x.1 - x.0) / sx).max((y.1 - y.0) / sy);
    let widen = |(a, b): (f64, f64), steps: f64| {
        let (c, half) = ((a + b) / 2.0, m * steps / 2.0);
        (c - half, c + half)
    };
    (widen(x, sx), widen(y, sy))
}

/// The outline of an obstacle (m), as a closed-by-implication polygon.
fn outline(shape: &Shape) -> Vec<(f64, f64)> {
    let p = |x: f32, y: f32| (f64::from(x), f64::from(y));
    match shape {
        Shape::Box { center, size, angle_deg } => {
            let (s, c) = angle_deg.to_radians().sin_cos();
            let (hw, hh) = (size[0] / 2.0, size[1] / 2.0);
            [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
                .iter()
                .map(|&(u, v)| p(center[0] + c * u - s * v, center[1] + s * u + c * v))
                .collect()
        }
        Shape::Disc { center, radius } => {
            const N: usize = 72;
            (0..N)
                .map(|i| {
                    let a = std::f32::consts::TAU * i as f32 / N as f32;
                    p(center[0] + radius * a.cos(), center[1] + radius * a.sin())
                })
                .collect()
        }
        Shape::Polygon { points } => points.iter().map(|q| p(q[0], q[1])).collect(),
        Shape::Wall { from, to, thickness } => {
            let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len <= 1e-6 {
                return Vec::new();
            }
            // Half the thickness along the unit normal: square ends, as the
            // engine models walls.
            let (nx, ny) = (-dy / len * thickness / 2.0, dx / len * thickness / 2.0);
            vec![
                p(from[0] + nx, from[1] + ny),
                p(to[0] + nx, to[1] + ny),
                p(to[0] - nx, to[1] - ny),
                p(from[0] - nx, from[1] - ny),
            ]
        }
    }
}

fn closed<T: Copy>(mut pts: Vec<T>) -> Vec<T> {
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    pts
}

fn xy(p: [f32; 2]) -> (f64, f64) {
    (f64::from(p[0]), f64::from(p[1]))
}

struct MapDrawing<'f, 'a> {
    fig: &'f MapFigure<'a>,
    layout: MapLayout,
    legend: Legend,
}

impl Figure for MapDrawing<'_, '_> {
    fn size(&self) -> (u32, u32) {
        (self.layout.width, self.layout.height)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure> {
        let (fig, l) = (self.fig, &self.layout);
        let (pw, ph) = l.plot_size;
        let (ox, oy) = l.plot_origin;
        root.fill(&WHITE)?;
        if let Some(title) = &fig.title {
            let style =
                TextStyle::from((FAMILY, 20.0).into_font()).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
            root.draw_text(title, &style, ((l.width / 2) as i32, (TITLE_H / 2) as i32))?;
        }
        // The chart's own area is exactly label areas + plotting area, so
        // the plotting area lands where the layout says.
        let chart_area = root.clone().shrink((MARGIN, oy as u32), (Y_LABEL + pw, ph + X_LABEL));
        let mut chart = ChartBuilder::on(&chart_area)
            .x_label_area_size(X_LABEL)
            .y_label_area_size(Y_LABEL)
            .build_cartesian_2d(l.x_range.0..l.x_range.1, l.y_range.0..l.y_range.1)?;
        debug_assert_eq!(chart.backend_coord(&(l.x_range.0, l.y_range.1)), (ox, oy));
        let span = (l.x_range.1 - l.x_range.0).max(l.y_range.1 - l.y_range.0);
        let tick = |v: &f64| crate::tick_label(*v, span);
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FAMILY, 13.0))
            .axis_desc_style((FAMILY, 15.0))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .max_light_lines(0)
            .bold_line_style(GRID)
            .x_labels(8)
            .y_labels(8)
            .draw()?;
        let area = chart.plotting_area();

        for shape in &fig.map.obstacles {
            let pts = outline(shape);
            if pts.len() >= 3 {
                area.draw(&Polygon::new(pts, BLACK.filled()))?;
            }
        }
        for shape in &fig.map.unmapped {
            let pts = outline(shape);
            if pts.len() >= 3 {
                area.draw(&Polygon::new(pts, legend::UNMAPPED_FILL.filled()))?;
            }
        }
        if fig.show_mover_tracks {
            for m in &fig.map.movers {
                let track: Vec<_> = m.waypoints.iter().map(|&p| xy(p)).collect();
                let track = if m.mode == MoveMode::Loop { closed(track) } else { track };
                area.draw(&PathElement::new(track, legend::MOVER_TRACK.stroke_width(1)))?;
                let at = m.position_at(0.0);
                let pts = outline(&m.shape.translated([at.x, at.y]));
                if pts.len() >= 3 {
                    area.draw(&Polygon::new(pts.clone(), legend::MOVER_FILL.filled()))?;
                    area.draw(&PathElement::new(closed(pts), legend::MOVER_TRACK.stroke_width(1)))?;
                }
            }
        }
        let b = fig.map.bounds;
        let frame = vec![
            xy(b.min),
            (f64::from(b.max[0]), f64::from(b.min[1])),
            xy(b.max),
            (f64::from(b.min[0]), f64::from(b.max[1])),
        ];
        area.draw(&PathElement::new(closed(frame), BLACK.stroke_width(2)))?;

        for p in &fig.paths {
            let (r, g, bl) = p.colour;
            let pts: Vec<_> = p.points.iter().map(|&q| xy(q)).collect();
            area.draw(&PathElement::new(pts, RGBColor(r, g, bl).stroke_width(2)))?;
        }
        let r = if fig.tasks.len() > 10 { 3 } else { 6 };
        for &(start, goal) in &fig.tasks {
            area.draw(&Circle::new(xy(start), r, legend::MARKER.filled()))?;
            area.draw(
                &(EmptyElement::at(xy(goal))
                    + PathElement::new(legend::square((0, 0), r), legend::MARKER.stroke_width(2))),
            )?;
        }
        self.legend.draw(root, (ox + pw as i32 + legend::OFFSET as i32, oy))?;
        Ok(())
    }
}

/// Writes the figure to `out`: SVG or PNG by the file's extension, through
/// a temporary file renamed into place (no partial file on failure).
pub fn render_map(fig: &MapFigure, out: &Path) -> Result<(), PlotError> {
    fig.check(out)?;
    let drawing = MapDrawing { fig, layout: fig.layout(), legend: fig.legend() };
    write_figure(&drawing, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_box_outline_turns_counter_clockwise() {
        let pts = outline(&Shape::Box { center: [1.0, 2.0], size: [2.0, 0.0], angle_deg: 90.0 });
        // The box's +x half-width points along +y after a 90° turn.
        assert!((pts[1].0 - 1.0).abs() < 1e-6 && (pts[1].1 - 3.0).abs() < 1e-6, "{pts:?}");
    }

    #[test]
    fn wall_outline_has_its_thickness_across_the_segment() {
        let pts = outline(&Shape::Wall { from: [0.0, 0.0], to: [4.0, 0.0], thickness: 0.4 });
        let want = [(0.0, 0.2), (4.0, 0.2), (4.0, -0.2), (0.0, -0.2)];
        assert_eq!(pts.len(), 4);
        for (got, want) in pts.iter().zip(want) {
            assert!((got.0 - want.0).abs() < 1e-6 && (got.1 - want.1).abs() < 1e-6, "{pts:?}");
        }
    }

    #[test]
    fn equal_aspect_widens_the_short_range() {
        let (x, y) = equal_aspect((0.0, 30.0), (0.0, 10.0), (301, 301));
        assert_eq!(x, (0.0, 30.0));
        assert!((y.0 + 10.0).abs() < 1e-9 && (y.1 - 20.0).abs() < 1e-9, "{y:?}");
    }

    #[test]
    fn layout_keeps_a_square_map_square_and_a_wide_one_wide() {
        let square = Map::new("sq", [0.0, 0.0], [30.0, 30.0]);
        let l = MapFigure::new(&square).layout();
        assert_eq!(l.plot_size.0, l.plot_size.1);
        let wide = Map::new("wide", [0.0, 0.0], [40.0, 20.0]);
        let l = MapFigure::new(&wide).layout();
        let (a, b, c) = (l.to_pixel([0.0, 0.0]), l.to_pixel([10.0, 0.0]), l.to_pixel([0.0, 10.0]));
        assert!(((b.0 - a.0) - (a.1 - c.1)).abs() <= 1, "{a:?} {b:?} {c:?}");
        assert_eq!(l.plot_size, (600, 300));
    }
}

//! A* on the robot-inflated occupancy grid of a known map.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ftrnav_geom::Vec2;
use ftrnav_map::Map;
use ftrnav_map::import::OccupancyGrid;

use crate::BaselineError;

/// The default grid resolution (m per cell).
pub const DEFAULT_RESOLUTION: f32 = 0.1;

/// The largest grid [`InflatedGrid::new`] builds (cells): 4000 × 4000,
/// 400 m × 400 m at the default resolution.
pub const MAX_GRID_CELLS: usize = 16_000_000;

/// A shortest path from [`InflatedGrid::shortest_path`] or [`astar`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShortestPath {
    /// Length of `points` (m): the grid path shortened by line-of-sight
    /// string pulling, close to the true any-angle shortest path. This is
    /// the `ℓ` of SPL.
    pub length: f32,
    /// Length of the 8-connected grid path itself (m), the exact A*
    /// optimum on the grid; longer than `length` by up to ≈ 8 % (the
    /// octile metric's error at 22.5°).
    pub grid_length: f32,
    /// The shortened path: the start, the corners, the goal (m).
    pub points: Vec<[f32; 2]>,
    /// Number of grid cells on the A* path (start and goal cells included).
    pub cells: usize,
}

/// A map rasterised for path search: a cell is blocked when its centre is
/// closer than the robot radius to a static obstacle or to the map's
/// boundary, so the robot's centre may stand on any free cell.
///
/// Moving obstacles are ignored (SPL measures the static detour). Walls
/// thinner than `resolution − 2·radius` could fall between cell centres;
/// with the default 0.1 m cells and a 0.25 m robot nothing can.
#[derive(Debug, Clone)]
pub struct InflatedGrid {
    grid: OccupancyGrid,
    radius: f32,
}

impl InflatedGrid {
    /// Rasterises `map` (static obstacles and bounds) at `resolution`
    /// (m/cell) for a robot of `radius` (m). Each obstacle visits only the
    /// cells of its bounding box grown by the radius, and each of those
    /// cells asks the exact distance to the shape.
    pub fn new(map: &Map, radius: f32, resolution: f32) -> Result<Self, BaselineError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(BaselineError::BadResolution(resolution));
        }
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(BaselineError::BadRadius(radius));
        }
        let b = map.bounds;
        let [w, h] = b.size();
        let (width, height) = ((w / resolution).ceil() as usize, (h / resolution).ceil() as usize);
        if width.saturating_mul(height) > MAX_GRID_CELLS {
            return Err(BaselineError::GridTooLarge { width, height, max: MAX_GRID_CELLS });
        }
        let mut grid = OccupancyGrid::new(width, height, resolution, b.min);
        // The boundary: the disc must fit inside the rectangle.
        for row in 0..height {
            for col in 0..width {
                let c = grid.cell_center(col, row);
                if !b.contains(Vec2::from(c), radius) {
                    grid.set(col, row, true);
                }
            }
        }
        for s in map.placed_obstacles()? {
            let bb = s.aabb();
            let lo = [bb.mins.x - radius, bb.mins.y - radius];
            let hi = [bb.maxs.x + radius, bb.maxs.y + radius];
            // Cells whose centres can lie in [lo, hi].
            let first = |v: f32, o: f32| (((v - o) / resolution - 0.5).ceil().max(0.0)) as usize;
            let last = |v: f32, o: f32, n: usize| {
                let k = ((v - o) / resolution - 0.5).floor();
                if k < 0.0 { None } else { Some((k as usize).min(n.saturating_sub(1))) }
            };
            let (Some(c1), Some(r1)) = (last(hi[0], b.min[0], width), last(hi[1], b.min[1], height)) else {
                continue;
            };
            let (c0, r0) = (first(lo[0], b.min[0]), first(lo[1], b.min[1]));
            for row in r0..=r1 {
                for col in c0..=c1 {
                    if grid.get(col, row) != Some(false) {
                        continue;
                    }
                    let d = s.shape.distance_to_point(&s.pose, Vec2::from(grid.cell_center(col, row)), true);
                    if d < radius || d <= 0.0 {
                        grid.set(col, row, true);
                    }
                }
            }
        }
        Ok(Self { grid, radius })
    }

    /// The inflated grid (occupied = the robot's centre may not be there).
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The robot radius the grid was inflated by (m).
    pub fn radius(&self) -> f32 {
        self.radius
    }

    fn free(&self, col: i64, row: i64) -> bool {
        col >= 0 && row >= 0 && self.grid.get(col as usize, row as usize) == Some(false)
    }

    /// The cell holding `p`, or — when that cell is blocked or `p` lies
    /// outside the grid — the free cell whose centre is nearest to `p`
    /// (ties to the lowest index). The flag says whether it was snapped.
    fn snap(&self, p: [f32; 2]) -> Option<(usize, bool)> {
        let w = self.grid.width;
        if let Some((col, row)) = self.grid.cell_at(p)
            && self.grid.get(col, row) == Some(false)
        {
            return Some((row * w + col, false));
        }
        let mut best: Option<(f32, usize)> = None;
        for (i, &occupied) in self.grid.cells().iter().enumerate() {
            if occupied {
                continue;
            }
            let c = self.grid.cell_center(i % w, i / w);
            let d2 = (c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2);
            if best.is_none_or(|(b, _)| d2 < b) {
                best = Some((d2, i));
            }
        }
        best.map(|(_, i)| (i, true))
    }

    /// The shortest path from `start` to `goal` (m) for the robot's
    /// centre: 8-connected A* (straight steps cost one cell, diagonal ones
    /// √2, no diagonal step past a blocked corner, the octile heuristic,
    /// so the grid path is optimal), then shortened by string pulling over
    /// line-of-sight checks on the grid. Start and goal snap to the
    /// nearest free cell when theirs is blocked. `None` when the goal is
    /// unreachable (or the grid has no free cell).
    pub fn shortest_path(&self, start: [f32; 2], goal: [f32; 2]) -> Result<Option<ShortestPath>, BaselineError> {
        for (which, at) in [("start", start), ("goal", goal)] {
            if !(at[0].is_finite() && at[1].is_finite()) {
                return Err(BaselineError::NonFinitePoint { which, at });
            }
        }
        let (Some((s, s_snapped)), Some((g, g_snapped))) = (self.snap(start), self.snap(goal)) else {
            return Ok(None);
        };
        let Some(cells) = self.search(s, g) else {
            return Ok(None);
        };
        let w = self.grid.width;
        let mut raw: Vec<[f32; 2]> = cells.iter().map(|&i| self.grid.cell_center(i % w, i / w)).collect();
        // The path runs from the start point itself to the goal point
        // itself; a snapped point keeps its cell centre as a waypoint.
        if s_snapped {
            raw.insert(0, start);
        } else {
            raw[0] = start;
        }
        if g_snapped {
            raw.push(goal);
        } else if let Some(last) = raw.last_mut() {
            *last = goal;
        }
        let grid_length = polyline_length(&raw);
        let points = self.string_pull(&raw);
        Ok(Some(ShortestPath { length: polyline_length(&points), grid_length, points, cells: cells.len() }))
    }

    /// A* from cell `s` to cell `g`; the cells of the path, start first.
    fn search(&self, s: usize, g: usize) -> Option<Vec<usize>> {
        const NONE: u32 = u32::MAX;
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let cells = self.grid.cells();
        let n = cells.len();
        let res = self.grid.cell_size as f64;
        let (gc, gr) = ((g as i64) % w, (g as i64) / w);
        let heuristic = |i: usize| {
            let (c, r) = ((i as i64) % w, (i as i64) / w);
            let (dx, dy) = ((c - gc).abs() as f64, (r - gr).abs() as f64);
            (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)) * res
        };
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![NONE; n];
        let mut closed = vec![false; n];
        // Keyed by the bits of a non-negative f64 (ordered like the
        // value), then the cell index: deterministic ties.
        let mut open = BinaryHeap::new();
        cost[s] = 0.0;
        open.push(Reverse((heuristic(s).to_bits(), s)));
        const STEPS: [(i64, i64); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];
        while let Some(Reverse((_, i))) = open.pop() {
            if closed[i] {
                continue;
            }
            if i == g {
                let mut path = vec![g];
                let mut k = g;
                while parent[k] != NONE {
                    k = parent[k] as usize;
                    path.push(k);
                }
                path.reverse();
                return Some(path);
            }
            closed[i] = true;
            let (c, r) = ((i as i64) % w, (i as i64) / w);
            for (dc, dr) in STEPS {
                let (nc, nr) = (c + dc, r + dr);
                if nc < 0 || nr < 0 || nc >= w || nr >= h {
                    continue;
                }
                let j = (nr * w + nc) as usize;
                if cells[j] || closed[j] {
                    continue;
                }
                let diagonal = dc != 0 && dr != 0;
                // No corner cutting: both cells beside a diagonal step are free.
                if diagonal && (!self.free(c + dc, r) || !self.free(c, r + dr)) {
                    continue;
                }
                let step = if diagonal { std::f64::consts::SQRT_2 * res } else { res };
                let ng = cost[i] + step;
                if ng < cost[j] {
                    cost[j] = ng;
                    parent[j] = i as u32;
                    open.push(Reverse(((ng + heuristic(j)).to_bits(), j)));
                }
            }
        }
        None
    }

    /// Greedy string pulling: from each kept point, jump to the farthest
    /// following point still in line of sight (stopping at the first that
    /// is not); the next point is always kept.
    fn string_pull(&self, raw: &[[f32; 2]]) -> Vec<[f32; 2]> {
        let Some(&first) = raw.first() else {
            return Vec::new();
        };
        let mut out = vec![first];
        let mut i = 0;
        while i + 1 < raw.len() {
            let mut j = i + 1;
            while j + 1 < raw.len() && self.line_free(raw[i], raw[j + 1]) {
                j += 1;
            }
            out.push(raw[j]);
            i = j;
        }
        out
    }

    /// Whether every cell the segment `a → b` touches is free (a grid
    /// traversal in the manner of Amanatides & Woo; passing exactly
    /// through a corner requires both cells beside it to be free).
    fn line_free(&self, a: [f32; 2], b: [f32; 2]) -> bool {
        let res = self.grid.cell_size as f64;
        let [ox, oy] = self.grid.origin;
        let (ux, uy) = ((a[0] - ox) as f64 / res, (a[1] - oy) as f64 / res);
        let (vx, vy) = ((b[0] - ox) as f64 / res, (b[1] - oy) as f64 / res);
        let (mut c, mut r) = (ux.floor() as i64, uy.floor() as i64);
        let (ec, er) = (vx.floor() as i64, vy.floor() as i64);
        if !self.free(c, r) {
            return false;
        }
        let (dx, dy) = (vx - ux, vy - uy);
        let (sc, sr) = (dx.signum() as i64, dy.signum() as i64);
        let t_delta = |d: f64| if d != 0.0 { 1.0 / d.abs() } else { f64::INFINITY };
        let t_first = |u: f64, cell: i64, d: f64| {
            if d > 0.0 {
                ((cell + 1) as f64 - u) / d
            } else if d < 0.0 {
                (u - cell as f64) / -d
            } else {
                f64::INFINITY
            }
        };
        let (tdx, tdy) = (t_delta(dx), t_delta(dy));
        let (mut tx, mut ty) = (t_first(ux, c, dx), t_first(uy, r, dy));
        let mut left = (ec - c).abs() + (er - r).abs();
        while left > 0 {
            if (tx - ty).abs() < 1e-9 {
                // Through a corner: both side cells must be free too.
                if !self.free(c + sc, r) || !self.free(c, r + sr) {
                    return false;
                }
                c += sc;
                r += sr;
                tx += tdx;
                ty += tdy;
                left -= 2;
            } else if tx < ty {
                c += sc;
                tx += tdx;
                left -= 1;
            } else {
                r += sr;
                ty += tdy;
                left -= 1;
            }
            if !self.free(c, r) {
                return false;
            }
        }
        true
    }
}

fn polyline_length(points: &[[f32; 2]]) -> f32 {
    points.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
}

/// The shortest path for a robot of `radius` (m) from `start` to `goal` on
/// `map` at `resolution` (m/cell, [`DEFAULT_RESOLUTION`] = 0.1): builds an
/// [`InflatedGrid`] and searches it once. To query many pairs of one map,
/// build the grid once and call [`InflatedGrid::shortest_path`].
pub fn astar(
    map: &Map,
    radius: f32,
    start: [f32; 2],
    goal: [f32; 2],
    resolution: f32,
) -> Result<Option<ShortestPath>, BaselineError> {
    InflatedGrid::new(map, radius, resolution)?.shortest_path(start, goal)
}

//! A* on the robot-inflated occupancy grid of a known map (jump point
//! search, tested equal in path length to plain A*): the `ℓ` of SPL and the
//! path-scaled step budgets. `plan/astar+string-pull/600x300 grid` in
//! `benches/` times it.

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
    /// The free cells with a one-cell blocked border, `(width + 2)` per
    /// row: the search steps without bounds checks.
    walk: Vec<bool>,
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
        Ok(Self::from_grid(grid, radius))
    }

    /// Wraps an already inflated grid.
    fn from_grid(grid: OccupancyGrid, radius: f32) -> Self {
        let (width, pw) = (grid.width, grid.width + 2);
        let mut walk = vec![false; pw * (grid.height + 2)];
        for (row, cells) in grid.cells().chunks(width.max(1)).enumerate() {
            for (col, &occupied) in cells.iter().enumerate() {
                walk[(row + 1) * pw + col + 1] = !occupied;
            }
        }
        Self { grid, radius, walk }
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
    /// so the grid path is optimal; searched by jump point search, which
    /// finds a path as short in a fraction of the heap operations), then
    /// shortened by string pulling over line-of-sight checks on the grid. Start and goal snap to the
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

    /// Whether the robot's centre may stand on cell `(col, row)`; the
    /// cells just outside the grid (−1 and `width`/`height`) are blocked.
    #[inline]
    fn walkable(&self, col: i64, row: i64) -> bool {
        self.walk[((row + 1) * (self.grid.width as i64 + 2) + col + 1) as usize]
    }

    /// The shortest 8-connected path from cell `s` to cell `g` (both
    /// free); its cells, start first.
    ///
    /// Jump point search (Harabor & Grastien 2011) in the variant that
    /// never cuts a corner: A* whose successors are the jump points —
    /// the next cells along a straight or diagonal ray where an optimal
    /// path may turn — so the long straight runs of a grid cost a scan of
    /// memory instead of a heap entry per cell. It returns a path of the
    /// same optimal grid length as plain A* with the octile heuristic
    /// (tested against it), in far fewer heap operations.
    fn search(&self, s: usize, g: usize) -> Option<Vec<usize>> {
        const NONE: u32 = u32::MAX;
        let w = self.grid.width as i64;
        let n = self.grid.cells().len();
        let res = self.grid.cell_size as f64;
        let at = |i: usize| ((i as i64) % w, (i as i64) / w);
        let goal = at(g);
        let octile = |dc: i64, dr: i64| {
            let (a, b) = (dc.abs() as f64, dr.abs() as f64);
            (a.max(b) + (std::f64::consts::SQRT_2 - 1.0) * a.min(b)) * res
        };
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![NONE; n];
        let mut closed = vec![false; n];
        // Keyed by the bits of a non-negative f64 (ordered like the
        // value), then the cell index: deterministic ties.
        let mut open = BinaryHeap::new();
        cost[s] = 0.0;
        open.push(Reverse((octile(goal.0 - at(s).0, goal.1 - at(s).1).to_bits(), s)));
        while let Some(Reverse((_, i))) = open.pop() {
            if closed[i] {
                continue;
            }
            if i == g {
                return Some(self.unfold(g, &parent));
            }
            closed[i] = true;
            let (c, r) = at(i);
            let from = (parent[i] != NONE).then(|| {
                let (pc, pr) = at(parent[i] as usize);
                ((c - pc).signum(), (r - pr).signum())
            });
            for (dc, dr) in self.directions(c, r, from) {
                let Some((jc, jr)) = self.jump(c + dc, r + dr, dc, dr, goal) else {
                    continue;
                };
                let j = (jr * w + jc) as usize;
                if closed[j] {
                    continue;
                }
                let ng = cost[i] + octile(jc - c, jr - r);
                if ng < cost[j] {
                    cost[j] = ng;
                    parent[j] = i as u32;
                    open.push(Reverse(((ng + octile(goal.0 - jc, goal.1 - jr)).to_bits(), j)));
                }
            }
        }
        None
    }

    /// The directions worth searching from free cell `(c, r)`, reached
    /// along `from` (unit steps; `None` at the start): every legal step at
    /// the start, else the pruned set of jump point search without corner
    /// cutting. A diagonal step needs both cells beside it free.
    fn directions(&self, c: i64, r: i64, from: Option<(i64, i64)>) -> impl Iterator<Item = (i64, i64)> {
        let mut out = [(0i64, 0i64); 8];
        let mut k = 0;
        let mut push = |d: (i64, i64)| {
            out[k] = d;
            k += 1;
        };
        let free = |dc: i64, dr: i64| self.walkable(c + dc, r + dr);
        match from {
            None => {
                for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    if free(dc, dr) {
                        push((dc, dr));
                    }
                }
                for (dc, dr) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                    if free(dc, 0) && free(0, dr) && free(dc, dr) {
                        push((dc, dr));
                    }
                }
            }
            Some((dc, dr)) if dc != 0 && dr != 0 => {
                let (side_c, side_r) = (free(dc, 0), free(0, dr));
                if side_r {
                    push((0, dr));
                }
                if side_c {
                    push((dc, 0));
                }
                if side_c && side_r {
                    push((dc, dr));
                }
            }
            Some((dc, 0)) => {
                let (next, up, down) = (free(dc, 0), free(0, 1), free(0, -1));
                if next {
                    push((dc, 0));
                    if up {
                        push((dc, 1));
                    }
                    if down {
                        push((dc, -1));
                    }
                }
                if up {
                    push((0, 1));
                }
                if down {
                    push((0, -1));
                }
            }
            Some((_, dr)) => {
                let (next, right, left) = (free(0, dr), free(1, 0), free(-1, 0));
                if next {
                    push((0, dr));
                    if right {
                        push((1, dr));
                    }
                    if left {
                        push((-1, dr));
                    }
                }
                if right {
                    push((1, 0));
                }
                if left {
                    push((-1, 0));
                }
            }
        }
        out.into_iter().take(k)
    }

    /// The jump point found stepping `(dc, dr)` from `(c, r)` (the first
    /// cell of the ray, entered by a legal step): the goal, a cell where a
    /// straight ray gains a neighbour an obstacle hid from the cell
    /// behind it, or a diagonal cell whose straight rays find one.
    /// `None` when the ray ends at an obstacle.
    fn jump(&self, mut c: i64, mut r: i64, dc: i64, dr: i64, goal: (i64, i64)) -> Option<(i64, i64)> {
        loop {
            if !self.walkable(c, r) {
                return None;
            }
            if (c, r) == goal {
                return Some((c, r));
            }
            if dc != 0 && dr != 0 {
                if self.jump(c + dc, r, dc, 0, goal).is_some() || self.jump(c, r + dr, 0, dr, goal).is_some() {
                    return Some((c, r));
                }
                if !(self.walkable(c + dc, r) && self.walkable(c, r + dr)) {
                    return None;
                }
            } else if dc != 0 {
                let opens = |side: i64| self.walkable(c, r + side) && !self.walkable(c - dc, r + side);
                if opens(1) || opens(-1) {
                    return Some((c, r));
                }
            } else {
                let opens = |side: i64| self.walkable(c + side, r) && !self.walkable(c + side, r - dr);
                if opens(1) || opens(-1) {
                    return Some((c, r));
                }
            }
            c += dc;
            r += dr;
        }
    }

    /// The cells from the start to `g`: the jump points of `parent`
    /// filled in along the straight or diagonal runs between them.
    fn unfold(&self, g: usize, parent: &[u32]) -> Vec<usize> {
        let w = self.grid.width as i64;
        let mut points = vec![g];
        let mut k = g;
        while parent[k] != u32::MAX {
            k = parent[k] as usize;
            points.push(k);
        }
        points.reverse();
        let mut cells = vec![points[0]];
        for pair in points.windows(2) {
            let (mut c, mut r) = ((pair[0] as i64) % w, (pair[0] as i64) / w);
            let (ec, er) = ((pair[1] as i64) % w, (pair[1] as i64) / w);
            while (c, r) != (ec, er) {
                c += (ec - c).signum();
                r += (er - r).signum();
                cells.push((r * w + c) as usize);
            }
        }
        cells
    }

    /// Plain 8-connected A* from cell `s` to cell `g` with the octile
    /// heuristic: the reference [`Self::search`] is tested against.
    #[cfg(test)]
    fn search_astar(&self, s: usize, g: usize) -> Option<Vec<usize>> {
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
#[cfg(test)]
mod tests {
    use super::*;

    /// The octile cost of a cell path, checking each step is legal: to an
    /// 8-neighbour, onto a free cell, never past a blocked corner.
    fn legal_cost(grid: &InflatedGrid, cells: &[usize]) -> f64 {
        let w = grid.grid.width as i64;
        let mut cost = 0.0;
        for pair in cells.windows(2) {
            let (c, r) = ((pair[0] as i64) % w, (pair[0] as i64) / w);
            let (dc, dr) = ((pair[1] as i64) % w - c, (pair[1] as i64) / w - r);
            assert!(dc.abs() <= 1 && dr.abs() <= 1 && (dc, dr) != (0, 0), "not a step: {dc}, {dr}");
            assert!(grid.walkable(c + dc, r + dr), "onto a blocked cell");
            if dc != 0 && dr != 0 {
                assert!(grid.walkable(c + dc, r) && grid.walkable(c, r + dr), "cuts a corner");
                cost += std::f64::consts::SQRT_2;
            } else {
                cost += 1.0;
            }
        }
        cost
    }

    #[test]
    fn jump_point_search_finds_paths_as_short_as_plain_astar() {
        // Seeded random grids of mixed density, borders included: every
        // pair both searches answer alike, with equally long legal paths.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut compared = 0;
        for trial in 0..60 {
            let (w, h) = (5 + (next() % 40) as usize, 5 + (next() % 30) as usize);
            let density = [0.0, 0.1, 0.25, 0.4][trial % 4];
            let occ = OccupancyGrid::from_fn(w, h, 1.0, [0.0, 0.0], |_, _| (next() % 1000) as f64 / 1000.0 < density);
            let grid = InflatedGrid::from_grid(occ, 0.0);
            let free: Vec<usize> = (0..w * h).filter(|&i| !grid.grid.cells()[i]).collect();
            for _ in 0..8 {
                if free.is_empty() {
                    break;
                }
                let s = free[(next() % free.len() as u64) as usize];
                let g = free[(next() % free.len() as u64) as usize];
                let (jps, astar) = (grid.search(s, g), grid.search_astar(s, g));
                assert_eq!(jps.is_some(), astar.is_some(), "trial {trial}: reachability differs");
                if let (Some(a), Some(b)) = (jps, astar) {
                    assert_eq!((a[0], *a.last().unwrap()), (s, g));
                    let (ca, cb) = (legal_cost(&grid, &a), legal_cost(&grid, &b));
                    assert!((ca - cb).abs() < 1e-9, "trial {trial}: {s} -> {g}: {ca} vs {cb}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 300, "{compared}");
    }
}

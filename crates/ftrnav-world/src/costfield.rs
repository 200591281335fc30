//! A global cost-to-go field over the known static map: the planner the
//! privileged teacher follows (and a global planner for any controller).
//!
//! The map's static obstacles are rasterised onto a grid (default 0.1 m),
//! a brushfire pass gives every cell its clearance (distance to the
//! nearest occupied cell), and Dijkstra from the goal over the 8-connected
//! free cells gives every cell its cost to go. A move costs its length
//! times `1 + clearance_weight · max(0, preferred − clearance) /
//! (preferred − radius)`, so paths keep away from walls where they can and
//! squeeze through narrow gaps where they must. Cells closer to an
//! obstacle than the robot radius are lethal. Dijkstra from the goal is A*
//! from every start at once (with a zero heuristic): one field answers any
//! pose, which is what relabelling visited states (DAgger) needs.
//!
//! [`CostField::carrot`] walks steepest descent from a position for a
//! look-ahead distance and returns the point reached: heading for it is the
//! path-following law.
//!
//! **Replanning is cheap and changes nothing.** A seen-map planner
//! (`astar-seen`, `NAME+seen`) replans whenever its lidar marks a cell next
//! to its path, ten or more times an episode, so the field is built for it:
//! - the Dijkstra runs on a ring of buckets half a step's least cost wide
//!   (Dial's algorithm) instead of a binary heap, with each cell's step
//!   weight computed once per plan;
//! - a grid with few marks spreads its clearances from the marks instead
//!   of sweeping the whole grid, and [`CostField::replan_toward`] /
//!   [`CostField::replan_focused`] lower the last plan's clearances around
//!   the cells marked since;
//! - [`CostField::path_passes_near_memo`] tests new hits against the path
//!   from the robot, walking it only until it joins the last step's path
//!   (kept in a [`PathMemo`]).
//!
//! Each gives the very bits of the plain algorithm (tests
//! `the_bucket_queue_gives_the_binary_heaps_costs`,
//! `a_replan_gives_the_field_planned_anew`,
//! `path_passes_near_is_the_path_tested_point_by_point`,
//! `path_passes_near_memo_is_path_passes_near`); where settings far from
//! the defaults break the bucket queue's premises, the binary heap runs
//! instead. So every reported episode is unchanged, and a `+seen` episode
//! on home takes a fifth of the time it did.
//!
//! ```
//! use ftrnav_world::{CostField, FieldConfig, Map};
//! use ftrnav_geom::Vec2;
//! let map = Map::new("box", [0.0, 0.0], [10.0, 10.0]);
//! let scene = map.static_scene().unwrap();
//! let f = CostField::new(&scene, Vec2::new(8.0, 5.0), &FieldConfig::default());
//! let c = f.cost_at(Vec2::new(2.0, 5.0)).unwrap();
//! assert!((c - 6.0).abs() < 0.3, "{c}");
//! let carrot = f.carrot(Vec2::new(2.0, 5.0), 1.0).unwrap();
//! assert!(carrot.x > 2.8 && (carrot.y - 5.0).abs() < 0.2);
//! ```

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use ftrnav_geom::{StaticScene, Vec2, round_i64};
use serde::{Deserialize, Serialize};

/// Grid and cost settings of a [`CostField`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldConfig {
    /// Cell size (m).
    pub resolution: f32,
    /// Robot radius (m): cells with less clearance are lethal.
    pub radius: f32,
    /// Clearance below which moves cost extra (m).
    pub preferred_clearance: f32,
    /// Extra cost factor at the robot radius (0 at the preferred clearance).
    pub clearance_weight: f32,
}

impl Default for FieldConfig {
    /// 0.1 m cells, the 0.25 m robot, extra cost below 1 m (the safe
    /// distance of eq. 9), up to ×5 next to a wall.
    fn default() -> Self {
        FieldConfig { resolution: 0.1, radius: 0.25, preferred_clearance: 1.0, clearance_weight: 4.0 }
    }
}

/// Cost to go from every cell of the map to one goal.
#[derive(Debug, Clone)]
pub struct CostField {
    origin: Vec2,
    res: f32,
    nx: usize,
    ny: usize,
    /// Distance to the nearest occupied cell centre (m).
    clearance: Vec<f32>,
    /// Cost to the goal (m, weighted); infinite where unreachable (or, in
    /// a field planned toward a start, not settled).
    cost: Vec<f32>,
    /// The cost of entering each cell per metre ([`CostField::weight`]
    /// of its clearance); infinite where the cell is lethal.
    weight: Vec<f32>,
    /// Dijkstra ran until every reachable cell was settled.
    complete: bool,
    /// The settings the clearances and weights were made with.
    config: FieldConfig,
    /// This plan's number, shared only with its clones (a [`PathMemo`]
    /// belongs to one plan).
    id: u64,
    /// Every cell centre lies in its own cell by [`CostField::cell`]'s
    /// rounding (checked once per grid; true unless the grid lies where
    /// `f32` spacing nears the cell size).
    round_trips: bool,
    /// The [`SeenMap`] the clearances were made from (its id), how many
    /// entries of its mark log and how many of its clearings they include
    /// (what a replan of the same grid may update instead of recomputing).
    seen: (u64, usize, usize),
}

/// How far uphill of the start a field planned toward it is settled
/// ([`CostField::from_grid_toward`]; weighted metres).
pub const TOWARD_SLACK: f32 = 5.0;

/// The largest `clearance_weight` [`CostField::dijkstra`]'s bucket queue
/// runs with (its ring grows with it; 100 is 25 times the default).
pub const BUCKET_WEIGHT_LIMIT: f32 = 100.0;

/// The bucket number (key ÷ bucket width) up to which an `f32` key's bucket
/// is exact: far below 2²⁴, where consecutive floats are a bucket apart
/// (a 1 km path at the heaviest default weight is ~10⁵).
const BUCKET_KEY_LIMIT: f32 = 4_194_304.0;

/// Below one marked cell in this many, a grid's clearances are spread
/// from its marks rather than by the distance transform's passes (a mark
/// reaches ~400 cells at the default 1.1 m cap; a pass pair reads them all).
const SPARSE: usize = 64;

/// The test "closer than `distance` to one of `points`" for the points of
/// a path (`None` without points): a point outside the points' bounding
/// box grown by `distance`, or a pair farther apart on an axis, is
/// rejected without a square root; the rest are measured as `length() <
/// distance`. The margin (a hair above `distance`) covers the rounding of
/// `length`, so the answer is that of measuring every pair.
fn near_points(points: &[Vec2], distance: f32) -> Option<impl Fn(Vec2) -> bool + '_> {
    // A non-finite point is near nothing (`length() < distance` is false),
    // so it stays out of the box.
    let (lo, hi) = points
        .iter()
        .filter(|q| q.is_finite())
        .fold(None, |b: Option<(Vec2, Vec2)>, &q| Some(b.map_or((q, q), |(lo, hi)| (lo.min(q), hi.max(q)))))?;
    let reach = Vec2::splat(distance * (1.0 + 1e-4) + 1e-6);
    let (lo, hi) = (lo - reach, hi + reach);
    Some(move |c: Vec2| {
        c.cmpge(lo).all()
            && c.cmple(hi).all()
            && points.iter().any(|&q| {
                let d = c - q;
                d.abs().cmple(reach).all() && d.length() < distance
            })
    })
}

/// A number no other plan or grid of this process has.
fn next_plan_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// The last path [`CostField::path_passes_near_memo`] walked on a plan,
/// so that the next call walks only until it joins it: from one step to
/// the next the robot's path merges into the last one within a few cells.
/// A memo of another plan (or none yet) is dropped and rebuilt.
#[derive(Debug, Clone, Default)]
pub struct PathMemo {
    /// The plan it belongs to.
    plan: u64,
    /// The path's cells from the goal end back (a cell's own path is
    /// itself and every cell before it here).
    rev: Vec<usize>,
    /// Their centres.
    centres: Vec<Vec2>,
    /// Per grid cell, its place in `rev` plus one (stale entries are
    /// caught by checking `rev`).
    at: Vec<u32>,
    /// The cells walked before joining (scratch).
    prefix: Vec<usize>,
}

impl PathMemo {
    /// Where cell `i` lies in the memo's path.
    fn index_of(&self, i: usize) -> Option<usize> {
        let k = *self.at.get(i)? as usize;
        (k > 0 && self.rev.get(k - 1) == Some(&i)).then(|| k - 1)
    }
}

/// A heap entry ordered by smallest cost first.
#[derive(PartialEq)]
struct Open(f32, usize);

impl Eq for Open {}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then_with(|| other.1.cmp(&self.1))
    }
}

/// A monotone priority queue of non-negative `f32` keys (a radix heap,
/// Ahuja, Mehlhorn, Orlin & Tarjan 1990): a non-negative float's bits
/// order as an unsigned integer, and an item lies in the bucket of the
/// highest bit where its key differs from the last key popped. Pushing a
/// key below the last one popped is a logic error (Dijkstra never does:
/// every step costs more than nothing). Items of equal keys come out in
/// no particular order; the clearance spread that uses it
/// ([`CostField::lower_around`]) reaches the same fixpoint whatever that
/// order (`the_distance_transform_equals_dijkstra_from_the_obstacles`).
struct RadixHeap {
    last: u32,
    buckets: [Vec<(u32, usize)>; 33],
}

impl RadixHeap {
    fn new() -> RadixHeap {
        RadixHeap { last: 0, buckets: std::array::from_fn(|_| Vec::new()) }
    }

    fn bucket(&self, key: u32) -> usize {
        (u32::BITS - (key ^ self.last).leading_zeros()) as usize
    }

    fn push(&mut self, key: f32, item: usize) {
        let key = key.to_bits();
        debug_assert!(key >= self.last && key >> 31 == 0, "radix heap: key below the last popped or negative");
        let b = self.bucket(key);
        self.buckets[b].push((key, item));
    }

    fn pop(&mut self) -> Option<(f32, usize)> {
        if self.buckets[0].is_empty() {
            let b = self.buckets.iter().position(|v| !v.is_empty())?;
            let bucket = std::mem::take(&mut self.buckets[b]);
            self.last = bucket.iter().map(|&(k, _)| k).min().unwrap_or(self.last);
            for &(k, i) in &bucket {
                let to = self.bucket(k);
                self.buckets[to].push((k, i));
            }
            // Hand the emptied bucket's allocation back.
            let mut bucket = bucket;
            bucket.clear();
            if self.buckets[b].is_empty() {
                self.buckets[b] = bucket;
            }
        }
        let (k, i) = self.buckets[0].pop()?;
        Some((f32::from_bits(k), i))
    }
}

const NEIGHBOURS: [(i64, i64, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

impl CostField {
    /// The field of `scene` toward `goal`. The grid covers the scene's
    /// bounding box (the map's bounds, which are walls).
    pub fn new(scene: &StaticScene, goal: Vec2, config: &FieldConfig) -> CostField {
        let res = config.resolution.max(0.01);
        CostField::grid_field(&SeenMap::of_scene(scene, goal, goal, res, 0.5 * res, false), goal, config, None)
    }

    /// The field of an occupancy grid (`occupied[y·nx + x]`, cell
    /// centres at `origin + (x, y)·config.resolution`) toward `goal`;
    /// unknown cells count as free. What a robot can plan on with only the
    /// obstacles its lidar has seen ([`SeenMap`]).
    pub fn from_grid(grid: &SeenMap, goal: Vec2, config: &FieldConfig) -> CostField {
        CostField::grid_field(grid, goal, config, None)
    }

    /// [`CostField::from_grid`] for one robot at `start`: Dijkstra stops
    /// once every cell up to `TOWARD_SLACK` costlier than the cells
    /// within 0.6 m of `start` is settled, and the rest read unreachable.
    /// Every cell on the path from `start` (and from wherever the robot
    /// drifts up to that slack) has its exact cost, so [`CostField::carrot`]
    /// and [`CostField::path`] give what the full field gives, at a
    /// fraction of the work when the goal is near; `is_complete` is false.
    pub fn from_grid_toward(grid: &SeenMap, goal: Vec2, start: Vec2, config: &FieldConfig) -> CostField {
        CostField::grid_field(grid, goal, config, Some(start))
    }

    /// [`CostField::from_grid_toward`] searched as A* from the goal toward
    /// `start` (the octile distance to `start` as the heuristic, consistent
    /// because no step costs less than its length): it settles only the
    /// cells with `cost + distance to start` up to `TOWARD_SLACK` above
    /// the start's, an ellipse around the best path instead of a disc
    /// round the goal, each with the same exact cost. Every cell on the
    /// descent from a settled cell is settled too, so carrots and paths
    /// from anywhere the robot is are those of the full field. The global
    /// planner's replans on large floors (`NAME+global`).
    pub fn from_grid_focused(grid: &SeenMap, goal: Vec2, start: Vec2, config: &FieldConfig) -> CostField {
        let mut field = CostField::clearance_of(grid, config);
        field.astar_toward(goal, start, config);
        field
    }

    /// [`CostField::from_grid_toward`] again after the robot has moved to
    /// `start` and `grid` (the grid `self` was planned on) has gained
    /// marks. The same field as planning anew, bit for bit, at less cost:
    /// where `grid` has only gained marks since `self` was made, the
    /// clearances are lowered around the new marks instead of recomputed,
    /// and the buffers are reused. The seen-map planner's replans
    /// (`astar-seen`, `NAME+seen`). `self` must be a field of this very
    /// grid (a field of another grid of the same size would keep that
    /// grid's clearances).
    pub fn replan_toward(mut self, grid: &SeenMap, goal: Vec2, start: Vec2, config: &FieldConfig) -> CostField {
        self.update_from(grid, config);
        self.dijkstra(goal, config, Some(start));
        self
    }

    /// [`CostField::from_grid_focused`] again, as
    /// [`CostField::replan_toward`] is [`CostField::from_grid_toward`]
    /// again (the global planner's replans, `NAME+global`: when beams
    /// have cleared marks since, the clearances are recomputed).
    pub fn replan_focused(mut self, grid: &SeenMap, goal: Vec2, start: Vec2, config: &FieldConfig) -> CostField {
        self.update_from(grid, config);
        self.astar_toward(goal, start, config);
        self
    }

    fn grid_field(grid: &SeenMap, goal: Vec2, config: &FieldConfig, toward: Option<Vec2>) -> CostField {
        let mut field = CostField::clearance_of(grid, config);
        field.dijkstra(goal, config, toward);
        field
    }

    /// A field of `grid`'s clearances, every cost still unknown.
    fn clearance_of(grid: &SeenMap, config: &FieldConfig) -> CostField {
        let (nx, ny) = (grid.nx, grid.ny);
        let clearance = grid.occupied.iter().map(|&o| if o { 0.0 } else { f32::INFINITY }).collect();
        let cost = vec![f32::INFINITY; nx * ny];
        let mut field = CostField {
            origin: grid.origin,
            res: grid.res,
            nx,
            ny,
            clearance,
            cost,
            weight: Vec::new(),
            complete: true,
            config: *config,
            round_trips: false,
            id: next_plan_id(),
            seen: (grid.id, grid.log.len(), grid.clears),
        };
        field.round_trips = field.centres_round_trip();
        let cap = CostField::clearance_cap(config);
        // The same fixpoint either way (see `brushfire`): a few marks (a
        // seen map early on) spread from themselves, a map from its passes.
        let marked: Vec<usize> = (0..nx * ny).filter(|&i| grid.occupied[i]).collect();
        if marked.len() * SPARSE < nx * ny {
            // Marks not yet spread read as free until `lower_around`.
            field.clearance.fill(f32::INFINITY);
            field.lower_around(&marked, cap);
        } else {
            field.brushfire(cap);
        }
        field.weight = field.clearance.iter().map(|&c| field.cell_weight(c)).collect();
        field
    }

    /// Brings the clearances and weights up to `grid` as it is now, every
    /// cost unknown: lowered around the cells marked since (a Dijkstra
    /// from them over the old distances, which reaches the same fixpoint
    /// as the distance transform: see [`CostField::brushfire`]) when the
    /// grid has only gained marks, recomputed otherwise.
    fn update_from(&mut self, grid: &SeenMap, config: &FieldConfig) {
        let (id, marks, clears) = self.seen;
        let same = (self.nx, self.ny, self.origin, self.res) == (grid.nx, grid.ny, grid.origin, grid.res);
        if id != grid.id || !same || self.config != *config || clears != grid.clears || marks > grid.log.len() {
            *self = CostField::clearance_of(grid, config);
            return;
        }
        let cap = CostField::clearance_cap(config);
        let changed = self.lower_around(&grid.log[marks..], cap);
        for i in changed {
            self.weight[i] = self.cell_weight(self.clearance[i]);
        }
        self.seen = (grid.id, grid.log.len(), grid.clears);
        self.id = next_plan_id();
        self.cost.fill(f32::INFINITY);
        self.complete = true;
    }

    /// Makes `cells` obstacles (clearance 0) and lowers the clearances
    /// around them up to `cap`: a Dijkstra from them over the current
    /// distances, whose fixpoint is the distance transform's (see
    /// [`CostField::brushfire`]). Returns the cells whose clearance fell.
    fn lower_around(&mut self, cells: &[usize], cap: f32) -> Vec<usize> {
        let mut heap = RadixHeap::new();
        let mut changed = Vec::new();
        for &m in cells {
            if self.clearance[m] != 0.0 {
                self.clearance[m] = 0.0;
                changed.push(m);
                heap.push(0.0, m);
            }
        }
        while let Some((d, i)) = heap.pop() {
            if d > self.clearance[i] {
                continue;
            }
            let (x, y) = ((i % self.nx) as i64, (i / self.nx) as i64);
            for (dx, dy, len) in NEIGHBOURS {
                if let Some(j) = self.index(x + dx, y + dy) {
                    let nd = d + len * self.res;
                    if nd < self.clearance[j] && nd <= cap {
                        self.clearance[j] = nd;
                        changed.push(j);
                        heap.push(nd, j);
                    }
                }
            }
        }
        changed
    }

    /// Whether [`CostField::cell`] of every cell's [`CostField::centre`]
    /// is that cell (x and y round independently, so the axes suffice).
    fn centres_round_trip(&self) -> bool {
        let axis = |n: usize, o: f32| (0..n).all(|k| round_i64(((o + k as f32 * self.res) - o) / self.res) == k as i64);
        axis(self.nx, self.origin.x) && axis(self.ny, self.origin.y)
    }

    /// The weight of entering a cell of clearance `c` (to occupied cell
    /// centres, which lie up to half a cell inside the obstacle surface):
    /// infinite where the robot's disc would touch.
    fn cell_weight(&self, c: f32) -> f32 {
        let lethal = self.config.radius + 0.5 * self.res;
        if c < lethal { f32::INFINITY } else { CostField::weight(c - 0.5 * self.res, &self.config) }
    }

    /// False for a field planned toward one start whose search stopped
    /// early ([`CostField::from_grid_toward`]).
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    fn centre(&self, i: usize) -> Vec2 {
        let (x, y) = (i % self.nx, i / self.nx);
        self.origin + Vec2::new(x as f32 * self.res, y as f32 * self.res)
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny)
            .then(|| y as usize * self.nx + x as usize)
    }

    /// The cell containing `p`, if on the grid.
    fn cell(&self, p: Vec2) -> Option<usize> {
        let q = (p - self.origin) / self.res;
        self.index(round_i64(q.x), round_i64(q.y))
    }

    /// The clearance beyond which no cost or query depends on it: the
    /// preferred clearance plus a cell (the cost weight reads clearance
    /// minus half a cell).
    fn clearance_cap(config: &FieldConfig) -> f32 {
        config.preferred_clearance.max(config.radius) + config.resolution.max(0.01)
    }

    /// Clearance of every cell up to `cap`: the chamfer distance to the
    /// nearest occupied cell over the 8-connected grid (straight steps one
    /// cell, diagonal ones √2; within ~8 % of Euclidean), by the raster
    /// passes of a sequential distance transform (Rosenfeld & Pfaltz 1966,
    /// Borgefors 1986). Two passes give the chamfer distance in exact
    /// arithmetic; in `f32` a sum can round differently by the order of its
    /// steps, so the passes repeat until nothing changes (a third pair
    /// almost always confirms): the result is the fixpoint `c(j) =
    /// min_i c(i) + step(i, j)`, bit for bit what Dijkstra from the
    /// obstacles gives. Cells farther than `cap` read infinity (no cost or
    /// query depends on them).
    fn brushfire(&mut self, cap: f32) {
        let nx = self.nx;
        let (d1, d2) = (self.res, std::f32::consts::SQRT_2 * self.res);
        // A row from the row before it in pass order (no dependency within
        // the row, so this vectorises), then along itself in pass order;
        // the same sums and minima as relaxing cell by cell. Beyond the cap
        // nothing propagates (as in Dijkstra capped). Returns whether any
        // cell fell.
        let relax_row = |row: &mut [f32], prev: Option<&[f32]>, forward: bool| -> bool {
            let mut changed = false;
            if let Some(prev) = prev {
                for x in 0..nx {
                    let mut m = prev[x] + d1;
                    if x > 0 {
                        m = m.min(prev[x - 1] + d2);
                    }
                    if x + 1 < nx {
                        m = m.min(prev[x + 1] + d2);
                    }
                    if m < row[x] && m <= cap {
                        row[x] = m;
                        changed = true;
                    }
                }
            }
            let mut along = |x: usize, from: usize| {
                let m = row[from] + d1;
                if m < row[x] && m <= cap {
                    row[x] = m;
                    changed = true;
                }
            };
            if forward {
                (1..nx).for_each(|x| along(x, x - 1));
            } else {
                (0..nx.saturating_sub(1)).rev().for_each(|x| along(x, x + 1));
            }
            changed
        };
        let c = &mut self.clearance;
        loop {
            let mut changed = false;
            // Forward: rows bottom to top, cells left to right.
            for y in 0..self.ny {
                let (done, rest) = c.split_at_mut(y * nx);
                let prev = (y > 0).then(|| &done[(y - 1) * nx..]);
                changed |= relax_row(&mut rest[..nx], prev, true);
            }
            // Backward: rows top to bottom, cells right to left.
            for y in (0..self.ny).rev() {
                let (row, after) = c[y * nx..].split_at_mut(nx);
                let prev = (!after.is_empty()).then(|| &after[..nx]);
                changed |= relax_row(row, prev, false);
            }
            if !changed {
                break;
            }
        }
    }

    /// [`CostField::dijkstra`] on a binary heap, weights computed at each
    /// step from the clearances: the reference the bucket queue is tested
    /// against, and what runs where the bucket queue's premises fail
    /// (settings far from the defaults, see [`CostField::dijkstra`]).
    fn dijkstra_binary_heap(&mut self, goal: Vec2, config: &FieldConfig, toward: Option<Vec2>) {
        let lethal = config.radius + 0.5 * self.res;
        let Some(g) = self.cell(goal) else { return };
        self.cost[g] = 0.0;
        let mut heap = BinaryHeap::from([Open(0.0, g)]);
        let mut near_start: Option<f32> = None;
        while let Some(Open(d, i)) = heap.pop() {
            if d > self.cost[i] {
                continue;
            }
            if let Some(start) = toward {
                match near_start {
                    None if (self.centre(i) - start).length() <= 0.6 => near_start = Some(d),
                    Some(k) if d > k + TOWARD_SLACK => {
                        self.cost.iter_mut().filter(|c| **c > d).for_each(|c| *c = f32::INFINITY);
                        self.complete = false;
                        return;
                    }
                    _ => {}
                }
            }
            let (x, y) = ((i % self.nx) as i64, (i / self.nx) as i64);
            for (dx, dy, len) in NEIGHBOURS {
                let Some(j) = self.index(x + dx, y + dy) else { continue };
                let c = self.clearance[j];
                if c < lethal {
                    continue;
                }
                let nd = d + len * self.res * CostField::weight(c - 0.5 * self.res, config);
                if nd < self.cost[j] {
                    self.cost[j] = nd;
                    heap.push(Open(nd, j));
                }
            }
        }
    }

    /// [`CostField::brushfire`] by Dijkstra from the occupied cells, the
    /// reference the distance transform is tested against.
    #[cfg(test)]
    fn brushfire_dijkstra(&mut self, cap: f32) {
        let mut heap: BinaryHeap<Open> =
            (0..self.clearance.len()).filter(|&i| self.clearance[i] == 0.0).map(|i| Open(0.0, i)).collect();
        while let Some(Open(d, i)) = heap.pop() {
            if d > self.clearance[i] {
                continue;
            }
            let (x, y) = ((i % self.nx) as i64, (i / self.nx) as i64);
            for (dx, dy, len) in NEIGHBOURS {
                if let Some(j) = self.index(x + dx, y + dy) {
                    let nd = d + len * self.res;
                    if nd < self.clearance[j] && nd <= cap {
                        self.clearance[j] = nd;
                        heap.push(Open(nd, j));
                    }
                }
            }
        }
    }

    /// The cost of entering a cell of clearance `c` per metre.
    fn weight(c: f32, config: &FieldConfig) -> f32 {
        let span = (config.preferred_clearance - config.radius).max(1e-3);
        1.0 + config.clearance_weight * ((config.preferred_clearance - c) / span).clamp(0.0, 1.0)
    }

    /// Dijkstra from `goal` over the weights (with `toward`, stopped
    /// [`TOWARD_SLACK`] beyond the cells near it), on a bucket queue: a
    /// ring of buckets half a step's cheapest cost wide (Dial 1969), so no
    /// cell of a bucket can lower another of the same bucket and each
    /// bucket's cells are settled in any order. The costs are those of a
    /// binary heap bit for bit (a cell's cost is the least sum over its
    /// neighbours, whatever order they were settled in); the two places
    /// where the order shows, the first cell settled near `toward` and
    /// the first key beyond the slack, take the bucket's least key
    /// (`the_bucket_queue_gives_the_binary_heaps_costs`). That rests on
    /// every step costing at least half its length and on a key's bucket
    /// being exact in `f32`: with a `clearance_weight` below −0.5 or above
    /// [`BUCKET_WEIGHT_LIMIT`], or a key beyond [`BUCKET_KEY_LIMIT`]
    /// buckets, the binary heap runs instead (from scratch).
    fn dijkstra(&mut self, goal: Vec2, config: &FieldConfig, toward: Option<Vec2>) {
        let w = config.clearance_weight;
        if (-0.5..=BUCKET_WEIGHT_LIMIT).contains(&w) && self.dijkstra_buckets(goal, config, toward) {
            return;
        }
        self.cost.fill(f32::INFINITY);
        self.complete = true;
        self.dijkstra_binary_heap(goal, config, toward);
    }

    /// [`CostField::dijkstra`]'s bucket queue; false (costs left half
    /// done) when a key's bucket would pass [`BUCKET_KEY_LIMIT`].
    fn dijkstra_buckets(&mut self, goal: Vec2, config: &FieldConfig, toward: Option<Vec2>) -> bool {
        debug_assert!(self.config == *config, "the weights were made with other settings");
        let Some(g) = self.cell(goal) else { return true };
        self.cost[g] = 0.0;
        let steps = NEIGHBOURS.map(|(dx, dy, len)| (dx, dy, len * self.res));
        // A step costs its length times a weight in [1 + min(w, 0), 1 + max(w, 0)].
        let lightest = 1.0 + config.clearance_weight.min(0.0);
        let width = 0.5 * self.res * lightest;
        let inv = 1.0 / width;
        let heaviest = std::f32::consts::SQRT_2 * self.res * (1.0 + config.clearance_weight.max(0.0));
        let ring = ((heaviest * inv).ceil() as usize + 2).next_power_of_two();
        let mut buckets: Vec<Vec<(f32, usize)>> = vec![Vec::new(); ring];
        buckets[0].push((0.0, g));
        let (mut queued, mut next) = (1usize, 0usize);
        let mut bucket = Vec::new();
        // The key at which a cell near `toward` was first settled.
        let mut near_start: Option<f32> = None;
        let near = |c: Vec2, start: Vec2| {
            let o = c - start;
            // Far on one axis is far (the exact test only for the rest).
            o.x.abs() <= 0.61 && o.y.abs() <= 0.61 && o.length() <= 0.6
        };
        while queued > 0 {
            std::mem::swap(&mut bucket, &mut buckets[next & (ring - 1)]);
            next += 1;
            queued -= bucket.len();
            // Entries superseded by a cheaper one (a heap's stale entries).
            bucket.retain(|&(d, i)| d <= self.cost[i]);
            if let Some(start) = toward {
                if near_start.is_none() {
                    near_start = bucket
                        .iter()
                        .filter(|&&(_, i)| near(self.centre(i), start))
                        .map(|&(d, _)| d)
                        .min_by(f32::total_cmp);
                }
                if let Some(k) = near_start {
                    let limit = k + TOWARD_SLACK;
                    if let Some(d) = bucket.iter().map(|&(d, _)| d).filter(|&d| d > limit).min_by(f32::total_cmp) {
                        // Settle what is within the slack, then stop:
                        // everything still tentative is beyond it.
                        bucket.retain(|&(d, _)| d <= limit);
                        if self.settle(&bucket, &steps, &mut buckets, inv).is_none() {
                            return false;
                        }
                        self.cost.iter_mut().filter(|c| **c > d).for_each(|c| *c = f32::INFINITY);
                        self.complete = false;
                        return true;
                    }
                }
            }
            let Some(more) = self.settle(&bucket, &steps, &mut buckets, inv) else { return false };
            queued += more;
            bucket.clear();
        }
        true
    }

    /// Relaxes the neighbours of the settled `cells` into the ring of
    /// [`CostField::dijkstra`]'s buckets; returns how many entries it
    /// queued, or `None` when a key's bucket passed [`BUCKET_KEY_LIMIT`].
    fn settle(
        &mut self,
        cells: &[(f32, usize)],
        steps: &[(i64, i64, f32); 8],
        buckets: &mut [Vec<(f32, usize)>],
        inv: f32,
    ) -> Option<usize> {
        let mask = buckets.len() - 1;
        let (mut queued, mut exact) = (0, true);
        let (nx, ny) = (self.nx, self.ny);
        // Inside the border every neighbour exists: index offsets.
        let offsets = steps.map(|(dx, dy, step)| (dy as isize * nx as isize + dx as isize, step));
        let mut relax = |cost: &mut [f32], j: usize, nd: f32| {
            if nd < cost[j] {
                cost[j] = nd;
                let b = nd * inv;
                exact &= b < BUCKET_KEY_LIMIT;
                buckets[b as usize & mask].push((nd, j));
                queued += 1;
            }
        };
        for &(d, i) in cells {
            let (x, y) = (i % nx, i / nx);
            // A lethal cell's weight is infinite: no finite cost.
            if x > 0 && y > 0 && x + 1 < nx && y + 1 < ny {
                for &(off, step) in &offsets {
                    let j = i.wrapping_add_signed(off);
                    relax(&mut self.cost, j, d + step * self.weight[j]);
                }
            } else {
                for &(dx, dy, step) in steps {
                    let (Some(jx), Some(jy)) = (x.checked_add_signed(dx as isize), y.checked_add_signed(dy as isize))
                    else {
                        continue;
                    };
                    if jx < nx && jy < ny {
                        let j = jy * nx + jx;
                        relax(&mut self.cost, j, d + step * self.weight[j]);
                    }
                }
            }
        }
        exact.then_some(queued)
    }

    /// A* from the goal toward the cell of `start` (see
    /// [`CostField::from_grid_focused`]); unsettled cells read infinity.
    fn astar_toward(&mut self, goal: Vec2, start: Vec2, config: &FieldConfig) {
        debug_assert!(self.config == *config, "the weights were made with other settings");
        let (Some(g), Some(s)) = (self.cell(goal), self.cell(start)) else { return };
        let (sx, sy) = ((s % self.nx) as i64, (s / self.nx) as i64);
        let res = self.res;
        let h = |i: usize, nx: usize| {
            let (dx, dy) = (((i % nx) as i64 - sx).abs() as f32, ((i / nx) as i64 - sy).abs() as f32);
            // A hair under the octile distance: consistent despite rounding.
            (dx.max(dy) + (std::f32::consts::SQRT_2 - 1.0) * dx.min(dy)) * res * 0.9999
        };
        let mut closed = vec![false; self.cost.len()];
        self.cost[g] = 0.0;
        let mut heap = BinaryHeap::from([Open(h(g, self.nx), g)]);
        // The key at which a cell near `start` was first settled.
        let mut near_start: Option<f32> = None;
        let mut stopped = false;
        let steps = NEIGHBOURS.map(|(dx, dy, len)| (dx, dy, len * self.res));
        while let Some(Open(key, i)) = heap.pop() {
            if closed[i] {
                continue;
            }
            match near_start {
                None if (self.centre(i) - start).length() <= 0.6 => near_start = Some(key),
                Some(k) if key > k + TOWARD_SLACK => {
                    stopped = true;
                    break;
                }
                _ => {}
            }
            closed[i] = true;
            let d = self.cost[i];
            let (x, y) = ((i % self.nx) as i64, (i / self.nx) as i64);
            for (dx, dy, step) in steps {
                let Some(j) = self.index(x + dx, y + dy) else { continue };
                if closed[j] {
                    continue;
                }
                // A lethal cell's weight is infinite: no finite cost.
                let nd = d + step * self.weight[j];
                if nd < self.cost[j] {
                    self.cost[j] = nd;
                    heap.push(Open(nd + h(j, self.nx), j));
                }
            }
        }
        if stopped {
            // What was not settled is beyond the slack.
            for (c, &done) in self.cost.iter_mut().zip(&closed) {
                if !done {
                    *c = f32::INFINITY;
                }
            }
            self.complete = false;
        }
    }

    /// Cost to go from `p` (`None` off the grid or where the goal cannot
    /// be reached).
    pub fn cost_at(&self, p: Vec2) -> Option<f32> {
        self.cell(p).map(|i| self.cost[i]).filter(|c| c.is_finite())
    }

    /// Clearance at `p` (m, to the nearest obstacle cell centre; infinite
    /// beyond the preferred clearance plus a cell, where nothing depends
    /// on it).
    pub fn clearance_at(&self, p: Vec2) -> Option<f32> {
        self.cell(p).map(|i| self.clearance[i])
    }

    /// The point reached by walking steepest descent from `p` for
    /// `lookahead` metres (or to the goal). A `p` on a lethal or cut-off
    /// cell starts from the cheapest reachable cell within 0.5 m. `None`
    /// when nothing near `p` reaches the goal.
    pub fn carrot(&self, p: Vec2, lookahead: f32) -> Option<Vec2> {
        Some(self.centre(self.descend(self.entry(p)?, lookahead)))
    }

    /// The cell reached by walking steepest descent from cell `i` for
    /// `lookahead` metres (or to a cell with no cheaper neighbour).
    fn descend(&self, mut i: usize, lookahead: f32) -> usize {
        let mut walked = 0.0;
        while walked < lookahead {
            let Some((j, len)) = self.steepest(i) else { break };
            walked += len * self.res;
            i = j;
        }
        i
    }

    /// The cheapest neighbour of cell `i` cheaper than `i` (the first in
    /// [`NEIGHBOURS`] order among equals) and its step length in cells.
    fn steepest(&self, i: usize) -> Option<(usize, f32)> {
        let (nx, ny) = (self.nx, self.ny);
        let (x, y) = (i % nx, i / nx);
        let (mut best, mut lowest) = (None, self.cost[i]);
        if x > 0 && y > 0 && x + 1 < nx && y + 1 < ny {
            // Inside the border every neighbour exists.
            for (dx, dy, len) in NEIGHBOURS {
                let j = i.wrapping_add_signed(dy as isize * nx as isize + dx as isize);
                if self.cost[j] < lowest {
                    (best, lowest) = (Some((j, len)), self.cost[j]);
                }
            }
        } else {
            for (dx, dy, len) in NEIGHBOURS {
                if let Some(j) = self.index(x as i64 + dx, y as i64 + dy)
                    && self.cost[j] < lowest
                {
                    (best, lowest) = (Some((j, len)), self.cost[j]);
                }
            }
        }
        best
    }

    /// True when every point of the segment `a`–`b` (sampled every half
    /// cell) has a clearance of at least `clearance` (m) to the obstacle
    /// surfaces (cell clearances are to occupied cell centres, so half a
    /// cell is added).
    pub fn segment_clear(&self, a: Vec2, b: Vec2, clearance: f32) -> bool {
        let n = ((b - a).length() / (0.5 * self.res)).ceil().max(1.0) as usize;
        (0..=n).all(|k| {
            let p = a + (b - a) * (k as f32 / n as f32);
            self.clearance_at(p).is_some_and(|c| c >= clearance + 0.5 * self.res)
        })
    }

    /// The cell to start a descent from: `p`'s own if it reaches the goal,
    /// else the cheapest such cell within 0.5 m that a straight line from
    /// `p` reaches without crossing an obstacle (never the far side of a
    /// thin wall).
    fn entry(&self, p: Vec2) -> Option<usize> {
        let i = self.cell(p)?;
        if self.cost[i].is_finite() {
            return Some(i);
        }
        let r = (0.5 / self.res).ceil() as i64;
        let (x, y) = ((i % self.nx) as i64, (i / self.nx) as i64);
        (-r..=r)
            .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
            .filter_map(|(dx, dy)| self.index(x + dx, y + dy))
            .filter(|&j| self.cost[j].is_finite() && self.segment_clear(p, self.centre(j), 0.0))
            .min_by(|&a, &b| self.cost[a].total_cmp(&self.cost[b]))
    }

    /// The path from `p` to the goal by steepest descent, one point per
    /// cell (empty when `p` cannot reach the goal).
    pub fn path(&self, p: Vec2) -> Vec<Vec2> {
        let mut out = Vec::new();
        self.walk_path(p, |q| {
            out.push(q);
            false
        });
        out
    }

    /// Whether a point of [`CostField::path`] from `p` lies closer than
    /// `distance` to one of `points` (the seen-map planner's test of new
    /// hits against its path, run every step): the path is walked without
    /// being stored, only points within `distance` of the points' bounding
    /// box are measured, and the walk stops at the first such point.
    pub fn path_passes_near(&self, p: Vec2, points: &[Vec2], distance: f32) -> bool {
        let Some(near) = near_points(points, distance) else { return false };
        self.walk_path(p, near)
    }

    /// [`CostField::path_passes_near`] (the same answer) with a memo of
    /// the last path walked on this plan: the walk stops where it joins
    /// the memo's path, whose stored points are tested as they are, and
    /// the memo becomes the path from `p`. The seen-map planner's per-step
    /// test (`path_passes_near_memo_is_path_passes_near`).
    pub fn path_passes_near_memo(&self, p: Vec2, points: &[Vec2], distance: f32, memo: &mut PathMemo) -> bool {
        if !self.memo_fits() {
            return self.path_passes_near(p, points, distance);
        }
        let Some(near) = near_points(points, distance) else { return false };
        self.walk_memo(p, near, memo)
    }

    /// Makes `memo` the path from `p` on this plan, testing nothing: a
    /// planner calls it right after planning, so that the next step's
    /// [`CostField::path_passes_near_memo`] walks only until it joins that
    /// path instead of the whole path (the same answers either way).
    pub fn remember_path(&self, p: Vec2, memo: &mut PathMemo) {
        if self.memo_fits() {
            self.walk_memo(p, |_| false, memo);
        }
    }

    /// Whether [`PathMemo`] serves this field: cells map to their centres
    /// and back, and number fewer than `u32::MAX`.
    fn memo_fits(&self) -> bool {
        self.round_trips && u32::try_from(self.cost.len()).is_ok()
    }

    /// [`CostField::path_passes_near_memo`] behind its checks: whether a
    /// point of the path from `p` is `near`, walking until the path joins
    /// the memo's.
    fn walk_memo(&self, p: Vec2, near: impl Fn(Vec2) -> bool, memo: &mut PathMemo) -> bool {
        if memo.plan != self.id || memo.at.len() != self.cost.len() {
            // `at` may keep its stale entries: `index_of` checks them
            // against `rev`.
            memo.plan = self.id;
            memo.rev.clear();
            memo.centres.clear();
            memo.at.resize(self.cost.len(), 0);
        }
        let Some(mut i) = self.entry(p) else { return false };
        memo.prefix.clear();
        // The path's cells are i, descend(i), … while they change (what
        // `walk_path` visits where centres round-trip).
        let joined = loop {
            if let Some(r) = memo.index_of(i) {
                break Some(r);
            }
            if near(self.centre(i)) {
                return true;
            }
            memo.prefix.push(i);
            let next = self.descend(i, self.res * 1.01);
            if next == i {
                break None;
            }
            i = next;
        };
        let hit = match joined {
            Some(r) => {
                memo.rev.truncate(r + 1);
                memo.centres.truncate(r + 1);
                memo.centres.iter().any(|&c| near(c))
            }
            None => {
                memo.rev.clear();
                memo.centres.clear();
                false
            }
        };
        for k in (0..memo.prefix.len()).rev() {
            let cell = memo.prefix[k];
            memo.rev.push(cell);
            memo.centres.push(self.centre(cell));
            // Fits: the grid has fewer cells than `u32::MAX` (checked above).
            memo.at[cell] = memo.rev.len() as u32;
        }
        hit
    }

    /// Walks [`CostField::path`] from `p`, handing `visit` each point in
    /// order; stops early and returns true when `visit` does.
    fn walk_path(&self, p: Vec2, mut visit: impl FnMut(Vec2) -> bool) -> bool {
        let Some(mut i) = self.entry(p) else { return false };
        if visit(self.centre(i)) {
            return true;
        }
        loop {
            // The carrot a cell further from the centre of cell `i`. Where
            // every centre maps back to its cell (a grid near the origin:
            // `round_trips`) the cell lookups are skipped.
            let from = if self.round_trips { Some(i) } else { self.entry(self.centre(i)) };
            let Some(from) = from else { break };
            let reached = self.descend(from, self.res * 1.01);
            let c = self.centre(reached);
            let j = if self.round_trips { Some(reached) } else { self.cell(c) };
            match j {
                Some(j) if j != i => i = j,
                _ => break,
            }
            if visit(c) {
                return true;
            }
        }
        false
    }
}

/// An occupancy grid of what the lidar has seen: every hit marks its cell.
/// The planner of [`CostField::from_grid`] treats every other cell as free.
///
/// Two flavours:
/// - [`SeenMap::new`], empty: nothing is ever cleared (the static world
///   does not change, and a mover leaves a mark where it passed);
/// - [`SeenMap::of_scene`] with `clearing`, seeded with a known map: the
///   map's cells are permanent, and a cell marked by a hit is cleared
///   again when a later beam passes through it (a costmap's ray clearing:
///   a mover's trail fades, an obstacle still standing stays marked).
#[derive(Debug)]
pub struct SeenMap {
    origin: Vec2,
    res: f32,
    nx: usize,
    ny: usize,
    occupied: Vec<bool>,
    /// Cells of the known map, never cleared (empty unless `clearing`).
    permanent: Vec<bool>,
    /// Beams clear the marks they pass through.
    clearing: bool,
    /// Centres of the cells marked since the last [`SeenMap::take_fresh`]
    /// or [`SeenMap::swap_fresh`].
    fresh: Vec<Vec2>,
    /// Every cell [`SeenMap::mark_scan`] has marked, in order (what a
    /// replan updates its clearances from).
    log: Vec<usize>,
    /// How many marks beams have cleared.
    clears: usize,
    /// This grid's number, unique in the process (a clone gets its own):
    /// a field replans incrementally only on the grid it was made from.
    id: u64,
}

impl Clone for SeenMap {
    fn clone(&self) -> SeenMap {
        SeenMap {
            origin: self.origin,
            res: self.res,
            nx: self.nx,
            ny: self.ny,
            occupied: self.occupied.clone(),
            permanent: self.permanent.clone(),
            clearing: self.clearing,
            fresh: self.fresh.clone(),
            log: self.log.clone(),
            clears: self.clears,
            id: next_plan_id(),
        }
    }
}

impl SeenMap {
    /// An empty grid over the rectangle `lo`–`hi` with cells of `res` m.
    pub fn new(lo: Vec2, hi: Vec2, res: f32) -> SeenMap {
        let res = res.max(0.01);
        let nx = (((hi.x - lo.x) / res).ceil().max(0.0) as usize + 1).max(1);
        let ny = (((hi.y - lo.y) / res).ceil().max(0.0) as usize + 1).max(1);
        SeenMap {
            origin: lo,
            res,
            nx,
            ny,
            occupied: vec![false; nx * ny],
            permanent: Vec::new(),
            clearing: false,
            fresh: Vec::new(),
            log: Vec::new(),
            clears: 0,
            id: next_plan_id(),
        }
    }

    /// A grid over the bounding box of `scene`, `a` and `b`, with cells of
    /// `res` m, marking every cell whose centre lies within `tolerance` of
    /// an obstacle (testing only the cells of each shape's bounding box).
    /// With `clearing`, these cells are permanent and beams clear the
    /// marks of later hits (see the type's docs); a `tolerance` of a whole
    /// cell makes every hit on a known surface land on a known cell.
    pub fn of_scene(scene: &StaticScene, a: Vec2, b: Vec2, res: f32, tolerance: f32, clearing: bool) -> SeenMap {
        let (mut lo, mut hi) = (a.min(b), a.max(b));
        for s in scene.shapes() {
            let bb = s.aabb();
            lo = lo.min(bb.mins);
            hi = hi.max(bb.maxs);
        }
        let mut grid = SeenMap::new(lo, hi, res);
        let res = grid.res;
        for s in scene.shapes() {
            let bb = s.aabb();
            let x0 = (((bb.mins.x - lo.x) / res).floor() as i64 - 1).max(0);
            let y0 = (((bb.mins.y - lo.y) / res).floor() as i64 - 1).max(0);
            let x1 = (((bb.maxs.x - lo.x) / res).ceil() as i64 + 1).min(grid.nx as i64 - 1);
            let y1 = (((bb.maxs.y - lo.y) / res).ceil() as i64 + 1).min(grid.ny as i64 - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let i = y as usize * grid.nx + x as usize;
                    let centre = lo + Vec2::new(x as f32 * res, y as f32 * res);
                    if !grid.occupied[i] && s.shape.distance_to_point(&s.pose, centre, true) <= tolerance {
                        grid.occupied[i] = true;
                    }
                }
            }
        }
        if clearing {
            grid.permanent = grid.occupied.clone();
            grid.clearing = true;
        }
        grid
    }

    /// Marks the hits of one scan taken at `pose` (beams reading less
    /// than `range`); `dirs` are the beams' `(cos, sin)` relative to the
    /// heading.
    pub fn mark_scan(&mut self, pose: crate::Pose, scan: &[f32], dirs: &[(f32, f32)], range: f32) {
        let (s, c) = pose.theta.sin_cos();
        // The beam directions in the world frame.
        let world = |&(bc, bs): &(f32, f32)| Vec2::new(c * bc - s * bs, s * bc + c * bs);
        if self.clearing {
            // Every beam clears first, so no beam clears another's hit.
            for (&r, d) in scan.iter().zip(dirs) {
                self.clear_along(pose.position(), world(d), r.min(range) - self.res);
            }
        }
        for (&r, d) in scan.iter().zip(dirs) {
            if r >= range {
                continue;
            }
            let d = world(d);
            let q = (Vec2::new(pose.x + r * d.x, pose.y + r * d.y) - self.origin) / self.res;
            let (x, y) = (round_i64(q.x), round_i64(q.y));
            if x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny {
                let i = y as usize * self.nx + x as usize;
                if !self.occupied[i] {
                    self.occupied[i] = true;
                    self.fresh.push(self.origin + Vec2::new(x as f32, y as f32) * self.res);
                    self.log.push(i);
                }
            }
        }
    }

    /// Clears the non-permanent marks of the cells whose centres lie on
    /// the ray from `p` along the unit `dir` up to `length`.
    fn clear_along(&mut self, p: Vec2, dir: Vec2, length: f32) {
        let step = 0.5 * self.res;
        let n = (length / step).floor().max(0.0) as usize;
        for k in 0..=n {
            let q = (p + dir * (k as f32 * step) - self.origin) / self.res;
            let (x, y) = (round_i64(q.x), round_i64(q.y));
            if x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny {
                let i = y as usize * self.nx + x as usize;
                if self.occupied[i] && !self.permanent[i] {
                    self.occupied[i] = false;
                    self.clears += 1;
                }
            }
        }
    }

    /// The centres of the cells marked since the last call.
    pub fn take_fresh(&mut self) -> Vec<Vec2> {
        std::mem::take(&mut self.fresh)
    }

    /// [`SeenMap::take_fresh`] into `out` (cleared first): the two buffers
    /// swap, so neither allocates again once grown (the per-step call).
    pub fn swap_fresh(&mut self, out: &mut Vec<Vec2>) {
        out.clear();
        std::mem::swap(&mut self.fresh, out);
    }

    /// Number of marked cells.
    pub fn marked(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_map::{Map, Shape};

    fn wall_map() -> Map {
        // A wall across the middle with a door near the top.
        let mut map = Map::new("door", [0.0, 0.0], [10.0, 10.0]);
        map.obstacles.push(Shape::Box { center: [5.0, 4.0], size: [0.2, 8.0], angle_deg: 0.0 });
        map
    }

    /// The 37 beam directions of the default lidar (robot frame) and the
    /// scan of a wall `d` metres ahead, `half` metres either side.
    fn wall_scan(d: f32, half: f32) -> (Vec<(f32, f32)>, Vec<f32>) {
        let dirs: Vec<(f32, f32)> = (0..37)
            .map(|i| (-std::f32::consts::FRAC_PI_2 + i as f32 * 5f32.to_radians()).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        let scan = dirs.iter().map(|&(c, s)| if c > 0.0 && (d * s / c).abs() <= half { d / c } else { 5.0 }).collect();
        (dirs, scan)
    }

    #[test]
    fn the_path_goes_through_the_door_and_keeps_clear_of_walls() {
        let map = wall_map();
        let scene = map.static_scene().unwrap();
        let f = CostField::new(&scene, Vec2::new(8.0, 2.0), &FieldConfig::default());
        let path = f.path(Vec2::new(2.0, 2.0));
        assert!(path.len() > 10);
        assert!(path.iter().any(|p| p.y > 8.0 && (p.x - 5.0).abs() < 0.3), "the path crosses at the door");
        let last = *path.last().unwrap();
        assert!((last - Vec2::new(8.0, 2.0)).length() < 0.15);
        for p in &path {
            assert!(scene.distance_to_point(*p) > 0.25, "{p:?} is inside the robot radius of a wall");
        }
        // Longer than the straight line (blocked), shorter than a detour
        // around the whole map.
        let c = f.cost_at(Vec2::new(2.0, 2.0)).unwrap();
        assert!(c > 6.0 + 2.0 * 6.0 * 0.9 && c < 40.0, "{c}");
    }

    #[test]
    fn the_capped_brushfire_changes_no_cost() {
        let map = wall_map();
        let scene = map.static_scene().unwrap();
        let config = FieldConfig::default();
        let capped = CostField::new(&scene, Vec2::new(8.0, 2.0), &config);
        let mut full = capped.clone();
        full.clearance.iter_mut().for_each(|c| *c = if *c == 0.0 { 0.0 } else { f32::INFINITY });
        full.cost.iter_mut().for_each(|c| *c = f32::INFINITY);
        full.brushfire_dijkstra(f32::INFINITY);
        full.dijkstra(Vec2::new(8.0, 2.0), &config, None);
        assert_eq!(capped.cost, full.cost);
        let cap = CostField::clearance_cap(&config);
        for (a, b) in capped.clearance.iter().zip(&full.clearance) {
            assert!(if *b <= cap { a == b } else { a.is_infinite() }, "{a} vs {b}");
        }
        assert!(capped.clearance.iter().any(|c| c.is_infinite()), "the open cells were spared");
    }

    #[test]
    fn the_distance_transform_equals_dijkstra_from_the_obstacles() {
        let config = FieldConfig::default();
        let cap = CostField::clearance_cap(&config);
        let mut maps = vec![wall_map()];
        for (kind, seed) in [(ftrnav_map::WorldKind::Building, 3), (ftrnav_map::WorldKind::Cave, 4)] {
            maps.push(ftrnav_map::generate(kind, seed, 0, ftrnav_map::Split::Train));
        }
        maps.push(ftrnav_map::generate(ftrnav_map::WorldKind::Clutter, 5, 0, ftrnav_map::Split::Train));
        for map in maps {
            let scene = map.static_scene().unwrap();
            let grid = SeenMap::of_scene(&scene, Vec2::ZERO, Vec2::ZERO, 0.1, 0.05, false);
            let blank: Vec<f32> = grid.occupied.iter().map(|&o| if o { 0.0 } else { f32::INFINITY }).collect();
            let field = |clearance: Vec<f32>| CostField {
                origin: grid.origin,
                res: grid.res,
                nx: grid.nx,
                ny: grid.ny,
                clearance,
                cost: Vec::new(),
                complete: true,
                weight: Vec::new(),
                config,
                round_trips: false,
                id: 0,
                seen: (0, 0, 0),
            };
            let (mut dt, mut dijkstra, mut spread) = (field(blank.clone()), field(blank.clone()), field(blank));
            dt.brushfire(cap);
            dijkstra.brushfire_dijkstra(cap);
            let marks: Vec<usize> = (0..grid.occupied.len()).filter(|&i| grid.occupied[i]).collect();
            spread.clearance.iter_mut().for_each(|c| *c = f32::INFINITY);
            spread.lower_around(&marks, cap);
            let differ: Vec<(usize, f32, f32)> = (0..dt.clearance.len())
                .filter(|&i| dt.clearance[i] != spread.clearance[i])
                .map(|i| (i, dt.clearance[i], spread.clearance[i]))
                .take(5)
                .collect();
            assert!(differ.is_empty(), "spread {}: {differ:?}", map.name);
            let differ: Vec<(usize, f32, f32)> = (0..dt.clearance.len())
                .filter(|&i| dt.clearance[i] != dijkstra.clearance[i])
                .map(|i| (i, dt.clearance[i], dijkstra.clearance[i]))
                .take(5)
                .collect();
            assert!(differ.is_empty(), "{}: {differ:?}", map.name);
        }
    }

    #[test]
    fn a_field_planned_toward_the_robot_gives_the_full_fields_path() {
        // A 30 m seen map with a wall between robot and goal.
        let mut seen = SeenMap::new(Vec2::new(0.0, 0.0), Vec2::new(30.0, 30.0), 0.1);
        // A scan from (12, 8) facing +x sees the wall x = 15 across y 5–11.
        let (dirs, scan) = wall_scan(3.0, 3.0);
        seen.mark_scan(crate::Pose::new(12.0, 8.0, 0.0), &scan, &dirs, 5.0);
        assert!(seen.marked() > 10);
        let (goal, start) = (Vec2::new(20.0, 8.0), Vec2::new(10.0, 8.0));
        let config = FieldConfig::default();
        let full = CostField::from_grid(&seen, goal, &config);
        let near = CostField::from_grid_toward(&seen, goal, start, &config);
        assert!(full.is_complete() && !near.is_complete());
        assert_eq!(near.path(start), full.path(start));
        assert_eq!(near.cost_at(start), full.cost_at(start));
        // Far uphill of the robot the partial field knows nothing.
        assert!(full.cost_at(Vec2::new(2.0, 28.0)).is_some());
        assert!(near.cost_at(Vec2::new(2.0, 28.0)).is_none());
    }

    #[test]
    fn the_focused_field_settles_less_with_the_same_costs_and_path() {
        // A 40 m floor of random boxes; start and goal far apart.
        let mut map = Map::new("boxes", [0.0, 0.0], [40.0, 40.0]);
        let mut state = 7u64;
        for _ in 0..60 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let (x, y) = (2.0 + ((state >> 33) % 36) as f32, 2.0 + ((state >> 13) % 36) as f32);
            if (x - 3.0).abs() + (y - 3.0).abs() > 3.0 && (x - 37.0).abs() + (y - 35.0).abs() > 3.0 {
                map.obstacles.push(Shape::Box { center: [x, y], size: [1.2, 1.2], angle_deg: 0.0 });
            }
        }
        let scene = map.static_scene().unwrap();
        let (start, goal) = (Vec2::new(3.0, 3.0), Vec2::new(37.0, 35.0));
        let config = FieldConfig::default();
        let seen = SeenMap::of_scene(&scene, start, goal, 0.1, 0.1, true);
        let full = CostField::from_grid(&seen, goal, &config);
        let toward = CostField::from_grid_toward(&seen, goal, start, &config);
        let focused = CostField::from_grid_focused(&seen, goal, start, &config);
        let settled = |f: &CostField| f.cost.iter().filter(|c| c.is_finite()).count();
        assert!(!focused.is_complete());
        assert!(settled(&focused) * 3 < settled(&toward) * 2, "{} vs {}", settled(&focused), settled(&toward));
        for (i, (&a, &b)) in focused.cost.iter().zip(&full.cost).enumerate() {
            assert!(!a.is_finite() || (a - b).abs() <= 1e-4 * b.max(1.0), "cell {i}: {a} vs {b}");
        }
        assert_eq!(focused.path(start), full.path(start));
        assert_eq!(focused.carrot(start, 3.0), full.carrot(start, 3.0));
    }

    #[test]
    fn a_seen_map_plans_through_unknown_space_and_around_what_it_saw() {
        let mut seen = SeenMap::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0), 0.1);
        let config = FieldConfig::default();
        let goal = Vec2::new(8.0, 5.0);
        // Nothing seen: the straight line.
        let f = CostField::from_grid(&seen, goal, &config);
        assert!((f.cost_at(Vec2::new(2.0, 5.0)).unwrap() - 6.0).abs() < 0.3);
        // A scan from (4, 5) facing +x sees a wall at x = 5 across y 3–7.
        let (dirs, scan) = wall_scan(1.0, 2.0);
        seen.mark_scan(crate::Pose::new(4.0, 5.0, 0.0), &scan, &dirs, 5.0);
        let fresh = seen.take_fresh();
        assert!(fresh.len() > 5 && fresh.iter().all(|p| (p.x - 5.0).abs() < 0.15), "{fresh:?}");
        assert!(seen.take_fresh().is_empty());
        assert_eq!(seen.marked(), fresh.len());
        let g = CostField::from_grid(&seen, goal, &config);
        let around = g.cost_at(Vec2::new(2.0, 5.0)).unwrap();
        assert!(around > 7.0, "the path goes around the seen wall: {around}");
    }

    #[test]
    fn beams_clear_a_passing_mark_but_never_the_known_map() {
        let map = wall_map();
        let scene = map.static_scene().unwrap();
        let mut seen = SeenMap::of_scene(&scene, Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0), 0.1, 0.1, true);
        let known = seen.marked();
        let at = |g: &SeenMap, p: Vec2| {
            let q = (p - g.origin) / g.res;
            g.occupied[q.y.round() as usize * g.nx + q.x.round() as usize]
        };
        // From (2, 5) facing +x: something 1 m ahead across y 4.5–5.5.
        let pose = crate::Pose::new(2.0, 5.0, 0.0);
        let (dirs, scan) = wall_scan(1.0, 0.5);
        seen.mark_scan(pose, &scan, &dirs, 5.0);
        assert!(at(&seen, Vec2::new(3.0, 5.0)));
        assert!(seen.marked() > known);
        // It has moved on: the next scan's beams pass where it stood and
        // clear it; beams reading free space through the wall (as a
        // mover's ghost would) leave the known wall alone.
        let free = vec![5.0; dirs.len()];
        seen.mark_scan(pose, &free, &dirs, 5.0);
        assert!(!at(&seen, Vec2::new(3.0, 5.0)));
        assert!(at(&seen, Vec2::new(5.0, 5.0)));
        assert_eq!(seen.marked(), known);
        // Without clearing, a mark stays.
        let mut kept = SeenMap::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0), 0.1);
        kept.mark_scan(pose, &scan, &dirs, 5.0);
        let marked = kept.marked();
        kept.mark_scan(pose, &free, &dirs, 5.0);
        assert_eq!(kept.marked(), marked);
    }

    #[test]
    fn a_sealed_goal_is_unreachable_and_lethal_cells_fall_back() {
        let mut map = wall_map();
        map.obstacles.push(Shape::Box { center: [5.0, 9.0], size: [0.2, 2.0], angle_deg: 0.0 });
        let scene = map.static_scene().unwrap();
        let f = CostField::new(&scene, Vec2::new(8.0, 2.0), &FieldConfig::default());
        assert_eq!(f.cost_at(Vec2::new(2.0, 2.0)), None);
        assert_eq!(f.carrot(Vec2::new(2.0, 2.0), 1.0), None);
        assert!(f.path(Vec2::new(2.0, 2.0)).is_empty());
        // Right next to the wall on the goal's side: lethal, but the
        // carrot starts from a free cell close by.
        let near = Vec2::new(5.2, 2.0);
        assert_eq!(f.cost_at(near), None);
        assert!(f.carrot(near, 1.0).is_some());
        assert!(f.clearance_at(near).unwrap() < 0.25);
    }

    /// Worlds of several kinds and a start and goal far apart in each.
    fn planning_cases() -> Vec<(Map, Vec2, Vec2)> {
        let mut out = vec![(wall_map(), Vec2::new(2.0, 2.0), Vec2::new(8.0, 2.0))];
        for (kind, seed) in [
            (ftrnav_map::WorldKind::Building, 3),
            (ftrnav_map::WorldKind::Cave, 4),
            (ftrnav_map::WorldKind::Clutter, 5),
            (ftrnav_map::WorldKind::Traps, 6),
        ] {
            let map = ftrnav_map::generate(kind, seed, 3, ftrnav_map::Split::Train);
            // The sampled pair farthest apart.
            let sampler = map.sampler.clone().unwrap();
            let tasks = sampler.sample(&map, &map.robot_profile(), seed).unwrap();
            let far = tasks
                .iter()
                .map(|t| (Vec2::new(t.start.x, t.start.y), Vec2::from(t.goal)))
                .max_by(|a, b| (a.0 - a.1).length().total_cmp(&(b.0 - b.1).length()));
            if let Some((start, goal)) = far {
                out.push((map, start, goal));
            }
        }
        assert!(out.len() >= 4, "the generator gave too few tasks");
        out
    }

    /// [`CostField::dijkstra`] against the binary-heap reference, bit for
    /// bit, on each case's grid, with and without the stop toward the
    /// start; returns the fewest finite costs of any run.
    fn assert_dijkstra_is_the_heaps(config: &FieldConfig, cases: &[(Map, Vec2, Vec2)]) -> usize {
        let mut fewest = usize::MAX;
        for (map, start, goal) in cases {
            let scene = map.static_scene().unwrap();
            let grid = SeenMap::of_scene(&scene, *start, *goal, 0.1, 0.05, false);
            for toward in [None, Some(*start)] {
                let mut field = CostField::clearance_of(&grid, config);
                let mut heap = field.clone();
                field.dijkstra(*goal, config, toward);
                heap.dijkstra_binary_heap(*goal, config, toward);
                let w = config.clearance_weight;
                assert_eq!(field.complete, heap.complete, "{} w {w}", map.name);
                let differ = (0..field.cost.len()).filter(|&i| field.cost[i].to_bits() != heap.cost[i].to_bits());
                assert_eq!(differ.count(), 0, "{} w {w} toward {toward:?}", map.name);
                fewest = fewest.min(field.cost.iter().filter(|c| c.is_finite()).count());
            }
        }
        fewest
    }

    #[test]
    fn the_bucket_queue_gives_the_binary_heaps_costs() {
        let fewest = assert_dijkstra_is_the_heaps(&FieldConfig::default(), &planning_cases());
        assert!(fewest > 1000, "a run settled only {fewest} cells");
    }

    #[test]
    fn the_radix_heap_pops_in_key_order() {
        let mut heap = RadixHeap::new();
        let mut state = 11u64;
        let mut popped = Vec::new();
        let mut last = 0.0f32;
        for round in 0..200 {
            for _ in 0..5 {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let key = last + ((state >> 40) % 1000) as f32 * 0.013;
                heap.push(key, round);
            }
            let (k, _) = heap.pop().unwrap();
            assert!(k >= last, "{k} after {last}");
            last = k;
            popped.push(k);
        }
        while let Some((k, _)) = heap.pop() {
            assert!(k >= last);
            last = k;
            popped.push(k);
        }
        assert_eq!(popped.len(), 1000);
    }

    /// A seen-map planner's episode by hand: scans taken along a line
    /// through the world, a replan after each, against planning anew.
    #[test]
    fn a_replan_gives_the_field_planned_anew() {
        let config = FieldConfig::default();
        let lidar = ftrnav_geom::Lidar::new(ftrnav_geom::LidarConfig::default()).unwrap();
        for (map, start, goal) in planning_cases() {
            let scene = map.static_scene().unwrap();
            for global in [false, true] {
                let mut seen = if global {
                    // The known map with every other obstacle: the scans
                    // add the rest (and clear a passing mover's marks).
                    let mut known = map.clone();
                    known.obstacles = map.obstacles.iter().step_by(2).cloned().collect();
                    SeenMap::of_scene(&known.static_scene().unwrap(), start, goal, 0.1, 0.1, true)
                } else {
                    SeenMap::new(Vec2::new(0.0, 0.0), Vec2::new(map.bounds.max[0], map.bounds.max[1]), 0.1)
                };
                let mut field: Option<CostField> = None;
                for k in 0..=10 {
                    // Step 5 stands where step 4 stood, the mover gone.
                    let at = if k == 5 { 4 } else { k };
                    let p = start + (goal - start) * (at as f32 / 10.0);
                    let heading = (goal - start).y.atan2((goal - start).x) + at as f32;
                    let mut scan = vec![0.0; lidar.beam_count()];
                    let pose = crate::Pose::new(p.x, p.y, heading);
                    // A mover 1.5 m ahead at step 4 only: its marks are
                    // cleared by the next scans (global) or kept (seen).
                    let ahead = p + Vec2::new(heading.cos(), heading.sin()) * 1.5;
                    let mover = ftrnav_map::Shape::Disc { center: ahead.into(), radius: 0.3 }.to_placed().unwrap();
                    let movers = if k == 4 { vec![mover] } else { Vec::new() };
                    lidar.scan(&scene, &movers, pose, None, &mut scan);
                    seen.mark_scan(pose, &scan, lidar.beam_dirs(), lidar.config().range);
                    let anew = if global {
                        CostField::from_grid_focused(&seen, goal, p, &config)
                    } else {
                        CostField::from_grid_toward(&seen, goal, p, &config)
                    };
                    let replanned = match field.take() {
                        Some(f) if global => f.replan_focused(&seen, goal, p, &config),
                        Some(f) => f.replan_toward(&seen, goal, p, &config),
                        None => anew.clone(),
                    };
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&replanned.clearance), bits(&anew.clearance), "{} step {k}", map.name);
                    assert_eq!(bits(&replanned.weight), bits(&anew.weight), "{} step {k}", map.name);
                    assert_eq!(bits(&replanned.cost), bits(&anew.cost), "{} step {k}", map.name);
                    assert_eq!(replanned.complete, anew.complete);
                    field = Some(replanned);
                }
                // (Global: half the map is known, and the door map's one
                // wall is: there the mover's marks are what is new.)
                let least = if global { 3 } else { 20 };
                assert!(seen.log.len() > least, "{}: the scans marked {} cells", map.name, seen.log.len());
                assert!(!global || seen.clears > 0, "{}: no mark was cleared", map.name);
            }
        }
    }

    #[test]
    fn path_passes_near_is_the_path_tested_point_by_point() {
        let config = FieldConfig::default();
        let mut state = 3u64;
        let mut rand = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        let (mut near, mut far) = (0, 0);
        for (map, start, goal) in planning_cases() {
            let scene = map.static_scene().unwrap();
            let field = CostField::new(&scene, goal, &config);
            let path = field.path(start);
            assert!(path.len() > 20, "{}", map.name);
            for _ in 0..200 {
                // Points scattered around the path, some on it.
                let at = path[(rand() * path.len() as f32) as usize % path.len()];
                let points: Vec<Vec2> =
                    (0..(rand() * 6.0) as usize).map(|_| at + Vec2::new(rand() - 0.5, rand() - 0.5) * 4.0).collect();
                let distance = 0.05 + rand();
                let want = path.iter().any(|p| points.iter().any(|q| (*p - *q).length() < distance));
                assert_eq!(field.path_passes_near(start, &points, distance), want, "{}", map.name);
                if want { near += 1 } else { far += 1 }
            }
        }
        assert!(near > 100 && far > 100, "{near} near, {far} far");
    }

    /// The memo's answer is the plain walk's, from robots that move along
    /// the path, jump about, and change plans.
    #[test]
    fn path_passes_near_memo_is_path_passes_near() {
        let config = FieldConfig::default();
        let mut state = 5u64;
        let mut rand = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        let mut memo = PathMemo::default();
        let (mut joined, mut hits, mut calls) = (0, 0, 0);
        for (map, start, goal) in planning_cases() {
            let scene = map.static_scene().unwrap();
            // Two plans of the same map, used in turn with one memo.
            let fields = [CostField::new(&scene, goal, &config), CostField::new(&scene, start, &config)];
            let mut here = start;
            for k in 0..300 {
                let field = &fields[(k / 60) % 2];
                let path = field.path(here);
                // Mostly a step along the path, now and then a jump.
                here = if rand() < 0.1 || path.len() < 3 {
                    Vec2::new(rand() * map.bounds.max[0], rand() * map.bounds.max[1])
                } else {
                    path[1 + (rand() * 4.0) as usize % (path.len() - 1)] + Vec2::new(rand() - 0.5, rand() - 0.5) * 0.2
                };
                let at = if path.is_empty() { here } else { path[(rand() * path.len() as f32) as usize % path.len()] };
                let points: Vec<Vec2> =
                    (0..(rand() * 5.0) as usize).map(|_| at + Vec2::new(rand() - 0.5, rand() - 0.5) * 3.0).collect();
                let distance = 0.05 + rand() * 0.5;
                // Now and then the planner's call after a plan: the memo
                // becomes the path from here.
                if rand() < 0.15 {
                    field.remember_path(here, &mut memo);
                    let path = field.path(here);
                    if !path.is_empty() {
                        assert!(memo.centres.iter().rev().eq(path.iter()), "{} step {k}", map.name);
                    }
                }
                // A memo of this plan from the last call is reused.
                let reused = !memo.rev.is_empty() && memo.plan == field.id;
                let got = field.path_passes_near_memo(here, &points, distance, &mut memo);
                assert_eq!(got, field.path_passes_near(here, &points, distance), "{} step {k}", map.name);
                calls += 1;
                hits += usize::from(got);
                joined += usize::from(reused);
            }
        }
        assert!(hits > 50 && hits + 50 < calls && joined > 200, "{hits} hits, {joined} joined of {calls}");
    }

    /// Settings where the bucket queue's premises fail (steps cheaper than
    /// half their length, a huge ring, keys past exact buckets) run the
    /// binary heap: the same costs as the reference.
    #[test]
    fn extreme_weights_give_the_binary_heaps_costs() {
        let cases: Vec<_> = planning_cases().into_iter().take(3).collect();
        for w in [-0.999, -0.6, -0.4, 150.0, 1e6] {
            assert_dijkstra_is_the_heaps(&FieldConfig { clearance_weight: w, ..FieldConfig::default() }, &cases);
        }
    }

    /// A non-finite hit is near nothing, as in measuring every pair.
    #[test]
    fn non_finite_points_are_near_nothing() {
        let (map, start, goal) = planning_cases().remove(0);
        let field = CostField::new(&map.static_scene().unwrap(), goal, &FieldConfig::default());
        let on = field.path(start)[5];
        for points in [vec![Vec2::NAN, on], vec![on, Vec2::NAN], vec![Vec2::INFINITY, on], vec![Vec2::NAN]] {
            let want = points.iter().any(|q| (on - *q).length() < 0.3);
            assert_eq!(field.path_passes_near(start, &points, 0.3), want, "{points:?}");
            assert_eq!(field.path_passes_near_memo(start, &points, 0.3, &mut PathMemo::default()), want, "{points:?}");
        }
    }
}

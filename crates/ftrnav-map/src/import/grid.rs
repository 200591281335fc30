//! A boolean occupancy grid, the common middle step of every grid
//! importer, and its conversion into few axis-aligned rectangles.
//!
//! Ray casts and distance queries cost per obstacle, so a 600 × 300 px ROS
//! map must not become 180 000 unit boxes: [`OccupancyGrid::to_rectangles`]
//! merges the occupied cells into a small set of non-overlapping
//! rectangles that cover exactly the occupied cells.
//!
//! ```
//! use ftrnav_map::import::OccupancyGrid;
//!
//! // A 4 × 3 grid of 0.5 m cells with a solid 2 × 2 block in one corner.
//! let grid = OccupancyGrid::from_fn(4, 3, 0.5, [0.0, 0.0], |col, row| col < 2 && row < 2);
//! assert_eq!(grid.occupied_count(), 4);
//! assert_eq!(grid.to_rectangles().len(), 1);
//! let map = grid.to_map("block", "a test block");
//! assert_eq!(map.bounds.max, [2.0, 1.5]);
//! ```

use ftrnav_geom::Shape;

use crate::{Bounds, Map};

/// A rectangular grid of occupied / free square cells on the plane.
///
/// Cells are stored row-major with **row 0 the bottom row** (smallest y),
/// so cell `(col, row)` covers
/// `[origin.x + col·s, origin.x + (col+1)·s] × [origin.y + row·s, origin.y + (row+1)·s]`
/// with `s = cell_size`. Image-like sources (first line = top) flip their
/// rows when they build a grid.
///
/// `width` and `height` are public for reading; changing them after
/// construction makes them disagree with the cells (the accessors then
/// treat the missing cells as free rather than panic).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Number of columns (cells along x).
    pub width: usize,
    /// Number of rows (cells along y).
    pub height: usize,
    /// Side of a square cell (m).
    pub cell_size: f32,
    /// World position of the lower-left corner of cell (0, 0) (m).
    pub origin: [f32; 2],
    occupied: Vec<bool>,
}

impl OccupancyGrid {
    /// An all-free grid.
    pub fn new(width: usize, height: usize, cell_size: f32, origin: [f32; 2]) -> Self {
        Self { width, height, cell_size, origin, occupied: vec![false; width * height] }
    }

    /// A grid whose cell `(col, row)` is occupied when `f(col, row)` is
    /// true (row 0 = bottom).
    pub fn from_fn(
        width: usize,
        height: usize,
        cell_size: f32,
        origin: [f32; 2],
        mut f: impl FnMut(usize, usize) -> bool,
    ) -> Self {
        let mut occupied = Vec::with_capacity(width * height);
        for row in 0..height {
            for col in 0..width {
                occupied.push(f(col, row));
            }
        }
        Self { width, height, cell_size, origin, occupied }
    }

    /// A grid from row-major cells (row 0 = bottom); `None` when
    /// `occupied.len()` is not `width · height`.
    pub fn from_cells(
        width: usize,
        height: usize,
        cell_size: f32,
        origin: [f32; 2],
        occupied: Vec<bool>,
    ) -> Option<Self> {
        (width.checked_mul(height) == Some(occupied.len())).then_some(Self {
            width,
            height,
            cell_size,
            origin,
            occupied,
        })
    }

    fn index(&self, col: usize, row: usize) -> Option<usize> {
        (col < self.width && row < self.height).then(|| row * self.width + col)
    }

    /// Whether cell `(col, row)` is occupied; `None` outside the grid.
    pub fn get(&self, col: usize, row: usize) -> Option<bool> {
        self.index(col, row).and_then(|i| self.occupied.get(i).copied())
    }

    /// Marks cell `(col, row)`; returns `false` (and changes nothing) when
    /// the cell is outside the grid.
    pub fn set(&mut self, col: usize, row: usize, occupied: bool) -> bool {
        match self.index(col, row).and_then(|i| self.occupied.get_mut(i)) {
            Some(cell) => {
                *cell = occupied;
                true
            }
            None => false,
        }
    }

    /// The cells, row-major, row 0 = bottom.
    pub fn cells(&self) -> &[bool] {
        &self.occupied
    }

    /// Number of occupied cells.
    pub fn occupied_count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }

    /// The world rectangle the grid covers.
    pub fn extent(&self) -> Bounds {
        let [x0, y0] = self.origin;
        Bounds {
            min: [x0, y0],
            max: [x0 + self.width as f32 * self.cell_size, y0 + self.height as f32 * self.cell_size],
        }
    }

    /// World position of the centre of cell `(col, row)` (m). Defined for
    /// any indices, also outside the grid.
    pub fn cell_center(&self, col: usize, row: usize) -> [f32; 2] {
        [self.origin[0] + (col as f32 + 0.5) * self.cell_size, self.origin[1] + (row as f32 + 0.5) * self.cell_size]
    }

    /// The cell `(col, row)` containing the world point `p`, if inside.
    pub fn cell_at(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        let fx = ((p[0] - self.origin[0]) / self.cell_size).floor();
        let fy = ((p[1] - self.origin[1]) / self.cell_size).floor();
        if !(fx.is_finite() && fy.is_finite() && fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (col, row) = (fx as usize, fy as usize);
        (col < self.width && row < self.height).then_some((col, row))
    }

    /// The occupied cells merged into non-overlapping axis-aligned
    /// [`Shape::Box`]es that together cover exactly the occupied cells.
    ///
    /// Greedy, in storage order: the first occupied cell not yet covered
    /// starts a rectangle, which grows along its row as far as the cells
    /// are occupied and uncovered, then grows upward one row at a time
    /// while that whole run is occupied and uncovered. Not the minimum
    /// number of rectangles (that problem is much costlier), but close on
    /// real maps, and linear in the number of cells (each cell is looked
    /// at a bounded number of times per rectangle edge).
    pub fn to_rectangles(&self) -> Vec<Shape> {
        let (w, h) = (self.width, self.height);
        let occ = |col: usize, row: usize| self.get(col, row).unwrap_or(false);
        let mut covered = vec![false; w * h];
        let mut out = Vec::new();
        for row in 0..h {
            for col in 0..w {
                if covered[row * w + col] || !occ(col, row) {
                    continue;
                }
                let free_cell = |c: usize, r: usize, covered: &[bool]| occ(c, r) && !covered[r * w + c];
                let mut col_end = col + 1;
                while col_end < w && free_cell(col_end, row, &covered) {
                    col_end += 1;
                }
                let mut row_end = row + 1;
                while row_end < h && (col..col_end).all(|c| free_cell(c, row_end, &covered)) {
                    row_end += 1;
                }
                for r in row..row_end {
                    covered[r * w + col..r * w + col_end].fill(true);
                }
                out.push(self.rectangle(col, row, col_end, row_end));
            }
        }
        out
    }

    /// The box covering cells `[col0, col1) × [row0, row1)`. Edges are
    /// computed from the cell indices (not centre ± half size) so that
    /// neighbouring rectangles share their edge exactly.
    fn rectangle(&self, col0: usize, row0: usize, col1: usize, row1: usize) -> Shape {
        let s = self.cell_size;
        let [ox, oy] = self.origin;
        let (x0, x1) = (ox + col0 as f32 * s, ox + col1 as f32 * s);
        let (y0, y1) = (oy + row0 as f32 * s, oy + row1 as f32 * s);
        Shape::Box { center: [(x0 + x1) / 2.0, (y0 + y1) / 2.0], size: [x1 - x0, y1 - y0], angle_deg: 0.0 }
    }

    /// A map of the grid: bounds = [`OccupancyGrid::extent`], obstacles =
    /// [`OccupancyGrid::to_rectangles`], no pairs. The caller sets
    /// `source` and adds pairs.
    pub fn to_map(&self, name: impl Into<String>, description: impl Into<String>) -> Map {
        let b = self.extent();
        let mut map = Map::new(name, b.min, b.max);
        map.description = description.into();
        map.obstacles = self.to_rectangles();
        map
    }
}

/// Test helper shared with the importers' tests: checks that `rects`
/// cover exactly the occupied cells of `grid`, each exactly once, by
/// painting every rectangle back onto the grid.
#[cfg(test)]
pub(crate) fn assert_exact_cover(grid: &OccupancyGrid, rects: &[Shape]) {
    let s = grid.cell_size;
    let mut count = vec![0u32; grid.width * grid.height];
    for r in rects {
        let Shape::Box { center, size, angle_deg } = r else {
            panic!("not a box: {r:?}");
        };
        assert_eq!(*angle_deg, 0.0);
        let idx = |v: f32, o: f32| ((v - o) / s).round() as usize;
        let (c0, c1) = (idx(center[0] - size[0] / 2.0, grid.origin[0]), idx(center[0] + size[0] / 2.0, grid.origin[0]));
        let (r0, r1) = (idx(center[1] - size[1] / 2.0, grid.origin[1]), idx(center[1] + size[1] / 2.0, grid.origin[1]));
        assert!(c0 < c1 && c1 <= grid.width && r0 < r1 && r1 <= grid.height, "rectangle {r:?} leaves the grid");
        for row in r0..r1 {
            for col in c0..c1 {
                count[row * grid.width + col] += 1;
            }
        }
    }
    for row in 0..grid.height {
        for col in 0..grid.width {
            let want = u32::from(grid.get(col, row).unwrap_or(false));
            assert_eq!(
                count[row * grid.width + col],
                want,
                "cell ({col}, {row}) covered {} times",
                count[row * grid.width + col]
            );
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The literal check of the brief: every cell centre lies inside some
    /// rectangle iff the cell is occupied, and inside at most one.
    fn assert_centres(grid: &OccupancyGrid, rects: &[Shape]) {
        for row in 0..grid.height {
            for col in 0..grid.width {
                let p = grid.cell_center(col, row);
                let inside = rects
                    .iter()
                    .filter(|r| match r {
                        Shape::Box { center, size, .. } => {
                            (p[0] - center[0]).abs() < size[0] / 2.0 && (p[1] - center[1]).abs() < size[1] / 2.0
                        }
                        _ => false,
                    })
                    .count();
                let occ = grid.get(col, row).unwrap_or(false);
                assert_eq!(inside, usize::from(occ), "cell ({col}, {row}) centre {p:?} in {inside} rectangles");
            }
        }
    }

    #[test]
    fn random_grids_are_covered_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for density in [0.1, 0.3, 0.5, 0.8] {
            for _ in 0..20 {
                let (w, h) = (rng.random_range(1..40), rng.random_range(1..40));
                let origin = [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)];
                let grid = OccupancyGrid::from_fn(w, h, 0.25, origin, |_, _| rng.random_bool(density));
                let rects = grid.to_rectangles();
                assert_centres(&grid, &rects);
                assert_exact_cover(&grid, &rects);
                assert!(rects.len() <= grid.occupied_count());
            }
        }
    }

    #[test]
    fn solid_block_is_one_rectangle() {
        let grid = OccupancyGrid::from_fn(10, 8, 0.5, [1.0, 2.0], |c, r| (2..7).contains(&c) && (1..5).contains(&r));
        let rects = grid.to_rectangles();
        assert_eq!(rects, vec![Shape::Box { center: [1.0 + 2.25, 2.0 + 1.5], size: [2.5, 2.0], angle_deg: 0.0 }]);
        let full = OccupancyGrid::from_fn(30, 20, 1.0, [0.0, 0.0], |_, _| true);
        assert_eq!(full.to_rectangles().len(), 1);
    }

    #[test]
    fn empty_grid_has_no_rectangles() {
        assert!(OccupancyGrid::new(5, 5, 1.0, [0.0, 0.0]).to_rectangles().is_empty());
        assert!(OccupancyGrid::new(0, 0, 1.0, [0.0, 0.0]).to_rectangles().is_empty());
    }

    #[test]
    fn accessors_agree() {
        let mut g = OccupancyGrid::new(3, 2, 2.0, [-1.0, 0.0]);
        assert!(g.set(2, 1, true));
        assert!(!g.set(3, 0, true));
        assert_eq!(g.get(2, 1), Some(true));
        assert_eq!(g.get(0, 0), Some(false));
        assert_eq!(g.get(0, 2), None);
        assert_eq!(g.cell_center(2, 1), [4.0, 3.0]);
        assert_eq!(g.cell_at([4.0, 3.0]), Some((2, 1)));
        assert_eq!(g.cell_at([-1.5, 0.0]), None);
        assert_eq!(g.cell_at([5.0, 4.0]), None);
        assert_eq!(g.extent(), Bounds { min: [-1.0, 0.0], max: [5.0, 4.0] });
        assert_eq!(g.occupied_count(), 1);
        assert!(OccupancyGrid::from_cells(2, 2, 1.0, [0.0, 0.0], vec![true; 3]).is_none());
        assert_eq!(OccupancyGrid::from_cells(3, 2, 2.0, [-1.0, 0.0], g.cells().to_vec()), Some(g));
    }

    #[test]
    fn to_map_validates() {
        let grid = OccupancyGrid::from_fn(6, 4, 1.0, [0.0, 0.0], |c, r| c == r);
        let map = grid.to_map("diag", "test");
        assert_eq!(map.obstacles.len(), 4);
        assert_eq!(map.bounds.max, [6.0, 4.0]);
        map.validate().unwrap();
    }
}

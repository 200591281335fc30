//! Path-length metrics: the A* shortest path on the known map, and SPL.
//!
//! SPL, "success weighted by (normalised inverse) path length" (Anderson
//! et al. 2018, *On Evaluation of Embodied Navigation Agents*), scores
//! one episode `S · ℓ / max(p, ℓ)`: 0 for a failure, 1 for a success
//! along a shortest path, less the longer the detour. `ℓ` is the
//! shortest-path length from start to goal on the known map, here from
//! [`astar`] (the robot's disc inflated into the obstacles), `p` the
//! length the robot actually drove. The suite's SPL is the mean over its
//! episodes.
//!
//! ```
//! use ftrnav_baselines::metrics::{DEFAULT_RESOLUTION, astar, spl};
//! use ftrnav_map::{Map, Shape};
//!
//! // A 20 × 10 room split by a wall at x = 10 with a 3 m gap at the top.
//! let mut map = Map::new("gap", [0.0, 0.0], [20.0, 10.0]);
//! map.obstacles.push(Shape::Wall { from: [10.0, 0.0], to: [10.0, 7.0], thickness: 0.2 });
//! let path = astar(&map, 0.25, [2.0, 5.0], [18.0, 5.0], DEFAULT_RESOLUTION)?.expect("reachable");
//! assert!(path.length > 16.5 && path.length < 16.8); // around the wall's end
//! assert_eq!(spl(true, path.length, path.length), 1.0);
//! assert_eq!(spl(true, 16.0, 20.0), 0.8);
//! assert_eq!(spl(false, 16.0, 16.0), 0.0);
//! # Ok::<(), ftrnav_baselines::BaselineError>(())
//! ```

mod astar;

pub use astar::{DEFAULT_RESOLUTION, InflatedGrid, MAX_GRID_CELLS, ShortestPath, astar};

/// SPL of one episode (Anderson et al. 2018): `success · ℓ / max(p, ℓ)`,
/// with `ℓ = shortest` the shortest-path length and `p = actual` the
/// length driven (m). 0 for a failure, and for a meaningless `ℓ` (not
/// finite or ≤ 0); a success shorter than `ℓ` (the goal radius lets the
/// robot stop short of the goal point) scores 1.
pub fn spl(success: bool, shortest: f32, actual: f32) -> f32 {
    if !success || !shortest.is_finite() || shortest <= 0.0 {
        return 0.0;
    }
    let p = if actual.is_finite() { actual.max(shortest) } else { return 0.0 };
    shortest / p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spl_follows_anderson_et_al() {
        assert_eq!(spl(false, 10.0, 10.0), 0.0);
        assert_eq!(spl(true, 10.0, 10.0), 1.0);
        assert_eq!(spl(true, 10.0, 9.0), 1.0);
        assert!((spl(true, 10.0, 12.5) - 0.8).abs() < 1e-6);
        assert_eq!(spl(true, 0.0, 3.0), 0.0);
        assert_eq!(spl(true, f32::NAN, 3.0), 0.0);
        assert_eq!(spl(true, 10.0, f32::INFINITY), 0.0);
    }
}

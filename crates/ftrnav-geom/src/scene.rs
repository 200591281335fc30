use parry2d::partitioning::{Bvh, BvhBuildStrategy};
use parry2d::query::Ray;

use crate::{PlacedShape, Vec2};

/// Every static obstacle of a world in one bounding-volume hierarchy.
///
/// Built once per world; ray casts visit only the boxes a ray crosses, so a
/// scan costs about the same on a map of ten obstacles or of a thousand.
pub struct StaticScene {
    shapes: Vec<PlacedShape>,
    bvh: Bvh,
}

impl StaticScene {
    /// Builds the hierarchy over `shapes` (copied).
    pub fn new(shapes: &[PlacedShape]) -> Self {
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, shapes.iter().enumerate().map(|(i, s)| (i, s.aabb())));
        Self { shapes: shapes.to_vec(), bvh }
    }

    /// The shapes, in the order given to [`StaticScene::new`].
    pub fn shapes(&self) -> &[PlacedShape] {
        &self.shapes
    }

    /// Distance from `origin` along the unit vector `dir` to the nearest
    /// static obstacle, if one lies within `max` metres.
    #[inline]
    pub fn cast_ray(&self, origin: Vec2, dir: Vec2, max: f32) -> Option<f32> {
        if self.shapes.is_empty() {
            return None;
        }
        let ray = Ray::new(origin, dir);
        self.bvh.cast_ray(&ray, max, |i, best| self.shapes[i as usize].cast_ray(&ray, best)).map(|(_, t)| t)
    }

    /// Distance from `p` to the nearest static obstacle surface (0 inside
    /// one), or `f32::INFINITY` in an empty scene. Not on a hot path: used
    /// when placing start and goal points.
    pub fn distance_to_point(&self, p: Vec2) -> f32 {
        self.shapes.iter().map(|s| s.shape.distance_to_point(&s.pose, p, true)).fold(f32::INFINITY, f32::min)
    }
}

//! The static obstacles of a world in one bounding-volume hierarchy, for ray
//! casts, lidar fans and distance queries.

use parry2d::bounding_volume::Aabb;
use parry2d::partitioning::{Bvh, BvhBuildStrategy};
use parry2d::query::Ray;

use crate::{PlacedShape, Vec2};

/// Every static obstacle of a world in one bounding-volume hierarchy.
///
/// Built once per world. A single ray visits only the boxes it crosses
/// ([`StaticScene::cast_ray`]); a whole lidar fan goes further
/// ([`StaticScene::cast_fan`]): one BVH query finds the obstacles within
/// range, and each is ray-cast only by the beams that can reach it.
pub struct StaticScene {
    shapes: Vec<PlacedShape>,
    /// Bounding circle (centre, radius) of every shape, from its AABB.
    circles: Vec<(Vec2, f32)>,
    bvh: Bvh,
}

impl std::fmt::Debug for StaticScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StaticScene").field("shapes", &self.shapes.len()).finish_non_exhaustive()
    }
}

/// The beams of a lidar fan: `count` rays from one origin, beam `i` at
/// world angle `first + i·step` (radians).
#[derive(Debug, Clone, Copy)]
pub struct Fan {
    /// Ray origin.
    pub origin: Vec2,
    /// World angle of beam 0 (rad).
    pub first: f32,
    /// Angle between neighbouring beams (rad, > 0).
    pub step: f32,
    /// Number of beams.
    pub count: usize,
    /// Maximum range (m).
    pub range: f32,
}

impl StaticScene {
    /// Builds the hierarchy over `shapes` (copied).
    pub fn new(shapes: &[PlacedShape]) -> Self {
        let aabbs: Vec<Aabb> = shapes.iter().map(PlacedShape::aabb).collect();
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, aabbs.iter().copied().enumerate());
        let circles = aabbs.iter().map(|a| (a.center(), a.half_extents().length())).collect();
        Self { shapes: shapes.to_vec(), circles, bvh }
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

    /// Casts every beam of `fan`, lowering `out[i]` to the distance of the
    /// first static obstacle on beam `i` (callers fill `out` with the range
    /// first). Equal to [`StaticScene::cast_ray`] beam by beam, but each
    /// obstacle is tested only by the beams inside its angular extent.
    pub fn cast_fan(&self, fan: &Fan, dirs: &[Vec2], out: &mut [f32]) {
        debug_assert!(dirs.len() == fan.count && out.len() == fan.count);
        let reach = Aabb::new(fan.origin - Vec2::splat(fan.range), fan.origin + Vec2::splat(fan.range));
        let n = fan.count as i64;
        for leaf in self.bvh.intersect_aabb(&reach) {
            let i = leaf as usize;
            let (c, rho) = self.circles[i];
            let to_c = c - fan.origin;
            let d = to_c.length();
            if d - rho >= fan.range {
                continue;
            }
            let shape = &self.shapes[i];
            let mut cast = |b: usize| {
                if let Some(t) = shape.cast_ray(&Ray::new(fan.origin, dirs[b]), out[b]) {
                    out[b] = out[b].min(t);
                }
            };
            if d <= rho {
                // The origin is inside the bounding circle: every beam.
                (0..fan.count).for_each(&mut cast);
                continue;
            }
            // Beams whose direction lies within the circle's angular
            // half-width. The near edge's offset from beam 0 is wrapped into
            // [0, 2π); the same interval one turn earlier catches a circle
            // that straddles beam 0.
            let half = (rho / d).asin();
            let a0 = (to_c.y.atan2(to_c.x) - half - fan.first).rem_euclid(std::f32::consts::TAU);
            for a in [a0, a0 - std::f32::consts::TAU] {
                let lo = (a / fan.step).ceil().max(0.0) as i64;
                let hi = (((a + 2.0 * half) / fan.step).floor() as i64).min(n - 1);
                (lo..=hi).for_each(|k| cast(k as usize));
            }
        }
    }

    /// Distance from `p` to the nearest static obstacle surface (0 inside
    /// one), or `f32::INFINITY` in an empty scene. Not on a hot path: used
    /// when placing start and goal points.
    pub fn distance_to_point(&self, p: Vec2) -> f32 {
        self.shapes.iter().map(|s| s.shape.distance_to_point(&s.pose, p, true)).fold(f32::INFINITY, f32::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Lidar, LidarConfig, Pose, Shape};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The fan cast must equal casting every beam on its own through the
    /// BVH, for any heading (fans straddling ±π included) and view.
    #[test]
    fn fan_cast_equals_beam_by_beam_casts() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut shapes = Vec::new();
        for _ in 0..60 {
            let c = [rng.random_range(0.0..30.0), rng.random_range(0.0..30.0)];
            let s = match rng.random_range(0..3) {
                0 => Shape::Box {
                    center: c,
                    size: [rng.random_range(0.2..3.0), rng.random_range(0.2..3.0)],
                    angle_deg: rng.random_range(0.0..180.0),
                },
                1 => Shape::Disc { center: c, radius: rng.random_range(0.1..1.5) },
                _ => Shape::Wall {
                    from: c,
                    to: [c[0] + rng.random_range(-4.0..4.0), c[1] + rng.random_range(-4.0..4.0)],
                    thickness: 0.1,
                },
            };
            shapes.push(s.to_placed().unwrap());
        }
        let scene = StaticScene::new(&shapes);
        for (beams, fov) in [(37, 180.0), (90, 270.0), (61, 360.0), (5, 20.0)] {
            let lidar = Lidar::new(LidarConfig { beams, fov_deg: fov, ..Default::default() }).unwrap();
            let mut out = vec![0.0; beams];
            for _ in 0..300 {
                let pose = Pose::new(
                    rng.random_range(0.0..30.0),
                    rng.random_range(0.0..30.0),
                    rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
                );
                lidar.scan(&scene, &[], pose, None, &mut out);
                for (i, a) in lidar.beam_angles().iter().enumerate() {
                    let th = pose.theta + a;
                    let want = scene.cast_ray(pose.position(), Vec2::new(th.cos(), th.sin()), 5.0).unwrap_or(5.0);
                    assert!((out[i] - want).abs() < 1e-4, "fov {fov} beam {i} at {pose:?}: {} vs {want}", out[i]);
                }
            }
        }
    }
}

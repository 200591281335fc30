//! The static obstacles of a world in one bounding-volume hierarchy, for ray
//! casts, lidar fans and distance queries.

use parry2d::bounding_volume::{Aabb, BoundingVolume};
use parry2d::partitioning::{Bvh, BvhBuildStrategy};
use parry2d::query::Ray;

use crate::{PlacedShape, Pose2, Vec2, ceil_i64, floor_i64};

/// A shape's ray cast written out for the two kinds maps are made of
/// (boxes and walls are cuboids, discs are balls): parry2d's own arithmetic
/// operation for operation, so every distance has the same bits as
/// [`PlacedShape::cast_ray`], without the dynamic dispatch and with the
/// ray origin moved into the shape's frame once per fan instead of once per
/// beam. Other shapes (polygons) go through parry2d.
#[derive(Debug, Clone, Copy)]
enum Caster {
    /// Half extents in the shape's frame.
    Cuboid { pose: Pose2, half: Vec2 },
    /// Radius about the frame's origin.
    Ball { pose: Pose2, radius: f32 },
    /// Cast through parry2d.
    Parry,
}

impl Caster {
    fn of(shape: &PlacedShape) -> Caster {
        if let Some(c) = shape.shape.as_cuboid() {
            Caster::Cuboid { pose: shape.pose, half: c.half_extents }
        } else if let Some(b) = shape.shape.as_ball() {
            Caster::Ball { pose: shape.pose, radius: b.radius }
        } else {
            Caster::Parry
        }
    }

    /// `origin` in the shape's frame (`Pose2::inverse_transform_point`).
    #[inline(always)]
    fn local_origin(pose: &Pose2, origin: Vec2) -> Vec2 {
        let p = origin - pose.translation;
        let r = pose.rotation;
        Vec2::new(r.re * p.x + r.im * p.y, -r.im * p.x + r.re * p.y)
    }

    /// `dir` in the shape's frame (`rotation.inverse() * dir`).
    #[inline(always)]
    fn local_dir(pose: &Pose2, dir: Vec2) -> Vec2 {
        let r = pose.rotation;
        Vec2::new(r.re * dir.x - (-r.im) * dir.y, (-r.im) * dir.x + r.re * dir.y)
    }

    /// parry2d's solid `Aabb::cast_local_ray` on `[-half, half]`, written
    /// without branches so that the compiler runs several beams per
    /// instruction ([`Caster::slab_beams`]): the same distances (parry's
    /// early exit after the first axis cannot change the answer, as `tmin`
    /// only rises and `tmax` only falls), a zero direction component
    /// handled by a select so that no NaN from `0 · ∞` reaches a `max`.
    #[inline(always)]
    fn slab(o: Vec2, d: Vec2, half: Vec2, max: f32) -> Option<f32> {
        let axis = |o: f32, d: f32, h: f32| {
            let denom = 1.0 / d;
            let (a, b) = ((-h - o) * denom, (h - o) * denom);
            let (near, far) = if a > b { (b, a) } else { (a, b) };
            if d == 0.0 {
                (if o < -h || o > h { f32::INFINITY } else { f32::NEG_INFINITY }, f32::INFINITY)
            } else {
                (near, far)
            }
        };
        let (nx, fx) = axis(o.x, d.x, half.x);
        let (ny, fy) = axis(o.y, d.y, half.y);
        let tmin = 0.0f32.max(nx).max(ny);
        let tmax = max.min(fx).min(fy);
        if tmin > tmax { None } else { Some(tmin) }
    }

    /// [`Caster::slab`] for a run of beams from one origin `o` (in the
    /// cuboid's frame), lowering `out[b]` where beam `b` hits.
    #[inline(always)]
    fn slab_beams(pose: &Pose2, o: Vec2, half: Vec2, dirs: &[Vec2], out: &mut [f32]) {
        for (dir, out) in dirs.iter().zip(out.iter_mut()) {
            if let Some(t) = Caster::slab(o, Caster::local_dir(pose, *dir), half, *out) {
                *out = out.min(t);
            }
        }
    }

    /// parry2d's solid `Ball::cast_local_ray` (`ray_toi_with_ball`).
    #[inline(always)]
    fn ball(o: Vec2, d: Vec2, radius: f32, max: f32) -> Option<f32> {
        let a = d.dot(d);
        let b = o.dot(d);
        let c = o.length_squared() - radius * radius;
        let t = if a == 0.0 {
            if c > 0.0 {
                return None;
            }
            0.0
        } else if c > 0.0 && b > 0.0 {
            return None;
        } else {
            let delta = b * b - a * c;
            if delta < 0.0 {
                return None;
            }
            let t = (-b - delta.sqrt()) / a;
            if t <= 0.0 { 0.0 } else { t }
        };
        (t <= max).then_some(t)
    }
}

/// Every static obstacle of a world in one bounding-volume hierarchy.
///
/// Built once per world. A single ray visits only the boxes it crosses
/// ([`StaticScene::cast_ray`]); a whole lidar fan goes further
/// ([`StaticScene::cast_fan`]): one BVH query finds the obstacles within
/// range, and each is ray-cast only by the beams that can reach it.
pub struct StaticScene {
    shapes: Vec<PlacedShape>,
    /// How each shape is ray-cast.
    casters: Vec<Caster>,
    /// Bounding circle (centre, radius) of every shape, from its AABB.
    circles: Vec<(Vec2, f32)>,
    /// Every shape's AABB.
    aabbs: Vec<Aabb>,
    bvh: Bvh,
}

/// Up to this many shapes, [`StaticScene::cast_fan`] and
/// [`StaticScene::boxes_clear_of`] test every shape's bounding box in turn
/// instead of walking the BVH, whose traversal costs more than a few
/// dozen box tests (the shipped maps and BARN's worlds have 30–40 shapes).
const LINEAR_SHAPES: usize = 64;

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
        let casters = shapes.iter().map(Caster::of).collect();
        Self { shapes: shapes.to_vec(), casters, circles, aabbs, bvh }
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
        self.bvh.cast_ray(&ray, max, |i, best| self.cast_shape(i as usize, origin, dir, best)).map(|(_, t)| t)
    }

    /// The ray cast of shape `i`: [`PlacedShape::cast_ray`], bit for bit.
    #[inline]
    fn cast_shape(&self, i: usize, origin: Vec2, dir: Vec2, max: f32) -> Option<f32> {
        match &self.casters[i] {
            Caster::Cuboid { pose, half } => {
                Caster::slab(Caster::local_origin(pose, origin), Caster::local_dir(pose, dir), *half, max)
            }
            Caster::Ball { pose, radius } => {
                Caster::ball(Caster::local_origin(pose, origin), Caster::local_dir(pose, dir), *radius, max)
            }
            Caster::Parry => self.shapes[i].cast_ray(&Ray::new(origin, dir), max),
        }
    }

    /// Casts every beam of `fan`, lowering `out[i]` to the distance of the
    /// first static obstacle on beam `i` (callers fill `out` with the range
    /// first). Equal to [`StaticScene::cast_ray`] beam by beam, but each
    /// obstacle is tested only by the beams inside its angular extent.
    pub fn cast_fan(&self, fan: &Fan, dirs: &[Vec2], out: &mut [f32]) {
        debug_assert!(dirs.len() == fan.count && out.len() == fan.count);
        let reach = Aabb::new(fan.origin - Vec2::splat(fan.range), fan.origin + Vec2::splat(fan.range));
        self.each_meeting(&reach, |i| self.cast_fan_shape(i, fan, dirs, out));
    }

    /// [`StaticScene::cast_fan`] for shape `i` alone.
    #[inline(always)]
    fn cast_fan_shape(&self, i: usize, fan: &Fan, dirs: &[Vec2], out: &mut [f32]) {
        let n = fan.count as i64;
        let (c, rho) = self.circles[i];
        let to_c = c - fan.origin;
        let d = to_c.length();
        if d - rho >= fan.range {
            return;
        }
        // The beams that can reach the shape, as up to two inclusive
        // ranges (empty when the start exceeds the end). Any superset
        // of them gives the same distances (a beam that misses the
        // shape lowers nothing), so the angles below may be
        // approximate as long as the interval is widened by more than
        // their error.
        let s = rho / d;
        let beams = if s > WIDE_CIRCLE {
            // The origin is inside the bounding circle, or nearly (its
            // half-width is then above 81°): every beam.
            [(0, n - 1), (1, 0)]
        } else {
            // Beams whose direction lies within the circle's angular
            // half-width. The near edge's offset from beam 0 is wrapped
            // into [0, 2π); the same interval one turn earlier catches a
            // circle that straddles beam 0.
            // Widened by `CULL_MARGIN`, far more than the error of these
            // few operations: a beam tangent to the circle (one grazing
            // a box's corner) is kept, not lost.
            let half = asin_near(s) + CULL_MARGIN;
            let mut a0 = atan2_near(to_c.y, to_c.x) - half - fan.first;
            // Into [0, 2π): a turn added or taken in the usual case
            // (a heading within a few turns of 0), the remainder else
            // (NaN for an infinite heading, as before).
            if a0 < 0.0 {
                a0 += std::f32::consts::TAU;
            }
            if !(0.0..std::f32::consts::TAU).contains(&a0) {
                a0 = a0.rem_euclid(std::f32::consts::TAU);
            }
            let range = |a: f32| (ceil_i64(a / fan.step).max(0), floor_i64((a + 2.0 * half) / fan.step).min(n - 1));
            [range(a0), range(a0 - std::f32::consts::TAU)]
        };
        match &self.casters[i] {
            Caster::Cuboid { pose, half } => {
                let o = Caster::local_origin(pose, fan.origin);
                for &(lo, hi) in &beams {
                    if lo <= hi {
                        let r = lo as usize..=hi as usize;
                        Caster::slab_beams(pose, o, *half, &dirs[r.clone()], &mut out[r]);
                    }
                }
            }
            Caster::Ball { pose, radius } => {
                let o = Caster::local_origin(pose, fan.origin);
                lower(&beams, out, |b, max| Caster::ball(o, Caster::local_dir(pose, dirs[b]), *radius, max));
            }
            Caster::Parry => {
                let shape = &self.shapes[i];
                lower(&beams, out, |b, max| shape.cast_ray(&Ray::new(fan.origin, dirs[b]), max));
            }
        }
    }

    /// Whether no obstacle's bounding box meets the box `lo`–`hi`: then
    /// nothing inside that box touches an obstacle (the robot's step
    /// skips its swept-disc cast there).
    pub fn boxes_clear_of(&self, lo: Vec2, hi: Vec2) -> bool {
        let mut clear = true;
        self.each_meeting(&Aabb::new(lo, hi), |_| clear = false);
        clear
    }

    /// `f(i)` for every shape `i` whose bounding box meets `reach` (in no
    /// set order): each box in turn in a small scene, else through the
    /// BVH.
    #[inline(always)]
    fn each_meeting(&self, reach: &Aabb, mut f: impl FnMut(usize)) {
        if self.shapes.len() <= LINEAR_SHAPES {
            for (i, a) in self.aabbs.iter().enumerate() {
                if a.intersects(reach) {
                    f(i);
                }
            }
        } else {
            for leaf in self.bvh.intersect_aabb(reach) {
                f(leaf as usize);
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

/// How far [`StaticScene::cast_fan`] widens each obstacle's angular
/// interval (rad): a beam tangent to an obstacle's bounding circle may
/// hit it (a corner of a box lies on the circle), and the interval's ends
/// must not lose it to rounding or to the approximate angles
/// ([`atan2_near`], [`asin_near`]; test
/// `a_beam_grazing_a_corner_tangent_to_the_bounding_circle_hits`). At
/// most a beam more per obstacle, now and then.
const CULL_MARGIN: f32 = 1e-3;

/// Above this ratio of a bounding circle's radius to its distance, a fan
/// tests the shape with every beam: the circle spans more than 162°, and
/// [`atan2_near`]'s `asin` loses accuracy as the ratio nears 1.
const WIDE_CIRCLE: f32 = 0.99;

/// The most [`atan2_near`] may differ from `atan2` (rad), rounding
/// included; test `atan2_near_is_within_its_bound`.
const ATAN2_NEAR_ERROR: f32 = 1e-5;

// The margin covers the two approximate angles (atan2 and asin) many
// times over.
const _: () = assert!(CULL_MARGIN > 20.0 * ATAN2_NEAR_ERROR);

/// `atan2(y, x)` within [`ATAN2_NEAR_ERROR`] (for `(y, x) ≠ (0, 0)`):
/// a degree-11 odd polynomial for `atan` on [0, 1] and the octant's
/// symmetries, in plain float arithmetic (the C library's `atan2f` is a
/// call, and most of a fan's culling cost). Only for the culling, where an
/// angle that is off by less than the margin changes no result.
#[inline(always)]
fn atan2_near(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax < ay { (ax, ay) } else { (ay, ax) };
    let z = lo / hi;
    let z2 = z * z;
    let p = ((((-0.011_721_2 * z2 + 0.052_653_32) * z2 - 0.116_432_87) * z2 + 0.193_543_46) * z2 - 0.332_623_47) * z2
        + 0.999_977_26;
    let mut a = p * z;
    if ay > ax {
        a = std::f32::consts::FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = std::f32::consts::PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// `asin(s)` for `s` in [0, [`WIDE_CIRCLE`]], as `atan2(s, √(1 − s²))`
/// by [`atan2_near`]: within twice its error there (test
/// `atan2_near_is_within_its_bound`).
#[inline(always)]
fn asin_near(s: f32) -> f32 {
    atan2_near(s, ((1.0 - s) * (1.0 + s)).sqrt())
}

/// Lowers `out[b]` to `cast(b, out[b])` for every beam `b` of the inclusive
/// ranges `beams`.
#[inline(always)]
fn lower(beams: &[(i64, i64); 2], out: &mut [f32], mut cast: impl FnMut(usize, f32) -> Option<f32>) {
    for &(lo, hi) in beams {
        for b in lo..=hi {
            let b = b as usize;
            if let Some(t) = cast(b, out[b]) {
                out[b] = out[b].min(t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Lidar, LidarConfig, Pose, Shape};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The written-out casts give parry2d's distances bit for bit, for
    /// rays from outside, from inside, grazing, axis-parallel (a zero
    /// direction component) and out of reach.
    #[test]
    fn written_out_casts_have_parrys_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let shapes: Vec<PlacedShape> = [
            Shape::Box { center: [2.0, 1.0], size: [1.5, 0.4], angle_deg: 0.0 },
            Shape::Box { center: [-1.0, 3.0], size: [0.7, 2.2], angle_deg: 33.0 },
            Shape::Box { center: [0.5, -2.0], size: [3.0, 0.1], angle_deg: 90.0 },
            Shape::Disc { center: [1.0, 1.0], radius: 0.6 },
            Shape::Disc { center: [-2.0, -1.0], radius: 1.4 },
            Shape::Wall { from: [-3.0, 0.0], to: [3.0, 2.5], thickness: 0.1 },
        ]
        .iter()
        .map(|s| s.to_placed().unwrap())
        .collect();
        let scene = StaticScene::new(&shapes);
        assert!(scene.casters.iter().all(|c| !matches!(c, Caster::Parry)));
        let (mut hits, mut inside) = (0, 0);
        for k in 0..200_000 {
            let mut origin = Vec2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
            if k % 7 == 0 {
                // Exactly on a face line of the axis-aligned box (x 1.25 |
                // 2.75, y 0.8 | 1.2), where a zero direction component
                // meets `0 · ∞`.
                match rng.random_range(0..4) {
                    0 => origin.x = 1.25,
                    1 => origin.x = 2.75,
                    2 => origin.y = 0.8,
                    _ => origin.y = 1.2,
                }
            }
            let dir = match k % 5 {
                0 | 3 => [Vec2::X, Vec2::Y, -Vec2::X, -Vec2::Y, Vec2::new(0.0, -1.0), Vec2::new(-0.0, 1.0)]
                    [rng.random_range(0..6)],
                _ => {
                    let th: f32 = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
                    Vec2::new(th.cos(), th.sin())
                }
            };
            let max = rng.random_range(0.1..6.0);
            for (i, shape) in shapes.iter().enumerate() {
                let want = shape.cast_ray(&Ray::new(origin, dir), max);
                let got = scene.cast_shape(i, origin, dir, max);
                assert_eq!(
                    got.map(f32::to_bits),
                    want.map(f32::to_bits),
                    "shape {i}, ray {origin:?} {dir:?} max {max}"
                );
                if let Caster::Cuboid { pose, half } = &scene.casters[i] {
                    let mut out = [max];
                    Caster::slab_beams(pose, Caster::local_origin(pose, origin), *half, &[dir], &mut out);
                    assert_eq!(out[0].to_bits(), want.map_or(max, |t| max.min(t)).to_bits(), "beams: shape {i}");
                }
                hits += usize::from(want.is_some_and(|t| t > 0.0));
                inside += usize::from(want == Some(0.0));
            }
        }
        assert!(hits > 50_000 && inside > 5_000, "{hits} hits, {inside} from inside");
    }

    /// A beam from a cell centre at 45° touches the corners of unit boxes
    /// on a grid map (MovingAI at 1 m per cell), and there it is tangent to
    /// the box's bounding circle: the edge of the culling interval. The
    /// interval without `CULL_MARGIN` left that beam out (5.0 instead of
    /// 4.9497), so the fan missed a hit the beam's own cast finds.
    #[test]
    fn a_beam_grazing_a_corner_tangent_to_the_bounding_circle_hits() {
        let boxed = Shape::Box { center: [14.5, 9.5], size: [1.0, 1.0], angle_deg: 0.0 }.to_placed().unwrap();
        let scene = StaticScene::new(std::slice::from_ref(&boxed));
        // The start of a MovingAI task (random-32-32-10, scenario 1, task
        // 14), facing its goal at 45°: beam 18 points straight ahead.
        let pose = Pose::new(11.5, 5.5, std::f32::consts::FRAC_PI_4);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let mut out = vec![0.0; lidar.beam_count()];
        lidar.scan(&scene, &[], pose, None, &mut out);
        let (sin, cos) = pose.theta.sin_cos();
        let want = boxed.cast_ray(&Ray::new(Vec2::new(pose.x, pose.y), Vec2::new(cos, sin)), 5.0);
        assert!(want.is_some_and(|t| (t - 3.5 * std::f32::consts::SQRT_2).abs() < 1e-4), "{want:?}");
        assert_eq!(Some(out[18]), want);
    }

    /// A fan at any heading ends, far-off and non-finite ones included
    /// (where the beams' own angles are beyond f32's precision, the
    /// distances only have to lie in range).
    #[test]
    fn a_fan_at_any_heading_ends() {
        let shapes: Vec<PlacedShape> = (0..20)
            .map(|i| {
                Shape::Box { center: [2.0 + (i % 5) as f32, 1.0 + (i / 5) as f32], size: [0.4, 0.4], angle_deg: 0.0 }
                    .to_placed()
                    .unwrap()
            })
            .collect();
        let scene = StaticScene::new(&shapes);
        let lidar = Lidar::new(LidarConfig::default()).unwrap();
        let mut out = vec![0.0; lidar.beam_count()];
        for theta in [1e6, -1e6, 1e30, -1e30, f32::MAX, f32::MIN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            lidar.scan(&scene, &[], Pose::new(0.5, 0.5, theta), None, &mut out);
            assert!(out.iter().all(|&d| d.is_nan() || (0.0..=5.0).contains(&d)), "{theta}: {out:?}");
        }
    }

    /// The culling's `atan2` stays within its stated error of the f64
    /// `atan2` in every direction (the axes and diagonals included, at
    /// any scale), and so does the `asin` built on it up to
    /// `WIDE_CIRCLE`; the margin covers both with room to spare.
    #[test]
    fn atan2_near_is_within_its_bound() {
        let mut worst = 0.0f64;
        for scale in [1e-3f32, 0.37, 1.0, 5.0, 91.0] {
            for k in 0..=400_000 {
                let th = -std::f64::consts::PI + k as f64 * (std::f64::consts::TAU / 400_000.0);
                let (y, x) = ((scale as f64 * th.sin()) as f32, (scale as f64 * th.cos()) as f32);
                if x == 0.0 && y == 0.0 {
                    continue;
                }
                let e = (f64::from(atan2_near(y, x)) - f64::from(y).atan2(f64::from(x))).abs();
                let e = e.min((e - std::f64::consts::TAU).abs()); // ±π are one direction
                worst = worst.max(e);
            }
        }
        for (y, x) in [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 1.0), (-1.0, -1.0), (2.0, -2.0)] {
            let e = (f64::from(atan2_near(y, x)) - f64::from(y).atan2(f64::from(x))).abs();
            worst = worst.max(e.min((e - std::f64::consts::TAU).abs()));
        }
        assert!(worst <= f64::from(ATAN2_NEAR_ERROR), "atan2: worst error {worst:e}");
        let mut worst_asin = 0.0f64;
        for k in 0..=1_000_000 {
            let s = k as f32 * (WIDE_CIRCLE / 1_000_000.0);
            let got = asin_near(s);
            worst_asin = worst_asin.max((f64::from(got) - f64::from(s).asin()).abs());
        }
        assert!(worst_asin <= 2.0 * f64::from(ATAN2_NEAR_ERROR), "asin: worst error {worst_asin:e}");
        assert!(2.0 * (worst + worst_asin) < f64::from(CULL_MARGIN) / 10.0, "the margin covers both");
    }

    /// The fan cast must equal casting every beam on its own through the
    /// BVH, for any heading (fans straddling ±π included) and view.
    #[test]
    fn fan_cast_equals_beam_by_beam_casts() {
        // Below and above `LINEAR_SHAPES`: every box tested, or the BVH's.
        for count in [60, 150] {
            fan_cast_equals_beam_by_beam_casts_with(count);
        }
    }

    fn fan_cast_equals_beam_by_beam_casts_with(count: usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut shapes = Vec::new();
        for _ in 0..count {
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
        // The step's shortcut: no bounding box meets the box, tested one by one.
        let mut clear = 0;
        for _ in 0..300 {
            let lo = Vec2::new(rng.random_range(0.0..30.0), rng.random_range(0.0..30.0));
            let hi = lo + Vec2::new(rng.random_range(0.0..2.0), rng.random_range(0.0..2.0));
            let want = !shapes.iter().any(|s| s.aabb().intersects(&Aabb::new(lo, hi)));
            assert_eq!(scene.boxes_clear_of(lo, hi), want, "{lo}–{hi}");
            clear += usize::from(want);
        }
        assert!(clear > 20 && clear < 280, "{clear} of 300 clear");
        for (beams, fov) in [(37, 180.0), (90, 270.0), (61, 360.0), (5, 20.0)] {
            let lidar = Lidar::new(LidarConfig { beams, fov_deg: fov, ..Default::default() }).unwrap();
            let mut out = vec![0.0; beams];
            for _ in 0..300 {
                let pose = Pose::new(
                    rng.random_range(0.0..30.0),
                    rng.random_range(0.0..30.0),
                    rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
                );
                let mut pose = pose;
                if rng.random_bool(0.1) {
                    // Headings turns away from (−π, π].
                    pose.theta += [-40.0, -13.0, 13.0, 40.0][rng.random_range(0..4)];
                }
                lidar.scan(&scene, &[], pose, None, &mut out);
                // The fan itself, bit for bit against parry2d's casts of
                // every shape on its own.
                let step = fov.to_radians() / (beams - 1).max(1) as f32;
                let fan = Fan {
                    origin: pose.position(),
                    first: pose.theta - fov.to_radians() / 2.0,
                    step,
                    count: beams,
                    range: 5.0,
                };
                let dirs: Vec<Vec2> = (0..beams)
                    .map(|b| {
                        let th = fan.first + b as f32 * step;
                        Vec2::new(th.cos(), th.sin())
                    })
                    .collect();
                let mut fanned = vec![5.0; beams];
                scene.cast_fan(&fan, &dirs, &mut fanned);
                for (b, dir) in dirs.iter().enumerate() {
                    let ray = Ray::new(fan.origin, *dir);
                    let want = shapes.iter().filter_map(|s| s.cast_ray(&ray, 5.0)).fold(5.0, f32::min);
                    assert_eq!(fanned[b].to_bits(), want.to_bits(), "fan beam {b} at {pose:?}");
                }
                for (i, a) in lidar.beam_angles().iter().enumerate() {
                    let th = pose.theta + a;
                    let want = scene.cast_ray(pose.position(), Vec2::new(th.cos(), th.sin()), 5.0).unwrap_or(5.0);
                    assert!((out[i] - want).abs() < 1e-4, "fov {fov} beam {i} at {pose:?}: {} vs {want}", out[i]);
                }
            }
        }
    }
}

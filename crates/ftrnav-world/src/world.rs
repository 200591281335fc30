//! The world: static scene, movers, swept collisions of the robot (rapier2d).

use ftrnav_geom::parry2d::query::{ShapeCastOptions, cast_shapes};
use ftrnav_geom::parry2d::shape::Ball;
use ftrnav_geom::{Lidar, PlacedShape, Pose, Pose2, StaticScene, Vec2};
use ftrnav_map::{Map, Mover, RobotProfile};
use rand::RngCore;
use rapier2d::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderSet, CollisionPipeline, IslandManager, NarrowPhase, QueryFilter,
    RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
};

use crate::EngineError;

/// What happened to the robot during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    /// Pose at the end of the step (at the contact point on a collision).
    pub pose: Pose,
    /// Distance travelled (m).
    pub travelled: f32,
    /// The robot's disc touched an obstacle during the step.
    pub collided: bool,
    /// The robot's centre passed within the goal radius during the step.
    pub reached: bool,
}

/// How far beyond the robot's disc [`World::static_toi`] looks for
/// obstacles' bounding boxes before it skips the swept cast (m): far more
/// than the cast's own tolerance.
const STATIC_TOI_MARGIN: f32 = 0.01;

/// rapier's collision pipeline holds only scratch buffers and is not
/// `Clone`; a cloned world starts with fresh ones.
#[derive(Default)]
struct Pipeline(CollisionPipeline);

impl Clone for Pipeline {
    fn clone(&self) -> Self {
        Pipeline::default()
    }
}

/// A mover's rapier body; its description is the same index of
/// [`World::mover_defs`].
struct MoverBody {
    /// The mover's shape in its own frame (relative to its reference point).
    local: PlacedShape,
    body: RigidBodyHandle,
}

/// A map brought to life: the static scene, the moving obstacles as
/// kinematic `rapier2d` bodies, the lidar, and the clock.
///
/// Cloning a world is cheap next to building one (shapes are shared), so
/// parallel episode runners clone a template per episode.
#[derive(Clone)]
pub struct World {
    profile: RobotProfile,
    lidar: Lidar,
    scene: std::sync::Arc<StaticScene>,
    /// The scene without the map's unmapped obstacles: what a planner
    /// given the map knows (the same `Arc` as `scene` when there are none).
    known: std::sync::Arc<StaticScene>,
    movers: std::sync::Arc<Vec<MoverBody>>,
    /// The movers as the map describes them (privileged; for
    /// [`crate::EpisodeSetup::movers`]).
    mover_defs: std::sync::Arc<[Mover]>,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    islands: IslandManager,
    pipeline: Pipeline,
    /// Current placement of every mover (for the lidar).
    mover_shapes: Vec<PlacedShape>,
    time: u32,
    /// The collision world has been brought up to date at least once.
    time_set: bool,
    map_name: String,
    /// The map's rectangle `(min, max)`.
    bounds: ([f32; 2], [f32; 2]),
}

impl World {
    /// Builds the world of `map` with the map's robot profile.
    pub fn new(map: &Map) -> Result<World, EngineError> {
        World::with_profile(map, map.robot_profile())
    }

    /// Builds the world of `map` with an explicit robot profile.
    pub fn with_profile(map: &Map, profile: RobotProfile) -> Result<World, EngineError> {
        if let Err((field, message)) = profile.check() {
            return Err(ftrnav_map::MapError::Invalid {
                path: map.source.clone(),
                field: format!("robot.{field}"),
                message,
            }
            .into());
        }
        let lidar = Lidar::new(profile.lidar.clone()).map_err(|e| ftrnav_map::MapError::Invalid {
            path: map.source.clone(),
            field: "robot.lidar".into(),
            message: e.to_string(),
        })?;
        let statics = map.placed_obstacles()?;
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        for s in &statics {
            colliders.insert(ColliderBuilder::new(s.shape.clone()).position(s.pose));
        }
        let mut movers = Vec::with_capacity(map.movers.len());
        for (i, m) in map.movers.iter().enumerate() {
            let local = m.shape.to_placed().map_err(|e| ftrnav_map::MapError::Invalid {
                path: map.source.clone(),
                field: format!("mover[{i}].shape"),
                message: e.to_string(),
            })?;
            let body = bodies.insert(RigidBodyBuilder::kinematic_position_based().translation(m.position_at(0.0)));
            colliders.insert_with_parent(
                ColliderBuilder::new(local.shape.clone()).position(local.pose),
                body,
                &mut bodies,
            );
            movers.push(MoverBody { local, body });
        }
        let scene = std::sync::Arc::new(StaticScene::new(&statics));
        let known = if map.unmapped.is_empty() { scene.clone() } else { std::sync::Arc::new(map.known_scene()?) };
        let mut world = World {
            profile,
            lidar,
            scene,
            known,
            movers: std::sync::Arc::new(movers),
            mover_defs: map.movers.clone().into(),
            bodies,
            colliders,
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            islands: IslandManager::new(),
            pipeline: Pipeline::default(),
            mover_shapes: Vec::new(),
            time: 0,
            time_set: false,
            map_name: map.name.clone(),
            bounds: (map.bounds.min, map.bounds.max),
        };
        world.set_time(0);
        Ok(world)
    }

    /// The static scene, shared (cheap to clone).
    pub fn shared_scene(&self) -> std::sync::Arc<StaticScene> {
        self.scene.clone()
    }

    /// The static scene a planner given the map knows: without the map's
    /// unmapped obstacles ([`ftrnav_map::Map::unmapped`]). Shared.
    pub fn known_scene(&self) -> std::sync::Arc<StaticScene> {
        self.known.clone()
    }

    /// The movers as the map describes them (their shapes and tracks):
    /// privileged, for oracles only. Shared.
    pub fn mover_defs(&self) -> std::sync::Arc<[Mover]> {
        self.mover_defs.clone()
    }

    /// The map's name.
    pub fn map_name(&self) -> &str {
        &self.map_name
    }

    /// The robot profile in force.
    pub fn profile(&self) -> &RobotProfile {
        &self.profile
    }

    /// The scanner.
    pub fn lidar(&self) -> &Lidar {
        &self.lidar
    }

    /// The static scene.
    pub fn scene(&self) -> &StaticScene {
        &self.scene
    }

    /// The current step (movers are where they are at this time).
    pub fn time(&self) -> u32 {
        self.time
    }

    /// Movers' current placements, in map order.
    pub fn mover_shapes(&self) -> &[PlacedShape] {
        &self.mover_shapes
    }

    /// Puts every mover where it is at step `t` and refreshes the collision
    /// world's acceleration structures.
    pub fn set_time(&mut self, t: u32) {
        self.time = t;
        if self.movers.is_empty() && self.time_set {
            // Nothing moves: the acceleration structures built at t = 0 stay valid.
            return;
        }
        self.time_set = true;
        for (m, def) in self.movers.iter().zip(self.mover_defs.iter()) {
            if let Some(b) = self.bodies.get_mut(m.body) {
                b.set_translation(def.position_at(t as f32), false);
            }
        }
        self.pipeline.0.step(
            0.0,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
        self.mover_shapes.clear();
        for m in self.movers.iter() {
            let at = self.bodies.get(m.body).map(|b| *b.position()).unwrap_or_default();
            self.mover_shapes.push(m.local.moved(&at));
        }
    }

    /// One lidar scan from `pose` at the current time.
    pub fn scan(&self, pose: Pose, noise: Option<&mut dyn RngCore>, out: &mut [f32]) {
        self.lidar.scan(&self.scene, &self.mover_shapes, pose, noise, out);
    }

    /// Why the robot's disc cannot stand at `p` now, if it cannot.
    pub fn blocked(&self, p: Vec2) -> Option<String> {
        if let Some(reason) = self.outside(p) {
            return Some(reason);
        }
        let r = self.profile.radius;
        let d = self.scene.distance_to_point(p);
        if d < r {
            return Some(if d <= 0.0 {
                "inside an obstacle".into()
            } else {
                format!("{d:.3} m from an obstacle, closer than the robot radius {r} m")
            });
        }
        for (i, m) in self.mover_shapes.iter().enumerate() {
            if m.shape.distance_to_point(&m.pose, p, true) < r {
                return Some(format!("overlaps moving obstacle {i}"));
            }
        }
        None
    }

    /// Why `p` is not inside the map's rectangle, or `None` when it is.
    /// Nothing outside it can be reached, and a planner's grid spans the
    /// map and the task, so a far-away point would make it unboundedly big.
    pub fn outside(&self, p: Vec2) -> Option<String> {
        let ([x0, y0], [x1, y1]) = self.bounds;
        (!(x0..=x1).contains(&p.x) || !(y0..=y1).contains(&p.y))
            .then(|| format!("outside the map (x {x0}..{x1}, y {y0}..{y1} m)"))
    }

    /// Moves the robot from `pose` by `v` along its heading and turns it by
    /// `omega` (eq. (1), T = 1), advancing the movers from `t` to `t + 1`.
    ///
    /// The robot's disc is swept over the whole straight segment against
    /// the static obstacles (a `rapier2d` shape cast) and against every
    /// mover's own straight motion (a `parry2d` cast with both velocities,
    /// split where a mover turns), so nothing can be tunnelled through. On
    /// contact the robot stops at the contact point.
    pub fn step(&mut self, pose: Pose, v: f32, omega: f32, goal: Vec2) -> StepResult {
        let start = pose.position();
        let motion = pose.heading() * v;
        let ball = Ball::new(self.profile.radius);
        let mut toi = self.static_toi(start, motion, &ball);
        for (m, def) in self.movers.iter().zip(self.mover_defs.iter()) {
            if let Some(t) = self.mover_toi(m, def, start, motion, &ball, toi) {
                toi = t;
            }
        }
        let collided = toi < 1.0;
        let frac = toi.clamp(0.0, 1.0);
        let end = start + motion * frac;
        // Success when the segment actually travelled passes within the
        // goal radius: a 0.6 m step can otherwise jump over a 0.5 m circle.
        let reached = segment_point_distance(start, end, goal) <= self.profile.goal_radius;
        let mut new_pose = crate::integrate(pose, v * frac, omega);
        new_pose.x = end.x;
        new_pose.y = end.y;
        self.set_time(self.time + 1);
        StepResult { pose: new_pose, travelled: v * frac, collided, reached }
    }

    /// Fraction of `motion` until the disc at `start` touches a static
    /// obstacle, or 1.0 when it does not within the step (≤ 1.0 always).
    fn static_toi(&self, start: Vec2, motion: Vec2, ball: &Ball) -> f32 {
        // A disc whose whole step stays clear of every obstacle's bounding
        // box cannot touch one, and the swept cast (a best-first search of
        // the collision world's BVH) would find nothing: most steps skip
        // it (`static_toi_is_the_swept_cast`).
        if self.step_clear_of_boxes(start, motion, ball) {
            return 1.0;
        }
        self.swept_cast(start, motion, ball)
    }

    /// Whether the box of the disc's whole step, widened by
    /// [`STATIC_TOI_MARGIN`], meets no obstacle's bounding box.
    fn step_clear_of_boxes(&self, start: Vec2, motion: Vec2, ball: &Ball) -> bool {
        let end = start + motion;
        let reach = Vec2::splat(ball.radius + STATIC_TOI_MARGIN);
        self.scene.boxes_clear_of(start.min(end) - reach, start.max(end) + reach)
    }

    /// [`World::static_toi`] by the collision world alone.
    fn swept_cast(&self, start: Vec2, motion: Vec2, ball: &Ball) -> f32 {
        let qp = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::only_fixed(),
        );
        let opts = ShapeCastOptions { max_time_of_impact: 1.0, stop_at_penetration: true, ..Default::default() };
        qp.cast_shape(&Pose2::from_translation(start), motion, ball, opts).map_or(1.0, |(_, hit)| hit.time_of_impact)
    }

    /// Same against one mover, whose own motion over `[t, t + 1]` is split
    /// at its waypoints into straight pieces.
    fn mover_toi(
        &self,
        m: &MoverBody,
        def: &Mover,
        start: Vec2,
        motion: Vec2,
        ball: &Ball,
        before: f32,
    ) -> Option<f32> {
        let t0 = self.time as f32;
        let mut cuts = vec![t0];
        cuts.extend(def.breakpoints(t0, t0 + 1.0));
        cuts.push(t0 + 1.0);
        for w in cuts.windows(2) {
            let (a, b) = (w[0] - t0, w[1] - t0);
            if a >= before {
                return None;
            }
            let (pa, pb) = (def.position_at(w[0]), def.position_at(w[1]));
            let span = b - a;
            if span <= 0.0 {
                continue;
            }
            let mover_pose = Pose2::from_translation(pa) * m.local.pose;
            let mover_vel = (pb - pa) / span;
            let robot_pose = Pose2::from_translation(start + motion * a);
            let opts = ShapeCastOptions {
                max_time_of_impact: (before - a).min(span),
                stop_at_penetration: true,
                ..Default::default()
            };
            if let Ok(Some(hit)) =
                cast_shapes(&robot_pose, motion, ball, &mover_pose, mover_vel, m.local.shape.as_ref(), opts)
            {
                return Some(a + hit.time_of_impact);
            }
        }
        None
    }
}

fn segment_point_distance(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a + ab * t - p).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_map::{MoveMode, Shape};

    fn map_with(obstacles: Vec<Shape>) -> Map {
        let mut m = Map::new("t", [0.0, 0.0], [20.0, 20.0]);
        m.obstacles = obstacles;
        m
    }

    /// The bounding-box shortcut gives the swept cast's time of impact to
    /// the bit, for steps everywhere on maps of walls, boxes, discs and
    /// rotated shapes, at and beyond contact: both branches taken.
    #[test]
    fn static_toi_is_the_swept_cast() {
        let mut state = 11u64;
        let mut rand = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        let ball = Ball::new(0.25);
        let (mut skipped, mut cast, mut hits) = (0, 0, 0);
        let shipped =
            ["home", "fig19f-complex", "fig15a-discrete-dense"].map(|m| ftrnav_map::load_named(m, None).unwrap());
        let generated = [ftrnav_map::WorldKind::Clutter, ftrnav_map::WorldKind::Cave, ftrnav_map::WorldKind::Rooms]
            .map(|kind| ftrnav_map::generate(kind, 3, 0, ftrnav_map::Split::Train));
        for map in shipped.into_iter().chain(generated) {
            let (name, w) = (&map.name, World::new(&map).unwrap());
            let (lo, hi) = (map.bounds.min, map.bounds.max);
            for _ in 0..4000 {
                let start = Vec2::new(lo[0] + rand() * (hi[0] - lo[0]), lo[1] + rand() * (hi[1] - lo[1]));
                let a = rand() * std::f32::consts::TAU;
                let motion = Vec2::new(a.cos(), a.sin()) * (rand() * 0.9);
                let want = w.swept_cast(start, motion, &ball);
                assert_eq!(w.static_toi(start, motion, &ball).to_bits(), want.to_bits(), "{name}: {start} + {motion}");
                if w.step_clear_of_boxes(start, motion, &ball) {
                    skipped += 1;
                } else {
                    cast += 1;
                }
                hits += usize::from(want < 1.0);
            }
        }
        assert!(skipped > 4000 && cast > 4000 && hits > 2000, "{skipped} skipped, {cast} cast, {hits} hits");
    }

    #[test]
    fn thin_wall_is_never_tunnelled() {
        // A 0.1 m wall at x = 5; the robot jumps 0.6 m per step across it
        // from every offset: a check at step ends alone would miss some.
        let map = map_with(vec![Shape::Wall { from: [5.0, 0.0], to: [5.0, 20.0], thickness: 0.1 }]);
        let mut w = World::new(&map).unwrap();
        for k in 0..60 {
            let x0 = 3.5 + k as f32 * 0.01;
            let mut pose = Pose::new(x0, 10.0, 0.0);
            let mut hit = false;
            for _ in 0..10 {
                let r = w.step(pose, 0.6, 0.0, Vec2::new(19.0, 10.0));
                pose = r.pose;
                if r.collided {
                    hit = true;
                    break;
                }
            }
            assert!(hit, "start x = {x0}: passed through the wall");
            // Stopped at contact: the disc's edge on the wall's face.
            assert!((pose.x - (4.95 - 0.25)).abs() < 1e-3, "{}", pose.x);
        }
    }

    #[test]
    fn bounds_are_solid() {
        let map = map_with(vec![]);
        let mut w = World::new(&map).unwrap();
        let r = w.step(Pose::new(19.5, 10.0, 0.0), 0.6, 0.0, Vec2::new(1.0, 1.0));
        assert!(r.collided);
        assert!((r.pose.x - 19.75).abs() < 1e-3);
    }

    #[test]
    fn goal_is_reached_when_the_step_passes_through_its_radius() {
        let map = map_with(vec![]);
        let mut w = World::new(&map).unwrap();
        // End point 0.55 m past the goal, but the segment crosses it.
        let r = w.step(Pose::new(9.85, 10.0, 0.0), 0.6, 0.0, Vec2::new(10.0, 10.0));
        assert!(r.reached);
        let r = w.step(Pose::new(9.0, 10.6, 0.0), 0.6, 0.0, Vec2::new(10.0, 10.0));
        assert!(!r.reached, "0.6 m off the line is outside the 0.5 m radius");
    }

    #[test]
    fn moving_obstacle_position_at_step_k_and_swept_hits() {
        let mut map = map_with(vec![]);
        map.movers.push(ftrnav_map::Mover {
            name: "m".into(),
            shape: Shape::Box { center: [0.0, 0.0], size: [1.0, 1.0], angle_deg: 0.0 },
            waypoints: vec![[10.0, 2.0], [10.0, 18.0]],
            speed: 0.5,
            mode: MoveMode::PingPong,
            phase: 0.0,
        });
        let mut w = World::new(&map).unwrap();
        w.set_time(6);
        let at = w.mover_shapes()[0].pose.translation;
        assert!((at - Vec2::new(10.0, 5.0)).length() < 1e-5, "{at:?}");
        // Body and collider agree with the mover's law after stepping.
        w.set_time(40); // 20 m along a 16 m leg: 4 m back down → y = 14.
        assert!((w.mover_shapes()[0].pose.translation - Vec2::new(10.0, 14.0)).length() < 1e-5);
        // The lidar sees it where it is now.
        let mut scan = vec![0.0; w.lidar().beam_count()];
        w.scan(Pose::new(7.0, 14.0, 0.0), None, &mut scan);
        assert!((scan[18] - 2.5).abs() < 1e-4, "{}", scan[18]);
        // A stationary robot in the mover's way is hit; one just clear of
        // the box's reach this step is not.
        w.set_time(6);
        let r = w.step(Pose::new(10.0, 5.9, 0.0), 0.0, 0.0, Vec2::new(1.0, 1.0));
        assert!(r.collided, "the box top reaches y = 6.0 at step 7; the disc bottom is at 5.65");
        w.set_time(6);
        let r = w.step(Pose::new(10.0, 6.4, 0.0), 0.0, 0.0, Vec2::new(1.0, 1.0));
        assert!(!r.collided);
    }

    #[test]
    fn crossing_paths_with_a_fast_mover_collide_mid_step() {
        // The mover crosses the robot's line within one step; neither end
        // pose overlaps, only the sweep sees the contact.
        let mut map = map_with(vec![]);
        map.movers.push(ftrnav_map::Mover {
            name: "fast".into(),
            shape: Shape::Disc { center: [0.0, 0.0], radius: 0.2 },
            waypoints: vec![[10.0, 8.0], [10.0, 12.0]],
            speed: 2.0,
            mode: MoveMode::PingPong,
            phase: 1.0, // at (10, 9) at t = 0, (10, 11) at t = 1
        });
        let mut w = World::new(&map).unwrap();
        // Robot moves from (9.7, 10) to (10.3, 10): at t = 0.5 both are at the centre.
        let r = w.step(Pose::new(9.7, 10.0, 0.0), 0.6, 0.0, Vec2::new(19.0, 10.0));
        assert!(r.collided);
        assert!(r.travelled < 0.6);
    }

    #[test]
    fn unmapped_obstacles_are_real_but_not_in_the_known_scene() {
        let mut map = map_with(vec![Shape::Box { center: [15.0, 10.0], size: [1.0, 1.0], angle_deg: 0.0 }]);
        map.unmapped.push(Shape::Box { center: [8.0, 10.0], size: [1.0, 1.0], angle_deg: 0.0 });
        let mut w = World::new(&map).unwrap();
        // The lidar sees it and the robot collides with it...
        let mut scan = vec![0.0; w.lidar().beam_count()];
        w.scan(Pose::new(5.0, 10.0, 0.0), None, &mut scan);
        let ahead = scan[scan.len() / 2];
        assert!((ahead - 2.5).abs() < 1e-3, "{ahead}");
        assert!(w.step(Pose::new(7.0, 10.0, 0.0), 0.6, 0.0, Vec2::new(19.0, 10.0)).collided);
        // ... but a planner's scene has only the mapped box.
        let known = w.known_scene();
        assert!(known.distance_to_point(Vec2::new(8.0, 10.0)) > 6.0);
        assert!(known.distance_to_point(Vec2::new(15.0, 10.0)) <= 0.0);
        assert!(w.scene().distance_to_point(Vec2::new(8.0, 10.0)) <= 0.0);
        // Without unmapped obstacles both are one scene.
        let plain = World::new(&map_with(vec![])).unwrap();
        assert!(std::sync::Arc::ptr_eq(&plain.known_scene(), &plain.shared_scene()));
    }

    #[test]
    fn a_task_budget_replaces_the_profile_budget() {
        let map = map_with(vec![]);
        let mut w = World::new(&map).unwrap();
        let mut task = ftrnav_map::StartGoal::facing_goal([2.0, 2.0], [18.0, 18.0]);
        struct Stand;
        impl crate::Controller for Stand {
            fn name(&self) -> &str {
                "stand"
            }
            fn reset(&mut self, _: &crate::EpisodeSetup<'_>) {}
            fn decide(&mut self, _: &crate::Observation<'_>) -> Result<crate::Action, crate::ControllerError> {
                Ok(crate::Action { v: 0.0, omega: 0.0 })
            }
        }
        let mut c = Stand;
        assert_eq!(crate::run_episode(&mut w, &task, &mut c, 0).unwrap().steps.len(), 150);
        task.max_steps = Some(400);
        let rec = crate::run_episode(&mut w, &task, &mut c, 0).unwrap();
        assert_eq!((rec.steps.len(), rec.outcome), (400, crate::Outcome::Timeout));
    }
}

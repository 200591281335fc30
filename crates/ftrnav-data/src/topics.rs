//! An episode as Foxglove messages: the one place that turns a map, a task
//! and the steps of an episode into the SDK's typed messages, for both the
//! recorder ([`LogWriter`](crate::LogWriter), an MCAP sink) and the live
//! view ([`LiveView`](crate::live::LiveView), a WebSocket sink).
//!
//! The messages are the `foxglove` crate's own types
//! ([`foxglove::messages`]), written in the SDK's default encoding
//! (protobuf, with the schema as a `FileDescriptorSet`). `/features` is
//! ftrnav's own `ftrnav.StepFeatures` (JSON, with its JSON Schema
//! [`STEP_FEATURES_SCHEMA`]), so that Foxglove's plot panel reads it by
//! field name. The topics and when they are written are listed in
//! [`crate::log`].
//!
//! Numbers: Foxglove's fields are doubles and ftrnav's values `f32`; an
//! `f32` widens to `f64` exactly, so everything reads back bit for bit.

use std::sync::Arc;

use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, KeyValuePair, LaserScan, Point3, Pose,
    PoseInFrame, PosesInFrame, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, Timestamp,
    TriangleListPrimitive, Vector3, scene_entity_deletion,
};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};
use ftrnav_map::{Map, Mover, RobotProfile, Shape};
use ftrnav_world::{Pose as RobotPose, StepRecord};

use crate::DataError;
use crate::log::{NamedFeatures, STEP_FEATURES, STEP_FEATURES_SCHEMA, StepAction, StepFeatures};

/// The fixed frame.
pub const WORLD: &str = "world";
/// The robot's frame (`/tf` moves it in [`WORLD`]).
pub const ROBOT: &str = "robot";
/// Drawn height of obstacles (m; for the picture only).
pub const OBSTACLE_HEIGHT: f32 = 0.5;
/// Drawn height of the robot (m).
pub const ROBOT_HEIGHT: f32 = 0.3;
const OBSTACLE_COLOR: [f64; 4] = [0.55, 0.55, 0.6, 1.0];
const BOUNDS_COLOR: [f64; 4] = [0.3, 0.3, 0.3, 1.0];
const MOVER_COLOR: [f64; 4] = [1.0, 0.55, 0.1, 1.0];
const ROBOT_COLOR: [f64; 4] = [0.2, 0.45, 0.9, 1.0];

/// The six episode topics on one Foxglove [`Context`].
pub struct EpisodeTopics {
    tf: Channel<FrameTransform>,
    scan: Channel<LaserScan>,
    features: Arc<RawChannel>,
    scene: Channel<SceneUpdate>,
    goal: Channel<PoseInFrame>,
    path: Channel<PosesInFrame>,
}

/// What an episode is drawn on: the map (obstacles, bounds, movers) and
/// the robot profile (lidar field of view, robot radius).
#[derive(Clone, Copy)]
pub struct Stage<'a> {
    /// The map.
    pub map: &'a Map,
    /// The robot profile in force.
    pub profile: &'a RobotProfile,
    /// The episode's index (the `episode` of `/features` and of every
    /// entity's metadata).
    pub episode: u32,
}

fn sdk_error(e: foxglove::FoxgloveError) -> DataError {
    DataError::Write(format!("Foxglove SDK: {e}"))
}

impl EpisodeTopics {
    /// The topics, advertised on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> Result<Self, DataError> {
        let features = json_channel(ctx, "/features", STEP_FEATURES, STEP_FEATURES_SCHEMA).map_err(sdk_error)?;
        Ok(EpisodeTopics {
            tf: ctx.channel_builder("/tf").build(),
            scan: ctx.channel_builder("/scan").build(),
            features,
            scene: ctx.channel_builder("/scene").build(),
            goal: ctx.channel_builder("/goal").build(),
            path: ctx.channel_builder("/path").build(),
        })
    }

    /// The start of an episode at log time `ns`: `/scene` (delete
    /// everything, then the static obstacles, the bounds, the robot body
    /// and the movers at step 0) and `/goal`.
    pub fn start(&self, ns: u64, stage: Stage<'_>, goal: [f32; 2]) {
        self.scene(ns, stage);
        let g = PoseInFrame {
            timestamp: Some(timestamp(ns)),
            frame_id: WORLD.into(),
            pose: Some(planar(goal[0], goal[1], 0.0, 0.0)),
        };
        self.goal.log_with_time(&g, ns);
    }

    /// `/scene` alone: delete everything, then the static obstacles, the
    /// bounds, the robot body and the movers at step 0.
    pub fn scene(&self, ns: u64, stage: Stage<'_>) {
        let ts = timestamp(ns);
        let e = stage.episode;
        let mut entities = Vec::new();
        for (i, s) in stage.map.obstacles.iter().enumerate() {
            entities.push(shape_entity(ts, &format!("obstacle/{i}"), s, OBSTACLE_COLOR, e));
        }
        for (i, s) in stage.map.bounds.walls().iter().enumerate() {
            entities.push(shape_entity(ts, &format!("bounds/{i}"), s, BOUNDS_COLOR, e));
        }
        entities.push(robot_entity(ts, stage.profile.radius, e));
        entities.extend(mover_entities(&stage.map.movers, ts, 0.0, e));
        let deletions = vec![SceneEntityDeletion {
            timestamp: Some(ts),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }];
        self.scene.log_with_time(&SceneUpdate { deletions, entities }, ns);
    }

    /// Step `k` of the episode at log time `ns`: `/tf`, `/scan`,
    /// `/features`, and the movers where the map has any (after step 0,
    /// whose movers [`EpisodeTopics::start`] drew).
    pub fn step(&self, ns: u64, stage: Stage<'_>, k: usize, s: &StepRecord) -> Result<(), DataError> {
        let ts = timestamp(ns);
        self.tf.log_with_time(&transform(ts, s.pose), ns);
        let half = stage.profile.lidar.fov_deg.to_radians() / 2.0;
        let scan = LaserScan {
            timestamp: Some(ts),
            frame_id: ROBOT.into(),
            pose: Some(planar(0.0, 0.0, 0.0, 0.0)),
            start_angle: f64::from(-half),
            end_angle: f64::from(half),
            ranges: s.scan.iter().map(|&r| f64::from(r)).collect(),
            intensities: Vec::new(),
        };
        self.scan.log_with_time(&scan, ns);
        let f = StepFeatures {
            episode: stage.episode,
            step: s.step,
            pose: s.pose,
            features: NamedFeatures::from_array(s.features.to_array()),
            action: StepAction { v: s.action.v, omega: s.action.omega },
            decision_ns: s.decision_ns,
        };
        let json = serde_json::to_vec(&f).map_err(|e| DataError::Write(format!("encoding /features: {e}")))?;
        self.features.log_with_meta(&json, PartialMetadata::with_log_time(ns));
        if k > 0 {
            self.movers(ns, stage, k as f32);
        }
        Ok(())
    }

    /// The movers where they are at step `t` (nothing on a map without).
    pub fn movers(&self, ns: u64, stage: Stage<'_>, t: f32) {
        if !stage.map.movers.is_empty() {
            let entities = mover_entities(&stage.map.movers, timestamp(ns), t, stage.episode);
            self.scene.log_with_time(&SceneUpdate { deletions: Vec::new(), entities }, ns);
        }
    }

    /// The end of an episode at log time `ns`, after one step at each of
    /// `poses`: the final pose on `/tf`, the movers then (where there were
    /// steps), and the whole path (`poses`, then the final pose).
    pub fn end(
        &self,
        ns: u64,
        stage: Stage<'_>,
        poses: impl ExactSizeIterator<Item = RobotPose>,
        final_pose: RobotPose,
    ) {
        self.tf.log_with_time(&transform(timestamp(ns), final_pose), ns);
        if poses.len() > 0 {
            self.movers(ns, stage, poses.len() as f32);
        }
        self.path(ns, poses.chain(std::iter::once(final_pose)));
    }

    /// The path `poses` on `/path`, in frame `world`.
    pub fn path(&self, ns: u64, poses: impl IntoIterator<Item = RobotPose>) {
        let poses = poses.into_iter().map(|p| planar(p.x, p.y, 0.0, p.theta)).collect();
        let msg = PosesInFrame { timestamp: Some(timestamp(ns)), frame_id: WORLD.into(), poses };
        self.path.log_with_time(&msg, ns);
    }
}

/// A JSON channel with its JSON Schema, on `ctx`: how ftrnav's own
/// messages (`/features`, the refinement's curve) are advertised.
pub(crate) fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    schema_name: &str,
    schema: &'static str,
) -> Result<Arc<RawChannel>, foxglove::FoxgloveError> {
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(schema_name, "jsonschema", schema.as_bytes()))
        .build_raw()
}

/// A log time (ns) as a Foxglove timestamp.
pub fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new(u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX), (ns % 1_000_000_000) as u32)
}

fn v3(x: f32, y: f32, z: f32) -> Vector3 {
    Vector3 { x: f64::from(x), y: f64::from(y), z: f64::from(z) }
}

/// A rotation by `theta` radians about +z (counter-clockwise seen from
/// above, as ftrnav's headings).
fn yaw(theta: f32) -> Quaternion {
    let (s, c) = (f64::from(theta) / 2.0).sin_cos();
    Quaternion { x: 0.0, y: 0.0, z: s, w: c }
}

/// A planar pose at height `z`, heading `theta` about +z.
fn planar(x: f32, y: f32, z: f32, theta: f32) -> Pose {
    Pose { position: Some(v3(x, y, z)), orientation: Some(yaw(theta)) }
}

fn color([r, g, b, a]: [f64; 4]) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn transform(ts: Timestamp, p: RobotPose) -> FrameTransform {
    FrameTransform {
        timestamp: Some(ts),
        parent_frame_id: WORLD.into(),
        child_frame_id: ROBOT.into(),
        translation: Some(v3(p.x, p.y, 0.0)),
        rotation: Some(yaw(p.theta)),
    }
}

fn entity(ts: Timestamp, frame: &str, id: &str, episode: u32) -> SceneEntity {
    SceneEntity {
        timestamp: Some(ts),
        frame_id: frame.into(),
        id: id.into(),
        metadata: vec![KeyValuePair { key: "episode".into(), value: episode.to_string() }],
        ..Default::default()
    }
}

/// A map shape as a `world`-frame entity, [`OBSTACLE_HEIGHT`] tall: boxes
/// and walls as cubes, discs as cylinders, polygons as triangle-list
/// prisms.
fn shape_entity(ts: Timestamp, id: &str, shape: &Shape, rgba: [f64; 4], episode: u32) -> SceneEntity {
    let h = OBSTACLE_HEIGHT;
    let mut e = entity(ts, WORLD, id, episode);
    match shape {
        Shape::Box { center, size, angle_deg } => e.cubes.push(CubePrimitive {
            pose: Some(planar(center[0], center[1], h / 2.0, angle_deg.to_radians())),
            size: Some(v3(size[0], size[1], h)),
            color: color(rgba),
        }),
        Shape::Disc { center, radius } => e.cylinders.push(CylinderPrimitive {
            pose: Some(planar(center[0], center[1], h / 2.0, 0.0)),
            size: Some(v3(2.0 * radius, 2.0 * radius, h)),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: color(rgba),
        }),
        Shape::Wall { from, to, thickness } => {
            let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
            e.cubes.push(CubePrimitive {
                pose: Some(planar((from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0, h / 2.0, dy.atan2(dx))),
                size: Some(v3(dx.hypot(dy), *thickness, h)),
                color: color(rgba),
            })
        }
        Shape::Polygon { points } => e.triangles.push(prism(points, h, rgba)),
    }
    e
}

/// A convex polygon (validated maps hold only convex ones) extruded to
/// height `h`: a triangle fan on top and two triangles per side.
fn prism(points: &[[f32; 2]], h: f32, rgba: [f64; 4]) -> TriangleListPrimitive {
    let v = |p: [f32; 2], z: f32| Point3 { x: f64::from(p[0]), y: f64::from(p[1]), z: f64::from(z) };
    let mut tri = Vec::with_capacity(3 * (3 * points.len()));
    for i in 1..points.len().saturating_sub(1) {
        tri.extend([v(points[0], h), v(points[i], h), v(points[i + 1], h)]);
    }
    for (i, &a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        tri.extend([v(a, 0.0), v(b, 0.0), v(b, h), v(a, 0.0), v(b, h), v(a, h)]);
    }
    TriangleListPrimitive {
        pose: Some(planar(0.0, 0.0, 0.0, 0.0)),
        points: tri,
        color: color(rgba),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The robot's disc and a heading arrow, locked to the `robot` frame.
fn robot_entity(ts: Timestamp, radius: f32, episode: u32) -> SceneEntity {
    let mut e = entity(ts, ROBOT, "robot", episode);
    e.frame_locked = true;
    e.cylinders.push(CylinderPrimitive {
        pose: Some(planar(0.0, 0.0, ROBOT_HEIGHT / 2.0, 0.0)),
        size: Some(v3(2.0 * radius, 2.0 * radius, ROBOT_HEIGHT)),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: color(ROBOT_COLOR),
    });
    e.arrows.push(ArrowPrimitive {
        pose: Some(planar(0.0, 0.0, ROBOT_HEIGHT + 0.05, 0.0)),
        shaft_length: f64::from(radius),
        shaft_diameter: 0.05,
        head_length: f64::from(radius) / 2.0,
        head_diameter: 0.12,
        color: color(ROBOT_COLOR),
    });
    e
}

/// Every mover at step `t`, as entities `mover/<i>` (stable ids, so each
/// update replaces the last).
fn mover_entities(movers: &[Mover], ts: Timestamp, t: f32, episode: u32) -> Vec<SceneEntity> {
    movers
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let p = m.position_at(t);
            shape_entity(ts, &format!("mover/{i}"), &m.shape.translated([p.x, p.y]), MOVER_COLOR, episode)
        })
        .collect()
}

//! Episode logs: MCAP files that Foxglove opens as they are, and that
//! [`read_log`] turns back into the recorded steps.
//!
//! [`LogWriter`] writes one or more [`EpisodeRecord`]s; it only reads them,
//! so recording never changes a result. Every channel has a JSON Schema
//! (schema encoding `jsonschema`, message encoding `json`): Foxglove's own
//! types (see [`crate::foxglove`]) for what its 3D panel draws, and
//! `ftrnav.StepFeatures` ([`STEP_FEATURES_SCHEMA`]) for the numbers.
//!
//! | channel | schema | when | content |
//! |---|---|---|---|
//! | `/tf` | `foxglove.FrameTransform` | every step, and once more at the end | `world` → `robot`: translation (x, y, 0), rotation θ about z; the last one is the pose after the last step |
//! | `/scan` | `foxglove.LaserScan` | every step | frame `robot`, identity pose, `start_angle` = −fov/2 (beam 0, rightmost) … `end_angle` = +fov/2, the raw ranges, no intensities |
//! | `/features` | `ftrnav.StepFeatures` | every step | episode and step index, the pose (exact), the seven inputs by name (`d_L` … `r_GR`), the executed action (v, ω) and the decision time (ns) |
//! | `/scene` | `foxglove.SceneUpdate` | episode start; then every step and at the end if the map has movers | at the start: delete everything, then the static obstacles (`obstacle/<i>`: boxes and walls as cubes, discs as cylinders, polygons as triangle-list prisms), the boundary walls (`bounds/<i>`), the robot body (`robot`, a cylinder and heading arrow locked to frame `robot`) and the movers; afterwards only the movers (`mover/<i>`) where [`Mover::position_at`] puts them at that step. Ids are stable, so each update replaces the last |
//! | `/goal` | `foxglove.PoseInFrame` | episode start | the goal point in frame `world`, identity orientation |
//! | `/path` | `foxglove.PosesInFrame` | episode end, once | the whole path in frame `world`: the pose of every step, then the final pose (written once rather than growing every step, which would cost O(steps²)) |
//!
//! Obstacles are drawn 0.5 m tall and the robot 0.3 m; all heights are for
//! the picture only.
//!
//! **Time** is simulated time, one step = 1 s (T = 1 of eq. (1)): an
//! episode that starts at `t0` logs step `k` at `t0 + k` s and the final
//! pose at `t0 + n` s (`n` steps); the next episode starts 1 s after that,
//! so episodes never overlap. The first starts at 0.
//!
//! **Metadata.** One record `ftrnav.log`: `format_version`
//! (= [`LOG_FORMAT_VERSION`]), `program_version`, `episodes`, and whatever
//! [`LogWriter::set_file_entry`] added. One record `ftrnav.episode` per
//! episode, since Foxglove's message types have no field for it: `index`,
//! `map`, `controller`, `seed`, `outcome`, `steps`, `path_length`,
//! `turn_max`, `decision_us_mean`, `start` (JSON pose), `goal` (JSON
//! `[x, y]`), `final_pose`, `record_digest` ([`EpisodeRecord::digest`]),
//! `first_log_time` and `last_log_time` (ns), plus the caller's `extra`
//! entries (model digest, program version …); on a clash the recorded
//! values win.
//!
//! **Exactness.** Every `f32` is written as its shortest decimal and read
//! back as `f32` (serde_json's `float_roundtrip`), so poses, ranges,
//! features and actions come back bit for bit.
//!
//! ```
//! use std::collections::BTreeMap;
//! use ftrnav_data::{LogWriter, read_log};
//! use ftrnav_world::{run_episode, Map, Seek, StartGoal, World};
//!
//! let map = Map::new("open", [0.0, 0.0], [20.0, 20.0]);
//! let task = StartGoal::facing_goal([2.0, 2.0], [15.0, 15.0]);
//! let rec = run_episode(&mut World::new(&map).unwrap(), &task, &mut Seek::default(), 0).unwrap();
//!
//! let mut log = LogWriter::new(true).unwrap();
//! log.add_episode(0, &map, &rec, &BTreeMap::new()).unwrap();
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.mcap");
//! log.finish_to(&path).unwrap();
//!
//! let back = read_log(&path).unwrap();
//! assert_eq!(back.episodes[0].steps.len(), rec.steps.len());
//! assert_eq!(back.episodes[0].steps[3].scan, rec.steps[3].scan);
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use ftrnav_map::{Map, Mover, RobotProfile, Shape};
use ftrnav_world::{EpisodeRecord, Pose};
use serde::{Deserialize, Serialize};

use crate::DataError;
use crate::foxglove::{
    self, ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, KeyValuePair, LaserScan,
    PoseInFrame, PosesInFrame, SceneEntity, SceneEntityDeletion, SceneUpdate, Timestamp, TriangleListPrimitive,
    Vector3,
};
use crate::mcap_io::{McapIn, McapOut, read_mcap};

/// Version of the log layout this build reads and writes.
pub const LOG_FORMAT_VERSION: u32 = 1;

/// Name of the `/features` schema.
pub const STEP_FEATURES: &str = "ftrnav.StepFeatures";

/// JSON Schema of one `/features` message ([`StepFeatures`]).
pub const STEP_FEATURES_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "ftrnav.StepFeatures",
  "description": "One decision step: the pose the scan was taken from, the seven LSTM inputs of paper section 3.2 (Table 3 order), the command executed and the controller's decision time",
  "type": "object",
  "required": ["episode", "step", "pose", "features", "action", "decision_ns"],
  "properties": {
    "episode": {"type": "integer", "minimum": 0, "description": "Episode index in the log (see the ftrnav.episode metadata record with this index)"},
    "step": {"type": "integer", "minimum": 0, "description": "Step index, from 0"},
    "pose": {
      "type": "object",
      "required": ["x", "y", "theta"],
      "properties": {
        "x": {"type": "number", "description": "x (m)"},
        "y": {"type": "number", "description": "y (m)"},
        "theta": {"type": "number", "description": "Heading (rad), counter-clockwise from +x"}
      }
    },
    "features": {
      "type": "object",
      "required": ["d_L", "d_LM", "d_M", "d_RM", "d_R", "angle", "r_GR"],
      "properties": {
        "d_L": {"type": "number", "description": "Left sector minimum range (m)"},
        "d_LM": {"type": "number", "description": "Left-middle sector minimum range (m)"},
        "d_M": {"type": "number", "description": "Middle sector minimum range (m)"},
        "d_RM": {"type": "number", "description": "Right-middle sector minimum range (m)"},
        "d_R": {"type": "number", "description": "Right sector minimum range (m)"},
        "angle": {"type": "number", "description": "Angle_theta: heading to goal direction (rad), positive to the left"},
        "r_GR": {"type": "number", "description": "r_GR of eq. (8): 1 when the goal is near and ahead, else the progress toward it this step (m)"}
      }
    },
    "action": {
      "type": "object",
      "required": ["v", "omega"],
      "properties": {
        "v": {"type": "number", "description": "Linear speed (m/step)"},
        "omega": {"type": "number", "description": "Turn (rad/step), counter-clockwise positive"}
      }
    },
    "decision_ns": {"type": "integer", "minimum": 0, "description": "Wall-clock time the controller took to decide (ns)"}
  }
}"#;

const FILE_META: &str = "ftrnav.log";
const EPISODE_META: &str = "ftrnav.episode";
/// The dataset file's metadata record (see [`crate::dataset_file`]), named
/// here only to say what a wrongly given file is.
const DATASET_META: &str = "ftrnav.dataset";
const PROGRAM_VERSION: &str = concat!("ftrnav ", env!("CARGO_PKG_VERSION"));
/// One simulated step (T = 1 s), in log-time nanoseconds.
const STEP_NS: u64 = 1_000_000_000;

const WORLD: &str = "world";
const ROBOT: &str = "robot";
const OBSTACLE_HEIGHT: f32 = 0.5;
const ROBOT_HEIGHT: f32 = 0.3;
const OBSTACLE_COLOR: Color = Color::rgba(0.55, 0.55, 0.6, 1.0);
const BOUNDS_COLOR: Color = Color::rgba(0.3, 0.3, 0.3, 1.0);
const MOVER_COLOR: Color = Color::rgba(1.0, 0.55, 0.1, 1.0);
const ROBOT_COLOR: Color = Color::rgba(0.2, 0.45, 0.9, 1.0);

/// One `/features` message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepFeatures {
    /// Episode index in the log.
    pub episode: u32,
    /// Step index, from 0.
    pub step: u32,
    /// Pose the scan was taken from.
    pub pose: Pose,
    /// The seven inputs, by name.
    pub features: NamedFeatures,
    /// The command executed.
    pub action: StepAction,
    /// Decision time (ns).
    pub decision_ns: u64,
}

/// The seven inputs under their Table 3 names ([`FEATURE_NAMES`](ftrnav_world::FEATURE_NAMES)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct NamedFeatures {
    #[serde(rename = "d_L")]
    pub d_l: f32,
    #[serde(rename = "d_LM")]
    pub d_lm: f32,
    #[serde(rename = "d_M")]
    pub d_m: f32,
    #[serde(rename = "d_RM")]
    pub d_rm: f32,
    #[serde(rename = "d_R")]
    pub d_r: f32,
    pub angle: f32,
    #[serde(rename = "r_GR")]
    pub r_gr: f32,
}

impl NamedFeatures {
    /// From a row in [`FEATURE_NAMES`](ftrnav_world::FEATURE_NAMES) order.
    pub fn from_array(a: [f32; 7]) -> Self {
        let [d_l, d_lm, d_m, d_rm, d_r, angle, r_gr] = a;
        NamedFeatures { d_l, d_lm, d_m, d_rm, d_r, angle, r_gr }
    }

    /// As a row in [`FEATURE_NAMES`](ftrnav_world::FEATURE_NAMES) order.
    pub fn to_array(self) -> [f32; 7] {
        [self.d_l, self.d_lm, self.d_m, self.d_rm, self.d_r, self.angle, self.r_gr]
    }
}

/// The `(v, ω)` of a `/features` message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepAction {
    /// Linear speed (m/step).
    pub v: f32,
    /// Turn (rad/step).
    pub omega: f32,
}

/// Writes episode logs (see the [module docs](self) for the layout).
pub struct LogWriter {
    out: McapOut,
    next_start_ns: u64,
    indices: Vec<u32>,
    file_entries: BTreeMap<String, String>,
}

fn writer_error(message: String) -> DataError {
    DataError::Corrupt { path: Default::default(), message }
}

impl LogWriter {
    /// A new log, zstd-compressed unless `compress` is false (compression
    /// is the normal choice: a log is mostly repeated JSON keys).
    pub fn new(compress: bool) -> Result<Self, DataError> {
        Ok(LogWriter {
            out: McapOut::new(compress)?,
            next_start_ns: 0,
            indices: Vec::new(),
            file_entries: BTreeMap::new(),
        })
    }

    /// Adds an entry to the file's `ftrnav.log` record (e.g. the program
    /// version with its build, or the command line). `format_version` and
    /// `episodes` are the writer's own and cannot be set.
    pub fn set_file_entry(&mut self, key: impl Into<String>, value: impl Into<String>) {
        self.file_entries.insert(key.into(), value.into());
    }

    /// Episodes added so far.
    pub fn episodes(&self) -> usize {
        self.indices.len()
    }

    /// Logs one episode run on `map` with the map's robot profile.
    /// `extra` goes into the episode's metadata record (model digest,
    /// program version …). `index` must be new to this log.
    pub fn add_episode(
        &mut self,
        index: u32,
        map: &Map,
        rec: &EpisodeRecord,
        extra: &BTreeMap<String, String>,
    ) -> Result<(), DataError> {
        self.add_episode_with_profile(index, map, &map.robot_profile(), rec, extra)
    }

    /// As [`LogWriter::add_episode`], for an episode run with an explicit
    /// robot profile (its lidar gives the scan angles, its radius the
    /// robot body).
    pub fn add_episode_with_profile(
        &mut self,
        index: u32,
        map: &Map,
        profile: &RobotProfile,
        rec: &EpisodeRecord,
        extra: &BTreeMap<String, String>,
    ) -> Result<(), DataError> {
        if self.indices.contains(&index) {
            return Err(writer_error(format!("episode index {index} is already in the log")));
        }
        let t0 = self.next_start_ns;
        let n = rec.steps.len() as u64;
        let t_end = t0 + n * STEP_NS;
        let at = |k: u64| t0 + k * STEP_NS;

        let tf = self.out.channel("/tf", foxglove::FRAME_TRANSFORM.0, foxglove::FRAME_TRANSFORM.1)?;
        let scan = self.out.channel("/scan", foxglove::LASER_SCAN.0, foxglove::LASER_SCAN.1)?;
        let feat = self.out.channel("/features", STEP_FEATURES, STEP_FEATURES_SCHEMA)?;
        let scene = self.out.channel("/scene", foxglove::SCENE_UPDATE.0, foxglove::SCENE_UPDATE.1)?;
        let goal = self.out.channel("/goal", foxglove::POSE_IN_FRAME.0, foxglove::POSE_IN_FRAME.1)?;
        let path = self.out.channel("/path", foxglove::POSES_IN_FRAME.0, foxglove::POSES_IN_FRAME.1)?;

        let ts0 = Timestamp::from_ns(t0);
        let mut first = SceneUpdate { deletions: vec![SceneEntityDeletion::all(ts0)], entities: Vec::new() };
        for (i, s) in map.obstacles.iter().enumerate() {
            first.entities.push(shape_entity(ts0, &format!("obstacle/{i}"), s, OBSTACLE_COLOR, index));
        }
        for (i, s) in map.bounds.walls().iter().enumerate() {
            first.entities.push(shape_entity(ts0, &format!("bounds/{i}"), s, BOUNDS_COLOR, index));
        }
        first.entities.push(robot_entity(ts0, profile.radius, index));
        first.entities.extend(mover_entities(&map.movers, ts0, 0.0, index));
        self.out.write(scene, t0, &first)?;
        let g = PoseInFrame {
            timestamp: ts0,
            frame_id: WORLD.into(),
            pose: foxglove::Pose::planar(rec.task.goal[0], rec.task.goal[1], 0.0, 0.0),
        };
        self.out.write(goal, t0, &g)?;

        let half = profile.lidar.fov_deg.to_radians() / 2.0;
        for (k, s) in rec.steps.iter().enumerate() {
            let t = at(k as u64);
            let ts = Timestamp::from_ns(t);
            self.out.write(tf, t, &transform(ts, s.pose))?;
            let msg = LaserScan {
                timestamp: ts,
                frame_id: ROBOT.into(),
                pose: foxglove::Pose::IDENTITY,
                start_angle: foxglove::wide(-half),
                end_angle: foxglove::wide(half),
                ranges: s.scan.clone(),
                intensities: Vec::new(),
            };
            self.out.write(scan, t, &msg)?;
            let msg = StepFeatures {
                episode: index,
                step: s.step,
                pose: s.pose,
                features: NamedFeatures::from_array(s.features.to_array()),
                action: StepAction { v: s.action.v, omega: s.action.omega },
                decision_ns: s.decision_ns,
            };
            self.out.write(feat, t, &msg)?;
            if k > 0 && !map.movers.is_empty() {
                let update =
                    SceneUpdate { deletions: Vec::new(), entities: mover_entities(&map.movers, ts, k as f32, index) };
                self.out.write(scene, t, &update)?;
            }
        }
        let ts_end = Timestamp::from_ns(t_end);
        self.out.write(tf, t_end, &transform(ts_end, rec.final_pose))?;
        if n > 0 && !map.movers.is_empty() {
            let update =
                SceneUpdate { deletions: Vec::new(), entities: mover_entities(&map.movers, ts_end, n as f32, index) };
            self.out.write(scene, t_end, &update)?;
        }
        let poses = rec
            .steps
            .iter()
            .map(|s| s.pose)
            .chain(std::iter::once(rec.final_pose))
            .map(|p| foxglove::Pose::planar(p.x, p.y, 0.0, p.theta))
            .collect();
        self.out.write(path, t_end, &PosesInFrame { timestamp: ts_end, frame_id: WORLD.into(), poses })?;

        let mut meta = extra.clone();
        let s = &rec.summary;
        for (k, v) in [
            ("index", index.to_string()),
            ("map", rec.map.clone()),
            ("controller", rec.controller.clone()),
            ("seed", rec.seed.to_string()),
            ("outcome", rec.outcome.as_str().to_string()),
            ("steps", rec.steps.len().to_string()),
            ("path_length", s.path_length.to_string()),
            ("turn_max", s.turn_max.to_string()),
            ("decision_us_mean", s.decision_us_mean.to_string()),
            ("start", json(&rec.task.start)),
            ("goal", json(&rec.task.goal)),
            ("final_pose", json(&rec.final_pose)),
            ("record_digest", rec.digest()),
            ("first_log_time", t0.to_string()),
            ("last_log_time", t_end.to_string()),
        ] {
            meta.insert(k.to_string(), v);
        }
        self.out.metadata(EPISODE_META, meta)?;
        self.indices.push(index);
        self.next_start_ns = t_end + STEP_NS;
        Ok(())
    }

    /// Writes the `ftrnav.log` record, finishes the file and writes it to
    /// `path` atomically.
    pub fn finish_to(mut self, path: &Path) -> Result<(), DataError> {
        let with_path = |e: DataError| match e {
            DataError::Corrupt { message, .. } => DataError::Corrupt { path: path.to_path_buf(), message },
            other => other,
        };
        let mut meta = BTreeMap::from([("program_version".to_string(), PROGRAM_VERSION.to_string())]);
        meta.extend(std::mem::take(&mut self.file_entries));
        meta.insert("format_version".into(), LOG_FORMAT_VERSION.to_string());
        meta.insert("episodes".into(), self.indices.len().to_string());
        self.out.metadata(FILE_META, meta).map_err(with_path)?;
        self.out.finish_to(path).map_err(with_path)
    }
}

/// A metadata value as JSON text (plain data: serialising cannot fail).
fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

fn transform(timestamp: Timestamp, p: Pose) -> FrameTransform {
    FrameTransform {
        timestamp,
        parent_frame_id: WORLD.into(),
        child_frame_id: ROBOT.into(),
        translation: Vector3::new(p.x, p.y, 0.0),
        rotation: foxglove::Quaternion::yaw(p.theta),
    }
}

fn episode_tag(index: u32) -> Vec<KeyValuePair> {
    vec![KeyValuePair { key: "episode".into(), value: index.to_string() }]
}

/// A map shape as a `world`-frame entity, `OBSTACLE_HEIGHT` tall.
fn shape_entity(ts: Timestamp, id: &str, shape: &Shape, color: Color, episode: u32) -> SceneEntity {
    let h = OBSTACLE_HEIGHT;
    let mut e = SceneEntity::new(ts, WORLD, id);
    e.metadata = episode_tag(episode);
    match shape {
        Shape::Box { center, size, angle_deg } => e.cubes.push(CubePrimitive {
            pose: foxglove::Pose::planar(center[0], center[1], h / 2.0, angle_deg.to_radians()),
            size: Vector3::new(size[0], size[1], h),
            color,
        }),
        Shape::Disc { center, radius } => e.cylinders.push(CylinderPrimitive {
            pose: foxglove::Pose::planar(center[0], center[1], h / 2.0, 0.0),
            size: Vector3::new(2.0 * radius, 2.0 * radius, h),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        }),
        Shape::Wall { from, to, thickness } => {
            let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
            e.cubes.push(CubePrimitive {
                pose: foxglove::Pose::planar((from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0, h / 2.0, dy.atan2(dx)),
                size: Vector3::new(dx.hypot(dy), *thickness, h),
                color,
            })
        }
        Shape::Polygon { points } => e.triangles.push(prism(points, h, color)),
    }
    e
}

/// A convex polygon (validated maps hold only convex ones) extruded to
/// height `h`: a triangle fan on top and two triangles per side.
fn prism(points: &[[f32; 2]], h: f32, color: Color) -> TriangleListPrimitive {
    let v = |p: [f32; 2], z: f32| Vector3::new(p[0], p[1], z);
    let mut tri = Vec::with_capacity(3 * (3 * points.len()));
    for i in 1..points.len().saturating_sub(1) {
        tri.extend([v(points[0], h), v(points[i], h), v(points[i + 1], h)]);
    }
    for (i, &a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        tri.extend([v(a, 0.0), v(b, 0.0), v(b, h), v(a, 0.0), v(b, h), v(a, h)]);
    }
    TriangleListPrimitive {
        pose: foxglove::Pose::IDENTITY,
        points: tri,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The robot's disc and a heading arrow, locked to the `robot` frame.
fn robot_entity(ts: Timestamp, radius: f32, episode: u32) -> SceneEntity {
    let mut e = SceneEntity::new(ts, ROBOT, "robot");
    e.frame_locked = true;
    e.metadata = episode_tag(episode);
    e.cylinders.push(CylinderPrimitive {
        pose: foxglove::Pose::planar(0.0, 0.0, ROBOT_HEIGHT / 2.0, 0.0),
        size: Vector3::new(2.0 * radius, 2.0 * radius, ROBOT_HEIGHT),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: ROBOT_COLOR,
    });
    e.arrows.push(ArrowPrimitive {
        pose: foxglove::Pose::planar(0.0, 0.0, ROBOT_HEIGHT + 0.05, 0.0),
        shaft_length: f64::from(radius),
        shaft_diameter: 0.05,
        head_length: f64::from(radius) / 2.0,
        head_diameter: 0.12,
        color: ROBOT_COLOR,
    });
    e
}

/// Every mover at step `t`, as entities `mover/<i>`.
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

/// An episode log read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The `ftrnav.log` record.
    pub meta: BTreeMap<String, String>,
    /// Every episode, by index.
    pub episodes: Vec<LoggedEpisode>,
    /// Message count per topic (every channel in the file).
    pub channels: BTreeMap<String, usize>,
    /// Schema name per topic.
    pub schemas: BTreeMap<String, String>,
}

/// One episode read back.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedEpisode {
    /// Its index in the log.
    pub index: u32,
    /// Its `ftrnav.episode` record (see the [module docs](self)).
    pub meta: BTreeMap<String, String>,
    /// Every step, in order.
    pub steps: Vec<LoggedStep>,
}

impl LoggedEpisode {
    /// A metadata entry.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.meta.get(key).map(String::as_str)
    }
}

/// One step read back: exactly what the [`StepRecord`](ftrnav_world::StepRecord) held.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedStep {
    /// Step index, from 0.
    pub step: u32,
    /// Pose when the scan was taken.
    pub pose: Pose,
    /// Ranges, rightmost beam first (m).
    pub scan: Vec<f32>,
    /// The seven inputs in [`FEATURE_NAMES`](ftrnav_world::FEATURE_NAMES) order.
    pub features: [f32; 7],
    /// `(v, ω)` executed.
    pub action: (f32, f32),
    /// Decision time (ns).
    pub decision_ns: u64,
}

#[derive(Deserialize)]
struct ScanIn {
    ranges: Vec<f32>,
}

#[derive(Deserialize)]
struct XyIn {
    x: f32,
    y: f32,
}

#[derive(Deserialize)]
struct TfIn {
    translation: XyIn,
}

/// Reads a log written by [`LogWriter`]. A truncated or corrupt file, an
/// MCAP that is not an ftrnav log (a dataset, say), another format
/// version, or channels that disagree with each other or with the
/// metadata are errors naming the file.
pub fn read_log(path: &Path) -> Result<Log, DataError> {
    let file = read_mcap(path)?;
    let corrupt = |message: String| DataError::Corrupt { path: path.to_path_buf(), message };
    let meta = file.metadata(FILE_META).ok_or_else(|| {
        corrupt(if file.metadata(DATASET_META).is_some() {
            format!("not an ftrnav log: it is an ftrnav dataset (`{DATASET_META}` metadata record, no `{FILE_META}`)")
        } else {
            format!("not an ftrnav log (no `{FILE_META}` metadata record; MCAP profile `{}`)", file.profile)
        })
    })?;
    let version: u32 = meta
        .get("format_version")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| corrupt("log metadata has no valid format_version".into()))?;
    if version != LOG_FORMAT_VERSION {
        return Err(DataError::Version {
            path: path.to_path_buf(),
            kind: "log",
            found: version,
            supported: LOG_FORMAT_VERSION,
        });
    }

    let mut episodes: BTreeMap<u32, LoggedEpisode> = BTreeMap::new();
    for (name, m) in &file.metadata {
        if name != EPISODE_META {
            continue;
        }
        let index: u32 = m
            .get("index")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| corrupt(format!("an `{EPISODE_META}` record has no valid index")))?;
        if episodes.insert(index, LoggedEpisode { index, meta: m.clone(), steps: Vec::new() }).is_some() {
            return Err(corrupt(format!("episode {index} has two `{EPISODE_META}` records")));
        }
    }
    let want: Option<usize> = meta.get("episodes").and_then(|v| v.parse().ok());
    if want != Some(episodes.len()) {
        return Err(corrupt(format!(
            "metadata promises {} episodes but the file holds {} `{EPISODE_META}` records",
            meta.get("episodes").map_or("?", String::as_str),
            episodes.len()
        )));
    }

    let (channels, schemas) = channel_counts(&file);
    let by_time = |topic: &str| -> Result<BTreeMap<u64, &[u8]>, DataError> {
        let mut out = BTreeMap::new();
        for m in file.messages.iter().filter(|m| m.topic == topic) {
            if out.insert(m.log_time, m.data.as_slice()).is_some() {
                return Err(corrupt(format!("two {topic} messages at log time {} ns", m.log_time)));
            }
        }
        Ok(out)
    };
    let scans = by_time("/scan")?;
    let tfs = by_time("/tf")?;
    for m in file.messages.iter().filter(|m| m.topic == "/features") {
        let at = m.log_time;
        let f: StepFeatures =
            serde_json::from_slice(&m.data).map_err(|e| corrupt(format!("/features message at {at} ns: {e}")))?;
        let ep = episodes
            .get_mut(&f.episode)
            .ok_or_else(|| corrupt(format!("/features at {at} ns names episode {}, which has no record", f.episode)))?;
        let scan = scans.get(&at).ok_or_else(|| corrupt(format!("no /scan message at {at} ns, beside /features")))?;
        let scan: ScanIn =
            serde_json::from_slice(scan).map_err(|e| corrupt(format!("/scan message at {at} ns: {e}")))?;
        let tf = tfs.get(&at).ok_or_else(|| corrupt(format!("no /tf message at {at} ns, beside /features")))?;
        let tf: TfIn = serde_json::from_slice(tf).map_err(|e| corrupt(format!("/tf message at {at} ns: {e}")))?;
        if tf.translation.x != f.pose.x || tf.translation.y != f.pose.y {
            return Err(corrupt(format!(
                "/tf at {at} ns puts the robot at ({}, {}) but /features says ({}, {})",
                tf.translation.x, tf.translation.y, f.pose.x, f.pose.y
            )));
        }
        ep.steps.push(LoggedStep {
            step: f.step,
            pose: f.pose,
            scan: scan.ranges,
            features: f.features.to_array(),
            action: (f.action.v, f.action.omega),
            decision_ns: f.decision_ns,
        });
    }
    for ep in episodes.values() {
        let want: Option<usize> = ep.get("steps").and_then(|v| v.parse().ok());
        if want != Some(ep.steps.len()) {
            return Err(corrupt(format!(
                "episode {} promises {} steps but /features holds {}",
                ep.index,
                ep.get("steps").unwrap_or("?"),
                ep.steps.len()
            )));
        }
    }
    Ok(Log { meta: meta.clone(), episodes: episodes.into_values().collect(), channels, schemas })
}

fn channel_counts(file: &McapIn) -> (BTreeMap<String, usize>, BTreeMap<String, String>) {
    let mut counts = BTreeMap::new();
    let mut schemas = BTreeMap::new();
    for m in &file.messages {
        *counts.entry(m.topic.clone()).or_insert(0) += 1;
        schemas.entry(m.topic.clone()).or_insert_with(|| m.schema.clone());
    }
    (counts, schemas)
}

/// What `ftrnav log info` shows: plain data, for the caller to print.
#[derive(Debug, Clone, PartialEq)]
pub struct LogSummary {
    /// `format_version` of the file.
    pub format_version: String,
    /// `program_version` that wrote it.
    pub program_version: String,
    /// One row per episode, by index.
    pub episodes: Vec<EpisodeSummary>,
    /// Episodes per outcome (`reached`, `collision`, `timeout`).
    pub outcomes: BTreeMap<String, usize>,
    /// Steps over all episodes.
    pub steps: usize,
    /// Per topic: schema and message count.
    pub channels: BTreeMap<String, ChannelSummary>,
    /// Log time of the last message (ns).
    pub end_time_ns: u64,
}

/// One episode of a [`LogSummary`].
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeSummary {
    /// Index in the log.
    pub index: u32,
    /// Map name.
    pub map: String,
    /// Controller name.
    pub controller: String,
    /// Outcome.
    pub outcome: String,
    /// Steps.
    pub steps: usize,
    /// Distance travelled (m), where recorded.
    pub path_length: Option<f32>,
    /// Sensor-noise seed, where recorded.
    pub seed: Option<u64>,
    /// Model digest (`model_digest` entry), where the caller gave one.
    pub model_digest: Option<String>,
}

/// One channel of a [`LogSummary`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSummary {
    /// Schema name.
    pub schema: String,
    /// Messages.
    pub messages: usize,
}

/// The summary of a log read by [`read_log`].
pub fn log_summary(log: &Log) -> LogSummary {
    let text = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_default();
    let episodes: Vec<EpisodeSummary> = log
        .episodes
        .iter()
        .map(|e| EpisodeSummary {
            index: e.index,
            map: text(&e.meta, "map"),
            controller: text(&e.meta, "controller"),
            outcome: text(&e.meta, "outcome"),
            steps: e.steps.len(),
            path_length: e.get("path_length").and_then(|v| v.parse().ok()),
            seed: e.get("seed").and_then(|v| v.parse().ok()),
            model_digest: e.meta.get("model_digest").cloned(),
        })
        .collect();
    let mut outcomes = BTreeMap::new();
    for e in &episodes {
        *outcomes.entry(e.outcome.clone()).or_insert(0) += 1;
    }
    let channels = log
        .channels
        .iter()
        .map(|(t, &n)| {
            let schema = log.schemas.get(t).cloned().unwrap_or_default();
            (t.clone(), ChannelSummary { schema, messages: n })
        })
        .collect();
    LogSummary {
        format_version: text(&log.meta, "format_version"),
        program_version: text(&log.meta, "program_version"),
        steps: episodes.iter().map(|e| e.steps).sum(),
        end_time_ns: log.episodes.iter().filter_map(|e| e.get("last_log_time")?.parse().ok()).max().unwrap_or(0),
        episodes,
        outcomes,
        channels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_world::FEATURE_NAMES;

    #[test]
    fn feature_keys_are_table_3_names_in_order() {
        let f = NamedFeatures::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let text = serde_json::to_string(&f).unwrap_or_default();
        let order: Vec<usize> = FEATURE_NAMES.iter().filter_map(|n| text.find(&format!("\"{n}\":"))).collect();
        assert_eq!(order.len(), 7, "{text}");
        assert!(order.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert_eq!(f.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    }

    #[test]
    fn f32_values_round_trip_through_json_bit_for_bit() {
        // A deterministic sweep over bit patterns of every binade in use
        // (ranges, angles, speeds), plus awkward values.
        let mut bits: u32 = 0x3000_0000;
        let mut n = 0;
        while bits < 0x4800_0000 {
            for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
                let text = serde_json::to_string(&x).unwrap_or_default();
                let back: f32 = serde_json::from_str(&text).unwrap_or(f32::NAN);
                assert_eq!(back.to_bits(), x.to_bits(), "{x:e} -> {text}");
                n += 1;
            }
            bits += 997;
        }
        assert!(n > 100_000);
    }
}

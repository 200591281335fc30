//! [`LogWriter`]: episodes into an MCAP file, channel by channel.

use std::collections::BTreeMap;
use std::path::Path;

use ftrnav_map::{Map, RobotProfile};
use ftrnav_world::{EpisodeRecord, Pose};
use serde::Serialize;

use super::scene::{BOUNDS_COLOR, OBSTACLE_COLOR, ROBOT, WORLD, mover_entities, robot_entity, shape_entity};
use super::*;
use crate::DataError;
use crate::foxglove::{
    self, FrameTransform, LaserScan, PoseInFrame, PosesInFrame, SceneEntityDeletion, SceneUpdate, Timestamp, Vector3,
};
use crate::mcap_io::McapOut;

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

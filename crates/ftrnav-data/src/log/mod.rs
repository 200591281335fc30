//! Episode logs: MCAP files that Foxglove opens as they are, and that
//! [`read_log`] turns back into the recorded steps.
//!
//! [`LogWriter`] writes one or more [`EpisodeRecord`](ftrnav_world::EpisodeRecord)s through the
//! Foxglove SDK (its MCAP sink on a private context); it only reads them,
//! so recording never changes a result. What Foxglove's 3D panel draws is
//! in the SDK's typed messages and its default encoding (message encoding
//! `protobuf`, schema encoding `protobuf`: a `FileDescriptorSet`); the
//! numbers are `ftrnav.StepFeatures` (message encoding `json`, schema
//! encoding `jsonschema`: [`STEP_FEATURES_SCHEMA`]), which Foxglove's plot
//! panel reads by field name. [`crate::topics`] builds every message; the
//! live view ([`crate::live`]) sends the same ones.
//!
//! | channel | schema | when | content |
//! |---|---|---|---|
//! | `/tf` | `foxglove.FrameTransform` | every step, and once more at the end | `world` → `robot`: translation (x, y, 0), rotation θ about z; the last one is the pose after the last step |
//! | `/scan` | `foxglove.LaserScan` | every step | frame `robot`, identity pose, `start_angle` = −fov/2 (beam 0, rightmost) … `end_angle` = +fov/2, the raw ranges, no intensities |
//! | `/features` | `ftrnav.StepFeatures` | every step | episode and step index, the pose (exact), the seven inputs by name (`d_L` … `r_GR`), the executed action (v, ω) and the decision time (ns) |
//! | `/scene` | `foxglove.SceneUpdate` | episode start; then every step and at the end if the map has movers | at the start: delete everything, then the static obstacles (`obstacle/<i>`: boxes and walls as cubes, discs as cylinders, polygons as triangle-list prisms), the boundary walls (`bounds/<i>`), the robot body (`robot`, a cylinder and heading arrow locked to frame `robot`) and the movers; afterwards only the movers (`mover/<i>`) where [`Mover::position_at`](ftrnav_map::Mover::position_at) puts them at that step. Ids are stable, so each update replaces the last |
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
//! `[x, y]`), `final_pose`, `record_digest` ([`EpisodeRecord::digest`](ftrnav_world::EpisodeRecord::digest)),
//! `first_log_time` and `last_log_time` (ns), plus the caller's `extra`
//! entries (model digest, program version …); on a clash the recorded
//! values win.
//!
//! **Exactness.** Foxglove's fields are doubles: every `f32` widens to
//! `f64` exactly and narrows back exactly. `/features` writes each `f32`
//! as its shortest decimal and reads it back as `f32` (serde_json's
//! `float_roundtrip`). Poses, ranges, features and actions come back bit
//! for bit.
//!
//! **Versions.** Format 2 (this one) writes through the SDK. Format 1
//! (ftrnav 0.1 before the SDK) had the same topics, metadata and times
//! with every message in JSON against Foxglove's JSON Schemas; [`read_log`]
//! reads both, choosing the decoder by each channel's message encoding,
//! and refuses a newer version by name.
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

mod read;
mod summary;
mod write;

pub use read::{Log, LoggedEpisode, LoggedStep, read_log};
use serde::{Deserialize, Serialize};
pub use summary::{ChannelSummary, EpisodeSummary, LogSummary, log_summary};
pub use write::LogWriter;

use ftrnav_world::Pose;

/// Version of the log layout this build reads and writes.
pub const LOG_FORMAT_VERSION: u32 = 2;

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

pub(crate) const FILE_META: &str = "ftrnav.log";
pub(crate) const EPISODE_META: &str = "ftrnav.episode";
/// The dataset file's metadata record (see [`crate::dataset_file`]), named
/// here only to say what a wrongly given file is.
pub(crate) const DATASET_META: &str = "ftrnav.dataset";
pub(crate) const PROGRAM_VERSION: &str = concat!("ftrnav ", env!("CARGO_PKG_VERSION"));
/// One simulated step (T = 1 s), in log-time nanoseconds.
pub(crate) const STEP_NS: u64 = 1_000_000_000;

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

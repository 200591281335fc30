//! [`read_log`]: an episode log back into its steps, checked against its
//! metadata.

use std::collections::BTreeMap;
use std::path::Path;

use ftrnav_world::Pose;
use serde::Deserialize;

use super::*;
use crate::DataError;
use crate::mcap_io::{McapIn, McapMessage, read_mcap};
use foxglove::Decode;
use foxglove::messages::{FrameTransform, LaserScan};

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
    /// Its `ftrnav.episode` record (see the [module docs](crate::log)).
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

// Format 1 wrote `/scan` and `/tf` as JSON; these read the two fields
// ftrnav needs back.
#[derive(Deserialize)]
struct ScanJson {
    ranges: Vec<f32>,
}

#[derive(Deserialize)]
struct XyJson {
    x: f32,
    y: f32,
}

#[derive(Deserialize)]
struct TfJson {
    translation: XyJson,
}

/// The ranges of a `/scan` message, in the channel's encoding.
fn scan_ranges(m: &McapMessage) -> Result<Vec<f32>, String> {
    match m.encoding.as_str() {
        "protobuf" => {
            let scan = LaserScan::decode(m.data.as_slice()).map_err(|e| e.to_string())?;
            // Written as f64::from(f32): narrowing back is exact.
            Ok(scan.ranges.iter().map(|&r| r as f32).collect())
        }
        "json" => serde_json::from_slice::<ScanJson>(&m.data).map(|s| s.ranges).map_err(|e| e.to_string()),
        other => Err(format!("unknown message encoding `{other}`")),
    }
}

/// The (x, y) of a `/tf` message, in the channel's encoding.
fn tf_xy(m: &McapMessage) -> Result<(f32, f32), String> {
    match m.encoding.as_str() {
        "protobuf" => {
            let tf = FrameTransform::decode(m.data.as_slice()).map_err(|e| e.to_string())?;
            let t = tf.translation.ok_or("no translation")?;
            Ok((t.x as f32, t.y as f32))
        }
        "json" => serde_json::from_slice::<TfJson>(&m.data)
            .map(|t| (t.translation.x, t.translation.y))
            .map_err(|e| e.to_string()),
        other => Err(format!("unknown message encoding `{other}`")),
    }
}

/// Reads a log written by [`LogWriter`], of this format or of format 1
/// (JSON messages, ftrnav 0.1 before the SDK; see the [module docs](crate::log)). A
/// truncated or corrupt file, an MCAP that is not an ftrnav log (a
/// dataset, say), a format version newer than this build's, or channels
/// that disagree with each other or with the metadata are errors naming
/// the file.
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
    if !(1..=LOG_FORMAT_VERSION).contains(&version) {
        return Err(DataError::Version {
            path: path.to_path_buf(),
            kind: "log",
            found: version,
            supported: LOG_FORMAT_VERSION,
            oldest: 1,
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
    let by_time = |topic: &str| -> Result<BTreeMap<u64, &McapMessage>, DataError> {
        let mut out = BTreeMap::new();
        for m in file.messages.iter().filter(|m| m.topic == topic) {
            if out.insert(m.log_time, m).is_some() {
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
        let ranges = scan_ranges(scan).map_err(|e| corrupt(format!("/scan message at {at} ns: {e}")))?;
        let tf = tfs.get(&at).ok_or_else(|| corrupt(format!("no /tf message at {at} ns, beside /features")))?;
        let (x, y) = tf_xy(tf).map_err(|e| corrupt(format!("/tf message at {at} ns: {e}")))?;
        if x != f.pose.x || y != f.pose.y {
            return Err(corrupt(format!(
                "/tf at {at} ns puts the robot at ({x}, {y}) but /features says ({}, {})",
                f.pose.x, f.pose.y
            )));
        }
        ep.steps.push(LoggedStep {
            step: f.step,
            pose: f.pose,
            scan: ranges,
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

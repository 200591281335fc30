//! [`LogWriter`]: episodes into an MCAP file through the Foxglove SDK.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;
use std::sync::Arc;

use foxglove::{Context, McapCompression, McapWriteOptions, McapWriter, McapWriterHandle};
use ftrnav_map::{Map, RobotProfile};
use ftrnav_world::EpisodeRecord;
use serde::Serialize;

use super::*;
use crate::DataError;
use crate::mcap_io::PROFILE;
use crate::topics::{EpisodeTopics, Stage};

/// Writes episode logs (see the [module docs](crate::log) for the layout).
///
/// Each writer has its own Foxglove [`Context`] with one MCAP sink, so
/// writers never see each other's messages and nothing reaches a live
/// view.
pub struct LogWriter {
    // The topics hold the context's channels; the context must outlive
    // them and the sink.
    topics: EpisodeTopics,
    mcap: McapWriterHandle<Cursor<Vec<u8>>>,
    _context: Arc<Context>,
    next_start_ns: u64,
    indices: Vec<u32>,
    file_entries: BTreeMap<String, String>,
}

fn writer_error(message: String) -> DataError {
    DataError::Write(message)
}

fn sdk_error(e: foxglove::FoxgloveError) -> DataError {
    writer_error(format!("Foxglove MCAP writer: {e}"))
}

impl LogWriter {
    /// A new log, zstd-compressed unless `compress` is false (compression
    /// is the normal choice: scans repeat from step to step).
    pub fn new(compress: bool) -> Result<Self, DataError> {
        let context = Context::new();
        let options = McapWriteOptions::new().profile(PROFILE).compression(if compress {
            Some(McapCompression::Zstd)
        } else {
            None
        });
        let mcap =
            McapWriter::with_options(options).context(&context).create(Cursor::new(Vec::new())).map_err(sdk_error)?;
        let topics = EpisodeTopics::new(&context)?;
        Ok(LogWriter {
            topics,
            mcap,
            _context: context,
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

        let stage = Stage { map, profile, episode: index };
        self.topics.start(t0, stage, rec.task.goal);
        for (k, s) in rec.steps.iter().enumerate() {
            self.topics.step(at(k as u64), stage, k, s)?;
        }
        self.topics.end(t_end, stage, rec.steps.iter().map(|s| s.pose), rec.final_pose);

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
        self.mcap.write_metadata(EPISODE_META, meta).map_err(sdk_error)?;
        self.indices.push(index);
        self.next_start_ns = t_end + STEP_NS;
        Ok(())
    }

    /// Writes the `ftrnav.log` record, finishes the file and writes it to
    /// `path` atomically.
    pub fn finish_to(mut self, path: &Path) -> Result<(), DataError> {
        let with_path = |e: foxglove::FoxgloveError| DataError::Corrupt {
            path: path.to_path_buf(),
            message: format!("Foxglove MCAP writer: {e}"),
        };
        let mut meta = BTreeMap::from([("program_version".to_string(), PROGRAM_VERSION.to_string())]);
        meta.extend(std::mem::take(&mut self.file_entries));
        meta.insert("format_version".into(), LOG_FORMAT_VERSION.to_string());
        meta.insert("episodes".into(), self.indices.len().to_string());
        self.mcap.write_metadata(FILE_META, meta).map_err(with_path)?;
        let bytes = self.mcap.close().map_err(with_path)?.into_inner();
        ftrnav_map::write_atomic(path, &bytes).map_err(|source| DataError::Io { path: path.to_path_buf(), source })
    }
}

/// A metadata value as JSON text (plain data: serialising cannot fail).
fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

//! [`log_summary`]: what `ftrnav log info` shows, as plain data.

use std::collections::BTreeMap;

use super::Log;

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

/// The summary of a log read by [`read_log`](crate::read_log).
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

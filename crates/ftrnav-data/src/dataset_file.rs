//! The dataset file: MCAP with one JSON message per sequence.
//!
//! | item | value |
//! |---|---|
//! | header profile | `ftrnav` |
//! | metadata record `ftrnav.dataset` | `format_version` (= [`DATASET_FORMAT_VERSION`]), `info` (the [`DatasetInfo`] as JSON), `train_sequences`, `test_sequences` |
//! | channel `/dataset/train`, `/dataset/test` | schema `ftrnav.Sequence` (JSON Schema below), message encoding `json` |
//! | message | one [`Sequence`]: `meta` (episode, map, controller, seed, start {x, y, theta}, goal, mirrored, split, outcome), `inputs` (rows of the 7 Table 3 inputs), `omega` |
//! | log time | the sequence's index in the file, in seconds (so tools show one per second) |
//!
//! Any MCAP reader can list it (`mcap info`, Foxglove, the `mcap` Python
//! package); `ftrnav dataset info` and `export` read it back.

use std::collections::BTreeMap;
use std::path::Path;

use sha2::{Digest, Sha256};

use crate::mcap_io::{McapOut, read_mcap};
use crate::{DataError, Dataset, DatasetInfo, Sequence, Split};

/// Version of the dataset layout this build reads and writes.
pub const DATASET_FORMAT_VERSION: u32 = 1;

/// JSON Schema of one `/dataset/*` message.
pub const SEQUENCE_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "ftrnav.Sequence",
  "description": "One fuzzy-controller episode: per step the 7 inputs [d_L, d_LM, d_M, d_RM, d_R, Angle_theta, r_GR] and the target omega (rad/step)",
  "type": "object",
  "required": ["meta", "inputs", "omega"],
  "properties": {
    "meta": {
      "type": "object",
      "required": ["episode", "map", "controller", "seed", "start", "goal", "mirrored", "split", "outcome"],
      "properties": {
        "episode": {"type": "integer"},
        "map": {"type": "string"},
        "controller": {"type": "string"},
        "seed": {"type": "integer"},
        "start": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "theta": {"type": "number"}}},
        "goal": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "mirrored": {"type": "boolean"},
        "split": {"enum": ["train", "test"]},
        "outcome": {"enum": ["reached", "collision", "timeout"]}
      }
    },
    "inputs": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 7, "maxItems": 7}},
    "omega": {"type": "array", "items": {"type": "number"}}
  }
}"#;

const META: &str = "ftrnav.dataset";

fn topic(split: Split) -> &'static str {
    match split {
        Split::Train => "/dataset/train",
        Split::Test => "/dataset/test",
    }
}

impl Dataset {
    /// Writes the dataset as MCAP (zstd), atomically.
    pub fn write_mcap(&self, path: &Path) -> Result<(), DataError> {
        let with_path = |e: DataError| match e {
            DataError::Corrupt { message, .. } => DataError::Corrupt { path: path.to_path_buf(), message },
            other => other,
        };
        let mut out = McapOut::new(true).map_err(with_path)?;
        let count = |s| self.split(s).count().to_string();
        let info = serde_json::to_string(&self.info)
            .map_err(|e| DataError::Corrupt { path: path.to_path_buf(), message: e.to_string() })?;
        out.metadata(
            META,
            BTreeMap::from([
                ("format_version".to_string(), DATASET_FORMAT_VERSION.to_string()),
                ("info".to_string(), info),
                ("train_sequences".to_string(), count(Split::Train)),
                ("test_sequences".to_string(), count(Split::Test)),
            ]),
        )
        .map_err(with_path)?;
        for (i, seq) in self.sequences.iter().enumerate() {
            let ch = out.channel(topic(seq.meta.split), "ftrnav.Sequence", SEQUENCE_SCHEMA).map_err(with_path)?;
            out.write(ch, i as u64 * 1_000_000_000, seq).map_err(with_path)?;
        }
        out.finish_to(path)
    }

    /// Reads a dataset written by [`Dataset::write_mcap`]. A truncated or
    /// corrupt file, an MCAP that is not a dataset, another format version,
    /// or counts that disagree with the metadata are errors naming the file.
    pub fn read_mcap(path: &Path) -> Result<Dataset, DataError> {
        let file = read_mcap(path)?;
        let corrupt = |message: String| DataError::Corrupt { path: path.to_path_buf(), message };
        let meta = file.metadata(META).ok_or_else(|| {
            corrupt(format!("not an ftrnav dataset (no `{META}` metadata record; profile `{}`)", file.profile))
        })?;
        let version: u32 = meta
            .get("format_version")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| corrupt("dataset metadata has no valid format_version".into()))?;
        if version != DATASET_FORMAT_VERSION {
            return Err(DataError::Version {
                path: path.to_path_buf(),
                kind: "dataset",
                found: version,
                supported: DATASET_FORMAT_VERSION,
                oldest: DATASET_FORMAT_VERSION,
            });
        }
        let info: DatasetInfo = serde_json::from_str(meta.get("info").map(String::as_str).unwrap_or(""))
            .map_err(|e| corrupt(format!("dataset metadata `info` is invalid: {e}")))?;
        let mut sequences = Vec::new();
        for (i, m) in file.messages.iter().enumerate() {
            if !m.topic.starts_with("/dataset/") {
                continue;
            }
            let seq: Sequence = serde_json::from_slice(&m.data)
                .map_err(|e| corrupt(format!("sequence message {i} on {}: {e}", m.topic)))?;
            if topic(seq.meta.split) != m.topic {
                return Err(corrupt(format!("sequence {i} says split {:?} but is on {}", seq.meta.split, m.topic)));
            }
            if seq.inputs.len() != seq.omega.len() {
                return Err(corrupt(format!(
                    "sequence {i}: {} input rows but {} targets",
                    seq.inputs.len(),
                    seq.omega.len()
                )));
            }
            if let Some(bad) = seq.inputs.iter().flatten().chain(&seq.omega).find(|v| !v.is_finite()) {
                return Err(corrupt(format!("sequence {i} holds a non-finite value ({bad})")));
            }
            sequences.push(seq);
        }
        let ds = Dataset { info, sequences };
        for (split, key) in [(Split::Train, "train_sequences"), (Split::Test, "test_sequences")] {
            let want: usize = meta.get(key).and_then(|v| v.parse().ok()).unwrap_or(usize::MAX);
            let got = ds.split(split).count();
            if got != want {
                return Err(corrupt(format!("metadata promises {want} {key} but the file holds {got}")));
            }
        }
        Ok(ds)
    }

    /// SHA-256 (hex) of every sequence's values and provenance: the
    /// identity of the data a model was trained on.
    pub fn digest(&self) -> String {
        let mut h = Sha256::new();
        for s in &self.sequences {
            h.update(serde_json::to_vec(&s.meta).unwrap_or_default());
            for &v in s.inputs.iter().flatten().chain(&s.omega) {
                h.update(v.to_bits().to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

//! The one MCAP layer of ftrnav: JSON-schema channels, JSON messages,
//! metadata records; whole-file reads that refuse truncated files.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use mcap::records::Record;
use serde::Serialize;

use crate::DataError;

/// MCAP header profile of every file ftrnav writes.
pub const PROFILE: &str = "ftrnav";

/// Builds an MCAP file in memory; [`McapOut::finish_to`] writes it
/// atomically.
pub struct McapOut {
    writer: mcap::Writer<Cursor<Vec<u8>>>,
    schemas: BTreeMap<String, u16>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

fn write_err(e: mcap::McapError) -> DataError {
    DataError::Corrupt { path: Default::default(), message: format!("MCAP writer: {e}") }
}

impl McapOut {
    /// A new file, zstd-compressed unless `compress` is false.
    pub fn new(compress: bool) -> Result<Self, DataError> {
        let opts = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("ftrnav ", env!("CARGO_PKG_VERSION")))
            .compression(if compress { Some(mcap::Compression::Zstd) } else { None });
        let writer = opts.create(Cursor::new(Vec::new())).map_err(write_err)?;
        Ok(Self { writer, schemas: BTreeMap::new(), channels: BTreeMap::new(), sequence: 0 })
    }

    /// The channel id of `topic`, adding it (with its JSON schema) the first time.
    pub fn channel(&mut self, topic: &str, schema_name: &str, schema: &str) -> Result<u16, DataError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let sid = match self.schemas.get(schema_name) {
            Some(&id) => id,
            None => {
                let id = self.writer.add_schema(schema_name, "jsonschema", schema.as_bytes()).map_err(write_err)?;
                self.schemas.insert(schema_name.to_string(), id);
                id
            }
        };
        let id = self.writer.add_channel(sid, topic, "json", &BTreeMap::new()).map_err(write_err)?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    /// Writes one JSON message on `channel` at `log_time_ns`.
    pub fn write<T: Serialize>(&mut self, channel: u16, log_time_ns: u64, msg: &T) -> Result<(), DataError> {
        let data = serde_json::to_vec(msg).map_err(|e| DataError::Corrupt {
            path: Default::default(),
            message: format!("encoding a message: {e}"),
        })?;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer.write_to_known_channel(&header, &data).map_err(write_err)
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<(), DataError> {
        self.writer
            .write_metadata(&mcap::records::Metadata { name: name.to_string(), metadata: entries })
            .map_err(write_err)
    }

    /// Finishes the file and writes it to `path` atomically.
    pub fn finish_to(mut self, path: &Path) -> Result<(), DataError> {
        self.writer.finish().map_err(write_err)?;
        let bytes = self.writer.into_inner().into_inner();
        ftrnav_map::write_atomic(path, &bytes).map_err(|source| DataError::Io { path: path.to_path_buf(), source })
    }
}

/// One message read back.
#[derive(Debug, Clone)]
pub struct McapMessage {
    /// Channel topic.
    pub topic: String,
    /// Schema name of the channel.
    pub schema: String,
    /// Log time (ns).
    pub log_time: u64,
    /// The JSON payload.
    pub data: Vec<u8>,
}

/// A whole MCAP file read back.
#[derive(Debug, Clone, Default)]
pub struct McapIn {
    /// The header profile.
    pub profile: String,
    /// Every message, in file order.
    pub messages: Vec<McapMessage>,
    /// Every metadata record.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
}

impl McapIn {
    /// The metadata record called `name`.
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }
}

/// Reads a whole MCAP file. A file cut short (no footer and end magic) or
/// corrupt anywhere is an error naming the file, never a partial result.
pub fn read_mcap(path: &Path) -> Result<McapIn, DataError> {
    let bytes = std::fs::read(path).map_err(|source| DataError::Io { path: path.to_path_buf(), source })?;
    let corrupt = |message: String| DataError::Corrupt { path: path.to_path_buf(), message };
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err(corrupt("not an MCAP file (bad magic)".into()));
    }
    if bytes.len() < 16 || &bytes[bytes.len() - 8..] != mcap::MAGIC {
        return Err(corrupt("truncated MCAP file (no end magic: the file was cut short)".into()));
    }
    mcap::read::footer(&bytes).map_err(|e| corrupt(format!("truncated or corrupt MCAP footer: {e}")))?;
    let mut out = McapIn::default();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, (String, u16)> = BTreeMap::new();
    let reader = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| corrupt(format!("corrupt MCAP: {e}")))?;
    for rec in reader {
        match rec.map_err(|e| corrupt(format!("corrupt MCAP: {e}")))? {
            Record::Header(h) => out.profile = h.profile,
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                channels.insert(c.id, (c.topic, c.schema_id));
            }
            Record::Message { header, data } => {
                let (topic, sid) = channels
                    .get(&header.channel_id)
                    .cloned()
                    .ok_or_else(|| corrupt(format!("message on unknown channel {}", header.channel_id)))?;
                out.messages.push(McapMessage {
                    topic,
                    schema: schemas.get(&sid).cloned().unwrap_or_default(),
                    log_time: header.log_time,
                    data: data.into_owned(),
                });
            }
            Record::Metadata(m) => out.metadata.push((m.name, m.metadata)),
            _ => {}
        }
    }
    Ok(out)
}

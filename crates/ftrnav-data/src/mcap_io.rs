//! ftrnav's MCAP layer: the dataset writer (JSON-schema channels, JSON
//! messages, metadata records) and whole-file reads, of datasets and
//! episode logs alike, that refuse truncated files. Episode logs are
//! written through the Foxglove SDK ([`crate::LogWriter`]).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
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
    DataError::Write(format!("MCAP writer: {e}"))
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
        let data = serde_json::to_vec(msg).map_err(|e| DataError::Write(format!("encoding a message: {e}")))?;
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
    /// Message encoding of the channel (`json`, `protobuf`).
    pub encoding: String,
    /// Log time (ns).
    pub log_time: u64,
    /// The payload.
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
    check_chunks(&bytes).map_err(|e| corrupt(format!("corrupt MCAP chunk: {e}")))?;
    let mut out = McapIn::default();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, (String, u16, String)> = BTreeMap::new();
    let options = LinearReaderOptions::default().with_record_length_limit(RECORD_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let mut rest: &[u8] = &bytes;
    while let Some(event) = reader.next_event() {
        let (opcode, body) = match event.map_err(|e| match e {
            // ftrnav writes zstd (or uncompressed) chunks and reads nothing else.
            mcap::McapError::UnsupportedCompression(kind) => corrupt(format!(
                "its chunks are compressed with `{kind}`, which ftrnav does not read (it writes zstd): \
                 recompress it (e.g. `mcap compress --compression zstd` of the mcap CLI)"
            )),
            e => corrupt(format!("corrupt MCAP: {e}")),
        })? {
            LinearReadEvent::ReadRequest(n) => {
                let k = n.min(rest.len());
                reader.insert(k).copy_from_slice(&rest[..k]);
                reader.notify_read(k);
                rest = &rest[k..];
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        // Only the records ftrnav reads are parsed, and their lengths are
        // checked first (see `check_lengths`).
        if ![op::HEADER, op::SCHEMA, op::CHANNEL, op::MESSAGE, op::METADATA].contains(&opcode) {
            continue;
        }
        check_lengths(opcode, body).map_err(|e| corrupt(format!("corrupt MCAP record 0x{opcode:02x}: {e}")))?;
        match mcap::parse_record(opcode, body).map_err(|e| corrupt(format!("corrupt MCAP: {e}")))? {
            Record::Header(h) => out.profile = h.profile,
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                channels.insert(c.id, (c.topic, c.schema_id, c.message_encoding));
            }
            Record::Message { header, data } => {
                let (topic, sid, encoding) = channels
                    .get(&header.channel_id)
                    .cloned()
                    .ok_or_else(|| corrupt(format!("message on unknown channel {}", header.channel_id)))?;
                out.messages.push(McapMessage {
                    topic,
                    schema: schemas.get(&sid).cloned().unwrap_or_default(),
                    encoding,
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

/// The longest record a file may hold (64 MiB; an ftrnav file's chunks
/// hold about 1 MiB). mcap reserves a record's claimed length before reading it, so a
/// corrupt length asked for exabytes and aborted the process.
const RECORD_LIMIT: usize = 64 << 20;

/// A little-endian `u64` at `at`, if the bytes are there.
fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.get(at..at.checked_add(8)?)?.try_into().ok()?))
}

/// Checks that every top-level record fits in the file and every record
/// inside an uncompressed chunk fits in its chunk: mcap 0.26 streams a
/// chunk before it has all of it and subtracts the inner records' lengths
/// from what is left of the chunk unchecked, which panics on a corrupt
/// length (with overflow checks on; found by the fuzz target `log_mcap`).
/// Anything else malformed is left to the reader, which reports it.
fn check_chunks(bytes: &[u8]) -> Result<(), String> {
    let mut at = mcap::MAGIC.len();
    while let (Some(&opcode), Some(len)) = (bytes.get(at), u64_at(bytes, at + 1)) {
        let body = at + 9;
        let Some(end) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)).filter(|&e| e <= bytes.len())
        else {
            return Err(format!(
                "the record at byte {at} claims {len} bytes, past the end of the {}-byte file",
                bytes.len()
            ));
        };
        if opcode == op::FOOTER {
            return Ok(());
        }
        if opcode == op::CHUNK {
            check_chunk(&bytes[body..end])?;
        }
        at = end;
    }
    Ok(())
}

/// One chunk's body: start and end times, uncompressed size (u64 each),
/// CRC (u32), compression (string), then its records (u64 length).
fn check_chunk(body: &[u8]) -> Result<(), String> {
    let Some(name) = body.get(28..32).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize) else {
        return Ok(());
    };
    let Some(records_at) = 32usize.checked_add(name).and_then(|a| a.checked_add(8)) else { return Ok(()) };
    let Some(declared) = u64_at(body, records_at - 8) else { return Ok(()) };
    if name != 0 || records_at > body.len() {
        return Ok(());
    }
    let records = &body[records_at..];
    let records = &records[..usize::try_from(declared).unwrap_or(usize::MAX).min(records.len())];
    let mut i = 0usize;
    while i < records.len() {
        let Some(len) = u64_at(records, i + 1) else {
            return Err("a record header runs past the end of its chunk".into());
        };
        let left = (records.len() - i - 9) as u64;
        if len > left {
            return Err(format!("a record of {len} bytes runs past the end of its chunk ({left} bytes left)"));
        }
        i += 9 + len as usize;
    }
    Ok(())
}

/// Checks that every length-prefixed field of a record ftrnav parses
/// (header, schema, channel, metadata; MCAP spec layouts) fits in the
/// record: mcap 0.26 (binrw) reserves a string's claimed length before it
/// compares it with the bytes there, so a corrupt length asked for
/// gigabytes (found by the fuzz target `log_mcap`).
fn check_lengths(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut r = Fields { body, at: 0 };
    match opcode {
        op::HEADER => {
            r.string()?;
            r.string()?;
        }
        op::SCHEMA => {
            r.skip(2)?;
            r.string()?;
            r.string()?;
            r.string()?;
        }
        op::CHANNEL => {
            r.skip(4)?;
            r.string()?;
            r.string()?;
            r.map()?;
        }
        op::METADATA => {
            r.string()?;
            r.map()?;
        }
        _ => {}
    }
    Ok(())
}

/// A cursor over a record body that only checks lengths.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn skip(&mut self, n: usize) -> Result<(), String> {
        if self.body.len() - self.at < n {
            return Err(format!(
                "a field of {n} bytes at byte {} runs past the end of the {}-byte record",
                self.at,
                self.body.len()
            ));
        }
        self.at += n;
        Ok(())
    }

    /// A `uint32` length prefix, then that many bytes (a string, a byte
    /// array).
    fn string(&mut self) -> Result<(), String> {
        let start = self.at;
        self.skip(4)?;
        let n =
            u32::from_le_bytes([self.body[start], self.body[start + 1], self.body[start + 2], self.body[start + 3]]);
        self.skip(n as usize)
    }

    /// A `Map<string, string>`: a `uint32` byte length, then key–value pairs.
    fn map(&mut self) -> Result<(), String> {
        let start = self.at;
        self.string()?;
        let mut inner = Fields { body: &self.body[start + 4..self.at], at: 0 };
        while inner.at < inner.body.len() {
            inner.string()?;
            inner.string()?;
        }
        Ok(())
    }
}

//! A forgiving MCAP reader: it walks the data section record by record, so a file that
//! was cut off mid-write (no summary, no footer, half a chunk) still yields every
//! complete chunk, and says where and why it stopped.
//!
//! It reads what `ros2 bag`, the Python `mcap` writer and [`crate::writer`] produce:
//! chunked (zstd, lz4 or uncompressed) or unchunked messages. A chunk whose CRC or
//! decompression fails is skipped and reported; reading goes on with the next record,
//! because record lengths still frame the file.
//!
//! Lengths in the file are not trusted with memory: a record longer than the bytes left in
//! the file ends the read as truncated before anything is allocated, a record longer than
//! [`MAX_RECORD_BYTES`] or a chunk that says it decompresses to more than
//! [`MAX_CHUNK_UNCOMPRESSED_BYTES`] is refused, decompression never produces more than the
//! chunk's stated size, and buffers are reserved fallibly, so a damaged or hostile bag
//! costs an error at its byte offset, not the process.

use crate::error::RecordError;
use mcap::records::Record;
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, ErrorKind, Read};
use std::path::Path;
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0F;
/// A record longer than this is taken as corruption rather than allocated. Chunks from
/// `ros2 bag` and [`crate::writer`] are around a megabyte; 256 MiB leaves room for big
/// unchunked messages (point clouds) while a wrong length cannot ask for gigabytes.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;
/// A chunk that says it decompresses to more than this is skipped without decompressing.
pub const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 256 << 20;
/// The first reservation for a chunk's decompressed records is at most this many times its
/// compressed size; the buffer grows as real output arrives (never past the stated size),
/// so a chunk that lies about its size costs only what it really decompresses to.
const INITIAL_EXPANSION: usize = 16;

/// A schema as a channel refers to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    /// `sensor_msgs/msg/Image`, `foxglove_msgs/msg/SceneUpdate`.
    pub name: String,
    /// `ros2msg` (garvey writes nothing else), `ros2idl`, `jsonschema`, ...
    pub encoding: String,
    /// The schema text.
    pub data: Vec<u8>,
}

/// A channel: a topic with its encoding and schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Topic name.
    pub topic: String,
    /// `cdr`, `json`, ...
    pub message_encoding: String,
    /// Its schema, if it has one.
    pub schema: Option<Arc<SchemaInfo>>,
}

/// One message as read.
#[derive(Debug, Clone, Copy)]
pub struct MessageRef<'a> {
    /// Its channel.
    pub channel: &'a ChannelInfo,
    /// Log time, nanoseconds.
    pub log_time_ns: u64,
    /// The payload (CDR with its 4-byte header for ROS 2 channels).
    pub data: &'a [u8],
}

/// How reading ended.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReadEnd {
    /// The data section ended properly (DataEnd or Footer record).
    Complete,
    /// The callback asked to stop.
    Stopped,
    /// The file ends inside a record (cut off mid-write).
    Truncated {
        /// Offset of the incomplete record.
        offset: u64,
        /// What was incomplete.
        detail: String,
    },
    /// The bytes stop making sense as MCAP.
    Corrupt {
        /// Offset of the bad record.
        offset: u64,
        /// What was wrong.
        detail: String,
    },
}

/// What a read found.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ReadReport {
    /// How it ended.
    pub end: ReadEnd,
    /// Messages handed to the callback.
    pub messages: u64,
    /// Chunks fully decoded.
    pub chunks: u64,
    /// Chunks skipped (bad CRC, bad compression), with their offsets and reasons.
    pub skipped_chunks: Vec<(u64, String)>,
    /// Bytes of the file consumed.
    pub bytes_read: u64,
}

impl ReadReport {
    /// A one-line description of how reading ended, for logs and CLI output.
    pub fn end_text(&self) -> String {
        match &self.end {
            ReadEnd::Complete => "complete".into(),
            ReadEnd::Stopped => "stopped early".into(),
            ReadEnd::Truncated { offset, detail } => {
                format!("truncated at byte {offset}: {detail}")
            }
            ReadEnd::Corrupt { offset, detail } => format!("corrupt at byte {offset}: {detail}"),
        }
    }
}

struct State {
    schemas: HashMap<u16, Arc<SchemaInfo>>,
    channels: HashMap<u16, ChannelInfo>,
    messages: u64,
}

impl State {
    /// Handles one record; Ok(false) when the callback wants to stop.
    fn handle(
        &mut self,
        op: u8,
        body: &[u8],
        on_message: &mut dyn FnMut(MessageRef<'_>) -> bool,
    ) -> Result<bool, String> {
        // The header, attachments, metadata, indexes and statistics are framed by their
        // lengths and not parsed: nothing here uses them.
        if ![OP_SCHEMA, OP_CHANNEL, OP_MESSAGE].contains(&op) {
            return Ok(true);
        }
        strings_fit(op, body)?;
        match mcap::parse_record(op, body).map_err(|e| e.to_string())? {
            Record::Schema { header, data } => {
                self.schemas.insert(
                    header.id,
                    Arc::new(SchemaInfo {
                        name: header.name,
                        encoding: header.encoding,
                        data: data.into_owned(),
                    }),
                );
            }
            Record::Channel(c) => {
                let schema = self.schemas.get(&c.schema_id).cloned();
                self.channels.insert(
                    c.id,
                    ChannelInfo {
                        topic: c.topic,
                        message_encoding: c.message_encoding,
                        schema,
                    },
                );
            }
            Record::Message { header, data } => {
                if let Some(channel) = self.channels.get(&header.channel_id) {
                    self.messages += 1;
                    if !on_message(MessageRef {
                        channel,
                        log_time_ns: header.log_time,
                        data: &data,
                    }) {
                        return Ok(false);
                    }
                }
            }
            _ => {}
        }
        Ok(true)
    }
}

/// Checks that every string of a schema, channel or chunk record fits in the record.
/// The mcap parser reserves a string's stated length before reading it, so a length field
/// of 4 GiB in a 100-byte record would ask for 4 GiB; this refuses only what the parser
/// would refuse too, but before it allocates.
fn strings_fit(op: u8, body: &[u8]) -> Result<(), String> {
    let mut f = Fields { body, pos: 0 };
    match op {
        OP_SCHEMA => {
            f.skip(2, "the schema id")?;
            f.string("the schema name")?;
            f.string("the schema encoding")?;
        }
        OP_CHANNEL => {
            f.skip(4, "the channel and schema ids")?;
            f.string("the topic")?;
            f.string("the message encoding")?;
            let map_len = f.u32("the metadata length")?;
            let start = f.pos;
            while f.pos - start < map_len {
                f.string("a metadata key")?;
                f.string("a metadata value")?;
            }
        }
        OP_CHUNK => {
            f.skip(28, "the chunk's times, size and CRC")?;
            f.string("the compression")?;
        }
        _ => {}
    }
    Ok(())
}

/// A cursor over a record's fields.
struct Fields<'a> {
    body: &'a [u8],
    pos: usize,
}

impl Fields<'_> {
    fn skip(&mut self, n: usize, what: &str) -> Result<(), String> {
        let left = self.body.len() - self.pos;
        if left < n {
            return Err(format!(
                "{what} at record byte {} needs {n} bytes, {left} are left",
                self.pos
            ));
        }
        self.pos += n;
        Ok(())
    }

    fn u32(&mut self, what: &str) -> Result<usize, String> {
        let at = self.pos;
        self.skip(4, what)?;
        let b = &self.body[at..at + 4];
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        let len = self.u32(what)?;
        self.skip(len, what)
    }
}

enum ChunkOutcome {
    Done,
    Stop,
    Skip(String),
}

fn handle_chunk(
    state: &mut State,
    body: &[u8],
    on_message: &mut dyn FnMut(MessageRef<'_>) -> bool,
) -> ChunkOutcome {
    if let Err(e) = strings_fit(OP_CHUNK, body) {
        return ChunkOutcome::Skip(format!("chunk header: {e}"));
    }
    let (header, data) = match mcap::parse_record(OP_CHUNK, body) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return ChunkOutcome::Skip("not a chunk".into()),
        Err(e) => return ChunkOutcome::Skip(format!("chunk header: {e}")),
    };
    if header.uncompressed_size > MAX_CHUNK_UNCOMPRESSED_BYTES {
        return ChunkOutcome::Skip(format!(
            "chunk says it decompresses to {} bytes, more than the {MAX_CHUNK_UNCOMPRESSED_BYTES}-byte limit",
            header.uncompressed_size
        ));
    }
    // Within the limit, so it fits a usize on every target we build for.
    let size = header.uncompressed_size as usize;
    let Decompressed { records, longer } = match header.compression.as_str() {
        "" => Decompressed {
            records: data.into_owned(),
            longer: false,
        },
        "zstd" => match zstd::stream::read::Decoder::with_buffer(&data[..])
            .and_then(|d| decompress_bounded(d, size, data.len()))
        {
            Ok(v) => v,
            Err(e) => return ChunkOutcome::Skip(format!("zstd: {e}")),
        },
        "lz4" => match lz4::Decoder::new(&data[..])
            .and_then(|d| decompress_bounded(d, size, data.len()))
        {
            Ok(v) => v,
            Err(e) => return ChunkOutcome::Skip(format!("lz4: {e}")),
        },
        other => return ChunkOutcome::Skip(format!("unknown compression `{other}`")),
    };
    if longer || records.len() != size {
        return ChunkOutcome::Skip(format!(
            "decompressed to {} bytes, header says {size}",
            records.len() + usize::from(longer)
        ));
    }
    if header.uncompressed_crc != 0 && crc32fast::hash(&records) != header.uncompressed_crc {
        return ChunkOutcome::Skip("CRC mismatch".into());
    }
    let mut pos = 0usize;
    while pos < records.len() {
        if records.len() - pos < 9 {
            return ChunkOutcome::Skip(format!("record header cut at chunk byte {pos}"));
        }
        let op = records[pos];
        let len = u64::from_le_bytes(records[pos + 1..pos + 9].try_into().unwrap_or_default());
        let start = pos + 9;
        let Some(end) = start
            .checked_add(len as usize)
            .filter(|e| *e <= records.len())
        else {
            return ChunkOutcome::Skip(format!("record at chunk byte {pos} overruns the chunk"));
        };
        match state.handle(op, &records[start..end], on_message) {
            Ok(true) => {}
            Ok(false) => return ChunkOutcome::Stop,
            Err(e) => return ChunkOutcome::Skip(format!("record at chunk byte {pos}: {e}")),
        }
        pos = end;
    }
    ChunkOutcome::Done
}

/// A chunk's decompressed records, and whether the stream held more than the stated size.
struct Decompressed {
    records: Vec<u8>,
    longer: bool,
}

/// Decompresses at most `size` bytes, then reads one more into a probe (one more shows a
/// chunk that lies short). The buffer starts no larger than the compressed size suggests
/// and doubles as real output arrives, fallibly and never past `size`: a chunk that lies
/// about its size costs only what it really decompresses to, and no allocation is larger
/// than the size the chunk states (which the caller has checked against the limit).
fn decompress_bounded(
    mut d: impl Read,
    size: usize,
    compressed_len: usize,
) -> std::io::Result<Decompressed> {
    let mut out = Vec::new();
    let initial = size.min(compressed_len.saturating_mul(INITIAL_EXPANSION).max(4096));
    grow_to(&mut out, initial)?;
    let mut filled = 0;
    let longer = loop {
        if filled == out.len() {
            if filled == size {
                let mut probe = [0u8; 1];
                break read_fully(&mut d, &mut probe)? == 1;
            }
            grow_to(&mut out, filled.saturating_mul(2).max(4096).min(size))?;
        }
        match d.read(&mut out[filled..]) {
            Ok(0) => break false,
            Ok(n) => filled += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    };
    out.truncate(filled);
    Ok(Decompressed {
        records: out,
        longer,
    })
}

/// Grows `out` (zero-filled) to `len` bytes with one exact, fallible reservation.
fn grow_to(out: &mut Vec<u8>, len: usize) -> std::io::Result<()> {
    out.try_reserve_exact(len - out.len()).map_err(|e| {
        std::io::Error::new(
            ErrorKind::OutOfMemory,
            format!("cannot reserve {len} bytes: {e}"),
        )
    })?;
    out.resize(len, 0);
    Ok(())
}

/// Reads every message of an MCAP file in file order, calling `on_message` for each until
/// it returns false. Errors only when the file cannot be opened or is not MCAP; damage
/// inside the file ends the read and is described in the report.
pub fn read_messages(
    path: &Path,
    on_message: impl FnMut(MessageRef<'_>) -> bool,
) -> Result<ReadReport, RecordError> {
    let file = File::open(path).map_err(|e| RecordError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    // The length of a regular file bounds every record in it; a pipe or device has none.
    let file_len = file
        .metadata()
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    read_messages_from(
        BufReader::with_capacity(1 << 20, file),
        file_len,
        path,
        on_message,
    )
}

/// [`read_messages`] over MCAP bytes in memory; `name` stands for the file in errors.
pub fn read_messages_from_bytes(
    bytes: &[u8],
    name: &Path,
    on_message: impl FnMut(MessageRef<'_>) -> bool,
) -> Result<ReadReport, RecordError> {
    read_messages_from(bytes, Some(bytes.len() as u64), name, on_message)
}

/// [`read_messages`] over any reader. `file_len`, when known, is the number of bytes `r`
/// holds from its start: a record that says it is longer than what is left is a
/// truncation, found before anything is allocated. `path` names the source in errors.
pub fn read_messages_from(
    mut r: impl Read,
    file_len: Option<u64>,
    path: &Path,
    mut on_message: impl FnMut(MessageRef<'_>) -> bool,
) -> Result<ReadReport, RecordError> {
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic).map_err(|e| RecordError::NotMcap {
        path: path.to_path_buf(),
        why: format!("cannot read the 8-byte magic: {e}"),
    })?;
    if &magic != MAGIC {
        return Err(RecordError::NotMcap {
            path: path.to_path_buf(),
            why: "wrong magic bytes".into(),
        });
    }
    let mut state = State {
        schemas: HashMap::new(),
        channels: HashMap::new(),
        messages: 0,
    };
    let mut report = ReadReport {
        end: ReadEnd::Complete,
        messages: 0,
        chunks: 0,
        skipped_chunks: Vec::new(),
        bytes_read: 8,
    };
    let mut offset = 8u64;
    let mut body = Vec::new();
    let end = loop {
        let mut head = [0u8; 9];
        match read_fully(&mut r, &mut head) {
            Ok(0) => {
                break ReadEnd::Truncated {
                    offset,
                    detail: "file ends without a DataEnd or Footer record".into(),
                };
            }
            Ok(n) if n < 9 => {
                break ReadEnd::Truncated {
                    offset,
                    detail: format!("record header has {n} of 9 bytes"),
                };
            }
            Ok(_) => {}
            Err(e) => {
                break ReadEnd::Corrupt {
                    offset,
                    detail: format!("read error: {e}"),
                };
            }
        }
        let op = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or_default());
        if op == OP_DATA_END || op == OP_FOOTER {
            break ReadEnd::Complete;
        }
        let kind = if op == OP_CHUNK { "chunk" } else { "a" };
        if op == 0 {
            break ReadEnd::Corrupt {
                offset,
                detail: format!("record with opcode 0x00 and length {len}"),
            };
        }
        // Checked before allocating: a length the file cannot hold is a cut-off write (or
        // garbage), and reading it would ask for memory the bytes never fill.
        if let Some(left) = file_len.map(|n| n.saturating_sub(offset + 9))
            && len > left
        {
            break ReadEnd::Truncated {
                offset,
                detail: format!(
                    "{kind} record (opcode 0x{op:02x}) has {left} of {len} bytes before the file ends"
                ),
            };
        }
        if len > MAX_RECORD_BYTES {
            break ReadEnd::Corrupt {
                offset,
                detail: format!(
                    "record with opcode 0x{op:02x} and length {len}, more than the {MAX_RECORD_BYTES}-byte limit"
                ),
            };
        }
        body.clear();
        if let Err(e) = body.try_reserve_exact(len as usize) {
            break ReadEnd::Corrupt {
                offset,
                detail: format!(
                    "cannot allocate {len} bytes for a record with opcode 0x{op:02x}: {e}"
                ),
            };
        }
        body.resize(len as usize, 0);
        match read_fully(&mut r, &mut body) {
            Ok(n) if (n as u64) < len => {
                break ReadEnd::Truncated {
                    offset,
                    detail: format!("{kind} record has {n} of {len} bytes"),
                };
            }
            Ok(_) => {}
            Err(e) => {
                break ReadEnd::Corrupt {
                    offset,
                    detail: format!("read error: {e}"),
                };
            }
        }
        let record_offset = offset;
        offset += 9 + len;
        report.bytes_read = offset;
        if op == OP_CHUNK {
            match handle_chunk(&mut state, &body, &mut on_message) {
                ChunkOutcome::Done => report.chunks += 1,
                ChunkOutcome::Stop => break ReadEnd::Stopped,
                ChunkOutcome::Skip(why) => report.skipped_chunks.push((record_offset, why)),
            }
        } else {
            match state.handle(op, &body, &mut on_message) {
                Ok(true) => {}
                Ok(false) => break ReadEnd::Stopped,
                Err(e) => {
                    break ReadEnd::Corrupt {
                        offset: record_offset,
                        detail: format!("opcode 0x{op:02x}: {e}"),
                    };
                }
            }
        }
    };
    report.end = end;
    report.messages = state.messages;
    Ok(report)
}

/// Reads into `buf` until full or end of file; returns the bytes read.
fn read_fully(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::writer::{ChunkCompression, McapRecorder, RecorderOptions};
    use garvey_ros_msgs::msgs::{StringMsg, Twist};

    fn write(path: &Path, compression: ChunkCompression, n: u64) {
        let opts = RecorderOptions {
            compression,
            chunk_size_bytes: 2048,
            zstd_level: 1,
        };
        let mut rec = McapRecorder::create(path, &opts).unwrap();
        for i in 0..n {
            rec.write_ros("/cmd_vel", i * 1_000_000, &Twist::planar(i as f64, 0.0))
                .unwrap();
            rec.write_ros(
                "/status",
                i * 1_000_000,
                &StringMsg {
                    data: format!("tick {i} {}", "x".repeat(50)),
                },
            )
            .unwrap();
        }
        rec.finish().unwrap();
    }

    #[test]
    fn reads_back_everything_in_every_compression() {
        let dir = tempfile::tempdir().unwrap();
        for c in [
            ChunkCompression::Zstd,
            ChunkCompression::Lz4,
            ChunkCompression::None,
        ] {
            let p = dir.path().join("a.mcap");
            write(&p, c, 100);
            let mut speeds = Vec::new();
            let rep = read_messages(&p, |m| {
                if m.channel.topic == "/cmd_vel" {
                    assert_eq!(
                        m.channel.schema.as_ref().unwrap().name,
                        "geometry_msgs/msg/Twist"
                    );
                    speeds.push(
                        garvey_ros_msgs::cdr::decode::<Twist>(m.data)
                            .unwrap()
                            .linear
                            .x,
                    );
                }
                true
            })
            .unwrap();
            assert_eq!(rep.end, ReadEnd::Complete, "{c:?}");
            assert_eq!(rep.messages, 200);
            assert!(rep.chunks > 1, "small chunks: {}", rep.chunks);
            assert_eq!(speeds, (0..100).map(|i| i as f64).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_file_cut_mid_write_yields_its_complete_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("full.mcap");
        write(&p, ChunkCompression::Zstd, 400);
        let full = std::fs::read(&p).unwrap();
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &full[..full.len() * 2 / 3]).unwrap();
        let rep = read_messages(&cut, |_| true).unwrap();
        match &rep.end {
            ReadEnd::Truncated { offset, detail } => {
                assert!(*offset > 8 && *offset < full.len() as u64);
                assert!(detail.contains("of"), "{detail}");
            }
            other => panic!("expected truncation, got {other:?}"),
        }
        assert!(rep.messages > 100 && rep.messages < 800, "{}", rep.messages);
        assert!(rep.end_text().starts_with("truncated at byte"));
    }

    #[test]
    fn a_corrupt_chunk_is_skipped_and_reported() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("full.mcap");
        write(&p, ChunkCompression::None, 200);
        let mut bytes = std::fs::read(&p).unwrap();
        // Flip bytes in the middle of the data section: inside some chunk's records.
        let mid = bytes.len() / 3;
        for b in &mut bytes[mid..mid + 16] {
            *b ^= 0x5a;
        }
        std::fs::write(&p, &bytes).unwrap();
        let rep = read_messages(&p, |_| true).unwrap();
        assert!(
            !rep.skipped_chunks.is_empty() || matches!(rep.end, ReadEnd::Corrupt { .. }),
            "{rep:?}"
        );
        assert!(rep.messages > 0);
    }

    /// An MCAP file from raw records: the magic, then each (opcode, body).
    fn raw_mcap(records: &[(u8, Vec<u8>)]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        for (op, body) in records {
            out.push(*op);
            out.extend_from_slice(&(body.len() as u64).to_le_bytes());
            out.extend_from_slice(body);
        }
        out
    }

    /// A chunk record's body that claims `uncompressed_size` for `data`.
    fn chunk_body(compression: &str, uncompressed_size: u64, data: &[u8]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&0u64.to_le_bytes()); // message start time
        b.extend_from_slice(&0u64.to_le_bytes()); // message end time
        b.extend_from_slice(&uncompressed_size.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes()); // no CRC
        b.extend_from_slice(&(compression.len() as u32).to_le_bytes());
        b.extend_from_slice(compression.as_bytes());
        b.extend_from_slice(&(data.len() as u64).to_le_bytes());
        b.extend_from_slice(data);
        b
    }

    fn lz4(bytes: &[u8]) -> Vec<u8> {
        let mut e = lz4::EncoderBuilder::new().build(Vec::new()).unwrap();
        std::io::Write::write_all(&mut e, bytes).unwrap();
        let (out, r) = e.finish();
        r.unwrap();
        out
    }

    fn data_end() -> (u8, Vec<u8>) {
        (OP_DATA_END, 0u32.to_le_bytes().to_vec())
    }

    #[test]
    fn a_header_claiming_4_gib_in_a_small_file_is_a_truncation_without_allocating() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("liar.mcap");
        let mut bytes = MAGIC.to_vec();
        bytes.push(0x06);
        bytes.extend_from_slice(&(4u64 << 30).to_le_bytes());
        bytes.extend_from_slice(&[0u8; 64]);
        std::fs::write(&p, &bytes).unwrap();
        let t = std::time::Instant::now();
        let rep = read_messages(&p, |_| true).unwrap();
        assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
        match &rep.end {
            ReadEnd::Truncated { offset, detail } => {
                assert_eq!(*offset, 8);
                assert!(detail.contains("64 of 4294967296 bytes"), "{detail}");
            }
            other => panic!("expected truncation, got {other:?}"),
        }
        assert_eq!(rep.messages, 0);
        assert!(rep.end_text().starts_with("truncated at byte 8"));
    }

    #[test]
    fn a_record_over_the_limit_is_corrupt_even_when_the_file_is_long_enough() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sparse.mcap");
        let len = MAX_RECORD_BYTES + 1;
        let mut head = MAGIC.to_vec();
        head.push(0x05); // a message
        head.extend_from_slice(&len.to_le_bytes());
        std::fs::write(&p, &head).unwrap();
        // Sparse: the file is long enough to hold the record without writing its bytes.
        let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
        f.set_len(head.len() as u64 + len + 16).unwrap();
        drop(f);
        let rep = read_messages(&p, |_| true).unwrap();
        match &rep.end {
            ReadEnd::Corrupt { offset, detail } => {
                assert_eq!(*offset, 8);
                assert!(detail.contains("limit"), "{detail}");
            }
            other => panic!("expected corruption, got {other:?}"),
        }
    }

    #[test]
    fn an_lz4_chunk_claiming_a_huge_size_is_skipped_and_reading_goes_on() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bomb.mcap");
        let inner = raw_mcap(&[(0x01, vec![0; 4])]).split_off(8); // any small record
        let compressed = lz4(&inner);
        let bytes = raw_mcap(&[
            (0x06, chunk_body("lz4", 1 << 40, &compressed)),
            (0x06, chunk_body("zstd", u64::MAX, &compressed)),
            data_end(),
        ]);
        std::fs::write(&p, &bytes).unwrap();
        let t = std::time::Instant::now();
        let rep = read_messages(&p, |_| true).unwrap();
        assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
        assert_eq!(rep.end, ReadEnd::Complete);
        assert_eq!(rep.skipped_chunks.len(), 2, "{rep:?}");
        assert_eq!(rep.skipped_chunks[0].0, 8);
        for (_, why) in &rep.skipped_chunks {
            assert!(why.contains("limit"), "{why}");
        }
    }

    #[test]
    fn a_chunk_that_lies_about_its_size_within_the_limit_is_skipped_cheaply() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("short.mcap");
        // Claims 200 MiB but holds a few bytes; and one that claims 10 bytes but holds 1 MiB.
        let small = lz4(&[7u8; 100]);
        let big = lz4(&vec![7u8; 1 << 20]);
        let bytes = raw_mcap(&[
            (0x06, chunk_body("lz4", 200 << 20, &small)),
            (0x06, chunk_body("lz4", 10, &big)),
            data_end(),
        ]);
        std::fs::write(&p, &bytes).unwrap();
        let rep = read_messages(&p, |_| true).unwrap();
        assert_eq!(rep.end, ReadEnd::Complete);
        let why: Vec<&str> = rep.skipped_chunks.iter().map(|(_, w)| w.as_str()).collect();
        assert_eq!(
            why,
            [
                format!("decompressed to 100 bytes, header says {}", 200 << 20).as_str(),
                "decompressed to 11 bytes, header says 10",
            ]
        );
    }

    #[test]
    fn decompression_allocates_no_more_than_the_stated_size() {
        // 20 MiB of zeros in a few kilobytes: reading it by doubling from 4 KiB (as
        // `read_to_end` did) ends in a 32 MiB buffer; at the 256 MiB limit that was a
        // 512 MiB allocation.
        let size = 20 << 20;
        let compressed = zstd::bulk::compress(&vec![0u8; size], 3).unwrap();
        let d = zstd::stream::read::Decoder::with_buffer(&compressed[..]).unwrap();
        let out = decompress_bounded(d, size, compressed.len()).unwrap();
        assert_eq!(out.records.len(), size);
        assert!(!out.longer);
        assert!(
            out.records.capacity() <= size,
            "{} > {size}",
            out.records.capacity()
        );
        // One byte short of the stream: the probe sees the rest, still within `size`.
        let d = zstd::stream::read::Decoder::with_buffer(&compressed[..]).unwrap();
        let out = decompress_bounded(d, size - 1, compressed.len()).unwrap();
        assert_eq!(out.records.len(), size - 1);
        assert!(out.longer);
        assert!(out.records.capacity() < size);
    }

    #[test]
    fn bytes_in_memory_read_like_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.mcap");
        write(&p, ChunkCompression::Zstd, 50);
        let bytes = std::fs::read(&p).unwrap();
        let from_file = read_messages(&p, |_| true).unwrap();
        let mut topics = Vec::new();
        let from_bytes = read_messages_from_bytes(&bytes, &p, |m| {
            topics.push(m.channel.topic.clone());
            true
        })
        .unwrap();
        assert_eq!(from_bytes, from_file);
        assert_eq!(topics.len(), 100);
        let cut = read_messages_from_bytes(&bytes[..bytes.len() / 2], &p, |_| true).unwrap();
        assert!(matches!(cut.end, ReadEnd::Truncated { .. }), "{cut:?}");
        let e = read_messages_from_bytes(b"MCAP", Path::new("<bytes>"), |_| true).unwrap_err();
        assert!(e.to_string().contains("<bytes>"), "{e}");
    }

    #[test]
    fn a_string_longer_than_its_record_is_refused_before_it_is_reserved() {
        // A channel whose topic says it is 4 GiB long, in a 12-byte record: the mcap parser
        // would reserve the 4 GiB before finding the record too short (found by the
        // mcap_reader fuzz target with -malloc_limit_mb=256).
        let mut channel = Vec::new();
        channel.extend_from_slice(&1u16.to_le_bytes()); // id
        channel.extend_from_slice(&0u16.to_le_bytes()); // schema id
        channel.extend_from_slice(&u32::MAX.to_le_bytes()); // topic length
        channel.extend_from_slice(b"/x");
        let expected = "the topic at record byte 8 needs 4294967295 bytes, 2 are left";
        // A header the parser cannot read is not parsed at all now: nothing uses it.
        let header = (0x01, vec![0xff; 8]);
        let bytes = raw_mcap(&[header.clone(), (0x04, channel.clone()), data_end()]);
        let rep = read_messages_from_bytes(&bytes, Path::new("s.mcap"), |_| true).unwrap();
        match &rep.end {
            ReadEnd::Corrupt { offset, detail } => {
                assert_eq!(*offset, 8 + 9 + 8);
                assert!(detail.contains(expected), "{detail}");
            }
            other => panic!("expected corruption, got {other:?}"),
        }
        // In a chunk, the chunk is skipped and reading goes on.
        let inner = raw_mcap(&[(0x04, channel)]).split_off(8);
        let bytes = raw_mcap(&[
            header,
            (0x06, chunk_body("", inner.len() as u64, &inner)),
            data_end(),
        ]);
        let rep = read_messages_from_bytes(&bytes, Path::new("s.mcap"), |_| true).unwrap();
        assert_eq!(rep.end, ReadEnd::Complete);
        assert_eq!(rep.skipped_chunks.len(), 1, "{rep:?}");
        assert!(rep.skipped_chunks[0].1.contains(expected), "{rep:?}");
        // A chunk whose compression string overruns it.
        let mut chunk = chunk_body("zstd", 4, b"abcd");
        chunk[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
        let bytes = raw_mcap(&[(0x06, chunk), data_end()]);
        let rep = read_messages_from_bytes(&bytes, Path::new("s.mcap"), |_| true).unwrap();
        assert_eq!(rep.skipped_chunks.len(), 1, "{rep:?}");
        assert!(
            rep.skipped_chunks[0]
                .1
                .contains("the compression at record byte 32"),
            "{rep:?}"
        );
    }

    #[test]
    fn not_mcap_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.mcap");
        std::fs::write(&p, b"hello world, not mcap").unwrap();
        let e = read_messages(&p, |_| true).unwrap_err().to_string();
        assert!(e.contains("x.mcap") && e.contains("not an MCAP"), "{e}");
    }
}

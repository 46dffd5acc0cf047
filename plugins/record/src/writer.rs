//! The MCAP writer: ROS 2 profile, and a ROS 2 bag throughout — every channel a `ros2msg`
//! schema with `cdr` messages (Foxglove's scene too, as `foxglove_msgs/msg/SceneUpdate`),
//! so readers that take the profile at its word (`rosbags`) read all of it; chunked and
//! compressed.
//!
//! The file is finalised (summary, footer) by [`McapRecorder::finish`] or, failing that,
//! when the recorder is dropped — on an error path or an unwinding panic. A process killed
//! outright leaves a file without a summary; [`crate::reader`] still reads every complete
//! chunk of it.

use crate::error::RecordError;
use garvey_ros_msgs::msgs::RosMessage;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChunkCompression {
    /// zstd: files about 17% smaller than lz4's on camera frames, but recording cost the
    /// office_phone mission 17% of its wall time against lz4's 10%.
    Zstd,
    /// lz4, the default: the cheapest compression to run beside a mission.
    #[default]
    Lz4,
    /// None.
    None,
}

/// How a recording is written.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderOptions {
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size, bytes. Smaller chunks lose less when a write is cut
    /// off; larger ones compress better.
    pub chunk_size_bytes: u64,
    /// zstd level (1 is fast; ros2 bag's default is 1 too).
    pub zstd_level: u32,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::Lz4,
            chunk_size_bytes: 4 * 1024 * 1024,
            zstd_level: 1,
        }
    }
}

/// An MCAP file being written.
pub struct McapRecorder {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    channels: HashMap<String, u16>,
    sequence: u32,
    messages: u64,
    /// Reused CDR encoding buffer.
    scratch: Vec<u8>,
}

impl McapRecorder {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, options: &RecorderOptions) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|e| RecordError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let compression = match options.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
            ChunkCompression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("garvey-record ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_level(options.zstd_level)
            .chunk_size(Some(options.chunk_size_bytes.max(1024)))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| RecordError::mcap(path, e))?;
        Ok(Self {
            writer: Some(writer),
            path: path.to_path_buf(),
            channels: HashMap::new(),
            sequence: 0,
            messages: 0,
            scratch: Vec::new(),
        })
    }

    /// Where it writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
    ) -> Result<u16, RecordError> {
        if let Some(id) = self.channels.get(topic) {
            return Ok(*id);
        }
        let path = self.path.clone();
        let w = self.writer.as_mut().ok_or(RecordError::Finished)?;
        let schema_id = w
            .add_schema(schema_name, schema_encoding, schema)
            .map_err(|e| RecordError::mcap(&path, e))?;
        let id = w
            .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
            .map_err(|e| RecordError::mcap(&path, e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    fn write_raw(
        &mut self,
        channel_id: u16,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let path = self.path.clone();
        let w = self.writer.as_mut().ok_or(RecordError::Finished)?;
        w.write_to_known_channel(&header, data)
            .map_err(|e| RecordError::mcap(&path, e))?;
        self.messages += 1;
        Ok(())
    }

    /// Writes a ROS message on a `cdr` channel with its `ros2msg` schema.
    pub fn write_ros<T: RosMessage>(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        msg: &T,
    ) -> Result<(), RecordError> {
        let mut payload = std::mem::take(&mut self.scratch);
        let encoded =
            garvey_ros_msgs::cdr::encode_into(msg, &mut payload).map_err(RecordError::from);
        let written = encoded.and_then(|()| {
            // The schema text is only built for a topic's first message.
            match self.channels.get(topic) {
                Some(&id) => self.write_raw(id, log_time_ns, &payload),
                None => self.write_cdr(
                    topic,
                    T::TYPE_NAME,
                    &T::schema_text(),
                    log_time_ns,
                    &payload,
                ),
            }
        });
        self.scratch = payload;
        written
    }

    /// Writes an already encoded CDR payload (replay's `--record` passes messages through).
    pub fn write_cdr(
        &mut self,
        topic: &str,
        type_name: &str,
        schema_text: &str,
        log_time_ns: u64,
        payload: &[u8],
    ) -> Result<(), RecordError> {
        let id = self.channel(topic, type_name, "ros2msg", schema_text.as_bytes(), "cdr")?;
        self.write_raw(id, log_time_ns, payload)
    }

    /// Writes the summary and footer and flushes. Idempotent.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(|e| RecordError::mcap(&self.path, e))?;
            let mut inner = w.into_inner();
            std::io::Write::flush(&mut inner).map_err(|e| RecordError::Io {
                path: self.path.clone(),
                source: e,
            })?;
        }
        Ok(())
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        if let Err(e) = self.finish() {
            tracing::error!(path = %self.path.display(), "could not finalise the recording: {e}");
        }
    }
}
